//! The 4-DOF deformable arm of section IV: forward kinematics with cached
//! link transforms, actuation with clamping, bending, and the friction lock.

use nalgebra::{
    Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3, Vector4,
};
use serde::{Deserialize, Serialize};

use super::config::validate_shape;
use super::friction::{Loads, MassModel};
use super::{ArmConfig, ArmError, LinkId, SphereAngles, SphereChain};

/// The points the camera sees (Assumption 3-4), world frame, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmPoints {
    /// The base origin (joints 1 and 2).
    pub r0: Vector3<f64>,
    /// Joint 3, the elbow (far end of link 1).
    pub r3: Vector3<f64>,
    /// Joint 4, the wrist (far end of link 2).
    pub r4: Vector3<f64>,
    /// The tool point.
    pub end_effector: Vector3<f64>,
}

impl ArmPoints {
    /// `L1 = |r3 - r0|`.
    pub fn l1(&self) -> f64 {
        (self.r3 - self.r0).norm()
    }

    /// `L2 = |r4 - r3|`.
    pub fn l2(&self) -> f64 {
        (self.r4 - self.r3).norm()
    }
}

/// What a joint command did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Actuation {
    /// The joint values now held, rad.
    pub applied: Vector4<f64>,
    /// `clamped[k]`: the command for joint `k` was beyond its limit and was
    /// clamped to it (the controller's Q2, eq. 7, reads this).
    pub clamped: [bool; 4],
    /// `ignored[k]`: the command for joint `k` was NaN, so the joint held
    /// its previous value.
    pub ignored: [bool; 4],
    /// The friction lock gave way: a sphere slipped under gravity and the
    /// links changed shape.
    pub sagged: bool,
}

/// What a bending operation did: the reset `r(q3, q1, x) = x'` of the
/// paper, at the current joint values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BendReport {
    /// The link that was bent.
    pub link: LinkId,
    /// Its effective length before, mm.
    pub l_before_mm: f64,
    /// Its effective length after, mm.
    pub l_after_mm: f64,
    /// End effector before, world mm.
    pub end_effector_before: Vector3<f64>,
    /// End effector after, world mm.
    pub end_effector_after: Vector3<f64>,
    /// The requested shape could not hold under gravity and sagged (only
    /// possible with a payload, or a non-default friction); the `after`
    /// values are those of the sagged arm.
    pub sagged: bool,
}

/// Every frame of the arm at some joint values, world frame, mm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmFrames {
    /// Frames `C_0 .. C_N` of link 1; `C_0` is the shoulder after joints 1
    /// and 2, `C_k` sits at the centre of sphere `k`, `C_N` is the elbow.
    pub link1: Vec<Isometry3<f64>>,
    /// Frames `C_0 .. C_N` of link 2; `C_0` is the elbow after joint 3.
    pub link2: Vec<Isometry3<f64>>,
    /// The frame after joint 4, in which the tool offset is given.
    pub wrist: Isometry3<f64>,
    /// The tool point.
    pub end_effector: Vector3<f64>,
}

impl ArmFrames {
    /// The frames of one link.
    pub fn link(&self, id: LinkId) -> &[Isometry3<f64>] {
        match id {
            LinkId::Link1 => &self.link1,
            LinkId::Link2 => &self.link2,
        }
    }

    /// The camera points.
    pub fn points(&self) -> ArmPoints {
        let origin =
            |f: Option<&Isometry3<f64>>| f.map_or(Vector3::zeros(), |f| f.translation.vector);
        ArmPoints {
            r0: origin(self.link1.first()),
            r3: origin(self.link1.last()),
            r4: origin(self.link2.last()),
            end_effector: self.end_effector,
        }
    }

    /// The world centres of every sphere, link 1 then link 2.
    pub fn sphere_centres(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        let l1 = self.link1.iter().skip(1);
        let l2 = self.link2.iter().skip(1);
        l1.chain(l2).map(|f| f.translation.vector)
    }
}

/// The gravity torque on every sphere, world frame, N m (SI, unlike the
/// geometry).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GravityTorques {
    /// Spheres of link 1, proximal first.
    pub link1: Vec<Vector3<f64>>,
    /// Spheres of link 2, proximal first.
    pub link2: Vec<Vector3<f64>>,
}

impl GravityTorques {
    /// The largest torque magnitude on any sphere, N m.
    pub fn max_norm(&self) -> f64 {
        self.link1
            .iter()
            .chain(&self.link2)
            .map(|t| t.norm())
            .fold(0.0, f64::max)
    }
}

/// The arm at a glance (what `info --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmDescription {
    /// The base origin, world mm.
    pub r0: Vector3<f64>,
    /// The end effector at the current joints, world mm.
    pub end_effector: Vector3<f64>,
    /// Current joint values, rad.
    pub joints: [f64; 4],
    /// `L1`, mm.
    pub l1_mm: f64,
    /// `L2`, mm.
    pub l2_mm: f64,
    /// `L_max1 = 2 r N1`, mm.
    pub l_max1_mm: f64,
    /// `L_max2 = 2 r N2`, mm.
    pub l_max2_mm: f64,
    /// Tool point in the frame after joint 4, mm.
    pub tool_offset_mm: [f64; 3],
    /// Sphere radius, mm.
    pub sphere_radius_mm: f64,
    /// Spheres per link.
    pub spheres: [usize; 2],
    /// Lower joint limits, rad.
    pub theta_min: [f64; 4],
    /// Upper joint limits, rad.
    pub theta_max: [f64; 4],
    /// Initial joint values, rad.
    pub theta_initial: [f64; 4],
    /// The axis of each joint, in words.
    pub joint_axes: [&'static str; 4],
    /// Payload now held, kg.
    pub payload_kg: f64,
}

/// The joint axes, in words (see the module docs).
pub const JOINT_AXES: [&str; 4] = [
    "base x (vertical: yaw)",
    "y after joint 1 (shoulder pitch)",
    "y of link 1's end frame (elbow pitch)",
    "z of link 2's end frame (wrist roll)",
];

fn rotx(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn roty(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// `rotx(t) v` without building the matrix.
fn rotx_v(t: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = t.sin_cos();
    Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z)
}

/// `roty(t) v`.
fn roty_v(t: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = t.sin_cos();
    Vector3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// `rotz(t) v`.
fn rotz_v(t: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = t.sin_cos();
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// The constant parts of the kinematic chain, rebuilt when a link changes
/// shape. Fixed-size types only: evaluating it does not allocate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Kinematics {
    r0: Vector3<f64>,
    base: Matrix3<f64>,
    chord1: Vector3<f64>,
    rot1: Matrix3<f64>,
    chord2: Vector3<f64>,
    rot2: Matrix3<f64>,
    tool: Vector3<f64>,
}

impl Kinematics {
    fn new(config: &ArmConfig, link1: &SphereChain, link2: &SphereChain) -> Self {
        let b = &config.base;
        let t = config.tool_offset_mm;
        Kinematics {
            r0: Vector3::new(b[0][3], b[1][3], b[2][3]),
            base: Matrix3::from_fn(|i, j| b[i][j]),
            chord1: link1.chord(),
            rot1: link1.transform().rotation.to_rotation_matrix().into_inner(),
            chord2: link2.chord(),
            rot2: link2.transform().rotation.to_rotation_matrix().into_inner(),
            tool: Vector3::new(t[0], t[1], t[2]),
        }
    }

    /// World rotation of link 1's `C_0`: `R0 rotx(theta1) roty(theta2)`.
    fn shoulder(&self, theta: &Vector4<f64>) -> Matrix3<f64> {
        self.base * rotx(theta[0]) * roty(theta[1])
    }

    /// World rotation of link 2's `C_0`, given the shoulder rotation.
    fn elbow(&self, shoulder: &Matrix3<f64>, theta: &Vector4<f64>) -> Matrix3<f64> {
        shoulder * self.rot1 * roty(theta[2])
    }

    /// Evaluated from the tool inwards with matrix-vector products only.
    fn end_effector(&self, theta: &Vector4<f64>) -> Vector3<f64> {
        let v = self.chord2 + self.rot2 * rotz_v(theta[3], &self.tool);
        let v = self.chord1 + self.rot1 * roty_v(theta[2], &v);
        self.r0 + self.base * rotx_v(theta[0], &roty_v(theta[1], &v))
    }

    fn points(&self, theta: &Vector4<f64>) -> ArmPoints {
        let s = self.shoulder(theta);
        let e = self.elbow(&s, theta);
        let r3 = self.r0 + s * self.chord1;
        let r4 = r3 + e * self.chord2;
        let end_effector = r4 + e * (self.rot2 * rotz_v(theta[3], &self.tool));
        ArmPoints {
            r0: self.r0,
            r3,
            r4,
            end_effector,
        }
    }
}

fn isometry(translation: Vector3<f64>, rotation: &Matrix3<f64>) -> Isometry3<f64> {
    let rot = Rotation3::from_matrix_unchecked(*rotation);
    Isometry3::from_parts(
        Translation3::from(translation),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// The simulated deformable manipulator.
///
/// Shapes change only at bending operations and sags, which rebuild the
/// cached link transforms; joint-space evaluation
/// ([`DeformableArm::end_effector_at`]) then costs four sine/cosine pairs
/// and a few 3x3 products.
#[derive(Debug, Clone)]
pub struct DeformableArm {
    config: ArmConfig,
    link1: SphereChain,
    link2: SphereChain,
    joints: Vector4<f64>,
    payload_kg: f64,
    kin: Kinematics,
    torque_bound_nm: f64,
}

/// Step for walking a slipping sphere towards its stop, rad.
const SAG_STEP: f64 = 0.005;
/// Bisection rounds for the angle limit of a slipping sphere.
const SAG_BISECT: usize = 40;

impl DeformableArm {
    /// The arm of `config` at `theta_initial`, links in their initial
    /// shapes, after the friction check (a payload in `config` may make it
    /// sag at once).
    pub fn new(config: ArmConfig) -> Result<Self, ArmError> {
        config.validate()?;
        let r = config.sphere_radius_mm;
        let link1 = SphereChain::new(r, config.link1.initial_angles());
        let link2 = SphereChain::new(r, config.link2.initial_angles());
        let kin = Kinematics::new(&config, &link1, &link2);
        let theta = config.theta_initial;
        let mut arm = DeformableArm {
            payload_kg: config.friction.payload_kg,
            joints: Vector4::new(theta[0], theta[1], theta[2], theta[3]),
            config,
            link1,
            link2,
            kin,
            torque_bound_nm: 0.0,
        };
        arm.update_torque_bound();
        arm.settle();
        Ok(arm)
    }

    /// The configuration the arm was built from (shapes and payload as at
    /// construction; see [`DeformableArm::link`] and
    /// [`DeformableArm::payload_kg`] for the current ones).
    pub fn config(&self) -> &ArmConfig {
        &self.config
    }

    /// The joint values now held, rad.
    pub fn joints(&self) -> Vector4<f64> {
        self.joints
    }

    /// One link, in its current shape.
    pub fn link(&self, id: LinkId) -> &SphereChain {
        match id {
            LinkId::Link1 => &self.link1,
            LinkId::Link2 => &self.link2,
        }
    }

    /// `L1 = |r3 - r0|`, mm (the chord of link 1: joints 1 and 2 sit at r0).
    pub fn l1(&self) -> f64 {
        self.link1.effective_length()
    }

    /// `L2 = |r4 - r3|`, mm.
    pub fn l2(&self) -> f64 {
        self.link2.effective_length()
    }

    /// `L_max1 = 2 r N1`, mm (Assumption 3).
    pub fn l_max1(&self) -> f64 {
        self.link1.max_length()
    }

    /// `L_max2 = 2 r N2`, mm.
    pub fn l_max2(&self) -> f64 {
        self.link2.max_length()
    }

    /// The payload now held at the end effector, kg.
    pub fn payload_kg(&self) -> f64 {
        self.payload_kg
    }

    /// The camera points at the current joints.
    pub fn points(&self) -> ArmPoints {
        self.kin.points(&self.joints)
    }

    /// The camera points at `theta` (not clamped), current shapes.
    pub fn points_at(&self, theta: &Vector4<f64>) -> ArmPoints {
        self.kin.points(theta)
    }

    /// The end effector at `theta` (not clamped), current shapes: the
    /// controller's hot path (cached link transforms, no allocation).
    pub fn end_effector_at(&self, theta: &Vector4<f64>) -> Vector3<f64> {
        self.kin.end_effector(theta)
    }

    /// World pose of link 1's `C_0` at `theta` (the shoulder after joints
    /// 1 and 2): `r3 = r0 + R chord1`.
    pub fn link_frame_at_shoulder(&self, theta: &Vector4<f64>) -> Isometry3<f64> {
        isometry(self.kin.r0, &self.kin.shoulder(theta))
    }

    /// World pose of link 2's `C_0` at `theta` (the elbow after joint 3):
    /// `r4 = r3 + R chord2`.
    pub fn link_frame_at_elbow(&self, theta: &Vector4<f64>) -> Isometry3<f64> {
        let s = self.kin.shoulder(theta);
        let r3 = self.kin.r0 + s * self.kin.chord1;
        isometry(r3, &self.kin.elbow(&s, theta))
    }

    /// Every frame at `theta`, composed sphere by sphere (the full forward
    /// kinematics; allocates).
    pub fn frames_at(&self, theta: &Vector4<f64>) -> ArmFrames {
        let shoulder = self.link_frame_at_shoulder(theta);
        let link1: Vec<Isometry3<f64>> = self
            .link1
            .frames()
            .into_iter()
            .map(|f| shoulder * f)
            .collect();
        let end1 = link1.last().copied().unwrap_or(shoulder);
        let joint3 = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta[2]);
        let elbow = end1 * Isometry3::from_parts(Translation3::identity(), joint3);
        let link2: Vec<Isometry3<f64>> =
            self.link2.frames().into_iter().map(|f| elbow * f).collect();
        let end2 = link2.last().copied().unwrap_or(elbow);
        let joint4 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta[3]);
        let wrist = end2 * Isometry3::from_parts(Translation3::identity(), joint4);
        let end_effector = wrist.transform_point(&self.kin.tool.into()).coords;
        ArmFrames {
            link1,
            link2,
            wrist,
            end_effector,
        }
    }

    /// The arm at a glance, at the current joints.
    pub fn describe(&self) -> ArmDescription {
        let p = self.points();
        ArmDescription {
            r0: p.r0,
            end_effector: p.end_effector,
            joints: self.joints.into(),
            l1_mm: self.l1(),
            l2_mm: self.l2(),
            l_max1_mm: self.l_max1(),
            l_max2_mm: self.l_max2(),
            tool_offset_mm: self.config.tool_offset_mm,
            sphere_radius_mm: self.config.sphere_radius_mm,
            spheres: [self.link1.num_spheres(), self.link2.num_spheres()],
            theta_min: self.config.theta_min,
            theta_max: self.config.theta_max,
            theta_initial: self.config.theta_initial,
            joint_axes: JOINT_AXES,
            payload_kg: self.payload_kg,
        }
    }

    /// Drives the joints to `theta`.
    ///
    /// 1. Each value beyond its limit is clamped to the limit and reported
    ///    in `clamped`; a NaN value leaves that joint where it was
    ///    (`ignored`).
    /// 2. The friction lock is checked at the new joint values (the motion
    ///    is quasi-static, so only the final pose matters). The rule, for
    ///    Assumptions 1-2 and Properties 1-2: let `tau_i` be the gravity
    ///    torque of everything distal to sphere `i` (later spheres, link 2,
    ///    the payload) about the sphere's centre. While some sphere has
    ///    `|tau_i| > tau_s,max = f_s,max r`, the one with the largest torque
    ///    slips: it turns purely (its centre fixed), carrying the distal
    ///    chain rigidly, about the torque direction, against the dynamic
    ///    friction `tau_d = f_d r`, until its torque has fallen to `tau_d`
    ///    (then static friction holds it again, as `tau_d < tau_s,max`) or
    ///    one of its angles reaches a limit (the limit then carries the
    ///    excess and that sphere is left alone until another one moves).
    ///    This is repeated, at most `20 (N1 + N2)` times.
    ///
    /// The check is skipped when the torque bound (distal mass times chain
    /// length, computed at construction, bending and payload changes) is at
    /// or below `tau_s,max`: then no pose can slip.
    pub fn command(&mut self, theta: Vector4<f64>) -> Actuation {
        let mut clamped = [false; 4];
        let mut ignored = [false; 4];
        for k in 0..4 {
            let (lo, hi) = (self.config.theta_min[k], self.config.theta_max[k]);
            let t = theta[k];
            if t.is_nan() {
                ignored[k] = true;
            } else {
                clamped[k] = t < lo || t > hi;
                self.joints[k] = t.clamp(lo, hi);
            }
        }
        let sagged = self.settle();
        Actuation {
            applied: self.joints,
            clamped,
            ignored,
            sagged,
        }
    }

    /// A bending operation: sets link `id` to `angles` (one triple per
    /// sphere, within the angle limits) at the current joints, and reports
    /// the jump of the end effector. Then the friction check runs, as after
    /// a command.
    pub fn bend_link(
        &mut self,
        id: LinkId,
        angles: Vec<SphereAngles>,
    ) -> Result<BendReport, ArmError> {
        let lc = self.config.link(id);
        validate_shape(id, lc.spheres, &lc.limits, &angles, "bend")?;
        let l_before_mm = self.link(id).effective_length();
        let end_effector_before = self.end_effector_at(&self.joints);
        self.set_shape(id, angles);
        let sagged = self.settle();
        Ok(BendReport {
            link: id,
            l_before_mm,
            l_after_mm: self.link(id).effective_length(),
            end_effector_before,
            end_effector_after: self.end_effector_at(&self.joints),
            sagged,
        })
    }

    /// Hangs `kg` at the end effector (0 removes it). The friction check
    /// runs at once: a heavy enough payload makes a link sag here, with no
    /// joint moving (see [`DeformableArm::command`] for the rule).
    pub fn set_payload(&mut self, kg: f64) -> Result<(), ArmError> {
        if !kg.is_finite() {
            return Err(ArmError::NonFinite {
                field: "payload_kg".into(),
                value: kg,
            });
        }
        if kg < 0.0 {
            return Err(ArmError::Negative {
                field: "payload_kg".into(),
                value: kg,
            });
        }
        self.payload_kg = kg;
        self.update_torque_bound();
        self.settle();
        Ok(())
    }

    /// The gravity torque on every sphere at `theta`, current shapes and
    /// payload, N m (always computed in full, whatever the bound says).
    pub fn gravity_torques_at(&self, theta: &Vector4<f64>) -> GravityTorques {
        let loads = self.loads_at(theta);
        GravityTorques {
            link1: loads.link1.iter().map(|l| l.torque).collect(),
            link2: loads.link2.iter().map(|l| l.torque).collect(),
        }
    }

    /// `tau_s,max = f_s,max r`, N m.
    pub fn static_torque_limit_nm(&self) -> f64 {
        self.config.friction.static_friction_n * self.config.sphere_radius_mm * 1e-3
    }

    /// `tau_d = f_d r`, N m.
    pub fn dynamic_torque_nm(&self) -> f64 {
        self.config.friction.dynamic_friction_n * self.config.sphere_radius_mm * 1e-3
    }

    /// An upper bound on the gravity torque any sphere can feel at any joint
    /// values and link shapes with the current payload, N m.
    pub fn gravity_torque_bound_nm(&self) -> f64 {
        self.torque_bound_nm
    }

    /// `false` when the bound proves that no pose can slip, so commands skip
    /// the friction check.
    pub fn may_sag(&self) -> bool {
        self.torque_bound_nm > self.static_torque_limit_nm()
    }

    fn mass_model(&self) -> MassModel {
        MassModel {
            sphere_mass_kg: self.config.friction.sphere_mass_kg,
            payload_kg: self.payload_kg,
            gravity_m_s2: self.config.friction.gravity_m_s2,
        }
    }

    fn loads_at(&self, theta: &Vector4<f64>) -> Loads {
        self.mass_model().loads(&self.frames_at(theta))
    }

    fn update_torque_bound(&mut self) {
        self.torque_bound_nm = self.mass_model().torque_bound(
            self.link1.num_spheres(),
            self.link2.num_spheres(),
            self.config.sphere_radius_mm,
            self.kin.tool.norm(),
        );
    }

    fn set_shape(&mut self, id: LinkId, angles: Vec<SphereAngles>) {
        match id {
            LinkId::Link1 => self.link1.set_angles(angles),
            LinkId::Link2 => self.link2.set_angles(angles),
        }
        self.kin = Kinematics::new(&self.config, &self.link1, &self.link2);
    }

    /// The friction rule of [`DeformableArm::command`]; `true` if anything
    /// moved.
    fn settle(&mut self) -> bool {
        if !self.may_sag() {
            return false;
        }
        let tau_s = self.static_torque_limit_nm();
        let tau_d = self.dynamic_torque_nm();
        let model = self.mass_model();
        let max_events = 20 * (self.link1.num_spheres() + self.link2.num_spheres());
        let mut blocked: Vec<(LinkId, usize)> = Vec::new();
        let mut sagged = false;
        for _ in 0..max_events {
            let frames = self.frames_at(&self.joints);
            let loads = model.loads(&frames);
            let worst = LinkId::ALL
                .iter()
                .flat_map(|&id| {
                    let ls = match id {
                        LinkId::Link1 => &loads.link1,
                        LinkId::Link2 => &loads.link2,
                    };
                    ls.iter().enumerate().map(move |(k, l)| (id, k, *l))
                })
                .filter(|(id, k, l)| l.torque.norm() > tau_s && !blocked.contains(&(*id, *k)))
                .max_by(|a, b| a.2.torque.norm().total_cmp(&b.2.torque.norm()));
            let Some((id, k, load)) = worst else { break };
            let Some(parent) = frames.link(id).get(k) else {
                break;
            };
            // The axis in the sphere's parent frame C_(k-1).
            let axis = parent.rotation.inverse() * load.torque.normalize();
            let target = model.sag_angle(&load.moment, tau_d);
            let moved = self.turn_sphere(id, k, &Unit::new_normalize(axis), target);
            if moved > 1e-12 {
                sagged = true;
                blocked.clear();
            } else {
                blocked.push((id, k));
            }
        }
        sagged
    }

    /// Turns sphere `k` of link `id` by up to `target` rad about `axis`
    /// (its parent frame), stopping at the first angle limit; returns the
    /// angle turned.
    fn turn_sphere(&mut self, id: LinkId, k: usize, axis: &Unit<Vector3<f64>>, target: f64) -> f64 {
        let limits = self.config.link(id).limits;
        let mut angles = self.link(id).angles().to_vec();
        let Some(&start) = angles.get(k) else {
            return 0.0;
        };
        let base = start.rotation();
        let at = |delta: f64, near: &SphereAngles| {
            SphereAngles::from_rotation_near(
                &(Rotation3::from_axis_angle(axis, delta) * base),
                near,
            )
        };
        let steps = (target / SAG_STEP).ceil().max(1.0) as usize;
        let mut done = 0.0;
        let mut current = start;
        for s in 1..=steps {
            let delta = (s as f64 * SAG_STEP).min(target);
            let next = at(delta, &current);
            if limits.admits(&next) {
                done = delta;
                current = next;
                continue;
            }
            // The limit lies in (done, delta): bisect for it.
            let (mut lo, mut hi) = (done, delta);
            for _ in 0..SAG_BISECT {
                let mid = 0.5 * (lo + hi);
                let a = at(mid, &current);
                if limits.admits(&a) {
                    lo = mid;
                    current = a;
                } else {
                    hi = mid;
                }
            }
            done = lo;
            break;
        }
        if done > 0.0 {
            angles[k] = current;
            self.set_shape(id, angles);
        }
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    fn arm() -> DeformableArm {
        DeformableArm::new(ArmConfig::default()).unwrap()
    }

    #[test]
    fn hot_path_agrees_with_points_and_frames() {
        let a = arm();
        let theta = Vector4::new(0.3, -0.7, 1.1, 2.0);
        let p = a.points_at(&theta);
        let f = a.frames_at(&theta).points();
        assert_relative_eq!(a.end_effector_at(&theta), p.end_effector, epsilon = 1e-9);
        assert_relative_eq!(p.end_effector, f.end_effector, epsilon = 1e-9);
        assert_relative_eq!(p.r3, f.r3, epsilon = 1e-9);
        assert_relative_eq!(p.r4, f.r4, epsilon = 1e-9);
        assert_relative_eq!(p.r0, f.r0, epsilon = 1e-12);
    }

    #[test]
    fn shoulder_frame_maps_chord1_to_r3() {
        let a = arm();
        let theta = Vector4::new(-1.0, 0.4, 0.2, 0.0);
        let s = a.link_frame_at_shoulder(&theta);
        let r3 = s
            .transform_point(&a.link(LinkId::Link1).chord().into())
            .coords;
        assert_relative_eq!(r3, a.points_at(&theta).r3, epsilon = 1e-9);
        let e = a.link_frame_at_elbow(&theta);
        let r4 = e
            .transform_point(&a.link(LinkId::Link2).chord().into())
            .coords;
        assert_relative_eq!(r4, a.points_at(&theta).r4, epsilon = 1e-9);
    }

    #[test]
    fn commands_are_clamped_and_nan_is_ignored() {
        let mut a = arm();
        let before = a.joints();
        let act = a.command(Vector4::new(4.0, f64::NAN, -3.0, f64::INFINITY));
        assert_eq!(act.clamped, [true, false, true, true]);
        assert_eq!(act.ignored, [false, true, false, false]);
        let c = a.config();
        assert_eq!(act.applied[0], c.theta_max[0]);
        assert_eq!(act.applied[1], before[1]);
        assert_eq!(act.applied[2], c.theta_min[2]);
        assert_eq!(act.applied[3], c.theta_max[3]);
        assert!(!act.sagged);
    }

    #[test]
    fn bend_rejects_bad_shapes_and_reports_the_jump() {
        let mut a = arm();
        let err = a.bend_link(LinkId::Link2, vec![SphereAngles::default(); 4]);
        assert!(matches!(err, Err(ArmError::ShapeCount { .. })));
        let mut bad = vec![SphereAngles::default(); 10];
        bad[3].beta = FRAC_PI_2;
        assert!(matches!(
            a.bend_link(LinkId::Link1, bad),
            Err(ArmError::AngleOutsideLimits { sphere: 3, .. })
        ));
        let ee = a.points().end_effector;
        let shape = vec![SphereAngles::new(0.0, 0.2, 0.0); 10];
        let rep = a.bend_link(LinkId::Link1, shape).unwrap();
        // Two evaluations of one point (points() and end_effector_at()) that
        // differ in the last bits.
        assert_relative_eq!(rep.end_effector_before, ee, epsilon = 1e-9);
        assert_relative_eq!(
            rep.end_effector_after,
            a.points().end_effector,
            epsilon = 1e-9
        );
        assert!(rep.l_after_mm < rep.l_before_mm);
        assert_relative_eq!(rep.l_after_mm, a.l1());
        assert!(!rep.sagged);
    }

    #[test]
    fn payload_is_validated() {
        let mut a = arm();
        assert!(a.set_payload(-1.0).is_err());
        assert!(a.set_payload(f64::NAN).is_err());
        assert!(a.set_payload(0.0).is_ok());
    }

    #[test]
    fn the_arm_is_clone_debug_send() {
        fn check<T: Clone + std::fmt::Debug + Send + Sync>() {}
        check::<DeformableArm>();
        check::<crate::arm::Camera>();
    }

    #[test]
    fn the_default_arm_never_needs_the_friction_check() {
        let a = arm();
        assert!(!a.may_sag(), "bound {} N m", a.gravity_torque_bound_nm());
    }
}
