//! How well a rule matches a state: the weighted squared distance σ² (eq 3), rule by rule
//! and [`LANES`] rules at a time in the blocked layout, and the matching rate (eq 4).

use super::columns::{Lanes, MatchBlock, LANES};
use super::rule::{scale, SensorVec, N_S};

/// Eq (3): normalized weighted squared distance, with `inv_d[k]` = 1/d_k (0 where d_k = 0:
/// a sensor that has never varied carries no information).
pub fn sigma2(x: &SensorVec, v: &SensorVec, w: &SensorVec, inv_d: &SensorVec) -> f64 {
    sigma2_scaled(x, v, &scale(w, inv_d))
}

/// Eq (3) with the weights pre-divided by d_k (`a_k = w_k / d_k`). Four partial sums
/// (sensors k ≡ l mod 4) and a pairwise finish: the order of the additions is fixed here,
/// and [`sigma2_lanes`] repeats it exactly, so every path gives the same bits.
#[inline(always)]
pub(crate) fn sigma2_scaled(x: &SensorVec, v: &SensorVec, a: &SensorVec) -> f64 {
    let mut acc = [0.0; 4];
    for k in (0..N_S).step_by(4) {
        for l in 0..4 {
            let t = (x[k + l] - v[k + l]) * a[k + l];
            acc[l] += t * t;
        }
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) / N_S as f64
}

/// [`sigma2_scaled`] of the [`LANES`] rules of one block at once. Each lane performs the
/// very operations of `sigma2_scaled` in the same order; the rules sit side by side in
/// the lanes of a vector, so the loop is plain vertical arithmetic and the per-rule sums
/// need no horizontal reduction.
#[inline(always)]
pub(crate) fn sigma2_lanes(x: &SensorVec, va: &MatchBlock) -> Lanes {
    let mut acc = [[0.0; LANES]; 4];
    for k in (0..N_S).step_by(4) {
        for l in 0..4 {
            let [vk, ak] = &va.0[k + l];
            for r in 0..LANES {
                let t = (x[k + l] - vk[r]) * ak[r];
                acc[l][r] += t * t;
            }
        }
    }
    let mut s2 = [0.0; LANES];
    for r in 0..LANES {
        s2[r] = ((acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r])) / N_S as f64;
    }
    s2
}

/// Eq (4): matching rate.
pub fn matching_rate(t_m: f64, sigma2: f64) -> f64 {
    (-t_m * sigma2).exp()
}
