//! The replay traces of a vetting (src/vetting/trace.rs, docs/replay.md): written only
//! when asked for and without changing any other output, with the documented schema
//! fields, the same bytes for the same trial, and the page beside them; `read_traces`
//! finds them from a directory, a vetting.json or a trace file, and names what is
//! missing.

mod common;
use common::{learned, vet_with};

use gaitlab_core::oct1b::OCT1B_URDF;
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::ruleset::{RuleSetFile, RuleSetText};
use gaitlab_lab::vetting::{read_traces, write_replay};
use gaitlab_lab::vetting::{write_vetting, VetSettings, Vetting, TRACE_SCHEMA};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::{Overrides, PhysicsParams};
use serde_json::Value;

fn vetted(file: &RuleSetFile, text: &str, replay: bool) -> Vetting {
    let settings = VetSettings {
        trials: 2,
        mode: Mode::Frozen,
        replay,
        replay_frame_every: 25,
        ..VetSettings::default()
    };
    vet_with(file, text, &Overrides::default(), &settings).unwrap()
}

fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn traces_are_written_only_with_replay_and_change_no_other_file() {
    let RuleSetText { file, text } = learned(4, 20, 30);
    let task = &file.params.task;
    let (plain_dir, replay_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let plain = vetted(&file, &text, false);
    assert!(plain.traces.is_empty());
    write_vetting(plain_dir.path(), &plain, task).unwrap();
    let with = vetted(&file, &text, true);
    write_vetting(replay_dir.path(), &with, task).unwrap();
    let (a, b) = (listing(plain_dir.path()), listing(replay_dir.path()));
    for extra in ["replay.html", "trace-1.json", "trace-2.json"] {
        assert!(!a.contains(&extra.to_string()), "{a:?}");
        assert!(b.contains(&extra.to_string()), "{b:?}");
    }
    // Every other file has the same bytes: recording frames changes nothing simulated.
    for name in &a {
        let x = std::fs::read(plain_dir.path().join(name)).unwrap();
        let y = std::fs::read(replay_dir.path().join(name)).unwrap();
        assert!(x == y, "{name} differs with --replay");
    }
    let page = std::fs::read_to_string(replay_dir.path().join("replay.html")).unwrap();
    assert_eq!(page.matches("class=\"gaitlab-trace\"").count(), 2);
}

#[test]
fn a_trace_has_the_documented_fields_and_the_same_bytes_every_run() {
    let RuleSetText { file, text } = learned(4, 20, 30);
    let task = &file.params.task;
    let v = vetted(&file, &text, true);
    let json = gaitlab_lab::vetting::trace_json(&v, &v.traces[0], task);
    let again = vetted(&file, &text, true);
    assert_eq!(
        json,
        gaitlab_lab::vetting::trace_json(&again, &again.traces[0], task),
        "the same trial gives the same trace bytes"
    );
    let t: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(t["schema"], TRACE_SCHEMA);
    assert_eq!(t["trial"], 1);
    assert_eq!(t["seed"], 4);
    assert_eq!(t["mode"], "frozen");
    assert_eq!(t["rules"]["sha256"], sha256_hex(text.as_bytes()));
    assert_eq!(t["urdf"]["sha256"], sha256_hex(OCT1B_URDF.as_bytes()));
    assert_eq!(t["parameters_sha256"], v.report.parameters_sha256.as_str());
    assert_eq!(t["dt"], PhysicsParams::default().dt);
    assert_eq!(t["frame_every"], 25);
    assert_eq!(t["legs"].as_array().unwrap().len(), 8);
    assert_eq!(t["feet"].as_array().unwrap().len(), 8);
    assert_eq!(t["light"][0], task.light_x);
    assert_eq!(t["goal"]["radius"], task.goal_radius);
    assert_eq!(t["start"].as_array().unwrap().len(), 3);
    let links = t["links"].as_array().unwrap();
    assert_eq!(links.len(), 17);
    assert_eq!(links[0]["name"], "body");
    let kinds: Vec<&str> = links
        .iter()
        .flat_map(|l| l["shapes"].as_array().unwrap())
        .map(|s| s["type"].as_str().unwrap())
        .collect();
    for k in ["box", "cylinder", "sphere"] {
        assert!(kinds.contains(&k), "{kinds:?}");
    }
    let shape = &links[0]["shapes"][0];
    assert_eq!(shape["size"].as_array().unwrap().len(), 3);
    assert_eq!(shape["origin"].as_array().unwrap().len(), 7);
    // One command record per command of trial 1; its falls are the report's.
    let report = &v.report.trials[0];
    let commands = t["commands"].as_array().unwrap();
    assert_eq!(commands.len(), report.steps);
    assert_eq!(commands[0]["index"], 0);
    assert_eq!(commands[0]["step"], 1);
    assert_eq!(commands[0]["command"].as_str().unwrap().len(), 8);
    let falls = commands.iter().filter(|c| c["stable"] == false).count();
    assert_eq!(falls, report.falls);
    // Frames: the settling (cmd null), then every command in order; fixed decimals.
    let frames = t["frames"].as_array().unwrap();
    assert!(frames[0]["cmd"].is_null());
    let mut last_cmd = -1i64;
    let mut last_t = -1.0;
    for f in frames {
        assert_eq!(f["links"].as_array().unwrap().len(), 17);
        let c = f["contacts"].as_str().unwrap();
        assert!(
            c.len() == 8 && c.chars().all(|d| d == '0' || d == '1'),
            "{c}"
        );
        assert_eq!(f["com"].as_array().unwrap().len(), 2);
        assert!(f["support"].as_array().unwrap().len() <= 8);
        let cmd = f["cmd"].as_i64().unwrap_or(-1);
        assert!(cmd >= last_cmd && cmd < commands.len() as i64);
        last_cmd = cmd;
        let time = f["t"].as_f64().unwrap();
        assert!(time >= last_t);
        last_t = time;
        for p in f["links"].as_array().unwrap() {
            for x in p.as_array().unwrap() {
                let x = x.as_f64().unwrap();
                assert_eq!((x * 1e4).round() / 1e4, x, "4 decimals");
            }
        }
    }
    assert_eq!(
        last_cmd,
        commands.len() as i64 - 1,
        "the last command has frames"
    );
    assert!(
        !json.contains("-0.0,") && !json.contains("NaN") && !json.contains("null,\"links\":[[null")
    );
}

#[test]
fn read_traces_finds_them_from_a_directory_a_report_or_a_trace_and_names_what_is_missing() {
    let RuleSetText { file, text } = learned(4, 20, 30);
    let dir = tempfile::tempdir().unwrap();
    let v = vetted(&file, &text, true);
    write_vetting(dir.path(), &v, &file.params.task).unwrap();
    let (texts, from) = read_traces(dir.path()).unwrap();
    assert_eq!(from, dir.path());
    let labels: Vec<&str> = texts.iter().map(|t| t.0.as_str()).collect();
    assert_eq!(labels, ["trial 1", "trial 2"]);
    let (texts, _) = read_traces(&dir.path().join("vetting.json")).unwrap();
    assert_eq!(texts.len(), 2);
    let (texts, _) = read_traces(&dir.path().join("trace-2.json")).unwrap();
    assert_eq!(texts.len(), 1);
    assert_eq!(texts[0].0, "trial 2");
    let out = dir.path().join("sub.html");
    let done = write_replay(dir.path(), Some(&out)).unwrap();
    assert_eq!((done.page, done.traces), (out.clone(), 2));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .starts_with("<!DOCTYPE html>"));

    let empty = tempfile::tempdir().unwrap();
    let e = read_traces(empty.path()).unwrap_err().to_string();
    assert!(
        e.contains("no trace-N.json") && e.contains("--replay"),
        "{e}"
    );
    let e = read_traces(&empty.path().join("nothing"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no such file or directory"), "{e}");
    // A trace-N.json that is no trace is refused by name.
    std::fs::write(empty.path().join("trace-1.json"), "{\"schema\":\"x\"}").unwrap();
    let e = write_replay(empty.path(), None).unwrap_err().to_string();
    assert!(e.contains("trial 1: not a trace"), "{e}");
}
