//! What a learning run records: one row per episode (paper Figs 11–12) and one per step
//! (the source of gait diagrams and trajectories, Figs 10 and 13), and their CSV forms.

use serde::{Deserialize, Serialize};

use crate::action::Command;
use crate::body::Pose;

/// One episode of a learning run: a row of `history.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode number, from 1.
    pub episode: usize,
    /// Commands executed in the episode (≤ the episode cap, 500 by default).
    pub steps: usize,
    /// The robot entered the goal area (global reward) in this episode.
    pub reached_goal: bool,
    /// Global rewards given (0 or 1).
    pub rewards: u32,
    /// Local rewards: steps on which the light intensity rose.
    pub sub_rewards: u32,
    /// Local punishments: steps on which the intensity fell, plus falls.
    pub punishments: u32,
    /// Commands that led to a statically unstable configuration.
    pub falls: u32,
    /// Rules in the rule set at the end of the episode (the indefinite rule included).
    pub rules: usize,
    /// Definite rules memorized from the indefinite rule (eq 11) during the episode.
    pub definite_generated: u32,
    /// Generalized rules produced by definite winners (eq 14) during the episode,
    /// including those removed at once because u_c < u_min.
    pub generalized_generated: u32,
}

/// One step of an episode: a row of the step log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub episode: usize,
    /// Step within the episode, from 1 (step 0 is the start and is not logged).
    pub step: usize,
    /// The command sent to the body.
    pub command: Command,
    /// Stable id of the winner rule (0 is the indefinite rule).
    pub winner: u64,
    /// Body pose after the step, metres and radians (NaN when the body knows none).
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    /// Payoff given on this step (0 when none).
    pub payoff: f64,
    /// The commanded configuration was statically stable.
    pub stable: bool,
}

/// The path of the body centre through `steps` (metres), starting at `start`: what the
/// trajectory plots draw, the same for an episode on the boat, a boat trial and a
/// physics trial.
pub fn path<'a>(start: Pose, steps: impl IntoIterator<Item = &'a StepRecord>) -> Vec<(f64, f64)> {
    std::iter::once((start.x, start.y))
        .chain(steps.into_iter().map(|s| (s.x, s.y)))
        .collect()
}

/// Where the body fell among `steps` (metres): the pose after each step whose commanded
/// configuration was not statically stable, the paper's fall (a vetting trial's `falls`
/// counts the same steps). After such a step a body that knows its pose reports the
/// stance it was set back into, which is where the trajectory plots mark the fall.
pub fn falls<'a>(steps: impl IntoIterator<Item = &'a StepRecord>) -> Vec<(f64, f64)> {
    steps
        .into_iter()
        .filter(|s| !s.stable)
        .map(|s| (s.x, s.y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_starts_at_the_start_and_follows_the_steps() {
        let step = |x: f64, y: f64| StepRecord {
            episode: 1,
            step: 1,
            command: "11111111".parse().unwrap(),
            winner: 0,
            x,
            y,
            theta: 0.0,
            payoff: 0.0,
            stable: true,
        };
        let start = Pose {
            x: 0.5,
            y: -0.25,
            theta: 1.0,
        };
        let steps = [step(1.0, 2.0), step(3.0, 4.0)];
        assert_eq!(
            path(start, &steps),
            vec![(0.5, -0.25), (1.0, 2.0), (3.0, 4.0)]
        );
        assert_eq!(path(start, &[]), vec![(0.5, -0.25)]);
    }

    #[test]
    fn falls_are_the_poses_of_the_unstable_steps() {
        let step = |x: f64, stable: bool| StepRecord {
            episode: 1,
            step: 1,
            command: "11111111".parse().unwrap(),
            winner: 0,
            x,
            y: -x,
            theta: 0.0,
            payoff: 0.0,
            stable,
        };
        let steps = [
            step(1.0, true),
            step(2.0, false),
            step(3.0, true),
            step(4.0, false),
        ];
        assert_eq!(falls(&steps), vec![(2.0, -2.0), (4.0, -4.0)]);
        assert!(falls(&steps[..1]).is_empty());
    }
}
