//! Boat parameter files (`--boat-params FILE`): a `[boat]` table as in an experiment
//! file, written by `gaitlab calibrate` with the evidence of the fit (`[calibration]`:
//! what was measured on which robot, the residuals; `[[transition]]`: every designed
//! transition, measured and predicted). A hand-written file with only `[boat]` works too.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::calibration::design::{DesignSettings, MIN_TRANSITIONS};
use crate::calibration::fit::{Fit, Uncertainty};
use crate::calibration::residuals::{Calibration, Residuals, TransitionRow};
use crate::calibration::table::TableFit;
use crate::files::{self, FileError};
use crate::provenance::Hashed;
use gaitlab_boat::BoatParams;
use gaitlab_core::execution::Controller;
use gaitlab_physics::Overrides;

/// The `schema` of a file `gaitlab calibrate` writes.
pub(crate) const SCHEMA: &str = "gaitlab.boat-params/1";

/// Where the fitted parameters came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationRecord {
    pub gaitlab_version: String,
    /// The robot measured, with the SHA-256 of its URDF text.
    pub urdf: Hashed,
    /// `--set` overrides of the physics robot measured.
    pub overrides: Overrides,
    /// SHA-256 of the canonical JSON of the physics parameters.
    pub physics_sha256: String,
    pub design: DesignSettings,
    /// How the measured moves were executed (the boat fitted moves as this controller
    /// does). Absent in files older than the field: simultaneous.
    #[serde(default)]
    pub controller: Controller,
    pub fit: Fit,
    pub residuals: Residuals,
    /// Bootstrap spread of p, c_v, c_θ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
    /// The measured table's held-out statistics, when the file has a table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_fit: Option<TableFit>,
}

/// A boat parameter file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoatParamsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    pub boat: BoatParams,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<CalibrationRecord>,
    #[serde(default, rename = "transition", skip_serializing_if = "Vec::is_empty")]
    pub transitions: Vec<TransitionRow>,
}

/// Why a boat parameter file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum BoatParamsError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl BoatParamsFile {
    /// The file `gaitlab calibrate` writes for `calibration`.
    pub(crate) fn from_calibration(c: &Calibration, record: CalibrationRecord) -> Self {
        BoatParamsFile {
            schema: Some(SCHEMA.into()),
            boat: c.params.clone(),
            calibration: Some(record),
            transitions: c.rows.clone(),
        }
    }

    /// Parse a document; `path` names it in errors.
    pub(crate) fn from_toml(text: &str, path: &Path) -> Result<Self, BoatParamsError> {
        let invalid = |message: String| BoatParamsError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let file: BoatParamsFile = toml::from_str(text)
            .map_err(|e| invalid(gaitlab_core::limits::shorten(&e.to_string())))?;
        if let Some(s) = &file.schema {
            if s != SCHEMA {
                return Err(invalid(format!(
                    "schema: expected \"{SCHEMA}\", found \"{}\"",
                    gaitlab_core::limits::excerpt(s)
                )));
            }
        }
        file.boat.validate().map_err(invalid)?;
        // A file `gaitlab calibrate` wrote carries its evidence: parameters fitted from
        // fewer moves than a calibration needs were not determined (docs/limits.md).
        if file.calibration.is_some() {
            let fitted = file.transitions.iter().filter(|t| !t.fell).count();
            if fitted < MIN_TRANSITIONS {
                return Err(invalid(format!(
                    "transition: the calibration has {fitted} transitions without a fall, fewer than the {MIN_TRANSITIONS} a fit needs; its [boat] was not determined"
                )));
            }
        }
        Ok(file)
    }

    /// Read a boat parameter file.
    pub fn load(path: &Path) -> Result<Self, BoatParamsError> {
        Self::from_toml(&files::read_to_string(path)?, path)
    }

    /// The TOML text, with a header saying what the file is.
    pub(crate) fn to_toml(&self, path: &Path) -> Result<String, BoatParamsError> {
        let body = toml::to_string(self).map_err(|e| BoatParamsError::Invalid {
            path: path.to_path_buf(),
            message: format!("cannot encode: {e}"),
        })?;
        Ok(format!(
            "# Boat model parameters (paper §4) for `--boat-params`. Only [boat] is read;\n\
             # [calibration] and [[transition]] are the evidence `gaitlab calibrate` found.\n\n{body}"
        ))
    }

    /// Write atomically (a temporary file renamed into place).
    pub(crate) fn write(&self, path: &Path) -> Result<(), BoatParamsError> {
        files::write_atomic(path, self.to_toml(path)?.as_bytes())?;
        Ok(())
    }
}

/// Read the boat parameters of a file (`--boat-params`).
pub fn load_params(path: &Path) -> Result<BoatParams, BoatParamsError> {
    Ok(BoatParamsFile::load(path)?.boat)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_written_boat_table_is_enough() {
        let f =
            BoatParamsFile::from_toml("[boat]\np = 1.5\nc_v = 0.9\n", Path::new("b.toml")).unwrap();
        assert_eq!(f.boat.p, 1.5);
        assert_eq!(f.boat.c_v, 0.9);
        assert_eq!(f.boat.q, 1.0, "the rest are the paper's");
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        for (text, field) in [
            ("[boat]\np = -1\n", "boat.p"),
            ("[boat]\nc_vv = 1\n", "c_vv"),
            ("p = 1\n", "p"),
            ("schema = \"other/1\"\n[boat]\n", "schema"),
            ("[boat]\n[boat.noise]\np_spread = 2\n", "p_spread"),
            ("", "boat"),
        ] {
            let e = BoatParamsFile::from_toml(text, Path::new("dir/b.toml"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("dir/b.toml") && e.contains(field),
                "{text:?}: {e}"
            );
        }
    }
}
