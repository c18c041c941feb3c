//! Why a rule set could not be vetted: the one error of the trials and the cycle screen.

use gaitlab_physics::PhysicsError;

/// Why a rule set could not be vetted.
#[derive(Debug, thiserror::Error)]
pub enum VetError {
    #[error("invalid vetting settings: {0}")]
    Settings(String),
    #[error("invalid rule set: {0}")]
    RuleSet(String),
    #[error(transparent)]
    Physics(#[from] PhysicsError),
}
