//! A [`Body`] wrapper that stops the episode loop once a flag is set (SIGINT or SIGTERM
//! in `gaitlab deploy`): the loop returns the error, and the caller switches the torque
//! off (and confirms it, on the servo bus). The flag does not say which signal set it,
//! so neither does the message.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rand::RngCore;

use crate::action::Command;
use crate::body::{Body, Observation, Pose};

/// A body that stops with an error once `stop` is set (a stop signal): the episode loop
/// ends before the next command is sent.
pub struct Interruptible<B> {
    pub body: B,
    pub stop: Arc<AtomicBool>,
}

/// The error of an interrupted body.
#[derive(Debug, thiserror::Error)]
pub enum Interrupted<E: std::error::Error + 'static> {
    #[error("interrupted by a stop signal (SIGINT or SIGTERM)")]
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
