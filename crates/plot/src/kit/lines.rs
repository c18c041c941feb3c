//! Drawing one series' line in its look (`style::series_look`): solid, or dashed so that
//! a line it lies on shows through, and the cross that marks a point on it (a fall).

use plotters::coord::ranged1d::Ranged;
use plotters::prelude::*;

use crate::kit::render::DrawResult;
use crate::kit::style::SeriesLook;

/// Draws the polyline through `points` (chart coordinates) `width` px wide in `look`.
pub(crate) fn draw_line<X, Y>(
    chart: &mut ChartContext<SVGBackend, Cartesian2d<X, Y>>,
    points: &[(f64, f64)],
    look: SeriesLook,
    width: u32,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let style = look.color.stroke_width(width);
    let pts = points.iter().copied();
    match look.dash {
        None => {
            chart.draw_series(LineSeries::new(pts, style))?;
        }
        Some((on, off)) => {
            chart.draw_series(DashedLineSeries::new(pts, on, off, style))?;
        }
    }
    Ok(())
}

/// Half the size of a cross of [`draw_crosses`], px.
pub(crate) const CROSS_HALF: i32 = 5;

/// An × of `color` centred on each of `points`, over a white halo so that it stands out
/// on a line of any colour, its own included.
pub(crate) fn draw_crosses<X, Y>(
    chart: &mut ChartContext<SVGBackend, Cartesian2d<X, Y>>,
    points: &[(f64, f64)],
    color: RGBColor,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let h = CROSS_HALF;
    for (pen, width) in [(WHITE, 4), (color, 2)] {
        chart.draw_series(points.iter().map(|&at| {
            EmptyElement::at(at)
                + PathElement::new(vec![(-h, -h), (h, h)], pen.stroke_width(width))
                + PathElement::new(vec![(-h, h), (h, -h)], pen.stroke_width(width))
        }))?;
    }
    Ok(())
}
