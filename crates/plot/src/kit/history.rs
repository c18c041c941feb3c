//! The chart Figs 11 and 12 share: integer counts per episode as a dotted, a thin and a
//! thick line, with optional down arrows marking the episodes that reached the goal.

use plotters::prelude::*;

use gaitlab_core::history::EpisodeRecord;

use crate::kit::legend::{down_arrow, title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, Area, DrawResult};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, LABEL_SIZE, MARGIN, MARGIN_RIGHT, X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::TickedAxis;

/// Line colours by line kind, the same in Figs 11 and 12: dotted, thin, thick.
const DOTTED_COLOR: RGBColor = RGBColor(200, 30, 30);
const THIN_COLOR: RGBColor = RGBColor(30, 80, 200);
const THICK_COLOR: RGBColor = RGBColor(0, 0, 0);
const GOAL_MARK: RGBColor = RGBColor(0, 130, 50);

#[derive(Clone, Copy)]
pub(crate) enum LineKind {
    Dotted,
    Thin,
    Thick,
}

impl LineKind {
    fn color(self) -> RGBColor {
        match self {
            LineKind::Dotted => DOTTED_COLOR,
            LineKind::Thin => THIN_COLOR,
            LineKind::Thick => THICK_COLOR,
        }
    }

    fn swatch(self) -> Swatch {
        match self {
            LineKind::Dotted => Swatch::Dots(self.color()),
            LineKind::Thin => Swatch::Line {
                color: self.color(),
                width: 1,
            },
            LineKind::Thick => Swatch::Line {
                color: self.color(),
                width: 3,
            },
        }
    }
}

/// One line of [`history_chart`]: (episode, count) points in episode order.
pub(crate) struct HistoryLine {
    pub(crate) label: &'static str,
    pub(crate) kind: LineKind,
    pub(crate) points: Vec<(i64, i64)>,
}

/// Draws the lines against the episode, and a down arrow above each of `goals`.
pub(crate) fn history_chart(
    root: &Area,
    title: &str,
    y_desc: &str,
    lines: &[HistoryLine],
    goals: &[(i64, i64)],
) -> DrawResult {
    let mut items: Vec<LegendItem> = lines
        .iter()
        .map(|l| LegendItem::new(l.label, l.kind.swatch()))
        .collect();
    if !goals.is_empty() {
        items.push(LegendItem::new("goal reached", Swatch::Arrow(GOAL_MARK)));
    }
    let body = title_and_legend(root, title, &items)?;
    let all = || lines.iter().flat_map(|l| l.points.iter());
    let (Some(x_min), Some(x_max)) = (all().map(|p| p.0).min(), all().map(|p| p.0).max()) else {
        return no_data(&body, "no data: no episodes");
    };
    let y_max = all().map(|p| p.1).max().unwrap_or(0).max(1);
    // Headroom above the highest value for the goal arrows.
    let y_top = y_max.saturating_add(y_max / 6).saturating_add(1);
    let x_lo = if x_min > 0 { x_min - 1 } else { x_min };
    let x_hi = x_max.max(x_lo.saturating_add(1));

    let mut chart = ChartBuilder::on(&body)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(
            TickedAxis::integers(x_lo, x_hi, 20),
            TickedAxis::integers(0, y_top, 10),
        )?;
    chart
        .configure_mesh()
        .bold_line_style(GRID)
        .x_desc("episode")
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FONT, LABEL_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()?;

    let xy = |&(x, y): &(i64, i64)| (x as f64, y as f64);
    for line in lines {
        let color = line.kind.color();
        if line.points.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(
                xy(&line.points[0]),
                3,
                color.filled(),
            )))?;
            continue;
        }
        let pts = line.points.iter().map(xy);
        match line.kind {
            LineKind::Dotted => {
                chart.draw_series(DottedLineSeries::new(pts, 0, 5, move |c| {
                    Circle::new(c, 1, color.filled())
                }))?;
            }
            LineKind::Thin => {
                chart.draw_series(LineSeries::new(pts, color.stroke_width(1)))?;
            }
            LineKind::Thick => {
                chart.draw_series(LineSeries::new(pts, color.stroke_width(3)))?;
            }
        }
    }
    chart.draw_series(goals.iter().map(|p| {
        EmptyElement::at(xy(p)) + Polygon::new(down_arrow((0, -5)), GOAL_MARK.filled())
    }))?;
    Ok(())
}

/// The records in episode order.
pub(crate) fn sorted_by_episode(episodes: &[EpisodeRecord]) -> Vec<&EpisodeRecord> {
    let mut sorted: Vec<&EpisodeRecord> = episodes.iter().collect();
    sorted.sort_by_key(|e| e.episode);
    sorted
}

/// (episode, `count` of the record) per record, for a [`HistoryLine`].
pub(crate) fn per_episode(
    sorted: &[&EpisodeRecord],
    count: fn(&EpisodeRecord) -> u64,
) -> Vec<(i64, i64)> {
    sorted
        .iter()
        .map(|e| (to_i64(e.episode as u64), to_i64(count(e))))
        .collect()
}

/// Counts too large for the axis are clamped, leaving room for the headroom added.
pub(crate) fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX / 2)
}
