//! `gaitlab experiment --slurm` (docs/cluster.md): the job-array and merge scripts it
//! writes, its refusals, and `--submit` against a stand-in sbatch, always; then, on a
//! real Slurm, an experiment run as a 3-task array and merged, whose outputs must be the
//! bytes of the same experiment run in one process.
//!
//! The real-Slurm test needs `sbatch` on PATH and a cluster that runs its jobs on a
//! filesystem shared with this one (CI: a single node started by `.ci/slurm-up`). Without
//! sbatch it skips, unless `GAITLAB_REQUIRE_SLURM=1` (CI sets it).

mod common;
use common::*;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// Three seeds (given by --seeds over the file's two), vetted, a sweep of two values and
/// a family of two robots: every kind of unit, 3 + 3 + 2 + 2 = 10 units, in seconds.
const SMALL: &str = "name = \"small\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[sweep]\nparameter = \"friction\"\nvalues = [0.6, 1.0]\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n";

/// The flags that change the experiment: the shards must be given them too.
const EXPERIMENT_FLAGS: [&str; 4] = ["--seeds", "1-3", "--set", "friction=0.9"];

/// A directory name a shell or sbatch would split or misread unquoted.
const AWKWARD: &str = "run 'it\"s #1 100%";

/// How long the real array may take, queueing included.
const SLURM_LIMIT: Duration = Duration::from_secs(600);

/// Run the binary with `args` and `PATH` set to `path`.
fn gaitlab_with_path(args: &[&str], path: &std::ffi::OsStr) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(args)
        .env("PATH", path)
        .output()
        .expect("the binary runs")
}

/// The binary as the scripts name it: the path the running process reports.
fn binary() -> PathBuf {
    std::fs::canonicalize(env!("CARGO_BIN_EXE_gaitlab")).unwrap()
}

/// `text` single-quoted for a shell, as the scripts quote paths.
fn sq(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// An executable `dir/sbatch` running `body`, written by a child process: a file this
/// process had open for writing could be inherited by a child another test forks, and
/// executing it would fail (ETXTBSY).
fn fake_sbatch(dir: &Path, body: &str) {
    let script = format!(
        "#!/bin/sh\nprintf '%s\\n' \"$*\" >> {}\n{body}\n",
        sq(&dir.join("calls").to_string_lossy())
    );
    let ok = Command::new("sh")
        .args([
            "-c",
            "printf '%s' \"$1\" > \"$2\" && chmod 755 \"$2\"",
            "sh",
        ])
        .arg(script)
        .arg(dir.join("sbatch"))
        .status()
        .unwrap()
        .success();
    assert!(ok, "cannot write the stand-in sbatch");
}

/// `PATH` with `dir` first.
fn path_with(dir: &Path) -> std::ffi::OsString {
    let mut dirs = vec![dir.to_path_buf()];
    dirs.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    std::env::join_paths(dirs).unwrap()
}

#[test]
fn the_scripts_run_every_shard_of_the_same_experiment_with_paths_quoted() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let out = dir.path().join(AWKWARD);
    let mut args = vec!["experiment", s(&f), "--out", s(&out)];
    args.extend(EXPERIMENT_FLAGS);
    args.extend([
        "--slurm",
        "--array-size",
        "3",
        "--partition",
        "debug",
        "--time",
        "00:10:00",
        "--cpus-per-task",
        "1",
    ]);
    let o = gaitlab(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let (o_text, f_text) = (out.to_string_lossy(), f.to_string_lossy());
    let log_dir = format!("{}/slurm", o_text.replace('%', "%%"))
        .replace('\\', r"\\")
        .replace('"', "\\\"")
        .replace('#', r"\#");
    let shards = std::fs::read_to_string(out.join("slurm/shards.sbatch")).unwrap();
    let expected = format!(
        "#!/bin/bash\n\
         #SBATCH --job-name=\"gaitlab-small\"\n\
         #SBATCH --array=1-3\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output=\"{log_dir}/shard-%a.out\"\n\
         #SBATCH --partition=debug\n\
         #SBATCH --time=00:10:00\n"
    );
    assert!(shards.starts_with(&expected), "{shards}");
    let command = format!(
        "\nexec {} experiment {} --out {} --seeds 1-3 --set friction=0.9 \
         --shard \"${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch}}/3\" \
         --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet\n",
        sq(&binary().to_string_lossy()),
        sq(&f_text),
        sq(&o_text)
    );
    assert!(shards.ends_with(&command), "{shards}");
    assert!(
        shards.contains(&format!("\ncd {}\n", sq(&o_text))),
        "{shards}"
    );
    // The sweep and family units need every seed learned: the same shards run again in a
    // second array, after the first.
    let family = std::fs::read_to_string(out.join("slurm/sweep-family.sbatch")).unwrap();
    for line in [
        "#SBATCH --job-name=\"gaitlab-small-sweep-family\"".to_string(),
        "#SBATCH --array=1-3".into(),
        format!("#SBATCH --output=\"{log_dir}/sweep-family-%a.out\""),
        "#SBATCH --kill-on-invalid-dep=yes".into(),
        "#SBATCH --partition=debug".into(),
    ] {
        assert!(family.lines().any(|l| l == line), "no {line:?} in {family}");
    }
    assert!(family.ends_with(&command), "{family}");
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    for line in [
        "#SBATCH --job-name=\"gaitlab-small-merge\"".to_string(),
        format!("#SBATCH --output=\"{log_dir}/merge.out\""),
        "#SBATCH --kill-on-invalid-dep=yes".into(),
        "#SBATCH --partition=debug".into(),
        "#SBATCH --time=00:10:00".into(),
    ] {
        assert!(merge.lines().any(|l| l == line), "no {line:?} in {merge}");
    }
    assert!(
        merge.ends_with(&format!(
            "\nexec {} experiment {} --out {} --seeds 1-3 --set friction=0.9 --merge \
             --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet\n",
            sq(&binary().to_string_lossy()),
            sq(&f_text),
            sq(&o_text)
        )),
        "{merge}"
    );
    for script in ["shards.sbatch", "sweep-family.sbatch", "merge.sbatch"] {
        let ok = Command::new("bash")
            .arg("-n")
            .arg(out.join("slurm").join(script))
            .status()
            .unwrap()
            .success();
        assert!(ok, "{script} is not valid bash");
    }
    // The directory is prepared for the shards: the run record of this experiment.
    assert!(out.join("gaitlab-run.json").is_file());
    let printed = stdout(&o);
    assert!(
        printed.contains(
            "10 units of work; a job array of 3 tasks (1 CPU each), then 3 of them again"
        ),
        "{printed}"
    );
    assert!(printed.contains("sbatch --parsable"), "{printed}");
    assert!(printed.contains("--dependency=afterok:"), "{printed}");

    // Written again for the same run, the same scripts; another experiment's directory
    // is refused.
    let o = gaitlab(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("slurm/shards.sbatch")).unwrap(),
        shards
    );
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--slurm"]);
    assert_error(&o, &["a run of a different experiment"]);
}

#[test]
fn slurm_flags_out_of_range_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let out = dir.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["experiment", s(&f), "--out", s(&out), "--slurm"];
        args.extend(extra);
        gaitlab(&args)
    };
    // SMALL deals 2 seed runs and 2 + 2 sweep and family units; 10 000 seeds, 10 000.
    for (extra, needle) in [
        (
            vec!["--array-size", "0"],
            "--array-size: must be at least 1",
        ),
        (
            vec!["--array-size", "5"],
            "--array-size: 5 tasks, but the experiment deals 2 seed runs and 4 sweep and \
             family units to its shards: a task beyond 4 would have nothing to do, give at most 4",
        ),
        (
            vec!["--seeds", "1-10000", "--array-size", "10001"],
            "--array-size: 10001 is more than 10000 tasks",
        ),
        (vec!["--time", "2h"], "--time: \"2h\" is not a time limit"),
        (
            vec!["--partition", "a b"],
            "--partition: \"a b\" is not a partition",
        ),
        (vec!["--cpus-per-task", "0"], "--cpus-per-task: 0 is not in"),
        (
            vec!["--shard", "1/2"],
            "--slurm with --shard: the jobs it writes run every shard",
        ),
        (vec!["--merge"], "--slurm with --merge"),
        (vec!["--resume"], "--slurm with --resume"),
    ] {
        assert_error(&run(&extra), &[needle]);
        assert!(!out.exists(), "{extra:?} wrote {}", out.display());
    }
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--partition", "p"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--slurm"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn submit_chains_the_merge_after_the_array_and_names_sbatch_failures() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();

    // No sbatch: refused before anything is written.
    let out = dir.path().join("none");
    let args = ["experiment", s(&f), "--out", s(&out), "--slurm", "--submit"];
    let o = gaitlab_with_path(&args, bin.as_os_str());
    assert_error(
        &o,
        &["sbatch not found on PATH: run on a Slurm login node, or without --submit"],
    );
    assert!(!out.exists());

    // sbatch --parsable prints ID or ID;CLUSTER; an id from the script's name here.
    fake_sbatch(
        &bin,
        "case \"$*\" in *shards.sbatch) echo 41 ;; *sweep-family.sbatch) echo 42 ;; \
         *) echo '43;c1' ;; esac",
    );
    let out = dir.path().join("ok");
    let args = ["experiment", s(&f), "--out", s(&out), "--slurm", "--submit"];
    let o = gaitlab_with_path(&args, &path_with(&bin));
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = stdout(&o);
    assert!(
        printed.contains(
            "Submitted the array as job 41, the second array as job 42 and the merge as job 43"
        ),
        "{printed}"
    );
    assert!(printed.contains("squeue -j 41,42,43"), "{printed}");
    let slurm = out.join("slurm");
    let calls = std::fs::read_to_string(bin.join("calls")).unwrap();
    assert_eq!(
        calls,
        format!(
            "--parsable {}\n--parsable --dependency=afterok:41 {}\n\
             --parsable --dependency=afterok:42 {}\n",
            slurm.join("shards.sbatch").display(),
            slurm.join("sweep-family.sbatch").display(),
            slurm.join("merge.sbatch").display()
        )
    );

    // sbatch refusing: its message, exit 1.
    fake_sbatch(
        &bin,
        "echo 'sbatch: error: invalid partition specified: nope' >&2; exit 1",
    );
    let out = dir.path().join("refused");
    let args = ["experiment", s(&f), "--out", s(&out), "--slurm", "--submit"];
    let o = gaitlab_with_path(&args, &path_with(&bin));
    assert_error(
        &o,
        &["shards.sbatch failed", "invalid partition specified: nope"],
    );
}

/// `sbatch` on PATH; `None` (the test skips) unless GAITLAB_REQUIRE_SLURM=1.
fn slurm_available() -> bool {
    let found = std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
        .any(|d| d.join("sbatch").is_file());
    if !found {
        let how = "start a single-node Slurm with `sudo bash .ci/slurm-up` (Debian 12)";
        assert!(
            std::env::var("GAITLAB_REQUIRE_SLURM").as_deref() != Ok("1"),
            "GAITLAB_REQUIRE_SLURM=1 but sbatch is not on PATH; {how}"
        );
        eprintln!("skipped: sbatch is not on PATH; {how}");
    }
    found
}

/// Whether Slurm still has job `id` pending or running. A job long finished is purged
/// and squeue then calls its id invalid.
fn job_active(id: &str) -> bool {
    let o = Command::new("squeue")
        .args(["-h", "-j", id, "-t", "PD,R,CG,CF,S", "-o", "%i %T"])
        .output()
        .expect("squeue runs");
    let err = stderr(&o);
    if !o.status.success() {
        assert!(
            err.contains("Invalid job id"),
            "squeue -j {id} failed: {err}"
        );
        return false;
    }
    !stdout(&o).trim().is_empty()
}

/// Everything that says what the jobs did: their logs and Slurm's view of them.
fn job_report(slurm_dir: &Path, ids: &[&str]) -> String {
    let mut report = String::new();
    if let Ok(entries) = std::fs::read_dir(slurm_dir) {
        let mut names: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        names.sort();
        for p in names
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "out"))
        {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            report += &format!("---- {}\n{text}\n", p.display());
        }
    }
    for id in ids {
        if let Ok(o) = Command::new("scontrol").args(["show", "job", id]).output() {
            // The lines that say how each task ended (one record per array task).
            let text = stdout(&o);
            let state: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| {
                    ["JobId=", "JobState=", "Command="]
                        .iter()
                        .any(|k| l.starts_with(k))
                })
                .collect();
            report += &format!(
                "---- scontrol show job {id}\n{}\n{}\n",
                state.join("\n"),
                stderr(&o)
            );
        }
    }
    report
}

/// Every file under `root` (relative path) with its bytes, but the slurm/ directory of
/// scripts and logs and timing.csv (wall-clock time, the one output that is not
/// reproducible).
fn tree(root: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if rel == "slurm" || p.file_name().is_some_and(|n| n == "timing.csv") {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

#[test]
fn an_experiment_run_as_a_slurm_array_and_merged_is_the_single_process_run() {
    if !slurm_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let sharded = dir.path().join(AWKWARD).join("sharded");
    let mut args = vec!["experiment", s(&f), "--out", s(&sharded)];
    args.extend(EXPERIMENT_FLAGS);
    // One CPU a task, so that two tasks share the 2-CPU CI node and write the same
    // directory at once.
    args.extend([
        "--slurm",
        "--array-size",
        "3",
        "--cpus-per-task",
        "1",
        "--time",
        "00:10:00",
        "--submit",
    ]);
    let o = gaitlab(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = stdout(&o);
    let ids: Vec<&str> = printed
        .split("job ")
        .skip(1)
        .filter_map(|t| t.split(|c: char| !c.is_ascii_digit()).next())
        .filter(|id| !id.is_empty())
        .take(3)
        .collect();
    // The first array, the second (sweep and family units), the merge.
    assert_eq!(ids.len(), 3, "not 3 job ids in {printed}");
    let slurm_dir = sharded.join("slurm");
    let started = Instant::now();
    while ids.iter().any(|id| job_active(id)) {
        if started.elapsed() > SLURM_LIMIT {
            let report = job_report(&slurm_dir, &ids);
            for id in &ids {
                let _ = Command::new("scancel").arg(id).status();
            }
            panic!("the jobs {ids:?} did not finish in {SLURM_LIMIT:?}:\n{report}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    eprintln!("the array and its merge took {:?}", started.elapsed());
    let report = job_report(&slurm_dir, &ids);
    for k in 1..=3 {
        for log in [format!("shard-{k}.out"), format!("sweep-family-{k}.out")] {
            assert!(slurm_dir.join(&log).is_file(), "no {log}:\n{report}");
        }
    }
    assert!(
        slurm_dir.join("merge.out").is_file(),
        "the merge did not run:\n{report}"
    );
    assert!(
        sharded.join("summary.md").is_file(),
        "no merged summary:\n{report}"
    );

    let single = dir.path().join("single");
    let mut args = vec!["experiment", s(&f), "--out", s(&single), "--quiet"];
    args.extend(EXPERIMENT_FLAGS);
    let o = gaitlab(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (tree(&sharded), tree(&single));
    let names = |t: &BTreeMap<String, Vec<u8>>| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        names(&a),
        names(&b),
        "the sharded run has other files:\n{report}"
    );
    for (name, bytes) in &b {
        assert!(
            a[name] == *bytes,
            "{name} differs from the single-process run's"
        );
    }
}
