//! The classifier system: the rules, the sensor ranges and the winner chain, and one step
//! of it in the paper's order (match and select, then credit, reproduction and removal).

use rand::{Rng, RngCore};

use super::columns::RuleColumns;
use super::credit::{self, Credit};
use super::matching::{matching_rate, sigma2_scaled};
use super::params::{ClassifierParams, MAX_UTILITY};
use super::reproduction::{generalized_weights, generalizes, reproduces, Child};
use super::rule::{specificity, Rule, SensorRanges, SensorVec, N_S};
use super::selection::{log_weights_dispatch, random_command, Decision};
use crate::sampling;
use gaitlab_core::action::Command;
use gaitlab_core::task::Event;

/// Largest sensor value (a joint angle in degrees) a rule set file may hold in a rule's
/// V or its sensor ranges: anything larger can only come from an edited file.
const MAX_SENSOR: f64 = 1e9;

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
            if !(0.0..=MAX_UTILITY).contains(&r.u) {
                return Err(format!(
                    "rules[{i}].u must be a finite utility in [0, 1e9], got {:?}",
                    r.u
                ));
            }
            if r.v
                .iter()
                .any(|x| !(x.is_finite() && x.abs() <= MAX_SENSOR))
            {
                return Err(format!(
                    "rules[{i}].v must hold finite sensor values within ±1e9"
                ));
            }
            if r.w.iter().any(|w| !(0.0..=1.0).contains(w)) {
                return Err(format!("rules[{i}].w must lie in [0, 1]"));
            }
            // W = 0 everywhere matches every state equally: that is the indefinite rule
            // (rule 0); a definite rule always has some weight (eqs 12, 14).
            if i > 0 && r.w.iter().all(|&w| w == 0.0) {
                return Err(format!(
                    "rules[{i}].w is all 0: only the indefinite rule (rules[0]) may have W = 0"
                ));
            }
        }
        if ranges
            .0
            .iter()
            .flatten()
            .any(|(lo, hi)| !(lo.abs() <= MAX_SENSOR && hi.abs() <= MAX_SENSOR && lo <= hi))
        {
            return Err(
                "sensor_ranges: each entry must be [min, max] with min <= max, finite within ±1e9"
                    .into(),
            );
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
            random_command(rng)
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

        // Credit, eqs (6)–(10), in this order: the bucket brigade sees the utilities as
        // they were when w fired.
        let lambda_w = self.lambda_eq8(w);
        let prev = self.chain.get(1).copied().flatten();
        let (p, u) = (&self.params, &mut self.cols.u[..]);
        credit::bucket_brigade(p, u, w, prev, lambda_w);
        let payoff = credit::payoff(p, event, u[w]);
        credit::share_payoff(p, u, &self.chain[..depth], event, payoff);
        credit::tax(p, u, w);
        credit::evaporate(p, u, event);

        let child = self.reproduce(decision, x, event);
        let removed = self.remove_below_min();
        Credit {
            payoff,
            child,
            removed,
        }
    }

    /// Reproduction, eqs (11)–(15), unless the step went back or fell: the child is added
    /// as a new row.
    fn reproduce(&mut self, decision: &Decision, x: &SensorVec, event: Event) -> Option<Child> {
        if !reproduces(event) {
            return None;
        }
        let w = decision.index;
        let uw = self.cols.u[w];
        if w == 0 {
            // Memorization, eqs (11)–(12).
            let id = self.take_id();
            self.push_row(id, *x, [1.0; N_S], uw, decision.action);
            Some(Child::Memorized)
        } else if generalizes(&self.params, decision.matching, uw) {
            // Generalization, eqs (14)–(15).
            let wc = generalized_weights(x, &self.cols.v(w), &self.inv_d);
            let uc = specificity(&wc) * uw;
            let id = self.take_id();
            self.push_row(id, *x, wc, uc, self.action[w]);
            Some(Child::Generalized)
        } else {
            None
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
    use crate::classifier::columns::LANES;
    use crate::classifier::params::Generalization;
    use crate::classifier::rule::scale;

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
            assert!(cs.cols.padding_is_zero(), "n = {n}");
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
        assert!(cs.cols.padding_is_zero());
        // Grow the ranges (refreshes W ⊙ 1/d), add rules into the partial block, match.
        cs.observe(&[60.0; N_S]);
        for _ in 0..6 {
            cs.insert_rule([1.0; N_S], [0.5; N_S], 20.0, Command::STANDING);
        }
        assert!(cs.cols.padding_is_zero());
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
        assert!(cs.cols.padding_is_zero());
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

    #[test]
    fn from_parts_refuses_utilities_and_weights_no_run_makes() {
        let mut cs = with_ranges(ClassifierParams::default());
        let x = [5.0; N_S];
        cs.push_row(1, x, [1.0; N_S], 10.0, Command::STANDING);
        cs.next_id = 2;
        let ok = |rules: Vec<Rule>| {
            ClassifierSystem::from_parts(
                ClassifierParams::default(),
                rules,
                cs.ranges().clone(),
                cs.next_id(),
            )
        };
        assert!(ok(cs.rules()).is_ok());
        for (u, what) in [(1e308, "1e308"), (-1e308, "-1e308"), (f64::NAN, "NaN")] {
            let mut rules = cs.rules();
            rules[1].u = u;
            let e = ok(rules).unwrap_err();
            assert!(
                e.starts_with("rules[1].u must be a finite utility in [0, 1e9]"),
                "{what}: {e}"
            );
        }
        let mut rules = cs.rules();
        rules[1].w = [0.0; N_S];
        let e = ok(rules).unwrap_err();
        assert!(e.starts_with("rules[1].w is all 0"), "{e}");
        let mut rules = cs.rules();
        rules[1].v[3] = 1e300;
        assert!(ok(rules).unwrap_err().starts_with("rules[1].v"));
    }
}
