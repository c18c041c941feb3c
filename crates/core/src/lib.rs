//! The OCT1-b robot and its world, shared by every model of it: commands (Table 1), the
//! [`body::Body`] trait every model implements, the low-level controller's execution
//! modes, the robot spec read from URDF, static stability, the task (arena, light,
//! rewards), episode histories, and the [`progress::Progress`] long computations report
//! to.
//!
//! Public surface: the domain modules below, each a namespace other crates address
//! (`action::Command`, `urdf::robot_from_str`, `limits::MAX_EPISODES`, ...), and at the
//! root the types every crate names plus [`Interruptible`]; anything else is crate-private
//! (`unreachable_pub` keeps it so).

#![warn(unreachable_pub)]

pub mod action;
pub mod body;
pub mod execution;
pub mod history;
mod interruptible;
pub mod limits;
pub mod oct1b;
pub mod progress;
pub mod robot;
pub mod stability;
pub mod stats;
pub mod task;
pub mod urdf;

// The types every other crate names; the modules stay public for the rest.
pub use action::{Command, Leg, LegAction, N_JOINTS, N_LEGS};
pub use body::{Body, Observation, Pose};
pub use execution::{Controller, Execution};
pub use interruptible::{Interrupted, Interruptible};
pub use progress::{Phase, Progress, Silent};
pub use robot::RobotSpec;
pub use task::TaskParams;
pub use urdf::UrdfError;
