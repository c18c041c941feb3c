//! The paper's learning classifier system (Svinin, Yamada & Ueda 2001, §2, eqs 1-15)
//! and the one episode loop that drives any [`gaitlab_core::body::Body`] with it.
//!
//! Public surface: the namespaces `classifier` (the system, its rules and parameters, and
//! the equations the tests check one by one) and `episode` (the loop and its [`Mode`]),
//! with [`ClassifierSystem`], [`ClassifierParams`], [`run_episode`] and [`Mode`] also at
//! the root; `sampling` (the Boltzmann draw) is crate-private.

#![warn(unreachable_pub)]

pub mod classifier;
pub mod episode;
mod sampling;

pub use classifier::{ClassifierParams, ClassifierSystem};
pub use episode::{run_episode, Mode};
