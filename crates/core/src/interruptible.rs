//! A [`Body`] wrapper that stops the episode loop once a flag is set (Ctrl-C or SIGTERM
//! in `gaitlab deploy`): the loop returns the error, the caller drops the body, and a
//! servo robot's `Drop` switches its torque off.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rand::RngCore;

use crate::action::Command;
use crate::body::{Body, Observation, Pose};

/// A body that stops with an error once `stop` is set (Ctrl-C): the episode loop ends,
/// the robot is dropped, its torque goes off.
pub struct Interruptible<B> {
    pub body: B,
    pub stop: Arc<AtomicBool>,
}

/// The error of an interrupted body.
#[derive(Debug, thiserror::Error)]
pub enum Interrupted<E: std::error::Error + 'static> {
    #[error("interrupted (Ctrl-C): torque switched off")]
    Stop,
    #[error(transparent)]
    Body(E),
}

impl<B: Body> Body for Interruptible<B> {
    type Error = Interrupted<B::Error>;

    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, Self::Error> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Interrupted::Stop);
        }
        self.body.reset(command, pose).map_err(Interrupted::Body)
    }

    fn execute(
        &mut self,
        command: &Command,
        rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Interrupted::Stop);
        }
        self.body.execute(command, rng).map_err(Interrupted::Body)
    }
}
