//! OCT1-b on 16 Dynamixel X-series servos (Protocol 2.0) as a [`Body`]: the controller
//! side of the bus. A command is executed as its phases under the robot's controller
//! ([`Controller`], docs/transfer.md; one phase when simultaneous), starting from the
//! configuration last commanded (a reset, whose starting point is unknown, is one phase).
//! Every phase's targets are checked against the hardware map's limits before anything
//! is sent. Then, per phase: one Sync Write of the 16 goal positions (the phase's
//! Table 1 command); Sync Reads of the present positions until the servos are within
//! tolerance or the phase's move timeout. After the last phase, one Sync Read of present
//! current, velocity and position (addresses 126..136, contiguous). The measured angles
//! are the sensor vector X, as on the paper's robot. A present current over its joint's
//! limit, or a servo that does not answer after the map's retries, stops the robot:
//! torque off, an error naming the joint or servo.
//!
//! The bus runs every joint at the servos' full speed: a controller with a slower power
//! stroke (`stroke_speed` below 1) is refused when it is given to the robot, before any
//! byte is sent, rather than executed at a speed it was not vetted at.
//!
//! The bytes go through a [`Link`]: a serial port on hardware, or an in-memory bus in
//! tests ([`crate::link::LoopbackLink`]). Torque is switched off when the robot is dropped,
//! whatever the exit path (unless it never sent a byte, so never switched it on).

use std::time::{Duration, Instant};

use rand::RngCore;

use crate::hardware::{HardwareMap, JointMap, TargetError};
use crate::link::Link;
use dynamixel_p2::{
    x_series, DecodeError, Decoder, Instruction, InstructionPacket, Packet, StatusPacket,
    BROADCAST_ID,
};
use gaitlab_core::action::{Command, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::execution::Controller;
use gaitlab_core::robot::RobotSpec;

/// Why the robot stopped.
#[derive(Debug, thiserror::Error)]
pub enum SerialError {
    #[error("joint `{joint}`: target {degrees}° refused before sending: {source}")]
    Target {
        joint: String,
        degrees: f64,
        source: TargetError,
    },
    #[error("servo {id} (joint `{joint}`): {what}, after {attempts} attempts")]
    NoReply {
        id: u8,
        joint: String,
        what: String,
        attempts: u32,
    },
    #[error("joint `{joint}` (servo {id}): present current {milliamps:.0} mA over its limit of {limit} mA; torque switched off")]
    OverCurrent {
        joint: String,
        id: u8,
        milliamps: f64,
        limit: u32,
    },
    #[error("servo {id} (joint `{joint}`) reports an error: {error}")]
    Status {
        id: u8,
        joint: String,
        error: String,
    },
    /// The controller does not validate (the message names the field).
    #[error("{0}")]
    Controller(String),
    #[error("controller.stroke_speed = {speed}: the servo bus does not slow the stroke yet (every joint moves at the servos' full speed); only stroke_speed = 1 can be deployed")]
    StrokeSpeed { speed: f64 },
    #[error("serial link: {0}")]
    Io(#[from] std::io::Error),
    #[error("cannot encode a packet: {0}")]
    Encode(String),
}

/// One command cycle as the bus saw it (for the deployment's run log).
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    pub command: Command,
    /// The targets sent, one goal-position Sync Write each, in order (the command's
    /// phases; the last is the command).
    pub phases: Vec<Command>,
    /// Measured joint angles, degrees, sensor order.
    pub angles_deg: [f64; N_JOINTS],
    /// Present currents, mA, sensor order.
    pub currents_ma: [f64; N_JOINTS],
    /// Position polls until the targets were reached (or the timeout), all phases.
    pub polls: u32,
    /// The servos reached every phase's targets before its move timeout.
    pub reached: bool,
    /// Wall time of the cycle.
    pub duration: Duration,
}

/// Whether the bus can execute commands as `controller` does: it validates, and its
/// stroke runs at full speed (the bus sets no Profile Velocity, so every joint moves at
/// the servos' own speed; a slower stroke would be vetted and deployed differently).
pub fn check_controller(controller: &Controller) -> Result<(), SerialError> {
    controller.validate().map_err(SerialError::Controller)?;
    if controller.stroke_speed != 1.0 {
        return Err(SerialError::StrokeSpeed {
            speed: controller.stroke_speed,
        });
    }
    Ok(())
}

/// The robot on its servo bus.
pub struct SerialRobot<L: Link> {
    link: L,
    joints: Vec<JointMap>,
    tolerance_deg: f64,
    read_timeout: Duration,
    move_timeout: Duration,
    retries: u32,
    decoder: Decoder,
    torque: bool,
    cycles: Vec<Cycle>,
    retried: u32,
    controller: Controller,
    /// The configuration last commanded, where the next move's phases start; `None`
    /// before the first command and after a failed one (the servos may be anywhere).
    at: Option<Command>,
    /// Anything sent yet: a robot that sent nothing switched no torque on, and its drop
    /// sends nothing either (a refused controller leaves the bus untouched).
    sent_any: bool,
    /// Every servo read back torque off ([`SerialRobot::switch_off_and_confirm`]) and
    /// nothing switched it on since: the drop need not send the torque-off again.
    off_confirmed: bool,
}

impl<L: Link> SerialRobot<L> {
    /// The servos of `map` (validated against `robot`) on `link`, executing commands
    /// simultaneously (see [`SerialRobot::with_controller`]). Nothing is sent yet.
    pub fn new(map: &HardwareMap, robot: &RobotSpec, link: L) -> Self {
        SerialRobot {
            link,
            joints: map
                .joints_in_sensor_order(robot)
                .into_iter()
                .cloned()
                .collect(),
            tolerance_deg: map.position_tolerance_deg,
            read_timeout: Duration::from_millis(map.read_timeout_ms),
            move_timeout: Duration::from_millis(map.move_timeout_ms),
            retries: map.retries,
            decoder: Decoder::new(),
            torque: false,
            cycles: Vec::new(),
            retried: 0,
            controller: Controller::default(),
            at: None,
            sent_any: false,
            off_confirmed: false,
        }
    }

    /// The same robot executing commands as `controller` does. Refused, before any byte
    /// is sent, if the controller does not validate or slows the stroke (the bus cannot
    /// yet: see the module documentation).
    pub fn with_controller(mut self, controller: Controller) -> Result<Self, SerialError> {
        check_controller(&controller)?;
        self.controller = controller;
        Ok(self)
    }

    /// The controller commands are executed with.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The configuration last commanded (`None` before the first command and after a
    /// failed one).
    pub fn commanded(&self) -> Option<Command> {
        self.at
    }

    /// Every command cycle so far.
    pub fn cycles(&self) -> &[Cycle] {
        &self.cycles
    }

    /// Sync Reads repeated because a reply was lost or corrupted.
    pub fn retries_used(&self) -> u32 {
        self.retried
    }

    /// Whether torque is (as far as this side knows) on.
    pub fn torque_on(&self) -> bool {
        self.torque
    }

    /// The link, mutably (tests inject faults into a loopback).
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// Switch torque on or off on all 16 servos (one Sync Write).
    pub(crate) fn set_torque(&mut self, on: bool) -> Result<(), SerialError> {
        let data = self.joints.iter().map(|j| (j.id, vec![on as u8])).collect();
        if on {
            self.off_confirmed = false;
        }
        self.send(Instruction::SyncWrite {
            address: x_series::TORQUE_ENABLE,
            length: x_series::TORQUE_ENABLE_LEN,
            data,
        })?;
        self.torque = on;
        Ok(())
    }

    /// Switch torque off on every servo, then read Torque Enable back from each (one Sync
    /// Read of address 64, repeated for the servos still unconfirmed, and the torque-off
    /// written again if one still reads on, up to the map's retries): the IDs whose
    /// torque off could not be confirmed (no reply, or still on), in sensor order. Empty:
    /// every servo said its torque is off.
    pub fn switch_off_and_confirm(&mut self) -> Vec<u8> {
        let ids: Vec<u8> = self.joints.iter().map(|j| j.id).collect();
        let mut confirmed = vec![false; ids.len()];
        let mut write_off = true;
        for _ in 0..=self.retries {
            if write_off {
                // A failed write is seen in the read-back.
                let _ = self.set_torque(false);
                write_off = false;
            }
            let ask: Vec<u8> = ids
                .iter()
                .zip(&confirmed)
                .filter(|(_, c)| !**c)
                .map(|(id, _)| *id)
                .collect();
            if ask.is_empty() {
                break;
            }
            self.decoder.clear();
            let read = Instruction::SyncRead {
                address: x_series::TORQUE_ENABLE,
                length: x_series::TORQUE_ENABLE_LEN,
                ids: ask.clone(),
            };
            if self.send(read).is_err() {
                break;
            }
            let got = self.gather(&ask, x_series::TORQUE_ENABLE_LEN);
            for (k, reply) in got.replies.iter().enumerate() {
                match reply {
                    Some(p) if p[0] == 0 => confirmed[k] = true,
                    Some(_) => write_off = true,
                    None => {}
                }
            }
        }
        let unconfirmed: Vec<u8> = ids
            .iter()
            .zip(&confirmed)
            .filter(|(_, c)| !**c)
            .map(|(id, _)| *id)
            .collect();
        self.off_confirmed = unconfirmed.is_empty();
        unconfirmed
    }

    /// Torque off, reporting nothing: for exit paths that already carry an error.
    fn stop(&mut self) {
        let _ = self.set_torque(false);
    }

    fn send(&mut self, instruction: Instruction) -> Result<(), SerialError> {
        let bytes = InstructionPacket {
            id: BROADCAST_ID,
            instruction,
        }
        .encode()
        .map_err(|e| SerialError::Encode(e.to_string()))?;
        self.sent_any = true;
        self.link.send(&bytes)?;
        Ok(())
    }

    /// One Sync Read of `length` bytes at `address` from every servo, retried as the map
    /// says; the replies' parameters in sensor order. On failure the servo named is the
    /// one whose own reply was bad (a corrupted packet carrying its ID, a status error), or
    /// else the first that did not answer.
    fn sync_read(&mut self, address: u16, length: u16) -> Result<Vec<Vec<u8>>, SerialError> {
        let ids: Vec<u8> = self.joints.iter().map(|j| j.id).collect();
        let mut last = (0usize, String::new());
        for attempt in 0..=self.retries {
            if attempt > 0 {
                self.retried += 1;
            }
            self.decoder.clear();
            self.send(Instruction::SyncRead {
                address,
                length,
                ids: ids.clone(),
            })?;
            let got = self.gather(&ids, length);
            match got.failure() {
                None => return Ok(got.replies.into_iter().flatten().collect()),
                Some(missing) => last = missing,
            }
        }
        let (k, what) = last;
        Err(SerialError::NoReply {
            id: self.joints[k].id,
            joint: self.joints[k].name.clone(),
            what,
            attempts: self.retries + 1,
        })
    }

    /// Read the replies of one Sync Read of `length` bytes from the servos `ids` (in
    /// sensor order), until all answered or the bus was silent for a read timeout.
    fn gather(&mut self, ids: &[u8], length: u16) -> Gathered {
        let mut got = Gathered {
            replies: vec![None; ids.len()],
            problems: vec![None; ids.len()],
            other: None,
            names: ids
                .iter()
                .map(|&id| {
                    let joint = self.joints.iter().find(|j| j.id == id);
                    (id, joint.map_or(String::new(), |j| j.name.clone()))
                })
                .collect(),
        };
        let mut buf = [0u8; 512];
        let deadline = Instant::now() + self.read_timeout * ids.len() as u32;
        while got.replies.iter().any(Option::is_none) {
            while let Some(next) = self.decoder.next_packet() {
                match next {
                    Ok(Packet::Status(StatusPacket { id, error, params })) => {
                        if let Some(k) = ids.iter().position(|&i| i == id) {
                            if error.code() != dynamixel_p2::ErrorCode::None {
                                got.problems[k] = Some(format!("status error {error}"));
                            } else if params.len() == usize::from(length) {
                                got.replies[k] = Some(params);
                            } else {
                                got.problems[k] = Some(format!(
                                    "{} bytes in the reply, {length} asked",
                                    params.len()
                                ));
                            }
                        }
                    }
                    Ok(Packet::Instruction(_)) => {} // our own echo on a half-duplex bus
                    Err(e) => {
                        let what = format!("corrupted reply ({e})");
                        // The packet's own ID, as received: the servo it came from, if
                        // the ID itself survived.
                        match packet_id(&e).and_then(|id| ids.iter().position(|&i| i == id)) {
                            Some(k) => got.problems[k] = Some(what),
                            None => got.other = Some(what),
                        }
                    }
                }
            }
            if got.replies.iter().all(Option::is_some) {
                break;
            }
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            match self
                .link
                .receive(&mut buf, self.read_timeout.min(deadline - now))
            {
                // Silence for a whole read timeout: nothing more is coming.
                Ok(0) => break,
                Ok(n) => self.decoder.push(&buf[..n]),
                Err(e) => {
                    got.other = Some(format!("read failed ({e})"));
                    break;
                }
            }
        }
        got
    }

    fn positions_deg(&self, params: &[Vec<u8>], offset: usize) -> [f64; N_JOINTS] {
        let mut q = [0.0; N_JOINTS];
        for (k, (slot, p)) in q.iter_mut().zip(params).enumerate() {
            let raw = i32::from_le_bytes([p[offset], p[offset + 1], p[offset + 2], p[offset + 3]]);
            *slot =
                self.joints[k].from_ticks(raw.clamp(0, x_series::MAX_POSITION_TICKS as i32) as u32);
        }
        q
    }

    /// Move to `command` through `phases` (their targets, the last one `command`) and
    /// measure; see the module documentation.
    fn cycle(
        &mut self,
        command: &Command,
        phases: Vec<Command>,
    ) -> Result<Observation, SerialError> {
        let started = Instant::now();
        // Every phase's targets checked before anything is sent: a move refused half-way
        // would leave the robot in a configuration nobody vetted.
        let mut writes = Vec::with_capacity(phases.len());
        for phase in &phases {
            let targets = phase.joint_angles_deg();
            let mut goals = Vec::with_capacity(N_JOINTS);
            for (j, &deg) in self.joints.iter().zip(&targets) {
                let ticks = j.to_ticks(deg).map_err(|source| SerialError::Target {
                    joint: j.name.clone(),
                    degrees: deg,
                    source,
                })?;
                goals.push((j.id, ticks));
            }
            writes.push((targets, goals));
        }
        if !self.torque {
            self.set_torque(true)?;
        }
        let mut polls = 0;
        let mut reached = true;
        for (targets, goals) in &writes {
            let phase_started = Instant::now();
            self.send(Instruction::sync_write_u32(x_series::GOAL_POSITION, goals))?;
            // The next phase starts when this one's joints are on target, as on the
            // physics model; a phase that times out still hands over to the next.
            reached &= loop {
                let p =
                    self.sync_read(x_series::PRESENT_POSITION, x_series::PRESENT_POSITION_LEN)?;
                polls += 1;
                let q = self.positions_deg(&p, 0);
                if q.iter()
                    .zip(targets)
                    .all(|(a, b)| (a - b).abs() <= self.tolerance_deg)
                {
                    break true;
                }
                if phase_started.elapsed() >= self.move_timeout {
                    break false;
                }
            };
        }
        let span =
            x_series::PRESENT_POSITION + x_series::PRESENT_POSITION_LEN - x_series::PRESENT_CURRENT;
        let p = self.sync_read(x_series::PRESENT_CURRENT, span)?;
        let angles_deg = self.positions_deg(
            &p,
            usize::from(x_series::PRESENT_POSITION - x_series::PRESENT_CURRENT),
        );
        let mut currents_ma = [0.0; N_JOINTS];
        for (k, (slot, params)) in currents_ma.iter_mut().zip(&p).enumerate() {
            *slot = x_series::current_to_milliamps(i16::from_le_bytes([params[0], params[1]]));
            let j = &self.joints[k];
            if slot.abs() > f64::from(j.current_limit_ma) {
                let e = SerialError::OverCurrent {
                    joint: j.name.clone(),
                    id: j.id,
                    milliamps: slot.abs(),
                    limit: j.current_limit_ma,
                };
                self.stop();
                return Err(e);
            }
        }
        self.cycles.push(Cycle {
            command: *command,
            phases,
            angles_deg,
            currents_ma,
            polls,
            reached,
            duration: started.elapsed(),
        });
        let mut contacts = [false; N_LEGS];
        for (c, a) in contacts.iter_mut().zip(command.0) {
            *c = a.is_down();
        }
        Ok(Observation {
            joints_deg: angles_deg,
            // No pose sensor on the robot; the task's light input is configured apart.
            pose: None,
            // No foot sensors either: the commanded contacts.
            contacts,
            stable: true,
            margin: None,
        })
    }
}

impl<L: Link> SerialRobot<L> {
    /// Run one cycle; on failure stop (torque off) and forget the configuration.
    fn run(&mut self, command: &Command, phases: Vec<Command>) -> Result<Observation, SerialError> {
        let r = self.cycle(command, phases);
        match r {
            Ok(_) => self.at = Some(*command),
            Err(_) => {
                self.at = None;
                self.stop();
            }
        }
        r
    }
}

impl<L: Link> Body for SerialRobot<L> {
    type Error = SerialError;

    /// Torque on and move to `command`, in one phase (where the servos start is not
    /// known, so there is nothing to phase from); the pose is not sensed.
    fn reset(&mut self, command: &Command, _pose: Pose) -> Result<Observation, SerialError> {
        self.run(command, vec![*command])
    }

    /// Move to `command` as its phases from the configuration last commanded (one phase
    /// if there is none yet). The bus draws no random numbers.
    fn execute(
        &mut self,
        command: &Command,
        _rng: &mut dyn RngCore,
    ) -> Result<Observation, SerialError> {
        let phases = match self.at {
            Some(from) => self
                .controller
                .phases(&from, command)
                .into_iter()
                .map(|p| p.to)
                .collect(),
            None => vec![*command],
        };
        self.run(command, phases)
    }
}

impl<L: Link> Drop for SerialRobot<L> {
    fn drop(&mut self) {
        // Whatever the exit path: no servo is left holding torque (one that never heard
        // from this robot was not switched on by it, and one that read back torque off
        // needs no second word).
        if self.sent_any && !self.off_confirmed {
            self.stop();
        }
    }
}

/// The replies of one Sync Read, in the order of the IDs asked.
struct Gathered {
    replies: Vec<Option<Vec<u8>>>,
    /// What was wrong with a servo's own reply.
    problems: Vec<Option<String>>,
    /// What went wrong that names no servo asked (a packet whose ID was corrupted, a
    /// failed read).
    other: Option<String>,
    /// ID and joint name of each servo asked.
    names: Vec<(u8, String)>,
}

impl Gathered {
    /// `None` when every servo answered; else the servo to blame (the first missing one
    /// with a bad reply of its own, or else the first missing one) and what went wrong.
    fn failure(&self) -> Option<(usize, String)> {
        let missing = |k: &usize| self.replies[*k].is_none();
        let n = self.replies.len();
        let k = (0..n)
            .filter(missing)
            .find(|&k| self.problems[k].is_some())
            .or_else(|| (0..n).find(missing))?;
        let mut what = self.problems[k]
            .clone()
            .or_else(|| self.other.clone())
            .unwrap_or_else(|| "no reply within the read timeout".into());
        // A second servo in trouble is named too, not mixed into the first one's story.
        if let Some(j) = (0..n).filter(missing).find(|&j| j != k) {
            let (id, joint) = &self.names[j];
            what.push_str(&format!(
                "; no reply from servo {id} (joint `{joint}`) either{}",
                if (0..n).filter(missing).count() > 2 {
                    " and from others"
                } else {
                    ""
                }
            ));
        }
        Some((k, what))
    }
}

/// The ID field of a packet that failed to decode, as received (`None` when the bytes
/// were no packet at all).
fn packet_id(e: &DecodeError) -> Option<u8> {
    match e {
        DecodeError::BadHeader | DecodeError::SizeMismatch { .. } => None,
        DecodeError::ReservedId { id }
        | DecodeError::BadLength { id, .. }
        | DecodeError::BadCrc { id, .. }
        | DecodeError::Truncated { id, .. }
        | DecodeError::BadStuffing { id, .. }
        | DecodeError::UnknownInstruction { id, .. }
        | DecodeError::BadParams { id, .. }
        | DecodeError::WrongKind { id, .. } => Some(*id),
    }
}
