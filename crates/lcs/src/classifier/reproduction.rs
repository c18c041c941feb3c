//! Reproduction (§2.4, eqs 11–15): the indefinite winner memorizes the state it fired in
//! (a definite child with V = X, W = 1, eqs 11–12); a definite winner may generalize into
//! a child with V = X and weights from how far X lies from its own V (eqs 13–15). The
//! rows themselves are added by [`ClassifierSystem`](super::ClassifierSystem).

use super::params::{ClassifierParams, Generalization};
use super::rule::{SensorVec, N_S};
use gaitlab_core::task::Event;

/// What kind of child a step produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Child {
    /// Memorized from the indefinite rule (eq 11).
    Memorized,
    /// Generalized from a definite rule (eq 14).
    Generalized,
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

/// Whether a step may reproduce at all: not when it went back or fell.
pub(crate) fn reproduces(event: Event) -> bool {
    !matches!(event, Event::Backward | Event::Fall)
}

/// Eq (13): whether a definite winner with matching rate m and utility u generalizes.
pub(crate) fn generalizes(params: &ClassifierParams, m: f64, u: f64) -> bool {
    let theta_r = reproduction_threshold(params.t_r, u);
    match params.generalization {
        Generalization::Paper => m < theta_r,
        Generalization::Inverted => m > theta_r && m < 1.0,
    }
}
