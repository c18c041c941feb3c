//! Vetting (docs/decisions.md §1, §6): a learned rule set's trial motion on the physics model,
//! the verdict, and the vetting report that deployment checks.
//!
//! "During the trial motion the robot is governed by the same classifier system with the
//! same parameters" (paper §5): each trial starts from the rule set as learned, runs the
//! one episode loop on a [`PhysicsModel`] in the rule set's own arena, learning on (or
//! frozen), and is scored on what the physics model saw: goal, falls, foot contacts,
//! distance and heading drift. The report carries SHA-256 hashes of the exact rule set
//! bytes, the URDF text and the parameters, so that a deployment can refuse anything that
//! changed after vetting.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::files;
use crate::outputs::OutputError;
use crate::parallel::parallel_map;
use crate::provenance::{sha256_hex, Hashed};
use crate::ruleset::RuleSetFile;
use gaitlab_boat::boat::BoatParams;
use gaitlab_core::action::{Command, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::history::StepRecord;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_physics::Overrides;
use gaitlab_physics::{CommandOutcome, PhysicsError, PhysicsModel, PhysicsParams};
use gaitlab_plot::{self as plot, Trajectory};

/// Schema tag of the vetting report.
pub const SCHEMA: &str = "gaitlab.vetting/1";

/// The verdict rule, as stated in every report.
pub const VERDICT_RULE: &str = "a trial passes when the robot reaches the goal within the \
task's max_steps commands and no command ends in a fall (a configuration the physics model \
finds statically unstable: tipped over, fewer than three feet in contact, or the centre of \
mass outside their support polygon); the rule set passes when every trial passes";

/// How rule sets are vetted (the `[vet]` table of an experiment file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VetSettings {
    /// Vet the learned rule sets on the physics model at all. Default true.
    pub enabled: bool,
    /// Trials per rule set. Default 1 (the paper runs each rule set once on the robot).
    pub trials: usize,
    /// `learning` (default, as the paper) or `frozen`.
    pub mode: Mode,
    /// Seed of the trials' random streams. Default: the rule set's own seed. Trial k
    /// (from 1) uses ChaCha8 stream k−1 of it, so trial 1 replays the boat trial's
    /// random choices.
    pub seed: Option<u64>,
}

impl Default for VetSettings {
    fn default() -> Self {
        VetSettings {
            enabled: true,
            trials: 1,
            mode: Mode::Learning,
            seed: None,
        }
    }
}

impl VetSettings {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.trials == 0 {
            return Err("vet.trials must be at least 1".into());
        }
        Ok(())
    }
}

/// The robot a rule set is vetted on: URDF text with where it came from, the `--set`
/// overrides and the physics parameters (before overrides).
#[derive(Clone, Copy, Debug)]
pub struct PhysicsTarget<'a> {
    pub urdf_xml: &'a str,
    pub urdf_label: &'a str,
    pub overrides: &'a Overrides,
    pub physics: &'a PhysicsParams,
}

impl PhysicsTarget<'_> {
    /// Build the physics model (checks the URDF, the overrides and the parameters).
    pub fn model(&self) -> Result<PhysicsModel, PhysicsError> {
        Ok(self.robot_and_model()?.1)
    }

    /// The robot spec of the overridden robot, with its physics model.
    pub fn robot_and_model(
        &self,
    ) -> Result<(gaitlab_core::robot::RobotSpec, PhysicsModel), PhysicsError> {
        PhysicsModel::with_overrides(
            self.urdf_xml,
            self.urdf_label,
            self.overrides,
            self.physics.clone(),
        )
    }
}

/// Everything besides the rule set and the URDF that decided the outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VetParameters {
    /// Physics parameters in effect (overrides applied).
    pub physics: PhysicsParams,
    /// The `--set` overrides as given.
    pub overrides: Overrides,
    /// The arena (the rule set's own).
    pub task: TaskParams,
    pub mode: Mode,
    pub trials: usize,
    /// Seed of the trials' random streams.
    pub seed: u64,
}

impl VetParameters {
    /// SHA-256 of the parameters' compact JSON (field order fixed by the struct).
    pub fn sha256(&self) -> String {
        let json = serde_json::to_string(self).expect("parameters serialize");
        sha256_hex(json.as_bytes())
    }
}

/// The verdict with the rule that gave it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Verdict {
    pub passed: bool,
    pub trials_passed: usize,
    pub trials: usize,
    pub rule: String,
    /// Why it failed (first failing trial), empty when it passed.
    pub reason: String,
}

/// Foot contacts over the stable steps of a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactStats {
    /// Steps that ended statically stable (the ones counted here).
    pub stable_steps: usize,
    /// Mean number of feet in contact.
    pub mean_feet_in_contact: f64,
    /// Fraction of (step, leg) pairs where the foot touches the ground exactly when its
    /// code is 1 or 2.
    pub agreement: f64,
    /// Steps with at least one foot disagreeing with its code.
    pub steps_with_mismatch: usize,
    /// Fraction of stable steps each foot touched the ground, leg order L1..L4 R1..R4.
    pub per_leg: [f64; N_LEGS],
}

/// The figures of one trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialReport {
    /// Trial number, from 1.
    pub trial: usize,
    /// ChaCha8 stream of the seed this trial used.
    pub stream: u64,
    pub passed: bool,
    pub reached_goal: bool,
    /// Commands executed.
    pub steps: usize,
    /// Commands to the goal, if reached.
    pub steps_to_goal: Option<usize>,
    /// Commands that ended statically unstable (the robot was set back each time).
    pub falls: usize,
    /// Of those, the ones where the robot physically tipped over.
    pub tipped: usize,
    /// Commands that took the robot away from the light.
    pub backward_steps: usize,
    /// Commands that brought it closer.
    pub forward_steps: usize,
    pub contacts: ContactStats,
    /// Smallest static stability margin over the stable steps, m.
    pub min_margin_m: Option<f64>,
    /// Path length of the body centre, m.
    pub distance_walked_m: f64,
    /// Straight-line distance from start to end, m.
    pub displacement_m: f64,
    /// Distance from the end pose to the light, m.
    pub final_distance_to_light_m: f64,
    /// Final heading minus starting heading, degrees (positive: turned left).
    pub heading_drift_deg: f64,
    /// Largest distance of the body centre from the start–light line, m.
    pub max_lateral_deviation_m: f64,
    /// Simulated time of the trial, s.
    pub simulated_time_s: f64,
    /// Rules at the end of the trial.
    pub rules_at_end: usize,
}

/// The vetting report (docs/decisions.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VetReport {
    pub schema: String,
    pub gaitlab_version: String,
    pub rules: Hashed,
    pub urdf: Hashed,
    pub parameters: VetParameters,
    pub parameters_sha256: String,
    pub verdict: Verdict,
    pub trials: Vec<TrialReport>,
    /// How well a boat model predicts the moves the physics robot made in these trials
    /// (the reality gap along the trials). Not part of the verdict.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boat_prediction: Option<BoatPrediction>,
}

/// The boat model's per-move prediction error over every stable move of the trials:
/// eqs (16)–(22) from the configuration before to the one commanded, against the body's
/// measured displacement and rotation in the frame it started the move in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoatPrediction {
    /// Where the parameters came from: "rule set" (the boat it learned on) or a file.
    pub source: String,
    pub p: f64,
    pub q: f64,
    pub c_v: f64,
    pub c_theta: f64,
    pub moves: usize,
    pub rms_error_dv_cm: f64,
    pub rms_error_dtheta_deg: f64,
    /// Measured sideways motion, which the boat never predicts.
    pub rms_lateral_cm: f64,
    /// Mean predicted minus measured Δv and Δθ: a boat that overestimates is positive.
    pub mean_error_dv_cm: f64,
    pub mean_error_dtheta_deg: f64,
}

/// Squared and signed errors of the boat's predictions over one trial's stable moves.
#[derive(Clone, Copy, Debug, Default)]
struct PredictionSums {
    n: usize,
    sq_v: f64,
    sq_t: f64,
    sq_lat: f64,
    sum_v: f64,
    sum_t: f64,
}

fn prediction_sums(steps: &[VetStep], task: &TaskParams, boat: &BoatParams) -> PredictionSums {
    let mut acc = PredictionSums::default();
    let mut prev_cmd = task.start_command;
    let mut prev = task.start_pose();
    for s in steps {
        let now = Pose {
            x: s.record.x,
            y: s.record.y,
            theta: s.record.theta,
        };
        if s.observation.stable {
            let m = gaitlab_boat::boat::motion(&prev_cmd, &s.record.command, boat);
            let d = prev.displacement_to(&now);
            let (ev, et) = (m.dv_cm - d.forward_cm, m.dtheta_deg - d.rotation_deg);
            acc.n += 1;
            acc.sq_v += ev * ev;
            acc.sq_t += et * et;
            acc.sq_lat += d.lateral_cm * d.lateral_cm;
            acc.sum_v += ev;
            acc.sum_t += et;
            prev_cmd = s.record.command;
        }
        // After a fall the robot is set back; the next move starts where it was put.
        prev = now;
    }
    acc
}

/// The boat's prediction error over all trials of a vetting.
pub fn boat_prediction(
    steps: &[VetStep],
    task: &TaskParams,
    boat: &BoatParams,
    source: &str,
) -> BoatPrediction {
    let mut a = PredictionSums::default();
    for trial in steps.chunk_by(|x, y| x.trial == y.trial) {
        let t = prediction_sums(trial, task, boat);
        a.n += t.n;
        a.sq_v += t.sq_v;
        a.sq_t += t.sq_t;
        a.sq_lat += t.sq_lat;
        a.sum_v += t.sum_v;
        a.sum_t += t.sum_t;
    }
    let n = a.n.max(1) as f64;
    BoatPrediction {
        source: source.into(),
        p: boat.p,
        q: boat.q,
        c_v: boat.c_v,
        c_theta: boat.c_theta,
        moves: a.n,
        rms_error_dv_cm: (a.sq_v / n).sqrt(),
        rms_error_dtheta_deg: (a.sq_t / n).sqrt(),
        rms_lateral_cm: (a.sq_lat / n).sqrt(),
        mean_error_dv_cm: a.sum_v / n,
        mean_error_dtheta_deg: a.sum_t / n,
    }
}

/// One command of a trial on the physics model (the step log).
#[derive(Clone, Debug, PartialEq)]
pub struct VetStep {
    pub trial: usize,
    pub record: StepRecord,
    pub observation: Observation,
    pub outcome: CommandOutcome,
}

/// A finished vetting: the report and the step log of every trial.
#[derive(Clone, Debug)]
pub struct Vetting {
    pub report: VetReport,
    pub steps: Vec<VetStep>,
}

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
/// path. `on_command` is called after every command (progress bars).
pub fn vet(
    rules: &RuleSetFile,
    rules_bytes: &[u8],
    rules_source: &str,
    target: &PhysicsTarget,
    settings: &VetSettings,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vetting, PhysicsError> {
    vet_with_boat(
        rules,
        rules_bytes,
        rules_source,
        target,
        settings,
        (&rules.params.boat, "rule set"),
        on_command,
    )
}

/// [`vet`], with the boat model whose per-move predictions are checked against the
/// physics trials given as (parameters, where they came from).
pub fn vet_with_boat(
    rules: &RuleSetFile,
    rules_bytes: &[u8],
    rules_source: &str,
    target: &PhysicsTarget,
    settings: &VetSettings,
    boat: (&BoatParams, &str),
    on_command: &(dyn Fn() + Sync),
) -> Result<Vetting, PhysicsError> {
    settings
        .validate()
        .map_err(|message| PhysicsError::Params { message })?;
    // Build once up front, so that a bad URDF or override fails before any thread starts.
    let probe = target.model()?;
    let physics = probe.params().clone();
    drop(probe);
    let seed = settings.seed.unwrap_or(rules.seed);
    let task = rules.params.task.clone();
    let trials: Vec<usize> = (1..=settings.trials).collect();
    let runs = parallel_map(&trials, &|&trial| {
        run_trial(rules, target, settings.mode, seed, trial, &task, on_command)
    });
    let mut reports = Vec::new();
    let mut steps = Vec::new();
    for r in runs {
        let (report, log) = r?;
        reports.push(report);
        steps.extend(log);
    }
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
        boat_prediction: Some(boat_prediction(&steps, &task, boat.0, boat.1)),
    };
    Ok(Vetting { report, steps })
}

fn run_trial(
    rules: &RuleSetFile,
    target: &PhysicsTarget,
    mode: Mode,
    seed: u64,
    trial: usize,
    task: &TaskParams,
    on_command: &(dyn Fn() + Sync),
) -> Result<(TrialReport, Vec<VetStep>), PhysicsError> {
    let mut system = rules.system().map_err(|message| PhysicsError::Params {
        message: format!("rule set: {message}"),
    })?;
    let mut model = target.model()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stream = (trial - 1) as u64;
    rng.set_stream(stream);
    let mut body = Recorder {
        model: &mut model,
        log: Vec::new(),
    };
    let mut records = Vec::new();
    let rec = run_episode(
        trial,
        &mut system,
        &mut body,
        task,
        mode,
        &mut rng,
        &mut |s| {
            records.push(s.clone());
            on_command();
        },
    )?;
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
    Ok((report, steps))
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
    let drift = (end.theta - start.theta).to_degrees();
    // Wrap to (−180°, 180°].
    let heading_drift_deg = drift - 360.0 * ((drift + 180.0) / 360.0).ceil() + 360.0;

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
        heading_drift_deg,
        max_lateral_deviation_m,
        simulated_time_s,
        rules_at_end: rec.rules,
    }
}

impl VetReport {
    /// The report as pretty JSON ending in a newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("the report serializes");
        s.push('\n');
        s
    }

    /// Parse a report; `path` names it in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, String> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| format!("{}: not a vetting report: {e}", path.display()))?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            found => {
                return Err(format!(
                    "{}: schema {found:?} is not supported (expected {SCHEMA:?})",
                    path.display()
                ))
            }
        }
        serde_json::from_value(value).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// One line: verdict and the first trial's figures.
    pub fn headline(&self) -> String {
        let v = &self.verdict;
        let t = self.trials.first();
        format!(
            "{}: {} of {} trials pass{}",
            if v.passed { "PASS" } else { "FAIL" },
            v.trials_passed,
            v.trials,
            t.map_or(String::new(), |t| format!(
                "; trial 1: {} in {} commands, {} falls ({} tipped), drift {:+.1}°, walked {:.2} m",
                if t.reached_goal { "goal" } else { "no goal" },
                t.steps,
                t.falls,
                t.tipped,
                t.heading_drift_deg,
                t.distance_walked_m
            ))
        )
    }
}

/// Columns of the step log.
const STEP_HEADER: [&str; 13] = [
    "trial",
    "step",
    "command",
    "winner",
    "x",
    "y",
    "theta",
    "payoff",
    "stable",
    "fell",
    "feet_down",
    "margin",
    "duration",
];

/// Write the report (`vetting.json`), the step log (`steps.csv`: per command the pose,
/// stability, feet in contact as eight 0/1 digits in leg order, margin, the measured joint
/// angles), the leg-angle history of trial 1 (`leg_angles.svg`, paper Fig 15), the gait
/// diagram of trial 1 and the trajectories of every trial (`trajectory.svg`, Fig 14).
pub fn write_vetting(dir: &Path, v: &Vetting, task: &TaskParams) -> Result<(), OutputError> {
    files::write_atomic(&dir.join("vetting.json"), v.report.to_json().as_bytes())?;
    files::write_atomic(&dir.join("steps.csv"), &step_csv(v)?)?;
    let first: Vec<&VetStep> = v.steps.iter().filter(|s| s.trial == 1).collect();
    let angles: Vec<[f64; N_JOINTS]> = first.iter().map(|s| s.observation.joints_deg).collect();
    let seed = v.report.parameters.seed;
    files::write_plot(
        &dir.join("leg_angles.svg"),
        plot::leg_angles(
            &format!("Leg angles on the physics model, trial 1 (seed {seed})"),
            &angles,
        ),
    )?;
    let commands: Vec<Command> = first.iter().map(|s| s.record.command).collect();
    files::write_plot(
        &dir.join("gait.svg"),
        plot::gait_diagram(
            &format!("Leg action history on the physics model, trial 1 (seed {seed})"),
            &commands,
        ),
    )?;
    let trajs: Vec<Trajectory> = v
        .report
        .trials
        .iter()
        .map(|t| {
            let start = task.start_pose();
            let mut points = vec![(start.x, start.y)];
            points.extend(
                v.steps
                    .iter()
                    .filter(|s| s.trial == t.trial)
                    .map(|s| (s.record.x, s.record.y)),
            );
            Trajectory {
                label: format!("trial {}", t.trial),
                points,
            }
        })
        .collect();
    files::write_plot(
        &dir.join("trajectory.svg"),
        plot::trajectories(
            &format!("Trajectory on the physics model (seed {seed})"),
            &trajs,
            (task.light_x, task.light_y),
            task.goal_radius,
        ),
    )?;
    Ok(())
}

fn step_csv(v: &Vetting) -> Result<Vec<u8>, OutputError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = STEP_HEADER.iter().map(|s| s.to_string()).collect();
    for leg in gaitlab_core::action::Leg::ALL {
        header.push(format!("{leg}_beta_deg"));
        header.push(format!("{leg}_alpha_deg"));
    }
    let csv_err = |source: csv::Error| OutputError::Csv {
        path: "steps.csv".into(),
        source,
    };
    w.write_record(&header).map_err(csv_err)?;
    for s in &v.steps {
        let r = &s.record;
        let o = &s.observation;
        let mut row = vec![
            s.trial.to_string(),
            r.step.to_string(),
            r.command.to_string(),
            r.winner.to_string(),
            r.x.to_string(),
            r.y.to_string(),
            r.theta.to_string(),
            r.payoff.to_string(),
            (o.stable as u8).to_string(),
            (s.outcome.fell as u8).to_string(),
            o.contacts
                .iter()
                .map(|&c| if c { '1' } else { '0' })
                .collect(),
            o.margin.map_or(String::new(), |m| m.to_string()),
            s.outcome.duration.to_string(),
        ];
        row.extend(o.joints_deg.iter().map(|a| a.to_string()));
        w.write_record(&row).map_err(csv_err)?;
    }
    w.into_inner().map_err(|e| OutputError::Csv {
        path: "steps.csv".into(),
        source: e.into_error().into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trial log whose poses are exactly what the boat `truth` does, with a fall.
    fn boat_steps(truth: &BoatParams, task: &TaskParams) -> Vec<VetStep> {
        let mut b = gaitlab_boat::boat::BoatModel::new(
            gaitlab_core::robot::RobotSpec::oct1b(),
            truth.clone(),
        );
        b.reset(&task.start_command, task.start_pose()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        ["22222222", "11113333", "11112222", "22221111", "13133131"]
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let command: Command = c.parse().unwrap();
                let o = b.execute(&command, &mut rng).unwrap();
                let p = o.pose.unwrap();
                VetStep {
                    trial: 1,
                    record: StepRecord {
                        episode: 1,
                        step: i + 1,
                        command,
                        winner: 0,
                        x: p.x,
                        y: p.y,
                        theta: p.theta,
                        payoff: 0.0,
                        stable: o.stable,
                    },
                    observation: o,
                    outcome: CommandOutcome::default(),
                }
            })
            .collect()
    }

    #[test]
    fn boat_prediction_is_exact_for_the_boat_itself_and_measures_a_wrong_one() {
        let task = TaskParams::default();
        let truth = BoatParams::default();
        let steps = boat_steps(&truth, &task);
        assert!(!steps[1].observation.stable, "11113333 falls");
        let p = boat_prediction(&steps, &task, &truth, "rule set");
        assert_eq!(p.moves, 4, "the fall is not a move");
        assert!(
            p.rms_error_dv_cm < 1e-9 && p.rms_error_dtheta_deg < 1e-9,
            "{p:?}"
        );
        assert!(p.rms_lateral_cm < 1e-9);
        // A boat with twice the compliances predicts every move twice as far: the error
        // of each move is the move itself.
        let wrong = BoatParams {
            c_v: 1.0,
            c_theta: 1.74,
            ..truth.clone()
        };
        let w = boat_prediction(&steps, &task, &wrong, "x.toml");
        let mut sq_v = 0.0;
        let mut sq_t = 0.0;
        let mut prev = task.start_command;
        for s in steps.iter().filter(|s| s.observation.stable) {
            let m = gaitlab_boat::boat::motion(&prev, &s.record.command, &truth);
            sq_v += m.dv_cm * m.dv_cm;
            sq_t += m.dtheta_deg * m.dtheta_deg;
            prev = s.record.command;
        }
        assert!(
            (w.rms_error_dv_cm - (sq_v / 4.0).sqrt()).abs() < 1e-9,
            "{w:?}"
        );
        assert!(
            (w.rms_error_dtheta_deg - (sq_t / 4.0).sqrt()).abs() < 1e-9,
            "{w:?}"
        );
        assert!(w.mean_error_dv_cm > 0.0 && w.rms_error_dv_cm > 3.9);
        assert_eq!(w.source, "x.toml");
    }

    #[test]
    fn sha256_matches_the_published_vectors() {
        // FIPS 180-2 examples.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn parameter_hash_changes_with_any_parameter() {
        let p = VetParameters {
            physics: PhysicsParams::default(),
            overrides: Overrides::default(),
            task: TaskParams::default(),
            mode: Mode::Learning,
            trials: 1,
            seed: 1,
        };
        let h = p.sha256();
        assert_eq!(h, p.clone().sha256());
        let mut q = p.clone();
        q.physics.ground_friction = 0.7;
        assert_ne!(q.sha256(), h);
        let mut q = p.clone();
        q.overrides.leg_scale = Some(1.1);
        assert_ne!(q.sha256(), h);
        let mut q = p;
        q.mode = Mode::Frozen;
        assert_ne!(q.sha256(), h);
    }
}
