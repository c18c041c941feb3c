//! Calibration of the boat model against the physics model (the paper's closing problem:
//! p, q, c_v, c_θ "must be established experimentally in advance"). A designed set of leg
//! transitions is executed on the physics model, each from a settled stance; the body's
//! forward displacement and rotation are measured in the starting body frame; and the
//! boat's eqs (16)–(22) are fitted to them by least squares.
//!
//! The fit has a scale gauge: eq (18) is homogeneous in (p, q), so (p, q, c_v, c_θ) and
//! (kp, kq, c_v/k, c_θ/k) predict exactly the same motion. Only p/q, c_v·q and c_θ·q are
//! identifiable; q is held at the base parameters' value (the paper's 1.0) and p, c_v, c_θ
//! are fitted. For a given ratio r = p/q the forces are fixed and c_v, c_θ have closed
//! forms (one-parameter linear least squares each); r is found by a log-spaced grid
//! search refined by golden section. The objective weighs both channels equally: the
//! sum of each channel's squared residuals over its sum of squared measurements.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use std::path::Path;

use crate::boat_params::{BoatParamsError, BoatParamsFile, CalibrationRecord};
use crate::files::{self, PlotWriteError};
use crate::outputs::{self, OutputError};
use crate::parallel::parallel_map;
use crate::provenance::{sha256_hex, Hashed};
use crate::vetting::PhysicsTarget;
use gaitlab_boat::boat::{
    motion, side_force, transition_supports, BoatParams, SideCounts, TurnConvention,
};
use gaitlab_core::action::{Command, Leg, LegAction, N_LEGS};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::MarginTable;
use gaitlab_core::stats::{mean_abs, rms};
use gaitlab_physics::PhysicsError;
use gaitlab_plot::{self as plot, PredictionPanel};

/// One designed leg transition: the robot settles in `from`, then executes `to`.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// "Example 1" … "Example 4" for the paper's, "design N" for the others.
    pub name: String,
    pub from: Command,
    pub to: Command,
}

/// How the transitions are designed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignSettings {
    /// Transitions to measure, the paper's Examples included. Default 240.
    pub transitions: usize,
    /// Seed of the design (which legs get which transition). Default 1.
    pub seed: u64,
    /// Smallest stability margin (m) of the stances before and after, and of the legs
    /// down throughout the move, so that no designed move falls. Default 0.02.
    pub min_margin: f64,
    /// Bootstrap resamples for the parameters' uncertainty (0: none). Default 200.
    pub bootstrap: usize,
}

impl Default for DesignSettings {
    fn default() -> Self {
        DesignSettings {
            transitions: 240,
            seed: 1,
            min_margin: 0.02,
            bootstrap: 200,
        }
    }
}

impl DesignSettings {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.transitions < 8 {
            return Err(format!(
                "calibration.transitions must be at least 8, got {}",
                self.transitions
            ));
        }
        if self.bootstrap > 100_000 {
            return Err(format!(
                "calibration.bootstrap must be at most 100000, got {}",
                self.bootstrap
            ));
        }
        if !(self.min_margin.is_finite() && self.min_margin >= 0.0) {
            return Err(format!(
                "calibration.min_margin must be a finite number >= 0, got {}",
                self.min_margin
            ));
        }
        Ok(())
    }
}

/// The paper's Examples 1–4 (§4), as commands.
pub const PAPER_EXAMPLES: [(&str, &str, &str); 4] = [
    ("Example 1", "11111111", "22222222"),
    ("Example 2", "11112222", "22221111"),
    ("Example 3", "11111111", "11112222"),
    ("Example 4", "22111113", "11112214"),
];

/// The per-leg transitions that make no force in the boat model (a leg in the air at t or
/// t+1): lifting, landing, swinging in the air, staying up.
const AIR: [(LegAction, LegAction); 12] = {
    use LegAction::*;
    [
        (ForwardDown, BackUp),
        (ForwardDown, ForwardUp),
        (BackDown, BackUp),
        (BackDown, ForwardUp),
        (BackUp, ForwardDown),
        (BackUp, BackDown),
        (ForwardUp, ForwardDown),
        (ForwardUp, BackDown),
        (BackUp, BackUp),
        (ForwardUp, ForwardUp),
        (BackUp, ForwardUp),
        (ForwardUp, BackUp),
    ]
};

/// The propelling transitions in the order of [`SideCounts`]: 1→1, 1→2, 2→1, 2→2.
const PROPEL: [(LegAction, LegAction); 4] = {
    use LegAction::*;
    [
        (ForwardDown, ForwardDown),
        (ForwardDown, BackDown),
        (BackDown, ForwardDown),
        (BackDown, BackDown),
    ]
};

/// Every way to split a side's four legs into (n11, n12, n21, n22, legs in the air).
fn side_signatures() -> Vec<[usize; 5]> {
    let mut out = Vec::new();
    for a in 0..=4 {
        for b in 0..=4 - a {
            for c in 0..=4 - a - b {
                for d in 0..=4 - a - b - c {
                    out.push([a, b, c, d, 4 - a - b - c - d]);
                }
            }
        }
    }
    out
}

/// The threshold ratio p/q above which a side moves (eq 18): (n11 + n22) / |n12 − n21|,
/// `None` when the side has no net driving leg (it never moves).
pub fn side_threshold(c: SideCounts) -> Option<f64> {
    let drive = (c.n12 as i64 - c.n21 as i64).unsigned_abs();
    (drive > 0).then(|| (c.n11 + c.n22) as f64 / drive as f64)
}

/// Design the transitions: the paper's Examples 1–4, then, for every pair of left and
/// right side signatures (how many legs of each side stay forward, push back, swing
/// forward on the ground, stay back, or are in the air), one random assignment to legs
/// that keeps every stance and the move's support at least `min_margin` inside; a seeded
/// sample of those if there are more than wanted. Every regime of eq (18) a side of four
/// legs has appears: no resisting leg, and thresholds p/q of 1/3, 1/2, 1, 2 and 3.
pub fn design(robot: &RobotSpec, settings: &DesignSettings) -> Vec<Transition> {
    let mut margins = MarginTable::new(robot.clone());
    let mut ok = |from: &Command, to: &Command| {
        let (a, b) = transition_supports(from, to);
        [*from, *to, a, b]
            .iter()
            .all(|c| margins.margin(c).is_some_and(|m| m >= settings.min_margin))
    };
    let mut out: Vec<Transition> = Vec::new();
    for (name, from, to) in PAPER_EXAMPLES {
        let (from, to): (Command, Command) = (from.parse().unwrap(), to.parse().unwrap());
        // Example 4 stands on a lifted leg's neighbours; it is kept only if it is stable.
        if ok(&from, &to) {
            out.push(Transition {
                name: name.into(),
                from,
                to,
            });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let sigs = side_signatures();
    let left: Vec<usize> = Leg::ALL
        .iter()
        .enumerate()
        .filter(|(_, l)| l.is_left())
        .map(|(i, _)| i)
        .collect();
    let right: Vec<usize> = (0..N_LEGS).filter(|i| !left.contains(i)).collect();
    let mut designed = Vec::new();
    for sl in &sigs {
        for sr in &sigs {
            for _attempt in 0..12 {
                let mut from = [LegAction::ForwardDown; N_LEGS];
                let mut to = from;
                for (legs, sig) in [(&left, sl), (&right, sr)] {
                    let mut kinds: Vec<usize> = Vec::new();
                    for (k, &n) in sig.iter().enumerate() {
                        kinds.extend(std::iter::repeat_n(k, n));
                    }
                    kinds.shuffle(&mut rng);
                    for (&leg, &k) in legs.iter().zip(&kinds) {
                        let (a, b) = if k < 4 {
                            PROPEL[k]
                        } else {
                            AIR[rng.random_range(0..AIR.len())]
                        };
                        from[leg] = a;
                        to[leg] = b;
                    }
                }
                let (from, to) = (Command(from), Command(to));
                if from != to && ok(&from, &to) {
                    designed.push((from, to));
                    break;
                }
            }
        }
    }
    designed.retain(|(f, t)| !out.iter().any(|x| x.from == *f && x.to == *t));
    designed.shuffle(&mut rng);
    designed.truncate(settings.transitions.saturating_sub(out.len()));
    for (i, (from, to)) in designed.into_iter().enumerate() {
        out.push(Transition {
            name: format!("design {}", i + 1),
            from,
            to,
        });
    }
    out
}

/// What the physics model did with one transition, in the starting body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    pub transition: Transition,
    /// Forward displacement along the starting heading, cm (eq 21's Δv).
    pub dv_cm: f64,
    /// Sideways displacement, to the left, cm (the boat has none).
    pub lateral_cm: f64,
    /// Rotation, counter-clockwise positive, degrees (eq 22's Δθ).
    pub dtheta_deg: f64,
    /// The move ended statically unstable (left out of the fit).
    pub fell: bool,
}

/// Execute every transition on the physics model, each on a fresh model settled in its
/// `from` stance, in parallel; `on_done` is told after each. Results keep the design's
/// order and do not depend on scheduling.
pub fn measure(
    target: &PhysicsTarget,
    transitions: &[Transition],
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<Measurement>, PhysicsError> {
    target.model()?; // a bad URDF or override fails before any thread starts
    parallel_map(transitions, &|t: &Transition| {
        let mut m = target.model()?;
        let start = m.reset(&t.from, Pose::default())?.pose.unwrap_or_default();
        let o = m.move_to(&t.to)?;
        let end = o.pose.unwrap_or_default();
        on_done();
        let d = start.displacement_to(&end);
        Ok(Measurement {
            transition: t.clone(),
            dv_cm: d.forward_cm,
            lateral_cm: d.lateral_cm,
            dtheta_deg: d.rotation_deg,
            fell: !o.stable || m.last_outcome().fell,
        })
    })
    .into_iter()
    .collect()
}

/// One observation for the fit: the side counts of a transition and what was measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub left: SideCounts,
    pub right: SideCounts,
    pub dv_cm: f64,
    pub dtheta_deg: f64,
}

impl Sample {
    /// The sample of a transition with its measured motion.
    pub fn of(from: &Command, to: &Command, dv_cm: f64, dtheta_deg: f64) -> Self {
        Sample {
            left: SideCounts::between(from, to, true),
            right: SideCounts::between(from, to, false),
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
fn fit_samples(measurements: &[Measurement]) -> Vec<Sample> {
    measurements
        .iter()
        .filter(|m| !m.fell)
        .map(|m| Sample::of(&m.transition.from, &m.transition.to, m.dv_cm, m.dtheta_deg))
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
pub const RATIO_RANGE: (f64, f64) = (0.05, 20.0);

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

/// One transition's row in the calibration report (`calibration.csv`, `[[transition]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionRow {
    pub name: String,
    pub from: String,
    pub to: String,
    /// What the boat model calls it: still (F = M = 0), translation, rotation or mixed.
    pub kind: String,
    /// Legs that lift, land or move in the air (the boat ignores them).
    pub air_legs: usize,
    pub left_threshold: Option<f64>,
    pub right_threshold: Option<f64>,
    pub force: f64,
    pub moment: f64,
    pub measured_dv_cm: f64,
    pub predicted_dv_cm: f64,
    pub error_dv_cm: f64,
    pub measured_dtheta_deg: f64,
    pub predicted_dtheta_deg: f64,
    pub error_dtheta_deg: f64,
    pub measured_lateral_cm: f64,
    pub fell: bool,
}

/// Residuals of one group of transitions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupResiduals {
    pub group: String,
    pub transitions: usize,
    pub rms_error_dv_cm: f64,
    pub rms_error_dtheta_deg: f64,
    pub rms_lateral_cm: f64,
    /// Mean measured |Δv| and |Δθ|, to read the errors against.
    pub mean_abs_dv_cm: f64,
    pub mean_abs_dtheta_deg: f64,
}

/// The fit's quality, overall and where the linear "rowing" form fails.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    pub transitions_designed: usize,
    pub transitions_fitted: usize,
    pub transitions_fell: usize,
    pub ratio_p_over_q: f64,
    pub objective: f64,
    /// 1 − SSE/Σy²: the share of the measured motion the fit explains.
    pub explained_dv: f64,
    pub explained_dtheta: f64,
    pub rms_error_dv_cm: f64,
    pub rms_error_dtheta_deg: f64,
    pub max_error_dv_cm: f64,
    pub max_error_dtheta_deg: f64,
    pub rms_lateral_cm: f64,
    /// By what the boat predicts (still, translation, rotation, mixed) and by whether
    /// legs move through the air.
    pub groups: Vec<GroupResiduals>,
}

/// The result of a calibration: the fitted parameters and the evidence.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    pub params: BoatParams,
    pub fit: Fit,
    pub residuals: Residuals,
    pub rows: Vec<TransitionRow>,
    /// Bootstrap spread of the fitted parameters ([`run`] fills it in).
    pub uncertainty: Option<Uncertainty>,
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
    let fits = parallel_map(&draws, &|d: &Vec<Sample>| fit(d, base.q, base.turn));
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

fn kind(f: f64, m: f64) -> &'static str {
    match (f != 0.0, m != 0.0) {
        (false, false) => "still",
        (true, false) => "translation",
        (false, true) => "rotation",
        (true, true) => "mixed",
    }
}

fn group(name: &str, rows: &[&TransitionRow]) -> GroupResiduals {
    GroupResiduals {
        group: name.into(),
        transitions: rows.len(),
        rms_error_dv_cm: rms(rows.iter().map(|r| r.error_dv_cm)),
        rms_error_dtheta_deg: rms(rows.iter().map(|r| r.error_dtheta_deg)),
        rms_lateral_cm: rms(rows.iter().map(|r| r.measured_lateral_cm)),
        mean_abs_dv_cm: mean_abs(rows.iter().map(|r| r.measured_dv_cm)),
        mean_abs_dtheta_deg: mean_abs(rows.iter().map(|r| r.measured_dtheta_deg)),
    }
}

/// Fit the boat to the measurements. `base` gives q (the gauge), the turn convention and
/// the fields calibration does not touch (min_margin, support, noise).
pub fn calibrate(measurements: &[Measurement], base: &BoatParams) -> Calibration {
    let fit = fit(&fit_samples(measurements), base.q, base.turn);
    let params = BoatParams {
        p: fit.p,
        q: fit.q,
        c_v: fit.c_v,
        c_theta: fit.c_theta,
        ..base.clone()
    };
    let rows: Vec<TransitionRow> = measurements
        .iter()
        .map(|m| {
            let (from, to) = (&m.transition.from, &m.transition.to);
            let bm = motion(from, to, &params);
            let air_legs = (0..N_LEGS)
                .filter(|&i| !(from.0[i].is_down() && to.0[i].is_down()) && from.0[i] != to.0[i])
                .count();
            TransitionRow {
                name: m.transition.name.clone(),
                from: from.to_string(),
                to: to.to_string(),
                kind: kind(bm.f, bm.m).into(),
                air_legs,
                left_threshold: side_threshold(SideCounts::between(from, to, true)),
                right_threshold: side_threshold(SideCounts::between(from, to, false)),
                force: bm.f,
                moment: bm.m,
                measured_dv_cm: m.dv_cm,
                predicted_dv_cm: bm.dv_cm,
                error_dv_cm: bm.dv_cm - m.dv_cm,
                measured_dtheta_deg: m.dtheta_deg,
                predicted_dtheta_deg: bm.dtheta_deg,
                error_dtheta_deg: bm.dtheta_deg - m.dtheta_deg,
                measured_lateral_cm: m.lateral_cm,
                fell: m.fell,
            }
        })
        .collect();
    let fitted: Vec<&TransitionRow> = rows.iter().filter(|r| !r.fell).collect();
    let explained = |err: &dyn Fn(&TransitionRow) -> (f64, f64)| {
        let (sse, sst) = fitted.iter().fold((0.0, 0.0), |(a, b), r| {
            let (e, y) = err(r);
            (a + e * e, b + y * y)
        });
        if sst > 0.0 {
            1.0 - sse / sst
        } else {
            0.0
        }
    };
    let mut groups = vec![group("all", &fitted)];
    for k in ["still", "translation", "rotation", "mixed"] {
        let g: Vec<&TransitionRow> = fitted.iter().copied().filter(|r| r.kind == k).collect();
        if !g.is_empty() {
            groups.push(group(&format!("boat predicts {k}"), &g));
        }
    }
    for (name, air) in [
        ("no leg in the air", false),
        ("legs lift, land or swing", true),
    ] {
        let g: Vec<&TransitionRow> = fitted
            .iter()
            .copied()
            .filter(|r| (r.air_legs > 0) == air)
            .collect();
        if !g.is_empty() {
            groups.push(group(name, &g));
        }
    }
    let residuals = Residuals {
        transitions_designed: measurements.len(),
        transitions_fitted: fitted.len(),
        transitions_fell: measurements.len() - fitted.len(),
        ratio_p_over_q: fit.p / fit.q,
        objective: fit.objective,
        explained_dv: explained(&|r| (r.error_dv_cm, r.measured_dv_cm)),
        explained_dtheta: explained(&|r| (r.error_dtheta_deg, r.measured_dtheta_deg)),
        rms_error_dv_cm: rms(fitted.iter().map(|r| r.error_dv_cm)),
        rms_error_dtheta_deg: rms(fitted.iter().map(|r| r.error_dtheta_deg)),
        max_error_dv_cm: fitted
            .iter()
            .map(|r| r.error_dv_cm.abs())
            .fold(0.0, f64::max),
        max_error_dtheta_deg: fitted
            .iter()
            .map(|r| r.error_dtheta_deg.abs())
            .fold(0.0, f64::max),
        rms_lateral_cm: rms(fitted.iter().map(|r| r.measured_lateral_cm)),
        groups,
    };
    Calibration {
        params,
        fit,
        residuals,
        rows,
        uncertainty: None,
    }
}

/// Why a calibration could not be run or written.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error(transparent)]
    Params(#[from] BoatParamsError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
}

/// Design (on the robot `target` describes), measure on `target` and fit, from the `base`
/// parameters (see [`calibrate`]);
/// returns the calibration with the record of what was measured.
pub fn run(
    target: &PhysicsTarget,
    base: &BoatParams,
    settings: &DesignSettings,
    on_done: &(dyn Fn() + Sync),
) -> Result<(Calibration, CalibrationRecord), CalibrationError> {
    settings
        .validate()
        .map_err(|message| PhysicsError::Params { message })?;
    // The design's stability filter uses the robot measured, overrides included.
    let (robot, model) = target.robot_and_model()?;
    let physics = model.params().clone();
    let transitions = design(&robot, settings);
    let measured = measure(target, &transitions, on_done)?;
    let mut c = calibrate(&measured, base);
    c.uncertainty = bootstrap(&measured, base, settings.bootstrap, settings.seed);
    let record = CalibrationRecord {
        gaitlab_version: env!("CARGO_PKG_VERSION").into(),
        urdf: Hashed {
            source: target.urdf_label.into(),
            sha256: sha256_hex(target.urdf_xml.as_bytes()),
        },
        overrides: target.overrides.clone(),
        physics_sha256: sha256_hex(
            serde_json::to_string(&physics)
                .expect("physics parameters serialize")
                .as_bytes(),
        ),
        design: settings.clone(),
        fit: c.fit,
        residuals: c.residuals.clone(),
        uncertainty: c.uncertainty.clone(),
    };
    Ok((c, record))
}

/// Write the parameter file at `path`, and beside it `calibration.csv` (one row per
/// transition) and `calibration.svg` (predicted against measured Δv and Δθ).
pub fn write(
    path: &Path,
    c: &Calibration,
    record: CalibrationRecord,
) -> Result<(), CalibrationError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    BoatParamsFile::from_calibration(c, record).write(path)?;
    outputs::write_csv(&dir.join("calibration.csv"), &c.rows)?;
    let fitted: Vec<&TransitionRow> = c.rows.iter().filter(|r| !r.fell).collect();
    let dv: Vec<(f64, f64)> = fitted
        .iter()
        .map(|r| (r.predicted_dv_cm, r.measured_dv_cm))
        .collect();
    let dt: Vec<(f64, f64)> = fitted
        .iter()
        .map(|r| (r.predicted_dtheta_deg, r.measured_dtheta_deg))
        .collect();
    files::write_plot(
        &dir.join("calibration.svg"),
        plot::prediction_scatter(
            &format!(
                "Boat fitted to physics: p = {:.3}, q = {}, c_v = {:.3}, c_θ = {:.3}",
                c.params.p, c.params.q, c.params.c_v, c.params.c_theta
            ),
            &[
                PredictionPanel {
                    title: "forward displacement Δv",
                    unit: "cm",
                    points: &dv,
                },
                PredictionPanel {
                    title: "rotation Δθ",
                    unit: "°",
                    points: &dt,
                },
            ],
        ),
    )?;
    Ok(())
}

impl Calibration {
    /// The fit and its residuals as Markdown.
    pub fn markdown(&self) -> String {
        let r = &self.residuals;
        let mut s = format!(
            "Fitted boat parameters (q = {} held: the scale gauge): p = {:.4} (p/q = {:.4}), c_v = {:.4} cm, c_θ = {:.4}°\n\n\
             {} transitions measured, {} fitted ({} fell). The fit explains {:.1} % of Δv and {:.1} % of Δθ; \
             RMS error {:.2} cm and {:.2}° (largest {:.2} cm, {:.2}°); sideways motion the boat cannot make: RMS {:.2} cm.\n\n\
             | group | transitions | RMS error Δv [cm] | mean \\|Δv\\| [cm] | RMS error Δθ [°] | mean \\|Δθ\\| [°] | RMS sideways [cm] |\n\
             |---|---:|---:|---:|---:|---:|---:|\n",
            self.params.q,
            self.params.p,
            r.ratio_p_over_q,
            self.params.c_v,
            self.params.c_theta,
            r.transitions_designed,
            r.transitions_fitted,
            r.transitions_fell,
            100.0 * r.explained_dv,
            100.0 * r.explained_dtheta,
            r.rms_error_dv_cm,
            r.rms_error_dtheta_deg,
            r.max_error_dv_cm,
            r.max_error_dtheta_deg,
            r.rms_lateral_cm,
        );
        for g in &r.groups {
            s.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |\n",
                g.group,
                g.transitions,
                g.rms_error_dv_cm,
                g.mean_abs_dv_cm,
                g.rms_error_dtheta_deg,
                g.mean_abs_dtheta_deg,
                g.rms_lateral_cm
            ));
        }
        if let Some(u) = &self.uncertainty {
            s.push_str(&format!(
                "\n95 % intervals over {} bootstrap resamples of the transitions: p {:.3}–{:.3}, c_v {:.3}–{:.3} cm, c_θ {:.3}–{:.3}°.\n",
                u.resamples,
                u.p.ci95[0],
                u.p.ci95[1],
                u.c_v.ci95[0],
                u.c_v.ci95[1],
                u.c_theta.ci95[0],
                u.c_theta.ci95[1]
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_follow_eq_18() {
        let c = |n11, n12, n21, n22| SideCounts { n11, n12, n21, n22 };
        assert_eq!(side_threshold(c(0, 4, 0, 0)), Some(0.0));
        assert_eq!(side_threshold(c(1, 2, 0, 0)), Some(0.5));
        assert_eq!(side_threshold(c(2, 0, 2, 0)), Some(1.0));
        assert_eq!(side_threshold(c(2, 1, 1, 0)), None);
        // At the threshold the side does not move; just above it does.
        let s = c(1, 2, 0, 0);
        assert_eq!(side_force(s, 0.5, 1.0), 0.0);
        assert!(side_force(s, 0.5001, 1.0) > 0.0);
    }

    #[test]
    fn signatures_are_every_split_of_four_legs() {
        let s = side_signatures();
        assert_eq!(s.len(), 70); // C(8, 4)
        assert!(s.iter().all(|x| x.iter().sum::<usize>() == 4));
    }

    #[test]
    fn the_design_keeps_the_examples_and_covers_every_regime() {
        let d = design(&RobotSpec::oct1b(), &DesignSettings::default());
        assert_eq!(d.len(), 240);
        for name in ["Example 1", "Example 2", "Example 3", "Example 4"] {
            assert!(d.iter().any(|t| t.name == name), "{name}");
        }
        let mut thresholds: Vec<f64> = d
            .iter()
            .flat_map(|t| {
                [true, false].map(|l| side_threshold(SideCounts::between(&t.from, &t.to, l)))
            })
            .flatten()
            .collect();
        thresholds.sort_by(f64::total_cmp);
        thresholds.dedup();
        for k in [0.0, 1.0 / 3.0, 0.5, 1.0, 2.0, 3.0] {
            assert!(
                thresholds.iter().any(|t| (t - k).abs() < 1e-12),
                "threshold {k} missing: {thresholds:?}"
            );
        }
        // Deterministic.
        assert_eq!(d, design(&RobotSpec::oct1b(), &DesignSettings::default()));
    }
}
