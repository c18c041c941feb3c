//! The experiment file (TOML in `experiments/`): every field optional, the defaults
//! the paper's protocol, but a file must set at least one (an empty file is refused);
//! arms, sweeps and families as tables. Names stay plain directory names and every
//! count within its bound (docs/limits.md).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use gaitlab_boat::BoatParams;
use gaitlab_core::execution::Controller;
use gaitlab_core::limits;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;
use gaitlab_core::urdf::UrdfError;
use gaitlab_lab::calibration::{load_params, BoatParamsError, CalibrationError, DesignSettings};
use gaitlab_lab::files::{self, FileError};
use gaitlab_lab::grounding::Grounding;
use gaitlab_lab::learning::{LearnOn, LearningParams};
use gaitlab_lab::outputs::OutputError;
use gaitlab_lab::vetting::{VetError, VetSettings};
use gaitlab_lab::Family;
use gaitlab_lcs::classifier::ClassifierParams;
use gaitlab_physics::overrides::{self, OverrideError, Overrides};
use gaitlab_physics::{PhysicsError, PhysicsParams};

/// An experiment file. Every field is optional; the defaults are the paper's protocol
/// (`name = "paper"` alone is the paper's experiment).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentFile {
    /// Name, used in titles and as the default output directory `results/<name>`: a
    /// plain name (letters, digits, '-', '_', '.', '+'; not `.` or `..`), so that the
    /// outputs stay inside `results/` (docs/limits.md). Default "experiment".
    pub name: String,
    /// One learning run per seed. Default 1..=10 (the paper's ten runs).
    pub seeds: Vec<u64>,
    /// Episodes per run. Default 90 (the paper keeps the rules after the 90th episode).
    pub episodes: usize,
    /// Where the `episodes` run: `boat` (default, the paper) or `physics` (the nominal
    /// physics robot, from scratch; docs/transfer.md).
    pub learn_on: LearnOn,
    /// Episodes that continue every learned rule set on the nominal physics robot before
    /// it is written and vetted (fine-tuning, K). Default 0.
    pub fine_tune_episodes: usize,
    /// Grounding rounds after learning (`[grounding]`, docs/transfer.md "Grounding"):
    /// the rule set's gait measured on physics, the boat corrected, learning continued.
    /// Default: none (`rounds = 0`, the paper).
    pub grounding: Grounding,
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
    /// How the robot's low-level controller executes a command (`[controller]`): the
    /// boat learns, the physics model vets and deploy drives the servos under it.
    /// Default: simultaneous, full-speed stroke (the paper).
    pub controller: Controller,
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
    /// With `calibrate`: learn on the measured motion table too (the calibration measures
    /// `calibration.table_moves` random moves; docs/transfer.md). Default false.
    #[serde(default)]
    pub measured_table: bool,
    /// The arm's controller (`[arm.controller]`); a calibrated arm is calibrated under
    /// it. Default: the experiment's `[controller]`.
    #[serde(default)]
    pub controller: Option<Controller>,
    /// The arm's `episodes`, `learn_on` and `fine_tune_episodes`. Default: the
    /// experiment's.
    #[serde(default)]
    pub episodes: Option<usize>,
    #[serde(default)]
    pub learn_on: Option<LearnOn>,
    #[serde(default)]
    pub fine_tune_episodes: Option<usize>,
    /// The arm's grounding rounds (`[arm.grounding]`). Default: the experiment's.
    #[serde(default)]
    pub grounding: Option<Grounding>,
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
            learn_on: LearnOn::Boat,
            fine_tune_episodes: 0,
            grounding: Grounding::default(),
            urdf: None,
            trajectory_episodes: Vec::new(),
            classifier: ClassifierParams::default(),
            boat: BoatParams::default(),
            task: TaskParams::default(),
            controller: Controller::default(),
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
    /// Parse an experiment document; `path` names it in errors. A document that sets
    /// nothing (empty, or only comments) is refused: it would silently run the whole
    /// paper experiment, and is more likely a wrong or truncated file; the paper's
    /// protocol is `name = "paper"` (docs/limits.md).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ExperimentError> {
        let toml_error = |e: toml::de::Error| ExperimentError::Toml {
            path: path.to_path_buf(),
            message: limits::shorten(&e.to_string()),
        };
        let table: toml::Table = toml::from_str(text).map_err(toml_error)?;
        if table.is_empty() {
            return Err(ExperimentError::Invalid {
                path: path.to_path_buf(),
                message: "the file sets nothing; give at least `name` (an empty file is not taken for the paper's protocol: write name = \"paper\" for it)".into(),
            });
        }
        let file: ExperimentFile = toml::from_str(text).map_err(toml_error)?;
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
                let params = load_params(&b).map_err(|e| ExperimentError::Invalid {
                    path: path.to_path_buf(),
                    message: format!("arm[{i}].boat_params: {e}"),
                })?;
                arm.boat = Some(params);
                arm.boat_params = Some(b);
            }
        }
        Ok(file)
    }

    /// Check ranges and bounds (docs/limits.md); the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        check_dir_name("name", &self.name)?;
        if self.seeds.is_empty() {
            return Err("seeds: at least one seed is needed".into());
        }
        if self.seeds.len() > limits::MAX_SEEDS {
            return Err(format!(
                "seeds: {} seeds are above the limit of {} (docs/limits.md)",
                self.seeds.len(),
                limits::MAX_SEEDS
            ));
        }
        let mut sorted = self.seeds.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err("seeds: each seed may appear once".into());
        }
        // task.max_steps within its bound before the products with it are checked.
        self.task.validate()?;
        let max_steps = self.task.max_steps;
        limits::check_count("episodes", self.episodes, limits::MAX_EPISODES)?;
        limits::check_total_steps("episodes", self.episodes, max_steps)?;
        if self.fine_tune_episodes > 0 {
            limits::check_count(
                "fine_tune_episodes",
                self.fine_tune_episodes,
                limits::MAX_EPISODES,
            )?;
            limits::check_total_steps("fine_tune_episodes", self.fine_tune_episodes, max_steps)?;
        }
        self.grounding.validate("grounding")?;
        limits::check_total_steps(
            "grounding.episodes",
            self.grounding.episodes_total(),
            max_steps,
        )?;
        if self.trajectory_episodes.len() > limits::MAX_EPISODES {
            return Err(format!(
                "trajectory_episodes: more than {} entries (docs/limits.md)",
                limits::MAX_EPISODES
            ));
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
        limits::check_total_steps("vet.trials", self.vet.trials, max_steps)?;
        self.set.validate().map_err(|e| format!("set: {e}"))?;
        if let Some(sw) = &self.sweep {
            overrides::rule_of(&sw.parameter).map_err(|e| format!("sweep.parameter: {e}"))?;
            if sw.values.is_empty() {
                return Err("sweep.values: at least one value is needed".into());
            }
            if sw.values.len() > MAX_SWEEP_VALUES {
                return Err(format!(
                    "sweep.values: more than {MAX_SWEEP_VALUES} values (docs/limits.md)"
                ));
            }
            let mut o = Overrides::default();
            for v in &sw.values {
                o.set(&sw.parameter, *v)
                    .map_err(|e| format!("sweep.values: {e}"))?;
            }
        }
        if let Some(f) = &self.family {
            // Bounded here, before the family is drawn (docs/limits.md).
            limits::check_count("family.robots", f.robots, limits::MAX_FAMILY_ROBOTS)?;
            f.validate()?;
        }
        self.calibration.validate()?;
        let mut names: Vec<&str> = Vec::new();
        for (i, arm) in self.arms.iter().enumerate() {
            let at = format!("arm[{i}]");
            check_dir_name(&format!("{at}.name"), &arm.name)?;
            if names.contains(&arm.name.as_str()) {
                return Err(format!("{at}.name: {:?} is used twice", arm.name));
            }
            names.push(&arm.name);
            if let Some(b) = &arm.boat {
                b.validate().map_err(|e| format!("{at}.{e}"))?;
            }
            if let Some(c) = &arm.controller {
                c.validate().map_err(|e| format!("{at}.{e}"))?;
            }
            if let Some(n) = arm.episodes {
                limits::check_count(&format!("{at}.episodes"), n, limits::MAX_EPISODES)?;
                limits::check_total_steps(&format!("{at}.episodes"), n, max_steps)?;
            }
            if let Some(n) = arm.fine_tune_episodes.filter(|&n| n > 0) {
                limits::check_count(&format!("{at}.fine_tune_episodes"), n, limits::MAX_EPISODES)?;
                limits::check_total_steps(&format!("{at}.fine_tune_episodes"), n, max_steps)?;
            }
            if let Some(g) = &arm.grounding {
                g.validate(&format!("{at}.grounding"))?;
                limits::check_total_steps(
                    &format!("{at}.grounding.episodes"),
                    g.episodes_total(),
                    max_steps,
                )?;
            }
            if arm.measured_table && !(arm.calibrate && self.calibration.table_moves > 0) {
                return Err(format!(
                    "{at}.measured_table needs calibrate = true and calibration.table_moves > 0 (the table is measured by the calibration)"
                ));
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
            controller: self.controller.clone(),
        }
    }

    /// Load the robot this experiment names; returns it with a label for the outputs.
    pub fn robot(&self) -> Result<(RobotSpec, String), ExperimentError> {
        Ok(gaitlab_core::oct1b::robot_or_embedded(
            self.urdf.as_deref(),
        )?)
    }
}

/// Values of one sweep.
pub(crate) const MAX_SWEEP_VALUES: usize = 10_000;

/// Longest name of an experiment or an arm (each names a directory).
pub(crate) const MAX_NAME_CHARS: usize = 100;

/// A name that becomes one directory under the output root: non-empty letters, digits,
/// '-', '_', '.', '+', not `.` or `..`, at most [`MAX_NAME_CHARS`]; so no name can point
/// outside the root (no separator, no `..`, not absolute).
fn check_dir_name(field: &str, name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.chars().count() <= MAX_NAME_CHARS
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.+".contains(c));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{field} must be a plain name of at most {MAX_NAME_CHARS} letters, digits, '-', '_', '.', '+' (not . or ..): it names a directory inside the output root, got {:?}",
            limits::excerpt(name)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_alone_is_the_paper_protocol_and_an_empty_file_is_refused() {
        let e = ExperimentFile::from_toml("name = \"paper\"\n", Path::new("x.toml")).unwrap();
        assert_eq!(e.seeds, (1..=10).collect::<Vec<_>>());
        assert_eq!(e.episodes, 90);
        assert_eq!(e.classifier, ClassifierParams::default());
        for empty in ["", "# nothing\n\n"] {
            let e = ExperimentFile::from_toml(empty, Path::new("x.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.toml: the file sets nothing"), "{e}");
        }
    }

    #[test]
    fn names_stay_inside_the_output_root() {
        for bad in ["../../escape", "/tmp/abs", "a/b", "..", ".", ""] {
            let text = format!("name = {bad:?}\n");
            let e = ExperimentFile::from_toml(&text, Path::new("e.toml"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("e.toml: name must be a plain name"),
                "{bad}: {e}"
            );
        }
        let text = "name = \"x\"\n[[arm]]\nname = \"../up\"\n";
        let e = ExperimentFile::from_toml(text, Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("e.toml: arm[0].name must be a plain name"),
            "{e}"
        );
        assert!(
            ExperimentFile::from_toml("name = \"paper-2.v1+x\"\n", Path::new("e.toml")).is_ok()
        );
    }

    #[test]
    fn sizes_are_bounded() {
        for (text, field) in [
            (
                "episodes = 1000000000000\n",
                "episodes is 1000000000000, above the limit",
            ),
            (
                "episodes = 50000\n",
                "episodes (50000) × task.max_steps (500)",
            ),
            (
                "[vet]\ntrials = 100000000000\n",
                "vet.trials is 100000000000",
            ),
            (
                "[task]\nmax_steps = 1000000000\n",
                "task.max_steps is 1000000000",
            ),
            (
                "[calibration]\ntransitions = 100000000\n",
                "calibration.transitions",
            ),
            (
                "fine_tune_episodes = 1000000000000\n",
                "fine_tune_episodes is",
            ),
            (
                "[family]\nrobots = 100000000000\nseed = 1\n[family.set]\nfriction = [0.5, 1.0]\n",
                "family.robots is 100000000000, above the limit of 10000",
            ),
            (
                "[vet]\nreplay = true\nreplay_frame_every = 0\n",
                "vet.replay_frame_every must be at least 1",
            ),
            (
                "[vet]\nreplay = true\nreplay_frame_every = 10001\n",
                "vet.replay_frame_every is 10001, above the limit of 10000",
            ),
        ] {
            let e = ExperimentFile::from_toml(text, Path::new("e.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("e.toml: {field}")), "{text}: {e}");
        }
    }

    #[test]
    fn the_replay_is_off_by_default_and_leaves_the_serialized_file_as_it_was() {
        let plain = ExperimentFile::from_toml("name = \"x\"\n", Path::new("e.toml")).unwrap();
        assert!(!plain.vet.replay);
        assert_eq!(plain.vet.replay_frame_every, 10);
        // The experiment's hash (resume, docs/decisions.md §10) is of this text: a file
        // that does not ask for the replay serializes without its fields.
        let json = serde_json::to_string(&plain).unwrap();
        assert!(!json.contains("replay"), "{json}");
        let on = ExperimentFile::from_toml(
            "name = \"x\"\n[vet]\nreplay = true\nreplay_frame_every = 5\n",
            Path::new("e.toml"),
        )
        .unwrap();
        assert!(on.vet.replay);
        assert_eq!(on.vet.replay_frame_every, 5);
        let e = ExperimentFile::from_toml("[vet]\nreplay_every = 5\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `replay_every`"), "{e}");
    }

    #[test]
    fn a_huge_line_gives_a_short_message() {
        let text = format!("name = \"{}", "x".repeat(1_000_000));
        let e = ExperimentFile::from_toml(&text, Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 1_000, "{} bytes", e.len());
        assert!(e.starts_with("e.toml: "), "{e}");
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
