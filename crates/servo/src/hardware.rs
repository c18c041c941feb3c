//! The hardware map: how the robot's URDF joints meet the 16 ROBOTIS Dynamixel X-series
//! servos (Protocol 2.0) on one serial bus. A TOML file in `models/` (docs/decisions.md §6), e.g.
//! `models/oct1b.hardware.toml`, names the port and the bus timing, and maps every URDF
//! joint to a servo ID, a zero offset, a sign, angle limits and a current limit.
//!
//! This module owns reading that file, checking it against a [`RobotSpec`] and the
//! conversion between joint angles (degrees, the URDF's sign) and servo positions (ticks,
//! 0..=4095, 360/4096° each, 2048 the centre). Nothing here opens a port: the serial
//! backend takes a validated [`HardwareMap`] and trusts that every joint of the robot is
//! mapped once, on its own ID, with limits inside the URDF's and inside the servo's range.
//!
//! Layout: top-level settings, then one `[[joint]]` table per URDF joint. An array of
//! tables (rather than `[joints.NAME]`) keeps the servo ID next to the name and the bus
//! order visible, and lets us report a joint listed twice by name instead of TOML's
//! generic "duplicate key". Entries may come in any order; [`HardwareMap::joints_in_sensor_order`]
//! puts them in the order the learning side uses.
//!
//! ```toml
//! port = "/dev/ttyUSB0"
//! baud_rate = 1000000
//!
//! [[joint]]
//! name = "L1_beta"
//! id = 1
//! zero_offset_ticks = 2048
//! direction = "normal"
//! min_deg = -45.0
//! max_deg = 45.0
//! current_limit_ma = 1000
//! ```

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use dynamixel_p2::x_series;
use gaitlab_core::robot::{RevoluteJoint, RobotSpec};

/// The shipped hardware map of OCT1-b, `models/oct1b.hardware.toml`.
pub const OCT1B_HARDWARE: &str = include_str!("../models/oct1b.hardware.toml");
/// The label of the shipped map in outputs and errors.
pub const EMBEDDED_HARDWARE_LABEL: &str = "models/oct1b.hardware.toml (embedded)";
/// Degrees per tick: 360/4096 = 0.087890625 (the e-Manual's "0.088°").
pub const DEG_PER_TICK: f64 = x_series::DEGREES_PER_TICK;
/// Highest servo position in position-control mode.
pub(crate) const MAX_TICK: u32 = x_series::MAX_POSITION_TICKS;
/// The servo's centre position, the default zero offset.
pub(crate) const CENTRE_TICK: u32 = x_series::CENTRE_TICKS;
/// Highest ID a servo may have: 253 (0xFD) is reserved, 254 (0xFE) is the broadcast ID,
/// 255 (0xFF) a header byte.
pub(crate) const MAX_SERVO_ID: u8 = 252;
/// The Protocol 2.0 broadcast ID.
pub(crate) const BROADCAST_ID: u8 = dynamixel_p2::BROADCAST_ID;
/// Baud rates an X-series servo can be set to (control table item Baud Rate, address 8).
pub(crate) const SUPPORTED_BAUD_RATES: [u32; 8] = [
    9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000,
];
/// Most retries per transaction accepted; more than this hides a broken bus.
pub(crate) const MAX_RETRIES: u32 = 10;
/// Longest read timeout accepted (ms).
pub(crate) const MAX_READ_TIMEOUT_MS: u64 = 1_000;
/// Longest move timeout accepted (ms).
pub(crate) const MAX_MOVE_TIMEOUT_MS: u64 = 60_000;
/// Widest position tolerance accepted (°).
pub(crate) const MAX_POSITION_TOLERANCE_DEG: f64 = 10.0;
/// Highest current limit accepted (mA): above the largest X-series servo's Current Limit
/// range (about 5.5 A), so a larger value is a typo, not a servo.
pub(crate) const MAX_CURRENT_LIMIT_MA: u32 = 6_000;
/// Slack (°) when comparing limits with the URDF's (radians converted to degrees do not
/// round-trip exactly: −0.3490658503988659 rad is −20.000000000000004°) and targets with
/// the limits.
pub(crate) const LIMIT_SLACK_DEG: f64 = 1e-6;

/// The serial bus and every servo on it. Fields without a default are required.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareMap {
    /// Serial device of the bus, e.g. "/dev/ttyUSB0" (a U2D2 or similar half-duplex
    /// adapter). Required, non-empty.
    pub port: String,
    /// Bus speed in baud; every servo must be set to it. One of
    /// [`SUPPORTED_BAUD_RATES`]. Default 1_000_000 (1 Mbaud).
    #[serde(default = "default_baud_rate")]
    pub baud_rate: u32,
    /// How long to wait for a status packet before a retry, in milliseconds. 1..=1000.
    /// Default 20 (a status packet takes well under 1 ms at 1 Mbaud; USB adapters add up
    /// to 16 ms of latency).
    #[serde(default = "default_read_timeout_ms")]
    pub read_timeout_ms: u64,
    /// Retries of a transaction (a write or a read) after a timeout or a bad checksum,
    /// before the backend gives up and stops. 0..=10. Default 3.
    #[serde(default = "default_retries")]
    pub retries: u32,
    /// A joint has reached its target when its present position is within this many
    /// degrees of it. At least one tick (0.088°), at most 10°. Default 1.0.
    #[serde(default = "default_position_tolerance_deg")]
    pub position_tolerance_deg: f64,
    /// How long to poll for all joints reaching their targets before the move counts as
    /// failed, in milliseconds. From `read_timeout_ms` to 60000. Default 2000.
    #[serde(default = "default_move_timeout_ms")]
    pub move_timeout_ms: u64,
    /// Where the deployment's light reading comes from. Default `none`.
    #[serde(default)]
    pub light_source: LightSource,
    /// One `[[joint]]` table per URDF joint, each joint exactly once. Required.
    #[serde(rename = "joint")]
    pub joints: Vec<JointMap>,
}

/// One servo: which URDF joint it drives and how its ticks relate to the joint angle.
///
/// joint angle (°) = direction × (ticks − zero_offset_ticks) × 360/4096.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMap {
    /// URDF joint name, e.g. "L1_beta". Required.
    pub name: String,
    /// Servo ID on the bus, 1..=252, unique across the map. Required. Protocol 2.0 also
    /// allows 0, refused here so that an ID left at zero is never taken for a servo;
    /// 253 (0xFD) is reserved, 254 (0xFE) is the broadcast ID, 255 (0xFF) a header byte.
    /// Above 255 is a TOML error (the field is a byte).
    pub id: u8,
    /// Servo position (ticks) at joint angle 0, 0..=4095. Default 2048 (the centre).
    #[serde(default = "default_zero_offset_ticks")]
    pub zero_offset_ticks: u32,
    /// Whether a positive joint angle is the servo's positive direction (`"normal"` or
    /// `1`; Dynamixel positive is counter-clockwise seen from the horn, with Drive Mode
    /// left at its default) or the opposite (`"reversed"` or `-1`). Required: a wrong
    /// default sign would drive a leg the wrong way.
    pub direction: Direction,
    /// Lowest joint angle commanded, degrees; not below the URDF's lower limit. Required.
    pub min_deg: f64,
    /// Highest joint angle commanded, degrees; not above the URDF's upper limit, and
    /// above `min_deg`. Required.
    pub max_deg: f64,
    /// Over-current stop: the backend stops when the servo's Present Current exceeds
    /// this, in milliamperes, 1..=6000. Required.
    pub current_limit_ma: u32,
}

/// The sign between joint angle and servo ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Positive joint angle = increasing ticks.
    Normal,
    /// Positive joint angle = decreasing ticks.
    Reversed,
}

impl Direction {
    /// +1 for [`Direction::Normal`], −1 for [`Direction::Reversed`].
    pub(crate) fn sign(self) -> f64 {
        match self {
            Direction::Normal => 1.0,
            Direction::Reversed => -1.0,
        }
    }
}

impl Serialize for Direction {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match self {
            Direction::Normal => "normal",
            Direction::Reversed => "reversed",
        })
    }
}

impl<'de> Deserialize<'de> for Direction {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Direction;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(r#"1, -1, "normal" or "reversed""#)
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Direction, E> {
                match v {
                    1 => Ok(Direction::Normal),
                    -1 => Ok(Direction::Reversed),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Signed(v), &self)),
                }
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Direction, E> {
                match v {
                    1 => Ok(Direction::Normal),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Unsigned(v), &self)),
                }
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Direction, E> {
                match v {
                    "normal" => Ok(Direction::Normal),
                    "reversed" => Ok(Direction::Reversed),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// Where the deployment's light reading comes from. The real OCT1-b has no pose sensor,
/// so it cannot measure the light intensity the task rewards (docs/decisions.md §5); more sources
/// (a photo sensor, an external tracker) may come later.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightSource {
    /// No reading: the deployment runs a fixed number of commands with learning frozen
    /// (no rewards, no rule changes). The default.
    #[default]
    None,
}

fn default_baud_rate() -> u32 {
    1_000_000
}
fn default_read_timeout_ms() -> u64 {
    20
}
fn default_retries() -> u32 {
    3
}
fn default_position_tolerance_deg() -> f64 {
    1.0
}
fn default_move_timeout_ms() -> u64 {
    2_000
}
fn default_zero_offset_ticks() -> u32 {
    CENTRE_TICK
}

/// Why a hardware map was rejected. Every message starts with the file's path and names
/// the field, and the joint when the field is a joint's.
#[derive(Debug, thiserror::Error)]
pub enum HardwareError {
    /// The OS error is in the message, not also the `source` (it would print twice).
    #[error("{path}: cannot read the hardware map: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    /// Not TOML, a wrong type, a missing or unknown field (toml's message names it).
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    /// A top-level setting out of range.
    #[error("{path}: {field}: {message}")]
    Setting {
        path: PathBuf,
        field: &'static str,
        message: String,
    },
    #[error("{path}: joint `{joint}` is not a joint of the robot `{robot}`")]
    UnknownJoint {
        path: PathBuf,
        joint: String,
        robot: String,
    },
    #[error("{path}: joint `{joint}` of the robot is missing from the map (every joint needs a [[joint]] entry)")]
    MissingJoint { path: PathBuf, joint: String },
    #[error("{path}: joint `{joint}` is listed more than once")]
    DuplicateJoint { path: PathBuf, joint: String },
    #[error("{path}: joint `{joint}`: id {id} is already used by joint `{first}`")]
    DuplicateId {
        path: PathBuf,
        joint: String,
        id: u8,
        first: String,
    },
    #[error("{path}: joint `{joint}`: id {id} cannot be used ({reason}); use 1..=252")]
    BadId {
        path: PathBuf,
        joint: String,
        id: u8,
        reason: &'static str,
    },
    #[error("{path}: joint `{joint}`: {field} is {value}, not a finite number")]
    NotFinite {
        path: PathBuf,
        joint: String,
        field: &'static str,
        value: f64,
    },
    #[error("{path}: joint `{joint}`: min_deg {min_deg} must be below max_deg {max_deg}")]
    EmptyRange {
        path: PathBuf,
        joint: String,
        min_deg: f64,
        max_deg: f64,
    },
    #[error("{path}: joint `{joint}`: {field} {value_deg}° is outside the URDF limits {lower_deg}..{upper_deg}°")]
    OutsideUrdf {
        path: PathBuf,
        joint: String,
        field: &'static str,
        value_deg: f64,
        lower_deg: f64,
        upper_deg: f64,
    },
    #[error("{path}: joint `{joint}`: {field} puts the servo at {ticks} ticks, outside 0..=4095")]
    OutsideTicks {
        path: PathBuf,
        joint: String,
        field: &'static str,
        /// The exact (unrounded) tick value.
        ticks: f64,
    },
    #[error("{path}: joint `{joint}`: min_deg {min_deg}..max_deg {max_deg} contains no whole servo position")]
    NoWholeTick {
        path: PathBuf,
        joint: String,
        min_deg: f64,
        max_deg: f64,
    },
    #[error(
        "{path}: joint `{joint}`: current_limit_ma {value} is outside 1..={MAX_CURRENT_LIMIT_MA}"
    )]
    CurrentLimit {
        path: PathBuf,
        joint: String,
        value: u32,
    },
}

/// A joint target the map refuses to send to a servo.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetError {
    #[error("joint `{joint}`: target {target_deg}° is outside its limits {min_deg}..{max_deg}°")]
    OutOfLimits {
        joint: String,
        target_deg: f64,
        min_deg: f64,
        max_deg: f64,
    },
    #[error("joint `{joint}`: target {target_deg} is not a finite angle")]
    NotFinite { joint: String, target_deg: f64 },
}

impl HardwareMap {
    /// Read a hardware map and check it against `robot`.
    pub fn load(path: &Path, robot: &RobotSpec) -> Result<Self, HardwareError> {
        let text = gaitlab_core::limits::read_bounded_string(path).map_err(|error| {
            HardwareError::Read {
                path: path.to_path_buf(),
                error,
            }
        })?;
        Self::from_toml(&text, path, robot)
    }

    /// Parse a hardware map and check it against `robot`; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path, robot: &RobotSpec) -> Result<Self, HardwareError> {
        let map: HardwareMap = toml::from_str(text).map_err(|e| HardwareError::Toml {
            path: path.to_path_buf(),
            message: gaitlab_core::limits::shorten(&e.to_string()),
        })?;
        map.validate(path, robot)?;
        Ok(map)
    }

    /// Check the settings and every joint against `robot` (see the field docs for the
    /// ranges); `path` names the map in errors.
    pub(crate) fn validate(&self, path: &Path, robot: &RobotSpec) -> Result<(), HardwareError> {
        self.validate_settings(path)?;
        self.validate_joints(path, robot)
    }

    /// The bus and timing settings, each within its range.
    fn validate_settings(&self, path: &Path) -> Result<(), HardwareError> {
        let setting = |field, message: String| HardwareError::Setting {
            path: path.to_path_buf(),
            field,
            message,
        };
        if self.port.trim().is_empty() {
            return Err(setting("port", "must name a serial device".into()));
        }
        if !SUPPORTED_BAUD_RATES.contains(&self.baud_rate) {
            return Err(setting(
                "baud_rate",
                format!(
                    "{} is not a Dynamixel X-series baud rate (one of {SUPPORTED_BAUD_RATES:?})",
                    self.baud_rate
                ),
            ));
        }
        if !(1..=MAX_READ_TIMEOUT_MS).contains(&self.read_timeout_ms) {
            return Err(setting(
                "read_timeout_ms",
                format!(
                    "{} is outside 1..={MAX_READ_TIMEOUT_MS}",
                    self.read_timeout_ms
                ),
            ));
        }
        if self.retries > MAX_RETRIES {
            return Err(setting(
                "retries",
                format!("{} is more than {MAX_RETRIES}", self.retries),
            ));
        }
        let tol = self.position_tolerance_deg;
        if !(DEG_PER_TICK..=MAX_POSITION_TOLERANCE_DEG).contains(&tol) {
            return Err(setting(
                "position_tolerance_deg",
                format!(
                    "{tol} is outside one tick ({DEG_PER_TICK}°)..={MAX_POSITION_TOLERANCE_DEG}°"
                ),
            ));
        }
        if !(self.read_timeout_ms..=MAX_MOVE_TIMEOUT_MS).contains(&self.move_timeout_ms) {
            return Err(setting(
                "move_timeout_ms",
                format!(
                    "{} is outside read_timeout_ms ({})..={MAX_MOVE_TIMEOUT_MS}",
                    self.move_timeout_ms, self.read_timeout_ms
                ),
            ));
        }
        Ok(())
    }

    /// Every joint of `robot` mapped exactly once, to a distinct servo ID, and each entry
    /// valid for its URDF joint.
    fn validate_joints(&self, path: &Path, robot: &RobotSpec) -> Result<(), HardwareError> {
        let urdf: HashMap<&str, &RevoluteJoint> = robot
            .legs
            .iter()
            .flat_map(|l| [&l.beta, &l.alpha])
            .map(|j| (j.name.as_str(), j))
            .collect();
        let mut seen_names: HashSet<&str> = HashSet::new();
        let mut seen_ids: HashMap<u8, &str> = HashMap::new();
        for j in &self.joints {
            let Some(urdf_joint) = urdf.get(j.name.as_str()) else {
                return Err(HardwareError::UnknownJoint {
                    path: path.to_path_buf(),
                    joint: j.name.clone(),
                    robot: robot.name.clone(),
                });
            };
            if !seen_names.insert(&j.name) {
                return Err(HardwareError::DuplicateJoint {
                    path: path.to_path_buf(),
                    joint: j.name.clone(),
                });
            }
            j.validate(path, urdf_joint)?;
            if let Some(first) = seen_ids.insert(j.id, &j.name) {
                return Err(HardwareError::DuplicateId {
                    path: path.to_path_buf(),
                    joint: j.name.clone(),
                    id: j.id,
                    first: first.to_string(),
                });
            }
        }
        if let Some(missing) = robot
            .joint_names()
            .into_iter()
            .find(|n| !seen_names.contains(n))
        {
            return Err(HardwareError::MissingJoint {
                path: path.to_path_buf(),
                joint: missing.to_string(),
            });
        }
        Ok(())
    }

    /// The entry of joint `name`, if mapped.
    pub fn joint(&self, name: &str) -> Option<&JointMap> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The entries in sensor order ([`RobotSpec::joint_names`]: β then α per leg, legs
    /// L1..L4 R1..R4), the order joint angles travel in. For a map validated against
    /// `robot` this is every entry, once; joints of `robot` the map lacks are skipped.
    pub fn joints_in_sensor_order(&self, robot: &RobotSpec) -> Vec<&JointMap> {
        robot
            .joint_names()
            .into_iter()
            .filter_map(|n| self.joint(n))
            .collect()
    }
}

impl JointMap {
    /// The servo position (ticks, unrounded) of a joint angle in degrees.
    fn exact_ticks(&self, deg: f64) -> f64 {
        self.zero_offset_ticks as f64 + self.direction.sign() * deg / DEG_PER_TICK
    }

    /// The whole servo positions within `min_deg..=max_deg` (ascending ticks; with
    /// [`Direction::Reversed`] the low end is `max_deg`). Empty only for a map that failed
    /// validation. The backend may write these to the servo's Min/Max Position Limit.
    pub(crate) fn tick_range(&self) -> RangeInclusive<u32> {
        let (a, b) = self.exact_tick_bounds();
        // Inward rounding, so that no commanded tick lies beyond a limit; the slack keeps
        // a limit that falls on a tick (45° = 512 ticks) from losing it to rounding noise.
        let slack = LIMIT_SLACK_DEG / DEG_PER_TICK;
        let lo = (a - slack).ceil().max(0.0);
        let hi = (b + slack).floor().min(MAX_TICK as f64);
        if lo > hi {
            // `1..=0` is empty.
            #[allow(clippy::reversed_empty_ranges)]
            return 1..=0;
        }
        lo as u32..=hi as u32
    }

    /// Exact ticks of the two limits, ascending.
    fn exact_tick_bounds(&self) -> (f64, f64) {
        let (a, b) = (
            self.exact_ticks(self.min_deg),
            self.exact_ticks(self.max_deg),
        );
        (a.min(b), a.max(b))
    }

    /// The servo position for a joint angle in degrees: refused outside `min_deg..=max_deg`
    /// (with [`LIMIT_SLACK_DEG`] of slack); rounded to the nearest tick, kept inside
    /// `JointMap::tick_range` so that rounding never crosses a limit.
    pub fn to_ticks(&self, deg: f64) -> Result<u32, TargetError> {
        if !deg.is_finite() {
            return Err(TargetError::NotFinite {
                joint: self.name.clone(),
                target_deg: deg,
            });
        }
        if deg < self.min_deg - LIMIT_SLACK_DEG || deg > self.max_deg + LIMIT_SLACK_DEG {
            return Err(TargetError::OutOfLimits {
                joint: self.name.clone(),
                target_deg: deg,
                min_deg: self.min_deg,
                max_deg: self.max_deg,
            });
        }
        let range = self.tick_range();
        if range.is_empty() {
            // Only an unvalidated map gets here: no whole tick satisfies the limits.
            return Err(TargetError::OutOfLimits {
                joint: self.name.clone(),
                target_deg: deg,
                min_deg: self.min_deg,
                max_deg: self.max_deg,
            });
        }
        let t = self
            .exact_ticks(deg)
            .round()
            .clamp(*range.start() as f64, *range.end() as f64);
        Ok(t as u32)
    }

    /// The joint angle in degrees of a servo position (any tick; no limit check, since
    /// a present position is what it is).
    pub fn from_ticks(&self, ticks: u32) -> f64 {
        self.direction.sign() * (ticks as f64 - self.zero_offset_ticks as f64) * DEG_PER_TICK
    }

    /// Check this entry against its URDF joint.
    fn validate(&self, path: &Path, urdf: &RevoluteJoint) -> Result<(), HardwareError> {
        self.validate_id(path)?;
        self.validate_range(path)?;
        self.validate_reach(path, urdf)?;
        if !(1..=MAX_CURRENT_LIMIT_MA).contains(&self.current_limit_ma) {
            return Err(HardwareError::CurrentLimit {
                path: path.to_path_buf(),
                joint: self.name.clone(),
                value: self.current_limit_ma,
            });
        }
        Ok(())
    }

    /// The servo ID: neither 0 (unset), the broadcast ID nor a reserved byte.
    fn validate_id(&self, path: &Path) -> Result<(), HardwareError> {
        let joint = || self.name.clone();
        match self.id {
            0 => {
                return Err(HardwareError::BadId {
                    path: path.to_path_buf(),
                    joint: joint(),
                    id: 0,
                    reason: "0 is refused so that an unset ID is never taken for a servo",
                })
            }
            BROADCAST_ID => {
                return Err(HardwareError::BadId {
                    path: path.to_path_buf(),
                    joint: joint(),
                    id: BROADCAST_ID,
                    reason: "0xFE is the broadcast ID",
                })
            }
            id if id > MAX_SERVO_ID => {
                return Err(HardwareError::BadId {
                    path: path.to_path_buf(),
                    joint: joint(),
                    id,
                    reason: if id == 0xFD {
                        "0xFD is reserved by Protocol 2.0"
                    } else {
                        "0xFF is a header byte, not an ID"
                    },
                })
            }
            _ => {}
        }
        Ok(())
    }

    /// The zero offset within the servo's positions, and `min_deg..max_deg` a finite,
    /// non-empty range.
    fn validate_range(&self, path: &Path) -> Result<(), HardwareError> {
        let joint = || self.name.clone();
        if self.zero_offset_ticks > MAX_TICK {
            return Err(HardwareError::OutsideTicks {
                path: path.to_path_buf(),
                joint: joint(),
                field: "zero_offset_ticks",
                ticks: self.zero_offset_ticks as f64,
            });
        }
        for (field, value) in [("min_deg", self.min_deg), ("max_deg", self.max_deg)] {
            if !value.is_finite() {
                return Err(HardwareError::NotFinite {
                    path: path.to_path_buf(),
                    joint: joint(),
                    field,
                    value,
                });
            }
        }
        if self.min_deg >= self.max_deg {
            return Err(HardwareError::EmptyRange {
                path: path.to_path_buf(),
                joint: joint(),
                min_deg: self.min_deg,
                max_deg: self.max_deg,
            });
        }
        Ok(())
    }

    /// The range within the URDF joint's limits and within the servo's positions, with at
    /// least one whole tick in it.
    fn validate_reach(&self, path: &Path, urdf: &RevoluteJoint) -> Result<(), HardwareError> {
        let joint = || self.name.clone();
        let (lower_deg, upper_deg) = (urdf.lower.to_degrees(), urdf.upper.to_degrees());
        for (field, value_deg) in [("min_deg", self.min_deg), ("max_deg", self.max_deg)] {
            if value_deg < lower_deg - LIMIT_SLACK_DEG || value_deg > upper_deg + LIMIT_SLACK_DEG {
                return Err(HardwareError::OutsideUrdf {
                    path: path.to_path_buf(),
                    joint: joint(),
                    field,
                    value_deg,
                    lower_deg,
                    upper_deg,
                });
            }
        }
        let slack = LIMIT_SLACK_DEG / DEG_PER_TICK;
        for (field, value_deg) in [("min_deg", self.min_deg), ("max_deg", self.max_deg)] {
            let ticks = self.exact_ticks(value_deg);
            if ticks < -slack || ticks > MAX_TICK as f64 + slack {
                return Err(HardwareError::OutsideTicks {
                    path: path.to_path_buf(),
                    joint: joint(),
                    field,
                    ticks,
                });
            }
        }
        if self.tick_range().is_empty() {
            return Err(HardwareError::NoWholeTick {
                path: path.to_path_buf(),
                joint: joint(),
                min_deg: self.min_deg,
                max_deg: self.max_deg,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(direction: Direction, offset: u32) -> JointMap {
        JointMap {
            name: "L1_beta".into(),
            id: 1,
            zero_offset_ticks: offset,
            direction,
            min_deg: -20.0,
            max_deg: 45.0,
            current_limit_ma: 1000,
        }
    }

    #[test]
    fn ticks_follow_offset_and_sign() {
        let n = joint(Direction::Normal, 2048);
        assert_eq!(n.to_ticks(0.0).unwrap(), 2048);
        assert_eq!(n.to_ticks(45.0).unwrap(), 2048 + 512);
        let r = joint(Direction::Reversed, 2000);
        assert_eq!(r.to_ticks(45.0).unwrap(), 2000 - 512);
        assert_eq!(r.from_ticks(2000 - 512), 45.0);
        assert_eq!(DEG_PER_TICK, 0.087890625);
    }

    #[test]
    fn rounding_never_crosses_a_limit() {
        // −20° is −227.56 ticks: nearest is −228 (beyond the limit), inward is −227.
        for dir in [Direction::Normal, Direction::Reversed] {
            let j = joint(dir, 2048);
            let t = j.to_ticks(-20.0).unwrap();
            assert!(j.from_ticks(t) >= -20.0, "{dir:?}: {}", j.from_ticks(t));
            assert!(j.tick_range().contains(&t));
        }
    }

    #[test]
    fn direction_accepts_numbers_and_words() {
        #[derive(Deserialize)]
        struct D {
            d: Direction,
        }
        let p = |s: &str| toml::from_str::<D>(s).map(|d| d.d);
        assert_eq!(p("d = 1").unwrap(), Direction::Normal);
        assert_eq!(p("d = -1").unwrap(), Direction::Reversed);
        assert_eq!(p("d = \"normal\"").unwrap(), Direction::Normal);
        assert_eq!(p("d = \"reversed\"").unwrap(), Direction::Reversed);
        assert!(p("d = 0").is_err());
        assert!(p("d = \"backwards\"").is_err());
    }
}
