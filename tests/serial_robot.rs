//! The controller side of the servo bus (src/serial_robot.rs) against the simulated
//! servos (src/virtual_servos.rs) on an in-memory link: commands reach the servos, the
//! measured angles come back, limits and over-currents stop the robot with torque off,
//! lost replies are retried and then reported with the servo.

use std::path::Path;
use std::sync::{Arc, Mutex};

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::link::LoopbackLink;
use gaitlab_servo::serial_robot::{SerialError, SerialRobot};
use gaitlab_servo::virtual_servos::VirtualServos;
use rand::SeedableRng;

type Servos = Arc<Mutex<VirtualServos<BoatModel>>>;

fn map_from(text: &str) -> HardwareMap {
    HardwareMap::from_toml(text, Path::new("test.hardware.toml"), &RobotSpec::oct1b()).unwrap()
}

fn shipped() -> String {
    std::fs::read_to_string("models/oct1b.hardware.toml").unwrap()
}

fn robot_on(map: &HardwareMap) -> (SerialRobot<LoopbackLink<BoatModel>>, Servos) {
    let robot = RobotSpec::oct1b();
    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let servos = Arc::new(Mutex::new(
        VirtualServos::new(map, &robot, body, 0).unwrap(),
    ));
    let link = LoopbackLink::new(servos.clone());
    (SerialRobot::new(map, &robot, link), servos)
}

fn cmd(s: &str) -> Command {
    s.parse().unwrap()
}

fn rng() -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(0)
}

#[test]
fn commands_reach_the_servos_and_the_angles_come_back() {
    let map = map_from(&shipped());
    let (mut r, servos) = robot_on(&map);
    let o = r.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(r.torque_on() && servos.lock().unwrap().any_torque_on());
    assert!(o.pose.is_none(), "no pose sensor on the robot");
    let target = cmd("22222222");
    let o = r.execute(&target, &mut rng()).unwrap();
    for (a, b) in o.joints_deg.iter().zip(target.joint_angles_deg()) {
        assert!((a - b).abs() <= map.position_tolerance_deg, "{a} vs {b}");
    }
    // The boat behind the servos moved as Example 1 says.
    let x = servos.lock().unwrap().body().pose().x;
    assert!((x - 0.08).abs() < 1e-12, "{x}");
    let c = r.cycles().last().unwrap();
    assert!(c.reached && c.polls >= 1 && c.command == target);
    assert!(c.currents_ma.iter().all(|&ma| ma > 0.0 && ma < 100.0));
    drop(r);
    assert!(
        !servos.lock().unwrap().any_torque_on(),
        "torque off on drop"
    );
}

#[test]
fn the_episode_loop_drives_the_robot_frozen_without_a_pose() {
    let map = map_from(&shipped());
    let (mut r, servos) = robot_on(&map);
    let file = gaitlab_lab::learning::learn(
        &RobotSpec::oct1b(),
        &gaitlab_lab::learning::LearningParams::default(),
        4,
        10,
        &gaitlab_core::progress::Silent,
    );
    let mut system = file.system;
    let task = gaitlab_core::task::TaskParams {
        max_steps: 12,
        ..Default::default()
    };
    let rec = run_episode(
        1,
        &mut system,
        &mut r,
        &task,
        Mode::Frozen,
        &mut rng(),
        &mut |_| {},
    )
    .unwrap();
    // Without a pose there is no goal and no reward: the run is a fixed number of commands.
    assert_eq!(rec.steps, 12);
    assert!(!rec.reached_goal && rec.rewards == 0 && rec.sub_rewards == 0);
    assert_eq!(r.cycles().len(), 13, "the reset and the 12 commands");
    assert!(servos.lock().unwrap().moves() >= 1);
}

#[test]
fn a_target_outside_the_map_is_refused_before_anything_is_sent() {
    // L1's beta limited to 30 degrees: Table 1's 39 degrees (code 1, front leg) is refused.
    let text = shipped().replacen("max_deg = 45.0", "max_deg = 30.0", 1);
    let map = map_from(&text);
    let (mut r, servos) = robot_on(&map);
    let e = r.execute(&cmd("11111111"), &mut rng()).unwrap_err();
    assert!(matches!(e, SerialError::Target { .. }), "{e}");
    assert!(e.to_string().contains("L1_beta"), "{e}");
    let s = servos.lock().unwrap();
    assert_eq!(s.moves(), 0);
    assert!(!s.any_torque_on());
}

#[test]
fn an_over_current_stops_the_robot_naming_the_joint() {
    let map = map_from(&shipped());
    let (mut r, servos) = robot_on(&map);
    r.reset(&Command::STANDING, Pose::default()).unwrap();
    servos.lock().unwrap().inject_over_current(Some(3)); // L2_alpha
    let e = r.execute(&cmd("22222222"), &mut rng()).unwrap_err();
    assert!(matches!(e, SerialError::OverCurrent { .. }), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("L2_alpha") && m.contains("torque switched off"),
        "{m}"
    );
    assert!(!r.torque_on() && !servos.lock().unwrap().any_torque_on());
}

#[test]
fn lost_replies_are_retried_and_then_reported_with_the_servo() {
    let map = map_from(&shipped());
    let (mut r, servos) = robot_on(&map);
    // Three replies lost: that Sync Read is repeated once, and the cycle completes.
    r.link_mut().drop_next = 3;
    r.execute(&cmd("22222222"), &mut rng()).unwrap();
    assert_eq!(r.retries_used(), 1);
    // Every reply lost: after 1 + retries attempts the robot stops, naming servo 1.
    r.link_mut().drop_every = 1;
    let e = r.execute(&cmd("11111111"), &mut rng()).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, SerialError::NoReply { id: 1, .. }), "{m}");
    assert!(
        m.contains("L1_beta") && m.contains(&format!("{} attempts", map.retries + 1)),
        "{m}"
    );
    assert!(!servos.lock().unwrap().any_torque_on());
}

/// A loopback whose replies from servo `corrupt` arrive with a broken CRC, and whose
/// replies from servo `silent` do not arrive.
struct Faulty {
    inner: LoopbackLink<BoatModel>,
    corrupt: u8,
    silent: Option<u8>,
}

impl gaitlab_servo::link::Link for Faulty {
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.inner.send(bytes)
    }

    fn receive(&mut self, buf: &mut [u8], timeout: std::time::Duration) -> std::io::Result<usize> {
        let n = self.inner.receive(buf, timeout)?;
        // Status packets: FF FF FD 00 ID LEN_L LEN_H 55 ... CRC_L CRC_H; the loopback
        // hands over whole packets, and they have no stuffing here.
        let mut out = Vec::new();
        let mut i = 0;
        while i + 7 <= n {
            let len = usize::from(u16::from_le_bytes([buf[i + 5], buf[i + 6]]));
            let end = (i + 7 + len).min(n);
            let mut packet = buf[i..end].to_vec();
            let id = packet[4];
            if id == self.corrupt {
                *packet.last_mut().unwrap() ^= 0xFF;
            }
            if Some(id) != self.silent {
                out.extend(packet);
            }
            i = end;
        }
        buf[..out.len()].copy_from_slice(&out);
        Ok(out.len())
    }
}

fn faulty(map: &HardwareMap, corrupt: u8, silent: Option<u8>) -> (SerialRobot<Faulty>, Servos) {
    let robot = RobotSpec::oct1b();
    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let servos = Arc::new(Mutex::new(
        VirtualServos::new(map, &robot, body, 0).unwrap(),
    ));
    let link = Faulty {
        inner: LoopbackLink::new(servos.clone()),
        corrupt,
        silent,
    };
    (SerialRobot::new(map, &robot, link), servos)
}

#[test]
fn a_corrupted_reply_names_the_servo_id_it_carries() {
    let map = map_from(&shipped());
    // Alone, and with servo 1 silent as well (then servo 1 was blamed for ID 14's CRC).
    for silent in [None, Some(1)] {
        let (mut r, _) = faulty(&map, 14, silent);
        let e = r.reset(&Command::STANDING, Pose::default()).unwrap_err();
        let m = e.to_string();
        assert!(
            matches!(e, SerialError::NoReply { id: 14, .. }),
            "blamed on the wrong servo: {m}"
        );
        assert!(
            m.starts_with("servo 14 (joint `R3_alpha`): corrupted reply (ID 14: CRC mismatch"),
            "{m}"
        );
        assert_eq!(
            m.contains("no reply from servo 1 (joint `L1_beta`) either"),
            silent.is_some(),
            "{m}"
        );
    }
}

#[test]
fn torque_off_is_read_back_from_every_servo() {
    let map = map_from(&shipped());
    let (mut r, servos) = robot_on(&map);
    r.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(servos.lock().unwrap().any_torque_on());
    assert_eq!(r.switch_off_and_confirm(), Vec::<u8>::new());
    assert!(!servos.lock().unwrap().any_torque_on());
    // The servos whose answers do not arrive are named (and only they).
    let (mut r, servos) = faulty(&map, 14, Some(3));
    let _ = r.reset(&Command::STANDING, Pose::default());
    assert_eq!(r.switch_off_and_confirm(), vec![3, 14]);
    // They did hear the torque-off: only their answers were lost.
    assert!(!servos.lock().unwrap().any_torque_on());
}
