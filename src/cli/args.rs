//! The flags several commands share: the robot (`--urdf`, `--set`, `--physics`, read
//! into the physics recipe in one place) and `--seeds`, a list of seeds read from and
//! written back to the command line (an experiment, and the shards `--slurm` runs of it).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;
use serde::Serialize;

use gaitlab_lab::inputs::{self, InputError};
use gaitlab_physics::{overrides, PhysicsInputs};

/// `--urdf`, `--set` and `--physics`: the robot a command simulates on the physics model
/// and how, the same three flags on `vet`, `calibrate`, `walk` and `export-mjcf`.
#[derive(Args, Debug, Serialize)]
pub struct RobotArgs {
    /// Robot description (URDF) [default: the embedded models/oct1b.urdf; `vet`: the
    /// one the rule set was learned with].
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Override a model parameter, NAME=VALUE, repeatable. Names: friction, body_mass,
    /// leg_scale, effort, velocity, kp, kd (see --help).
    #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help())]
    pub set: Vec<String>,
    /// TOML file of physics parameters (any subset of the `[physics]` table of an
    /// experiment file: dt, ground_friction, motor_stiffness, ...) [default: built-in].
    #[arg(long, value_name = "FILE")]
    pub physics: Option<PathBuf>,
}

impl RobotArgs {
    /// The physics model's inputs: the flags read and checked, the embedded OCT1-b
    /// without `--urdf`.
    pub fn load(&self) -> Result<PhysicsInputs, InputError> {
        self.load_or(inputs::embedded_urdf)
    }

    /// [`RobotArgs::load`], with `default_urdf` without `--urdf`.
    pub fn load_or(
        &self,
        default_urdf: impl FnOnce() -> Result<(String, String), InputError>,
    ) -> Result<PhysicsInputs, InputError> {
        inputs::load_physics_inputs(
            &self.set,
            self.physics.as_deref(),
            self.urdf.as_deref(),
            default_urdf,
        )
    }
}

/// The long help of `--set`: every known name with its meaning.
pub fn set_help() -> String {
    let mut s = String::from(
        "Override a model parameter without editing the URDF, NAME=VALUE; repeatable. The \
         values used are recorded in every report. Names:",
    );
    for (name, meaning) in overrides::KNOWN {
        s.push_str(&format!("\n  {name:<10} {meaning}"));
    }
    s
}

/// Most seeds one `--seeds` may name (each is a learning run and its vettings).
const MAX_SEEDS: u64 = 10_000;

/// The seeds of `--seeds`, in the order given (the order is part of the experiment):
/// comma-separated seeds and inclusive ranges `A-B`, each seed once. Written back with
/// runs of consecutive seeds as ranges, so that `s.to_string().parse() == Ok(s)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

impl FromStr for Seeds {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let mut seeds = Vec::new();
        for part in text.split(',').map(str::trim) {
            let number = |s: &str| {
                s.trim()
                    .parse::<u64>()
                    .map_err(|_| format!("{s:?} is not a seed (a whole number ≥ 0) in {text:?}"))
            };
            match part.split_once('-') {
                Some((a, b)) => {
                    let (a, b) = (number(a)?, number(b)?);
                    if a > b {
                        return Err(format!("range {part:?} runs backwards"));
                    }
                    if b - a >= MAX_SEEDS {
                        return Err(format!("range {part:?} has more than {MAX_SEEDS} seeds"));
                    }
                    seeds.extend(a..=b);
                }
                None => seeds.push(number(part)?),
            }
            if seeds.len() as u64 > MAX_SEEDS {
                return Err(format!("more than {MAX_SEEDS} seeds"));
            }
        }
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("seed {} is given twice", w[0]));
        }
        Ok(Seeds(seeds))
    }
}

impl fmt::Display for Seeds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let seeds = &self.0;
        let mut i = 0;
        while i < seeds.len() {
            let mut j = i;
            while j + 1 < seeds.len() && seeds[j].checked_add(1) == Some(seeds[j + 1]) {
                j += 1;
            }
            if i > 0 {
                f.write_str(",")?;
            }
            if j > i {
                write!(f, "{}-{}", seeds[i], seeds[j])?;
            } else {
                write!(f, "{}", seeds[i])?;
            }
            i = j + 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seeds(text: &str) -> Vec<u64> {
        text.parse::<Seeds>().unwrap().0
    }

    fn refused(text: &str) -> String {
        text.parse::<Seeds>().unwrap_err()
    }

    #[test]
    fn seeds_ranges_and_lists_in_their_order() {
        assert_eq!(seeds("1-3,9"), [1, 2, 3, 9]);
        assert_eq!(seeds("7"), [7]);
        assert_eq!(seeds("3,2,1"), [3, 2, 1]);
        assert_eq!(seeds(" 1 , 2 - 3 "), [1, 2, 3]);
        assert_eq!(seeds("5-5"), [5]);
        assert_eq!(seeds("0-9999").len(), 10_000);
        assert_eq!(seeds("18446744073709551615"), [u64::MAX]);
    }

    #[test]
    fn bad_seeds_are_refused_saying_why() {
        for (text, message) in [
            ("", r#""" is not a seed (a whole number ≥ 0) in """#),
            ("a", r#""a" is not a seed (a whole number ≥ 0) in "a""#),
            ("1,,2", r#""" is not a seed (a whole number ≥ 0) in "1,,2""#),
            ("1-", r#""" is not a seed (a whole number ≥ 0) in "1-""#),
            ("-1", r#""" is not a seed (a whole number ≥ 0) in "-1""#),
            (
                "1-2-3",
                r#""2-3" is not a seed (a whole number ≥ 0) in "1-2-3""#,
            ),
            (
                "18446744073709551616",
                r#""18446744073709551616" is not a seed (a whole number ≥ 0) in "18446744073709551616""#,
            ),
            ("3-1", r#"range "3-1" runs backwards"#),
            ("1-10001", r#"range "1-10001" has more than 10000 seeds"#),
            ("1-5000,5001-10001", "more than 10000 seeds"),
            ("1,2,1", "seed 1 is given twice"),
            ("2,1-3", "seed 2 is given twice"),
        ] {
            assert_eq!(refused(text), message, "{text:?}");
        }
    }

    #[test]
    fn seeds_come_back_as_ranges_in_their_order() {
        let text = |s: &[u64]| Seeds(s.to_vec()).to_string();
        assert_eq!(text(&[1, 2, 3, 9]), "1-3,9");
        assert_eq!(text(&[11, 12, 13, 5, 7, 8]), "11-13,5,7-8");
        assert_eq!(text(&[3, 2, 1]), "3,2,1");
        assert_eq!(
            text(&[u64::MAX - 1, u64::MAX]),
            format!("{}-{}", u64::MAX - 1, u64::MAX)
        );
        assert_eq!(text(&[u64::MAX]), u64::MAX.to_string());
        assert_eq!(text(&[]), "");
    }

    #[test]
    fn written_seeds_read_back_the_same() {
        // Every subset of 0..10, ascending and descending, and some given forms.
        let mut cases: Vec<Seeds> = (0u32..1 << 10)
            .filter(|m| *m != 0)
            .flat_map(|m| {
                let up: Vec<u64> = (0..10).filter(|b| m >> b & 1 == 1).collect();
                let down = up.iter().rev().copied().collect();
                [Seeds(up), Seeds(down)]
            })
            .collect();
        for text in [
            "1-3,9",
            " 4 , 2-3 ",
            "11-13,5,7-8",
            "0-9999",
            "18446744073709551615",
        ] {
            cases.push(text.parse().unwrap());
        }
        for s in cases {
            assert_eq!(s.to_string().parse::<Seeds>(), Ok(s.clone()), "{s}");
        }
    }
}
