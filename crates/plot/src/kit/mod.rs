//! What the figures are drawn with: rendering into SVG text, the title and legend row,
//! ranges, axes and ticks, series lines in their colour and dash and the crosses marking
//! points on them, the per-episode history chart of Figs 11 and 12, and the common
//! style. Nothing here knows a particular figure.

pub(crate) mod history;
pub(crate) mod legend;
pub(crate) mod lines;
pub(crate) mod render;
pub(crate) mod style;
pub(crate) mod ticks;
