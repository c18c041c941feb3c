//! The least-squares fit of p, c_v and c_θ (q is the gauge), and its bootstrap.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use gaitlab_boat::{side_force, stroke_counts, BoatParams, SideCounts, TurnConvention};
use gaitlab_core::action::Command;
use gaitlab_core::execution::Execution;
use rayon::prelude::*;

use crate::calibration::measure::Measurement;

/// One observation for the fit: the side counts of a transition and what was measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub left: SideCounts,
    pub right: SideCounts,
    pub dv_cm: f64,
    pub dtheta_deg: f64,
}

impl Sample {
    /// The sample of a transition with its measured motion (executed simultaneously).
    pub fn of(from: &Command, to: &Command, dv_cm: f64, dtheta_deg: f64) -> Self {
        Self::of_move(Execution::Simultaneous, from, to, dv_cm, dtheta_deg)
    }

    /// The sample of a move executed under `execution`: the counts of its power stroke,
    /// as the boat moves it ([`stroke_counts`]).
    pub(crate) fn of_move(
        execution: Execution,
        from: &Command,
        to: &Command,
        dv_cm: f64,
        dtheta_deg: f64,
    ) -> Self {
        let [left, right] = stroke_counts(execution, from, to);
        Sample {
            left,
            right,
            dv_cm,
            dtheta_deg,
        }
    }

    /// Eqs (19)–(20): (F, M) at (p, q) in the convention `turn`.
    pub fn force_moment(&self, p: f64, q: f64, turn: TurnConvention) -> (f64, f64) {
        let fl = side_force(self.left, p, q);
        let fr = side_force(self.right, p, q);
        let m = match turn {
            TurnConvention::Paper => fl - fr,
            TurnConvention::Physical => fr - fl,
        };
        (fl + fr, m)
    }
}

/// The samples the fit uses: every measurement that did not fall.
pub(crate) fn fit_samples(measurements: &[Measurement]) -> Vec<Sample> {
    measurements
        .iter()
        .filter(|m| !m.fell)
        .map(|m| {
            let t = &m.transition;
            Sample::of_move(m.execution, &t.from, &t.to, m.dv_cm, m.dtheta_deg)
        })
        .collect()
}

/// The least-squares fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    pub p: f64,
    /// Held fixed (the scale gauge).
    pub q: f64,
    pub c_v: f64,
    pub c_theta: f64,
    /// The objective at the fit: unexplained fraction of Δv plus that of Δθ (0 is a
    /// perfect fit, 2 predicts nothing).
    pub objective: f64,
}

/// Smallest and largest ratio p/q searched.
pub(crate) const RATIO_RANGE: (f64, f64) = (0.05, 20.0);

/// For the ratio `r` (p = r q): the closed-form compliances and the objective.
fn fit_at(samples: &[Sample], r: f64, q: f64, turn: TurnConvention) -> Fit {
    let p = r * q;
    let (mut ff, mut fv, mut mm, mut mt, mut vv, mut tt) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for s in samples {
        let (f, m) = s.force_moment(p, q, turn);
        ff += f * f;
        fv += f * s.dv_cm;
        mm += m * m;
        mt += m * s.dtheta_deg;
        vv += s.dv_cm * s.dv_cm;
        tt += s.dtheta_deg * s.dtheta_deg;
    }
    let c_v = if ff > 0.0 { fv / ff } else { 0.0 };
    let c_theta = if mm > 0.0 { mt / mm } else { 0.0 };
    // SSE = Σ(y − c x)² = Σy² − c Σxy at the least-squares c.
    let part = |sse: f64, sst: f64| if sst > 0.0 { (sse / sst).max(0.0) } else { 0.0 };
    let objective = part(vv - c_v * fv, vv) + part(tt - c_theta * mt, tt);
    Fit {
        p,
        q,
        c_v,
        c_theta,
        objective,
    }
}

/// Fit p, c_v and c_θ with q fixed (see the module header).
pub fn fit(samples: &[Sample], q: f64, turn: TurnConvention) -> Fit {
    const GRID: usize = 2000;
    let (lo, hi) = (RATIO_RANGE.0.ln(), RATIO_RANGE.1.ln());
    let at = |i: usize| (lo + (hi - lo) * i as f64 / GRID as f64).exp();
    let mut best = (0, fit_at(samples, at(0), q, turn));
    for i in 1..=GRID {
        let f = fit_at(samples, at(i), q, turn);
        if f.objective < best.1.objective {
            best = (i, f);
        }
    }
    // Golden section between the grid neighbours of the best point, on ln r.
    let (mut a, mut b) = (
        at(best.0.saturating_sub(1)).ln(),
        at((best.0 + 1).min(GRID)).ln(),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let eval = |x: f64| fit_at(samples, x.exp(), q, turn);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (eval(c), eval(d));
    for _ in 0..60 {
        if fc.objective <= fd.objective {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = eval(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = eval(d);
        }
    }
    [best.1, fc, fd]
        .into_iter()
        .min_by(|x, y| x.objective.total_cmp(&y.objective))
        .expect("three candidates")
}

/// The spread of one fitted parameter over bootstrap resamples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub sd: f64,
    /// 2.5 % and 97.5 % percentiles: a 95 % interval.
    pub ci95: [f64; 2],
}

/// How well the transitions pin the parameters down: the fit repeated on resamples of
/// the transitions (with replacement).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    pub resamples: usize,
    /// Seed of the resampling (ChaCha8 stream 2 of the design seed).
    pub seed: u64,
    pub p: Spread,
    pub c_v: Spread,
    pub c_theta: Spread,
}

fn spread(v: &mut [f64]) -> Spread {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64).sqrt();
    let at = |q: f64| v[((q * (n - 1) as f64).round() as usize).min(n - 1)];
    Spread {
        sd,
        ci95: [at(0.025), at(0.975)],
    }
}

/// Bootstrap the fit of the non-fallen measurements: `resamples` fits, each on as many
/// transitions drawn with replacement. `None` for no resamples or no data.
pub fn bootstrap(
    measurements: &[Measurement],
    base: &BoatParams,
    resamples: usize,
    seed: u64,
) -> Option<Uncertainty> {
    let samples = fit_samples(measurements);
    if resamples == 0 || samples.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(2);
    let draws: Vec<Vec<Sample>> = (0..resamples)
        .map(|_| {
            (0..samples.len())
                .map(|_| samples[rng.random_range(0..samples.len())])
                .collect()
        })
        .collect();
    let fits: Vec<_> = draws
        .par_iter()
        .map(|d| fit(d, base.q, base.turn))
        .collect();
    let mut p: Vec<f64> = fits.iter().map(|f| f.p).collect();
    let mut c_v: Vec<f64> = fits.iter().map(|f| f.c_v).collect();
    let mut c_theta: Vec<f64> = fits.iter().map(|f| f.c_theta).collect();
    Some(Uncertainty {
        resamples,
        seed,
        p: spread(&mut p),
        c_v: spread(&mut c_v),
        c_theta: spread(&mut c_theta),
    })
}
