//! `gaitlab trial`: a learned rule set run for one episode on the boat model it learned
//! on.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use super::common::{mark_out, prepare_out};
use gaitlab_lab::inputs;
use gaitlab_lab::ruleset::RuleSetFile;
use gaitlab_lab::{run_boat_trial, write_trial};
use gaitlab_lcs::episode::Mode;

/// Run a learned rule set for one episode on the boat model it learned on.
///
/// The paper's trial motion, on the model the rule set learned on: prints the outcome,
/// writes the step log and plots.
#[derive(Args, Debug, Serialize)]
pub struct TrialArgs {
    /// Rule set written by `learn` or `experiment` (rules.json).
    #[arg(long, value_name = "FILE")]
    pub rules: PathBuf,
    /// Evaluate without learning (no credit assignment, no new rules); by default
    /// the classifier system keeps learning during the trial, as in the paper.
    #[arg(long)]
    pub frozen: bool,
    /// Seed of the trial's random stream [default: the rule set's seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory for steps.csv, gait.svg and trajectory.svg.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(a: TrialArgs) -> Result<()> {
    let file = RuleSetFile::load(&a.rules)?;
    let robot = inputs::recorded_robot(&file, &a.rules)?;
    let mode = if a.frozen {
        Mode::Frozen
    } else {
        Mode::Learning
    };
    if let Some(dir) = &a.out {
        prepare_out(dir)?;
    }
    let seed = a.seed.unwrap_or(file.seed);
    let t = run_boat_trial(&file, &robot, mode, seed);
    say!(
        "{}: {} in {} steps ({} falls, {} steps back), {} rules at the end, seed {seed}",
        a.rules.display(),
        if t.record.reached_goal {
            "reached the goal"
        } else {
            "did not reach the goal"
        },
        t.record.steps,
        t.record.falls,
        t.record.punishments - t.record.falls,
        t.record.rules
    );
    if let Some(dir) = &a.out {
        write_trial(dir, &t, &file.params.task)?;
        mark_out(dir, "trial", &a)?;
        say!("Outputs in {}", dir.display());
    }
    Ok(())
}
