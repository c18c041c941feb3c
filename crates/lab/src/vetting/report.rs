//! The vetting report (`vetting.json`, schema `gaitlab.vetting/2`) and the step log it is
//! scored from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::provenance::{sha256_hex, Hashed};
use crate::vetting::cycle::CycleScreen;
use crate::vetting::settings::SCHEMA;
use gaitlab_core::action::N_LEGS;
use gaitlab_core::body::Observation;
use gaitlab_core::execution::Controller;
use gaitlab_core::history::StepRecord;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::Overrides;
use gaitlab_physics::{CommandOutcome, PhysicsParams};

/// Everything besides the rule set and the URDF that decided the outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VetParameters {
    /// Physics parameters in effect (overrides applied).
    pub physics: PhysicsParams,
    /// The `--set` overrides as given.
    pub overrides: Overrides,
    /// The arena (the rule set's own).
    pub task: TaskParams,
    pub mode: Mode,
    pub trials: usize,
    /// Seed of the trials' random streams.
    pub seed: u64,
    /// How the robot's controller executed the commands (the rule set's own): deploy
    /// runs this one. Absent in reports older than the field: simultaneous.
    #[serde(default)]
    pub controller: Controller,
    /// Trials ended at their first fall (`vet.stop_at_fall`): same verdict, partial
    /// trial statistics.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stop_at_fall: bool,
}

impl VetParameters {
    /// SHA-256 of the parameters' compact JSON (field order fixed by the struct).
    pub fn sha256(&self) -> String {
        let json = serde_json::to_string(self).expect("parameters serialize");
        sha256_hex(json.as_bytes())
    }
}

/// The verdict with the rule that gave it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Verdict {
    pub passed: bool,
    pub trials_passed: usize,
    pub trials: usize,
    pub rule: String,
    /// Why it failed (first failing trial), empty when it passed.
    pub reason: String,
}

/// Foot contacts over the stable steps of a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactStats {
    /// Steps that ended statically stable (the ones counted here).
    pub stable_steps: usize,
    /// Mean number of feet in contact.
    pub mean_feet_in_contact: f64,
    /// Fraction of (step, leg) pairs where the foot touches the ground exactly when its
    /// code is 1 or 2.
    pub agreement: f64,
    /// Steps with at least one foot disagreeing with its code.
    pub steps_with_mismatch: usize,
    /// Fraction of stable steps each foot touched the ground, leg order L1..L4 R1..R4.
    pub per_leg: [f64; N_LEGS],
}

/// The figures of one trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialReport {
    /// Trial number, from 1.
    pub trial: usize,
    /// ChaCha8 stream of the seed this trial used.
    pub stream: u64,
    pub passed: bool,
    pub reached_goal: bool,
    /// Commands executed.
    pub steps: usize,
    /// Commands to the goal, if reached.
    pub steps_to_goal: Option<usize>,
    /// Commands that ended statically unstable (the robot was set back each time).
    pub falls: usize,
    /// Of those, the ones where the robot physically tipped over.
    pub tipped: usize,
    /// Commands that took the robot away from the light.
    pub backward_steps: usize,
    /// Commands that brought it closer.
    pub forward_steps: usize,
    pub contacts: ContactStats,
    /// Smallest static stability margin over the stable steps, m.
    pub min_margin_m: Option<f64>,
    /// Path length of the body centre, m.
    pub distance_walked_m: f64,
    /// Straight-line distance from start to end, m.
    pub displacement_m: f64,
    /// Distance from the end pose to the light, m.
    pub final_distance_to_light_m: f64,
    /// The heading's total change over the trial, unwrapped (the sum of each command's
    /// turn, each within ±180°), degrees, positive: turned left. A trial that circles
    /// twice reports about 720°, not its end heading wrapped to ±180°.
    pub total_turn_deg: f64,
    /// `total_turn_deg` per centimetre of path walked, degrees per cm; `None` when the
    /// trial walked less than 1 mm. A steady arc reaches the paper's goal disc (0.3 m
    /// around a light 1 m ahead) only below about 0.38° per cm.
    pub turn_per_cm_deg: Option<f64>,
    /// Largest distance of the body centre from the start–light line, m.
    pub max_lateral_deviation_m: f64,
    /// Simulated time of the trial, s.
    pub simulated_time_s: f64,
    /// Rules at the end of the trial.
    pub rules_at_end: usize,
}

/// The vetting report (docs/decisions.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VetReport {
    pub schema: String,
    pub gaitlab_version: String,
    pub rules: Hashed,
    pub urdf: Hashed,
    pub parameters: VetParameters,
    pub parameters_sha256: String,
    pub verdict: Verdict,
    pub trials: Vec<TrialReport>,
    /// How well a boat model predicts the moves the physics robot made in these trials
    /// (the reality gap along the trials). Not part of the verdict.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boat_prediction: Option<BoatPrediction>,
    /// The rule set's gait walked open loop on the physics model and on the boat
    /// (docs/transfer.md, "The cycle screen"). Not part of the verdict.
    pub cycle_screen: CycleScreen,
}

/// The boat model's per-move prediction error over every stable move of the trials:
/// eqs (16)–(22) from the configuration before to the one commanded, against the body's
/// measured displacement and rotation in the frame it started the move in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoatPrediction {
    /// Where the parameters came from: "rule set" (the boat it learned on) or a file.
    pub source: String,
    pub p: f64,
    pub q: f64,
    pub c_v: f64,
    pub c_theta: f64,
    pub moves: usize,
    pub rms_error_dv_cm: f64,
    pub rms_error_dtheta_deg: f64,
    /// RMS sideways error: the measured sideways motion, which the linear boat never
    /// predicts, less what a measured table predicts.
    pub rms_lateral_cm: f64,
    /// Keys of the boat's measured motion table (0: the linear boat), and the share of
    /// the moves whose key it holds.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub table_keys: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_coverage: Option<f64>,
    /// Grounding corrections of the boat (0: none), and the share of the moves they hold.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub corrections: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corrections_coverage: Option<f64>,
    /// Mean predicted minus measured Δv and Δθ: a boat that overestimates is positive.
    pub mean_error_dv_cm: f64,
    pub mean_error_dtheta_deg: f64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// One command of a trial on the physics model (the step log).
#[derive(Clone, Debug, PartialEq)]
pub struct VetStep {
    pub trial: usize,
    pub record: StepRecord,
    pub observation: Observation,
    pub outcome: CommandOutcome,
}

/// A finished vetting: the report and the step log of every trial.
#[derive(Clone, Debug)]
pub struct Vetting {
    pub report: VetReport,
    pub steps: Vec<VetStep>,
    /// The frames of every trial, in trial order, when the settings asked for a replay
    /// (`VetSettings::replay`); empty otherwise.
    pub traces: Vec<TrialFrames>,
}

/// What the physics model recorded of one trial for the replay (docs/replay.md).
#[derive(Clone, Debug)]
pub struct TrialFrames {
    pub trial: usize,
    /// Physics steps between frames.
    pub frame_every: usize,
    /// The links' drawable shapes, in the order of each frame's link poses.
    pub links: Vec<gaitlab_physics::LinkGeometry>,
    /// Index of the link holding each leg's foot, leg order.
    pub feet: [usize; gaitlab_core::action::N_LEGS],
    pub frames: Vec<gaitlab_physics::Frame>,
}

impl VetReport {
    /// The report as pretty JSON ending in a newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("the report serializes");
        s.push('\n');
        s
    }

    /// Parse a report; `path` names it in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, String> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| format!("{}: not a vetting report: {e}", path.display()))?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            found => {
                return Err(format!(
                    "{}: schema {found:?} is not supported (expected {SCHEMA:?})",
                    path.display()
                ))
            }
        }
        serde_json::from_value(value).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// One line: verdict and the first trial's figures.
    pub fn headline(&self) -> String {
        let v = &self.verdict;
        let t = self.trials.first();
        format!(
            "{}: {} of {} trials pass{}",
            if v.passed { "PASS" } else { "FAIL" },
            v.trials_passed,
            v.trials,
            t.map_or(String::new(), |t| format!(
                "; trial 1: {} in {} commands, {} falls ({} tipped), turned {:+.1}° in all, walked {:.2} m",
                if t.reached_goal { "goal" } else { "no goal" },
                t.steps,
                t.falls,
                t.tipped,
                t.total_turn_deg,
                t.distance_walked_m
            ))
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_core::execution::Execution;

    #[test]
    fn parameter_hash_changes_with_any_parameter() {
        let p = VetParameters {
            physics: PhysicsParams::default(),
            overrides: Overrides::default(),
            task: TaskParams::default(),
            mode: Mode::Learning,
            trials: 1,
            seed: 1,
            controller: Controller::default(),
            stop_at_fall: false,
        };
        let h = p.sha256();
        assert_eq!(h, p.clone().sha256());
        let mut q = p.clone();
        q.physics.ground_friction = 0.7;
        assert_ne!(q.sha256(), h);
        let mut q = p.clone();
        q.overrides.leg_scale = Some(1.1);
        assert_ne!(q.sha256(), h);
        let mut q = p.clone();
        q.controller.execution = Execution::LandSweepLift;
        assert_ne!(q.sha256(), h);
        let mut q = p.clone();
        q.controller.stroke_speed = 0.5;
        assert_ne!(q.sha256(), h);
        let mut q = p;
        q.mode = Mode::Frozen;
        assert_ne!(q.sha256(), h);
    }
}
