//! Units of work and their completeness markers (docs/decisions.md §10). A unit (one learning run, one rule set's vetting, the
//! sweep's vettings at one value, the family's on one robot, the outputs of `learn`,
//! `vet`, `trial`...) writes its files into its own directory, then `complete.json`
//! last, atomically: what the unit was computed from (`inputs_sha256`) and the SHA-256 of
//! every file it covers. A directory without a marker, or whose marker does not match
//! its inputs or its files, holds an incomplete unit, whatever files it has.
//!
//! The same markers decide what a command may do with an `--out` that is not empty
//! ([`prepare_dir`]): replace what a complete earlier gaitlab output wrote (its marker
//! lists it), refuse anything else.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::files::{self, FileError};
use crate::provenance::sha256_hex;

/// The marker's file name, in the unit's directory.
pub(crate) const MARKER: &str = "complete.json";
const SCHEMA: &str = "gaitlab-unit/1";

/// `complete.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Marker {
    schema: String,
    /// What the unit is, for a reader ("learning, seed 3").
    unit: String,
    /// SHA-256 of what the unit was computed from.
    inputs_sha256: String,
    /// Every file of the unit (its directory's files, not its subdirectories) with its
    /// SHA-256.
    files: BTreeMap<String, String>,
}

/// Why an output directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    #[error(transparent)]
    File(#[from] FileError),
    /// The directory holds something no complete gaitlab output accounts for.
    #[error("{dir} is not empty and {why}; remove it or choose another --out (nothing in it was changed)", dir = .dir.display())]
    Foreign { dir: PathBuf, why: String },
}

/// SHA-256 of the parts that identify a unit's inputs, in order.
pub fn inputs_hash(parts: &[&[u8]]) -> String {
    let mut all = Vec::new();
    for p in parts {
        // Length-prefixed, so that ("ab", "c") and ("a", "bc") differ.
        all.extend_from_slice(&(p.len() as u64).to_le_bytes());
        all.extend_from_slice(p);
    }
    sha256_hex(&all)
}

/// A temporary file of an atomic write that never got renamed (the writer was killed):
/// tempfile's names, `.tmp` and six characters.
pub fn is_temp(name: &str) -> bool {
    name.strip_prefix(".tmp")
        .is_some_and(|rest| rest.len() == 6 && rest.chars().all(|c| c.is_ascii_alphanumeric()))
}

/// The unit's files: the regular files of `dir` but the marker and temporary files, sorted.
fn unit_files(dir: &Path) -> Result<Vec<String>, FileError> {
    let err = |source| FileError::Read {
        path: dir.to_path_buf(),
        error: source,
    };
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir).map_err(err)? {
        let e = e.map_err(err)?;
        let name = e.file_name().to_string_lossy().into_owned();
        if e.file_type().map_err(err)?.is_file() && name != MARKER && !is_temp(&name) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

fn file_hash(path: &Path) -> Result<String, FileError> {
    std::fs::read(path)
        .map(|b| sha256_hex(&b))
        .map_err(|source| FileError::Read {
            path: path.to_path_buf(),
            error: source,
        })
}

/// Mark the unit in `dir` complete: call after every one of its files is written.
pub fn mark(dir: &Path, unit: &str, inputs_sha256: &str) -> Result<(), FileError> {
    let mut files = BTreeMap::new();
    for name in unit_files(dir)? {
        files.insert(name.clone(), file_hash(&dir.join(&name))?);
    }
    let marker = Marker {
        schema: SCHEMA.into(),
        unit: unit.into(),
        inputs_sha256: inputs_sha256.into(),
        files,
    };
    let mut json = serde_json::to_string_pretty(&marker).expect("the marker serializes");
    json.push('\n');
    files::write_atomic(&dir.join(MARKER), json.as_bytes())
}

fn read_marker(dir: &Path) -> Option<Marker> {
    let text = files::read_to_string(&dir.join(MARKER)).ok()?;
    let m: Marker = serde_json::from_str(&text).ok()?;
    (m.schema == SCHEMA).then_some(m)
}

/// The unit in `dir` is complete, computed from `inputs_sha256`, and its files are those
/// it wrote, byte for byte.
pub fn is_complete(dir: &Path, inputs_sha256: &str) -> bool {
    let Some(m) = read_marker(dir) else {
        return false;
    };
    m.inputs_sha256 == inputs_sha256
        && unit_files(dir).is_ok_and(|names| names.iter().eq(m.files.keys()))
        && m.files
            .iter()
            .all(|(name, h)| file_hash(&dir.join(name)).is_ok_and(|x| x == *h))
}

/// Markers under `root`, at any depth (for "3 of 10 units complete").
pub fn count_markers(root: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(root) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            n += count_markers(&p);
        } else if e.file_name() == MARKER {
            n += 1;
        }
    }
    n
}

/// Remove the temporary files that killed writes left under `root`, at any depth.
pub fn remove_temps(root: &Path) -> Result<(), FileError> {
    let err = |path: &Path, source| FileError::Write {
        path: path.to_path_buf(),
        error: source,
    };
    let Ok(entries) = std::fs::read_dir(root) else {
        return Ok(());
    };
    for e in entries {
        let e = e.map_err(|s| err(root, s))?;
        let p = e.path();
        let kind = e.file_type().map_err(|s| err(&p, s))?;
        if kind.is_dir() {
            remove_temps(&p)?;
        } else if kind.is_file() && is_temp(&e.file_name().to_string_lossy()) {
            std::fs::remove_file(&p).map_err(|s| err(&p, s))?;
        }
    }
    Ok(())
}

/// Make `dir` ready for a command's outputs (one unit, e.g. `learn --out`): a missing or
/// empty directory is used; one that holds exactly a complete earlier gaitlab output (its
/// marker and the files it lists, perhaps temporary files, and subdirectories that are
/// complete outputs of their own, which stay) has those files removed; anything else is
/// refused and left as it is.
pub fn prepare_dir(dir: &Path) -> Result<(), DirError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        // Missing (or not readable: the first write names the problem).
        return Ok(());
    };
    let mut names = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_dir() {
            // Another output with its own marker (`vet/` beside a learned rule set) is
            // its own unit: left as it is.
            if e.path().join(MARKER).is_file() {
                continue;
            }
            return Err(DirError::Foreign {
                dir: dir.to_path_buf(),
                why: format!(
                    "holds a directory {name}/ that no earlier gaitlab output of this kind writes"
                ),
            });
        }
        names.push(name);
    }
    if names.is_empty() {
        return Ok(());
    }
    let Some(m) = read_marker(dir) else {
        return Err(DirError::Foreign {
            dir: dir.to_path_buf(),
            why: format!("holds no {MARKER} of a complete earlier gaitlab output"),
        });
    };
    if let Some(other) = names
        .iter()
        .find(|n| *n != MARKER && !is_temp(n) && !m.files.contains_key(*n))
    {
        return Err(DirError::Foreign {
            dir: dir.to_path_buf(),
            why: format!("holds {other}, which its {MARKER} does not list"),
        });
    }
    // The marker goes first: a removal stopped half-way leaves an incomplete directory,
    // never one that claims to be complete.
    for name in
        std::iter::once(MARKER).chain(names.iter().map(String::as_str).filter(|n| *n != MARKER))
    {
        let p = dir.join(name);
        std::fs::remove_file(&p).map_err(|source| FileError::Write {
            path: p,
            error: source,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unit_is_complete_only_with_its_marker_and_its_files_unchanged() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("seed-1");
        files::write_atomic(&dir.join("a.csv"), b"1\n").unwrap();
        files::write_atomic(&dir.join("b.svg"), b"<svg/>").unwrap();
        std::fs::create_dir(dir.join("vet")).unwrap();
        let h = inputs_hash(&[b"learning", b"1"]);
        assert!(!is_complete(&dir, &h), "no marker yet");
        mark(&dir, "learning, seed 1", &h).unwrap();
        assert!(is_complete(&dir, &h));
        assert!(!is_complete(&dir, &inputs_hash(&[b"learning", b"2"])));
        // A leftover temporary file is not part of the unit.
        std::fs::write(dir.join(".tmpAbC123"), b"half").unwrap();
        assert!(is_complete(&dir, &h));
        std::fs::write(dir.join("b.svg"), b"<svg>edited</svg>").unwrap();
        assert!(!is_complete(&dir, &h), "a changed file");
        std::fs::write(dir.join("b.svg"), b"<svg/>").unwrap();
        std::fs::write(dir.join("c.txt"), b"x").unwrap();
        assert!(!is_complete(&dir, &h), "a file the marker does not list");
        std::fs::remove_file(dir.join("c.txt")).unwrap();
        std::fs::remove_file(dir.join("a.csv")).unwrap();
        assert!(!is_complete(&dir, &h), "a missing file");
        assert_eq!(count_markers(d.path()), 1);
        remove_temps(d.path()).unwrap();
        assert!(!dir.join(".tmpAbC123").exists());
    }

    #[test]
    fn inputs_hash_separates_its_parts() {
        assert_ne!(inputs_hash(&[b"ab", b"c"]), inputs_hash(&[b"a", b"bc"]));
    }

    #[test]
    fn temp_names_are_tempfiles() {
        assert!(is_temp(".tmpX7k2Qz"));
        assert!(!is_temp(".tmp"));
        assert!(!is_temp("tmpX7k2Qz"));
        assert!(!is_temp(".tmpX7k2Qz.svg"));
    }

    #[test]
    fn prepare_replaces_a_complete_output_and_refuses_anything_else() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("out");
        prepare_dir(&dir).unwrap();
        files::write_atomic(&dir.join("rules.json"), b"{}").unwrap();
        let e = prepare_dir(&dir).unwrap_err().to_string();
        assert!(e.contains("out is not empty") && e.contains(MARKER), "{e}");
        assert!(dir.join("rules.json").exists(), "nothing removed");
        mark(&dir, "learning, seed 1", "h").unwrap();
        std::fs::write(dir.join("notes.txt"), b"mine").unwrap();
        let e = prepare_dir(&dir).unwrap_err().to_string();
        assert!(e.contains("notes.txt"), "{e}");
        assert!(dir.join("rules.json").exists() && dir.join("notes.txt").exists());
        std::fs::remove_file(dir.join("notes.txt")).unwrap();
        // A subdirectory that is an output of its own stays; any other is refused.
        files::write_atomic(&dir.join("vet/vetting.json"), b"{}").unwrap();
        mark(&dir.join("vet"), "vet", "h").unwrap();
        prepare_dir(&dir).unwrap();
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("vet")]);
        std::fs::create_dir(dir.join("other")).unwrap();
        let e = prepare_dir(&dir).unwrap_err().to_string();
        assert!(e.contains("other/"), "{e}");
    }
}
