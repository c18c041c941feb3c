//! `[family]`: the learned rule sets vetted on every robot of the perturbed family.

use gaitlab_physics::PhysicsSpec;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::Serialize;

use crate::file::ExperimentError;
use crate::part::Todo;
use crate::resume;
use crate::transfer::{tick_read_back, Transfer};
use crate::units::Units;
use gaitlab_core::progress::Progress;
use gaitlab_lab::files::{self};
use gaitlab_lab::outputs::{self};
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::units;
use gaitlab_lab::vetting::{self, VetSettings};
use gaitlab_lab::Family;
use gaitlab_physics::overrides::{self, Overrides};
use rayon::prelude::*;

/// The vetting of every rule set on one robot of the perturbed family.
#[derive(Clone, Debug)]
pub struct FamilyVet {
    /// 1-based.
    pub robot: usize,
    pub overrides: Overrides,
    /// In seed order.
    pub transfers: Vec<Transfer>,
}

/// A row of `family.csv`: one rule set on one perturbed robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct FamilyRow {
    pub robot: usize,
    /// The robot's `--set` values, `name=value` separated by spaces.
    pub parameters: String,
    pub seed: u64,
    pub transferred: bool,
    pub reached_goal: bool,
    pub steps: usize,
    pub falls: usize,
    /// The first trial's unwrapped total turn and turn per cm walked (docs/transfer.md).
    pub total_turn_deg: f64,
    pub turn_per_cm_deg: Option<f64>,
}

/// `name=value` pairs of the overrides set, in `KNOWN` order, to 3 decimals (the exact
/// values are in each vetting.json).
pub(crate) fn overrides_label(o: &Overrides) -> String {
    overrides::KNOWN
        .iter()
        .filter_map(|(n, _)| o.get(n).map(|v| format!("{n}={v:.3}")))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The directory of the family's unit on robot `k` (1-based).
pub(crate) fn family_dir(out: &Path, k: usize) -> PathBuf {
    out.join("family").join(format!("robot-{k}"))
}

/// Vet every rule set on every robot of the family, each robot a unit
/// (`out/family/robot-K/`, a report `seed-N.vetting.json` per rule set): complete robots
/// are read back; the others' (robot, rule set) pairs are vetted in one flat parallel
/// list, so both cores stay busy to the end, each report written as it is done and a
/// robot marked complete when its last report is written.
fn vet_family(
    u: &Units,
    fam: &Family,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<FamilyVet>, ExperimentError> {
    let exp = u.exp;
    let rules = u.rule_sets;
    let members = fam.members(&exp.set);
    let all: Vec<_> = rules.iter().collect();
    let names: Vec<(String, u64)> = rules
        .iter()
        .map(|r| (format!("seed-{}.vetting.json", r.file.seed), r.file.seed))
        .collect();
    let dir = |j: usize| family_dir(u.out, j + 1);
    // The family's units follow the sweep's in the part's numbering.
    let first = exp.sweep.as_ref().map_or(0, |sw| sw.values.len());
    let todo = |j: usize| u.part.all_seeds_unit(first + j);
    let hash = |j: usize| {
        let o = serde_json::to_string(&members[j]).expect("overrides serialize");
        u.hash(&format!("family robot {} {o}", j + 1), &all)
    };
    let mut done: Vec<Option<Vec<Transfer>>> = (0..members.len())
        .map(|j| {
            if todo(j) == Todo::Skip {
                return None;
            }
            let read = units::is_complete(&dir(j), &hash(j))
                .then(|| resume::load_transfers(&dir(j), &names))
                .flatten();
            if read.is_none() && todo(j) == Todo::Read {
                u.part.note_missing(&dir(j));
            }
            read
        })
        .collect();
    for robot in done.iter().flatten() {
        tick_read_back(exp, robot.len(), progress);
    }
    let pairs: Vec<(usize, usize)> = (0..members.len())
        .filter(|&j| done[j].is_none() && todo(j) == Todo::Do)
        .flat_map(|j| (0..rules.len()).map(move |i| (j, i)))
        .collect();
    // Reports still to write per robot: the worker that writes a robot's last marks it.
    let left: Vec<Mutex<usize>> = (0..members.len())
        .map(|_| Mutex::new(rules.len()))
        .collect();
    let vetted: Vec<_> = pairs
        .par_iter()
        .map(|&(j, i): &(usize, usize)| {
            let RuleSetText { file, text } = &rules[i];
            let v = vetting::vet(
                file,
                text.as_bytes(),
                &format!("seed-{}/rules.json", file.seed),
                &target.with_overrides(&members[j]),
                &VetSettings {
                    stop_at_fall: exp.vet.stop_at_fall || fam.stop_at_fall,
                    // Only the family's reports are written (no traces): recording frames
                    // for every robot would cost memory for nothing.
                    replay: false,
                    ..exp.vet.clone()
                },
                progress,
            )?;
            files::write_atomic(&dir(j).join(&names[i].0), v.report.to_json().as_bytes())?;
            let mut n = left[j].lock().expect("no worker panics holding the lock");
            *n -= 1;
            if *n == 0 {
                units::mark(&dir(j), &format!("family, robot {}", j + 1), &hash(j))?;
            }
            Ok::<_, ExperimentError>(Transfer {
                seed: file.seed,
                report: v.report,
            })
        })
        .collect();
    let mut vetted = vetted.into_iter();
    for (j, slot) in done.iter_mut().enumerate() {
        if slot.is_none() && todo(j) == Todo::Do {
            let mut transfers = Vec::new();
            for _ in rules {
                transfers.push(vetted.next().expect("one vetting per pair")?);
            }
            *slot = Some(transfers);
        }
    }
    // The robots of this part read back or vetted, in order (every robot in the whole
    // run).
    Ok(members
        .iter()
        .zip(done)
        .enumerate()
        .filter_map(|(j, (o, transfers))| {
            Some(FamilyVet {
                robot: j + 1,
                overrides: o.clone(),
                transfers: transfers?,
            })
        })
        .collect())
}

/// Vet every rule set on every robot of the perturbed family (each report in
/// `out/family/robot-K/seed-N.vetting.json`) and write the rows to `out/family.csv`.
pub(crate) fn run_family(
    u: &Units,
    fam: &Family,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<FamilyVet>, ExperimentError> {
    let family = vet_family(u, fam, target, progress)?;
    let mut rows = Vec::new();
    for f in &family {
        for v in &f.transfers {
            let first = v.first();
            rows.push(FamilyRow {
                robot: f.robot,
                parameters: overrides_label(&f.overrides),
                seed: v.seed,
                transferred: v.transferred(),
                reached_goal: first.is_some_and(|t| t.reached_goal),
                steps: first.map_or(0, |t| t.steps),
                falls: first.map_or(0, |t| t.falls),
                total_turn_deg: first.map_or(f64::NAN, |t| t.total_turn_deg),
                turn_per_cm_deg: first.and_then(|t| t.turn_per_cm_deg),
            });
        }
    }
    if u.part.writes_tables() {
        outputs::write_csv(&u.out.join("family.csv"), &rows)?;
    }
    Ok(family)
}
