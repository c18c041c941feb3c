//! Interruption, resume and output directories from the command line (docs/decisions.md
//! §10): SIGINT and SIGTERM are named and exit
//! 130 and 143; an experiment killed at any point and resumed writes the bytes of an
//! uninterrupted run; a non-empty --out is refused unless resumed (experiment) or
//! holding a complete earlier output (learn).

mod common;
use common::*;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Two seeds, vetted, a sweep of two values and a family of two robots: every kind of
/// unit, in seconds.
const SMALL: &str = "name = \"small\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[sweep]\nparameter = \"friction\"\nvalues = [0.6, 1.0]\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n";

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs")
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{name} failed");
}

/// Wait until `path` exists (the run has started), at most `limit`.
fn wait_for(path: &Path, limit: Duration) {
    let t = Instant::now();
    while !path.exists() {
        assert!(t.elapsed() < limit, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A delay in [0, max): from GAITLAB_KILL_MS if set (to replay a failure), else from
/// the clock; printed, so that a failing point can be replayed.
fn kill_delay(max: Duration, what: &str) -> Duration {
    let ms = std::env::var("GAITLAB_KILL_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| {
            let nanos = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .unwrap()
                .subsec_nanos() as u64;
            nanos % (max.as_millis() as u64).max(1)
        });
    eprintln!("{what} after {ms} ms (replay with GAITLAB_KILL_MS={ms})");
    Duration::from_millis(ms)
}

#[test]
fn an_experiment_killed_at_any_point_and_resumed_writes_the_clean_runs_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let clean = dir.path().join("clean");
    let started = Instant::now();
    let o = gaitlab(&["experiment", s(&f), "--out", s(&clean), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let took = started.elapsed();
    let clean_stdout = stdout(&o);
    let table = |text: &str| {
        text.lines()
            .filter(|l| !l.starts_with("Outputs in"))
            .collect::<Vec<_>>()
            .join("\n")
    };

    for (i, sig) in ["KILL", "INT"].into_iter().enumerate() {
        let out = dir.path().join(format!("killed-{i}"));
        let child = spawn(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
        std::thread::sleep(kill_delay(took, &format!("SIG{sig}")));
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "{e}");
        match o.status.code() {
            // Finished before the signal came.
            Some(0) => {}
            Some(130) => assert!(e.contains("interrupted by SIGINT"), "{e}"),
            // SIGKILL; or SIGINT before the handler is installed (the default action).
            None => {}
            other => panic!("exit {other:?} after SIG{sig}: {e}"),
        }
        if out.exists() {
            // What a killed write leaves, and a unit whose marker is gone with a file
            // damaged: the temporary file is removed, the unit redone.
            std::fs::write(out.join(".tmpXy12Zw"), "half a file").unwrap();
            let seed = out.join("seed-1");
            if seed.join("complete.json").exists() {
                std::fs::remove_file(seed.join("complete.json")).unwrap();
                std::fs::write(seed.join("rules.json"), "{ damaged").unwrap();
            }
        }
        let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet", "--resume"]);
        assert!(o.status.success(), "resume failed: {}", stderr(&o));
        assert_eq!(table(&stdout(&o)), table(&clean_stdout));
        assert_same_tree(&clean, &out);
    }
}

#[test]
fn a_comparison_stopped_by_sigterm_and_resumed_writes_the_clean_runs_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let arms = "name = \"arms\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[family]\nrobots = 1\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n\n\
[[arm]]\nname = \"a1\"\n\n[[arm]]\nname = \"a2\"\nepisodes = 5\n";
    let f = write(dir.path(), "arms.toml", arms);
    let clean = dir.path().join("clean");
    let started = Instant::now();
    let o = gaitlab(&["experiment", s(&f), "--out", s(&clean), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("stopped");
    let child = spawn(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
    std::thread::sleep(kill_delay(started.elapsed(), "SIGTERM"));
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert!(
        matches!(o.status.code(), Some(0 | 143) | None),
        "{}",
        stderr(&o)
    );
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet", "--resume"]);
    assert!(o.status.success(), "resume failed: {}", stderr(&o));
    // timing.csv is wall-clock time, the one output that is not reproducible.
    for d in [&clean, &out] {
        std::fs::remove_file(d.join("timing.csv")).unwrap();
    }
    assert_same_tree(&clean, &out);
}

#[test]
fn resuming_a_complete_run_rewrites_the_same_bytes_and_a_changed_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let out = dir.path().join("out");
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = tree(&out);
    // The same command again: refused, saying what to do, nothing changed.
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
    assert_error(
        &o,
        &[
            s(&out),
            "earlier run of this experiment",
            "--resume",
            "8 of 8 units",
        ],
    );
    assert!(tree(&out) == before);
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        tree(&out) == before,
        "a resumed complete run rewrote other bytes"
    );
    // Another experiment, or the same with other seeds, into this directory: refused.
    let g = write(
        dir.path(),
        "other.toml",
        &SMALL.replace("episodes = 4", "episodes = 5"),
    );
    let o = gaitlab(&["experiment", s(&g), "--out", s(&out), "--quiet", "--resume"]);
    assert_error(&o, &[s(&out), "different experiment"]);
    let o = gaitlab(&[
        "experiment",
        s(&f),
        "--out",
        s(&out),
        "--seeds",
        "1",
        "--resume",
    ]);
    assert_error(&o, &[s(&out), "different experiment"]);
    assert!(tree(&out) == before);
    // A directory of something else, even with --resume: refused, left alone.
    let mine = dir.path().join("mine");
    write(
        &std::fs::create_dir_all(&mine)
            .map(|_| mine.clone())
            .unwrap(),
        "notes.txt",
        "x",
    );
    for extra in [&[][..], &["--resume"][..]] {
        let mut args = vec!["experiment", s(&f), "--out", s(&mine), "--quiet"];
        args.extend_from_slice(extra);
        assert_error(
            &gaitlab(&args),
            &[s(&mine), "gaitlab-run.json", "another --out"],
        );
    }
    assert_eq!(tree(&mine).len(), 1);
}

/// Start `args`, wait until `ready` exists, send `sig`; the exit status and stderr.
fn interrupt(args: &[&str], ready: &Path, sig: &str) -> (Option<i32>, String) {
    let child = spawn(args);
    wait_for(ready, Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(200));
    signal(&child, sig);
    let o = child.wait_with_output().unwrap();
    (o.status.code(), stderr(&o))
}

#[test]
fn sigint_and_sigterm_are_named_and_exit_130_and_143() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough that the signal comes while it learns.
    let f = write(
        dir.path(),
        "long.toml",
        "name = \"long\"\nseeds = [1, 2]\nepisodes = 5000\n",
    );
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.path().join(format!("exp-{sig}"));
        let args = ["experiment", s(&f), "--out", s(&out), "--quiet"];
        let (status, e) = interrupt(&args, &out.join("gaitlab-run.json"), sig);
        assert_eq!(status, Some(code), "{e}");
        let line = e.trim();
        assert_eq!(line.lines().count(), 1, "one line: {e}");
        assert!(
            line.starts_with(&format!(
                "gaitlab: interrupted by SIG{sig}; 0 of 4 units complete in {}",
                out.display()
            )),
            "{e}"
        );
        assert!(
            line.contains("--out") && line.ends_with("--quiet --resume`"),
            "{e}"
        );
    }
}

#[test]
fn an_interrupted_learn_leaves_no_output_that_looks_complete() {
    let dir = tempfile::tempdir().unwrap();
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.path().join(format!("learn-{sig}"));
        // A long run within the bound on the steps one run keeps (episodes × max_steps,
        // docs/limits.md).
        let exp = dir.path().join("long.toml");
        std::fs::write(&exp, "name = \"long\"\n[task]\nmax_steps = 100\n").unwrap();
        // learn writes nothing until it has learned: wait for the process instead.
        let child = spawn(&[
            "learn",
            "--seed",
            "1",
            "--episodes",
            "100000",
            "--experiment",
            s(&exp),
            "--out",
            s(&out),
        ]);
        std::thread::sleep(Duration::from_millis(1500));
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{e}");
        assert!(
            e.contains(&format!("gaitlab: interrupted by SIG{sig}")),
            "{e}"
        );
        assert!(!out.join("complete.json").exists(), "looks complete");
    }
}

#[test]
fn learn_replaces_a_complete_earlier_output_and_refuses_anything_else() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let learn = |episodes: &str| {
        gaitlab(&[
            "learn",
            "--seed",
            "2",
            "--episodes",
            episodes,
            "--out",
            s(&out),
        ])
    };
    let o = learn("3");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("complete.json").exists());
    // Re-run with other settings: the earlier output is replaced.
    let o = learn("4");
    assert!(o.status.success(), "{}", stderr(&o));
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(
        history.lines().count(),
        5,
        "header and 4 episodes: {history}"
    );
    // A file the marker does not list: refused, nothing removed.
    write(&out, "notes.txt", "mine");
    assert_error(&learn("3"), &[s(&out), "notes.txt", "another --out"]);
    assert!(out.join("notes.txt").exists() && out.join("rules.json").exists());
    // Without a marker (an interrupted write, or not gaitlab's): refused.
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    std::fs::remove_file(out.join("complete.json")).unwrap();
    assert_error(&learn("3"), &[s(&out), "complete.json"]);
}

#[test]
fn a_graceful_command_stops_at_its_safe_point_then_names_the_signal() {
    use std::io::{BufRead, BufReader};
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let mut child = spawn(&["virtual-robot"]);
        // It prints its port once it answers: the handler is installed by then.
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{e}");
        assert_eq!(
            e.lines().last(),
            Some(format!("gaitlab: interrupted by SIG{sig}").as_str()),
            "{e}"
        );
    }
}
