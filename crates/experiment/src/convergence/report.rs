//! What a convergence study found: each setting's measures against the reference, the
//! criteria it meets, the cheapest setting that meets them all, and the Markdown table.

use serde::Serialize;

use crate::convergence::file::{Criteria, Setting};
use crate::convergence::measure::{Example1, Move, RuleSetRun, Standing};
use gaitlab_core::action::Command;
use gaitlab_core::stats::rms;
use gaitlab_lab::markdown::{Align::*, Table};

/// Version of `convergence.json`.
pub(crate) const SCHEMA: u32 = 2;

/// How many disagreeing commands a result names.
const MAX_EXAMPLES: usize = 20;

/// RMS differences of the design's per-move motion from the reference's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MoveRms {
    pub forward_cm: f64,
    pub sideways_cm: f64,
    pub rotation_deg: f64,
}

/// The criteria made absolute: what the reference and its finer run resolve, scaled as
/// the criteria say. A candidate is judged against these.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerances {
    /// Example 1's noise floor: the larger |sideways| (mm) and |rotation| (°) of the
    /// reference and its finer run, times `example_1_symmetry`.
    pub example_1_sideways_mm: f64,
    pub example_1_rotation_deg: f64,
    /// The largest |forward − the reference's forward| of Example 1, cm.
    pub example_1_forward_cm: f64,
    pub standing_agreement: f64,
    /// The reference's own per-move spread: its RMS difference from its finer run.
    pub spread: MoveRms,
    /// The largest per-move RMS difference from the reference: the spread times
    /// `move_rms_spread`.
    pub move_rms: MoveRms,
}

impl Tolerances {
    /// The tolerances of `criteria`, from the reference's measures `r` and its finer
    /// run's `f`.
    pub(crate) fn new(criteria: &Criteria, r: &Measured, f: &Measured) -> Self {
        let spread = move_rms(f, r);
        let k = criteria.move_rms_spread;
        let s = criteria.example_1_symmetry;
        Tolerances {
            example_1_sideways_mm: s * r
                .example_1
                .sideways_mm
                .abs()
                .max(f.example_1.sideways_mm.abs()),
            example_1_rotation_deg: s * r
                .example_1
                .rotation_deg
                .abs()
                .max(f.example_1.rotation_deg.abs()),
            example_1_forward_cm: criteria.example_1_forward * r.example_1.forward_cm.abs(),
            standing_agreement: criteria.standing_agreement,
            spread,
            move_rms: MoveRms {
                forward_cm: k * spread.forward_cm,
                sideways_cm: k * spread.sideways_cm,
                rotation_deg: k * spread.rotation_deg,
            },
        }
    }
}

/// Which criteria a setting meets (None: not measured).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Checks {
    pub example_1: bool,
    pub standing: bool,
    pub moves: bool,
    pub frozen_verdicts: Option<bool>,
    pub learning_verdicts: Option<bool>,
}

impl Checks {
    /// The measures that need no rule-set vetting all pass.
    pub(crate) fn cheap(&self) -> bool {
        self.example_1 && self.standing && self.moves
    }

    /// Every criterion was measured and met.
    pub(crate) fn all(&self) -> bool {
        self.cheap() && self.frozen_verdicts == Some(true) && self.learning_verdicts == Some(true)
    }
}

/// One setting's measures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettingResult {
    pub label: String,
    pub setting: Setting,
    pub iterations_per_second: f64,
    pub example_1: Example1,
    /// Of the commands executed from standing: how many ended stable, the share whose
    /// verdict equals the reference's (None: not measured, the finer run), and the
    /// first commands that differ.
    pub standing_stable: usize,
    pub standing_agreement: Option<f64>,
    pub standing_disagreements: Vec<String>,
    /// Simulated time and steps of the from-standing commands.
    pub standing_simulated_s: f64,
    pub standing_steps: u64,
    /// Designed moves that ended unstable (the design avoids falls).
    pub moves_fell: usize,
    pub move_rms: MoveRms,
    /// One trial per rule set, seed order; None when not vetted under this setting.
    pub frozen: Option<Vec<RuleSetRun>>,
    pub learning: Option<Vec<RuleSetRun>>,
    pub checks: Checks,
}

/// The raw measures of a setting, before comparison.
pub(crate) struct Measured {
    pub setting: Setting,
    pub example_1: Example1,
    pub standing: Standing,
    pub moves: Vec<Move>,
    pub frozen: Option<Vec<RuleSetRun>>,
    pub learning: Option<Vec<RuleSetRun>>,
}

/// RMS differences of `m`'s per-move motion from `r`'s.
fn move_rms(m: &Measured, r: &Measured) -> MoveRms {
    let diff = |f: fn(&Move) -> f64| -> f64 {
        rms(m.moves.iter().zip(&r.moves).map(|(a, b)| f(a) - f(b)))
    };
    MoveRms {
        forward_cm: diff(|m| m.0),
        sideways_cm: diff(|m| m.1),
        rotation_deg: diff(|m| m.2),
    }
}

/// Compare `m` with the reference's measures `r` (the reference compares with itself)
/// against the tolerances `t`.
pub(crate) fn compare(
    m: &Measured,
    r: &Measured,
    commands: &[Command],
    t: &Tolerances,
) -> SettingResult {
    let measured_standing = !m.standing.stable.is_empty();
    let same = m
        .standing
        .stable
        .iter()
        .zip(&r.standing.stable)
        .filter(|(a, b)| a == b)
        .count();
    let agreement = measured_standing.then(|| same as f64 / commands.len().max(1) as f64);
    let disagreements = commands
        .iter()
        .zip(m.standing.stable.iter().zip(&r.standing.stable))
        .filter(|(_, (a, b))| a != b)
        .take(MAX_EXAMPLES)
        .map(|(c, _)| c.to_string())
        .collect();
    let move_rms = move_rms(m, r);
    let e = &m.example_1;
    let verdicts = |a: &Option<Vec<RuleSetRun>>, b: &Option<Vec<RuleSetRun>>| match (a, b) {
        (Some(a), Some(b)) => Some(a.iter().map(|t| t.passed).eq(b.iter().map(|t| t.passed))),
        _ => None,
    };
    let checks = Checks {
        example_1: e.stable
            && e.sideways_mm.abs() <= t.example_1_sideways_mm
            && e.rotation_deg.abs() <= t.example_1_rotation_deg
            && (e.forward_cm - r.example_1.forward_cm).abs() <= t.example_1_forward_cm,
        standing: agreement.is_some_and(|a| a >= t.standing_agreement),
        moves: move_rms.forward_cm <= t.move_rms.forward_cm
            && move_rms.sideways_cm <= t.move_rms.sideways_cm
            && move_rms.rotation_deg <= t.move_rms.rotation_deg,
        frozen_verdicts: verdicts(&m.frozen, &r.frozen),
        learning_verdicts: verdicts(&m.learning, &r.learning),
    };
    SettingResult {
        label: m.setting.label(),
        setting: m.setting,
        iterations_per_second: m.setting.iterations_per_second(),
        example_1: m.example_1,
        standing_stable: m.standing.stable.iter().filter(|s| **s).count(),
        standing_agreement: agreement,
        standing_disagreements: disagreements,
        standing_simulated_s: m.standing.simulated_s,
        standing_steps: m.standing.steps,
        moves_fell: m.moves.iter().filter(|m| m.3).count(),
        move_rms,
        frozen: m.frozen.clone(),
        learning: m.learning.clone(),
        checks,
    }
}

/// A whole study (`convergence.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Study {
    pub schema: u32,
    pub name: String,
    /// Seed of the command sample, and its size; the design's transitions.
    pub seed: u64,
    pub commands: usize,
    pub transitions: usize,
    pub criteria: Criteria,
    /// The criteria made absolute from the reference and its finer run.
    pub tolerances: Tolerances,
    /// Where the rule sets came from (the experiment file), if any.
    pub rule_sets: Option<String>,
    pub reference: SettingResult,
    /// The reference's finer run, compared with the reference: its spread.
    pub finer: SettingResult,
    pub candidates: Vec<SettingResult>,
    /// The candidate with the fewest solver iterations (substeps) per simulated second
    /// (then the fewest sweeps) that meets every criterion; None if none does.
    pub chosen: Option<String>,
}

/// The cheapest candidate meeting every criterion.
pub(crate) fn choose(candidates: &[SettingResult]) -> Option<&SettingResult> {
    candidates.iter().filter(|c| c.checks.all()).min_by(|a, b| {
        let key = |c: &SettingResult| {
            (
                c.iterations_per_second,
                c.setting.pgs_iterations,
                c.setting.joints == gaitlab_physics::JointModel::Multibody,
            )
        };
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

/// Passed / reached the goal / total falls of a set of vetting trials.
fn vetting_cell(runs: &Option<Vec<RuleSetRun>>) -> String {
    match runs {
        None => "—".into(),
        Some(r) => format!(
            "{} / {} / {}",
            r.iter().filter(|t| t.passed).count(),
            r.iter().filter(|t| t.reached_goal).count(),
            r.iter().map(|t| t.falls).sum::<usize>()
        ),
    }
}

fn mark(ok: bool) -> &'static str {
    if ok {
        "yes"
    } else {
        "**no**"
    }
}

impl Study {
    /// The study table and, per rule set, the verdicts and falls under each setting
    /// that vetted them.
    pub fn markdown(&self) -> String {
        let t = &self.tolerances;
        let c = &self.criteria;
        let mut s = format!(
            "# {}\n\nReference: {}; its finer run: {}. {} commands executed from standing \
             (seed {}), {} designed moves.\n\nCriteria, stated against what the reference \
             itself resolves: Example 1 |sideways| ≤ {:.3} mm and |rotation| ≤ {:.3}° ({} × \
             the larger asymmetry of the reference and its finer run) and forward within \
             {:.3} cm of the reference's ({} %); from-standing verdicts ≥ {} % equal to the \
             reference's; per-move RMS ≤ {:.3} cm forward, {:.3} cm sideways and {:.3}° \
             ({} × the reference's own spread: {:.3} cm, {:.3} cm, {:.3}° from its finer run); \
             the rule sets' verdicts identical to the reference's, frozen and learning.\n\n",
            self.name,
            self.reference.label,
            self.finer.label,
            self.commands,
            self.seed,
            self.transitions,
            t.example_1_sideways_mm,
            t.example_1_rotation_deg,
            c.example_1_symmetry,
            t.example_1_forward_cm,
            c.example_1_forward * 100.0,
            c.standing_agreement * 100.0,
            t.move_rms.forward_cm,
            t.move_rms.sideways_cm,
            t.move_rms.rotation_deg,
            c.move_rms_spread,
            t.spread.forward_cm,
            t.spread.sideways_cm,
            t.spread.rotation_deg,
        );
        let mut table = Table::new(&[
            "setting",
            "substeps/s",
            "Ex 1 forward cm",
            "Ex 1 sideways mm",
            "Ex 1 rotation °",
            "standing agreement %",
            "RMS Δv cm",
            "RMS sideways cm",
            "RMS Δθ °",
            "frozen pass / goal / falls",
            "learning pass / goal / falls",
            "meets all",
        ])
        .align(&[
            Plain, Right, Right, Right, Right, Right, Right, Right, Right, Right, Right, Center,
        ]);
        let rows = [&self.finer, &self.reference]
            .into_iter()
            .chain(&self.candidates);
        for r in rows {
            let e = &r.example_1;
            let is_ref = std::ptr::eq(r, &self.reference);
            let is_finer = std::ptr::eq(r, &self.finer);
            let role = if is_ref {
                " (reference)"
            } else if is_finer {
                " (finer run)"
            } else {
                ""
            };
            table.row(vec![
                format!("{}{role}", r.label),
                format!("{:.0}", r.iterations_per_second),
                format!("{:.2}", e.forward_cm),
                format!("{:+.3}", e.sideways_mm),
                format!("{:+.3}", e.rotation_deg),
                r.standing_agreement
                    .map_or("—".into(), |a| format!("{:.2}", a * 100.0)),
                format!("{:.3}", r.move_rms.forward_cm),
                format!("{:.3}", r.move_rms.sideways_cm),
                format!("{:.3}", r.move_rms.rotation_deg),
                vetting_cell(&r.frozen),
                vetting_cell(&r.learning),
                if is_ref || is_finer {
                    "—"
                } else {
                    mark(r.checks.all())
                }
                .to_string(),
            ]);
        }
        s.push_str(&table.to_string());
        s.push_str(&format!(
            "\nChosen (fewest substeps per simulated second meeting every \
             criterion): **{}**.\n",
            self.chosen.as_deref().unwrap_or("none")
        ));
        s.push_str(&self.rule_set_table());
        s
    }

    /// Per rule set: passed (P) or not, and falls, under each setting that vetted it.
    fn rule_set_table(&self) -> String {
        let vetted: Vec<&SettingResult> = std::iter::once(&self.reference)
            .chain(&self.candidates)
            .filter(|r| r.frozen.is_some() || r.learning.is_some())
            .collect();
        let Some(first) = vetted.first() else {
            return String::new();
        };
        let seeds: Vec<u64> = first
            .frozen
            .iter()
            .chain(&first.learning)
            .flatten()
            .map(|t| t.seed)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut s = String::from(
            "\nPer rule set: frozen / learning, `P` passed, then falls (`goal` when it \
             reached the goal without passing).\n\n",
        );
        let columns: Vec<String> = std::iter::once("setting".to_string())
            .chain(seeds.iter().map(|seed| format!("seed {seed}")))
            .collect();
        let mut table = Table::new(&columns);
        let cell = |runs: &Option<Vec<RuleSetRun>>, seed: u64| -> String {
            runs.as_ref()
                .and_then(|r| r.iter().find(|t| t.seed == seed))
                .map_or("—".into(), |t| {
                    if t.passed {
                        "P 0".into()
                    } else if t.reached_goal {
                        format!("goal {}", t.falls)
                    } else {
                        t.falls.to_string()
                    }
                })
        };
        for r in vetted {
            table.row(
                std::iter::once(r.label.clone())
                    .chain(seeds.iter().map(|&seed| {
                        format!("{} / {}", cell(&r.frozen, seed), cell(&r.learning, seed))
                    }))
                    .collect(),
            );
        }
        s.push_str(&table.to_string());
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_physics::JointModel;

    fn setting(dt: f64, iterations: usize) -> Setting {
        Setting {
            dt,
            solver_iterations: iterations,
            pgs_iterations: 8,
            joints: JointModel::Multibody,
        }
    }

    fn measured(dt: f64, iterations: usize, stable: &[bool], moves: &[Move]) -> Measured {
        Measured {
            setting: setting(dt, iterations),
            example_1: Example1 {
                forward_cm: 7.5,
                sideways_mm: 0.1,
                rotation_deg: 0.01,
                stable: true,
            },
            standing: Standing {
                stable: stable.to_vec(),
                simulated_s: 1.0,
                steps: 10,
                busy_s: 0.1,
            },
            moves: moves.to_vec(),
            frozen: None,
            learning: None,
        }
    }

    fn commands(n: usize) -> Vec<Command> {
        (0..n).filter_map(Command::from_index).collect()
    }

    #[test]
    fn agreement_and_move_rms_are_measured_against_the_reference() {
        let r = measured(
            0.001,
            8,
            &[true, true, false, false],
            &[(1.0, 0.0, 0.0, false); 2],
        );
        let m = measured(
            0.002,
            4,
            &[true, false, false, false],
            &[(1.3, 0.0, 1.0, false), (0.7, 0.0, -1.0, false)],
        );
        let c = compare(&m, &r, &commands(4), &tolerances(&r));
        assert_eq!(c.standing_agreement, Some(0.75));
        assert_eq!(c.standing_disagreements, vec![commands(4)[1].to_string()]);
        assert!((c.move_rms.forward_cm - 0.3).abs() < 1e-12);
        assert_eq!(c.move_rms.rotation_deg, 1.0);
        assert!(c.checks.example_1 && !c.checks.standing && !c.checks.moves);
        assert_eq!(c.checks.frozen_verdicts, None);
        assert!(!c.checks.all());
    }

    /// Tolerances from `r` and a finer run 0.2 cm / 0.1 cm / 0.4° off it per move, with
    /// an Example 1 asymmetry of 0.3 mm and 0.02°.
    fn tolerances(r: &Measured) -> Tolerances {
        let mut f = measured(0.0005, 8, &[], &[]);
        f.moves = r
            .moves
            .iter()
            .map(|m| (m.0 + 0.2, m.1 - 0.1, m.2 + 0.4, m.3))
            .collect();
        f.example_1.sideways_mm = -0.3;
        f.example_1.rotation_deg = 0.02;
        Tolerances::new(&Criteria::default(), r, &f)
    }

    #[test]
    fn tolerances_are_the_references_own_spread_times_the_criteria() {
        let r = measured(0.001, 8, &[true], &[(1.0, 0.5, 2.0, false); 3]);
        let t = tolerances(&r);
        // Example 1: the larger of the reference's 0.1 mm / 0.01° and the finer run's
        // 0.3 mm / 0.02°; forward 3 % of 7.5 cm.
        assert!((t.example_1_sideways_mm - 0.3).abs() < 1e-12);
        assert!((t.example_1_rotation_deg - 0.02).abs() < 1e-12);
        assert!((t.example_1_forward_cm - 0.225).abs() < 1e-12);
        assert!((t.spread.forward_cm - 0.2).abs() < 1e-12);
        assert!((t.move_rms.forward_cm - 0.3).abs() < 1e-12);
        assert!((t.move_rms.sideways_cm - 0.15).abs() < 1e-12);
        assert!((t.move_rms.rotation_deg - 0.6).abs() < 1e-12);
        // A candidate 0.29 cm off per move passes, 0.31 cm fails.
        let off = |d: f64| {
            let mut m = measured(0.002, 4, &[true], &[]);
            m.moves = r.moves.iter().map(|x| (x.0 + d, x.1, x.2, x.3)).collect();
            compare(&m, &r, &commands(1), &t).checks.moves
        };
        assert!(off(0.29) && !off(0.31));
    }

    #[test]
    fn example_1_must_be_symmetric_and_as_long_within_the_tolerances() {
        let r = measured(0.001, 8, &[true], &[]);
        let t = tolerances(&r);
        let mut m = measured(0.002, 4, &[true], &[]);
        let check = |m: &Measured| compare(m, &r, &commands(1), &t).checks.example_1;
        assert!(check(&m));
        m.example_1.sideways_mm = -0.31;
        assert!(!check(&m));
        m.example_1.sideways_mm = 0.29;
        assert!(check(&m));
        m.example_1.rotation_deg = 0.021;
        assert!(!check(&m));
        m.example_1.rotation_deg = 0.0;
        // 3 % of the reference's 7.5 cm: 7.3 passes, 7.2 does not.
        m.example_1.forward_cm = 7.3;
        assert!(check(&m));
        m.example_1.forward_cm = 7.2;
        assert!(!check(&m));
        m.example_1.forward_cm = 7.5;
        m.example_1.stable = false;
        assert!(!check(&m));
    }

    #[test]
    fn the_cheapest_setting_meeting_every_criterion_is_chosen() {
        let run = |passed: bool| RuleSetRun {
            seed: 1,
            passed,
            reached_goal: passed,
            falls: 0,
            steps: 10,
            simulated_s: 1.0,
        };
        let mut r = measured(0.001, 8, &[true], &[]);
        r.frozen = Some(vec![run(true)]);
        r.learning = Some(vec![run(true)]);
        let t = tolerances(&r);
        let with = |dt: f64, it: usize, frozen: Option<bool>, learning: Option<bool>| {
            let mut m = measured(dt, it, &[true], &[]);
            m.frozen = frozen.map(|p| vec![run(p)]);
            m.learning = learning.map(|p| vec![run(p)]);
            compare(&m, &r, &commands(1), &t)
        };
        // 10 ms 1 substep: cheapest but its frozen verdict differs; 10 ms 2 substeps:
        // its learning verdict differs; 5 ms 4 substeps (800/s) beats 2 ms 2 (1000/s);
        // unvetted settings are not chosen.
        let candidates = vec![
            with(0.01, 1, Some(false), Some(true)),
            with(0.01, 2, Some(true), Some(false)),
            with(0.002, 2, Some(true), Some(true)),
            with(0.005, 4, Some(true), Some(true)),
            with(0.004, 1, None, None),
        ];
        assert_eq!(choose(&candidates).unwrap().label, "multibody 5 ms 4×8");
        assert!(choose(&candidates[..2]).is_none());
    }
}
