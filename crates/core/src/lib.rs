//! The OCT1-b robot and its world, shared by every model of it: commands (Table 1), the
//! [`body::Body`] trait every model implements, the robot spec read from URDF, static
//! stability, the task (arena, light, rewards) and episode histories.

pub mod action;
pub mod body;
pub mod history;
pub mod interruptible;
pub mod oct1b;
pub mod robot;
pub mod stability;
pub mod stats;
pub mod task;
pub mod urdf;
