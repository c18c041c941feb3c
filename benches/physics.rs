//! The rapier3d model of OCT1-b: raw physics steps (standing, motors holding), and one
//! 10-command sequence of a tetrapod gait from a settled reset. A 500-command trial
//! costs about 50 times the second.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use gaitlab::action::Command;
use gaitlab::body::{Body, Pose};
use gaitlab::physics::{PhysicsModel, PhysicsParams};
use gaitlab::robot::{RobotSpec, EMBEDDED_URDF_LABEL, OCT1B_URDF};

/// Raw steps per iteration of the step benchmark.
const STEPS: usize = 100;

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

    // What the timings cover, in simulated terms (printed once, not measured).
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

criterion_group!(benches, physics);
criterion_main!(benches);
