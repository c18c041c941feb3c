//! `gaitlab export-mjcf`: the robot the physics model simulates, written as MuJoCo MJCF
//! for cross-model checks with a second engine ([`gaitlab_physics::mjcf`] writes the
//! XML). This module writes the file through [`crate::files`] like every other output.

use std::path::{Path, PathBuf};

use crate::files::{self, FileError};
use gaitlab_physics::mjcf::{self, MjcfError};
use gaitlab_physics::PhysicsInputs;

/// The MJCF, and where it was written.
#[derive(Clone, Debug)]
pub struct MjcfExport {
    pub xml: String,
    /// How the MJCF's header names the URDF (a path, or the embedded robot's label).
    pub urdf_label: String,
    pub written: Option<PathBuf>,
}

/// Why the MJCF could not be exported; every message names the file, and the field or
/// element when one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum MjcfExportError {
    #[error(transparent)]
    Mjcf(#[from] MjcfError),
    #[error(transparent)]
    File(#[from] FileError),
}

/// Build the MJCF of the robot `robot` describes and, with `out`, write it atomically.
/// Nothing is written unless the robot converts.
pub fn export_mjcf(
    robot: &PhysicsInputs,
    out: Option<&Path>,
) -> Result<MjcfExport, MjcfExportError> {
    let xml = mjcf::to_mjcf(
        &robot.urdf_xml,
        &robot.urdf_label,
        &robot.overrides,
        robot.physics.clone(),
    )?;
    if let Some(path) = out {
        files::write_atomic(path, xml.as_bytes())?;
    }
    Ok(MjcfExport {
        xml,
        urdf_label: robot.urdf_label.clone(),
        written: out.map(Path::to_path_buf),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::{embedded_urdf, load_physics_inputs};

    #[test]
    fn writes_the_file_only_when_the_robot_converts() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("robot.xml");
        let robot =
            load_physics_inputs(&["friction=0.4".to_string()], None, None, embedded_urdf).unwrap();
        let done = export_mjcf(&robot, Some(&out)).unwrap();
        assert_eq!(files::read_to_string(&out).unwrap(), done.xml);
        assert!(done.xml.contains(r#"friction="0.4 "#));
        assert_eq!(done.urdf_label, gaitlab_core::oct1b::EMBEDDED_URDF_LABEL);
        // A robot that does not convert: an error, and no file.
        let never = dir.path().join("never.xml");
        let broken = PhysicsInputs {
            urdf_xml: "<robot name=\"x\"/>".to_string(),
            urdf_label: "x.urdf".to_string(),
            ..robot.clone()
        };
        let e = export_mjcf(&broken, Some(&never)).unwrap_err();
        assert!(e.to_string().contains("x.urdf"), "{e}");
        assert!(!never.exists());
        // Without `out`, nothing is written and the XML comes back.
        let printed = export_mjcf(&robot, None).unwrap();
        assert!(printed.written.is_none() && printed.xml.starts_with("<?xml"));
    }
}
