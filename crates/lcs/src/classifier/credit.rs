//! Credit assignment (§2.3, eqs 6–10) on the utilities u, one function per mechanism, in
//! the order [`ClassifierSystem::reinforce`](super::ClassifierSystem::reinforce) applies
//! them: the bucket brigade (eqs 7–8), the direct payoff shared along the winner chain
//! (eq 6), taxation (eq 9) and evaporation (eq 10).

use super::params::{ClassifierParams, IndefiniteUtility, PunishScope};
use super::reproduction::Child;
use gaitlab_core::task::Event;

/// What [`ClassifierSystem::reinforce`](super::ClassifierSystem::reinforce) did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Credit {
    /// Payoff P given at the head of the chain (0 for a neutral step).
    pub payoff: f64,
    /// The child produced, if any (it may already have been removed, see `removed`).
    pub child: Option<Child>,
    /// Definite rules removed for falling below u_min.
    pub removed: usize,
}

/// Whether the rule at row i takes part in credit assignment: every definite rule, and
/// the indefinite rule unless its utility is frozen.
pub(crate) fn learns(params: &ClassifierParams, i: usize) -> bool {
    i != 0 || params.indefinite_utility == IndefiniteUtility::Learned
}

/// Bucket brigade, eqs (7)–(8): the winner w hands part of its lead in utility to the
/// previous winner `prev`, with the utilities as they were when w fired. `lambda_w` is
/// λ_w as eq (8) sees it (0 for the indefinite rule).
pub(crate) fn bucket_brigade(
    params: &ClassifierParams,
    u: &mut [f64],
    w: usize,
    prev: Option<usize>,
    lambda_w: f64,
) {
    if let Some(prev) = prev {
        let (uw, up) = (u[w], u[prev]);
        if uw > up && learns(params, prev) {
            u[prev] += params.kappa * lambda_w * (uw - up);
        }
    }
}

/// Eq (6): the payoff P of the step for a winner of utility `u_w`; a punishment is a
/// fraction of the punished rule's own utility.
pub(crate) fn payoff(params: &ClassifierParams, event: Event, u_w: f64) -> f64 {
    match event {
        Event::Goal => params.global_reward,
        Event::Forward => params.local_reward,
        Event::Backward | Event::Fall => -params.punishment_fraction * u_w,
        Event::Neutral => 0.0,
    }
}

/// Direct payoff, eq (6): a reward reaches every rule of the winner chain (most recent
/// first, at most N + 1 long), discounted by γ^k; a punishment the chain or the winner
/// alone, as [`PunishScope`] says. `None` entries (removed winners) still count a step.
pub(crate) fn share_payoff(
    params: &ClassifierParams,
    u: &mut [f64],
    chain: &[Option<usize>],
    event: Event,
    payoff: f64,
) {
    match event {
        Event::Goal | Event::Forward => {
            let mut g = 1.0;
            for &slot in chain {
                if let Some(r) = slot.filter(|&r| learns(params, r)) {
                    u[r] += g * payoff;
                }
                g *= params.gamma;
            }
        }
        Event::Backward | Event::Fall => {
            let depth = match params.punish {
                PunishScope::Chain => chain.len(),
                PunishScope::Winner => 1,
            };
            let mut g = 1.0;
            for &slot in &chain[..depth] {
                if let Some(r) = slot.filter(|&r| learns(params, r)) {
                    // −5 % of each punished rule's own utility, discounted by γ^k.
                    u[r] -= g * params.punishment_fraction * u[r];
                }
                g *= params.gamma;
            }
        }
        Event::Neutral => {}
    }
}

/// Taxation, eq (9): definite winners only.
pub(crate) fn tax(params: &ClassifierParams, u: &mut [f64], w: usize) {
    if w != 0 {
        u[w] *= 1.0 - params.c_f;
    }
}

/// Evaporation, eq (10), of every learning rule on reaching the goal.
pub(crate) fn evaporate(params: &ClassifierParams, u: &mut [f64], event: Event) {
    if event == Event::Goal {
        let eta = params.eta;
        let start = if learns(params, 0) { 0 } else { 1 };
        for u in &mut u[start..] {
            *u *= eta;
        }
    }
}
