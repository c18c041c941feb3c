//! The project's figures, as SVG.

pub mod plot;
