//! An in-memory link to the virtual servos, for tests and benchmarks without a port.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use dynamixel_p2::{Decoder, Packet};
use gaitlab_core::body::Body;

use super::Link;
use crate::virtual_servos::VirtualServos;

/// An in-memory link to [`VirtualServos`]: what is sent is decoded and answered at
/// once, the replies wait to be received. For tests and benchmarks without a port.
pub struct LoopbackLink<B: Body> {
    /// Shared, so that a test can look at the servos after the robot is dropped.
    pub servos: Arc<Mutex<VirtualServos<B>>>,
    decoder: Decoder,
    replies: VecDeque<u8>,
    /// Drop every n-th reply packet (0: none), to test retries.
    pub drop_every: u32,
    /// Drop this many of the next replies, to test a retry.
    pub drop_next: u32,
    sent_replies: u32,
}

impl<B: Body> LoopbackLink<B> {
    pub fn new(servos: Arc<Mutex<VirtualServos<B>>>) -> Self {
        LoopbackLink {
            servos,
            decoder: Decoder::new(),
            replies: VecDeque::new(),
            drop_every: 0,
            drop_next: 0,
            sent_replies: 0,
        }
    }
}

impl<B: Body> Link for LoopbackLink<B> {
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.decoder.push(bytes);
        while let Some(p) = self.decoder.next_packet() {
            let Ok(Packet::Instruction(p)) = p else {
                continue;
            };
            let answers = self
                .servos
                .lock()
                .map_err(|_| std::io::Error::other("virtual servos poisoned"))?
                .handle(&p)
                .map_err(|e| std::io::Error::other(e.to_string()))?;
            for s in answers {
                self.sent_replies += 1;
                if self.drop_next > 0 {
                    self.drop_next -= 1;
                    continue;
                }
                if self.drop_every > 0 && self.sent_replies % self.drop_every == 0 {
                    continue;
                }
                let bytes = s
                    .encode()
                    .map_err(|e| std::io::Error::other(e.to_string()))?;
                self.replies.extend(bytes);
            }
        }
        Ok(())
    }

    fn receive(&mut self, buf: &mut [u8], _timeout: Duration) -> std::io::Result<usize> {
        let n = buf.len().min(self.replies.len());
        for (slot, b) in buf.iter_mut().zip(self.replies.drain(..n)) {
            *slot = b;
        }
        Ok(n)
    }
}
