//! OCT1-b as a rapier3d rigid-body model loaded from the same URDF as the boat, a
//! [`gaitlab_core::body::Body`], and the `--set NAME=VALUE` overrides of the robot it
//! simulates.

pub mod overrides;
pub mod physics;
