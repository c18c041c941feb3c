//! The learning classifier system of the paper (§2, eqs 1–15) in continuous state and
//! action spaces, with the decisions of docs/decisions.md §3.
//!
//! Order within one step (the same for every body):
//! 1. [`ClassifierSystem::observe`] (when learning) updates the sensor ranges d_k with X;
//!    [`ClassifierSystem::decide`] matches every rule
//!    (eqs 3–4), pick the winner by the weighted Boltzmann distribution (eq 5); the
//!    indefinite winner draws a random command.
//! 2. The body executes the command; the task classifies the outcome.
//! 3. [`ClassifierSystem::reinforce`]: push the winner on the chain; bucket brigade from the
//!    winner to the previous winner with the utilities as they were when the winner fired
//!    (eqs 7–8); direct payoff along the chain (eq 6); taxation of a definite winner (eq 9);
//!    evaporation of all rules on reaching the goal (eq 10); reproduction unless the step
//!    went back or fell (eqs 11–15); removal of definite rules below u_min.
//!
//! Files, by what they do: `params` (the parameters and their options), `rule` (eqs 1–2:
//! the rule, sensor vectors and ranges), `columns` (the column-wise, blocked storage of
//! the rules that the hot matching loop reads), `matching` (eqs 3–4), `selection`
//! (eq 5), `credit` (eqs 6–10), `reproduction` (eqs 11–15) and `system` (the
//! [`ClassifierSystem`], one step in the order above). Dependencies run one way:
//! system -> selection -> matching -> columns -> rule, and system -> credit ->
//! reproduction; `params` is read by all.

mod columns;
mod credit;
mod matching;
mod params;
mod reproduction;
mod rule;
mod selection;
mod system;

pub use credit::Credit;
pub use matching::{matching_rate, sigma2};
pub use params::{ClassifierParams, Generalization, IndefiniteUtility, PunishScope};
pub use reproduction::{generalized_weights, reproduction_threshold, Child};
pub use rule::{specificity, Rule, SensorRanges, SensorVec, N_S};
pub use selection::Decision;
pub use system::ClassifierSystem;
