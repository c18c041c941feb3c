//! `--jobs N` (docs/decisions.md §11): one pool of N threads runs a command's parallel
//! work, its outputs are byte-identical for any N, and a bad N is refused by name.

mod common;
use common::*;

use std::process::{Command, Stdio};
use std::time::Duration;

/// Two seeds, vetted with two trials each, a sweep of two values and a family of two
/// robots: every parallel loop of an experiment, in seconds.
const SMALL: &str = "name = \"small\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[vet]\ntrials = 2\n\n\
[sweep]\nparameter = \"friction\"\nvalues = [0.6, 1.0]\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n";

#[test]
fn an_experiment_writes_the_same_bytes_for_one_thread_and_for_three() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let (a, b) = (dir.path().join("j1"), dir.path().join("j3"));
    for (out, jobs) in [(&a, "1"), (&b, "3")] {
        let o = gaitlab(&[
            "experiment",
            s(&f),
            "--out",
            s(out),
            "--quiet",
            "--jobs",
            jobs,
        ]);
        assert!(o.status.success(), "--jobs {jobs}: {}", stderr(&o));
    }
    assert_same_tree(&a, &b);
}

#[test]
fn vet_writes_the_same_bytes_for_any_jobs_and_its_marker_does_not_record_them() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("r");
    let o = gaitlab(&["learn", "--seed", "3", "--episodes", "3", "--out", s(&r)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rules = r.join("rules.json");
    // One --out for both, renamed after each run: the marker records the flags.
    let out = dir.path().join("v");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (kept, jobs) in [(&a, "1"), (&b, "4")] {
        let o = gaitlab(&[
            "vet",
            "--rules",
            s(&rules),
            "--trials",
            "4",
            "--stop-at-fall",
            "--out",
            s(&out),
            "--quiet",
            "--jobs",
            jobs,
        ]);
        assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
        std::fs::rename(&out, kept).unwrap();
    }
    // complete.json included: --jobs is not part of what the output was made from.
    assert_same_tree(&a, &b);
}

#[test]
fn a_bad_jobs_is_refused_by_name() {
    for (bad, says) in [
        ("0", "1..=1024"),
        ("1025", "1..=1024"),
        ("many", "whole number"),
    ] {
        let o = gaitlab(&["stability", "--jobs", bad]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--jobs {bad}: {e}");
        assert!(
            e.contains("--jobs") && e.contains(says),
            "--jobs {bad}: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn every_command_with_parallel_work_documents_jobs() {
    for cmd in [
        "experiment",
        "vet",
        "calibrate",
        "converge",
        "stability",
        "deploy",
    ] {
        let o = gaitlab(&[cmd, "--help"]);
        let h = stdout(&o);
        assert!(
            h.contains("--jobs <N>") && h.contains("byte for byte"),
            "{cmd}: {h}"
        );
    }
}

/// The threads of a running process, from /proc.
fn threads(pid: u32) -> Option<usize> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("Threads:"))
        .and_then(|n| n.trim().parse().ok())
}

/// The most threads seen while `gaitlab stability --physics` runs with `--jobs n`.
fn peak_threads(jobs: &str) -> usize {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args([
            "stability",
            "--physics",
            "--samples",
            "400",
            "--quiet",
            "--jobs",
            jobs,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut peak = 0;
    while child.try_wait().unwrap().is_none() {
        peak = peak.max(threads(child.id()).unwrap_or(0));
        std::thread::sleep(Duration::from_millis(5));
    }
    peak
}

#[cfg(target_os = "linux")]
#[test]
fn jobs_caps_the_threads_the_command_runs() {
    // The pool starts its N workers at once; every other thread (main, the signal
    // handler's) is the same for any N, so the peaks differ by exactly the workers.
    let (one, five) = (peak_threads("1"), peak_threads("5"));
    assert!(one > 0, "the process was never seen running");
    assert_eq!(
        five - one,
        4,
        "--jobs 1 peaked at {one} threads, --jobs 5 at {five}"
    );
}
