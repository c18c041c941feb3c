//! The error byte of a status packet: the hardware alert bit and the error number.

use std::fmt;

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
