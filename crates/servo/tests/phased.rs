//! Phased execution on the servo bus (src/serial_robot.rs) against the virtual servos on
//! an in-memory link, every packet recorded through the dry-run link: a command goes out
//! as one goal-position Sync Write per phase of the robot's controller, with the phase
//! targets in order, and the body behind the servos executes exactly those phases; every
//! phase's targets are checked before the first is sent; a slower stroke, which the bus
//! cannot execute, is refused before any byte is sent.

use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex};

use dynamixel_p2::{x_series, Decoder, Instruction, Packet};
use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::link::{DryRunLink, LoopbackLink};
use gaitlab_servo::serial_robot::{SerialError, SerialRobot};
use gaitlab_servo::virtual_servos::VirtualServos;
use rand::SeedableRng;

type Servos = Arc<Mutex<VirtualServos<BoatModel>>>;
type Robot = SerialRobot<DryRunLink<LoopbackLink<BoatModel>>>;

/// What the dry-run link printed: one packet a line, as hex.
#[derive(Clone, Default)]
struct Printed(Arc<Mutex<Vec<u8>>>);

impl Write for Printed {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Printed {
    /// The goal positions of every goal-position Sync Write printed, (id, ticks) each.
    fn goal_writes(&self) -> Vec<Vec<(u8, u32)>> {
        let text = String::from_utf8(self.0.lock().unwrap().clone()).unwrap();
        let mut decoder = Decoder::new();
        for line in text.lines() {
            let bytes: Vec<u8> = line
                .split(' ')
                .map(|h| u8::from_str_radix(h, 16).unwrap())
                .collect();
            decoder.push(&bytes);
        }
        let mut out = Vec::new();
        while let Some(p) = decoder.next_packet() {
            if let Ok(Packet::Instruction(p)) = p {
                if let Instruction::SyncWrite {
                    address: x_series::GOAL_POSITION,
                    data,
                    ..
                } = p.instruction
                {
                    out.push(
                        data.into_iter()
                            .map(|(id, b)| (id, u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                            .collect(),
                    );
                }
            }
        }
        out
    }

    fn is_empty(&self) -> bool {
        self.0.lock().unwrap().is_empty()
    }

    fn clear(&self) {
        self.0.lock().unwrap().clear();
    }
}

fn shipped() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/oct1b.hardware.toml"
    ))
    .unwrap()
}

fn map_from(text: &str) -> HardwareMap {
    HardwareMap::from_toml(text, Path::new("test.hardware.toml"), &RobotSpec::oct1b()).unwrap()
}

fn servos_for(map: &HardwareMap) -> Servos {
    let robot = RobotSpec::oct1b();
    let body = BoatModel::new(robot.clone(), BoatParams::default());
    Arc::new(Mutex::new(
        VirtualServos::new(map, &robot, body, 0).unwrap(),
    ))
}

/// The bus on `map`, unconfigured: every packet it sends printed to the returned buffer.
fn bus_on(map: &HardwareMap) -> (Robot, Servos, Printed) {
    let servos = servos_for(map);
    let printed = Printed::default();
    let link = DryRunLink {
        inner: LoopbackLink::new(servos.clone()),
        out: Box::new(printed.clone()),
    };
    (
        SerialRobot::new(map, &RobotSpec::oct1b(), link),
        servos,
        printed,
    )
}

fn phased(execution: Execution) -> Controller {
    Controller {
        execution,
        stroke_speed: 1.0,
    }
}

fn cmd(s: &str) -> Command {
    s.parse().unwrap()
}

fn rng() -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(0)
}

/// The goal ticks of `command` for the servos of `map`, sensor order.
fn ticks_of(map: &HardwareMap, command: &Command) -> Vec<(u8, u32)> {
    map.joints_in_sensor_order(&RobotSpec::oct1b())
        .into_iter()
        .zip(command.joint_angles_deg())
        .map(|(j, deg)| (j.id, j.to_ticks(deg).unwrap()))
        .collect()
}

#[test]
fn a_phased_command_is_one_goal_sync_write_per_phase_in_order() {
    let map = map_from(&shipped());
    // Tetrapod stances: every phase of these moves keeps a stable support, so the boat
    // behind the servos follows each phase (a fall would put its legs back).
    let moves = ["13133131", "31311313", "24244242", "11111111"];
    for execution in [Execution::LandSweepLift, Execution::LandLiftSweep] {
        let controller = phased(execution);
        let (r, servos, printed) = bus_on(&map);
        let mut r = r.with_controller(controller.clone()).unwrap();
        assert_eq!(r.controller(), &controller);
        // A reset is one write: where the servos start is not known.
        r.reset(&Command::STANDING, Pose::default()).unwrap();
        assert_eq!(printed.goal_writes(), [ticks_of(&map, &Command::STANDING)]);
        assert_eq!(r.cycles()[0].phases, [Command::STANDING]);
        let mut at = Command::STANDING;
        let mut several = 0;
        for m in moves {
            let to = cmd(m);
            printed.clear();
            let before = servos.lock().unwrap().executed().len();
            r.execute(&to, &mut rng()).unwrap();
            let want: Vec<Command> = controller.phases(&at, &to).iter().map(|p| p.to).collect();
            several += usize::from(want.len() > 1);
            let c = r.cycles().last().unwrap();
            assert_eq!(c.phases, want, "{execution} {at}->{to}");
            assert!(c.reached, "{execution} {at}->{to}");
            let sent: Vec<_> = want.iter().map(|p| ticks_of(&map, p)).collect();
            assert_eq!(printed.goal_writes(), sent, "{execution} {at}->{to}");
            // The body behind the servos executed exactly the phases, in order.
            assert_eq!(
                &servos.lock().unwrap().executed()[before..],
                &want[..],
                "{execution} {at}->{to}"
            );
            assert_eq!(r.commanded(), Some(to));
            at = to;
        }
        assert!(several >= 3, "{execution}: the moves were phased");
    }
    // Simultaneous (the default): one write per command, the command itself.
    let (mut r, _, printed) = bus_on(&map);
    r.reset(&Command::STANDING, Pose::default()).unwrap();
    printed.clear();
    r.execute(&cmd("31311313"), &mut rng()).unwrap();
    assert_eq!(printed.goal_writes(), [ticks_of(&map, &cmd("31311313"))]);
}

#[test]
fn a_target_out_of_limits_in_a_later_phase_is_refused_before_anything_is_sent() {
    // L1's β may not go back (Table 1's -7° for a front leg): the stance 11111111 and
    // the first phase of 11111111 -> 31311313 under land-sweep-lift (L1 lifted forward,
    // 41411414) are within the map, its last phase (L1 back up) is not.
    let map = map_from(&shipped().replacen("min_deg = -45.0", "min_deg = 0.0", 1));
    let controller = phased(Execution::LandSweepLift);
    let phases = controller.phases(&Command::STANDING, &cmd("31311313"));
    assert_eq!(
        phases.iter().map(|p| p.to.to_string()).collect::<Vec<_>>(),
        ["41411414", "31311313"]
    );
    let (r, servos, printed) = bus_on(&map);
    let mut r = r.with_controller(controller).unwrap();
    r.reset(&Command::STANDING, Pose::default()).unwrap();
    let goals = servos.lock().unwrap().goal_ticks();
    printed.clear();
    let e = r.execute(&cmd("31311313"), &mut rng()).unwrap_err();
    assert!(matches!(e, SerialError::Target { .. }), "{e}");
    assert!(
        e.to_string().contains("L1_beta") && e.to_string().contains("-7"),
        "{e}"
    );
    // No goal was written (only the torque-off of the stop), and the body did not move.
    assert!(printed.goal_writes().is_empty());
    let s = servos.lock().unwrap();
    assert_eq!(s.goal_ticks(), goals);
    assert_eq!(
        s.executed(),
        &[] as &[Command],
        "the reset placed it; no move"
    );
    assert!(!s.any_torque_on());
    assert_eq!(
        r.commanded(),
        None,
        "after a failure the configuration is unknown"
    );
}

#[test]
fn a_slower_stroke_is_refused_before_any_byte_is_sent() {
    let map = map_from(&shipped());
    let (r, _, printed) = bus_on(&map);
    let slow = Controller {
        execution: Execution::LandSweepLift,
        stroke_speed: 0.5,
    };
    let e = r.with_controller(slow).err().expect("refused");
    assert!(matches!(e, SerialError::StrokeSpeed { .. }), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("stroke_speed = 0.5") && m.contains("does not slow the stroke yet"),
        "{m}"
    );
    // The refused controller sends nothing, and neither does the drop of a robot that
    // never sent a byte (it switched no torque on).
    let (r, _, printed_too) = bus_on(&map);
    let bad = Controller {
        stroke_speed: 0.0,
        ..Controller::default()
    };
    let e = r.with_controller(bad).err().expect("refused");
    assert!(e.to_string().contains("controller.stroke_speed"), "{e}");
    assert!(printed.is_empty() && printed_too.is_empty());
}
