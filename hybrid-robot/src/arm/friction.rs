//! The quasi-static friction lock (Assumptions 1-2, Properties 1-2).
//!
//! Units: the geometry is in mm, everything here is SI: positions are turned
//! into metres, masses are kg, torques N m.
//!
//! The load on sphere `i` is the gravity torque, about the sphere's centre
//! (its ball joint: Assumption 2 makes it turn about that point), of
//! everything distal to it: the later spheres of its link, the whole of
//! link 2 for a sphere of link 1, and the payload at the end effector. The
//! sphere's own weight acts at its centre and has no moment there.

use nalgebra::Vector3;

use super::ArmFrames;

/// Millimetres to metres.
const MM: f64 = 1e-3;

/// The gravity load of one sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SphereLoad {
    /// `tau = m_moment x g`, N m, world frame.
    pub torque: Vector3<f64>,
    /// First moment of the distal masses about the sphere centre,
    /// `sum m_j (p_j - c_i)`, kg m, world frame.
    pub moment: Vector3<f64>,
}

/// The loads of every sphere of both links, proximal first.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Loads {
    pub link1: Vec<SphereLoad>,
    pub link2: Vec<SphereLoad>,
}

/// Masses and gravity of the arm, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MassModel {
    pub sphere_mass_kg: f64,
    pub payload_kg: f64,
    pub gravity_m_s2: f64,
}

impl MassModel {
    fn gravity(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -self.gravity_m_s2)
    }

    /// The loads at the pose `frames`. One pass from the end effector back
    /// to the shoulder, carrying the distal mass `M` and first moment `S`:
    /// the torque about `c_i` is `(S - M c_i) x g`.
    pub fn loads(&self, frames: &ArmFrames) -> Loads {
        let g = self.gravity();
        let m = self.sphere_mass_kg;
        let mut mass = self.payload_kg;
        let mut first = frames.end_effector * MM * self.payload_kg;
        let mut pass = |link: &[nalgebra::Isometry3<f64>]| {
            // Sphere k (1-based) is the origin of frame C_k = link[k].
            let mut out: Vec<SphereLoad> = link
                .iter()
                .skip(1)
                .rev()
                .map(|f| {
                    let c = f.translation.vector * MM;
                    let moment = first - c * mass;
                    mass += m;
                    first += c * m;
                    SphereLoad {
                        torque: moment.cross(&g),
                        moment,
                    }
                })
                .collect();
            out.reverse();
            out
        };
        let link2 = pass(&frames.link2);
        let link1 = pass(&frames.link1);
        Loads { link1, link2 }
    }

    /// An upper bound on the torque any sphere can feel at any joint values
    /// and any link shape: `g * sum_j m_j * l_j`, with `l_j` the length of
    /// the chain from the sphere centre to mass `j` (never shorter than the
    /// straight distance). The first sphere of link 1 carries the most.
    pub fn torque_bound(&self, n1: usize, n2: usize, radius_mm: f64, tool_mm: f64) -> f64 {
        let step = 2.0 * radius_mm * MM;
        let tool = tool_mm * MM;
        let m = self.sphere_mass_kg;
        let p = self.payload_kg;
        // Chain length from sphere i of link 1 to sphere j of link 1 is
        // step (j - i); to sphere k of link 2 step (n1 - i + k); to the tool
        // point step (n1 - i + n2) + tool.
        let link1 = (1..=n1).map(|i| {
            let own: f64 = ((i + 1)..=n1).map(|j| m * step * (j - i) as f64).sum();
            let next: f64 = (1..=n2).map(|k| m * step * (n1 - i + k) as f64).sum();
            own + next + p * (step * (n1 - i + n2) as f64 + tool)
        });
        let link2 = (1..=n2).map(|i| {
            let own: f64 = ((i + 1)..=n2).map(|j| m * step * (j - i) as f64).sum();
            own + p * (step * (n2 - i) as f64 + tool)
        });
        link1.chain(link2).fold(0.0, f64::max) * self.gravity_m_s2
    }

    /// The quasi-static sag of one slipping sphere: the angle `delta` (rad)
    /// it turns about the torque direction before the torque has fallen to
    /// `tau_d`.
    ///
    /// Turning the distal chain rigidly about `w = tau / |tau|` (which is
    /// perpendicular to both the moment `L` and `g`) keeps `L` in the plane
    /// of `L` and `g`, so the axis stays the torque direction and
    /// `|tau(delta)| = g |L| sin(phi0 - delta)`, `phi0` the angle from `g`
    /// to `L`. The sphere stops at `sin(phi) = tau_d / (g |L|)`, on the way
    /// down (`phi < pi / 2`).
    pub fn sag_angle(&self, moment: &Vector3<f64>, tau_d: f64) -> f64 {
        let lm = moment.norm();
        let gl = self.gravity_m_s2 * lm;
        if gl <= tau_d || lm == 0.0 {
            return 0.0;
        }
        let down = Vector3::new(0.0, 0.0, -1.0);
        let phi0 = (moment.dot(&down) / lm).clamp(-1.0, 1.0).acos();
        let phi_stop = (tau_d / gl).asin();
        (phi0 - phi_stop).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn sag_stops_where_the_torque_falls_to_tau_d() {
        let model = MassModel {
            sphere_mass_kg: 0.0,
            payload_kg: 1.0,
            gravity_m_s2: 10.0,
        };
        // A 1 kg mass 1 m out horizontally: |tau| = 10 N m.
        let moment = Vector3::new(1.0, 0.0, 0.0);
        let delta = model.sag_angle(&moment, 5.0);
        // Stops 30 degrees above the vertical: sin(phi) = 0.5.
        assert_relative_eq!(
            delta,
            std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_6
        );
        // The turned moment has the torque tau_d.
        let axis = moment.cross(&model.gravity()).normalize();
        let turned =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), delta)
                * moment;
        assert_relative_eq!(turned.cross(&model.gravity()).norm(), 5.0, epsilon = 1e-12);
        assert!(turned.z < 0.0, "the mass went down");
    }

    #[test]
    fn the_bound_is_the_straight_horizontal_arm() {
        let model = MassModel {
            sphere_mass_kg: 1.0,
            payload_kg: 2.0,
            gravity_m_s2: 1.0,
        };
        // n1 = 2, n2 = 1, step 1 m (r = 500 mm), tool 1 m: sphere 1 of link 1
        // sees sphere 2 at 1 m, the link-2 sphere at 2 m, the payload at 3 m.
        let b = model.torque_bound(2, 1, 500.0, 1000.0);
        assert_relative_eq!(b, 1.0 + 2.0 + 2.0 * 3.0);
    }
}
