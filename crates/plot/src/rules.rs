//! Fig 12, the rule reproduction history: the size of the rule set and the definite and
//! generalized rules generated per episode.

use gaitlab_core::history::EpisodeRecord;

use crate::error::PlotError;
use crate::kit::history::{history_chart, per_episode, sorted_by_episode, HistoryLine, LineKind};
use crate::kit::render::render;
use crate::kit::style::{HEIGHT, WIDTH};

/// Fig 12, rule reproduction history: rules in the rule set (dotted line), definite rules
/// generated (thin line) and generalized rules generated (thick line) per episode.
pub fn rule_history(title: &str, episodes: &[EpisodeRecord]) -> Result<String, PlotError> {
    let sorted = sorted_by_episode(episodes);
    let lines = [
        HistoryLine {
            label: "rules (total)",
            kind: LineKind::Dotted,
            points: per_episode(&sorted, |e| e.rules as u64),
        },
        HistoryLine {
            label: "definite rules generated",
            kind: LineKind::Thin,
            points: per_episode(&sorted, |e| u64::from(e.definite_generated)),
        },
        HistoryLine {
            label: "generalized rules generated",
            kind: LineKind::Thick,
            points: per_episode(&sorted, |e| u64::from(e.generalized_generated)),
        },
    ];
    render((WIDTH, HEIGHT), |root| {
        history_chart(root, title, "rules", &lines, &[])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_svg, episodes};

    #[test]
    fn rule_history_has_title_and_legend() {
        let svg = rule_history("Rule reproduction", &episodes(40)).unwrap();
        assert_svg(
            &svg,
            &[
                "Rule reproduction",
                "rules (total)",
                "definite rules generated",
                "generalized rules generated",
            ],
        );
    }
}
