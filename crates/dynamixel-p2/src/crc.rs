//! The Protocol 2.0 CRC-16 (`CRC-16/UMTS`).

const CRC16: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_UMTS);

/// The Protocol 2.0 CRC-16 (poly 0x8005, init 0, unreflected, no final XOR) of `bytes`.
/// On the wire it covers the (stuffed) packet from the header to the last parameter.
pub fn crc16(bytes: &[u8]) -> u16 {
    CRC16.checksum(bytes)
}
