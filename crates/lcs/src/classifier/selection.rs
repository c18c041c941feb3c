//! Selection of the winner (eq 5): the log-weights of the weighted Boltzmann
//! distribution, −T_m σ_j² + ln λ_j + u_j/T, of every rule in one pass over the blocked
//! layout (the hot loop of a decision, compiled for AVX2 where the CPU has it), and what a
//! decision returns. Drawing from the log-weights is [`crate::sampling`]'s.

use rand::{Rng, RngCore};

use super::columns::{RuleColumns, LANES};
use super::matching::sigma2_lanes;
use super::rule::SensorVec;
use gaitlab_core::action::{Command, LegAction, N_LEGS};

/// ln of the eq (5) numerator, −T_m σ_j² + ln λ_j + u_j/T, of every rule into `out`
/// (`out.len()` = number of rules); returns the largest. The hot loop of a decision.
#[inline(always)]
pub(crate) fn log_weights_portable(
    x: &SensorVec,
    rules: &RuleColumns,
    t_m: f64,
    inv_t: f64,
    out: &mut [f64],
) -> f64 {
    let n = out.len();
    assert_eq!(n, rules.len());
    let log_weight = |s2: f64, ln_lambda: f64, u: f64| -t_m * s2 + ln_lambda + u * inv_t;
    // The maximum per lane (rule j in lane j mod LANES), folded at the end: one vector
    // max per block, so it no longer needs a pass of its own. NaN cannot occur (finite
    // inputs).
    let mut m = [f64::NEG_INFINITY; LANES];
    // One loop over all blocks, the partial last one included: with the tail handled
    // after the loop (a second inlined `sigma2_lanes`), LLVM vectorized the main loop
    // across sensors instead of lanes, with shuffles, slower than one rule per row.
    for (b, va) in rules.va.iter().enumerate() {
        let s2 = sigma2_lanes(x, va);
        let j0 = b * LANES;
        if let (Some(o), Some(ll), Some(u)) = (
            out.get_mut(j0..j0 + LANES),
            rules.ln_lambda.get(j0..j0 + LANES),
            rules.u.get(j0..j0 + LANES),
        ) {
            for r in 0..LANES {
                let l = log_weight(s2[r], ll[r], u[r]);
                o[r] = l;
                m[r] = if l > m[r] { l } else { m[r] };
            }
        } else {
            // The partial last block: its padding lanes (V = 0, W ⊙ 1/d = 0) are
            // computed but never written, so they cannot win.
            for r in 0..n - j0 {
                let l = log_weight(s2[r], rules.ln_lambda[j0 + r], rules.u[j0 + r]);
                out[j0 + r] = l;
                m[r] = if l > m[r] { l } else { m[r] };
            }
        }
    }
    m.into_iter()
        .fold(f64::NEG_INFINITY, |a, b| if b > a { b } else { a })
}

/// The same loop compiled for AVX2 (no FMA, so the results are bit-identical).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn log_weights_avx2(
    x: &SensorVec,
    rules: &RuleColumns,
    t_m: f64,
    inv_t: f64,
    out: &mut [f64],
) -> f64 {
    log_weights_portable(x, rules, t_m, inv_t, out)
}

/// [`log_weights_portable`], or the same loop for AVX2 where the CPU has it.
pub(crate) fn log_weights_dispatch(
    x: &SensorVec,
    rules: &RuleColumns,
    t_m: f64,
    inv_t: f64,
    out: &mut [f64],
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { log_weights_avx2(x, rules, t_m, inv_t, out) };
        }
    }
    log_weights_portable(x, rules, t_m, inv_t, out)
}

/// The result of [`ClassifierSystem::decide`](super::ClassifierSystem::decide).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Row of the winner in the rule arrays (valid until the next `reinforce`).
    pub index: usize,
    /// Stable id of the winner.
    pub id: u64,
    /// The command to execute.
    pub action: Command,
    /// m_w, the winner's matching rate (eq 4).
    pub matching: f64,
}

/// The command of an indefinite winner: a random action per leg, uniformly from
/// {1, 2, 3, 4} (§2.2).
pub(crate) fn random_command(rng: &mut dyn RngCore) -> Command {
    let mut legs = [LegAction::ForwardDown; N_LEGS];
    for leg in legs.iter_mut() {
        *leg = LegAction::ALL[rng.random_range(0..4)];
    }
    Command(legs)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::classifier::params::ClassifierParams;
    use crate::classifier::rule::{specificity, SensorRanges, N_S};

    /// The columns of a system with random sensor ranges (one sensor never varies:
    /// 1/d = 0), the indefinite rule and n − 1 random definite rules, some W entries
    /// exactly 0 or 1.
    fn random_columns(n: usize, params: &ClassifierParams, rng: &mut ChaCha8Rng) -> RuleColumns {
        let mut ranges = SensorRanges::new();
        for _ in 0..20 {
            let mut x: SensorVec = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
            x[3] = 7.0;
            ranges.observe(&x);
        }
        let inv_d = ranges.inv_d();
        let mut cols = RuleColumns::default();
        let ln_lambda0 = params.indefinite_lambda.ln();
        cols.push(&[0.0; N_S], &[0.0; N_S], &inv_d, ln_lambda0, params.u0);
        while cols.len() < n {
            let v = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
            let w = std::array::from_fn(|_| match rng.random_range(0..8) {
                0 => 0.0,
                1 => 1.0,
                _ => rng.random_range(0.0..1.0),
            });
            let u = rng.random_range(5.0..40.0);
            cols.push(&v, &w, &inv_d, specificity(&w).ln(), u);
        }
        cols
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn avx2_and_portable_log_weights_give_the_same_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let params = ClassifierParams::default();
        let (t_m, inv_t) = (params.t_m, 1.0 / params.temperature);
        for n in [1, 3, 299, 300, 301] {
            let cols = random_columns(n, &params, &mut rng);
            for _ in 0..5 {
                let x: SensorVec = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
                let mut portable = vec![0.0; n];
                let max_p = log_weights_portable(&x, &cols, t_m, inv_t, &mut portable);
                let mut dispatched = vec![0.0; n];
                let max_d = log_weights_dispatch(&x, &cols, t_m, inv_t, &mut dispatched);
                assert_eq!(bits(&portable), bits(&dispatched), "n = {n}");
                assert_eq!(max_p.to_bits(), max_d.to_bits());
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut avx2 = vec![0.0; n];
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    let max_a = unsafe { log_weights_avx2(&x, &cols, t_m, inv_t, &mut avx2) };
                    assert_eq!(bits(&portable), bits(&avx2), "n = {n}");
                    assert_eq!(max_p.to_bits(), max_a.to_bits());
                }
            }
        }
    }
}
