//! The measured motion table (docs/transfer.md "Measured boat"): random moves between
//! stable stances, executed on the physics model under the controller, grouped by their
//! power stroke's side signature (`gaitlab_boat::table`). Its fit statistics come from a
//! held-out fifth of the moves, predicted by a table built from the other four fifths
//! (falling back to the fitted linear boat for keys it lacks), beside the linear boat's
//! error on the same moves.

use gaitlab_physics::PhysicsSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::calibration::design::Transition;
use crate::calibration::measure::{measure, Measurement};
use gaitlab_boat::table::{build_table, move_key, MeasuredMove, MotionEntry, MotionIndex};
use gaitlab_boat::{phase_supports, predict, stroke_counts, BoatParams};
use gaitlab_core::action::{Command, N_COMMANDS};
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::progress::Progress;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::MarginTable;
use gaitlab_physics::PhysicsError;

/// How well the table predicts moves it was not built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFit {
    /// Moves measured (and not fallen) and keys in the table.
    pub moves: usize,
    pub keys: usize,
    /// Held-out moves (every fifth) and the share of them whose key the table built
    /// from the rest holds.
    pub held_out: usize,
    pub held_out_covered: f64,
    /// RMS error on the held-out moves: the table (linear fallback), then the linear
    /// boat alone; forward cm, rotation degrees, sideways cm.
    pub table_rms_dv_cm: f64,
    pub table_rms_dtheta_deg: f64,
    pub table_rms_lateral_cm: f64,
    pub linear_rms_dv_cm: f64,
    pub linear_rms_dtheta_deg: f64,
    pub linear_rms_lateral_cm: f64,
}

/// Random moves for the table: from a stable stance to a different command, every
/// stance and phase support at least `min_margin` inside (as the design), drawn with
/// `seed`.
pub(crate) fn random_moves(
    robot: &RobotSpec,
    execution: Execution,
    moves: usize,
    min_margin: f64,
    seed: u64,
) -> Vec<Transition> {
    let mut margins = MarginTable::new(robot.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(TABLE_STREAM);
    let mut ok = |c: &Command| margins.margin(c).is_some_and(|m| m >= min_margin);
    let mut out = Vec::with_capacity(moves);
    // Some commands have no stable neighbour: bound the attempts, not the loop.
    for _ in 0..moves.saturating_mul(200) {
        if out.len() == moves {
            break;
        }
        let from = Command::from_index(rng.random_range(0..N_COMMANDS)).expect("in range");
        let to = Command::from_index(rng.random_range(0..N_COMMANDS)).expect("in range");
        if from == to || !ok(&from) || !ok(&to) {
            continue;
        }
        if phase_supports(execution, &from, &to).iter().all(&mut ok) {
            out.push(Transition {
                name: format!("table {}", out.len() + 1),
                from,
                to,
            });
        }
    }
    out
}

/// The ChaCha8 stream of the design seed the table's moves are drawn from (the linear
/// design uses stream 0).
const TABLE_STREAM: u64 = 3;

/// Measure `moves` random moves on `target` under `controller` and build the table;
/// `linear` is the fitted linear boat its statistics are compared with.
pub(crate) fn measure_table(
    target: &PhysicsSpec,
    robot: &RobotSpec,
    controller: &Controller,
    linear: &BoatParams,
    (moves, min_margin, seed): (usize, f64, u64),
    progress: &dyn Progress,
) -> Result<(Vec<MotionEntry>, TableFit), PhysicsError> {
    let design = random_moves(robot, controller.execution, moves, min_margin, seed);
    let measured = measure(target, &design, controller, progress)?;
    Ok(table_from(&measured, controller.execution, linear))
}

/// The table of measured moves with its held-out statistics.
pub(crate) fn table_from(
    measured: &[Measurement],
    execution: Execution,
    linear: &BoatParams,
) -> (Vec<MotionEntry>, TableFit) {
    let moves: Vec<(MeasuredMove, &Measurement)> = measured
        .iter()
        .filter(|m| !m.fell)
        .map(|m| {
            let t = &m.transition;
            let key = move_key(stroke_counts(execution, &t.from, &t.to));
            (
                MeasuredMove {
                    key,
                    dv_cm: m.dv_cm,
                    lateral_cm: m.lateral_cm,
                    dtheta_deg: m.dtheta_deg,
                },
                m,
            )
        })
        .collect();
    let (train, test): (Vec<_>, Vec<_>) = moves.iter().enumerate().partition(|(i, _)| i % 5 != 4);
    let partial = BoatParams {
        table: build_table(&train.iter().map(|(_, (mv, _))| *mv).collect::<Vec<_>>()),
        ..linear.clone()
    };
    let index = MotionIndex::new(&partial.table);
    let plain = BoatParams {
        table: Vec::new(),
        ..linear.clone()
    };
    let none = MotionIndex::default();
    let (mut covered, mut sq_table, mut sq_linear) = (0usize, [0.0; 3], [0.0; 3]);
    for (_, (_, m)) in &test {
        let t = &m.transition;
        let (pm, lat, e) = predict(&partial, &index, execution, &t.from, &t.to);
        covered += e.is_some() as usize;
        let (lm, llat, _) = predict(&plain, &none, execution, &t.from, &t.to);
        for (sq, (dv, th, la)) in [
            (&mut sq_table, (pm.dv_cm, pm.dtheta_deg, lat)),
            (&mut sq_linear, (lm.dv_cm, lm.dtheta_deg, llat)),
        ] {
            sq[0] += (dv - m.dv_cm).powi(2);
            sq[1] += (th - m.dtheta_deg).powi(2);
            sq[2] += (la - m.lateral_cm).powi(2);
        }
    }
    let n = test.len().max(1) as f64;
    let rms = |s: f64| (s / n).sqrt();
    let table = build_table(&moves.iter().map(|(mv, _)| *mv).collect::<Vec<_>>());
    let fit = TableFit {
        moves: moves.len(),
        keys: table.len(),
        held_out: test.len(),
        held_out_covered: covered as f64 / n,
        table_rms_dv_cm: rms(sq_table[0]),
        table_rms_dtheta_deg: rms(sq_table[1]),
        table_rms_lateral_cm: rms(sq_table[2]),
        linear_rms_dv_cm: rms(sq_linear[0]),
        linear_rms_dtheta_deg: rms(sq_linear[1]),
        linear_rms_lateral_cm: rms(sq_linear[2]),
    };
    (table, fit)
}

impl TableFit {
    /// One paragraph for `calibration.md` and the CLI.
    pub(crate) fn markdown(&self) -> String {
        format!(
            "Measured table: {} moves, {} keys (power-stroke side signatures, mirror images pooled). \
             On the {} held-out moves ({:.0} % of them with a key the rest measured), RMS error \
             {:.2} cm, {:.2}°, {:.2} cm sideways; the linear boat on the same moves: {:.2} cm, {:.2}°, {:.2} cm.\n",
            self.moves,
            self.keys,
            self.held_out,
            100.0 * self.held_out_covered,
            self.table_rms_dv_cm,
            self.table_rms_dtheta_deg,
            self.table_rms_lateral_cm,
            self.linear_rms_dv_cm,
            self.linear_rms_dtheta_deg,
            self.linear_rms_lateral_cm
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_moves_are_reproducible_distinct_and_held_in_every_phase() {
        let robot = RobotSpec::oct1b();
        let a = random_moves(&robot, Execution::LandSweepLift, 50, 0.02, 1);
        assert_eq!(a.len(), 50);
        assert_eq!(
            a,
            random_moves(&robot, Execution::LandSweepLift, 50, 0.02, 1)
        );
        assert_ne!(
            a,
            random_moves(&robot, Execution::LandSweepLift, 50, 0.02, 2)
        );
        let mut m = MarginTable::new(robot);
        for t in &a {
            assert_ne!(t.from, t.to);
            for c in phase_supports(Execution::LandSweepLift, &t.from, &t.to) {
                assert!(m.margin(&c).unwrap() >= 0.02);
            }
        }
    }

    #[test]
    fn a_table_of_exact_boat_moves_predicts_held_out_repeats_exactly() {
        // Moves whose "measured" motion is the linear boat's own: the held-out error of
        // the table is zero on covered keys, and so is the linear boat's.
        let robot = RobotSpec::oct1b();
        let linear = BoatParams::default();
        let moves = random_moves(&robot, Execution::Simultaneous, 200, 0.02, 1);
        let measured: Vec<Measurement> = moves
            .into_iter()
            .map(|t| {
                let m = gaitlab_boat::motion(&t.from, &t.to, &linear);
                Measurement {
                    dv_cm: m.dv_cm,
                    lateral_cm: 0.0,
                    dtheta_deg: m.dtheta_deg,
                    fell: false,
                    execution: Execution::Simultaneous,
                    transition: t,
                }
            })
            .collect();
        let (table, fit) = table_from(&measured, Execution::Simultaneous, &linear);
        assert_eq!(fit.moves, 200);
        assert_eq!(fit.held_out, 40);
        assert_eq!(fit.keys, table.len());
        assert!(
            fit.table_rms_dv_cm < 1e-9 && fit.linear_rms_dv_cm < 1e-9,
            "{fit:?}"
        );
        assert!(fit.held_out_covered > 0.5, "{fit:?}");
    }
}
