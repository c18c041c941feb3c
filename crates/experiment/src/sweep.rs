//! `[sweep]`: the learned rule sets vetted once per value of one `--set` parameter.

use gaitlab_physics::PhysicsSpec;
use std::path::Path;

use serde::Serialize;

use crate::file::{ExperimentError, ExperimentFile, Sweep};
use crate::part::Todo;
use crate::resume;
use crate::transfer::{
    mean_falls, median_steps_to_goal, tick_read_back, to_transfers, vet_all, Transfer,
};
use crate::units::Units;
use gaitlab_core::progress::Progress;
use gaitlab_lab::files::{self};
use gaitlab_lab::outputs::{self, OutputError};
use gaitlab_lab::units;
use gaitlab_lab::vetting::TrialReport;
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

/// Vet every rule set once per value of the swept parameter; each value is a unit,
/// `out/sweep/NAME=VALUE/` with a report `seed-N.vetting.json` per rule set: read back
/// if complete, else vetted, written and marked complete (the part's units only: the
/// rows are those of the values read or vetted).
pub(crate) fn run_sweep(
    u: &Units,
    sw: &Sweep,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<SweepRow>, ExperimentError> {
    let exp = u.exp;
    let mut sweep = Vec::new();
    for (j, &value) in sw.values.iter().enumerate() {
        let todo = u.part.all_seeds_unit(j);
        if todo == Todo::Skip {
            continue;
        }
        let label = sweep_label(sw, value);
        let dir = u.out.join("sweep").join(&label);
        let names: Vec<(String, u64)> = u
            .rule_sets
            .iter()
            .map(|r| (format!("seed-{}.vetting.json", r.file.seed), r.file.seed))
            .collect();
        let all: Vec<_> = u.rule_sets.iter().collect();
        let hash = u.hash(&format!("sweep {label} {:?}", value.to_bits()), &all);
        let loaded = units::is_complete(&dir, &hash)
            .then(|| resume::load_transfers(&dir, &names))
            .flatten();
        let vetted = match loaded {
            Some(v) => {
                tick_read_back(exp, v.len(), progress);
                v
            }
            None if todo == Todo::Read => {
                u.part.note_missing(&dir);
                continue;
            }
            None => {
                let mut o = exp.set.clone();
                o.set(&sw.parameter, value)?;
                let t = target.with_overrides(&o);
                let vetted = to_transfers(vet_all(exp, u.rule_sets, &t, progress)?, u.rule_sets);
                for v in &vetted {
                    files::write_atomic(
                        &dir.join(format!("seed-{}.vetting.json", v.seed)),
                        v.report.to_json().as_bytes(),
                    )?;
                }
                units::mark(&dir, &format!("sweep, {label}"), &hash)?;
                vetted
            }
        };
        sweep.push(sweep_row(&sw.parameter, value, &vetted));
    }
    Ok(sweep)
}

/// The directory name of the sweep's unit at `value`, `NAME=VALUE`.
pub(crate) fn sweep_label(sw: &Sweep, value: f64) -> String {
    format!("{}={}", sw.parameter, value)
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
