//! The paper's minimal "virtual boat" model of OCT1-b (§4, eqs 16-25), a
//! [`gaitlab_core::body::Body`], with its parameters and optional noise.
//!
//! Files: `counts` (a side's transition counts n_ij), `params` (p, q, c_v, c_θ and the
//! options), `noise` (per-step noise and per-episode randomization), `table` (the measured
//! motion table, a minimal model fitted to physics), `corrections` (grounding
//! corrections), `legs` (the legs boat: every foot on the ground), `model` (eqs 16-25 and
//! the `Body`). Dependencies run one way (.ci/check-circles): model -> params ->
//! {noise, table, legs} -> {counts, corrections}, model also using the lower ones directly.
//!
//! Public surface: [`BoatModel`], its parameters and the equations' functions at the
//! root; `corrections`, `legs` and `table` stay namespaces (the calibration and grounding
//! in gaitlab-lab address them); the other modules are private.

#![warn(unreachable_pub)]

pub mod corrections;
mod counts;
pub mod legs;
mod model;
mod noise;
mod params;
pub mod table;

pub use counts::SideCounts;
pub use model::{
    corrected_predict, motion, phase_supports, predict, side_force, stroke_counts, BoatModel,
    BoatMotion, BoatStep,
};
pub use noise::BoatNoise;
pub use params::{BoatParams, Support, TurnConvention};
