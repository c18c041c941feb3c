//! The servo bus of OCT1-b: the hardware map, the links a controller talks through,
//! `SerialRobot` (the bus as a [`gaitlab_core::body::Body`]), and the virtual servos and
//! virtual robot that answer like the real ones.
//!
//! Public surface: the five modules, each a namespace the deploy crate, the CLI and the
//! tests address (`hardware::HardwareError`, `serial_robot::Cycle`, ...), with the main
//! types also at the root; what the modules use only among themselves is crate-private.

#![warn(unreachable_pub)]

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
