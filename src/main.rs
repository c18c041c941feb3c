//! The `gaitlab` command line: parses flags (clap), calls the library, reports errors
//! in one line naming the file and field, and exits non-zero on failure. The commands
//! are in cli/, one file each.

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    match cli::run(cli::Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
