//! The paper's minimal "virtual boat" model of OCT1-b (§4, eqs 16-25), a
//! [`gaitlab_core::body::Body`], with its parameters and optional noise.
//!
//! Files: `counts` (a side's transition counts n_ij), `params` (p, q, c_v, c_θ and the
//! options), `noise` (per-step noise and per-episode randomization), `table` (the measured
//! motion table, a minimal model fitted to physics), `corrections` (grounding
//! corrections), `legs` (the legs boat: every foot on the ground), `model` (eqs 16-25 and
//! the `Body`). Dependencies run one way (.ci/check-circles): model -> params ->
//! {noise, table, legs} -> {counts, corrections}, model also using the lower ones directly.

pub mod corrections;
pub mod counts;
pub mod legs;
pub mod model;
pub mod noise;
pub mod params;
pub mod table;

pub use counts::SideCounts;
pub use model::{
    advance, motion, motion_of_counts, move_motion, phase_supports, predict, side_force,
    stroke_counts, transition_supports, BoatModel, BoatMotion, BoatStep,
};
pub use noise::BoatNoise;
pub use params::{BoatParams, Support, TurnConvention};
