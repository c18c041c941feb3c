//! Fig 11, the learning history: punishments, sub-rewards and steps per episode, with the
//! episodes that reached the goal marked.

use gaitlab_core::history::EpisodeRecord;

use crate::error::PlotError;
use crate::kit::history::{
    history_chart, per_episode, sorted_by_episode, to_i64, HistoryLine, LineKind,
};
use crate::kit::render::render;
use crate::kit::style::{HEIGHT, WIDTH};

/// Fig 11, learning history: punishments (dotted line), sub-rewards (thin line) and steps
/// (thick line) per episode, with a down arrow above the steps curve at every episode in
/// which the goal was reached. Records are plotted in episode order.
pub fn learning_history(title: &str, episodes: &[EpisodeRecord]) -> Result<String, PlotError> {
    let sorted = sorted_by_episode(episodes);
    let lines = [
        HistoryLine {
            label: "punishments",
            kind: LineKind::Dotted,
            points: per_episode(&sorted, |e| u64::from(e.punishments)),
        },
        HistoryLine {
            label: "sub-rewards",
            kind: LineKind::Thin,
            points: per_episode(&sorted, |e| u64::from(e.sub_rewards)),
        },
        HistoryLine {
            label: "steps",
            kind: LineKind::Thick,
            points: per_episode(&sorted, |e| e.steps as u64),
        },
    ];
    let goals: Vec<(i64, i64)> = sorted
        .iter()
        .filter(|e| e.reached_goal)
        .map(|e| (to_i64(e.episode as u64), to_i64(e.steps as u64)))
        .collect();
    render((WIDTH, HEIGHT), |root| {
        history_chart(root, title, "count per episode", &lines, &goals)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, episodes};

    #[test]
    fn learning_history_has_title_legend_axes_and_goal_arrows() {
        let eps = episodes(90);
        let svg = learning_history("Learning history run 6", &eps).unwrap();
        assert_svg(
            &svg,
            &[
                "Learning history run 6",
                "punishments",
                "sub-rewards",
                "steps",
                "goal reached",
                "episode",
            ],
        );
        // One arrow head per goal episode, plus the legend's.
        let goals = eps.iter().filter(|e| e.reached_goal).count();
        assert!(goals > 0);
        let heads = svg.matches("<polygon").count();
        assert_eq!(heads, goals + 1, "arrow heads");
        // Dotted punishments are drawn as many small dots.
        assert!(svg.matches("<circle").count() > 100);
    }
}
