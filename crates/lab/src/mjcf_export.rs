//! `gaitlab export-mjcf`: the robot the physics model simulates, written as MuJoCo MJCF
//! for cross-model checks with a second engine ([`gaitlab_physics::mjcf`] writes the
//! XML). This module loads the inputs, in flag order, and writes the file through
//! [`crate::files`] like every other output.

use std::path::{Path, PathBuf};

use crate::files::{self, FileError};
use crate::inputs::{self, InputError};
use gaitlab_core::urdf::UrdfError;
use gaitlab_physics::mjcf::{self, MjcfError};
use gaitlab_physics::overrides::{OverrideError, Overrides};

/// What to export: the flags of `export-mjcf`.
#[derive(Clone, Copy, Debug, Default)]
pub struct MjcfRequest<'a> {
    /// The URDF file; `None`: the embedded `models/oct1b.urdf`.
    pub urdf: Option<&'a Path>,
    /// `--set NAME=VALUE` items.
    pub set: &'a [String],
    /// TOML file of physics parameters; `None`: the built-in ones.
    pub physics: Option<&'a Path>,
    /// Where to write the MJCF; `None`: write nothing, the caller prints it.
    pub out: Option<&'a Path>,
}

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
    Override(#[from] OverrideError),
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Mjcf(#[from] MjcfError),
    #[error(transparent)]
    File(#[from] FileError),
}

/// Build the MJCF of `request` and, with `out`, write it atomically. Nothing is written
/// unless every input was valid.
pub fn export_mjcf(request: &MjcfRequest) -> Result<MjcfExport, MjcfExportError> {
    let overrides = Overrides::parse(request.set)?;
    let (urdf_xml, urdf_label) = gaitlab_core::oct1b::urdf_text_or_embedded(request.urdf)?;
    let physics = inputs::load_physics(request.physics)?;
    let xml = mjcf::to_mjcf(&urdf_xml, &urdf_label, &overrides, physics)?;
    if let Some(path) = request.out {
        files::write_atomic(path, xml.as_bytes())?;
    }
    Ok(MjcfExport {
        xml,
        urdf_label,
        written: request.out.map(Path::to_path_buf),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_the_file_only_when_every_input_is_valid() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("robot.xml");
        let set = vec!["friction=0.4".to_string()];
        let done = export_mjcf(&MjcfRequest {
            set: &set,
            out: Some(&out),
            ..MjcfRequest::default()
        })
        .unwrap();
        assert_eq!(files::read_to_string(&out).unwrap(), done.xml);
        assert!(done.xml.contains(r#"friction="0.4 "#));
        assert_eq!(done.urdf_label, gaitlab_core::oct1b::EMBEDDED_URDF_LABEL);
        // A bad override: an error naming it, and no file.
        let never = dir.path().join("never.xml");
        let bad = vec!["frction=0.4".to_string()];
        let e = export_mjcf(&MjcfRequest {
            set: &bad,
            out: Some(&never),
            ..MjcfRequest::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("frction"), "{e}");
        assert!(!never.exists());
        // Without `out`, nothing is written and the XML comes back.
        let printed = export_mjcf(&MjcfRequest::default()).unwrap();
        assert!(printed.written.is_none() && printed.xml.starts_with("<?xml"));
    }
}
