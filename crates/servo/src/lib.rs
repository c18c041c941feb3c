//! The servo bus of OCT1-b: the hardware map, the links a controller talks through,
//! `SerialRobot` (the bus as a [`gaitlab_core::body::Body`]), and the virtual servos and
//! virtual robot that answer like the real ones.

pub mod hardware;
pub mod link;
pub mod serial_robot;
pub mod virtual_robot;
pub mod virtual_servos;

pub use hardware::HardwareMap;
pub use link::{DryRunLink, Link, LoopbackLink, SerialLink};
pub use serial_robot::SerialRobot;
pub use virtual_robot::{Faults, Pty};
pub use virtual_servos::VirtualServos;
