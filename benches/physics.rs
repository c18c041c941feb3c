//! The rapier3d model of OCT1-b, and vetting on it. Run with `cargo bench --bench physics`
//! (release; a few minutes). Each benchmark's figures that criterion does not show are
//! printed once to stderr, from runs outside the measured loops.
//!
//! - `physics/raw_steps_100`: 100 raw physics steps (`PhysicsModel::step_raw`), robot
//!   standing, motors holding. Printed: physics steps per second and the real-time factor
//!   (simulated seconds per wall second, dt = `params().dt`), from one separate
//!   `Instant`-timed run of 2000 steps.
//! - `physics/gait_10_commands`: one 10-command sequence of a tetrapod gait from a
//!   settled reset. Printed: the physics steps and simulated time it covers.
//! - `vet/trial_500_commands`, `vet/trial_500_commands_frozen`: `vetting::vet` of one
//!   learned rule set, 1 trial, learning on resp. frozen, on the embedded URDF with the
//!   physics parameters and overrides of `experiments/paper.toml` (the defaults). The
//!   rule set (learned on the boat in setup, 90 episodes with the parameters of
//!   `experiments/paper.toml`) is the first of seeds 1..=10 whose trial does not reach
//!   the goal in either mode, so both trials run the full 500 commands (asserted; seed 1
//!   with the current code). Printed: seed, simulated time and falls of each trial.
//! - Side by side with MuJoCo (docs/physics.md, "Performance"): the learning trial's
//!   simulated seconds per wall second on one core, and, when `GAITLAB_PYTHON` names a
//!   python with MuJoCo (`tests/mujoco/requirements.txt`), MuJoCo's raw step on the
//!   robot `export-mjcf` writes, at 250 µs (where its Example 1 comes within 1 % of its
//!   converged stride), timed in the same run by `tests/mujoco/speed.py`. Printed: both
//!   real-time factors and their ratio.
//! - `vet/all_10_rule_sets`: the vetting part of `gaitlab experiment
//!   experiments/paper.toml`: the 10 rule sets of seeds 1..=10 (learned in setup) vetted
//!   in parallel (rayon, as the lab does), default vet settings, no file output. Printed: how
//!   many passed, and the wall time of one run outside the measured loop.

use gaitlab_physics::PhysicsSpec;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, SamplingMode, Throughput};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::progress::Silent;
use gaitlab_core::robot::RobotSpec;
use gaitlab_experiment::{learn_all, ExperimentFile};
use gaitlab_lab::learning::LearningRun;
use gaitlab_lab::ruleset::{RuleSetFile, RuleSetText};
use gaitlab_lab::vetting::{vet, VetSettings, Vetting};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::{PhysicsModel, PhysicsParams};

/// Raw steps per iteration of the step benchmark.
const STEPS: usize = 100;

/// Raw steps of the one-off timing behind the printed steps/s and real-time factor.
const RATE_STEPS: usize = 2000;

/// A tetrapod gait: legs {L1, L3, R2, R4} and {L2, L4, R1, R3} alternate; each set pushes
/// back on the ground while the other swings forward in the air (~2.5 cm per command).
const GAIT: [&str; 6] = [
    "13133131", "24244242", "21211212", "31311313", "42422424", "12122121",
];

fn model() -> PhysicsModel {
    PhysicsModel::new(
        &RobotSpec::oct1b(),
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        PhysicsParams::default(),
    )
    .expect("the embedded URDF loads")
}

fn physics(c: &mut Criterion) {
    let gait: Vec<Command> = GAIT.iter().map(|s| s.parse().unwrap()).collect();
    let start = gait[gait.len() - 1];

    let mut group = c.benchmark_group("physics");
    let mut m = model();
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("raw_steps_100", |b| b.iter(|| m.step_raw(black_box(STEPS))));

    group.throughput(Throughput::Elements(10));
    group.bench_function("gait_10_commands", |b| {
        b.iter_batched_ref(
            || {
                let mut m = model();
                m.reset(&start, Pose::default()).unwrap();
                m
            },
            |m| {
                let mut rng = ChaCha8Rng::seed_from_u64(0);
                for cmd in gait.iter().cycle().take(10) {
                    black_box(m.execute(cmd, &mut rng).unwrap());
                }
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();

    // Steps per second and real-time factor of raw steps (timed once, not by criterion).
    let mut m = model();
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    let dt = m.params().dt;
    let t = Instant::now();
    m.step_raw(black_box(RATE_STEPS));
    let wall = t.elapsed().as_secs_f64();
    let rate = RATE_STEPS as f64 / wall;
    eprintln!(
        "raw_steps: {RATE_STEPS} steps in {wall:.3} s wall = {rate:.0} steps/s, \
         real-time factor {:.1} (dt {dt} s)",
        rate * dt
    );

    // What the gait timings cover, in simulated terms (printed once, not measured).
    let mut m = model();
    m.reset(&start, Pose::default()).unwrap();
    let s0 = m.steps_taken();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut last = None;
    for cmd in gait.iter().cycle().take(10) {
        last = m.execute(cmd, &mut rng).unwrap().pose;
    }
    let steps = m.steps_taken() - s0;
    eprintln!(
        "gait_10_commands: {steps} steps = {:.2} s simulated (dt {} s), body at {last:?}",
        steps as f64 * m.params().dt,
        m.params().dt
    );
}

/// A learned rule set as `gaitlab experiment` writes it: the file and its JSON text.
fn rule_set(run: &LearningRun) -> RuleSetText {
    RuleSetText::encode(RuleSetFile::from_run(run, EMBEDDED_URDF_LABEL))
        .expect("the rule set encodes")
}

fn vet_one(rules: &RuleSetText, target: &PhysicsSpec, s: &VetSettings) -> Vetting {
    vet(
        &rules.file,
        rules.text.as_bytes(),
        &format!("seed-{}/rules.json", rules.file.seed),
        target,
        s,
        &Silent,
    )
    .expect("vetting runs")
}

fn vetting(c: &mut Criterion) {
    // The crate root is the cwd of `cargo bench`; anchor it anyway.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/paper.toml");
    let exp = ExperimentFile::load(&path).expect("experiments/paper.toml loads");
    assert_eq!(exp.episodes, 90);
    assert_eq!(exp.seeds, (1..=10).collect::<Vec<u64>>());
    assert!(exp.urdf.is_none(), "the embedded URDF");
    let robot = RobotSpec::oct1b();
    let target = PhysicsSpec::embedded(&exp.set, &exp.physics);
    let rule_sets: Vec<RuleSetText> = learn_all(&exp, &robot, &target, &Silent)
        .expect("learns")
        .iter()
        .map(rule_set)
        .collect();
    let max_steps = exp.task.max_steps;
    assert_eq!(max_steps, 500);
    let learning = VetSettings {
        mode: Mode::Learning,
        ..VetSettings::default()
    };
    let frozen = VetSettings {
        mode: Mode::Frozen,
        ..VetSettings::default()
    };

    // The first rule set whose trial runs the full 500 commands in both modes, with the
    // wall time of that one run of each (printed, outside the measured loops).
    let timed = |rs: &RuleSetText, s: &VetSettings| {
        let t = Instant::now();
        let trial = vet_one(rs, &target, s).report.trials.remove(0);
        (trial, t.elapsed().as_secs_f64())
    };
    let (chosen, reports) = rule_sets
        .iter()
        .find_map(|rs| {
            let a = timed(rs, &learning);
            if a.0.steps != max_steps {
                return None;
            }
            let b = timed(rs, &frozen);
            (b.0.steps == max_steps).then_some((rs, [a, b]))
        })
        .expect("a rule set of seeds 1..=10 that runs 500 commands on physics");
    for (name, (t, wall)) in ["trial_500_commands", "trial_500_commands_frozen"]
        .iter()
        .zip(&reports)
    {
        assert!(!t.reached_goal && t.steps == max_steps);
        eprintln!(
            "{name}: seed {}, {} commands, {:.2} s simulated, {} falls ({} tipped); \
             one run {wall:.2} s wall",
            chosen.file.seed, t.steps, t.simulated_time_s, t.falls, t.tipped
        );
    }

    side_by_side_with_mujoco(&reports[0]);

    let mut group = c.benchmark_group("vet");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.throughput(Throughput::Elements(max_steps as u64));
    group.bench_function("trial_500_commands", |b| {
        b.iter(|| black_box(vet_one(chosen, &target, &learning)))
    });
    group.bench_function("trial_500_commands_frozen", |b| {
        b.iter(|| black_box(vet_one(chosen, &target, &frozen)))
    });

    let settings = VetSettings::default();
    let vet_all = || {
        rule_sets
            .par_iter()
            .map(|rs| vet_one(rs, &target, &settings))
            .collect::<Vec<_>>()
    };
    // One timed run outside criterion: at the converged step a sample takes minutes, so
    // `cargo bench --bench physics -- 'physics/|trial_500'` skips the measured loop and
    // this line still gives the figure (docs/physics.md, "Performance").
    let t = Instant::now();
    let passed = vet_all().iter().filter(|v| v.report.verdict.passed).count();
    eprintln!(
        "all_10_rule_sets: {passed} of {} passed; one run {:.2} s wall",
        rule_sets.len(),
        t.elapsed().as_secs_f64()
    );
    group.throughput(Throughput::Elements(rule_sets.len() as u64));
    group.bench_function("all_10_rule_sets", |b| b.iter(|| black_box(vet_all())));
    group.finish();
}

/// MuJoCo's step at which its Example 1 stride comes within 1 % of its converged one
/// (docs/physics.md, "A second engine: MuJoCo").
const MUJOCO_STEP: f64 = 250e-6;

/// Print the vetting trial's real-time factor on one core beside MuJoCo's raw step on
/// the exported robot, timed now (when `GAITLAB_PYTHON` has MuJoCo).
fn side_by_side_with_mujoco((trial, wall): &(gaitlab_lab::vetting::TrialReport, f64)) {
    let ours = trial.simulated_time_s / wall;
    eprintln!(
        "vetting, one core: {:.1} s simulated in {wall:.2} s wall = {ours:.2} x real time \
         ({:.0} ms per simulated second)",
        trial.simulated_time_s,
        1e3 / ours
    );
    let Some(python) = std::env::var_os("GAITLAB_PYTHON") else {
        eprintln!("MuJoCo: GAITLAB_PYTHON is not set, no side-by-side figure");
        return;
    };
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mjcf = dir.path().join("oct1b.xml");
    let xml = gaitlab_physics::mjcf::to_mjcf(
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        &gaitlab_physics::Overrides::default(),
        PhysicsParams::default(),
    )
    .expect("the embedded robot exports");
    std::fs::write(&mjcf, xml).expect("the MJCF is written");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mujoco/speed.py");
    let o = std::process::Command::new(python)
        .arg(&script)
        .arg(&mjcf)
        .arg("20")
        .arg(MUJOCO_STEP.to_string())
        .output()
        .expect("the python runs");
    let text = String::from_utf8_lossy(&o.stdout);
    let factor = text
        .split("real-time factor ")
        .nth(1)
        .and_then(|t| t.split(',').next())
        .and_then(|t| t.trim().parse::<f64>().ok());
    match factor {
        Some(mj) => eprintln!(
            "MuJoCo 4.0 raw step at {} us, one core: {mj:.2} x real time ({:.0} ms per \
             simulated second); gaitlab vetting / MuJoCo = {:.2}",
            MUJOCO_STEP * 1e6,
            1e3 / mj,
            ours / mj
        ),
        None => eprintln!(
            "MuJoCo: speed.py gave no figure: {} {}",
            text,
            String::from_utf8_lossy(&o.stderr)
        ),
    }
}

criterion_group!(benches, physics, vetting);
criterion_main!(benches);
