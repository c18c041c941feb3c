//! The rule set file (`rules.json`, docs/decisions.md §6): a versioned JSON document holding the
//! learned rules, the classifier state needed to go on (sensor ranges, next id), every
//! parameter of the run, the seed and the learning statistics. It loads back bit-exactly
//! (serde_json with `float_roundtrip`), and is written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::files::{self, FileError};
use crate::learning::{summarize, LearningParams, LearningRun, RunSummary};
use gaitlab_lcs::classifier::{ClassifierSystem, Rule, SensorRanges};

/// The schema identifier written into every rule set file.
pub const SCHEMA: &str = "gaitlab.ruleset/1";

/// The document as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSetFile {
    pub schema: String,
    /// Seed of the learning run.
    pub seed: u64,
    /// Episodes learned.
    pub episodes: usize,
    /// Where the robot description came from (a path or "embedded").
    pub urdf: String,
    /// Every parameter the run used.
    pub params: LearningParams,
    /// Learning statistics of the run.
    pub summary: RunSummary,
    /// Observed range of each sensor (d_k of eq 3).
    pub sensor_ranges: SensorRanges,
    /// The id the next rule would get.
    pub next_id: u64,
    /// The rules, the indefinite rule first.
    pub rules: Vec<Rule>,
}

/// Why a rule set file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RuleSetError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: not a valid rule set: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: schema {found:?} is not supported (expected {SCHEMA:?})")]
    Schema { path: PathBuf, found: String },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("cannot encode the rule set for {path}: {message}")]
    Encode { path: PathBuf, message: String },
}

impl RuleSetFile {
    /// Capture a classifier system with its provenance.
    pub fn new(
        system: &ClassifierSystem,
        seed: u64,
        episodes: usize,
        urdf: String,
        params: LearningParams,
        summary: RunSummary,
    ) -> Self {
        RuleSetFile {
            schema: SCHEMA.to_string(),
            seed,
            episodes,
            urdf,
            params,
            summary,
            sensor_ranges: system.ranges().clone(),
            next_id: system.next_id(),
            rules: system.rules(),
        }
    }

    /// The rule set a learning run ends with, its statistics summarized, the robot named
    /// `urdf_label`.
    pub fn from_run(run: &LearningRun, urdf_label: &str) -> Self {
        Self::new(
            &run.system,
            run.seed,
            run.history.len(),
            urdf_label.to_string(),
            run.params.clone(),
            summarize(run.seed, &run.history, run.system.len()),
        )
    }

    /// The URDF file the rule set was learned with, or `None` for the embedded model.
    pub fn urdf_path(&self) -> Option<&Path> {
        (self.urdf != gaitlab_core::oct1b::EMBEDDED_URDF_LABEL).then(|| Path::new(&self.urdf))
    }

    /// The JSON text, pretty-printed, ending in a newline.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let mut s = serde_json::to_string_pretty(self)?;
        s.push('\n');
        Ok(s)
    }

    /// Write atomically.
    pub fn save(&self, path: &Path) -> Result<(), RuleSetError> {
        let text = self.to_json().map_err(|e| RuleSetError::Encode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        files::write_atomic(path, text.as_bytes())?;
        Ok(())
    }

    /// Parse and validate a rule set document; `path` names it in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, RuleSetError> {
        // Check the schema first so that a future version gets a clear message.
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| RuleSetError::Parse {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            Some(other) => {
                return Err(RuleSetError::Schema {
                    path: path.to_path_buf(),
                    found: other.to_string(),
                })
            }
            None => {
                return Err(RuleSetError::Parse {
                    path: path.to_path_buf(),
                    message: "missing field `schema`".into(),
                })
            }
        }
        let file: RuleSetFile = serde_json::from_str(text).map_err(|e| RuleSetError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        file.params
            .validate()
            .map_err(|message| RuleSetError::Invalid {
                path: path.to_path_buf(),
                message: format!("params: {message}"),
            })?;
        file.system().map_err(|message| RuleSetError::Invalid {
            path: path.to_path_buf(),
            message,
        })?;
        Ok(file)
    }

    /// Read and validate a rule set file.
    pub fn load(path: &Path) -> Result<Self, RuleSetError> {
        let text = files::read_to_string(path)?;
        Self::from_json(&text, path)
    }

    /// Rebuild the classifier system, ready to go on learning or to be evaluated.
    pub fn system(&self) -> Result<ClassifierSystem, String> {
        ClassifierSystem::from_parts(
            self.params.classifier.clone(),
            self.rules.clone(),
            self.sensor_ranges.clone(),
            self.next_id,
        )
    }
}
