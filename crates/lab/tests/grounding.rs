//! The grounding rounds (docs/transfer.md, "Grounding") and the cycle screen, on a rule
//! set learned for a few episodes: what they measure is what the physics model does.

#[allow(dead_code)] // vet_with serves the vetting tests
mod common;

use gaitlab_core::action::Command;
use gaitlab_core::body::Body;
use gaitlab_core::progress::{Counter, Silent};
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::grounding::{ground, measure, Grounding, Walk, POLICY_COMMANDS};
use gaitlab_lab::learning::{learn, LearningParams};
use gaitlab_lab::vetting::{boat_commands, find_cycle, screen, MAX_PERIOD};
use gaitlab_physics::PhysicsSpec;
use gaitlab_physics::{Overrides, PhysicsParams};
use rand::SeedableRng;

fn target<'a>(overrides: &'a Overrides, physics: &'a PhysicsParams) -> PhysicsSpec<'a> {
    PhysicsSpec::embedded(overrides, physics)
}

#[test]
fn a_round_measures_the_gait_on_physics_corrects_the_boat_and_learns_on() {
    let robot = RobotSpec::oct1b();
    let params = LearningParams::default();
    let mut run = learn(&robot, &params, 3, 20, &Silent);
    let (o, p) = (Overrides::default(), PhysicsParams::default());
    let t = target(&o, &p);
    let commands = boat_commands(run.system.clone(), &run.params, &robot, run.seed);
    let g = Grounding {
        rounds: 1,
        episodes: 4,
        walk: Walk::Cycle,
        ..Grounding::default()
    };
    let episodes = Counter::default();
    let rounds = ground(&mut run, &robot, &t, &[], &g, &episodes).unwrap();
    assert_eq!(episodes.ticks(), 4);
    assert_eq!(run.history.len(), 24);
    assert_eq!(rounds.len(), 1);
    let r = &rounds[0];
    let corrections = &run.params.boat.corrections;
    assert_eq!(r.corrections, corrections.len());
    assert!(r.measured > 0 && !corrections.is_empty());
    assert_eq!(run.params.boat.unmeasured_forward, g.unmeasured_forward);
    // What was walked: the gait the boat run settles into (or its last commands).
    let walked: Vec<Command> = match find_cycle(&commands, MAX_PERIOD) {
        Some((cycle, _)) => {
            assert_eq!(r.cycle_commands, cycle.len());
            cycle.repeat(gaitlab_lab::grounding::PASSES)
        }
        None => commands[commands.len() - gaitlab_lab::grounding::NO_CYCLE_COMMANDS..].to_vec(),
    };
    assert_eq!(r.measured, walked.len());
    // Every measurement counts for its move and its mirror image.
    assert_eq!(
        corrections.iter().map(|c| c.moves).sum::<usize>(),
        2 * r.measured
    );
    let c = &corrections[0];
    assert!(c.source.contains("round 1 of seed 3"));
    // A policy walk measures the rule set's own moves on physics: at most
    // POLICY_COMMANDS of them, added to what the first round measured.
    let g = Grounding {
        walk: Walk::Policy,
        ..g
    };
    let before: usize = run.params.boat.corrections.iter().map(|c| c.moves).sum();
    let rounds = ground(&mut run, &robot, &t, &[], &g, &Silent).unwrap();
    let after: usize = run.params.boat.corrections.iter().map(|c| c.moves).sum();
    assert!(rounds[0].measured >= 1 && rounds[0].measured <= POLICY_COMMANDS);
    assert_eq!(after - before, 2 * rounds[0].measured);
    assert_eq!(run.history.len(), 28);
}

#[test]
fn a_move_is_measured_in_the_frame_it_started_in() {
    let (o, p) = (Overrides::default(), PhysicsParams::default());
    let t = target(&o, &p);
    let params = LearningParams::default();
    let start = params.task.start_command;
    let moves: Vec<Command> = ["22222222", "22221111", "11111111"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let mut model = t.model().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let m = measure(&mut model, &moves, &start, &params.task, &mut rng).unwrap();
    assert_eq!(m.len(), 3);
    // The same moves on a fresh model, poses taken directly.
    let mut fresh = t.model().unwrap();
    let mut pose = fresh
        .reset(&start, params.task.start_pose())
        .unwrap()
        .pose
        .unwrap();
    let mut from = start;
    for (x, to) in m.iter().zip(&moves) {
        let o = fresh.execute(to, &mut rng).unwrap();
        let after = o.pose.unwrap();
        let (s, c) = pose.theta.sin_cos();
        let (dx, dy) = (after.x - pose.x, after.y - pose.y);
        assert_eq!((x.from, x.to, x.fell), (from, *to, !o.stable));
        assert!((x.dv_cm - 100.0 * (c * dx + s * dy)).abs() < 1e-9);
        assert!((x.lateral_cm - 100.0 * (-s * dx + c * dy)).abs() < 1e-9);
        assert!((x.dtheta_deg - (after.theta - pose.theta).to_degrees()).abs() < 1e-6);
        pose = after;
        if o.stable {
            from = *to;
        }
    }
    // Example 1 (all legs 1 → 2) walks forward, a few cm, nearly straight.
    assert!(
        m[0].dv_cm > 5.0 && m[0].dtheta_deg.abs() < 0.5,
        "{:?}",
        m[0]
    );
}

#[test]
fn the_cycle_screen_walks_the_boats_gait_on_both_bodies() {
    let file = common::learned(5, 30, 200).file;
    let (o, p) = (Overrides::default(), PhysicsParams::default());
    let s = screen(&file, &target(&o, &p), 5).unwrap();
    let commands = boat_commands(file.system().unwrap(), &file.params, &RobotSpec::oct1b(), 5);
    match find_cycle(&commands, MAX_PERIOD) {
        Some((cycle, repeats)) => {
            assert_eq!(s.cycle, cycle);
            assert_eq!(s.repeats_on_boat, repeats);
            let (ph, boat) = (s.physics.as_ref().unwrap(), s.boat.as_ref().unwrap());
            // The boat of eqs 16–22 never moves sideways; the physics model does.
            assert!(boat.sideways_per_cycle_cm.abs() < 1e-9);
            assert_ne!(ph.forward_per_cycle_cm, boat.forward_per_cycle_cm);
            assert!(s
                .line()
                .contains(&format!("a gait of {} commands", cycle.len())));
        }
        None => {
            assert!(s.cycle.is_empty() && s.physics.is_none());
            assert!(s.line().contains("no gait"));
        }
    }
}

#[test]
fn on_the_legs_boat_a_round_fits_the_gains_to_every_move_measured() {
    let robot = RobotSpec::oct1b();
    let mut params = LearningParams::default();
    params.controller.execution = gaitlab_core::execution::Execution::LandLiftSweepStep;
    params.boat.min_margin = 0.02;
    params.boat.motion = gaitlab_boat::legs::MotionForm::Legs;
    let mut run = learn(&robot, &params, 5, 20, &Silent);
    assert_eq!(
        run.params.boat.legs,
        gaitlab_boat::legs::LegsGains::default()
    );
    let (o, p) = (Overrides::default(), PhysicsParams::default());
    let t = target(&o, &p);
    let commands = boat_commands(run.system.clone(), &run.params, &robot, run.seed);
    let walked: Vec<Command> = match find_cycle(&commands, MAX_PERIOD) {
        Some((cycle, _)) => cycle.repeat(gaitlab_lab::grounding::PASSES),
        None => commands[commands.len() - gaitlab_lab::grounding::NO_CYCLE_COMMANDS..].to_vec(),
    };
    let g = Grounding {
        rounds: 1,
        episodes: 2,
        walk: Walk::Cycle,
        ..Grounding::default()
    };
    ground(&mut run, &robot, &t, &[], &g, &Silent).unwrap();
    // The gains are the fit of exactly the moves the round measured.
    let mut model = t
        .model()
        .unwrap()
        .with_controller(params.controller.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    rng.set_stream(17);
    let m = measure(
        &mut model,
        &walked,
        &params.task.start_command,
        &params.task,
        &mut rng,
    )
    .unwrap();
    let want = gaitlab_boat::legs::fit_gains(&robot, params.controller.execution, &m);
    assert_eq!(run.params.boat.legs, want);
    assert_ne!(want, gaitlab_boat::legs::LegsGains::default());
}
