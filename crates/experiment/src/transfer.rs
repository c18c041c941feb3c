//! One rule set's transfer (its vetting) and the statistics the tables take over trials.

use crate::file::ExperimentFile;
use gaitlab_core::progress::Progress;
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::vetting::{self, TrialReport, VetError, VetReport, Vetting};
use gaitlab_physics::PhysicsSpec;
use rayon::prelude::*;

/// One rule set's transfer: its vetting on the physics model.
#[derive(Clone, Debug)]
pub struct Transfer {
    pub seed: u64,
    pub report: VetReport,
}

impl Transfer {
    /// The rule set passed vetting.
    pub(crate) fn transferred(&self) -> bool {
        self.report.verdict.passed
    }

    pub(crate) fn first(&self) -> Option<&TrialReport> {
        self.report.trials.first()
    }
}

/// Median commands to the goal of the trials that reached it (`None` if none did).
pub(crate) fn median_steps_to_goal(trials: &[&TrialReport]) -> Option<f64> {
    let mut steps: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.steps_to_goal.map(|s| s as f64))
        .collect();
    (!steps.is_empty()).then(|| gaitlab_core::stats::median(&mut steps))
}

/// Mean falls per trial (0 for no trials).
pub(crate) fn mean_falls(trials: &[&TrialReport]) -> f64 {
    trials.iter().map(|t| t.falls as f64).sum::<f64>() / trials.len().max(1) as f64
}

/// Tick `progress` once per command of `rule_sets` vettings read back from a complete
/// unit instead of run (`--resume`): each would have ticked trials × max_steps, so the
/// experiment's vetting bar, whose budget counts every vetting, still fills.
pub(crate) fn tick_read_back(exp: &ExperimentFile, rule_sets: usize, progress: &dyn Progress) {
    for _ in 0..rule_sets * exp.vet.trials * exp.task.max_steps {
        progress.tick();
    }
}

/// Vet one learned rule set (its JSON text as written) on `target`.
pub(crate) fn vet_one(
    exp: &ExperimentFile,
    RuleSetText { file, text }: &RuleSetText,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vetting, VetError> {
    vetting::vet(
        file,
        text.as_bytes(),
        &format!("seed-{}/rules.json", file.seed),
        target,
        &exp.vet,
        progress,
    )
}

/// Vet every learned rule set on `target`, in parallel; results in seed order. For the
/// sweep, which writes the reports only: never recorded for the replay (frames would
/// cost memory for nothing; docs/replay.md).
pub(crate) fn vet_all(
    exp: &ExperimentFile,
    rules: &[RuleSetText],
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<Vetting>, VetError> {
    let mut exp = exp.clone();
    exp.vet.replay = false;
    let exp = &exp;
    let vetted: Vec<_> = rules
        .par_iter()
        .map(|r| vet_one(exp, r, target, progress))
        .collect();
    vetted.into_iter().collect()
}

pub(crate) fn to_transfers(vetted: Vec<Vetting>, rules: &[RuleSetText]) -> Vec<Transfer> {
    vetted
        .into_iter()
        .zip(rules)
        .map(|(v, r)| Transfer {
            seed: r.file.seed,
            report: v.report,
        })
        .collect()
}
