//! The look the figures share: font, text sizes, the default canvas and margins, the grid
//! and frame colours and the series palette.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const WIDTH: u32 = 800;
pub(crate) const HEIGHT: u32 = 500;
/// The widest a figure that grows with its data (steps, panels, bars) gets.
pub(crate) const MAX_WIDTH: u32 = 2400;
pub(crate) const TITLE_SIZE: u32 = 24;
pub(crate) const LABEL_SIZE: u32 = 15;
pub(crate) const DESC_SIZE: u32 = 17;
pub(crate) const LEGEND_TEXT_SIZE: u32 = 16;
pub(crate) const LEGEND_ROW_H: i32 = 24;
pub(crate) const MARGIN: u32 = 10;
pub(crate) const MARGIN_RIGHT: u32 = 30;
pub(crate) const X_LABEL_AREA: u32 = 45;
pub(crate) const Y_LABEL_AREA: u32 = 65;

pub(crate) const GRID: RGBColor = RGBColor(225, 225, 225);
pub(crate) const FRAME: RGBColor = RGBColor(120, 120, 120);
/// Reference lines a figure's data is read against (the paper's rate, y = x).
pub(crate) const REFERENCE_COLOR: RGBColor = RGBColor(110, 110, 110);

/// Series colours (trajectories, bar series), cycled. No yellow: that is the light.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(90, 90, 90),
];

/// Text of `size` in `color`, centred on its position both ways.
pub(crate) fn centred_text(size: u32, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
        .color(color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}
