//! `[sweep]`: the learned rule sets vetted once per value of one `--set` parameter.

use std::path::Path;

use serde::Serialize;

use crate::experiment::file::{ExperimentError, ExperimentFile, Sweep};
use crate::experiment::transfer::{
    mean_falls, median_steps_to_goal, to_transfers, vet_all, Transfer,
};
use crate::files::{self};
use crate::outputs::{self, OutputError};
use crate::ruleset::RuleSetFile;
use crate::vetting::{PhysicsTarget, TrialReport};
use gaitlab_plot::{self as plot, SweepPoint};

/// The transfer count at one value of a swept parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    pub parameter: String,
    pub value: f64,
    pub transferred: usize,
    pub reached_goal: usize,
    pub total: usize,
    /// Mean falls per trial.
    pub mean_falls: f64,
    /// Median commands to the goal of the trials that reached it.
    pub median_steps_to_goal: Option<f64>,
}

pub(crate) fn sweep_row(parameter: &str, value: f64, vetted: &[Transfer]) -> SweepRow {
    let trials: Vec<&TrialReport> = vetted.iter().flat_map(|v| &v.report.trials).collect();
    SweepRow {
        parameter: parameter.into(),
        value,
        transferred: vetted.iter().filter(|v| v.transferred()).count(),
        reached_goal: vetted
            .iter()
            .filter(|v| v.first().is_some_and(|t| t.reached_goal))
            .count(),
        total: vetted.len(),
        mean_falls: mean_falls(&trials),
        median_steps_to_goal: median_steps_to_goal(&trials),
    }
}

/// Vet every rule set once per value of the swept parameter; writes each report to
/// `out/sweep/NAME=VALUE/seed-N.vetting.json`.
pub(crate) fn run_sweep(
    exp: &ExperimentFile,
    sw: &Sweep,
    rule_sets: &[(RuleSetFile, String)],
    target: &PhysicsTarget,
    out: &Path,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRow>, ExperimentError> {
    let mut sweep = Vec::new();
    for &value in &sw.values {
        let mut o = exp.set.clone();
        o.set(&sw.parameter, value)?;
        let t = PhysicsTarget {
            overrides: &o,
            ..*target
        };
        let vetted = to_transfers(vet_all(exp, rule_sets, &t, on_command)?, rule_sets);
        let dir = out
            .join("sweep")
            .join(format!("{}={}", sw.parameter, value));
        for v in &vetted {
            files::write_atomic(
                &dir.join(format!("seed-{}.vetting.json", v.seed)),
                v.report.to_json().as_bytes(),
            )?;
        }
        sweep.push(sweep_row(&sw.parameter, value, &vetted));
    }
    Ok(sweep)
}

/// Write `sweep.csv` and `sweep.svg` (transfer against the swept value).
pub(crate) fn write_sweep(
    exp: &ExperimentFile,
    sw: &Sweep,
    rows: &[SweepRow],
    out: &Path,
) -> Result<(), ExperimentError> {
    if !rows.is_empty() {
        outputs::write_csv(&out.join("sweep.csv"), rows)?;
        let points: Vec<SweepPoint> = rows
            .iter()
            .map(|r| SweepPoint {
                value: r.value,
                transferred: r.transferred,
                total: r.total,
                reached_goal: r.reached_goal,
            })
            .collect();
        files::write_plot(
            &out.join("sweep.svg"),
            plot::transfer_sweep(
                &format!(
                    "{}: transfer to the physics model vs {}",
                    exp.name, sw.parameter
                ),
                &sw.parameter,
                &points,
            ),
        )
        .map_err(OutputError::from)?;
    }
    Ok(())
}
