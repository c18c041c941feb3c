//! Equation-by-equation tests of the classifier system (paper §2, eqs 1–15, with the
//! decisions of docs/decisions.md §3). Every expectation is worked out by hand in the test; the
//! numbers are chosen so that the arithmetic is exact in f64 wherever possible.

use gaitlab_core::action::Command;
use gaitlab_core::task::Event;
use gaitlab_lcs::classifier::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A rule as raw bits: id, V, W, u, action.
type RuleBits = (u64, Vec<u64>, Vec<u64>, u64, Command);

/// A state that every "exact match" rule below memorizes (V = X, W = 1 ⇒ m = 1).
const X: SensorVec = [2.0; N_S];
const ONES: SensorVec = [1.0; N_S];

fn cmd(s: &str) -> Command {
    s.parse().unwrap()
}

/// Params that switch off everything but the mechanism under test: no tax (c_f = 0), no
/// bucket brigade (κ = 0), no removal (u_min = 0), γ = 1/2 so γ^k is exact, and a
/// chain depth N = 4 fixed here (not the default, which may change).
fn quiet() -> ClassifierParams {
    ClassifierParams {
        chain_depth: 4,
        c_f: 0.0,
        kappa: 0.0,
        u_min: 0.0,
        gamma: 0.5,
        ..ClassifierParams::default()
    }
}

/// A decision for the rule at `index` in state `x`, as `decide` would report it.
fn decision(cs: &ClassifierSystem, index: usize, x: &SensorVec) -> Decision {
    let r = cs.rule(index);
    Decision {
        index,
        id: r.id,
        action: r.action,
        matching: cs.matching(index, x),
    }
}

/// Let the rule at `index` win in `x` and reinforce with `event`.
fn fire(cs: &mut ClassifierSystem, index: usize, x: &SensorVec, event: Event) -> Credit {
    let d = decision(cs, index, x);
    cs.reinforce(&d, x, event)
}

/// Current row of the rule with this id.
fn row_of(cs: &ClassifierSystem, id: u64) -> usize {
    cs.rules()
        .iter()
        .position(|r| r.id == id)
        .unwrap_or_else(|| panic!("rule {id} is gone"))
}

fn u_of(cs: &ClassifierSystem, id: u64) -> f64 {
    cs.utilities()[row_of(cs, id)]
}

fn has(cs: &ClassifierSystem, id: u64) -> bool {
    cs.rules().iter().any(|r| r.id == id)
}

#[track_caller]
fn assert_close(actual: f64, expected: f64) {
    let tol = 1e-12 * expected.abs().max(1e-300);
    assert!(
        (actual - expected).abs() <= tol,
        "actual {actual:e}, expected {expected:e}, diff {:e}",
        actual - expected
    );
}

/// Observe 0 and `d` so that the sensor ranges are exactly d.
fn ranges_with_d(cs: &mut ClassifierSystem, d: &SensorVec) {
    cs.observe(&[0.0; N_S]);
    cs.observe(d);
}

// ---------------------------------------------------------------- eq 2

#[test]
fn eq2_specificity_is_the_mean_weight() {
    let mut w = [0.0; N_S];
    w[0] = 1.0;
    w[1] = 0.5;
    w[2] = 0.25;
    // (1 + 0.5 + 0.25) / 16 = 1.75 / 16
    assert_eq!(specificity(&w), 0.109375);
    assert_eq!(specificity(&ONES), 1.0);
    assert_eq!(specificity(&[0.0; N_S]), 0.0);
}

// ---------------------------------------------------------------- eqs 3–4

/// X, V, W and ranges with d = (4, 2, 8, 0, 1, 1, …): per-sensor terms
/// ((x−v)/d · w)² = (2/4·1)², (−1/2·0.5)², (4/8·0.25)², (guard: 0), 0, … =
/// 0.25 + 0.0625 + 0.015625 = 0.328125; σ² = 0.328125 / 16 = 0.0205078125.
fn eq3_setup() -> (ClassifierSystem, usize, SensorVec) {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let mut lo = [0.0; N_S];
    let mut hi = [1.0; N_S];
    hi[0] = 4.0;
    hi[1] = 2.0;
    hi[2] = 8.0;
    // Sensor 3 never varies: d_3 = 0.
    lo[3] = 5.0;
    hi[3] = 5.0;
    cs.observe(&lo);
    cs.observe(&hi);
    let mut d = [1.0; N_S];
    d[0] = 4.0;
    d[1] = 2.0;
    d[2] = 8.0;
    d[3] = 0.0;
    assert_eq!(cs.ranges().d(), d, "d_k = max − min observed");

    let mut v = [0.5; N_S];
    let mut x = [0.5; N_S];
    let mut w = ONES;
    v[0] = 0.0;
    x[0] = 2.0;
    v[1] = 1.0;
    x[1] = 0.0;
    w[1] = 0.5;
    v[2] = 0.0;
    x[2] = 4.0;
    w[2] = 0.25;
    // x_3 − v_3 = 5 but d_3 = 0: the guard drops the term.
    v[3] = 0.0;
    x[3] = 5.0;
    let i = cs.insert_rule(v, w, 20.0, cmd("12341234"));
    (cs, i, x)
}

#[test]
fn eq3_sigma2_scales_by_d_and_weights_and_averages_over_ns() {
    let (cs, i, x) = eq3_setup();
    let r = cs.rule(i);
    let mut inv_d = [1.0; N_S];
    inv_d[0] = 0.25;
    inv_d[1] = 0.5;
    inv_d[2] = 0.125;
    inv_d[3] = 0.0;
    assert_eq!(sigma2(&x, &r.v, &r.w, &inv_d), 0.328125 / 16.0);
    assert_eq!(0.328125 / 16.0, 0.0205078125);
    // Through the system: m = exp(−T_m σ²) = exp(−100 · 0.0205078125) = exp(−2.05078125).
    assert_eq!(cs.matching(i, &x), (-2.05078125f64).exp());
}

#[test]
fn eq3_sensor_with_zero_range_carries_no_information() {
    let (cs, i, _) = eq3_setup();
    // A state that differs from V only in sensor 3 (d_3 = 0) matches perfectly.
    let mut x = cs.rule(i).v;
    x[3] = 1000.0;
    let m = cs.matching(i, &x);
    assert!(m.is_finite());
    assert_eq!(m, 1.0);
    // Before any observation every d_k = 0: no NaN, every rule matches.
    let mut fresh = ClassifierSystem::new(ClassifierParams::default());
    let j = fresh.insert_rule([0.0; N_S], ONES, 20.0, Command::STANDING);
    assert_eq!(fresh.matching(j, &[7.0; N_S]), 1.0);
    let p = fresh.selection_probabilities(&[7.0; N_S]);
    assert!(p.iter().all(|p| p.is_finite()));
}

#[test]
fn eq3_range_grows_with_observations_only() {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let i = cs.insert_rule([0.0; N_S], ONES, 20.0, Command::STANDING);
    ranges_with_d(&mut cs, &[4.0; N_S]);
    let x = [2.0; N_S];
    // ((2 − 0)/4)² · 16 / 16 = 0.25 → m = exp(−25)
    assert_eq!(cs.matching(i, &x), (-25.0f64).exp());
    // A wider observation doubles d: ((2 − 0)/8)² = 0.0625 → m = exp(−6.25)
    cs.observe(&[8.0; N_S]);
    assert_eq!(cs.ranges().d(), [8.0; N_S]);
    assert_eq!(cs.matching(i, &x), (-6.25f64).exp());
    // An observation inside the range changes nothing.
    cs.observe(&[3.0; N_S]);
    assert_eq!(cs.ranges().d(), [8.0; N_S]);
}

#[test]
fn eq4_matching_rate_is_exp_of_minus_tm_sigma2() {
    assert_eq!(matching_rate(100.0, 0.0205078125), (-2.05078125f64).exp());
    assert_eq!(matching_rate(2.0, 0.25), (-0.5f64).exp());
    assert_eq!(matching_rate(100.0, 0.0), 1.0);
    // A non-default T_m reaches the system's matching.
    let p = ClassifierParams {
        t_m: 8.0,
        ..ClassifierParams::default()
    };
    let mut cs = ClassifierSystem::new(p);
    let i = cs.insert_rule([0.0; N_S], ONES, 20.0, Command::STANDING);
    ranges_with_d(&mut cs, &[4.0; N_S]);
    // σ² = 0.25 (see eq3_range_grows_with_observations_only) → exp(−8 · 0.25) = exp(−2)
    assert_eq!(cs.matching(i, &[2.0; N_S]), (-2.0f64).exp());
}

#[test]
fn eq4_indefinite_rule_matches_everywhere() {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    ranges_with_d(&mut cs, &[4.0; N_S]);
    for x in [[0.0; N_S], [4.0; N_S], [-100.0; N_S], X] {
        assert_eq!(cs.matching(0, &x), 1.0);
    }
}

// ---------------------------------------------------------------- eq 5

/// Temperature T; indefinite (u0 = 10, m = 1, λ = indefinite_lambda), A (V = X, W = 1: m = 1, λ = 1,
/// u = 11) and B (W = 1/2: λ = 1/2; one sensor off by 2 with d = 4:
/// σ² = (2/4 · 1/2)² / 16 = 0.00390625, m = exp(−0.390625); u = 12).
fn eq5_setup(lambda0: f64, temperature: f64) -> (ClassifierSystem, SensorVec) {
    let p = ClassifierParams {
        indefinite_lambda: lambda0,
        temperature,
        ..ClassifierParams::default()
    };
    let mut cs = ClassifierSystem::new(p);
    ranges_with_d(&mut cs, &[4.0; N_S]);
    cs.insert_rule(X, ONES, 11.0, cmd("11112222"));
    let mut vb = X;
    vb[5] = 0.0;
    cs.insert_rule(vb, [0.5; N_S], 12.0, cmd("33334444"));
    assert_eq!(cs.matching(2, &X), (-0.390625f64).exp());
    (cs, X)
}

#[test]
fn eq5_selection_probabilities_match_hand_computation() {
    for (lambda0, t) in [(1.0, 3.0), (0.5, 3.0), (1.0, 2.0), (0.5, 0.75)] {
        let (mut cs, x) = eq5_setup(lambda0, t);
        let w0 = 1.0 * lambda0 * (10.0f64 / t).exp();
        let wa = 1.0 * 1.0 * (11.0f64 / t).exp();
        let wb = (-0.390625f64).exp() * 0.5 * (12.0f64 / t).exp();
        let total = w0 + wa + wb;
        let p = cs.selection_probabilities(&x);
        assert_eq!(p.len(), 3);
        assert_close(p[0], w0 / total);
        assert_close(p[1], wa / total);
        assert_close(p[2], wb / total);
    }
}

#[test]
fn eq5_indefinite_lambda_weights_only_the_indefinite_rule() {
    // Halving λ for the indefinite rule halves its odds against each definite rule and
    // leaves the definite rules' odds between themselves alone.
    let (mut cs1, x) = eq5_setup(1.0, 3.0);
    let (mut cs2, _) = eq5_setup(0.5, 3.0);
    let p1 = cs1.selection_probabilities(&x);
    let p2 = cs2.selection_probabilities(&x);
    assert_close((p2[0] / p2[1]) / (p1[0] / p1[1]), 0.5);
    assert_close(p2[2] / p2[1], p1[2] / p1[1]);
    // With W = 0 its eq (2) specificity would be 0; eq (5) must not use that.
    assert!(p1[0] > 0.05 && p2[0] > 0.02);
}

#[test]
fn eq5_as_printed_lets_a_high_utility_rule_fire_far_from_its_condition() {
    // The learned rule sets' case (docs/transfer.md, "The selection rule"): a rule at
    // u = 1000 memorized in state A against a rule at u = 66 that matches state B
    // exactly. In B the first rule's matching rate is at least e^{−T_m} (σ² ≤ 1 with
    // w ≤ 1 and |x − v| ≤ d), while e^{(1000 − 66)/T} is e^{311}: the printed eq (5)
    // picks it almost surely, with no cap or cut-off in between.
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    ranges_with_d(&mut cs, &[4.0; N_S]);
    let a = [0.0; N_S];
    let b = [4.0; N_S];
    cs.insert_rule(a, ONES, 1000.0, cmd("22221111"));
    cs.insert_rule(b, ONES, 66.0, cmd("11112222"));
    // Every sensor a whole range away: σ² = 1, m = e^{−100}.
    assert_close(cs.matching(1, &b), (-100.0f64).exp());
    let p = cs.selection_probabilities(&b);
    // P_far / P_near = e^{−100} e^{(1000 − 66)/3} = e^{211}: far beyond the sampler's
    // e^{−50} cut-off (sampling.rs), so the far rule wins with probability 1 in f64.
    let log_odds: f64 = -100.0 + (1000.0 - 66.0) / 3.0;
    assert!(log_odds > 50.0);
    assert_eq!(p[1], 1.0, "{p:?}");
    assert_eq!((p[0], p[2]), (0.0, 0.0));
    // At u = 300 instead the odds are e^{−100 + 78}: the matching rule wins.
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    ranges_with_d(&mut cs, &[4.0; N_S]);
    cs.insert_rule(a, ONES, 300.0, cmd("22221111"));
    cs.insert_rule(b, ONES, 66.0, cmd("11112222"));
    let p = cs.selection_probabilities(&b);
    assert_close(p[1] / p[2], (-100.0f64 + (300.0 - 66.0) / 3.0).exp());
}

#[test]
fn eq5_is_safe_with_huge_utilities() {
    // exp(5000/3) overflows f64; the log-sum-exp form must not.
    assert!((5000.0f64 / 3.0).exp().is_infinite());
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    cs.insert_rule(X, ONES, 5000.0, cmd("11112222"));
    cs.insert_rule(X, ONES, 5003.0, cmd("22221111"));
    let p = cs.selection_probabilities(&X);
    assert!(p.iter().all(|p| p.is_finite() && (0.0..=1.0).contains(p)));
    // P_B / P_A = exp((5003 − 5000)/3) = e; the indefinite rule's share is
    // exp((10 − 5003)/3) relative to B: zero in f64.
    assert_close(p[2] / p[1], 1.0f64.exp());
    assert_close(p[1], 1.0 / (1.0 + 1.0f64.exp()));
    assert_close(p[2], 1.0f64.exp() / (1.0 + 1.0f64.exp()));
    assert_eq!(p[0], 0.0);
    // Sampling is safe too.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let d = cs.decide(&X, &mut rng);
        assert!(d.index == 1 || d.index == 2);
    }
}

#[test]
fn eq5_decide_samples_in_proportion() {
    // A (V = X, W = 1, u = 10 + 3 ln 3) against the indefinite rule (u0 = 10, λ = 1):
    // weights e^{10/3} · 3 vs e^{10/3} ⇒ P_A = 3/4, P_0 = 1/4.
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let a = cmd("12121212");
    cs.insert_rule(X, ONES, 10.0 + 3.0 * 3.0f64.ln(), a);
    let p = cs.selection_probabilities(&X);
    assert_close(p[0], 0.25);
    assert_close(p[1], 0.75);

    let mut rng = ChaCha8Rng::seed_from_u64(20_000);
    let n = 20_000;
    let mut wins_a = 0usize;
    let mut random_actions = std::collections::HashSet::new();
    for _ in 0..n {
        let d = cs.decide(&X, &mut rng);
        match d.index {
            0 => {
                assert_eq!(d.id, 0);
                assert_eq!(d.matching, 1.0);
                random_actions.insert(d.action);
            }
            1 => {
                assert_eq!(d.action, a, "a definite winner triggers its own action");
                assert_eq!(d.id, 1);
                wins_a += 1;
            }
            _ => unreachable!(),
        }
    }
    // Binomial(20 000, 3/4): mean 15 000, sd = sqrt(20 000 · 3/4 · 1/4) ≈ 61.2.
    let sd = (n as f64 * 0.75 * 0.25).sqrt();
    let dev = (wins_a as f64 - 0.75 * n as f64).abs();
    assert!(dev < 4.0 * sd, "A won {wins_a} of {n}");
    // The indefinite winner draws its command at random: ~5000 draws of 65 536 commands.
    assert!(random_actions.len() > 4000, "{}", random_actions.len());
}

#[test]
fn eq5_decide_samples_in_proportion_over_many_rules() {
    // 47 definite rules with m = λ = 1 and u_j = 10 + 3 ln(j + 1) at row j, next to the
    // indefinite rule (row 0, weight e^{10/3}): weight of row j ∝ j + 1, so
    // P_j = (j + 1) / Σ_{r=0}^{47} (r + 1) = (j + 1) / 1176. Enough rows that any
    // blocking of the cumulative sum is crossed.
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    for j in 1..48 {
        cs.insert_rule(
            X,
            ONES,
            10.0 + 3.0 * ((j + 1) as f64).ln(),
            Command::STANDING,
        );
    }
    let p = cs.selection_probabilities(&X);
    for (j, &pj) in p.iter().enumerate() {
        assert!(
            ((pj - (j + 1) as f64 / 1176.0) / pj).abs() < 1e-12,
            "row {j}: {pj}"
        );
    }
    let n = 40_000usize;
    let mut counts = vec![0usize; 48];
    let mut rng = ChaCha8Rng::seed_from_u64(48);
    for _ in 0..n {
        counts[cs.decide(&X, &mut rng).index] += 1;
    }
    let within = |count: usize, prob: f64, what: &str| {
        let sd = (n as f64 * prob * (1.0 - prob)).sqrt();
        let dev = (count as f64 - n as f64 * prob).abs();
        assert!(
            dev < 4.5 * sd,
            "{what}: {count} of {n}, expected {}",
            n as f64 * prob
        );
    };
    for (j, &c) in counts.iter().enumerate() {
        within(c, (j + 1) as f64 / 1176.0, &format!("row {j}"));
    }
    // Thirds of the rows: Σ(r + 1) over rows 0..16, 16..32, 32..48 = 136, 392, 648.
    for (range, sum) in [(0..16, 136.0), (16..32, 392.0), (32..48, 648.0)] {
        let c: usize = counts[range.clone()].iter().sum();
        within(c, sum / 1176.0, &format!("rows {range:?}"));
    }
}

// ---------------------------------------------------------------- eq 6

/// Six rules with V = X, W = 1 (m = 1: never generalize), fired in order with
/// Neutral steps; returns their rows.
fn six_rules(cs: &mut ClassifierSystem, u: [f64; 6]) -> Vec<usize> {
    u.iter()
        .map(|&u| cs.insert_rule(X, ONES, u, cmd("12341234")))
        .collect()
}

#[test]
fn eq6_reward_spreads_back_with_gamma_pow_k_for_k_0_to_n_only() {
    let mut cs = ClassifierSystem::new(quiet()); // γ = 1/2, N = 4, P_local = 5
    let r = six_rules(&mut cs, [20.0; 6]);
    for &i in &r[..5] {
        let c = fire(&mut cs, i, &X, Event::Neutral);
        assert_eq!(c.payoff, 0.0);
    }
    assert!(cs.utilities()[1..].iter().all(|&u| u == 20.0));
    let c = fire(&mut cs, r[5], &X, Event::Forward);
    assert_eq!(c.payoff, 5.0);
    assert_eq!(c.child, None);
    // Chain: r6 (k = 0), r5 (1), r4 (2), r3 (3), r2 (4); r1 is beyond N = 4.
    assert_eq!(
        cs.chain(),
        &[Some(r[5]), Some(r[4]), Some(r[3]), Some(r[2]), Some(r[1])]
    );
    let u = cs.utilities();
    assert_eq!(u[r[5]], 20.0 + 5.0); // γ⁰ P
    assert_eq!(u[r[4]], 20.0 + 2.5); // γ¹ P
    assert_eq!(u[r[3]], 20.0 + 1.25); // γ² P
    assert_eq!(u[r[2]], 20.0 + 0.625); // γ³ P
    assert_eq!(u[r[1]], 20.0 + 0.3125); // γ⁴ P
    assert_eq!(u[r[0]], 20.0); // k = 5 > N
    assert_eq!(u[0], 10.0, "the indefinite rule did not fire");
}

#[test]
fn eq6_chain_depth_is_a_parameter() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        chain_depth: 2,
        ..quiet()
    });
    let r = six_rules(&mut cs, [20.0; 6]);
    for &i in &r[..5] {
        fire(&mut cs, i, &X, Event::Neutral);
    }
    fire(&mut cs, r[5], &X, Event::Forward);
    assert_eq!(cs.chain(), &[Some(r[5]), Some(r[4]), Some(r[3])]);
    let u = cs.utilities();
    assert_eq!(
        [u[r[0]], u[r[1]], u[r[2]], u[r[3]], u[r[4]], u[r[5]]],
        [20.0, 20.0, 20.0, 21.25, 22.5, 25.0]
    );
}

#[test]
fn eq6_reward_with_default_gamma() {
    // γ = 0.8 (the default), N = 4: Δu_k = 5 · 0.8^k.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        gamma: 0.8,
        ..quiet()
    });
    let r = six_rules(&mut cs, [20.0; 6]);
    for &i in &r[..5] {
        fire(&mut cs, i, &X, Event::Neutral);
    }
    fire(&mut cs, r[5], &X, Event::Forward);
    let u = cs.utilities();
    assert_close(u[r[5]], 25.0);
    assert_close(u[r[4]], 24.0);
    assert_close(u[r[3]], 23.2);
    assert_close(u[r[2]], 22.56);
    assert_close(u[r[1]], 22.048);
    assert_eq!(u[r[0]], 20.0);
}

#[test]
fn eq6_global_reward_uses_its_own_p() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        global_reward: 7.0,
        local_reward: 5.0,
        eta: 0.5,
        ..quiet()
    });
    let a = cs.insert_rule(X, ONES, 20.0, Command::STANDING);
    let b = cs.insert_rule(X, ONES, 20.0, Command::STANDING);
    fire(&mut cs, a, &X, Event::Neutral);
    let c = fire(&mut cs, b, &X, Event::Goal);
    assert_eq!(c.payoff, 7.0);
    // (20 + 7)·η and (20 + 7γ)·η
    assert_eq!(cs.utilities()[b], 27.0 * 0.5);
    assert_eq!(cs.utilities()[a], 23.5 * 0.5);
}

#[test]
fn eq6_punishment_is_a_fraction_of_each_rules_own_utility_along_the_chain() {
    // f = 1/4, γ = 1/2: u_k ← u_k − γ^k f u_k.
    for event in [Event::Backward, Event::Fall] {
        let mut cs = ClassifierSystem::new(ClassifierParams {
            punishment_fraction: 0.25,
            ..quiet()
        });
        assert_eq!(cs.params().punish, PunishScope::Chain);
        // Fired in this order; falling utilities, so no bucket brigade even if κ > 0.
        let r = six_rules(&mut cs, [512.0, 256.0, 128.0, 64.0, 32.0, 16.0]);
        for &i in &r[..5] {
            fire(&mut cs, i, &X, Event::Neutral);
        }
        let c = fire(&mut cs, r[5], &X, event);
        assert_eq!(c.payoff, -0.25 * 16.0, "P = −f u_w");
        assert_eq!(c.child, None, "no reproduction after {event:?}");
        let u = cs.utilities();
        assert_eq!(u[r[5]], 16.0 - 0.25 * 16.0); // 12
        assert_eq!(u[r[4]], 32.0 - 0.125 * 32.0); // 28
        assert_eq!(u[r[3]], 64.0 - 0.0625 * 64.0); // 60
        assert_eq!(u[r[2]], 128.0 - 0.03125 * 128.0); // 124
        assert_eq!(u[r[1]], 256.0 - 0.015625 * 256.0); // 252
        assert_eq!(u[r[0]], 512.0, "beyond N");
        assert_eq!(u[0], 10.0);
    }
}

#[test]
fn eq6_punishment_winner_scope_reaches_the_winner_only() {
    for event in [Event::Backward, Event::Fall] {
        let mut cs = ClassifierSystem::new(ClassifierParams {
            punishment_fraction: 0.25,
            punish: PunishScope::Winner,
            ..quiet()
        });
        let r = six_rules(&mut cs, [512.0, 256.0, 128.0, 64.0, 32.0, 16.0]);
        for &i in &r[..5] {
            fire(&mut cs, i, &X, Event::Neutral);
        }
        let c = fire(&mut cs, r[5], &X, event);
        assert_eq!(c.payoff, -4.0);
        let u = cs.utilities();
        assert_eq!(
            [u[r[0]], u[r[1]], u[r[2]], u[r[3]], u[r[4]], u[r[5]]],
            [512.0, 256.0, 128.0, 64.0, 32.0, 12.0]
        );
    }
}

// ---------------------------------------------------------------- eqs 7–8

/// prev: W = 1 (λ = 1); winner: V = X, W = 1/2 (λ_w = 1/2, m = 1). κ = 1/2.
fn bb_setup(u_prev: f64, u_w: f64) -> (ClassifierSystem, usize, usize) {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        ..quiet()
    });
    let prev = cs.insert_rule(X, ONES, u_prev, cmd("11111111"));
    let w = cs.insert_rule(X, [0.5; N_S], u_w, cmd("22222222"));
    (cs, prev, w)
}

#[test]
fn eq8_bucket_brigade_hands_kappa_lambda_w_of_the_difference_to_the_previous_winner() {
    let (mut cs, prev, w) = bb_setup(10.0, 18.0);
    fire(&mut cs, prev, &X, Event::Neutral);
    fire(&mut cs, w, &X, Event::Neutral);
    // Δu = κ λ_w (u_w − u_prev) = 0.5 · 0.5 · (18 − 10) = 2
    assert_eq!(cs.utilities()[prev], 12.0);
    assert_eq!(cs.utilities()[w], 18.0, "the winner is not decreased");
}

#[test]
fn eq8_no_hand_over_when_winner_is_not_better() {
    for (u_prev, u_w) in [(18.0, 10.0), (14.0, 14.0)] {
        let (mut cs, prev, w) = bb_setup(u_prev, u_w);
        fire(&mut cs, prev, &X, Event::Neutral);
        fire(&mut cs, w, &X, Event::Neutral);
        assert_eq!(cs.utilities()[prev], u_prev);
        assert_eq!(cs.utilities()[w], u_w);
    }
}

#[test]
fn eq8_reaches_only_the_previous_winner() {
    let (mut cs, prev, w) = bb_setup(10.0, 18.0);
    let older = cs.insert_rule(X, ONES, 10.0, cmd("33333333"));
    fire(&mut cs, older, &X, Event::Neutral);
    fire(&mut cs, prev, &X, Event::Neutral);
    fire(&mut cs, w, &X, Event::Neutral);
    assert_eq!(cs.utilities()[older], 10.0);
    assert_eq!(cs.utilities()[prev], 12.0);
}

#[test]
fn eq8_indefinite_winner_hands_nothing() {
    // λ = 0 for the indefinite rule in eq (8), although eq (5) uses λ = 1 for it.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        u0: 30.0,
        ..quiet()
    });
    let prev = cs.insert_rule(X, ONES, 10.0, cmd("11111111"));
    fire(&mut cs, prev, &X, Event::Neutral);
    let c = fire(&mut cs, 0, &X, Event::Neutral);
    assert_eq!(c.child, Some(Child::Memorized));
    assert_eq!(cs.utilities()[prev], 10.0);
    assert_eq!(cs.utilities()[0], 30.0);
}

#[test]
fn eq8_indefinite_previous_winner_receives_when_learned() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        ..quiet()
    });
    let w = cs.insert_rule(X, [0.5; N_S], 18.0, cmd("22222222"));
    // The memorized child is appended after w: rows unchanged.
    fire(&mut cs, 0, &X, Event::Neutral);
    fire(&mut cs, w, &X, Event::Neutral);
    // 10 + 0.5 · 0.5 · (18 − 10) = 12
    assert_eq!(cs.utilities()[0], 12.0);
}

#[test]
fn eq8_uses_utilities_from_before_this_steps_payoff_then_eq6_then_eq9() {
    // Documented order: bucket brigade with the utilities at firing time, then the direct
    // payoff, then the tax. κ = 1/2, λ_w = 1/2, γ = 1/2, P = 5, c_f = 1/4.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        c_f: 0.25,
        ..quiet()
    });
    let prev = cs.insert_rule(X, ONES, 10.0, cmd("11111111"));
    let w = cs.insert_rule(X, [0.5; N_S], 18.0, cmd("22222222"));
    // Firing prev (Neutral) taxes it: 10 → 7.5.
    fire(&mut cs, prev, &X, Event::Neutral);
    assert_eq!(cs.utilities()[prev], 7.5); // (1 − 1/4) · 10
    fire(&mut cs, w, &X, Event::Forward);
    // BB: 7.5 + 0.5 · 0.5 · (18 − 7.5) = 7.5 + 2.625 = 10.125
    // eq 6: prev + 0.5 · 5 = 12.625; winner 18 + 5 = 23
    // eq 9: winner 23 · 0.75 = 17.25
    assert_eq!(cs.utilities()[prev], 12.625);
    assert_eq!(cs.utilities()[w], 17.25);
}

#[test]
fn eq8_bucket_brigade_does_not_depend_on_profit_sharing_depth() {
    // N = 0: the payoff reaches the winner only (eq 6), but eq (7) still hands Δu to the
    // previous winner — the bucket brigade is not part of the profit-sharing chain.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        chain_depth: 0,
        ..quiet()
    });
    let prev = cs.insert_rule(X, ONES, 10.0, cmd("11111111"));
    let w = cs.insert_rule(X, [0.5; N_S], 18.0, cmd("22222222"));
    fire(&mut cs, prev, &X, Event::Neutral);
    fire(&mut cs, w, &X, Event::Forward);
    // Winner: 18 + 5; prev: 10 + 0.5 · 0.5 · 8 = 12 (no γ share with N = 0).
    assert_eq!(cs.utilities()[w], 23.0);
    assert_eq!(cs.utilities()[prev], 12.0);
}

// ---------------------------------------------------------------- eq 9

#[test]
fn eq9_definite_winner_is_taxed() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        c_f: 0.25,
        ..quiet()
    });
    let a = cs.insert_rule(X, ONES, 20.0, cmd("11111111"));
    let b = cs.insert_rule(X, ONES, 40.0, cmd("22222222"));
    fire(&mut cs, a, &X, Event::Neutral);
    assert_eq!(cs.utilities()[a], 15.0, "(1 − c_f) u_w");
    assert_eq!(cs.utilities()[b], 40.0, "only the winner pays");
    assert_eq!(cs.utilities()[0], 10.0);
}

#[test]
fn eq9_default_tax_rate() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        u_min: 0.0,
        ..ClassifierParams::default()
    });
    let a = cs.insert_rule(X, ONES, 20.0, cmd("11111111"));
    fire(&mut cs, a, &X, Event::Neutral);
    assert_close(cs.utilities()[a], 20.0 * 0.985);
}

#[test]
fn eq9_indefinite_rule_is_tax_free() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        c_f: 0.25,
        ..quiet()
    });
    let c = fire(&mut cs, 0, &X, Event::Neutral);
    assert_eq!(cs.utilities()[0], 10.0);
    assert_eq!(c.child, Some(Child::Memorized));
    assert_eq!(cs.utilities()[1], 10.0, "child inherits the untaxed u_w");
}

// ---------------------------------------------------------------- eq 10

#[test]
fn eq10_goal_evaporates_every_rule_including_the_indefinite_one() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        eta: 0.5,
        global_reward: 4.0,
        ..quiet()
    });
    let a = cs.insert_rule(X, ONES, 20.0, cmd("11111111"));
    let b = cs.insert_rule(X, ONES, 40.0, cmd("22222222"));
    let c = fire(&mut cs, a, &X, Event::Goal);
    assert_eq!(c.child, None);
    assert_eq!(cs.utilities()[a], (20.0 + 4.0) * 0.5);
    assert_eq!(cs.utilities()[b], 40.0 * 0.5);
    assert_eq!(cs.utilities()[0], 10.0 * 0.5);
}

#[test]
fn eq10_no_evaporation_on_other_events() {
    for event in [Event::Forward, Event::Neutral, Event::Backward, Event::Fall] {
        let mut cs = ClassifierSystem::new(ClassifierParams {
            eta: 0.5,
            ..quiet()
        });
        let a = cs.insert_rule(X, ONES, 20.0, cmd("11111111"));
        let b = cs.insert_rule(X, ONES, 40.0, cmd("22222222"));
        fire(&mut cs, a, &X, event);
        assert_eq!(cs.utilities()[b], 40.0, "{event:?}");
        assert_eq!(cs.utilities()[0], 10.0, "{event:?}");
    }
}

#[test]
fn eq10_frozen_indefinite_rule_does_not_evaporate() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        eta: 0.5,
        indefinite_utility: IndefiniteUtility::Frozen,
        ..quiet()
    });
    let a = cs.insert_rule(X, ONES, 20.0, cmd("11111111"));
    let b = cs.insert_rule(X, ONES, 40.0, cmd("22222222"));
    fire(&mut cs, a, &X, Event::Goal);
    assert_eq!(cs.utilities()[0], 10.0);
    assert_eq!(cs.utilities()[a], 25.0 * 0.5);
    assert_eq!(cs.utilities()[b], 20.0);
}

// ---------------------------------------------------------------- removal

#[test]
fn removal_takes_definite_rules_below_u_min_only() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        u_min: 9.5,
        u0: 1.0, // the indefinite rule far below u_min
        ..quiet()
    });
    let low = cs.insert_rule(X, ONES, 9.0, cmd("11111111"));
    let edge = cs.insert_rule(X, ONES, 9.5, cmd("22222222"));
    let high = cs.insert_rule(X, ONES, 20.0, cmd("33333333"));
    let (id_low, id_edge, id_high) = (cs.rule(low).id, cs.rule(edge).id, cs.rule(high).id);
    let c = fire(&mut cs, high, &X, Event::Neutral);
    assert_eq!(c.removed, 1);
    assert_eq!(cs.len(), 3);
    assert!(!has(&cs, id_low));
    assert!(has(&cs, id_edge), "u = u_min is kept");
    assert!(has(&cs, id_high));
    assert_eq!(cs.rule(0).id, 0);
    assert_eq!(cs.utilities()[0], 1.0);
    // Rows keep their order and the chain follows the moved winner.
    assert_eq!(row_of(&cs, id_high), 2);
    assert_eq!(cs.chain(), &[Some(2)]);
}

#[test]
fn removal_never_takes_the_indefinite_rule() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        u_min: 9.5,
        punishment_fraction: 0.5,
        ..quiet()
    });
    // Punish the indefinite rule 40 times by at least half: u_0 < 10 · 0.5^40 ≈ 9e−12.
    for _ in 0..40 {
        let c = fire(&mut cs, 0, &X, Event::Fall);
        assert_eq!(c.removed, 0);
        assert_eq!(c.child, None);
    }
    assert_eq!(cs.len(), 1);
    assert_eq!(cs.rule(0).id, 0);
    assert!(cs.utilities()[0] < 1e-10);
    // Its memorized child inherits a utility below u_min and goes at once.
    let c = fire(&mut cs, 0, &X, Event::Neutral);
    assert_eq!(c.child, Some(Child::Memorized));
    assert_eq!(c.removed, 1);
    assert_eq!(cs.len(), 1);
}

#[test]
fn removal_leaves_a_hole_in_the_chain_so_older_winners_keep_their_gamma_pow_k() {
    // Rows: 1 = B (will die), 2 = A, 3 = C, 4 = D (bystander). c_f = 1/4, κ = 1/2,
    // γ = 1/2, P = 5, u_min = 9.5.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        c_f: 0.25,
        kappa: 0.5,
        u_min: 9.5,
        ..quiet()
    });
    let b = cs.insert_rule(X, ONES, 12.0, cmd("22222222"));
    let a = cs.insert_rule(X, ONES, 16.0, cmd("11111111"));
    let c = cs.insert_rule(X, ONES, 24.0, cmd("33333333"));
    let d = cs.insert_rule(X, ONES, 20.0, cmd("44444444"));
    let ids: Vec<u64> = [a, b, c, d].iter().map(|&i| cs.rule(i).id).collect();
    let (id_a, id_b, id_c, id_d) = (ids[0], ids[1], ids[2], ids[3]);

    // A fires: taxed 16 → 12.
    fire(&mut cs, a, &X, Event::Neutral);
    assert_eq!(u_of(&cs, id_a), 12.0);
    // B fires: no hand-over (12 > 12 is false), taxed 12 → 9 < 9.5: removed.
    let cr = fire(&mut cs, b, &X, Event::Neutral);
    assert_eq!(cr.removed, 1);
    assert!(!has(&cs, id_b));
    // A moved from row 2 to row 1; the chain says so, with a hole where B was.
    assert_eq!(row_of(&cs, id_a), 1);
    assert_eq!(cs.chain(), &[None, Some(1)]);

    // C fires with a local reward.
    let rc = row_of(&cs, id_c);
    assert_eq!(rc, 2);
    fire(&mut cs, rc, &X, Event::Forward);
    assert_eq!(cs.chain(), &[Some(2), None, Some(1)]);
    // No bucket brigade: the previous winner (B) is gone.
    // C: (24 + 5) · 0.75 = 21.75; A: 12 + γ² · 5 = 13.25; D untouched.
    assert_eq!(u_of(&cs, id_c), 21.75);
    assert_eq!(u_of(&cs, id_a), 13.25);
    assert_eq!(u_of(&cs, id_d), 20.0);
}

// ---------------------------------------------------------------- eqs 11–12

#[test]
fn eq11_12_indefinite_winner_memorizes_x_with_full_weights_and_its_random_action() {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let mut x = [0.0; N_S];
    for (k, xk) in x.iter_mut().enumerate() {
        *xk = k as f64 - 3.5;
    }
    cs.observe(&x);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let d = cs.decide(&x, &mut rng);
    assert_eq!((d.index, d.id), (0, 0), "only the indefinite rule exists");
    let next = cs.next_id();
    let c = cs.reinforce(&d, &x, Event::Forward);
    assert_eq!(c.child, Some(Child::Memorized));
    assert_eq!(c.removed, 0);
    assert_eq!(cs.len(), 2);
    let child = cs.rule(1);
    assert_eq!(child.id, next);
    assert_eq!(child.v, x, "eq 11: v = x");
    assert_eq!(child.w, ONES, "eq 11: w = 1");
    assert_eq!(
        child.action, d.action,
        "eq 12: a_c = the action the winner triggered"
    );
    // eq 12: u_c = u_w after this step's updates: 10 + 5 (tax-free).
    assert_eq!(child.u, 15.0);
    assert_eq!(cs.utilities()[0], 15.0);
}

#[test]
fn eq12_memorized_child_inherits_the_evaporated_utility_on_goal() {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let c = fire(&mut cs, 0, &X, Event::Goal);
    assert_eq!(c.child, Some(Child::Memorized));
    // (u0 + P_global) · η, and the child is not evaporated again.
    assert_eq!(cs.utilities()[0], (10.0 + 5.0) * 0.98);
    assert_eq!(cs.utilities()[1], (10.0 + 5.0) * 0.98);
}

#[test]
fn reproduction_happens_unless_the_step_went_back_or_fell() {
    for (event, child) in [
        (Event::Goal, true),
        (Event::Forward, true),
        (Event::Neutral, true),
        (Event::Backward, false),
        (Event::Fall, false),
    ] {
        let mut cs = ClassifierSystem::new(ClassifierParams::default());
        let c = fire(&mut cs, 0, &X, event);
        assert_eq!(c.child.is_some(), child, "{event:?}");
        assert_eq!(cs.len(), 1 + child as usize, "{event:?}");
    }
}

// ---------------------------------------------------------------- eq 13

#[test]
fn eq13_reproduction_threshold() {
    assert_eq!(reproduction_threshold(0.5, 10.0), (-5.0f64).exp());
    assert_eq!(reproduction_threshold(0.5, 15.0), (-7.5f64).exp());
    assert_eq!(reproduction_threshold(2.0, 1.0), (-2.0f64).exp());
    assert_eq!(reproduction_threshold(0.0, 99.0), 1.0);
}

/// Parent u = 20, c_f = 1/4: after this step's tax u_w = 15, θ_r = exp(−7.5).
fn generalization_setup(u_min: f64) -> (ClassifierSystem, usize, SensorVec) {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        c_f: 0.25,
        u_min,
        ..ClassifierParams::default()
    });
    ranges_with_d(&mut cs, &[4.0; N_S]); // d_k = 4
    let x = [2.0; N_S];
    let mut v = x;
    v[0] = 1.0; // |x − v| / d = 1/4 → w_c = 0.75
    v[1] = 0.0; // 2/4 → 0.5
    v[3] = 10.0; // 8/4 = 2 → 1 − 2 < 0 → clamped to 0
    let parent = cs.insert_rule(v, ONES, 20.0, cmd("12341234"));
    (cs, parent, x)
}

#[test]
fn eq13_generalization_only_when_matching_below_threshold_of_updated_utility() {
    // matching = θ_r exactly: not below → no child.
    let (mut cs, p, x) = generalization_setup(0.0);
    let mut d = decision(&cs, p, &x);
    d.matching = (-7.5f64).exp();
    assert_eq!(cs.reinforce(&d, &x, Event::Neutral).child, None);

    // exp(−9) lies between θ_r(20) = exp(−10) and θ_r(15) = exp(−7.5): the threshold
    // uses u_w after this step's tax, so a child is produced.
    let (mut cs, p, x) = generalization_setup(0.0);
    let mut d = decision(&cs, p, &x);
    d.matching = (-9.0f64).exp();
    assert_eq!(
        cs.reinforce(&d, &x, Event::Neutral).child,
        Some(Child::Generalized)
    );

    // A well-matching definite winner (m = 1 > θ_r) never reproduces.
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    let a = cs.insert_rule(X, ONES, 20.0, Command::STANDING);
    assert_eq!(fire(&mut cs, a, &X, Event::Forward).child, None);
    assert_eq!(cs.len(), 2);
}

// ---------------------------------------------------------------- eqs 14–15

#[test]
fn eq14_15_generalized_child_takes_x_parent_distance_weights_and_lambda_c_u_w() {
    let (mut cs, p, x) = generalization_setup(9.5);
    // σ² of the parent (W = 1, d = 4): ((1/4)² + (2/4)² + (8/4)²) / 16 = 4.3125 / 16;
    // m = exp(−100 · 0.26953125) ≈ 2e−12 < θ_r = exp(−7.5).
    let m = cs.matching(p, &x);
    assert_eq!(m, (-26.953125f64).exp());
    let next = cs.next_id();
    let c = fire(&mut cs, p, &x, Event::Neutral);
    assert_eq!(c.child, Some(Child::Generalized));
    assert_eq!(c.removed, 0);
    assert_eq!(cs.len(), 3);
    assert_eq!(
        cs.utilities()[p],
        15.0,
        "parent taxed, not otherwise changed"
    );
    let child = cs.rule(2);
    assert_eq!(child.id, next);
    assert_eq!(child.v, x, "v_c = x");
    let mut wc = ONES;
    wc[0] = 0.75;
    wc[1] = 0.5;
    wc[3] = 0.0;
    assert_eq!(child.w, wc, "w_c = clamp(1 − |x − v_parent| / d, 0, 1)");
    assert_eq!(child.action, cmd("12341234"), "a_c = a_w");
    // λ_c = (0.75 + 0.5 + 0 + 13 · 1) / 16 = 14.25 / 16 = 0.890625; u_c = λ_c · 15.
    assert_eq!(specificity(&wc), 0.890625);
    assert_eq!(child.u, 0.890625 * 15.0);
    assert_eq!(child.u, 13.359375);
}

#[test]
fn eq14_generalized_weights_function() {
    let x = [2.0; N_S];
    let mut v = x;
    v[0] = 1.0;
    v[1] = 0.0;
    v[3] = 10.0;
    let mut inv_d = [0.25; N_S];
    inv_d[4] = 0.0; // d = 0
    v[4] = 3.0;
    let w = generalized_weights(&x, &v, &inv_d);
    let mut expected = ONES;
    expected[0] = 0.75;
    expected[1] = 0.5;
    expected[3] = 0.0;
    expected[4] = 1.0;
    assert_eq!(w, expected);
}

#[test]
fn generalized_child_below_u_min_is_reported_and_removed_at_once() {
    // Same as above with u_min = 14: u_c = 13.359375 < 14 ≤ 15 = u_w.
    let (mut cs, p, x) = generalization_setup(14.0);
    let next = cs.next_id();
    let c = fire(&mut cs, p, &x, Event::Neutral);
    assert_eq!(c.child, Some(Child::Generalized));
    assert_eq!(c.removed, 1);
    assert_eq!(cs.len(), 2, "indefinite rule and parent");
    assert!(!has(&cs, next));
    assert_eq!(cs.next_id(), next + 1, "the id was spent");
    assert_eq!(cs.utilities()[p], 15.0);
}

#[test]
fn no_generalization_after_backward_or_fall() {
    for event in [Event::Backward, Event::Fall] {
        let (mut cs, p, x) = generalization_setup(0.0);
        let c = fire(&mut cs, p, &x, event);
        assert_eq!(c.child, None, "{event:?}");
        assert_eq!(cs.len(), 2);
    }
}

// ---------------------------------------------------------------- frozen u0

#[test]
fn frozen_indefinite_utility_stays_at_u0() {
    let mut cs = ClassifierSystem::new(ClassifierParams {
        indefinite_utility: IndefiniteUtility::Frozen,
        kappa: 0.5,
        eta: 0.5,
        punishment_fraction: 0.25,
        ..quiet()
    });
    let a = cs.insert_rule(X, [0.5; N_S], 40.0, cmd("11111111"));
    // Reward as winner (memorized child gets u0).
    let c = fire(&mut cs, 0, &X, Event::Forward);
    assert_eq!(c.child, Some(Child::Memorized));
    assert_eq!(cs.utilities()[0], 10.0);
    assert_eq!(cs.rule(2).u, 10.0);
    // Bucket brigade and reward as previous winner: A (40 > 10) would hand over 10 · …
    fire(&mut cs, a, &X, Event::Forward);
    assert_eq!(cs.utilities()[0], 10.0);
    assert_eq!(cs.utilities()[a], 45.0);
    // Punishment as winner and in the chain.
    fire(&mut cs, 0, &X, Event::Backward);
    fire(&mut cs, a, &X, Event::Fall);
    assert_eq!(cs.utilities()[0], 10.0);
    // Evaporation.
    fire(&mut cs, 0, &X, Event::Goal);
    assert_eq!(cs.utilities()[0], 10.0);
    assert!(cs.utilities()[a] < 45.0);
}

#[test]
fn learned_indefinite_utility_moves() {
    // Control for the test above: with the default the same kinds of step change u_0.
    // A fresh episode before each step keeps the chain one long.
    let mut cs = ClassifierSystem::new(ClassifierParams {
        kappa: 0.5,
        eta: 0.5,
        punishment_fraction: 0.25,
        ..quiet()
    });
    fire(&mut cs, 0, &X, Event::Forward);
    assert_eq!(cs.utilities()[0], 10.0 + 5.0);
    cs.begin_episode();
    fire(&mut cs, 0, &X, Event::Backward);
    assert_eq!(cs.utilities()[0], 15.0 - 0.25 * 15.0); // 11.25
    cs.begin_episode();
    fire(&mut cs, 0, &X, Event::Goal);
    assert_eq!(cs.utilities()[0], (11.25 + 5.0) * 0.5);
}

// ---------------------------------------------------------------- from_parts

fn some_rules() -> (ClassifierParams, Vec<Rule>, SensorRanges, u64) {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    ranges_with_d(&mut cs, &[4.0; N_S]);
    cs.insert_rule(X, ONES, 20.0, cmd("11112222"));
    cs.insert_rule([1.0; N_S], [0.5; N_S], 12.0, cmd("22221111"));
    (
        cs.params().clone(),
        cs.rules(),
        cs.ranges().clone(),
        cs.next_id(),
    )
}

#[test]
fn from_parts_accepts_what_rules_gives() {
    let (p, rules, ranges, next) = some_rules();
    let cs = ClassifierSystem::from_parts(p, rules.clone(), ranges, next).unwrap();
    assert_eq!(cs.rules(), rules);
    assert_eq!(cs.next_id(), next);
}

#[test]
fn from_parts_rejects_duplicate_ids() {
    let (p, mut rules, ranges, next) = some_rules();
    rules[2].id = rules[1].id;
    let e = ClassifierSystem::from_parts(p, rules, ranges, next).unwrap_err();
    assert!(e.contains("duplicate"), "{e}");
}

#[test]
fn from_parts_rejects_id_0_not_first() {
    let (p, rules, ranges, next) = some_rules();
    let mut swapped = rules.clone();
    swapped.swap(0, 1);
    assert!(ClassifierSystem::from_parts(p.clone(), swapped, ranges.clone(), next).is_err());
    let mut moved = rules.clone();
    moved[0].id = 7;
    assert!(ClassifierSystem::from_parts(p.clone(), moved, ranges.clone(), next + 7).is_err());
    // Rule 0 must be indefinite (W = 0).
    let mut definite0 = rules.clone();
    definite0[0].w = ONES;
    assert!(ClassifierSystem::from_parts(p.clone(), definite0, ranges.clone(), next).is_err());
    assert!(ClassifierSystem::from_parts(p, Vec::new(), ranges, next).is_err());
}

#[test]
fn from_parts_rejects_non_finite_utility() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for row in [0, 2] {
            let (p, mut rules, ranges, next) = some_rules();
            rules[row].u = bad;
            let e = ClassifierSystem::from_parts(p, rules, ranges, next).unwrap_err();
            assert!(e.contains(&format!("rules[{row}].u")), "{e}");
        }
    }
}

#[test]
fn from_parts_rejects_weights_outside_unit_interval() {
    for bad in [1.5, -0.1, f64::NAN] {
        let (p, mut rules, ranges, next) = some_rules();
        rules[1].w[4] = bad;
        let e = ClassifierSystem::from_parts(p, rules, ranges, next).unwrap_err();
        assert!(e.contains("rules[1].w"), "{e}");
    }
}

#[test]
fn from_parts_rejects_wrong_range_length() {
    for len in [N_S - 1, N_S + 1, 0] {
        let (p, rules, _, next) = some_rules();
        let ranges = SensorRanges(vec![Some((0.0, 4.0)); len]);
        let e = ClassifierSystem::from_parts(p, rules, ranges, next).unwrap_err();
        assert!(e.contains("sensor_ranges"), "{e}");
    }
}

#[test]
fn from_parts_rejects_ids_not_below_next_id() {
    let (p, rules, ranges, next) = some_rules();
    assert!(ClassifierSystem::from_parts(p, rules, ranges, next - 1).is_err());
}

/// A deterministic stream of states and events for the round trip.
fn script(step: usize) -> (SensorVec, Event) {
    let c = Command::from_index((step * 7919 + 13) % 65_536).unwrap();
    let event = [
        Event::Forward,
        Event::Neutral,
        Event::Backward,
        Event::Forward,
        Event::Fall,
        Event::Neutral,
        Event::Forward,
        Event::Goal,
    ][step % 8];
    (c.joint_angles_deg(), event)
}

#[test]
fn rules_from_parts_round_trip_behaves_identically() {
    let mut a = ClassifierSystem::new(ClassifierParams::default());
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for step in 0..300 {
        let (x, event) = script(step);
        a.observe(&x);
        let d = a.decide(&x, &mut rng);
        a.reinforce(&d, &x, event);
    }
    assert!(a.len() > 3, "the run should have grown some rules");
    // from_parts does not carry the chain: compare from a fresh episode.
    a.begin_episode();
    let mut b = ClassifierSystem::from_parts(
        a.params().clone(),
        a.rules(),
        a.ranges().clone(),
        a.next_id(),
    )
    .unwrap();
    let mut ra = ChaCha8Rng::seed_from_u64(5);
    let mut rb = ChaCha8Rng::seed_from_u64(5);
    for step in 300..600 {
        let (x, event) = script(step);
        a.observe(&x);
        b.observe(&x);
        let pa = a.selection_probabilities(&x);
        let pb = b.selection_probabilities(&x);
        assert_eq!(
            pa.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
            pb.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
        );
        let da = a.decide(&x, &mut ra);
        let db = b.decide(&x, &mut rb);
        assert_eq!(da, db, "step {step}");
        assert_eq!(a.reinforce(&da, &x, event), b.reinforce(&db, &x, event));
    }
    let bits = |cs: &ClassifierSystem| -> Vec<RuleBits> {
        cs.rules()
            .iter()
            .map(|r| {
                (
                    r.id,
                    r.v.iter().map(|v| v.to_bits()).collect(),
                    r.w.iter().map(|w| w.to_bits()).collect(),
                    r.u.to_bits(),
                    r.action,
                )
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.next_id(), b.next_id());
}
