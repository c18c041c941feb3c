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
pub(crate) const SCHEMA: &str = "gaitlab.ruleset/1";

/// The document as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSetFile {
    pub schema: String,
    /// Seed of the learning run.
    pub seed: u64,
    /// Episodes learned.
    pub episodes: usize,
    /// The robot description: "models/oct1b.urdf (embedded)", or the URDF file's path
    /// relative to the rule set's directory (so that the rule set finds it from any
    /// working directory), with its SHA-256 in `urdf_sha256`. A rule set without
    /// `urdf_sha256` (written before it existed) names its URDF relative to the
    /// directory `learn` ran in (docs/limits.md, "Paths").
    pub urdf: String,
    /// SHA-256 of the URDF file's bytes, checked when the rule set is used: a changed
    /// URDF is refused by name. Absent for the embedded model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_sha256: Option<String>,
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

/// A rule set with the exact text it was read from or encoded to. Both travel together
/// because provenance hashes the text's bytes (vetting reports, unit hashes): re-encoding
/// the parsed file would not be guaranteed to give the same bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleSetText {
    pub file: RuleSetFile,
    pub text: String,
}

impl RuleSetText {
    /// Parse and validate `text` ([`RuleSetFile::from_json`]); `path` names it in errors.
    pub fn parse(text: String, path: &Path) -> Result<Self, RuleSetError> {
        let file = RuleSetFile::from_json(&text, path)?;
        Ok(Self { file, text })
    }

    /// `file` with its JSON as [`RuleSetFile::to_json`] writes it.
    pub fn encode(file: RuleSetFile) -> Result<Self, serde_json::Error> {
        let text = file.to_json()?;
        Ok(Self { file, text })
    }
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
            urdf_sha256: None,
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

    /// The URDF file the rule set read from `rules` was learned with, as a path usable
    /// from the current directory, or `None` for the embedded model. With `urdf_sha256`
    /// a relative `urdf` is relative to the rule set's directory; without it (an older
    /// rule set) to the current directory, as it was written.
    pub(crate) fn urdf_path(&self, rules: &Path) -> Option<PathBuf> {
        if self.urdf == gaitlab_core::oct1b::EMBEDDED_URDF_LABEL {
            return None;
        }
        let urdf = Path::new(&self.urdf);
        Some(match &self.urdf_sha256 {
            Some(_) if urdf.is_relative() => parent_dir(rules).join(urdf),
            _ => urdf.to_path_buf(),
        })
    }

    /// This rule set as it is written to `path`: a URDF named relative to the current
    /// directory (as a learning run names it) is renamed relative to `path`'s directory
    /// and its SHA-256 recorded. A rule set already placed (it has `urdf_sha256`) is
    /// written as it is.
    fn placed_at(&self, path: &Path) -> Result<Self, RuleSetError> {
        let mut placed = self.clone();
        if self.urdf == gaitlab_core::oct1b::EMBEDDED_URDF_LABEL || self.urdf_sha256.is_some() {
            return Ok(placed);
        }
        let urdf = Path::new(&self.urdf);
        let invalid = |message: String| RuleSetError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let bytes = files::read_bytes(urdf)?;
        placed.urdf_sha256 = Some(crate::provenance::sha256_hex(&bytes));
        let dir = parent_dir(path);
        std::fs::create_dir_all(dir).map_err(|error| FileError::Write {
            path: dir.to_path_buf(),
            error,
        })?;
        let canonical = |p: &Path| {
            p.canonicalize()
                .map_err(|e| invalid(format!("urdf: cannot resolve {}: {e}", p.display())))
        };
        let (urdf_abs, dir_abs) = (canonical(urdf)?, canonical(dir)?);
        let relative = relative_path(&dir_abs, &urdf_abs);
        placed.urdf = relative
            .to_str()
            .ok_or_else(|| invalid(format!("urdf: {} is not UTF-8", relative.display())))?
            .to_string();
        Ok(placed)
    }

    /// The JSON text, pretty-printed, ending in a newline.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let mut s = serde_json::to_string_pretty(self)?;
        s.push('\n');
        Ok(s)
    }

    /// Write atomically, the URDF named relative to `path`'s directory (see `urdf`).
    pub(crate) fn save(&self, path: &Path) -> Result<(), RuleSetError> {
        let text = self
            .placed_at(path)?
            .to_json()
            .map_err(|e| RuleSetError::Encode {
                path: path.to_path_buf(),
                message: gaitlab_core::limits::shorten(&e.to_string()),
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
                message: gaitlab_core::limits::shorten(&e.to_string()),
            })?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            Some(other) => {
                return Err(RuleSetError::Schema {
                    path: path.to_path_buf(),
                    found: gaitlab_core::limits::excerpt(other),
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
            message: gaitlab_core::limits::shorten(&e.to_string()),
        })?;
        if let Some(h) = &file.urdf_sha256 {
            if h.len() != 64 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(RuleSetError::Invalid {
                    path: path.to_path_buf(),
                    message: format!(
                        "urdf_sha256 must be 64 hex digits, got {:?}",
                        gaitlab_core::limits::excerpt(h)
                    ),
                });
            }
        }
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

    /// Read and validate a rule set file (at most `limits::MAX_FILE_BYTES`).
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

/// The directory of `path` ("." for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// `to` relative to the directory `from`, both absolute and canonical: `..` for every
/// component of `from` past their common prefix, then the rest of `to`.
fn relative_path(from: &Path, to: &Path) -> PathBuf {
    let (from, to): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..from.len() {
        out.push("..");
    }
    for c in &to[common..] {
        out.push(c);
    }
    out
}
