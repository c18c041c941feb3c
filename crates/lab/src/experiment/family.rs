//! `[family]`: the learned rule sets vetted on every robot of the perturbed family.

use std::path::Path;

use serde::Serialize;

use crate::experiment::file::{ExperimentError, ExperimentFile};
use crate::experiment::transfer::Transfer;
use crate::family::Family;
use crate::files::{self};
use crate::outputs::{self};
use crate::parallel::parallel_map;
use crate::ruleset::RuleSetFile;
use crate::vetting::{self, PhysicsTarget, VetError, VetSettings};
use gaitlab_physics::overrides::{self, Overrides};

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
pub struct FamilyRow {
    pub robot: usize,
    /// The robot's `--set` values, `name=value` separated by spaces.
    pub parameters: String,
    pub seed: u64,
    pub transferred: bool,
    pub reached_goal: bool,
    pub steps: usize,
    pub falls: usize,
    pub heading_drift_deg: f64,
}

/// `name=value` pairs of the overrides set, in `KNOWN` order, to 3 decimals (the exact
/// values are in each vetting.json).
pub fn overrides_label(o: &Overrides) -> String {
    overrides::KNOWN
        .iter()
        .filter_map(|(n, _)| o.get(n).map(|v| format!("{n}={v:.3}")))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Vet every rule set on every robot of the family: one flat parallel list of (robot,
/// rule set) pairs, so both cores stay busy to the end.
fn vet_family(
    exp: &ExperimentFile,
    fam: &Family,
    rules: &[(RuleSetFile, String)],
    target: &PhysicsTarget,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vec<FamilyVet>, VetError> {
    let members = fam.members(&exp.set);
    let pairs: Vec<(usize, usize)> = (0..members.len())
        .flat_map(|j| (0..rules.len()).map(move |i| (j, i)))
        .collect();
    let mut vetted = parallel_map(&pairs, &|&(j, i): &(usize, usize)| {
        let (file, text) = &rules[i];
        vetting::vet(
            file,
            text.as_bytes(),
            &format!("seed-{}/rules.json", file.seed),
            &PhysicsTarget {
                overrides: &members[j],
                ..*target
            },
            &VetSettings {
                stop_at_fall: exp.vet.stop_at_fall || fam.stop_at_fall,
                ..exp.vet.clone()
            },
            on_command,
        )
    })
    .into_iter();
    let mut out = Vec::new();
    for (j, o) in members.iter().enumerate() {
        let mut transfers = Vec::new();
        for (file, _) in rules {
            let v = vetted.next().expect("one vetting per pair")?;
            transfers.push(Transfer {
                seed: file.seed,
                report: v.report,
            });
        }
        out.push(FamilyVet {
            robot: j + 1,
            overrides: o.clone(),
            transfers,
        });
    }
    Ok(out)
}

/// Vet every rule set on every robot of the perturbed family; writes each report to
/// `out/family/robot-K/seed-N.vetting.json` and the rows to `out/family.csv`.
pub(crate) fn run_family(
    exp: &ExperimentFile,
    fam: &Family,
    rule_sets: &[(RuleSetFile, String)],
    target: &PhysicsTarget,
    out: &Path,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vec<FamilyVet>, ExperimentError> {
    let family = vet_family(exp, fam, rule_sets, target, on_command)?;
    let mut rows = Vec::new();
    for f in &family {
        let dir = out.join("family").join(format!("robot-{}", f.robot));
        for v in &f.transfers {
            files::write_atomic(
                &dir.join(format!("seed-{}.vetting.json", v.seed)),
                v.report.to_json().as_bytes(),
            )?;
            let first = v.first();
            rows.push(FamilyRow {
                robot: f.robot,
                parameters: overrides_label(&f.overrides),
                seed: v.seed,
                transferred: v.transferred(),
                reached_goal: first.is_some_and(|t| t.reached_goal),
                steps: first.map_or(0, |t| t.steps),
                falls: first.map_or(0, |t| t.falls),
                heading_drift_deg: first.map_or(f64::NAN, |t| t.heading_drift_deg),
            });
        }
    }
    outputs::write_csv(&out.join("family.csv"), &rows)?;
    Ok(family)
}
