//! A family of perturbed robots (`[family]` of an experiment file): copies of the nominal
//! physics robot with `--set` parameters (friction, body mass, leg length, motor
//! strength, ...) drawn uniformly from ranges, so that a rule set's transfer is a rate
//! over robots rather than one verdict on one model. Robot k (from 1) draws from ChaCha8
//! stream k of the family's seed, in the order of the parameter names, so adding robots
//! keeps the earlier ones.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use gaitlab_physics::overrides::{self, Overrides};

/// The `[family]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Family {
    /// Number of perturbed robots. Default 6.
    pub robots: usize,
    /// Seed of the draws. Default 1.
    pub seed: u64,
    /// `--set` names with the [lo, hi] range each robot's value is drawn from, in the
    /// parameter's units (e.g. `friction = [0.5, 1.1]`). Names not given keep the
    /// nominal robot's value (or the experiment's `[set]`). Default: none.
    pub set: BTreeMap<String, [f64; 2]>,
    /// End the family's trials at their first fall (as `vet.stop_at_fall`, for the
    /// family only): the family table needs only verdicts. Default false.
    pub stop_at_fall: bool,
}

impl Default for Family {
    fn default() -> Self {
        Family {
            robots: 6,
            seed: 1,
            set: BTreeMap::new(),
            stop_at_fall: false,
        }
    }
}

impl Family {
    /// Check the table; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.robots == 0 {
            return Err("family.robots must be at least 1".into());
        }
        if self.set.is_empty() {
            return Err(
                "family.set: give at least one parameter range, e.g. friction = [0.5, 1.1]".into(),
            );
        }
        for (name, &[lo, hi]) in &self.set {
            overrides::rule_of(name).map_err(|e| format!("family.set.{name}: {e}"))?;
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(format!(
                    "family.set.{name}: expected [lo, hi] with lo <= hi, got [{lo}, {hi}]"
                ));
            }
            let mut o = Overrides::default();
            for v in [lo, hi] {
                o.set(name, v)
                    .map_err(|e| format!("family.set.{name}: {e}"))?;
            }
        }
        Ok(())
    }

    /// The robots: `base` with each ranged parameter replaced by robot k's draw.
    pub fn members(&self, base: &Overrides) -> Vec<Overrides> {
        (1..=self.robots as u64)
            .map(|k| {
                let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
                rng.set_stream(k);
                let mut o = base.clone();
                for (name, &[lo, hi]) in &self.set {
                    let v = if lo == hi {
                        lo
                    } else {
                        rng.random_range(lo..=hi)
                    };
                    o.set(name, v)
                        .expect("validated: both ends are valid values");
                }
                o
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family() -> Family {
        Family {
            robots: 5,
            seed: 3,
            set: [
                ("friction".to_string(), [0.5, 1.1]),
                ("body_mass".to_string(), [0.8, 1.2]),
            ]
            .into_iter()
            .collect(),
            stop_at_fall: false,
        }
    }

    #[test]
    fn members_draw_within_the_ranges_and_keep_the_rest() {
        let base = Overrides {
            kp: Some(40.0),
            ..Overrides::default()
        };
        let m = family().members(&base);
        assert_eq!(m.len(), 5);
        for o in &m {
            assert!((0.5..=1.1).contains(&o.friction.unwrap()), "{o:?}");
            assert!((0.8..=1.2).contains(&o.body_mass.unwrap()), "{o:?}");
            assert_eq!(o.kp, Some(40.0));
            assert_eq!(o.leg_scale, None);
        }
        assert_ne!(m[0], m[1], "each robot its own draw");
        assert_eq!(m, family().members(&base), "reproducible");
        // More robots keep the first ones.
        let more = Family {
            robots: 8,
            ..family()
        };
        assert_eq!(&more.members(&base)[..5], &m[..]);
        let other = Family {
            seed: 4,
            ..family()
        };
        assert_ne!(other.members(&base)[0], m[0]);
    }

    #[test]
    fn bad_tables_are_named() {
        let mut f = family();
        f.set.insert("frictoin".into(), [0.1, 0.2]);
        assert!(f.validate().unwrap_err().contains("family.set.frictoin"));
        let mut f = family();
        f.set.insert("effort".into(), [2.0, 1.0]);
        assert!(f.validate().unwrap_err().contains("lo <= hi"));
        let mut f = family();
        f.set.insert("friction".into(), [-1.0, 1.0]);
        assert!(f.validate().unwrap_err().contains("family.set.friction"));
        let f = Family {
            robots: 0,
            ..family()
        };
        assert!(f.validate().unwrap_err().contains("family.robots"));
        assert!(Family::default()
            .validate()
            .unwrap_err()
            .contains("family.set"));
    }
}
