//! `gaitlab calibrate`: the boat model's parameters fitted to the physics model, the
//! parameter file and its evidence written by the lab.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use clap::Args;

use super::args::RobotArgs;
use super::common::{ControllerArgs, QuietArgs};
use super::progress::{progress, Bar};
use gaitlab_boat::BoatParams;
use gaitlab_lab::calibration::load_params;
use gaitlab_lab::calibration::{self, DesignSettings};

/// Fit the boat model's parameters to the physics model from a set of leg transitions.
///
/// Fits p, c_v and c_θ (q held: the scale gauge) to the physics model by least squares,
/// from a designed set of leg transitions (the paper's Examples 1-4 and every regime of
/// eq 18), each executed from a settled stance. Writes the parameter file (for
/// `--boat-params`) with the residuals and every transition, calibration.csv and
/// calibration.svg (predicted vs measured) beside it, and prints where the boat's
/// linear form fits and where it fails.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Boat parameter file to start from: its q (the gauge), turn convention,
    /// min_margin, support and noise are kept [default: the paper's].
    #[arg(long = "boat-params", value_name = "FILE")]
    pub boat_params: Option<PathBuf>,
    /// Number of transitions to measure, the paper's Examples included (at least 8).
    #[arg(long, default_value_t = 240, value_name = "N")]
    pub transitions: usize,
    /// Seed of the transition design.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Smallest stability margin (m) of every stance and move support designed, so
    /// that no move falls.
    #[arg(long = "min-margin", default_value_t = 0.02, value_name = "METRES")]
    pub min_margin: f64,
    /// Bootstrap resamples of the transitions for 95 % intervals of p, c_v and c_θ
    /// (0: none).
    #[arg(long, default_value_t = 200, value_name = "N")]
    pub bootstrap: usize,
    /// Also measure N random moves between stable stances (every phase's support at
    /// least --min-margin inside) and write the measured motion table: the boat then
    /// moves every move whose power-stroke signature was measured as measured, the rest
    /// by the fitted linear form (docs/transfer.md). 0: the linear boat only.
    #[arg(long = "table-moves", default_value_t = 0, value_name = "N")]
    pub table_moves: usize,
    /// The parameter file to write [default: results/calibration/boat-params.toml];
    /// calibration.csv and calibration.svg go beside it.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// The moves are executed (and the boat fitted to them) as this controller does.
    #[command(flatten)]
    pub controller: ControllerArgs,
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: CalibrateArgs) -> Result<()> {
    let settings = DesignSettings {
        transitions: a.transitions,
        seed: a.seed,
        min_margin: a.min_margin,
        bootstrap: a.bootstrap,
        table_moves: a.table_moves,
    };
    // The lab names the setting (`calibration.transitions`); the user typed a flag.
    settings.validate().map_err(|e| {
        anyhow::anyhow!(
            "--{}",
            e.trim_start_matches("calibration.").replace('_', "-")
        )
    })?;
    let controller = a.controller.controller()?;
    let robot = a.robot.load()?;
    let base = match &a.boat_params {
        Some(p) => load_params(p)?,
        None => BoatParams::default(),
    };
    let target = robot.spec();
    let out = a.out.clone().unwrap_or_else(|| {
        Path::new("results")
            .join("calibration")
            .join("boat-params.toml")
    });
    let pb = progress(
        (settings.transitions + settings.table_moves) as u64,
        a.progress.quiet,
        "moves",
    );
    pb.set_message("calibrating the boat on physics");
    let started = Instant::now();
    let (c, record) = calibration::run(&target, &base, &settings, &controller, &Bar::each(&pb))?;
    pb.finish_and_clear();
    calibration::write(&out, &c, record)?;
    say!("{}", c.markdown().trim_end());
    say!(
        "\nWrote {} (use it with --boat-params), calibration.csv and calibration.svg beside it ({:.2} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
