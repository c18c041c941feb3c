//! The robot's low-level controller: how one command is executed (docs/transfer.md
//! "Phased execution"). `simultaneous` sends every joint its Table 1 target at once, as
//! the paper's robot does; the phased orders split a move from A to B into phases, each
//! a set of joints driven to their targets and waited for, so that the support polygon
//! never loses a foot it still needs.
//!
//! Every intermediate configuration of a phased move is itself a Table 1 command (a leg
//! is forward or back, down or up), so a phase is "move to this command". Phasing a
//! single phase gives that phase again, which is why a servo bus can send a phased move
//! as one goal-position write per phase and a body that executes commands sees exactly
//! those phases.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::action::{Command, Leg, LegAction, N_LEGS};

/// The order of a move's phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Execution {
    /// Every joint moves to its target at once (the paper's robot). One phase.
    #[default]
    Simultaneous,
    /// Landing legs swing in the air and land; then the power stroke (legs down before
    /// and after sweep β on the ground); then lifting legs rise and swing in the air.
    LandSweepLift,
    /// Landing legs swing and land; lifting legs rise; then the power stroke; then the
    /// lifted legs swing in the air.
    LandLiftSweep,
    /// As `land-lift-sweep`, and a leg on the ground that would be dragged forward (back
    /// and down → forward and down) steps instead: it rises with the lifting legs, swings
    /// forward in the air with them and lands last. No foot is ever dragged forward on
    /// the ground, the move the paper's boat cannot see (docs/transfer.md "Stepping").
    LandLiftSweepStep,
}

impl Execution {
    /// Every mode, in the order the docs table them.
    pub const ALL: [Execution; 4] = [
        Execution::Simultaneous,
        Execution::LandSweepLift,
        Execution::LandLiftSweep,
        Execution::LandLiftSweepStep,
    ];

    /// The name in TOML, JSON and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Execution::Simultaneous => "simultaneous",
            Execution::LandSweepLift => "land-sweep-lift",
            Execution::LandLiftSweep => "land-lift-sweep",
            Execution::LandLiftSweepStep => "land-lift-sweep-step",
        }
    }
}

impl fmt::Display for Execution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Execution {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Execution::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| {
                format!("unknown execution {s:?}; one of simultaneous, land-sweep-lift, land-lift-sweep, land-lift-sweep-step")
            })
    }
}

/// What a phase does (for logs and tests; the body only needs its target).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseKind {
    /// The whole move at once (simultaneous execution, or a move with nothing to phase).
    Whole,
    /// Legs up at the start swing in the air to their final β.
    Swing,
    /// Legs up at the start and down at the end lower onto the ground.
    Land,
    /// Legs down at the start and the end sweep β on the ground (the power stroke).
    Sweep,
    /// Legs down at the start and up at the end rise, β unchanged.
    Lift,
    /// Legs lifted by `Lift` swing in the air to their final β.
    LiftedSwing,
    /// Legs that stepped forward instead of being dragged (`land-lift-sweep-step`) land.
    StepLand,
}

/// One phase: drive every joint to `to`'s Table 1 angles and wait for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phase {
    pub kind: PhaseKind,
    pub to: Command,
}

/// The controller as the experiment file and `rules.json` record it (`[controller]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Controller {
    /// How a move's joints are sequenced. Default `simultaneous` (the paper).
    pub execution: Execution,
    /// Speed of the power stroke: the β joints of legs that are down before and after a
    /// move (and change β) move at this fraction of their velocity limit, in every
    /// execution mode. Default 1.0 (full speed, the paper). A slower sweep accelerates the
    /// body less, so the zero-moment point moves less.
    pub stroke_speed: f64,
}

impl Default for Controller {
    fn default() -> Self {
        Controller {
            execution: Execution::Simultaneous,
            stroke_speed: 1.0,
        }
    }
}

impl Controller {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let s = self.stroke_speed;
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            return Err(format!(
                "controller.stroke_speed must be in (0, 1] (a fraction of the velocity limit), got {s}"
            ));
        }
        Ok(())
    }

    /// The phases of the move `from → to` (never empty; the last one reaches `to`).
    pub fn phases(&self, from: &Command, to: &Command) -> Vec<Phase> {
        phases(self.execution, from, to)
    }

    /// Legs that sweep on the ground in the move `from → to` (down in both, β changes):
    /// their β joints move at `stroke_speed`.
    pub fn sweeping(from: &Command, to: &Command) -> [bool; N_LEGS] {
        let mut s = [false; N_LEGS];
        for leg in Leg::ALL {
            let (a, b) = (from.leg(leg), to.leg(leg));
            s[leg.index()] = a.is_down() && b.is_down() && forward(a) != forward(b);
        }
        s
    }
}

/// The phases of `from → to` under `execution`; see [`Execution`].
pub fn phases(execution: Execution, from: &Command, to: &Command) -> Vec<Phase> {
    if execution == Execution::Simultaneous {
        return vec![Phase {
            kind: PhaseKind::Whole,
            to: *to,
        }];
    }
    let (a, b) = (from, to);
    let mut now = *from;
    let mut out = Vec::new();
    // Apply `step` to every leg `which` selects; record a phase if anything moved.
    let mut phase = |kind: PhaseKind,
                     which: &dyn Fn(LegAction, LegAction) -> bool,
                     step: &dyn Fn(LegAction, LegAction) -> LegAction| {
        let before = now;
        for leg in Leg::ALL {
            let (x, y) = (a.leg(leg), b.leg(leg));
            if which(x, y) {
                now.0[leg.index()] = step(x, y);
            }
        }
        if now != before {
            out.push(Phase { kind, to: now });
        }
    };
    let up_at_start = |x: LegAction, _: LegAction| !x.is_down();
    let landing = |x: LegAction, y: LegAction| !x.is_down() && y.is_down();
    let sweeping = |x: LegAction, y: LegAction| x.is_down() && y.is_down();
    let lifting = |x: LegAction, y: LegAction| x.is_down() && !y.is_down();
    // Down in both, back → forward: dragged forward unless it steps.
    let dragged =
        |x: LegAction, y: LegAction| x.is_down() && y.is_down() && !forward(x) && forward(y);
    let stepping_sweep = |x: LegAction, y: LegAction| sweeping(x, y) && !dragged(x, y);
    let stepping_lift = |x: LegAction, y: LegAction| lifting(x, y) || dragged(x, y);
    // Up, at the final β.
    let swung = |_: LegAction, y: LegAction| with(forward(y), false);
    let final_ = |_: LegAction, y: LegAction| y;
    // Up, at the starting β.
    let raised = |x: LegAction, _: LegAction| with(forward(x), false);
    phase(PhaseKind::Swing, &up_at_start, &swung);
    phase(PhaseKind::Land, &landing, &final_);
    match execution {
        Execution::LandSweepLift => {
            phase(PhaseKind::Sweep, &sweeping, &final_);
            phase(PhaseKind::Lift, &lifting, &raised);
            phase(PhaseKind::LiftedSwing, &lifting, &final_);
        }
        Execution::LandLiftSweep => {
            phase(PhaseKind::Lift, &lifting, &raised);
            phase(PhaseKind::Sweep, &sweeping, &final_);
            phase(PhaseKind::LiftedSwing, &lifting, &final_);
        }
        Execution::LandLiftSweepStep => {
            phase(PhaseKind::Lift, &stepping_lift, &raised);
            phase(PhaseKind::Sweep, &stepping_sweep, &final_);
            // A stepping leg's final action is down: it swings up, at its final β.
            phase(PhaseKind::LiftedSwing, &stepping_lift, &swung);
            phase(PhaseKind::StepLand, &dragged, &final_);
        }
        Execution::Simultaneous => unreachable!("handled above"),
    }
    if out.is_empty() {
        out.push(Phase {
            kind: PhaseKind::Whole,
            to: *to,
        });
    }
    debug_assert_eq!(out.last().map(|p| p.to), Some(*to));
    out
}

/// Whether an action puts the leg forward (codes 1 and 4).
fn forward(a: LegAction) -> bool {
    matches!(a, LegAction::ForwardDown | LegAction::ForwardUp)
}

/// The action with β forward or back and the foot down or up.
fn with(forward: bool, down: bool) -> LegAction {
    match (forward, down) {
        (true, true) => LegAction::ForwardDown,
        (false, true) => LegAction::BackDown,
        (false, false) => LegAction::BackUp,
        (true, false) => LegAction::ForwardUp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(s: &str) -> Command {
        s.parse().unwrap()
    }

    fn targets(p: &[Phase]) -> Vec<String> {
        p.iter().map(|p| p.to.to_string()).collect()
    }

    #[test]
    fn simultaneous_is_one_phase() {
        let p = phases(Execution::Simultaneous, &c("11111111"), &c("23142314"));
        assert_eq!(targets(&p), ["23142314"]);
        assert_eq!(p[0].kind, PhaseKind::Whole);
    }

    #[test]
    fn land_sweep_lift_orders_the_legs() {
        // L1 lands forward (3 → 1), L2 sweeps back (1 → 2), L3 lifts and swings back
        // (1 → 3), L4 swings in the air (3 → 4); the right side stays.
        let p = phases(Execution::LandSweepLift, &c("31131111"), &c("12341111"));
        assert_eq!(
            p.iter().map(|p| p.kind).collect::<Vec<_>>(),
            [
                PhaseKind::Swing,
                PhaseKind::Land,
                PhaseKind::Sweep,
                PhaseKind::Lift,
                PhaseKind::LiftedSwing
            ]
        );
        // Swing: L1 up at the new β (4), L4 to 4. Land: L1 down (1). Sweep: L2 → 2.
        // Lift: L3 up at its old β (1 → 4). Lifted swing: L3 → 3.
        assert_eq!(
            targets(&p),
            ["41141111", "11141111", "12141111", "12441111", "12341111"]
        );
    }

    #[test]
    fn land_lift_sweep_lifts_before_the_stroke() {
        let p = phases(Execution::LandLiftSweep, &c("31131111"), &c("12341111"));
        assert_eq!(
            targets(&p),
            ["41141111", "11141111", "11441111", "12441111", "12341111"]
        );
        assert_eq!(p[2].kind, PhaseKind::Lift);
        assert_eq!(p[3].kind, PhaseKind::Sweep);
    }

    #[test]
    fn a_leg_that_would_be_dragged_forward_steps_in_the_air() {
        // L1 is dragged forward (2 → 1), L2 sweeps back (1 → 2), L3 lifts (1 → 3).
        let p = phases(Execution::LandLiftSweepStep, &c("21111111"), &c("12311111"));
        assert_eq!(
            p.iter().map(|p| p.kind).collect::<Vec<_>>(),
            [
                PhaseKind::Lift,
                PhaseKind::Sweep,
                PhaseKind::LiftedSwing,
                PhaseKind::StepLand
            ]
        );
        // Lift: L1 up at its old β (3), L3 up at its old β (4). Sweep: L2 → 2 only.
        // Swing: L1 to forward-up (4), L3 to 3. Land: L1 down forward (1).
        assert_eq!(
            targets(&p),
            ["31411111", "32411111", "42311111", "12311111"]
        );
        // Without the rule L1 is dragged in the power stroke.
        let p = phases(Execution::LandLiftSweep, &c("21111111"), &c("12311111"));
        assert_eq!(targets(&p), ["21411111", "12411111", "12311111"]);
        // No phase of the stepping mode moves a foot forward on the ground.
        for (a, b) in [("22222222", "11111111"), ("21342134", "12431243")] {
            let mut at = c(a);
            for p in phases(Execution::LandLiftSweepStep, &at, &c(b)) {
                for leg in Leg::ALL {
                    let (x, y) = (at.leg(leg), p.to.leg(leg));
                    assert!(
                        !(x.is_down() && y.is_down() && !forward(x) && forward(y)),
                        "{a}->{b}: {leg} dragged forward in {:?}",
                        p.kind
                    );
                }
                at = p.to;
            }
            assert_eq!(at, c(b));
        }
    }

    #[test]
    fn empty_phases_are_skipped_and_a_null_move_is_one_phase() {
        // Only a power stroke: one phase.
        let p = phases(Execution::LandSweepLift, &c("11111111"), &c("22221111"));
        assert_eq!(targets(&p), ["22221111"]);
        assert_eq!(p[0].kind, PhaseKind::Sweep);
        let p = phases(Execution::LandLiftSweep, &c("11111111"), &c("11111111"));
        assert_eq!(targets(&p), ["11111111"]);
        assert_eq!(p[0].kind, PhaseKind::Whole);
    }

    #[test]
    fn every_phase_of_every_move_is_one_phase_again_and_support_only_grows_on_landing() {
        // Phasing a phase gives the phase (what lets a servo bus send one write per
        // phase); and through the landing phases no foot leaves the ground.
        let moves = [
            ("31131111", "12341111"),
            ("12341234", "43214321"),
            ("44441111", "11112222"),
            ("23142314", "41324132"),
            ("22222222", "11111111"),
            ("21342134", "12431243"),
        ];
        for e in [
            Execution::LandSweepLift,
            Execution::LandLiftSweep,
            Execution::LandLiftSweepStep,
        ] {
            for (a, b) in moves {
                let mut at = c(a);
                for p in phases(e, &at, &c(b)) {
                    let again = phases(e, &at, &p.to);
                    assert_eq!(targets(&again), [p.to.to_string()], "{e} {a}->{b}");
                    if matches!(p.kind, PhaseKind::Swing | PhaseKind::Land) {
                        assert_eq!(
                            p.to.contact_mask() & at.contact_mask(),
                            at.contact_mask(),
                            "{e} {a}->{b}: {:?} lifts a foot",
                            p.kind
                        );
                    }
                    at = p.to;
                }
                assert_eq!(at, c(b));
            }
        }
    }

    #[test]
    fn sweeping_legs_are_down_in_both_with_beta_changed() {
        let s = Controller::sweeping(&c("11321111"), &c("21121111"));
        assert_eq!(s, [true, false, false, false, false, false, false, false]);
    }

    #[test]
    fn names_round_trip_and_bad_values_are_named() {
        for e in Execution::ALL {
            assert_eq!(e.name().parse::<Execution>().unwrap(), e);
        }
        assert!("phased"
            .parse::<Execution>()
            .unwrap_err()
            .contains("phased"));
        let bad = Controller {
            stroke_speed: 0.0,
            ..Controller::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .contains("controller.stroke_speed"));
    }
}
