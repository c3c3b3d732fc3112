//! The arm as a URDF document (metres, radians) that standard URDF tools
//! load: root link `world`, the base placed by T0 (eq. 22), revolute joints
//! `joint1` … `joint4` with their limits, every sphere a fixed joint with
//! its sphere geometry, and the tool point as the link `end_effector`.
//!
//! The links are in their current shapes (the initial ones for a new arm),
//! since a URDF cannot describe a deformable link: after a bend, export again.

use crate::arm::{DeformableArm, LinkId};
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use std::fmt::Write;

fn origin(iso: &Isometry3<f64>) -> String {
    let t = iso.translation.vector / 1000.0;
    let (r, p, y) = rpy(&iso.rotation.to_rotation_matrix());
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        t.x, t.y, t.z, r, p, y
    )
}

/// URDF's roll-pitch-yaw (`R = Rz(y) Ry(p) Rx(r)`), computed with `atan2`
/// only so that it keeps full precision at pitch = ±90 degrees, where the
/// base frame of eq. 22 sits.
fn rpy(rot: &Rotation3<f64>) -> (f64, f64, f64) {
    let m = rot.matrix();
    let c = m[(0, 0)].hypot(m[(1, 0)]);
    let pitch = (-m[(2, 0)]).atan2(c);
    if c > 1e-12 {
        (
            m[(2, 1)].atan2(m[(2, 2)]),
            pitch,
            m[(1, 0)].atan2(m[(0, 0)]),
        )
    } else if pitch > 0.0 {
        (m[(0, 1)].atan2(m[(1, 1)]), pitch, 0.0)
    } else {
        ((-m[(0, 1)]).atan2(m[(1, 1)]), pitch, 0.0)
    }
}

fn fixed(out: &mut String, name: &str, parent: &str, child: &str, iso: &Isometry3<f64>) {
    let _ = writeln!(
        out,
        "  <joint name=\"{name}\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    {}\n  </joint>",
        origin(iso)
    );
}

fn revolute(
    out: &mut String,
    i: usize,
    parent: &str,
    child: &str,
    axis: [f64; 3],
    lo: f64,
    hi: f64,
) {
    let _ = writeln!(
        out,
        "  <joint name=\"joint{i}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"{} {} {}\"/>\n    <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"10\" velocity=\"1\"/>\n  </joint>",
        axis[0], axis[1], axis[2]
    );
}

fn plain_link(out: &mut String, name: &str) {
    let _ = writeln!(out, "  <link name=\"{name}\"/>");
}

fn sphere_link(out: &mut String, name: &str, radius_m: f64, mass_kg: f64) {
    let i = 0.4 * mass_kg * radius_m * radius_m;
    let _ = writeln!(
        out,
        "  <link name=\"{name}\">\n    <visual><geometry><sphere radius=\"{radius_m:.9}\"/></geometry></visual>\n    <collision><geometry><sphere radius=\"{radius_m:.9}\"/></geometry></collision>\n    <inertial><mass value=\"{mass_kg}\"/><inertia ixx=\"{i:.3e}\" ixy=\"0\" ixz=\"0\" iyy=\"{i:.3e}\" iyz=\"0\" izz=\"{i:.3e}\"/></inertial>\n  </link>"
    );
}

/// The URDF document of `arm` in its current link shapes.
pub fn to_urdf(arm: &DeformableArm) -> String {
    let cfg = arm.config();
    let radius_m = cfg.sphere_radius_mm / 1000.0;
    let mass = cfg.friction.sphere_mass_kg;
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n<robot name=\"hybrid_robot_deformable_arm\">\n");
    plain_link(&mut out, "world");
    plain_link(&mut out, "base");
    let m = cfg.base_matrix();
    let rot = Rotation3::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned());
    let base = Isometry3::from_parts(
        Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]).into(),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    fixed(&mut out, "base_mount", "world", "base", &base);
    // Joints 1 and 2 at the shoulder: rotx then roty (src/arm).
    plain_link(&mut out, "shoulder_yaw");
    revolute(
        &mut out,
        1,
        "base",
        "shoulder_yaw",
        [1.0, 0.0, 0.0],
        cfg.theta_min[0],
        cfg.theta_max[0],
    );
    plain_link(&mut out, "link1_c0");
    revolute(
        &mut out,
        2,
        "shoulder_yaw",
        "link1_c0",
        [0.0, 1.0, 0.0],
        cfg.theta_min[1],
        cfg.theta_max[1],
    );
    let mut parent = "link1_c0".to_string();
    for (link, tag) in [(LinkId::Link1, "link1"), (LinkId::Link2, "link2")] {
        let frames = arm.link(link).frames();
        for k in 1..frames.len() {
            let rel = frames[k - 1].inverse() * frames[k];
            let child = format!("{tag}_sphere{k}");
            sphere_link(&mut out, &child, radius_m, mass);
            fixed(
                &mut out,
                &format!("{tag}_sphere{k}_fix"),
                &parent,
                &child,
                &rel,
            );
            parent = child;
        }
        if link == LinkId::Link1 {
            plain_link(&mut out, "link2_c0");
            revolute(
                &mut out,
                3,
                &parent,
                "link2_c0",
                [0.0, 1.0, 0.0],
                cfg.theta_min[2],
                cfg.theta_max[2],
            );
            parent = "link2_c0".to_string();
        }
    }
    plain_link(&mut out, "wrist");
    revolute(
        &mut out,
        4,
        &parent,
        "wrist",
        [0.0, 0.0, 1.0],
        cfg.theta_min[3],
        cfg.theta_max[3],
    );
    plain_link(&mut out, "end_effector");
    let tool = Isometry3::translation(
        cfg.tool_offset_mm[0],
        cfg.tool_offset_mm[1],
        cfg.tool_offset_mm[2],
    );
    fixed(&mut out, "tool", "wrist", "end_effector", &tool);
    out.push_str("</robot>\n");
    out
}
