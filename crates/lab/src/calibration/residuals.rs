//! The calibration's result: the fitted parameters, every transition measured and
//! predicted, and the residuals overall and where the linear form fails.

use serde::{Deserialize, Serialize};

use gaitlab_boat::{motion, BoatParams, SideCounts};
use gaitlab_core::action::N_LEGS;
use gaitlab_core::stats::{mean_abs, rms};

use crate::calibration::design::side_threshold;
use crate::calibration::fit::{fit, fit_samples, Fit, Uncertainty};
use crate::calibration::measure::Measurement;
use crate::calibration::table::TableFit;
use crate::markdown::{Align::*, Table};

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
    /// The measured table's statistics, when one was measured (`params.table` holds it).
    pub table_fit: Option<TableFit>,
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
        table_fit: None,
    }
}

impl Calibration {
    /// The fit and its residuals as Markdown.
    pub fn markdown(&self) -> String {
        let r = &self.residuals;
        let mut s = format!(
            "Fitted boat parameters (q = {} held: the scale gauge): p = {:.4} (p/q = {:.4}), c_v = {:.4} cm, c_θ = {:.4}°\n\n\
             {} transitions measured, {} fitted ({} fell). The fit explains {:.1} % of Δv and {:.1} % of Δθ; \
             RMS error {:.2} cm and {:.2}° (largest {:.2} cm, {:.2}°); sideways motion the boat cannot make: RMS {:.2} cm.\n\n",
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
        let mut table = Table::new(&[
            "group",
            "transitions",
            "RMS error Δv [cm]",
            "mean \\|Δv\\| [cm]",
            "RMS error Δθ [°]",
            "mean \\|Δθ\\| [°]",
            "RMS sideways [cm]",
        ])
        .align(&[Plain, Right, Right, Right, Right, Right, Right]);
        for g in &r.groups {
            table.row(vec![
                g.group.clone(),
                g.transitions.to_string(),
                format!("{:.2}", g.rms_error_dv_cm),
                format!("{:.2}", g.mean_abs_dv_cm),
                format!("{:.2}", g.rms_error_dtheta_deg),
                format!("{:.2}", g.mean_abs_dtheta_deg),
                format!("{:.2}", g.rms_lateral_cm),
            ]);
        }
        s.push_str(&table.to_string());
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
        if let Some(t) = &self.table_fit {
            s.push('\n');
            s.push_str(&t.markdown());
        }
        s
    }
}
