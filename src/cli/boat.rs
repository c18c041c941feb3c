//! `gaitlab boat`: a hand-written gait run on the boat model, printed as CSV.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::common::TurnArg;
use gaitlab_lab::run_on_boat;

/// Run a hand-written gait on the boat model and print each step as CSV.
///
/// Prints `step,command,F,M,dv,dtheta,x,y,theta,stable`: F and M in the paper's force
/// units, dv in cm and dtheta in degrees (eqs 21-22), x and y in metres, theta in
/// radians, stable 0/1. Row 0 is the starting configuration at the origin, heading 0.
///
/// `gaitlab walk` runs the same file on the physics model, or with `--body boat` on this
/// boat, with the columns both bodies share (pose, stability, feet, margin).
#[derive(Args, Debug)]
pub struct BoatArgs {
    /// File with one command per line (8 leg codes 1-4 in leg order
    /// L1 L2 L3 L4 R1 R2 R3 R4, e.g. 12341234). The first line is the starting
    /// configuration; blank lines and lines starting with `#` are skipped.
    #[arg(long, value_name = "FILE")]
    pub commands: PathBuf,
    /// Sign of the turning moment: `physical` (M = F^r - F^l, the way the physics
    /// model turns) or `paper` (eq 20 as printed, M = F^l - F^r).
    #[arg(long, value_enum, default_value_t = TurnArg::Physical)]
    pub turn: TurnArg,
    /// Robot description for the stability check [default: the embedded
    /// models/oct1b.urdf].
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
}

pub fn run(a: BoatArgs) -> Result<()> {
    let csv = run_on_boat(&a.commands, a.turn.into(), a.urdf.as_deref())?;
    say!("{}", csv.trim_end());
    Ok(())
}
