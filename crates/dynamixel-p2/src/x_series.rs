//! X-series control table (Protocol 2.0) and unit conversions, from the e-Manual of the
//! XM430-W210 (<https://emanual.robotis.com/docs/en/dxl/x/xm430-w210/>). Addresses are
//! common to the X430/X540 families; the current unit is model-dependent.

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
pub(crate) const RPM_PER_VELOCITY_UNIT: f64 = 0.229;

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
