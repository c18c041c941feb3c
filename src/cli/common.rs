//! What several commands share: flag groups (flattened into their commands, so that a
//! flag reads the same everywhere; the robot's and the seeds' are in `args`), the value
//! enums of `--turn`, `--body` and `--placement`, marking an output complete, and the
//! stop flag of SIGINT and SIGTERM.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use gaitlab_boat::TurnConvention;
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_lab::crosscheck::Placement;
use gaitlab_lab::units;

/// `--quiet` of the long commands (those with a progress bar): the same flag and help on
/// each.
#[derive(Args, Debug, Serialize)]
pub struct QuietArgs {
    /// Hide the progress bar and the progress notes on stderr; the results on stdout,
    /// warnings and errors are printed as always.
    #[arg(long)]
    pub quiet: bool,
}

/// `--execution` and `--stroke-speed`: the robot's low-level controller. A flag not
/// given keeps the controller the command starts from (the experiment file's
/// `[controller]` for `learn`, else the paper's: simultaneous, full speed).
#[derive(Args, Debug)]
pub struct ControllerArgs {
    /// How a command's joints are sequenced: `simultaneous` (every joint at once, the
    /// paper), or phased, `land-sweep-lift`, `land-lift-sweep` or `land-lift-sweep-step`
    /// (land-lift-sweep where a leg would be dragged forward on the ground it steps;
    /// docs/transfer.md)
    /// [default: simultaneous, or the experiment file's `[controller]`].
    #[arg(long, value_name = "MODE")]
    pub execution: Option<Execution>,
    /// Speed of the power stroke (β of the legs sweeping on the ground), as a fraction
    /// of the joints' velocity limit, in (0, 1] [default: 1, or the experiment file's
    /// `[controller]`].
    #[arg(long = "stroke-speed", value_name = "FRACTION")]
    pub stroke_speed: Option<f64>,
}

impl ControllerArgs {
    /// The controller, checked; an error names the flag.
    pub fn controller(&self) -> Result<Controller> {
        self.controller_over(&Controller::default())
    }

    /// `base` with the flags given applied, checked; an error names the flag.
    pub fn controller_over(&self, base: &Controller) -> Result<Controller> {
        let c = Controller {
            execution: self.execution.unwrap_or(base.execution),
            stroke_speed: self.stroke_speed.unwrap_or(base.stroke_speed),
        };
        c.validate().map_err(|e| {
            anyhow::anyhow!(
                "--{}",
                e.trim_start_matches("controller.").replace('_', "-")
            )
        })?;
        Ok(c)
    }
}

/// `--hardware` of the commands that talk to servos.
#[derive(Args, Debug)]
pub struct HardwareArgs {
    /// Hardware map (TOML) [default: the shipped models/oct1b.hardware.toml].
    #[arg(long, value_name = "FILE")]
    pub hardware: Option<PathBuf>,
}

/// `--turn` of `boat`: which way a positive moment turns the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TurnArg {
    /// Eq (20) as printed, M = F^l − F^r, positive M turns left (reproduces Examples 2–4
    /// literally, although left legs pushing forward physically turn the body right).
    Paper,
    /// M = F^r − F^l: the side that pushes harder turns the body toward the other side.
    /// The default: the rapier model of OCT1-b turns this way (docs/physics.md).
    Physical,
}

impl From<TurnArg> for TurnConvention {
    fn from(t: TurnArg) -> Self {
        match t {
            TurnArg::Physical => TurnConvention::Physical,
            TurnArg::Paper => TurnConvention::Paper,
        }
    }
}

/// `--body` of `virtual-robot` and `walk`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BodyArg {
    Boat,
    Physics,
}

/// `--placement` of `stability --physics`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum PlacementArg {
    Static,
    FromStanding,
}

impl From<PlacementArg> for Placement {
    fn from(p: PlacementArg) -> Self {
        match p {
            PlacementArg::Static => Placement::Static,
            PlacementArg::FromStanding => Placement::FromStanding,
        }
    }
}

/// Make a command's output directory ready (`units::prepare_dir`: new, empty, or holding
/// a complete earlier gaitlab output, which is replaced; anything else refused).
pub fn prepare_out(dir: &Path) -> Result<()> {
    Ok(units::prepare_dir(dir)?)
}

/// Mark a command's outputs in `dir` complete, last: its flags (serialized as JSON, so
/// the hash changes only when a flag's value does) are what they were made from.
pub fn mark_out(dir: &Path, what: &str, flags: &impl Serialize) -> Result<()> {
    let flags = serde_json::to_vec(flags)?;
    let inputs = units::inputs_hash(&[what.as_bytes(), &flags]);
    Ok(units::mark(dir, what, &inputs)?)
}

/// A flag set by SIGINT or SIGTERM, for a command that stops gracefully: it stops at its
/// next safe point and returns, and the CLI then names the signal and exits 130 or 143
/// (cli/signals.rs).
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    super::signals::stop_flag()
}
