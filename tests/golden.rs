//! The golden manifests: SHA-256 of every file the main commands write, so that a change
//! meant to keep outputs identical (a refactor) is checked byte for byte.
//!
//! Two suites. The small one (`tests/golden/manifest.sha256`, run by `cargo test`) covers
//! every kind of output in about two minutes: a paper-protocol experiment of two seeds, a
//! comparison of three arms (calibrated, noisy, transition support, phased) with a
//! family, a sweep with a family, calibrate, both stability commands, vet (a pass with
//! its 3D replay, a frozen failure, the frozen vetting deploy needs), deploy's dry run,
//! boat and trial. The full one (`tests/golden/manifest-full.sha256`, opt-in:
//! `cargo test --release --test golden -- --ignored`) runs the README's main job and
//! the larger experiments (docs/decisions.md §14).
//!
//! The commands run in a fresh directory with relative paths (reports record the paths
//! they were given). `GAITLAB_BLESS=1 cargo test --release --test golden` rewrites the
//! small manifest (add `-- --ignored` for the full one); a change that alters outputs on
//! purpose does that in the same commit and says why.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

const MANIFEST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/manifest.sha256");
const MANIFEST_FULL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/golden/manifest-full.sha256"
);

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The binary under test: this build's, or `GAITLAB_GOLDEN_BIN` (an older build, to
/// check a manifest entry against the code before a change).
fn binary() -> PathBuf {
    std::env::var_os("GAITLAB_GOLDEN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_gaitlab")))
}

/// Run the binary in `cwd`; returns its stdout, after checking the exit code.
fn run(cwd: &Path, args: &[&str], code: i32) -> Vec<u8> {
    let o = Command::new(binary())
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("the binary runs");
    assert_eq!(
        o.status.code(),
        Some(code),
        "gaitlab {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
}

/// Every file under `dir`, by its path relative to `root` (with `/`), and its hash.
fn hash_tree(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            hash_tree(root, &p, out);
        } else if p.file_name().is_some_and(|n| n == "timing.csv") {
            // A comparison's wall-clock cost per arm: measured, not computed.
            continue;
        } else {
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let mut bytes = std::fs::read(&p).unwrap();
            if rel.ends_with("run.csv") {
                bytes = without_wall_time(&bytes);
            }
            out.insert(rel, sha256_hex(&bytes));
        }
    }
}

/// A deploy log with its `duration_ms` column (wall time of each move, the one output
/// that is measured rather than computed) removed.
fn without_wall_time(csv: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(csv);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "duration_ms")
        .expect("run.csv has duration_ms");
    let keep = |l: &str| {
        l.split(',')
            .enumerate()
            .filter(|(i, _)| *i != col)
            .map(|(_, f)| f)
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = keep(&header.join(","));
    for l in lines {
        out.push('\n');
        out.push_str(&keep(l));
    }
    out.into_bytes()
}

/// Which commands a manifest covers.
#[derive(Clone, Copy, PartialEq)]
enum Suite {
    Small,
    Full,
}

/// Run every command the suite covers in `d`; the hash of every output file and of
/// the stdout that is part of the output.
fn outputs_of_every_command(d: &Path, suite: Suite) -> BTreeMap<String, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("experiments/paper.toml"), d.join("paper.toml")).unwrap();
    for f in [
        "reality-gap-small.toml",
        "sweep-small.toml",
        "paper-small.toml",
        "comparison-small.toml",
        "sweep-one-seed.toml",
    ] {
        std::fs::copy(root.join("tests/golden").join(f), d.join(f)).unwrap();
    }
    let mut hashes = BTreeMap::new();
    experiments_and_calibration(d, suite, &mut hashes);
    rule_set_commands(d, suite, &mut hashes);
    hash_tree(&d.join("out"), &d.join("out"), &mut hashes);
    hashes
}

/// The experiments (the paper protocol, comparison arms, a sweep with a family),
/// calibrate and both stability commands.
fn experiments_and_calibration(d: &Path, suite: Suite, hashes: &mut BTreeMap<String, String>) {
    let mut stdout = |name: &str, bytes: Vec<u8>| {
        hashes.insert(format!("stdout/{name}"), sha256_hex(&bytes));
    };
    let experiments: &[(&str, &str)] = match suite {
        Suite::Small => &[
            ("paper-small.toml", "out/paper"),
            ("comparison-small.toml", "out/comparison-small"),
            ("sweep-one-seed.toml", "out/sweep-one-seed"),
        ],
        Suite::Full => &[
            ("paper.toml", "out/paper"),
            ("reality-gap-small.toml", "out/reality-gap-small"),
            ("sweep-small.toml", "out/sweep-small"),
        ],
    };
    for (file, out) in experiments {
        run(d, &["experiment", file, "--out", out, "--quiet"], 0);
    }
    let mut calibrate = vec![
        "calibrate",
        "--out",
        "out/calibration/boat-params.toml",
        "--quiet",
    ];
    let mut stability = vec![
        "stability",
        "--physics",
        "--out",
        "out/stability",
        "--quiet",
    ];
    match suite {
        Suite::Small => {
            calibrate.extend(["--transitions", "48", "--bootstrap", "20"]);
            stability.extend(["--samples", "100"]);
        }
        Suite::Full => stability.extend(["--samples", "400"]),
    }
    run(d, &calibrate, 0);
    run(d, &stability, 0);
    stdout("stability.txt", run(d, &["stability"], 0));
}

/// What is done with one rule set: vet (a pass, with its replay in the small suite, and
/// a fail), deploy --dry-run, boat, trial.
fn rule_set_commands(d: &Path, suite: Suite, hashes: &mut BTreeMap<String, String>) {
    let mut stdout = |name: &str, bytes: Vec<u8>| {
        hashes.insert(format!("stdout/{name}"), sha256_hex(&bytes));
    };
    // The rule set that transfers passes (exit 0); one that falls fails (exit 2).
    let mut vet_4 = vec![
        "vet",
        "--rules",
        "out/paper/seed-4/rules.json",
        "--out",
        "out/vet-4",
        "--quiet",
    ];
    if suite == Suite::Small {
        vet_4.extend(["--replay", "--frame-every", "20"]);
    }
    run(d, &vet_4, 0);
    run(
        d,
        &[
            "vet",
            "--rules",
            if suite == Suite::Small {
                "out/paper/seed-2/rules.json"
            } else {
                "out/paper/seed-1/rules.json"
            },
            "--frozen",
            "--trials",
            "2",
            "--out",
            "out/vet-frozen-fail",
            "--quiet",
        ],
        2,
    );
    // Deploy runs frozen, so it takes only a report vetted frozen (docs/hardware.md).
    run(
        d,
        &[
            "vet",
            "--rules",
            "out/paper/seed-4/rules.json",
            "--frozen",
            "--out",
            "out/vet-4-frozen",
            "--quiet",
        ],
        0,
    );
    stdout(
        "deploy-dry-run.txt",
        run(
            d,
            &[
                "deploy",
                "--dry-run",
                "--rules",
                "out/paper/seed-4/rules.json",
                "--report",
                "out/vet-4-frozen/vetting.json",
                "--commands",
                "30",
                "--out",
                "out/deploy",
            ],
            0,
        ),
    );
    std::fs::write(
        d.join("gait.txt"),
        "11111111\n22222222\n11112222\n22221111\n",
    )
    .unwrap();
    stdout("boat.txt", run(d, &["boat", "--commands", "gait.txt"], 0));
    run(
        d,
        &[
            "trial",
            "--rules",
            "out/paper/seed-2/rules.json",
            "--out",
            "out/trial-2",
        ],
        0,
    );
}

/// Run `suite` and compare its hashes with `manifest` (or rewrite it with GAITLAB_BLESS).
fn check(suite: Suite, manifest: &str) {
    let dir = tempfile::tempdir().unwrap();
    let hashes = outputs_of_every_command(dir.path(), suite);
    let text: String = hashes
        .iter()
        .map(|(path, h)| format!("{h}  {path}\n"))
        .collect();
    if std::env::var_os("GAITLAB_BLESS").is_some() {
        std::fs::write(manifest, &text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(manifest).expect("the golden manifest");
    let want: BTreeMap<&str, &str> = golden
        .lines()
        .filter_map(|l| l.split_once("  ").map(|(h, p)| (p, h)))
        .collect();
    let mut wrong = Vec::new();
    for (path, h) in &hashes {
        match want.get(path.as_str()) {
            Some(w) if w == h => {}
            Some(_) => wrong.push(format!("changed: {path}")),
            None => wrong.push(format!("new: {path}")),
        }
    }
    for path in want.keys() {
        if !hashes.contains_key(*path) {
            wrong.push(format!("missing: {path}"));
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} outputs differ from {manifest} \
         (GAITLAB_BLESS=1 rewrites it when the change is meant):\n{}",
        wrong.len(),
        hashes.len(),
        wrong.join("\n")
    );
}

#[test]
fn every_output_matches_the_golden_manifest() {
    check(Suite::Small, MANIFEST);
}

/// The README's main job and the larger experiments: opt-in, about 15 minutes on two
/// cores (`cargo test --release --test golden -- --ignored`).
#[test]
#[ignore = "the full-size golden run takes about 15 minutes; run it with --ignored"]
fn every_output_of_the_full_size_runs_matches_its_manifest() {
    check(Suite::Full, MANIFEST_FULL);
}
