//! The robot gaitlab ships: `models/oct1b.urdf` (the file is this crate's
//! `models/oct1b.urdf`; the workspace's `models/` links to it), embedded so that every command runs
//! without setup, and the choice every command makes between a given URDF file and it.

use std::path::Path;

use crate::robot::RobotSpec;
use crate::urdf::{robot_from_file, robot_from_str, UrdfError};

/// The URDF file shipped with gaitlab, embedded so that every command runs without setup.
pub const OCT1B_URDF: &str = include_str!("../models/oct1b.urdf");

/// How outputs name the embedded robot description (instead of a path).
pub const EMBEDDED_URDF_LABEL: &str = "models/oct1b.urdf (embedded)";

impl RobotSpec {
    /// The embedded `models/oct1b.urdf`.
    pub fn oct1b() -> Self {
        robot_from_str(OCT1B_URDF, EMBEDDED_URDF_LABEL)
            .expect("the embedded URDF is valid (checked by tests)")
    }
}

/// The robot a command runs on: the file at `path`, or the embedded
/// `models/oct1b.urdf` when there is none; with the label outputs record for it.
pub fn robot_or_embedded(path: Option<&Path>) -> Result<(RobotSpec, String), UrdfError> {
    match path {
        Some(p) => Ok((robot_from_file(p)?, p.display().to_string())),
        None => Ok((RobotSpec::oct1b(), EMBEDDED_URDF_LABEL.into())),
    }
}

/// The text of the URDF at `path`, or of the embedded `models/oct1b.urdf` when there is
/// none, with its label (the physics model loads the text itself).
pub fn urdf_text_or_embedded(path: Option<&Path>) -> Result<(String, String), UrdfError> {
    match path {
        Some(p) => {
            let file = p.display().to_string();
            let xml = crate::limits::read_bounded_string(p).map_err(|error| UrdfError::Read {
                file: file.clone(),
                error,
            })?;
            Ok((xml, file))
        }
        None => Ok((OCT1B_URDF.to_string(), EMBEDDED_URDF_LABEL.into())),
    }
}
