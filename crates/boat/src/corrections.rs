//! Grounding corrections (docs/transfer.md, "Grounding"): moves measured on the physics
//! model, each exactly as commanded (from one configuration to the next), that the boat
//! then makes as measured instead of by its own form. They are what the grounding rounds
//! learn from physics: the boat stays cheap and keeps its own model for every move not
//! yet measured, and a move that was measured can no longer be optimistic.
//!
//! Unlike the side-signature table (`table.rs`), a correction keys the whole move, so it
//! sees which leg pushes against which and a leg dragged on the ground. Left and right
//! are mirror images: a measurement counts for its mirror move too, with sideways motion
//! and rotation negated. A move whose measurements fell more often than not is a fall.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::table::check_motion;

use gaitlab_core::action::{Command, N_LEGS};

/// One measured move (`[[boat.corrections]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Correction {
    pub from: Command,
    pub to: Command,
    /// Measurements behind it (mirror images included).
    pub moves: usize,
    /// Of those, the ones that ended statically unstable on physics.
    pub falls: usize,
    /// Mean forward displacement, cm; sideways (to the left), cm; rotation
    /// (counter-clockwise), degrees; over the stable measurements, in the frame the body
    /// started the move in.
    pub dv_cm: f64,
    pub lateral_cm: f64,
    pub dtheta_deg: f64,
    /// Their standard deviations: over the repeats, and over the robots of the perturbed
    /// family when it was measured (what the boat cannot predict, as noise).
    pub sd_dv_cm: f64,
    pub sd_lateral_cm: f64,
    pub sd_dtheta_deg: f64,
    /// Where the measurements came from (round, seed, robots).
    pub source: String,
}

impl Correction {
    /// Whether the boat makes this move a fall: most of its measurements fell.
    pub(crate) fn falls(&self) -> bool {
        2 * self.falls > self.moves
    }
}

/// One measurement of a move on a physics body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub from: Command,
    pub to: Command,
    pub fell: bool,
    pub dv_cm: f64,
    pub lateral_cm: f64,
    pub dtheta_deg: f64,
}

/// The mirror image of a command: left and right legs swapped.
pub(crate) fn mirror(c: &Command) -> Command {
    let mut m = *c;
    let half = N_LEGS / 2;
    for i in 0..half {
        m.0[i] = c.0[i + half];
        m.0[i + half] = c.0[i];
    }
    m
}

impl Measurement {
    fn mirrored(&self) -> Measurement {
        Measurement {
            from: mirror(&self.from),
            to: mirror(&self.to),
            lateral_cm: -self.lateral_cm,
            dtheta_deg: -self.dtheta_deg,
            ..*self
        }
    }
}

/// Corrections from measurements (and their mirror images), sorted by move, each
/// labelled with `source`. Measurements of a move already in `previous` are added to its
/// own (their means and spreads recomputed from the pooled sums), so that rounds
/// accumulate.
pub fn merge(previous: &[Correction], measured: &[Measurement], source: &str) -> Vec<Correction> {
    // Per move: count, falls, and the sums of the stable measurements and their squares.
    #[derive(Default, Clone)]
    struct Acc {
        n: usize,
        falls: usize,
        stable: usize,
        sum: [f64; 3],
        sq: [f64; 3],
        sources: Vec<String>,
    }
    let mut acc: HashMap<(Command, Command), Acc> = HashMap::new();
    for c in previous {
        let a = acc.entry((c.from, c.to)).or_default();
        let stable = c.moves - c.falls;
        let mean = [c.dv_cm, c.lateral_cm, c.dtheta_deg];
        let sd = [c.sd_dv_cm, c.sd_lateral_cm, c.sd_dtheta_deg];
        a.n += c.moves;
        a.falls += c.falls;
        a.stable += stable;
        for k in 0..3 {
            a.sum[k] += mean[k] * stable as f64;
            // Σx² = (n − 1) s² + n m², the spread as the sample spread it was.
            a.sq[k] +=
                sd[k].powi(2) * stable.saturating_sub(1) as f64 + mean[k].powi(2) * stable as f64;
        }
        a.sources.push(c.source.clone());
    }
    for m in measured.iter().flat_map(|m| [*m, m.mirrored()]) {
        let a = acc.entry((m.from, m.to)).or_default();
        a.n += 1;
        if m.fell {
            a.falls += 1;
        } else {
            a.stable += 1;
            for (k, x) in [m.dv_cm, m.lateral_cm, m.dtheta_deg]
                .into_iter()
                .enumerate()
            {
                a.sum[k] += x;
                a.sq[k] += x * x;
            }
        }
        if a.sources.last().map(String::as_str) != Some(source) {
            a.sources.push(source.to_string());
        }
    }
    let mut out: Vec<Correction> = acc
        .into_iter()
        .map(|((from, to), a)| {
            let s = a.stable.max(1) as f64;
            let mean = a.sum.map(|x| x / s);
            let sd: Vec<f64> = (0..3)
                .map(|k| {
                    if a.stable > 1 {
                        ((a.sq[k] - s * mean[k].powi(2)) / (s - 1.0))
                            .max(0.0)
                            .sqrt()
                    } else {
                        0.0
                    }
                })
                .collect();
            Correction {
                from,
                to,
                moves: a.n,
                falls: a.falls,
                dv_cm: mean[0],
                lateral_cm: mean[1],
                dtheta_deg: mean[2],
                sd_dv_cm: sd[0],
                sd_lateral_cm: sd[1],
                sd_dtheta_deg: sd[2],
                source: a.sources.join("; "),
            }
        })
        .collect();
    out.sort_by_key(|c| (c.from, c.to));
    out
}

/// Corrections indexed by move (the boat builds one from its parameters).
#[derive(Clone, Debug, Default)]
pub struct CorrectionIndex {
    by_move: HashMap<(Command, Command), usize>,
}

impl CorrectionIndex {
    pub fn new(entries: &[Correction]) -> Self {
        CorrectionIndex {
            by_move: entries
                .iter()
                .enumerate()
                .map(|(i, c)| ((c.from, c.to), i))
                .collect(),
        }
    }

    /// The correction of the move `from → to`, if it was measured.
    pub fn get<'a>(
        &self,
        entries: &'a [Correction],
        from: &Command,
        to: &Command,
    ) -> Option<&'a Correction> {
        self.by_move.get(&(*from, *to)).map(|&i| &entries[i])
    }
}

/// Check corrections; the message names the entry.
pub fn validate(entries: &[Correction]) -> Result<(), String> {
    let mut seen = HashMap::new();
    for (i, c) in entries.iter().enumerate() {
        let at = format!("boat.corrections[{i}]");
        check_motion(
            &at,
            [c.dv_cm, c.lateral_cm, c.dtheta_deg],
            [c.sd_dv_cm, c.sd_lateral_cm, c.sd_dtheta_deg],
        )?;
        if c.moves == 0 || c.falls > c.moves {
            return Err(format!(
                "{at}: moves must be at least 1 and falls at most moves, got {} and {}",
                c.moves, c.falls
            ));
        }
        if let Some(j) = seen.insert((c.from, c.to), i) {
            return Err(format!(
                "{at} measures the move {} → {} of boat.corrections[{j}] again",
                c.from, c.to
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(s: &str) -> Command {
        s.parse().unwrap()
    }

    fn m(from: &str, to: &str, dv: f64, lat: f64, th: f64, fell: bool) -> Measurement {
        Measurement {
            from: c(from),
            to: c(to),
            fell,
            dv_cm: dv,
            lateral_cm: lat,
            dtheta_deg: th,
        }
    }

    #[test]
    fn a_measurement_counts_for_its_mirror_move_and_rounds_accumulate() {
        assert_eq!(mirror(&c("12341111")), c("11111234"));
        let first = merge(
            &[],
            &[
                m("11111111", "22221111", 1.0, 0.2, 4.0, false),
                m("11111111", "22221111", 3.0, 0.4, 6.0, false),
            ],
            "round 1",
        );
        // The move and its mirror, sorted.
        assert_eq!(first.len(), 2);
        let own = first.iter().find(|x| x.to == c("22221111")).unwrap();
        let mir = first.iter().find(|x| x.to == c("11112222")).unwrap();
        assert_eq!((own.moves, own.falls), (2, 0));
        assert!((own.dv_cm - 2.0).abs() < 1e-12 && (own.dtheta_deg - 5.0).abs() < 1e-12);
        assert!((own.sd_dv_cm - 2f64.sqrt()).abs() < 1e-12);
        assert!((mir.dv_cm - 2.0).abs() < 1e-12);
        assert!((mir.lateral_cm + 0.3).abs() < 1e-12 && (mir.dtheta_deg + 5.0).abs() < 1e-12);
        assert!(validate(&first).is_ok());
        // A second round adds to the first: the mean and spread of all four.
        let second = merge(
            &first,
            &[
                m("11111111", "22221111", 5.0, 0.2, 4.0, false),
                m("11111111", "22221111", 0.0, 0.0, 0.0, true),
            ],
            "round 2",
        );
        let own = second.iter().find(|x| x.to == c("22221111")).unwrap();
        assert_eq!((own.moves, own.falls), (4, 1));
        assert!((own.dv_cm - 3.0).abs() < 1e-12, "{}", own.dv_cm);
        // Sample spread of 1, 3, 5: 2.
        assert!((own.sd_dv_cm - 2.0).abs() < 1e-9, "{}", own.sd_dv_cm);
        assert_eq!(own.source, "round 1; round 2");
        assert!(!own.falls());
        let fell = merge(&[], &[m("11111111", "33331111", 0.0, 0.0, 0.0, true)], "r");
        assert!(fell[0].falls());
        let idx = CorrectionIndex::new(&second);
        assert_eq!(idx.get(&second, &c("11111111"), &c("22221111")), Some(own));
        assert!(idx.get(&second, &c("22221111"), &c("11111111")).is_none());
    }

    #[test]
    fn bad_corrections_are_named() {
        let good = merge(&[], &[m("11111111", "22221111", 1.0, 0.0, 0.0, false)], "r");
        let mut twice = good.clone();
        twice.push(good[0].clone());
        assert!(validate(&twice).unwrap_err().contains("again"));
        let mut nan = good.clone();
        nan[0].dv_cm = f64::NAN;
        assert!(validate(&nan).unwrap_err().contains("boat.corrections[0]"));
        let mut falls = good.clone();
        falls[0].falls = 5;
        assert!(validate(&falls).unwrap_err().contains("falls at most"));
        let mut sd = good;
        sd[1].sd_dtheta_deg = -1.0;
        assert!(validate(&sd).unwrap_err().contains("boat.corrections[1]"));
    }
}
