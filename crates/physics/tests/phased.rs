//! Phased execution on the rapier model (docs/transfer.md "Phased execution"): a move runs
//! as its phases, one after another, and the power stroke runs at `stroke_speed`.

mod common;
use common::{cmd, rng};

use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_physics::PhysicsModel;

fn model(execution: Execution, stroke_speed: f64) -> PhysicsModel {
    common::model().with_controller(Controller {
        execution,
        stroke_speed,
    })
}

/// (duration, largest |measured − Table 1| joint angle in degrees, stable, pose) of
/// `to` executed from standing.
fn run(execution: Execution, stroke_speed: f64, to: &str) -> (f64, f64, bool, Pose) {
    let mut m = model(execution, stroke_speed);
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    let to = cmd(to);
    let o = m.execute(&to, &mut rng()).unwrap();
    let err = o
        .joints_deg
        .iter()
        .zip(to.joint_angles_deg())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (m.last_outcome().duration, err, o.stable, o.pose.unwrap())
}

#[test]
fn a_phased_move_runs_its_phases_one_after_another_and_ends_on_target() {
    // From standing, 23232323: odd legs sweep back (0.16 s at 5 rad/s), even legs rise
    // (0.16 s) and then swing back in the air (0.16 s). Simultaneously all at once.
    let (t_sim, e_sim, ok_sim, _) = run(Execution::Simultaneous, 1.0, "23232323");
    for e in [Execution::LandSweepLift, Execution::LandLiftSweep] {
        let (t, err, ok, _) = run(e, 1.0, "23232323");
        assert!(ok && ok_sim, "{e}: the alternating tripod stands");
        assert!(err < 1.0 && e_sim < 1.0, "{e}: {err}° off target");
        assert!(t > t_sim + 0.25, "{e}: {t} s, simultaneous {t_sim} s");
    }
}

#[test]
fn a_slower_stroke_takes_longer_and_both_orders_agree_on_a_stroke_alone() {
    // 22222222 from standing is a stroke alone: every order is that one phase.
    let (fast, _, _, p_sim) = run(Execution::Simultaneous, 1.0, "22222222");
    let (same, _, _, p_phased) = run(Execution::LandSweepLift, 1.0, "22222222");
    assert_eq!(fast, same);
    assert_eq!(p_sim, p_phased, "one phase is the simultaneous move");
    let (slow, err, ok, _) = run(Execution::LandSweepLift, 0.5, "22222222");
    // β moves 46° = 0.80 rad: 0.16 s at 5 rad/s, 0.32 s at half speed.
    assert!(ok && err < 1.0);
    assert!(slow > fast + 0.12, "{slow} vs {fast}");
}

#[test]
fn phased_moves_are_bit_identical_run_to_run() {
    let trace = || {
        let mut m = model(Execution::LandLiftSweep, 0.7);
        m.reset(&Command::STANDING, Pose::default()).unwrap();
        let mut rng = rng();
        ["23232323", "32323232", "11111111", "21212121"]
            .iter()
            .map(|c| {
                let o = m.execute(&cmd(c), &mut rng).unwrap();
                let p = o.pose.unwrap();
                [
                    p.x.to_bits(),
                    p.y.to_bits(),
                    p.theta.to_bits(),
                    m.steps_taken(),
                ]
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(trace(), trace());
}
