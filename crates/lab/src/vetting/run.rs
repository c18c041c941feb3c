//! Running the trials on the physics model and scoring them.

use gaitlab_physics::PhysicsSpec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::provenance::{sha256_hex, Hashed};
use crate::ruleset::RuleSetFile;
use crate::vetting::cycle;
use crate::vetting::error::VetError;
use crate::vetting::prediction::boat_prediction;
use crate::vetting::report::{
    ContactStats, TrialFrames, TrialReport, Verdict, VetParameters, VetReport, VetStep, Vetting,
};
use crate::vetting::settings::{VetSettings, SCHEMA, VERDICT_RULE};
use crate::vetting::turn::total_turn;
use gaitlab_boat::BoatParams;
use gaitlab_core::action::{Command, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::progress::Progress;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::episode::run_episode_until;
use gaitlab_physics::{CommandOutcome, PhysicsError, PhysicsModel};
use rayon::prelude::*;

/// Records every observation the physics model reports, with its outcome.
struct Recorder<'a> {
    model: &'a mut PhysicsModel,
    log: Vec<(Observation, CommandOutcome)>,
}

impl Body for Recorder<'_> {
    type Error = PhysicsError;

    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, PhysicsError> {
        self.model.reset(command, pose)
    }

    fn execute(
        &mut self,
        command: &Command,
        rng: &mut dyn rand::RngCore,
    ) -> Result<Observation, PhysicsError> {
        let o = self.model.execute(command, rng)?;
        self.log.push((o.clone(), self.model.last_outcome()));
        Ok(o)
    }
}

/// Vet a rule set: `settings.trials` trials (in parallel) on the physics `target`.
/// `rules_bytes` are the exact bytes of the rule set file (hashed), `rules_source` its
/// path. `progress` ticks after every command, and for every command a trial that ended
/// early did not run: exactly trials × max_steps times.
pub fn vet(
    rules: &RuleSetFile,
    rules_bytes: &[u8],
    rules_source: &str,
    target: &PhysicsSpec,
    settings: &VetSettings,
    progress: &dyn Progress,
) -> Result<Vetting, VetError> {
    vet_with_boat(
        rules,
        rules_bytes,
        rules_source,
        target,
        settings,
        (&rules.params.boat, "rule set"),
        progress,
    )
}

/// [`vet`], with the boat model whose per-move predictions are checked against the
/// physics trials given as (parameters, where they came from).
pub fn vet_with_boat(
    rules: &RuleSetFile,
    rules_bytes: &[u8],
    rules_source: &str,
    target: &PhysicsSpec,
    settings: &VetSettings,
    boat: (&BoatParams, &str),
    progress: &dyn Progress,
) -> Result<Vetting, VetError> {
    settings.validate().map_err(VetError::Settings)?;
    // Build once up front, so that a bad URDF or override fails before any thread starts.
    let probe = target.model()?;
    let physics = probe.params().clone();
    drop(probe);
    let seed = settings.seed.unwrap_or(rules.seed);
    let task = rules.params.task.clone();
    let trials: Vec<usize> = (1..=settings.trials).collect();
    let runs: Vec<_> = trials
        .par_iter()
        .map(|&trial| run_trial(rules, target, settings, seed, trial, &task, progress))
        .collect();
    let mut reports = Vec::new();
    let mut steps = Vec::new();
    let mut traces = Vec::new();
    for r in runs {
        let (report, log, frames) = r?;
        reports.push(report);
        steps.extend(log);
        traces.extend(frames);
    }
    let cycle_screen = cycle::screen(rules, target, seed)?;
    let passed = reports.iter().filter(|t| t.passed).count();
    let reason = reports
        .iter()
        .find(|t| !t.passed)
        .map(|t| {
            if !t.reached_goal {
                format!(
                    "trial {}: did not reach the goal in {} commands ({} falls)",
                    t.trial, t.steps, t.falls
                )
            } else {
                format!(
                    "trial {}: reached the goal in {} commands but fell {} times",
                    t.trial, t.steps, t.falls
                )
            }
        })
        .unwrap_or_default();
    let parameters = VetParameters {
        physics,
        overrides: target.overrides.clone(),
        task: task.clone(),
        mode: settings.mode,
        trials: settings.trials,
        seed,
        controller: rules.params.controller.clone(),
        stop_at_fall: settings.stop_at_fall,
    };
    let report = VetReport {
        schema: SCHEMA.into(),
        gaitlab_version: env!("CARGO_PKG_VERSION").into(),
        rules: Hashed {
            source: rules_source.into(),
            sha256: sha256_hex(rules_bytes),
        },
        urdf: Hashed {
            source: target.urdf_label.into(),
            sha256: sha256_hex(target.urdf_xml.as_bytes()),
        },
        parameters_sha256: parameters.sha256(),
        parameters,
        verdict: Verdict {
            passed: passed == reports.len(),
            trials_passed: passed,
            trials: reports.len(),
            rule: VERDICT_RULE.into(),
            reason,
        },
        trials: reports,
        boat_prediction: Some(boat_prediction(
            &steps,
            &task,
            boat.0,
            &target.robot_and_model()?.0,
            boat.1,
            rules.params.controller.execution,
        )),
        cycle_screen,
    };
    Ok(Vetting {
        report,
        steps,
        traces,
    })
}

fn run_trial(
    rules: &RuleSetFile,
    target: &PhysicsSpec,
    settings: &VetSettings,
    seed: u64,
    trial: usize,
    task: &TaskParams,
    progress: &dyn Progress,
) -> Result<(TrialReport, Vec<VetStep>, Option<TrialFrames>), VetError> {
    let mut system = rules.system().map_err(VetError::RuleSet)?;
    // The rule set is vetted under the controller it learned under.
    let mut model = target
        .model()?
        .with_controller(rules.params.controller.clone());
    if settings.replay {
        model.record_frames(Some(settings.replay_frame_every as u64));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stream = (trial - 1) as u64;
    rng.set_stream(stream);
    let mut body = Recorder {
        model: &mut model,
        log: Vec::new(),
    };
    let mut records = Vec::new();
    let stop_at_fall = settings.stop_at_fall;
    let rec = run_episode_until(
        trial,
        &mut system,
        &mut body,
        task,
        settings.mode,
        &mut rng,
        &mut |s| {
            records.push(s.clone());
            progress.tick();
        },
        &|r| stop_at_fall && r.falls > 0,
    )?;
    // A trial that ended early (at the goal, or at a fall with stop-at-fall) ticks the
    // commands it did not run, so that a progress bar of trials × max_steps commands
    // fills: the budget counts each trial's max_steps, run or not.
    for _ in rec.steps..task.max_steps {
        progress.tick();
    }
    let log = std::mem::take(&mut body.log);
    let steps: Vec<VetStep> = records
        .into_iter()
        .zip(log)
        .map(|(record, (observation, outcome))| VetStep {
            trial,
            record,
            observation,
            outcome,
        })
        .collect();
    let report = trial_report(trial, stream, &rec, &steps, task, model.sim_time());
    let frames = settings.replay.then(|| TrialFrames {
        trial,
        frame_every: settings.replay_frame_every,
        links: model.link_geometry().to_vec(),
        feet: model.foot_links(),
        frames: model.take_frames(),
    });
    Ok((report, steps, frames))
}

/// Score one trial from its step log.
fn trial_report(
    trial: usize,
    stream: u64,
    rec: &gaitlab_core::history::EpisodeRecord,
    steps: &[VetStep],
    task: &TaskParams,
    simulated_time_s: f64,
) -> TrialReport {
    let start = task.start_pose();
    let mut points = vec![(start.x, start.y)];
    points.extend(steps.iter().map(|s| (s.record.x, s.record.y)));
    let distance_walked_m = points
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    let end = steps.last().map_or(start, |s| Pose {
        x: s.record.x,
        y: s.record.y,
        theta: s.record.theta,
    });
    // Cross-track distance from the line through the start and the light.
    let (lx, ly) = (task.light_x - start.x, task.light_y - start.y);
    let len = lx.hypot(ly);
    let max_lateral_deviation_m = points
        .iter()
        .map(|&(x, y)| {
            if len > 0.0 {
                ((x - start.x) * ly - (y - start.y) * lx).abs() / len
            } else {
                (x - start.x).hypot(y - start.y)
            }
        })
        .fold(0.0, f64::max);
    let mut headings = vec![start.theta];
    headings.extend(steps.iter().map(|s| s.record.theta));
    let total_turn_deg = total_turn(&headings).to_degrees();
    let turn_per_cm_deg =
        (distance_walked_m >= 1e-3).then(|| total_turn_deg / (distance_walked_m * 100.0));

    let stable: Vec<&VetStep> = steps.iter().filter(|s| s.observation.stable).collect();
    let mut per_leg = [0.0; N_LEGS];
    let (mut agree, mut mismatched, mut feet) = (0usize, 0usize, 0usize);
    for s in &stable {
        let mut any = false;
        for (leg, slot) in per_leg.iter_mut().enumerate() {
            let touches = s.observation.contacts[leg];
            if touches {
                *slot += 1.0;
                feet += 1;
            }
            if touches == s.record.command.0[leg].is_down() {
                agree += 1;
            } else {
                any = true;
            }
        }
        mismatched += any as usize;
    }
    let n = stable.len();
    let frac = |x: f64| if n == 0 { 0.0 } else { x / n as f64 };
    for v in per_leg.iter_mut() {
        *v = frac(*v);
    }
    let min_margin_m = stable
        .iter()
        .filter_map(|s| s.observation.margin)
        .reduce(f64::min);
    let falls = rec.falls as usize;
    TrialReport {
        trial,
        stream,
        passed: rec.reached_goal && falls == 0,
        reached_goal: rec.reached_goal,
        steps: rec.steps,
        steps_to_goal: rec.reached_goal.then_some(rec.steps),
        falls,
        tipped: steps.iter().filter(|s| s.outcome.fell).count(),
        backward_steps: (rec.punishments - rec.falls) as usize,
        forward_steps: rec.sub_rewards as usize,
        contacts: ContactStats {
            stable_steps: n,
            mean_feet_in_contact: frac(feet as f64),
            agreement: if n == 0 {
                0.0
            } else {
                agree as f64 / (n * N_LEGS) as f64
            },
            steps_with_mismatch: mismatched,
            per_leg,
        },
        min_margin_m,
        distance_walked_m,
        displacement_m: (end.x - start.x).hypot(end.y - start.y),
        final_distance_to_light_m: task.distance_to_light(&end),
        total_turn_deg,
        turn_per_cm_deg,
        max_lateral_deviation_m,
        simulated_time_s,
        rules_at_end: rec.rules,
    }
}
