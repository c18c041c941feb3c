//! Why the physics model could not be built or run.

use crate::overrides::OverrideError;
use gaitlab_core::urdf::UrdfError;

/// Why the physics model could not be built or run. `file` is the path or label of the URDF.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    #[error("invalid physics parameters: {message}")]
    Params { message: String },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Override(#[from] OverrideError),
    #[error("{file}: the rapier URDF loader rejected it: {message}")]
    Loader { file: String, message: String },
    #[error("{file}: {kind} `{name}` of the robot spec is not in the URDF loaded by rapier")]
    Missing {
        file: String,
        kind: &'static str,
        name: String,
    },
    #[error("{file}: link `{link}` has no sphere collider at the robot spec's foot centre")]
    NoFootSphere { file: String, link: String },
    #[error(
        "{file}: joint `{joint}` is not a one-degree-of-freedom joint in the rapier multibody"
    )]
    NotRevolute { file: String, joint: String },
    #[error("{file}: joint `{joint}` does not fit in one tree-shaped multibody")]
    NotATree { file: String, joint: String },
    #[error("{file}: the simulation diverged (non-finite state) at t = {time} s")]
    Diverged { file: String, time: f64 },
}
