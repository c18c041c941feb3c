//! The user's input files that are not the lab's own documents: a TOML file of physics
//! parameters, a rule set read as exact bytes (for
//! hashing) and the URDF a rule set names. Every error names the file, and the field
//! when there is one.

use std::path::{Path, PathBuf};

use crate::files::{self, FileError};
use crate::ruleset::{RuleSetError, RuleSetFile};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::urdf::UrdfError;
use gaitlab_physics::{OverrideError, Overrides, PhysicsInputs, PhysicsParams};

/// Why an input file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error(transparent)]
    File(#[from] FileError),
    /// A physics parameter file that does not parse or whose values are out of range.
    #[error("{}: {message}", .path.display())]
    Physics { path: PathBuf, message: String },
    #[error("{}: not UTF-8 text", .path.display())]
    NotUtf8 { path: PathBuf },
    #[error(transparent)]
    RuleSet(#[from] RuleSetError),
    #[error(transparent)]
    Override(#[from] OverrideError),
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    /// The URDF a rule set was learned with (its field `urdf`) cannot be read. Boxed:
    /// a URDF error is large, and this error travels through every input's `Result`.
    #[error("{}: field `urdf`", .rules.display())]
    RecordedUrdf {
        rules: PathBuf,
        source: Box<UrdfError>,
    },
    /// The URDF a rule set names is not the file it was learned with.
    #[error("{}: field `urdf`: {} has changed since the rule set was learned (SHA-256 {found}, recorded {recorded})", .rules.display(), .urdf.display())]
    UrdfChanged {
        rules: PathBuf,
        urdf: PathBuf,
        recorded: String,
        found: String,
    },
}

/// The physics parameters of the TOML file at `path` (any subset of an experiment file's
/// `[physics]` table), validated; the built-in ones when there is no file.
pub(crate) fn load_physics(path: Option<&Path>) -> Result<PhysicsParams, InputError> {
    let Some(p) = path else {
        return Ok(PhysicsParams::default());
    };
    let text = files::read_to_string(p)?;
    let params: PhysicsParams = toml::from_str(&text).map_err(|e| InputError::Physics {
        path: p.to_path_buf(),
        message: gaitlab_core::limits::shorten(&e.to_string()),
    })?;
    params.validate().map_err(|message| InputError::Physics {
        path: p.to_path_buf(),
        message,
    })?;
    Ok(params)
}

/// The physics model's inputs as the flags `--set`, `--physics FILE` and `--urdf FILE`
/// give them, read and checked in that order: the overrides, the physics parameters
/// (the built-in ones without a file), and the URDF text with its label (`urdf`, or
/// `default_urdf` when `None`: the embedded OCT1-b, or the rule set's recorded one).
/// The one place every command builds its physics recipe from.
pub fn load_physics_inputs(
    set: &[String],
    physics: Option<&Path>,
    urdf: Option<&Path>,
    default_urdf: impl FnOnce() -> Result<(String, String), InputError>,
) -> Result<PhysicsInputs, InputError> {
    let overrides = Overrides::parse(set)?;
    let physics = load_physics(physics)?;
    let (urdf_xml, urdf_label) = match urdf {
        Some(p) => gaitlab_core::oct1b::urdf_text_or_embedded(Some(p))?,
        None => default_urdf()?,
    };
    Ok(PhysicsInputs {
        urdf_xml,
        urdf_label,
        overrides,
        physics,
    })
}

/// The embedded OCT1-b's text and label: [`load_physics_inputs`]'s usual default.
pub fn embedded_urdf() -> Result<(String, String), InputError> {
    Ok(gaitlab_core::oct1b::urdf_text_or_embedded(None)?)
}

/// A rule set file: its exact bytes (vetting and deployment hash them) and its contents.
pub fn read_rule_set(rules: &Path) -> Result<(Vec<u8>, RuleSetFile), InputError> {
    let bytes = files::read_bytes(rules)?;
    let text = String::from_utf8(bytes.clone()).map_err(|_| InputError::NotUtf8 {
        path: rules.to_path_buf(),
    })?;
    let file = RuleSetFile::from_json(&text, rules)?;
    Ok((bytes, file))
}

/// The text and label of the URDF the rule set `file` (read from `rules`) was learned
/// with: the embedded model, or the file `urdf` names (relative to the rule set's
/// directory), whose SHA-256 must be the recorded one.
pub fn recorded_urdf(file: &RuleSetFile, rules: &Path) -> Result<(String, String), InputError> {
    let recorded = |source| InputError::RecordedUrdf {
        rules: rules.to_path_buf(),
        source: Box::new(source),
    };
    let Some(path) = file.urdf_path(rules) else {
        return gaitlab_core::oct1b::urdf_text_or_embedded(None).map_err(recorded);
    };
    let label = path.display().to_string();
    let bytes = gaitlab_core::limits::read_bounded(&path).map_err(|error| {
        recorded(UrdfError::Read {
            file: label.clone(),
            error,
        })
    })?;
    if let Some(expected) = &file.urdf_sha256 {
        let found = crate::provenance::sha256_hex(&bytes);
        if !found.eq_ignore_ascii_case(expected) {
            return Err(InputError::UrdfChanged {
                rules: rules.to_path_buf(),
                urdf: path,
                recorded: expected.clone(),
                found,
            });
        }
    }
    let xml = String::from_utf8(bytes).map_err(|_| {
        recorded(UrdfError::Read {
            file: label.clone(),
            error: std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"),
        })
    })?;
    Ok((xml, label))
}

/// The robot the rule set `file` (read from `rules`) was learned with (as
/// [`recorded_urdf`] finds it).
pub fn recorded_robot(file: &RuleSetFile, rules: &Path) -> Result<RobotSpec, InputError> {
    let (xml, label) = recorded_urdf(file, rules)?;
    gaitlab_core::urdf::robot_from_str(&xml, &label).map_err(|source| InputError::RecordedUrdf {
        rules: rules.to_path_buf(),
        source: Box::new(source),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn physics_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("physics.toml");
        std::fs::write(&p, "ground_friction = -1.0\n").unwrap();
        let e = load_physics(Some(&p)).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: physics.ground_friction", p.display())),
            "{e}"
        );
        std::fs::write(&p, "dt = \"x\"\n").unwrap();
        let e = load_physics(Some(&p)).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}: TOML parse error", p.display())));
        assert!(!e.ends_with('\n'), "{e:?}");
        assert_eq!(load_physics(None).unwrap(), PhysicsParams::default());
    }

    #[test]
    fn a_rule_set_that_is_not_text_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("rules.json");
        std::fs::write(&p, b"\xff\xfe").unwrap();
        let e = read_rule_set(&p).unwrap_err();
        assert_eq!(e.to_string(), format!("{}: not UTF-8 text", p.display()));
        let missing = dir.path().join("none.json");
        let e = read_rule_set(&missing).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("cannot read {}: ", missing.display())),
            "{e}"
        );
        assert_eq!(e.matches("os error 2").count(), 1, "{e}");
    }

    #[test]
    fn physics_inputs_are_read_in_flag_order_with_the_default_urdf_last() {
        let dir = tempfile::tempdir().unwrap();
        let never = || -> Result<(String, String), InputError> { panic!("not needed") };
        // --set first: a bad override is named before the other inputs are read.
        let missing = dir.path().join("none.toml");
        let e = load_physics_inputs(&["frction=1".into()], Some(&missing), None, never)
            .unwrap_err()
            .to_string();
        assert!(e.contains("frction"), "{e}");
        // Then --physics.
        let e = load_physics_inputs(&[], Some(&missing), None, never)
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.toml"), "{e}");
        // Then the URDF: the file given, else the default.
        let urdf = dir.path().join("r.urdf");
        std::fs::write(&urdf, gaitlab_core::oct1b::OCT1B_URDF).unwrap();
        let given = load_physics_inputs(&["kp=2".into()], None, Some(&urdf), never).unwrap();
        assert_eq!(given.urdf_label, urdf.display().to_string());
        assert_eq!(given.overrides, Overrides::parse(&["kp=2"]).unwrap());
        assert_eq!(given.physics, PhysicsParams::default());
        let default = load_physics_inputs(&[], None, None, embedded_urdf).unwrap();
        assert_eq!(default.urdf_label, gaitlab_core::oct1b::EMBEDDED_URDF_LABEL);
    }
}
