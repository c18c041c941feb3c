//! The one episode loop (docs/decisions.md §2): observe X, let the classifier system pick a
//! command, have the body execute it, let the task judge it, assign credit. Learning,
//! vetting and deployment all run this loop; only the [`Body`] differs.

use rand::RngCore;

use crate::classifier::{Child, ClassifierSystem};
use gaitlab_core::body::Body;
use gaitlab_core::history::{EpisodeRecord, StepRecord};
use gaitlab_core::task::{Event, TaskParams};

/// Whether the classifier system learns during the episode (also the `mode` of a
/// vetting, as `"learning"` or `"frozen"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Credit assignment, reproduction and sensor ranges update (the paper's trials).
    #[default]
    Learning,
    /// The rule set is only read: same selection, no updates.
    Frozen,
}

/// Run one episode from the task's start until the goal or the command cap.
/// Every step is passed to `on_step` as it happens.
pub fn run_episode<B: Body + ?Sized>(
    episode: usize,
    cs: &mut ClassifierSystem,
    body: &mut B,
    task: &TaskParams,
    mode: Mode,
    rng: &mut dyn RngCore,
    on_step: &mut dyn FnMut(&StepRecord),
) -> Result<EpisodeRecord, B::Error> {
    run_episode_until(episode, cs, body, task, mode, rng, on_step, &|_| false)
}

/// [`run_episode`], ending early too once `stop` says so after a step (given the record
/// so far): vetting stops a trial at its first fall when the verdict is all it needs.
#[allow(clippy::too_many_arguments)]
pub fn run_episode_until<B: Body + ?Sized>(
    episode: usize,
    cs: &mut ClassifierSystem,
    body: &mut B,
    task: &TaskParams,
    mode: Mode,
    rng: &mut dyn RngCore,
    on_step: &mut dyn FnMut(&StepRecord),
    stop: &dyn Fn(&EpisodeRecord) -> bool,
) -> Result<EpisodeRecord, B::Error> {
    cs.begin_episode();
    let mut obs = body.reset(&task.start_command, task.start_pose())?;
    let mut rec = EpisodeRecord {
        episode,
        steps: 0,
        reached_goal: false,
        rewards: 0,
        sub_rewards: 0,
        punishments: 0,
        falls: 0,
        rules: cs.len(),
        definite_generated: 0,
        generalized_generated: 0,
    };
    for step in 1..=task.max_steps {
        let x = obs.joints_deg;
        if mode == Mode::Learning {
            cs.observe(&x);
        }
        let decision = cs.decide(&x, rng);
        let next = body.execute(&decision.action, rng)?;
        let event = task.judge(obs.pose, &next);
        let payoff = match mode {
            Mode::Learning => {
                let credit = cs.reinforce(&decision, &x, event);
                match credit.child {
                    Some(Child::Memorized) => rec.definite_generated += 1,
                    Some(Child::Generalized) => rec.generalized_generated += 1,
                    None => {}
                }
                credit.payoff
            }
            Mode::Frozen => 0.0,
        };
        match event {
            Event::Goal => rec.rewards += 1,
            Event::Forward => rec.sub_rewards += 1,
            Event::Backward => rec.punishments += 1,
            Event::Fall => {
                rec.punishments += 1;
                rec.falls += 1;
            }
            Event::Neutral => {}
        }
        rec.steps = step;
        let pose = next.pose.unwrap_or(gaitlab_core::body::Pose {
            x: f64::NAN,
            y: f64::NAN,
            theta: f64::NAN,
        });
        on_step(&StepRecord {
            episode,
            step,
            command: decision.action,
            winner: decision.id,
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
            payoff,
            stable: next.stable,
        });
        obs = next;
        if event == Event::Goal {
            rec.reached_goal = true;
            break;
        }
        if stop(&rec) {
            break;
        }
    }
    rec.rules = cs.len();
    Ok(rec)
}
