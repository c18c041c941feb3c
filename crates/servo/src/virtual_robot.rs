//! The virtual robot: the simulated servos ([`VirtualServos`]) behind a pseudo-terminal,
//! answering Protocol 2.0 as the 16 servos of a hardware map would, with fault injection
//! (lost, corrupted and delayed replies, an over-current, a bus that goes silent) so that
//! the controller's safety paths can be tested. Also the controller's side of a real
//! serial port ([`SerialLink`]).

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serialport::{SerialPort, TTYPort};

use crate::virtual_servos::{Bus, VirtualServos};
use dynamixel_p2::{Decoder, Packet};
use gaitlab_core::action::{Command, N_JOINTS};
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

/// How long a read of present values waits for a move the body is still simulating
/// before it is answered from the last state: well inside the controller's read timeout
/// (20 ms in the shipped map) even on a loaded machine, and long enough that the boat,
/// which moves in microseconds, answers with the new state as the servos would.
pub const MOVE_WAIT: Duration = Duration::from_millis(5);

/// Serve the servos on `port` until `stop` is set: decode instruction packets, answer,
/// inject `faults` with randomness from `seed`. The body moves on a thread of its own:
/// a read of present values that starts a move, or comes while one is under way, waits
/// at most [`MOVE_WAIT`] for it and is otherwise answered from the last state (the servos
/// are still on their way), so that a slow simulation never makes a reply miss the
/// controller's read timeout. Moves run in the order they were asked for.
pub fn serve<B: Body + Send, P: Read + Write + ?Sized>(
    port: &mut P,
    servos: &mut VirtualServos<B>,
    faults: &Faults,
    seed: u64,
    stop: &AtomicBool,
) -> Result<ServeStats, VirtualRobotError> {
    servos.inject_over_current(faults.over_current);
    let (bus, mover) = servos.split();
    std::thread::scope(|scope| {
        let (jobs, todo) = mpsc::channel::<Command>();
        let (done, results) = mpsc::channel::<Result<[f64; N_JOINTS], String>>();
        scope.spawn(move || {
            for command in todo {
                let r = mover.execute(&command).map_err(|e| e.to_string());
                if done.send(r).is_err() {
                    break;
                }
            }
        });
        let mut moving = Moving {
            jobs: Some(jobs),
            results,
            in_flight: VecDeque::new(),
        };
        let served = serve_bus(port, bus, &mut moving, faults, seed, stop);
        // Let the body finish what it was asked to do, so that its log is complete.
        moving.jobs = None;
        let finished = moving.settle(bus, None);
        let stats = served?;
        finished?;
        Ok(stats)
    })
}

/// The moves handed to the body's thread and not yet applied to the tables.
struct Moving {
    jobs: Option<mpsc::Sender<Command>>,
    results: mpsc::Receiver<Result<[f64; N_JOINTS], String>>,
    in_flight: VecDeque<Command>,
}

impl Moving {
    /// Hand `command` to the body.
    fn start(&mut self, command: Command) -> Result<(), VirtualRobotError> {
        let jobs = self.jobs.as_ref().expect("jobs open while serving");
        jobs.send(command)
            .map_err(|_| VirtualRobotError::Body("the body's thread stopped".into()))?;
        self.in_flight.push_back(command);
        Ok(())
    }

    /// Apply the moves the body finished to `bus`, waiting until `deadline` for the
    /// rest (`None`: until all are done).
    fn settle(
        &mut self,
        bus: &mut Bus,
        deadline: Option<Instant>,
    ) -> Result<(), VirtualRobotError> {
        while let Some(&command) = self.in_flight.front() {
            let r = match deadline {
                None => self.results.recv().map_err(|_| ()),
                Some(d) => {
                    let left = d.saturating_duration_since(Instant::now());
                    match self.results.recv_timeout(left) {
                        Ok(r) => Ok(r),
                        Err(mpsc::RecvTimeoutError::Timeout) => return Ok(()),
                        Err(mpsc::RecvTimeoutError::Disconnected) => Err(()),
                    }
                }
            };
            let q = r
                .map_err(|()| VirtualRobotError::Body("the body's thread stopped".into()))?
                .map_err(VirtualRobotError::Body)?;
            self.in_flight.pop_front();
            bus.moved(command, &q);
        }
        Ok(())
    }
}

fn serve_bus<P: Read + Write + ?Sized>(
    port: &mut P,
    bus: &mut Bus,
    moving: &mut Moving,
    faults: &Faults,
    seed: u64,
    stop: &AtomicBool,
) -> Result<ServeStats, VirtualRobotError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut decoder = Decoder::new();
    let mut stats = ServeStats::default();
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        // Moves finished meanwhile show in the next answer.
        moving.settle(bus, Some(Instant::now()))?;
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
            if let Some(command) = bus.move_needed(&p, moving.in_flight.back().copied()) {
                moving.start(command)?;
            }
            if Bus::reads_present(&p) && !moving.in_flight.is_empty() {
                moving.settle(bus, Some(Instant::now() + MOVE_WAIT))?;
            } else {
                moving.settle(bus, Some(Instant::now()))?;
            }
            let replies = bus.answer(&p);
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
