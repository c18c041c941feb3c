//! An experiment as Slurm job arrays (docs/cluster.md): the `sbatch` script whose task K
//! of N runs `gaitlab experiment FILE --shard K/N`; when the experiment has units that
//! vet every rule set (sweep values, family robots), a second array that runs the same
//! shards again once every seed is learned (a shard leaves those units pending until
//! then: `part.rs`); and the merge job (`--merge`) after the last array. Writing the
//! scripts, and submitting them chained with `--dependency=afterok`. The scripts are plain
//! text built here from a [`SlurmJob`], so that what a cluster runs is tested without one.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::file::ExperimentFile;
use gaitlab_lab::files::{self, FileError};

/// Most tasks of one array: Slurm's default `MaxArraySize` is 1001, clusters raise it;
/// beyond this many a study is better split into several experiments (docs/cluster.md).
pub const MAX_ARRAY_SIZE: usize = 10_000;

/// CPUs each shard asks for unless told (`--cpus-per-task`): a shard's units run in
/// parallel on them (`--jobs`), two keeps a task schedulable on almost any node.
pub const DEFAULT_CPUS_PER_TASK: u32 = 2;

/// Most CPUs one task may ask for (larger than any node).
pub const MAX_CPUS_PER_TASK: u32 = 4096;

/// Where the scripts and the jobs' logs go, under the experiment's output directory.
pub const SLURM_DIR: &str = "slurm";
pub const SHARDS_SCRIPT: &str = "shards.sbatch";
pub const SWEEP_FAMILY_SCRIPT: &str = "sweep-family.sbatch";
pub const MERGE_SCRIPT: &str = "merge.sbatch";

/// How an experiment's units are dealt to shards (`part.rs`): its (arm, seed) runs, each
/// learned and vetted on the nominal robot by one shard, and the units that vet every
/// rule set of an arm (sweep values, family robots), dealt round-robin separately.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardUnits {
    pub seed_runs: usize,
    pub all_seeds: usize,
}

impl ShardUnits {
    pub fn of(exp: &ExperimentFile) -> Self {
        let arms = exp.arms.len().max(1);
        let all_seeds = if exp.vet.enabled {
            exp.sweep.as_ref().map_or(0, |s| s.values.len())
                + exp.family.as_ref().map_or(0, |f| f.robots)
        } else {
            0
        };
        ShardUnits {
            seed_runs: exp.seeds.len() * arms,
            all_seeds: all_seeds * arms,
        }
    }

    /// Most shards that each own a unit.
    pub fn max_shards(&self) -> usize {
        self.seed_runs.max(self.all_seeds)
    }
}

/// Everything the two scripts say. Paths are absolute: the jobs run on other nodes, in
/// another working directory.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmJob {
    /// The experiment's name (`gaitlab-<name>` is the job name).
    pub name: String,
    /// The gaitlab binary the tasks run (on a shared filesystem, like `out`).
    pub binary: PathBuf,
    /// The experiment file.
    pub file: PathBuf,
    /// The output directory all shards write into, and the merge reads.
    pub out: PathBuf,
    /// The flags that change the experiment (`--seeds`, `--set`, `--boat-params`), passed
    /// on to every shard so that each runs the same experiment (docs/decisions.md §10:
    /// the run record names the experiment as run, flags applied).
    pub experiment_args: Vec<String>,
    /// Tasks in the array: shards 1..=N.
    pub array_size: usize,
    /// Units that vet every rule set: when there are any, a second array runs shards
    /// 1..=min(N, these) again after the first (only those shards own such units).
    pub all_seeds_units: usize,
    pub partition: Option<String>,
    /// Wall-clock limit of each task and of the merge, as Slurm writes it.
    pub time: Option<String>,
    pub cpus_per_task: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A flag's value that cannot be used; the message names the flag.
    #[error("{flag}: {message}")]
    Flag { flag: &'static str, message: String },
    #[error(
        "sbatch not found on PATH: run on a Slurm login node, or without --submit to write the scripts only"
    )]
    SbatchMissing,
    #[error("sbatch {script} failed ({status}): {stderr}")]
    SbatchFailed {
        script: PathBuf,
        status: String,
        stderr: String,
    },
    #[error("sbatch {script} printed {stdout:?}, not a job id (sbatch --parsable prints ID or ID;CLUSTER)")]
    NoJobId { script: PathBuf, stdout: String },
    #[error(transparent)]
    File(#[from] FileError),
}

fn flag(flag: &'static str, message: String) -> SlurmError {
    SlurmError::Flag { flag, message }
}

/// Check `--array-size`: every task must own a unit, so at most as many tasks as the
/// larger of the two kinds of units (seed runs, sweep and family units).
pub fn check_array_size(size: usize, units: ShardUnits) -> Result<(), SlurmError> {
    let most = units.max_shards();
    let message = if size == 0 {
        "must be at least 1".to_string()
    } else if size > MAX_ARRAY_SIZE {
        format!("{size} is more than {MAX_ARRAY_SIZE} tasks")
    } else if size > most {
        format!(
            "{size} tasks, but the experiment deals {} seed runs and {} sweep and family units to its shards: a task beyond {most} would have nothing to do, give at most {most}",
            units.seed_runs, units.all_seeds
        )
    } else {
        return Ok(());
    };
    Err(flag("--array-size", message))
}

/// The array size when none is given: one task per seed run (seeds × arms), so that every
/// seed is learned at once; at most [`MAX_ARRAY_SIZE`].
pub fn default_array_size(units: ShardUnits) -> usize {
    units.seed_runs.clamp(1, MAX_ARRAY_SIZE)
}

/// Check `--time`: Slurm's `[D-]HH:MM:SS` (minutes and seconds under 60), not zero.
pub fn check_time(time: &str) -> Result<(), SlurmError> {
    let bad = || {
        flag(
            "--time",
            format!("{time:?} is not a time limit HH:MM:SS or D-HH:MM:SS (e.g. 02:00:00)"),
        )
    };
    let (days, clock) = match time.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, time),
    };
    let number = |s: &str| -> Option<u64> {
        (!s.is_empty() && s.len() <= 5 && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    let days = match days {
        Some(d) => number(d).ok_or_else(bad)?,
        None => 0,
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let [h, m, s] = parts[..] else {
        return Err(bad());
    };
    let (h, m, s) = (
        number(h).ok_or_else(bad)?,
        number(m).ok_or_else(bad)?,
        number(s).ok_or_else(bad)?,
    );
    if m >= 60 || s >= 60 || (days > 0 && h >= 24) {
        return Err(bad());
    }
    if days + h + m + s == 0 {
        return Err(flag(
            "--time",
            "a limit of zero would end every task at once".into(),
        ));
    }
    Ok(())
}

/// Check `--partition`: one or more partition names, comma-separated.
pub fn check_partition(partition: &str) -> Result<(), SlurmError> {
    let ok = partition.split(',').all(|p| {
        !p.is_empty()
            && p.len() <= 64
            && p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    });
    if ok {
        Ok(())
    } else {
        Err(flag(
            "--partition",
            format!("{partition:?} is not a partition name (letters, digits, '-', '_', '.'; several separated by commas)"),
        ))
    }
}

/// Check `--cpus-per-task`.
pub fn check_cpus(cpus: u32) -> Result<(), SlurmError> {
    if (1..=MAX_CPUS_PER_TASK).contains(&cpus) {
        Ok(())
    } else {
        Err(flag(
            "--cpus-per-task",
            format!("{cpus} is not in 1..={MAX_CPUS_PER_TASK}"),
        ))
    }
}

/// Check the output directory's path: it goes into `#SBATCH --output=`, whose line ends at
/// a newline and whose file pattern a backslash turns off (`man sbatch`, filename pattern).
pub fn check_out(out: &Path) -> Result<(), SlurmError> {
    match out.to_str() {
        Some(text) if !text.contains(['\n', '\r', '\\']) => Ok(()),
        _ => Err(flag(
            "--out",
            format!(
                "{}: with --slurm the output directory's path must be UTF-8 without a newline or a backslash (Slurm's log file pattern cannot hold them)",
                out.display()
            ),
        )),
    }
}

/// `text` as one word of a POSIX shell: bare when it is plainly safe, else in single
/// quotes (inside which only `'` needs care: close, escaped quote, reopen).
pub fn shell_quote(text: &str) -> String {
    let bare = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c));
    if bare {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// `text` as the value of an `#SBATCH` option: sbatch reads these lines itself, not a
/// shell; it takes double quotes around a value with spaces, a backslash escapes the next
/// character, and an unescaped `#` starts a comment even inside quotes.
fn sbatch_quote(text: &str) -> String {
    let mut quoted = String::with_capacity(text.len() + 2);
    quoted.push('"');
    for c in text.chars() {
        if matches!(c, '"' | '\\' | '#') {
            quoted.push('\\');
        }
        quoted.push(c);
    }
    quoted.push('"');
    quoted
}

/// The `--output` file pattern of `pattern` (e.g. `shard-%a.out`) in `dir`: `%` is
/// Slurm's pattern character, so a `%` of the directory's path is written `%%`.
fn output_pattern(dir: &Path, pattern: &str) -> String {
    let dir = dir.to_string_lossy().replace('%', "%%");
    sbatch_quote(&format!("{}/{pattern}", dir.trim_end_matches('/')))
}

/// A path as one shell word, always single-quoted: the scripts read the same whatever
/// the path holds.
fn path_word(path: &Path) -> String {
    format!("'{}'", path.to_string_lossy().replace('\'', r"'\''"))
}

impl SlurmJob {
    /// The directory of the scripts and the logs.
    pub fn dir(&self) -> PathBuf {
        self.out.join(SLURM_DIR)
    }

    /// Tasks of the second array (sweep and family units); 0: there is none.
    pub fn second_pass(&self) -> usize {
        self.array_size.min(self.all_seeds_units)
    }

    /// The head of a script: job name, CPUs, log file, then partition and time if given.
    fn header(&self, job: &str, array: Option<usize>, log: &str) -> Vec<String> {
        let mut lines = vec![
            "#!/bin/bash".to_string(),
            format!("#SBATCH --job-name={}", sbatch_quote(job)),
        ];
        if let Some(n) = array {
            lines.push(format!("#SBATCH --array=1-{n}"));
        }
        lines.push(format!("#SBATCH --cpus-per-task={}", self.cpus_per_task));
        lines.push(format!(
            "#SBATCH --output={}",
            output_pattern(&self.dir(), log)
        ));
        if let Some(p) = &self.partition {
            lines.push(format!("#SBATCH --partition={p}"));
        }
        if let Some(t) = &self.time {
            lines.push(format!("#SBATCH --time={t}"));
        }
        lines
    }

    /// `gaitlab experiment FILE --out DIR <the experiment's flags>` then `tail`, as the
    /// script's last line (`exec`: the task's exit status is gaitlab's).
    fn command(&self, tail: &[String]) -> String {
        let mut words = vec![
            "exec".to_string(),
            path_word(&self.binary),
            "experiment".into(),
            path_word(&self.file),
            "--out".into(),
            path_word(&self.out),
        ];
        words.extend(self.experiment_args.iter().map(|a| shell_quote(a)));
        words.extend(tail.iter().cloned());
        words.extend([
            "--jobs".into(),
            format!("\"${{SLURM_CPUS_PER_TASK:-{}}}\"", self.cpus_per_task),
            "--quiet".into(),
        ]);
        words.join(" ")
    }

    /// A job array whose task K runs shard K of `array_size`.
    /// `after`: it runs after another job, and is cancelled if that one fails.
    fn array_script(
        &self,
        job: &str,
        tasks: usize,
        log: &str,
        comment: &str,
        after: bool,
    ) -> String {
        let n = self.array_size;
        let mut lines = self.header(job, Some(tasks), log);
        if after {
            // A failed task before makes the dependency unsatisfiable: cancel this job
            // rather than leave it pending for ever.
            lines.push("#SBATCH --kill-on-invalid-dep=yes".into());
        }
        lines.push(comment.to_string());
        lines.push("set -euo pipefail".into());
        lines.push(format!("cd {}", path_word(&self.out)));
        lines.push(self.command(&[
            "--shard".into(),
            format!("\"${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch}}/{n}\""),
        ]));
        lines.join("\n") + "\n"
    }

    /// `shards.sbatch`: the first job array; task K runs shard K of N into `out`.
    pub fn shards_script(&self) -> String {
        let n = self.array_size;
        let comment = format!(
            "# Written by `gaitlab experiment --slurm` (docs/cluster.md). Task K of this array runs\n\
             # shard K/{n} of the experiment: one seed run in {n} (learned, then vetted) and one in {n}\n\
             # of its sweep and family units, skipping complete units. A failed task is resubmitted\n\
             # with `sbatch --array=K {script}`.",
            script = path_word(&self.dir().join(SHARDS_SCRIPT)),
        );
        self.array_script(
            &format!("gaitlab-{}", self.name),
            n,
            "shard-%a.out",
            &comment,
            false,
        )
    }

    /// `sweep-family.sbatch`, when the experiment has sweep or family units: shards
    /// 1..=min(N, those units) run again after the first array, now that every seed is
    /// learned, to do the units they left pending.
    pub fn sweep_family_script(&self) -> Option<String> {
        let tasks = self.second_pass();
        (tasks > 0).then(|| {
            let comment = format!(
                "# Written by `gaitlab experiment --slurm` (docs/cluster.md). Runs after every task of\n\
                 # shards.sbatch has succeeded: task K runs shard K/{n} again, now that every seed is\n\
                 # learned, and does its sweep and family units (which need every rule set); what is\n\
                 # complete is skipped.",
                n = self.array_size
            );
            self.array_script(
                &format!("gaitlab-{}-sweep-family", self.name),
                tasks,
                "sweep-family-%a.out",
                &comment,
                true,
            )
        })
    }

    /// `merge.sbatch`: the summary, tables and plots from the shards' units, run when
    /// every task has succeeded (`--dependency=afterok:<last array>`, given at submission).
    pub fn merge_script(&self) -> String {
        let mut lines = self.header(&format!("gaitlab-{}-merge", self.name), None, "merge.out");
        // A failed shard makes the dependency unsatisfiable: cancel the merge rather than
        // leave it pending for ever.
        lines.push("#SBATCH --kill-on-invalid-dep=yes".into());
        lines.push(
            "# Written by `gaitlab experiment --slurm` (docs/cluster.md): after every shard has\n\
             # succeeded, the summary, tables and plots of the whole experiment from their units."
                .into(),
        );
        lines.push("set -euo pipefail".into());
        lines.push(format!("cd {}", path_word(&self.out)));
        lines.push(self.command(&["--merge".into()]));
        lines.join("\n") + "\n"
    }

    /// Write the scripts into `out/slurm/` (atomically, docs/decisions.md §6). A
    /// `sweep-family.sbatch` of an earlier submission that this one would not write is
    /// removed, so that the directory holds this submission's scripts only.
    pub fn write(&self) -> Result<Scripts, SlurmError> {
        let dir = self.dir();
        let scripts = Scripts {
            shards: dir.join(SHARDS_SCRIPT),
            sweep_family: self
                .sweep_family_script()
                .map(|_| dir.join(SWEEP_FAMILY_SCRIPT)),
            merge: dir.join(MERGE_SCRIPT),
        };
        files::write_atomic(&scripts.shards, self.shards_script().as_bytes())?;
        match (&scripts.sweep_family, self.sweep_family_script()) {
            (Some(p), Some(text)) => files::write_atomic(p, text.as_bytes())?,
            _ => {
                let stale = dir.join(SWEEP_FAMILY_SCRIPT);
                match std::fs::remove_file(&stale) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(FileError::Write {
                            path: stale,
                            error: e,
                        }
                        .into())
                    }
                    _ => {}
                }
            }
        }
        files::write_atomic(&scripts.merge, self.merge_script().as_bytes())?;
        Ok(scripts)
    }
}

/// The scripts written, in the order they run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scripts {
    pub shards: PathBuf,
    pub sweep_family: Option<PathBuf>,
    pub merge: PathBuf,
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

/// The job id in what `sbatch --parsable` prints: `ID` or `ID;CLUSTER`.
pub fn parse_job_id(stdout: &str) -> Option<String> {
    let line = stdout.lines().map(str::trim).rfind(|l| !l.is_empty())?;
    let id = line.split(';').next()?.trim();
    (!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit())).then(|| id.to_string())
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
    use std::sync::Mutex;

    /// Tests that write an executable and run a process take this lock: a child forked by
    /// another test while a script is open for writing would make its exec fail (ETXTBSY).
    static SPAWN: Mutex<()> = Mutex::new(());

    fn job() -> SlurmJob {
        SlurmJob {
            name: "paper".into(),
            binary: "/opt/gait lab/bin/gaitlab".into(),
            file: "/home/ann/it's/paper.toml".into(),
            out: "/scratch/ann/run \"1\" #2 100%".into(),
            experiment_args: vec![
                "--seeds".into(),
                "1-3,9".into(),
                "--set".into(),
                "friction=0.8".into(),
            ],
            array_size: 4,
            all_seeds_units: 0,
            partition: Some("short".into()),
            time: Some("02:00:00".into()),
            cpus_per_task: 2,
        }
    }

    #[test]
    fn the_shards_script_runs_shard_k_of_n_with_every_path_quoted() {
        let script = job().shards_script();
        let expected = [
            "#!/bin/bash",
            "#SBATCH --job-name=\"gaitlab-paper\"",
            "#SBATCH --array=1-4",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --output=\"/scratch/ann/run \\\"1\\\" \\#2 100%%/slurm/shard-%a.out\"",
            "#SBATCH --partition=short",
            "#SBATCH --time=02:00:00",
        ];
        let lines: Vec<&str> = script.lines().collect();
        assert_eq!(lines[..expected.len()], expected);
        assert!(
            script.contains("\ncd '/scratch/ann/run \"1\" #2 100%'\n"),
            "{script}"
        );
        let last = lines.last().unwrap();
        assert_eq!(
            *last,
            "exec '/opt/gait lab/bin/gaitlab' experiment '/home/ann/it'\\''s/paper.toml' \
             --out '/scratch/ann/run \"1\" #2 100%' --seeds 1-3,9 --set friction=0.8 \
             --shard \"${SLURM_ARRAY_TASK_ID:?submit this script with sbatch}/4\" \
             --jobs \"${SLURM_CPUS_PER_TASK:-2}\" --quiet"
        );
        assert!(script.ends_with("--quiet\n"));
        // Nothing runs before it.
        assert!(!script.contains("--kill-on-invalid-dep"), "{script}");
        assert_eq!(job().sweep_family_script(), None);
    }

    #[test]
    fn sweep_and_family_units_get_a_second_array_of_the_shards_that_own_them() {
        for (units, tasks) in [(3, 3), (4, 4), (9, 4)] {
            let j = SlurmJob {
                all_seeds_units: units,
                ..job()
            };
            let script = j.sweep_family_script().unwrap();
            let lines: Vec<&str> = script.lines().collect();
            assert_eq!(
                lines[1],
                "#SBATCH --job-name=\"gaitlab-paper-sweep-family\""
            );
            assert_eq!(lines[2], format!("#SBATCH --array=1-{tasks}"));
            assert!(lines.contains(
                &"#SBATCH --output=\"/scratch/ann/run \\\"1\\\" \\#2 100%%/slurm/sweep-family-%a.out\""
            ));
            assert!(lines.contains(&"#SBATCH --kill-on-invalid-dep=yes"));
            // The same shard of the same N as in the first array.
            assert!(
                lines.last().unwrap().contains(
                    "--shard \"${SLURM_ARRAY_TASK_ID:?submit this script with sbatch}/4\""
                ),
                "{script}"
            );
            assert_eq!(
                lines.last(),
                j.shards_script().lines().last().as_ref(),
                "the same command as the first array"
            );
        }
    }

    #[test]
    fn the_merge_script_merges_the_output_directory_and_is_cancelled_if_a_shard_fails() {
        let script = job().merge_script();
        let lines: Vec<&str> = script.lines().collect();
        assert_eq!(lines[1], "#SBATCH --job-name=\"gaitlab-paper-merge\"");
        assert!(lines.contains(&"#SBATCH --kill-on-invalid-dep=yes"));
        assert!(lines.contains(
            &"#SBATCH --output=\"/scratch/ann/run \\\"1\\\" \\#2 100%%/slurm/merge.out\""
        ));
        assert!(lines.contains(&"#SBATCH --partition=short"));
        assert!(lines.contains(&"#SBATCH --cpus-per-task=2"));
        assert_eq!(
            *lines.last().unwrap(),
            "exec '/opt/gait lab/bin/gaitlab' experiment '/home/ann/it'\\''s/paper.toml' \
             --out '/scratch/ann/run \"1\" #2 100%' --seeds 1-3,9 --set friction=0.8 \
             --merge --jobs \"${SLURM_CPUS_PER_TASK:-2}\" --quiet"
        );
    }

    #[test]
    fn no_partition_or_time_line_unless_given() {
        let j = SlurmJob {
            partition: None,
            time: None,
            all_seeds_units: 2,
            ..job()
        };
        for script in [
            j.shards_script(),
            j.sweep_family_script().unwrap(),
            j.merge_script(),
        ] {
            assert!(!script.contains("--partition"), "{script}");
            assert!(!script.contains("--time"), "{script}");
        }
    }

    #[test]
    fn shell_quoting_survives_a_real_shell() {
        let _lock = SPAWN.lock().unwrap_or_else(|e| e.into_inner());
        for word in [
            "plain",
            "with space",
            "it's",
            "a\"b",
            "$HOME",
            "`x`",
            "a\\b",
            "",
            "#x",
            "new\nline",
        ] {
            let out = Command::new("sh")
                .arg("-c")
                .arg(format!("printf %s {}", shell_quote(word)))
                .output()
                .unwrap();
            assert_eq!(String::from_utf8(out.stdout).unwrap(), word, "{word:?}");
        }
    }

    #[test]
    fn the_array_size_is_bounded_by_the_units_and_the_cap() {
        let units = |seed_runs, all_seeds| ShardUnits {
            seed_runs,
            all_seeds,
        };
        assert!(check_array_size(3, units(3, 0)).is_ok());
        assert!(check_array_size(5, units(3, 5)).is_ok());
        for (size, u, needle) in [
            (0, units(3, 0), "at least 1"),
            (4, units(3, 2), "3 seed runs and 2 sweep and family units"),
            (4, units(3, 2), "give at most 3"),
            (10_001, units(20_000, 0), "more than 10000"),
        ] {
            let e = check_array_size(size, u).unwrap_err().to_string();
            assert!(e.starts_with("--array-size: ") && e.contains(needle), "{e}");
        }
        assert_eq!(default_array_size(units(10, 30)), 10);
        assert_eq!(default_array_size(units(20_000, 0)), MAX_ARRAY_SIZE);
        assert_eq!(default_array_size(units(0, 0)), 1);
    }

    #[test]
    fn time_limits_in_slurms_forms_only() {
        for ok in ["02:00:00", "1-00:00:00", "00:00:30", "100:00:00"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "2h",
            "02:00",
            "00:60:00",
            "1-24:00:00",
            "00:00:00",
            "-01:00:00",
            "a:b:c",
        ] {
            let e = check_time(bad).unwrap_err().to_string();
            assert!(e.starts_with("--time: "), "{bad}: {e}");
        }
    }

    #[test]
    fn partitions_cpus_and_out_paths_are_checked() {
        assert!(check_partition("short").is_ok());
        assert!(check_partition("short,long").is_ok());
        for bad in ["", "a b", "x\n#SBATCH --mem=1", "a,"] {
            assert!(check_partition(bad)
                .unwrap_err()
                .to_string()
                .starts_with("--partition: "));
        }
        assert!(check_cpus(2).is_ok());
        assert!(check_cpus(0)
            .unwrap_err()
            .to_string()
            .starts_with("--cpus-per-task: "));
        assert!(check_out(Path::new("/a b/'c\"")).is_ok());
        for bad in ["/a\nb", "/a\\b"] {
            assert!(check_out(Path::new(bad))
                .unwrap_err()
                .to_string()
                .starts_with("--out: "));
        }
    }

    #[test]
    fn job_ids_with_or_without_a_cluster() {
        assert_eq!(parse_job_id("123\n").as_deref(), Some("123"));
        assert_eq!(parse_job_id("123;cluster1\n").as_deref(), Some("123"));
        assert_eq!(
            parse_job_id("sbatch: warning: x\n456\n").as_deref(),
            Some("456")
        );
        for bad in ["", "\n", "Submitted batch job 12", "x;y"] {
            assert_eq!(parse_job_id(bad), None, "{bad:?}");
        }
    }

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

    #[test]
    fn write_puts_the_scripts_under_out_slurm_and_no_stale_one() {
        let dir = tempfile::tempdir().unwrap();
        let two = SlurmJob {
            out: dir.path().join("a b"),
            all_seeds_units: 2,
            ..job()
        };
        let s = two.write().unwrap();
        let slurm = dir.path().join("a b/slurm");
        assert_eq!(s.shards, slurm.join("shards.sbatch"));
        assert_eq!(
            std::fs::read_to_string(&s.shards).unwrap(),
            two.shards_script()
        );
        let family = s.sweep_family.unwrap();
        assert_eq!(family, slurm.join("sweep-family.sbatch"));
        assert_eq!(
            std::fs::read_to_string(&family).unwrap(),
            two.sweep_family_script().unwrap()
        );
        assert_eq!(
            std::fs::read_to_string(&s.merge).unwrap(),
            two.merge_script()
        );
        let one = SlurmJob {
            all_seeds_units: 0,
            ..two
        };
        assert_eq!(one.write().unwrap().sweep_family, None);
        assert!(!family.exists(), "the earlier sweep-family.sbatch is left");
    }
}
