//! Sampling a winner from log-weights (the weighted Boltzmann distribution of eq 5),
//! safely and fast.
//!
//! Weights are taken relative to the largest (log-sum-exp), so e^{u/T} never overflows.
//! The exponential is a branch-free Cody–Waite reduction with a degree-13 polynomial
//! (within 2 ulp of `f64::exp`), which vectorizes; as plain IEEE arithmetic in a fixed
//! order it gives the same bits on every platform, unlike a libm call. Weights more
//! than [`CUTOFF`] below the largest count as zero.

/// Log-weights this far below the largest are left out: e^−50 ≈ 2e−22, far below the
/// 2.2e−16 resolution of the sum even over 10⁴ rules.
pub(crate) const CUTOFF: f64 = 50.0;

/// Rules per block of the two-level cumulative sum.
const BLOCK: usize = 16;

// ln 2 split as in fdlibm: the high part has trailing zero bits, so k·LN2_HI is exact.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// 1.5 · 2^52: adding it rounds a small double to an integer in its low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// e^d for d ≤ 0; 0 for d < −[`CUTOFF`] (and for NaN or −∞).
#[inline(always)]
pub(crate) fn exp_rel(d: f64) -> f64 {
    let keep = d >= -CUTOFF; // false for NaN
    let d = if keep { d } else { 0.0 };
    // d = k ln2 + r, |r| ≤ ln2/2. Adding ROUND_MAGIC puts k in the low mantissa bits, so
    // k is read with integer arithmetic (which vectorizes) instead of a float→int cast.
    let t = d * LOG2_E + ROUND_MAGIC;
    let kf = t - ROUND_MAGIC;
    let k_bits = t.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    let r = (d - kf * LN2_HI) - kf * LN2_LO;
    // e^r by Horner on the Taylor series to r^13 (truncation < 1e-17 for |r| ≤ 0.35).
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    // 2^k, k ∈ [−73, 0], built from its exponent bits.
    let two_k = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    if keep {
        p * two_k
    } else {
        0.0
    }
}

/// Replace log-weights by weights relative to `max` and return the block sums.
#[inline(always)]
fn weights_portable(log_w: &mut [f64], max: f64, blocks: &mut Vec<f64>) {
    for l in log_w.iter_mut() {
        *l = exp_rel(*l - max);
    }
    blocks.clear();
    for chunk in log_w.chunks(BLOCK) {
        // Fixed summation order: four interleaved partial sums, then a pairwise finish.
        let mut acc = [0.0; 4];
        for quad in chunk.chunks(4) {
            for (a, &e) in acc.iter_mut().zip(quad) {
                *a += e;
            }
        }
        blocks.push((acc[0] + acc[1]) + (acc[2] + acc[3]));
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn weights_avx2(log_w: &mut [f64], max: f64, blocks: &mut Vec<f64>) {
    weights_portable(log_w, max, blocks)
}

fn weights(log_w: &mut [f64], max: f64, blocks: &mut Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { weights_avx2(log_w, max, blocks) };
        }
    }
    weights_portable(log_w, max, blocks)
}

/// Draw an index with probability proportional to e^{log_w[j]}, given the largest
/// log-weight `max` and a uniform number `u01` in [0, 1). `log_w` is overwritten with the
/// relative weights; `blocks` is scratch. Returns `None` only for an empty slice.
pub(crate) fn sample(
    log_w: &mut [f64],
    max: f64,
    u01: f64,
    blocks: &mut Vec<f64>,
) -> Option<usize> {
    if log_w.is_empty() {
        return None;
    }
    weights(log_w, max, blocks);
    let total: f64 = blocks.iter().sum(); // ≥ 1: the largest weight is e^0
    let mut r = u01 * total;
    let mut chosen = None;
    for (b, &s) in blocks.iter().enumerate() {
        if r < s {
            let start = b * BLOCK;
            let end = (start + BLOCK).min(log_w.len());
            for (j, &e) in log_w[start..end].iter().enumerate() {
                if r < e {
                    chosen = Some(start + j);
                    break;
                }
                r -= e;
            }
            // Rounding inside the block can leave r just past its last weight.
            chosen = chosen.or_else(|| (start..end).rev().find(|&j| log_w[j] > 0.0));
            break;
        }
        r -= s;
    }
    // Rounding over the blocks can leave r just past the total: take the last weight.
    chosen.or_else(|| (0..log_w.len()).rev().find(|&j| log_w[j] > 0.0))
}

/// Probabilities from log-weights (for reports and tests), computed with the same
/// exponential as [`sample`].
pub(crate) fn probabilities(log_w: &[f64]) -> Vec<f64> {
    let max = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut w = log_w.to_vec();
    let mut blocks = Vec::new();
    weights(&mut w, max, &mut blocks);
    let total: f64 = blocks.iter().sum();
    w.into_iter().map(|e| e / total).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn exp_rel_is_within_two_ulp_of_std_exp() {
        let mut worst = 0;
        let n = 200_000;
        for i in 0..=n {
            let d = -CUTOFF * i as f64 / n as f64;
            worst = worst.max(ulps(exp_rel(d), d.exp()));
        }
        assert!(worst <= 2, "worst error {worst} ulp");
        assert_eq!(exp_rel(0.0), 1.0);
    }

    #[test]
    fn exp_rel_cuts_off_far_below_and_nan() {
        assert_eq!(exp_rel(-CUTOFF - 1e-9), 0.0);
        assert_eq!(exp_rel(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp_rel(f64::NAN), 0.0);
        assert!(exp_rel(-CUTOFF) > 0.0);
    }

    #[test]
    fn sample_follows_the_cumulative_weights() {
        // Weights 1, 2, 1 (ln scale): boundaries at 1/4 and 3/4 of the total.
        let base = [0.0, 2f64.ln(), 0.0];
        let pick = |u: f64| {
            let mut w = base;
            let mut b = Vec::new();
            sample(&mut w, 2f64.ln(), u, &mut b).unwrap()
        };
        assert_eq!(pick(0.0), 0);
        assert_eq!(pick(0.2499), 0);
        assert_eq!(pick(0.2501), 1);
        assert_eq!(pick(0.7499), 1);
        assert_eq!(pick(0.7501), 2);
        assert_eq!(pick(0.999_999_999), 2);
    }

    #[test]
    fn sample_crosses_blocks_and_skips_zero_weights() {
        // 40 rules, only rule 33 and rule 5 have weight; everything else is cut off.
        let mut base = vec![-1000.0; 40];
        base[5] = 0.0;
        base[33] = 0.0;
        for (u, want) in [(0.1, 5), (0.49, 5), (0.51, 33), (0.99, 33)] {
            let mut w = base.clone();
            let mut b = Vec::new();
            assert_eq!(sample(&mut w, 0.0, u, &mut b), Some(want), "u={u}");
        }
        assert_eq!(sample(&mut [], 0.0, 0.5, &mut Vec::new()), None);
    }

    #[test]
    fn probabilities_sum_to_one_and_survive_huge_log_weights() {
        let p = probabilities(&[5000.0 / 3.0, 5000.0 / 3.0 - 2f64.ln(), -1e300]);
        // ln-weights near 1667 carry ~2e-13 absolute rounding.
        assert!((p[0] - 2.0 / 3.0).abs() < 1e-12);
        assert!((p[1] - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(p[2], 0.0);
    }

    #[test]
    fn vector_and_portable_paths_give_the_same_bits() {
        let log_w: Vec<f64> = (0..1000)
            .map(|i| -((i * 7919) % 613) as f64 / 10.0)
            .collect();
        let mut a = log_w.clone();
        let mut ba = Vec::new();
        weights_portable(&mut a, 0.0, &mut ba);
        let mut b = log_w.clone();
        let mut bb = Vec::new();
        weights(&mut b, 0.0, &mut bb);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(ba.iter().zip(&bb).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
