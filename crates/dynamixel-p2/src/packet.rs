//! Instruction and status packets, and either kind: encoding into a frame (header, ID,
//! LEN, stuffed body, CRC) and decoding exactly one frame.

use crate::code;
use crate::crc::crc16;
use crate::error::{DecodeError, EncodeError};
use crate::frame::{HEADER, MAX_LEN, PREFIX};
use crate::instruction::Instruction;
use crate::status::StatusError;
use crate::stuffing::{unstuff_into, Stuffer};

/// A packet from the controller to one device (or [`BROADCAST_ID`](crate::BROADCAST_ID)).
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
pub(crate) fn check_prefix(bytes: &[u8]) -> Result<(u8, u16), DecodeError> {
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
pub(crate) fn decode_frame(frame: &[u8], scratch: &mut Vec<u8>) -> Result<Packet, DecodeError> {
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
