//! Sixteen simulated Dynamixel X-series servos on one Protocol 2.0 bus: the servos of a
//! hardware map, each with a control table that Ping, Read, Write, Sync Read and Sync
//! Write address, their motion driven by a body model (the boat or the physics model).
//!
//! No I/O here: the virtual robot feeds decoded instruction packets to
//! [`VirtualServos::handle`] and sends back the status packets it returns. A new set of
//! goal positions is executed lazily, as one command of the body, when a present value
//! (position, velocity, current) is next read, so that sixteen single Writes and one Sync
//! Write give the same motion. Goal positions are mapped to the nearest Table 1 command:
//! the bodies know nothing else.
//!
//! [`VirtualServos::handle`] moves the body before it answers the read (in-memory links,
//! deterministic). The virtual robot on a pty instead splits the servos
//! (`VirtualServos::split`) into their control tables (`Bus`) and the body
//! (`Mover`), so that the body simulates on its own thread while the tables answer
//! reads from the last state, as real servos report where they are while they move
//! (docs/hardware.md, "The virtual robot's timing").

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::hardware::{HardwareMap, JointMap};
use dynamixel_p2::{
    x_series, ErrorCode, Instruction, InstructionPacket, StatusError, StatusPacket, BROADCAST_ID,
};
use gaitlab_core::action::{Command, LegAction, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::robot::RobotSpec;

/// Bytes of control table simulated: up to and including Present Position (132..136).
pub(crate) const TABLE_LEN: usize = 147;
/// Model number a Ping reports: the XM430-W210's (1030), whose current unit gaitlab uses.
pub const MODEL_NUMBER: u16 = 1030;
/// Firmware version a Ping reports.
pub(crate) const FIRMWARE_VERSION: u8 = 52;
/// Present Current of a servo holding its position, mA (a plausible no-load figure).
pub(crate) const HOLDING_CURRENT_MA: f64 = 60.0;

/// One simulated servo.
#[derive(Clone, Debug)]
struct Servo {
    id: u8,
    joint: JointMap,
    table: [u8; TABLE_LEN],
}

impl Servo {
    fn read(&self, address: u16, length: u16) -> Option<&[u8]> {
        let (a, n) = (usize::from(address), usize::from(length));
        self.table.get(a..a.checked_add(n)?)
    }

    fn write(&mut self, address: u16, data: &[u8]) -> bool {
        let a = usize::from(address);
        match a
            .checked_add(data.len())
            .and_then(|end| self.table.get_mut(a..end))
        {
            Some(slot) => {
                slot.copy_from_slice(data);
                true
            }
            None => false,
        }
    }

    fn u32_at(&self, address: u16) -> u32 {
        let a = usize::from(address);
        u32::from_le_bytes([
            self.table[a],
            self.table[a + 1],
            self.table[a + 2],
            self.table[a + 3],
        ])
    }

    fn set_bytes(&mut self, address: u16, bytes: &[u8]) {
        let a = usize::from(address);
        self.table[a..a + bytes.len()].copy_from_slice(bytes);
    }

    fn torque_on(&self) -> bool {
        self.table[usize::from(x_series::TORQUE_ENABLE)] != 0
    }
}

/// The servos of a hardware map, driven by `body`.
pub struct VirtualServos<B: Body> {
    bus: Bus,
    mover: Mover<B>,
}

/// The control tables of the servos, without the body: answers every packet from the
/// present state it holds, and says when goals changed so that the body must move.
pub(crate) struct Bus {
    /// Sensor order (the hardware map's joints in `RobotSpec::joint_names` order).
    servos: Vec<Servo>,
    /// Goal positions changed since the body last moved.
    pending: bool,
    /// Commands the body has executed, in order (what a test or `virtual-robot --log`
    /// compares with what the controller meant to send).
    executed: Vec<Command>,
    /// Joint (sensor index) whose Present Current reads over its limit (fault injection).
    over_current: Option<usize>,
}

/// The body behind the servos with the random stream its moves draw from.
pub(crate) struct Mover<B: Body> {
    body: B,
    rng: ChaCha8Rng,
}

impl<B: Body> Mover<B> {
    /// Execute one command of the body: the joint angles it ends in.
    pub(crate) fn execute(&mut self, command: &Command) -> Result<[f64; N_JOINTS], B::Error> {
        Ok(self.body.execute(command, &mut self.rng)?.joints_deg)
    }
}

/// Nearest Table 1 command to joint angles in sensor order (β, α per leg), degrees: per
/// leg the action code whose (β, α) is closest.
pub fn nearest_command(angles_deg: &[f64; N_JOINTS]) -> Command {
    let mut c = Command::STANDING;
    for leg in 0..N_LEGS {
        let (b, a) = (angles_deg[2 * leg], angles_deg[2 * leg + 1]);
        let mut best = (f64::INFINITY, LegAction::ForwardDown);
        for action in LegAction::ALL {
            let mut probe = Command::STANDING;
            probe.0[leg] = action;
            let q = probe.joint_angles_deg();
            let d = (q[2 * leg] - b).powi(2) + (q[2 * leg + 1] - a).powi(2);
            if d < best.0 {
                best = (d, action);
            }
        }
        c.0[leg] = best.1;
    }
    c
}

impl<B: Body> VirtualServos<B> {
    /// The servos of `map` (validated against `robot`), torque off, standing in
    /// `11111111` as `body` reports it after a reset.
    pub fn new(
        map: &HardwareMap,
        robot: &RobotSpec,
        mut body: B,
        seed: u64,
    ) -> Result<Self, B::Error> {
        let obs = body.reset(&Command::STANDING, Pose::default())?;
        let servos = map
            .joints_in_sensor_order(robot)
            .into_iter()
            .map(|j| Servo {
                id: j.id,
                joint: j.clone(),
                table: [0; TABLE_LEN],
            })
            .collect();
        let mut bus = Bus {
            servos,
            pending: false,
            executed: Vec::new(),
            over_current: None,
        };
        bus.set_present(&obs.joints_deg);
        for s in &mut bus.servos {
            let present = s.u32_at(x_series::PRESENT_POSITION);
            s.set_bytes(x_series::GOAL_POSITION, &present.to_le_bytes());
        }
        Ok(VirtualServos {
            bus,
            mover: Mover {
                body,
                rng: ChaCha8Rng::seed_from_u64(seed),
            },
        })
    }

    /// The control tables and the body apart, for a body that moves on another thread
    /// while the tables answer.
    pub(crate) fn split(&mut self) -> (&mut Bus, &mut Mover<B>) {
        (&mut self.bus, &mut self.mover)
    }

    /// Report a Present Current above its joint's limit on the servo of sensor index
    /// `joint` (the robot's over-current sensors, for tests).
    pub fn inject_over_current(&mut self, joint: Option<usize>) {
        self.bus.inject_over_current(joint);
    }

    /// Commands the body has executed since creation.
    pub fn moves(&self) -> u64 {
        self.bus.executed.len() as u64
    }

    /// The commands the body has executed since creation, in order (the reset that
    /// placed it in `11111111` not included).
    pub fn executed(&self) -> &[Command] {
        &self.bus.executed
    }

    /// The body (for its state in tests and logs).
    pub fn body(&self) -> &B {
        &self.mover.body
    }

    /// Whether any servo has torque on.
    pub fn any_torque_on(&self) -> bool {
        self.bus.any_torque_on()
    }

    /// Goal positions, ticks, sensor order.
    pub fn goal_ticks(&self) -> Vec<u32> {
        self.bus
            .servos
            .iter()
            .map(|s| s.u32_at(x_series::GOAL_POSITION))
            .collect()
    }

    /// Answer one instruction packet: the status packets to send, in order (none for a
    /// Sync Write or a packet addressed to no servo of the bus). A read of present values
    /// after new goals first moves the body there.
    pub fn handle(&mut self, p: &InstructionPacket) -> Result<Vec<StatusPacket>, B::Error> {
        if let Some(command) = self.bus.move_needed(p, None) {
            let q = self.mover.execute(&command)?;
            self.bus.moved(command, &q);
        }
        Ok(self.bus.answer(p))
    }
}

impl Bus {
    /// Report a Present Current above its joint's limit on the servo of sensor index
    /// `joint`.
    pub(crate) fn inject_over_current(&mut self, joint: Option<usize>) {
        self.over_current = joint;
        let present = self.present_angles();
        self.set_present(&present);
    }

    /// Whether any servo has torque on.
    pub(crate) fn any_torque_on(&self) -> bool {
        self.servos.iter().any(Servo::torque_on)
    }

    /// Whether `p` reads a present value (position, velocity, current): what a move of
    /// the body changes.
    pub(crate) fn reads_present(p: &InstructionPacket) -> bool {
        let present = x_series::PRESENT_CURRENT;
        let end = x_series::PRESENT_POSITION + x_series::PRESENT_POSITION_LEN;
        match &p.instruction {
            Instruction::Read { address, length }
            | Instruction::SyncRead {
                address, length, ..
            } => ranges_overlap(*address, *length, present, end - present),
            _ => false,
        }
    }

    /// Before answering `p`: the command the body must execute first, if `p` reads a
    /// present value and goals changed since the body last moved (then the change is
    /// taken). `headed`: the command a body still moving is executing (the last one
    /// handed to it and not yet [`Bus::moved`]); new goals that map to it are no new move.
    /// A servo without torque does not move; the body executes what the torque-on servos
    /// aim for, the others hold where they are.
    pub(crate) fn move_needed(
        &mut self,
        p: &InstructionPacket,
        headed: Option<Command>,
    ) -> Option<Command> {
        if !self.pending || !Self::reads_present(p) {
            return None;
        }
        self.pending = false;
        let now = self.present_angles();
        let mut goal = now;
        for (k, s) in self.servos.iter().enumerate() {
            if s.torque_on() {
                goal[k] = s.joint.from_ticks(s.u32_at(x_series::GOAL_POSITION));
            }
        }
        let command = nearest_command(&goal);
        match headed {
            Some(h) => (h != command).then_some(command),
            None => (goal != now).then_some(command),
        }
    }

    /// The body executed `command` and ended at `angles_deg` (sensor order): the present
    /// values now say so.
    pub(crate) fn moved(&mut self, command: Command, angles_deg: &[f64; N_JOINTS]) {
        self.executed.push(command);
        self.set_present(angles_deg);
    }

    /// Answer one instruction packet from the tables as they are: the status packets to
    /// send, in order (none for a Sync Write or a packet addressed to no servo of the
    /// bus).
    pub(crate) fn answer(&mut self, p: &InstructionPacket) -> Vec<StatusPacket> {
        let mut out = Vec::new();
        match &p.instruction {
            Instruction::Ping => {
                let mut params = MODEL_NUMBER.to_le_bytes().to_vec();
                params.push(FIRMWARE_VERSION);
                for s in self.servos.iter().filter(|s| addressed(p.id, s.id)) {
                    out.push(status(s.id, StatusError::OK, params.clone()));
                }
            }
            Instruction::Read { address, length } => {
                if let Some(i) = self.index_of(p.id) {
                    out.push(self.read_status(i, *address, *length));
                }
            }
            Instruction::Write { address, data } => {
                if let Some(i) = self.index_of(p.id) {
                    let ok = self.write(i, *address, data);
                    let error = if ok {
                        StatusError::OK
                    } else {
                        StatusError::new(false, ErrorCode::DataRangeError)
                    };
                    out.push(status(self.servos[i].id, error, Vec::new()));
                }
            }
            Instruction::SyncRead {
                address,
                length,
                ids,
            } => {
                for id in ids {
                    if let Some(i) = self.index_of(*id) {
                        out.push(self.read_status(i, *address, *length));
                    }
                }
            }
            Instruction::SyncWrite { address, data, .. } => {
                for (id, bytes) in data {
                    if let Some(i) = self.index_of(*id) {
                        self.write(i, *address, bytes);
                    }
                }
            }
            Instruction::Reboot => {
                if let Some(i) = self.index_of(p.id) {
                    self.servos[i].table[usize::from(x_series::TORQUE_ENABLE)] = 0;
                    out.push(status(self.servos[i].id, StatusError::OK, Vec::new()));
                }
            }
        }
        out
    }

    fn index_of(&self, id: u8) -> Option<usize> {
        self.servos.iter().position(|s| s.id == id)
    }

    fn read_status(&self, i: usize, address: u16, length: u16) -> StatusPacket {
        let s = &self.servos[i];
        match s.read(address, length) {
            Some(bytes) => status(s.id, StatusError::OK, bytes.to_vec()),
            None => status(
                s.id,
                StatusError::new(false, ErrorCode::DataRangeError),
                Vec::new(),
            ),
        }
    }

    fn write(&mut self, i: usize, address: u16, data: &[u8]) -> bool {
        let touches_goal = ranges_overlap(
            address,
            data.len() as u16,
            x_series::GOAL_POSITION,
            x_series::GOAL_POSITION_LEN,
        );
        let ok = self.servos[i].write(address, data);
        if ok && touches_goal {
            self.pending = true;
        }
        ok
    }

    fn present_angles(&self) -> [f64; N_JOINTS] {
        let mut q = [0.0; N_JOINTS];
        for (slot, s) in q.iter_mut().zip(&self.servos) {
            *slot = s.joint.from_ticks(s.u32_at(x_series::PRESENT_POSITION));
        }
        q
    }

    fn set_present(&mut self, angles_deg: &[f64; N_JOINTS]) {
        let over = self.over_current;
        for (k, (s, &deg)) in self.servos.iter_mut().zip(angles_deg).enumerate() {
            // The measured angle in ticks, kept on the servo's scale even just past a
            // limit (a joint may sag a fraction of a degree beyond it under load).
            let ticks = f64::from(s.joint.zero_offset_ticks)
                + s.joint.direction.sign() * deg / crate::hardware::DEG_PER_TICK;
            let ticks = ticks
                .round()
                .clamp(0.0, f64::from(x_series::MAX_POSITION_TICKS)) as u32;
            s.set_bytes(x_series::PRESENT_POSITION, &ticks.to_le_bytes());
            let ma = if over == Some(k) {
                f64::from(s.joint.current_limit_ma) + 100.0
            } else {
                HOLDING_CURRENT_MA
            };
            let raw = (ma / x_series::MILLIAMPS_PER_CURRENT_UNIT).round() as i16;
            s.set_bytes(x_series::PRESENT_CURRENT, &raw.to_le_bytes());
            s.set_bytes(x_series::PRESENT_VELOCITY, &0i32.to_le_bytes());
        }
    }
}

fn addressed(target: u8, id: u8) -> bool {
    target == id || target == BROADCAST_ID
}

fn status(id: u8, error: StatusError, params: Vec<u8>) -> StatusPacket {
    StatusPacket { id, error, params }
}

fn ranges_overlap(a: u16, a_len: u16, b: u16, b_len: u16) -> bool {
    let (a0, a1) = (u32::from(a), u32::from(a) + u32::from(a_len));
    let (b0, b1) = (u32::from(b), u32::from(b) + u32::from(b_len));
    a0 < b1 && b0 < a1
}
