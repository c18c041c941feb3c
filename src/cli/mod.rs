//! The command line's grammar: the [`Cli`] parser and one [`Cmd`] variant per command,
//! each wrapping the flags of its file in this directory, and [`run`], which hands the
//! parsed flags to that command.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Print a line to stdout; a closed pipe (`gaitlab stability | head -1`) is not an error.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

mod boat;
mod calibrate;
mod common;
mod converge;
mod deploy;
mod experiment;
mod export_mjcf;
mod learn;
mod progress;
pub mod signals;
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

// The help of each command is the doc comment of its flags' struct, in its file.
#[derive(Subcommand, Debug)]
enum Cmd {
    Boat(boat::BoatArgs),
    Walk(walk::WalkArgs),
    Stability(stability::StabilityArgs),
    Learn(learn::LearnArgs),
    Trial(trial::TrialArgs),
    Vet(vet::VetArgs),
    VirtualRobot(virtual_robot::VirtualRobotArgs),
    Deploy(deploy::DeployArgs),
    Experiment(experiment::ExperimentArgs),
    Calibrate(calibrate::CalibrateArgs),
    Converge(converge::ConvergeArgs),
    ExportMjcf(export_mjcf::ExportMjcfArgs),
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
        Cmd::Stability(a) => stability::run(a)?,
        Cmd::Learn(a) => learn::run(a)?,
        Cmd::Trial(a) => trial::run(a)?,
        Cmd::Vet(a) => return vet::run(a),
        Cmd::VirtualRobot(a) => virtual_robot::run(a)?,
        Cmd::Deploy(a) => deploy::run(a)?,
        Cmd::Experiment(a) => experiment::run(a)?,
        Cmd::Calibrate(a) => calibrate::run(a)?,
        Cmd::Converge(a) => converge::run(a)?,
        Cmd::ExportMjcf(a) => export_mjcf::run(a)?,
    }
    Ok(ExitCode::SUCCESS)
}
