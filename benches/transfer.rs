//! The costs of the transfer methods (docs/transfer.md). Run with `cargo bench --bench
//! transfer` (release; a few minutes). Figures criterion does not show are printed once
//! to stderr, from runs outside the measured loops.
//!
//! - `transfer/gait_10_commands/<mode>`: the tetrapod gait of `benches/physics.rs`, 10
//!   commands from a settled reset, on the physics model under each execution mode
//!   (and land-lift-sweep with a half-speed stroke). Printed per mode: simulated time
//!   per command, forward distance per command and per simulated second.
//! - `transfer/fine_tune_1_episode`: one fine-tuning episode on the physics model
//!   (learning on, land-lift-sweep) of a rule set learned on the boat under that
//!   controller (seed 9, 90 episodes, boat `min_margin` 0.02, the task's 500-command
//!   cap). Printed: the episode's commands, goal and simulated time.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, SamplingMode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use gaitlab_boat::BoatParams;
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::progress::Silent;
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::learning::{fine_tune, learn, LearningParams};
use gaitlab_physics::{PhysicsModel, PhysicsParams};

/// The tetrapod gait of `benches/physics.rs`.
const GAIT: [&str; 6] = [
    "13133131", "24244242", "21211212", "31311313", "42422424", "12122121",
];

fn model(controller: Controller) -> PhysicsModel {
    PhysicsModel::new(
        &RobotSpec::oct1b(),
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        PhysicsParams::default(),
    )
    .expect("the embedded URDF loads")
    .with_controller(controller)
}

fn controllers() -> Vec<(String, Controller)> {
    let mut v: Vec<(String, Controller)> = Execution::ALL
        .into_iter()
        .map(|execution| {
            (
                execution.name().to_string(),
                Controller {
                    execution,
                    stroke_speed: 1.0,
                },
            )
        })
        .collect();
    v.push((
        "land-lift-sweep-stroke-0.5".into(),
        Controller {
            execution: Execution::LandLiftSweep,
            stroke_speed: 0.5,
        },
    ));
    v
}

fn gait(c: &mut Criterion) {
    let gait: Vec<Command> = GAIT.iter().map(|s| s.parse().unwrap()).collect();
    let start = gait[gait.len() - 1];
    let mut group = c.benchmark_group("transfer/gait_10_commands");
    group.sample_size(10);
    for (name, controller) in controllers() {
        group.bench_function(&name, |b| {
            b.iter_batched_ref(
                || {
                    let mut m = model(controller.clone());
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
        let mut m = model(controller.clone());
        let p0 = m.reset(&start, Pose::default()).unwrap().pose.unwrap();
        let t0 = m.sim_time();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut end = p0;
        for cmd in gait.iter().cycle().take(10) {
            end = m.execute(cmd, &mut rng).unwrap().pose.unwrap();
        }
        let sim = m.sim_time() - t0;
        let fwd = p0.displacement_to(&end).forward_cm;
        eprintln!(
            "gait_10_commands/{name}: {:.3} s simulated per command, {:.2} cm per command, {:.2} cm per simulated second",
            sim / 10.0,
            fwd / 10.0,
            fwd / sim
        );
    }
    group.finish();
}

fn fine_tuning(c: &mut Criterion) {
    let controller = Controller {
        execution: Execution::LandLiftSweep,
        stroke_speed: 1.0,
    };
    let params = LearningParams {
        boat: BoatParams {
            min_margin: 0.02,
            ..BoatParams::default()
        },
        controller: controller.clone(),
        ..LearningParams::default()
    };
    let run = learn(&RobotSpec::oct1b(), &params, 9, 90, &Silent);
    let mut group = c.benchmark_group("transfer");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.bench_function("fine_tune_1_episode", |b| {
        b.iter_batched(
            || (run.clone(), model(controller.clone())),
            |(run, mut m)| black_box(fine_tune(run, &mut m, 1, &Silent).unwrap()),
            BatchSize::LargeInput,
        )
    });
    group.finish();
    let mut m = model(controller.clone());
    let tuned = fine_tune(run.clone(), &mut m, 1, &Silent).unwrap();
    let e = tuned.history.last().unwrap();
    eprintln!(
        "fine_tune_1_episode: {} commands, goal {}, {:.1} s simulated",
        e.steps,
        e.reached_goal,
        m.sim_time()
    );
}

criterion_group!(benches, gait, fine_tuning);
criterion_main!(benches);
