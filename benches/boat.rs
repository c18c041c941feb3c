//! One boat-model step (eqs 16–25 plus the static-stability check): with the margin of
//! the command already cached, and the margin computed from scratch (f64 convex hull).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::Pose;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::command_margin;

fn boat(c: &mut Criterion) {
    let robot = RobotSpec::oct1b();
    let gait: Vec<Command> = ["22222222", "33333333", "44444444", "11111111"]
        .iter()
        .chain(["12341234", "23412341", "34123412", "41234123"].iter())
        .map(|s| s.parse().unwrap())
        .collect();
    let mut body = BoatModel::new(robot.clone(), BoatParams::default());
    body.place(Command::STANDING, Pose::default());
    c.bench_function("boat_step_cached", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % gait.len();
            black_box(body.step(black_box(&gait[i])))
        })
    });
    c.bench_function("stability_margin_uncached", |b| {
        let mut i = 0usize;
        b.iter(|| {
            i = (i + 7919) % 65_536;
            black_box(command_margin(&robot, &Command::from_index(i).unwrap()))
        })
    });
}

criterion_group!(benches, boat);
criterion_main!(benches);
