//! The designed leg transitions: the paper's Examples 1–4 and one seeded transition per
//! pair of side signatures, so that every regime of eq (18) appears.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use gaitlab_boat::{phase_supports, SideCounts};
use gaitlab_core::action::{Command, Leg, LegAction, N_LEGS};
use gaitlab_core::execution::Execution;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::MarginTable;

/// One designed leg transition: the robot settles in `from`, then executes `to`.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// "Example 1" … "Example 4" for the paper's, "design N" for the others.
    pub name: String,
    pub from: Command,
    pub to: Command,
}

/// How the transitions are designed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignSettings {
    /// Transitions to measure, the paper's Examples included. Default 240.
    pub transitions: usize,
    /// Seed of the design (which legs get which transition). Default 1.
    pub seed: u64,
    /// Smallest stability margin (m) of the stances before and after, and of the legs
    /// down throughout the move, so that no designed move falls. Default 0.02.
    pub min_margin: f64,
    /// Bootstrap resamples for the parameters' uncertainty (0: none). Default 200.
    pub bootstrap: usize,
    /// Random moves measured for the measured motion table (docs/transfer.md), 0 for
    /// none. Default 0: the linear boat only.
    #[serde(skip_serializing_if = "is_zero")]
    pub table_moves: usize,
}

/// The fewest transitions a calibration designs, and the fewest measured without a fall
/// it fits (docs/limits.md): three parameters (p/q, c_v, c_θ) from two channels, with
/// enough moves over that that no single move decides them. A calibration that keeps
/// fewer (e.g. a `min_margin` no stance meets) refuses to write its parameter file.
pub(crate) const MIN_TRANSITIONS: usize = 8;

/// Most moves a measured table may be measured from (each is a physics simulation).
pub(crate) const MAX_TABLE_MOVES: usize = 100_000;

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Default for DesignSettings {
    fn default() -> Self {
        DesignSettings {
            transitions: 240,
            seed: 1,
            min_margin: 0.02,
            bootstrap: 200,
            table_moves: 0,
        }
    }
}

impl DesignSettings {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.transitions < MIN_TRANSITIONS {
            return Err(format!(
                "calibration.transitions must be at least {MIN_TRANSITIONS}, got {}",
                self.transitions
            ));
        }
        let max = gaitlab_core::limits::MAX_TRANSITIONS;
        gaitlab_core::limits::check_count("calibration.transitions", self.transitions, max)?;
        if self.bootstrap > 100_000 {
            return Err(format!(
                "calibration.bootstrap must be at most 100000, got {}",
                self.bootstrap
            ));
        }
        if self.table_moves > MAX_TABLE_MOVES {
            return Err(format!(
                "calibration.table_moves must be at most {MAX_TABLE_MOVES}, got {}",
                self.table_moves
            ));
        }
        if !(self.min_margin.is_finite() && self.min_margin >= 0.0) {
            return Err(format!(
                "calibration.min_margin must be a finite number >= 0, got {}",
                self.min_margin
            ));
        }
        Ok(())
    }
}

/// The paper's Examples 1–4 (§4), as commands.
pub(crate) const PAPER_EXAMPLES: [(&str, &str, &str); 4] = [
    ("Example 1", "11111111", "22222222"),
    ("Example 2", "11112222", "22221111"),
    ("Example 3", "11111111", "11112222"),
    ("Example 4", "22111113", "11112214"),
];

/// The per-leg transitions that make no force in the boat model (a leg in the air at t or
/// t+1): lifting, landing, swinging in the air, staying up.
const AIR: [(LegAction, LegAction); 12] = {
    use LegAction::*;
    [
        (ForwardDown, BackUp),
        (ForwardDown, ForwardUp),
        (BackDown, BackUp),
        (BackDown, ForwardUp),
        (BackUp, ForwardDown),
        (BackUp, BackDown),
        (ForwardUp, ForwardDown),
        (ForwardUp, BackDown),
        (BackUp, BackUp),
        (ForwardUp, ForwardUp),
        (BackUp, ForwardUp),
        (ForwardUp, BackUp),
    ]
};

/// The propelling transitions in the order of [`SideCounts`]: 1→1, 1→2, 2→1, 2→2.
const PROPEL: [(LegAction, LegAction); 4] = {
    use LegAction::*;
    [
        (ForwardDown, ForwardDown),
        (ForwardDown, BackDown),
        (BackDown, ForwardDown),
        (BackDown, BackDown),
    ]
};

/// Every way to split a side's four legs into (n11, n12, n21, n22, legs in the air).
fn side_signatures() -> Vec<[usize; 5]> {
    let mut out = Vec::new();
    for a in 0..=4 {
        for b in 0..=4 - a {
            for c in 0..=4 - a - b {
                for d in 0..=4 - a - b - c {
                    out.push([a, b, c, d, 4 - a - b - c - d]);
                }
            }
        }
    }
    out
}

/// The threshold ratio p/q above which a side moves (eq 18): (n11 + n22) / |n12 − n21|,
/// `None` when the side has no net driving leg (it never moves).
pub(crate) fn side_threshold(c: SideCounts) -> Option<f64> {
    let drive = (c.n12 as i64 - c.n21 as i64).unsigned_abs();
    (drive > 0).then(|| (c.n11 + c.n22) as f64 / drive as f64)
}

/// Design the transitions: the paper's Examples 1–4, then, for every pair of left and
/// right side signatures (how many legs of each side stay forward, push back, swing
/// forward on the ground, stay back, or are in the air), one random assignment to legs
/// that keeps every stance and the move's support at least `min_margin` inside; a seeded
/// sample of those if there are more than wanted. Every regime of eq (18) a side of four
/// legs has appears: no resisting leg, and thresholds p/q of 1/3, 1/2, 1, 2 and 3.
///
/// Under a phased `execution` the support of every phase must keep the margin.
pub fn design(
    robot: &RobotSpec,
    settings: &DesignSettings,
    execution: Execution,
) -> Vec<Transition> {
    let mut margins = MarginTable::new(robot.clone());
    let mut ok = |from: &Command, to: &Command| {
        let mut stances = vec![*from, *to];
        stances.extend(phase_supports(execution, from, to));
        stances
            .iter()
            .all(|c| margins.margin(c).is_some_and(|m| m >= settings.min_margin))
    };
    let mut out: Vec<Transition> = Vec::new();
    for (name, from, to) in PAPER_EXAMPLES {
        let (from, to): (Command, Command) = (from.parse().unwrap(), to.parse().unwrap());
        // Example 4 stands on a lifted leg's neighbours; it is kept only if it is stable.
        if ok(&from, &to) {
            out.push(Transition {
                name: name.into(),
                from,
                to,
            });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let sigs = side_signatures();
    let left: Vec<usize> = Leg::ALL
        .iter()
        .enumerate()
        .filter(|(_, l)| l.is_left())
        .map(|(i, _)| i)
        .collect();
    let right: Vec<usize> = (0..N_LEGS).filter(|i| !left.contains(i)).collect();
    let mut designed = Vec::new();
    for sl in &sigs {
        for sr in &sigs {
            for _attempt in 0..12 {
                let mut from = [LegAction::ForwardDown; N_LEGS];
                let mut to = from;
                for (legs, sig) in [(&left, sl), (&right, sr)] {
                    let mut kinds: Vec<usize> = Vec::new();
                    for (k, &n) in sig.iter().enumerate() {
                        kinds.extend(std::iter::repeat_n(k, n));
                    }
                    kinds.shuffle(&mut rng);
                    for (&leg, &k) in legs.iter().zip(&kinds) {
                        let (a, b) = if k < 4 {
                            PROPEL[k]
                        } else {
                            AIR[rng.random_range(0..AIR.len())]
                        };
                        from[leg] = a;
                        to[leg] = b;
                    }
                }
                let (from, to) = (Command(from), Command(to));
                if from != to && ok(&from, &to) {
                    designed.push((from, to));
                    break;
                }
            }
        }
    }
    designed.retain(|(f, t)| !out.iter().any(|x| x.from == *f && x.to == *t));
    designed.shuffle(&mut rng);
    designed.truncate(settings.transitions.saturating_sub(out.len()));
    for (i, (from, to)) in designed.into_iter().enumerate() {
        out.push(Transition {
            name: format!("design {}", i + 1),
            from,
            to,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_boat::side_force;

    #[test]
    fn thresholds_follow_eq_18() {
        let c = |n11, n12, n21, n22| SideCounts { n11, n12, n21, n22 };
        assert_eq!(side_threshold(c(0, 4, 0, 0)), Some(0.0));
        assert_eq!(side_threshold(c(1, 2, 0, 0)), Some(0.5));
        assert_eq!(side_threshold(c(2, 0, 2, 0)), Some(1.0));
        assert_eq!(side_threshold(c(2, 1, 1, 0)), None);
        // At the threshold the side does not move; just above it does.
        let s = c(1, 2, 0, 0);
        assert_eq!(side_force(s, 0.5, 1.0), 0.0);
        assert!(side_force(s, 0.5001, 1.0) > 0.0);
    }

    #[test]
    fn signatures_are_every_split_of_four_legs() {
        let s = side_signatures();
        assert_eq!(s.len(), 70); // C(8, 4)
        assert!(s.iter().all(|x| x.iter().sum::<usize>() == 4));
    }

    #[test]
    fn the_design_keeps_the_examples_and_covers_every_regime() {
        let d = design(
            &RobotSpec::oct1b(),
            &DesignSettings::default(),
            Execution::Simultaneous,
        );
        assert_eq!(d.len(), 240);
        for name in ["Example 1", "Example 2", "Example 3", "Example 4"] {
            assert!(d.iter().any(|t| t.name == name), "{name}");
        }
        let mut thresholds: Vec<f64> = d
            .iter()
            .flat_map(|t| {
                [true, false].map(|l| side_threshold(SideCounts::between(&t.from, &t.to, l)))
            })
            .flatten()
            .collect();
        thresholds.sort_by(f64::total_cmp);
        thresholds.dedup();
        for k in [0.0, 1.0 / 3.0, 0.5, 1.0, 2.0, 3.0] {
            assert!(
                thresholds.iter().any(|t| (t - k).abs() < 1e-12),
                "threshold {k} missing: {thresholds:?}"
            );
        }
        // Deterministic.
        assert_eq!(
            d,
            design(
                &RobotSpec::oct1b(),
                &DesignSettings::default(),
                Execution::Simultaneous
            )
        );
    }
}
