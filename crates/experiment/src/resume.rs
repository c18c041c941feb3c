//! An experiment's output directory and resuming it (docs/decisions.md §10). The directory records which experiment it holds
//! (`gaitlab-run.json`: the hash of the experiment as run, flags applied, and of its
//! URDF); every unit (a seed's learning, its vetting, the sweep at one value, the family
//! on one robot) is marked complete by `units`. A run into a directory that holds an
//! earlier run is refused unless resumed; resuming skips the complete units, reading
//! their results back from their files, and redoes the rest, so that the outputs are
//! byte for byte those of an uninterrupted run.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::file::{ExperimentError, ExperimentFile};
use crate::transfer::Transfer;
use gaitlab_core::history::{falls, path, StepRecord};
use gaitlab_lab::files::{self, FileError};
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::units;
use gaitlab_lab::vetting::VetReport;
use gaitlab_plot::Trajectory;

/// The run record's file name, in the experiment's output directory.
pub(crate) const RUN_RECORD: &str = "gaitlab-run.json";
const SCHEMA: &str = "gaitlab-run/1";

/// `gaitlab-run.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunRecord {
    schema: String,
    command: String,
    /// [`experiment_hash`] of the experiment as run.
    experiment_sha256: String,
    /// Units of work of the run ([`unit_count`]).
    units: usize,
}

/// What identifies an experiment run: the experiment as run (the file with `--seeds`,
/// `--set` and `--boat-params` applied) and the text of its URDF.
pub(crate) fn experiment_hash(exp: &ExperimentFile, urdf_xml: &str) -> String {
    let json = serde_json::to_string(exp).expect("an experiment serializes");
    units::inputs_hash(&[b"experiment", json.as_bytes(), urdf_xml.as_bytes()])
}

/// Units of work of an experiment: per arm, a learning run per seed and, when it vets, a
/// vetting per seed, one per value of the sweep and one per robot of the family. (A
/// comparison's calibration is not one: it is redone on resume.)
pub fn unit_count(exp: &ExperimentFile) -> usize {
    let vet = if exp.vet.enabled {
        exp.seeds.len()
            + exp.sweep.as_ref().map_or(0, |s| s.values.len())
            + exp.family.as_ref().map_or(0, |f| f.robots)
    } else {
        0
    };
    (exp.seeds.len() + vet) * exp.arms.len().max(1)
}

/// Units marked complete under `out`.
pub fn complete_units(out: &Path) -> usize {
    units::count_markers(out)
}

fn refuse(out: &Path, message: String) -> ExperimentError {
    ExperimentError::Invalid {
        path: out.to_path_buf(),
        message,
    }
}

/// How a process enters an experiment's output directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entry {
    /// The whole run: a new or empty directory, or (`resume`) an earlier run continued.
    Run { resume: bool },
    /// A shard (`--shard K/N`): new, empty, or holding this run, whose complete units
    /// it keeps. Other shards may be writing it at the same time, so no temporary file
    /// is removed (a unit's are ignored until it is complete; docs/cluster.md).
    Shard,
    /// The merge: the directory must hold this run; the shards are done, so the
    /// temporary files of killed writes are removed.
    Merge,
}

/// Make `out` ready for a run of `exp`: a missing or empty directory gets the run
/// record; one that holds an earlier run of the same experiment is continued when
/// resumed, a shard or the merge (its leftover temporary files removed, but by a
/// shard) and refused otherwise; anything else is refused. Nothing is deleted but
/// temporary files of killed writes.
pub fn prepare(out: &Path, exp: &ExperimentFile, entry: Entry) -> Result<(), ExperimentError> {
    let (xml, _) = gaitlab_core::oct1b::urdf_text_or_embedded(exp.urdf.as_deref())?;
    let hash = experiment_hash(exp, &xml);
    let record = RunRecord {
        schema: SCHEMA.into(),
        command: "experiment".into(),
        experiment_sha256: hash.clone(),
        units: unit_count(exp),
    };
    let empty = match std::fs::read_dir(out) {
        // A shard starting beside another may see that one's run record half-written,
        // a temporary file: such a directory is still new to it.
        Ok(entries) => entries
            .flatten()
            .all(|e| entry == Entry::Shard && units::is_temp(&e.file_name().to_string_lossy())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(source) => {
            return Err(FileError::Read {
                path: out.to_path_buf(),
                error: source,
            }
            .into())
        }
    };
    if empty && entry == Entry::Merge {
        return Err(refuse(
            out,
            format!("there is nothing to merge: the directory holds no run (run the shards into it first: gaitlab experiment FILE --out {} --shard K/N)", out.display()),
        ));
    }
    if !empty {
        let found = files::read_to_string(&out.join(RUN_RECORD))
            .ok()
            .and_then(|t| serde_json::from_str::<RunRecord>(&t).ok())
            .filter(|r| r.schema == SCHEMA);
        let Some(found) = found else {
            return Err(refuse(
                out,
                format!(
                    "the output directory is not empty and holds no {RUN_RECORD} of an experiment run; remove it or choose another --out (nothing in it was changed)"
                ),
            ));
        };
        if found.experiment_sha256 != hash {
            return Err(refuse(
                out,
                "the output directory holds a run of a different experiment (another file, or other --seeds, --set or --boat-params, or another URDF); choose another --out, or remove it (nothing in it was changed)".into(),
            ));
        }
        if entry == (Entry::Run { resume: false }) {
            return Err(refuse(
                out,
                format!(
                    "the output directory holds an earlier run of this experiment ({} of {} units complete); add --resume to continue it (complete units are kept), or remove it or choose another --out (nothing in it was changed)",
                    complete_units(out),
                    found.units
                ),
            ));
        }
        if entry != Entry::Shard {
            units::remove_temps(out)?;
        }
    }
    let mut json = serde_json::to_string_pretty(&record).expect("the record serializes");
    json.push('\n');
    files::write_atomic(&out.join(RUN_RECORD), json.as_bytes())?;
    Ok(())
}

/// A complete learning unit read back: the rule set as written (the summary is in it)
/// and the last boat episode's trajectory (for `trajectories.svg`).
pub(crate) struct LearnedUnit {
    pub rules: RuleSetText,
    pub trajectory: Trajectory,
}

/// Read a complete learning unit from `dir`; `None` if its files do not read back (the
/// unit is then redone).
pub(crate) fn load_learned(dir: &Path, episode: usize) -> Option<LearnedUnit> {
    let rules_path = dir.join("rules.json");
    let text = files::read_to_string(&rules_path).ok()?;
    let rules = RuleSetText::parse(text, &rules_path).ok()?;
    let file = &rules.file;
    let mut reader = csv::Reader::from_path(dir.join("steps.csv")).ok()?;
    let mut steps = Vec::new();
    for row in reader.deserialize::<StepRecord>() {
        let s = row.ok()?;
        if s.episode == episode {
            steps.push(s);
        }
    }
    let trajectory = Trajectory {
        label: format!("seed {}", file.seed),
        points: path(file.params.task.start_pose(), &steps),
        falls: falls(&steps),
    };
    Some(LearnedUnit { rules, trajectory })
}

/// Read the vetting reports `names` of a complete unit in `dir`, as transfers of `seeds`.
pub(crate) fn load_transfers(
    dir: &Path,
    names_and_seeds: &[(String, u64)],
) -> Option<Vec<Transfer>> {
    names_and_seeds
        .iter()
        .map(|(name, seed)| {
            let p: PathBuf = dir.join(name);
            let text = files::read_to_string(&p).ok()?;
            let report = VetReport::from_json(&text, &p).ok()?;
            Some(Transfer {
                seed: *seed,
                report,
            })
        })
        .collect()
}
