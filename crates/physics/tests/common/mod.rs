//! What the physics model's tests share: the embedded OCT1-b with the default
//! parameters, a command from its eight digits, and the seeded random stream.
#![allow(dead_code)] // each test crate uses its own subset

use gaitlab_core::action::Command;
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::robot::RobotSpec;
use gaitlab_physics::{PhysicsModel, PhysicsParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub fn model() -> PhysicsModel {
    PhysicsModel::new(
        &RobotSpec::oct1b(),
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        PhysicsParams::default(),
    )
    .expect("the embedded URDF loads")
}

pub fn cmd(s: &str) -> Command {
    s.parse().expect("a valid command")
}

pub fn rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0)
}
