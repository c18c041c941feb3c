//! Fig 13, the leg action history or gait diagram: one row per leg, one cell per step
//! coloured by the leg's action code.

use std::error::Error as StdError;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use gaitlab_core::action::{Command, Leg, LegAction, N_LEGS};

use crate::error::PlotError;
use crate::kit::legend::{title_and_legend, LegendItem, Swatch};
use crate::kit::render::{no_data, render, Area, DrawResult};
use crate::kit::style::{
    DESC_SIZE, FONT, GRID, LABEL_SIZE, MARGIN, MARGIN_RIGHT, MAX_WIDTH, WIDTH, X_LABEL_AREA,
};
use crate::kit::ticks::{integer_ticks_f64, TickedAxis, TickedChart};

/// Gait diagram colours for action codes 1..4: forward is blue, back is red; a foot down
/// (1, 2) is dark, a foot up (3, 4) light, so stance phases read as dark bars.
const ACTION_COLORS: [RGBColor; 4] = [
    RGBColor(25, 65, 150),
    RGBColor(160, 30, 30),
    RGBColor(245, 165, 155),
    RGBColor(150, 195, 240),
];
const ACTION_LABELS: [&str; 4] = [
    "1 forward + down",
    "2 back + down",
    "3 back + up",
    "4 forward + up",
];

/// Fig 13, leg action history (gait diagram): one row per leg, L1 at the top to R4 at the
/// bottom, one cell per step (from 1) coloured by the leg's action code. The width grows
/// with the number of steps, up to 2400 px; codes are printed in the cells when they fit.
pub fn gait_diagram(title: &str, commands: &[Command]) -> Result<String, PlotError> {
    let n = commands.len();
    let width = n
        .saturating_mul(10)
        .saturating_add(150)
        .clamp(WIDTH as usize, MAX_WIDTH as usize) as u32;
    render((width, 440), |root| {
        let items: Vec<LegendItem> = ACTION_LABELS
            .iter()
            .zip(ACTION_COLORS)
            .map(|(label, color)| LegendItem::new(label, Swatch::Block(color)))
            .collect();
        let body = title_and_legend(root, title, &items)?;
        if n == 0 {
            return no_data(&body, "no data: no commands");
        }
        let mut chart = step_chart(&body, n)?;
        let cell_px = chart.plotting_area().dim_in_pixel().0 as f64 / n as f64;
        draw_cells(&mut chart, commands, cell_px >= 12.0)?;
        // Thin separators between steps when cells are wide enough to tell apart.
        if cell_px >= 6.0 {
            chart.draw_series((1..n).map(|s| {
                PathElement::new(
                    vec![(s as f64 + 0.5, 0.0), (s as f64 + 0.5, N_LEGS as f64)],
                    WHITE.stroke_width(1),
                )
            }))?;
        }
        Ok(())
    })
}

/// The axes of `n` steps against the legs, each leg a row of height 1 (L1 on top).
fn step_chart<'a, 'b>(
    body: &'a Area<'b>,
    n: usize,
) -> Result<TickedChart<'a, 'b>, Box<dyn StdError>> {
    let x_ticks = integer_ticks_f64(1, n as i64, 20);
    let y_ticks: Vec<f64> = (0..N_LEGS).map(|r| r as f64 + 0.5).collect();
    let mut chart = ChartBuilder::on(body)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(50)
        .build_cartesian_2d(
            TickedAxis::new(0.5, n as f64 + 0.5, x_ticks),
            TickedAxis::new(0.0, N_LEGS as f64, y_ticks),
        )?;
    let leg_of_row = |y: &f64| -> String {
        let row = (y.floor().max(0.0) as usize).min(N_LEGS - 1);
        Leg::ALL[N_LEGS - 1 - row].name().to_string()
    };
    chart
        .configure_mesh()
        .disable_y_mesh()
        .max_light_lines(0)
        .bold_line_style(GRID)
        .x_desc("step")
        .y_desc("leg")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&leg_of_row)
        .label_style((FONT, LABEL_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()?;
    Ok(chart)
}

/// Each leg's row of action cells, with the codes printed in them if `show_codes`.
fn draw_cells(chart: &mut TickedChart, commands: &[Command], show_codes: bool) -> DrawResult {
    let n = commands.len();
    for leg in Leg::ALL {
        let row = (N_LEGS - 1 - leg.index()) as f64;
        let (y0, y1) = (row + 0.1, row + 0.9);
        // One rectangle per run of equal codes keeps the SVG small for long episodes.
        let mut start = 0;
        while start < n {
            let action = commands[start].leg(leg);
            let mut end = start + 1;
            while end < n && commands[end].leg(leg) == action {
                end += 1;
            }
            // Steps are numbered from 1: step s occupies s-0.5 ..= s+0.5.
            chart.draw_series(std::iter::once(Rectangle::new(
                [(start as f64 + 0.5, y0), (end as f64 + 0.5, y1)],
                action_color(action).filled(),
            )))?;
            start = end;
        }
        if show_codes {
            chart.draw_series(commands.iter().enumerate().map(|(i, c)| {
                let action = c.leg(leg);
                let color = if action.is_down() { &WHITE } else { &BLACK };
                Text::new(
                    action.code().to_string(),
                    ((i + 1) as f64, row + 0.5),
                    (FONT, 13)
                        .into_font()
                        .color(color)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                )
            }))?;
        }
    }
    Ok(())
}

fn action_color(action: LegAction) -> RGBColor {
    ACTION_COLORS[usize::from(action.code() - 1)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, commands, hex, svg_width, texts};

    #[test]
    fn gait_diagram_labels_every_leg_and_code() {
        let svg = gait_diagram("Leg action history", &commands(40)).unwrap();
        assert_svg(
            &svg,
            &[
                "Leg action history",
                "1 forward + down",
                "4 forward + up",
                "step",
            ],
        );
        for leg in Leg::ALL {
            assert!(texts(&svg).contains(&leg.to_string()), "no label for {leg}");
        }
        // Each of the four action colours is used for cells.
        for c in ACTION_COLORS {
            let hex = hex(c);
            assert!(svg.contains(&hex), "colour {hex} unused");
        }
        // L1 is drawn above R4: the first "L1" label has a smaller y than the "R4" one.
        let y_of = |label: &str| -> f64 {
            let at = svg.find(&format!(">\n{label}\n</text>")).unwrap();
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let y = tag.split("y=\"").nth(1).unwrap();
            y[..y.find('"').unwrap()].parse().unwrap()
        };
        assert!(y_of("L1") < y_of("R4"));
    }

    #[test]
    fn gait_diagram_width_scales_with_steps_and_is_capped() {
        let width = |n: usize| svg_width(&gait_diagram("g", &commands(n)).unwrap());
        assert_eq!(width(10), WIDTH);
        assert!(width(150) > WIDTH);
        assert_eq!(width(5000), MAX_WIDTH);
    }
}
