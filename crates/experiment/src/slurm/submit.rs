//! Submitting the scripts with `sbatch`, each after every task of the one before has
//! succeeded.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::{parse_job_id, Scripts, SlurmError};

/// The job ids of a submission.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submitted {
    pub shards: String,
    pub sweep_family: Option<String>,
    pub merge: String,
}

impl Submitted {
    /// Every id, comma-separated, as squeue and sacct take them.
    pub fn ids(&self) -> String {
        let mut ids = vec![self.shards.as_str()];
        ids.extend(self.sweep_family.as_deref());
        ids.push(&self.merge);
        ids.join(",")
    }
}

/// The executable `name` in the directories of `path` (the value of `PATH`), as a shell
/// finds it; `None` if there is none. Looked up before anything is written, so that a
/// missing sbatch leaves the output directory as it was.
pub fn find_on_path(name: &str, path: Option<&OsStr>) -> Option<PathBuf> {
    std::env::split_paths(path?)
        .map(|dir| dir.join(name))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

/// Run `sbatch --parsable ARGS SCRIPT` and return the job id.
fn sbatch(program: &OsStr, args: &[String], script: &Path) -> Result<String, SlurmError> {
    let output = Command::new(program)
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => SlurmError::SbatchMissing,
            _ => SlurmError::SbatchFailed {
                script: script.to_path_buf(),
                status: "did not start".into(),
                stderr: e.to_string(),
            },
        })?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(SlurmError::SbatchFailed {
            script: script.to_path_buf(),
            status: output.status.to_string(),
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        });
    }
    parse_job_id(&stdout).ok_or_else(|| SlurmError::NoJobId {
        script: script.to_path_buf(),
        stdout: stdout.trim().to_string(),
    })
}

/// Submit the scripts, each after every task of the one before has succeeded. `program`
/// is the sbatch to run ([`find_on_path`]).
pub fn submit(program: &OsStr, scripts: &Scripts) -> Result<Submitted, SlurmError> {
    let after = |id: &str| vec![format!("--dependency=afterok:{id}")];
    let shards = sbatch(program, &[], &scripts.shards)?;
    let sweep_family = match &scripts.sweep_family {
        Some(p) => Some(sbatch(program, &after(&shards), p)?),
        None => None,
    };
    let last = sweep_family.as_deref().unwrap_or(&shards);
    let merge = sbatch(program, &after(last), &scripts.merge)?;
    Ok(Submitted {
        shards,
        sweep_family,
        merge,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slurm::SPAWN;

    /// A stand-in for sbatch: a shell script that logs its arguments and answers `out`.
    #[cfg(unix)]
    fn fake_sbatch(dir: &Path, body: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.join("sbatch");
        std::fs::write(
            &p,
            format!(
                "#!/bin/sh\necho \"$@\" >> {}/calls\n{body}\n",
                dir.display()
            ),
        )
        .unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        p
    }

    fn scripts(sweep_family: bool) -> Scripts {
        Scripts {
            shards: "/d/s.sbatch".into(),
            sweep_family: sweep_family.then(|| "/d/f.sbatch".into()),
            merge: "/d/m.sbatch".into(),
        }
    }

    #[cfg(unix)]
    #[test]
    fn submit_chains_each_script_after_the_one_before() {
        let _lock = SPAWN.lock().unwrap_or_else(|e| e.into_inner());
        let dir = tempfile::tempdir().unwrap();
        // A job id from the script's name; the merge's with a cluster.
        let fake = fake_sbatch(
            dir.path(),
            "case \"$*\" in *s.sbatch) echo 77 ;; *f.sbatch) echo 78 ;; *) echo '79;c1' ;; esac",
        );
        let ids = submit(fake.as_os_str(), &scripts(false)).unwrap();
        assert_eq!(
            ids,
            Submitted {
                shards: "77".into(),
                sweep_family: None,
                merge: "79".into()
            }
        );
        assert_eq!(ids.ids(), "77,79");
        let ids = submit(fake.as_os_str(), &scripts(true)).unwrap();
        assert_eq!(ids.sweep_family.as_deref(), Some("78"));
        assert_eq!(ids.ids(), "77,78,79");
        let calls = std::fs::read_to_string(dir.path().join("calls")).unwrap();
        assert_eq!(
            calls,
            "--parsable /d/s.sbatch\n--parsable --dependency=afterok:77 /d/m.sbatch\n\
             --parsable /d/s.sbatch\n--parsable --dependency=afterok:77 /d/f.sbatch\n\
             --parsable --dependency=afterok:78 /d/m.sbatch\n"
        );
    }

    #[cfg(unix)]
    #[test]
    fn sbatch_missing_failing_or_mute_is_named() {
        let _lock = SPAWN.lock().unwrap_or_else(|e| e.into_inner());
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-sbatch");
        let e = submit(missing.as_os_str(), &scripts(false)).unwrap_err();
        assert!(matches!(e, SlurmError::SbatchMissing), "{e}");
        assert!(e.to_string().contains("sbatch not found on PATH"));
        let fake = fake_sbatch(
            dir.path(),
            "echo 'sbatch: error: invalid partition' >&2; exit 1",
        );
        let e = submit(fake.as_os_str(), &scripts(false))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/d/s.sbatch") && e.contains("invalid partition"),
            "{e}"
        );
        let fake = fake_sbatch(dir.path(), "echo 'Submitted batch job'");
        let e = submit(fake.as_os_str(), &scripts(false))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a job id"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn sbatch_is_found_on_path_only_when_executable() {
        let _lock = SPAWN.lock().unwrap_or_else(|e| e.into_inner());
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        std::fs::write(a.path().join("sbatch"), "not executable").unwrap();
        let fake = fake_sbatch(b.path(), "echo 1");
        let path = std::env::join_paths([a.path(), b.path()]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&path)), Some(fake));
        let path = std::env::join_paths([a.path()]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&path)), None);
        assert_eq!(find_on_path("sbatch", None), None);
    }
}
