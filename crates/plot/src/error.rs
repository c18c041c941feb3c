//! Why a figure could not be drawn. A figure does not know where its SVG goes, so these
//! errors name no file: the writer adds the path (the lab's `files::write_plot`).

/// Why a figure could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input cannot be drawn (e.g. a non-finite light position).
    #[error("cannot plot: {what}")]
    Input { what: String },
    /// plotters failed while drawing into memory.
    #[error("cannot render plot: {message}")]
    Render { message: String },
}
