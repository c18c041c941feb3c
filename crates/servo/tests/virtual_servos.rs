//! The simulated servo bus (src/virtual_servos.rs) answering Protocol 2.0 instructions as
//! the 16 servos of `models/oct1b.hardware.toml`, its motion from the boat model.

use dynamixel_p2::{x_series, ErrorCode, Instruction, InstructionPacket, BROADCAST_ID};
use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::{Command, N_COMMANDS};
use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::virtual_servos::{nearest_command, VirtualServos, MODEL_NUMBER};
use std::path::Path;

fn bus() -> (HardwareMap, VirtualServos<BoatModel>) {
    let robot = RobotSpec::oct1b();
    let map = HardwareMap::load(
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/oct1b.hardware.toml"
        )),
        &robot,
    )
    .unwrap();
    let body = BoatModel::new(robot.clone(), BoatParams::default());
    let v = VirtualServos::new(&map, &robot, body, 0).unwrap();
    (map, v)
}

fn send(
    v: &mut VirtualServos<BoatModel>,
    id: u8,
    instruction: Instruction,
) -> Vec<dynamixel_p2::StatusPacket> {
    v.handle(&InstructionPacket { id, instruction }).unwrap()
}

fn ids(map: &HardwareMap) -> Vec<u8> {
    map.joints_in_sensor_order(&RobotSpec::oct1b())
        .iter()
        .map(|j| j.id)
        .collect()
}

/// Goal ticks of a command, sensor order.
fn goals(map: &HardwareMap, c: &Command) -> Vec<(u8, u32)> {
    let robot = RobotSpec::oct1b();
    map.joints_in_sensor_order(&robot)
        .iter()
        .zip(c.joint_angles_deg())
        .map(|(j, deg)| (j.id, j.to_ticks(deg).unwrap()))
        .collect()
}

fn torque(v: &mut VirtualServos<BoatModel>, map: &HardwareMap, on: u8) {
    let data = ids(map).into_iter().map(|id| (id, vec![on])).collect();
    send(
        v,
        BROADCAST_ID,
        Instruction::SyncWrite {
            address: x_series::TORQUE_ENABLE,
            length: 1,
            data,
        },
    );
}

fn present_ticks(v: &mut VirtualServos<BoatModel>, map: &HardwareMap) -> Vec<u32> {
    let replies = send(
        v,
        BROADCAST_ID,
        Instruction::SyncRead {
            address: x_series::PRESENT_POSITION,
            length: 4,
            ids: ids(map),
        },
    );
    assert_eq!(replies.len(), 16);
    replies
        .iter()
        .map(|r| u32::from_le_bytes(r.params[..4].try_into().unwrap()))
        .collect()
}

#[test]
fn every_table_1_command_maps_back_to_itself() {
    for i in 0..N_COMMANDS {
        let c = Command::from_index(i).unwrap();
        assert_eq!(nearest_command(&c.joint_angles_deg()), c);
    }
}

#[test]
fn a_broadcast_ping_gets_sixteen_replies_in_order() {
    let (map, mut v) = bus();
    let r = send(&mut v, BROADCAST_ID, Instruction::Ping);
    assert_eq!(r.iter().map(|s| s.id).collect::<Vec<_>>(), ids(&map));
    for s in &r {
        assert_eq!(
            s.params,
            [
                MODEL_NUMBER.to_le_bytes()[0],
                MODEL_NUMBER.to_le_bytes()[1],
                52
            ]
        );
        assert_eq!(s.error.code(), ErrorCode::None);
    }
    assert!(
        send(&mut v, 99, Instruction::Ping).is_empty(),
        "no servo 99"
    );
}

#[test]
fn goal_positions_move_the_body_once_torque_is_on() {
    let (map, mut v) = bus();
    let start = present_ticks(&mut v, &map);
    let target = Command([gaitlab_core::action::LegAction::BackDown; 8]);
    let g = goals(&map, &target);
    // Torque off: the goals are stored, nothing moves.
    send(
        &mut v,
        BROADCAST_ID,
        Instruction::sync_write_u32(x_series::GOAL_POSITION, &g),
    );
    assert_eq!(present_ticks(&mut v, &map), start);
    assert_eq!(v.moves(), 0);
    torque(&mut v, &map, 1);
    assert!(v.any_torque_on());
    send(
        &mut v,
        BROADCAST_ID,
        Instruction::sync_write_u32(x_series::GOAL_POSITION, &g),
    );
    let now = present_ticks(&mut v, &map);
    assert_eq!(now, g.iter().map(|&(_, t)| t).collect::<Vec<_>>());
    assert_eq!(v.moves(), 1);
    // Example 1 on the boat: 8 cm forward.
    assert!(
        (v.body().pose().x - 0.08).abs() < 1e-12,
        "{:?}",
        v.body().pose()
    );
    // Reading again does not move again.
    present_ticks(&mut v, &map);
    assert_eq!(v.moves(), 1);
    torque(&mut v, &map, 0);
    assert!(!v.any_torque_on());
}

#[test]
fn single_writes_then_a_read_make_one_move() {
    let (map, mut v) = bus();
    torque(&mut v, &map, 1);
    for (id, t) in goals(&map, &"22222222".parse().unwrap()) {
        let r = send(
            &mut v,
            id,
            Instruction::Write {
                address: x_series::GOAL_POSITION,
                data: t.to_le_bytes().to_vec(),
            },
        );
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].error.code(), ErrorCode::None);
    }
    let r = send(
        &mut v,
        1,
        Instruction::Read {
            address: x_series::PRESENT_POSITION,
            length: 4,
        },
    );
    assert_eq!(r.len(), 1);
    assert_eq!(v.moves(), 1);
}

#[test]
fn reads_past_the_table_are_data_range_errors() {
    let (_, mut v) = bus();
    let r = send(
        &mut v,
        3,
        Instruction::Read {
            address: 200,
            length: 4,
        },
    );
    assert_eq!(r[0].error.code(), ErrorCode::DataRangeError);
    assert!(r[0].params.is_empty());
}

#[test]
fn an_injected_over_current_reads_above_the_joint_limit() {
    let (map, mut v) = bus();
    v.inject_over_current(Some(5));
    let r = send(
        &mut v,
        BROADCAST_ID,
        Instruction::SyncRead {
            address: x_series::PRESENT_CURRENT,
            length: 2,
            ids: ids(&map),
        },
    );
    let joints = map.joints_in_sensor_order(&RobotSpec::oct1b());
    for (k, (s, j)) in r.iter().zip(&joints).enumerate() {
        let ma = x_series::current_to_milliamps(i16::from_le_bytes([s.params[0], s.params[1]]));
        assert_eq!(ma > f64::from(j.current_limit_ma), k == 5, "{k}: {ma} mA");
    }
}
