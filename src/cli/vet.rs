//! `gaitlab vet`: a learned rule set vetted on the physics model; the verdict decides
//! the exit status (0 pass, 2 fail, 1 error).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use super::args::RobotArgs;
use super::common::{mark_out, prepare_out, QuietArgs};
use super::progress::{progress, Bar};
use gaitlab_core::limits;
use gaitlab_lab::calibration::load_params;
use gaitlab_lab::grounding::CorrectionsFile;
use gaitlab_lab::inputs;
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::vetting::{self, VetSettings};
use gaitlab_lcs::episode::Mode;

/// Vet a learned rule set on the physics model: a verdict, its report and figures.
///
/// The paper's trial motion on the rapier3d physics model of OCT1-b, standing in for
/// the robot: writes vetting.json (verdict, figures, SHA-256 of rule set, URDF and
/// parameters), steps.csv, leg_angles.svg (Fig 15), gait.svg and trajectory.svg (Fig
/// 14); with --replay also trace-<trial>.json and replay.html, the trials in 3D in the
/// browser.
///
/// Exit status: 0 when the rule set passes, 2 when it was vetted and failed, 1 on an
/// error.
#[derive(Args, Debug, Serialize)]
pub struct VetArgs {
    /// Rule set written by `learn` or `experiment` (rules.json).
    #[arg(long, value_name = "FILE")]
    pub rules: PathBuf,
    /// Number of trials, each from the rule set as learned, run in parallel; the rule
    /// set passes only if every trial passes.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub trials: usize,
    /// Output directory [default: `vet/` beside the rule set].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Evaluate without learning (no credit assignment, no new rules); by default
    /// the classifier system keeps learning during each trial, as in the paper.
    #[arg(long)]
    pub frozen: bool,
    /// End each trial at its first fall: the same verdict (a fall fails the trial), but
    /// the trial's steps, falls and drift are those up to the fall. Saves the rest of
    /// a failed 500-command trial.
    #[arg(long = "stop-at-fall")]
    pub stop_at_fall: bool,
    /// Record the trials for the 3D replay: frames within every move, written as
    /// trace-<trial>.json beside vetting.json, and replay.html, a self-contained page
    /// that plays them (docs/replay.md; `gaitlab replay` writes the page again).
    #[arg(long)]
    pub replay: bool,
    /// With --replay: a frame every N physics steps (1..=10000).
    #[arg(long = "frame-every", value_name = "N", default_value_t = vetting::DEFAULT_FRAME_EVERY, requires = "replay")]
    pub frame_every: usize,
    /// Seed of the trials' random streams [default: the rule set's seed].
    #[arg(long)]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Boat parameter file (e.g. from `gaitlab calibrate`) whose per-move predictions
    /// are checked against the physics trials (`boat_prediction` in vetting.json, not
    /// part of the verdict) [default: the boat the rule set learned on].
    #[arg(long = "boat-params", value_name = "FILE")]
    pub boat_params: Option<PathBuf>,
    /// Grounding corrections (the `corrections.json` a run with `[grounding]` writes)
    /// added to that boat: moves it holds are predicted as measured. Refused when they
    /// were measured on another URDF or under another controller than this vetting's.
    #[arg(long, value_name = "FILE")]
    pub corrections: Option<PathBuf>,
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: VetArgs) -> Result<ExitCode> {
    limits::check_count("--trials", a.trials, limits::MAX_TRIALS).map_err(anyhow::Error::msg)?;
    limits::check_count("--frame-every", a.frame_every, limits::MAX_FRAME_EVERY)
        .map_err(anyhow::Error::msg)?;
    let (bytes, file) = inputs::read_rule_set(&a.rules)?;
    let robot = a.robot.load_or(|| inputs::recorded_urdf(&file, &a.rules))?;
    let target = robot.spec();
    let xml = &robot.urdf_xml;
    let settings = VetSettings {
        enabled: true,
        trials: a.trials,
        mode: if a.frozen {
            Mode::Frozen
        } else {
            Mode::Learning
        },
        seed: a.seed,
        stop_at_fall: a.stop_at_fall,
        replay: a.replay,
        replay_frame_every: a.frame_every,
    };
    limits::check_total_steps("--trials", a.trials, file.params.task.max_steps)
        .map_err(anyhow::Error::msg)?;
    // Every input is read and checked before anything is written.
    let (mut boat, mut boat_source) = match &a.boat_params {
        Some(p) => (load_params(p)?, p.display().to_string()),
        None => (file.params.boat.clone(), "rule set".to_string()),
    };
    if let Some(p) = &a.corrections {
        let c = CorrectionsFile::read(p)?;
        c.check_matches(p, &sha256_hex(xml.as_bytes()), &file.params.controller)?;
        boat.corrections = c.corrections;
        if let Some(g) = c.legs {
            boat.motion = gaitlab_boat::legs::MotionForm::Legs;
            boat.legs = g;
        }
        boat_source = format!("{boat_source} + corrections {}", p.display());
    }
    let total = (a.trials * file.params.task.max_steps) as u64;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| a.rules.parent().unwrap_or(Path::new(".")).join("vet"));
    prepare_out(&dir)?;
    let pb = progress(total, a.progress.quiet, "commands");
    // What the bar counts: every trial's max_steps commands (a trial that ends early
    // ticks the rest, so the bar fills).
    pb.set_message(format!(
        "vetting {}, {} trial{} × {} commands",
        a.rules.display(),
        a.trials,
        if a.trials == 1 { "" } else { "s" },
        file.params.task.max_steps
    ));
    let started = Instant::now();
    let bar = Bar::batched(&pb);
    let v = vetting::vet_with_boat(
        &file,
        &bytes,
        &a.rules.display().to_string(),
        &target,
        &settings,
        (&boat, &boat_source),
        &bar,
    )?;
    bar.finish();
    pb.finish_and_clear();
    vetting::write_vetting(&dir, &v, &file.params.task)?;
    mark_out(&dir, "vet", &a)?;
    say!("{}: {}", a.rules.display(), v.report.headline());
    if !v.report.verdict.passed {
        say!("  {}", v.report.verdict.reason);
    }
    say!("  {}", v.report.cycle_screen.line());
    say!(
        "Report in {} ({:.2} s)",
        dir.join("vetting.json").display(),
        started.elapsed().as_secs_f64()
    );
    if a.replay {
        say!("3D replay in {}", dir.join(vetting::REPLAY_PAGE).display());
    }
    Ok(if v.report.verdict.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        vet: VetArgs,
    }

    /// `complete.json` hashes the flags as JSON: every flag by name, with its value.
    #[test]
    fn the_flags_are_hashed_as_json() {
        let plain = Flags::parse_from(["vet", "--rules", "r.json", "--frozen"]).vet;
        assert_eq!(
            serde_json::to_string(&plain).unwrap(),
            "{\"rules\":\"r.json\",\"trials\":1,\"out\":null,\"frozen\":true,\
             \"stop_at_fall\":false,\"replay\":false,\"frame_every\":10,\"seed\":null,\
             \"robot\":{\"urdf\":null,\"set\":[],\"physics\":null},\"boat_params\":null,\
             \"corrections\":null,\"progress\":{\"quiet\":false}}"
        );
        let set = Flags::parse_from(["vet", "--rules", "r.json", "--set", "kp=2"]).vet;
        assert!(serde_json::to_string(&set)
            .unwrap()
            .contains("\"set\":[\"kp=2\"]"));
    }
}
