//! A pure (no I/O) codec for ROBOTIS **Dynamixel Protocol 2.0**, the serial protocol of the
//! X-series servos, for both ends of the bus: the controller encodes instructions and
//! decodes statuses, a virtual robot the other way round.
//!
//! Reference: the ROBOTIS e-Manual, <https://emanual.robotis.com/docs/en/dxl/protocol2/>
//! (its example packets are the byte-exact vectors of `tests/dynamixel_codec.rs`).
//!
//! A packet on the wire:
//!
//! ```text
//! FF FF FD 00 | ID | LEN_L LEN_H | INST | [ERR] PARAM… | CRC_L CRC_H
//!   header          LEN = bytes from INST to CRC_H        CRC-16 of header..last param
//! ```
//!
//! * ID 0..=252; 0xFE is broadcast; 0xFD and 0xFF are never IDs (they would alias the
//!   header).
//! * Instruction, (error byte of a status) and parameters are **byte-stuffed**: every
//!   `FF FF FD` gets an extra `FD` (so the header can never occur inside a packet); LEN
//!   and CRC count the stuffed bytes. The CRC itself is not stuffed.
//! * CRC-16: polynomial 0x8005, initial value 0, no reflection, no final XOR
//!   (`CRC-16/UMTS`), little-endian on the wire.
//! * A status packet is instruction 0x55, then an error byte (see [`StatusError`]), then
//!   parameters.
//!
//! [`Decoder`] reassembles packets from an arbitrary byte stream and resynchronises on the
//! next header after any error; [`Packet::decode`] decodes exactly one packet from a slice.
//! [`x_series`] holds the control-table addresses and unit conversions gaitlab needs.

use std::fmt;

/// The four bytes every packet starts with (three header bytes and the reserved 0x00).
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// The broadcast ID: every servo executes the instruction.
pub const BROADCAST_ID: u8 = 0xFE;
/// The largest LEN field accepted, by the decoder and by the encoder (so every packet this
/// module encodes, it also decodes). The e-Manual sets no limit; the ROBOTIS SDK's
/// Protocol 2.0 packet buffers are 1 KiB. gaitlab's 16 servos need under 100 bytes.
pub const MAX_LEN: u16 = 1024;
/// Bytes before the instruction: header, ID, LEN.
const PREFIX: usize = 7;

/// Instruction codes (the INST byte).
pub mod code {
    /// Ping: is the device there (status parameters: model number LE, firmware version).
    pub const PING: u8 = 0x01;
    /// Read `length` bytes from `address`.
    pub const READ: u8 = 0x02;
    /// Write bytes at `address`.
    pub const WRITE: u8 = 0x03;
    /// Reboot the device.
    pub const REBOOT: u8 = 0x08;
    /// The instruction byte of every status packet.
    pub const STATUS: u8 = 0x55;
    /// Read the same address range from several devices; each replies in ID order.
    pub const SYNC_READ: u8 = 0x82;
    /// Write the same address range of several devices, each its own data; no reply.
    pub const SYNC_WRITE: u8 = 0x83;
}

const CRC16: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_UMTS);

/// The Protocol 2.0 CRC-16 (poly 0x8005, init 0, unreflected, no final XOR) of `bytes`.
/// On the wire it covers the (stuffed) packet from the header to the last parameter.
pub fn crc16(bytes: &[u8]) -> u16 {
    CRC16.checksum(bytes)
}

/// Appends bytes to a packet under construction, inserting the stuffing `FD` after every
/// `FF FF FD` of the raw data.
struct Stuffer<'a> {
    out: &'a mut Vec<u8>,
    /// The last two raw (unstuffed) bytes.
    window: [u8; 2],
}

impl<'a> Stuffer<'a> {
    fn new(out: &'a mut Vec<u8>) -> Self {
        Stuffer {
            out,
            window: [0, 0],
        }
    }

    fn push(&mut self, b: u8) {
        self.out.push(b);
        if b == 0xFD && self.window == [0xFF, 0xFF] {
            self.out.push(0xFD);
        }
        self.window = [self.window[1], b];
    }

    fn extend(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push(b);
        }
    }
}

/// Byte stuffing of an instruction/error/parameter area: every `FF FF FD` is followed by
/// an extra `FD`. Patterns are found in the raw bytes only, so `FF FF FD FD` becomes
/// `FF FF FD FD FD`. The bytes before the area (LEN) and after it (CRC) are not part of it.
pub fn stuff(raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(raw.len() + raw.len() / 3);
    Stuffer::new(&mut out).extend(raw);
    out
}

/// Byte stuffing that [`unstuff`] cannot undo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("byte stuffing broken: FF FF FD not followed by the stuffing FD at offset {offset}")]
pub struct StuffingError {
    /// Offset in the stuffed bytes where the stuffing `FD` was due.
    pub offset: usize,
}

/// Undoes [`stuff`]: removes the `FD` that must follow every `FF FF FD`. A missing one
/// (which a conforming sender never produces) is an error, so that
/// `stuff(&unstuff(s)?) == s` always holds.
pub fn unstuff(stuffed: &[u8]) -> Result<Vec<u8>, StuffingError> {
    let mut out = Vec::with_capacity(stuffed.len());
    unstuff_into(stuffed, &mut out)?;
    Ok(out)
}

fn unstuff_into(stuffed: &[u8], out: &mut Vec<u8>) -> Result<(), StuffingError> {
    out.clear();
    let mut window = [0u8, 0u8];
    let mut i = 0;
    while i < stuffed.len() {
        let b = stuffed[i];
        out.push(b);
        i += 1;
        if b == 0xFD && window == [0xFF, 0xFF] {
            if stuffed.get(i) != Some(&0xFD) {
                return Err(StuffingError { offset: i });
            }
            i += 1;
        }
        window = [window[1], b];
    }
    Ok(())
}

/// An instruction of an instruction packet (the subset gaitlab uses).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Instruction {
    /// 0x01, no parameters.
    Ping,
    /// 0x02: read `length` bytes of the control table from `address`.
    Read { address: u16, length: u16 },
    /// 0x03: write `data` to the control table at `address`.
    Write { address: u16, data: Vec<u8> },
    /// 0x08, no parameters.
    Reboot,
    /// 0x82: each device of `ids` replies with `length` bytes from `address`, in the order
    /// of `ids`. Sent to [`BROADCAST_ID`].
    SyncRead {
        address: u16,
        length: u16,
        ids: Vec<u8>,
    },
    /// 0x83: writes `length` bytes at `address` of each `(id, data)`; every `data` must be
    /// `length` bytes long. Sent to [`BROADCAST_ID`]; nobody replies.
    SyncWrite {
        address: u16,
        length: u16,
        data: Vec<(u8, Vec<u8>)>,
    },
}

impl Instruction {
    /// The INST byte.
    pub fn code(&self) -> u8 {
        match self {
            Instruction::Ping => code::PING,
            Instruction::Read { .. } => code::READ,
            Instruction::Write { .. } => code::WRITE,
            Instruction::Reboot => code::REBOOT,
            Instruction::SyncRead { .. } => code::SYNC_READ,
            Instruction::SyncWrite { .. } => code::SYNC_WRITE,
        }
    }

    /// A Sync Write of one little-endian `u32` per servo (e.g. Goal Position).
    pub fn sync_write_u32(address: u16, values: &[(u8, u32)]) -> Instruction {
        Instruction::SyncWrite {
            address,
            length: 4,
            data: values
                .iter()
                .map(|&(id, v)| (id, v.to_le_bytes().to_vec()))
                .collect(),
        }
    }

    fn write_params(&self, out: &mut Stuffer<'_>) -> Result<(), EncodeError> {
        match self {
            Instruction::Ping | Instruction::Reboot => {}
            Instruction::Read { address, length } => {
                out.extend(&address.to_le_bytes());
                out.extend(&length.to_le_bytes());
            }
            Instruction::Write { address, data } => {
                out.extend(&address.to_le_bytes());
                out.extend(data);
            }
            Instruction::SyncRead {
                address,
                length,
                ids,
            } => {
                out.extend(&address.to_le_bytes());
                out.extend(&length.to_le_bytes());
                out.extend(ids);
            }
            Instruction::SyncWrite {
                address,
                length,
                data,
            } => {
                out.extend(&address.to_le_bytes());
                out.extend(&length.to_le_bytes());
                for (id, bytes) in data {
                    if bytes.len() != usize::from(*length) {
                        return Err(EncodeError::SyncWriteLength {
                            id: *id,
                            length: *length,
                            found: bytes.len(),
                        });
                    }
                    out.push(*id);
                    out.extend(bytes);
                }
            }
        }
        Ok(())
    }

    /// Parses the (unstuffed) parameters of instruction `code`.
    fn parse(id: u8, code: u8, p: &[u8]) -> Result<Instruction, DecodeError> {
        let bad = || DecodeError::BadParams {
            id,
            code,
            found: p.len(),
        };
        let u16_at = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        Ok(match code {
            code::PING if p.is_empty() => Instruction::Ping,
            code::REBOOT if p.is_empty() => Instruction::Reboot,
            code::READ if p.len() == 4 => Instruction::Read {
                address: u16_at(0),
                length: u16_at(2),
            },
            code::WRITE if p.len() >= 2 => Instruction::Write {
                address: u16_at(0),
                data: p[2..].to_vec(),
            },
            code::SYNC_READ if p.len() >= 4 => Instruction::SyncRead {
                address: u16_at(0),
                length: u16_at(2),
                ids: p[4..].to_vec(),
            },
            code::SYNC_WRITE if p.len() >= 4 => {
                let length = u16_at(2);
                let stride = usize::from(length) + 1;
                let entries = &p[4..];
                if entries.len() % stride != 0 {
                    return Err(bad());
                }
                Instruction::SyncWrite {
                    address: u16_at(0),
                    length,
                    data: entries
                        .chunks_exact(stride)
                        .map(|c| (c[0], c[1..].to_vec()))
                        .collect(),
                }
            }
            code::PING
            | code::REBOOT
            | code::READ
            | code::WRITE
            | code::SYNC_READ
            | code::SYNC_WRITE => return Err(bad()),
            _ => return Err(DecodeError::UnknownInstruction { id, code }),
        })
    }
}

/// A packet from the controller to one device (or [`BROADCAST_ID`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InstructionPacket {
    pub id: u8,
    pub instruction: Instruction,
}

impl InstructionPacket {
    /// The packet on the wire (stuffed, with LEN and CRC).
    pub fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        let mut out = Vec::new();
        self.encode_into(&mut out)?;
        Ok(out)
    }

    /// Appends the encoded packet to `out` (on error `out` is left as it was).
    pub fn encode_into(&self, out: &mut Vec<u8>) -> Result<(), EncodeError> {
        encode_frame(self.id, out, |s| {
            s.push(self.instruction.code());
            self.instruction.write_params(s)
        })
    }

    /// Decodes exactly one instruction packet (see [`Packet::decode`]).
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        match Packet::decode(bytes)? {
            Packet::Instruction(p) => Ok(p),
            Packet::Status(s) => Err(DecodeError::WrongKind {
                id: s.id,
                code: code::STATUS,
                expected: "an instruction",
            }),
        }
    }
}

/// The error number (low 7 bits of a status's error byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// 0: the instruction was processed.
    None,
    /// 1: failed to process the instruction packet.
    ResultFail,
    /// 2: undefined instruction, or Action without Reg Write.
    InstructionError,
    /// 3: the CRC of the instruction packet did not match.
    CrcError,
    /// 4: the value is outside the address's minimum/maximum.
    DataRangeError,
    /// 5: fewer bytes than the address's data length.
    DataLengthError,
    /// 6: the value is outside a limit (e.g. Position Limit).
    DataLimitError,
    /// 7: read-only/write-only/undefined address, or EEPROM written with torque on.
    AccessError,
    /// 8..=127: not defined by the e-Manual.
    Unknown(u8),
}

impl ErrorCode {
    /// The code of an error number; only the low 7 bits of `number` count.
    pub fn from_number(number: u8) -> ErrorCode {
        match number & 0x7F {
            0 => ErrorCode::None,
            1 => ErrorCode::ResultFail,
            2 => ErrorCode::InstructionError,
            3 => ErrorCode::CrcError,
            4 => ErrorCode::DataRangeError,
            5 => ErrorCode::DataLengthError,
            6 => ErrorCode::DataLimitError,
            7 => ErrorCode::AccessError,
            n => ErrorCode::Unknown(n),
        }
    }

    /// The error number, 0..=127.
    pub fn number(self) -> u8 {
        match self {
            ErrorCode::None => 0,
            ErrorCode::ResultFail => 1,
            ErrorCode::InstructionError => 2,
            ErrorCode::CrcError => 3,
            ErrorCode::DataRangeError => 4,
            ErrorCode::DataLengthError => 5,
            ErrorCode::DataLimitError => 6,
            ErrorCode::AccessError => 7,
            ErrorCode::Unknown(n) => n & 0x7F,
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorCode::None => f.write_str("no error"),
            ErrorCode::ResultFail => f.write_str("result fail"),
            ErrorCode::InstructionError => f.write_str("instruction error"),
            ErrorCode::CrcError => f.write_str("CRC error"),
            ErrorCode::DataRangeError => f.write_str("data range error"),
            ErrorCode::DataLengthError => f.write_str("data length error"),
            ErrorCode::DataLimitError => f.write_str("data limit error"),
            ErrorCode::AccessError => f.write_str("access error"),
            ErrorCode::Unknown(n) => write!(f, "unknown error {n}"),
        }
    }
}

/// The error byte of a status packet: bit 7 is the hardware alert (see the device's
/// Hardware Error Status, address 70), bits 0..=6 the [`ErrorCode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StatusError(pub u8);

impl StatusError {
    /// No alert, no error.
    pub const OK: StatusError = StatusError(0);

    pub fn new(alert: bool, code: ErrorCode) -> StatusError {
        StatusError((u8::from(alert) << 7) | code.number())
    }

    /// Bit 7: the device has a hardware problem.
    pub fn alert(self) -> bool {
        self.0 & 0x80 != 0
    }

    /// Bits 0..=6: how processing the instruction went.
    pub fn code(self) -> ErrorCode {
        ErrorCode::from_number(self.0)
    }
}

impl fmt::Display for StatusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.code())?;
        if self.alert() {
            f.write_str(" (hardware alert)")?;
        }
        Ok(())
    }
}

/// A packet from a device to the controller.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StatusPacket {
    pub id: u8,
    pub error: StatusError,
    /// E.g. the bytes read, little-endian multi-byte values.
    pub params: Vec<u8>,
}

impl StatusPacket {
    /// The packet on the wire (stuffed, with LEN and CRC).
    pub fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        let mut out = Vec::new();
        self.encode_into(&mut out)?;
        Ok(out)
    }

    /// Appends the encoded packet to `out` (on error `out` is left as it was).
    pub fn encode_into(&self, out: &mut Vec<u8>) -> Result<(), EncodeError> {
        encode_frame(self.id, out, |s| {
            s.push(code::STATUS);
            s.push(self.error.0);
            s.extend(&self.params);
            Ok(())
        })
    }

    /// Decodes exactly one status packet (see [`Packet::decode`]).
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        match Packet::decode(bytes)? {
            Packet::Status(s) => Ok(s),
            Packet::Instruction(p) => Err(DecodeError::WrongKind {
                id: p.id,
                code: p.instruction.code(),
                expected: "a status",
            }),
        }
    }
}

/// Header, ID and LEN placeholder, the stuffed body written by `body`, then LEN and CRC.
fn encode_frame(
    id: u8,
    out: &mut Vec<u8>,
    body: impl FnOnce(&mut Stuffer<'_>) -> Result<(), EncodeError>,
) -> Result<(), EncodeError> {
    if id == 0xFD || id == 0xFF {
        return Err(EncodeError::ReservedId { id });
    }
    let start = out.len();
    out.extend_from_slice(&HEADER);
    out.extend_from_slice(&[id, 0, 0]);
    if let Err(e) = body(&mut Stuffer::new(out)) {
        out.truncate(start);
        return Err(e);
    }
    let length = out.len() - start - PREFIX + 2;
    if length > usize::from(MAX_LEN) {
        out.truncate(start);
        return Err(EncodeError::TooLong { id, length });
    }
    out[start + 5..start + 7].copy_from_slice(&(length as u16).to_le_bytes());
    let crc = crc16(&out[start..]);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(())
}

/// Either kind of packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Packet {
    Instruction(InstructionPacket),
    Status(StatusPacket),
}

impl Packet {
    /// The packet's ID.
    pub fn id(&self) -> u8 {
        match self {
            Packet::Instruction(p) => p.id,
            Packet::Status(s) => s.id,
        }
    }

    /// The packet on the wire.
    pub fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        match self {
            Packet::Instruction(p) => p.encode(),
            Packet::Status(s) => s.encode(),
        }
    }

    /// Decodes exactly one packet: `bytes` must start with the header and end with the
    /// CRC. Whenever this succeeds, `encode` gives back `bytes` exactly.
    pub fn decode(bytes: &[u8]) -> Result<Packet, DecodeError> {
        if bytes.len() < 4 || bytes[..4] != HEADER {
            return Err(DecodeError::BadHeader);
        }
        if bytes.len() < PREFIX {
            return Err(DecodeError::SizeMismatch {
                need: PREFIX,
                have: bytes.len(),
            });
        }
        let (_, length) = check_prefix(bytes)?;
        let need = PREFIX + usize::from(length);
        if bytes.len() != need {
            return Err(DecodeError::SizeMismatch {
                need,
                have: bytes.len(),
            });
        }
        decode_frame(bytes, &mut Vec::new())
    }
}

/// Checks ID and LEN of a buffer that starts with a header and has ≥ 7 bytes.
fn check_prefix(bytes: &[u8]) -> Result<(u8, u16), DecodeError> {
    let id = bytes[4];
    let length = u16::from_le_bytes([bytes[5], bytes[6]]);
    if id == 0xFD || id == 0xFF {
        return Err(DecodeError::ReservedId { id });
    }
    if !(3..=MAX_LEN).contains(&length) {
        return Err(DecodeError::BadLength { id, length });
    }
    Ok((id, length))
}

/// CRC check, unstuffing and parsing of a complete frame whose prefix passed
/// [`check_prefix`]. `scratch` is reused for unstuffing.
fn decode_frame(frame: &[u8], scratch: &mut Vec<u8>) -> Result<Packet, DecodeError> {
    let id = frame[4];
    let crc_at = frame.len() - 2;
    let found = u16::from_le_bytes([frame[crc_at], frame[crc_at + 1]]);
    let expected = crc16(&frame[..crc_at]);
    if expected != found {
        return Err(DecodeError::BadCrc {
            id,
            expected,
            found,
        });
    }
    let stuffed = &frame[PREFIX..crc_at];
    let body = if stuffed.contains(&0xFD) {
        unstuff_into(stuffed, scratch).map_err(|e| DecodeError::BadStuffing {
            id,
            offset: e.offset,
        })?;
        &scratch[..]
    } else {
        stuffed
    };
    let (code, params) = (body[0], &body[1..]);
    if code == code::STATUS {
        let Some((&error, params)) = params.split_first() else {
            return Err(DecodeError::BadParams { id, code, found: 0 });
        };
        return Ok(Packet::Status(StatusPacket {
            id,
            error: StatusError(error),
            params: params.to_vec(),
        }));
    }
    Instruction::parse(id, code, params)
        .map(|instruction| Packet::Instruction(InstructionPacket { id, instruction }))
}

/// Why a packet could not be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    #[error("ID {id:#04x} is reserved (0xFD and 0xFF alias the header)")]
    ReservedId { id: u8 },
    #[error("packet for ID {id} would have LEN {length}, more than MAX_LEN {MAX_LEN}")]
    TooLong { id: u8, length: usize },
    #[error(
        "Sync Write entry for ID {id} has {found} bytes, the packet's data length is {length}"
    )]
    SyncWriteLength { id: u8, length: u16, found: usize },
}

/// Why bytes could not be decoded. `id` is the packet's ID field as received.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// One-shot decoding only: the slice does not start with `FF FF FD 00`.
    #[error("not a packet: the bytes do not start with the header FF FF FD 00")]
    BadHeader,
    /// One-shot decoding only: the slice is not exactly one packet long.
    #[error("the packet needs exactly {need} bytes, the slice has {have}")]
    SizeMismatch { need: usize, have: usize },
    #[error("ID {id:#04x} is reserved (0xFD and 0xFF are not IDs)")]
    ReservedId { id: u8 },
    #[error("ID {id}: LEN {length} is outside 3..={MAX_LEN}")]
    BadLength { id: u8, length: u16 },
    /// `expected` is computed over the bytes received, `found` is the packet's CRC field.
    #[error("ID {id}: CRC mismatch: computed {expected:#06x}, the packet says {found:#06x}")]
    BadCrc { id: u8, expected: u16, found: u16 },
    /// A new header began inside the packet's stuffed area (where stuffing rules it out):
    /// the packet was cut short after `received` bytes.
    #[error(
        "ID {id}: packet truncated: LEN {length}, but a new header follows after {received} bytes"
    )]
    Truncated {
        id: u8,
        length: u16,
        received: usize,
    },
    /// `offset` is counted from the instruction byte.
    #[error("ID {id}: byte stuffing broken: FF FF FD not followed by FD at offset {offset}")]
    BadStuffing { id: u8, offset: usize },
    #[error("ID {id}: unknown instruction {code:#04x}")]
    UnknownInstruction { id: u8, code: u8 },
    /// `found` counts parameter bytes after the instruction byte (a status's error byte
    /// included).
    #[error("ID {id}: instruction {code:#04x} cannot have {found} parameter bytes")]
    BadParams { id: u8, code: u8, found: usize },
    /// `InstructionPacket::decode` got a status or `StatusPacket::decode` an instruction.
    #[error("ID {id}: expected {expected} packet, got instruction {code:#04x}")]
    WrongKind {
        id: u8,
        code: u8,
        expected: &'static str,
    },
}

/// Position of the first header in `bytes`.
fn find_header(bytes: &[u8]) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = bytes[from..].iter().position(|&b| b == 0xFF) {
        let at = from + i;
        if bytes.len() - at < 4 {
            return None;
        }
        if bytes[at..at + 4] == HEADER {
            return Some(at);
        }
        from = at + 1;
    }
    None
}

/// Length of the longest suffix of `bytes` that is a proper prefix of the header.
fn partial_header_len(bytes: &[u8]) -> usize {
    (1..=3)
        .rev()
        .find(|&n| bytes.ends_with(&HEADER[..n]))
        .unwrap_or(0)
}

/// A streaming decoder: [`push`](Decoder::push) bytes as they arrive, then call
/// [`next_packet`](Decoder::next_packet) until it returns `None`.
///
/// It skips bytes until a header, waits for the whole packet, checks ID, LEN
/// (3..=[`MAX_LEN`]) and CRC, unstuffs and parses. After a framing error (reserved ID,
/// bad LEN, bad CRC) it skips one byte and searches for the next header; a packet whose
/// stuffed area contains a new header is reported [`DecodeError::Truncated`] at once and
/// decoding resumes at that header, so a cut-off packet does not swallow the next one.
/// A packet with a good CRC but unknown or malformed contents is consumed whole.
///
/// Every `Some` consumes at least one byte, so draining terminates; after draining,
/// at most `7 + MAX_LEN` bytes (an incomplete packet) stay buffered.
#[derive(Debug, Default, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    /// Start of the unconsumed bytes in `buf`.
    pos: usize,
    /// Relative to `pos`: header positions before this were already searched for in the
    /// stuffed area of the packet at `pos` (0: nothing searched yet).
    scanned: usize,
    /// Unstuffing buffer.
    scratch: Vec<u8>,
    discarded: u64,
}

impl Decoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.pos > 0 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes received and not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Bytes skipped so far as not part of any decoded packet (garbage before headers,
    /// and the bytes skipped to resynchronise after errors).
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Drops everything buffered (e.g. after a bus timeout).
    pub fn clear(&mut self) {
        self.discarded += self.buffered() as u64;
        self.buf.clear();
        self.pos = 0;
        self.scanned = 0;
    }

    fn skip(&mut self, n: usize) {
        self.pos += n;
        self.discarded += n as u64;
        self.scanned = 0;
    }

    /// The next packet or error, or `None` if more bytes are needed.
    pub fn next_packet(&mut self) -> Option<Result<Packet, DecodeError>> {
        let avail = &self.buf[self.pos..];
        match find_header(avail) {
            Some(0) => {}
            Some(at) => self.skip(at),
            None => {
                let drop = avail.len() - partial_header_len(avail);
                self.skip(drop);
                return None;
            }
        }
        let avail = &self.buf[self.pos..];
        if avail.len() < PREFIX {
            return None;
        }
        let (id, length) = match check_prefix(avail) {
            Ok(v) => v,
            Err(e) => {
                self.skip(1);
                return Some(Err(e));
            }
        };
        let total = PREFIX + usize::from(length);
        // A header lying wholly within the stuffed area means this packet was cut off.
        let area_end = avail.len().min(total - 2);
        let from = self.scanned.max(PREFIX);
        if from < area_end {
            if let Some(at) = find_header(&avail[from..area_end]) {
                let received = from + at;
                self.skip(received);
                return Some(Err(DecodeError::Truncated {
                    id,
                    length,
                    received,
                }));
            }
            self.scanned = from.max(area_end.saturating_sub(3));
        }
        if avail.len() < total {
            return None;
        }
        let result = decode_frame(&avail[..total], &mut self.scratch);
        if matches!(result, Err(DecodeError::BadCrc { .. })) {
            self.skip(1);
        } else {
            self.pos += total;
            self.scanned = 0;
        }
        Some(result)
    }
}

/// X-series control table (Protocol 2.0) and unit conversions, from the e-Manual of the
/// XM430-W210 (<https://emanual.robotis.com/docs/en/dxl/x/xm430-w210/>). Addresses are
/// common to the X430/X540 families; the current unit is model-dependent.
pub mod x_series {
    /// Torque Enable, 1 byte: 0 off, 1 on (EEPROM is writable only when off).
    pub const TORQUE_ENABLE: u16 = 64;
    pub const TORQUE_ENABLE_LEN: u16 = 1;
    /// Goal Position, 4 bytes; position control mode range 0..=4095.
    pub const GOAL_POSITION: u16 = 116;
    pub const GOAL_POSITION_LEN: u16 = 4;
    /// Present Current, 2 bytes, signed, [`MILLIAMPS_PER_CURRENT_UNIT`].
    pub const PRESENT_CURRENT: u16 = 126;
    pub const PRESENT_CURRENT_LEN: u16 = 2;
    /// Present Velocity, 4 bytes, signed, [`RPM_PER_VELOCITY_UNIT`].
    pub const PRESENT_VELOCITY: u16 = 128;
    pub const PRESENT_VELOCITY_LEN: u16 = 4;
    /// Present Position, 4 bytes, signed (it leaves 0..=4095 only in the extended modes).
    pub const PRESENT_POSITION: u16 = 132;
    pub const PRESENT_POSITION_LEN: u16 = 4;

    /// Largest Goal Position in position control mode (one turn is 0..=4095).
    pub const MAX_POSITION_TICKS: u32 = 4095;
    /// The centre of the range.
    pub const CENTRE_TICKS: u32 = 2048;
    /// Degrees per position tick: one turn is 4096 ticks (the e-Manual rounds this to
    /// 0.088°).
    pub const DEGREES_PER_TICK: f64 = 360.0 / 4096.0;
    /// Milliamps per Present/Goal Current unit of the **XM430-W210** ("about 2.69 mA" in
    /// its e-Manual). The unit is model-dependent: check the e-Manual of other models.
    pub const MILLIAMPS_PER_CURRENT_UNIT: f64 = 2.69;
    /// rev/min per velocity unit (all X-series).
    pub const RPM_PER_VELOCITY_UNIT: f64 = 0.229;

    // Joint angles to ticks (zero offset, direction, limits) belong to the hardware map:
    // `hardware::JointMap::to_ticks` / `from_ticks`.

    /// Present Current in milliamps (XM430-W210 unit, see [`MILLIAMPS_PER_CURRENT_UNIT`]).
    pub fn current_to_milliamps(raw: i16) -> f64 {
        f64::from(raw) * MILLIAMPS_PER_CURRENT_UNIT
    }

    /// Present Velocity in rev/min.
    pub fn velocity_to_rpm(raw: i32) -> f64 {
        f64::from(raw) * RPM_PER_VELOCITY_UNIT
    }
}
