//! The transfer methods from the command line (docs/transfer.md): `experiment --seeds`,
//! the controller and the learning methods in experiment files, the measured table from
//! `calibrate`, and their bad values.

mod common;
use common::*;

use std::path::Path;

use gaitlab_lab::calibration::BoatParamsFile;
use gaitlab_lab::ruleset::RuleSetFile;

fn rules(dir: &Path) -> RuleSetFile {
    RuleSetFile::load(&dir.join("rules.json")).unwrap()
}

#[test]
fn seeds_on_the_command_line_replace_the_files_and_give_the_same_runs() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = "episodes = 4\n[vet]\nenabled = false\n";
    let f = write(dir.path(), "tiny.toml", &format!("name = \"t\"\n{tiny}"));
    let listed = write(
        dir.path(),
        "listed.toml",
        &format!("name = \"t\"\nseeds = [5, 7, 8]\n{tiny}"),
    );
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = gaitlab(&[
        "experiment",
        s(&f),
        "--seeds",
        "5,7-8",
        "--out",
        s(&a),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gaitlab(&["experiment", s(&listed), "--out", s(&b), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let seeds: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("seed-"))
        .collect();
    assert_eq!(seeds.len(), 3, "{seeds:?}");
    for f in ["summary.md", "seed-5/rules.json", "seed-8/rules.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    for bad in ["3-1", "x", "1,1", "2-20000", ""] {
        let o = gaitlab(&["experiment", s(&f), "--seeds", bad, "--quiet"]);
        assert!(!o.status.success(), "--seeds {bad:?} accepted");
        let e = stderr(&o);
        assert!(
            e.contains("--seeds") && !e.contains("panicked"),
            "{bad:?}: {e}"
        );
    }
}

#[test]
fn bad_controllers_and_learning_methods_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("[controller]\nexecution = \"phased\"\n", "execution"),
        (
            "[controller]\nstroke_speed = 0.0\n",
            "controller.stroke_speed",
        ),
        (
            "[controller]\nstroke_speed = 1.5\n",
            "controller.stroke_speed",
        ),
        ("learn_on = \"robot\"\n", "learn_on"),
        (
            "[[arm]]\nname = \"x\"\n[arm.controller]\nstroke_speed = -1.0\n",
            "arm[0].controller.stroke_speed",
        ),
        (
            "[[arm]]\nname = \"x\"\nmeasured_table = true\ncalibrate = true\n",
            "arm[0].measured_table",
        ),
        ("[[arm]]\nname = \"x\"\nepisodes = 0\n", "arm[0].episodes"),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let f = write(dir.path(), &format!("c{i}.toml"), text);
        let out = dir.path().join("out");
        let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
        assert_error(&o, &[&format!("c{i}.toml"), field]);
        assert!(!out.exists(), "{text}: nothing written");
    }
    for (flag, value) in [("--execution", "sideways"), ("--stroke-speed", "0")] {
        let o = gaitlab(&["calibrate", flag, value, "--quiet"]);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(flag), "{flag}: {}", stderr(&o));
    }
}

#[test]
fn a_phased_run_records_its_controller_and_fine_tunes_on_physics() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "ft.toml",
        "name = \"ft\"\nseeds = [4]\nepisodes = 6\nfine_tune_episodes = 2\n\
         [task]\nmax_steps = 20\n[boat]\nmin_margin = 0.02\n\
         [controller]\nexecution = \"land-lift-sweep\"\nstroke_speed = 0.8\n[vet]\nenabled = false\n",
    );
    let out = dir.path().join("out");
    let o = gaitlab(&["experiment", s(&f), "--out", s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = rules(&out.join("seed-4"));
    assert_eq!(r.params.controller.execution.name(), "land-lift-sweep");
    assert_eq!(r.params.controller.stroke_speed, 0.8);
    let text = std::fs::read_to_string(out.join("seed-4/rules.json")).unwrap();
    assert!(
        text.contains("\"execution\": \"land-lift-sweep\""),
        "{text:.400}"
    );
    // 6 boat episodes, then 2 on physics: the history has all 8.
    let history = std::fs::read_to_string(out.join("seed-4/history.csv")).unwrap();
    assert_eq!(history.lines().count(), 1 + 8, "{history}");
}

#[test]
fn calibrate_measures_a_table_that_learning_reads() {
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("cal/boat-params.toml");
    let o = gaitlab(&[
        "calibrate",
        "--execution",
        "land-sweep-lift",
        "--transitions",
        "8",
        "--bootstrap",
        "0",
        "--table-moves",
        "30",
        "--out",
        s(&params),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("Measured table"), "{}", stdout(&o));
    let file = BoatParamsFile::load(&params).unwrap();
    let cal = file.calibration.as_ref().unwrap();
    assert_eq!(cal.controller.execution.name(), "land-sweep-lift");
    let fit = cal.table_fit.as_ref().unwrap();
    assert_eq!(fit.held_out, fit.moves / 5);
    assert!(!file.boat.table.is_empty() && file.boat.table.len() == fit.keys);
    let run = dir.path().join("run");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "2",
        "--episodes",
        "3",
        "--boat-params",
        s(&params),
        "--out",
        s(&run),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rules(&run).params.boat.table, file.boat.table);
}

#[test]
fn learning_on_physics_from_scratch_runs_its_episodes_there() {
    let dir = tempfile::tempdir().unwrap();
    let text = "name = \"p\"\nseeds = [3]\nepisodes = 2\nlearn_on = \"physics\"\n\
                [task]\nmax_steps = 15\n[vet]\nenabled = false\n";
    let f = write(dir.path(), "p.toml", text);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let o = gaitlab(&["experiment", s(&f), "--out", s(out), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let history = std::fs::read_to_string(a.join("seed-3/history.csv")).unwrap();
    assert_eq!(history.lines().count(), 1 + 2, "{history}");
    // Poses on physics are not the boat's round centimetres: the steps came from rapier,
    // and they are reproducible.
    let steps = std::fs::read(a.join("seed-3/steps.csv")).unwrap();
    assert_eq!(steps, std::fs::read(b.join("seed-3/steps.csv")).unwrap());
    let boat = write(
        dir.path(),
        "boat.toml",
        &text.replace("learn_on = \"physics\"\n", ""),
    );
    let c = dir.path().join("c");
    assert!(
        gaitlab(&["experiment", s(&boat), "--out", s(&c), "--quiet"])
            .status
            .success()
    );
    assert_ne!(steps, std::fs::read(c.join("seed-3/steps.csv")).unwrap());
}
