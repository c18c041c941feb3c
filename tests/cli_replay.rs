//! `gaitlab vet --replay` and `gaitlab replay` (docs/replay.md): the traces and the page
//! beside the report, the page written again from a directory or a report, and bad
//! input refused with one line naming the flag or the file.

mod common;
use common::*;

/// A quick rule set (seed 4, 20 episodes of at most 30 commands) and its directory.
fn rule_set(dir: &std::path::Path) -> std::path::PathBuf {
    let exp = write(dir, "e.toml", "name = \"r\"\n[task]\nmax_steps = 30\n");
    let learn = dir.join("learn");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "4",
        "--episodes",
        "20",
        "--experiment",
        s(&exp),
        "--out",
        s(&learn),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    learn.join("rules.json")
}

#[test]
fn vet_replay_writes_a_trace_per_trial_and_the_page_and_replay_writes_it_again() {
    let dir = tempfile::tempdir().unwrap();
    let rules = rule_set(dir.path());
    let vet = dir.path().join("vet");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&rules),
        "--frozen",
        "--trials",
        "2",
        "--replay",
        "--frame-every",
        "50",
        "--out",
        s(&vet),
        "--quiet",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    assert!(stdout(&o).contains("3D replay in"), "{}", stdout(&o));
    for f in [
        "trace-1.json",
        "trace-2.json",
        "replay.html",
        "vetting.json",
    ] {
        assert!(vet.join(f).is_file(), "{f} missing");
    }
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(vet.join("trace-1.json")).unwrap()).unwrap();
    assert_eq!(trace["schema"], "gaitlab.trace/1");
    assert_eq!(trace["frame_every"], 50);
    let page = std::fs::read(vet.join("replay.html")).unwrap();

    // The same page again, from the directory and from the report.
    let out = dir.path().join("again.html");
    let o = gaitlab(&["replay", s(&vet), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("3D replay of 2 trials"),
        "{}",
        stdout(&o)
    );
    assert_eq!(std::fs::read(&out).unwrap(), page);
    std::fs::remove_file(vet.join("replay.html")).unwrap();
    let o = gaitlab(&["replay", s(&vet.join("vetting.json"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(vet.join("replay.html")).unwrap(), page);

    // Without --replay: no trace, no page.
    let plain = dir.path().join("plain");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&rules),
        "--frozen",
        "--out",
        s(&plain),
        "--quiet",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    assert!(!plain.join("trace-1.json").exists() && !plain.join("replay.html").exists());
    let o = gaitlab(&["replay", s(&plain)]);
    assert_error(&o, &["no trace-N.json", "--replay"]);
}

#[test]
fn bad_replay_input_is_refused_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let rules = rule_set(dir.path());
    for (n, needle) in [
        ("0", "--frame-every must be at least 1"),
        ("10001", "--frame-every is 10001, above the limit of 10000"),
    ] {
        let o = gaitlab(&[
            "vet",
            "--rules",
            s(&rules),
            "--replay",
            "--frame-every",
            n,
            "--out",
            s(&dir.path().join("v")),
            "--quiet",
        ]);
        assert_error(&o, &[needle]);
    }
    // --frame-every means nothing without --replay.
    let o = gaitlab(&["vet", "--rules", s(&rules), "--frame-every", "5", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o)); // clap's usage error
    assert!(stderr(&o).contains("--replay"), "{}", stderr(&o));
    let o = gaitlab(&["replay", s(&dir.path().join("missing"))]);
    assert_error(&o, &["missing", "no such file or directory"]);
    let bad = dir.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    write(&bad, "trace-1.json", "{\"schema\":\"gaitlab.vetting/2\"}");
    let o = gaitlab(&["replay", s(&bad)]);
    assert_error(&o, &["trial 1: not a trace", "gaitlab.trace/1"]);
}

#[test]
fn an_experiment_with_vet_replay_records_every_seed_s_vetting() {
    let dir = tempfile::tempdir().unwrap();
    let exp = write(
        dir.path(),
        "e.toml",
        "name = \"r\"\nseeds = [4, 5]\nepisodes = 10\n[task]\nmax_steps = 20\n\
         [vet]\nmode = \"frozen\"\nreplay = true\nreplay_frame_every = 40\n",
    );
    let out = dir.path().join("out");
    let o = gaitlab(&["experiment", s(&exp), "--out", s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for seed in [4, 5] {
        let vet = out.join(format!("seed-{seed}/vet"));
        assert!(vet.join("trace-1.json").is_file(), "seed {seed}: no trace");
        assert!(vet.join("replay.html").is_file(), "seed {seed}: no page");
        let t: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(vet.join("trace-1.json")).unwrap())
                .unwrap();
        assert_eq!(
            (t["seed"].as_u64(), t["frame_every"].as_u64()),
            (Some(seed), Some(40))
        );
    }
}
