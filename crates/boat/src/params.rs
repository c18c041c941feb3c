//! The boat model's parameters (paper §4): p, q, c_v, c_θ, the turning sign, the
//! stability test's margin and support, and the optional noise.

use serde::{Deserialize, Serialize};

use crate::corrections::Correction;
use crate::legs::{LegsGains, MotionForm};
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
    /// Grounding corrections (`[[boat.corrections]]`, written by the grounding rounds,
    /// docs/transfer.md "Grounding"): a move they hold moves as measured on the physics
    /// model, with its measured spread as noise when `noise.table_spread` > 0, and falls
    /// if most of its measurements fell. Default: none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub corrections: Vec<Correction>,
    /// The pessimistic prior of a corrected boat: the forward motion of every move the
    /// corrections do not hold is multiplied by this, in [0, 1], so that a move not yet
    /// measured is never more attractive than the boat's own form says. Applies only when
    /// there are corrections. Default 1 (the boat's form as it is).
    #[serde(skip_serializing_if = "is_one")]
    pub unmeasured_forward: f64,
    /// Which form moves the boat: `linear` (default, eqs 16–22, the paper) or `legs`
    /// (every foot on the ground with its lever arm; docs/transfer.md "The legs boat").
    /// A measured table's or a correction's move moves as measured either way.
    #[serde(skip_serializing_if = "crate::legs::skip_motion")]
    pub motion: MotionForm,
    /// The legs boat's gains (`[boat.legs]`), fitted by the grounding rounds.
    #[serde(skip_serializing_if = "LegsGains::is_default")]
    pub legs: LegsGains,
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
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
            corrections: Vec::new(),
            unmeasured_forward: 1.0,
            motion: MotionForm::Linear,
            legs: LegsGains::default(),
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
        if !(0.0..=1.0).contains(&self.unmeasured_forward) {
            return Err(format!(
                "boat.unmeasured_forward must be in [0, 1], got {}",
                self.unmeasured_forward
            ));
        }
        self.noise.validate()?;
        self.legs.validate()?;
        crate::table::validate(&self.table)?;
        crate::corrections::validate(&self.corrections)
    }
}
