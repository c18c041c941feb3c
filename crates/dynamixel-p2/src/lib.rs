//! A pure (no I/O) codec for ROBOTIS **Dynamixel Protocol 2.0**, the serial protocol of the
//! X-series servos, for both ends of the bus: the controller encodes instructions and
//! decodes statuses, a virtual robot the other way round.
//!
//! Reference: the ROBOTIS e-Manual, <https://emanual.robotis.com/docs/en/dxl/protocol2/>
//! (its example packets are the byte-exact vectors of `tests/codec.rs`).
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

//!
//! Files: `frame` (header, broadcast ID, LEN limit), `crc`, `stuffing`, `code` and
//! `instruction` (instructions), `status` (a status's error byte), `error`, `packet`
//! (encoding and decoding one packet), `decoder` (the stream), `x_series`. Dependencies
//! run one way: decoder -> packet -> instruction -> error -> frame; packet also uses
//! `crc`, `status`, `stuffing` and `code`.

pub mod code;
mod crc;
mod decoder;
mod error;
mod frame;
mod instruction;
mod packet;
mod status;
mod stuffing;
pub mod x_series;

pub use crc::crc16;
pub use decoder::Decoder;
pub use error::{DecodeError, EncodeError};
pub use frame::{BROADCAST_ID, HEADER, MAX_LEN};
pub use instruction::Instruction;
pub use packet::{InstructionPacket, Packet, StatusPacket};
pub use status::{ErrorCode, StatusError};
pub use stuffing::{stuff, unstuff, StuffingError};
