//! The boat model's parameters (paper §4): p, q, c_v, c_θ, the turning sign, the
//! stability test's margin and support, and the optional noise.

use serde::{Deserialize, Serialize};

use crate::noise::BoatNoise;
use crate::table::MotionEntry;

/// Which way a positive moment turns the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TurnConvention {
    /// Eq (20) as printed, M = F^l − F^r, positive M turns left (reproduces Examples 2–4
    /// literally, although left legs pushing forward physically turn the body right).
    Paper,
    /// M = F^r − F^l: the side that pushes harder turns the body toward the other side.
    /// The default: the rapier model of OCT1-b turns this way (docs/physics.md).
    #[default]
    Physical,
}

/// Which support the static stability test uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Support {
    /// The paper's test: the configuration reached, with the feet of codes 1–2.
    #[default]
    Final,
    /// Also the move itself: while the servos move, a leg that lifts leaves the ground at
    /// once and a leg that lands touches it only at the end, so only the legs down both
    /// before and after carry the body. The centre of mass must lie inside their polygon
    /// at the start and at the end of the move. (Not in the paper; the physics model
    /// shows that most falls of boat-learned gaits happen in such moves, docs/physics.md.)
    Transition,
}

/// Parameters of the boat model (paper §4). Defaults: the paper's "rubber foot on the
/// linoleum" values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoatParams {
    /// p > 0: elementary propulsion force of a leg moving in contact (eq 16). Default 2.0.
    pub p: f64,
    /// q > 0: elementary resisting force of a fixed leg in contact (eq 17). Default 1.0.
    pub q: f64,
    /// c_v: linear compliance, cm per force unit (eq 21). Default 0.5.
    pub c_v: f64,
    /// c_θ: rotational compliance, degrees per force unit (eq 22). Default 0.87.
    pub c_theta: f64,
    /// Sign of the moment (eq 20). Default `physical`, the way the physics model of
    /// OCT1-b turns (docs/physics.md); `paper` reproduces Examples 2–4 as printed.
    pub turn: TurnConvention,
    /// Smallest stability margin (m) counted as strictly inside the support polygon.
    /// Default 1e-6 (a centre of mass on an edge is unstable).
    pub min_margin: f64,
    /// Which support the stability test uses: `final` (default, the paper) or
    /// `transition` (the legs down both before and after the move). Under a phased
    /// controller the test is every phase's support instead, whatever this says
    /// (docs/transfer.md).
    pub support: Support,
    /// Per-step noise and per-episode randomization (`[boat.noise]`). Default: off, the
    /// paper's deterministic boat (and then not written to outputs).
    #[serde(skip_serializing_if = "BoatNoise::is_off")]
    pub noise: BoatNoise,
    /// The measured motion table (`[[boat.table]]`, written by `gaitlab calibrate
    /// --model table`): a move whose key it holds moves as measured on the physics
    /// model; any other move by eqs 16–22. Default: empty, the paper's linear boat.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub table: Vec<MotionEntry>,
}

impl Default for BoatParams {
    fn default() -> Self {
        BoatParams {
            p: 2.0,
            q: 1.0,
            c_v: 0.5,
            c_theta: 0.87,
            turn: TurnConvention::Physical,
            min_margin: 1e-6,
            support: Support::Final,
            noise: BoatNoise::default(),
            table: Vec::new(),
        }
    }
}

impl BoatParams {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("p", self.p), ("q", self.q)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("boat.{name} must be a finite number > 0, got {v}"));
            }
        }
        for (name, v) in [
            ("c_v", self.c_v),
            ("c_theta", self.c_theta),
            ("min_margin", self.min_margin),
        ] {
            if !v.is_finite() {
                return Err(format!("boat.{name} must be finite, got {v}"));
            }
        }
        // c_v = 0 predicts no forward motion for any command: nothing could be learned
        // (the local reward pays forward motion). c_θ = 0 stays allowed: a boat that
        // cannot turn is a meaningful ablation.
        if self.c_v == 0.0 {
            return Err("boat.c_v must not be 0 (the boat would never move forward)".into());
        }
        self.noise.validate()?;
        crate::table::validate(&self.table)
    }
}
