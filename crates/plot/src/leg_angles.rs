//! The leg-angle time history of a trial (the analogue of the paper's Fig 15): a panel per
//! leg with its swing and lift angles against the step.

use plotters::prelude::*;

use gaitlab_core::action::{Leg, N_JOINTS, N_LEGS};

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, render, Area, DrawResult};
use crate::kit::style::{
    centred_text, DESC_SIZE, FONT, GRID, LABEL_SIZE, LEGEND_ROW_H, MARGIN, MARGIN_RIGHT, WIDTH,
    X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::kit::ticks::{
    finite_runs, integer_ticks_f64, nice_ticks_f64, padded_range, TickedAxis, TickedChart,
};

const BETA_COLOR: RGBColor = RGBColor(30, 80, 200);
const ALPHA_COLOR: RGBColor = RGBColor(200, 30, 30);
/// Height of one leg's panel.
const PANEL_H: u32 = 82;

/// Leg-angle time history (Fig 15 analogue): eight panels stacked L1 (top) to R4, each with
/// β (solid) and α (dashed) in degrees against the step (from 1). `angles_deg` is one row
/// per step in sensor order: β, α per leg in leg order (as
/// [`Command::joint_angles_deg`](gaitlab_core::action::Command::joint_angles_deg)).
pub fn leg_angles(title: &str, angles_deg: &[[f64; N_JOINTS]]) -> Result<String, PlotError> {
    let n = angles_deg.len();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in angles_deg.iter().flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let height = 35 + LEGEND_ROW_H as u32 + 8 * PANEL_H + X_LABEL_AREA + 10;
    render((WIDTH, height), |root| {
        let items = [
            LegendItem::new(
                "β (swing) [deg]",
                Swatch::Line {
                    color: BETA_COLOR,
                    width: 2,
                },
            ),
            LegendItem::new("α (lift) [deg]", Swatch::Dashed(ALPHA_COLOR)),
        ];
        let body = title_and_legend(root, title, &items)?;
        if !(lo.is_finite() && hi.is_finite()) {
            return no_data(&body, "no data: no finite leg angles");
        }
        let (y0, y1) = padded_range(lo, hi, 10.0);
        let (x0, x1) = if n == 1 { (0.5, 1.5) } else { (1.0, n as f64) };
        let x_axis = TickedAxis::new(x0, x1, integer_ticks_f64(1, n as i64, 20));
        let y_axis = TickedAxis::new(y0, y1, nice_ticks_f64(y0, y1, 4));
        let breaks: Vec<u32> = (1..N_LEGS as u32).map(|k| k * PANEL_H).collect();
        let panels = body.split_by_breakpoints(Vec::<u32>::new(), breaks);
        for (leg, panel) in Leg::ALL.into_iter().zip(panels.iter()) {
            draw_panel(panel, leg, (&x_axis, &y_axis), angles_deg)?;
        }
        Ok(())
    })
}

/// One leg's panel: its name as the y label, the step axis under the last panel only.
fn draw_panel(
    panel: &Area,
    leg: Leg,
    (x_axis, y_axis): (&TickedAxis, &TickedAxis),
    angles_deg: &[[f64; N_JOINTS]],
) -> DrawResult {
    let last = leg.index() == N_LEGS - 1;
    let mut chart = ChartBuilder::on(panel)
        .margin_left(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .margin_top(4)
        .margin_bottom(if last { MARGIN } else { 4 })
        .x_label_area_size(if last { X_LABEL_AREA } else { 0 })
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())?;
    let mut mesh = chart.configure_mesh();
    mesh.max_light_lines(0)
        .bold_line_style(GRID)
        .y_desc(leg.name())
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FONT, LABEL_SIZE - 2))
        .axis_desc_style((FONT, DESC_SIZE).into_font().style(FontStyle::Bold));
    if !last {
        mesh.disable_x_axis();
    }
    mesh.draw()?;
    if last {
        // Drawn by hand: the mesh's axis style is the panels' bold leg names.
        let (range_x, _) = chart.plotting_area().get_pixel_range();
        let (_, ph) = panel.dim_in_pixel();
        let (px0, _) = panel.get_base_pixel();
        let x = (range_x.start + range_x.end) / 2 - px0;
        panel.draw_text(
            "step",
            &centred_text(DESC_SIZE, &BLACK),
            (x, ph as i32 - 16),
        )?;
    }
    let column = |j: usize| -> Vec<(f64, f64)> {
        angles_deg
            .iter()
            .enumerate()
            .map(|(i, row)| ((i + 1) as f64, row[j]))
            .collect()
    };
    draw_angles(
        &mut chart,
        &column(2 * leg.index()),
        &column(2 * leg.index() + 1),
    )
}

/// β solid and α dashed, broken at non-finite angles; a lone angle is a dot.
fn draw_angles(chart: &mut TickedChart, beta: &[(f64, f64)], alpha: &[(f64, f64)]) -> DrawResult {
    for run in finite_runs(beta) {
        if run.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(run[0], 2, BETA_COLOR.filled())))?;
        } else {
            chart.draw_series(LineSeries::new(run, BETA_COLOR.stroke_width(2)))?;
        }
    }
    for run in finite_runs(alpha) {
        if run.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(
                run[0],
                2,
                ALPHA_COLOR.filled(),
            )))?;
        } else {
            chart.draw_series(DashedLineSeries::new(
                run,
                6,
                4,
                ALPHA_COLOR.stroke_width(2),
            ))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, commands, texts};
    use gaitlab_core::action::Command;

    #[test]
    fn leg_angles_has_a_panel_per_leg() {
        let mut rows: Vec<[f64; N_JOINTS]> =
            commands(60).iter().map(Command::joint_angles_deg).collect();
        rows[10][0] = f64::NAN;
        let svg = leg_angles("Leg angle history", &rows).unwrap();
        assert_svg(
            &svg,
            &[
                "Leg angle history",
                "β (swing) [deg]",
                "α (lift) [deg]",
                "step",
            ],
        );
        for leg in Leg::ALL {
            assert!(texts(&svg).contains(&leg.to_string()), "no panel for {leg}");
        }
    }
}
