//! Grouped bars of rates: a cluster of bars per group (e.g. an arm of the reality-gap
//! comparison), one bar per series, each series in its own colour.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, render, Area, DrawResult};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, HEIGHT, LABEL_SIZE, MARGIN, MARGIN_RIGHT, MAX_WIDTH, PALETTE, WIDTH,
    X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::{decimal_ticks, TickedAxis, TickedChart};

/// One cluster of [`grouped_bars`]: a bar per (series name, value).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmBar {
    pub label: String,
    pub values: Vec<(String, f64)>,
}

/// A grouped bar chart of rates: one cluster per group on the x axis, labelled with the
/// group's label, and in it one bar per (series, value) with the value written above it.
/// A series has the same colour and place in every cluster (in order of first appearance)
/// and is named in the legend. The y axis, labelled `y_desc`, runs from 0 to 1 or to the
/// largest value if that is more. Non-finite values are skipped, and so is a series named
/// again within a group. The width grows with the number of bars, up to 2400 px.
pub fn grouped_bars(title: &str, y_desc: &str, groups: &[ArmBar]) -> Result<String, PlotError> {
    let bars = Bars::of(groups);
    // Headroom for the values written above (or, below 0, under) the bars.
    let (y0, y1) = (
        if bars.lo < 0.0 { 1.1 * bars.lo } else { 0.0 },
        1.1 * bars.hi,
    );
    if !(y0.is_finite() && y1.is_finite()) {
        return Err(PlotError::Input {
            what: "bar values are too large to plot".to_string(),
        });
    }
    let width = groups
        .len()
        .saturating_mul(bars.n_series().saturating_mul(45).saturating_add(40))
        .saturating_add(150)
        .clamp(WIDTH as usize, MAX_WIDTH as usize) as u32;
    let colors: Vec<RGBColor> = (0..bars.series.len())
        .map(|s| PALETTE[s % PALETTE.len()])
        .collect();

    render((width, HEIGHT), |root| {
        let items: Vec<LegendItem> = bars
            .series
            .iter()
            .zip(&colors)
            .map(|(name, &color)| LegendItem::new(name, Swatch::Block(color)))
            .collect();
        let body = title_and_legend(root, title, &items)?;
        if bars.bars.is_empty() {
            return no_data(&body, "no data: no finite bar values");
        }
        let mut chart = bar_chart(&body, groups, y_desc, &bars, (y0, y1))?;
        bars.draw(&mut chart, groups.len(), &colors)
    })
}

/// The series of the groups and the bars to draw of them.
struct Bars<'a> {
    /// Series names in order of first appearance.
    series: Vec<&'a str>,
    /// (group index, series index, value) of each bar to draw.
    bars: Vec<(usize, usize, f64)>,
    /// The value range with 0 and 1 in it.
    lo: f64,
    hi: f64,
}

impl<'a> Bars<'a> {
    fn of(groups: &'a [ArmBar]) -> Self {
        let mut series: Vec<&str> = Vec::new();
        for (name, _) in groups.iter().flat_map(|g| &g.values) {
            if !series.contains(&name.as_str()) {
                series.push(name);
            }
        }
        let mut bars: Vec<(usize, usize, f64)> = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            let mut seen: Vec<usize> = Vec::new();
            for (name, value) in &group.values {
                let s = series
                    .iter()
                    .position(|n| n == name)
                    .expect("every name is a series");
                if value.is_finite() && !seen.contains(&s) {
                    seen.push(s);
                    bars.push((g, s, *value));
                }
            }
        }
        let (lo, hi) = bars
            .iter()
            .fold((0.0f64, 1.0f64), |(lo, hi), b| (lo.min(b.2), hi.max(b.2)));
        Bars {
            series,
            bars,
            lo,
            hi,
        }
    }

    /// Slots per cluster: one per series, at least one.
    fn n_series(&self) -> usize {
        self.series.len().max(1)
    }

    /// The bars with their values written on them, and the 0 line if a value is below it.
    fn draw(&self, chart: &mut TickedChart, n_groups: usize, colors: &[RGBColor]) -> DrawResult {
        // A cluster fills the middle 80 % of its group's unit; each series has a slot in it.
        let slot = 0.8 / self.n_series() as f64;
        let left = |g: usize, s: usize| g as f64 + 0.1 + slot * s as f64;
        chart.draw_series(self.bars.iter().map(|&(g, s, v)| {
            let x = left(g, s);
            Rectangle::new(
                [(x + 0.08 * slot, 0.0), (x + 0.92 * slot, v)],
                colors[s].filled(),
            )
        }))?;
        let value_style = TextStyle::from((FONT, LABEL_SIZE - 2).into_font());
        chart.draw_series(self.bars.iter().map(|&(g, s, v)| {
            let (dy, vpos) = if v < 0.0 {
                (3, VPos::Top)
            } else {
                (-3, VPos::Bottom)
            };
            EmptyElement::at((left(g, s) + 0.5 * slot, v))
                + Text::new(
                    format!("{v:.2}"),
                    (0, dy),
                    value_style.pos(Pos::new(HPos::Center, vpos)),
                )
        }))?;
        if self.lo < 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (n_groups as f64, 0.0)],
                BLACK.stroke_width(1),
            )))?;
        }
        Ok(())
    }
}

/// The axes: a unit of x per group labelled with the group's label, the rates on y.
fn bar_chart<'a, 'b>(
    body: &'a Area<'b>,
    groups: &[ArmBar],
    y_desc: &str,
    bars: &Bars,
    (y0, y1): (f64, f64),
) -> Result<TickedChart<'a, 'b>, Box<dyn std::error::Error>> {
    let n_groups = groups.len();
    let x_ticks: Vec<f64> = (0..n_groups).map(|g| g as f64 + 0.5).collect();
    let (y_ticks, y_decimals) = decimal_ticks(bars.lo.min(0.0), bars.hi, 10);
    let mut chart = ChartBuilder::on(body)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(
            TickedAxis::new(0.0, n_groups as f64, x_ticks),
            TickedAxis::new(y0, y1, y_ticks),
        )?;
    let group_label = |x: &f64| -> String {
        let g = (x.floor().max(0.0) as usize).min(n_groups - 1);
        groups[g].label.clone()
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .max_light_lines(0)
        .bold_line_style(GRID)
        .y_desc(y_desc)
        .x_label_formatter(&group_label)
        .y_label_formatter(&|y| format!("{y:.y_decimals$}"))
        .label_style((FONT, LABEL_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()?;
    Ok(chart)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{arms, assert_svg, attr, elements, hex};

    /// The filled rectangles of `color` as (x, y, width, height) in pixels.
    fn bars(svg: &str, color: RGBColor) -> Vec<(i32, i32, i32, i32)> {
        elements(svg, "rect")
            .into_iter()
            .filter(|r| attr(r, "fill") == hex(color))
            .map(|r| {
                let n = |k: &str| attr(r, k).parse::<i32>().unwrap();
                (n("x"), n("y"), n("width"), n("height"))
            })
            .collect()
    }

    #[test]
    fn grouped_bars_draw_a_labelled_bar_per_value_in_series_colours() {
        let svg = grouped_bars("Transfer by arm", "transfer rate", &arms(1.0)).unwrap();
        assert_svg(
            &svg,
            &[
                "Transfer by arm",
                "nominal robot",
                "perturbed family",
                "paper",
                "calibrated",
                "calibrated + noise",
                "transfer rate",
                "0.70",
                "0.50",
                "0.10",
                "0.05",
                "1.00",
                "0.0",
                "1.0",
            ],
        );
        assert!(!svg.contains("NaN"));
        // The first bar of each colour is its legend box; the NaN bar is not drawn.
        let nominal = bars(&svg, PALETTE[0]);
        let perturbed = bars(&svg, PALETTE[1]);
        assert_eq!((nominal.len(), perturbed.len()), (4, 3));
        let (nominal, perturbed) = (&nominal[1..], &perturbed[1..]);
        // Left to right by group, each nominal bar left of its group's perturbed one.
        assert!(nominal.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(nominal[0].0 < perturbed[0].0 && perturbed[0].0 < nominal[1].0);
        assert!(nominal[1].0 < perturbed[1].0 && perturbed[1].0 < nominal[2].0);
        // All bars equally wide and standing on one baseline, heights in value order.
        let bottom = |b: &(i32, i32, i32, i32)| b.1 + b.3;
        assert!(nominal
            .iter()
            .chain(perturbed)
            .all(|b| (b.2 - nominal[0].2).abs() <= 1));
        assert!(nominal
            .iter()
            .chain(perturbed)
            .all(|b| (bottom(b) - bottom(&nominal[0])).abs() <= 1));
        let h = |b: &(i32, i32, i32, i32)| b.3;
        assert!(h(&nominal[2]) > h(&nominal[0]) && h(&nominal[0]) > h(&perturbed[0]));
        assert!(h(&perturbed[0]) > h(&nominal[1]) && h(&nominal[1]) > h(&perturbed[1]));

        // A rate above 1 stretches the axis to it.
        let svg = grouped_bars("over", "rate", &arms(1.6)).unwrap();
        assert_svg(&svg, &["1.60", "1.6"]);
    }

    #[test]
    fn grouped_bars_without_finite_values_say_no_data() {
        let a = grouped_bars("no arms", "rate", &[]).unwrap();
        let nan = [ArmBar {
            label: "paper".into(),
            values: vec![
                ("nominal robot".into(), f64::NAN),
                ("perturbed family".into(), f64::INFINITY),
            ],
        }];
        let b = grouped_bars("nan arms", "rate", &nan).unwrap();
        for (svg, title) in [(&a, "no arms"), (&b, "nan arms")] {
            assert_svg(svg, &[title, "no data: no finite bar values"]);
            assert!(!svg.contains("NaN") && !svg.contains("inf"));
        }
        assert_svg(&b, &["nominal robot", "perturbed family"]);
        let huge = [ArmBar {
            label: "huge".into(),
            values: vec![("x".into(), f64::MAX)],
        }];
        let e = grouped_bars("huge", "rate", &huge).unwrap_err();
        assert!(
            matches!(&e, PlotError::Input { what } if what.contains("too large")),
            "{e:?}"
        );
    }
}
