//! The title and the legend row under it (wrapped onto as many rows as needed), the
//! swatches a legend entry shows and the point markers they share with the charts.

use std::error::Error as StdError;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::kit::lines::CROSS_HALF;
use crate::kit::render::{Area, DrawResult};
use crate::kit::style::{SeriesLook, FONT, LEGEND_ROW_H, LEGEND_TEXT_SIZE, MARGIN, TITLE_SIZE};

/// What a legend entry shows next to its label.
#[derive(Clone, Copy)]
pub(crate) enum Swatch {
    Line {
        color: RGBColor,
        width: u32,
    },
    Dots(RGBColor),
    Dashed(RGBColor),
    Block(RGBColor),
    Arrow(RGBColor),
    Square(RGBColor),
    Dot(RGBColor),
    /// A line with a marker in its middle: a series drawn as a line through markers.
    Marked {
        color: RGBColor,
        marker: Marker,
    },
    /// A small dot: one point of a scatter.
    Speck(RGBColor),
    /// A series' line in its look (solid or dashed), `width` px wide.
    Series {
        look: SeriesLook,
        width: u32,
    },
    /// An ×: a marked event (a fall) on a line.
    Cross(RGBColor),
}

/// Point markers of a [`Swatch::Marked`] series.
#[derive(Clone, Copy)]
pub(crate) enum Marker {
    Circle,
    Square,
}

pub(crate) struct LegendItem<'a> {
    label: &'a str,
    swatch: Swatch,
}

impl<'a> LegendItem<'a> {
    pub(crate) fn new(label: &'a str, swatch: Swatch) -> Self {
        LegendItem { label, swatch }
    }
}

const SWATCH_W: i32 = 30;
const SWATCH_GAP: i32 = 7;
const ITEM_GAP: i32 = 26;

/// Draws the title and a centred legend (wrapped onto as many rows as needed) and returns
/// the area left for the chart.
pub(crate) fn title_and_legend<'a>(
    root: &Area<'a>,
    title: &str,
    items: &[LegendItem],
) -> Result<Area<'a>, Box<dyn StdError>> {
    let titled = root.titled(title, (FONT, TITLE_SIZE))?;
    if items.is_empty() {
        return Ok(titled);
    }
    let style = TextStyle::from((FONT, LEGEND_TEXT_SIZE).into_font());
    let (w, _) = titled.dim_in_pixel();
    let usable = w as i32 - 2 * MARGIN as i32;
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut row_w = 0;
    for (i, item) in items.iter().enumerate() {
        let (tw, _) = titled.estimate_text_size(item.label, &style)?;
        let iw = SWATCH_W + SWATCH_GAP + tw as i32;
        let need = if row_w == 0 {
            iw
        } else {
            row_w + ITEM_GAP + iw
        };
        if need > usable && row_w > 0 {
            rows.push(Vec::new());
            row_w = iw;
        } else {
            row_w = need;
        }
        rows.last_mut().expect("a row").push((i, iw));
    }
    let legend_h = LEGEND_ROW_H * rows.len() as i32 + 4;
    let (legend, body) = titled.split_vertically(legend_h);
    let text_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let total: i32 =
            row.iter().map(|(_, iw)| iw).sum::<i32>() + ITEM_GAP * (row.len() as i32 - 1);
        let mut x = (w as i32 - total) / 2;
        let yc = LEGEND_ROW_H * r as i32 + LEGEND_ROW_H / 2;
        for &(i, iw) in row {
            draw_swatch(&legend, items[i].swatch, x, yc)?;
            legend.draw_text(items[i].label, &text_style, (x + SWATCH_W + SWATCH_GAP, yc))?;
            x += iw + ITEM_GAP;
        }
    }
    Ok(body)
}

fn draw_swatch(area: &Area, swatch: Swatch, x: i32, yc: i32) -> DrawResult {
    let x1 = x + SWATCH_W;
    match swatch {
        Swatch::Line { color, width } => {
            area.draw(&PathElement::new(
                vec![(x, yc), (x1, yc)],
                color.stroke_width(width),
            ))?;
        }
        Swatch::Dots(color) => {
            for k in 0..=(SWATCH_W / 5) {
                area.draw(&Circle::new((x + 5 * k, yc), 1, color.filled()))?;
            }
        }
        Swatch::Dashed(color) => {
            for k in 0..3 {
                let a = x + 12 * k;
                area.draw(&PathElement::new(
                    vec![(a, yc), ((a + 7).min(x1), yc)],
                    color.stroke_width(2),
                ))?;
            }
        }
        Swatch::Block(color) => {
            area.draw(&Rectangle::new(
                [(x + 2, yc - 8), (x1 - 2, yc + 8)],
                color.filled(),
            ))?;
        }
        Swatch::Arrow(color) => {
            area.draw(&Polygon::new(
                down_arrow((x + SWATCH_W / 2, yc + 10)),
                color.filled(),
            ))?;
        }
        Swatch::Square(color) => {
            let c = x + SWATCH_W / 2;
            area.draw(&Rectangle::new(
                [(c - 5, yc - 5), (c + 5, yc + 5)],
                color.stroke_width(2),
            ))?;
        }
        Swatch::Dot(color) => {
            let c = (x + SWATCH_W / 2, yc);
            area.draw(&Circle::new(c, 7, color.filled()))?;
            area.draw(&Circle::new(c, 7, BLACK.stroke_width(1)))?;
        }
        Swatch::Marked { color, marker } => {
            area.draw(&PathElement::new(
                vec![(x, yc), (x1, yc)],
                color.stroke_width(2),
            ))?;
            let c = x + SWATCH_W / 2;
            match marker {
                Marker::Circle => area.draw(&Circle::new((c, yc), 4, color.filled()))?,
                Marker::Square => area.draw(&Rectangle::new(
                    [(c - 5, yc - 5), (c + 5, yc + 5)],
                    color.filled(),
                ))?,
            }
        }
        Swatch::Speck(color) => {
            area.draw(&Circle::new((x + SWATCH_W / 2, yc), 3, color.filled()))?;
        }
        Swatch::Series { look, width } => {
            let style = look.color.stroke_width(width);
            match look.dash {
                None => area.draw(&PathElement::new(vec![(x, yc), (x1, yc)], style))?,
                Some((on, off)) => {
                    // The first dashes of the line's own pattern, cut at the swatch's end
                    // (a dash longer than the swatch shows as a solid swatch with a gap).
                    let (on, off) = (on as i32, off as i32);
                    let mut a = x;
                    while a < x1 {
                        let b = (a + on).min(x1);
                        area.draw(&PathElement::new(vec![(a, yc), (b, yc)], style))?;
                        a = b + off;
                    }
                }
            }
        }
        Swatch::Cross(color) => {
            let (c, h) = (x + SWATCH_W / 2, CROSS_HALF);
            for (pen, w) in [(WHITE, 4), (color, 2)] {
                area.draw(&PathElement::new(
                    vec![(c - h, yc - h), (c + h, yc + h)],
                    pen.stroke_width(w),
                ))?;
                area.draw(&PathElement::new(
                    vec![(c - h, yc + h), (c + h, yc - h)],
                    pen.stroke_width(w),
                ))?;
            }
        }
    }
    Ok(())
}

/// Outline of a down arrow (stem and head, 20 px long) with its tip at `tip`, in pixels.
pub(crate) fn down_arrow(tip: (i32, i32)) -> Vec<(i32, i32)> {
    let (x, y) = tip;
    vec![
        (x - 1, y - 20),
        (x + 1, y - 20),
        (x + 1, y - 9),
        (x + 5, y - 9),
        (x, y),
        (x - 5, y - 9),
        (x - 1, y - 9),
    ]
}
