//! One learning run (paper §5): a fresh classifier system learns on the boat model for a
//! number of episodes from one seed. Everything random comes from one ChaCha8 stream
//! seeded by the run's seed, so the same seed gives the same run, bit for bit.
//!
//! Learning can also finish on the rich model (docs/transfer.md): [`fine_tune`]
//! continues a boat-learned run for K episodes on a physics body, and [`learn_on`] learns
//! from scratch on any body (the physics model: the upper bound of what the classifier
//! system can do on OCT1-b).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::body::Body;
use gaitlab_core::execution::Controller;
use gaitlab_core::history::{EpisodeRecord, StepRecord};
use gaitlab_core::progress::Progress;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stats::median;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::classifier::{ClassifierParams, ClassifierSystem};
use gaitlab_lcs::episode::{run_episode, Mode};

/// Which body the learning episodes run on (`learn_on` in experiment files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LearnOn {
    /// The virtual boat (the paper).
    #[default]
    Boat,
    /// The nominal physics robot, from scratch.
    Physics,
}

/// Every parameter a learning run depends on, as recorded in its outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LearningParams {
    /// The classifier system (§2, §5).
    pub classifier: ClassifierParams,
    /// The boat model (§4).
    pub boat: BoatParams,
    /// Arena and episode rules (§3, §5).
    pub task: TaskParams,
    /// How the robot's low-level controller executes a command (docs/transfer.md): the
    /// boat learns under it, and the rule set is vetted and deployed under it.
    pub controller: Controller,
}

impl LearningParams {
    /// Check every section; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        self.classifier.validate()?;
        self.boat.validate()?;
        self.task.validate()?;
        self.controller.validate()
    }
}

/// The outcome of one run.
#[derive(Clone, Debug)]
pub struct LearningRun {
    pub seed: u64,
    pub params: LearningParams,
    /// The rule set after the last episode.
    pub system: ClassifierSystem,
    /// One record per episode.
    pub history: Vec<EpisodeRecord>,
    /// Every step of every episode.
    pub steps: Vec<StepRecord>,
}

/// Learn for `episodes` episodes from `seed`. `progress` ticks after each episode.
pub fn learn(
    robot: &RobotSpec,
    params: &LearningParams,
    seed: u64,
    episodes: usize,
    progress: &dyn Progress,
) -> LearningRun {
    let mut body = BoatModel::for_run(robot.clone(), params.boat.clone(), seed)
        .with_controller(params.controller.clone());
    learn_on(&mut body, params, seed, episodes, progress).unwrap_or_else(|never| match never {})
}

/// Learn from scratch for `episodes` episodes on `body` (stream 0 of `seed`, as [`learn`]
/// on the boat). The body executes commands as it was built to; a physics body should
/// be given `params.controller`.
pub fn learn_on<B: Body>(
    body: &mut B,
    params: &LearningParams,
    seed: u64,
    episodes: usize,
    progress: &dyn Progress,
) -> Result<LearningRun, B::Error> {
    let mut run = LearningRun {
        seed,
        params: params.clone(),
        system: ClassifierSystem::new(params.classifier.clone()),
        history: Vec::with_capacity(episodes),
        steps: Vec::new(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    more_episodes(&mut run, body, &mut rng, episodes, progress)?;
    Ok(run)
}

/// The ChaCha8 stream of `seed` that fine-tuning draws from (learning uses stream 0, the
/// boat's noise stream 1).
pub(crate) const FINE_TUNE_STREAM: u64 = 2;

/// Continue `run` for `episodes` more episodes on `body` (fine-tuning a boat-learned rule
/// set on the physics model), numbered after its own, from stream
/// [`FINE_TUNE_STREAM`] of the run's seed.
pub fn fine_tune<B: Body>(
    mut run: LearningRun,
    body: &mut B,
    episodes: usize,
    progress: &dyn Progress,
) -> Result<LearningRun, B::Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(run.seed);
    rng.set_stream(FINE_TUNE_STREAM);
    more_episodes(&mut run, body, &mut rng, episodes, progress)?;
    Ok(run)
}

/// Run `episodes` learning episodes on `body`, appending to the run's history.
pub(crate) fn more_episodes<B: Body>(
    run: &mut LearningRun,
    body: &mut B,
    rng: &mut ChaCha8Rng,
    episodes: usize,
    progress: &dyn Progress,
) -> Result<(), B::Error> {
    let first = run.history.len() + 1;
    for e in first..first + episodes {
        let rec = run_episode(
            e,
            &mut run.system,
            body,
            &run.params.task,
            Mode::Learning,
            rng,
            &mut |s| run.steps.push(s.clone()),
        )?;
        progress.tick();
        run.history.push(rec);
    }
    Ok(())
}

/// Late-phase figures of a run, for the summary table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub seed: u64,
    /// Episodes that reached the goal.
    pub goals: usize,
    /// Episodes among the last `late_window` that reached the goal.
    pub late_goals: usize,
    /// Size of the late window (a third of the run, at least 1).
    pub late_window: usize,
    /// First episode that reached the goal.
    pub first_goal: Option<usize>,
    /// Median steps over the late window.
    pub late_median_steps: f64,
    /// First episode from which every episode reached the goal within
    /// [`STABLE_FACTOR`] × the late median steps: where "steps stabilized".
    pub stabilized_episode: Option<usize>,
    /// Rules at the end (the indefinite rule included).
    pub final_rules: usize,
}

/// Tolerance band for "steps stabilized": within this factor of the late median.
pub(crate) const STABLE_FACTOR: f64 = 1.5;

/// Summarize a history.
pub fn summarize(seed: u64, history: &[EpisodeRecord], final_rules: usize) -> RunSummary {
    let n = history.len();
    let late_window = (n / 3).max(1);
    let late = &history[n.saturating_sub(late_window)..];
    let mut late_steps: Vec<f64> = late.iter().map(|e| e.steps as f64).collect();
    let late_median_steps = median(&mut late_steps);
    let bound = STABLE_FACTOR * late_median_steps;
    let mut stabilized_episode = None;
    for e in history.iter().rev() {
        if e.reached_goal && (e.steps as f64) <= bound {
            stabilized_episode = Some(e.episode);
        } else {
            break;
        }
    }
    RunSummary {
        seed,
        goals: history.iter().filter(|e| e.reached_goal).count(),
        late_goals: late.iter().filter(|e| e.reached_goal).count(),
        late_window,
        first_goal: history.iter().find(|e| e.reached_goal).map(|e| e.episode),
        late_median_steps,
        stabilized_episode,
        final_rules,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(episode: usize, steps: usize, reached: bool) -> EpisodeRecord {
        EpisodeRecord {
            episode,
            steps,
            reached_goal: reached,
            rewards: reached as u32,
            sub_rewards: 0,
            punishments: 0,
            falls: 0,
            rules: 1,
            definite_generated: 0,
            generalized_generated: 0,
        }
    }

    #[test]
    fn stabilized_episode_is_start_of_final_good_stretch() {
        let mut h: Vec<_> = (1..=9).map(|e| ep(e, 500, false)).collect();
        h[3] = ep(4, 40, true); // early lucky goal, then failures
        for (i, e) in h.iter_mut().enumerate().skip(5) {
            *e = ep(i + 1, 30 + i, true);
        }
        let s = summarize(7, &h, 12);
        assert_eq!(s.stabilized_episode, Some(6));
        assert_eq!(s.goals, 5);
        assert_eq!(s.first_goal, Some(4));
        assert_eq!(s.late_window, 3);
        assert_eq!(s.late_goals, 3);
        assert_eq!(s.late_median_steps, 37.0);
    }

    #[test]
    fn never_reaching_the_goal_never_stabilizes() {
        let h: Vec<_> = (1..=6).map(|e| ep(e, 500, false)).collect();
        let s = summarize(1, &h, 3);
        assert_eq!(s.stabilized_episode, None);
        assert_eq!(s.first_goal, None);
    }
}
