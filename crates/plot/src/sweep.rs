//! Transfer over a parameter sweep: the fraction of rule sets that transferred to physics,
//! and that reached the goal at all, at each value of a swept parameter, against the
//! paper's 7 of 10.

use plotters::prelude::*;

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Marker, Swatch};
use crate::kit::render::{no_data, render, Area, DrawResult};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, HEIGHT, LABEL_SIZE, MARGIN, MARGIN_RIGHT, REFERENCE_COLOR, WIDTH,
    X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::{decimal_ticks, padded_range, TickedAxis};

const TRANSFER_COLOR: RGBColor = RGBColor(30, 80, 200);
const REACHED_COLOR: RGBColor = RGBColor(0, 130, 50);
/// The reference rate drawn across [`transfer_sweep`], labelled "paper: 7 of 10".
const PAPER_TRANSFER: f64 = 0.7;

/// One setting of a swept parameter for [`transfer_sweep`]: of `total` rule sets,
/// `reached_goal` reached the goal on physics and `transferred` did so without a fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    pub value: f64,
    pub transferred: usize,
    pub total: usize,
    pub reached_goal: usize,
}

/// Transfer over a parameter sweep: for each value of the swept `parameter` (x axis, in
/// value order), the fraction of the rule sets that transferred, i.e. reached the goal on
/// physics without a fall (circles), and that reached the goal at all (squares), with the
/// paper's 7 of 10 as a dashed reference line. Points with a non-finite value, no rule
/// sets (`total` 0) or a count above `total` are skipped.
pub fn transfer_sweep(
    title: &str,
    parameter: &str,
    points: &[SweepPoint],
) -> Result<String, PlotError> {
    let mut valid: Vec<&SweepPoint> = points
        .iter()
        .filter(|p| {
            p.value.is_finite()
                && p.total > 0
                && p.transferred <= p.total
                && p.reached_goal <= p.total
        })
        .collect();
    valid.sort_by(|a, b| a.value.total_cmp(&b.value));
    let x_range = value_range(&valid, parameter)?;
    let fraction = |count: usize, p: &SweepPoint| count as f64 / p.total as f64;
    let transfer: Vec<(f64, f64)> = valid
        .iter()
        .map(|p| (p.value, fraction(p.transferred, p)))
        .collect();
    let reached: Vec<(f64, f64)> = valid
        .iter()
        .map(|p| (p.value, fraction(p.reached_goal, p)))
        .collect();

    render((WIDTH, HEIGHT), |root| {
        let items = [
            LegendItem::new(
                "transfer (goal, no fall)",
                Swatch::Marked {
                    color: TRANSFER_COLOR,
                    marker: Marker::Circle,
                },
            ),
            LegendItem::new(
                "reached goal",
                Swatch::Marked {
                    color: REACHED_COLOR,
                    marker: Marker::Square,
                },
            ),
            LegendItem::new("paper: 7 of 10", Swatch::Dashed(REFERENCE_COLOR)),
        ];
        let body = title_and_legend(root, title, &items)?;
        let Some(x_range) = x_range else {
            return no_data(&body, "no data: no sweep points");
        };
        draw_rates(&body, parameter, x_range, &transfer, &reached)
    })
}

/// The padded x range of the (sorted, valid) points; `None` for no points.
fn value_range(valid: &[&SweepPoint], parameter: &str) -> Result<Option<(f64, f64)>, PlotError> {
    let (Some(first), Some(last)) = (valid.first(), valid.last()) else {
        return Ok(None);
    };
    let (lo, hi) = (first.value, last.value);
    // A single value still gets an axis around it, on its own scale.
    let min_span = if hi > lo {
        0.0
    } else if lo == 0.0 {
        1.0
    } else {
        0.5 * lo.abs()
    };
    let (x0, x1) = padded_range(lo, hi, min_span);
    if !(x0.is_finite() && x1.is_finite()) {
        return Err(PlotError::Input {
            what: format!("{parameter} values are too large to plot"),
        });
    }
    Ok(Some((x0, x1)))
}

/// The axes, the reference line and both rates as lines through their markers.
fn draw_rates(
    body: &Area,
    parameter: &str,
    (x0, x1): (f64, f64),
    transfer: &[(f64, f64)],
    reached: &[(f64, f64)],
) -> DrawResult {
    let (x_ticks, x_decimals) = decimal_ticks(x0, x1, 8);
    let y_ticks: Vec<f64> = (0..=10).map(|k| f64::from(k) / 10.0).collect();
    // A little room below 0 and above 1 so markers there are not cut by the frame.
    let mut chart = ChartBuilder::on(body)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(
            TickedAxis::new(x0, x1, x_ticks),
            TickedAxis::new(-0.03, 1.05, y_ticks),
        )?;
    chart
        .configure_mesh()
        .max_light_lines(0)
        .bold_line_style(GRID)
        .x_desc(parameter)
        .y_desc("fraction of rule sets")
        .x_label_formatter(&|x| format!("{x:.x_decimals$}"))
        .y_label_formatter(&|y| format!("{y:.1}"))
        .label_style((FONT, LABEL_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()?;

    chart.draw_series(DashedLineSeries::new(
        [(x0, PAPER_TRANSFER), (x1, PAPER_TRANSFER)],
        8,
        5,
        REFERENCE_COLOR.stroke_width(2),
    ))?;
    for (series, color) in [(reached, REACHED_COLOR), (transfer, TRANSFER_COLOR)] {
        if series.len() > 1 {
            chart.draw_series(LineSeries::new(
                series.iter().copied(),
                color.stroke_width(2),
            ))?;
        }
    }
    // Squares under circles: where both rates agree the square's rim still shows.
    chart.draw_series(reached.iter().map(|&p| {
        EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], REACHED_COLOR.filled())
    }))?;
    chart.draw_series(
        transfer
            .iter()
            .map(|&p| Circle::new(p, 4, TRANSFER_COLOR.filled())),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, attr, circles, elements, hex, polylines, sweep_point, texts};

    #[test]
    fn transfer_sweep_plots_both_rates_in_value_order_with_the_paper_line() {
        // Given out of order; sorted by value the transfer rate rises.
        let points = [
            sweep_point(0.9, 7, 8),
            sweep_point(0.3, 2, 3),
            sweep_point(1.2, 9, 10),
            sweep_point(0.6, 5, 5),
        ];
        let svg = transfer_sweep("Transfer over friction", "friction μ", &points).unwrap();
        assert_svg(
            &svg,
            &[
                "Transfer over friction",
                "transfer (goal, no fall)",
                "reached goal",
                "paper: 7 of 10",
                "friction μ",
                "fraction of rule sets",
                "0.0",
                "1.0",
                "1.2",
            ],
        );
        // One circle per point after the legend's, left to right and rising.
        let marks = circles(&svg, TRANSFER_COLOR, 4);
        assert_eq!(marks.len(), points.len() + 1, "transfer markers");
        let data = &marks[1..];
        assert!(
            data.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 > w[1].1),
            "not in value order: {data:?}"
        );
        // The line through them has the same points, in the same order.
        let line = polylines(&svg, TRANSFER_COLOR)
            .into_iter()
            .max_by_key(Vec::len)
            .unwrap();
        assert_eq!(line, data);
        // The point at 7 of 10 sits on the reference line, which spans the plot.
        let at_07 = data[2].1;
        let reference = polylines(&svg, REFERENCE_COLOR);
        let on_line: Vec<_> = reference
            .iter()
            .filter(|l| l.iter().all(|q| q.1 == at_07))
            .collect();
        assert!(on_line.len() > 10, "no dashed line at 0.7: {reference:?}");
        let xs = on_line.iter().flat_map(|l| l.iter().map(|q| q.0));
        let (min_x, max_x) = xs.fold((i32::MAX, i32::MIN), |(a, b), x| (a.min(x), b.max(x)));
        assert!(min_x < data[0].0 && max_x > data[3].0);
        // The reached-goal squares: 8 of 10 at 0.9 is above 7 of 10.
        let squares = elements(&svg, "rect")
            .into_iter()
            .filter(|r| attr(r, "fill") == hex(REACHED_COLOR))
            .count();
        assert_eq!(squares, points.len() + 1, "reached-goal markers");
    }

    #[test]
    fn transfer_sweep_skips_bad_points_and_a_single_point_gets_an_axis() {
        let bad = [
            sweep_point(f64::NAN, 3, 4),
            sweep_point(f64::INFINITY, 3, 4),
            sweep_point(f64::NEG_INFINITY, 3, 4),
            sweep_point(0.5, 11, 11),
            sweep_point(0.5, 1, 12),
            SweepPoint {
                value: 0.5,
                transferred: 0,
                total: 0,
                reached_goal: 0,
            },
        ];
        let a = transfer_sweep("empty sweep", "mass", &[]).unwrap();
        let b = transfer_sweep("bad sweep", "mass", &bad).unwrap();
        for (svg, title) in [(a, "empty sweep"), (b, "bad sweep")] {
            assert_svg(&svg, &[title, "transfer (goal, no fall)", "paper: 7 of 10"]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{title}: no 'no data' note"
            );
        }

        let mut one = bad.to_vec();
        one.push(sweep_point(0.8, 7, 9));
        let svg = transfer_sweep("one", "stiffness", &one).unwrap();
        assert_svg(&svg, &["one", "stiffness"]);
        assert!(
            texts(&svg).iter().any(|t| t.parse::<f64>() == Ok(0.8)),
            "no tick at the single value"
        );
        assert!(!texts(&svg).iter().any(|t| t.starts_with("no data")));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        assert_eq!(circles(&svg, TRANSFER_COLOR, 4).len(), 2);
        let svg = transfer_sweep("zero", "offset", &[sweep_point(0.0, 0, 0)]).unwrap();
        assert_svg(&svg, &["zero", "offset"]);
        assert_eq!(circles(&svg, TRANSFER_COLOR, 4).len(), 2);
    }

    #[test]
    fn transfer_sweep_rejects_values_too_large_to_plot() {
        let huge = [sweep_point(-f64::MAX, 1, 2), sweep_point(f64::MAX, 1, 2)];
        let e = transfer_sweep("huge", "mass", &huge).unwrap_err();
        assert!(
            matches!(&e, PlotError::Input { what } if what.contains("mass")),
            "{e:?}"
        );
    }
}
