//! Ranges, axes and ticks: the data box of a chart, an f64 axis with its ticks exactly
//! where asked, tick steps on 1-2-5 multiples, and the finite runs a line is drawn in.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A chart on two [`TickedAxis`] axes.
pub(crate) type TickedChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>;

/// The smallest box holding every point added (inverted while empty).
pub(crate) struct Bounds {
    pub(crate) x0: f64,
    pub(crate) x1: f64,
    pub(crate) y0: f64,
    pub(crate) y1: f64,
}

impl Bounds {
    pub(crate) fn new() -> Self {
        Bounds {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }

    pub(crate) fn add(&mut self, x: f64, y: f64) {
        self.x0 = self.x0.min(x);
        self.x1 = self.x1.max(x);
        self.y0 = self.y0.min(y);
        self.y1 = self.y1.max(y);
    }
}

/// A linear f64 axis with tick marks exactly where asked: whole steps, or row centres for
/// the leg names. (plotters' own `with_key_points` on f64 loses its label formatting.)
#[derive(Clone)]
pub(crate) struct TickedAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickedAxis {
    pub(crate) fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Self {
        TickedAxis {
            inner: (lo..hi).into(),
            ticks,
        }
    }

    /// `lo..hi` with at most about `max_ticks` whole-number ticks.
    pub(crate) fn integers(lo: i64, hi: i64, max_ticks: usize) -> Self {
        TickedAxis::new(lo as f64, hi as f64, integer_ticks_f64(lo, hi, max_ticks))
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Both coordinates finite: a point that can be drawn.
pub(crate) fn is_finite_point(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// The maximal runs of consecutive finite points: lines break where a point is missing.
pub(crate) fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|p| !is_finite_point(p))
        .filter(|run| !run.is_empty())
        .map(<[(f64, f64)]>::to_vec)
        .collect()
}

/// `lo..hi` widened by 8 % on each side and to at least `min_span`.
pub(crate) fn padded_range(lo: f64, hi: f64, min_span: f64) -> (f64, f64) {
    let pad = 0.08 * (hi - lo);
    let (mut a, mut b) = (lo - pad, hi + pad);
    if b - a < min_span {
        let c = 0.5 * (a + b);
        a = c - 0.5 * min_span;
        b = c + 0.5 * min_span;
    }
    (a, b)
}

/// A tick step from `mantissas` × 10^k giving at most `max_ticks` ticks over `span`.
fn nice_step(span: f64, max_ticks: usize, mantissas: &[f64]) -> f64 {
    let raw = span / max_ticks.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    mantissas
        .iter()
        .chain(&[10.0])
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// Whole-number ticks within `lo..=hi`, at most about `max_ticks`, on multiples of a 1-2-5
/// step; `lo` itself when no multiple falls inside.
fn integer_ticks(lo: i64, hi: i64, max_ticks: usize) -> Vec<i64> {
    let step = (nice_step((hi - lo) as f64, max_ticks, &[1.0, 2.0, 5.0]) as i64).max(1);
    let first = lo.saturating_add(step - 1).div_euclid(step) * step;
    let ticks: Vec<i64> = std::iter::successors(Some(first), |t| t.checked_add(step))
        .take_while(|t| *t <= hi)
        .collect();
    if ticks.is_empty() {
        vec![lo]
    } else {
        ticks
    }
}

/// [`integer_ticks`] as f64, for a [`TickedAxis`] of whole steps.
pub(crate) fn integer_ticks_f64(lo: i64, hi: i64, max_ticks: usize) -> Vec<f64> {
    integer_ticks(lo, hi, max_ticks)
        .into_iter()
        .map(|t| t as f64)
        .collect()
}

/// Ticks on multiples of a 1-2-2.5-5 step within `lo..=hi`, about `max_ticks` of them.
pub(crate) fn nice_ticks_f64(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    let step = nice_step(hi - lo, max_ticks, &[1.0, 2.0, 2.5, 5.0]);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// [`nice_ticks_f64`] over `lo..=hi` and the number of decimals that prints them exactly.
pub(crate) fn decimal_ticks(lo: f64, hi: f64, max_ticks: usize) -> (Vec<f64>, usize) {
    let step = nice_step(hi - lo, max_ticks, &[1.0, 2.0, 2.5, 5.0]);
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.abs()
        })
        .unwrap_or(9) as usize;
    (nice_ticks_f64(lo, hi, max_ticks), decimals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_whole_and_bounded() {
        assert_eq!(integer_ticks(1, 1, 20), vec![1]);
        assert_eq!(integer_ticks(1, 5, 20), vec![1, 2, 3, 4, 5]);
        let t = integer_ticks(1, 500, 20);
        assert!(
            t.len() <= 21 && t[0] == 50 && *t.last().unwrap() == 500,
            "{t:?}"
        );
        let f = nice_ticks_f64(-45.0, 45.0, 4);
        assert_eq!(f, vec![-25.0, 0.0, 25.0]);
    }

    #[test]
    fn lines_break_at_non_finite_points() {
        assert_eq!(
            finite_runs(&[(0.0, 0.0), (f64::NAN, 1.0), (1.0, 1.0)]).len(),
            2
        );
        let runs = finite_runs(&[
            (f64::NAN, 0.0),
            (0.0, 0.0),
            (0.1, 0.1),
            (f64::NAN, f64::NAN),
            (0.2, 0.1),
            (0.3, f64::INFINITY),
        ]);
        assert_eq!(runs, vec![vec![(0.0, 0.0), (0.1, 0.1)], vec![(0.2, 0.1)]]);
    }
}
