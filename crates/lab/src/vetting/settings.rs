//! How rule sets are vetted (`[vet]`), on which robot, and the verdict rule every report states.

use serde::{Deserialize, Serialize};

use gaitlab_lcs::episode::Mode;

/// Schema tag of the vetting report.
pub const SCHEMA: &str = "gaitlab.vetting/2";

/// The verdict rule, as stated in every report.
pub(crate) const VERDICT_RULE: &str = "a trial passes when the robot reaches the goal within the \
task's max_steps commands and no command ends in a fall (a configuration the physics model \
finds statically unstable: tipped over, fewer than three feet in contact, or the centre of \
mass outside their support polygon); the rule set passes when every trial passes. A command \
ends when every joint is within physics.joint_tolerance of its target and the body has stayed \
at rest (below physics.settle_linear_speed and settle_angular_speed) for physics.rest_window, \
or after physics.max_command_time. The robot has tipped over when, at the end of the command, \
its body touches the ground or is tilted more than physics.fall_tilt, or when it tilted more \
than physics.fall_stop_tilt at any time (which ends the command): a lean it recovers from is \
no fall";

/// How rule sets are vetted (the `[vet]` table of an experiment file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VetSettings {
    /// Vet the learned rule sets on the physics model at all. Default true.
    pub enabled: bool,
    /// Trials per rule set. Default 1 (the paper runs each rule set once on the robot).
    pub trials: usize,
    /// `learning` (default, as the paper) or `frozen`.
    pub mode: Mode,
    /// Seed of the trials' random streams. Default: the rule set's own seed. Trial k
    /// (from 1) uses ChaCha8 stream k−1 of it, so trial 1 replays the boat trial's
    /// random choices.
    pub seed: Option<u64>,
    /// End a trial at its first fall: the verdict is the same (a trial with a fall
    /// fails), but its steps, falls and turns are those up to the fall. Default false.
    /// For studies that need only the verdict (a perturbed family); docs/transfer.md.
    pub stop_at_fall: bool,
    /// Record frames within the moves and write `trace-<trial>.json` and `replay.html`
    /// beside the report (docs/replay.md). Default false. Left out of the serialized
    /// settings while off, so that an experiment's hash (and its resume record) is the
    /// same as before the field existed.
    #[serde(skip_serializing_if = "is_false")]
    pub replay: bool,
    /// With `replay`: a frame every this many physics steps (1..=10 000). Default 10
    /// (every 20 ms at the default dt).
    #[serde(skip_serializing_if = "is_default_frame_every")]
    pub replay_frame_every: usize,
}

/// Default of [`VetSettings::replay_frame_every`].
pub const DEFAULT_FRAME_EVERY: usize = 10;

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_default_frame_every(n: &usize) -> bool {
    *n == DEFAULT_FRAME_EVERY
}

impl Default for VetSettings {
    fn default() -> Self {
        VetSettings {
            enabled: true,
            trials: 1,
            mode: Mode::Learning,
            seed: None,
            stop_at_fall: false,
            replay: false,
            replay_frame_every: DEFAULT_FRAME_EVERY,
        }
    }
}

impl VetSettings {
    /// Check ranges (trials within `limits::MAX_TRIALS`, the frame interval within
    /// `limits::MAX_FRAME_EVERY`, docs/limits.md); the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        gaitlab_core::limits::check_count(
            "vet.trials",
            self.trials,
            gaitlab_core::limits::MAX_TRIALS,
        )?;
        gaitlab_core::limits::check_count(
            "vet.replay_frame_every",
            self.replay_frame_every,
            gaitlab_core::limits::MAX_FRAME_EVERY,
        )
    }
}
