//! The byte links a controller talks to the servo bus through: a real serial port, an
//! in-memory loopback to the virtual servos, and a dry run that prints every packet.

use std::time::Duration;

mod dry_run;
mod loopback;
mod serial;

pub use dry_run::DryRunLink;
pub use loopback::LoopbackLink;
pub use serial::SerialLink;

/// A byte link to the servo bus.
pub trait Link {
    /// Send bytes (one or more encoded packets).
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()>;
    /// Receive what has arrived, waiting at most `timeout` for the first byte; `Ok(0)`
    /// when nothing came.
    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize>;
}
