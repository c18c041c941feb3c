//! Leg actions and commands: Table 1 of the paper and the 8-leg command strings.
//!
//! A command is one action code from {1,2,3,4} per leg, written in leg order
//! `L1 L2 L3 L4 R1 R2 R3 R4` (e.g. `12341234`). Codes 1 and 2 put the foot down, 3 and 4
//! lift it. The joint angles come from Table 1; the value the paper's table lost (front
//! legs, action 4, β) is +39° (docs/decisions.md §4).

use std::fmt;
use std::str::FromStr;

/// Number of legs of OCT1-b.
pub const N_LEGS: usize = 8;
/// Number of joints (β and α per leg), which is also n_s, the sensor count.
pub const N_JOINTS: usize = 2 * N_LEGS;
/// Number of distinct commands, 4^8.
pub const N_COMMANDS: usize = 65_536;

/// The legs, in command-string order. `1` is the front leg of each side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Leg {
    L1,
    L2,
    L3,
    L4,
    R1,
    R2,
    R3,
    R4,
}

impl Leg {
    /// All legs in command order.
    pub const ALL: [Leg; N_LEGS] = [
        Leg::L1,
        Leg::L2,
        Leg::L3,
        Leg::L4,
        Leg::R1,
        Leg::R2,
        Leg::R3,
        Leg::R4,
    ];

    /// Position of the leg in a command string and in the sensor vector (β at 2i, α at 2i+1).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The leg's name as used in the URDF (`L1` … `R4`).
    pub fn name(self) -> &'static str {
        ["L1", "L2", "L3", "L4", "R1", "R2", "R3", "R4"][self.index()]
    }

    /// True for the left side.
    pub fn is_left(self) -> bool {
        self.index() < 4
    }

    /// Front legs are L1 L2 R1 R2; rear legs L3 L4 R3 R4 (Table 1 has separate columns).
    pub fn is_front(self) -> bool {
        matches!(self, Leg::L1 | Leg::L2 | Leg::R1 | Leg::R2)
    }
}

impl fmt::Display for Leg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One leg's action code, 1–4, as numbered in Table 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LegAction {
    /// 1: move forward and lift down.
    ForwardDown = 1,
    /// 2: move back and lift down.
    BackDown = 2,
    /// 3: move back and lift up.
    BackUp = 3,
    /// 4: move forward and lift up.
    ForwardUp = 4,
}

impl LegAction {
    /// All four codes, in order.
    pub const ALL: [LegAction; 4] = [
        LegAction::ForwardDown,
        LegAction::BackDown,
        LegAction::BackUp,
        LegAction::ForwardUp,
    ];

    /// The code as printed in Table 1.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From a code 1–4.
    pub(crate) fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(LegAction::ForwardDown),
            2 => Some(LegAction::BackDown),
            3 => Some(LegAction::BackUp),
            4 => Some(LegAction::ForwardUp),
            _ => None,
        }
    }

    /// Codes 1 and 2 press the foot down (contact); 3 and 4 lift it.
    pub fn is_down(self) -> bool {
        matches!(self, LegAction::ForwardDown | LegAction::BackDown)
    }

    /// Commanded (β, α) in degrees for this action on a front or rear leg (Table 1).
    pub(crate) fn angles_deg(self, front: bool) -> (f64, f64) {
        match (self, front) {
            (LegAction::ForwardDown, true) => (39.0, -10.0),
            (LegAction::BackDown, true) => (-7.0, -10.0),
            (LegAction::BackUp, true) => (-7.0, 35.0),
            // The value missing from the printed table (docs/decisions.md §4).
            (LegAction::ForwardUp, true) => (39.0, 35.0),
            (LegAction::ForwardDown, false) => (7.0, -10.0),
            (LegAction::BackDown, false) => (-39.0, -10.0),
            (LegAction::BackUp, false) => (-39.0, 35.0),
            (LegAction::ForwardUp, false) => (7.0, 35.0),
        }
    }
}

/// A command: one action per leg, in leg order L1..L4 R1..R4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Command(pub [LegAction; N_LEGS]);

/// Why a command string was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
/// `text` is the command as given, cut to a short excerpt (`limits::excerpt`).
pub enum CommandParseError {
    #[error(
        "a command has 8 leg codes (L1 L2 L3 L4 R1 R2 R3 R4), got {len} characters in {text:?}"
    )]
    Length { text: String, len: usize },
    #[error("leg {leg} has code {found:?} in {text:?}; codes are 1, 2, 3 or 4")]
    Code { text: String, leg: Leg, found: char },
}

impl Command {
    /// The standing command `11111111`: every foot forward and down.
    pub const STANDING: Command = Command([LegAction::ForwardDown; N_LEGS]);

    /// The action of one leg.
    pub fn leg(&self, leg: Leg) -> LegAction {
        self.0[leg.index()]
    }

    /// Dense index 0..65 536 (base 4, L1 most significant), for tables and caches.
    pub fn index(&self) -> usize {
        self.0
            .iter()
            .fold(0usize, |acc, a| acc * 4 + (a.code() as usize - 1))
    }

    /// Inverse of [`Command::index`]; `None` outside 0..65 536.
    pub fn from_index(mut index: usize) -> Option<Self> {
        if index >= N_COMMANDS {
            return None;
        }
        let mut legs = [LegAction::ForwardDown; N_LEGS];
        for slot in legs.iter_mut().rev() {
            *slot = LegAction::ALL[index % 4];
            index /= 4;
        }
        Some(Command(legs))
    }

    /// Iterate over all 65 536 commands in index order.
    pub fn all() -> impl Iterator<Item = Command> {
        (0..N_COMMANDS).map(|i| Command::from_index(i).expect("index in range"))
    }

    /// Bit i set when leg i is down (codes 1 or 2): the lift pattern, one of 256.
    pub(crate) fn contact_mask(&self) -> u8 {
        self.0
            .iter()
            .enumerate()
            .fold(0u8, |m, (i, a)| if a.is_down() { m | (1 << i) } else { m })
    }

    /// The 16 commanded joint angles in degrees, ordered β, α per leg in leg order.
    /// This is the sensor vector X the boat model reports (docs/decisions.md §3).
    pub fn joint_angles_deg(&self) -> [f64; N_JOINTS] {
        let mut x = [0.0; N_JOINTS];
        for leg in Leg::ALL {
            let (beta, alpha) = self.leg(leg).angles_deg(leg.is_front());
            x[2 * leg.index()] = beta;
            x[2 * leg.index() + 1] = alpha;
        }
        x
    }
}

impl FromStr for Command {
    type Err = CommandParseError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let chars: Vec<char> = text.chars().collect();
        if chars.len() != N_LEGS {
            return Err(CommandParseError::Length {
                text: crate::limits::excerpt(text),
                len: chars.len(),
            });
        }
        let mut legs = [LegAction::ForwardDown; N_LEGS];
        for (i, c) in chars.iter().enumerate() {
            legs[i] = c
                .to_digit(10)
                .and_then(|d| LegAction::from_code(d as u8))
                .ok_or_else(|| CommandParseError::Code {
                    text: crate::limits::excerpt(text),
                    leg: Leg::ALL[i],
                    found: *c,
                })?;
        }
        Ok(Command(legs))
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for a in self.0 {
            write!(f, "{}", a.code())?;
        }
        Ok(())
    }
}

impl serde::Serialize for Command {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Command {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_front_and_rear_angles() {
        assert_eq!(LegAction::ForwardDown.angles_deg(true), (39.0, -10.0));
        assert_eq!(LegAction::BackDown.angles_deg(true), (-7.0, -10.0));
        assert_eq!(LegAction::BackUp.angles_deg(true), (-7.0, 35.0));
        assert_eq!(LegAction::ForwardUp.angles_deg(true), (39.0, 35.0));
        assert_eq!(LegAction::ForwardDown.angles_deg(false), (7.0, -10.0));
        assert_eq!(LegAction::BackDown.angles_deg(false), (-39.0, -10.0));
        assert_eq!(LegAction::BackUp.angles_deg(false), (-39.0, 35.0));
        assert_eq!(LegAction::ForwardUp.angles_deg(false), (7.0, 35.0));
    }

    #[test]
    fn rear_beta_mirrors_front_beta() {
        // Rear legs swing over the mirror image of the front legs' range: the rear
        // "forward" angle is minus the front "back" angle and vice versa; α is shared.
        use LegAction::*;
        for (a, mirror) in [
            (ForwardDown, BackDown),
            (BackDown, ForwardDown),
            (BackUp, ForwardUp),
            (ForwardUp, BackUp),
        ] {
            let (bf, af) = mirror.angles_deg(true);
            let (br, ar) = a.angles_deg(false);
            assert_eq!(br, -bf, "{a:?}");
            assert_eq!(a.angles_deg(true).1, ar);
            assert_eq!(af, mirror.angles_deg(false).1);
        }
    }

    #[test]
    fn command_round_trips_through_string_and_index() {
        let c: Command = "12341234".parse().unwrap();
        assert_eq!(c.to_string(), "12341234");
        assert_eq!(c.leg(Leg::L3), LegAction::BackUp);
        assert_eq!(c.leg(Leg::R4), LegAction::ForwardUp);
        assert_eq!(Command::from_index(c.index()), Some(c));
        assert_eq!(Command::STANDING.index(), 0);
        assert_eq!(
            "44444444".parse::<Command>().unwrap().index(),
            N_COMMANDS - 1
        );
        assert_eq!(Command::all().count(), N_COMMANDS);
        assert_eq!(Command::from_index(N_COMMANDS), None);
    }

    #[test]
    fn contact_mask_marks_down_legs() {
        let c: Command = "12341234".parse().unwrap();
        assert_eq!(c.contact_mask(), 0b0011_0011);
    }

    #[test]
    fn bad_command_strings_are_named() {
        let e = "1234123".parse::<Command>().unwrap_err();
        assert!(e.to_string().contains("8 leg codes"), "{e}");
        let e = "12341235".parse::<Command>().unwrap_err();
        assert!(e.to_string().contains("leg R4"), "{e}");
        assert!("1234123x".parse::<Command>().is_err());
        assert!("1234123é".parse::<Command>().is_err());
    }

    #[test]
    fn joint_angles_follow_leg_order() {
        let c: Command = "21111113".parse().unwrap();
        let x = c.joint_angles_deg();
        assert_eq!((x[0], x[1]), (-7.0, -10.0)); // L1 front, code 2
        assert_eq!((x[2], x[3]), (39.0, -10.0)); // L2 front, code 1
        assert_eq!((x[4], x[5]), (7.0, -10.0)); // L3 rear, code 1
        assert_eq!((x[14], x[15]), (-39.0, 35.0)); // R4 rear, code 3
    }
}
