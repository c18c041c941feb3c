//! The robot as the learning side sees it: joint order, leg kinematics and mass
//! distribution of OCT1-b, read from URDF by [`crate::urdf`] (the embedded robot is [`crate::oct1b`]).
//!
//! Coordinates are the URDF's: metres, body frame x forward, y left, z up. The boat
//! model's static-stability check takes its foot positions and centre of mass from here,
//! so editing the URDF changes which commands are stable.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::action::{Command, Leg, N_LEGS};

/// A rigid part: mass (kg) and centre of mass in the part's own link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MassPoint {
    pub mass: f64,
    pub com: Point3<f64>,
}

/// A revolute joint: fixed placement in its parent link frame and rotation axis.
#[derive(Clone, Debug, PartialEq)]
pub struct RevoluteJoint {
    /// URDF joint name.
    pub name: String,
    /// Joint frame in the parent link frame (the URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Unit rotation axis in the joint frame (the URDF `<axis>`).
    pub axis: Unit<Vector3<f64>>,
    /// Lower and upper position limits, radians.
    pub lower: f64,
    pub upper: f64,
    /// Effort limit (N·m) and velocity limit (rad/s).
    pub effort: f64,
    pub velocity: f64,
}

impl RevoluteJoint {
    /// Transform from the child link frame to the parent link frame at angle `q` (rad).
    pub(crate) fn transform(&self, q: f64) -> Isometry3<f64> {
        self.origin * UnitQuaternion::from_axis_angle(&self.axis, q)
    }
}

/// One leg: β joint on the body, α joint on the coxa, foot sphere on the leg link.
#[derive(Clone, Debug, PartialEq)]
pub struct LegSpec {
    pub leg: Leg,
    /// β: rotation in the body plane (joint on the body link).
    pub beta: RevoluteJoint,
    /// α: lift (joint on the coxa link, the child of β).
    pub alpha: RevoluteJoint,
    /// Mass of the coxa link (between β and α), in its frame.
    pub coxa: MassPoint,
    /// Mass of the leg link (child of α) including anything fixed to it, in its frame.
    pub shank: MassPoint,
    /// Centre of the foot sphere in the leg link frame.
    pub foot_centre: Point3<f64>,
    /// Radius of the foot sphere (m).
    pub foot_radius: f64,
}

impl LegSpec {
    /// Frames of the coxa and leg links in the body frame at joint angles (rad).
    fn link_frames(&self, beta: f64, alpha: f64) -> (Isometry3<f64>, Isometry3<f64>) {
        let coxa = self.beta.transform(beta);
        let shank = coxa * self.alpha.transform(alpha);
        (coxa, shank)
    }

    /// Lowest point of the foot sphere in the body frame at joint angles (rad).
    pub fn foot_sole(&self, beta: f64, alpha: f64) -> Point3<f64> {
        let (_, shank) = self.link_frames(beta, alpha);
        let c = shank * self.foot_centre;
        Point3::new(c.x, c.y, c.z - self.foot_radius)
    }
}

/// OCT1-b as the learning side needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSpec {
    /// Robot name from the URDF.
    pub name: String,
    /// Name of the body (root) link.
    pub body_link: String,
    /// Body link mass and centre of mass.
    pub body: MassPoint,
    /// The legs, in [`Leg::ALL`] order.
    pub legs: [LegSpec; N_LEGS],
}

/// Where the robot stands in a given configuration, on flat ground.
#[derive(Clone, Debug, PartialEq)]
pub struct Stance {
    /// Foot soles in a ground frame under the body (x forward, y left, z = 0 the ground
    /// plane under the lowest contact foot), one per leg.
    pub feet: [Point3<f64>; N_LEGS],
    /// Whole-robot centre of mass in the same frame.
    pub com: Point3<f64>,
}

impl RobotSpec {
    /// Joint names in sensor order: β then α per leg, legs in command order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.legs
            .iter()
            .flat_map(|l| [l.beta.name.as_str(), l.alpha.name.as_str()])
            .collect()
    }

    /// Total mass in kg.
    pub fn total_mass(&self) -> f64 {
        self.body.mass
            + self
                .legs
                .iter()
                .map(|l| l.coxa.mass + l.shank.mass)
                .sum::<f64>()
    }

    /// Feet and centre of mass for joint angles `q` (radians, sensor order), expressed in
    /// the body frame shifted down so that z = 0 is the lowest foot.
    pub(crate) fn stance_at(&self, q: &[f64; 2 * N_LEGS]) -> Stance {
        let mut feet = [Point3::origin(); N_LEGS];
        let mut moment = self.body.com.coords * self.body.mass;
        for (i, leg) in self.legs.iter().enumerate() {
            let (beta, alpha) = (q[2 * i], q[2 * i + 1]);
            let (coxa, shank) = leg.link_frames(beta, alpha);
            moment += (coxa * leg.coxa.com).coords * leg.coxa.mass;
            moment += (shank * leg.shank.com).coords * leg.shank.mass;
            feet[i] = leg.foot_sole(beta, alpha);
        }
        let com = Point3::from(moment / self.total_mass());
        let ground = feet.iter().map(|f| f.z).fold(f64::INFINITY, f64::min);
        let shift = Translation3::new(0.0, 0.0, -ground);
        Stance {
            feet: feet.map(|f| shift * f),
            com: shift * com,
        }
    }

    /// The stance for a command (Table 1 angles).
    pub fn stance(&self, command: &Command) -> Stance {
        let q = command.joint_angles_deg().map(f64::to_radians);
        self.stance_at(&q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_urdf_loads_with_sixteen_joints_in_order() {
        let r = RobotSpec::oct1b();
        let names = r.joint_names();
        assert_eq!(names.len(), 16);
        assert_eq!(names[0], "L1_beta");
        assert_eq!(names[1], "L1_alpha");
        assert_eq!(names[15], "R4_alpha");
        assert!(r.total_mass() > 0.5 && r.total_mass() < 5.0);
    }

    #[test]
    fn standing_feet_are_on_the_ground_and_around_the_com() {
        let r = RobotSpec::oct1b();
        let s = r.stance(&Command::STANDING);
        for (leg, f) in Leg::ALL.iter().zip(s.feet.iter()) {
            assert!(f.z.abs() < 1e-12, "{leg} foot at z={}", f.z);
            assert_eq!(f.y > 0.0, leg.is_left(), "{leg} on the wrong side: {f}");
        }
        // Symmetric robot: the centre of mass sits above the mid-line.
        assert!(s.com.y.abs() < 1e-9);
        assert!(s.com.z > 0.05, "body height {}", s.com.z);
    }

    #[test]
    fn positive_beta_swings_every_foot_forward() {
        let r = RobotSpec::oct1b();
        for leg in &r.legs {
            let back = leg.foot_sole(-0.2, 0.0);
            let fwd = leg.foot_sole(0.2, 0.0);
            assert!(fwd.x > back.x, "{}: {} !> {}", leg.leg, fwd.x, back.x);
        }
    }

    #[test]
    fn positive_alpha_lifts_every_foot() {
        let r = RobotSpec::oct1b();
        for leg in &r.legs {
            let down = leg.foot_sole(0.0, (-10f64).to_radians());
            let up = leg.foot_sole(0.0, 35f64.to_radians());
            assert!(up.z > down.z + 0.05, "{}: lift {}", leg.leg, up.z - down.z);
        }
    }
}
