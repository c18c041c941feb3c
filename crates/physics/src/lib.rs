//! OCT1-b as a rapier3d rigid-body model loaded from the same URDF as the boat, a
//! [`gaitlab_core::body::Body`], and the `--set NAME=VALUE` overrides of the robot it
//! simulates.
//!
//! Modules: `params` (the settings), `overrides` (edits of the robot and the settings),
//! `spec` (the recipe: which robot, which overrides, which settings),
//! `urdf_prep` (the URDF made ready for rapier), `world` (a
//! fresh rapier world and the handles into it, in either joint formulation), `model` (the
//! simulation and its `Body` implementation), `trace` (frames within moves and the
//! links' geometry, for the 3D replay), `error`. No rapier type leaves the crate; the dependencies run one
//! way: model -> world, urdf_prep, overrides -> params, error.
//!
//! Public surface: [`PhysicsModel`], its settings, recipe, error and trace types at the
//! root; `overrides` (the `--set` names and rules) and `mjcf` (the MJCF export) stay
//! namespaces; the other modules are private.

#![warn(unreachable_pub)]

mod error;
pub mod mjcf;
mod model;
pub mod overrides;
mod params;
mod spec;
mod trace;
mod urdf_prep;
mod world;

pub use error::PhysicsError;
pub use model::{CommandOutcome, PhysicsModel};
pub use overrides::{OverrideError, Overrides};
pub use params::{JointModel, PhysicsParams};
pub use spec::{PhysicsInputs, PhysicsSpec};
pub use trace::{Frame, LinkGeometry, LinkPose, PlacedShape, Shape};
