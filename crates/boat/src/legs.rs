//! The legs boat (`boat.motion = "legs"`, docs/transfer.md "The legs boat"): the body's
//! motion from every foot on the ground, not from each side's transition counts.
//!
//! In a phase from configuration A to B, every leg down in both carries a foot that the
//! servos move by δ_i relative to the body (zero for a leg whose β does not change). The
//! body then moves rigidly in the plane, (dx, dy, dθ) about the centre of mass, so that
//! friction dissipates the least: it minimizes Σ_i N_i |s_i|, with s_i = (dx, dy) +
//! dθ · r_i⊥ + δ_i the world slip of foot i at r_i from the centre of mass and N_i its
//! share of the weight (Coulomb friction, quasi-static, small angles; the loads are the
//! least-norm ones that hold the body, since the static loads on more than three feet
//! are indeterminate). So every leg on the ground resists the body's motion, a stroke
//! against feet that carry more load slips, and a leg dragged forward on the ground
//! pushes the body back and turns it by its own lever arm: the two loopholes of eqs
//! 16–18 (their side's dead zone) are gone. The gains scale the kinematic answer to what
//! the ground lets through (fitted by the grounding rounds, docs/transfer.md
//! "Grounding").

use serde::{Deserialize, Serialize};

use crate::corrections::Measurement;
use gaitlab_core::action::{Command, N_LEGS};
use gaitlab_core::execution::{phases, Execution};
use gaitlab_core::robot::RobotSpec;

/// Which form moves the boat (`boat.motion`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MotionForm {
    /// Eqs 16–22, the paper's rowing boat (default).
    #[default]
    Linear,
    /// Every foot on the ground, with its lever arm about the centre of mass (this file).
    Legs,
}

impl MotionForm {
    fn is_linear(&self) -> bool {
        *self == MotionForm::Linear
    }
}

/// Gains of the legs boat (`[boat.legs]`): physics' motion over the kinematic one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LegsGains {
    /// Forward motion per kinematic forward motion. Default 1.
    pub forward: f64,
    /// Sideways motion per kinematic sideways motion. Default 1.
    pub lateral: f64,
    /// Rotation per kinematic rotation. Default 1.
    pub turn: f64,
}

impl Default for LegsGains {
    fn default() -> Self {
        LegsGains {
            forward: 1.0,
            lateral: 1.0,
            turn: 1.0,
        }
    }
}

impl LegsGains {
    /// The default gains are not written to outputs (a linear boat has none).
    pub(crate) fn is_default(&self) -> bool {
        *self == LegsGains::default()
    }

    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("forward", self.forward),
            ("lateral", self.lateral),
            ("turn", self.turn),
        ] {
            if !(v.is_finite() && (0.0..=10.0).contains(&v)) {
                return Err(format!("boat.legs.{name} must be in [0, 10], got {v}"));
            }
        }
        Ok(())
    }
}

/// The legs boat's kinematic motion of one move: forward and sideways (cm, body frame at
/// the move's start) and rotation (degrees, positive left).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Kinematic {
    pub forward_cm: f64,
    pub lateral_cm: f64,
    pub turn_deg: f64,
}

/// Skip the planar solve when the feet on the ground cannot fix a rotation (one foot,
/// or feet on one point): a body on fewer than two feet does not walk.
const MIN_SPREAD_M2: f64 = 1e-8;

/// IRLS iterations of the Coulomb solve, and the slip (m) below which a foot counts as
/// sticking (its weight in the reweighted problem is capped at N_i / this).
const IRLS_ITERATIONS: usize = 40;
const STICK_M: f64 = 1e-6;

/// One foot on the ground in a phase: where it is from the centre of mass, how the servos
/// move it relative to the body, and its load.
#[derive(Clone, Copy)]
struct Foot {
    r: [f64; 2],
    delta: [f64; 2],
    load: f64,
}

/// min Σ w_i |u_xy + dθ r_i⊥ + δ_i|² over u = (dx, dy, dθ): the normal equations
/// [[W, 0, Sx], [0, W, Sy], [Sx, Sy, Srr]] u = b, solved by eliminating the translation.
fn weighted_solve(feet: &[Foot], w: &[f64]) -> [f64; 3] {
    let (mut n, mut sx, mut sy, mut srr) = (0.0, 0.0, 0.0, 0.0);
    let (mut bx, mut by, mut bt) = (0.0, 0.0, 0.0);
    for (f, &wi) in feet.iter().zip(w) {
        let ([rx, ry], [dx, dy]) = (f.r, f.delta);
        // r⊥ = (−ry, rx).
        n += wi;
        sx += -ry * wi;
        sy += rx * wi;
        srr += (rx * rx + ry * ry) * wi;
        bx -= dx * wi;
        by -= dy * wi;
        bt -= (-ry * dx + rx * dy) * wi;
    }
    if n <= 0.0 {
        return [0.0; 3];
    }
    let spread = srr - (sx * sx + sy * sy) / n;
    let dtheta = if spread > MIN_SPREAD_M2 * n {
        (bt - (sx * bx + sy * by) / n) / spread
    } else {
        0.0
    };
    [(bx - sx * dtheta) / n, (by - sy * dtheta) / n, dtheta]
}

/// The world slip of a foot under the body motion u.
fn slip(f: &Foot, u: &[f64; 3]) -> [f64; 2] {
    [
        u[0] - u[2] * f.r[1] + f.delta[0],
        u[1] + u[2] * f.r[0] + f.delta[1],
    ]
}

/// The kinematic motion of one phase `a → b` on `robot`: the body motion that minimizes
/// the frictional dissipation Σ N_i |s_i| (Coulomb friction at every foot on the
/// ground, the quasi-static principle of least dissipation), by iteratively reweighted
/// least squares from the load-weighted least-squares answer. So a stroke whose feet
/// carry less load than the feet that stand still slips and barely moves the body, and
/// one whose feet carry more takes the body with it: eq 18's dead zone, foot by foot
/// and with each foot's lever arm.
pub(crate) fn phase_motion(robot: &RobotSpec, a: &Command, b: &Command) -> Kinematic {
    let (sa, sb) = (robot.stance(a), robot.stance(b));
    let c = sa.com;
    let on = |i: usize| a.0[i].is_down() && b.0[i].is_down();
    let n = loads(&sa.feet, c, on);
    let feet: Vec<Foot> = (0..N_LEGS)
        .filter(|&i| on(i))
        .map(|i| Foot {
            r: [sa.feet[i].x - c.x, sa.feet[i].y - c.y],
            delta: [sb.feet[i].x - sa.feet[i].x, sb.feet[i].y - sa.feet[i].y],
            load: n[i],
        })
        .collect();
    let moved = feet.iter().any(|f| f.delta != [0.0, 0.0]);
    if !moved || feet.len() < 2 {
        return Kinematic::default();
    }
    let loads: Vec<f64> = feet.iter().map(|f| f.load).collect();
    let mut u = weighted_solve(&feet, &loads);
    let mut w = loads.clone();
    for _ in 0..IRLS_ITERATIONS {
        for (wi, f) in w.iter_mut().zip(&feet) {
            let [x, y] = slip(f, &u);
            *wi = f.load / (x * x + y * y).sqrt().max(STICK_M);
        }
        u = weighted_solve(&feet, &w);
    }
    Kinematic {
        forward_cm: u[0] * 100.0,
        lateral_cm: u[1] * 100.0,
        turn_deg: u[2].to_degrees(),
    }
}

/// Σ N_i |s_i| of the body motion (dx, dy, dθ) in one phase (for tests).
#[cfg(test)]
fn dissipation(robot: &RobotSpec, a: &Command, b: &Command, u: [f64; 3]) -> f64 {
    let (sa, sb) = (robot.stance(a), robot.stance(b));
    let on = |i: usize| a.0[i].is_down() && b.0[i].is_down();
    let n = loads(&sa.feet, sa.com, on);
    (0..N_LEGS)
        .filter(|&i| on(i))
        .map(|i| {
            let f = Foot {
                r: [sa.feet[i].x - sa.com.x, sa.feet[i].y - sa.com.y],
                delta: [sb.feet[i].x - sa.feet[i].x, sb.feet[i].y - sa.feet[i].y],
                load: n[i],
            };
            let [x, y] = slip(&f, &u);
            n[i] * (x * x + y * y).sqrt()
        })
        .sum()
}

/// The feet's share of the weight: the least-norm loads N ≥ 0 that hold the body (Σ N_i
/// = 1, Σ N_i r_i = c in the plane) on the feet `on` selects, by the pseudo-inverse; a
/// negative load is dropped and the rest solved again. Equal shares where the feet
/// cannot hold it (the centre of mass outside, or the feet on a line).
fn loads(
    feet: &[nalgebra::Point3<f64>; N_LEGS],
    c: nalgebra::Point3<f64>,
    on: impl Fn(usize) -> bool,
) -> [f64; N_LEGS] {
    let mut use_ = [false; N_LEGS];
    for (i, u) in use_.iter_mut().enumerate() {
        *u = on(i);
    }
    for _ in 0..N_LEGS {
        let idx: Vec<usize> = (0..N_LEGS).filter(|&i| use_[i]).collect();
        if idx.len() < 3 {
            break;
        }
        // A: rows (1, x_i, y_i) per foot; N = Aᵀ (A Aᵀ)⁻¹ (1, c_x, c_y).
        let a = nalgebra::DMatrix::from_fn(3, idx.len(), |r, k| match r {
            0 => 1.0,
            1 => feet[idx[k]].x,
            _ => feet[idx[k]].y,
        });
        let Some(inv) = (&a * a.transpose()).try_inverse() else {
            break;
        };
        let n = a.transpose() * inv * nalgebra::Vector3::new(1.0, c.x, c.y);
        if n.iter().all(|&v| v >= 0.0) {
            let mut out = [0.0; N_LEGS];
            for (k, &i) in idx.iter().enumerate() {
                out[i] = n[k];
            }
            return out;
        }
        let (worst, _) =
            n.iter().enumerate().fold(
                (0, f64::INFINITY),
                |b, (k, &v)| if v < b.1 { (k, v) } else { b },
            );
        use_[idx[worst]] = false;
    }
    let mut out = [0.0; N_LEGS];
    let n = (0..N_LEGS).filter(|&i| on(i)).count().max(1) as f64;
    for i in (0..N_LEGS).filter(|&i| on(i)) {
        out[i] = 1.0 / n;
    }
    out
}

/// The kinematic motion of the move `from → to` under `execution`: the sum of its
/// phases' (each small, so their composition is their sum to first order).
pub fn move_motion(
    robot: &RobotSpec,
    execution: Execution,
    from: &Command,
    to: &Command,
) -> Kinematic {
    let mut at = *from;
    let mut out = Kinematic::default();
    for phase in phases(execution, from, to) {
        let k = phase_motion(robot, &at, &phase.to);
        out.forward_cm += k.forward_cm;
        out.lateral_cm += k.lateral_cm;
        out.turn_deg += k.turn_deg;
        at = phase.to;
    }
    out
}

/// `move_motion` times the gains.
pub fn gained(k: Kinematic, g: &LegsGains) -> Kinematic {
    Kinematic {
        forward_cm: k.forward_cm * g.forward,
        lateral_cm: k.lateral_cm * g.lateral,
        turn_deg: k.turn_deg * g.turn,
    }
}

/// The gains that fit `measured` (the stable moves) best in least squares through the
/// origin, each output on its own: g = Σ k·o / Σ k², k the kinematic motion and o the
/// measured one. An output the moves never excite (Σ k² = 0) keeps gain 1. Clamped to
/// [0, 10] (a measurement cannot make the boat run backwards on its own stroke).
pub fn fit_gains(robot: &RobotSpec, execution: Execution, measured: &[Measurement]) -> LegsGains {
    let (mut kk, mut ko) = ([0.0; 3], [0.0; 3]);
    for m in measured.iter().filter(|m| !m.fell) {
        let k = move_motion(robot, execution, &m.from, &m.to);
        for (i, (k, o)) in [
            (k.forward_cm, m.dv_cm),
            (k.lateral_cm, m.lateral_cm),
            (k.turn_deg, m.dtheta_deg),
        ]
        .into_iter()
        .enumerate()
        {
            kk[i] += k * k;
            ko[i] += k * o;
        }
    }
    let g = |i: usize| {
        if kk[i] > 0.0 {
            (ko[i] / kk[i]).clamp(0.0, 10.0)
        } else {
            1.0
        }
    };
    LegsGains {
        forward: g(0),
        lateral: g(1),
        turn: g(2),
    }
}

/// The legs form's skip rule for serde (`motion` is written only when not linear).
pub(crate) fn skip_motion(m: &MotionForm) -> bool {
    m.is_linear()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(s: &str) -> Command {
        s.parse().unwrap()
    }

    fn robot() -> RobotSpec {
        RobotSpec::oct1b()
    }

    #[test]
    fn a_symmetric_stroke_goes_straight_and_forward() {
        // Every leg sweeps back on the ground (1 → 2): the body moves forward, straight.
        let k = phase_motion(&robot(), &c("11111111"), &c("22222222"));
        assert!(k.forward_cm > 3.0, "{k:?}");
        assert!(
            k.turn_deg.abs() < 1e-9 && k.lateral_cm.abs() < 1e-9,
            "{k:?}"
        );
        // Nothing on the ground moves: nothing happens.
        let k = phase_motion(&robot(), &c("11111111"), &c("11111111"));
        assert_eq!(k, Kinematic::default());
    }

    #[test]
    fn one_stroke_against_planted_feet_moves_the_body_by_its_share() {
        // Every leg sweeping moves the feet by δ each, so the body moves about δ
        // (loophole a: one leg against planted feet, below).
        let all = phase_motion(&robot(), &c("11111111"), &c("22222222"));
        let one = phase_motion(&robot(), &c("11113113"), &c("21113113"));
        // One light-loaded front foot against five planted ones slips: the body barely
        // moves (Coulomb: its load is less than theirs).
        let share = one.forward_cm / all.forward_cm;
        assert!(share.abs() < 0.05, "share {share}, {one:?} {all:?}");
        // Three feet of a side stroking against the other side's two: the body turns right
        // (negative), as a boat whose left side pushes.
        let side = phase_motion(&robot(), &c("11113113"), &c("22213113"));
        assert!(side.turn_deg < -0.5 && side.forward_cm > 0.0, "{side:?}");
    }

    #[test]
    fn a_leg_dragged_forward_pushes_back_and_turns() {
        // L1 dragged forward (2 → 1) against planted feet: the body goes back and turns
        // left; the paper's boat, the side's dead zone hiding it, does not move at all.
        let k = phase_motion(&robot(), &c("21111111"), &c("11111111"));
        assert!(k.forward_cm < 0.0 && k.turn_deg > 0.0, "{k:?}");
        let paper = crate::model::motion(
            &c("21111111"),
            &c("11111111"),
            &crate::BoatParams::default(),
        );
        assert_eq!(paper.dv_cm, 0.0);
        assert_eq!(paper.dtheta_deg, 0.0);
    }

    #[test]
    fn the_solve_minimizes_the_dissipation() {
        // At the solution, nudging any of dx, dy, dθ does not lower Σ N_i |s_i| (beyond
        // the IRLS tolerance), for strokes that stick and strokes that slip.
        let r = robot();
        for (a, b) in [
            ("21121211", "12211121"),
            ("11111111", "22113311"),
            ("11113113", "21113113"),
        ] {
            let (a, b) = (c(a), c(b));
            let k = phase_motion(&r, &a, &b);
            let u = [
                k.forward_cm / 100.0,
                k.lateral_cm / 100.0,
                k.turn_deg.to_radians(),
            ];
            let best = dissipation(&r, &a, &b, u);
            for e in [[2e-4, 0.0, 0.0], [0.0, 2e-4, 0.0], [0.0, 0.0, 2e-3]] {
                for sign in [1.0, -1.0] {
                    let v = [u[0] + sign * e[0], u[1] + sign * e[1], u[2] + sign * e[2]];
                    assert!(dissipation(&r, &a, &b, v) >= best - 1e-9, "{a}->{b} {e:?}");
                }
            }
        }
    }

    #[test]
    fn the_loads_hold_the_body_and_are_never_negative() {
        let r = robot();
        for cmd in ["11111111", "13131313", "31311313", "21121211"] {
            let s = r.stance(&c(cmd));
            let on = |i: usize| c(cmd).0[i].is_down();
            let w = loads(&s.feet, s.com, on);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{cmd}: {w:?}");
            let mx: f64 = (0..N_LEGS).map(|i| w[i] * s.feet[i].x).sum();
            let my: f64 = (0..N_LEGS).map(|i| w[i] * s.feet[i].y).sum();
            assert!(
                (mx - s.com.x).abs() < 1e-9 && (my - s.com.y).abs() < 1e-9,
                "{cmd}"
            );
            assert!(w.iter().all(|&v| v >= 0.0), "{cmd}: {w:?}");
            assert!(
                (0..N_LEGS).all(|i| on(i) || w[i] == 0.0),
                "{cmd}: a lifted foot loaded"
            );
        }
        // Front feet only cannot hold the body: equal shares.
        let s = r.stance(&c("11331133"));
        let w = loads(&s.feet, s.com, |i| c("11331133").0[i].is_down());
        assert_eq!(w, [0.25, 0.25, 0.0, 0.0, 0.25, 0.25, 0.0, 0.0]);
    }

    #[test]
    fn fitted_gains_recover_the_gains_that_made_the_measurements() {
        let r = robot();
        let e = Execution::LandLiftSweepStep;
        let truth = LegsGains {
            forward: 0.4,
            lateral: 0.7,
            turn: 1.6,
        };
        let moves = [
            ("22221111", "11112222"),
            ("21121211", "12211121"),
            ("11111111", "22113311"),
        ];
        let mut measured: Vec<Measurement> = moves
            .iter()
            .map(|(a, b)| {
                let k = gained(move_motion(&r, e, &c(a), &c(b)), &truth);
                Measurement {
                    from: c(a),
                    to: c(b),
                    fell: false,
                    dv_cm: k.forward_cm,
                    lateral_cm: k.lateral_cm,
                    dtheta_deg: k.turn_deg,
                }
            })
            .collect();
        // A fall is not fitted, however far off it is.
        measured.push(Measurement {
            fell: true,
            dv_cm: 99.0,
            ..measured[0]
        });
        let g = fit_gains(&r, e, &measured);
        for (got, want) in [(g.forward, 0.4), (g.lateral, 0.7), (g.turn, 1.6)] {
            assert!((got - want).abs() < 1e-9, "{g:?}");
        }
        assert_eq!(fit_gains(&r, e, &[]), LegsGains::default());
    }

    #[test]
    fn a_phased_move_sums_its_phases_and_gains_scale() {
        let r = robot();
        let (a, b) = (c("22221111"), c("11112222"));
        let m = move_motion(&r, Execution::LandLiftSweepStep, &a, &b);
        let mut at = a;
        let mut sum = 0.0;
        for p in phases(Execution::LandLiftSweepStep, &a, &b) {
            sum += phase_motion(&r, &at, &p.to).forward_cm;
            at = p.to;
        }
        assert_eq!(m.forward_cm, sum);
        let g = gained(
            m,
            &LegsGains {
                forward: 0.5,
                lateral: 1.0,
                turn: 2.0,
            },
        );
        assert_eq!(g.forward_cm, 0.5 * m.forward_cm);
        assert_eq!(g.turn_deg, 2.0 * m.turn_deg);
        assert!(LegsGains {
            turn: f64::NAN,
            ..LegsGains::default()
        }
        .validate()
        .unwrap_err()
        .contains("boat.legs.turn"));
    }
}
