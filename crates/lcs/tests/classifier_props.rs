//! Property tests of the classifier system: random sequences of states (Table 1 joint
//! angles and arbitrary values) and task events fed through observe → decide →
//! reinforce, checking the invariants that must hold after every step.

use gaitlab_core::action::Command;
use gaitlab_core::task::Event;
use gaitlab_lcs::classifier::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A rule as raw bits: id, V, W, u, action.
type RuleBits = (u64, Vec<u64>, Vec<u64>, u64, Command);

fn x_strategy() -> impl Strategy<Value = SensorVec> {
    prop_oneof![
        // The commanded angles of a random command (what the boat model reports).
        3 => (0usize..65_536).prop_map(|i| Command::from_index(i).unwrap().joint_angles_deg()),
        // Arbitrary angles in the range Table 1 spans, and a little beyond.
        1 => prop::array::uniform16(-45.0f64..45.0),
    ]
}

fn event_strategy() -> impl Strategy<Value = Event> {
    prop_oneof![
        1 => Just(Event::Goal),
        4 => Just(Event::Forward),
        3 => Just(Event::Backward),
        2 => Just(Event::Fall),
        4 => Just(Event::Neutral),
    ]
}

fn params_strategy() -> impl Strategy<Value = ClassifierParams> {
    (
        0usize..10,
        prop_oneof![Just(PunishScope::Chain), Just(PunishScope::Winner)],
        prop_oneof![
            3 => Just(IndefiniteUtility::Learned),
            1 => Just(IndefiniteUtility::Frozen),
        ],
        prop_oneof![Just(1.0), Just(3.0), Just(10.0)],
        prop_oneof![Just(0.0), Just(9.5)],
        prop_oneof![Just(1.0), Just(0.5), Just(0.05)],
    )
        .prop_map(
            |(chain_depth, punish, indefinite_utility, temperature, u_min, l0)| ClassifierParams {
                chain_depth,
                punish,
                indefinite_utility,
                temperature,
                u_min,
                indefinite_lambda: l0,
                ..ClassifierParams::default()
            },
        )
}

fn steps_strategy() -> impl Strategy<Value = Vec<(SensorVec, Event)>> {
    prop::collection::vec((x_strategy(), event_strategy()), 50..300)
}

/// Invariants of the rule set that hold between steps.
fn check_rules(cs: &ClassifierSystem, alive_children: usize) -> Result<(), TestCaseError> {
    let p = cs.params();
    let rules = cs.rules();
    prop_assert_eq!(rules.len(), cs.len());
    prop_assert_eq!(cs.utilities().len(), cs.len());
    prop_assert_eq!(cs.len(), 1 + alive_children, "n_r = 1 + surviving children");
    prop_assert!(cs.len() as u64 <= cs.next_id());
    // The indefinite rule: id 0, row 0, W = 0.
    prop_assert_eq!(rules[0].id, 0);
    prop_assert_eq!(rules[0].w, [0.0; N_S]);
    if p.indefinite_utility == IndefiniteUtility::Frozen {
        prop_assert_eq!(rules[0].u, p.u0);
    }
    for (i, r) in rules.iter().enumerate() {
        prop_assert!(r.u.is_finite(), "rule {} u = {}", r.id, r.u);
        prop_assert!(r.u >= 0.0, "rule {} u = {}", r.id, r.u);
        prop_assert!(
            r.w.iter().all(|w| (0.0..=1.0).contains(w)),
            "rule {} w = {:?}",
            r.id,
            r.w
        );
        prop_assert!(r.v.iter().all(|v| v.is_finite()));
        if i > 0 {
            prop_assert!(r.id > rules[i - 1].id, "rows keep creation order");
            prop_assert!(r.id < cs.next_id());
            prop_assert!(r.u >= p.u_min, "definite rule {} below u_min", r.id);
        }
    }
    // The chain holds at most the N + 1 winners eq (6) pays (one more if N = 0, for the
    // bucket brigade's previous winner) and only rows that exist.
    prop_assert!(cs.chain().len() <= p.chain_depth.max(1) + 1);
    for slot in cs.chain().iter().flatten() {
        prop_assert!(*slot < cs.len());
    }
    Ok(())
}

/// Run the steps, checking every invariant; returns the final system.
fn run(
    params: ClassifierParams,
    steps: &[(SensorVec, Event)],
    seed: u64,
    episode_len: usize,
) -> Result<ClassifierSystem, TestCaseError> {
    let mut cs = ClassifierSystem::new(params);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut alive_children = 0usize;
    check_rules(&cs, alive_children)?;
    for (step, (x, event)) in steps.iter().enumerate() {
        if step % episode_len == 0 {
            cs.begin_episode();
        }
        cs.observe(x);
        let probs = cs.selection_probabilities(x);
        prop_assert_eq!(probs.len(), cs.len());
        prop_assert!(probs.iter().all(|p| (0.0..=1.0).contains(p)), "{:?}", probs);
        let total: f64 = probs.iter().sum();
        prop_assert!((total - 1.0).abs() <= 1e-9, "Σ P = {}", total);

        let d = cs.decide(x, &mut rng);
        prop_assert!(d.index < cs.len());
        prop_assert_eq!(d.id, cs.rule(d.index).id);
        prop_assert!(probs[d.index] > 0.0, "picked a rule of probability 0");
        prop_assert!((0.0..=1.0).contains(&d.matching));
        prop_assert_eq!(d.matching, cs.matching(d.index, x));
        if d.index > 0 {
            prop_assert_eq!(d.action, cs.rule(d.index).action);
        }

        let before = cs.len();
        let credit = cs.reinforce(&d, x, *event);
        prop_assert!(credit.payoff.is_finite());
        if matches!(event, Event::Backward | Event::Fall) {
            prop_assert_eq!(credit.child, None);
            prop_assert!(credit.payoff <= 0.0);
        }
        if credit.child.is_some() {
            alive_children += 1;
        }
        prop_assert_eq!(
            cs.len(),
            before + credit.child.is_some() as usize - credit.removed
        );
        alive_children -= credit.removed;
        check_rules(&cs, alive_children)?;
    }
    Ok(cs)
}

fn bits(cs: &ClassifierSystem) -> Vec<RuleBits> {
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
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invariants_hold_along_random_runs(
        params in params_strategy(),
        steps in steps_strategy(),
        seed in any::<u64>(),
        episode_len in 20usize..200,
    ) {
        run(params, &steps, seed, episode_len)?;
    }

}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn same_seed_gives_bit_identical_rules(
        params in params_strategy(),
        steps in steps_strategy(),
        seed in any::<u64>(),
    ) {
        let a = run(params.clone(), &steps, seed, 100)?;
        let b = run(params, &steps, seed, 100)?;
        prop_assert_eq!(bits(&a), bits(&b));
        prop_assert_eq!(a.next_id(), b.next_id());
        prop_assert_eq!(a.chain(), b.chain());
        prop_assert_eq!(
            a.ranges().0.iter().map(|r| r.map(|(lo, hi)| (lo.to_bits(), hi.to_bits()))).collect::<Vec<_>>(),
            b.ranges().0.iter().map(|r| r.map(|(lo, hi)| (lo.to_bits(), hi.to_bits()))).collect::<Vec<_>>()
        );
    }

    #[test]
    fn rules_round_trip_through_from_parts(
        params in params_strategy(),
        steps in steps_strategy(),
        seed in any::<u64>(),
    ) {
        let a = run(params, &steps, seed, 100)?;
        let b = ClassifierSystem::from_parts(
            a.params().clone(),
            a.rules(),
            a.ranges().clone(),
            a.next_id(),
        );
        prop_assert!(b.is_ok(), "{:?}", b.err());
        let mut b = b.unwrap();
        let mut a = a;
        prop_assert_eq!(bits(&a), bits(&b));
        // Same selection afterwards, to the bit.
        for (x, _) in steps.iter().take(20) {
            let pa: Vec<u64> = a.selection_probabilities(x).iter().map(|p| p.to_bits()).collect();
            let pb: Vec<u64> = b.selection_probabilities(x).iter().map(|p| p.to_bits()).collect();
            prop_assert_eq!(pa, pb);
        }
    }
}
