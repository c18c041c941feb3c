//! `gaitlab converge`: the convergence study of the physics model's numerical settings
//! (docs/physics.md "Convergence"). Every candidate setting (time step, solver iterations,
//! PGS sweeps, joint formulation) is measured against a finer reference on Example 1,
//! on commands executed from standing, on the calibration design's moves and, when it
//! passes those, on the vetting of the paper protocol's learned rule sets; the criteria
//! are stated against the reference's own spread, measured by a finer run of it; the
//! cheapest setting meeting every criterion is named.
//!
//! Modules: `file` (the study's TOML), `measure` (one setting's measures), `report`
//! (comparison, criteria, choice, table).

mod file;
mod measure;
mod report;

use gaitlab_physics::PhysicsSpec;
use std::path::Path;

use serde::Serialize;

pub use file::{Criteria, Setting, StudyFile, StudyFileError};
pub use measure::{Example1, RuleSetRun};
pub use report::{Checks, MoveRms, SettingResult, Study, Tolerances};

use crate::protocol::learn_all;
use crate::{ExperimentError, ExperimentFile};
use gaitlab_core::action::Command;
use gaitlab_core::oct1b::EMBEDDED_URDF_LABEL;
use gaitlab_core::progress::{Phase, Progress, Silent};
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::crosscheck::sample_commands;
use gaitlab_lab::files::{self, FileError};
use gaitlab_lab::outputs::{write_csv, write_json, OutputError};
use gaitlab_lab::ruleset::{RuleSetFile, RuleSetText};
use gaitlab_lab::vetting::VetError;
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::{Overrides, PhysicsError, PhysicsParams};
use measure::{design_moves, example_1, from_standing, vet_rule_sets};
use report::{compare, Measured, SCHEMA};

/// Why a study could not run or be written.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    #[error(transparent)]
    File(#[from] StudyFileError),
    #[error("rule sets: {0}")]
    Experiment(#[from] ExperimentError),
    // Boxed: the errors are large, and a study returns them through many frames.
    #[error("{setting}: {source}")]
    Physics {
        setting: String,
        source: Box<PhysicsError>,
    },
    #[error("{setting}: {source}")]
    Vet {
        setting: String,
        source: Box<VetError>,
    },
    #[error("encoding a rule set: {0}")]
    Encode(String),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Write(#[from] FileError),
}

/// One row of `timing.csv`: what a setting's from-standing commands cost in wall-clock
/// time. The one output of a study that is not reproducible.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Timing {
    pub setting: String,
    pub simulated_s: f64,
    pub busy_s: f64,
    pub ms_per_simulated_s: f64,
    pub real_time_factor: f64,
}

/// Run `study` and write `convergence.json`, `convergence.md` and `timing.csv` to `out`.
/// `progress` hears each phase of each setting start (named, with its units) and ticks
/// per unit (a command, a move, a vetting command).
pub fn run_and_write(
    study: &StudyFile,
    out: &Path,
    progress: &dyn Progress,
) -> Result<Study, ConvergenceError> {
    let robot = RobotSpec::oct1b();
    let rule_sets = match &study.rule_sets {
        Some(path) => learn_rule_sets(path, &robot)?,
        None => Vec::new(),
    };
    let commands = sample_commands(study.commands, study.seed);
    let mut timings = Vec::new();
    let overrides = Overrides::default();
    let measure = |setting: &Setting, commands: &[Command], timings: &mut Vec<Timing>| {
        measure_setting(
            study, setting, &overrides, &robot, commands, progress, timings,
        )
    };
    let vet = |m: &mut Measured| vet_setting(m, &overrides, &rule_sets, progress);
    // The finer run measures what the reference resolves: Example 1 and the moves.
    let finer = measure(&study.finer, &[], &mut timings)?;
    let mut reference = measure(&study.reference, &commands, &mut timings)?;
    let tolerances = Tolerances::new(&study.criteria, &reference, &finer);
    if !rule_sets.is_empty() {
        vet(&mut reference)?;
    }
    let mut candidates = Vec::new();
    for c in &study.candidates {
        let mut m = measure(c, &commands, &mut timings)?;
        let cheap = compare(&m, &reference, &commands, &tolerances);
        if !rule_sets.is_empty() && (study.vet_all || cheap.checks.cheap()) {
            vet(&mut m)?;
        }
        candidates.push(compare(&m, &reference, &commands, &tolerances));
    }
    let chosen = report::choose(&candidates).map(|c| c.label.clone());
    let result = Study {
        schema: SCHEMA,
        name: study.name.clone(),
        seed: study.seed,
        commands: commands.len(),
        transitions: study.transitions,
        criteria: study.criteria,
        tolerances,
        rule_sets: study.rule_sets.as_ref().map(|p| p.display().to_string()),
        reference: compare(&reference, &reference, &commands, &tolerances),
        finer: compare(&finer, &reference, &commands, &tolerances),
        candidates,
        chosen,
    };
    write_json(&out.join("convergence.json"), &result)?;
    files::write_atomic(&out.join("convergence.md"), result.markdown().as_bytes())?;
    write_csv(&out.join("timing.csv"), &timings)?;
    Ok(result)
}

/// Learn the rule sets of the experiment file at `path` (its seeds, episodes and
/// learning parameters), without writing anything.
fn learn_rule_sets(path: &Path, robot: &RobotSpec) -> Result<Vec<RuleSetText>, ConvergenceError> {
    let exp = ExperimentFile::load(path)?;
    let overrides = Overrides::default();
    let runs = learn_all(&exp, robot, &embedded(&exp.physics, &overrides), &Silent)?;
    runs.iter()
        .map(|run| {
            RuleSetText::encode(RuleSetFile::from_run(run, EMBEDDED_URDF_LABEL))
                .map_err(|e| ConvergenceError::Encode(e.to_string()))
        })
        .collect()
}

/// The embedded robot with no overrides, under `physics`: what every setting of a study
/// is measured on.
fn embedded<'a>(physics: &'a PhysicsParams, overrides: &'a Overrides) -> PhysicsSpec<'a> {
    PhysicsSpec::embedded(overrides, physics)
}

/// Example 1, the from-standing commands and the design's moves under `setting`.
fn measure_setting(
    study: &StudyFile,
    setting: &Setting,
    overrides: &Overrides,
    robot: &RobotSpec,
    commands: &[Command],
    progress: &dyn Progress,
    timings: &mut Vec<Timing>,
) -> Result<Measured, ConvergenceError> {
    let label = setting.label();
    let physics = setting.params();
    let target = embedded(&physics, overrides);
    let err = |source| ConvergenceError::Physics {
        setting: label.clone(),
        source: Box::new(source),
    };
    let example_1 = example_1(&target).map_err(err)?;
    progress.start(
        Phase::Named(&format!("{label}: from standing")),
        commands.len() as u64,
    );
    let standing = from_standing(&target, commands, progress).map_err(err)?;
    if !commands.is_empty() {
        timings.push(Timing {
            setting: label.clone(),
            simulated_s: standing.simulated_s,
            busy_s: standing.busy_s,
            ms_per_simulated_s: 1e3 * standing.busy_s / standing.simulated_s.max(1e-9),
            real_time_factor: standing.simulated_s / standing.busy_s.max(1e-9),
        });
    }
    progress.start(
        Phase::Named(&format!("{label}: moves")),
        study.transitions as u64,
    );
    let moves = design_moves(&target, robot, study.transitions, progress).map_err(err)?;
    Ok(Measured {
        setting: *setting,
        example_1,
        standing,
        moves,
        frozen: None,
        learning: None,
    })
}

/// Vet every rule set, frozen then learning, under `m`'s setting, into `m`.
fn vet_setting(
    m: &mut Measured,
    overrides: &Overrides,
    rule_sets: &[RuleSetText],
    progress: &dyn Progress,
) -> Result<(), ConvergenceError> {
    let label = m.setting.label();
    let physics = m.setting.params();
    let target = embedded(&physics, overrides);
    let budget: u64 = rule_sets
        .iter()
        .map(|r| r.file.params.task.max_steps as u64)
        .sum();
    for (mode, slot) in [
        (Mode::Frozen, &mut m.frozen),
        (Mode::Learning, &mut m.learning),
    ] {
        progress.start(
            Phase::Named(&format!("{label}: rule sets, {mode:?}")),
            budget,
        );
        let runs = vet_rule_sets(&target, rule_sets, mode, progress).map_err(|source| {
            ConvergenceError::Vet {
                setting: label.clone(),
                source: Box::new(source),
            }
        })?;
        *slot = Some(runs);
    }
    Ok(())
}
