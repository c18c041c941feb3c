//! Instruction codes (the INST byte).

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
