//! `gaitlab experiment FILE --slurm`: the experiment as a Slurm job array whose tasks run
//! its shards (and a second one for sweep and family units), and a merge job after them
//! (docs/cluster.md). Writes the scripts into `--out`'s `slurm/`, and with `--submit`
//! runs the `sbatch` commands that submit them; the scripts and those commands are built
//! by the library (`gaitlab_experiment::slurm`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};
use clap::Args;

use super::args::Seeds;
use gaitlab_experiment::resume::{self, Entry};
use gaitlab_experiment::slurm::{
    self, Scripts, ShardUnits, SlurmError, SlurmJob, Submission, Submitted, DEFAULT_CPUS_PER_TASK,
};
use gaitlab_experiment::ExperimentFile;

/// The flags of `experiment --slurm`.
#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Instead of running the experiment, write a Slurm job array that runs it in shards
    /// (slurm/shards.sbatch under --out) and the job that merges them (slurm/merge.sbatch);
    /// --out must be on a filesystem every node sees. See docs/cluster.md.
    #[arg(long)]
    pub slurm: bool,
    /// Slurm partition of the jobs [default: the cluster's default partition].
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// Tasks in the job array, each running one shard (a part of the units of work)
    /// [default: one per learning run, seeds × arms].
    #[arg(long = "array-size", value_name = "N", requires = "slurm")]
    pub array_size: Option<usize>,
    /// Wall-clock limit of each task and of the merge, HH:MM:SS or D-HH:MM:SS
    /// [default: the partition's].
    #[arg(long, value_name = "HH:MM:SS", requires = "slurm")]
    pub time: Option<String>,
    /// CPUs of each task; its shard runs that many units at once (--jobs) [default: 2].
    #[arg(long = "cpus-per-task", value_name = "N", requires = "slurm")]
    pub cpus_per_task: Option<u32>,
    /// Submit the scripts with sbatch (the merge after every task succeeded), and print
    /// the job ids.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
}

/// The experiment as this command line gives it, which the jobs' command lines repeat:
/// its file and the flags that change it (docs/decisions.md §10).
pub struct ExperimentLine<'a> {
    pub file: &'a Path,
    pub seeds: Option<&'a Seeds>,
    pub set: &'a [String],
    pub boat_params: Option<&'a Path>,
}

fn absolute(path: &Path, what: &str) -> Result<PathBuf> {
    std::path::absolute(path).with_context(|| format!("{what} {}", path.display()))
}

/// The flags given to this run that change the experiment, for the shards' command line.
fn experiment_args(a: &ExperimentLine) -> Result<Vec<String>> {
    let mut args = Vec::new();
    if let Some(seeds) = a.seeds {
        args.extend(["--seeds".to_string(), seeds.to_string()]);
    }
    for s in a.set {
        args.extend(["--set".to_string(), s.clone()]);
    }
    if let Some(b) = a.boat_params {
        let b = absolute(b, "--boat-params")?;
        args.extend([
            "--boat-params".to_string(),
            b.to_string_lossy().into_owned(),
        ]);
    }
    Ok(args)
}

/// The shell commands that submit `scripts` by hand, each after the one before.
fn submit_commands(scripts: &Scripts) -> String {
    let q = |p: &Path| slurm::shell_quote(&p.to_string_lossy());
    let mut line = format!("id=$(sbatch --parsable {})", q(&scripts.shards));
    if let Some(f) = &scripts.sweep_family {
        line += &format!(
            " && id=$(sbatch --parsable --dependency=afterok:${{id%%;*}} {})",
            q(f)
        );
    }
    line + &format!(
        " && sbatch --dependency=afterok:${{id%%;*}} {}",
        q(&scripts.merge)
    )
}

/// Submit `scripts` with `sbatch`, each after every task of the one before has succeeded.
fn submit(sbatch: &Path, scripts: &Scripts) -> Result<Submitted, SlurmError> {
    let mut submission = Submission::new(sbatch.to_path_buf(), scripts);
    while let Some(c) = submission.next_command() {
        let run = Command::new(&c.program).args(&c.args).output();
        submission.submitted(c.job_id(run)?);
    }
    Ok(submission
        .finished()
        .expect("every script is submitted once there is no next command"))
}

/// Write (and with --submit, submit) the job array of `exp`, the experiment as `line`
/// runs it, into `out`.
pub fn run(s: &SlurmArgs, line: &ExperimentLine, exp: &ExperimentFile, out: &Path) -> Result<()> {
    let shard_units = ShardUnits::of(exp);
    let array_size = s
        .array_size
        .unwrap_or_else(|| slurm::default_array_size(shard_units));
    slurm::check_array_size(array_size, shard_units)?;
    if let Some(p) = &s.partition {
        slurm::check_partition(p)?;
    }
    if let Some(t) = &s.time {
        slurm::check_time(t)?;
    }
    let cpus_per_task = s.cpus_per_task.unwrap_or(DEFAULT_CPUS_PER_TASK);
    slurm::check_cpus(cpus_per_task)?;
    let out = absolute(out, "--out")?;
    slurm::check_out(&out)?;
    let sbatch = if s.submit {
        let path = std::env::var_os("PATH");
        Some(slurm::find_on_path("sbatch", path.as_deref()).ok_or(SlurmError::SbatchMissing)?)
    } else {
        None
    };
    let job = SlurmJob {
        name: exp.name.clone(),
        binary: std::env::current_exe().context("the path of this gaitlab binary")?,
        file: absolute(line.file, "the experiment file")?,
        out: out.clone(),
        experiment_args: experiment_args(line)?,
        array_size,
        all_seeds_units: shard_units.all_seeds,
        partition: s.partition.clone(),
        time: s.time.clone(),
        cpus_per_task,
    };
    // The output directory is prepared now, as a shard would: a directory of another
    // experiment is refused here rather than in every task, and the tasks find the run
    // record of the experiment they run (docs/decisions.md §10). A run begun earlier is
    // kept: submitted again, the tasks skip its complete units.
    resume::prepare(&out, exp, Entry::Shard)?;
    let scripts = job.write()?;
    let second = job.second_pass();
    say!(
        "{}: {} units of work; a job array of {array_size} tasks ({cpus_per_task} CPU{} each){}, then a merge job:",
        exp.name,
        resume::unit_count(exp),
        if cpus_per_task == 1 { "" } else { "s" },
        if second > 0 {
            format!(", then {second} of them again for the sweep and family units, which need every seed learned")
        } else {
            String::new()
        }
    );
    for p in scripts.in_order() {
        say!("  {}", p.display());
    }
    let Some(sbatch) = sbatch else {
        say!(
            "Submit them from a Slurm login node (docs/cluster.md), or run this command again with --submit:\n  {}",
            submit_commands(&scripts)
        );
        return Ok(());
    };
    let ids = submit(&sbatch, &scripts)?;
    let second = match &ids.sweep_family {
        Some(id) => format!(", the second array as job {id}"),
        None => String::new(),
    };
    say!(
        "Submitted the array as job {}{second} and the merge as job {}, each after every task before it has succeeded.\n\
         Watch them: squeue -j {all}    afterwards (with accounting): sacct -j {all}\n\
         Logs in {}; the results in {} when job {} is done.",
        ids.shards,
        ids.merge,
        job.dir().display(),
        out.display(),
        ids.merge,
        all = ids.ids(),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stand-in for sbatch in `dir`: a shell script that logs its arguments to
    /// `dir/calls` and then runs `body`. Only this test runs processes in this binary's
    /// tests: none is forked while the script is open for writing (ETXTBSY).
    #[cfg(unix)]
    fn fake_sbatch(dir: &Path, body: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.join("sbatch");
        let log = dir.join("calls");
        let script = format!("#!/bin/sh\necho \"$@\" >> '{}'\n{body}\n", log.display());
        std::fs::write(&p, script).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        p
    }

    #[cfg(unix)]
    #[test]
    fn submit_runs_each_sbatch_after_the_one_before_and_names_its_failures() {
        let dir = tempfile::tempdir().unwrap();
        let scripts = |sweep_family: bool| Scripts {
            shards: "/d/s.sbatch".into(),
            sweep_family: sweep_family.then(|| "/d/f.sbatch".into()),
            merge: "/d/m.sbatch".into(),
        };
        // A job id from the script's name; the merge's with a cluster.
        let fake = fake_sbatch(
            dir.path(),
            "case \"$*\" in *s.sbatch) echo 77 ;; *f.sbatch) echo 78 ;; *) echo '79;c1' ;; esac",
        );
        assert_eq!(submit(&fake, &scripts(false)).unwrap().ids(), "77,79");
        assert_eq!(submit(&fake, &scripts(true)).unwrap().ids(), "77,78,79");
        let calls = std::fs::read_to_string(dir.path().join("calls")).unwrap();
        assert_eq!(
            calls,
            "--parsable /d/s.sbatch\n--parsable --dependency=afterok:77 /d/m.sbatch\n\
             --parsable /d/s.sbatch\n--parsable --dependency=afterok:77 /d/f.sbatch\n\
             --parsable --dependency=afterok:78 /d/m.sbatch\n"
        );

        let missing = dir.path().join("no-such-sbatch");
        let e = submit(&missing, &scripts(false)).unwrap_err();
        assert!(matches!(e, SlurmError::SbatchMissing), "{e}");
        let fake = fake_sbatch(
            dir.path(),
            "echo 'sbatch: error: invalid partition' >&2; exit 1",
        );
        let e = submit(&fake, &scripts(true)).unwrap_err().to_string();
        assert_eq!(
            e,
            "sbatch /d/s.sbatch failed (exit status: 1): sbatch: error: invalid partition"
        );
        let fake = fake_sbatch(dir.path(), "echo 'Submitted batch job'");
        let e = submit(&fake, &scripts(false)).unwrap_err().to_string();
        assert!(e.contains("not a job id"), "{e}");
    }
}
