//! One full command cycle of the servo bus, host side: `SerialRobot::execute` (one Sync
//! Write of the 16 goal positions, Sync Reads of the present positions until reached,
//! one Sync Read of current, velocity and position) against the virtual robot over a
//! pseudo-terminal, and against the in-memory loopback (no kernel in the way). A pty
//! does not pace bytes at the baud rate, so this measures the host's share of a cycle;
//! at 1 Mbaud the wire itself allows about 200 cycles per second. Run with
//! `cargo bench --bench serial`.

use std::hint::black_box;
use std::path::Path;
use std::sync::{Arc, Mutex};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::Body;
use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::link::{LoopbackLink, SerialLink};
use gaitlab_servo::serial_robot::SerialRobot;
use gaitlab_servo::virtual_robot::{Background, Faults};
use gaitlab_servo::virtual_servos::VirtualServos;

/// Two stable tetrapod stances, alternated so that every cycle moves every leg.
const STANCES: [&str; 2] = ["13133131", "31311313"];

fn serial(c: &mut Criterion) {
    let robot = RobotSpec::oct1b();
    let map = HardwareMap::load(Path::new("models/oct1b.hardware.toml"), &robot).unwrap();
    let stances: Vec<Command> = STANCES.iter().map(|s| s.parse().unwrap()).collect();
    let mut group = c.benchmark_group("serial");
    group.throughput(Throughput::Elements(1));

    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let servos = Arc::new(Mutex::new(
        VirtualServos::new(&map, &robot, body, 0).unwrap(),
    ));
    let mut r = SerialRobot::new(&map, &robot, LoopbackLink::new(servos));
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut k = 0;
    group.bench_function("command_cycle_loopback", |b| {
        b.iter(|| {
            k += 1;
            black_box(r.execute(&stances[k % 2], &mut rng).unwrap())
        })
    });

    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let servos = VirtualServos::new(&map, &robot, body, 0).unwrap();
    let vr = Background::spawn(servos, Faults::default(), 0).unwrap();
    let path = vr.path.clone();
    let link = SerialLink::open(&path, map.baud_rate).unwrap();
    let mut r = SerialRobot::new(&map, &robot, link);
    group.bench_function("command_cycle_pty", |b| {
        b.iter(|| {
            k += 1;
            black_box(r.execute(&stances[k % 2], &mut rng).unwrap())
        })
    });
    group.finish();
    drop(r);
    vr.stop().unwrap();
}

criterion_group!(benches, serial);
criterion_main!(benches);
