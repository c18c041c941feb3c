//! Adversarial inputs (issue 13): sizes beyond the stated bounds (docs/limits.md), paths
//! that would escape the output root, values that mean nothing, and the plain file
//! hygiene (OS errors printed once, output modes). Every refusal is exit 1 (not a panic,
//! 101, or an abort, 134) with one message naming the file or flag and the field.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{assert_error, gaitlab, s, stderr, write};

/// Run the binary in `dir` (for paths relative to another working directory).
fn gaitlab_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn shipped_urdf() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/oct1b.urdf"))
        .unwrap()
}

/// A short learning run's rule set in `dir/run/rules.json`.
fn learned(dir: &Path) -> PathBuf {
    let out = dir.join("run");
    let o = gaitlab(&["learn", "--seed", "3", "--episodes", "3", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    out.join("rules.json")
}

#[test]
fn counts_beyond_their_bounds_are_refused_by_flag_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    assert_error(
        &gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--episodes",
            "1000000000000",
            "--out",
            s(&out),
        ]),
        &["--episodes is 1000000000000, above the limit of 100000"],
    );
    assert!(!out.exists());
    let exp = write(
        dir.path(),
        "big.toml",
        "name = \"big\"\nepisodes = 1000000000000\n",
    );
    assert_error(
        &gaitlab(&["experiment", s(&exp), "--out", s(&out)]),
        &["big.toml: episodes is 1000000000000, above the limit"],
    );
    assert_error(
        &gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--experiment",
            s(&exp),
            "--out",
            s(&out),
        ]),
        &["big.toml: episodes is 1000000000000"],
    );
    let exp = write(
        dir.path(),
        "steps.toml",
        "name = \"s\"\n[task]\nmax_steps = 1000000000\n",
    );
    assert_error(
        &gaitlab(&["experiment", s(&exp), "--out", s(&out)]),
        &["steps.toml: task.max_steps is 1000000000"],
    );
    let rules = learned(dir.path());
    assert_error(
        &gaitlab(&["vet", "--rules", s(&rules), "--trials", "100000000000"]),
        &["--trials is 100000000000, above the limit of 1000"],
    );
    assert_error(
        &gaitlab(&[
            "calibrate",
            "--transitions",
            "100000000000",
            "--out",
            s(&out.join("b.toml")),
        ]),
        &["--transitions is 100000000000, above the limit of 100000"],
    );
}

#[test]
fn files_are_read_with_a_size_limit_and_errors_quote_short_excerpts() {
    let o = gaitlab(&["boat", "--commands", "/dev/zero"]);
    assert_error(&o, &["/dev/zero", "larger than the limit of 64 MiB"]);
    let dir = tempfile::tempdir().unwrap();
    // One 10 MB line of nonsense: the message quotes a short excerpt of it.
    let line = "1".repeat(10_000_000);
    let f = write(dir.path(), "long.txt", &line);
    let o = gaitlab(&["boat", "--commands", s(&f)]);
    assert_error(&o, &["long.txt:1: bad command", "got 10000000 characters"]);
    assert!(stderr(&o).len() < 1_000, "{} bytes", stderr(&o).len());
    let exp = write(dir.path(), "long.toml", &format!("name = \"{line}"));
    let o = gaitlab(&["experiment", s(&exp)]);
    assert_error(&o, &["long.toml"]);
    assert!(stderr(&o).len() < 1_000, "{} bytes", stderr(&o).len());
}

#[test]
fn experiment_names_stay_inside_the_output_root() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["../../escape", "/tmp/gaitlab-escape", "a/b"] {
        let exp = write(
            dir.path(),
            "e.toml",
            &format!("name = {name:?}\nepisodes = 2\n"),
        );
        let o = gaitlab_in(dir.path(), &["experiment", "e.toml"]);
        assert_error(&o, &["e.toml: name must be a plain name"]);
        assert!(exp.exists());
    }
    assert!(!dir.path().join("results").exists());
    assert!(!Path::new("/tmp/gaitlab-escape").exists());
    let exp = write(
        dir.path(),
        "arm.toml",
        "name = \"x\"\n[[arm]]\nname = \"../up\"\n",
    );
    assert_error(
        &gaitlab(&["experiment", s(&exp)]),
        &["arm.toml: arm[0].name"],
    );
}

#[test]
fn an_empty_experiment_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for text in ["", "# only a comment\n"] {
        let exp = write(dir.path(), "empty.toml", text);
        assert_error(
            &gaitlab(&["experiment", s(&exp), "--out", s(&dir.path().join("o"))]),
            &["empty.toml: the file sets nothing; give at least `name`"],
        );
    }
    assert!(!dir.path().join("o").exists());
}

#[test]
fn nonsensical_values_are_refused_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    for (text, needle) in [
        (
            "[classifier]\nchain_depth = 0\n",
            "classifier.chain_depth must be in 1..=1000",
        ),
        (
            "[classifier]\nu_min = 12.0\n",
            "classifier.u_min (12) must not be above classifier.u0 (10)",
        ),
        ("[boat]\nc_v = 0.0\n", "boat.c_v must not be 0"),
        ("[task]\ngoal_radius = nan\n", "task.goal_radius"),
        ("[physics]\ndt = -0.01\n", "physics.dt"),
    ] {
        let exp = write(dir.path(), "bad.toml", &format!("name = \"b\"\n{text}"));
        assert_error(
            &gaitlab(&["experiment", s(&exp), "--out", s(&out)]),
            &[&format!("bad.toml: {needle}")],
        );
    }
    assert!(!out.exists());
}

#[test]
fn rule_sets_with_values_no_run_makes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let rules = learned(dir.path());
    let text = std::fs::read_to_string(&rules).unwrap();
    let mut file: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(
        file["rules"].as_array().unwrap().len() > 1,
        "a definite rule"
    );
    for (edit, needle) in [
        (
            "u",
            "rules[1].u must be a finite utility in [0, 1e9], got 1e308",
        ),
        (
            "-u",
            "rules[1].u must be a finite utility in [0, 1e9], got -1e308",
        ),
        ("w", "rules[1].w is all 0"),
    ] {
        let mut f = file.clone();
        match edit {
            "u" => f["rules"][1]["u"] = 1e308.into(),
            "-u" => f["rules"][1]["u"] = (-1e308).into(),
            _ => f["rules"][1]["w"] = serde_json::json!(vec![0.0; 16]),
        }
        let bad = write(
            dir.path(),
            "bad.json",
            &serde_json::to_string_pretty(&f).unwrap(),
        );
        assert_error(
            &gaitlab(&[
                "trial",
                "--rules",
                s(&bad),
                "--out",
                s(&dir.path().join("t")),
            ]),
            &[&format!("bad.json: {needle}")],
        );
    }
    // Numbers JSON cannot hold: 1e309 does not parse, and is named.
    let bad = write(
        dir.path(),
        "inf.json",
        &text.replacen("\"u\": ", "\"u\": 1e309, \"x\": ", 1),
    );
    assert_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["inf.json: not a valid rule set"],
    );
    file["params"]["classifier"]["chain_depth"] = 0.into();
    let bad = write(dir.path(), "chain.json", &file.to_string());
    assert_error(
        &gaitlab(&["trial", "--rules", s(&bad)]),
        &["chain.json: params: classifier.chain_depth"],
    );
}

#[test]
fn rule_sets_find_their_urdf_from_any_directory_and_refuse_a_changed_one() {
    let root = tempfile::tempdir().unwrap();
    let a = root.path().join("A");
    let b = root.path().join("B");
    std::fs::create_dir_all(a.join("models")).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(a.join("models/robot.urdf"), shipped_urdf()).unwrap();
    write(
        &a,
        "exp.toml",
        "name = \"e\"\nurdf = \"models/robot.urdf\"\n",
    );
    let o = gaitlab_in(
        &a,
        &[
            "learn",
            "--seed",
            "4",
            "--episodes",
            "3",
            "--experiment",
            "exp.toml",
            "--out",
            "runs/r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("runs/r/rules.json")).unwrap())
            .unwrap();
    assert_eq!(
        file["urdf"], "../../models/robot.urdf",
        "relative to the rule set"
    );
    assert_eq!(file["urdf_sha256"].as_str().unwrap().len(), 64);

    let rules = "../A/runs/r/rules.json";
    let o = gaitlab_in(&b, &["trial", "--rules", rules, "--frozen", "--out", "t"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gaitlab_in(
        &b,
        &[
            "vet",
            "--rules",
            rules,
            "--frozen",
            "--stop-at-fall",
            "--out",
            "v",
            "--quiet",
        ],
    );
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    assert!(b.join("v/vetting.json").exists());

    // A changed URDF is named, not silently used.
    std::fs::write(
        a.join("models/robot.urdf"),
        shipped_urdf() + "\n<!-- edited -->\n",
    )
    .unwrap();
    let o = gaitlab_in(&b, &["trial", "--rules", rules, "--out", "t2"]);
    assert_error(
        &o,
        &[
            "rules.json: field `urdf`",
            "robot.urdf has changed since the rule set was learned",
        ],
    );
    let o = gaitlab_in(&b, &["vet", "--rules", rules, "--out", "v2"]);
    assert_error(&o, &["has changed since the rule set was learned"]);

    // An older rule set (no urdf_sha256) names its URDF relative to where learn ran.
    let mut old = file.clone();
    old.as_object_mut().unwrap().remove("urdf_sha256");
    old["urdf"] = "models/robot.urdf".into();
    std::fs::write(
        a.join("old.json"),
        serde_json::to_string_pretty(&old).unwrap(),
    )
    .unwrap();
    let o = gaitlab_in(
        &a,
        &["trial", "--rules", "old.json", "--frozen", "--out", "t3"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_collision_mesh_is_refused_by_stability_calibrate_and_vet() {
    let dir = tempfile::tempdir().unwrap();
    let xml = shipped_urdf().replacen(
        "<collision>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry>\n        <box size=\"0.40 0.16 0.05\"/>",
        "<collision>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry>\n        <mesh filename=\"body.stl\"/>",
        1,
    );
    assert!(xml.contains("body.stl"));
    let urdf = write(dir.path(), "mesh.urdf", &xml);
    let needles = ["mesh.urdf: link `body`: <collision> 0 is a <mesh> (body.stl)"];
    assert_error(&gaitlab(&["stability", "--urdf", s(&urdf)]), &needles);
    assert_error(
        &gaitlab(&[
            "calibrate",
            "--urdf",
            s(&urdf),
            "--out",
            s(&dir.path().join("c/b.toml")),
        ]),
        &needles,
    );
    assert!(!dir.path().join("c").exists());
    let rules = learned(dir.path());
    assert_error(
        &gaitlab(&[
            "vet",
            "--rules",
            s(&rules),
            "--urdf",
            s(&urdf),
            "--out",
            s(&dir.path().join("v")),
        ]),
        &needles,
    );
}

#[test]
fn a_calibration_with_too_few_transitions_writes_nothing_and_such_a_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal/boat-params.toml");
    let o = gaitlab(&[
        "calibrate",
        "--min-margin",
        "10",
        "--bootstrap",
        "0",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert_error(&o, &["fewer than the 8 the fit needs: nothing written"]);
    assert!(!out.exists());

    let o = gaitlab(&[
        "calibrate",
        "--transitions",
        "8",
        "--bootstrap",
        "0",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let cut = text.find("\n[[transition]]").expect("the evidence");
    // The evidence removed: the parameters were fitted from nothing.
    let bare = write(dir.path(), "bare.toml", &text[..cut]);
    let learn_out = dir.path().join("l");
    assert_error(
        &gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--episodes",
            "2",
            "--boat-params",
            s(&bare),
            "--out",
            s(&learn_out),
        ]),
        &["bare.toml: transition: the calibration has 0 transitions without a fall"],
    );
    let rules = learned(dir.path());
    assert_error(
        &gaitlab(&["vet", "--rules", s(&rules), "--boat-params", s(&bare)]),
        &["bare.toml: transition"],
    );
    // p = 0.05, c_v = 0, c_theta = 0 by hand.
    let zero = write(
        dir.path(),
        "zero.toml",
        "[boat]\np = 0.05\nc_v = 0.0\nc_theta = 0.0\n",
    );
    assert_error(
        &gaitlab(&[
            "learn",
            "--seed",
            "1",
            "--episodes",
            "2",
            "--boat-params",
            s(&zero),
            "--out",
            s(&learn_out),
        ]),
        &["zero.toml: boat.c_v must not be 0"],
    );
    assert!(!learn_out.exists());
}

#[test]
fn os_errors_are_printed_once() {
    for args in [
        &["trial", "--rules", "/nonexistent/rules.json"][..],
        &["boat", "--commands", "/nonexistent/gait.txt"],
        &["stability", "--urdf", "/nonexistent/robot.urdf"],
        &["experiment", "/nonexistent/e.toml"],
    ] {
        let o = gaitlab(args);
        assert_error(&o, &["/nonexistent/"]);
        assert_eq!(
            stderr(&o).matches("os error 2").count(),
            1,
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

#[cfg(unix)]
#[test]
fn outputs_have_the_mode_of_an_ordinary_file() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = tempfile::tempdir().unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    let plain = dir.path().join("plain");
    std::fs::File::create(&plain).unwrap();
    let expected = mode(&plain);
    let rules = learned(dir.path());
    let run = rules.parent().unwrap();
    for name in ["rules.json", "history.csv", "learning.svg"] {
        let p = run.join(name);
        assert_eq!(mode(&p), expected, "{name}: {:o}", mode(&p));
    }
}

#[test]
fn a_huge_value_in_a_rule_set_gives_a_short_message() {
    let dir = tempfile::tempdir().unwrap();
    let rules = learned(dir.path());
    let text = std::fs::read_to_string(&rules).unwrap();
    let huge = "x".repeat(5_000_000);
    for (name, edited) in [
        ("schema.json", text.replace("gaitlab.ruleset/1", &huge)),
        (
            "type.json",
            text.replacen("\"seed\": 3", &format!("\"seed\": \"{huge}\""), 1),
        ),
    ] {
        let bad = write(dir.path(), name, &edited);
        let o = gaitlab(&["trial", "--rules", s(&bad)]);
        assert_error(&o, &[name]);
        assert!(
            stderr(&o).len() < 1_000,
            "{name}: {} bytes",
            stderr(&o).len()
        );
    }
}
