//! `gaitlab walk`: a hand-written command sequence run open loop on the physics model or
//! the boat, printed as CSV.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

use super::args::RobotArgs;
use super::common::{BodyArg, TurnArg};
use gaitlab_lab::walk::{self, WalkBody};

/// Walk a hand-written command sequence open loop on the physics model or the boat.
///
/// No learning, no rule set: each step is printed as CSV, to see how a gait tried on
/// the boat fares on the physics model.
///
/// Prints `step,command,stable,fell,x,y,theta,roll,pitch,height,feet,margin,duration`,
/// one row per command; row 0 is the starting configuration (the file's first command)
/// after the body was reset into it at the origin, heading 0. Columns: stable 1 when the
/// configuration the command reached is statically stable (0 is the paper's fall: the
/// body is set back into its last stable stance, as vetting does); fell 1 when the
/// physics model physically tipped over; x, y in m; theta in rad (heading,
/// counter-clockwise from +x; the physics model reports it within ±π, the boat adds
/// up its turns); roll, pitch in rad; height of the body origin above the
/// ground in m; feet in contact as eight 0/1 digits in leg order L1 L2 L3 L4 R1 R2 R3
/// R4; margin in m (static stability margin of the configuration the command reached,
/// positive inside the support polygon); duration in s (simulated time of the move; row
/// 0: the settling of the start). Pose, roll, pitch, height and feet are where the robot
/// stands at the end of the step: after a fall, the set-back stance; margin is then the
/// failed configuration's.
///
/// On the boat, roll, pitch, height and duration are empty (it has none), and so is fell:
/// the boat cannot tip, its fall is the stability verdict, in `stable`. Both bodies are
/// deterministic (the boat runs without noise), so no seed is involved. Only CSV goes to
/// stdout, no comment lines: the settings are the flags given.
///
/// `gaitlab boat` prints the boat's own forces and motions (F, M, dv, dtheta) for the
/// same file format.
#[derive(Args, Debug)]
pub struct WalkArgs {
    /// File with one command per line (8 leg codes 1-4 in leg order
    /// L1 L2 L3 L4 R1 R2 R3 R4, e.g. 12341234). The first line is the starting
    /// configuration; blank lines and lines starting with `#` are skipped.
    #[arg(long, value_name = "FILE")]
    pub commands: PathBuf,
    /// The body to walk on: `physics` (the rapier3d model of OCT1-b, as vetting runs it)
    /// or `boat` (the paper's virtual boat, default parameters).
    #[arg(long, value_enum, default_value_t = BodyArg::Physics)]
    pub body: BodyArg,
    /// The robot: the physics model simulates it; the boat takes its stability from
    /// its URDF (`--set` and `--physics`: `--body physics` only).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Sign of the boat's turning moment (`--body boat` only): `physical` (M = F^r -
    /// F^l, the way the physics model turns) or `paper` (eq 20 as printed,
    /// M = F^l - F^r) [default: physical].
    #[arg(long, value_enum, value_name = "TURN")]
    pub turn: Option<TurnArg>,
}

pub fn run(a: WalkArgs) -> Result<()> {
    // A flag that does not apply to the body chosen is refused rather than ignored: the
    // user would otherwise believe it took effect.
    let body = match a.body {
        BodyArg::Boat => {
            if !a.robot.set.is_empty() || a.robot.physics.is_some() {
                bail!("--set and --physics configure the physics model; not with --body boat");
            }
            WalkBody::Boat {
                turn: a.turn.unwrap_or(TurnArg::Physical).into(),
            }
        }
        BodyArg::Physics => {
            if a.turn.is_some() {
                bail!("--turn configures the boat; use it with --body boat");
            }
            WalkBody::Physics
        }
    };
    let csv = walk::walk_csv(&a.commands, &a.robot.load()?, body)?;
    say!("{}", csv.trim_end());
    Ok(())
}
