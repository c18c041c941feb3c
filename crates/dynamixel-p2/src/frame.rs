//! The framing constants shared by every packet: the header, the broadcast ID and the
//! limit on LEN.

/// The four bytes every packet starts with (three header bytes and the reserved 0x00).
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// The broadcast ID: every servo executes the instruction.
pub const BROADCAST_ID: u8 = 0xFE;
/// The largest LEN field accepted, by the decoder and by the encoder (so every packet this
/// module encodes, it also decodes). The e-Manual sets no limit; the ROBOTIS SDK's
/// Protocol 2.0 packet buffers are 1 KiB. gaitlab's 16 servos need under 100 bytes.
pub const MAX_LEN: u16 = 1024;
/// Bytes before the instruction: header, ID, LEN.
pub(crate) const PREFIX: usize = 7;
