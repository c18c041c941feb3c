//! The corrections file (`corrections.json`, schema `gaitlab.corrections/1`): what the
//! grounding rounds of one run measured, with where it came from (the URDF by its
//! SHA-256, the controller and the physics parameters the moves were measured under,
//! each round) so that `gaitlab vet --corrections` can refuse it for another robot or
//! controller.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files;
use crate::grounding::Round;
use crate::provenance::Hashed;
use gaitlab_boat::corrections::{self, Correction};
use gaitlab_boat::legs::LegsGains;
use gaitlab_core::execution::Controller;
use gaitlab_physics::PhysicsParams;

pub const CORRECTIONS_SCHEMA: &str = "gaitlab.corrections/1";

/// The file's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrectionsFile {
    pub schema: String,
    pub gaitlab_version: String,
    /// The run's seed.
    pub seed: u64,
    /// The robot the moves were measured on (the nominal one of the experiment).
    pub urdf: Hashed,
    /// The controller that executed them, and the physics they ran on.
    pub controller: Controller,
    pub physics: PhysicsParams,
    pub rounds: Vec<Round>,
    pub corrections: Vec<Correction>,
    /// The legs boat's gains fitted to every move measured, when the run's boat is the
    /// legs boat (`vet --corrections` then predicts with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legs: Option<LegsGains>,
}

/// Why a corrections file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CorrectionsError {
    #[error(transparent)]
    File(#[from] files::FileError),
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

impl CorrectionsFile {
    /// Read and check a file; every error names the file (and the field).
    pub fn read(path: &Path) -> Result<CorrectionsFile, CorrectionsError> {
        let text = files::read_to_string(path)?;
        let bad = |message: String| CorrectionsError::Invalid {
            path: path.display().to_string(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a corrections file: {e}")))?;
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(CORRECTIONS_SCHEMA) => {}
            found => {
                return Err(bad(format!(
                    "schema {found:?} is not supported (expected {CORRECTIONS_SCHEMA:?})"
                )))
            }
        }
        let file: CorrectionsFile =
            serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        corrections::validate(&file.corrections).map_err(|e| bad(e.replace("boat.", "")))?;
        if let Some(g) = &file.legs {
            g.validate().map_err(|e| bad(e.replace("boat.", "")))?;
        }
        Ok(file)
    }

    /// Check that the corrections were measured on this robot under this controller;
    /// the message names the field that differs.
    pub fn check_matches(
        &self,
        path: &Path,
        urdf_sha256: &str,
        controller: &Controller,
    ) -> Result<(), CorrectionsError> {
        let bad = |message: String| CorrectionsError::Invalid {
            path: path.display().to_string(),
            message,
        };
        if self.urdf.sha256 != urdf_sha256 {
            return Err(bad(format!(
                "urdf: measured on {} (SHA-256 {}), not on the robot vetted here (SHA-256 {urdf_sha256})",
                self.urdf.source, self.urdf.sha256
            )));
        }
        if &self.controller != controller {
            return Err(bad(format!(
                "controller: measured under {:?}, the rule set runs under {:?}",
                self.controller, controller
            )));
        }
        Ok(())
    }

    /// Write it atomically, pretty-printed.
    pub fn write(&self, path: &Path) -> Result<(), files::FileError> {
        let mut text = serde_json::to_string_pretty(self).expect("corrections serialize");
        text.push('\n');
        files::write_atomic(path, text.as_bytes())
    }
}
