//! The `gaitlab` binary as a user runs it: outputs, determinism, and clear errors (one
//! message naming the file and what is wrong, non-zero exit, no panic) for bad input.

mod common;
use common::*;

use std::process::{Command, Output};

/// Assert a clean failure: non-zero exit, no panic, stderr mentions every `needle`.
fn assert_clean_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {e}"
    );
    assert!(!e.contains("panicked"), "panic: {e}");
    for n in needles {
        assert!(e.contains(n), "stderr does not mention {n:?}: {e}");
    }
}

#[test]
fn boat_prints_the_documented_csv() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "gait.txt",
        "11111111\n# comment\n22222222\n\n11112222\n22221111\n",
    );
    let o = gaitlab(&["boat", "--commands", s(&f)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "step,command,F,M,dv,dtheta,x,y,theta,stable");
    assert_eq!(lines[1], "0,11111111,0,0,0,0,0,0,0,1");
    // Example 1: eight legs 1→2, F = 8p = 16, dv = 8 cm.
    assert!(
        lines[2].starts_with("1,22222222,16,0,8,0,0.08,0,0,1"),
        "{}",
        lines[2]
    );
    assert_eq!(lines.len(), 5);
    // 2→1 on the left, 1→2 on the right... turns one way in the paper convention and the
    // other way in the physical one.
    let o2 = gaitlab(&["boat", "--commands", s(&f), "--turn", "paper"]);
    let theta = |out: &str| -> f64 {
        out.lines()
            .nth(4)
            .unwrap()
            .split(',')
            .nth(8)
            .unwrap()
            .parse()
            .unwrap()
    };
    let (a, b) = (theta(&out), theta(&stdout(&o2)));
    assert!(a != 0.0 && a == -b, "{a} vs {b}");
}

#[test]
fn stability_reports_counts() {
    let o = gaitlab(&["stability"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("of 65536"), "{out}");
    assert!(out.contains("lift patterns (of 256)"), "{out}");
}

#[test]
fn learn_is_byte_identical_for_the_same_seed_and_differs_for_another() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, name: &str| {
        let out = dir.path().join(name);
        let o = gaitlab(&[
            "learn",
            "--seed",
            seed,
            "--episodes",
            "12",
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let a = run("5", "a");
    let b = run("5", "b");
    let c = run("6", "c");
    for f in [
        "rules.json",
        "history.csv",
        "steps.csv",
        "gait.svg",
        "learning.svg",
    ] {
        let fa = std::fs::read(a.join(f)).unwrap();
        assert_eq!(
            fa,
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs for the same seed"
        );
    }
    assert_ne!(
        std::fs::read(a.join("steps.csv")).unwrap(),
        std::fs::read(c.join("steps.csv")).unwrap()
    );
    let history = std::fs::read_to_string(a.join("history.csv")).unwrap();
    assert_eq!(
        history.lines().next().unwrap(),
        "episode,steps,reached_goal,rewards,sub_rewards,punishments,falls,rules,definite_generated,generalized_generated"
    );
    assert_eq!(history.lines().count(), 13);
    let rules = std::fs::read_to_string(a.join("rules.json")).unwrap();
    assert!(rules.contains("\"seed\": 5"), "seed recorded");
    for f in ["rules.svg", "trajectories.svg"] {
        assert!(a.join(f).exists(), "{f}");
    }
}

#[test]
fn learn_records_the_controller_and_margin_its_flags_give() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("phased");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "2",
        "--episodes",
        "3",
        "--execution",
        "land-lift-sweep",
        "--stroke-speed",
        "0.5",
        "--min-margin",
        "0.02",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rules: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rules.json")).unwrap()).unwrap();
    let params = &rules["params"];
    assert_eq!(params["controller"]["execution"], "land-lift-sweep");
    assert_eq!(params["controller"]["stroke_speed"], 0.5);
    assert_eq!(params["boat"]["min_margin"], 0.02);
    // A flag not given keeps the experiment file's controller.
    let exp = write(
        dir.path(),
        "e.toml",
        "[controller]\nexecution = \"land-sweep-lift\"\nstroke_speed = 0.8\n",
    );
    let out = dir.path().join("from-file");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "2",
        "--episodes",
        "2",
        "--experiment",
        s(&exp),
        "--stroke-speed",
        "1",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rules: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rules.json")).unwrap()).unwrap();
    assert_eq!(
        rules["params"]["controller"]["execution"],
        "land-sweep-lift"
    );
    assert_eq!(rules["params"]["controller"]["stroke_speed"], 1.0);
    // Bad values name the flag.
    for (flag, value) in [
        ("--execution", "phased"),
        ("--stroke-speed", "0"),
        ("--min-margin", "NaN"),
    ] {
        let o = gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--episodes",
            "1",
            flag,
            value,
            "--out",
            s(&dir.path().join("bad")),
        ]);
        assert!(!o.status.success(), "{flag} {value}");
        let e = stderr(&o);
        assert!(e.contains(flag) && !e.contains("panicked"), "{flag}: {e}");
    }
    assert!(!dir.path().join("bad").exists());
}

#[test]
fn trial_runs_a_learned_rule_set_and_rejects_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = gaitlab(&["learn", "--seed", "2", "--episodes", "30", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rules = out.join("rules.json");
    let t = dir.path().join("trial");
    let o = gaitlab(&["trial", "--rules", s(&rules), "--frozen", "--out", s(&t)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("steps"), "{}", stdout(&o));
    assert!(t.join("steps.csv").exists() && t.join("gait.svg").exists());

    let text = std::fs::read_to_string(&rules).unwrap();
    let bad = write(dir.path(), "trunc.json", &text[..text.len() / 2]);
    assert_clean_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["trunc.json", "rule set"],
    );
    let bad = write(
        dir.path(),
        "schema.json",
        &text.replace("gaitlab.ruleset/1", "gaitlab.ruleset/9"),
    );
    assert_clean_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["schema.json", "schema"],
    );
    let bad = write(
        dir.path(),
        "gamma.json",
        &text.replace("\"gamma\": 0.8", "\"gamma\": 7.0"),
    );
    assert_clean_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["gamma.json", "gamma"],
    );
    let bad = write(
        dir.path(),
        "extra.json",
        &text.replacen("{", "{\n  \"colour\": 1,", 1),
    );
    assert_clean_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["extra.json", "colour"],
    );
    let bad = write(
        dir.path(),
        "cmd.json",
        &text.replacen("\"action\": \"", "\"action\": \"9", 1),
    );
    assert_clean_error(&gaitlab(&["trial", "--rules", s(&bad)]), &["cmd.json"]);
    assert_clean_error(
        &gaitlab(&["trial", "--rules", "/nonexistent/rules.json"]),
        &["/nonexistent/rules.json"],
    );
}

#[test]
fn malformed_command_files_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "bad.txt", "11111111\n1234123\n");
    assert_clean_error(
        &gaitlab(&["boat", "--commands", s(&f)]),
        &["bad.txt:2", "8 leg codes"],
    );
    let f = write(dir.path(), "code.txt", "11111111\n12341235\n");
    assert_clean_error(
        &gaitlab(&["boat", "--commands", s(&f)]),
        &["code.txt:2", "leg R4"],
    );
    let f = write(dir.path(), "empty.txt", "# nothing\n\n");
    assert_clean_error(
        &gaitlab(&["boat", "--commands", s(&f)]),
        &["empty.txt", "no commands"],
    );
    assert_clean_error(
        &gaitlab(&["boat", "--commands", "/nonexistent/gait.txt"]),
        &["/nonexistent/gait.txt"],
    );
}

#[test]
fn malformed_experiment_files_name_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "typo.toml",
            "[classifier]\ntemprature = 3.0\n",
            "temprature",
        ),
        ("type.toml", "episodes = \"many\"\n", "episodes"),
        ("range.toml", "[boat]\np = -1.0\n", "boat.p"),
        ("syntax.toml", "[task\n", "syntax.toml"),
        ("turn.toml", "[boat]\nturn = \"sideways\"\n", "turn"),
        (
            "cmd.toml",
            "[task]\nstart_command = \"1111\"\n",
            "start_command",
        ),
    ];
    for (name, text, field) in cases {
        let f = write(dir.path(), name, text);
        let out = dir.path().join("out");
        let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
        assert_clean_error(&o, &[name, field]);
        let o = gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--experiment",
            s(&f),
            "--out",
            s(&out),
        ]);
        assert_clean_error(&o, &[name, field]);
        assert!(!out.exists(), "{name}: nothing may be written on bad input");
    }
}

#[test]
fn bad_urdf_given_on_the_command_line_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "robot.urdf",
        "<robot name=\"x\"><link name=\"body\"/></robot>",
    );
    assert_clean_error(&gaitlab(&["stability", "--urdf", s(&f)]), &["robot.urdf"]);
    let f = write(dir.path(), "broken.urdf", "<robot name=");
    assert_clean_error(&gaitlab(&["stability", "--urdf", s(&f)]), &["broken.urdf"]);
}

#[test]
fn wrong_flags_are_refused_with_usage() {
    assert_clean_error(
        &gaitlab(&["learn", "--seed", "x", "--out", "o"]),
        &["--seed"],
    );
    assert_clean_error(&gaitlab(&["learn", "--out", "o"]), &["--seed"]);
    assert_clean_error(
        &gaitlab(&["boat", "--commands", "f", "--turn", "up"]),
        &["--turn"],
    );
    assert_clean_error(&gaitlab(&["fly"]), &["fly"]);
    assert_clean_error(
        &gaitlab(&["learn", "--seed", "1", "--episodes", "0", "--out", "o"]),
        &["--episodes"],
    );
    let o = gaitlab(&["--help"]);
    assert!(o.status.success());
    for cmd in [
        "boat",
        "stability",
        "learn",
        "trial",
        "experiment",
        "vet",
        "virtual-robot",
        "deploy",
    ] {
        assert!(stdout(&o).contains(cmd), "--help lists {cmd}");
    }
}

#[test]
fn experiment_writes_summary_and_per_seed_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "small.toml",
        "name = \"small\"\nseeds = [3, 4]\nepisodes = 15\n",
    );
    let out = dir.path().join("out");
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| 3 |") && md.contains("| 4 |"), "{md}");
    assert!(stdout(&o).contains("of 2 runs"), "{}", stdout(&o));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.starts_with("seed,goals,late_goals"), "{csv}");
    for seed in [3, 4] {
        assert!(out.join(format!("seed-{seed}/rules.json")).exists());
    }
    assert!(out.join("trajectories.svg").exists());
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("stability")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // like `gaitlab stability | head -0`
    let o = child.wait_with_output().unwrap();
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn every_subcommand_explains_its_flags() {
    for (cmd, flags) in [
        ("boat", &["--commands", "--turn", "--urdf"][..]),
        (
            "stability",
            &[
                "--urdf",
                "--min-margin",
                "--physics",
                "--samples",
                "--seed",
                "--placement",
                "--set",
                "--out",
                "--physics-params",
            ][..],
        ),
        (
            "learn",
            &[
                "--seed",
                "--episodes",
                "--out",
                "--experiment",
                "--boat-params",
                "--min-margin",
                "--execution",
                "--stroke-speed",
            ][..],
        ),
        ("trial", &["--rules", "--frozen", "--seed", "--out"][..]),
        ("experiment", &["--out", "--set", "--quiet"][..]),
        (
            "vet",
            &[
                "--rules",
                "--urdf",
                "--trials",
                "--out",
                "--frozen",
                "--seed",
                "--set",
                "--physics",
                "--quiet",
            ][..],
        ),
        (
            "virtual-robot",
            &[
                "--hardware",
                "--body",
                "--drop",
                "--corrupt",
                "--delay-ms",
                "--over-current",
                "--stop-after",
                "--seed",
                "--log",
            ][..],
        ),
        (
            "deploy",
            &[
                "--rules",
                "--report",
                "--hardware",
                "--port",
                "--dry-run",
                "--force-unvetted",
                "--commands",
                "--out",
                "--seed",
            ][..],
        ),
    ] {
        let o = gaitlab(&[cmd, "--help"]);
        assert!(o.status.success(), "{cmd} --help");
        for f in flags {
            assert!(stdout(&o).contains(f), "{cmd} --help lacks {f}");
        }
    }
}
