//! The virtual robot against an independent controller implementation: the `dynamixel2`
//! crate (on `serial2`) pings, reads, writes, sync-reads and sync-writes the 16 servos of
//! the hardware map over the pseudo-terminal.

use std::path::Path;

use dynamixel2::instructions::SyncWriteData;
use dynamixel2::Bus;
use dynamixel_p2::x_series;
use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::HardwareMap;
use gaitlab_servo::virtual_robot::{Background, Faults};
use gaitlab_servo::virtual_servos::{VirtualServos, MODEL_NUMBER};

#[test]
fn the_dynamixel2_crate_drives_the_virtual_robot() {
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
    let servos = VirtualServos::new(&map, &robot, body, 0).unwrap();
    let vr = Background::spawn(servos, Faults::default(), 0).unwrap();
    let path = vr.path.clone();
    let ids: Vec<u8> = map
        .joints_in_sensor_order(&robot)
        .iter()
        .map(|j| j.id)
        .collect();
    let mut bus = Bus::open(&path, map.baud_rate).unwrap();
    let ping = bus.ping(5).unwrap();
    assert_eq!((ping.motor_id, ping.data.model), (5, MODEL_NUMBER));
    // Torque on, one servo at a time, each acknowledged.
    for &id in &ids {
        bus.write(id, x_series::TORQUE_ENABLE, &[1]).unwrap();
    }
    // Example 1's target as goal positions, one Sync Write.
    let target: Command = "22222222".parse().unwrap();
    let joints = map.joints_in_sensor_order(&robot);
    let goals: Vec<SyncWriteData<u32>> = joints
        .iter()
        .zip(target.joint_angles_deg())
        .map(|(j, deg)| SyncWriteData {
            motor_id: j.id,
            data: j.to_ticks(deg).unwrap(),
        })
        .collect();
    bus.sync_write_u32(x_series::GOAL_POSITION, &goals).unwrap();
    let present = bus.sync_read_u32(&ids, x_series::PRESENT_POSITION).unwrap();
    assert_eq!(present.len(), 16);
    for (r, g) in present.iter().zip(&goals) {
        assert_eq!((r.motor_id, r.data), (g.motor_id, g.data));
    }
    let one = bus.read_u32(3, x_series::GOAL_POSITION).unwrap();
    assert_eq!(one.data, goals[2].data);
    for &id in &ids {
        bus.write(id, x_series::TORQUE_ENABLE, &[0]).unwrap();
    }
    let (_, servos) = vr.stop().unwrap();
    let (pose, torque) = (servos.body().pose(), servos.any_torque_on());
    assert!(
        (pose.x - 0.08).abs() < 1e-12,
        "the boat behind the servos moved: {pose:?}"
    );
    assert!(!torque);
}
