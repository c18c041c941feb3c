//! A comparison of boat models (an experiment file with `[[arm]]` tables, e.g.
//! `experiments/reality-gap.toml`): the paper's protocol runs once per arm, each arm
//! learning on its own boat (the paper's parameters, calibrated on physics, calibrated
//! with noise, ...), every arm's rule sets vetted on the same nominal robot and the same
//! perturbed family; one table of transfer rates, steps, falls and turning (total and per cm walked).

use gaitlab_physics::PhysicsSpec;
use std::path::Path;

use serde::Serialize;

use crate::part::Part;
use crate::summary::per_cm;
use crate::{mean_falls, median_steps_to_goal, ExperimentError, ExperimentFile, ExperimentResult};
use gaitlab_boat::BoatParams;
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::progress::{Phase, Progress};
use gaitlab_core::stats::median;
use gaitlab_lab::calibration::{self, Calibration};
use gaitlab_lab::files;
use gaitlab_lab::learning::LearnOn;
use gaitlab_lab::markdown::{Align::*, Table};
use gaitlab_lab::outputs::{self, OutputError};
use gaitlab_lab::vetting::TrialReport;
use gaitlab_plot::{self as plot, ArmBar};

/// What one arm cost in wall-clock time (`timing.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct TimingRow {
    pub arm: String,
    pub seeds: usize,
    pub learning_s: f64,
    pub vetting_s: f64,
}

/// One arm's outcome.
#[derive(Clone, Debug)]
pub struct ArmResult {
    pub name: String,
    /// The boat parameters it learned on.
    pub boat: BoatParams,
    /// The controller it learned and was vetted under.
    pub controller: Controller,
    /// Where its episodes ran, how many, and the fine-tuning episodes on physics after.
    pub learn_on: LearnOn,
    pub episodes: usize,
    pub fine_tune_episodes: usize,
    /// Its grounding rounds and their episodes (0: none).
    pub grounding_rounds: usize,
    pub grounding_episodes: usize,
    pub result: ExperimentResult,
}

/// The outcome of a comparison.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub name: String,
    pub seeds: Vec<u64>,
    /// The calibration the calibrated arms used, if any did.
    pub calibration: Option<Calibration>,
    pub arms: Vec<ArmResult>,
    /// The family's trials ended at their first fall: its goals, steps, falls and
    /// turns are partial.
    pub family_stopped_at_fall: bool,
}

/// A row of `comparison.csv` (and of the Markdown table).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct ComparisonRow {
    pub arm: String,
    pub p: f64,
    pub q: f64,
    pub c_v: f64,
    pub c_theta: f64,
    pub noise: bool,
    /// The measured table's keys (0: the boat's form only).
    pub table_keys: usize,
    /// The boat's form: `linear` (eqs 16–22) or `legs`.
    pub motion: String,
    pub execution: String,
    pub stroke_speed: f64,
    /// `boat` or `physics`, and the episodes there.
    pub learn_on: String,
    pub episodes: usize,
    pub fine_tune_episodes: usize,
    /// Grounding rounds × their episodes (0: none).
    pub grounding_rounds: usize,
    pub grounding_episodes: usize,
    /// Runs that reached the goal in every late episode on the boat.
    pub learned: usize,
    pub runs: usize,
    /// Rule sets that transfer to the nominal physics robot.
    pub nominal_transferred: usize,
    /// Rule sets whose gait's arc on physics reaches the goal (the cycle screen).
    pub cycle_screen_passes: usize,
    pub nominal_reached_goal: usize,
    /// (rule set, robot) pairs of the perturbed family that transfer, and their number.
    pub family_transferred: usize,
    pub family_reached_goal: usize,
    pub family_pairs: usize,
    /// Median commands to the goal on physics of the trials that reached it (nominal,
    /// then family).
    pub nominal_median_steps_to_goal: Option<f64>,
    pub family_median_steps_to_goal: Option<f64>,
    /// Mean falls per trial.
    pub nominal_mean_falls: f64,
    pub family_mean_falls: f64,
    /// Median |total turn| (unwrapped) over the trials, degrees.
    pub nominal_median_abs_turn_deg: f64,
    pub family_median_abs_turn_deg: f64,
    /// Median |turn per cm walked| over the trials that walked, degrees per cm.
    pub nominal_median_abs_turn_per_cm_deg: f64,
    pub family_median_abs_turn_per_cm_deg: f64,
    /// Seeds whose rule set transferred to the nominal robot.
    pub nominal_seeds: String,
}

fn median_abs_turn(trials: &[&TrialReport]) -> f64 {
    let mut v: Vec<f64> = trials.iter().map(|t| t.total_turn_deg.abs()).collect();
    median(&mut v)
}

fn median_abs_turn_per_cm(trials: &[&TrialReport]) -> f64 {
    let mut v: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.turn_per_cm_deg.map(f64::abs))
        .collect();
    median(&mut v)
}

impl ArmResult {
    /// The arm's row of the comparison table.
    pub(crate) fn row(&self) -> ComparisonRow {
        let r = &self.result;
        let nominal = r.nominal_trials();
        let family = r.family_trials();
        let fc = r.family_counts();
        ComparisonRow {
            arm: self.name.clone(),
            p: self.boat.p,
            q: self.boat.q,
            c_v: self.boat.c_v,
            c_theta: self.boat.c_theta,
            noise: !self.boat.noise.is_off(),
            table_keys: self.boat.table.len(),
            motion: match self.boat.motion {
                gaitlab_boat::legs::MotionForm::Linear => "linear".into(),
                gaitlab_boat::legs::MotionForm::Legs => "legs".into(),
            },
            execution: self.controller.execution.name().into(),
            stroke_speed: self.controller.stroke_speed,
            learn_on: match self.learn_on {
                LearnOn::Boat => "boat".into(),
                LearnOn::Physics => "physics".into(),
            },
            episodes: self.episodes,
            fine_tune_episodes: self.fine_tune_episodes,
            grounding_rounds: self.grounding_rounds,
            grounding_episodes: self.grounding_episodes,
            learned: r.learned(),
            runs: r.runs.len(),
            nominal_transferred: r.transferred(),
            cycle_screen_passes: r.cycle_screen_passes(),
            nominal_reached_goal: nominal.iter().filter(|t| t.reached_goal).count(),
            family_transferred: fc.transferred,
            family_reached_goal: fc.reached_goal,
            family_pairs: fc.pairs,
            nominal_median_steps_to_goal: median_steps_to_goal(&nominal),
            family_median_steps_to_goal: median_steps_to_goal(&family),
            nominal_mean_falls: mean_falls(&nominal),
            family_mean_falls: mean_falls(&family),
            nominal_median_abs_turn_deg: median_abs_turn(&nominal),
            family_median_abs_turn_deg: median_abs_turn(&family),
            nominal_median_abs_turn_per_cm_deg: median_abs_turn_per_cm(&nominal),
            family_median_abs_turn_per_cm_deg: median_abs_turn_per_cm(&family),
            nominal_seeds: r
                .transfers
                .iter()
                .filter(|t| t.transferred())
                .map(|t| t.seed.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        }
    }
}

/// The boat of one arm: its own (or the experiment's), with the calibration applied if it
/// asks for it.
pub fn arm_boat(exp: &ExperimentFile, arm: &crate::Arm, cal: Option<&Calibration>) -> BoatParams {
    let mut b = arm.boat.clone().unwrap_or_else(|| exp.boat.clone());
    if let (true, Some(c)) = (arm.calibrate, cal) {
        b.p = c.params.p;
        b.q = c.params.q;
        b.c_v = c.params.c_v;
        b.c_theta = c.params.c_theta;
        b.table = if arm.measured_table {
            c.params.table.clone()
        } else {
            Vec::new()
        };
        if arm.noise_from_residuals {
            b.noise.dv_sd_cm = c.residuals.rms_error_dv_cm;
            b.noise.dtheta_sd_deg = c.residuals.rms_error_dtheta_deg;
            b.noise.lateral_sd_cm = c.residuals.rms_lateral_cm;
        }
    }
    b
}

/// The directory a calibration under `controller` is written to: `calibration/` for the
/// paper's simultaneous full-speed controller, else `calibration-<execution>[-stroke-<s>]/`.
pub(crate) fn calibration_dir(controller: &Controller) -> String {
    let mut d = match controller.execution {
        Execution::Simultaneous => "calibration".to_string(),
        e => format!("calibration-{e}"),
    };
    if controller.stroke_speed != 1.0 {
        d.push_str(&format!("-stroke-{}", controller.stroke_speed));
    }
    d
}

/// The controller an arm learns, is calibrated and vetted under: its own, else the
/// experiment's.
fn arm_controller(exp: &ExperimentFile, arm: &crate::Arm) -> Controller {
    arm.controller
        .clone()
        .unwrap_or_else(|| exp.controller.clone())
}

/// The experiment one arm runs: the file with the arm's boat, controller, episodes,
/// learning body and fine-tuning.
pub(crate) fn arm_experiment(
    exp: &ExperimentFile,
    arm: &crate::Arm,
    boat: BoatParams,
) -> ExperimentFile {
    ExperimentFile {
        name: format!("{} / {}", exp.name, arm.name),
        boat,
        controller: arm_controller(exp, arm),
        episodes: arm.episodes.unwrap_or(exp.episodes),
        learn_on: arm.learn_on.unwrap_or(exp.learn_on),
        fine_tune_episodes: arm.fine_tune_episodes.unwrap_or(exp.fine_tune_episodes),
        grounding: arm
            .grounding
            .clone()
            .unwrap_or_else(|| exp.grounding.clone()),
        arms: Vec::new(),
        ..exp.clone()
    }
}

/// Run the `part` of a comparison (`experiment::part`): the calibration (every part
/// needs it: it decides the calibrated arms' boats, so their units), then each arm's
/// part, the units numbered across the arms in order; the comparison's tables only for
/// the whole run, which alone returns it. The whole run (`Part::whole()`) calibrates
/// once per controller the calibrated arms use (written to `out/calibration*/`), runs
/// the protocol per arm in `out/<arm>/`, and writes the comparison in
/// `out/comparison.{md,csv,svg}` and what each arm cost in `out/timing.csv` (wall clock:
/// the one output that is not reproducible).
pub fn run_part(
    exp: &ExperimentFile,
    out: &Path,
    progress: &dyn Progress,
    part: &mut Part,
) -> Result<Option<Comparison>, ExperimentError> {
    let (xml, label) = gaitlab_core::oct1b::urdf_text_or_embedded(exp.urdf.as_deref())?;
    let target = PhysicsSpec {
        urdf_xml: &xml,
        urdf_label: &label,
        overrides: &exp.set,
        physics: &exp.physics,
    };
    let mut cals: Vec<(Controller, Calibration)> = Vec::new();
    for arm in exp.arms.iter().filter(|a| a.calibrate) {
        let controller = arm_controller(exp, arm);
        if cals.iter().any(|(c, _)| *c == controller) {
            continue;
        }
        progress.start(
            Phase::Named(&format!(
                "calibrating the boat on physics ({})",
                controller.execution
            )),
            exp.calibration.transitions as u64,
        );
        // One tick per transition measured.
        let (c, record) =
            calibration::run(&target, &exp.boat, &exp.calibration, &controller, progress)?;
        if part.writes_units() {
            let dir = out.join(calibration_dir(&controller));
            calibration::write(&dir.join("boat-params.toml"), &c, record)?;
            files::write_atomic(&dir.join("calibration.md"), c.markdown().as_bytes())?;
        }
        cals.push((controller, c));
    }
    let mut arms = Vec::new();
    let mut timing = Vec::new();
    for arm in &exp.arms {
        let controller = arm_controller(exp, arm);
        let cal = cals.iter().find(|(c, _)| *c == controller).map(|(_, c)| c);
        let boat = arm_boat(exp, arm, cal);
        let arm_exp = arm_experiment(exp, arm, boat.clone());
        let ticks = arm_exp.seeds.len()
            * (arm_exp.episodes + arm_exp.fine_tune_episodes + arm_exp.grounding.episodes_total());
        progress.start(Phase::Named(&arm.name), ticks as u64);
        let result = crate::run_part(&arm_exp, &out.join(&arm.name), progress, part)?;
        let all_seeds = if arm_exp.vet.enabled {
            arm_exp.sweep.as_ref().map_or(0, |s| s.values.len())
                + arm_exp.family.as_ref().map_or(0, |f| f.robots)
        } else {
            0
        };
        part.advance(arm_exp.seeds.len(), all_seeds);
        let Some(result) = result else { continue };
        timing.push(TimingRow {
            arm: arm.name.clone(),
            seeds: arm_exp.seeds.len(),
            learning_s: result.wall.learning_s,
            vetting_s: result.wall.vetting_s,
        });
        arms.push(ArmResult {
            name: arm.name.clone(),
            boat,
            controller: arm_exp.controller.clone(),
            learn_on: arm_exp.learn_on,
            episodes: arm_exp.episodes,
            fine_tune_episodes: arm_exp.fine_tune_episodes,
            grounding_rounds: arm_exp.grounding.rounds,
            grounding_episodes: arm_exp.grounding.episodes,
            result,
        });
    }
    if !part.writes_tables() {
        return Ok(None);
    }
    let c = Comparison {
        name: exp.name.clone(),
        seeds: exp.seeds.clone(),
        calibration: cals.into_iter().next().map(|(_, c)| c),
        arms,
        family_stopped_at_fall: exp.vet.stop_at_fall
            || exp.family.as_ref().is_some_and(|f| f.stop_at_fall),
    };
    outputs::write_csv(&out.join("timing.csv"), &timing)?;
    let rows: Vec<ComparisonRow> = c.arms.iter().map(ArmResult::row).collect();
    outputs::write_csv(&out.join("comparison.csv"), &rows)?;
    files::write_atomic(&out.join("comparison.md"), c.markdown().as_bytes())?;
    let bars: Vec<ArmBar> = rows
        .iter()
        .map(|r| ArmBar {
            label: r.arm.clone(),
            values: vec![
                (
                    "nominal robot".into(),
                    r.nominal_transferred as f64 / r.runs.max(1) as f64,
                ),
                (
                    "perturbed family".into(),
                    r.family_transferred as f64 / r.family_pairs.max(1) as f64,
                ),
            ],
        })
        .collect();
    files::write_plot(
        &out.join("comparison.svg"),
        plot::grouped_bars(
            &format!("{}: transfer rate to physics by boat model", exp.name),
            "transfer rate",
            &bars,
        ),
    )
    .map_err(OutputError::from)?;
    Ok(Some(c))
}

fn opt_f(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v}"))
}

impl Comparison {
    /// The comparison as Markdown: one row per arm, then each arm's seeds.
    pub fn markdown(&self) -> String {
        let n = self.seeds.len();
        let mut s = format!(
            "# {}: {} boat models × {} seeds, vetted on the nominal physics robot and a perturbed family\n\n",
            self.name,
            self.arms.len(),
            n
        );
        let mut arms = Table::new(&[
            "boat model",
            "p",
            "c_v",
            "c_θ",
            "noise",
            "learned on boat",
            "transfer: nominal",
            "transfer: family",
            "cycle screen",
            "reached goal: nominal / family",
            "median steps to goal: nominal / family",
            "mean falls: nominal / family",
            "median \\|total turn\\|: nominal / family",
            "median \\|turn per cm\\|: nominal / family",
            "seeds that transfer (nominal)",
        ])
        .align(&[
            Plain, Right, Right, Right, Center, Right, Right, Right, Right, Right, Right, Right,
            Right, Right, Plain,
        ]);
        for a in &self.arms {
            let r = a.row();
            // Without a family its columns say so, rather than "0 of 0" and NaN.
            let fam = r.family_pairs > 0;
            let f = |text: String| if fam { text } else { "–".into() };
            arms.row(vec![
                r.arm.clone(),
                format!("{:.3}", r.p),
                format!("{:.3}", r.c_v),
                format!("{:.3}", r.c_theta),
                (if r.noise { "yes" } else { "no" }).to_string(),
                format!("{} of {}", r.learned, r.runs),
                format!("**{} of {}**", r.nominal_transferred, r.runs),
                f(format!(
                    "**{} of {}** ({:.0} %)",
                    r.family_transferred,
                    r.family_pairs,
                    100.0 * r.family_transferred as f64 / r.family_pairs.max(1) as f64
                )),
                format!("{} of {}", r.cycle_screen_passes, r.runs),
                format!(
                    "{} / {} of {}",
                    r.nominal_reached_goal,
                    f(r.family_reached_goal.to_string()),
                    r.family_pairs.max(r.runs)
                ),
                format!(
                    "{} / {}",
                    opt_f(r.nominal_median_steps_to_goal),
                    opt_f(r.family_median_steps_to_goal)
                ),
                format!(
                    "{:.1} / {}",
                    r.nominal_mean_falls,
                    f(format!("{:.1}", r.family_mean_falls))
                ),
                format!(
                    "{:.0}° / {}",
                    r.nominal_median_abs_turn_deg,
                    f(format!("{:.0}°", r.family_median_abs_turn_deg))
                ),
                format!(
                    "{:.2}° / {}",
                    r.nominal_median_abs_turn_per_cm_deg,
                    f(format!("{:.2}°", r.family_median_abs_turn_per_cm_deg))
                ),
                if r.nominal_seeds.is_empty() {
                    "none".into()
                } else {
                    r.nominal_seeds.clone()
                },
            ]);
        }
        s.push_str(&arms.to_string());
        s.push_str(
            "\nTransfer: the rule set reaches the goal on physics within the command cap with no fall (one trial, learning on, as the paper's trial motion). Family: every (rule set, perturbed robot) pair. Cycle screen: rule sets whose gait, walked open loop on the nominal physics robot, makes an arc that reaches the goal. Turns are unwrapped totals over the first trial; turn per cm is per cm walked.\n",
        );
        if self.family_stopped_at_fall {
            s.push_str(
                "The family's trials ended at their first fall (`stop_at_fall`): its transfer counts are exact, its goals, steps, falls and turns are those up to the first fall.\n",
            );
        }
        let mut setup = Table::new(&[
            "arm",
            "controller",
            "stroke speed",
            "boat motion",
            "learned on",
            "episodes",
            "fine-tuning on physics",
            "grounding rounds × episodes",
        ])
        .align(&[Plain, Plain, Right, Plain, Plain, Right, Right, Right]);
        for a in &self.arms {
            let r = a.row();
            let form = match r.motion.as_str() {
                "legs" => "legs (every foot on the ground)",
                _ => "linear (eqs 16–22)",
            };
            setup.row(vec![
                r.arm.clone(),
                r.execution.to_string(),
                r.stroke_speed.to_string(),
                if r.table_keys > 0 {
                    format!("measured table ({} keys), else {form}", r.table_keys)
                } else {
                    form.into()
                },
                r.learn_on.to_string(),
                r.episodes.to_string(),
                r.fine_tune_episodes.to_string(),
                if r.grounding_rounds == 0 {
                    "none".to_string()
                } else {
                    format!("{} × {}", r.grounding_rounds, r.grounding_episodes)
                },
            ]);
        }
        s.push_str(&format!("\n{setup}"));
        for a in &self.arms {
            s.push_str(&format!("\n## {}\n\n", a.name));
            let goals = format!(
                "boat: goals in last {}",
                a.result.runs.first().map_or(0, |r| r.late_window)
            );
            let mut seeds = Table::new(&[
                "seed",
                goals.as_str(),
                "nominal: goal",
                "steps",
                "falls",
                "turned",
                "turn per cm",
                "transfers",
                "family robots transferred to",
            ])
            .align(&[
                Right, Right, Center, Right, Right, Right, Right, Center, Right,
            ]);
            for run in &a.result.runs {
                let t = a.result.transfers.iter().find(|t| t.seed == run.seed);
                let f = t.and_then(|t| t.report.trials.first());
                let fam = a.result.family_transfers_of(run.seed);
                seeds.row(vec![
                    run.seed.to_string(),
                    run.late_goals.to_string(),
                    f.map_or("-", |f| if f.reached_goal { "yes" } else { "no" })
                        .to_string(),
                    f.map_or("-".into(), |f| f.steps.to_string()),
                    f.map_or("-".into(), |f| f.falls.to_string()),
                    f.map_or("-".into(), |f| format!("{:+.0}°", f.total_turn_deg)),
                    f.map_or("-".into(), |f| per_cm(f.turn_per_cm_deg)),
                    match t {
                        Some(t) if t.transferred() => "**yes**",
                        Some(_) => "no",
                        None => "-",
                    }
                    .to_string(),
                    format!("{} of {}", fam, a.result.family.len()),
                ]);
            }
            s.push_str(&seeds.to_string());
        }
        if let Some(c) = &self.calibration {
            s.push_str("\n## Calibration (the calibrated arms' p, c_v, c_θ)\n\n");
            s.push_str(&c.markdown());
        }
        s
    }
}
