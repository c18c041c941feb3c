//! The learning classifier system of the paper (§2, eqs 1–15) in continuous state and
//! action spaces, with the decisions of docs/decisions.md §3.
//!
//! Rules are stored column-wise so that the matching loop over all rules — the hot loop —
//! reads memory in order and vectorizes. The sensor vectors are blocked and transposed (an
//! array of structures of arrays): 4 rules per block (one AVX2 register of f64), sensor k
//! of those rules contiguous, so that one vector register holds sensor k of 4 rules and σ²
//! of the 4 rules is computed side by side in its lanes, with no horizontal sums (one rule
//! per `[f64; 16]` ended each σ² in a horizontal reduction, the bottleneck). V and
//! W ⊙ (1/d), what matching reads, are interleaved per sensor in one array; W is blocked
//! alike in its own. Each lane repeats the floating-point operations of one rule's σ² in
//! the same order, so the results do not depend on the layout or the instruction set.
//! u and ln λ are plain arrays, one entry per rule. Row 0 is always the one indefinite
//! rule (W = 0); every other row is a definite rule.
//!
//! Order within one step (the same for every body):
//! 1. [`ClassifierSystem::observe`] (when learning) updates the sensor ranges d_k with X;
//!    [`ClassifierSystem::decide`] matches every rule
//!    (eqs 3–4), pick the winner by the weighted Boltzmann distribution (eq 5); the
//!    indefinite winner draws a random command.
//! 2. The body executes the command; the task classifies the outcome.
//! 3. [`ClassifierSystem::reinforce`]: push the winner on the chain; bucket brigade from the
//!    winner to the previous winner with the utilities as they were when the winner fired
//!    (eqs 7–8); direct payoff along the chain (eq 6); taxation of a definite winner (eq 9);
//!    evaporation of all rules on reaching the goal (eq 10); reproduction unless the step
//!    went back or fell (eqs 11–15); removal of definite rules below u_min.

use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

use crate::sampling;
use gaitlab_core::action::{Command, LegAction, N_JOINTS, N_LEGS};
use gaitlab_core::task::Event;

/// n_s, the number of sensors.
pub const N_S: usize = N_JOINTS;
/// A sensor vector X, or a rule's V or W.
pub type SensorVec = [f64; N_S];

/// How the indefinite rule's utility evolves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum IndefiniteUtility {
    /// Updated like any rule's (payoff, bucket brigade, evaporation), tax-free. Default.
    #[default]
    Learned,
    /// Frozen at u0 (for comparison; a prototype rarely learned with it, docs/decisions.md §3).
    Frozen,
}

/// Who a punishment reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PunishScope {
    /// Spread back along the winner chain like a reward (eq 6). Default.
    #[default]
    Chain,
    /// The current winner only.
    Winner,
}

/// When a definite winner reproduces a generalized child (eq 13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Generalization {
    /// As printed: m_w < θ_r = exp(−T_r u_w). Default.
    #[default]
    Paper,
    /// The other reading of §2.4's prose: θ_r < m_w < 1 (a close but inexact match).
    Inverted,
}

/// Parameters of the classifier system, named after the paper's symbols. Defaults are
/// the paper's §5 values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifierParams {
    /// P for the global reward (reaching the goal). Default 5.
    pub global_reward: f64,
    /// P for the local reward (forward motion). Default 5.
    pub local_reward: f64,
    /// Punishment as a fraction of the punished rule's own utility: P = −f·u. Default 0.05.
    pub punishment_fraction: f64,
    /// u0: utility of the indefinite rule at the start. Default 10.
    pub u0: f64,
    /// u_min: definite rules whose utility falls below it are removed. Default 9.5.
    pub u_min: f64,
    /// c_f: tax rate of a definite winner (eq 9). Default 0.015.
    pub c_f: f64,
    /// γ: discount of the payoff along the winner chain (eq 6), 0 < γ < 1. Default 0.8.
    pub gamma: f64,
    /// κ: bucket brigade hand-over rate (eq 8), κ ∈ [0, 1]. Default 0.1.
    pub kappa: f64,
    /// η: evaporation rate on reaching the goal (eq 10), η < 1. Default 0.98.
    pub eta: f64,
    /// T: selection temperature (eq 5). Default 3.
    pub temperature: f64,
    /// T_m: matching constant (eq 4). Default 100.
    pub t_m: f64,
    /// T_r: reproduction threshold constant (eq 13). Default 0.5.
    pub t_r: f64,
    /// N: depth of the winner chain for profit sharing (eq 6); the payoff reaches the
    /// current winner and the N previous ones. Not given in the paper. Default 8: two
    /// cycles of the four Table 1 leg actions (back-down, lift, swing, lower), so a reward
    /// for a propulsive step reaches every rule of the cycles that set it up (γ⁸ = 0.17).
    /// In a sweep over 60 seeds (docs/interpretations.md) N = 8 learned in 59, N = 5 in 55.
    pub chain_depth: usize,
    /// λ used for the indefinite rule in eq (5) only (its W = 0 would give 0). Default 1.
    pub indefinite_lambda: f64,
    /// How the indefinite rule's utility evolves. Default `learned`.
    pub indefinite_utility: IndefiniteUtility,
    /// Who a punishment reaches. Default `chain`.
    pub punish: PunishScope,
    /// When a definite winner generalizes (eq 13). Default `paper` (m_w < θ_r).
    pub generalization: Generalization,
}

impl Default for ClassifierParams {
    fn default() -> Self {
        ClassifierParams {
            global_reward: 5.0,
            local_reward: 5.0,
            punishment_fraction: 0.05,
            u0: 10.0,
            u_min: 9.5,
            c_f: 0.015,
            gamma: 0.8,
            kappa: 0.1,
            eta: 0.98,
            temperature: 3.0,
            t_m: 100.0,
            t_r: 0.5,
            chain_depth: 8,
            indefinite_lambda: 1.0,
            indefinite_utility: IndefiniteUtility::Learned,
            punish: PunishScope::Chain,
            generalization: Generalization::Paper,
        }
    }
}

impl ClassifierParams {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            ("global_reward", self.global_reward),
            ("local_reward", self.local_reward),
            ("punishment_fraction", self.punishment_fraction),
            ("u0", self.u0),
            ("u_min", self.u_min),
            ("c_f", self.c_f),
            ("gamma", self.gamma),
            ("kappa", self.kappa),
            ("eta", self.eta),
            ("temperature", self.temperature),
            ("t_m", self.t_m),
            ("t_r", self.t_r),
            ("indefinite_lambda", self.indefinite_lambda),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(format!("classifier.{name} must be finite, got {v}"));
            }
        }
        let check = |ok: bool, name: &str, rule: &str, v: f64| {
            if ok {
                Ok(())
            } else {
                Err(format!("classifier.{name} must be {rule}, got {v}"))
            }
        };
        check(self.u0 > 0.0, "u0", "> 0", self.u0)?;
        check(self.u_min >= 0.0, "u_min", ">= 0", self.u_min)?;
        check((0.0..1.0).contains(&self.c_f), "c_f", "in [0, 1)", self.c_f)?;
        check(
            self.gamma > 0.0 && self.gamma < 1.0,
            "gamma",
            "in (0, 1)",
            self.gamma,
        )?;
        check(
            (0.0..=1.0).contains(&self.kappa),
            "kappa",
            "in [0, 1]",
            self.kappa,
        )?;
        check(
            self.eta > 0.0 && self.eta < 1.0,
            "eta",
            "in (0, 1)",
            self.eta,
        )?;
        check(
            self.temperature > 0.0,
            "temperature",
            "> 0",
            self.temperature,
        )?;
        check(self.t_m >= 0.0, "t_m", ">= 0", self.t_m)?;
        check(self.t_r >= 0.0, "t_r", ">= 0", self.t_r)?;
        check(
            (0.0..1.0).contains(&self.punishment_fraction),
            "punishment_fraction",
            "in [0, 1)",
            self.punishment_fraction,
        )?;
        check(
            self.indefinite_lambda > 0.0 && self.indefinite_lambda <= 1.0,
            "indefinite_lambda",
            "in (0, 1]",
            self.indefinite_lambda,
        )?;
        Ok(())
    }
}

/// Eq (2): the specificity λ of a weight vector.
pub fn specificity(w: &SensorVec) -> f64 {
    w.iter().sum::<f64>() / N_S as f64
}

/// Eq (3): normalized weighted squared distance, with `inv_d[k]` = 1/d_k (0 where d_k = 0:
/// a sensor that has never varied carries no information).
pub fn sigma2(x: &SensorVec, v: &SensorVec, w: &SensorVec, inv_d: &SensorVec) -> f64 {
    sigma2_scaled(x, v, &scale(w, inv_d))
}

/// Eq (3) with the weights pre-divided by d_k (`a_k = w_k / d_k`). Four partial sums
/// (sensors k ≡ l mod 4) and a pairwise finish: the order of the additions is fixed here,
/// and [`sigma2_lanes`] repeats it exactly, so every path gives the same bits.
#[inline(always)]
fn sigma2_scaled(x: &SensorVec, v: &SensorVec, a: &SensorVec) -> f64 {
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
fn sigma2_lanes(x: &SensorVec, va: &MatchBlock) -> Lanes {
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

/// ln of the eq (5) numerator, −T_m σ_j² + ln λ_j + u_j/T, of every rule into `out`
/// (`out.len()` = number of rules); returns the largest. The hot loop of a decision.
#[inline(always)]
fn log_weights_portable(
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
unsafe fn log_weights_avx2(
    x: &SensorVec,
    rules: &RuleColumns,
    t_m: f64,
    inv_t: f64,
    out: &mut [f64],
) -> f64 {
    log_weights_portable(x, rules, t_m, inv_t, out)
}

fn log_weights_dispatch(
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

/// w ⊙ inv_d.
fn scale(w: &SensorVec, inv_d: &SensorVec) -> SensorVec {
    let mut a = [0.0; N_S];
    for k in 0..N_S {
        a[k] = w[k] * inv_d[k];
    }
    a
}

/// Rules per block of the transposed sensor vectors: one AVX2 register of f64. 8 (two
/// registers per sensor) measured no faster.
const LANES: usize = 4;
/// One value per lane of a block.
type Lanes = [f64; LANES];

/// F sensor vectors of each of the [`LANES`] rules of a block, transposed to
/// `[k][field][lane]`: sensor k of one field of all the block's rules is one aligned
/// vector load. Lanes past the last rule are zero.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Transposed<const F: usize>([[Lanes; F]; N_S]);

/// V (field 0) and W ⊙ (1/d) (field 1), interleaved per sensor: the matching loop reads
/// one stream, in order.
type MatchBlock = Transposed<2>;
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
struct RuleColumns {
    /// V and W ⊙ (1/d); the latter refreshed whenever the sensor ranges change.
    va: Vec<MatchBlock>,
    w: Vec<WBlock>,
    ln_lambda: Vec<f64>,
    u: Vec<f64>,
}

impl RuleColumns {
    fn len(&self) -> usize {
        self.u.len()
    }

    fn push(&mut self, v: &SensorVec, w: &SensorVec, inv_d: &SensorVec, ln_lambda: f64, u: f64) {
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

    fn v(&self, i: usize) -> SensorVec {
        self.va[i / LANES].get(V, i % LANES)
    }

    fn scaled_w(&self, i: usize) -> SensorVec {
        self.va[i / LANES].get(A, i % LANES)
    }

    fn w(&self, i: usize) -> SensorVec {
        self.w[i / LANES].get(0, i % LANES)
    }

    /// Copy rule `from` over rule `to` (`from` ≥ `to`).
    fn copy_row(&mut self, from: usize, to: usize) {
        copy_rule(&mut self.va, from, to);
        copy_rule(&mut self.w, from, to);
        self.ln_lambda[to] = self.ln_lambda[from];
        self.u[to] = self.u[from];
    }

    /// Keep the first n rules.
    fn truncate(&mut self, n: usize) {
        truncate_rules(&mut self.va, n);
        truncate_rules(&mut self.w, n);
        self.ln_lambda.truncate(n);
        self.u.truncate(n);
    }

    /// Recompute W ⊙ inv_d for every rule, the same product as [`scale`] (padding lanes
    /// stay 0 · inv_d = 0).
    fn rescale(&mut self, inv_d: &SensorVec) {
        for (va, w) in self.va.iter_mut().zip(&self.w) {
            for ((va_k, [w_k]), &inv_dk) in va.0.iter_mut().zip(&w.0).zip(inv_d) {
                for (a, &w) in va_k[A].iter_mut().zip(w_k) {
                    *a = w * inv_dk;
                }
            }
        }
    }
}

/// Eq (4): matching rate.
pub fn matching_rate(t_m: f64, sigma2: f64) -> f64 {
    (-t_m * sigma2).exp()
}

/// Eq (13): reproduction threshold θ_r.
pub fn reproduction_threshold(t_r: f64, u: f64) -> f64 {
    (-t_r * u).exp()
}

/// Eq (14) as amended by docs/decisions.md §3: weights of a generalized child from the state x and
/// the parent's state v, w_i = 1 − |x_i − v_i| / d_i clamped to [0, 1] (1 where d_i = 0).
pub fn generalized_weights(x: &SensorVec, parent_v: &SensorVec, inv_d: &SensorVec) -> SensorVec {
    let mut w = [0.0; N_S];
    for k in 0..N_S {
        w[k] = if inv_d[k] == 0.0 {
            1.0
        } else {
            (1.0 - (x[k] - parent_v[k]).abs() * inv_d[k]).clamp(0.0, 1.0)
        };
    }
    w
}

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

/// Observed range of each sensor (for d_k, eq 3): min and max, `None` before the first
/// observation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct SensorRanges(pub Vec<Option<(f64, f64)>>);

impl SensorRanges {
    fn new() -> Self {
        SensorRanges(vec![None; N_S])
    }

    fn observe(&mut self, x: &SensorVec) -> bool {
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

    fn inv_d(&self) -> SensorVec {
        self.d().map(|d| if d > 0.0 { 1.0 / d } else { 0.0 })
    }
}

/// The result of [`ClassifierSystem::decide`].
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

/// What kind of child a step produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Child {
    /// Memorized from the indefinite rule (eq 11).
    Memorized,
    /// Generalized from a definite rule (eq 14).
    Generalized,
}

/// What [`ClassifierSystem::reinforce`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Credit {
    /// Payoff P given at the head of the chain (0 for a neutral step).
    pub payoff: f64,
    /// The child produced, if any (it may already have been removed, see `removed`).
    pub child: Option<Child>,
    /// Definite rules removed for falling below u_min.
    pub removed: usize,
}

/// The classifier system: rules, sensor ranges and the winner chain.
#[derive(Clone, Debug)]
pub struct ClassifierSystem {
    params: ClassifierParams,
    ids: Vec<u64>,
    /// V, W ⊙ (1/d), ln λ and u (what the matching loop reads), and W.
    cols: RuleColumns,
    /// λ per rule (eq 2); for the indefinite rule the eq (5) stand-in.
    lambda: Vec<f64>,
    action: Vec<Command>,
    ranges: SensorRanges,
    inv_d: SensorVec,
    /// Rows of the current and previous winners, most recent first (≤ max(N, 1) + 1);
    /// `None` where that winner has since been removed, so that γ^k still counts steps.
    chain: Vec<Option<usize>>,
    next_id: u64,
    /// Scratch for the selection log-weights and block sums, kept to avoid allocating
    /// per decision.
    scratch: Vec<f64>,
    blocks: Vec<f64>,
}

impl ClassifierSystem {
    /// A fresh system: the indefinite rule alone, with utility u0 (§2.1).
    pub fn new(params: ClassifierParams) -> Self {
        let mut cs = ClassifierSystem {
            ids: Vec::new(),
            cols: RuleColumns::default(),
            lambda: Vec::new(),
            action: Vec::new(),
            ranges: SensorRanges::new(),
            inv_d: [0.0; N_S],
            chain: Vec::with_capacity(params.chain_depth + 1),
            next_id: 1,
            scratch: Vec::new(),
            blocks: Vec::new(),
            params,
        };
        let u0 = cs.params.u0;
        cs.push_row(0, [0.0; N_S], [0.0; N_S], u0, Command::STANDING);
        cs
    }

    /// Rebuild a system from stored rules (row 0 must be the indefinite rule).
    pub fn from_parts(
        params: ClassifierParams,
        rules: Vec<Rule>,
        ranges: SensorRanges,
        next_id: u64,
    ) -> Result<Self, String> {
        let first = rules.first().ok_or("the rule set has no rules")?;
        if first.id != 0 || first.w.iter().any(|&w| w != 0.0) {
            return Err("rule 0 must be the indefinite rule (id 0, W = 0)".into());
        }
        if ranges.0.len() != N_S {
            return Err(format!(
                "sensor_ranges has {} entries, expected {N_S}",
                ranges.0.len()
            ));
        }
        let mut seen = std::collections::HashSet::new();
        for (i, r) in rules.iter().enumerate() {
            if !seen.insert(r.id) {
                return Err(format!("rules[{i}]: duplicate id {}", r.id));
            }
            if i > 0 && r.id == 0 {
                return Err(format!(
                    "rules[{i}]: id 0 is reserved for the indefinite rule"
                ));
            }
            if r.id >= next_id {
                return Err(format!(
                    "rules[{i}]: id {} is not below next_id {next_id}",
                    r.id
                ));
            }
            if !r.u.is_finite() {
                return Err(format!("rules[{i}].u is not finite"));
            }
            if r.v.iter().any(|x| !x.is_finite()) {
                return Err(format!("rules[{i}].v has a non-finite value"));
            }
            if r.w.iter().any(|w| !(0.0..=1.0).contains(w)) {
                return Err(format!("rules[{i}].w must lie in [0, 1]"));
            }
        }
        if ranges
            .0
            .iter()
            .flatten()
            .any(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo <= hi))
        {
            return Err("sensor_ranges: each entry must be [min, max] with min <= max".into());
        }
        let mut cs = ClassifierSystem::new(params);
        cs.ids.clear();
        cs.cols = RuleColumns::default();
        cs.lambda.clear();
        cs.action.clear();
        cs.ranges = ranges;
        cs.inv_d = cs.ranges.inv_d();
        for r in rules {
            cs.push_row(r.id, r.v, r.w, r.u, r.action);
        }
        cs.next_id = next_id;
        Ok(cs)
    }

    fn push_row(&mut self, id: u64, v: SensorVec, w: SensorVec, u: f64, action: Command) {
        let lambda = if id == 0 {
            self.params.indefinite_lambda
        } else {
            specificity(&w)
        };
        self.ids.push(id);
        self.cols.push(&v, &w, &self.inv_d, lambda.ln(), u);
        self.lambda.push(lambda);
        self.action.push(action);
    }

    pub fn params(&self) -> &ClassifierParams {
        &self.params
    }

    /// n_r, the number of rules (the indefinite rule included).
    pub fn len(&self) -> usize {
        self.cols.len()
    }

    /// Never true: the indefinite rule always exists.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Utilities by row.
    pub fn utilities(&self) -> &[f64] {
        &self.cols.u
    }

    /// The observed sensor ranges.
    pub fn ranges(&self) -> &SensorRanges {
        &self.ranges
    }

    /// The id the next child will get.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// The rules as exchanged, in row order.
    pub fn rules(&self) -> Vec<Rule> {
        (0..self.len()).map(|i| self.rule(i)).collect()
    }

    /// One rule by row.
    pub fn rule(&self, i: usize) -> Rule {
        Rule {
            id: self.ids[i],
            v: self.cols.v(i),
            w: self.cols.w(i),
            u: self.cols.u[i],
            action: self.action[i],
        }
    }

    /// λ of the rule at row i as eq (8) sees it (0 for the indefinite rule).
    fn lambda_eq8(&self, i: usize) -> f64 {
        if i == 0 {
            0.0
        } else {
            self.lambda[i]
        }
    }

    /// Forget the winner chain (at the start of each episode).
    pub fn begin_episode(&mut self) {
        self.chain.clear();
    }

    /// Record X in the sensor ranges (d_k is "observed during the learning process").
    pub fn observe(&mut self, x: &SensorVec) {
        if self.ranges.observe(x) {
            self.inv_d = self.ranges.inv_d();
            self.cols.rescale(&self.inv_d);
        }
    }

    /// Log of the eq (5) numerator of every rule into `self.scratch`; returns the max.
    fn log_weights(&mut self, x: &SensorVec) -> f64 {
        self.scratch.resize(self.len(), 0.0);
        let inv_t = 1.0 / self.params.temperature;
        log_weights_dispatch(x, &self.cols, self.params.t_m, inv_t, &mut self.scratch)
    }

    /// Eq (5): the probability of each rule to win in state x (for tests and reports).
    pub fn selection_probabilities(&mut self, x: &SensorVec) -> Vec<f64> {
        self.log_weights(x);
        sampling::probabilities(&self.scratch)
    }

    /// Eq (4) for the rule at row i in state x.
    pub fn matching(&self, i: usize, x: &SensorVec) -> f64 {
        matching_rate(
            self.params.t_m,
            sigma2_scaled(x, &self.cols.v(i), &self.cols.scaled_w(i)),
        )
    }

    /// Match and select the winner in state x (eqs 3–5); call [`Self::observe`] first when
    /// learning. The indefinite winner's action is drawn uniformly per leg from
    /// {1, 2, 3, 4} (§2.2).
    pub fn decide(&mut self, x: &SensorVec, rng: &mut dyn RngCore) -> Decision {
        let max = self.log_weights(x);
        let u01: f64 = rng.random();
        // The indefinite rule always has a finite log-weight, so a winner exists.
        let index = sampling::sample(&mut self.scratch, max, u01, &mut self.blocks).unwrap_or(0);
        let action = if index == 0 {
            let mut legs = [LegAction::ForwardDown; N_LEGS];
            for leg in legs.iter_mut() {
                *leg = LegAction::ALL[rng.random_range(0..4)];
            }
            Command(legs)
        } else {
            self.action[index]
        };
        Decision {
            index,
            id: self.ids[index],
            action,
            matching: self.matching(index, x),
        }
    }

    fn learns(&self, i: usize) -> bool {
        i != 0 || self.params.indefinite_utility == IndefiniteUtility::Learned
    }

    /// Credit assignment, reproduction and removal after the winner's action (§2.3–2.4).
    /// `x` is the state the winner fired in; `event` what the task made of the step.
    pub fn reinforce(&mut self, decision: &Decision, x: &SensorVec, event: Event) -> Credit {
        let w = decision.index;
        let p = &self.params;
        // The chain of winners, most recent first, at most N + 1 long.
        self.chain.insert(0, Some(w));
        // At least two entries: the bucket brigade needs the previous winner even at N = 0.
        self.chain.truncate((p.chain_depth + 1).max(2));
        let depth = self.chain.len().min(p.chain_depth + 1);

        // Bucket brigade, eqs (7)–(8), with utilities as they were when w fired.
        if let Some(&Some(prev)) = self.chain.get(1) {
            let (uw, up) = (self.cols.u[w], self.cols.u[prev]);
            if uw > up && self.learns(prev) {
                self.cols.u[prev] += self.params.kappa * self.lambda_eq8(w) * (uw - up);
            }
        }

        // Direct payoff, eq (6).
        let p = &self.params;
        let payoff = match event {
            Event::Goal => p.global_reward,
            Event::Forward => p.local_reward,
            Event::Backward | Event::Fall => -p.punishment_fraction * self.cols.u[w],
            Event::Neutral => 0.0,
        };
        match event {
            Event::Goal | Event::Forward => {
                let mut g = 1.0;
                for k in 0..depth {
                    if let Some(r) = self.chain[k].filter(|&r| self.learns(r)) {
                        self.cols.u[r] += g * payoff;
                    }
                    g *= self.params.gamma;
                }
            }
            Event::Backward | Event::Fall => {
                let depth = match self.params.punish {
                    PunishScope::Chain => depth,
                    PunishScope::Winner => 1,
                };
                let mut g = 1.0;
                for k in 0..depth {
                    if let Some(r) = self.chain[k].filter(|&r| self.learns(r)) {
                        // −5 % of each punished rule's own utility, discounted by γ^k.
                        self.cols.u[r] -= g * self.params.punishment_fraction * self.cols.u[r];
                    }
                    g *= self.params.gamma;
                }
            }
            Event::Neutral => {}
        }

        // Taxation, eq (9): definite winners only.
        if w != 0 {
            self.cols.u[w] *= 1.0 - self.params.c_f;
        }

        // Evaporation, eq (10), on reaching the goal.
        if event == Event::Goal {
            let eta = self.params.eta;
            let start = if self.learns(0) { 0 } else { 1 };
            for u in &mut self.cols.u[start..] {
                *u *= eta;
            }
        }

        // Reproduction, eqs (11)–(15), unless the step went back or fell.
        let mut child = None;
        if !matches!(event, Event::Backward | Event::Fall) {
            let uw = self.cols.u[w];
            if w == 0 {
                // Memorization, eqs (11)–(12).
                let id = self.take_id();
                self.push_row(id, *x, [1.0; N_S], uw, decision.action);
                child = Some(Child::Memorized);
            } else if self.generalizes(decision.matching, uw) {
                // Generalization, eqs (14)–(15).
                let wc = generalized_weights(x, &self.cols.v(w), &self.inv_d);
                let uc = specificity(&wc) * uw;
                let id = self.take_id();
                self.push_row(id, *x, wc, uc, self.action[w]);
                child = Some(Child::Generalized);
            }
        }

        let removed = self.remove_below_min();
        Credit {
            payoff,
            child,
            removed,
        }
    }

    /// Eq (13): whether a definite winner with matching rate m and utility u generalizes.
    fn generalizes(&self, m: f64, u: f64) -> bool {
        let theta_r = reproduction_threshold(self.params.t_r, u);
        match self.params.generalization {
            Generalization::Paper => m < theta_r,
            Generalization::Inverted => m > theta_r && m < 1.0,
        }
    }

    fn take_id(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Remove definite rules with u < u_min, keeping row order; remap the chain.
    fn remove_below_min(&mut self) -> usize {
        let u_min = self.params.u_min;
        if !self.cols.u[1..].iter().any(|&u| u < u_min) {
            return 0;
        }
        let n = self.len();
        let mut new_row = vec![usize::MAX; n];
        let mut keep = 0;
        for (i, slot) in new_row.iter_mut().enumerate() {
            if i == 0 || self.cols.u[i] >= u_min {
                *slot = keep;
                if keep != i {
                    self.ids[keep] = self.ids[i];
                    self.cols.copy_row(i, keep);
                    self.lambda[keep] = self.lambda[i];
                    self.action[keep] = self.action[i];
                }
                keep += 1;
            }
        }
        self.ids.truncate(keep);
        self.cols.truncate(keep);
        self.lambda.truncate(keep);
        self.action.truncate(keep);
        for slot in &mut self.chain {
            *slot = slot.and_then(|r| (new_row[r] != usize::MAX).then_some(new_row[r]));
        }
        n - keep
    }

    /// Rows of the winner chain, most recent first (for tests and diagnostics).
    pub fn chain(&self) -> &[Option<usize>] {
        &self.chain
    }

    /// Insert a definite rule directly (tests, benchmarks, tools). Returns its row.
    pub fn insert_rule(&mut self, v: SensorVec, w: SensorVec, u: f64, action: Command) -> usize {
        let id = self.take_id();
        self.push_row(id, v, w, u, action);
        self.len() - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A system whose sensor ranges are d_k = 10 on every sensor.
    fn with_ranges(params: ClassifierParams) -> ClassifierSystem {
        let mut cs = ClassifierSystem::new(params);
        cs.observe(&[0.0; N_S]);
        cs.observe(&[10.0; N_S]);
        cs
    }

    fn fire(cs: &mut ClassifierSystem, row: usize, x: &SensorVec, event: Event) -> Credit {
        let d = Decision {
            index: row,
            id: cs.rule(row).id,
            action: cs.rule(row).action,
            matching: cs.matching(row, x),
        };
        cs.reinforce(&d, x, event)
    }

    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// A system with random sensor ranges (one sensor never varies: 1/d = 0) and n − 1
    /// random definite rules, some W entries exactly 0 or 1.
    fn random_system(n: usize, rng: &mut ChaCha8Rng) -> ClassifierSystem {
        let mut cs = ClassifierSystem::new(ClassifierParams::default());
        for _ in 0..20 {
            let mut x: SensorVec = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
            x[3] = 7.0;
            cs.observe(&x);
        }
        while cs.len() < n {
            let v = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
            let w = std::array::from_fn(|_| match rng.random_range(0..8) {
                0 => 0.0,
                1 => 1.0,
                _ => rng.random_range(0.0..1.0),
            });
            cs.insert_rule(v, w, rng.random_range(5.0..40.0), Command::STANDING);
        }
        cs
    }

    /// The log-weights rule by rule, as computed before the blocked layout.
    fn reference_log_weights(cs: &ClassifierSystem, x: &SensorVec) -> Vec<f64> {
        let (t_m, inv_t) = (cs.params.t_m, 1.0 / cs.params.temperature);
        (0..cs.len())
            .map(|j| {
                let r = cs.rule(j);
                let a = scale(&r.w, &cs.inv_d);
                -t_m * sigma2_scaled(x, &r.v, &a) + cs.lambda[j].ln() + r.u * inv_t
            })
            .collect()
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Every padding lane (past the last rule) of the last block is zero.
    fn padding_is_zero(cs: &ClassifierSystem) -> bool {
        let n = cs.len();
        let lanes = n % LANES..if n % LANES == 0 { 0 } else { LANES };
        let last_va = cs.cols.va.last().unwrap();
        let last_w = cs.cols.w.last().unwrap();
        cs.cols.va.len() == n.div_ceil(LANES)
            && cs.cols.w.len() == n.div_ceil(LANES)
            && lanes.into_iter().all(|l| {
                last_va.get(V, l) == [0.0; N_S]
                    && last_va.get(A, l) == [0.0; N_S]
                    && last_w.get(0, l) == [0.0; N_S]
            })
    }

    #[test]
    fn blocked_log_weights_equal_the_per_rule_ones_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for n in [1, 2, 3, 4, 5, 6, 7, 8, 9, 17, 333] {
            let mut cs = random_system(n, &mut rng);
            for _ in 0..5 {
                let x: SensorVec = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
                let want = reference_log_weights(&cs, &x);
                let max = cs.log_weights(&x);
                assert_eq!(bits(&cs.scratch), bits(&want), "n = {n}");
                let want_max = want.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(max.to_bits(), want_max.to_bits(), "n = {n}");
            }
            assert!(padding_is_zero(&cs), "n = {n}");
        }
    }

    #[test]
    fn avx2_and_portable_log_weights_give_the_same_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for n in [1, 3, 299, 300, 301] {
            let cs = random_system(n, &mut rng);
            let inv_t = 1.0 / cs.params.temperature;
            for _ in 0..5 {
                let x: SensorVec = std::array::from_fn(|_| rng.random_range(-45.0..45.0));
                let mut portable = vec![0.0; n];
                let max_p = log_weights_portable(&x, &cs.cols, cs.params.t_m, inv_t, &mut portable);
                let mut dispatched = vec![0.0; n];
                let max_d =
                    log_weights_dispatch(&x, &cs.cols, cs.params.t_m, inv_t, &mut dispatched);
                assert_eq!(bits(&portable), bits(&dispatched), "n = {n}");
                assert_eq!(max_p.to_bits(), max_d.to_bits());
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut avx2 = vec![0.0; n];
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    let max_a =
                        unsafe { log_weights_avx2(&x, &cs.cols, cs.params.t_m, inv_t, &mut avx2) };
                    assert_eq!(bits(&portable), bits(&avx2), "n = {n}");
                    assert_eq!(max_p.to_bits(), max_a.to_bits());
                }
            }
        }
    }

    #[test]
    fn removal_and_range_changes_keep_the_blocked_layout_consistent() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut cs = random_system(203, &mut rng);
        let before = cs.rules();
        let u_min = cs.params.u_min;
        let removed = cs.remove_below_min();
        let kept: Vec<Rule> = before
            .into_iter()
            .enumerate()
            .filter(|(i, r)| *i == 0 || r.u >= u_min)
            .map(|(_, r)| r)
            .collect();
        assert!(
            removed > 0 && kept.len() % LANES != 0,
            "exercise a partial block"
        );
        assert_eq!(cs.rules(), kept);
        assert!(padding_is_zero(&cs));
        // Grow the ranges (refreshes W ⊙ 1/d), add rules into the partial block, match.
        cs.observe(&[60.0; N_S]);
        for _ in 0..6 {
            cs.insert_rule([1.0; N_S], [0.5; N_S], 20.0, Command::STANDING);
        }
        assert!(padding_is_zero(&cs));
        for j in 0..cs.len() {
            let r = cs.rule(j);
            let a = cs.cols.scaled_w(j);
            assert_eq!(bits(&a), bits(&scale(&r.w, &cs.inv_d)), "row {j}");
        }
        let x = [2.0; N_S];
        let want = reference_log_weights(&cs, &x);
        cs.log_weights(&x);
        assert_eq!(bits(&cs.scratch), bits(&want));
        // Remove everything definite: only the indefinite rule is left, in lane 0.
        for u in &mut cs.cols.u[1..] {
            *u = 0.0;
        }
        cs.remove_below_min();
        assert_eq!(cs.len(), 1);
        assert!(padding_is_zero(&cs));
        assert_eq!(cs.rule(0).id, 0);
    }

    #[test]
    fn inverted_generalization_takes_close_inexact_matches_only() {
        let params = ClassifierParams {
            generalization: Generalization::Inverted,
            c_f: 0.0,
            ..ClassifierParams::default()
        };
        let mut cs = with_ranges(params);
        let r = cs.insert_rule([0.0; N_S], [1.0; N_S], 20.0, Command::STANDING);
        // One sensor off by d/10: σ² = (1/10)²/16, m = e^−0.0625 > θ_r = e^−10.
        let mut x = [0.0; N_S];
        x[0] = 1.0;
        assert_eq!(
            fire(&mut cs, r, &x, Event::Neutral).child,
            Some(Child::Generalized)
        );
        // An exact match (m = 1) would only clone the parent: no child.
        assert_eq!(fire(&mut cs, r, &[0.0; N_S], Event::Neutral).child, None);
        // A poor match (m < θ_r) does not generalize in this reading.
        assert_eq!(fire(&mut cs, r, &[10.0; N_S], Event::Neutral).child, None);
    }

    #[test]
    fn paper_generalization_takes_poor_matches_only() {
        let params = ClassifierParams {
            c_f: 0.0,
            ..ClassifierParams::default()
        };
        let mut cs = with_ranges(params);
        let r = cs.insert_rule([0.0; N_S], [1.0; N_S], 20.0, Command::STANDING);
        let mut x = [0.0; N_S];
        x[0] = 1.0;
        assert_eq!(fire(&mut cs, r, &x, Event::Neutral).child, None);
        // σ² = 1, m = e^−100 < θ_r = e^−10.
        assert_eq!(
            fire(&mut cs, r, &[10.0; N_S], Event::Neutral).child,
            Some(Child::Generalized)
        );
    }
}
