//! The rules stored column-wise, the layout the matching loop (the hot loop) reads.
//!
//! Rules are stored column-wise so that the matching loop over all rules reads memory in
//! order and vectorizes. The sensor vectors are blocked and transposed (an array of
//! structures of arrays): 4 rules per block (one AVX2 register of f64), sensor k of
//! those rules contiguous, so that one vector register holds sensor k of 4 rules and σ²
//! of the 4 rules is computed side by side in its lanes, with no horizontal sums (one
//! rule per `[f64; 16]` ended each σ² in a horizontal reduction, the bottleneck). V and
//! W ⊙ (1/d), what matching reads, are interleaved per sensor in one array; W is blocked
//! alike in its own. Each lane repeats the floating-point operations of one rule's σ² in
//! the same order, so the results do not depend on the layout or the instruction set.
//! u and ln λ are plain arrays, one entry per rule. Row 0 is always the one indefinite
//! rule (W = 0); every other row is a definite rule.

use super::rule::{scale, SensorVec, N_S};

/// Rules per block of the transposed sensor vectors: one AVX2 register of f64. 8 (two
/// registers per sensor) measured no faster.
pub(crate) const LANES: usize = 4;
/// One value per lane of a block.
pub(crate) type Lanes = [f64; LANES];

/// F sensor vectors of each of the [`LANES`] rules of a block, transposed to
/// `[k][field][lane]`: sensor k of one field of all the block's rules is one aligned
/// vector load. Lanes past the last rule are zero.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Transposed<const F: usize>(pub(crate) [[Lanes; F]; N_S]);

/// V (field 0) and W ⊙ (1/d) (field 1), interleaved per sensor: the matching loop reads
/// one stream, in order.
pub(crate) type MatchBlock = Transposed<2>;
const V: usize = 0;
const A: usize = 1;

/// W alone: read only to refresh W ⊙ (1/d) and to report rules, so kept out of the
/// matching stream.
type WBlock = Transposed<1>;

impl<const F: usize> Transposed<F> {
    const ZERO: Self = Transposed([[[0.0; LANES]; F]; N_S]);

    fn get(&self, field: usize, lane: usize) -> SensorVec {
        std::array::from_fn(|k| self.0[k][field][lane])
    }

    fn set(&mut self, field: usize, lane: usize, s: &SensorVec) {
        for (fields, &sk) in self.0.iter_mut().zip(s) {
            fields[field][lane] = sk;
        }
    }
}

/// Copy rule `from` over rule `to` (`from` ≥ `to`, as in an order-preserving compaction)
/// in a blocked array.
fn copy_rule<const F: usize>(blocks: &mut [Transposed<F>], from: usize, to: usize) {
    debug_assert!(from >= to);
    let (fb, tb) = (from / LANES, to / LANES);
    let (fl, tl) = (from % LANES, to % LANES);
    if fb == tb {
        for fields in &mut blocks[fb].0 {
            for f in fields {
                f[tl] = f[fl];
            }
        }
    } else {
        let (lo, hi) = blocks.split_at_mut(fb);
        for (dst, src) in lo[tb].0.iter_mut().zip(&hi[0].0) {
            for (d, s) in dst.iter_mut().zip(src) {
                d[tl] = s[fl];
            }
        }
    }
}

/// Keep the first n rules of a blocked array; the freed lanes of the last block become
/// zero padding again.
fn truncate_rules<const F: usize>(blocks: &mut Vec<Transposed<F>>, n: usize) {
    blocks.truncate(n.div_ceil(LANES));
    let used = n % LANES; // lanes in use in a partial last block
    if let (true, Some(last)) = (used != 0, blocks.last_mut()) {
        for fields in &mut last.0 {
            for f in fields {
                f[used..].fill(0.0);
            }
        }
    }
}

/// The per-rule arrays the matching loop reads. Rule i is lane i % LANES of block
/// i / LANES in `va` and `w`, and entry i of `ln_lambda` and `u`.
#[derive(Clone, Debug, Default)]
pub(crate) struct RuleColumns {
    /// V and W ⊙ (1/d); the latter refreshed whenever the sensor ranges change.
    pub(crate) va: Vec<MatchBlock>,
    w: Vec<WBlock>,
    pub(crate) ln_lambda: Vec<f64>,
    pub(crate) u: Vec<f64>,
}

impl RuleColumns {
    pub(crate) fn len(&self) -> usize {
        self.u.len()
    }

    pub(crate) fn push(
        &mut self,
        v: &SensorVec,
        w: &SensorVec,
        inv_d: &SensorVec,
        ln_lambda: f64,
        u: f64,
    ) {
        let (b, lane) = (self.len() / LANES, self.len() % LANES);
        if lane == 0 {
            self.va.push(MatchBlock::ZERO);
            self.w.push(WBlock::ZERO);
        }
        self.va[b].set(V, lane, v);
        self.va[b].set(A, lane, &scale(w, inv_d));
        self.w[b].set(0, lane, w);
        self.ln_lambda.push(ln_lambda);
        self.u.push(u);
    }

    pub(crate) fn v(&self, i: usize) -> SensorVec {
        self.va[i / LANES].get(V, i % LANES)
    }

    pub(crate) fn scaled_w(&self, i: usize) -> SensorVec {
        self.va[i / LANES].get(A, i % LANES)
    }

    pub(crate) fn w(&self, i: usize) -> SensorVec {
        self.w[i / LANES].get(0, i % LANES)
    }

    /// Copy rule `from` over rule `to` (`from` ≥ `to`).
    pub(crate) fn copy_row(&mut self, from: usize, to: usize) {
        copy_rule(&mut self.va, from, to);
        copy_rule(&mut self.w, from, to);
        self.ln_lambda[to] = self.ln_lambda[from];
        self.u[to] = self.u[from];
    }

    /// Keep the first n rules.
    pub(crate) fn truncate(&mut self, n: usize) {
        truncate_rules(&mut self.va, n);
        truncate_rules(&mut self.w, n);
        self.ln_lambda.truncate(n);
        self.u.truncate(n);
    }

    /// Recompute W ⊙ inv_d for every rule, the same product as [`scale`] (padding lanes
    /// stay 0 · inv_d = 0).
    pub(crate) fn rescale(&mut self, inv_d: &SensorVec) {
        for (va, w) in self.va.iter_mut().zip(&self.w) {
            for ((va_k, [w_k]), &inv_dk) in va.0.iter_mut().zip(&w.0).zip(inv_d) {
                for (a, &w) in va_k[A].iter_mut().zip(w_k) {
                    *a = w * inv_dk;
                }
            }
        }
    }

    /// Every padding lane (past the last rule) of the last block is zero, and there is
    /// no block beyond the last rule (for tests of the layout's upkeep).
    #[cfg(test)]
    pub(crate) fn padding_is_zero(&self) -> bool {
        let n = self.len();
        let lanes = n % LANES..if n % LANES == 0 { 0 } else { LANES };
        let last_va = self.va.last().unwrap();
        let last_w = self.w.last().unwrap();
        self.va.len() == n.div_ceil(LANES)
            && self.w.len() == n.div_ceil(LANES)
            && lanes.into_iter().all(|l| {
                last_va.get(V, l) == [0.0; N_S]
                    && last_va.get(A, l) == [0.0; N_S]
                    && last_w.get(0, l) == [0.0; N_S]
            })
    }
}
