//! The reality-gap commands as a user runs them: `calibrate` and its parameter file,
//! `--boat-params` on learn, vet and experiment, and an experiment with `[[arm]]`s and a
//! perturbed `[family]`: outputs, determinism, and clear errors (exit 1, nothing written).

mod common;
use common::*;

use std::path::Path;
use std::process::Output;

use gaitlab_experiment::ExperimentFile;
use gaitlab_lab::calibration::BoatParamsFile;

fn calibrate(out: &Path) -> Output {
    gaitlab(&[
        "calibrate",
        "--transitions",
        "30",
        "--quiet",
        "--out",
        s(&out.join("boat-params.toml")),
    ])
}

#[test]
fn calibrate_writes_a_parameter_file_that_learn_and_vet_accept() {
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("cal");
    let o = calibrate(&cal);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("Fitted boat parameters") && text.contains("RMS error"),
        "{text}"
    );
    for f in ["boat-params.toml", "calibration.csv", "calibration.svg"] {
        assert!(cal.join(f).is_file(), "{f}");
    }
    let file = BoatParamsFile::load(&cal.join("boat-params.toml")).unwrap();
    let r = &file.calibration.as_ref().unwrap().residuals;
    assert_eq!(file.transitions.len(), 30);
    assert_eq!(r.transitions_fitted + r.transitions_fell, 30);
    assert!(file.boat.p > 0.0 && file.boat.q == 1.0);
    // The same design gives the same file, byte for byte.
    let again = dir.path().join("again");
    assert!(calibrate(&again).status.success());
    assert_eq!(
        std::fs::read(cal.join("boat-params.toml")).unwrap(),
        std::fs::read(again.join("boat-params.toml")).unwrap()
    );

    // learn records the file's parameters.
    let exp = write(dir.path(), "short.toml", "[task]\nmax_steps = 40\n");
    let run = dir.path().join("run");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "2",
        "--episodes",
        "5",
        "--out",
        s(&run),
        "--experiment",
        s(&exp),
        "--boat-params",
        s(&cal.join("boat-params.toml")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rules: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("rules.json")).unwrap()).unwrap();
    assert_eq!(rules["params"]["boat"]["p"].as_f64(), Some(file.boat.p));
    assert_eq!(rules["params"]["task"]["max_steps"].as_u64(), Some(40));

    // vet reports the given boat's prediction error along the trial.
    let vet = dir.path().join("vet");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&run.join("rules.json")),
        "--out",
        s(&vet),
        "--quiet",
        "--boat-params",
        s(&cal.join("boat-params.toml")),
    ]);
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(2),
        "{}",
        stderr(&o)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(vet.join("vetting.json")).unwrap()).unwrap();
    let bp = &report["boat_prediction"];
    assert!(
        bp["source"].as_str().unwrap().ends_with("boat-params.toml"),
        "{bp}"
    );
    assert_eq!(bp["p"].as_f64(), Some(file.boat.p));
    assert!(bp["moves"].as_u64().unwrap() > 0 && bp["rms_error_dv_cm"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_calibration_input_is_named_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let bp = out.join("boat-params.toml");
    let o = gaitlab(&["calibrate", "--transitions", "3", "--out", s(&bp)]);
    assert_error(&o, &["--transitions", "at least 8"]);
    let o = gaitlab(&["calibrate", "--min-margin=-1", "--out", s(&bp)]);
    assert_error(&o, &["--min-margin"]);
    let o = gaitlab(&["calibrate", "--set", "friction=-2", "--out", s(&bp)]);
    assert_error(&o, &["friction"]);
    let bad = write(dir.path(), "bad.toml", "[boat]\nc_v = \"fast\"\n");
    let o = gaitlab(&["calibrate", "--boat-params", s(&bad), "--out", s(&bp)]);
    assert_error(&o, &["bad.toml", "c_v"]);
    let learn = |params: &Path| {
        gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--out",
            s(&out),
            "--boat-params",
            s(params),
        ])
    };
    assert_error(&learn(&bad), &["bad.toml", "c_v"]);
    let noisy = write(dir.path(), "noisy.toml", "[boat.noise]\ndv_sd_cm = -1\n");
    let exp = write(dir.path(), "e.toml", "name = \"e\"\n");
    let o = gaitlab(&[
        "experiment",
        s(&exp),
        "--out",
        s(&out),
        "--boat-params",
        s(&noisy),
    ]);
    assert_error(&o, &["noisy.toml", "boat.noise.dv_sd_cm"]);
    assert_error(&learn(&noisy), &["noisy.toml", "boat.noise.dv_sd_cm"]);
    assert!(!out.exists(), "nothing written");
}

const ARMS: &str = r#"
name = "gap"
seeds = [1, 2]
episodes = 4

[task]
max_steps = 30

[calibration]
transitions = 16

[family]
robots = 2
seed = 5

[family.set]
friction = [0.6, 1.0]
effort = [1.2, 1.8]

[[arm]]
name = "paper"

[[arm]]
name = "calibrated-noise"
calibrate = true
noise_from_residuals = true

[arm.boat.noise]
p_spread = 0.2
"#;

#[test]
fn an_experiment_with_arms_compares_them_on_the_nominal_robot_and_the_family() {
    let dir = tempfile::tempdir().unwrap();
    let exp = write(dir.path(), "gap.toml", ARMS);
    let run = |out: &Path| {
        let o = gaitlab(&["experiment", s(&exp), "--out", s(out), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let a = dir.path().join("a");
    let text = run(&a);
    assert!(
        text.contains("| paper |") && text.contains("| calibrated-noise |"),
        "{text}"
    );
    for f in [
        "comparison.md",
        "comparison.csv",
        "comparison.svg",
        "calibration/boat-params.toml",
        "calibration/calibration.svg",
        "paper/summary.md",
        "paper/family.csv",
        "paper/family/robot-2/seed-1.vetting.json",
        "calibrated-noise/seed-2/rules.json",
        "calibrated-noise/family.csv",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
    // Each arm vetted 2 rule sets on 2 perturbed robots.
    let csv = std::fs::read_to_string(a.join("paper/family.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    assert!(
        csv.contains("friction=") && csv.contains("effort="),
        "{csv}"
    );
    // The noisy arm learned on the calibrated boat with noise from the residuals.
    let cal = BoatParamsFile::load(&a.join("calibration/boat-params.toml")).unwrap();
    let rules: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(a.join("calibrated-noise/seed-1/rules.json")).unwrap(),
    )
    .unwrap();
    let boat = &rules["params"]["boat"];
    assert_eq!(boat["p"].as_f64(), Some(cal.boat.p));
    let res = cal.calibration.unwrap().residuals;
    assert_eq!(
        boat["noise"]["dv_sd_cm"].as_f64(),
        Some(res.rms_error_dv_cm)
    );
    assert_eq!(boat["noise"]["p_spread"].as_f64(), Some(0.2));
    let paper: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("paper/seed-1/rules.json")).unwrap())
            .unwrap();
    assert_eq!(paper["params"]["boat"]["p"].as_f64(), Some(2.0));
    assert!(paper["params"]["boat"].get("noise").is_none());
    // Reproducible.
    let b = dir.path().join("b");
    run(&b);
    for f in [
        "comparison.csv",
        "comparison.md",
        "calibrated-noise/family.csv",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn bad_arms_and_families_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (text, needles) in [
        ("[[arm]]\nname = \"a b\"\n", vec!["arm[0].name"]),
        (
            "[[arm]]\nname = \"a\"\n[[arm]]\nname = \"a\"\n",
            vec!["arm[1].name", "twice"],
        ),
        (
            "[[arm]]\nname = \"a\"\nnoise_from_residuals = true\n",
            vec!["arm[0].noise_from_residuals", "calibrate"],
        ),
        (
            "[[arm]]\nname = \"a\"\nboat_params = \"missing.toml\"\n",
            vec!["arm[0].boat_params", "missing.toml"],
        ),
        (
            "[[arm]]\nname = \"a\"\nboat_params = \"x.toml\"\n[arm.boat]\np = 1\n",
            vec!["arm[0]", "not both"],
        ),
        (
            "[[arm]]\nname = \"a\"\n[arm.boat]\np = -1\n",
            vec!["arm[0].boat.p"],
        ),
        ("[family]\nrobots = 2\n", vec!["family.set"]),
        (
            "[family.set]\nfrictoin = [0.1, 0.2]\n",
            vec!["family.set.frictoin"],
        ),
        (
            "[family.set]\nfriction = [0.9, 0.2]\n",
            vec!["family.set.friction", "lo <= hi"],
        ),
        (
            "[calibration]\ntransitions = 2\n",
            vec!["calibration.transitions"],
        ),
        (
            "[boat.noise]\nc_v_spread = 1.5\n",
            vec!["boat.noise.c_v_spread"],
        ),
    ] {
        let exp = write(dir.path(), "e.toml", text);
        let out = dir.path().join("out");
        let o = gaitlab(&["experiment", s(&exp), "--out", s(&out)]);
        let mut all = needles.clone();
        all.push("e.toml");
        assert_error(&o, &all);
        assert!(!out.exists(), "{text}: nothing written");
    }
}

#[test]
fn the_shipped_experiment_files_load_and_say_what_they_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        // The convergence studies are `gaitlab converge` files, not experiments.
        let study = p
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("convergence"));
        if p.extension().is_some_and(|e| e == "toml") && !study {
            ExperimentFile::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 4, "{n} experiment files");
    // The paper file writes out the defaults: the same protocol.
    let paper = ExperimentFile::load(&dir.join("paper.toml")).unwrap();
    assert_eq!(
        ExperimentFile {
            name: "experiment".into(),
            ..paper
        },
        ExperimentFile::default()
    );
    let gap = ExperimentFile::load(&dir.join("reality-gap.toml")).unwrap();
    let names: Vec<&str> = gap.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "paper",
            "calibrated",
            "calibrated-noise",
            "calibrated-noise-transition",
            "paper-transition"
        ]
    );
    assert_eq!(gap.seeds, (1..=10).collect::<Vec<_>>());
    assert_eq!(gap.family.as_ref().unwrap().robots, 6);
    assert!(!gap.arms[1].noise_from_residuals && gap.arms[2].noise_from_residuals);
    let oos = ExperimentFile::load(&dir.join("reality-gap-seeds-11-40.toml")).unwrap();
    assert_eq!(oos.seeds, (11..=40).collect::<Vec<_>>());
    assert_eq!((oos.family, oos.calibration), (gap.family, gap.calibration));
    assert_eq!(oos.arms, [gap.arms[0].clone(), gap.arms[3].clone()]);
}
