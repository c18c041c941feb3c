//! SVG plots of learning runs and trials, mirroring the paper's figures (§5): trajectories
//! in the arena (Fig 10), the learning history (Fig 11), the rule reproduction history
//! (Fig 12), the leg action history or gait diagram (Fig 13) and the leg-angle time history
//! of a physics trial (the Fig 15 analogue); and, for vetting learned rule sets on physics,
//! the transfer rate over a parameter sweep and the boat's against the physics' stability
//! margin per command; and, for calibrating the boat model, its predicted against the
//! measured motion per leg transition and grouped bars of rates.
//!
//! Everything is drawn with `plotters`' SVG backend and its own `<text>` elements, so no
//! system fonts are needed (DESIGN.md §6). Each plot is rendered into memory first and then
//! written through a temporary file in the target directory and renamed, so a plot file is
//! either complete or absent. The same input gives a byte-identical file. Empty input gives
//! a valid plot saying "no data"; non-finite values are skipped (lines break at them).
//!
//! Legends are drawn as a row under the title rather than inside the axes, so they never
//! hide data.

use std::error::Error as StdError;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use gaitlab_core::action::{Command, Leg, LegAction, N_JOINTS, N_LEGS};
use gaitlab_core::history::EpisodeRecord;

/// Why a plot could not be produced. Every message names the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input cannot be drawn (e.g. a non-finite light position).
    #[error("cannot plot {}: {what}", .path.display())]
    Input { path: PathBuf, what: String },
    /// plotters failed while drawing into memory.
    #[error("cannot render plot {}: {message}", .path.display())]
    Render { path: PathBuf, message: String },
    /// The SVG could not be written (missing directory, permissions, …).
    #[error("cannot write plot {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// One robot-centre trajectory for [`trajectories`]: points in metres, in time order.
/// Non-finite points (a body that knows no pose) break the line.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

const FONT: &str = "sans-serif";
const WIDTH: u32 = 800;
const HEIGHT: u32 = 500;
const TITLE_SIZE: u32 = 24;
const LABEL_SIZE: u32 = 15;
const DESC_SIZE: u32 = 17;
const LEGEND_TEXT_SIZE: u32 = 16;
const LEGEND_ROW_H: i32 = 24;
const MARGIN: u32 = 10;
const MARGIN_RIGHT: u32 = 30;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 65;

/// One setting of a swept parameter for [`transfer_sweep`]: of `total` rule sets,
/// `reached_goal` reached the goal on physics and `transferred` did so without a fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    pub value: f64,
    pub transferred: usize,
    pub total: usize,
    pub reached_goal: usize,
}

/// One panel of [`prediction_scatter`]: `points` are (predicted by the boat model,
/// measured), both in `unit`, e.g. one per leg transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictionPanel<'a> {
    pub title: &'a str,
    pub unit: &'a str,
    pub points: &'a [(f64, f64)],
}

/// One cluster of [`grouped_bars`]: a bar per (series name, value).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmBar {
    pub label: String,
    pub values: Vec<(String, f64)>,
}

const GRID: RGBColor = RGBColor(225, 225, 225);
const FRAME: RGBColor = RGBColor(120, 120, 120);
/// Line colours by line kind, the same in Figs 11 and 12: dotted, thin, thick.
const DOTTED_COLOR: RGBColor = RGBColor(200, 30, 30);
const THIN_COLOR: RGBColor = RGBColor(30, 80, 200);
const THICK_COLOR: RGBColor = RGBColor(0, 0, 0);
const GOAL_MARK: RGBColor = RGBColor(0, 130, 50);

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

/// Trajectory colours, cycled. No yellow: that is the light.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(90, 90, 90),
];
const LIGHT_COLOR: RGBColor = RGBColor(255, 200, 0);
const GOAL_COLOR: RGBColor = RGBColor(200, 140, 0);

const BETA_COLOR: RGBColor = RGBColor(30, 80, 200);
const ALPHA_COLOR: RGBColor = RGBColor(200, 30, 30);

const TRANSFER_COLOR: RGBColor = RGBColor(30, 80, 200);
const REACHED_COLOR: RGBColor = RGBColor(0, 130, 50);
const REFERENCE_COLOR: RGBColor = RGBColor(110, 110, 110);
/// The reference rate drawn across [`transfer_sweep`], labelled "paper: 7 of 10".
const PAPER_TRANSFER: f64 = 0.7;

const AGREE_COLOR: RGBColor = RGBColor(31, 119, 180);
const DISAGREE_COLOR: RGBColor = RGBColor(214, 39, 40);

const PREDICTION_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Width of one panel of [`prediction_scatter`]; the plot is at least [`WIDTH`] wide.
const PREDICTION_PANEL_W: u32 = 600;
const PANEL_TITLE_SIZE: u32 = 19;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn StdError>>;

/// Fig 11, learning history: punishments (dotted line), sub-rewards (thin line) and steps
/// (thick line) per episode, with a down arrow above the steps curve at every episode in
/// which the goal was reached. Records are plotted in episode order.
pub fn learning_history(
    path: &Path,
    title: &str,
    episodes: &[EpisodeRecord],
) -> Result<(), PlotError> {
    let sorted = sorted_by_episode(episodes);
    let series = |f: fn(&EpisodeRecord) -> u64| -> Vec<(i64, i64)> {
        sorted
            .iter()
            .map(|e| (to_i64(e.episode as u64), to_i64(f(e))))
            .collect()
    };
    let lines = [
        HistoryLine {
            label: "punishments",
            kind: LineKind::Dotted,
            points: series(|e| u64::from(e.punishments)),
        },
        HistoryLine {
            label: "sub-rewards",
            kind: LineKind::Thin,
            points: series(|e| u64::from(e.sub_rewards)),
        },
        HistoryLine {
            label: "steps",
            kind: LineKind::Thick,
            points: series(|e| e.steps as u64),
        },
    ];
    let goals: Vec<(i64, i64)> = sorted
        .iter()
        .filter(|e| e.reached_goal)
        .map(|e| (to_i64(e.episode as u64), to_i64(e.steps as u64)))
        .collect();
    render(path, (WIDTH, HEIGHT), |root| {
        history_chart(root, title, "count per episode", &lines, &goals)
    })
}

/// Fig 12, rule reproduction history: rules in the rule set (dotted line), definite rules
/// generated (thin line) and generalized rules generated (thick line) per episode.
pub fn rule_history(path: &Path, title: &str, episodes: &[EpisodeRecord]) -> Result<(), PlotError> {
    let sorted = sorted_by_episode(episodes);
    let series = |f: fn(&EpisodeRecord) -> u64| -> Vec<(i64, i64)> {
        sorted
            .iter()
            .map(|e| (to_i64(e.episode as u64), to_i64(f(e))))
            .collect()
    };
    let lines = [
        HistoryLine {
            label: "rules (total)",
            kind: LineKind::Dotted,
            points: series(|e| e.rules as u64),
        },
        HistoryLine {
            label: "definite rules generated",
            kind: LineKind::Thin,
            points: series(|e| u64::from(e.definite_generated)),
        },
        HistoryLine {
            label: "generalized rules generated",
            kind: LineKind::Thick,
            points: series(|e| u64::from(e.generalized_generated)),
        },
    ];
    render(path, (WIDTH, HEIGHT), |root| {
        history_chart(root, title, "rules", &lines, &[])
    })
}

/// Fig 13, leg action history (gait diagram): one row per leg, L1 at the top to R4 at the
/// bottom, one cell per step (from 1) coloured by the leg's action code. The width grows
/// with the number of steps, up to 2400 px; codes are printed in the cells when they fit.
pub fn gait_diagram(path: &Path, title: &str, commands: &[Command]) -> Result<(), PlotError> {
    let n = commands.len();
    let width = n
        .saturating_mul(10)
        .saturating_add(150)
        .clamp(WIDTH as usize, 2400) as u32;
    render(path, (width, 440), |root| {
        let items: Vec<LegendItem> = ACTION_LABELS
            .iter()
            .zip(ACTION_COLORS)
            .map(|(label, color)| LegendItem::new(label, Swatch::Block(color)))
            .collect();
        let body = title_and_legend(root, title, &items)?;
        if n == 0 {
            return no_data(&body, "no data: no commands");
        }
        let x_ticks: Vec<f64> = integer_ticks(1, n as i64, 20)
            .into_iter()
            .map(|t| t as f64)
            .collect();
        let y_ticks: Vec<f64> = (0..N_LEGS).map(|r| r as f64 + 0.5).collect();
        let mut chart = ChartBuilder::on(&body)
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

        let cell_px = chart.plotting_area().dim_in_pixel().0 as f64 / n as f64;
        let show_codes = cell_px >= 12.0;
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

/// Fig 10, trajectories of the robot centre in the arena, in metres with equal scales on
/// both axes: one polyline per trajectory with its start marked by a square, the light
/// source as a point and the goal area as a dashed circle of `goal_radius` around it.
pub fn trajectories(
    path: &Path,
    title: &str,
    trajectories: &[Trajectory],
    light: (f64, f64),
    goal_radius: f64,
) -> Result<(), PlotError> {
    if !(light.0.is_finite() && light.1.is_finite()) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            what: format!("light position {light:?} is not finite"),
        });
    }
    if !(goal_radius.is_finite() && goal_radius >= 0.0) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            what: format!("goal radius {goal_radius} is not a finite length ≥ 0"),
        });
    }
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut bounds = Bounds::new();
    bounds.add(light.0 - goal_radius, light.1 - goal_radius);
    bounds.add(light.0 + goal_radius, light.1 + goal_radius);
    let mut any_point = false;
    for t in trajectories {
        for p in t.points.iter().filter(finite) {
            bounds.add(p.0, p.1);
            any_point = true;
        }
    }
    let span = (bounds.x1 - bounds.x0).max(bounds.y1 - bounds.y0);
    if !span.is_finite() {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            what: "coordinates are too large to plot".to_string(),
        });
    }

    render(path, (WIDTH, HEIGHT), |root| {
        let mut items: Vec<LegendItem> = trajectories
            .iter()
            .enumerate()
            .map(|(i, t)| {
                LegendItem::new(
                    &t.label,
                    Swatch::Line {
                        color: PALETTE[i % PALETTE.len()],
                        width: 2,
                    },
                )
            })
            .collect();
        items.push(LegendItem::new("start", Swatch::Square(BLACK)));
        items.push(LegendItem::new("light", Swatch::Dot(LIGHT_COLOR)));
        items.push(LegendItem::new("goal area", Swatch::Dashed(GOAL_COLOR)));
        let body = title_and_legend(root, title, &items)?;

        // Equal aspect: stretch the padded data box to the plotting area's pixel ratio.
        let (w, h) = body.dim_in_pixel();
        let plot_w = f64::from(
            w.saturating_sub(MARGIN + MARGIN_RIGHT + Y_LABEL_AREA)
                .max(1),
        );
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1));
        let pad = (0.08 * span).max(0.05);
        let (cx, cy) = (0.5 * (bounds.x0 + bounds.x1), 0.5 * (bounds.y0 + bounds.y1));
        let (dx, dy) = (
            bounds.x1 - bounds.x0 + 2.0 * pad,
            bounds.y1 - bounds.y0 + 2.0 * pad,
        );
        let metres_per_px = (dx / plot_w).max(dy / plot_h);
        let (hx, hy) = (0.5 * plot_w * metres_per_px, 0.5 * plot_h * metres_per_px);

        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(cx - hx..cx + hx, cy - hy..cy + hy)?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;

        let circle: Vec<(f64, f64)> = (0..=96)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 96.0;
                (
                    light.0 + goal_radius * a.cos(),
                    light.1 + goal_radius * a.sin(),
                )
            })
            .collect();
        chart.draw_series(DashedLineSeries::new(
            circle,
            7,
            5,
            GOAL_COLOR.stroke_width(2),
        ))?;

        for (i, t) in trajectories.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            for run in finite_runs(&t.points) {
                if run.len() == 1 {
                    chart.draw_series(std::iter::once(Circle::new(run[0], 2, color.filled())))?;
                } else {
                    chart
                        .draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(2)))?;
                }
            }
            if let Some(&start) = t.points.iter().find(finite) {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(start)
                        + Rectangle::new([(-5, -5), (5, 5)], BLACK.stroke_width(2)),
                ))?;
            }
        }
        chart.draw_series(std::iter::once(
            EmptyElement::at(light)
                + Circle::new((0, 0), 7, LIGHT_COLOR.filled())
                + Circle::new((0, 0), 7, BLACK.stroke_width(1)),
        ))?;
        if !any_point {
            let area = chart.plotting_area().strip_coord_spec();
            let (aw, ah) = area.dim_in_pixel();
            area.draw_text(
                "no data: no trajectory points",
                &centred_text(20, &FRAME),
                (aw as i32 / 2, ah as i32 / 4),
            )?;
        }
        Ok(())
    })
}

/// Leg-angle time history (Fig 15 analogue): eight panels stacked L1 (top) to R4, each with
/// β (solid) and α (dashed) in degrees against the step (from 1). `angles_deg` is one row
/// per step in sensor order: β, α per leg in leg order (as [`Command::joint_angles_deg`]).
pub fn leg_angles(
    path: &Path,
    title: &str,
    angles_deg: &[[f64; N_JOINTS]],
) -> Result<(), PlotError> {
    let n = angles_deg.len();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in angles_deg.iter().flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    const PANEL_H: u32 = 82;
    let height = 35 + LEGEND_ROW_H as u32 + 8 * PANEL_H + X_LABEL_AREA + 10;
    render(path, (WIDTH, height), |root| {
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
        let y_ticks = nice_ticks_f64(y0, y1, 4);
        let x_ticks: Vec<f64> = integer_ticks(1, n as i64, 20)
            .into_iter()
            .map(|t| t as f64)
            .collect();
        let (x0, x1) = if n == 1 { (0.5, 1.5) } else { (1.0, n as f64) };
        let breaks: Vec<u32> = (1..N_LEGS as u32).map(|k| k * PANEL_H).collect();
        let panels = body.split_by_breakpoints(Vec::<u32>::new(), breaks);
        for (leg, panel) in Leg::ALL.into_iter().zip(panels.iter()) {
            let last = leg.index() == N_LEGS - 1;
            let mut chart = ChartBuilder::on(panel)
                .margin_left(MARGIN)
                .margin_right(MARGIN_RIGHT)
                .margin_top(4)
                .margin_bottom(if last { MARGIN } else { 4 })
                .x_label_area_size(if last { X_LABEL_AREA } else { 0 })
                .y_label_area_size(Y_LABEL_AREA)
                .build_cartesian_2d(
                    TickedAxis::new(x0, x1, x_ticks.clone()),
                    TickedAxis::new(y0, y1, y_ticks.clone()),
                )?;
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
            let (b, a) = (2 * leg.index(), 2 * leg.index() + 1);
            let column = |j: usize| -> Vec<(f64, f64)> {
                angles_deg
                    .iter()
                    .enumerate()
                    .map(|(i, row)| ((i + 1) as f64, row[j]))
                    .collect()
            };
            for run in finite_runs(&column(b)) {
                if run.len() == 1 {
                    chart.draw_series(std::iter::once(Circle::new(
                        run[0],
                        2,
                        BETA_COLOR.filled(),
                    )))?;
                } else {
                    chart.draw_series(LineSeries::new(run, BETA_COLOR.stroke_width(2)))?;
                }
            }
            for run in finite_runs(&column(a)) {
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
        }
        Ok(())
    })
}

/// Transfer over a parameter sweep: for each value of the swept `parameter` (x axis, in
/// value order), the fraction of the rule sets that transferred, i.e. reached the goal on
/// physics without a fall (circles), and that reached the goal at all (squares), with the
/// paper's 7 of 10 as a dashed reference line. Points with a non-finite value, no rule
/// sets (`total` 0) or a count above `total` are skipped.
pub fn transfer_sweep(
    path: &Path,
    title: &str,
    parameter: &str,
    points: &[SweepPoint],
) -> Result<(), PlotError> {
    let mut valid: Vec<&SweepPoint> = points
        .iter()
        .filter(|p| {
            p.value.is_finite()
                && p.total > 0
                && p.transferred <= p.total
                && p.reached_goal <= p.total
        })
        .collect();
    valid.sort_by(|a, b| a.value.total_cmp(&b.value));
    let x_range = match (valid.first(), valid.last()) {
        (Some(first), Some(last)) => {
            let (lo, hi) = (first.value, last.value);
            // A single value still gets an axis around it, on its own scale.
            let min_span = if hi > lo {
                0.0
            } else if lo == 0.0 {
                1.0
            } else {
                0.5 * lo.abs()
            };
            let (x0, x1) = padded_range(lo, hi, min_span);
            if !(x0.is_finite() && x1.is_finite()) {
                return Err(PlotError::Input {
                    path: path.to_path_buf(),
                    what: format!("{parameter} values are too large to plot"),
                });
            }
            Some((x0, x1))
        }
        _ => None,
    };
    let fraction = |count: usize, p: &SweepPoint| count as f64 / p.total as f64;
    let transfer: Vec<(f64, f64)> = valid
        .iter()
        .map(|p| (p.value, fraction(p.transferred, p)))
        .collect();
    let reached: Vec<(f64, f64)> = valid
        .iter()
        .map(|p| (p.value, fraction(p.reached_goal, p)))
        .collect();

    render(path, (WIDTH, HEIGHT), |root| {
        let items = [
            LegendItem::new(
                "transfer (goal, no fall)",
                Swatch::Marked {
                    color: TRANSFER_COLOR,
                    marker: Marker::Circle,
                },
            ),
            LegendItem::new(
                "reached goal",
                Swatch::Marked {
                    color: REACHED_COLOR,
                    marker: Marker::Square,
                },
            ),
            LegendItem::new("paper: 7 of 10", Swatch::Dashed(REFERENCE_COLOR)),
        ];
        let body = title_and_legend(root, title, &items)?;
        let Some((x0, x1)) = x_range else {
            return no_data(&body, "no data: no sweep points");
        };
        let (x_ticks, x_decimals) = decimal_ticks(x0, x1, 8);
        let y_ticks: Vec<f64> = (0..=10).map(|k| f64::from(k) / 10.0).collect();
        // A little room below 0 and above 1 so markers there are not cut by the frame.
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickedAxis::new(x0, x1, x_ticks),
                TickedAxis::new(-0.03, 1.05, y_ticks),
            )?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc(parameter)
            .y_desc("fraction of rule sets")
            .x_label_formatter(&|x| format!("{x:.x_decimals$}"))
            .y_label_formatter(&|y| format!("{y:.1}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;

        chart.draw_series(DashedLineSeries::new(
            [(x0, PAPER_TRANSFER), (x1, PAPER_TRANSFER)],
            8,
            5,
            REFERENCE_COLOR.stroke_width(2),
        ))?;
        for (series, color) in [(&reached, REACHED_COLOR), (&transfer, TRANSFER_COLOR)] {
            if series.len() > 1 {
                chart.draw_series(LineSeries::new(
                    series.iter().copied(),
                    color.stroke_width(2),
                ))?;
            }
        }
        // Squares under circles: where both rates agree the square's rim still shows.
        chart.draw_series(reached.iter().map(|&p| {
            EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], REACHED_COLOR.filled())
        }))?;
        chart.draw_series(
            transfer
                .iter()
                .map(|&p| Circle::new(p, 4, TRANSFER_COLOR.filled())),
        )?;
        Ok(())
    })
}

/// Stability margins of the boat model against physics, one small dot per command at
/// (boat geometric margin, physics margin) in mm, with the axes drawn through 0 so the
/// quadrants show agreement (top right both stable, bottom left both unstable) and
/// disagreement (the other two). A margin > 0 counts as stable; dots are coloured by
/// agreement and the legend gives both counts. Non-finite points are skipped.
pub fn margin_scatter(path: &Path, title: &str, points: &[(f64, f64)]) -> Result<(), PlotError> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let (agree, disagree): (Vec<_>, Vec<_>) = finite
        .iter()
        .copied()
        .partition(|&(boat, physics)| (boat > 0.0) == (physics > 0.0));
    let mut bounds = Bounds::new();
    bounds.add(0.0, 0.0);
    for &(x, y) in &finite {
        bounds.add(x, y);
    }
    let (x0, x1) = padded_range(bounds.x0, bounds.x1, 2.0);
    let (y0, y1) = padded_range(bounds.y0, bounds.y1, 2.0);
    if ![x0, x1, y0, y1].iter().all(|v| v.is_finite()) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            what: "margins are too large to plot".to_string(),
        });
    }
    let agree_label = format!("agree on stability ({})", agree.len());
    let disagree_label = format!("disagree ({})", disagree.len());

    render(path, (WIDTH, HEIGHT), |root| {
        let items = [
            LegendItem::new(&agree_label, Swatch::Speck(AGREE_COLOR)),
            LegendItem::new(&disagree_label, Swatch::Speck(DISAGREE_COLOR)),
        ];
        let body = title_and_legend(root, title, &items)?;
        if finite.is_empty() {
            return no_data(&body, "no data: no finite margins");
        }
        let (x_ticks, x_decimals) = decimal_ticks(x0, x1, 10);
        let (y_ticks, y_decimals) = decimal_ticks(y0, y1, 8);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickedAxis::new(x0, x1, x_ticks),
                TickedAxis::new(y0, y1, y_ticks),
            )?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc("boat geometric margin [mm]")
            .y_desc("physics margin [mm]")
            .x_label_formatter(&|x| format!("{x:.x_decimals$}"))
            .y_label_formatter(&|y| format!("{y:.y_decimals$}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;

        // Translucent, so dense clusters read darker; disagreements on top.
        chart.draw_series(
            agree
                .iter()
                .map(|&p| Circle::new(p, 2, AGREE_COLOR.mix(0.5).filled())),
        )?;
        chart.draw_series(
            disagree
                .iter()
                .map(|&p| Circle::new(p, 2, DISAGREE_COLOR.mix(0.7).filled())),
        )?;
        // The quadrant boundaries go over the dots so they stay visible in a dense cloud.
        chart.draw_series([
            PathElement::new(vec![(x0, 0.0), (x1, 0.0)], BLACK.stroke_width(1)),
            PathElement::new(vec![(0.0, y0), (0.0, y1)], BLACK.stroke_width(1)),
        ])?;
        Ok(())
    })
}

/// Calibration of the boat model: one panel per quantity, side by side, each a scatter of
/// the measured value (y) against the boat's prediction (x) with the y = x line of a
/// perfect prediction dashed across it, and above the axes the RMS error of the
/// prediction and the number of points. Both axes of a panel share one range, from the
/// panel's own points and 0. Each panel is 600 px wide (the plot 800 to 2400 px). Non-finite
/// points are skipped.
pub fn prediction_scatter(
    path: &Path,
    title: &str,
    panels: &[PredictionPanel],
) -> Result<(), PlotError> {
    struct Prepared<'a> {
        panel: &'a PredictionPanel<'a>,
        finite: Vec<(f64, f64)>,
        range: (f64, f64),
        stats: String,
    }
    let mut prepared = Vec::with_capacity(panels.len());
    for panel in panels {
        let finite: Vec<(f64, f64)> = panel
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for &(x, y) in &finite {
            lo = lo.min(x).min(y);
            hi = hi.max(x).max(y);
        }
        let range = padded_range(lo, hi, if hi > lo { 0.0 } else { 1.0 });
        let rms = rms_error(&finite);
        if !(range.0.is_finite() && range.1.is_finite() && rms.is_finite()) {
            return Err(PlotError::Input {
                path: path.to_path_buf(),
                what: format!("{:?} values are too large to plot", panel.title),
            });
        }
        let unit = if panel.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", panel.unit)
        };
        let stats = format!("RMS error {rms:.2}{unit}, n = {}", finite.len());
        prepared.push(Prepared {
            panel,
            finite,
            range,
            stats,
        });
    }
    let width = (PREDICTION_PANEL_W as usize)
        .saturating_mul(panels.len())
        .clamp(WIDTH as usize, 2400) as u32;

    render(path, (width, HEIGHT), |root| {
        let items = [
            LegendItem::new("leg transition", Swatch::Speck(PREDICTION_COLOR)),
            LegendItem::new(
                "y = x (perfect prediction)",
                Swatch::Dashed(REFERENCE_COLOR),
            ),
        ];
        let body = title_and_legend(root, title, &items)?;
        if prepared.is_empty() {
            return no_data(&body, "no data: no panels");
        }
        let areas = body.split_evenly((1, prepared.len()));
        for (p, area) in prepared.iter().zip(areas.iter()) {
            let titled = area.titled(p.panel.title, (FONT, PANEL_TITLE_SIZE))?;
            if p.finite.is_empty() {
                no_data(&titled, "no data: no finite points")?;
                continue;
            }
            let (stats_row, plot) = titled.split_vertically(LEGEND_ROW_H);
            let (x0, x1) = p.range;
            let (ticks, decimals) = decimal_ticks(x0, x1, 6);
            let mut chart = ChartBuilder::on(&plot)
                .margin(MARGIN)
                .margin_right(MARGIN_RIGHT)
                .x_label_area_size(X_LABEL_AREA)
                .y_label_area_size(Y_LABEL_AREA)
                .build_cartesian_2d(
                    TickedAxis::new(x0, x1, ticks.clone()),
                    TickedAxis::new(x0, x1, ticks),
                )?;
            chart
                .configure_mesh()
                .max_light_lines(0)
                .bold_line_style(GRID)
                .x_desc(with_unit("boat prediction", p.panel.unit))
                .y_desc(with_unit("measured", p.panel.unit))
                .x_label_formatter(&|x| format!("{x:.decimals$}"))
                .y_label_formatter(&|y| format!("{y:.decimals$}"))
                .label_style((FONT, LABEL_SIZE))
                .axis_desc_style((FONT, DESC_SIZE))
                .draw()?;
            // The statistics sit in the top right corner, above the axes, hiding no data.
            let (range_x, _) = chart.plotting_area().get_pixel_range();
            let (px0, _) = stats_row.get_base_pixel();
            stats_row.draw_text(
                &p.stats,
                &TextStyle::from((FONT, LEGEND_TEXT_SIZE).into_font())
                    .pos(Pos::new(HPos::Right, VPos::Center)),
                (range_x.end - px0, LEGEND_ROW_H / 2),
            )?;
            // Translucent, so dense clusters read darker; the reference line goes on top.
            chart.draw_series(
                p.finite
                    .iter()
                    .map(|&q| Circle::new(q, 2, PREDICTION_COLOR.mix(0.5).filled())),
            )?;
            chart.draw_series(DashedLineSeries::new(
                [(x0, x0), (x1, x1)],
                8,
                5,
                REFERENCE_COLOR.stroke_width(2),
            ))?;
        }
        Ok(())
    })
}

/// A grouped bar chart of rates: one cluster per group on the x axis, labelled with the
/// group's label, and in it one bar per (series, value) with the value written above it.
/// A series has the same colour and place in every cluster (in order of first appearance)
/// and is named in the legend. The y axis, labelled `y_desc`, runs from 0 to 1 or to the
/// largest value if that is more. Non-finite values are skipped, and so is a series named
/// again within a group. The width grows with the number of bars, up to 2400 px.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_desc: &str,
    groups: &[ArmBar],
) -> Result<(), PlotError> {
    let mut series: Vec<&str> = Vec::new();
    for (name, _) in groups.iter().flat_map(|g| &g.values) {
        if !series.contains(&name.as_str()) {
            series.push(name);
        }
    }
    // (group index, series index, value) of each bar to draw.
    let mut bars: Vec<(usize, usize, f64)> = Vec::new();
    for (g, group) in groups.iter().enumerate() {
        let mut seen: Vec<usize> = Vec::new();
        for (name, value) in &group.values {
            let s = series
                .iter()
                .position(|n| n == name)
                .expect("every name is a series");
            if value.is_finite() && !seen.contains(&s) {
                seen.push(s);
                bars.push((g, s, *value));
            }
        }
    }
    let (lo, hi) = bars
        .iter()
        .fold((0.0f64, 1.0f64), |(lo, hi), b| (lo.min(b.2), hi.max(b.2)));
    // Headroom for the values written above (or, below 0, under) the bars.
    let (y0, y1) = (if lo < 0.0 { 1.1 * lo } else { 0.0 }, 1.1 * hi);
    if !(y0.is_finite() && y1.is_finite()) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            what: "bar values are too large to plot".to_string(),
        });
    }
    let n_groups = groups.len();
    let n_series = series.len().max(1);
    let width = n_groups
        .saturating_mul(n_series.saturating_mul(45).saturating_add(40))
        .saturating_add(150)
        .clamp(WIDTH as usize, 2400) as u32;
    let colors: Vec<RGBColor> = (0..series.len())
        .map(|s| PALETTE[s % PALETTE.len()])
        .collect();

    render(path, (width, HEIGHT), |root| {
        let items: Vec<LegendItem> = series
            .iter()
            .zip(&colors)
            .map(|(name, &color)| LegendItem::new(name, Swatch::Block(color)))
            .collect();
        let body = title_and_legend(root, title, &items)?;
        if bars.is_empty() {
            return no_data(&body, "no data: no finite bar values");
        }
        let x_ticks: Vec<f64> = (0..n_groups).map(|g| g as f64 + 0.5).collect();
        let (y_ticks, y_decimals) = decimal_ticks(lo.min(0.0), hi, 10);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickedAxis::new(0.0, n_groups as f64, x_ticks),
                TickedAxis::new(y0, y1, y_ticks),
            )?;
        let group_label = |x: &f64| -> String {
            let g = (x.floor().max(0.0) as usize).min(n_groups - 1);
            groups[g].label.clone()
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .y_desc(y_desc)
            .x_label_formatter(&group_label)
            .y_label_formatter(&|y| format!("{y:.y_decimals$}"))
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, DESC_SIZE))
            .draw()?;

        // A cluster fills the middle 80 % of its group's unit; each series has a slot in it.
        let slot = 0.8 / n_series as f64;
        let left = |g: usize, s: usize| g as f64 + 0.1 + slot * s as f64;
        chart.draw_series(bars.iter().map(|&(g, s, v)| {
            let x = left(g, s);
            Rectangle::new(
                [(x + 0.08 * slot, 0.0), (x + 0.92 * slot, v)],
                colors[s].filled(),
            )
        }))?;
        let value_style = TextStyle::from((FONT, LABEL_SIZE - 2).into_font());
        chart.draw_series(bars.iter().map(|&(g, s, v)| {
            let (dy, vpos) = if v < 0.0 {
                (3, VPos::Top)
            } else {
                (-3, VPos::Bottom)
            };
            EmptyElement::at((left(g, s) + 0.5 * slot, v))
                + Text::new(
                    format!("{v:.2}"),
                    (0, dy),
                    value_style.pos(Pos::new(HPos::Center, vpos)),
                )
        }))?;
        if lo < 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (n_groups as f64, 0.0)],
                BLACK.stroke_width(1),
            )))?;
        }
        Ok(())
    })
}

/// The root mean square of measured − predicted over `points` (0 for none), scaled by the
/// largest error first so large errors do not overflow; infinite if an error is.
fn rms_error(points: &[(f64, f64)]) -> f64 {
    let scale = points
        .iter()
        .map(|&(predicted, measured)| (measured - predicted).abs())
        .fold(0.0, f64::max);
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let mean_sq = points
        .iter()
        .map(|&(predicted, measured)| ((measured - predicted) / scale).powi(2))
        .sum::<f64>()
        / points.len() as f64;
    scale * mean_sq.sqrt()
}

/// `desc [unit]`, or `desc` alone without a unit.
fn with_unit(desc: &str, unit: &str) -> String {
    if unit.is_empty() {
        desc.to_string()
    } else {
        format!("{desc} [{unit}]")
    }
}

// ---------------------------------------------------------------------------------------
// Figs 11 and 12: shared chart of integer counts per episode.

#[derive(Clone, Copy)]
enum LineKind {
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

struct HistoryLine {
    label: &'static str,
    kind: LineKind,
    points: Vec<(i64, i64)>,
}

fn history_chart(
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

fn sorted_by_episode(episodes: &[EpisodeRecord]) -> Vec<&EpisodeRecord> {
    let mut sorted: Vec<&EpisodeRecord> = episodes.iter().collect();
    sorted.sort_by_key(|e| e.episode);
    sorted
}

fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX / 2)
}

/// Outline of a down arrow (stem and head, 20 px long) with its tip at `tip`, in pixels.
fn down_arrow(tip: (i32, i32)) -> Vec<(i32, i32)> {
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

// ---------------------------------------------------------------------------------------
// Layout helpers: title, legend row, "no data".

/// What a legend entry shows next to its label.
#[derive(Clone, Copy)]
enum Swatch {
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
}

/// Point markers of a [`Swatch::Marked`] series.
#[derive(Clone, Copy)]
enum Marker {
    Circle,
    Square,
}

struct LegendItem<'a> {
    label: &'a str,
    swatch: Swatch,
}

impl<'a> LegendItem<'a> {
    fn new(label: &'a str, swatch: Swatch) -> Self {
        LegendItem { label, swatch }
    }
}

const SWATCH_W: i32 = 30;
const SWATCH_GAP: i32 = 7;
const ITEM_GAP: i32 = 26;

/// Draws the title and a centred legend (wrapped onto as many rows as needed) and returns
/// the area left for the chart.
fn title_and_legend<'a>(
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
    }
    Ok(())
}

fn centred_text(size: u32, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
        .color(color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

/// A framed empty panel saying why there is nothing to show.
fn no_data(area: &Area, message: &str) -> DrawResult {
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

// ---------------------------------------------------------------------------------------
// Ranges and ticks.

struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    fn new() -> Self {
        Bounds {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }

    fn add(&mut self, x: f64, y: f64) {
        self.x0 = self.x0.min(x);
        self.x1 = self.x1.max(x);
        self.y0 = self.y0.min(y);
        self.y1 = self.y1.max(y);
    }
}

/// A linear f64 axis with tick marks exactly where asked: whole steps, or row centres for
/// the leg names. (plotters' own `with_key_points` on f64 loses its label formatting.)
#[derive(Clone)]
struct TickedAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickedAxis {
    fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Self {
        TickedAxis {
            inner: (lo..hi).into(),
            ticks,
        }
    }

    /// `lo..hi` with at most about `max_ticks` whole-number ticks.
    fn integers(lo: i64, hi: i64, max_ticks: usize) -> Self {
        let ticks = integer_ticks(lo, hi, max_ticks)
            .into_iter()
            .map(|t| t as f64)
            .collect();
        TickedAxis::new(lo as f64, hi as f64, ticks)
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// The maximal runs of consecutive finite points: lines break where a point is missing.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|p| !(p.0.is_finite() && p.1.is_finite()))
        .filter(|run| !run.is_empty())
        .map(<[(f64, f64)]>::to_vec)
        .collect()
}

/// `lo..hi` widened by 8 % on each side and to at least `min_span`.
fn padded_range(lo: f64, hi: f64, min_span: f64) -> (f64, f64) {
    let pad = 0.08 * (hi - lo);
    let (mut a, mut b) = (lo - pad, hi + pad);
    if b - a < min_span {
        let c = 0.5 * (a + b);
        a = c - 0.5 * min_span;
        b = c + 0.5 * min_span;
    }
    (a, b)
}

/// A tick step from `mantissas` × 10^k giving at most `max_ticks` ticks over `span`.
fn nice_step(span: f64, max_ticks: usize, mantissas: &[f64]) -> f64 {
    let raw = span / max_ticks.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    mantissas
        .iter()
        .chain(&[10.0])
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// Whole-number ticks within `lo..=hi`, at most about `max_ticks`, on multiples of a 1-2-5
/// step; `lo` itself when no multiple falls inside.
fn integer_ticks(lo: i64, hi: i64, max_ticks: usize) -> Vec<i64> {
    let step = (nice_step((hi - lo) as f64, max_ticks, &[1.0, 2.0, 5.0]) as i64).max(1);
    let first = lo.saturating_add(step - 1).div_euclid(step) * step;
    let ticks: Vec<i64> = std::iter::successors(Some(first), |t| t.checked_add(step))
        .take_while(|t| *t <= hi)
        .collect();
    if ticks.is_empty() {
        vec![lo]
    } else {
        ticks
    }
}

/// Ticks on multiples of a 1-2-2.5-5 step within `lo..=hi`, about `max_ticks` of them.
fn nice_ticks_f64(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    let step = nice_step(hi - lo, max_ticks, &[1.0, 2.0, 2.5, 5.0]);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// [`nice_ticks_f64`] over `lo..=hi` and the number of decimals that prints them exactly.
fn decimal_ticks(lo: f64, hi: f64, max_ticks: usize) -> (Vec<f64>, usize) {
    let step = nice_step(hi - lo, max_ticks, &[1.0, 2.0, 2.5, 5.0]);
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.abs()
        })
        .unwrap_or(9) as usize;
    (nice_ticks_f64(lo, hi, max_ticks), decimals)
}

fn action_color(action: LegAction) -> RGBColor {
    ACTION_COLORS[usize::from(action.code() - 1)]
}

// ---------------------------------------------------------------------------------------
// Rendering and atomic writing.

/// Renders into memory with `draw`, then writes the SVG atomically.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<(), PlotError> {
    let render_err = |e: Box<dyn StdError>| PlotError::Render {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| render_err(e.into()))?;
        draw(&root).map_err(render_err)?;
        root.present().map_err(|e| render_err(e.into()))?;
    }
    write_atomic(path, svg.as_bytes())
}

/// Writes through a temporary file in the same directory and renames it over `path`, so
/// readers see the old file or the complete new one, never a partial one.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let write_err = |source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".plot-")
        .suffix(".svg.tmp")
        .tempfile_in(dir)
        .map_err(write_err)?;
    tmp.write_all(bytes).map_err(write_err)?;
    tmp.as_file().sync_all().map_err(write_err)?;
    // Temporary files are created 0600; a plot is an ordinary, shareable output.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(write_err)?;
    }
    tmp.persist(path).map_err(|e| write_err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episodes(n: usize) -> Vec<EpisodeRecord> {
        (1..=n)
            .map(|i| {
                let steps = if i % 3 == 0 {
                    500
                } else {
                    500 - 4 * i.min(100)
                };
                EpisodeRecord {
                    episode: i,
                    steps,
                    reached_goal: steps < 500,
                    rewards: u32::from(steps < 500),
                    sub_rewards: (steps / 3) as u32,
                    punishments: (steps / 2).saturating_sub(i) as u32,
                    falls: (i % 5) as u32,
                    rules: 20 + 3 * i,
                    definite_generated: (30 - i.min(30)) as u32,
                    generalized_generated: (i % 7) as u32,
                }
            })
            .collect()
    }

    fn commands(n: usize) -> Vec<Command> {
        // A tetrapod-like wave: each leg cycles 1 2 3 4 with a phase by leg.
        (0..n)
            .map(|s| {
                let mut legs = [LegAction::ForwardDown; N_LEGS];
                for (i, slot) in legs.iter_mut().enumerate() {
                    *slot = LegAction::ALL[(s + i * 3) % 4];
                }
                Command(legs)
            })
            .collect()
    }

    fn read(path: &Path) -> String {
        std::fs::read_to_string(path).expect("plot written")
    }

    /// The contents of the SVG's `<text>` elements, in document order.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .map(|t| {
                let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
                body.trim().to_string()
            })
            .collect()
    }

    /// A complete SVG with a `<text>` element reading exactly each of `labels`.
    fn assert_svg(svg: &str, labels: &[&str]) {
        assert!(
            svg.starts_with("<svg"),
            "not an SVG: {}",
            &svg[..svg.len().min(80)]
        );
        assert!(svg.trim_end().ends_with("</svg>"), "SVG not closed");
        let texts = texts(svg);
        for l in labels {
            assert!(
                texts.iter().any(|t| t == l),
                "SVG has no text {l:?}; texts: {texts:?}"
            );
        }
    }

    #[test]
    fn learning_history_has_title_legend_axes_and_goal_arrows() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig11.svg");
        let eps = episodes(90);
        learning_history(&p, "Learning history run 6", &eps).unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Learning history run 6",
                "punishments",
                "sub-rewards",
                "steps",
                "goal reached",
                "episode",
            ],
        );
        // One arrow head per goal episode, plus the legend's.
        let goals = eps.iter().filter(|e| e.reached_goal).count();
        assert!(goals > 0);
        let heads = svg.matches("<polygon").count();
        assert_eq!(heads, goals + 1, "arrow heads");
        // Dotted punishments are drawn as many small dots.
        assert!(svg.matches("<circle").count() > 100);
    }

    #[test]
    fn rule_history_has_title_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig12.svg");
        rule_history(&p, "Rule reproduction", &episodes(40)).unwrap();
        assert_svg(
            &read(&p),
            &[
                "Rule reproduction",
                "rules (total)",
                "definite rules generated",
                "generalized rules generated",
            ],
        );
    }

    #[test]
    fn gait_diagram_labels_every_leg_and_code() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig13.svg");
        gait_diagram(&p, "Leg action history", &commands(40)).unwrap();
        let svg = read(&p);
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
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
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
        let dir = tempfile::tempdir().unwrap();
        let width = |n: usize| -> u32 {
            let p = dir.path().join(format!("g{n}.svg"));
            gait_diagram(&p, "g", &commands(n)).unwrap();
            let svg = read(&p);
            let w = svg.split("width=\"").nth(1).unwrap();
            w[..w.find('"').unwrap()].parse().unwrap()
        };
        assert_eq!(width(10), WIDTH);
        assert!(width(150) > WIDTH);
        assert_eq!(width(5000), 2400);
    }

    #[test]
    fn trajectories_draw_each_label_the_light_and_the_goal() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig10.svg");
        let run = |label: &str, k: f64| Trajectory {
            label: label.to_string(),
            points: (0..60)
                .map(|i| {
                    let t = f64::from(i) / 59.0;
                    (1.8 * t, 0.9 * t + k * (3.0 * t).sin())
                })
                .collect(),
        };
        trajectories(
            &p,
            "Trajectory at episode 90",
            &[run("run 6", 0.2), run("run 9", -0.2)],
            (2.0, 1.0),
            0.25,
        )
        .unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Trajectory at episode 90",
                "run 6",
                "run 9",
                "light",
                "goal area",
                "x [m]",
            ],
        );
    }

    #[test]
    fn trajectory_nan_points_break_the_line_without_panicking() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("nan.svg");
        let t = Trajectory {
            label: "gappy".into(),
            points: vec![
                (f64::NAN, 0.0),
                (0.0, 0.0),
                (0.1, 0.1),
                (f64::NAN, f64::NAN),
                (0.2, 0.1),
                (0.3, f64::INFINITY),
                (0.4, 0.2),
                (0.5, 0.3),
            ],
        };
        let all_nan = Trajectory {
            label: "lost".into(),
            points: vec![(f64::NAN, f64::NAN); 3],
        };
        trajectories(&p, "nan", &[t, all_nan], (1.0, 1.0), 0.2).unwrap();
        let svg = read(&p);
        assert_svg(&svg, &["gappy", "lost"]);
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "non-finite value leaked into the SVG"
        );
        // Runs: [(0,0),(0.1,0.1)] and [(0.4,0.2),(0.5,0.3)] are lines, (0.2,0.1) a dot.
        assert_eq!(
            finite_runs(&[(0.0, 0.0), (f64::NAN, 1.0), (1.0, 1.0)]).len(),
            2
        );
    }

    #[test]
    fn trajectories_reject_a_bad_light_or_goal_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.svg");
        let e = trajectories(&p, "t", &[], (f64::NAN, 0.0), 0.2).unwrap_err();
        assert!(
            e.to_string().contains("bad.svg") && e.to_string().contains("light"),
            "{e}"
        );
        let e = trajectories(&p, "t", &[], (0.0, 0.0), -1.0).unwrap_err();
        assert!(e.to_string().contains("goal radius"), "{e}");
        assert!(!p.exists());
    }

    #[test]
    fn leg_angles_has_a_panel_per_leg() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig15.svg");
        let mut rows: Vec<[f64; N_JOINTS]> =
            commands(60).iter().map(Command::joint_angles_deg).collect();
        rows[10][0] = f64::NAN;
        leg_angles(&p, "Leg angle history", &rows).unwrap();
        let svg = read(&p);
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

    /// The `<tag …/>` elements of an SVG, each as its attribute text.
    fn elements<'a>(svg: &'a str, tag: &str) -> Vec<&'a str> {
        svg.split(&format!("<{tag} "))
            .skip(1)
            .map(|t| &t[..t.find("/>").unwrap()])
            .collect()
    }

    /// The value of attribute `name` of an element from [`elements`].
    fn attr<'a>(element: &'a str, name: &str) -> &'a str {
        let key = format!("{name}=\"");
        let (at, _) = element
            .match_indices(&key)
            .find(|&(i, _)| i == 0 || element.as_bytes()[i - 1] == b' ')
            .unwrap_or_else(|| panic!("no {name} in {element}"));
        let rest = &element[at + key.len()..];
        &rest[..rest.find('"').unwrap()]
    }

    fn hex(c: RGBColor) -> String {
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }

    /// The filled circles of `color` and radius `r`, as pixel centres in document order.
    fn circles(svg: &str, color: RGBColor, r: u32) -> Vec<(i32, i32)> {
        elements(svg, "circle")
            .into_iter()
            .filter(|c| attr(c, "fill") == hex(color) && attr(c, "r") == r.to_string())
            .map(|c| {
                (
                    attr(c, "cx").parse().unwrap(),
                    attr(c, "cy").parse().unwrap(),
                )
            })
            .collect()
    }

    /// The polylines stroked in `color`, as their pixel points.
    fn polylines(svg: &str, color: RGBColor) -> Vec<Vec<(i32, i32)>> {
        elements(svg, "polyline")
            .into_iter()
            .filter(|l| attr(l, "stroke") == hex(color))
            .map(|l| {
                attr(l, "points")
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    fn sweep_point(value: f64, transferred: usize, reached_goal: usize) -> SweepPoint {
        SweepPoint {
            value,
            transferred,
            total: 10,
            reached_goal,
        }
    }

    #[test]
    fn transfer_sweep_plots_both_rates_in_value_order_with_the_paper_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sweep.svg");
        // Given out of order; sorted by value the transfer rate rises.
        let points = [
            sweep_point(0.9, 7, 8),
            sweep_point(0.3, 2, 3),
            sweep_point(1.2, 9, 10),
            sweep_point(0.6, 5, 5),
        ];
        transfer_sweep(&p, "Transfer over friction", "friction μ", &points).unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Transfer over friction",
                "transfer (goal, no fall)",
                "reached goal",
                "paper: 7 of 10",
                "friction μ",
                "fraction of rule sets",
                "0.0",
                "1.0",
                "1.2",
            ],
        );
        // One circle per point after the legend's, left to right and rising.
        let marks = circles(&svg, TRANSFER_COLOR, 4);
        assert_eq!(marks.len(), points.len() + 1, "transfer markers");
        let data = &marks[1..];
        assert!(
            data.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 > w[1].1),
            "not in value order: {data:?}"
        );
        // The line through them has the same points, in the same order.
        let line = polylines(&svg, TRANSFER_COLOR)
            .into_iter()
            .max_by_key(Vec::len)
            .unwrap();
        assert_eq!(line, data);
        // The point at 7 of 10 sits on the reference line, which spans the plot.
        let at_07 = data[2].1;
        let reference = polylines(&svg, REFERENCE_COLOR);
        let on_line: Vec<_> = reference
            .iter()
            .filter(|l| l.iter().all(|q| q.1 == at_07))
            .collect();
        assert!(on_line.len() > 10, "no dashed line at 0.7: {reference:?}");
        let xs = on_line.iter().flat_map(|l| l.iter().map(|q| q.0));
        let (min_x, max_x) = xs.fold((i32::MAX, i32::MIN), |(a, b), x| (a.min(x), b.max(x)));
        assert!(min_x < data[0].0 && max_x > data[3].0);
        // The reached-goal squares: 8 of 10 at 0.9 is above 7 of 10.
        let squares = elements(&svg, "rect")
            .into_iter()
            .filter(|r| attr(r, "fill") == hex(REACHED_COLOR))
            .count();
        assert_eq!(squares, points.len() + 1, "reached-goal markers");
    }

    #[test]
    fn transfer_sweep_skips_bad_points_and_a_single_point_gets_an_axis() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let bad = [
            sweep_point(f64::NAN, 3, 4),
            sweep_point(f64::INFINITY, 3, 4),
            sweep_point(f64::NEG_INFINITY, 3, 4),
            sweep_point(0.5, 11, 11),
            sweep_point(0.5, 1, 12),
            SweepPoint {
                value: 0.5,
                transferred: 0,
                total: 0,
                reached_goal: 0,
            },
        ];
        transfer_sweep(&d.join("a.svg"), "empty sweep", "mass", &[]).unwrap();
        transfer_sweep(&d.join("b.svg"), "bad sweep", "mass", &bad).unwrap();
        for (f, title) in [("a", "empty sweep"), ("b", "bad sweep")] {
            let svg = read(&d.join(format!("{f}.svg")));
            assert_svg(&svg, &[title, "transfer (goal, no fall)", "paper: 7 of 10"]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{f}: no 'no data' note"
            );
        }

        let mut one = bad.to_vec();
        one.push(sweep_point(0.8, 7, 9));
        transfer_sweep(&d.join("c.svg"), "one", "stiffness", &one).unwrap();
        let svg = read(&d.join("c.svg"));
        assert_svg(&svg, &["one", "stiffness"]);
        assert!(
            texts(&svg).iter().any(|t| t.parse::<f64>() == Ok(0.8)),
            "no tick at the single value"
        );
        assert!(!texts(&svg).iter().any(|t| t.starts_with("no data")));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        assert_eq!(circles(&svg, TRANSFER_COLOR, 4).len(), 2);
        transfer_sweep(
            &d.join("z.svg"),
            "zero",
            "offset",
            &[sweep_point(0.0, 0, 0)],
        )
        .unwrap();
        let svg = read(&d.join("z.svg"));
        assert_svg(&svg, &["zero", "offset"]);
        assert_eq!(circles(&svg, TRANSFER_COLOR, 4).len(), 2);
    }

    #[test]
    fn margin_scatter_draws_every_finite_point_coloured_by_agreement() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("margins.svg");
        let mut points: Vec<(f64, f64)> = (0..3000)
            .map(|i| {
                let boat = f64::from((i * 37) % 200) * 0.4 - 30.0;
                let physics = 0.8 * boat + f64::from((i * 13) % 40) * 0.5 - 10.0;
                (boat, physics)
            })
            .collect();
        points.push((f64::NAN, 1.0));
        points.push((1.0, f64::INFINITY));
        let finite: Vec<_> = points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let agree = finite.iter().filter(|p| (p.0 > 0.0) == (p.1 > 0.0)).count();
        let disagree = finite.len() - agree;
        assert!(agree > 0 && disagree > 0);
        margin_scatter(&p, "Boat vs physics margins", &points).unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Boat vs physics margins",
                "boat geometric margin [mm]",
                "physics margin [mm]",
                &format!("agree on stability ({agree})"),
                &format!("disagree ({disagree})"),
                "0",
            ],
        );
        // One small dot per finite point, plus the two legend dots.
        assert_eq!(svg.matches("<circle").count(), finite.len() + 2);
        assert_eq!(
            circles(&svg, AGREE_COLOR, 2).len() + circles(&svg, DISAGREE_COLOR, 2).len(),
            finite.len()
        );
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn margin_scatter_draws_the_axes_through_zero() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("axes.svg");
        // All three agree (0 counts as unstable); the last is drawn at the origin.
        margin_scatter(&p, "axes", &[(12.0, 8.0), (-5.0, -20.0), (0.0, 0.0)]).unwrap();
        let svg = read(&p);
        assert_svg(&svg, &["agree on stability (3)", "disagree (0)"]);
        let dots = circles(&svg, AGREE_COLOR, 2);
        assert_eq!(dots.len(), 3);
        let (ox, oy) = dots[2];
        let lines = polylines(&svg, BLACK);
        let horizontal = lines
            .iter()
            .any(|l| l.len() == 2 && l[0].1 == oy && l[1].1 == oy && l[0].0 < ox && ox < l[1].0);
        let vertical = lines
            .iter()
            .any(|l| l.len() == 2 && l[0].0 == ox && l[1].0 == ox && l[0].1 != l[1].1);
        assert!(
            horizontal && vertical,
            "no axes through {ox},{oy}: {lines:?}"
        );
        // A quadrant in each direction: the other two dots are up right and down left.
        assert!(dots[0].0 > ox && dots[0].1 < oy && dots[1].0 < ox && dots[1].1 > oy);
    }

    #[test]
    fn margin_scatter_without_finite_points_says_no_data() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        margin_scatter(&d.join("a.svg"), "no margins", &[]).unwrap();
        margin_scatter(
            &d.join("b.svg"),
            "nan margins",
            &[
                (f64::NAN, 0.0),
                (0.0, f64::NEG_INFINITY),
                (f64::INFINITY, 1.0),
            ],
        )
        .unwrap();
        for (f, title) in [("a", "no margins"), ("b", "nan margins")] {
            let svg = read(&d.join(format!("{f}.svg")));
            assert_svg(&svg, &[title, "agree on stability (0)"]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{f}: no 'no data' note"
            );
        }
        let e = margin_scatter(&d.join("c.svg"), "huge", &[(f64::MAX, -f64::MAX)]).unwrap_err();
        assert!(e.to_string().contains("c.svg"), "{e}");
        assert!(!d.join("c.svg").exists());
    }

    fn calibration_panels<'a>(
        forward: &'a [(f64, f64)],
        rotation: &'a [(f64, f64)],
    ) -> [PredictionPanel<'a>; 2] {
        [
            PredictionPanel {
                title: "forward displacement",
                unit: "cm",
                points: forward,
            },
            PredictionPanel {
                title: "rotation",
                unit: "deg",
                points: rotation,
            },
        ]
    }

    fn svg_width(svg: &str) -> u32 {
        let w = svg.split("width=\"").nth(1).unwrap();
        w[..w.find('"').unwrap()].parse().unwrap()
    }

    #[test]
    fn prediction_scatter_draws_each_panel_with_its_rms_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("calibration.svg");
        // Errors 1 and 0: RMS √½ = 0.71. Errors −3, 0 and 1 of the finite three: √(10/3).
        let forward = [(1.0, 2.0), (2.0, 2.0)];
        let rotation = [
            (10.0, 7.0),
            (-5.0, -5.0),
            (0.0, 1.0),
            (f64::NAN, 3.0),
            (2.0, f64::INFINITY),
        ];
        let panels = calibration_panels(&forward, &rotation);
        prediction_scatter(&p, "Boat calibration", &panels).unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Boat calibration",
                "leg transition",
                "y = x (perfect prediction)",
                "forward displacement",
                "rotation",
                "boat prediction [cm]",
                "measured [cm]",
                "boat prediction [deg]",
                "measured [deg]",
                "RMS error 0.71 cm, n = 2",
                "RMS error 1.83 deg, n = 3",
                "0",
            ],
        );
        assert_eq!(svg_width(&svg), 2 * PREDICTION_PANEL_W);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // One translucent speck per finite point (the legend's is larger).
        assert_eq!(circles(&svg, PREDICTION_COLOR, 2).len(), 5);
        // Every dash of the reference line lies on one rising diagonal per panel.
        let dashes = polylines(&svg, REFERENCE_COLOR);
        let diagonal: Vec<_> = dashes
            .iter()
            .filter(|l| l.len() == 2 && l[1].0 > l[0].0 && l[1].1 < l[0].1)
            .collect();
        assert!(diagonal.len() > 20, "no y = x line: {dashes:?}");
        // Signed pixel distance of a dot below the y = x line of its panel (the half of
        // the plot it is in): (1, 2) is above the forward line, (-5, -5) on the rotation one.
        let half = svg_width(&svg) as i32 / 2;
        let below_line = |(x, y): (i32, i32)| -> f64 {
            let ends: Vec<(i32, i32)> = diagonal
                .iter()
                .flat_map(|l| l.iter().copied())
                .filter(|q| (q.0 < half) == (x < half))
                .collect();
            let a = *ends.iter().min().unwrap();
            let b = *ends.iter().max().unwrap();
            let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
            (dx * f64::from(y - a.1) - dy * f64::from(x - a.0)) / dx.hypot(dy)
        };
        let dots = circles(&svg, PREDICTION_COLOR, 2);
        assert!(dots[0].1 == dots[1].1 && dots[0].0 < dots[1].0, "{dots:?}");
        assert!(below_line(dots[0]) < -10.0 && below_line(dots[1]).abs() <= 1.5);
        assert!(dots[3].0 > half && below_line(dots[3]).abs() <= 1.5);
        assert_eq!(rms_error(&[(1.0, 2.0), (2.0, 2.0)]), 0.5f64.sqrt());
        assert_eq!(rms_error(&[]), 0.0);
        assert_eq!(rms_error(&[(f64::MAX, -f64::MAX)]), f64::INFINITY);
    }

    #[test]
    fn prediction_scatter_without_finite_points_says_no_data() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        prediction_scatter(&d.join("a.svg"), "no panels", &[]).unwrap();
        let svg = read(&d.join("a.svg"));
        assert_svg(&svg, &["no panels", "no data: no panels"]);
        assert_eq!(svg_width(&svg), WIDTH);

        // One empty and one all-NaN panel next to a single point at the origin.
        let nan = [(f64::NAN, 1.0), (0.0, f64::NEG_INFINITY)];
        let mut panels = calibration_panels(&[], &nan).to_vec();
        panels.push(PredictionPanel {
            title: "origin",
            unit: "",
            points: &[(0.0, 0.0)],
        });
        prediction_scatter(&d.join("b.svg"), "sparse", &panels).unwrap();
        let svg = read(&d.join("b.svg"));
        assert_svg(
            &svg,
            &[
                "sparse",
                "forward displacement",
                "rotation",
                "origin",
                "RMS error 0.00, n = 1",
                "boat prediction",
                "measured",
            ],
        );
        let notes = texts(&svg)
            .iter()
            .filter(|t| *t == "no data: no finite points")
            .count();
        assert_eq!(notes, 2);
        assert_eq!(circles(&svg, PREDICTION_COLOR, 2).len(), 1);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));

        let huge = [(f64::MAX, -f64::MAX)];
        let e = prediction_scatter(&d.join("c.svg"), "huge", &calibration_panels(&huge, &[]))
            .unwrap_err();
        assert!(
            e.to_string().contains("c.svg") && e.to_string().contains("forward"),
            "{e}"
        );
        assert!(!d.join("c.svg").exists());
    }

    fn arms(noise: f64) -> Vec<ArmBar> {
        let arm = |label: &str, values: &[(&str, f64)]| ArmBar {
            label: label.to_string(),
            values: values.iter().map(|&(n, v)| (n.to_string(), v)).collect(),
        };
        vec![
            arm(
                "paper",
                &[("nominal robot", 0.7), ("perturbed family", 0.5)],
            ),
            arm(
                "calibrated",
                &[("nominal robot", 0.1), ("perturbed family", 0.05)],
            ),
            arm(
                "calibrated + noise",
                &[("perturbed family", f64::NAN), ("nominal robot", noise)],
            ),
        ]
    }

    /// The filled rectangles of `color` as (x, y, width, height) in pixels.
    fn bars(svg: &str, color: RGBColor) -> Vec<(i32, i32, i32, i32)> {
        elements(svg, "rect")
            .into_iter()
            .filter(|r| attr(r, "fill") == hex(color))
            .map(|r| {
                let n = |k: &str| attr(r, k).parse::<i32>().unwrap();
                (n("x"), n("y"), n("width"), n("height"))
            })
            .collect()
    }

    #[test]
    fn grouped_bars_draw_a_labelled_bar_per_value_in_series_colours() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("arms.svg");
        grouped_bars(&p, "Transfer by arm", "transfer rate", &arms(1.0)).unwrap();
        let svg = read(&p);
        assert_svg(
            &svg,
            &[
                "Transfer by arm",
                "nominal robot",
                "perturbed family",
                "paper",
                "calibrated",
                "calibrated + noise",
                "transfer rate",
                "0.70",
                "0.50",
                "0.10",
                "0.05",
                "1.00",
                "0.0",
                "1.0",
            ],
        );
        assert!(!svg.contains("NaN"));
        // The first bar of each colour is its legend box; the NaN bar is not drawn.
        let nominal = bars(&svg, PALETTE[0]);
        let perturbed = bars(&svg, PALETTE[1]);
        assert_eq!((nominal.len(), perturbed.len()), (4, 3));
        let (nominal, perturbed) = (&nominal[1..], &perturbed[1..]);
        // Left to right by group, each nominal bar left of its group's perturbed one.
        assert!(nominal.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(nominal[0].0 < perturbed[0].0 && perturbed[0].0 < nominal[1].0);
        assert!(nominal[1].0 < perturbed[1].0 && perturbed[1].0 < nominal[2].0);
        // All bars equally wide and standing on one baseline, heights in value order.
        let bottom = |b: &(i32, i32, i32, i32)| b.1 + b.3;
        assert!(nominal
            .iter()
            .chain(perturbed)
            .all(|b| (b.2 - nominal[0].2).abs() <= 1));
        assert!(nominal
            .iter()
            .chain(perturbed)
            .all(|b| (bottom(b) - bottom(&nominal[0])).abs() <= 1));
        let h = |b: &(i32, i32, i32, i32)| b.3;
        assert!(h(&nominal[2]) > h(&nominal[0]) && h(&nominal[0]) > h(&perturbed[0]));
        assert!(h(&perturbed[0]) > h(&nominal[1]) && h(&nominal[1]) > h(&perturbed[1]));

        // A rate above 1 stretches the axis to it.
        let q = dir.path().join("over.svg");
        grouped_bars(&q, "over", "rate", &arms(1.6)).unwrap();
        assert_svg(&read(&q), &["1.60", "1.6"]);
    }

    #[test]
    fn grouped_bars_without_finite_values_say_no_data() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        grouped_bars(&d.join("a.svg"), "no arms", "rate", &[]).unwrap();
        let nan = [ArmBar {
            label: "paper".into(),
            values: vec![
                ("nominal robot".into(), f64::NAN),
                ("perturbed family".into(), f64::INFINITY),
            ],
        }];
        grouped_bars(&d.join("b.svg"), "nan arms", "rate", &nan).unwrap();
        for (f, title) in [("a", "no arms"), ("b", "nan arms")] {
            let svg = read(&d.join(format!("{f}.svg")));
            assert_svg(&svg, &[title, "no data: no finite bar values"]);
            assert!(!svg.contains("NaN") && !svg.contains("inf"));
        }
        assert_svg(
            &read(&d.join("b.svg")),
            &["nominal robot", "perturbed family"],
        );
        let huge = [ArmBar {
            label: "huge".into(),
            values: vec![("x".into(), f64::MAX)],
        }];
        let e = grouped_bars(&d.join("c.svg"), "huge", "rate", &huge).unwrap_err();
        assert!(e.to_string().contains("c.svg"), "{e}");
        assert!(!d.join("c.svg").exists());
    }

    #[test]
    fn calibration_plots_into_a_missing_directory_are_write_errors_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/calibration.svg");
        let forward = [(1.0, 2.0)];
        let e = prediction_scatter(&p, "t", &calibration_panels(&forward, &[])).unwrap_err();
        assert!(matches!(e, PlotError::Write { .. }), "{e:?}");
        assert!(e.to_string().contains("no/such/dir/calibration.svg"), "{e}");
        let q = dir.path().join("no/such/dir/arms.svg");
        let e = grouped_bars(&q, "t", "rate", &arms(0.5)).unwrap_err();
        assert!(matches!(e, PlotError::Write { .. }), "{e:?}");
        assert!(e.to_string().contains("no/such/dir/arms.svg"), "{e}");
        assert!(!p.exists() && !q.exists());
    }

    #[test]
    fn empty_inputs_give_no_data_plots() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        learning_history(&d.join("a.svg"), "empty 11", &[]).unwrap();
        rule_history(&d.join("b.svg"), "empty 12", &[]).unwrap();
        gait_diagram(&d.join("c.svg"), "empty 13", &[]).unwrap();
        trajectories(&d.join("d.svg"), "empty 10", &[], (0.0, 0.0), 0.0).unwrap();
        leg_angles(&d.join("e.svg"), "empty 15", &[]).unwrap();
        leg_angles(&d.join("f.svg"), "all nan", &[[f64::NAN; N_JOINTS]; 4]).unwrap();
        for (f, title) in [
            ("a", "empty 11"),
            ("b", "empty 12"),
            ("c", "empty 13"),
            ("d", "empty 10"),
            ("e", "empty 15"),
            ("f", "all nan"),
        ] {
            let svg = read(&d.join(format!("{f}.svg")));
            assert_svg(&svg, &[title]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{f}: no 'no data' note"
            );
        }
    }

    #[test]
    fn single_records_and_steps_do_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let one = episodes(1);
        learning_history(&d.join("a.svg"), "one", &one).unwrap();
        rule_history(&d.join("b.svg"), "one", &one).unwrap();
        let mut zero = one[0].clone();
        zero.episode = 0;
        zero.steps = 0;
        zero.punishments = 0;
        zero.sub_rewards = 0;
        learning_history(&d.join("z.svg"), "zero", &[zero]).unwrap();
        gait_diagram(&d.join("c.svg"), "one", &commands(1)).unwrap();
        leg_angles(
            &d.join("e.svg"),
            "one",
            &[Command::STANDING.joint_angles_deg()],
        )
        .unwrap();
        let still = Trajectory {
            label: "still".into(),
            points: vec![(0.0, 0.0); 5],
        };
        trajectories(&d.join("f.svg"), "one", &[still], (0.0, 0.0), 0.0).unwrap();
        assert_svg(&read(&d.join("f.svg")), &["still"]);
    }

    #[test]
    fn same_input_gives_byte_identical_svg() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let eps = episodes(50);
        let cmds = commands(80);
        let angles: Vec<[f64; N_JOINTS]> = cmds.iter().map(Command::joint_angles_deg).collect();
        let traj = [Trajectory {
            label: "r".into(),
            points: (0..50)
                .map(|i| (0.01 * f64::from(i), (0.1 * f64::from(i)).sin()))
                .collect(),
        }];
        let sweep = [sweep_point(2.0, 6, 8), sweep_point(1.0, 3, 4)];
        let margins: Vec<(f64, f64)> = (0..200)
            .map(|i| (f64::from(i) * 0.3 - 20.0, (f64::from(i) * 0.1).sin() * 15.0))
            .collect();
        let draw_all = |tag: &str| {
            learning_history(&d.join(format!("h{tag}.svg")), "h", &eps).unwrap();
            rule_history(&d.join(format!("r{tag}.svg")), "r", &eps).unwrap();
            gait_diagram(&d.join(format!("g{tag}.svg")), "g", &cmds).unwrap();
            trajectories(&d.join(format!("t{tag}.svg")), "t", &traj, (0.5, 0.5), 0.1).unwrap();
            leg_angles(&d.join(format!("a{tag}.svg")), "a", &angles).unwrap();
            transfer_sweep(&d.join(format!("s{tag}.svg")), "s", "p", &sweep).unwrap();
            margin_scatter(&d.join(format!("m{tag}.svg")), "m", &margins).unwrap();
            let panels = calibration_panels(&margins[..100], &margins[100..]);
            prediction_scatter(&d.join(format!("p{tag}.svg")), "p", &panels).unwrap();
            grouped_bars(&d.join(format!("b{tag}.svg")), "b", "y", &arms(0.4)).unwrap();
        };
        draw_all("1");
        draw_all("2");
        for f in ["h", "r", "g", "t", "a", "s", "m", "p", "b"] {
            let a = std::fs::read(d.join(format!("{f}1.svg"))).unwrap();
            let b = std::fs::read(d.join(format!("{f}2.svg"))).unwrap();
            assert!(!a.is_empty());
            assert!(a == b, "{f}: outputs differ");
        }
        // And different input gives a different file, so the comparison can fail.
        learning_history(&d.join("h3.svg"), "h", &eps[..49]).unwrap();
        assert_ne!(
            std::fs::read(d.join("h1.svg")).unwrap(),
            std::fs::read(d.join("h3.svg")).unwrap()
        );
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path_and_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/fig11.svg");
        let e = learning_history(&p, "t", &episodes(3)).unwrap_err();
        assert!(matches!(e, PlotError::Write { .. }), "{e:?}");
        assert!(e.to_string().contains("no/such/dir/fig11.svg"), "{e}");
        assert!(!p.exists());
    }

    #[test]
    fn rewriting_replaces_the_file_and_leaves_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig.svg");
        std::fs::write(&p, "old").unwrap();
        rule_history(&p, "new title", &episodes(5)).unwrap();
        assert_svg(&read(&p), &["new title"]);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("fig.svg")]);
    }

    #[test]
    fn ticks_are_whole_and_bounded() {
        assert_eq!(integer_ticks(1, 1, 20), vec![1]);
        assert_eq!(integer_ticks(1, 5, 20), vec![1, 2, 3, 4, 5]);
        let t = integer_ticks(1, 500, 20);
        assert!(
            t.len() <= 21 && t[0] == 50 && *t.last().unwrap() == 500,
            "{t:?}"
        );
        let f = nice_ticks_f64(-45.0, 45.0, 4);
        assert_eq!(f, vec![-25.0, 0.0, 25.0]);
    }
}
