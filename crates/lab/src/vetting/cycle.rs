//! The cycle screen (docs/transfer.md, "The cycle screen"): the gait a rule set runs on
//! its boat, walked open loop from standing on the physics model and on the boat, with
//! the forward motion and turn per gait cycle and whether the steady arc they make
//! reaches the goal. A learned rule set is an open-loop cycle (its state is the joint
//! angles; heading never enters it), so this tells in seconds which rule sets can
//! transfer. Not part of the verdict.

use gaitlab_physics::PhysicsSpec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::learning::LearningParams;
use crate::ruleset::RuleSetFile;
use crate::vetting::error::VetError;
use crate::vetting::turn::wrap_angle;
use gaitlab_boat::BoatModel;
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::classifier::ClassifierSystem;
use gaitlab_lcs::episode::{run_episode, Mode};

/// Commands the rule set runs frozen on its boat to settle into its gait.
pub(crate) const BOAT_COMMANDS: usize = 200;
/// The longest gait cycle looked for, commands.
pub const MAX_PERIOD: usize = 32;
/// Gait cycles walked on each body; the first, from standing, is not measured.
pub(crate) const CYCLES: usize = 6;
/// The random stream of the screen's boat run and walks (the trials use 0, 1, …).
const STREAM: u64 = 1 << 32;

/// The screen of one rule set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CycleScreen {
    /// The gait: the cycle the rule set repeats at the end of [`BOAT_COMMANDS`] frozen
    /// commands on its boat from standing, from the first command of a cycle. Empty when
    /// it repeats no cycle of at most [`MAX_PERIOD`] commands (then nothing was walked).
    pub cycle: Vec<Command>,
    /// How many times the cycle repeats at the end of that run, without a break.
    pub repeats_on_boat: usize,
    /// Cycles walked on each body, the first from standing not measured.
    pub cycles_walked: usize,
    /// The cycle open loop on the physics model, then on the boat.
    pub physics: Option<Arc>,
    pub boat: Option<Arc>,
}

/// What a gait cycle does, averaged over the measured cycles, in the frame the body
/// starts each cycle in, and the steady arc it makes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arc {
    pub forward_per_cycle_cm: f64,
    /// Positive: to the left.
    pub sideways_per_cycle_cm: f64,
    /// Positive: turned left.
    pub turn_per_cycle_deg: f64,
    /// Turn per cm of displacement, degrees; `None` below 1 mm per cycle.
    pub turn_per_cm_deg: Option<f64>,
    /// Commands of the walk that ended in a fall (the robot was set back).
    pub falls: usize,
    /// Whether the arc, repeated from the task's start, enters the goal disc within the
    /// task's command cap, and after how many commands.
    pub reaches_goal: bool,
    pub commands_to_goal: Option<usize>,
}

impl CycleScreen {
    /// One line: the gait and its arc on each body.
    pub fn line(&self) -> String {
        if self.cycle.is_empty() {
            return format!(
                "cycle screen: no gait (no cycle of at most {MAX_PERIOD} commands on the boat)"
            );
        }
        let arc = |a: &Option<Arc>| {
            a.as_ref().map_or("-".into(), |a| {
                format!(
                    "{:+.2} cm and {:+.2}° per cycle ({}/cm), {}",
                    a.forward_per_cycle_cm,
                    a.turn_per_cycle_deg,
                    a.turn_per_cm_deg
                        .map_or("-".into(), |v| format!("{v:+.2}°")),
                    match a.commands_to_goal {
                        Some(n) => format!("reaches the goal in {n} commands"),
                        None => "misses the goal".into(),
                    }
                )
            })
        };
        format!(
            "cycle screen: a gait of {} commands (repeated {}× on the boat): physics {}; boat {}",
            self.cycle.len(),
            self.repeats_on_boat,
            arc(&self.physics),
            arc(&self.boat)
        )
    }

    /// Whether the gait's arc on the physics model reaches the goal.
    pub fn passes(&self) -> bool {
        self.physics.as_ref().is_some_and(|a| a.reaches_goal)
    }
}

/// The cycle of `commands`: the shortest period `L` ≤ `max_period` with which the end
/// of the sequence repeats at least twice, as its last `L` commands, and how many times
/// it repeats without a break. `None` when there is none.
pub fn find_cycle(commands: &[Command], max_period: usize) -> Option<(Vec<Command>, usize)> {
    let n = commands.len();
    (1..=max_period.min(n / 2)).find_map(|l| {
        // Commands from the end that equal the one a period earlier.
        let run = (l..n)
            .rev()
            .take_while(|&i| commands[i] == commands[i - l])
            .count();
        (run >= l).then(|| (commands[n - l..].to_vec(), (run + l) / l))
    })
}

/// The pose `b` in the frame of pose `a`: (forward, left, turn).
fn relative(a: Pose, b: Pose) -> (f64, f64, f64) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let (s, c) = a.theta.sin_cos();
    (
        c * dx + s * dy,
        -s * dx + c * dy,
        wrap_angle(b.theta - a.theta),
    )
}

/// Pose `a` moved by (forward, left, turn) in its own frame.
fn compose(a: Pose, (f, l, t): (f64, f64, f64)) -> Pose {
    let (s, c) = a.theta.sin_cos();
    Pose {
        x: a.x + c * f - s * l,
        y: a.y + s * f + c * l,
        theta: a.theta + t,
    }
}

/// The arc of the poses at the cycles' ends (the first is the end of the unmeasured
/// cycle from standing), with the walk's falls.
pub(crate) fn arc(ends: &[Pose], falls: usize, cycle_len: usize, task: &TaskParams) -> Option<Arc> {
    let k = ends.len().checked_sub(1).filter(|&k| k > 0)?;
    let mean = ends
        .windows(2)
        .map(|w| relative(w[0], w[1]))
        .fold((0.0, 0.0, 0.0), |a, r| (a.0 + r.0, a.1 + r.1, a.2 + r.2));
    let per = (mean.0 / k as f64, mean.1 / k as f64, mean.2 / k as f64);
    let displacement = per.0.hypot(per.1);
    let mut pose = task.start_pose();
    let mut commands_to_goal = None;
    for cycle in 1..=task.max_steps / cycle_len.max(1) {
        pose = compose(pose, per);
        if task.in_goal(&pose) {
            commands_to_goal = Some(cycle * cycle_len);
            break;
        }
    }
    Some(Arc {
        forward_per_cycle_cm: per.0 * 100.0,
        sideways_per_cycle_cm: per.1 * 100.0,
        turn_per_cycle_deg: per.2.to_degrees(),
        turn_per_cm_deg: (displacement >= 1e-3)
            .then(|| per.2.to_degrees() / (displacement * 100.0)),
        falls,
        reaches_goal: commands_to_goal.is_some(),
        commands_to_goal,
    })
}

/// The commands a classifier system runs frozen on the boat of `params` (under its
/// controller) from standing, [`BOAT_COMMANDS`] of them: its gait, once it settles.
pub fn boat_commands(
    mut system: ClassifierSystem,
    params: &LearningParams,
    robot: &RobotSpec,
    seed: u64,
) -> Vec<Command> {
    let task = &params.task;
    // The goal moved out of reach, so that the run settles into its gait however fast
    // the boat walks; frozen, so the payoffs do not matter.
    let far = TaskParams {
        light_x: task.start_x + 1e3,
        light_y: task.start_y,
        max_steps: BOAT_COMMANDS,
        ..task.clone()
    };
    let mut boat = BoatModel::for_run(robot.clone(), params.boat.clone(), seed)
        .with_controller(params.controller.clone());
    let mut commands = Vec::with_capacity(BOAT_COMMANDS);
    run_episode(
        1,
        &mut system,
        &mut boat,
        &far,
        Mode::Frozen,
        &mut stream(seed),
        &mut |s| commands.push(s.command),
    )
    .unwrap_or_else(|never| match never {});
    commands
}

/// The screen's random stream of `seed`.
fn stream(seed: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(STREAM);
    r
}

/// Walk `cycle` open loop `cycles` times on `body` from the task's start; the poses at
/// the cycles' ends and the falls.
fn walk<B: Body>(
    body: &mut B,
    cycle: &[Command],
    cycles: usize,
    task: &TaskParams,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Pose>, usize), B::Error> {
    let mut obs = body.reset(&task.start_command, task.start_pose())?;
    let mut ends = Vec::new();
    let mut falls = 0;
    for _ in 0..cycles {
        for c in cycle {
            obs = body.execute(c, rng)?;
            falls += usize::from(!obs.stable);
        }
        ends.push(obs.pose.unwrap_or_default());
    }
    Ok((ends, falls))
}

/// Screen a rule set: find its gait on its boat and walk it on `target` and on the boat.
pub fn screen(
    rules: &RuleSetFile,
    target: &PhysicsSpec,
    seed: u64,
) -> Result<CycleScreen, VetError> {
    let (robot, physics) = target.robot_and_model()?;
    let task = &rules.params.task;
    let boat = || {
        BoatModel::for_run(robot.clone(), rules.params.boat.clone(), seed)
            .with_controller(rules.params.controller.clone())
    };
    let rng = || stream(seed);
    let system = rules.system().map_err(VetError::RuleSet)?;
    let commands = boat_commands(system, &rules.params, &robot, seed);
    let Some((cycle, repeats_on_boat)) = find_cycle(&commands, MAX_PERIOD) else {
        return Ok(CycleScreen {
            cycle: Vec::new(),
            repeats_on_boat: 0,
            cycles_walked: 0,
            physics: None,
            boat: None,
        });
    };
    let mut model = physics.with_controller(rules.params.controller.clone());
    let (ends, falls) = walk(&mut model, &cycle, CYCLES, task, &mut rng())?;
    let on_physics = arc(&ends, falls, cycle.len(), task);
    let (ends, falls) =
        walk(&mut boat(), &cycle, CYCLES, task, &mut rng()).unwrap_or_else(|never| match never {});
    let on_boat = arc(&ends, falls, cycle.len(), task);
    Ok(CycleScreen {
        cycle,
        repeats_on_boat,
        cycles_walked: CYCLES,
        physics: on_physics,
        boat: on_boat,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(s: &str) -> Command {
        s.parse().unwrap()
    }

    #[test]
    fn the_cycle_is_the_shortest_period_the_end_repeats_with() {
        let (a, b, x) = (c("11111111"), c("22222222"), c("12121212"));
        // A B A x A B A x A B A x: period 4 (A B A alone is not periodic with 2).
        let seq: Vec<Command> = [a, b, a, x].repeat(3);
        let (cycle, repeats) = find_cycle(&seq, 32).unwrap();
        assert_eq!(cycle, vec![a, b, a, x]);
        assert_eq!(repeats, 3);
        // An exploration step early on does not matter; one at the end breaks the cycle.
        let mut noisy = vec![x, x, b];
        noisy.extend([a, b].repeat(5));
        let (cycle, repeats) = find_cycle(&noisy, 32).unwrap();
        assert_eq!((cycle, repeats), (vec![a, b], 5));
        let mut broken = [a, b].repeat(5);
        broken.push(x);
        assert!(find_cycle(&broken, 1).is_none());
        // A constant command is a cycle of one; nothing periodic gives none.
        assert_eq!(find_cycle(&[a, a, a], 4).unwrap(), (vec![a], 3));
        assert!(find_cycle(&[a, b, x], 4).is_none());
    }

    #[test]
    fn the_arc_is_the_mean_cycle_repeated_from_the_start() {
        let task = TaskParams::default();
        // 5.1 cm straight ahead per cycle from the origin toward the light 1 m ahead: the
        // goal disc (0.3 m) is entered after the 14th cycle (0.714 m; 0.663 after 13).
        let ends: Vec<Pose> = (0..6)
            .map(|k| Pose {
                x: 0.02 + 0.051 * k as f64,
                y: 0.0,
                theta: 0.0,
            })
            .collect();
        let a = arc(&ends, 0, 4, &task).unwrap();
        assert!((a.forward_per_cycle_cm - 5.1).abs() < 1e-9);
        assert!(a.sideways_per_cycle_cm.abs() < 1e-9 && a.turn_per_cycle_deg.abs() < 1e-9);
        assert_eq!(a.commands_to_goal, Some(14 * 4));
        // Turning 3° per 2 cm (1.5°/cm, four times the 0.38°/cm a steady arc may) circles
        // back, whatever the command budget; its turn per cm is measured in each cycle's
        // own frame.
        let mut pose = Pose::default();
        let mut ends = vec![pose];
        for _ in 0..5 {
            pose = compose(pose, (0.02, 0.0, 3f64.to_radians()));
            ends.push(pose);
        }
        let a = arc(&ends, 2, 4, &task).unwrap();
        assert!((a.turn_per_cycle_deg - 3.0).abs() < 1e-9);
        assert!((a.turn_per_cm_deg.unwrap() - 1.5).abs() < 1e-9);
        assert!(!a.reaches_goal && a.commands_to_goal.is_none());
        assert_eq!(a.falls, 2);
        // 0.3°/cm reaches it: the arc bends 30° over the metre.
        let mut pose = Pose::default();
        let mut ends = vec![pose];
        for _ in 0..5 {
            pose = compose(pose, (0.02, 0.0, 0.6f64.to_radians()));
            ends.push(pose);
        }
        assert!(arc(&ends, 0, 4, &task).unwrap().reaches_goal);
        // One end pose (only the cycle from standing) measures nothing; nor does a
        // standing robot give a turn per cm.
        assert!(arc(&ends[..1], 0, 4, &task).is_none());
        let still = arc(&[Pose::default(); 3], 0, 4, &task).unwrap();
        assert_eq!(still.turn_per_cm_deg, None);
        assert!(!still.reaches_goal);
    }
}
