//! The URDF adapter: where `urdf_rs` types meet gaitlab's core types.
//!
//! This module owns reading a URDF (a file or a string), checking it against what gaitlab
//! needs of OCT1-b, and converting it into a [`RobotSpec`]. No other module of the core
//! names `urdf_rs`, and no core type carries one (docs/decisions.md §7); the physics
//! crate edits and loads the parsed `urdf_rs::Robot` itself (its `overrides`, `urdf_prep`
//! and `model`), after this adapter has checked the text. Every [`UrdfError`] names the file (or the label the caller
//! gave) and the link, joint or field at fault, so a tweaked URDF fails with a message
//! that says where to look, never with a panic.
//!
//! What is checked:
//! - structure: unique link and joint names, every joint's links exist, each link has at
//!   most one parent joint, and the links form one tree whose root is the link `body`;
//! - every number is finite; masses, lengths and radii are positive; effort, velocity,
//!   damping and friction are not negative; `lower <= upper`; movable joints have a
//!   non-zero axis;
//! - every link, including ones the spec does not use, has an `<inertial>` with a positive
//!   mass and a physically valid inertia tensor (positive definite, principal moments obey
//!   the triangle inequality): the rapier loader needs one on every link (docs/decisions.md §8),
//!   and the physics model reads this same file;
//! - for each leg `{L}` in `L1..L4 R1..R4`: revolute `{L}_beta` (`body` → `{L}_coxa`),
//!   revolute `{L}_alpha` (`{L}_coxa` → `{L}_leg`) with positive effort and velocity
//!   limits, fixed `{L}_foot_joint` (`{L}_leg` → `{L}_foot`), and exactly one `<sphere>`
//!   collision on `{L}_foot`.
//!
//! Links and joints beyond these (sensors, markers) are allowed. Links attached through
//! fixed joints are lumped into the mass of the body, coxa or leg link they hang from;
//! links behind any other extra movable joint are not part of the spec (their mass is
//! not counted).
//!
//! URDF `rpy` is roll, pitch, yaw about the fixed parent axes, R = Rz(yaw)·Ry(pitch)·Rx(roll);
//! nalgebra's `UnitQuaternion::from_euler_angles(roll, pitch, yaw)` is the same rotation
//! (tested in `frames`).
//!
//! Files: `read` (file or text to a checked [`RobotSpec`], the order of the checks),
//! `error` ([`UrdfError`]), `locate` (which element a parse error comes from), `tree`
//! (the robot indexed by name, its structure checked), `check` (its numbers checked),
//! `convert` (legs and lumped masses), `frames` (URDF poses as nalgebra types).
//! Dependencies run one way: read -> tree, locate; check, convert -> tree, frames;
//! all -> error.
//!
//! [`RobotSpec`]: crate::robot::RobotSpec

mod check;
mod convert;
mod error;
mod frames;
mod locate;
mod read;
mod tree;

pub use error::UrdfError;
pub use frames::isometry;
pub use read::{robot_from_file, robot_from_str, robot_spec};
