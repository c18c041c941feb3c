//! The `Body` trait: what the episode loop drives. The boat model, the physics model and
//! the serial robot (and the virtual servos' bodies) implement it, so learning, vetting
//! and deployment share one loop (docs/decisions.md §2).

use rand::RngCore;

use crate::action::{Command, N_JOINTS, N_LEGS};

/// Planar pose of the body centre in the arena: metres and radians (heading from +x,
/// counter-clockwise positive).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// A body's motion from one pose to the next, in the frame of the first (the frame eqs
/// 21–25 use): centimetres and degrees, as the boat's Δv and Δθ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Displacement {
    /// Along the first pose's heading, cm.
    pub forward_cm: f64,
    /// To its left, cm.
    pub lateral_cm: f64,
    /// Heading change, counter-clockwise positive, wrapped to [−180°, 180°].
    pub rotation_deg: f64,
}

impl Pose {
    /// The motion from `self` to `to`, in the frame of `self`.
    pub fn displacement_to(&self, to: &Pose) -> Displacement {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (to.x - self.x, to.y - self.y);
        let dtheta = to.theta - self.theta;
        Displacement {
            forward_cm: 100.0 * (c * dx + s * dy),
            lateral_cm: 100.0 * (-s * dx + c * dy),
            rotation_deg: dtheta.sin().atan2(dtheta.cos()).to_degrees(),
        }
    }
}

/// What a body reports after it executed a command (or after a reset).
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Joint angles in degrees, β and α per leg in leg order: the sensor vector X.
    pub joints_deg: [f64; N_JOINTS],
    /// Body pose, where the body knows one (a robot without a pose sensor does not).
    pub pose: Option<Pose>,
    /// Which feet touch the ground, in leg order.
    pub contacts: [bool; N_LEGS],
    /// The configuration reached is statically stable. `false` is a fall.
    pub stable: bool,
    /// Signed static stability margin in metres (centre of mass inside the support
    /// polygon: positive), where the body computes one.
    pub margin: Option<f64>,
}

/// A robot body the episode loop can drive.
pub trait Body {
    /// The error a body can fail with (a serial line can break; a model cannot).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Put the body at `pose` in the configuration `command` and report it.
    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, Self::Error>;

    /// Execute one command and report what followed. Randomness, where a body has any
    /// (noise), comes from `rng`, never from a global source.
    fn execute(
        &mut self,
        command: &Command,
        rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_is_in_the_first_pose_frame_and_wraps_the_heading() {
        let from = Pose {
            x: 1.0,
            y: 2.0,
            theta: std::f64::consts::FRAC_PI_2, // facing +y
        };
        let to = Pose {
            x: 0.9,
            y: 2.3,
            theta: -3.0,
        };
        let d = from.displacement_to(&to);
        assert!((d.forward_cm - 30.0).abs() < 1e-9, "{d:?}");
        assert!((d.lateral_cm - 10.0).abs() < 1e-9, "{d:?}"); // −x is to the left
                                                              // −3 − π/2 = −4.57 rad wraps to +1.71 rad.
        let want = (-3.0 - std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI).to_degrees();
        assert!((d.rotation_deg - want).abs() < 1e-9, "{d:?}");
    }
}
