//! The transition counts of one side (§4): how many legs went from contact state i to
//! j, the input of eqs (16)–(18) and of the measured table's keys.

use gaitlab_core::action::{Command, Leg, LegAction};

/// Transition counts of one side: n_ij legs went from state i to state j (i, j ∈ {1, 2}).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SideCounts {
    pub n11: u32,
    pub n12: u32,
    pub n21: u32,
    pub n22: u32,
}

impl SideCounts {
    /// Count the contact transitions of the legs of one side between two commands.
    pub fn between(from: &Command, to: &Command, left: bool) -> Self {
        let mut c = SideCounts::default();
        for leg in Leg::ALL.into_iter().filter(|l| l.is_left() == left) {
            match (from.leg(leg), to.leg(leg)) {
                (LegAction::ForwardDown, LegAction::ForwardDown) => c.n11 += 1,
                (LegAction::ForwardDown, LegAction::BackDown) => c.n12 += 1,
                (LegAction::BackDown, LegAction::ForwardDown) => c.n21 += 1,
                (LegAction::BackDown, LegAction::BackDown) => c.n22 += 1,
                _ => {} // a leg in the air or in transition does not propel (§4)
            }
        }
        c
    }
}
