//! `gaitlab converge` end to end on a tiny study: the files it writes, what it prints,
//! and the errors of a bad study file.

use std::path::Path;
use std::process::Command;

fn gaitlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
}

const TINY: &str = r#"name = "tiny"
commands = 6
transitions = 8
[reference]
dt = 0.005
solver_iterations = 2
pgs_iterations = 4
joints = "multibody"
[finer]
dt = 0.005
solver_iterations = 4
pgs_iterations = 4
joints = "multibody"
[[candidate]]
dt = 0.01
solver_iterations = 1
pgs_iterations = 4
joints = "multibody"
"#;

fn write(dir: &Path, text: &str) -> std::path::PathBuf {
    let p = dir.join("study.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_tiny_study_writes_its_table_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let study = write(dir.path(), TINY);
    let run = |out: &str| {
        let o = gaitlab()
            .args(["converge", study.to_str().unwrap(), "--quiet", "--out"])
            .arg(dir.path().join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let printed = run("a");
    assert!(
        printed.contains("multibody 5 ms 2×4 (reference)"),
        "{printed}"
    );
    assert!(printed.contains("| multibody 10 ms 1×4 |"), "{printed}");
    let json = std::fs::read_to_string(dir.path().join("a/convergence.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["schema"], 2);
    assert_eq!(v["commands"], 6);
    assert!(
        printed.contains("multibody 5 ms 4×4 (finer run)"),
        "{printed}"
    );
    // The tolerances are the reference's own spread times the criteria.
    let t = &v["tolerances"];
    let spread = t["spread"]["forward_cm"].as_f64().unwrap();
    assert!(spread > 0.0, "{t}");
    assert_eq!(t["move_rms"]["forward_cm"].as_f64().unwrap(), 1.5 * spread);
    assert!(v["finer"]["standing_agreement"].is_null());
    // The reference agrees with itself; no rule sets were asked for.
    assert_eq!(v["reference"]["standing_agreement"], 1.0);
    assert!(v["candidates"][0]["frozen"].is_null());
    assert!(v["chosen"].is_null(), "nothing vetted, nothing chosen");
    let timing = std::fs::read_to_string(dir.path().join("a/timing.csv")).unwrap();
    assert!(
        timing.starts_with("setting,simulated_s,busy_s,ms_per_simulated_s"),
        "{timing}"
    );
    // Everything but the timing is reproducible.
    run("b");
    for f in ["convergence.json", "convergence.md"] {
        assert_eq!(
            std::fs::read(dir.path().join("a").join(f)).unwrap(),
            std::fs::read(dir.path().join("b").join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn bad_study_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (text, want) in [
        (
            TINY.replace("dt = 0.005", "dt = 0.02"),
            "must be finer than candidate[0]",
        ),
        (
            TINY.replace("commands = 6", "commands = 0"),
            "commands must be between",
        ),
        (
            TINY.replace("joints = \"multibody\"\n[[", "joints = \"rope\"\n[["),
            "rope",
        ),
        (format!("{TINY}colour = 2\n"), "colour"),
        (
            format!("{TINY}[criteria]\nmove_rms_cm = 0.2\n"),
            "unknown field `move_rms_cm`",
        ),
        (
            format!("{TINY}[criteria]\nmove_rms_spread = -1.5\n"),
            "criteria.move_rms_spread must be a finite number >= 0, got -1.5",
        ),
    ] {
        let study = write(dir.path(), &text);
        let o = gaitlab()
            .args(["converge", study.to_str().unwrap(), "--quiet", "--out"])
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            err.contains("study.toml") && err.contains(want),
            "{want}: {err}"
        );
        assert!(!dir.path().join("out").exists(), "nothing written");
    }
}
