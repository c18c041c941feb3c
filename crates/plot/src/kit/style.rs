//! The look the figures share: font, text sizes, the default canvas and margins, the grid
//! and frame colours, the series palette and the look (colour and dash) of each series.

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

/// Series colours (trajectories, bar series), cycled: the Tableau 10 palette, ten hues
/// told apart on screen and in print, so that seeds 1 to 10 each get their own (the
/// earlier eight-colour palette gave seed 9 the colour of seed 1). Its yellow is a muted
/// ochre, unlike the light's saturated yellow with its black ring.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0xe1, 0x57, 0x59),
    RGBColor(0x76, 0xb7, 0xb2),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xed, 0xc9, 0x48),
    RGBColor(0xb0, 0x7a, 0xa1),
    RGBColor(0xff, 0x9d, 0xa7),
    RGBColor(0x9c, 0x75, 0x5f),
    RGBColor(0xba, 0xb0, 0xac),
];

/// How the line of one series is drawn: its colour and, for every series after the
/// first, a dash (on, off) in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SeriesLook {
    pub(crate) color: RGBColor,
    pub(crate) dash: Option<(u32, u32)>,
}

/// The look of series `i` (from 0) of a chart that draws several lines over each other.
///
/// Series are drawn in order, so a later line lies on an earlier one. Two identical
/// series (two seeds that learned the same path) would show as one line. So series 0 is
/// solid and series 1, 2, 3, ... are dashed with dashes of 6, 8, 10, ... px: an earlier
/// line shows through every gap of a later one, and two dashed lines, having different
/// periods, never cover each other's gaps for long. From series 10 on the colours repeat
/// (the palette has ten) and the gap grows by 2 px per round of ten, so a series never
/// has both the colour and the dash of another (docs/decisions.md §13).
pub(crate) fn series_look(i: usize) -> SeriesLook {
    let color = PALETTE[i % PALETTE.len()];
    let dash = (i > 0).then(|| {
        let k = i - 1;
        let on = 6 + 2 * (k % PALETTE.len()) as u32;
        // Five rounds of gaps (4..12 px), then they repeat with the colours: past 50
        // series no plot tells them apart anyway, and the dashes stay readable.
        let off = 4 + 2 * ((k / PALETTE.len()) % 5) as u32;
        (on, off)
    });
    SeriesLook { color, dash }
}

/// Text of `size` in `color`, centred on its position both ways.
pub(crate) fn centred_text(size: u32, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
        .color(color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_ten_series_have_ten_colours() {
        let colors: Vec<RGBColor> = (0..10).map(|i| series_look(i).color).collect();
        for (i, a) in colors.iter().enumerate() {
            for b in &colors[i + 1..] {
                assert_ne!(a, b, "series colours repeat within ten");
            }
        }
        // Seeds 9 and 10 (series 8 and 9) no longer repeat seeds 1 and 2.
        assert_ne!(series_look(8).color, series_look(0).color);
        assert_ne!(series_look(9).color, series_look(1).color);
    }

    #[test]
    fn later_series_are_dashed_with_growing_dashes() {
        assert_eq!(series_look(0).dash, None);
        let dashes: Vec<(u32, u32)> = (1..=4).map(|i| series_look(i).dash.unwrap()).collect();
        assert_eq!(dashes, vec![(6, 4), (8, 4), (10, 4), (12, 4)]);
    }

    #[test]
    fn no_two_series_share_colour_and_dash() {
        let looks: Vec<SeriesLook> = (0..50).map(series_look).collect();
        for (i, a) in looks.iter().enumerate() {
            for (j, b) in looks.iter().enumerate().skip(i + 1) {
                assert_ne!(a, b, "series {i} and {j} look alike");
            }
        }
        // Series 10 has series 0's colour but not its (solid) line.
        assert_eq!(series_look(10).color, series_look(0).color);
        assert_eq!(series_look(10).dash, Some((24, 4)));
        assert_eq!(series_look(11).dash, Some((6, 6)));
    }
}
