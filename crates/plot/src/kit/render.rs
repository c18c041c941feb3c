//! Rendering a figure into SVG text in memory, and the framed "no data" panel a figure
//! draws instead of axes when it has nothing to show.

use std::error::Error as StdError;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::PlotError;
use crate::kit::style::{centred_text, FRAME, MARGIN};

/// A figure's drawing area, or a part of it.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// plotters' errors come in many types; drawing code gathers them here.
pub(crate) type DrawResult = Result<(), Box<dyn StdError>>;

/// Renders a white canvas of `size` pixels drawn on by `draw` and returns the SVG text.
pub(crate) fn render(
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<String, PlotError> {
    let render_err = |e: Box<dyn StdError>| PlotError::Render {
        message: e.to_string(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| render_err(e.into()))?;
        draw(&root).map_err(render_err)?;
        root.present().map_err(|e| render_err(e.into()))?;
    }
    Ok(svg)
}

/// A framed empty panel saying why there is nothing to show.
pub(crate) fn no_data(area: &Area, message: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let m = MARGIN as i32;
    area.draw(&Rectangle::new(
        [(m, m), (w - m, h - m)],
        FRAME.stroke_width(1),
    ))?;
    area.draw_text(message, &centred_text(22, &FRAME), (w / 2, h / 2))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn render_gives_a_complete_svg_of_the_size_asked() {
        let svg = render((321, 123), |root| no_data(root, "no data: nothing")).unwrap();
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.trim_end().ends_with("</svg>"), "{svg}");
        assert!(svg.contains(r#"width="321" height="123""#), "{svg}");
        assert!(svg.contains("no data: nothing"), "{svg}");
    }

    #[test]
    fn a_drawing_failure_is_a_render_error_with_its_message() {
        let e = render((100, 100), |_| Err("the pen broke".into())).unwrap_err();
        assert!(
            matches!(&e, PlotError::Render { message } if message == "the pen broke"),
            "{e:?}"
        );
    }
}
