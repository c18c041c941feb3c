//! The measured minimal model (Jakobi's sense; docs/transfer.md "Measured boat"): the
//! boat's per-move motion taken from measurements of the physics model instead of the
//! linear rowing form of eqs 16–22.
//!
//! A move's key is the power stroke's side signature: per side, the net drive
//! `n12 − n21` (legs pushing back minus legs pulling forward on the ground) and the
//! fixed legs `n11 + n22` that resist, the two quantities eq 18 combines. Each entry of
//! the table holds the mean forward, sideways and rotational displacement the physics
//! model made over the measured moves of that key, with their spread: the part of the
//! motion the key does not predict (from-stance, legs in the air, slip). A move whose key
//! was never measured falls back to the linear form with the fitted p, q, c_v, c_θ.
//!
//! Left and right are mirror images (the robot is symmetric about its mid-line): a move
//! and its mirror share an entry, with rotation and sideways motion negated, so every
//! measurement counts for both.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::counts::SideCounts;

/// One side's signature in a stroke: (net drive n12 − n21, fixed legs n11 + n22).
pub type SideKey = (i32, u32);

/// The key of a move: the left and the right side's signatures.
pub type MoveKey = (SideKey, SideKey);

/// The key of a stroke's counts (left, right).
pub fn move_key(counts: [SideCounts; 2]) -> MoveKey {
    let side = |c: SideCounts| (c.n12 as i32 - c.n21 as i32, c.n11 + c.n22);
    (side(counts[0]), side(counts[1]))
}

/// One measured key (`[[boat.table]]` in a parameter file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionEntry {
    /// Left side: net drive n12 − n21 and fixed legs n11 + n22 of the stroke.
    pub left_drive: i32,
    pub left_fixed: u32,
    /// Right side, the same.
    pub right_drive: i32,
    pub right_fixed: u32,
    /// Measured moves behind the entry (mirror images included).
    pub moves: usize,
    /// Mean forward displacement, cm; sideways (to the left), cm; rotation
    /// (counter-clockwise), degrees.
    pub dv_cm: f64,
    pub lateral_cm: f64,
    pub dtheta_deg: f64,
    /// Standard deviations of the same over the entry's moves (a single move: the pooled
    /// spread of all entries).
    pub sd_dv_cm: f64,
    pub sd_lateral_cm: f64,
    pub sd_dtheta_deg: f64,
}

impl MotionEntry {
    pub(crate) fn key(&self) -> MoveKey {
        (
            (self.left_drive, self.left_fixed),
            (self.right_drive, self.right_fixed),
        )
    }
}

/// One measured move: its key and motion (cm, cm, degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredMove {
    pub key: MoveKey,
    pub dv_cm: f64,
    pub lateral_cm: f64,
    pub dtheta_deg: f64,
}

/// Build the table from measured moves: each move and its mirror image, grouped by key;
/// entries sorted by key so the table (and the file it is written to) is reproducible.
pub fn build_table(moves: &[MeasuredMove]) -> Vec<MotionEntry> {
    let mut groups: HashMap<MoveKey, Vec<[f64; 3]>> = HashMap::new();
    for m in moves {
        let (l, r) = m.key;
        groups
            .entry(m.key)
            .or_default()
            .push([m.dv_cm, m.lateral_cm, m.dtheta_deg]);
        if l != r {
            groups
                .entry((r, l))
                .or_default()
                .push([m.dv_cm, -m.lateral_cm, -m.dtheta_deg]);
        }
    }
    let mut keys: Vec<MoveKey> = groups.keys().copied().collect();
    keys.sort();
    // Pooled within-key variance over the keys measured more than once.
    let (mut ss, mut dof) = ([0.0; 3], 0usize);
    for v in groups.values().filter(|v| v.len() > 1) {
        let mean = mean3(v);
        for x in v {
            for k in 0..3 {
                ss[k] += (x[k] - mean[k]).powi(2);
            }
        }
        dof += v.len() - 1;
    }
    let pooled = ss.map(|s| {
        if dof > 0 {
            (s / dof as f64).sqrt()
        } else {
            0.0
        }
    });
    keys.into_iter()
        .map(|key| {
            let v = &groups[&key];
            let mean = mean3(v);
            let sd = if v.len() > 1 {
                let mut s = [0.0; 3];
                for x in v {
                    for k in 0..3 {
                        s[k] += (x[k] - mean[k]).powi(2);
                    }
                }
                s.map(|s| (s / (v.len() - 1) as f64).sqrt())
            } else {
                pooled
            };
            MotionEntry {
                left_drive: key.0 .0,
                left_fixed: key.0 .1,
                right_drive: key.1 .0,
                right_fixed: key.1 .1,
                moves: v.len(),
                dv_cm: mean[0],
                lateral_cm: mean[1],
                dtheta_deg: mean[2],
                sd_dv_cm: sd[0],
                sd_lateral_cm: sd[1],
                sd_dtheta_deg: sd[2],
            }
        })
        .collect()
}

fn mean3(v: &[[f64; 3]]) -> [f64; 3] {
    let mut m = [0.0; 3];
    for x in v {
        for k in 0..3 {
            m[k] += x[k];
        }
    }
    m.map(|s| s / v.len() as f64)
}

/// A table indexed for lookup (the boat builds one from its parameters).
#[derive(Clone, Debug, Default)]
pub struct MotionIndex {
    by_key: HashMap<MoveKey, usize>,
}

impl MotionIndex {
    pub fn new(entries: &[MotionEntry]) -> Self {
        MotionIndex {
            by_key: entries
                .iter()
                .enumerate()
                .map(|(i, e)| (e.key(), i))
                .collect(),
        }
    }

    /// The entry of `key`, if it was measured.
    pub fn get<'a>(&self, entries: &'a [MotionEntry], key: MoveKey) -> Option<&'a MotionEntry> {
        self.by_key.get(&key).map(|&i| &entries[i])
    }
}

/// Check one measured move's motion, named `at`: its displacements (forward, sideways,
/// turn) and their spreads finite, the spreads ≥ 0. The table and the grounding
/// corrections hold the same measured values.
pub(crate) fn check_motion(at: &str, motion: [f64; 3], spreads: [f64; 3]) -> Result<(), String> {
    if motion.iter().chain(&spreads).any(|v| !v.is_finite()) {
        return Err(format!(
            "{at}: every displacement and spread must be finite"
        ));
    }
    if spreads.iter().any(|&sd| sd < 0.0) {
        return Err(format!("{at}: spreads must be ≥ 0"));
    }
    Ok(())
}

/// Check a table; the message names the entry.
pub(crate) fn validate(entries: &[MotionEntry]) -> Result<(), String> {
    let mut seen = HashMap::new();
    for (i, e) in entries.iter().enumerate() {
        let at = format!("boat.table[{i}]");
        check_motion(
            &at,
            [e.dv_cm, e.lateral_cm, e.dtheta_deg],
            [e.sd_dv_cm, e.sd_lateral_cm, e.sd_dtheta_deg],
        )?;
        let legs = |d: i32, f: u32| d.unsigned_abs() + f <= 4;
        if !legs(e.left_drive, e.left_fixed) || !legs(e.right_drive, e.right_fixed) {
            return Err(format!(
                "{at}: a side has four legs (|drive| + fixed ≤ 4), got left ({}, {}), right ({}, {})",
                e.left_drive, e.left_fixed, e.right_drive, e.right_fixed
            ));
        }
        if e.moves == 0 {
            return Err(format!("{at}.moves must be at least 1"));
        }
        if let Some(j) = seen.insert(e.key(), i) {
            return Err(format!("{at} has the key of boat.table[{j}]"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_move_needs_finite_motion_and_non_negative_spreads() {
        assert!(check_motion("m", [1.0, -0.5, 3.0], [0.0, 0.1, 0.2]).is_ok());
        let e = check_motion("m", [1.0, f64::NAN, 3.0], [0.0; 3]).unwrap_err();
        assert_eq!(e, "m: every displacement and spread must be finite");
        let e = check_motion("m", [1.0; 3], [0.0, f64::INFINITY, 0.0]).unwrap_err();
        assert_eq!(e, "m: every displacement and spread must be finite");
        let e = check_motion("m", [1.0; 3], [0.0, 0.0, -0.1]).unwrap_err();
        assert_eq!(e, "m: spreads must be ≥ 0");
    }

    fn mv(l: SideKey, r: SideKey, dv: f64, lat: f64, th: f64) -> MeasuredMove {
        MeasuredMove {
            key: (l, r),
            dv_cm: dv,
            lateral_cm: lat,
            dtheta_deg: th,
        }
    }

    #[test]
    fn entries_are_means_and_spreads_and_mirror_images_share_them() {
        let t = build_table(&[
            mv((2, 1), (0, 4), 1.0, 0.5, 4.0),
            mv((2, 1), (0, 4), 3.0, 1.5, 6.0),
            // The mirror of a move of the key ((0, 4), (2, 1)).
            mv((0, 4), (2, 1), 2.0, -1.0, -5.0),
        ]);
        assert_eq!(t.len(), 2);
        let e = t.iter().find(|e| e.key() == ((2, 1), (0, 4))).unwrap();
        assert_eq!(e.moves, 3);
        assert!((e.dv_cm - 2.0).abs() < 1e-12);
        assert!((e.lateral_cm - 1.0).abs() < 1e-12);
        assert!((e.dtheta_deg - 5.0).abs() < 1e-12);
        assert!((e.sd_dv_cm - 1.0).abs() < 1e-12, "{e:?}");
        let m = t.iter().find(|e| e.key() == ((0, 4), (2, 1))).unwrap();
        assert!((m.dtheta_deg + 5.0).abs() < 1e-12 && (m.lateral_cm + 1.0).abs() < 1e-12);
        assert!(validate(&t).is_ok());
    }

    #[test]
    fn a_single_move_gets_the_pooled_spread_and_the_key_follows_eq_18() {
        let t = build_table(&[
            mv((1, 0), (1, 0), 0.0, 0.0, 0.0),
            mv((1, 0), (1, 0), 2.0, 0.0, 0.0),
            mv((4, 0), (4, 0), 9.0, 0.0, 0.0),
        ]);
        let single = t.iter().find(|e| e.key() == ((4, 0), (4, 0))).unwrap();
        assert_eq!(single.moves, 1);
        assert!((single.sd_dv_cm - 2f64.sqrt()).abs() < 1e-12, "{single:?}");
        let c = SideCounts {
            n11: 1,
            n12: 3,
            n21: 1,
            n22: 0,
        };
        assert_eq!(move_key([c, SideCounts::default()]), ((2, 1), (0, 0)));
    }

    #[test]
    fn bad_tables_are_named() {
        let mut t = build_table(&[mv((1, 0), (1, 0), 1.0, 0.0, 0.0)]);
        t[0].right_fixed = 4;
        assert!(validate(&t).unwrap_err().contains("boat.table[0]"));
        let mut t = build_table(&[mv((1, 0), (1, 0), 1.0, 0.0, 0.0)]);
        t.push(t[0].clone());
        assert!(validate(&t).unwrap_err().contains("boat.table[1]"));
    }
}
