//! The URDF export, checked by parsing the XML and composing its joints
//! with our own small URDF reader, independently of the simulator's FK.

use hybrid_robot::arm::{ArmConfig, DeformableArm, LinkId, SphereAngles};
use hybrid_robot::urdf::to_urdf;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector4};
use proptest::prelude::*;
use std::collections::HashMap;

struct Joint {
    kind: String,
    parent: String,
    origin: Isometry3<f64>,
    axis: Vector3<f64>,
}

fn triple(s: Option<&str>) -> [f64; 3] {
    let v: Vec<f64> = s
        .unwrap_or("0 0 0")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

/// child link -> joint, from the URDF text.
fn parse(text: &str) -> (HashMap<String, Joint>, HashMap<String, String>) {
    let doc = roxmltree::Document::parse(text).expect("the URDF is well-formed XML");
    let mut joints = HashMap::new();
    let mut names = HashMap::new();
    for j in doc.descendants().filter(|n| n.has_tag_name("joint")) {
        let child_of = |tag: &str| {
            j.children()
                .find(|c| c.has_tag_name(tag))
                .and_then(|c| c.attribute("link"))
                .unwrap()
                .to_string()
        };
        let origin = j.children().find(|c| c.has_tag_name("origin"));
        let xyz = triple(origin.and_then(|o| o.attribute("xyz")));
        let rpy = triple(origin.and_then(|o| o.attribute("rpy")));
        let axis = triple(
            j.children()
                .find(|c| c.has_tag_name("axis"))
                .and_then(|a| a.attribute("xyz")),
        );
        let child = child_of("child");
        names.insert(j.attribute("name").unwrap().to_string(), child.clone());
        joints.insert(
            child,
            Joint {
                kind: j.attribute("type").unwrap().to_string(),
                parent: child_of("parent"),
                origin: Isometry3::from_parts(
                    Translation3::new(xyz[0], xyz[1], xyz[2]),
                    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
                ),
                axis: Vector3::from(axis),
            },
        );
    }
    (joints, names)
}

/// World pose of `link` with the given revolute joint values, in metres.
fn pose(
    joints: &HashMap<String, Joint>,
    values: &HashMap<String, f64>,
    link: &str,
) -> Isometry3<f64> {
    let mut chain = Vec::new();
    let mut cur = link.to_string();
    while let Some(j) = joints.get(&cur) {
        chain.push((cur.clone(), j));
        cur = j.parent.clone();
    }
    assert_eq!(cur, "world", "the tree is rooted at `world`");
    let mut t = Isometry3::identity();
    for (child, j) in chain.iter().rev() {
        t *= j.origin;
        if j.kind == "revolute" {
            let q = values.get(child).copied().unwrap_or(0.0);
            t *= UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(j.axis), q);
        }
    }
    t
}

fn check(arm: &DeformableArm, theta: Vector4<f64>) {
    let text = to_urdf(arm);
    let (joints, names) = parse(&text);
    let mut values = HashMap::new();
    for i in 0..4 {
        let child = &names[&format!("joint{}", i + 1)];
        assert_eq!(joints[child].kind, "revolute");
        values.insert(child.clone(), theta[i]);
    }
    let ee = pose(&joints, &values, "end_effector").translation.vector * 1000.0;
    let fk = arm.points_at(&theta).end_effector;
    assert!((ee - fk).norm() < 1e-5, "urdf {ee:?} vs fk {fk:?}");
}

#[test]
fn urdf_has_the_named_structure() {
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let text = to_urdf(&arm);
    let (joints, names) = parse(&text);
    for i in 1..=4 {
        assert!(names.contains_key(&format!("joint{i}")));
    }
    assert!(joints.contains_key("end_effector"));
    let spheres = joints.values().filter(|j| j.kind == "fixed").count();
    assert_eq!(
        spheres,
        15 + 2,
        "15 sphere joints, the base mount and the tool"
    );
    assert!(text.contains("<sphere radius=\"0.025000000\"/>"));
}

#[test]
fn urdf_end_effector_matches_fk_at_the_initial_joints() {
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    check(&arm, arm.joints());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn urdf_end_effector_matches_fk_anywhere(
        t in prop::array::uniform4(-3.0f64..3.0),
        beta in -0.25f64..0.25,
        alpha in -1.5f64..1.5,
    ) {
        let mut arm = DeformableArm::new(ArmConfig::default()).unwrap();
        arm.bend_link(LinkId::Link1, vec![SphereAngles::new(alpha, beta, 0.1); 10]).unwrap();
        let theta = Vector4::new(t[0], t[1], t[2].clamp(-2.6, 2.6), t[3]);
        check(&arm, theta);
    }
}
