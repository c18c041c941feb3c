//! Submitting the scripts: the `sbatch` commands to run, one at a time, each after every
//! task of the script before has succeeded (`--dependency=afterok:ID`, with the ID sbatch
//! gave for that one). Nothing here runs a process: the caller runs each command and gives
//! back the job id it got.

use std::ffi::{OsStr, OsString};
use std::io;
use std::path::{Path, PathBuf};
use std::process::Output;

use super::{job_id, Scripts, SlurmError};

/// One `sbatch` to run: `program` with `args`, in the caller's working directory and
/// environment (the scripts `cd` into the output directory themselves).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SbatchCommand {
    pub program: PathBuf,
    pub args: Vec<OsString>,
    /// The script it submits (the last of `args`), which its errors name.
    pub script: PathBuf,
}

impl SbatchCommand {
    /// The job id from what running this command gave (`Command::output`'s result).
    pub fn job_id(&self, run: io::Result<Output>) -> Result<String, SlurmError> {
        job_id::job_id(&self.script, run)
    }
}

/// A submission under way: the scripts in the order they run, and the job ids of those
/// submitted so far, which the next command depends on.
#[derive(Clone, Debug)]
pub struct Submission {
    program: PathBuf,
    scripts: Scripts,
    ids: Vec<String>,
}

impl Submission {
    /// The submission of `scripts` with `program`, the sbatch to run ([`find_on_path`]).
    pub fn new(program: PathBuf, scripts: &Scripts) -> Self {
        Submission {
            program,
            scripts: scripts.clone(),
            ids: Vec::new(),
        }
    }

    /// The next command to run: `sbatch --parsable` (it prints the job id), after the
    /// job before if there is one; `None` once every script is submitted.
    pub fn next_command(&self) -> Option<SbatchCommand> {
        let script = self.scripts.in_order().get(self.ids.len())?.to_path_buf();
        let mut args = vec![OsString::from("--parsable")];
        if let Some(id) = self.ids.last() {
            args.push(format!("--dependency=afterok:{id}").into());
        }
        args.push(script.clone().into_os_string());
        Some(SbatchCommand {
            program: self.program.clone(),
            args,
            script,
        })
    }

    /// The job id sbatch gave for the command [`Submission::next_command`] returned.
    pub fn submitted(&mut self, id: String) {
        self.ids.push(id);
    }

    /// The job ids, once every script is submitted.
    pub fn finished(&self) -> Option<Submitted> {
        let ids = &self.ids;
        if ids.len() != self.scripts.in_order().len() {
            return None;
        }
        Some(Submitted {
            shards: ids[0].clone(),
            sweep_family: self.scripts.sweep_family.as_ref().map(|_| ids[1].clone()),
            merge: ids[ids.len() - 1].clone(),
        })
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    fn scripts(sweep_family: bool) -> Scripts {
        Scripts {
            shards: "/d/s.sbatch".into(),
            sweep_family: sweep_family.then(|| "/d/f.sbatch".into()),
            merge: "/d/m.sbatch".into(),
        }
    }

    /// Every command of a submission, given `ids` for their job ids in turn; and what
    /// it then says was submitted.
    fn drive(scripts: &Scripts, ids: &[&str]) -> (Vec<String>, Option<Submitted>) {
        let mut s = Submission::new("/bin/sbatch".into(), scripts);
        let mut calls = Vec::new();
        for id in ids {
            let Some(c) = s.next_command() else { break };
            assert_eq!(c.program, Path::new("/bin/sbatch"));
            assert_eq!(c.args.last(), Some(&c.script.clone().into_os_string()));
            let args: Vec<&str> = c.args.iter().map(|a| a.to_str().unwrap()).collect();
            calls.push(args.join(" "));
            assert_eq!(s.finished(), None, "finished before the last script");
            s.submitted(id.to_string());
        }
        assert_eq!(s.next_command(), None);
        (calls, s.finished())
    }

    #[test]
    fn each_script_is_submitted_after_the_one_before() {
        let (calls, ids) = drive(&scripts(false), &["77", "79"]);
        assert_eq!(
            calls,
            [
                "--parsable /d/s.sbatch",
                "--parsable --dependency=afterok:77 /d/m.sbatch"
            ]
        );
        let ids = ids.unwrap();
        assert_eq!(
            ids,
            Submitted {
                shards: "77".into(),
                sweep_family: None,
                merge: "79".into()
            }
        );
        assert_eq!(ids.ids(), "77,79");
        let (calls, ids) = drive(&scripts(true), &["77", "78", "79"]);
        assert_eq!(
            calls,
            [
                "--parsable /d/s.sbatch",
                "--parsable --dependency=afterok:77 /d/f.sbatch",
                "--parsable --dependency=afterok:78 /d/m.sbatch"
            ]
        );
        let ids = ids.unwrap();
        assert_eq!(ids.sweep_family.as_deref(), Some("78"));
        assert_eq!(ids.ids(), "77,78,79");
    }

    #[cfg(unix)]
    #[test]
    fn sbatch_is_found_on_path_only_when_executable() {
        use std::os::unix::fs::PermissionsExt;
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        std::fs::write(a.path().join("sbatch"), "not executable").unwrap();
        let fake = b.path().join("sbatch");
        std::fs::write(&fake, "#!/bin/sh\necho 1\n").unwrap();
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        let path = std::env::join_paths([a.path(), b.path()]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&path)), Some(fake));
        let path = std::env::join_paths([a.path()]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&path)), None);
        assert_eq!(find_on_path("sbatch", None), None);
    }
}
