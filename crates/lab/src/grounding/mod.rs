//! Grounding rounds (docs/transfer.md, "Grounding"): the paper's §6 "evolvable" minimal
//! model, as grounded simulation learning does it. After learning on the boat, each round
//! runs the rule set's own gait (the cycle it repeats on the boat, as the cycle screen
//! finds it) open loop on the physics model, adds every move it made there to the boat's
//! corrections, and continues learning on the corrected boat from the rule set it had.
//! A move the policy uses is thus measured, and can no longer be optimistic; a move not
//! yet measured is discounted by the pessimistic prior (`unmeasured_forward`), and on the
//! legs boat (`boat.motion = "legs"`) moves by the legs form with gains refitted to every
//! move measured so far.

mod file;

pub use file::{CorrectionsError, CorrectionsFile, CORRECTIONS_SCHEMA};

use gaitlab_physics::PhysicsSpec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::learning::{more_episodes, LearningRun};
use crate::vetting::VetError;
use crate::vetting::{boat_commands, find_cycle, MAX_PERIOD};
use gaitlab_boat::corrections::{merge, Measurement};
use gaitlab_boat::legs::{fit_gains, MotionForm};
use gaitlab_core::action::Command;
use gaitlab_core::body::Body;
use gaitlab_core::progress::Progress;
use gaitlab_core::robot::RobotSpec;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_physics::PhysicsModel;

/// The largest number of grounding rounds (docs/limits.md).
pub(crate) const MAX_ROUNDS: usize = 50;
/// Times the gait is walked on physics per round (the first pass from standing counts:
/// its moves are the policy's too).
pub const PASSES: usize = 4;
/// Commands walked when the rule set repeats no cycle: the end of its boat run.
pub const NO_CYCLE_COMMANDS: usize = 48;

/// The grounding loop's settings (`[grounding]`, or `[arm.grounding]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grounding {
    /// R: rounds of measure → correct → learn on. Default 0: off (the paper).
    pub rounds: usize,
    /// Learning episodes on the corrected boat in each round, continuing from the rule
    /// set the round began with. Default 30.
    pub episodes: usize,
    /// The corrected boat's pessimistic prior: forward motion of a move not measured,
    /// times this (`boat.unmeasured_forward`). Default 0.5.
    pub unmeasured_forward: f64,
    /// Noise on a measured move: its measured spread times this
    /// (`boat.noise.table_spread`). Default 1.
    pub spread: f64,
    /// What each round walks on physics: `policy` (default), the rule set itself, frozen,
    /// from standing toward the light for [`POLICY_COMMANDS`] commands, its moves chosen
    /// from what the physics body senses; or `cycle`, its boat gait open loop
    /// [`PASSES`] times.
    pub walk: Walk,
    /// Measure on every robot of the perturbed family too (`[family]`), so that their
    /// spread becomes the measured moves' noise. Default false.
    pub family: bool,
}

impl Default for Grounding {
    fn default() -> Self {
        Grounding {
            rounds: 0,
            episodes: 30,
            unmeasured_forward: 0.5,
            spread: 1.0,
            walk: Walk::Policy,
            family: false,
        }
    }
}

impl Grounding {
    /// Check ranges; the message names the field, under `at` (e.g. `grounding`).
    pub fn validate(&self, at: &str) -> Result<(), String> {
        if self.rounds > MAX_ROUNDS {
            return Err(format!(
                "{at}.rounds must be in 0..={MAX_ROUNDS}, got {}",
                self.rounds
            ));
        }
        if self.rounds > 0 && self.episodes == 0 {
            return Err(format!("{at}.episodes must be at least 1 when rounds > 0"));
        }
        gaitlab_core::limits::check_count(
            &format!("{at}.episodes"),
            self.episodes,
            gaitlab_core::limits::MAX_EPISODES,
        )?;
        if !(0.0..=1.0).contains(&self.unmeasured_forward) {
            return Err(format!(
                "{at}.unmeasured_forward must be in [0, 1], got {}",
                self.unmeasured_forward
            ));
        }
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            return Err(format!(
                "{at}.spread must be a finite number ≥ 0, got {}",
                self.spread
            ));
        }
        Ok(())
    }

    /// Learning episodes the rounds add.
    pub fn episodes_total(&self) -> usize {
        self.rounds * self.episodes
    }
}

/// What a round walks on physics (`grounding.walk`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Walk {
    Policy,
    Cycle,
}

/// Commands of a `policy` walk (fewer if it reaches the goal).
pub const POLICY_COMMANDS: usize = 150;

/// What one round did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Round {
    pub round: usize,
    /// The gait measured: its length (0: no cycle, the end of the boat run was walked).
    pub cycle_commands: usize,
    /// Moves measured on physics (every robot), and the corrections after the round.
    pub measured: usize,
    pub corrections: usize,
    /// Of the round's episodes on the corrected boat, those that reached the goal.
    pub goals: usize,
}

/// The ChaCha8 stream of round `r` (1-based) of a run's seed: learning uses 0, the
/// boat's noise 1, fine-tuning 2.
fn round_stream(r: usize) -> u64 {
    16 + r as u64
}

/// Every move of `commands` walked open loop from standing on `model`, measured in the
/// frame it started in; the first move, from standing, too.
pub fn measure(
    model: &mut PhysicsModel,
    commands: &[Command],
    start: &Command,
    task: &gaitlab_core::task::TaskParams,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Measurement>, VetError> {
    let mut obs = model.reset(start, task.start_pose())?;
    let mut from = *start;
    let mut out = Vec::with_capacity(commands.len());
    for to in commands {
        let before = obs.pose.unwrap_or_default();
        obs = model.execute(to, rng)?;
        let d = before.displacement_to(&obs.pose.unwrap_or_default());
        out.push(Measurement {
            from,
            to: *to,
            fell: !obs.stable,
            dv_cm: d.forward_cm,
            lateral_cm: d.lateral_cm,
            dtheta_deg: d.rotation_deg,
        });
        // A fall sets the robot back in the configuration it had.
        if obs.stable {
            from = *to;
        }
    }
    Ok(out)
}

/// The rule set's own moves on `model`: frozen, from the task's start, at most
/// [`POLICY_COMMANDS`] commands, each move measured in the frame it started in.
fn measure_policy(
    model: &mut PhysicsModel,
    run: &LearningRun,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Measurement>, VetError> {
    let task = gaitlab_core::task::TaskParams {
        max_steps: POLICY_COMMANDS,
        ..run.params.task.clone()
    };
    let mut system = run.system.clone();
    let mut steps = Vec::new();
    run_episode(1, &mut system, model, &task, Mode::Frozen, rng, &mut |s| {
        steps.push(s.clone())
    })?;
    let mut before = task.start_pose();
    let mut from = task.start_command;
    let mut out = Vec::with_capacity(steps.len());
    for s in &steps {
        let after = gaitlab_core::body::Pose {
            x: s.x,
            y: s.y,
            theta: s.theta,
        };
        let d = before.displacement_to(&after);
        out.push(Measurement {
            from,
            to: s.command,
            fell: !s.stable,
            dv_cm: d.forward_cm,
            lateral_cm: d.lateral_cm,
            dtheta_deg: d.rotation_deg,
        });
        if s.stable {
            from = s.command;
        }
        before = after;
    }
    Ok(out)
}

/// Run `g.rounds` grounding rounds on `run` (learned on the boat): measure its gait on
/// the nominal robot `target` (and on `family` when `g.family`), correct its boat, learn
/// on. The run's boat parameters carry the corrections afterwards; one [`Round`] per
/// round.
pub fn ground(
    run: &mut LearningRun,
    robot: &RobotSpec,
    target: &PhysicsSpec,
    family: &[PhysicsSpec],
    g: &Grounding,
    progress: &dyn Progress,
) -> Result<Vec<Round>, VetError> {
    let mut bodies = vec![target.model()?];
    if g.family {
        for t in family {
            bodies.push(t.model()?);
        }
    }
    let mut bodies: Vec<PhysicsModel> = bodies
        .into_iter()
        .map(|m| m.with_controller(run.params.controller.clone()))
        .collect();
    run.params.boat.unmeasured_forward = g.unmeasured_forward;
    run.params.boat.noise.table_spread = g.spread;
    let mut rounds = Vec::with_capacity(g.rounds);
    // Every move measured so far, for the legs boat's gains.
    let mut history: Vec<Measurement> = Vec::new();
    for r in 1..=g.rounds {
        let commands = boat_commands(run.system.clone(), &run.params, robot, run.seed);
        let (walked, cycle_commands) = match find_cycle(&commands, MAX_PERIOD) {
            Some((cycle, _)) => (cycle.repeat(PASSES), cycle.len()),
            None => (commands[commands.len() - NO_CYCLE_COMMANDS..].to_vec(), 0),
        };
        let mut measured = Vec::new();
        for (k, body) in bodies.iter_mut().enumerate() {
            // Streams of their own: never the vetting trials' (0, 1, …).
            let mut rng = ChaCha8Rng::seed_from_u64(run.seed);
            rng.set_stream(round_stream(r) + 1000 * k as u64);
            measured.extend(match g.walk {
                Walk::Cycle => measure(
                    body,
                    &walked,
                    &run.params.task.start_command,
                    &run.params.task,
                    &mut rng,
                )?,
                Walk::Policy => measure_policy(body, run, &mut rng)?,
            });
        }
        let source = format!(
            "round {r} of seed {}, {} robot{}",
            run.seed,
            bodies.len(),
            if bodies.len() == 1 { "" } else { "s" }
        );
        run.params.boat.corrections = merge(&run.params.boat.corrections, &measured, &source);
        history.extend_from_slice(&measured);
        if run.params.boat.motion == MotionForm::Legs {
            // The legs boat learns its gains from every move measured (docs/transfer.md
            // "The legs boat"): what generalizes to the moves not measured.
            run.params.boat.legs = fit_gains(robot, run.params.controller.execution, &history);
        }
        let mut boat =
            gaitlab_boat::BoatModel::for_run(robot.clone(), run.params.boat.clone(), run.seed)
                .with_controller(run.params.controller.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(run.seed);
        rng.set_stream(round_stream(r));
        let before = run.history.len();
        more_episodes(run, &mut boat, &mut rng, g.episodes, progress)
            .unwrap_or_else(|never| match never {});
        rounds.push(Round {
            round: r,
            cycle_commands,
            measured: measured.len(),
            corrections: run.params.boat.corrections.len(),
            goals: run.history[before..]
                .iter()
                .filter(|e| e.reached_goal)
                .count(),
        });
    }
    Ok(rounds)
}
