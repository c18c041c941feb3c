//! The convergence study's input: the reference setting, the candidates, and how much
//! of each measure to run (a TOML file, `experiments/convergence.toml`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use gaitlab_lab::files;
use gaitlab_physics::{JointModel, PhysicsParams};

/// The numerical settings a study varies; every other physics parameter keeps its
/// built-in default, so a setting means the same whatever the defaults' step is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setting {
    /// Time step, s.
    pub dt: f64,
    /// rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Gauss-Seidel sweeps per iteration.
    pub pgs_iterations: usize,
    /// Joint formulation.
    pub joints: JointModel,
}

impl Setting {
    /// The full physics parameters of this setting.
    pub(crate) fn params(&self) -> PhysicsParams {
        PhysicsParams {
            dt: self.dt,
            solver_iterations: self.solver_iterations,
            pgs_iterations: self.pgs_iterations,
            joints: self.joints,
            ..PhysicsParams::default()
        }
    }

    /// A short name: `multibody 2 ms 4×8`.
    pub(crate) fn label(&self) -> String {
        format!(
            "{} {} ms {}×{}",
            self.joints.name(),
            self.dt * 1e3,
            self.solver_iterations,
            self.pgs_iterations
        )
    }

    /// No longer a step, no fewer iterations or sweeps than `other`, and not the same.
    pub(crate) fn is_finer_than(&self, other: &Setting) -> bool {
        self.dt <= other.dt
            && self.solver_iterations >= other.solver_iterations
            && self.pgs_iterations >= other.pgs_iterations
            && (self.dt, self.solver_iterations, self.pgs_iterations)
                != (other.dt, other.solver_iterations, other.pgs_iterations)
    }

    /// Solver iterations per simulated second: the work that dominates a multibody step
    /// (its mass matrix is rebuilt once per iteration), used to rank settings by cost
    /// without a clock.
    pub(crate) fn iterations_per_second(&self) -> f64 {
        self.solver_iterations as f64 / self.dt
    }
}

/// The thresholds a candidate must meet to be chosen. Each is stated against what the
/// reference itself resolves, measured in the same study by its finer run (`[finer]`):
/// rapier does not converge below that spread at any affordable setting, so a stricter
/// threshold would reject settings for noise (docs/physics.md "Convergence").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Criteria {
    /// Example 1's |sideways motion| and |rotation| at most this many times the noise
    /// floor: the larger asymmetry of the reference and its finer run (the move is
    /// mirror-symmetric, so exact physics gives zero). Default 1.
    pub example_1_symmetry: f64,
    /// Example 1's forward motion within this fraction of the reference's. Default 0.03.
    pub example_1_forward: f64,
    /// Smallest share of from-standing verdicts equal to the reference's. Default 0.99.
    pub standing_agreement: f64,
    /// Per-move RMS differences from the reference (forward, sideways, rotation, each)
    /// at most this many times the reference's own spread: its RMS difference from its
    /// finer run on the same moves. Default 1.5.
    pub move_rms_spread: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            example_1_symmetry: 1.0,
            example_1_forward: 0.03,
            standing_agreement: 0.99,
            move_rms_spread: 1.5,
        }
    }
}

/// A convergence study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Name in the report.
    pub name: String,
    /// Commands executed from standing (drawn without replacement). Default 2000.
    #[serde(default = "default_commands")]
    pub commands: usize,
    /// Seed of the command sample. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Transitions of the calibration design (its seed 1, margin 2 cm). Default 240.
    #[serde(default = "default_transitions")]
    pub transitions: usize,
    /// Experiment file whose learned rule sets are vetted under every setting that
    /// passes the cheaper measures (resolved against this file's directory). None: no
    /// rule sets.
    pub rule_sets: Option<PathBuf>,
    /// Vet the rule sets under every candidate, not only those that pass the other
    /// criteria. Default false (the vetting is most of a study's cost).
    #[serde(default)]
    pub vet_all: bool,
    #[serde(default)]
    pub criteria: Criteria,
    /// The setting every candidate is compared with; it must be finer than each.
    pub reference: Setting,
    /// A finer run of the reference: what the reference itself resolves (its Example 1
    /// asymmetry and per-move spread), against which the criteria are stated. It must
    /// be finer than the reference. Measured on Example 1 and the design's moves only.
    pub finer: Setting,
    #[serde(rename = "candidate")]
    pub candidates: Vec<Setting>,
}

fn default_commands() -> usize {
    2000
}
fn default_seed() -> u64 {
    1
}
fn default_transitions() -> usize {
    240
}

/// Why a study file is unusable.
#[derive(Debug, thiserror::Error)]
pub enum StudyFileError {
    #[error(transparent)]
    File(#[from] files::FileError),
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl StudyFile {
    /// Parse a study document; `path` names it in errors.
    pub(crate) fn from_toml(text: &str, path: &Path) -> Result<Self, StudyFileError> {
        let invalid = |message: String| StudyFileError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let file: StudyFile = toml::from_str(text)
            .map_err(|e| invalid(gaitlab_core::limits::shorten(&e.to_string())))?;
        file.validate().map_err(invalid)?;
        Ok(file)
    }

    /// Read a study file; a relative `rule_sets` is resolved against its directory.
    pub fn load(path: &Path) -> Result<Self, StudyFileError> {
        let text = files::read_to_string(path)?;
        let mut file = Self::from_toml(&text, path)?;
        if let Some(r) = &file.rule_sets {
            if r.is_relative() {
                file.rule_sets = Some(path.parent().unwrap_or(Path::new(".")).join(r));
            }
        }
        Ok(file)
    }

    /// Check ranges; the message names the field.
    pub(crate) fn validate(&self) -> Result<(), String> {
        if !(1..=gaitlab_core::action::N_COMMANDS).contains(&self.commands) {
            return Err(format!(
                "commands must be between 1 and 65536, got {}",
                self.commands
            ));
        }
        if !(8..=10_000).contains(&self.transitions) {
            return Err(format!(
                "transitions must be between 8 and 10000, got {}",
                self.transitions
            ));
        }
        if self.candidates.is_empty() {
            return Err("at least one [[candidate]] is needed".into());
        }
        let check = |name: &str, s: &Setting| {
            s.params()
                .validate()
                .map_err(|e| format!("{name}: {}", e.replace("physics.", "")))
        };
        check("reference", &self.reference)?;
        check("finer", &self.finer)?;
        let r = &self.reference;
        if !self.finer.is_finer_than(r) {
            return Err(format!(
                "finer ({}) must be finer than the reference ({}): a step no longer, \
                 and no fewer solver iterations or PGS sweeps",
                self.finer.label(),
                r.label()
            ));
        }
        for (i, c) in self.candidates.iter().enumerate() {
            check(&format!("candidate[{i}]"), c)?;
            if !r.is_finer_than(c) {
                return Err(format!(
                    "reference ({}) must be finer than candidate[{i}] ({}): a step no longer, \
                     and no fewer solver iterations or PGS sweeps",
                    r.label(),
                    c.label()
                ));
            }
        }
        let c = &self.criteria;
        for (name, v) in [
            ("criteria.example_1_symmetry", c.example_1_symmetry),
            ("criteria.example_1_forward", c.example_1_forward),
            ("criteria.move_rms_spread", c.move_rms_spread),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a finite number >= 0, got {v}"));
            }
        }
        if !(0.0..=1.0).contains(&c.standing_agreement) {
            return Err(format!(
                "criteria.standing_agreement must be between 0 and 1, got {}",
                c.standing_agreement
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = "name = \"t\"\n[reference]\ndt = 0.001\nsolver_iterations = 8\npgs_iterations = 8\njoints = \"multibody\"\n[finer]\ndt = 0.0005\nsolver_iterations = 8\npgs_iterations = 8\njoints = \"multibody\"\n[[candidate]]\ndt = 0.01\nsolver_iterations = 1\npgs_iterations = 4\njoints = \"multibody\"\n";

    #[test]
    fn a_minimal_file_takes_the_defaults() {
        let f = StudyFile::from_toml(MIN, Path::new("s.toml")).unwrap();
        assert_eq!((f.commands, f.seed, f.transitions), (2000, 1, 240));
        assert_eq!(f.criteria, Criteria::default());
        assert_eq!(f.candidates[0].label(), "multibody 10 ms 1×4");
        assert_eq!(f.reference.iterations_per_second(), 8000.0);
    }

    #[test]
    fn the_reference_must_be_finer_than_every_candidate() {
        let coarse = MIN.replace("dt = 0.001", "dt = 0.02");
        let e = StudyFile::from_toml(&coarse, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("s.toml: reference"), "{e}");
        assert!(e.to_string().contains("candidate[0]"), "{e}");
        let same = MIN.replace(
            "dt = 0.001\nsolver_iterations = 8\npgs_iterations = 8",
            "dt = 0.01\nsolver_iterations = 1\npgs_iterations = 4",
        );
        assert!(StudyFile::from_toml(&same, Path::new("s.toml")).is_err());
        // The finer run must be finer than the reference.
        let coarse_finer = MIN.replace("dt = 0.0005", "dt = 0.002");
        let e = StudyFile::from_toml(&coarse_finer, Path::new("s.toml")).unwrap_err();
        assert!(
            e.to_string().contains("s.toml: finer (multibody 2 ms"),
            "{e}"
        );
        let no_finer = MIN.replace("[finer]\ndt = 0.0005\nsolver_iterations = 8\npgs_iterations = 8\njoints = \"multibody\"\n", "");
        let e = StudyFile::from_toml(&no_finer, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("finer"), "{e}");
    }

    #[test]
    fn an_unknown_criterion_or_a_negative_spread_is_named() {
        let with = |criteria: &str| {
            StudyFile::from_toml(
                &format!("{MIN}[criteria]\n{criteria}\n"),
                Path::new("s.toml"),
            )
        };
        let e = with("move_rms_cm = 0.2").unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml: ") && e.contains("move_rms_cm"),
            "{e}"
        );
        let e = with("move_rms_spread = -1.5").unwrap_err().to_string();
        assert!(
            e.contains("criteria.move_rms_spread must be a finite number >= 0, got -1.5"),
            "{e}"
        );
        let e = with("example_1_forward = -0.03").unwrap_err().to_string();
        assert!(e.contains("criteria.example_1_forward"), "{e}");
        let e = with("example_1_symmetry = nan").unwrap_err().to_string();
        assert!(e.contains("criteria.example_1_symmetry"), "{e}");
        let e = with("standing_agreement = 1.5").unwrap_err().to_string();
        assert!(e.contains("criteria.standing_agreement"), "{e}");
        let ok = with("move_rms_spread = 2.0\nexample_1_forward = 0.05").unwrap();
        assert_eq!(ok.criteria.move_rms_spread, 2.0);
        assert_eq!(ok.criteria.example_1_symmetry, 1.0);
    }

    #[test]
    fn bad_fields_are_named() {
        let e = StudyFile::from_toml(
            &MIN.replace("dt = 0.01\n", "dt = -1.0\n"),
            Path::new("s.toml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("candidate[0]: dt"), "{e}");
        let e =
            StudyFile::from_toml(&format!("commands = 0\n{MIN}"), Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("commands must be"), "{e}");
        let e =
            StudyFile::from_toml(&format!("colour = 1\n{MIN}"), Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = StudyFile::from_toml(
            &MIN.replace("\"multibody\"\n[[", "\"hinge\"\n[["),
            Path::new("s.toml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("hinge"), "{e}");
    }
}
