//! A rule r = ⟨V, W, u, a⟩ (eq 1) and what it is made of: sensor vectors, the
//! specificity λ of its weights (eq 2), and the observed sensor ranges d_k that scale W.

use serde::{Deserialize, Serialize};

use gaitlab_core::action::{Command, N_JOINTS};

/// n_s, the number of sensors.
pub const N_S: usize = N_JOINTS;
/// A sensor vector X, or a rule's V or W.
pub type SensorVec = [f64; N_S];

/// A rule as stored and exchanged (eq 1: r = ⟨V, W, u, a⟩, plus a stable id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Stable id; 0 is the indefinite rule, others count up in order of creation.
    pub id: u64,
    pub v: SensorVec,
    pub w: SensorVec,
    pub u: f64,
    /// The action; the indefinite rule's is unused (it draws a random one).
    pub action: Command,
}

/// Eq (2): the specificity λ of a weight vector.
pub fn specificity(w: &SensorVec) -> f64 {
    w.iter().sum::<f64>() / N_S as f64
}

/// w ⊙ inv_d: the weights pre-divided by the sensor ranges, as matching reads them
/// (eq 3).
pub(crate) fn scale(w: &SensorVec, inv_d: &SensorVec) -> SensorVec {
    let mut a = [0.0; N_S];
    for k in 0..N_S {
        a[k] = w[k] * inv_d[k];
    }
    a
}

/// Observed range of each sensor (for d_k, eq 3): min and max, `None` before the first
/// observation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct SensorRanges(pub Vec<Option<(f64, f64)>>);

impl SensorRanges {
    pub(crate) fn new() -> Self {
        SensorRanges(vec![None; N_S])
    }

    /// Widen the ranges to include x; whether any range changed.
    pub(crate) fn observe(&mut self, x: &SensorVec) -> bool {
        let mut changed = false;
        for (r, &xi) in self.0.iter_mut().zip(x) {
            match r {
                None => {
                    *r = Some((xi, xi));
                    changed = true;
                }
                Some((lo, hi)) => {
                    if xi < *lo {
                        *lo = xi;
                        changed = true;
                    }
                    if xi > *hi {
                        *hi = xi;
                        changed = true;
                    }
                }
            }
        }
        changed
    }

    /// d_k = max − min observed so far (0 before any observation).
    pub fn d(&self) -> SensorVec {
        let mut d = [0.0; N_S];
        for (dk, r) in d.iter_mut().zip(&self.0) {
            *dk = r.map_or(0.0, |(lo, hi)| hi - lo);
        }
        d
    }

    /// 1/d_k, 0 where d_k = 0 (a sensor that has never varied carries no information).
    pub(crate) fn inv_d(&self) -> SensorVec {
        self.d().map(|d| if d > 0.0 { 1.0 / d } else { 0.0 })
    }
}
