//! Static stability (paper §3): a configuration is stable iff the whole-robot centre of
//! mass, projected on the ground, lies strictly inside the convex hull of the feet in
//! contact. The margin is the signed distance of the centre of mass from the hull's
//! boundary.
//!
//! The hull is computed in f64 (monotone chain; docs/decisions.md §4), against the starting design's "no
//! hand-written hull": parry3d's answer (a tall `ConvexPolyhedron` prism over the feet,
//! queried with `project_local_point`) was wrong for 1 321 of the 65 536 commands, all
//! with the centre of mass within a few millimetres of an edge or of a diagonal between
//! two feet: 1 114 called stable that lie up to 5.6 mm outside, 207 called unstable that
//! lie inside (some by 78–156 mm, where the prism query returned ~5e-18). The query's
//! tolerance scales with the shape, and parry3d does not expose its 2-D hull. Checked
//! against a brute-force test (every pair of feet as a candidate edge) below.

use crate::action::{Command, N_COMMANDS, N_LEGS};
use crate::robot::RobotSpec;

/// Signed distance (m) of the projected centre of mass from the boundary of the support
/// polygon spanned by `feet` (x, y on the ground): positive inside, negative outside.
/// `None` when the feet span no polygon (fewer than three, or all on one line).
pub fn support_margin(feet: &[(f64, f64)], com: (f64, f64)) -> Option<f64> {
    if !spans_polygon(feet) {
        return None;
    }
    let hull = convex_hull(feet);
    let n = hull.len();
    let (px, py) = com;
    let mut inside = true;
    let mut nearest = f64::INFINITY;
    let mut edge_min = f64::INFINITY;
    for i in 0..n {
        let (ax, ay) = hull[i];
        let (bx, by) = hull[(i + 1) % n];
        let (ex, ey) = (bx - ax, by - ay);
        let len = ex.hypot(ey);
        // Counter-clockwise hull: the interior is on the left of every edge.
        let left = (ex * (py - ay) - ey * (px - ax)) / len;
        if left <= 0.0 {
            inside = false;
        }
        edge_min = edge_min.min(left);
        // Distance to the edge as a segment (outside, the nearest point may be a corner).
        let t = (((px - ax) * ex + (py - ay) * ey) / (len * len)).clamp(0.0, 1.0);
        nearest = nearest.min((px - ax - t * ex).hypot(py - ay - t * ey));
    }
    Some(if inside { edge_min } else { -nearest })
}

/// The support polygon of the feet in contact (x, y on the ground): their convex hull,
/// counter-clockwise, without collinear or repeated points, the same hull the margin is
/// measured against (docs/decisions.md §4). Fewer than three corners when the feet span
/// no polygon (none, one, or all on one line: the end points). The 3D replay draws it
/// (docs/replay.md).
pub fn support_polygon(feet: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = feet.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    // The monotone chain drops the last point of each chain, which leaves nothing of a
    // single point.
    if p.len() < 2 {
        return p;
    }
    convex_hull(&p)
}

/// Convex hull, counter-clockwise, without collinear points (monotone chain).
fn convex_hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    hull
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
    fn support_polygon_is_the_counter_clockwise_hull_without_inner_or_collinear_feet() {
        // Square corners out of order, a foot inside, one on an edge, one repeated.
        let feet = [
            (1.0, 1.0),
            (-1.0, -1.0),
            (0.2, 0.1),
            (1.0, 0.0),
            (-1.0, 1.0),
            (1.0, -1.0),
            (1.0, 1.0),
        ];
        let hull = support_polygon(&feet);
        assert_eq!(hull.len(), 4, "{hull:?}");
        for c in SQUARE {
            assert!(hull.contains(&c), "{hull:?} misses {c:?}");
        }
        // Counter-clockwise: positive signed area (shoelace).
        let area: f64 = (0..hull.len())
            .map(|i| {
                let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        assert!((area / 2.0 - 4.0).abs() < 1e-12, "{area}");
        // No polygon: nothing, one foot, or the end points of a line of feet.
        assert!(support_polygon(&[]).is_empty());
        assert_eq!(support_polygon(&[(0.5, 0.5)]), vec![(0.5, 0.5)]);
        let line = support_polygon(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0)]);
        assert_eq!(line.len(), 2, "{line:?}");
        assert!(line.contains(&(0.0, 0.0)) && line.contains(&(2.0, 0.0)));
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

    /// Brute force: inside iff the point is strictly left of every hull edge, where the
    /// hull edges are the ordered pairs of points with every point on or left of them;
    /// the margin inside is the distance to the nearest such edge's line; outside, the
    /// distance to the nearest point of any such edge.
    fn brute_margin(pts: &[(f64, f64)], c: (f64, f64)) -> f64 {
        let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
            (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
        };
        let mut inside = true;
        let (mut edge_min, mut nearest) = (f64::INFINITY, f64::INFINITY);
        for &a in pts {
            for &b in pts {
                if a == b || pts.iter().any(|&p| cross(a, b, p) < -1e-12) {
                    continue;
                }
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let len = ex.hypot(ey);
                let left = cross(a, b, c) / len;
                inside &= left > 0.0;
                edge_min = edge_min.min(left);
                let t = (((c.0 - a.0) * ex + (c.1 - a.1) * ey) / (len * len)).clamp(0.0, 1.0);
                nearest = nearest.min((c.0 - a.0 - t * ex).hypot(c.1 - a.1 - t * ey));
            }
        }
        if inside {
            edge_min
        } else {
            -nearest
        }
    }

    #[test]
    fn margin_matches_brute_force_near_edges_and_diagonals() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..3000 {
            let n = rng.random_range(3..=8);
            let pts: Vec<(f64, f64)> = (0..n)
                .map(|_| (rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2)))
                .collect();
            // Half the queries sit within 5 mm of the segment between two of the feet,
            // where parry3d's prism query went wrong.
            let c = if rng.random_bool(0.5) {
                let (a, b) = (pts[0], pts[1]);
                let t: f64 = rng.random();
                (
                    a.0 + t * (b.0 - a.0) + rng.random_range(-0.005..0.005),
                    a.1 + t * (b.1 - a.1) + rng.random_range(-0.005..0.005),
                )
            } else {
                (rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2))
            };
            let Some(m) = support_margin(&pts, c) else {
                continue;
            };
            let b = brute_margin(&pts, c);
            assert!((m - b).abs() < 1e-12, "{pts:?} {c:?}: {m} vs {b}");
        }
    }

    #[test]
    fn point_symmetric_support_has_its_true_margin() {
        // Regression: 12334412 stands on L1, L2, R3, R4 (code 1 or 2), a support whose
        // diagonals cross near the centre of mass; parry3d's prism query gave ~5e-18.
        let r = RobotSpec::oct1b();
        let m = command_margin(&r, &"12334412".parse().unwrap()).unwrap();
        assert!(m > 0.05, "{m}");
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
