//! The paper's protocol (§5): learn every seed in parallel, write each run, vet every
//! rule set, then the sweep and the family, and the summary. Each seed's learning and
//! each vetting is a unit marked complete once written (`units`); a complete unit is
//! read back rather than redone (`resume`), so a resumed run writes the same bytes.

use gaitlab_physics::PhysicsSpec;
use std::path::Path;

use crate::family::family_dir;
use crate::family::{run_family, FamilyVet};
use crate::file::{ExperimentError, ExperimentFile};
use crate::part::{Part, Todo};
use crate::resume::{self, LearnedUnit};
use crate::summary::{ExperimentResult, WallTime};
use crate::sweep::{run_sweep, sweep_label, write_sweep, SweepRow};
use crate::transfer::{tick_read_back, vet_one, Transfer};
use crate::units::{vetting_hash, Units};
use gaitlab_lab::files::{self};
use std::time::Instant;

use gaitlab_core::history::falls;
use gaitlab_core::progress::{Phase, Progress};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::urdf::{self};
use gaitlab_lab::grounding::{ground, Round};
use gaitlab_lab::grounding::{CorrectionsFile, CORRECTIONS_SCHEMA};
use gaitlab_lab::learning::{fine_tune, learn, learn_on, LearnOn, LearningRun};
use gaitlab_lab::outputs::{self, OutputError};
use gaitlab_lab::provenance::{sha256_hex, Hashed};
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::units;
use gaitlab_lab::vetting::{self};
use gaitlab_plot::{self as plot, Trajectory};
use rayon::prelude::*;

/// The learning part of the protocol: one run per seed, in parallel, no outputs. Runs
/// that learn on physics (`learn_on = "physics"`) or are fine-tuned there use the
/// nominal robot `target`, executing commands under the experiment's controller.
/// `progress` ticks after every episode.
pub fn learn_all(
    exp: &ExperimentFile,
    robot: &RobotSpec,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<LearningRun>, ExperimentError> {
    let runs: Vec<_> = exp
        .seeds
        .par_iter()
        .map(|&seed| learn_seed(exp, robot, target, seed, progress).map(|(run, _)| run))
        .collect();
    runs.into_iter().collect()
}

/// The robots the grounding rounds measure on besides the nominal one (with
/// `grounding.family`): as many as the `[family]` has, drawn from its ranges with
/// another seed, so that grounding never measures a robot the family vets.
pub(crate) fn grounding_family(exp: &ExperimentFile) -> Vec<gaitlab_physics::Overrides> {
    match (&exp.family, exp.grounding.family) {
        (Some(f), true) => gaitlab_lab::Family {
            seed: f.seed.wrapping_add(GROUNDING_FAMILY_SEED),
            ..f.clone()
        }
        .members(&exp.set),
        _ => Vec::new(),
    }
}

/// Added to the family's seed for the robots grounding measures on.
pub(crate) const GROUNDING_FAMILY_SEED: u64 = 1_000_003;

/// One seed's learning run (boat or physics, then the fine-tuning).
fn learn_seed(
    exp: &ExperimentFile,
    robot: &RobotSpec,
    target: &PhysicsSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<(LearningRun, Vec<Round>), ExperimentError> {
    let params = exp.learning_params();
    let physics = || -> Result<_, ExperimentError> {
        Ok(target.model()?.with_controller(params.controller.clone()))
    };
    let run = match exp.learn_on {
        LearnOn::Boat => learn(robot, &params, seed, exp.episodes, progress),
        LearnOn::Physics => learn_on(&mut physics()?, &params, seed, exp.episodes, progress)?,
    };
    let mut run = match exp.fine_tune_episodes {
        0 => run,
        k => fine_tune(run, &mut physics()?, k, progress)?,
    };
    if exp.grounding.rounds == 0 {
        return Ok((run, Vec::new()));
    }
    let members = grounding_family(exp);
    let family: Vec<PhysicsSpec> = members.iter().map(|o| target.with_overrides(o)).collect();
    let rounds = ground(&mut run, robot, target, &family, &exp.grounding, progress)?;
    Ok((run, rounds))
}

/// Run every seed, writing each run's outputs to `out/seed-<n>/` (its vetting in
/// `out/seed-<n>/vet/`) and the summary to `out/`. `progress` ticks after every episode
/// of every learning run; then hears [`Phase::Vetting`] start, with the vetting's command
/// budget (seeds × trials × max_steps, times 1 + the sweep's values + the family's
/// robots), and ticks after every command of every vetting trial.
pub fn run(
    exp: &ExperimentFile,
    out: &Path,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    Ok(run_part(exp, out, progress, &Part::whole())?.expect("the whole run has every unit"))
}

/// Run the `part` of the experiment (`experiment::part`): its units, into the same
/// layout as the whole run; the summary, sweep and family tables only for the whole
/// run, which alone returns the result.
pub fn run_part(
    exp: &ExperimentFile,
    out: &Path,
    progress: &dyn Progress,
    part: &Part,
) -> Result<Option<ExperimentResult>, ExperimentError> {
    // Read once: the boat's robot spec and the physics model both come from this text.
    let (urdf_xml, urdf_label) = gaitlab_core::oct1b::urdf_text_or_embedded(exp.urdf.as_deref())?;
    let robot = urdf::robot_from_str(&urdf_xml, &urdf_label)?;
    let nominal = PhysicsSpec {
        urdf_xml: &urdf_xml,
        urdf_label: &urdf_label,
        overrides: &exp.set,
        physics: &exp.physics,
    };
    if exp.vet.enabled
        || exp.learn_on == LearnOn::Physics
        || exp.fine_tune_episodes > 0
        || exp.grounding.rounds > 0
    {
        nominal.model()?;
    }
    let key = resume::experiment_hash(exp, &urdf_xml);
    let started = Instant::now();
    let learned: Vec<_> = exp
        .seeds
        .par_iter()
        .enumerate()
        .map(|(i, &seed)| {
            let unit = LearningUnit {
                exp,
                key: &key,
                seed,
                out,
            };
            match part.seed_unit(i) {
                Todo::Do => unit.run(&robot, &nominal, progress).map(Some),
                Todo::Read | Todo::Skip => Ok(unit.read(part)),
            }
        })
        .collect();
    let learning_s = started.elapsed().as_secs_f64();
    let mut summaries = Vec::new();
    let mut seed_rules: Vec<Option<RuleSetText>> = Vec::new();
    let mut trajs: Vec<Trajectory> = Vec::new();
    for l in learned {
        match l? {
            Some(l) => {
                summaries.push(l.rules.file.summary.clone());
                trajs.push(l.trajectory);
                seed_rules.push(Some(l.rules));
            }
            None => seed_rules.push(None),
        }
    }
    let vetted = if exp.vet.enabled {
        vet_part(exp, &key, &seed_rules, out, part, &nominal, progress)?
    } else {
        Vetted::default()
    };
    if !part.writes_tables() {
        return Ok(None);
    }
    let result = ExperimentResult {
        name: exp.name.clone(),
        episodes: exp.episodes,
        runs: summaries,
        transfers: vetted.transfers.into_iter().flatten().collect(),
        sweep: vetted.sweep,
        family: vetted.family,
        wall: WallTime {
            learning_s,
            vetting_s: vetted.seconds,
        },
        learned: learned_how(exp),
    };
    write_summary(exp, &result, &trajs, out)?;
    if let Some(sw) = &exp.sweep {
        write_sweep(exp, sw, &result.sweep, out)?;
    }
    Ok(Some(result))
}

/// What the vetting of a part gave: the nominal transfers (`None` for a seed this part
/// did not learn), the sweep's and the family's rows, and the wall time.
#[derive(Default)]
struct Vetted {
    transfers: Vec<Option<Transfer>>,
    sweep: Vec<SweepRow>,
    family: Vec<FamilyVet>,
    seconds: f64,
}

/// Vet the part's rule sets on the nominal robot, then (once every seed is learned)
/// over the sweep and the family, announcing the whole command budget first.
fn vet_part(
    exp: &ExperimentFile,
    key: &str,
    seed_rules: &[Option<RuleSetText>],
    out: &Path,
    part: &Part,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vetted, ExperimentError> {
    let per_pass = (exp.seeds.len() * exp.vet.trials * exp.task.max_steps) as u64;
    let passes = 1
        + exp.sweep.as_ref().map_or(0, |s| s.values.len()) as u64
        + exp.family.as_ref().map_or(0, |f| f.robots) as u64;
    progress.start(Phase::Vetting, per_pass * passes);
    let started = Instant::now();
    let transfers = vet_nominal(exp, key, seed_rules, out, part, target, progress)?;
    // Every rule set of the run, if every seed is learned (the sweep and the family
    // vet them all).
    let rule_sets: Option<Vec<RuleSetText>> = seed_rules.iter().cloned().collect();
    let (mut sweep, mut family) = (Vec::new(), Vec::new());
    match &rule_sets {
        Some(rule_sets) => {
            let units = Units {
                exp,
                key,
                rule_sets,
                out,
                part,
            };
            if let Some(sw) = &exp.sweep {
                sweep = run_sweep(&units, sw, target, progress)?;
            }
            if let Some(fam) = &exp.family {
                family = run_family(&units, fam, target, progress)?;
            }
        }
        // Not every seed learned yet (another shard's): this part's sweep and family
        // units wait; the audit lists them all as missing.
        None => {
            for (j, dir) in all_seeds_units(exp, out).iter().enumerate() {
                match part.all_seeds_unit(j) {
                    Todo::Do => part.note_pending(dir),
                    Todo::Read => part.note_missing(dir),
                    Todo::Skip => {}
                }
            }
        }
    }
    Ok(Vetted {
        transfers,
        sweep,
        family,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// How the run's rule sets were learned, as the summary says it.
fn learned_how(exp: &ExperimentFile) -> String {
    format!(
        "on the {} model{}",
        match exp.learn_on {
            LearnOn::Boat => "boat",
            LearnOn::Physics => "physics",
        },
        match exp.fine_tune_episodes {
            0 => String::new(),
            k => format!(", then {k} on the physics model"),
        },
    ) + &match exp.grounding.rounds {
        0 => String::new(),
        r => format!(
            ", then {r} grounding rounds of {} episodes on the corrected boat",
            exp.grounding.episodes
        ),
    }
}

/// The directories of the units that vet every rule set, in their order: the sweep's
/// values, then the family's robots.
fn all_seeds_units(exp: &ExperimentFile, out: &Path) -> Vec<std::path::PathBuf> {
    let mut dirs: Vec<_> = exp.sweep.as_ref().map_or(Vec::new(), |sw| {
        sw.values
            .iter()
            .map(|v| out.join("sweep").join(sweep_label(sw, *v)))
            .collect()
    });
    if let Some(f) = &exp.family {
        dirs.extend((1..=f.robots).map(|k| family_dir(out, k)));
    }
    dirs
}

/// One seed's learning unit, `out/seed-N/`. Its rule set comes with its JSON text and
/// the trajectory of its last boat episode.
struct LearningUnit<'a> {
    exp: &'a ExperimentFile,
    key: &'a str,
    seed: u64,
    out: &'a Path,
}

impl LearningUnit<'_> {
    fn dir(&self) -> std::path::PathBuf {
        self.out.join(format!("seed-{}", self.seed))
    }

    fn hash(&self) -> String {
        units::inputs_hash(&[b"learning", self.key.as_bytes(), &self.seed.to_le_bytes()])
    }

    /// The unit read back if complete, else `None`, and noted missing in `part`.
    fn read(&self, part: &Part) -> Option<LearnedUnit> {
        let dir = self.dir();
        let done = units::is_complete(&dir, &self.hash())
            .then(|| resume::load_learned(&dir, self.exp.episodes))
            .flatten();
        if done.is_none() {
            part.note_missing(&dir);
        }
        done
    }

    /// The unit read back if complete, else learned, written and marked complete.
    fn run(
        &self,
        robot: &RobotSpec,
        target: &PhysicsSpec,
        progress: &dyn Progress,
    ) -> Result<LearnedUnit, ExperimentError> {
        let (exp, seed, dir, hash) = (self.exp, self.seed, self.dir(), self.hash());
        if units::is_complete(&dir, &hash) {
            if let Some(done) = resume::load_learned(&dir, exp.episodes) {
                for _ in 0..exp.episodes + exp.fine_tune_episodes + exp.grounding.episodes_total() {
                    progress.tick();
                }
                return Ok(done);
            }
        }
        let (run, rounds) = learn_seed(exp, robot, target, seed, progress)?;
        let urdf_label = target.urdf_label;
        let (_, file) = outputs::write_run(&dir, &run, urdf_label, &exp.trajectory_episodes)?;
        if !rounds.is_empty() {
            CorrectionsFile {
                schema: CORRECTIONS_SCHEMA.into(),
                gaitlab_version: env!("CARGO_PKG_VERSION").into(),
                seed,
                urdf: Hashed {
                    source: urdf_label.into(),
                    sha256: sha256_hex(target.urdf_xml.as_bytes()),
                },
                controller: run.params.controller.clone(),
                physics: target.model()?.params().clone(),
                rounds,
                corrections: run.params.boat.corrections.clone(),
                legs: (run.params.boat.motion == gaitlab_boat::legs::MotionForm::Legs)
                    .then_some(run.params.boat.legs),
            }
            .write(&dir.join("corrections.json"))
            .map_err(OutputError::from)?;
        }
        let rules = RuleSetText::encode(file).map_err(|e| {
            OutputError::from(gaitlab_lab::ruleset::RuleSetError::Encode {
                path: dir.join("rules.json"),
                message: e.to_string(),
            })
        })?;
        let mut trajectory = outputs::episode_trajectory(&run, exp.episodes);
        trajectory.label = format!("seed {seed}");
        // The falls of the episode drawn, marked in trajectories.svg as vet marks a
        // trial's.
        trajectory.falls = falls(run.steps.iter().filter(|s| s.episode == exp.episodes));
        units::mark(&dir, &format!("learning, seed {seed}"), &hash)?;
        Ok(LearnedUnit { rules, trajectory })
    }
}

/// Vet every learned rule set on the nominal robot, each a unit in `out/seed-N/vet/`
/// done by the part that learned it: read back if complete, else vetted, written and
/// marked complete. In seed order; `None` for a seed this part neither vetted nor found
/// vetted (or not learned).
fn vet_nominal(
    exp: &ExperimentFile,
    key: &str,
    seed_rules: &[Option<RuleSetText>],
    out: &Path,
    part: &Part,
    target: &PhysicsSpec,
    progress: &dyn Progress,
) -> Result<Vec<Option<Transfer>>, ExperimentError> {
    let done: Vec<_> = seed_rules
        .par_iter()
        .enumerate()
        .map(|(i, r)| {
            let seed = exp.seeds[i];
            let dir = out.join(format!("seed-{seed}")).join("vet");
            let todo = part.seed_vet_unit(i);
            if todo == Todo::Skip {
                return Ok(None);
            }
            let Some(r) = r else {
                if todo == Todo::Read {
                    part.note_missing(&dir);
                }
                return Ok(None);
            };
            let hash = vetting_hash(key, "vetting", &[r]);
            if units::is_complete(&dir, &hash) {
                let name = [("vetting.json".to_string(), seed)];
                if let Some(mut t) = resume::load_transfers(&dir, &name) {
                    tick_read_back(exp, 1, progress);
                    return Ok(Some(t.remove(0)));
                }
            }
            if todo != Todo::Do {
                part.note_missing(&dir);
                return Ok(None);
            }
            let v = vet_one(exp, r, target, progress)?;
            vetting::write_vetting(&dir, &v, &exp.task)?;
            units::mark(&dir, &format!("vetting, seed {seed}"), &hash)?;
            Ok::<_, ExperimentError>(Some(Transfer {
                seed,
                report: v.report,
            }))
        })
        .collect();
    done.into_iter().collect()
}

/// Write `summary.csv`, `summary.md` and `trajectories.svg` (the last episode of each
/// seed).
fn write_summary(
    exp: &ExperimentFile,
    result: &ExperimentResult,
    trajs: &[Trajectory],
    out: &Path,
) -> Result<(), ExperimentError> {
    outputs::write_csv(&out.join("summary.csv"), &result.rows())?;
    files::write_atomic(&out.join("summary.md"), result.markdown().as_bytes())?;
    let t = &exp.task;
    files::write_plot(
        &out.join("trajectories.svg"),
        plot::trajectories(
            &format!("{}: last episode of each seed", exp.name),
            trajs,
            (t.light_x, t.light_y),
            t.goal_radius,
        ),
    )
    .map_err(OutputError::from)?;
    Ok(())
}
