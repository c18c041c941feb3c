//! The paper's learning classifier system (Svinin, Yamada & Ueda 2001, §2, eqs 1-15)
//! and the one episode loop that drives any [`gaitlab_core::body::Body`] with it.

pub mod classifier;
pub mod episode;
pub mod sampling;

pub use classifier::{ClassifierParams, ClassifierSystem};
pub use episode::{run_episode, Mode};
