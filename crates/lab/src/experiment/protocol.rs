//! The paper's protocol (§5): learn every seed in parallel, write each run, vet every
//! rule set, then the sweep and the family, and the summary.

use std::path::Path;

use crate::experiment::family::run_family;
use crate::experiment::file::{ExperimentError, ExperimentFile};
use crate::experiment::summary::{ExperimentResult, WallTime};
use crate::experiment::sweep::{run_sweep, write_sweep};
use crate::experiment::transfer::Transfer;
use crate::experiment::transfer::{to_transfers, vet_all};
use crate::files::{self};
use std::time::Instant;

use crate::learning::RunSummary;
use crate::learning::{fine_tune, learn, learn_on, LearnOn, LearningRun};
use crate::outputs::{self, OutputError};
use crate::parallel::parallel_map;
use crate::ruleset::RuleSetFile;
use crate::vetting::{self, PhysicsTarget, Vetting};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::urdf::{self};
use gaitlab_plot::{self as plot, Trajectory};

/// The learning part of the protocol: one run per seed, in parallel, no outputs. Runs
/// that learn on physics (`learn_on = "physics"`) or are fine-tuned there use the
/// nominal robot `target`, executing commands under the experiment's controller.
pub fn learn_all(
    exp: &ExperimentFile,
    robot: &RobotSpec,
    target: &PhysicsTarget,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<LearningRun>, ExperimentError> {
    let params = exp.learning_params();
    let physics = || -> Result<_, ExperimentError> {
        Ok(target.model()?.with_controller(params.controller.clone()))
    };
    parallel_map(&exp.seeds, &|&seed| {
        let tick = &mut |_: &_| on_episode();
        let run = match exp.learn_on {
            LearnOn::Boat => learn(robot, &params, seed, exp.episodes, tick),
            LearnOn::Physics => learn_on(&mut physics()?, &params, seed, exp.episodes, tick)?,
        };
        Ok(match exp.fine_tune_episodes {
            0 => run,
            k => fine_tune(run, &mut physics()?, k, tick)?,
        })
    })
    .into_iter()
    .collect()
}

/// Progress callbacks of [`run`]: after every episode of every learning run, and after
/// every command of every vetting trial.
pub struct Progress<'a> {
    /// Called when a phase of a comparison starts: (what, units of work it will tick on
    /// `on_episode`): the calibration (transitions), then each arm (its episodes).
    pub on_arm: &'a (dyn Fn(&str, u64) + Sync),
    pub on_episode: &'a (dyn Fn() + Sync),
    /// Called once with the vetting's command budget (seeds × trials × max_steps, times
    /// 1 + the sweep's values + the family's robots) before vetting starts.
    pub on_vet_start: &'a (dyn Fn(u64) + Sync),
    pub on_command: &'a (dyn Fn() + Sync),
}

/// Run every seed, writing each run's outputs to `out/seed-<n>/` (its vetting in
/// `out/seed-<n>/vet/`) and the summary to `out/`.
pub fn run(
    exp: &ExperimentFile,
    out: &Path,
    progress: &Progress,
) -> Result<ExperimentResult, ExperimentError> {
    // Read once: the boat's robot spec and the physics model both come from this text.
    let (urdf_xml, urdf_label) = gaitlab_core::oct1b::urdf_text_or_embedded(exp.urdf.as_deref())?;
    let robot = urdf::robot_from_str(&urdf_xml, &urdf_label)?;
    let nominal = PhysicsTarget {
        urdf_xml: &urdf_xml,
        urdf_label: &urdf_label,
        overrides: &exp.set,
        physics: &exp.physics,
    };
    if exp.vet.enabled || exp.learn_on == LearnOn::Physics || exp.fine_tune_episodes > 0 {
        nominal.model()?;
    }
    let started = Instant::now();
    let runs = learn_all(exp, &robot, &nominal, progress.on_episode)?;
    let learning_s = started.elapsed().as_secs_f64();
    let (summaries, rule_sets) = write_runs(exp, &runs, &urdf_label, out)?;
    let trajs: Vec<Trajectory> = runs
        .iter()
        .map(|run| {
            let mut t = outputs::episode_trajectory(run, exp.episodes);
            t.label = format!("seed {}", run.seed);
            t
        })
        .collect();

    let mut transfers = Vec::new();
    let mut sweep = Vec::new();
    let mut family = Vec::new();
    let mut vetting_s = 0.0;
    if exp.vet.enabled {
        let per_pass = (exp.seeds.len() * exp.vet.trials * exp.task.max_steps) as u64;
        let passes = 1
            + exp.sweep.as_ref().map_or(0, |s| s.values.len()) as u64
            + exp.family.as_ref().map_or(0, |f| f.robots) as u64;
        (progress.on_vet_start)(per_pass * passes);
        let target = PhysicsTarget {
            urdf_xml: &urdf_xml,
            urdf_label: &urdf_label,
            overrides: &exp.set,
            physics: &exp.physics,
        };
        let started = Instant::now();
        transfers = vet_nominal(exp, &rule_sets, &target, out, progress.on_command)?;
        if let Some(sw) = &exp.sweep {
            sweep = run_sweep(exp, sw, &rule_sets, &target, out, progress.on_command)?;
        }
        if let Some(fam) = &exp.family {
            family = run_family(exp, fam, &rule_sets, &target, out, progress.on_command)?;
        }
        vetting_s = started.elapsed().as_secs_f64();
    }
    let result = ExperimentResult {
        name: exp.name.clone(),
        episodes: exp.episodes,
        runs: summaries,
        transfers,
        sweep,
        family,
        wall: WallTime {
            learning_s,
            vetting_s,
        },
        learned: format!(
            "on the {} model{}",
            match exp.learn_on {
                LearnOn::Boat => "boat",
                LearnOn::Physics => "physics",
            },
            match exp.fine_tune_episodes {
                0 => String::new(),
                k => format!(", then {k} on the physics model"),
            }
        ),
    };
    write_summary(exp, &result, &trajs, out)?;
    if let Some(sw) = &exp.sweep {
        write_sweep(exp, sw, &result.sweep, out)?;
    }
    Ok(result)
}

/// Learned rule sets with the JSON text of each as written (what vetting hashes).
type RuleSets = Vec<(RuleSetFile, String)>;

/// Write every learning run to `out/seed-N/`; returns the summaries and the rule sets
/// with their JSON text (what vetting hashes), in seed order.
fn write_runs(
    exp: &ExperimentFile,
    runs: &[LearningRun],
    urdf_label: &str,
    out: &Path,
) -> Result<(Vec<RunSummary>, RuleSets), ExperimentError> {
    let written = parallel_map(runs, &|run: &LearningRun| {
        let dir = out.join(format!("seed-{}", run.seed));
        outputs::write_run(&dir, run, urdf_label, &exp.trajectory_episodes)
    });
    let mut summaries = Vec::new();
    let mut rule_sets = Vec::new();
    for w in written {
        let (summary, file) = w?;
        summaries.push(summary);
        let text = file.to_json().map_err(|e| {
            OutputError::from(crate::ruleset::RuleSetError::Encode {
                path: out.join(format!("seed-{}/rules.json", file.seed)),
                message: e.to_string(),
            })
        })?;
        rule_sets.push((file, text));
    }
    Ok((summaries, rule_sets))
}

/// Vet every rule set on the nominal robot and write each vetting to `out/seed-N/vet/`.
fn vet_nominal(
    exp: &ExperimentFile,
    rule_sets: &[(RuleSetFile, String)],
    target: &PhysicsTarget,
    out: &Path,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vec<Transfer>, ExperimentError> {
    let vetted = vet_all(exp, rule_sets, target, on_command)?;
    let pairs: Vec<(&Vetting, u64)> = vetted
        .iter()
        .zip(rule_sets.iter().map(|(f, _)| f.seed))
        .collect();
    let written = parallel_map(&pairs, &|&(v, seed): &(&Vetting, u64)| {
        let dir = out.join(format!("seed-{seed}")).join("vet");
        vetting::write_vetting(&dir, v, &exp.task)
    });
    for w in written {
        w?;
    }
    Ok(to_transfers(vetted, rule_sets))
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
