//! Experiment files (TOML in `experiments/`) and the paper's protocol (§5): several
//! learning runs differing only in their seed, run in parallel, each writing its own
//! outputs; then each learned rule set vetted on the physics model (the transfer table:
//! the paper's "of 10 simulation data seven are successful in running the real robot");
//! optionally the vetting repeated over a sweep of one model parameter and over a family
//! of perturbed robots; one summary table (CSV and Markdown) across seeds. With `[[arm]]`
//! tables the whole protocol runs once per arm (each its own boat model: the paper's,
//! calibrated on physics, calibrated with noise, ...) and a comparison table sums them up.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::calibration::params_file::{self as boat_params, BoatParamsError};
use crate::calibration::{CalibrationError, DesignSettings};
use crate::family::Family;
use crate::files::{self, FileError};
use crate::learning::{learn, LearningParams, LearningRun, RunSummary};
use crate::outputs::{self, OutputError};
use crate::parallel::parallel_map;
use crate::ruleset::RuleSetFile;
use crate::vetting::{self, PhysicsTarget, TrialReport, VetError, VetReport, VetSettings, Vetting};
use gaitlab_boat::boat::BoatParams;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;
use gaitlab_core::urdf::{self, UrdfError};
use gaitlab_lcs::classifier::ClassifierParams;
use gaitlab_physics::overrides::{self, OverrideError, Overrides};
use gaitlab_physics::{PhysicsError, PhysicsParams};
use gaitlab_plot::{self as plot, SweepPoint, Trajectory};

/// An experiment file. Every field is optional; the defaults are the paper's protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentFile {
    /// Name, used in titles and as the default output directory `results/<name>`.
    /// Default "experiment".
    pub name: String,
    /// One learning run per seed. Default 1..=10 (the paper's ten runs).
    pub seeds: Vec<u64>,
    /// Episodes per run. Default 90 (the paper keeps the rules after the 90th episode).
    pub episodes: usize,
    /// Robot description, relative to the experiment file. Default: the embedded
    /// `models/oct1b.urdf`.
    pub urdf: Option<PathBuf>,
    /// Episodes whose trajectories each run plots (Fig 10). Default: first, middle, last.
    pub trajectory_episodes: Vec<usize>,
    /// Classifier system parameters (§2, §5).
    pub classifier: ClassifierParams,
    /// Boat model parameters (§4).
    pub boat: BoatParams,
    /// Arena and episode rules.
    pub task: TaskParams,
    /// Physics model the rule sets are vetted on.
    pub physics: PhysicsParams,
    /// How the learned rule sets are vetted.
    pub vet: VetSettings,
    /// Model overrides for vetting, as `--set NAME=VALUE` (e.g. `friction = 0.5`): the
    /// boat learns on the URDF as given, the physics model the rule sets are vetted on is
    /// the tweaked robot. Default: none.
    pub set: Overrides,
    /// Vet again for every value of one parameter. Default: no sweep.
    pub sweep: Option<Sweep>,
    /// Vet each rule set on a family of perturbed robots too. Default: none.
    pub family: Option<Family>,
    /// How arms with `calibrate = true` calibrate the boat on the nominal physics robot
    /// (as `gaitlab calibrate`). Default: 240 transitions, seed 1, 2 cm margin.
    pub calibration: DesignSettings,
    /// Arms of a comparison: each runs every seed with its own boat model and is vetted
    /// the same way. Default: none (one arm, the `[boat]` table).
    #[serde(rename = "arm")]
    pub arms: Vec<Arm>,
}

/// One arm of a comparison (`[[arm]]`): a boat model to learn on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    /// Name, used in the table and as the output subdirectory.
    pub name: String,
    /// The arm's boat parameters, as the `[boat]` table (unset fields take the paper's
    /// values). Default: the experiment's `[boat]`.
    #[serde(default)]
    pub boat: Option<BoatParams>,
    /// A boat parameter file (relative to the experiment file) instead of `boat`.
    #[serde(default)]
    pub boat_params: Option<PathBuf>,
    /// Replace p, c_v and c_θ of the arm's boat by a calibration on the nominal physics
    /// robot, run before learning (`[calibration]`). Default false.
    #[serde(default)]
    pub calibrate: bool,
    /// With `calibrate`: set the per-step noise (`dv_sd_cm`, `dtheta_sd_deg`,
    /// `lateral_sd_cm`) to the calibration's RMS residuals, the model error measured, so
    /// that the boat is no more certain than it is right. Default false.
    #[serde(default)]
    pub noise_from_residuals: bool,
}

/// A sweep of one `--set` parameter: the learned rule sets are vetted once per value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// A `--set` name: friction, body_mass, leg_scale, effort, velocity, kp, kd.
    pub parameter: String,
    /// The values, in the parameter's units.
    pub values: Vec<f64>,
}

impl Default for ExperimentFile {
    fn default() -> Self {
        ExperimentFile {
            name: "experiment".into(),
            seeds: (1..=10).collect(),
            episodes: 90,
            urdf: None,
            trajectory_episodes: Vec::new(),
            classifier: ClassifierParams::default(),
            boat: BoatParams::default(),
            task: TaskParams::default(),
            physics: PhysicsParams::default(),
            vet: VetSettings::default(),
            set: Overrides::default(),
            sweep: None,
            family: None,
            calibration: DesignSettings::default(),
            arms: Vec::new(),
        }
    }
}

/// Why an experiment could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error(transparent)]
    Vet(#[from] VetError),
    #[error(transparent)]
    Override(#[from] OverrideError),
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    #[error(transparent)]
    BoatParams(#[from] BoatParamsError),
}

impl ExperimentFile {
    /// Parse an experiment document; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ExperimentError> {
        let file: ExperimentFile = toml::from_str(text).map_err(|e| ExperimentError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        // `load` reads an arm's `boat_params` into its `boat`; a file giving both is
        // ambiguous.
        if let Some(i) = file
            .arms
            .iter()
            .position(|a| a.boat.is_some() && a.boat_params.is_some())
        {
            return Err(ExperimentError::Invalid {
                path: path.to_path_buf(),
                message: format!("arm[{i}]: give `boat` or `boat_params`, not both"),
            });
        }
        file.validate()
            .map_err(|message| ExperimentError::Invalid {
                path: path.to_path_buf(),
                message,
            })?;
        Ok(file)
    }

    /// Read an experiment file. A relative `urdf` is resolved against its directory.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = files::read_to_string(path)?;
        let mut file = Self::from_toml(&text, path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        if let Some(u) = &file.urdf {
            if u.is_relative() {
                file.urdf = Some(base.join(u));
            }
        }
        for (i, arm) in file.arms.iter_mut().enumerate() {
            if let Some(b) = &arm.boat_params {
                let b = if b.is_relative() {
                    base.join(b)
                } else {
                    b.clone()
                };
                // Read now, so that a bad file fails before any learning.
                let params =
                    boat_params::load_params(&b).map_err(|e| ExperimentError::Invalid {
                        path: path.to_path_buf(),
                        message: format!("arm[{i}].boat_params: {e}"),
                    })?;
                arm.boat = Some(params);
                arm.boat_params = Some(b);
            }
        }
        Ok(file)
    }

    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.seeds.is_empty() {
            return Err("seeds: at least one seed is needed".into());
        }
        let mut sorted = self.seeds.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err("seeds: each seed may appear once".into());
        }
        if self.episodes == 0 {
            return Err("episodes must be at least 1".into());
        }
        if let Some(e) = self
            .trajectory_episodes
            .iter()
            .find(|&&e| e == 0 || e > self.episodes)
        {
            return Err(format!(
                "trajectory_episodes: episode {e} is outside 1..={}",
                self.episodes
            ));
        }
        self.learning_params().validate()?;
        self.physics.validate()?;
        self.vet.validate()?;
        self.set.validate().map_err(|e| format!("set: {e}"))?;
        if let Some(sw) = &self.sweep {
            overrides::rule_of(&sw.parameter).map_err(|e| format!("sweep.parameter: {e}"))?;
            if sw.values.is_empty() {
                return Err("sweep.values: at least one value is needed".into());
            }
            let mut o = Overrides::default();
            for v in &sw.values {
                o.set(&sw.parameter, *v)
                    .map_err(|e| format!("sweep.values: {e}"))?;
            }
        }
        if let Some(f) = &self.family {
            f.validate()?;
        }
        self.calibration.validate()?;
        let mut names: Vec<&str> = Vec::new();
        for (i, arm) in self.arms.iter().enumerate() {
            let at = format!("arm[{i}]");
            let ok_name = !arm.name.is_empty()
                && arm
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.+".contains(c));
            if !ok_name {
                return Err(format!(
                    "{at}.name must be non-empty letters, digits, '-', '_', '.', '+' (it names a directory), got {:?}",
                    arm.name
                ));
            }
            if names.contains(&arm.name.as_str()) {
                return Err(format!("{at}.name: {:?} is used twice", arm.name));
            }
            names.push(&arm.name);
            if let Some(b) = &arm.boat {
                b.validate().map_err(|e| format!("{at}.{e}"))?;
            }
            if arm.noise_from_residuals && !arm.calibrate {
                return Err(format!(
                    "{at}.noise_from_residuals needs calibrate = true (the residuals come from the calibration)"
                ));
            }
        }
        Ok(())
    }

    /// The parameters a run uses.
    pub fn learning_params(&self) -> LearningParams {
        LearningParams {
            classifier: self.classifier.clone(),
            boat: self.boat.clone(),
            task: self.task.clone(),
        }
    }

    /// Load the robot this experiment names; returns it with a label for the outputs.
    pub fn robot(&self) -> Result<(RobotSpec, String), ExperimentError> {
        Ok(gaitlab_core::oct1b::robot_or_embedded(
            self.urdf.as_deref(),
        )?)
    }
}

/// One rule set's transfer: its vetting on the physics model.
#[derive(Clone, Debug)]
pub struct Transfer {
    pub seed: u64,
    pub report: VetReport,
}

impl Transfer {
    /// The rule set passed vetting.
    pub fn transferred(&self) -> bool {
        self.report.verdict.passed
    }

    fn first(&self) -> Option<&TrialReport> {
        self.report.trials.first()
    }
}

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

/// A row of `summary.csv`: the boat columns, then the physics ones (empty when the
/// experiment does not vet).
#[derive(Clone, Debug, PartialEq, Serialize)]
struct SummaryRow {
    seed: u64,
    goals: usize,
    late_goals: usize,
    late_window: usize,
    first_goal: Option<usize>,
    late_median_steps: f64,
    stabilized_episode: Option<usize>,
    final_rules: usize,
    physics_trials_passed: Option<usize>,
    physics_reached_goal: Option<bool>,
    physics_steps: Option<usize>,
    physics_falls: Option<usize>,
    physics_tipped: Option<usize>,
    physics_heading_drift_deg: Option<f64>,
    physics_distance_walked_m: Option<f64>,
    physics_contact_agreement: Option<f64>,
    transferred: Option<bool>,
    /// Robots of the perturbed family this rule set transferred to, and their number.
    family_transferred: Option<usize>,
    family_robots: Option<usize>,
}

/// The result of the protocol: one summary per seed, in seed order of the file.
#[derive(Clone, Debug)]
pub struct ExperimentResult {
    pub name: String,
    pub episodes: usize,
    pub runs: Vec<RunSummary>,
    /// The vetting of each run's rule set, same order (empty when not vetted).
    pub transfers: Vec<Transfer>,
    /// The sweep, one row per value (empty without one).
    pub sweep: Vec<SweepRow>,
    /// The vetting on each robot of the perturbed family (empty without one).
    pub family: Vec<FamilyVet>,
}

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

/// The learning part of the protocol: one run per seed, in parallel, no outputs.
pub fn learn_all(
    exp: &ExperimentFile,
    robot: &RobotSpec,
    on_episode: &(dyn Fn() + Sync),
) -> Vec<LearningRun> {
    let params = exp.learning_params();
    parallel_map(&exp.seeds, &|&seed| {
        learn(robot, &params, seed, exp.episodes, &mut |_| on_episode())
    })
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

/// Vet every learned rule set on `target`, in parallel; results in seed order.
fn vet_all(
    exp: &ExperimentFile,
    rules: &[(RuleSetFile, String)],
    target: &PhysicsTarget,
    on_command: &(dyn Fn() + Sync),
) -> Result<Vec<Vetting>, VetError> {
    parallel_map(rules, &|(file, text): &(RuleSetFile, String)| {
        vetting::vet(
            file,
            text.as_bytes(),
            &format!("seed-{}/rules.json", file.seed),
            target,
            &exp.vet,
            on_command,
        )
    })
    .into_iter()
    .collect()
}

fn to_transfers(vetted: Vec<Vetting>, rules: &[(RuleSetFile, String)]) -> Vec<Transfer> {
    vetted
        .into_iter()
        .zip(rules)
        .map(|(v, (file, _))| Transfer {
            seed: file.seed,
            report: v.report,
        })
        .collect()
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
    if exp.vet.enabled {
        PhysicsTarget {
            urdf_xml: &urdf_xml,
            urdf_label: &urdf_label,
            overrides: &exp.set,
            physics: &exp.physics,
        }
        .model()?;
    }
    let runs = learn_all(exp, &robot, progress.on_episode);
    let written = parallel_map(&runs, &|run: &LearningRun| {
        let dir = out.join(format!("seed-{}", run.seed));
        outputs::write_run(&dir, run, &urdf_label, &exp.trajectory_episodes)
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
        let vetted = vet_all(exp, &rule_sets, &target, progress.on_command)?;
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
        transfers = to_transfers(vetted, &rule_sets);
        if let Some(sw) = &exp.sweep {
            for &value in &sw.values {
                let mut o = exp.set.clone();
                o.set(&sw.parameter, value)?;
                let t = PhysicsTarget {
                    overrides: &o,
                    ..target
                };
                let vetted = to_transfers(
                    vet_all(exp, &rule_sets, &t, progress.on_command)?,
                    &rule_sets,
                );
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
        }
        if let Some(fam) = &exp.family {
            family = vet_family(exp, fam, &rule_sets, &target, progress.on_command)?;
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
        }
    }
    let result = ExperimentResult {
        name: exp.name.clone(),
        episodes: exp.episodes,
        runs: summaries,
        transfers,
        sweep,
        family,
    };
    outputs::write_csv(&out.join("summary.csv"), &result.rows())?;
    files::write_atomic(&out.join("summary.md"), result.markdown().as_bytes())?;
    let t = &exp.task;
    files::write_plot(
        &out.join("trajectories.svg"),
        plot::trajectories(
            &format!("{}: last episode of each seed", exp.name),
            &trajs,
            (t.light_x, t.light_y),
            t.goal_radius,
        ),
    )
    .map_err(OutputError::from)?;
    if let Some(sw) = &exp.sweep {
        if !result.sweep.is_empty() {
            outputs::write_csv(&out.join("sweep.csv"), &result.sweep)?;
            let points: Vec<SweepPoint> = result
                .sweep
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
    }
    Ok(result)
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
            &exp.vet,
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

/// Median commands to the goal of the trials that reached it (`None` if none did).
pub fn median_steps_to_goal(trials: &[&TrialReport]) -> Option<f64> {
    let mut steps: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.steps_to_goal.map(|s| s as f64))
        .collect();
    (!steps.is_empty()).then(|| gaitlab_core::stats::median(&mut steps))
}

/// Mean falls per trial (0 for no trials).
pub fn mean_falls(trials: &[&TrialReport]) -> f64 {
    trials.iter().map(|t| t.falls as f64).sum::<f64>() / trials.len().max(1) as f64
}

fn sweep_row(parameter: &str, value: f64, vetted: &[Transfer]) -> SweepRow {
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

fn opt(v: Option<usize>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

impl ExperimentResult {
    /// Runs whose robot reached the goal in every episode of the late window.
    pub fn learned(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.late_goals == r.late_window)
            .count()
    }

    /// Rule sets that passed vetting on the physics model.
    pub fn transferred(&self) -> usize {
        self.transfers.iter().filter(|t| t.transferred()).count()
    }

    fn transfer_of(&self, seed: u64) -> Option<&Transfer> {
        self.transfers.iter().find(|t| t.seed == seed)
    }

    /// Robots of the family the rule set of `seed` transferred to.
    pub fn family_transfers_of(&self, seed: u64) -> usize {
        self.family
            .iter()
            .filter(|f| {
                f.transfers
                    .iter()
                    .any(|t| t.seed == seed && t.transferred())
            })
            .count()
    }

    /// Every vetting on the family: (transferred, reached the goal, vetted).
    pub fn family_counts(&self) -> (usize, usize, usize) {
        let all = self.family.iter().flat_map(|f| &f.transfers);
        let (mut t, mut r, mut n) = (0, 0, 0);
        for v in all {
            n += 1;
            t += v.transferred() as usize;
            r += v.first().is_some_and(|f| f.reached_goal) as usize;
        }
        (t, r, n)
    }

    /// Reports of the first trial on the nominal robot.
    pub fn nominal_trials(&self) -> Vec<&TrialReport> {
        self.transfers.iter().filter_map(|t| t.first()).collect()
    }

    /// Reports of the first trial on every robot of the family.
    pub fn family_trials(&self) -> Vec<&TrialReport> {
        self.family
            .iter()
            .flat_map(|f| &f.transfers)
            .filter_map(|t| t.first())
            .collect()
    }

    fn rows(&self) -> Vec<SummaryRow> {
        self.runs
            .iter()
            .map(|r| {
                let t = self.transfer_of(r.seed);
                let first = t.and_then(|t| t.first());
                SummaryRow {
                    seed: r.seed,
                    goals: r.goals,
                    late_goals: r.late_goals,
                    late_window: r.late_window,
                    first_goal: r.first_goal,
                    late_median_steps: r.late_median_steps,
                    stabilized_episode: r.stabilized_episode,
                    final_rules: r.final_rules,
                    physics_trials_passed: t.map(|t| t.report.verdict.trials_passed),
                    physics_reached_goal: first.map(|f| f.reached_goal),
                    physics_steps: first.map(|f| f.steps),
                    physics_falls: first.map(|f| f.falls),
                    physics_tipped: first.map(|f| f.tipped),
                    physics_heading_drift_deg: first.map(|f| f.heading_drift_deg),
                    physics_distance_walked_m: first.map(|f| f.distance_walked_m),
                    physics_contact_agreement: first.map(|f| f.contacts.agreement),
                    transferred: t.map(|t| t.transferred()),
                    family_transferred: (!self.family.is_empty())
                        .then(|| self.family_transfers_of(r.seed)),
                    family_robots: (!self.family.is_empty()).then_some(self.family.len()),
                }
            })
            .collect()
    }

    /// The summary as a Markdown table with a headline.
    pub fn markdown(&self) -> String {
        let vetted = !self.transfers.is_empty();
        let mut s = format!(
            "# {}: {} runs × {} episodes on the boat model{}\n\n",
            self.name,
            self.runs.len(),
            self.episodes,
            if vetted {
                ", each rule set vetted on the physics model"
            } else {
                ""
            }
        );
        let w = self.runs.first().map_or(0, |r| r.late_window);
        s.push_str(&format!(
            "| seed | goals | goals in last {w} | first goal | steps stabilized at | median steps (last {w}) | final rules |"
        ));
        let fam = !self.family.is_empty();
        if vetted {
            s.push_str(" physics: goal | steps | falls (tipped) | heading drift | transfers |");
        }
        if fam {
            s.push_str(" perturbed robots transferred to |");
        }
        s.push_str("\n|---:|---:|---:|---:|---:|---:|---:|");
        if vetted {
            s.push_str(":---:|---:|---:|---:|:---:|");
        }
        if fam {
            s.push_str("---:|");
        }
        s.push('\n');
        for r in &self.runs {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.seed,
                r.goals,
                r.late_goals,
                opt(r.first_goal),
                opt(r.stabilized_episode),
                r.late_median_steps,
                r.final_rules
            ));
            if let Some(t) = self.transfer_of(r.seed) {
                match t.first() {
                    Some(f) => s.push_str(&format!(
                        " {} | {} | {} ({}) | {:+.0}° | {} |",
                        if f.reached_goal { "yes" } else { "no" },
                        f.steps,
                        f.falls,
                        f.tipped,
                        f.heading_drift_deg,
                        if t.transferred() { "**yes**" } else { "no" }
                    )),
                    None => s.push_str(" - | - | - | - | - |"),
                }
            }
            if fam {
                s.push_str(&format!(
                    " {} of {} |",
                    self.family_transfers_of(r.seed),
                    self.family.len()
                ));
            }
            s.push('\n');
        }
        s.push_str(&format!(
            "\n**{} of {} runs** reach the goal in every one of the last {w} episodes on the boat.\n",
            self.learned(),
            self.runs.len()
        ));
        if vetted {
            let reached = self
                .transfers
                .iter()
                .filter(|t| t.first().is_some_and(|f| f.reached_goal))
                .count();
            s.push_str(&format!(
                "\n**{} of {} rule sets transfer** to the physics model: {}. The paper: 7 of 10 ran the real robot. Falls allowed, {} of {} reach the goal.\n",
                self.transferred(),
                self.transfers.len(),
                "reach the goal within the task's command cap with no fall, in every trial",
                reached,
                self.transfers.len()
            ));
        }
        if fam {
            let (t, r, n) = self.family_counts();
            s.push_str(&format!(
                "\n## Perturbed family\n\n**{t} of {n}** (rule set, robot) pairs transfer; falls allowed, {r} of {n} reach the goal.\n\n| robot | parameters | transfer | reached goal |\n|---:|---|---:|---:|\n"
            ));
            for f in &self.family {
                let k = f.transfers.len();
                s.push_str(&format!(
                    "| {} | {} | {} of {k} | {} of {k} |\n",
                    f.robot,
                    overrides_label(&f.overrides),
                    f.transfers.iter().filter(|t| t.transferred()).count(),
                    f.transfers
                        .iter()
                        .filter(|t| t.first().is_some_and(|x| x.reached_goal))
                        .count(),
                ));
            }
        }
        if let Some(first) = self.sweep.first() {
            s.push_str(&format!(
                "\n## Sweep of {}\n\n| {} | transfer | reached goal | mean falls | median steps to goal |\n|---:|---:|---:|---:|---:|\n",
                first.parameter, first.parameter
            ));
            for r in &self.sweep {
                s.push_str(&format!(
                    "| {} | {} of {} | {} of {} | {:.1} | {} |\n",
                    r.value,
                    r.transferred,
                    r.total,
                    r.reached_goal,
                    r.total,
                    r.mean_falls,
                    r.median_steps_to_goal
                        .map_or("-".into(), |m| format!("{m}"))
                ));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_paper_protocol() {
        let e = ExperimentFile::from_toml("", Path::new("x.toml")).unwrap();
        assert_eq!(e.seeds, (1..=10).collect::<Vec<_>>());
        assert_eq!(e.episodes, 90);
        assert_eq!(e.classifier, ClassifierParams::default());
    }

    #[test]
    fn unknown_fields_are_named() {
        let e = ExperimentFile::from_toml("[classifier]\ntemprature = 3\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.toml") && e.contains("temprature"), "{e}");
        let e = ExperimentFile::from_toml("episodes = -3\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("episodes"), "{e}");
        let e = ExperimentFile::from_toml("[classifier]\ngamma = 1.5\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("classifier.gamma"), "{e}");
        let e = ExperimentFile::from_toml("seeds = []\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("seeds"), "{e}");
    }
}
