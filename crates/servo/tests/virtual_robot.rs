//! The virtual robot on a pseudo-terminal, driven by our SerialRobot over a real serial
//! port: commands reach the servos, the angles come back, torque is off at the end; and
//! each injected fault (lost, corrupted, delayed replies, over-current, a dead bus)
//! either completes or stops safely, never hangs.

use std::path::Path;
use std::time::Duration;

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::link::SerialLink;
use gaitlab_servo::serial_robot::{SerialError, SerialRobot};
use gaitlab_servo::virtual_robot::{Background, Faults, ServeStats};
use gaitlab_servo::virtual_servos::VirtualServos;
use rand::SeedableRng;

fn map() -> HardwareMap {
    HardwareMap::load(
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/oct1b.hardware.toml"
        )),
        &RobotSpec::oct1b(),
    )
    .unwrap()
}

/// Run `client` against a virtual robot with `faults`; returns what the client returned,
/// the serving statistics and whether any servo still had torque on at the end.
fn with_virtual_robot<T>(
    faults: Faults,
    client: impl FnOnce(&mut SerialRobot<SerialLink>) -> T,
) -> (T, ServeStats, bool) {
    let robot = RobotSpec::oct1b();
    let map = map();
    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let servos = VirtualServos::new(&map, &robot, body, 0).unwrap();
    let vr = Background::spawn(servos, faults, 1).unwrap();
    let link = SerialLink::open(&vr.path, map.baud_rate).unwrap();
    let mut r = SerialRobot::new(&map, &robot, link);
    let out = client(&mut r);
    drop(r); // torque off
    std::thread::sleep(Duration::from_millis(50));
    let (stats, servos) = vr.stop().unwrap();
    (out, stats, servos.any_torque_on())
}

fn rng() -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(0)
}

/// A tetrapod gait: every configuration and every move statically stable, so the boat
/// behind the servos follows it (an unstable command would be a fall: the legs go back).
const GAIT: [&str; 4] = ["13133131", "24244242", "21211212", "31311313"];

fn walk(r: &mut SerialRobot<SerialLink>) -> Result<Vec<[f64; 16]>, SerialError> {
    let mut angles = vec![r.reset(&Command::STANDING, Pose::default())?.joints_deg];
    for c in GAIT {
        angles.push(r.execute(&c.parse().unwrap(), &mut rng())?.joints_deg);
    }
    Ok(angles)
}

#[test]
fn commands_reach_the_servos_over_the_pty_and_the_angles_come_back() {
    let (out, stats, torque) = with_virtual_robot(Faults::default(), walk);
    let angles = out.unwrap();
    for (q, c) in angles[1..].iter().zip(GAIT) {
        let target: Command = c.parse().unwrap();
        for (a, b) in q.iter().zip(target.joint_angles_deg()) {
            assert!(
                (a - b).abs() <= map().position_tolerance_deg,
                "{c}: {a} vs {b}"
            );
        }
    }
    assert!(
        stats.instructions >= 3 * 5 && stats.replies >= 2 * 16 * 5,
        "{stats:?}"
    );
    assert_eq!(stats.undecodable, 0);
    assert!(!torque, "torque left on");
}

#[test]
fn lost_and_corrupted_replies_are_retried() {
    for faults in [
        Faults {
            drop: 0.02,
            ..Faults::default()
        },
        Faults {
            corrupt: 0.02,
            ..Faults::default()
        },
    ] {
        let (out, stats, torque) = with_virtual_robot(faults.clone(), |r| {
            let a = walk(r);
            (a.is_ok(), r.retries_used(), a.err().map(|e| e.to_string()))
        });
        let (ok, retries, err) = out;
        assert!(ok, "{faults:?}: {err:?}");
        assert!(
            retries >= 1 && stats.dropped + stats.corrupted >= 1,
            "{faults:?} {stats:?}"
        );
        assert!(!torque);
    }
}

#[test]
fn a_bus_that_goes_silent_stops_the_robot_naming_the_servo() {
    let faults = Faults {
        stop_after: Some(4),
        ..Faults::default()
    };
    let started = std::time::Instant::now();
    let (out, _, torque) = with_virtual_robot(faults, |r| walk(r).map(|_| ()));
    let e = out.unwrap_err();
    assert!(matches!(e, SerialError::NoReply { .. }), "{e}");
    assert!(e.to_string().contains("servo 1"), "{e}");
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "took {:?}",
        started.elapsed()
    );
    // The servos never heard the torque-off (the bus is dead), but the controller sent it.
    let _ = torque;
}

#[test]
fn slow_replies_within_the_timeout_complete_and_late_ones_stop_safely() {
    let (out, _, torque) = with_virtual_robot(
        Faults {
            delay: Duration::from_millis(2),
            ..Faults::default()
        },
        |r| walk(r).map(|_| ()),
    );
    assert!(out.is_ok(), "{out:?}");
    assert!(!torque);
    let (out, _, _) = with_virtual_robot(
        Faults {
            delay: Duration::from_millis(60),
            ..Faults::default()
        },
        |r| {
            r.execute(&"22222222".parse().unwrap(), &mut rng())
                .map(|_| ())
        },
    );
    assert!(matches!(out, Err(SerialError::NoReply { .. })), "{out:?}");
}

#[test]
fn an_over_current_stops_the_robot_with_torque_off() {
    let faults = Faults {
        over_current: Some(9),
        ..Faults::default()
    }; // R1_alpha
    let (out, _, torque) = with_virtual_robot(faults, |r| walk(r).map(|_| ()));
    let e = out.unwrap_err();
    assert!(matches!(e, SerialError::OverCurrent { .. }), "{e}");
    assert!(e.to_string().contains("R1_alpha"), "{e}");
    assert!(!torque, "torque left on after an over-current");
}

/// The boat, taking `delay` of wall time per move (a slow simulation).
struct Slow {
    boat: BoatModel,
    delay: Duration,
}

impl Body for Slow {
    type Error = std::convert::Infallible;

    fn reset(
        &mut self,
        command: &Command,
        pose: Pose,
    ) -> Result<gaitlab_core::body::Observation, Self::Error> {
        self.boat.reset(command, pose)
    }

    fn execute(
        &mut self,
        command: &Command,
        rng: &mut dyn rand::RngCore,
    ) -> Result<gaitlab_core::body::Observation, Self::Error> {
        std::thread::sleep(self.delay);
        self.boat.execute(command, rng)
    }
}

#[test]
fn reads_are_answered_while_the_body_is_still_moving() {
    let robot = RobotSpec::oct1b();
    let map = map();
    let body = Slow {
        boat: BoatModel::new(robot.clone(), BoatParams::default()),
        // Fifteen read timeouts: a reply that waited for the move would be lost.
        delay: Duration::from_millis(300),
    };
    let servos = VirtualServos::new(&map, &robot, body, 0).unwrap();
    let vr = Background::spawn(servos, Faults::default(), 1).unwrap();
    let link = SerialLink::open(&vr.path, map.baud_rate).unwrap();
    let mut r = SerialRobot::new(&map, &robot, link);
    let target: Command = "22222222".parse().unwrap();
    r.reset(&Command::STANDING, Pose::default()).unwrap();
    let o = r.execute(&target, &mut rng());
    let cycle = r.cycles().last().cloned();
    let retries = r.retries_used();
    drop(r);
    let (_, servos) = vr.stop().unwrap();
    let o = o.unwrap();
    let cycle = cycle.unwrap();
    assert_eq!(
        retries, 0,
        "every read was answered within the read timeout"
    );
    // The servos were polled while the body moved: they reported where they were, then
    // where the move ended.
    assert!(cycle.polls >= 3, "{} polls", cycle.polls);
    assert!(cycle.reached && cycle.duration >= Duration::from_millis(300));
    for (a, b) in o.joints_deg.iter().zip(target.joint_angles_deg()) {
        assert!((a - b).abs() <= map.position_tolerance_deg, "{a} vs {b}");
    }
    assert_eq!(servos.executed(), &[target]);
}
