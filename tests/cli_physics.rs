//! The physics commands as a user runs them: `vet`, `stability --physics`, and the
//! transfer table and sweep of `experiment`; outputs, determinism, exit status, and clear
//! errors for bad `--set`, URDF, parameter and rule files (no panic, no output written).

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// A rule set learned by the CLI: a short run, so that vetting it is quick.
fn learned(dir: &Path) -> PathBuf {
    let exp = write(dir, "short.toml", "[task]\nmax_steps = 80\n");
    let out = dir.join("run");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "4",
        "--episodes",
        "25",
        "--out",
        s(&out),
        "--experiment",
        s(&exp),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    out.join("rules.json")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const VET_FILES: [&str; 5] = [
    "vetting.json",
    "steps.csv",
    "leg_angles.svg",
    "gait.svg",
    "trajectory.svg",
];

#[test]
fn vet_writes_a_reproducible_report_and_its_exit_status_is_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let rules = learned(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let oa = gaitlab(&["vet", "--rules", s(&rules), "--out", s(&a), "--quiet"]);
    let ob = gaitlab(&["vet", "--rules", s(&rules), "--out", s(&b), "--quiet"]);
    for f in VET_FILES {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            !x.is_empty() && x == y,
            "{f} differs between identical runs"
        );
    }
    let report = json(&a.join("vetting.json"));
    let passed = report["verdict"]["passed"].as_bool().unwrap();
    assert_eq!(
        oa.status.code(),
        Some(if passed { 0 } else { 2 }),
        "{}",
        stderr(&oa)
    );
    assert_eq!(oa.status.code(), ob.status.code());
    let out = stdout(&oa);
    assert!(out.contains(if passed { "PASS" } else { "FAIL" }), "{out}");
    assert_eq!(report["schema"], "gaitlab.vetting/2");
    assert_eq!(report["parameters"]["seed"], 4);
    assert_eq!(report["parameters"]["task"]["max_steps"], 80);
    let sha = report["rules"]["sha256"].as_str().unwrap();
    assert_eq!(sha.len(), 64);
    // Another seed is another trial, and the report says so.
    let c = dir.path().join("c");
    gaitlab(&[
        "vet",
        "--rules",
        s(&rules),
        "--out",
        s(&c),
        "--seed",
        "9",
        "--quiet",
    ]);
    assert_eq!(json(&c.join("vetting.json"))["parameters"]["seed"], 9);
}

#[test]
fn vet_records_the_overrides_it_ran_with() {
    let dir = tempfile::tempdir().unwrap();
    let rules = learned(dir.path());
    let out = dir.path().join("v");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&rules),
        "--out",
        s(&out),
        "--frozen",
        "--quiet",
        "--set",
        "friction=0.4",
        "--set",
        "leg_scale=1.1",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    let r = json(&out.join("vetting.json"));
    assert_eq!(r["parameters"]["overrides"]["friction"], 0.4);
    assert_eq!(r["parameters"]["overrides"]["leg_scale"], 1.1);
    assert_eq!(r["parameters"]["physics"]["ground_friction"], 0.4);
    assert_eq!(r["parameters"]["mode"], "frozen");
}

#[test]
fn vet_refuses_bad_input_without_writing_anything() {
    let dir = tempfile::tempdir().unwrap();
    let rules = learned(dir.path());
    let out = dir.path().join("never");
    let vet = |extra: &[&str]| {
        let mut args = vec!["vet", "--rules", s(&rules), "--out", s(&out), "--quiet"];
        args.extend_from_slice(extra);
        gaitlab(&args)
    };
    assert_error(
        &vet(&["--set", "frction=0.5"]),
        &["frction", "friction", "leg_scale"],
    );
    assert_error(&vet(&["--set", "friction=-1"]), &["friction=-1"]);
    assert_error(&vet(&["--set", "kp=fast"]), &["kp=fast"]);
    assert_error(&vet(&["--set", "friction"]), &["NAME=VALUE"]);
    assert_error(&vet(&["--set", "kp=1", "--set", "kp=2"]), &["kp", "twice"]);
    assert_error(&vet(&["--trials", "0"]), &["--trials"]);
    let params = write(dir.path(), "p.toml", "time_step = 0.01\n");
    assert_error(&vet(&["--physics", s(&params)]), &["p.toml", "time_step"]);
    let params = write(dir.path(), "q.toml", "dt = -1\n");
    assert_error(&vet(&["--physics", s(&params)]), &["q.toml", "physics.dt"]);
    // A URDF missing a link's inertial, and one with a leg missing.
    let shipped = std::fs::read_to_string("models/oct1b.urdf").unwrap();
    let start = shipped.find("<link name=\"R3_coxa\">").unwrap();
    let open = start + shipped[start..].find("<inertial>").unwrap();
    let close = open + shipped[open..].find("</inertial>").unwrap() + "</inertial>".len();
    let bad = write(
        dir.path(),
        "noinertial.urdf",
        &format!("{}{}", &shipped[..open], &shipped[close..]),
    );
    assert_error(&vet(&["--urdf", s(&bad)]), &["noinertial.urdf", "R3_coxa"]);
    let nan = write(
        dir.path(),
        "nan.urdf",
        &shipped.replacen("<mass value=\"", "<mass value=\"NaN", 1),
    );
    assert_error(&vet(&["--urdf", s(&nan)]), &["nan.urdf"]);
    let renamed = write(
        dir.path(),
        "knee.urdf",
        &shipped.replace("\"L2_alpha\"", "\"L2_knee\""),
    );
    assert_error(&vet(&["--urdf", s(&renamed)]), &["knee.urdf", "L2"]);
    // A rule set that is not one.
    let broken = write(
        dir.path(),
        "rules.json",
        "{\"schema\": \"gaitlab.ruleset/1\"",
    );
    let o = gaitlab(&["vet", "--rules", s(&broken), "--out", s(&out)]);
    assert_error(&o, &["rules.json"]);
    assert!(!out.exists(), "a refused vetting wrote {}", out.display());
}

#[test]
fn stability_physics_cross_checks_a_sample() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("st");
    let o = gaitlab(&[
        "stability",
        "--physics",
        "--samples",
        "24",
        "--seed",
        "3",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("agreement"), "{}", stdout(&o));
    let r = json(&out.join("crosscheck.json"));
    assert_eq!(r["sampled"], 24);
    assert_eq!(r["seed"], 3);
    let t = &r["table"];
    let sum: u64 = ["both_stable", "boat_only", "physics_only", "both_unstable"]
        .iter()
        .map(|k| t[k].as_u64().unwrap())
        .sum();
    assert_eq!(sum, 24);
    let csv = std::fs::read_to_string(out.join("crosscheck.csv")).unwrap();
    assert_eq!(csv.lines().count(), 25);
    assert!(out.join("margins.svg").exists());
    let bad = dir.path().join("bad");
    assert_error(
        &gaitlab(&["stability", "--physics", "--samples", "0", "--out", s(&bad)]),
        &["--samples"],
    );
    assert_error(
        &gaitlab(&[
            "stability",
            "--physics",
            "--set",
            "mass=2",
            "--out",
            s(&bad),
        ]),
        &["mass", "body_mass"],
    );
    assert!(!bad.exists());
}

#[test]
fn experiment_vets_every_rule_set_and_sweeps_a_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "sweep.toml",
        "name = \"sw\"\nseeds = [4, 5]\nepisodes = 20\n[task]\nmax_steps = 60\n\
         [set]\nkp = 800\n[sweep]\nparameter = \"friction\"\nvalues = [0.4, 1.0]\n",
    );
    let out = dir.path().join("out");
    let o = gaitlab(&[
        "experiment",
        s(&f),
        "--out",
        s(&out),
        "--quiet",
        "--set",
        "kd=4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("of 2 rule sets transfer"), "{md}");
    assert!(md.contains("Sweep of friction"), "{md}");
    for seed in [4, 5] {
        let r = json(&out.join(format!("seed-{seed}/vet/vetting.json")));
        // The file's [set] and the command line's --set both reach the report.
        assert_eq!(r["parameters"]["overrides"]["kp"], 800.0);
        assert_eq!(r["parameters"]["overrides"]["kd"], 4.0);
        for v in [0.4, 1.0] {
            let r = json(&out.join(format!("sweep/friction={v}/seed-{seed}.vetting.json")));
            assert_eq!(r["parameters"]["physics"]["ground_friction"], v);
        }
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(
        lines[0].starts_with("parameter,value,transferred,reached_goal,total"),
        "{csv}"
    );
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[1].starts_with("friction,0.4,") && lines[2].starts_with("friction,1.0,"));
    assert!(out.join("sweep.svg").exists());
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header = summary.lines().next().unwrap();
    assert!(
        header.contains(",transferred,cycle_commands,")
            && header.ends_with(",cycle_reaches_goal,family_transferred,family_robots"),
        "{summary}"
    );
}

#[test]
fn bad_sweeps_and_physics_tables_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, needles) in [
        (
            "p.toml",
            "[sweep]\nparameter = \"gravity\"\nvalues = [1.0]\n",
            &["p.toml", "sweep.parameter", "gravity"][..],
        ),
        (
            "v.toml",
            "[sweep]\nparameter = \"friction\"\nvalues = [-0.5]\n",
            &["v.toml", "sweep.values", "friction"][..],
        ),
        (
            "e.toml",
            "[sweep]\nparameter = \"friction\"\nvalues = []\n",
            &["e.toml", "sweep.values"][..],
        ),
        (
            "ph.toml",
            "[physics]\ndt = 0\n",
            &["ph.toml", "physics.dt"][..],
        ),
        (
            "vt.toml",
            "[vet]\ntrials = 0\n",
            &["vt.toml", "vet.trials"][..],
        ),
        (
            "st.toml",
            "[set]\nfriction = -2\n",
            &["st.toml", "friction"][..],
        ),
        (
            "sx.toml",
            "[set]\nfricton = 1\n",
            &["sx.toml", "fricton"][..],
        ),
    ] {
        let f = write(dir.path(), name, text);
        let out = dir.path().join(format!("out-{name}"));
        let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
        assert_error(&o, needles);
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
}
