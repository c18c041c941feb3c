//! Why a packet could not be encoded or bytes could not be decoded.

use crate::frame::MAX_LEN;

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
