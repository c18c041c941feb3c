//! Vetting a learned rule set on the physics model (src/vetting.rs): the report's hashes,
//! verdict and figures, determinism, frozen trials, overrides, and bad input.

mod common;
use common::{learned, vet_with};
use gaitlab_physics::PhysicsSpec;

use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::progress::{Counter, Silent};
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::vetting::{vet, write_vetting, VetReport, VetSettings, SCHEMA};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::Overrides;
use gaitlab_physics::PhysicsParams;
use std::path::Path;

fn settings(trials: usize, mode: Mode) -> VetSettings {
    VetSettings {
        trials,
        mode,
        ..VetSettings::default()
    }
}

#[test]
fn report_hashes_the_exact_inputs_and_states_its_rule() {
    let RuleSetText { file, text } = learned(5, 30, 150);
    let v = vet_with(
        &file,
        &text,
        &Overrides::default(),
        &settings(1, Mode::Learning),
    )
    .unwrap();
    let r = &v.report;
    assert_eq!(r.schema, SCHEMA);
    assert_eq!(r.rules.sha256, sha256_hex(text.as_bytes()));
    assert_eq!(r.urdf.sha256, sha256_hex(OCT1B_URDF.as_bytes()));
    assert_eq!(r.urdf.source, EMBEDDED_URDF_LABEL);
    assert_eq!(r.parameters_sha256, r.parameters.sha256());
    assert_eq!(r.parameters.seed, 5, "defaults to the rule set's seed");
    assert!(r.verdict.rule.contains("max_steps") && r.verdict.rule.contains("fall"));
    // The verdict follows from the trials.
    let t = &r.trials[0];
    assert_eq!(t.passed, t.reached_goal && t.falls == 0);
    assert_eq!(r.verdict.passed, t.passed);
    assert_eq!(r.verdict.reason.is_empty(), r.verdict.passed);
    assert!(t.steps <= 150 && t.steps == v.steps.len());
    assert_eq!(t.steps_to_goal.is_some(), t.reached_goal);
    assert!(t.tipped <= t.falls);
    assert!(t.distance_walked_m >= t.displacement_m - 1e-12);
    assert!(t.simulated_time_s > 0.0);
    // Counted falls are the logged unstable steps.
    let unstable = v.steps.iter().filter(|s| !s.observation.stable).count();
    assert_eq!(unstable, t.falls);
    let c = &t.contacts;
    assert_eq!(c.stable_steps, t.steps - t.falls);
    assert!((0.0..=1.0).contains(&c.agreement) && c.mean_feet_in_contact <= 8.0);
    // The JSON reads back as the same report; another schema is refused by name.
    let json = r.to_json();
    assert_eq!(
        &VetReport::from_json(&json, Path::new("v.json")).unwrap(),
        r
    );
    let other = json.replace(SCHEMA, "gaitlab.vetting/99");
    let e = VetReport::from_json(&other, Path::new("v.json")).unwrap_err();
    assert!(
        e.contains("v.json") && e.contains("gaitlab.vetting/99"),
        "{e}"
    );
}

#[test]
fn same_inputs_give_a_byte_identical_report_and_step_log() {
    let RuleSetText { file, text } = learned(2, 20, 60);
    let s = settings(2, Mode::Learning);
    let a = vet_with(&file, &text, &Overrides::default(), &s).unwrap();
    let b = vet_with(&file, &text, &Overrides::default(), &s).unwrap();
    assert_eq!(a.report.to_json(), b.report.to_json());
    assert_eq!(a.steps, b.steps);
    let (da, db) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_vetting(da.path(), &a, &file.params.task).unwrap();
    write_vetting(db.path(), &b, &file.params.task).unwrap();
    for f in [
        "vetting.json",
        "steps.csv",
        "leg_angles.svg",
        "gait.svg",
        "trajectory.svg",
    ] {
        let (x, y) = (
            std::fs::read(da.path().join(f)).unwrap(),
            std::fs::read(db.path().join(f)).unwrap(),
        );
        assert!(!x.is_empty() && x == y, "{f} differs");
    }
    // Two trials: stream 0 and 1 of the seed, so they differ.
    assert_eq!(a.report.trials.len(), 2);
    assert_eq!(
        (a.report.trials[0].stream, a.report.trials[1].stream),
        (0, 1)
    );
    let log = std::fs::read_to_string(da.path().join("steps.csv")).unwrap();
    let header = log.lines().next().unwrap();
    assert!(header.starts_with("trial,step,command,winner,x,y,theta"));
    assert!(header.ends_with("R4_alpha_deg"));
    assert_eq!(log.lines().count(), 1 + a.steps.len());
}

#[test]
fn frozen_trials_leave_the_rule_set_alone() {
    let RuleSetText { file, text } = learned(3, 20, 60);
    let v = vet_with(
        &file,
        &text,
        &Overrides::default(),
        &settings(1, Mode::Frozen),
    )
    .unwrap();
    assert_eq!(v.report.trials[0].rules_at_end, file.rules.len());
    assert!(v.steps.iter().all(|s| s.record.payoff == 0.0));
    assert_eq!(v.report.parameters.mode, Mode::Frozen);
}

#[test]
fn overrides_are_recorded_and_change_the_parameter_hash() {
    let RuleSetText { file, text } = learned(4, 10, 20);
    let s = settings(1, Mode::Frozen);
    let nominal = vet_with(&file, &text, &Overrides::default(), &s).unwrap();
    let o = Overrides::parse(&["friction=0.3", "kp=500"]).unwrap();
    let tweaked = vet_with(&file, &text, &o, &s).unwrap();
    let p = &tweaked.report.parameters;
    assert_eq!(p.overrides, o);
    assert_eq!(
        p.physics.ground_friction, 0.3,
        "in effect, not just recorded"
    );
    assert_eq!(p.physics.motor_stiffness, 500.0);
    assert_ne!(
        tweaked.report.parameters_sha256,
        nominal.report.parameters_sha256
    );
    assert_eq!(tweaked.report.rules.sha256, nominal.report.rules.sha256);
}

#[test]
fn bad_settings_and_bad_models_are_errors() {
    let RuleSetText { file, text } = learned(1, 2, 5);
    let e = vet_with(
        &file,
        &text,
        &Overrides::default(),
        &settings(0, Mode::Frozen),
    )
    .expect_err("zero trials refused");
    assert!(e.to_string().contains("vet.trials"), "{e}");
    let physics = PhysicsParams {
        dt: 0.0,
        ..PhysicsParams::default()
    };
    let none = Overrides::default();
    let target = PhysicsSpec::embedded(&none, &physics);
    let e = vet(
        &file,
        text.as_bytes(),
        "r.json",
        &target,
        &VetSettings::default(),
        &Silent,
    )
    .expect_err("bad physics refused");
    assert!(e.to_string().contains("physics.dt"), "{e}");
    let broken = OCT1B_URDF.replace("<joint name=\"L2_alpha\"", "<joint name=\"L2_knee\"");
    let target = PhysicsSpec {
        urdf_xml: &broken,
        urdf_label: "broken.urdf",
        overrides: &none,
        physics: &PhysicsParams::default(),
    };
    let e = vet(
        &file,
        text.as_bytes(),
        "r.json",
        &target,
        &VetSettings::default(),
        &Silent,
    )
    .expect_err("a leg without its alpha joint refused");
    let m = e.to_string();
    assert!(m.contains("broken.urdf") && m.contains("L2"), "{m}");
}

#[test]
fn stopping_at_the_first_fall_keeps_the_verdict_and_ends_the_trial_there() {
    // The first of the paper's seeds whose rule set falls on physics, frozen (its trial is
    // cheap to run in full).
    let (file, text, full) = (1..=10)
        .map(|seed| {
            let RuleSetText { file, text } = learned(seed, 90, 500);
            let full = vet_with(
                &file,
                &text,
                &Overrides::default(),
                &settings(1, Mode::Frozen),
            )
            .unwrap();
            (file, text, full)
        })
        .find(|(_, _, v)| v.steps.iter().any(|s| !s.observation.stable))
        .expect("a paper rule set falls on physics");
    let stop = VetSettings {
        stop_at_fall: true,
        ..settings(1, Mode::Frozen)
    };
    let cut = vet_with(&file, &text, &Overrides::default(), &stop).unwrap();
    let first_fall = full
        .steps
        .iter()
        .position(|s| !s.observation.stable)
        .expect("it falls")
        + 1;
    assert!(!full.report.verdict.passed);
    assert_eq!(cut.report.verdict.passed, full.report.verdict.passed);
    let t = &cut.report.trials[0];
    assert_eq!((t.steps, t.falls), (first_fall, 1));
    assert_eq!(cut.steps.len(), first_fall);
    assert!(cut.report.parameters.stop_at_fall);
    assert_ne!(cut.report.parameters_sha256, full.report.parameters_sha256);
}

#[test]
fn every_trial_ticks_max_steps_commands_even_when_it_stops_early() {
    let RuleSetText { file, text } = learned(2, 20, 60);
    let physics = PhysicsParams::default();
    let overrides = Overrides::default();
    let target = PhysicsSpec::embedded(&overrides, &physics);
    let s = VetSettings {
        stop_at_fall: true,
        ..settings(3, Mode::Learning)
    };
    let ticks = Counter::default();
    let v = vet(&file, text.as_bytes(), "rules.json", &target, &s, &ticks).unwrap();
    // The progress budget is trials × max_steps; it is met exactly.
    assert_eq!(ticks.ticks(), 3 * 60);
    // And the test means something: a trial ended before its 60 commands.
    let run: usize = v.report.trials.iter().map(|t| t.steps).sum();
    assert!(run < 3 * 60, "no trial stopped early: {run} commands");
}

#[test]
fn the_trajectory_plot_marks_every_fall() {
    let RuleSetText { file, text } = learned(2, 20, 60);
    let v = vet_with(
        &file,
        &text,
        &Overrides::default(),
        &settings(2, Mode::Learning),
    )
    .unwrap();
    let falls: usize = v.report.trials.iter().map(|t| t.falls).sum();
    assert!(falls > 0, "the test needs a trial that falls");
    let dir = tempfile::tempdir().unwrap();
    write_vetting(dir.path(), &v, &file.params.task).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("trajectory.svg")).unwrap();
    assert!(svg.contains(">\nfall\n</text>"), "no legend entry \"fall\"");
    // Each cross is two red strokes; one cross more is the legend's.
    let red = svg
        .split("<polyline ")
        .filter(|e| e.contains("stroke=\"#C80000\"") && e.contains("stroke-width=\"2\""))
        .count();
    assert_eq!(red, 2 * (falls + 1));
}
