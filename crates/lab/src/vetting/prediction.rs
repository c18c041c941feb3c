//! How well a boat model predicts the physics trials, move by move (`boat_prediction`;
//! not part of the verdict), as the boat moves them: under the trials' controller, by
//! its measured table where it has one.

use crate::vetting::report::{BoatPrediction, VetStep};
use gaitlab_boat::corrections::CorrectionIndex;
use gaitlab_boat::table::{move_key, MotionIndex};
use gaitlab_boat::BoatParams;
use gaitlab_boat::{corrected_predict, stroke_counts};
use gaitlab_core::body::Pose;
use gaitlab_core::execution::Execution;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;

/// Squared and signed errors of the boat's predictions over one trial's stable moves.
#[derive(Clone, Copy, Debug, Default)]
struct PredictionSums {
    n: usize,
    sq_v: f64,
    sq_t: f64,
    sq_lat: f64,
    sum_v: f64,
    sum_t: f64,
    /// Moves whose key the measured table holds.
    covered: usize,
    /// Moves the grounding corrections hold.
    corrected: usize,
}

fn prediction_sums(
    steps: &[VetStep],
    task: &TaskParams,
    boat: &BoatParams,
    robot: &RobotSpec,
    index: &MotionIndex,
    corrections: &CorrectionIndex,
    execution: Execution,
) -> PredictionSums {
    let mut acc = PredictionSums::default();
    let mut prev_cmd = task.start_command;
    let mut prev = task.start_pose();
    for s in steps {
        let now = Pose {
            x: s.record.x,
            y: s.record.y,
            theta: s.record.theta,
        };
        if s.observation.stable {
            let correction = corrections.get(&boat.corrections, &prev_cmd, &s.record.command);
            let (m, lateral, _) = corrected_predict(
                boat,
                robot,
                index,
                correction,
                execution,
                &prev_cmd,
                &s.record.command,
            );
            let entry = index.get(
                &boat.table,
                move_key(stroke_counts(execution, &prev_cmd, &s.record.command)),
            );
            let d = prev.displacement_to(&now);
            let (ev, et) = (m.dv_cm - d.forward_cm, m.dtheta_deg - d.rotation_deg);
            let el = lateral - d.lateral_cm;
            acc.n += 1;
            acc.covered += entry.is_some() as usize;
            acc.corrected += correction.is_some() as usize;
            acc.sq_v += ev * ev;
            acc.sq_t += et * et;
            acc.sq_lat += el * el;
            acc.sum_v += ev;
            acc.sum_t += et;
            prev_cmd = s.record.command;
        }
        // After a fall the robot is set back; the next move starts where it was put.
        prev = now;
    }
    acc
}

/// The boat's prediction error over all trials of a vetting, its moves executed under
/// `execution` (the legs boat on `robot`).
pub(crate) fn boat_prediction(
    steps: &[VetStep],
    task: &TaskParams,
    boat: &BoatParams,
    robot: &RobotSpec,
    source: &str,
    execution: Execution,
) -> BoatPrediction {
    let mut a = PredictionSums::default();
    let index = MotionIndex::new(&boat.table);
    let corrections = CorrectionIndex::new(&boat.corrections);
    for trial in steps.chunk_by(|x, y| x.trial == y.trial) {
        let t = prediction_sums(trial, task, boat, robot, &index, &corrections, execution);
        a.n += t.n;
        a.covered += t.covered;
        a.corrected += t.corrected;
        a.sq_v += t.sq_v;
        a.sq_t += t.sq_t;
        a.sq_lat += t.sq_lat;
        a.sum_v += t.sum_v;
        a.sum_t += t.sum_t;
    }
    let n = a.n.max(1) as f64;
    BoatPrediction {
        source: source.into(),
        p: boat.p,
        q: boat.q,
        c_v: boat.c_v,
        c_theta: boat.c_theta,
        moves: a.n,
        rms_error_dv_cm: (a.sq_v / n).sqrt(),
        rms_error_dtheta_deg: (a.sq_t / n).sqrt(),
        rms_lateral_cm: (a.sq_lat / n).sqrt(),
        table_keys: boat.table.len(),
        table_coverage: (!boat.table.is_empty()).then(|| a.covered as f64 / n),
        corrections: boat.corrections.len(),
        corrections_coverage: (!boat.corrections.is_empty()).then(|| a.corrected as f64 / n),
        mean_error_dv_cm: a.sum_v / n,
        mean_error_dtheta_deg: a.sum_t / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_core::action::Command;
    use gaitlab_core::body::Body;
    use gaitlab_core::history::StepRecord;
    use gaitlab_physics::CommandOutcome;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// A trial log whose poses are exactly what the boat `truth` does, with a fall.
    fn boat_steps(truth: &BoatParams, task: &TaskParams) -> Vec<VetStep> {
        let mut b =
            gaitlab_boat::BoatModel::new(gaitlab_core::robot::RobotSpec::oct1b(), truth.clone());
        b.reset(&task.start_command, task.start_pose()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        ["22222222", "11113333", "11112222", "22221111", "13133131"]
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let command: Command = c.parse().unwrap();
                let o = b.execute(&command, &mut rng).unwrap();
                let p = o.pose.unwrap();
                VetStep {
                    trial: 1,
                    record: StepRecord {
                        episode: 1,
                        step: i + 1,
                        command,
                        winner: 0,
                        x: p.x,
                        y: p.y,
                        theta: p.theta,
                        payoff: 0.0,
                        stable: o.stable,
                    },
                    observation: o,
                    outcome: CommandOutcome::default(),
                }
            })
            .collect()
    }

    #[test]
    fn boat_prediction_is_exact_for_the_boat_itself_and_measures_a_wrong_one() {
        let task = TaskParams::default();
        let truth = BoatParams::default();
        let steps = boat_steps(&truth, &task);
        assert!(!steps[1].observation.stable, "11113333 falls");
        let p = boat_prediction(
            &steps,
            &task,
            &truth,
            &RobotSpec::oct1b(),
            "rule set",
            Execution::Simultaneous,
        );
        assert_eq!(p.moves, 4, "the fall is not a move");
        assert!(
            p.rms_error_dv_cm < 1e-9 && p.rms_error_dtheta_deg < 1e-9,
            "{p:?}"
        );
        assert!(p.rms_lateral_cm < 1e-9);
        // A boat with twice the compliances predicts every move twice as far: the error
        // of each move is the move itself.
        let wrong = BoatParams {
            c_v: 1.0,
            c_theta: 1.74,
            ..truth.clone()
        };
        let w = boat_prediction(
            &steps,
            &task,
            &wrong,
            &RobotSpec::oct1b(),
            "x.toml",
            Execution::Simultaneous,
        );
        let mut sq_v = 0.0;
        let mut sq_t = 0.0;
        let mut prev = task.start_command;
        for s in steps.iter().filter(|s| s.observation.stable) {
            let m = gaitlab_boat::motion(&prev, &s.record.command, &truth);
            sq_v += m.dv_cm * m.dv_cm;
            sq_t += m.dtheta_deg * m.dtheta_deg;
            prev = s.record.command;
        }
        assert!(
            (w.rms_error_dv_cm - (sq_v / 4.0).sqrt()).abs() < 1e-9,
            "{w:?}"
        );
        assert!(
            (w.rms_error_dtheta_deg - (sq_t / 4.0).sqrt()).abs() < 1e-9,
            "{w:?}"
        );
        assert!(w.mean_error_dv_cm > 0.0 && w.rms_error_dv_cm > 3.9);
        assert_eq!(w.source, "x.toml");
    }

    #[test]
    fn a_measured_table_predicts_the_moves_it_holds_sideways_too() {
        use gaitlab_boat::table::{build_table, MeasuredMove};
        let task = TaskParams::default();
        // Example 1's key, as a table boat would have measured it: forward, left, turning.
        let truth = BoatParams {
            table: build_table(&[MeasuredMove {
                key: ((4, 0), (4, 0)),
                dv_cm: 7.0,
                lateral_cm: -0.9,
                dtheta_deg: 0.5,
            }]),
            ..BoatParams::default()
        };
        let steps = boat_steps(&truth, &task);
        let p = boat_prediction(
            &steps,
            &task,
            &truth,
            &RobotSpec::oct1b(),
            "table",
            Execution::Simultaneous,
        );
        assert!(p.rms_error_dv_cm < 1e-9 && p.rms_lateral_cm < 1e-9, "{p:?}");
        assert_eq!(p.table_keys, 1);
        // 22222222 from standing is the only move of the four with that key.
        assert_eq!(p.table_coverage, Some(0.25));
        // The linear boat misses the table's sideways motion on that move.
        let linear = boat_prediction(
            &steps,
            &task,
            &BoatParams::default(),
            &RobotSpec::oct1b(),
            "l",
            Execution::Simultaneous,
        );
        assert!(
            (linear.rms_lateral_cm - (0.81f64 / 4.0).sqrt()).abs() < 1e-9,
            "{linear:?}"
        );
    }
}
