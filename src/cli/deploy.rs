//! `gaitlab deploy`: a vetted rule set run on the servos (or dry). The lab checks, runs
//! and writes; this file installs the stop-signal flag and prints.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::common::{stop_flag, HardwareArgs, QuietArgs};
use super::progress::Bar;
use gaitlab_deploy::{self as deploy, DeployIo, DeployRequest};

/// Run a vetted rule set on the servos, once its vetting is checked and reproduced.
///
/// Over a serial port (or on the virtual robot's pseudo-terminal), deploy refuses a
/// rule set without a passing vetting report, or one whose rule set, URDF, parameters
/// or controller changed since vetting, or whose report was not made the way deploy
/// runs (frozen, no --set, the built-in physics); then re-runs the recorded vetting and
/// refuses unless it reproduces the report bit for bit. All of this, the hardware map
/// and the output directory (absent or empty) are checked before the port is opened.
/// Every command is executed as the phases of the rule set's controller
/// (params.controller: one goal-position write per phase); a controller with
/// stroke_speed below 1 is refused, as the servo bus does not slow the stroke yet.
/// There is no pose sensor: the rule set runs --commands commands, learning frozen.
/// Writes run.csv as it runs (per command the phase targets sent and the measured
/// angles and currents), then leg_angles.svg and deploy.json (with the controller) to
/// --out. On every stop the torque is switched off and read back from every servo;
/// servos that did not confirm are named.
#[derive(Args, Debug)]
pub struct DeployArgs {
    /// Rule set (rules.json).
    #[arg(long, value_name = "FILE")]
    pub rules: PathBuf,
    /// Its vetting report (vetting.json from `vet --frozen`, or from an experiment whose
    /// [vet] mode is "frozen"); required unless --force-unvetted.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub hardware: HardwareArgs,
    /// Serial port [default: the hardware map's `port`].
    #[arg(long, value_name = "PATH")]
    pub port: Option<String>,
    /// Do not open a port: run against built-in virtual servos and print every packet
    /// that would be sent, as hex, one per line.
    #[arg(long)]
    pub dry_run: bool,
    /// Deploy without passing the gate (a report, if given, is still checked, and why it
    /// would be refused is printed and recorded in deploy.json). Loud.
    #[arg(long)]
    pub force_unvetted: bool,
    /// Commands to run, 1..=100000.
    #[arg(long, default_value_t = 50, value_name = "N")]
    pub commands: usize,
    /// Output directory, absent or empty (one deployment's log is never written over or
    /// beside another) [default: `deploy/` beside the rule set].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of the classifier system's choices [default: the rule set's seed].
    #[arg(long)]
    pub seed: Option<u64>,
    // --quiet hides the note that the vetting is being re-run; the --force-unvetted
    // warning is always printed.
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: DeployArgs) -> Result<()> {
    let request = DeployRequest {
        rules: &a.rules,
        report: a.report.as_deref(),
        hardware: a.hardware.hardware.as_deref(),
        port: a.port.as_deref(),
        dry_run: a.dry_run,
        force_unvetted: a.force_unvetted,
        commands: a.commands,
        out: a.out.as_deref(),
        seed: a.seed,
    };
    // No bar over the re-run vetting: a dry run prints its packets to stdout right after
    // it, and a bar on the terminal would interleave with them. The note says it runs.
    let io = DeployIo {
        stop: stop_flag()?,
        progress: &Bar::none(a.progress.quiet),
        packets: Box::new(std::io::stdout()),
    };
    let done = deploy::deploy(&request, io)?;
    if !a.dry_run {
        say!(
            "{}: {} commands on {}, torque off (confirmed on every servo). Log in {}",
            a.rules.display(),
            done.record.cycles,
            done.record.port,
            done.dir.display()
        );
    }
    Ok(())
}
