//! `gaitlab learn`: one learning run on the boat model, its outputs written by the lab.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

use super::common::{ControllerArgs, QuietArgs};
use super::progress::{progress, Bar};
use super::signals;
use gaitlab_experiment::ExperimentFile;
use gaitlab_lab::calibration::load_params;
use gaitlab_lab::learning::learn;
use gaitlab_lab::{outputs, units};

/// Learn a rule set on the boat model from one seed: rules, logs and plots.
///
/// One learning run on the boat model: writes rules.json, history.csv, steps.csv and
/// the plots (paper Figs 10-13) to the output directory, then complete.json (the outputs
/// are complete only with it). A directory holding a complete earlier output of gaitlab
/// has it replaced; any other non-empty directory is refused.
#[derive(Args, Debug)]
pub struct LearnArgs {
    /// Seed of the run; the same seed gives byte-identical outputs.
    #[arg(long)]
    pub seed: u64,
    /// Number of episodes [default: the experiment's, 90 for the paper].
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Output directory (created if missing; new, empty, or holding a complete earlier
    /// gaitlab output, which is replaced).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Experiment file (TOML) with the parameters [default: the paper's values].
    #[arg(long, value_name = "FILE")]
    pub experiment: Option<PathBuf>,
    /// Boat parameter file (`[boat]` table, e.g. written by `gaitlab calibrate`);
    /// replaces the experiment's `[boat]` table.
    #[arg(long = "boat-params", value_name = "FILE")]
    pub boat_params: Option<PathBuf>,
    /// Smallest stability margin (m) the boat counts as stable (boat.min_margin; phased
    /// learning uses 0.02); replaces the experiment's and the --boat-params file's
    /// [default: theirs, 1e-6 for the paper].
    #[arg(long = "min-margin", value_name = "METRES")]
    pub min_margin: Option<f64>,
    /// The boat learns under this controller, recorded in rules.json (params.controller):
    /// `vet` and `deploy` then execute the commands the same way.
    #[command(flatten)]
    pub controller: ControllerArgs,
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: LearnArgs) -> Result<()> {
    let mut exp = match &a.experiment {
        Some(p) => ExperimentFile::load(p)?,
        None => ExperimentFile::default(),
    };
    if let Some(b) = &a.boat_params {
        exp.boat = load_params(b)?;
    }
    if let Some(m) = a.min_margin {
        if !m.is_finite() {
            bail!("--min-margin must be a finite number of metres, got {m}");
        }
        exp.boat.min_margin = m;
    }
    exp.controller = a.controller.controller_over(&exp.controller)?;
    let episodes = a.episodes.unwrap_or(exp.episodes);
    gaitlab_core::limits::check_count("--episodes", episodes, gaitlab_core::limits::MAX_EPISODES)
        .and_then(|()| {
            gaitlab_core::limits::check_total_steps("--episodes", episodes, exp.task.max_steps)
        })
        .map_err(anyhow::Error::msg)?;
    let seed = a.seed;
    let (robot, label) = exp.robot()?;
    // Before the learning, so that a refused --out costs nothing.
    units::prepare_dir(&a.out)?;
    let dir = a.out.clone();
    signals::on_interrupt(move || {
        format!(
            "no complete output in {} (it has no complete.json)",
            dir.display()
        )
    });
    let pb = progress(episodes as u64, a.progress.quiet, "episodes");
    pb.set_message(format!("seed {seed}"));
    let run = learn(
        &robot,
        &exp.learning_params(),
        seed,
        episodes,
        &Bar::each(&pb),
    );
    pb.finish_and_clear();
    let (s, _) = outputs::write_run(&a.out, &run, &label, &exp.trajectory_episodes)?;
    // Last: an interrupted write leaves a directory without it, which is incomplete.
    let params = serde_json::to_string(&run.params)?;
    let inputs = units::inputs_hash(&[
        b"learn",
        params.as_bytes(),
        label.as_bytes(),
        &seed.to_le_bytes(),
        &(episodes as u64).to_le_bytes(),
    ]);
    units::mark(&a.out, &format!("learning, seed {seed}"), &inputs)?;
    say!(
        "seed {seed}: goal reached in {} of {episodes} episodes ({} of the last {}); steps stabilized at episode {}; {} rules. Outputs in {}",
        s.goals,
        s.late_goals,
        s.late_window,
        s.stabilized_episode.map_or("-".into(), |e| e.to_string()),
        s.final_rules,
        a.out.display()
    );
    Ok(())
}
