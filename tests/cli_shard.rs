//! Parts of an experiment (docs/cluster.md): `--shard K/N` runs the K-th of N parts into
//! the run's layout and `--merge` writes the tables from the complete units; sharded and
//! merged equals unsharded, byte for byte, whether the shards run one after another or
//! at the same time into one directory.

mod common;
use common::*;

use std::path::Path;
use std::process::{Command, Stdio};

/// Three seeds, a sweep of two values and a family of two robots: every kind of unit.
const SMALL: &str =
    "name = \"small\"\nseeds = [1, 2, 3]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[sweep]\nparameter = \"friction\"\nvalues = [0.6, 1.0]\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n";

/// Two arms, one calibrated (a small design), and a family: the comparison's units
/// numbered across arms, and the calibration every part redoes.
const ARMS: &str = "name = \"arms\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[calibration]\ntransitions = 12\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n\n\
[[arm]]\nname = \"paper\"\n\n[[arm]]\nname = \"calibrated\"\ncalibrate = true\n";

fn run(f: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["experiment", s(f), "--out", s(out), "--quiet"];
    args.extend_from_slice(extra);
    gaitlab(&args)
}

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    stdout(o)
}

/// The unsharded run's tree, without timing.csv (wall-clock time, the one output that
/// is not reproducible).
fn reference(f: &Path, out: &Path) -> String {
    let table = ok(&run(f, out, &[]));
    let _ = std::fs::remove_file(out.join("timing.csv"));
    table
}

/// The table of an `experiment` stdout, without the wall-clock line.
fn table(stdout: &str) -> String {
    stdout
        .lines()
        .filter(|l| !l.starts_with("Outputs in"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn shards_one_after_another_then_a_merge_write_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let clean = dir.path().join("clean");
    let clean_table = reference(&f, &clean);
    let out = dir.path().join("parts");
    // Shard 1 runs first: seed 1 only is learned, so its sweep value and family robot
    // (the 1st and 4th of the units that vet every seed) wait; so does shard 2's.
    let first = ok(&run(&f, &out, &["--shard", "1/3"]));
    assert!(
        first.contains(
            "2 of its units wait for other shards' rule sets: family/robot-2, sweep/friction=0.6;"
        ) && first.contains("run this shard again"),
        "{first}"
    );
    for k in ["2/3", "3/3"] {
        ok(&run(&f, &out, &["--shard", k]));
    }
    assert!(!out.join("summary.md").exists(), "a shard wrote a table");

    // A merge with units missing: refused, naming them, and nothing written.
    let before = tree(&out);
    let o = run(&f, &out, &["--merge"]);
    assert_error(
        &o,
        &[
            "3 of 10 units are not complete",
            "family/robot-2, sweep/friction=0.6, sweep/friction=1;",
            "--shard",
        ],
    );
    assert!(
        tree(&out) == before,
        "a refused merge changed the directory"
    );

    // The second pass of shards 1 and 2 does their waiting units; a shard run again
    // with nothing left keeps every byte.
    ok(&run(&f, &out, &["--shard", "1/3"]));
    ok(&run(&f, &out, &["--shard", "2/3"]));
    let done = tree(&out);
    ok(&run(&f, &out, &["--shard", "3/3"]));
    assert!(tree(&out) == done, "a complete shard rewrote other bytes");

    let merged = ok(&run(&f, &out, &["--merge"]));
    assert_eq!(table(&merged), table(&clean_table));
    assert_same_tree(&clean, &out);
}

#[test]
fn shards_running_at_once_into_one_directory_merge_to_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let clean = dir.path().join("clean");
    reference(&f, &clean);
    let out = dir.path().join("parts");
    // Two passes of three concurrent shards, as a job array and its dependent second
    // array would run them.
    for _pass in 0..2 {
        let children: Vec<_> = ["1/3", "2/3", "3/3"]
            .iter()
            .map(|k| {
                Command::new(env!("CARGO_BIN_EXE_gaitlab"))
                    .args([
                        "experiment",
                        s(&f),
                        "--out",
                        s(&out),
                        "--quiet",
                        "--shard",
                        k,
                    ])
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            ok(&c.wait_with_output().unwrap());
        }
    }
    ok(&run(&f, &out, &["--merge"]));
    assert_same_tree(&clean, &out);
}

#[test]
fn a_sharded_comparison_with_a_calibration_and_a_family_merges_to_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "arms.toml", ARMS);
    let clean = dir.path().join("clean");
    let clean_table = reference(&f, &clean);
    let out = dir.path().join("parts");
    for _pass in 0..2 {
        for k in ["1/2", "2/2"] {
            ok(&run(&f, &out, &["--shard", k]));
        }
    }
    let merged = ok(&run(&f, &out, &["--merge"]));
    std::fs::remove_file(out.join("timing.csv")).unwrap();
    assert_eq!(table(&merged), table(&clean_table));
    assert_same_tree(&clean, &out);
}

#[test]
fn bad_shards_and_merges_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "small.toml", SMALL);
    let out = dir.path().join("out");
    for (bad, says) in [
        ("0/3", "K must be in 1..=3"),
        ("4/3", "K must be in 1..=3"),
        ("1/0", "N must be in 1..=10000"),
        ("two", "is not K/N"),
    ] {
        let o = run(&f, &out, &["--shard", bad]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{bad}: {e}");
        assert!(e.contains("--shard") && e.contains(says), "{bad}: {e}");
    }
    for clash in [
        ["--shard", "1/2", "--resume"],
        ["--shard", "1/2", "--merge"],
    ] {
        let o = run(&f, &out, &clash);
        assert_eq!(o.status.code(), Some(2), "{clash:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
    }
    let o = run(&f, &out, &["--merge"]);
    assert_error(&o, &[s(&out), "nothing to merge", "--shard K/N"]);
    assert!(!out.exists(), "a refused merge made its --out");
    // A shard of another experiment into a run's directory: refused.
    ok(&run(&f, &out, &["--shard", "2/2"]));
    let other = write(
        dir.path(),
        "other.toml",
        &SMALL.replace("episodes = 4", "episodes = 5"),
    );
    let o = run(&other, &out, &["--shard", "1/2"]);
    assert_error(&o, &["a run of a different experiment"]);
}
