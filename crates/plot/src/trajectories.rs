//! Fig 10 (and Fig 14 on physics), trajectories of the robot centre in the arena around
//! the light and its goal area, on equal scales, with the falls marked.
//!
//! Each trajectory is drawn in its series look (`kit::style::series_look`): the first
//! solid, the later ones dashed with growing dashes, so that two seeds that walked the
//! same path both show (docs/decisions.md §13). Falls are red crosses drawn over every
//! line, so no path hides one.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::lines::{draw_crosses, draw_line};
use crate::kit::render::{render, Area, DrawResult};
use crate::kit::style::{
    centred_text, series_look, DESC_SIZE, FONT, FRAME, GRID, HEIGHT, LABEL_SIZE, MARGIN,
    MARGIN_RIGHT, WIDTH, X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::{finite_runs, is_finite_point, Bounds};

const LIGHT_COLOR: RGBColor = RGBColor(255, 200, 0);
const GOAL_COLOR: RGBColor = RGBColor(200, 140, 0);
/// The falls' crosses: a pure red, darker than the palette's red series.
const FALL_COLOR: RGBColor = RGBColor(200, 0, 0);

/// The arena in metres, on plain f64 axes.
type ArenaChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One robot-centre trajectory for [`trajectories`]: points in metres, in time order.
/// Non-finite points (a body that knows no pose) break the line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Where the robot fell, metres: each drawn as a red × (non-finite ones skipped).
    pub falls: Vec<(f64, f64)>,
}

/// Fig 10, trajectories of the robot centre in the arena, in metres with equal scales on
/// both axes: one polyline per trajectory with its start marked by a square and its falls
/// by red crosses (a legend entry "fall" when there is one), the light source as a point
/// and the goal area as a dashed circle of `goal_radius` around it. The trajectories
/// after the first are dashed (see the module).
pub fn trajectories(
    title: &str,
    trajectories: &[Trajectory],
    light: (f64, f64),
    goal_radius: f64,
) -> Result<String, PlotError> {
    let (bounds, any_point) = arena_bounds(trajectories, light, goal_radius)?;
    render((WIDTH, HEIGHT), |root| {
        let body = title_and_legend(root, title, &legend_items(trajectories))?;
        let (x_range, y_range) = equal_aspect(&body, &bounds);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x_range, y_range)?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;
        draw_goal_area(&mut chart, light, goal_radius)?;
        draw_paths(&mut chart, trajectories)?;
        chart.draw_series(std::iter::once(
            EmptyElement::at(light)
                + Circle::new((0, 0), 7, LIGHT_COLOR.filled())
                + Circle::new((0, 0), 7, BLACK.stroke_width(1)),
        ))?;
        if !any_point {
            let area = chart.plotting_area().strip_coord_spec();
            let (aw, ah) = area.dim_in_pixel();
            area.draw_text(
                "no data: no trajectory points",
                &centred_text(20, &FRAME),
                (aw as i32 / 2, ah as i32 / 4),
            )?;
        }
        Ok(())
    })
}

/// The box of the goal area and every finite point, and whether there was such a point;
/// an error if the light, the radius or the box cannot be drawn.
fn arena_bounds(
    trajectories: &[Trajectory],
    light: (f64, f64),
    goal_radius: f64,
) -> Result<(Bounds, bool), PlotError> {
    if !(light.0.is_finite() && light.1.is_finite()) {
        return Err(PlotError::Input {
            what: format!("light position {light:?} is not finite"),
        });
    }
    if !(goal_radius.is_finite() && goal_radius >= 0.0) {
        return Err(PlotError::Input {
            what: format!("goal radius {goal_radius} is not a finite length ≥ 0"),
        });
    }
    let mut bounds = Bounds::new();
    bounds.add(light.0 - goal_radius, light.1 - goal_radius);
    bounds.add(light.0 + goal_radius, light.1 + goal_radius);
    let mut any_point = false;
    for t in trajectories {
        for p in t
            .points
            .iter()
            .chain(&t.falls)
            .filter(|p| is_finite_point(p))
        {
            bounds.add(p.0, p.1);
            any_point = true;
        }
    }
    if !span(&bounds).is_finite() {
        return Err(PlotError::Input {
            what: "coordinates are too large to plot".to_string(),
        });
    }
    Ok((bounds, any_point))
}

/// The larger side of the box.
fn span(bounds: &Bounds) -> f64 {
    (bounds.x1 - bounds.x0).max(bounds.y1 - bounds.y0)
}

fn legend_items(trajectories: &[Trajectory]) -> Vec<LegendItem<'_>> {
    let mut items: Vec<LegendItem> = trajectories
        .iter()
        .enumerate()
        .map(|(i, t)| {
            LegendItem::new(
                &t.label,
                Swatch::Series {
                    look: series_look(i),
                    width: 2,
                },
            )
        })
        .collect();
    items.push(LegendItem::new("start", Swatch::Square(BLACK)));
    if trajectories
        .iter()
        .any(|t| t.falls.iter().any(is_finite_point))
    {
        items.push(LegendItem::new("fall", Swatch::Cross(FALL_COLOR)));
    }
    items.push(LegendItem::new("light", Swatch::Dot(LIGHT_COLOR)));
    items.push(LegendItem::new("goal area", Swatch::Dashed(GOAL_COLOR)));
    items
}

/// The x and y ranges of the padded box stretched to the plotting area's pixel ratio,
/// so a metre is as long on both axes.
fn equal_aspect(body: &Area, bounds: &Bounds) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (w, h) = body.dim_in_pixel();
    let plot_w = f64::from(
        w.saturating_sub(MARGIN + MARGIN_RIGHT + Y_LABEL_AREA)
            .max(1),
    );
    let plot_h = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1));
    let pad = (0.08 * span(bounds)).max(0.05);
    let (cx, cy) = (0.5 * (bounds.x0 + bounds.x1), 0.5 * (bounds.y0 + bounds.y1));
    let (dx, dy) = (
        bounds.x1 - bounds.x0 + 2.0 * pad,
        bounds.y1 - bounds.y0 + 2.0 * pad,
    );
    let metres_per_px = (dx / plot_w).max(dy / plot_h);
    let (hx, hy) = (0.5 * plot_w * metres_per_px, 0.5 * plot_h * metres_per_px);
    (cx - hx..cx + hx, cy - hy..cy + hy)
}

/// The goal area: a dashed circle of `goal_radius` around the light.
fn draw_goal_area(chart: &mut ArenaChart, light: (f64, f64), goal_radius: f64) -> DrawResult {
    let circle: Vec<(f64, f64)> = (0..=96)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 96.0;
            (
                light.0 + goal_radius * a.cos(),
                light.1 + goal_radius * a.sin(),
            )
        })
        .collect();
    chart.draw_series(DashedLineSeries::new(
        circle,
        7,
        5,
        GOAL_COLOR.stroke_width(2),
    ))?;
    Ok(())
}

/// Each trajectory in its series look (a lone finite point as a dot), its start boxed,
/// then every fall crossed, over all the lines.
fn draw_paths(chart: &mut ArenaChart, trajectories: &[Trajectory]) -> DrawResult {
    for (i, t) in trajectories.iter().enumerate() {
        let look = series_look(i);
        for run in finite_runs(&t.points) {
            if run.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(run[0], 2, look.color.filled())))?;
            } else {
                draw_line(chart, &run, look, 2)?;
            }
        }
        if let Some(&start) = t.points.iter().find(|p| is_finite_point(p)) {
            chart.draw_series(std::iter::once(
                EmptyElement::at(start) + Rectangle::new([(-5, -5), (5, 5)], BLACK.stroke_width(2)),
            ))?;
        }
    }
    let falls: Vec<(f64, f64)> = trajectories
        .iter()
        .flat_map(|t| t.falls.iter().copied())
        .filter(is_finite_point)
        .collect();
    draw_crosses(chart, &falls, FALL_COLOR)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kit::style::PALETTE;
    use crate::testing::{assert_svg, attr, elements, hex, points, polylines, texts};

    /// A straight path from (0, 0) to (1, 1), `n` points.
    fn diagonal(label: &str, n: u32) -> Trajectory {
        Trajectory {
            label: label.to_string(),
            points: (0..n)
                .map(|i| {
                    let t = f64::from(i) / f64::from(n - 1);
                    (t, t)
                })
                .collect(),
            falls: Vec::new(),
        }
    }

    /// The two-point strokes of `color` and `width` (a cross is two of them).
    fn strokes(svg: &str, color: RGBColor, width: u32) -> Vec<Vec<(i32, i32)>> {
        elements(svg, "polyline")
            .into_iter()
            .filter(|l| {
                attr(l, "stroke") == hex(color) && attr(l, "stroke-width") == width.to_string()
            })
            .map(points)
            .collect()
    }

    #[test]
    fn falls_are_red_crosses_with_a_legend_entry() {
        let mut fell = diagonal("trial 1", 50);
        fell.falls = vec![(0.25, 0.25), (0.75, 0.75), (f64::NAN, 0.5)];
        let svg = trajectories("falls", &[fell.clone()], (2.0, 2.0), 0.2).unwrap();
        assert_svg(&svg, &["trial 1", "fall"]);
        // Two finite falls and the legend's swatch: three crosses, two strokes each,
        // each over a white halo.
        let red = strokes(&svg, FALL_COLOR, 2);
        assert_eq!(red.len(), 2 * 3, "{red:?}");
        assert_eq!(strokes(&svg, WHITE, 4).len(), 2 * 3);
        // The two falls' crosses are centred on the path, the first nearer the start.
        let centre = |s: &Vec<(i32, i32)>| ((s[0].0 + s[1].0) / 2, (s[0].1 + s[1].1) / 2);
        // The path, not the legend's swatch of the same colour.
        let path = &polylines(&svg, PALETTE[0])
            .into_iter()
            .max_by_key(Vec::len)
            .unwrap();
        let on_path = |c: (i32, i32)| {
            path.windows(2).any(|w| {
                let (a, b) = (w[0], w[1]);
                let cross = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
                let len = (((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)) as f64)
                    .sqrt()
                    .max(1.0);
                (cross as f64 / len).abs() <= 2.0
                    && c.0 >= a.0.min(b.0) - 2
                    && c.0 <= a.0.max(b.0) + 2
            })
        };
        let data: Vec<(i32, i32)> = red.chunks(2).skip(1).map(|c| centre(&c[0])).collect();
        assert!(data.iter().all(|&c| on_path(c)), "{data:?} not on {path:?}");
        assert!(data[0].0 < data[1].0 && data[0].1 > data[1].1, "{data:?}");
        // Without falls: no cross and no "fall" in the legend.
        fell.falls.clear();
        let svg = trajectories("falls", &[fell], (2.0, 2.0), 0.2).unwrap();
        assert!(strokes(&svg, FALL_COLOR, 2).is_empty());
        assert!(!texts(&svg).iter().any(|t| t == "fall"));
    }

    #[test]
    fn a_fall_outside_the_path_widens_the_arena() {
        let mut t = diagonal("t", 10);
        let narrow = trajectories("w", &[t.clone()], (0.5, 0.5), 0.1).unwrap();
        t.falls = vec![(5.0, 5.0)];
        let wide = trajectories("w", &[t], (0.5, 0.5), 0.1).unwrap();
        let ticks = |svg: &str| {
            texts(svg)
                .iter()
                .filter_map(|t| t.parse::<f64>().ok())
                .fold(f64::MIN, f64::max)
        };
        assert!(ticks(&wide) >= 4.0 && ticks(&narrow) < 2.0);
    }

    #[test]
    fn an_identical_later_trajectory_is_dashed_so_the_earlier_shows() {
        let a = diagonal("seed 1", 40);
        let mut b = a.clone();
        b.label = "seed 2".into();
        let svg = trajectories("same", &[a, b], (2.0, 2.0), 0.2).unwrap();
        // Seed 1: one solid polyline through every point; seed 2: dashes, each a short
        // stroke, with gaps where seed 1 shows.
        let first: Vec<_> = polylines(&svg, PALETTE[0])
            .into_iter()
            .filter(|l| l.len() == 40)
            .collect();
        assert_eq!(first.len(), 1, "{first:?}");
        let dashes = polylines(&svg, PALETTE[1]);
        assert!(dashes.len() > 10, "seed 2 is not dashed: {dashes:?}");
        let span = |l: &Vec<(i32, i32)>| {
            let (a, b) = (l[0], l[l.len() - 1]);
            (((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)) as f64).sqrt()
        };
        // Every dash is 6 px (series 2's dash, give or take the rounding to whole
        // pixels), and gaps are left between them.
        assert!(dashes.iter().all(|d| span(d) <= 8.0), "{dashes:?}");
        let drawn: f64 = dashes.iter().map(span).sum();
        assert!(
            drawn < 0.8 * span(&first[0]),
            "{drawn} of {}",
            span(&first[0])
        );
    }

    #[test]
    fn ten_trajectories_get_ten_colours() {
        let runs: Vec<Trajectory> = (0..10)
            .map(|i| {
                let mut t = diagonal(&format!("seed {}", i + 1), 20);
                for p in &mut t.points {
                    p.1 += 0.1 * f64::from(i);
                }
                t
            })
            .collect();
        let svg = trajectories("ten", &runs, (2.0, 2.0), 0.2).unwrap();
        let stroked: std::collections::BTreeSet<&str> = elements(&svg, "polyline")
            .into_iter()
            .map(|l| attr(l, "stroke"))
            .collect();
        for c in PALETTE {
            assert!(stroked.contains(hex(c).as_str()), "{} not drawn", hex(c));
        }
    }

    #[test]
    fn trajectories_draw_each_label_the_light_and_the_goal() {
        let run = |label: &str, k: f64| Trajectory {
            label: label.to_string(),
            points: (0..60)
                .map(|i| {
                    let t = f64::from(i) / 59.0;
                    (1.8 * t, 0.9 * t + k * (3.0 * t).sin())
                })
                .collect(),
            falls: Vec::new(),
        };
        let svg = trajectories(
            "Trajectory at episode 90",
            &[run("run 6", 0.2), run("run 9", -0.2)],
            (2.0, 1.0),
            0.25,
        )
        .unwrap();
        assert_svg(
            &svg,
            &[
                "Trajectory at episode 90",
                "run 6",
                "run 9",
                "light",
                "goal area",
                "x [m]",
            ],
        );
    }

    #[test]
    fn trajectory_nan_points_break_the_line_without_panicking() {
        let t = Trajectory {
            label: "gappy".into(),
            points: vec![
                (f64::NAN, 0.0),
                (0.0, 0.0),
                (0.1, 0.1),
                (f64::NAN, f64::NAN),
                (0.2, 0.1),
                (0.3, f64::INFINITY),
                (0.4, 0.2),
                (0.5, 0.3),
            ],
            falls: Vec::new(),
        };
        let all_nan = Trajectory {
            label: "lost".into(),
            points: vec![(f64::NAN, f64::NAN); 3],
            falls: Vec::new(),
        };
        let svg = trajectories("nan", &[t, all_nan.clone()], (1.0, 1.0), 0.2).unwrap();
        assert_svg(&svg, &["gappy", "lost"]);
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "non-finite value leaked into the SVG"
        );
        // Runs: [(0,0),(0.1,0.1)] and [(0.4,0.2),(0.5,0.3)] are lines, (0.2,0.1) a dot:
        // one line more than the same points without the gaps, in the same frame.
        let joined = Trajectory {
            label: "gappy".into(),
            points: vec![(0.0, 0.0), (0.1, 0.1), (0.2, 0.1), (0.4, 0.2), (0.5, 0.3)],
            falls: Vec::new(),
        };
        let joined = trajectories("nan", &[joined, all_nan], (1.0, 1.0), 0.2).unwrap();
        assert_eq!(
            svg.matches("<polyline").count(),
            joined.matches("<polyline").count() + 1
        );
    }

    #[test]
    fn trajectories_reject_a_bad_light_or_goal() {
        let e = trajectories("t", &[], (f64::NAN, 0.0), 0.2).unwrap_err();
        assert!(
            matches!(&e, PlotError::Input { what } if what.contains("light")),
            "{e:?}"
        );
        let e = trajectories("t", &[], (0.0, 0.0), -1.0).unwrap_err();
        assert!(e.to_string().contains("goal radius"), "{e}");
        let far = Trajectory {
            label: "far".into(),
            points: vec![(f64::MAX, 0.0), (-f64::MAX, 0.0)],
            falls: Vec::new(),
        };
        let e = trajectories("t", &[far], (0.0, 0.0), 0.0).unwrap_err();
        assert!(e.to_string().contains("too large"), "{e}");
    }
}
