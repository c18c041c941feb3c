//! The `Body` trait: what the episode loop drives. The boat model implements it now; the
//! physics model and the serial robot implement the same trait, so learning, vetting and
//! deployment share one loop (DESIGN.md §2).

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
