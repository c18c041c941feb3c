//! The instructions of instruction packets (the subset gaitlab uses): their codes and
//! their parameters, written and parsed.

use crate::code;
use crate::error::{DecodeError, EncodeError};
use crate::stuffing::Stuffer;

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
    /// of `ids`. Sent to [`BROADCAST_ID`](crate::BROADCAST_ID).
    SyncRead {
        address: u16,
        length: u16,
        ids: Vec<u8>,
    },
    /// 0x83: writes `length` bytes at `address` of each `(id, data)`; every `data` must be
    /// `length` bytes long. Sent to [`BROADCAST_ID`](crate::BROADCAST_ID); nobody replies.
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

    /// Writes the parameters of the instruction (after its INST byte).
    pub(crate) fn write_params(&self, out: &mut Stuffer<'_>) -> Result<(), EncodeError> {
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
    pub(crate) fn parse(id: u8, code: u8, p: &[u8]) -> Result<Instruction, DecodeError> {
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
