//! Grounding rounds from an experiment file, the corrections file they write, and
//! `vet --corrections` (docs/transfer.md, "Grounding"), with every bad input refused by
//! name and nothing written.

mod common;

use common::{assert_error, gaitlab, s, write};

/// One seed, a few episodes and one grounding round of two episodes, not vetted.
const TINY: &str = r#"
name = "tiny"
seeds = [3]
episodes = 6
[task]
max_steps = 60
[vet]
enabled = false
[grounding]
rounds = 1
episodes = 2
"#;

#[test]
fn a_grounded_run_writes_its_corrections_and_vet_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let exp = write(dir.path(), "tiny.toml", TINY);
    let out = dir.path().join("out");
    let o = gaitlab(&["experiment", s(&exp), "--out", s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let seed = out.join("seed-3");
    let text = std::fs::read_to_string(seed.join("corrections.json")).unwrap();
    let c: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(c["schema"], "gaitlab.corrections/1");
    assert_eq!(c["seed"], 3);
    assert_eq!(c["rounds"].as_array().unwrap().len(), 1);
    let n = c["corrections"].as_array().unwrap().len();
    assert!(n > 0);
    assert!(c["corrections"][0]["source"]
        .as_str()
        .unwrap()
        .contains("round 1 of seed 3"));
    // The rule set learned on the corrected boat, and records it.
    let rules: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(seed.join("rules.json")).unwrap()).unwrap();
    assert_eq!(
        rules["params"]["boat"]["corrections"]
            .as_array()
            .unwrap()
            .len(),
        n
    );
    assert_eq!(rules["episodes"], 8);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("1 grounding rounds of 2 episodes"),
        "{summary}"
    );

    // vet --corrections: the boat prediction uses them.
    let vet = dir.path().join("vet");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&seed.join("rules.json")),
        "--corrections",
        s(&seed.join("corrections.json")),
        "--stop-at-fall",
        "--out",
        s(&vet),
        "--quiet",
    ]);
    // 0: passed, 2: a failed verdict; never an error.
    assert!(
        matches!(o.status.code(), Some(0 | 2)),
        "{}",
        common::stderr(&o)
    );
    assert!(
        !common::stderr(&o).contains("error"),
        "{}",
        common::stderr(&o)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(vet.join("vetting.json")).unwrap()).unwrap();
    let bp = &report["boat_prediction"];
    assert_eq!(bp["corrections"], n);
    assert!(bp["source"].as_str().unwrap().contains("corrections"));

    // Another URDF, another controller, a missing and an unreadable file: refused by
    // name, nothing written.
    let rules = seed.join("rules.json");
    let other_urdf = text.replacen("\"sha256\": \"", "\"sha256\": \"0", 1);
    let other_controller = text.replacen("\"simultaneous\"", "\"land-lift-sweep\"", 1);
    assert_ne!(other_controller, text);
    for (name, content, needles) in [
        (
            "urdf.json",
            Some(other_urdf),
            vec!["urdf.json", "urdf: measured on"],
        ),
        (
            "controller.json",
            Some(other_controller),
            vec!["controller.json", "controller: measured under"],
        ),
        ("missing.json", None, vec!["missing.json"]),
        (
            "bad.json",
            Some("{not json".to_string()),
            vec!["bad.json", "not a corrections file"],
        ),
        (
            "schema.json",
            Some(text.replace("gaitlab.corrections/1", "gaitlab.corrections/9")),
            vec!["schema.json", "not supported"],
        ),
    ] {
        let path = dir.path().join(name);
        if let Some(c) = content {
            std::fs::write(&path, c).unwrap();
        }
        let never = dir.path().join(format!("never-{name}"));
        let o = gaitlab(&[
            "vet",
            "--rules",
            s(&rules),
            "--corrections",
            s(&path),
            "--out",
            s(&never),
            "--quiet",
        ]);
        assert_error(&o, &needles);
        assert!(!never.exists(), "{name}: something was written");
    }
}

#[test]
fn grounding_settings_out_of_range_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, needle) in [
        ("rounds = 51\n", "grounding.rounds must be in 0..=50"),
        (
            "rounds = 2\nepisodes = 0\n",
            "grounding.episodes must be at least 1",
        ),
        ("unmeasured_forward = 1.5\n", "grounding.unmeasured_forward"),
        ("spread = -1\n", "grounding.spread"),
        ("walk = \"sideways\"\n", "walk"),
        ("round = 2\n", "round"),
    ] {
        let text = format!("name = \"bad\"\nseeds = [1]\n[grounding]\n{extra}");
        let exp = write(dir.path(), "bad.toml", &text);
        let out = dir.path().join("out");
        let o = gaitlab(&["experiment", s(&exp), "--out", s(&out), "--quiet"]);
        assert_error(&o, &["bad.toml", needle]);
        assert!(!out.exists(), "{extra}: something was written");
    }
    // In an arm too.
    let text = "name = \"bad\"\nseeds = [1]\n[[arm]]\nname = \"a\"\n[arm.grounding]\nrounds = 99\n";
    let exp = write(dir.path(), "arm.toml", text);
    let o = gaitlab(&[
        "experiment",
        s(&exp),
        "--out",
        s(&dir.path().join("o")),
        "--quiet",
    ]);
    assert_error(&o, &["arm.toml", "arm[0].grounding.rounds"]);
}
