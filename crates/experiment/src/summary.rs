//! The protocol's result and its tables: `summary.csv`, `summary.md`.

use serde::Serialize;

use crate::family::{overrides_label, FamilyVet};
use crate::sweep::SweepRow;
use crate::transfer::Transfer;
use gaitlab_lab::learning::RunSummary;
use gaitlab_lab::markdown::{Align::*, Table};
use gaitlab_lab::vetting::TrialReport;

/// A row of `summary.csv`: the boat columns, then the physics ones (empty when the
/// experiment does not vet).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct SummaryRow {
    seed: u64,
    goals: usize,
    late_goals: usize,
    late_window: usize,
    first_goal: Option<usize>,
    late_median_steps: f64,
    stabilized_episode: Option<usize>,
    final_rules: usize,
    physics_trials_passed: Option<usize>,
    physics_reached_goal: Option<bool>,
    physics_steps: Option<usize>,
    physics_falls: Option<usize>,
    physics_tipped: Option<usize>,
    physics_total_turn_deg: Option<f64>,
    physics_turn_per_cm_deg: Option<f64>,
    physics_distance_walked_m: Option<f64>,
    physics_contact_agreement: Option<f64>,
    transferred: Option<bool>,
    /// The cycle screen (docs/transfer.md): the gait's length, its turn per cm on the
    /// physics model and on the boat, and whether its arc on physics reaches the goal.
    cycle_commands: Option<usize>,
    cycle_physics_turn_per_cm_deg: Option<f64>,
    cycle_boat_turn_per_cm_deg: Option<f64>,
    cycle_reaches_goal: Option<bool>,
    /// Robots of the perturbed family this rule set transferred to, and their number.
    family_transferred: Option<usize>,
    family_robots: Option<usize>,
}

/// How the (rule set, perturbed robot) pairs of a family fared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct FamilyCounts {
    /// Pairs that passed vetting.
    pub transferred: usize,
    /// Pairs whose first trial reached the goal (falls allowed).
    pub reached_goal: usize,
    /// Pairs vetted.
    pub pairs: usize,
}

/// The result of the protocol: one summary per seed, in seed order of the file.
#[derive(Clone, Debug)]
pub struct ExperimentResult {
    pub name: String,
    pub episodes: usize,
    pub runs: Vec<RunSummary>,
    /// The vetting of each run's rule set, same order (empty when not vetted).
    pub transfers: Vec<Transfer>,
    /// The sweep, one row per value (empty without one).
    pub sweep: Vec<SweepRow>,
    /// The vetting on each robot of the perturbed family (empty without one).
    pub family: Vec<FamilyVet>,
    /// What the run cost on this machine (never written to a reproducible output).
    pub wall: WallTime,
    /// Where the episodes ran, for the title: "on the boat model" (the paper), "on the
    /// physics model", or with fine-tuning ", then K on the physics model" after it.
    pub learned: String,
}

/// Wall-clock cost of an experiment's parts, s: learning (boat, physics and
/// fine-tuning episodes) and vetting (nominal, sweep and family).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WallTime {
    pub learning_s: f64,
    pub vetting_s: f64,
}

fn opt(v: Option<usize>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

/// A turn per cm walked for a table: two decimals, `-` for a trial that did not walk.
pub(crate) fn per_cm(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:+.2}°"))
}

impl ExperimentResult {
    /// Runs whose robot reached the goal in every episode of the late window.
    pub(crate) fn learned(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.late_goals == r.late_window)
            .count()
    }

    /// Rule sets that passed vetting on the physics model.
    pub(crate) fn transferred(&self) -> usize {
        self.transfers.iter().filter(|t| t.transferred()).count()
    }

    fn transfer_of(&self, seed: u64) -> Option<&Transfer> {
        self.transfers.iter().find(|t| t.seed == seed)
    }

    /// Robots of the family the rule set of `seed` transferred to.
    pub(crate) fn family_transfers_of(&self, seed: u64) -> usize {
        self.family
            .iter()
            .filter(|f| {
                f.transfers
                    .iter()
                    .any(|t| t.seed == seed && t.transferred())
            })
            .count()
    }

    /// Every vetting on the family, counted.
    pub(crate) fn family_counts(&self) -> FamilyCounts {
        let mut c = FamilyCounts::default();
        for v in self.family.iter().flat_map(|f| &f.transfers) {
            c.pairs += 1;
            c.transferred += v.transferred() as usize;
            c.reached_goal += v.first().is_some_and(|f| f.reached_goal) as usize;
        }
        c
    }

    /// Reports of the first trial on the nominal robot.
    pub(crate) fn nominal_trials(&self) -> Vec<&TrialReport> {
        self.transfers.iter().filter_map(|t| t.first()).collect()
    }

    /// Reports of the first trial on every robot of the family.
    pub(crate) fn family_trials(&self) -> Vec<&TrialReport> {
        self.family
            .iter()
            .flat_map(|f| &f.transfers)
            .filter_map(|t| t.first())
            .collect()
    }

    pub(crate) fn rows(&self) -> Vec<SummaryRow> {
        self.runs
            .iter()
            .map(|r| {
                let t = self.transfer_of(r.seed);
                let first = t.and_then(|t| t.first());
                SummaryRow {
                    seed: r.seed,
                    goals: r.goals,
                    late_goals: r.late_goals,
                    late_window: r.late_window,
                    first_goal: r.first_goal,
                    late_median_steps: r.late_median_steps,
                    stabilized_episode: r.stabilized_episode,
                    final_rules: r.final_rules,
                    physics_trials_passed: t.map(|t| t.report.verdict.trials_passed),
                    physics_reached_goal: first.map(|f| f.reached_goal),
                    physics_steps: first.map(|f| f.steps),
                    physics_falls: first.map(|f| f.falls),
                    physics_tipped: first.map(|f| f.tipped),
                    physics_total_turn_deg: first.map(|f| f.total_turn_deg),
                    physics_turn_per_cm_deg: first.and_then(|f| f.turn_per_cm_deg),
                    physics_distance_walked_m: first.map(|f| f.distance_walked_m),
                    physics_contact_agreement: first.map(|f| f.contacts.agreement),
                    transferred: t.map(|t| t.transferred()),
                    cycle_commands: t.map(|t| t.report.cycle_screen.cycle.len()),
                    cycle_physics_turn_per_cm_deg: t
                        .and_then(|t| t.report.cycle_screen.physics.as_ref()?.turn_per_cm_deg),
                    cycle_boat_turn_per_cm_deg: t
                        .and_then(|t| t.report.cycle_screen.boat.as_ref()?.turn_per_cm_deg),
                    cycle_reaches_goal: t.map(|t| t.report.cycle_screen.passes()),
                    family_transferred: (!self.family.is_empty())
                        .then(|| self.family_transfers_of(r.seed)),
                    family_robots: (!self.family.is_empty()).then_some(self.family.len()),
                }
            })
            .collect()
    }

    /// The summary as a Markdown table with a headline.
    pub fn markdown(&self) -> String {
        let mut s = self.seed_table();
        s.push_str(&self.totals());
        if !self.family.is_empty() {
            s.push_str(&self.family_section());
        }
        s.push_str(&self.sweep_section());
        s
    }

    /// The title and one row per seed: boat columns, then physics and family ones.
    fn seed_table(&self) -> String {
        let vetted = !self.transfers.is_empty();
        let mut s = format!(
            "# {}: {} runs × {} episodes {}{}\n\n",
            self.name,
            self.runs.len(),
            self.episodes,
            self.learned,
            if vetted {
                ", each rule set vetted on the physics model"
            } else {
                ""
            }
        );
        let w = self.runs.first().map_or(0, |r| r.late_window);
        let (last, median) = (
            format!("goals in last {w}"),
            format!("median steps (last {w})"),
        );
        let mut header = vec![
            "seed",
            "goals",
            last.as_str(),
            "first goal",
            "steps stabilized at",
            median.as_str(),
            "final rules",
        ];
        let mut align = vec![Right; 7];
        let fam = !self.family.is_empty();
        if vetted {
            header.extend([
                "physics: goal",
                "steps",
                "falls (tipped)",
                "turned",
                "turn per cm",
                "transfers",
                "cycle screen: commands",
                "turn per cm, physics / boat",
                "arc reaches goal",
            ]);
            align.extend([
                Center, Right, Right, Right, Right, Center, Right, Right, Center,
            ]);
        }
        if fam {
            header.push("perturbed robots transferred to");
            align.push(Right);
        }
        let mut table = Table::new(&header).align(&align);
        for r in &self.runs {
            let mut cells = vec![
                r.seed.to_string(),
                r.goals.to_string(),
                r.late_goals.to_string(),
                opt(r.first_goal),
                opt(r.stabilized_episode),
                r.late_median_steps.to_string(),
                r.final_rules.to_string(),
            ];
            if let Some(t) = self.transfer_of(r.seed) {
                match t.first() {
                    Some(f) => cells.extend([
                        (if f.reached_goal { "yes" } else { "no" }).to_string(),
                        f.steps.to_string(),
                        format!("{} ({})", f.falls, f.tipped),
                        format!("{:+.0}°", f.total_turn_deg),
                        per_cm(f.turn_per_cm_deg),
                        (if t.transferred() { "**yes**" } else { "no" }).to_string(),
                    ]),
                    None => cells.extend(["-"; 6].map(String::from)),
                }
                let c = &t.report.cycle_screen;
                let tpc = |a: &Option<gaitlab_lab::vetting::Arc>| {
                    per_cm(a.as_ref().and_then(|a| a.turn_per_cm_deg))
                };
                cells.extend([
                    c.cycle.len().to_string(),
                    format!("{} / {}", tpc(&c.physics), tpc(&c.boat)),
                    (if c.passes() { "yes" } else { "no" }).to_string(),
                ]);
            }
            if fam {
                cells.push(format!(
                    "{} of {}",
                    self.family_transfers_of(r.seed),
                    self.family.len()
                ));
            }
            table.row(cells);
        }
        s.push_str(&table.to_string());
        s
    }

    /// Rule sets whose gait's arc on physics reaches the goal (the cycle screen).
    pub(crate) fn cycle_screen_passes(&self) -> usize {
        self.transfers
            .iter()
            .filter(|t| t.report.cycle_screen.passes())
            .count()
    }

    /// How many runs learned and how many rule sets transfer.
    fn totals(&self) -> String {
        let vetted = !self.transfers.is_empty();
        let w = self.runs.first().map_or(0, |r| r.late_window);
        let mut s = String::new();
        s.push_str(&format!(
            "\n**{} of {} runs** reach the goal in every one of the last {w} episodes on the boat.\n",
            self.learned(),
            self.runs.len()
        ));
        if vetted {
            let reached = self
                .transfers
                .iter()
                .filter(|t| t.first().is_some_and(|f| f.reached_goal))
                .count();
            s.push_str(&format!(
                "\n**{} of {} rule sets transfer** to the physics model: {}. The paper: 7 of 10 ran the real robot. Falls allowed, {} of {} reach the goal.\n",
                self.transferred(),
                self.transfers.len(),
                "reach the goal within the task's command cap with no fall, in every trial",
                reached,
                self.transfers.len()
            ));
            s.push_str(&format!(
                "\nThe cycle screen: the gaits of **{} of {}** rule sets, walked open loop on physics, make an arc that reaches the goal.\n",
                self.cycle_screen_passes(),
                self.transfers.len()
            ));
        }
        s
    }

    /// The perturbed family's counts and one row per robot.
    fn family_section(&self) -> String {
        let mut s = String::new();
        let FamilyCounts {
            transferred: t,
            reached_goal: r,
            pairs: n,
        } = self.family_counts();
        s.push_str(&format!(
            "\n## Perturbed family\n\n**{t} of {n}** (rule set, robot) pairs transfer; falls allowed, {r} of {n} reach the goal.\n\n"
        ));
        let mut table = Table::new(&["robot", "parameters", "transfer", "reached goal"])
            .align(&[Right, Plain, Right, Right]);
        for f in &self.family {
            let k = f.transfers.len();
            table.row(vec![
                f.robot.to_string(),
                overrides_label(&f.overrides),
                format!(
                    "{} of {k}",
                    f.transfers.iter().filter(|t| t.transferred()).count()
                ),
                format!(
                    "{} of {k}",
                    f.transfers
                        .iter()
                        .filter(|t| t.first().is_some_and(|x| x.reached_goal))
                        .count()
                ),
            ]);
        }
        s.push_str(&table.to_string());
        s
    }

    /// The sweep's table (empty without a sweep).
    fn sweep_section(&self) -> String {
        let mut s = String::new();
        if let Some(first) = self.sweep.first() {
            s.push_str(&format!("\n## Sweep of {}\n\n", first.parameter));
            let mut table = Table::new(&[
                first.parameter.as_str(),
                "transfer",
                "reached goal",
                "mean falls",
                "median steps to goal",
            ])
            .align(&[Right; 5]);
            for r in &self.sweep {
                table.row(vec![
                    r.value.to_string(),
                    format!("{} of {}", r.transferred, r.total),
                    format!("{} of {}", r.reached_goal, r.total),
                    format!("{:.1}", r.mean_falls),
                    r.median_steps_to_goal
                        .map_or("-".into(), |m| format!("{m}")),
                ]);
            }
            s.push_str(&table.to_string());
        }
        s
    }
}
