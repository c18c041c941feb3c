//! The virtual robot: the simulated servos ([`VirtualServos`]) behind a pseudo-terminal,
//! answering Protocol 2.0 as the 16 servos of a hardware map would, with fault injection
//! (lost, corrupted and delayed replies, an over-current, a bus that goes silent) so that
//! the controller's safety paths can be tested. Also the controller's side of a real
//! serial port ([`SerialLink`]).

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serialport::{SerialPort, TTYPort};

use crate::virtual_servos::VirtualServos;
use dynamixel_p2::{Decoder, Packet};
use gaitlab_core::body::Body;

/// Faults the virtual robot injects. Default: none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Faults {
    /// Probability that a reply is not sent.
    pub drop: f64,
    /// Probability that a reply is sent with one byte after the header flipped.
    pub corrupt: f64,
    /// Delay before each reply.
    pub delay: Duration,
    /// Sensor index of a joint whose Present Current reads over its limit.
    pub over_current: Option<usize>,
    /// Answer this many instruction packets, then nothing more (a dead bus).
    pub stop_after: Option<u64>,
}

impl Faults {
    /// Check ranges; the message names the flag.
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [("--drop", self.drop), ("--corrupt", self.corrupt)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{name} must be a probability in 0..=1, got {p}"));
            }
        }
        Ok(())
    }
}

/// What the virtual robot did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServeStats {
    pub instructions: u64,
    pub replies: u64,
    pub dropped: u64,
    pub corrupted: u64,
    pub undecodable: u64,
}

/// Why the virtual robot stopped.
#[derive(Debug, thiserror::Error)]
pub enum VirtualRobotError {
    #[error("pseudo-terminal: {0}")]
    Pty(#[from] serialport::Error),
    #[error("pseudo-terminal I/O: {0}")]
    Io(#[from] std::io::Error),
    #[error("body model: {0}")]
    Body(String),
}

/// A pseudo-terminal pair for the virtual robot: the master side to serve on, and the
/// path of the slave side for the controller to open. The slave stays open (else the
/// master reads EIO whenever no controller has it open) through a plain file handle:
/// serialport's own handle would hold an `flock` that keeps the controller's
/// `open_native` (which takes an exclusive one) from opening the port.
pub struct Pty {
    pub master: TTYPort,
    _slave: std::fs::File,
    pub path: String,
}

impl Pty {
    pub fn open() -> Result<Self, VirtualRobotError> {
        let (master, slave) = TTYPort::pair()?;
        let path = slave
            .name()
            .ok_or_else(|| std::io::Error::other("the pseudo-terminal has no name"))?;
        let keep = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)?;
        // Closing serialport's handle releases its lock; `keep` holds the slave open.
        drop(slave);
        Ok(Pty {
            master,
            _slave: keep,
            path,
        })
    }
}

/// Serve the servos on `port` until `stop` is set: decode instruction packets, answer,
/// inject `faults` with randomness from `seed`.
pub fn serve<B: Body, P: Read + Write + ?Sized>(
    port: &mut P,
    servos: &mut VirtualServos<B>,
    faults: &Faults,
    seed: u64,
    stop: &AtomicBool,
) -> Result<ServeStats, VirtualRobotError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    servos.inject_over_current(faults.over_current);
    let mut decoder = Decoder::new();
    let mut stats = ServeStats::default();
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        match port.read(&mut buf) {
            Ok(0) => continue,
            Ok(n) => decoder.push(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => continue,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.into()),
        }
        while let Some(next) = decoder.next_packet() {
            let p = match next {
                Ok(Packet::Instruction(p)) => p,
                Ok(Packet::Status(_)) => continue,
                Err(_) => {
                    stats.undecodable += 1;
                    continue;
                }
            };
            stats.instructions += 1;
            if faults.stop_after.is_some_and(|n| stats.instructions > n) {
                continue;
            }
            let replies = servos
                .handle(&p)
                .map_err(|e| VirtualRobotError::Body(e.to_string()))?;
            for r in replies {
                if rng.random_bool(faults.drop) {
                    stats.dropped += 1;
                    continue;
                }
                let mut bytes = r
                    .encode()
                    .map_err(|e| std::io::Error::other(e.to_string()))?;
                if rng.random_bool(faults.corrupt) {
                    let i = rng.random_range(4..bytes.len());
                    bytes[i] ^= 0x5A;
                    stats.corrupted += 1;
                }
                if !faults.delay.is_zero() {
                    std::thread::sleep(faults.delay);
                }
                port.write_all(&bytes)?;
                stats.replies += 1;
            }
            port.flush()?;
        }
    }
    Ok(stats)
}

/// A virtual robot serving on its own thread (tests, benchmarks): the pty path to open,
/// and a handle to stop it.
pub struct Background<B: Body> {
    pub path: String,
    stop: std::sync::Arc<AtomicBool>,
    thread: std::thread::JoinHandle<Result<(ServeStats, VirtualServos<B>), VirtualRobotError>>,
}

impl<B: Body + Send + 'static> Background<B> {
    /// Open a pty and serve `servos` on it with `faults` until [`Background::stop`].
    pub fn spawn(
        mut servos: VirtualServos<B>,
        faults: Faults,
        seed: u64,
    ) -> Result<Self, VirtualRobotError> {
        let pty = Pty::open()?;
        let path = pty.path.clone();
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            // The whole pty moves here, its slave handle too (a closure would capture only
            // `pty.master`, and the slave would close when `spawn` returns).
            let mut pty = pty;
            let stats = serve(&mut pty.master, &mut servos, &faults, seed, &flag)?;
            Ok((stats, servos))
        });
        Ok(Background { path, stop, thread })
    }

    /// Stop serving; what it did, and the servos as they were left.
    pub fn stop(self) -> Result<(ServeStats, VirtualServos<B>), VirtualRobotError> {
        self.stop.store(true, Ordering::Relaxed);
        self.thread
            .join()
            .map_err(|_| VirtualRobotError::Body("the virtual robot's thread panicked".into()))?
    }
}
