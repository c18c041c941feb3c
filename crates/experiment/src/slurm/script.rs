//! The scripts: the first job array, the second one for sweep and family units, the merge
//! job, as text built from a [`SlurmJob`], and their writing into `out/slurm/`.

use std::path::{Path, PathBuf};

use super::quote::{output_pattern, path_word, sbatch_quote, shell_quote};
use super::SlurmError;
use gaitlab_lab::files::{self, FileError};

/// Where the scripts and the jobs' logs go, under the experiment's output directory.
pub(crate) const SLURM_DIR: &str = "slurm";
pub(crate) const SHARDS_SCRIPT: &str = "shards.sbatch";
pub(crate) const SWEEP_FAMILY_SCRIPT: &str = "sweep-family.sbatch";
pub(crate) const MERGE_SCRIPT: &str = "merge.sbatch";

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
    pub(crate) fn shards_script(&self) -> String {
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
    pub(crate) fn sweep_family_script(&self) -> Option<String> {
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
    pub(crate) fn merge_script(&self) -> String {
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

impl Scripts {
    /// Every script, in the order they run.
    pub fn in_order(&self) -> Vec<&Path> {
        let mut scripts = vec![self.shards.as_path()];
        scripts.extend(self.sweep_family.as_deref());
        scripts.push(&self.merge);
        scripts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
