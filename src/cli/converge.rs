//! `gaitlab converge`: the convergence study of the physics model's numerical settings.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use super::common::{mark_out, prepare_out, QuietArgs};
use super::progress::{progress, Bar};
use gaitlab_experiment::convergence::{self, StudyFile};

/// Measure candidate physics settings against a finer reference: do the results hold?
///
/// Measure candidate physics settings (time step, solver iterations, PGS sweeps, joint
/// formulation) against a finer reference: Example 1's sideways motion and rotation,
/// verdicts of commands executed from standing, per-move motion on the calibration
/// design, and the vetting verdicts and falls of the learned rule sets (frozen and
/// learning) under every candidate that passes the rest. Writes convergence.json,
/// convergence.md (the table; prints it) and timing.csv (wall-clock cost per simulated
/// second, the one output that is not reproducible) to --out.
#[derive(Args, Debug, Serialize)]
pub struct ConvergeArgs {
    /// The study file (TOML): the reference, the [[candidate]] settings, the sample
    /// sizes, the criteria and the experiment file whose rule sets are vetted.
    #[arg(value_name = "FILE", default_value = "experiments/convergence.toml")]
    pub study: PathBuf,
    /// Output directory [default: results/convergence].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: ConvergeArgs) -> Result<()> {
    let study = StudyFile::load(&a.study)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join("convergence"));
    prepare_out(&out)?;
    let pb = progress(0, a.progress.quiet, "units");
    let started = Instant::now();
    // Each phase starts the bar over.
    let result = convergence::run_and_write(&study, &out, &Bar::batched(&pb))?;
    pb.finish_and_clear();
    mark_out(&out, "converge", &a)?;
    say!("{}", result.markdown().trim_end());
    say!(
        "\nWrote convergence.json, convergence.md and timing.csv to {} ({:.0} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
