//! Test helpers: reading the texts and elements of an SVG, and the inputs the figures'
//! tests draw.

use plotters::style::RGBColor;

use gaitlab_core::action::{Command, LegAction, N_LEGS};
use gaitlab_core::history::EpisodeRecord;

use crate::{ArmBar, PredictionPanel, SweepPoint};

pub(crate) fn episodes(n: usize) -> Vec<EpisodeRecord> {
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

pub(crate) fn commands(n: usize) -> Vec<Command> {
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

pub(crate) fn sweep_point(value: f64, transferred: usize, reached_goal: usize) -> SweepPoint {
    SweepPoint {
        value,
        transferred,
        total: 10,
        reached_goal,
    }
}

pub(crate) fn calibration_panels<'a>(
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

pub(crate) fn arms(noise: f64) -> Vec<ArmBar> {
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

/// The contents of the SVG's `<text>` elements, in document order.
pub(crate) fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
            body.trim().to_string()
        })
        .collect()
}

/// A complete SVG with a `<text>` element reading exactly each of `labels`.
pub(crate) fn assert_svg(svg: &str, labels: &[&str]) {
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

/// The `<tag …/>` elements of an SVG, each as its attribute text.
pub(crate) fn elements<'a>(svg: &'a str, tag: &str) -> Vec<&'a str> {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .map(|t| &t[..t.find("/>").unwrap()])
        .collect()
}

/// The value of attribute `name` of an element from [`elements`].
pub(crate) fn attr<'a>(element: &'a str, name: &str) -> &'a str {
    let key = format!("{name}=\"");
    let (at, _) = element
        .match_indices(&key)
        .find(|&(i, _)| i == 0 || element.as_bytes()[i - 1] == b' ')
        .unwrap_or_else(|| panic!("no {name} in {element}"));
    let rest = &element[at + key.len()..];
    &rest[..rest.find('"').unwrap()]
}

/// The colour as the SVG writes it.
pub(crate) fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The filled circles of `color` and radius `r`, as pixel centres in document order.
pub(crate) fn circles(svg: &str, color: RGBColor, r: u32) -> Vec<(i32, i32)> {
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
pub(crate) fn polylines(svg: &str, color: RGBColor) -> Vec<Vec<(i32, i32)>> {
    elements(svg, "polyline")
        .into_iter()
        .filter(|l| attr(l, "stroke") == hex(color))
        .map(points)
        .collect()
}

/// A polyline element's `points`, as pixel points.
pub(crate) fn points(polyline: &str) -> Vec<(i32, i32)> {
    attr(polyline, "points")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// The SVG's width in pixels.
pub(crate) fn svg_width(svg: &str) -> u32 {
    let w = svg.split("width=\"").nth(1).unwrap();
    w[..w.find('"').unwrap()].parse().unwrap()
}
