//! Stability margins of the boat model against physics: a scatter of one dot per command,
//! with the quadrants of agreement and disagreement on stability.

use plotters::prelude::*;

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, render};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, HEIGHT, LABEL_SIZE, MARGIN, MARGIN_RIGHT, WIDTH, X_LABEL_AREA,
    Y_LABEL_AREA,
};
use crate::kit::ticks::{decimal_ticks, is_finite_point, padded_range, Bounds, TickedAxis};

const AGREE_COLOR: RGBColor = RGBColor(31, 119, 180);
const DISAGREE_COLOR: RGBColor = RGBColor(214, 39, 40);

/// Stability margins of the boat model against physics, one small dot per command at
/// (boat geometric margin, physics margin) in mm, with the axes drawn through 0 so the
/// quadrants show agreement (top right both stable, bottom left both unstable) and
/// disagreement (the other two). A margin > 0 counts as stable; dots are coloured by
/// agreement and the legend gives both counts. Non-finite points are skipped.
pub fn margin_scatter(title: &str, points: &[(f64, f64)]) -> Result<String, PlotError> {
    let finite: Vec<(f64, f64)> = points.iter().copied().filter(is_finite_point).collect();
    let (agree, disagree): (Vec<_>, Vec<_>) = finite
        .iter()
        .copied()
        .partition(|&(boat, physics)| (boat > 0.0) == (physics > 0.0));
    let mut bounds = Bounds::new();
    bounds.add(0.0, 0.0);
    for &(x, y) in &finite {
        bounds.add(x, y);
    }
    let (x0, x1) = padded_range(bounds.x0, bounds.x1, 2.0);
    let (y0, y1) = padded_range(bounds.y0, bounds.y1, 2.0);
    if ![x0, x1, y0, y1].iter().all(|v| v.is_finite()) {
        return Err(PlotError::Input {
            what: "margins are too large to plot".to_string(),
        });
    }
    let agree_label = format!("agree on stability ({})", agree.len());
    let disagree_label = format!("disagree ({})", disagree.len());

    render((WIDTH, HEIGHT), |root| {
        let items = [
            LegendItem::new(&agree_label, Swatch::Speck(AGREE_COLOR)),
            LegendItem::new(&disagree_label, Swatch::Speck(DISAGREE_COLOR)),
        ];
        let body = title_and_legend(root, title, &items)?;
        if finite.is_empty() {
            return no_data(&body, "no data: no finite margins");
        }
        let (x_ticks, x_decimals) = decimal_ticks(x0, x1, 10);
        let (y_ticks, y_decimals) = decimal_ticks(y0, y1, 8);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickedAxis::new(x0, x1, x_ticks),
                TickedAxis::new(y0, y1, y_ticks),
            )?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc("boat geometric margin [mm]")
            .y_desc("physics margin [mm]")
            .x_label_formatter(&|x| format!("{x:.x_decimals$}"))
            .y_label_formatter(&|y| format!("{y:.y_decimals$}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;

        // Translucent, so dense clusters read darker; disagreements on top.
        chart.draw_series(
            agree
                .iter()
                .map(|&p| Circle::new(p, 2, AGREE_COLOR.mix(0.5).filled())),
        )?;
        chart.draw_series(
            disagree
                .iter()
                .map(|&p| Circle::new(p, 2, DISAGREE_COLOR.mix(0.7).filled())),
        )?;
        // The quadrant boundaries go over the dots so they stay visible in a dense cloud.
        chart.draw_series([
            PathElement::new(vec![(x0, 0.0), (x1, 0.0)], BLACK.stroke_width(1)),
            PathElement::new(vec![(0.0, y0), (0.0, y1)], BLACK.stroke_width(1)),
        ])?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, circles, polylines, texts};

    #[test]
    fn margin_scatter_draws_every_finite_point_coloured_by_agreement() {
        let mut points: Vec<(f64, f64)> = (0..3000)
            .map(|i| {
                let boat = f64::from((i * 37) % 200) * 0.4 - 30.0;
                let physics = 0.8 * boat + f64::from((i * 13) % 40) * 0.5 - 10.0;
                (boat, physics)
            })
            .collect();
        points.push((f64::NAN, 1.0));
        points.push((1.0, f64::INFINITY));
        let finite: Vec<_> = points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let agree = finite.iter().filter(|p| (p.0 > 0.0) == (p.1 > 0.0)).count();
        let disagree = finite.len() - agree;
        assert!(agree > 0 && disagree > 0);
        let svg = margin_scatter("Boat vs physics margins", &points).unwrap();
        assert_svg(
            &svg,
            &[
                "Boat vs physics margins",
                "boat geometric margin [mm]",
                "physics margin [mm]",
                &format!("agree on stability ({agree})"),
                &format!("disagree ({disagree})"),
                "0",
            ],
        );
        // One small dot per finite point, plus the two legend dots.
        assert_eq!(svg.matches("<circle").count(), finite.len() + 2);
        assert_eq!(
            circles(&svg, AGREE_COLOR, 2).len() + circles(&svg, DISAGREE_COLOR, 2).len(),
            finite.len()
        );
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn margin_scatter_draws_the_axes_through_zero() {
        // All three agree (0 counts as unstable); the last is drawn at the origin.
        let svg = margin_scatter("axes", &[(12.0, 8.0), (-5.0, -20.0), (0.0, 0.0)]).unwrap();
        assert_svg(&svg, &["agree on stability (3)", "disagree (0)"]);
        let dots = circles(&svg, AGREE_COLOR, 2);
        assert_eq!(dots.len(), 3);
        let (ox, oy) = dots[2];
        let lines = polylines(&svg, BLACK);
        let horizontal = lines
            .iter()
            .any(|l| l.len() == 2 && l[0].1 == oy && l[1].1 == oy && l[0].0 < ox && ox < l[1].0);
        let vertical = lines
            .iter()
            .any(|l| l.len() == 2 && l[0].0 == ox && l[1].0 == ox && l[0].1 != l[1].1);
        assert!(
            horizontal && vertical,
            "no axes through {ox},{oy}: {lines:?}"
        );
        // A quadrant in each direction: the other two dots are up right and down left.
        assert!(dots[0].0 > ox && dots[0].1 < oy && dots[1].0 < ox && dots[1].1 > oy);
    }

    #[test]
    fn margin_scatter_without_finite_points_says_no_data() {
        let a = margin_scatter("no margins", &[]).unwrap();
        let b = margin_scatter(
            "nan margins",
            &[
                (f64::NAN, 0.0),
                (0.0, f64::NEG_INFINITY),
                (f64::INFINITY, 1.0),
            ],
        )
        .unwrap();
        for (svg, title) in [(a, "no margins"), (b, "nan margins")] {
            assert_svg(&svg, &[title, "agree on stability (0)"]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{title}: no 'no data' note"
            );
        }
        let e = margin_scatter("huge", &[(f64::MAX, -f64::MAX)]).unwrap_err();
        assert!(
            matches!(&e, PlotError::Input { what } if what.contains("too large")),
            "{e:?}"
        );
    }
}
