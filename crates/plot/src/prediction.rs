//! Calibration of the boat model: its predicted against the measured motion, a scatter
//! panel per quantity with the line of a perfect prediction and the RMS error.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, render, Area, DrawResult};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, HEIGHT, LABEL_SIZE, LEGEND_ROW_H, LEGEND_TEXT_SIZE, MARGIN,
    MARGIN_RIGHT, MAX_WIDTH, REFERENCE_COLOR, WIDTH, X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::{decimal_ticks, is_finite_point, padded_range, TickedAxis};

const PREDICTION_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Width of one panel of [`prediction_scatter`]; the plot is at least the default width.
const PREDICTION_PANEL_W: u32 = 600;
const PANEL_TITLE_SIZE: u32 = 19;

/// One panel of [`prediction_scatter`]: `points` are (predicted by the boat model,
/// measured), both in `unit`, e.g. one per leg transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictionPanel<'a> {
    pub title: &'a str,
    pub unit: &'a str,
    pub points: &'a [(f64, f64)],
}

/// Calibration of the boat model: one panel per quantity, side by side, each a scatter of
/// the measured value (y) against the boat's prediction (x) with the y = x line of a
/// perfect prediction dashed across it, and above the axes the RMS error of the
/// prediction and the number of points. Both axes of a panel share one range, from the
/// panel's own points and 0. Each panel is 600 px wide (the plot 800 to 2400 px). Non-finite
/// points are skipped.
pub fn prediction_scatter(title: &str, panels: &[PredictionPanel]) -> Result<String, PlotError> {
    let prepared = panels
        .iter()
        .map(Prepared::new)
        .collect::<Result<Vec<_>, _>>()?;
    let width = (PREDICTION_PANEL_W as usize)
        .saturating_mul(panels.len())
        .clamp(WIDTH as usize, MAX_WIDTH as usize) as u32;

    render((width, HEIGHT), |root| {
        let items = [
            LegendItem::new("leg transition", Swatch::Speck(PREDICTION_COLOR)),
            LegendItem::new(
                "y = x (perfect prediction)",
                Swatch::Dashed(REFERENCE_COLOR),
            ),
        ];
        let body = title_and_legend(root, title, &items)?;
        if prepared.is_empty() {
            return no_data(&body, "no data: no panels");
        }
        let areas = body.split_evenly((1, prepared.len()));
        for (p, area) in prepared.iter().zip(areas.iter()) {
            p.draw(area)?;
        }
        Ok(())
    })
}

/// A panel's finite points with the range and statistics drawn for them.
struct Prepared<'a> {
    panel: &'a PredictionPanel<'a>,
    finite: Vec<(f64, f64)>,
    range: (f64, f64),
    stats: String,
}

impl<'a> Prepared<'a> {
    fn new(panel: &'a PredictionPanel<'a>) -> Result<Self, PlotError> {
        let finite: Vec<(f64, f64)> = panel
            .points
            .iter()
            .copied()
            .filter(is_finite_point)
            .collect();
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for &(x, y) in &finite {
            lo = lo.min(x).min(y);
            hi = hi.max(x).max(y);
        }
        let range = padded_range(lo, hi, if hi > lo { 0.0 } else { 1.0 });
        let rms = rms_error(&finite);
        if !(range.0.is_finite() && range.1.is_finite() && rms.is_finite()) {
            return Err(PlotError::Input {
                what: format!("{:?} values are too large to plot", panel.title),
            });
        }
        let unit = if panel.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", panel.unit)
        };
        let stats = format!("RMS error {rms:.2}{unit}, n = {}", finite.len());
        Ok(Prepared {
            panel,
            finite,
            range,
            stats,
        })
    }

    /// The titled panel: statistics row, square axes, points and the y = x line.
    fn draw(&self, area: &Area) -> DrawResult {
        let titled = area.titled(self.panel.title, (FONT, PANEL_TITLE_SIZE))?;
        if self.finite.is_empty() {
            return no_data(&titled, "no data: no finite points");
        }
        let (stats_row, plot) = titled.split_vertically(LEGEND_ROW_H);
        let (x0, x1) = self.range;
        let (ticks, decimals) = decimal_ticks(x0, x1, 6);
        let mut chart = ChartBuilder::on(&plot)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickedAxis::new(x0, x1, ticks.clone()),
                TickedAxis::new(x0, x1, ticks),
            )?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc(with_unit("boat prediction", self.panel.unit))
            .y_desc(with_unit("measured", self.panel.unit))
            .x_label_formatter(&|x| format!("{x:.decimals$}"))
            .y_label_formatter(&|y| format!("{y:.decimals$}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;
        // The statistics sit in the top right corner, above the axes, hiding no data.
        let (range_x, _) = chart.plotting_area().get_pixel_range();
        let (px0, _) = stats_row.get_base_pixel();
        stats_row.draw_text(
            &self.stats,
            &TextStyle::from((FONT, LEGEND_TEXT_SIZE).into_font())
                .pos(Pos::new(HPos::Right, VPos::Center)),
            (range_x.end - px0, LEGEND_ROW_H / 2),
        )?;
        // Translucent, so dense clusters read darker; the reference line goes on top.
        chart.draw_series(
            self.finite
                .iter()
                .map(|&q| Circle::new(q, 2, PREDICTION_COLOR.mix(0.5).filled())),
        )?;
        chart.draw_series(DashedLineSeries::new(
            [(x0, x0), (x1, x1)],
            8,
            5,
            REFERENCE_COLOR.stroke_width(2),
        ))?;
        Ok(())
    }
}

/// The root mean square of measured − predicted over `points` (0 for none), scaled by the
/// largest error first so large errors do not overflow; infinite if an error is.
fn rms_error(points: &[(f64, f64)]) -> f64 {
    let scale = points
        .iter()
        .map(|&(predicted, measured)| (measured - predicted).abs())
        .fold(0.0, f64::max);
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let mean_sq = points
        .iter()
        .map(|&(predicted, measured)| ((measured - predicted) / scale).powi(2))
        .sum::<f64>()
        / points.len() as f64;
    scale * mean_sq.sqrt()
}

/// `desc [unit]`, or `desc` alone without a unit.
fn with_unit(desc: &str, unit: &str) -> String {
    if unit.is_empty() {
        desc.to_string()
    } else {
        format!("{desc} [{unit}]")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, calibration_panels, circles, polylines, svg_width, texts};

    #[test]
    fn prediction_scatter_draws_each_panel_with_its_rms_error() {
        // Errors 1 and 0: RMS √½ = 0.71. Errors −3, 0 and 1 of the finite three: √(10/3).
        let forward = [(1.0, 2.0), (2.0, 2.0)];
        let rotation = [
            (10.0, 7.0),
            (-5.0, -5.0),
            (0.0, 1.0),
            (f64::NAN, 3.0),
            (2.0, f64::INFINITY),
        ];
        let panels = calibration_panels(&forward, &rotation);
        let svg = prediction_scatter("Boat calibration", &panels).unwrap();
        assert_svg(
            &svg,
            &[
                "Boat calibration",
                "leg transition",
                "y = x (perfect prediction)",
                "forward displacement",
                "rotation",
                "boat prediction [cm]",
                "measured [cm]",
                "boat prediction [deg]",
                "measured [deg]",
                "RMS error 0.71 cm, n = 2",
                "RMS error 1.83 deg, n = 3",
                "0",
            ],
        );
        assert_eq!(svg_width(&svg), 2 * PREDICTION_PANEL_W);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // One translucent speck per finite point (the legend's is larger).
        assert_eq!(circles(&svg, PREDICTION_COLOR, 2).len(), 5);
        // Every dash of the reference line lies on one rising diagonal per panel.
        let dashes = polylines(&svg, REFERENCE_COLOR);
        let diagonal: Vec<_> = dashes
            .iter()
            .filter(|l| l.len() == 2 && l[1].0 > l[0].0 && l[1].1 < l[0].1)
            .collect();
        assert!(diagonal.len() > 20, "no y = x line: {dashes:?}");
        // Signed pixel distance of a dot below the y = x line of its panel (the half of
        // the plot it is in): (1, 2) is above the forward line, (-5, -5) on the rotation one.
        let half = svg_width(&svg) as i32 / 2;
        let below_line = |(x, y): (i32, i32)| -> f64 {
            let ends: Vec<(i32, i32)> = diagonal
                .iter()
                .flat_map(|l| l.iter().copied())
                .filter(|q| (q.0 < half) == (x < half))
                .collect();
            let a = *ends.iter().min().unwrap();
            let b = *ends.iter().max().unwrap();
            let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
            (dx * f64::from(y - a.1) - dy * f64::from(x - a.0)) / dx.hypot(dy)
        };
        let dots = circles(&svg, PREDICTION_COLOR, 2);
        assert!(dots[0].1 == dots[1].1 && dots[0].0 < dots[1].0, "{dots:?}");
        assert!(below_line(dots[0]) < -10.0 && below_line(dots[1]).abs() <= 1.5);
        assert!(dots[3].0 > half && below_line(dots[3]).abs() <= 1.5);
        assert_eq!(rms_error(&[(1.0, 2.0), (2.0, 2.0)]), 0.5f64.sqrt());
        assert_eq!(rms_error(&[]), 0.0);
        assert_eq!(rms_error(&[(f64::MAX, -f64::MAX)]), f64::INFINITY);
    }

    #[test]
    fn prediction_scatter_without_finite_points_says_no_data() {
        let svg = prediction_scatter("no panels", &[]).unwrap();
        assert_svg(&svg, &["no panels", "no data: no panels"]);
        assert_eq!(svg_width(&svg), WIDTH);

        // One empty and one all-NaN panel next to a single point at the origin.
        let nan = [(f64::NAN, 1.0), (0.0, f64::NEG_INFINITY)];
        let mut panels = calibration_panels(&[], &nan).to_vec();
        panels.push(PredictionPanel {
            title: "origin",
            unit: "",
            points: &[(0.0, 0.0)],
        });
        let svg = prediction_scatter("sparse", &panels).unwrap();
        assert_svg(
            &svg,
            &[
                "sparse",
                "forward displacement",
                "rotation",
                "origin",
                "RMS error 0.00, n = 1",
                "boat prediction",
                "measured",
            ],
        );
        let notes = texts(&svg)
            .iter()
            .filter(|t| *t == "no data: no finite points")
            .count();
        assert_eq!(notes, 2);
        assert_eq!(circles(&svg, PREDICTION_COLOR, 2).len(), 1);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));

        let huge = [(f64::MAX, -f64::MAX)];
        let e = prediction_scatter("huge", &calibration_panels(&huge, &[])).unwrap_err();
        assert!(
            matches!(&e, PlotError::Input { what } if what.contains("forward")),
            "{e:?}"
        );
    }
}
