//! The command line's grammar: the [`Cli`] parser and one [`Cmd`] variant per command,
//! each wrapping the flags of its file in this directory, and [`run`], which hands the
//! parsed flags to that command.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

use jobs::WithJobs;

/// Print a line to stdout; a closed pipe (`gaitlab stability | head -1`) is not an error.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

mod args;
mod boat;
mod calibrate;
mod common;
mod converge;
mod deploy;
mod experiment;
mod export_mjcf;
mod jobs;
mod learn;
mod progress;
mod replay;
pub mod signals;
mod slurm;
mod stability;
mod trial;
mod vet;
mod virtual_robot;
mod walk;

/// Emergent gaits for the eight-legged OCT1-b: a learning classifier system (Svinin,
/// Yamada & Ueda 2001) learns to walk toward a light on the paper's "virtual boat" model.
#[derive(Parser, Debug)]
#[command(name = "gaitlab", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

// The help of each command is the doc comment of its flags' struct, in its file. Its
// first paragraph, one sentence under 100 characters, is the command's line in
// `gaitlab --help`; the whole is `gaitlab CMD --help` (tests/cli_help.rs holds every
// command to it).
#[derive(Subcommand, Debug)]
enum Cmd {
    Boat(boat::BoatArgs),
    Walk(walk::WalkArgs),
    Stability(WithJobs<stability::StabilityArgs>),
    Learn(learn::LearnArgs),
    Trial(trial::TrialArgs),
    Vet(WithJobs<vet::VetArgs>),
    VirtualRobot(virtual_robot::VirtualRobotArgs),
    Deploy(WithJobs<deploy::DeployArgs>),
    Experiment(WithJobs<experiment::ExperimentArgs>),
    Calibrate(WithJobs<calibrate::CalibrateArgs>),
    Converge(WithJobs<converge::ConvergeArgs>),
    ExportMjcf(export_mjcf::ExportMjcfArgs),
    Replay(replay::ReplayArgs),
}

/// Run the command; its exit status when it ran (`vet` fails with 2, a command stopped
/// by SIGINT or SIGTERM with 130 or 143).
pub fn run(cli: Cli) -> Result<ExitCode> {
    let code = run_command(cli)?;
    if let Some((message, code)) = signals::interrupted() {
        eprintln!("{message}");
        return Ok(code);
    }
    Ok(code)
}

fn run_command(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Cmd::Boat(a) => boat::run(a)?,
        Cmd::Walk(a) => walk::run(a)?,
        Cmd::Stability(a) => {
            a.jobs.install()?;
            stability::run(a.args)?;
        }
        Cmd::Learn(a) => learn::run(a)?,
        Cmd::Trial(a) => trial::run(a)?,
        Cmd::Vet(a) => {
            a.jobs.install()?;
            return vet::run(a.args);
        }
        Cmd::VirtualRobot(a) => virtual_robot::run(a)?,
        Cmd::Deploy(a) => {
            a.jobs.install()?;
            deploy::run(a.args)?;
        }
        Cmd::Experiment(a) => {
            a.jobs.install()?;
            experiment::run(a.args)?;
        }
        Cmd::Calibrate(a) => {
            a.jobs.install()?;
            calibrate::run(a.args)?;
        }
        Cmd::Converge(a) => {
            a.jobs.install()?;
            converge::run(a.args)?;
        }
        Cmd::ExportMjcf(a) => export_mjcf::run(a)?,
        Cmd::Replay(a) => replay::run(a)?,
    }
    Ok(ExitCode::SUCCESS)
}
