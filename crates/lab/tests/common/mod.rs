//! What the lab's vetting tests share: a rule set learned on the boat, as `learn` would
//! save it, and its vetting on the nominal physics model.

use gaitlab_core::oct1b::EMBEDDED_URDF_LABEL;
use gaitlab_core::progress::Silent;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;
use gaitlab_lab::learning::{learn, summarize, LearningParams};
use gaitlab_lab::ruleset::{RuleSetFile, RuleSetText};
use gaitlab_lab::vetting::{vet, VetError, VetSettings, Vetting};
use gaitlab_physics::PhysicsSpec;
use gaitlab_physics::{Overrides, PhysicsParams};

/// A rule set learned on the boat, as `learn` would save it, with its JSON text.
pub fn learned(seed: u64, episodes: usize, max_steps: usize) -> RuleSetText {
    let params = LearningParams {
        task: TaskParams {
            max_steps,
            ..TaskParams::default()
        },
        ..LearningParams::default()
    };
    let run = learn(&RobotSpec::oct1b(), &params, seed, episodes, &Silent);
    let summary = summarize(seed, &run.history, run.system.len());
    let file = RuleSetFile::new(
        &run.system,
        seed,
        episodes,
        EMBEDDED_URDF_LABEL.into(),
        params,
        summary,
    );
    RuleSetText::encode(file).unwrap()
}

/// `file` (whose JSON is `text`, read from "rules.json") vetted on the embedded robot
/// with `overrides`, the default physics and `settings`.
pub fn vet_with(
    file: &RuleSetFile,
    text: &str,
    overrides: &Overrides,
    settings: &VetSettings,
) -> Result<Vetting, VetError> {
    let physics = PhysicsParams::default();
    let target = PhysicsSpec::embedded(overrides, &physics);
    vet(
        file,
        text.as_bytes(),
        "rules.json",
        &target,
        settings,
        &Silent,
    )
}
