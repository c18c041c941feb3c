//! The convergence study's measures of one setting: Example 1, verdicts of commands
//! executed from standing, the calibration design's moves, and the vetting of the
//! learned rule sets. Each runs on fresh models of the embedded robot with the setting's
//! parameters, in parallel, and keeps its inputs' order.

use gaitlab_physics::PhysicsSpec;
use std::time::Instant;

use serde::Serialize;

use gaitlab_core::action::{Command, LegAction, N_LEGS};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::execution::Controller;
use gaitlab_core::progress::Progress;
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::calibration::measure;
use gaitlab_lab::calibration::{design, DesignSettings};
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::vetting::{self, VetError, VetSettings};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::PhysicsError;
use rayon::prelude::*;

/// Example 1 of the paper (every leg 1 → 2, from `11111111` to `22222222`) from a
/// settled stance, in the starting body frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Example1 {
    pub forward_cm: f64,
    /// To the left, mm. The move is mirror-symmetric: exact physics gives 0.
    pub sideways_mm: f64,
    /// Counter-clockwise, degrees; exact physics gives 0.
    pub rotation_deg: f64,
    pub stable: bool,
}

/// Run Example 1 on a model built by `target`.
pub(crate) fn example_1(target: &PhysicsSpec) -> Result<Example1, PhysicsError> {
    let mut m = target.model()?;
    let start = m.reset(&Command::STANDING, Pose::default())?;
    let to = Command([LegAction::BackDown; N_LEGS]);
    let o = m.move_to(&to)?;
    let d = start
        .pose
        .unwrap_or_default()
        .displacement_to(&o.pose.unwrap_or_default());
    Ok(Example1 {
        forward_cm: d.forward_cm,
        sideways_mm: d.lateral_cm * 10.0,
        rotation_deg: d.rotation_deg,
        stable: o.stable,
    })
}

/// Verdicts of commands executed from standing, with what they cost.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Standing {
    /// Whether each command's move ended statically stable, in sample order.
    pub stable: Vec<bool>,
    /// Simulated time, s, and physics steps, over all the commands (resets included).
    pub simulated_s: f64,
    pub steps: u64,
    /// Wall-clock time spent simulating, summed over the workers, s (not reproducible;
    /// kept out of the study's JSON).
    pub busy_s: f64,
}

/// Reset each command's model in `11111111`, execute the command (no set-back: the
/// verdict is the move's), and record whether it ended stable. `progress` ticks after
/// each.
pub(crate) fn from_standing(
    target: &PhysicsSpec,
    commands: &[Command],
    progress: &dyn Progress,
) -> Result<Standing, PhysicsError> {
    target.model()?;
    let runs: Vec<_> = commands
        .par_iter()
        .map(|c: &Command| {
            let t = Instant::now();
            let mut m = target.model()?;
            m.reset(&Command::STANDING, Pose::default())?;
            let o = m.move_to(c)?;
            progress.tick();
            Ok::<_, PhysicsError>((
                o.stable,
                m.sim_time(),
                m.steps_taken(),
                t.elapsed().as_secs_f64(),
            ))
        })
        .collect();
    let mut s = Standing {
        stable: Vec::with_capacity(commands.len()),
        simulated_s: 0.0,
        steps: 0,
        busy_s: 0.0,
    };
    for r in runs {
        let (stable, sim, steps, busy) = r?;
        s.stable.push(stable);
        s.simulated_s += sim;
        s.steps += steps;
        s.busy_s += busy;
    }
    Ok(s)
}

/// One designed move: (forward cm, sideways cm, rotation degrees, ended unstable).
pub(crate) type Move = (f64, f64, f64, bool);

/// The calibration design's transitions (seed 1, margins of 2 cm, so none should fall),
/// each from its settled `from` stance.
pub(crate) fn design_moves(
    target: &PhysicsSpec,
    robot: &RobotSpec,
    transitions: usize,
    progress: &dyn Progress,
) -> Result<Vec<Move>, PhysicsError> {
    let settings = DesignSettings {
        transitions,
        ..DesignSettings::default()
    };
    let controller = Controller::default();
    let moves = design(robot, &settings, controller.execution);
    Ok(measure(target, &moves, &controller, progress)?
        .into_iter()
        .map(|m| (m.dv_cm, m.lateral_cm, m.dtheta_deg, m.fell))
        .collect())
}

/// A learned rule set's one vetting trial under a setting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RuleSetRun {
    pub seed: u64,
    pub passed: bool,
    pub reached_goal: bool,
    pub falls: usize,
    pub steps: usize,
    pub simulated_s: f64,
}

/// Vet every rule set once in `mode` (the vetting's other defaults), in parallel.
pub(crate) fn vet_rule_sets(
    target: &PhysicsSpec,
    rule_sets: &[RuleSetText],
    mode: Mode,
    progress: &dyn Progress,
) -> Result<Vec<RuleSetRun>, VetError> {
    let settings = VetSettings {
        mode,
        ..VetSettings::default()
    };
    let runs: Vec<_> = rule_sets
        .par_iter()
        .map(|RuleSetText { file, text }: &RuleSetText| {
            let v = vetting::vet(
                file,
                text.as_bytes(),
                &format!("seed-{}/rules.json", file.seed),
                target,
                &settings,
                progress,
            )?;
            let t = &v.report.trials[0];
            Ok(RuleSetRun {
                seed: file.seed,
                passed: t.passed,
                reached_goal: t.reached_goal,
                falls: t.falls,
                steps: t.steps,
                simulated_s: t.simulated_time_s,
            })
        })
        .collect();
    runs.into_iter().collect()
}
