//! Static stability (paper §3): a configuration is stable iff the whole-robot centre of
//! mass, projected on the ground, lies strictly inside the convex hull of the feet in
//! contact. The hull and the point query are parry3d's: a tall convex prism over the
//! contact feet, queried at the centre of mass half-way up, so the nearest face is a side.

use parry3d::math::Vector;
use parry3d::query::PointQuery;
use parry3d::shape::ConvexPolyhedron;

use crate::action::{Command, N_COMMANDS, N_LEGS};
use crate::robot::RobotSpec;

/// Height of the prism built over the support polygon. Only its side faces matter; it is
/// tall enough that the caps are always farther from the query point than any side.
const PRISM_HEIGHT: f32 = 100.0;

/// Signed distance (m) of the projected centre of mass from the boundary of the support
/// polygon spanned by `feet` (x, y on the ground): positive inside, negative outside.
/// `None` when the feet span no polygon (fewer than three, or all on one line).
pub fn support_margin(feet: &[(f64, f64)], com: (f64, f64)) -> Option<f64> {
    if !spans_polygon(feet) {
        return None;
    }
    let mut pts = Vec::with_capacity(2 * feet.len());
    for &(x, y) in feet {
        pts.push(Vector::new(x as f32, y as f32, 0.0));
        pts.push(Vector::new(x as f32, y as f32, PRISM_HEIGHT));
    }
    let hull = ConvexPolyhedron::from_convex_hull(&pts)?;
    let query = Vector::new(com.0 as f32, com.1 as f32, PRISM_HEIGHT / 2.0);
    let proj = hull.project_local_point(query, false);
    let d = (proj.point - query).length() as f64;
    Some(if proj.is_inside { d } else { -d })
}

/// Whether the points enclose an area: some triangle of them is not degenerate (twice
/// its area above 1e-12 m², a 1 µm sliver on a 1 m base).
fn spans_polygon(feet: &[(f64, f64)]) -> bool {
    let Some(&(x0, y0)) = feet.first() else {
        return false;
    };
    feet.iter().enumerate().any(|(i, &(xi, yi))| {
        feet[i + 1..]
            .iter()
            .any(|&(xj, yj)| ((xi - x0) * (yj - y0) - (yi - y0) * (xj - x0)).abs() > 1e-12)
    })
}

/// Margin of a command on a robot: contact feet are the legs in codes 1 or 2.
pub fn command_margin(robot: &RobotSpec, command: &Command) -> Option<f64> {
    let stance = robot.stance(command);
    let feet: Vec<(f64, f64)> = (0..N_LEGS)
        .filter(|&i| command.0[i].is_down())
        .map(|i| (stance.feet[i].x, stance.feet[i].y))
        .collect();
    support_margin(&feet, (stance.com.x, stance.com.y))
}

/// A command is stable when its margin exceeds `min_margin` (m). A centre of mass on an
/// edge (within numerical noise) is not strictly inside, hence a small positive default.
pub fn is_stable(margin: Option<f64>, min_margin: f64) -> bool {
    margin.is_some_and(|m| m > min_margin)
}

/// Lazily filled table of the margins of all 65 536 commands for one robot.
#[derive(Clone, Debug)]
pub struct MarginTable {
    robot: RobotSpec,
    // Outer None: not computed yet; inner None: no support polygon.
    margins: Vec<Option<Option<f64>>>,
}

impl MarginTable {
    pub fn new(robot: RobotSpec) -> Self {
        MarginTable {
            robot,
            margins: vec![None; N_COMMANDS],
        }
    }

    pub fn robot(&self) -> &RobotSpec {
        &self.robot
    }

    /// The margin of `command`, computed on first use.
    pub fn margin(&mut self, command: &Command) -> Option<f64> {
        let slot = &mut self.margins[command.index()];
        *slot.get_or_insert_with(|| command_margin(&self.robot, command))
    }
}

/// Counts over the whole command space (`gaitlab stability`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct StabilityCensus {
    /// Commands (of 65 536) that are statically unstable.
    pub unstable_commands: usize,
    /// Lift patterns (of 256) for which every β choice is unstable.
    pub unstable_patterns: usize,
    /// Lift patterns for which some β choices are stable and some are not.
    pub mixed_patterns: usize,
    /// Lift patterns for which every β choice is stable.
    pub stable_patterns: usize,
}

/// Classify every command and every lift pattern.
pub fn census(robot: &RobotSpec, min_margin: f64) -> StabilityCensus {
    let mut per_pattern = [(0usize, 0usize); 256]; // (stable, unstable)
    for c in Command::all() {
        let s = is_stable(command_margin(robot, &c), min_margin);
        let e = &mut per_pattern[c.contact_mask() as usize];
        if s {
            e.0 += 1
        } else {
            e.1 += 1
        }
    }
    let mut out = StabilityCensus {
        unstable_commands: per_pattern.iter().map(|e| e.1).sum(),
        unstable_patterns: 0,
        mixed_patterns: 0,
        stable_patterns: 0,
    };
    for &(s, u) in &per_pattern {
        match (s, u) {
            (0, _) => out.unstable_patterns += 1,
            (_, 0) => out.stable_patterns += 1,
            _ => out.mixed_patterns += 1,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

    #[test]
    fn margin_is_distance_to_nearest_edge_inside() {
        let m = support_margin(&SQUARE, (0.25, 0.0)).unwrap();
        assert!((m - 0.75).abs() < 1e-6, "{m}");
        let m = support_margin(&SQUARE, (0.0, 0.0)).unwrap();
        assert!((m - 1.0).abs() < 1e-6, "{m}");
    }

    #[test]
    fn margin_is_negative_outside() {
        let m = support_margin(&SQUARE, (3.0, 0.0)).unwrap();
        assert!((m + 2.0).abs() < 1e-6, "{m}");
        let m = support_margin(&SQUARE, (2.0, 2.0)).unwrap();
        assert!((m + 2f64.sqrt()).abs() < 1e-5, "{m}");
    }

    #[test]
    fn triangle_and_interior_points() {
        let tri = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)];
        assert!(support_margin(&tri, (0.2, 0.2)).unwrap() > 0.0);
        assert!(support_margin(&tri, (0.6, 0.6)).unwrap() < 0.0);
        // An extra foot inside the hull changes nothing.
        let with_inner = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.1, 0.1)];
        let a = support_margin(&tri, (0.2, 0.2)).unwrap();
        let b = support_margin(&with_inner, (0.2, 0.2)).unwrap();
        assert!((a - b).abs() < 1e-6);
    }

    #[test]
    fn fewer_than_three_or_collinear_feet_span_no_polygon() {
        assert_eq!(support_margin(&[], (0.0, 0.0)), None);
        assert_eq!(support_margin(&[(0.0, 0.0), (1.0, 0.0)], (0.5, 0.0)), None);
        assert_eq!(
            support_margin(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)], (0.5, 0.0)),
            None
        );
        assert!(!is_stable(None, 0.0));
    }

    #[test]
    fn standing_is_stable_and_one_sided_support_is_not() {
        let r = RobotSpec::oct1b();
        assert!(is_stable(command_margin(&r, &Command::STANDING), 1e-6));
        let left_only: Command = "11113333".parse().unwrap();
        assert!(!is_stable(command_margin(&r, &left_only), 1e-6));
        let all_up: Command = "34343434".parse().unwrap();
        assert_eq!(command_margin(&r, &all_up), None);
    }

    #[test]
    fn table_matches_direct_computation() {
        let r = RobotSpec::oct1b();
        let mut t = MarginTable::new(r.clone());
        for i in (0..N_COMMANDS).step_by(997) {
            let c = Command::from_index(i).unwrap();
            assert_eq!(t.margin(&c), command_margin(&r, &c));
            assert_eq!(t.margin(&c), command_margin(&r, &c)); // cached path
        }
    }
}
