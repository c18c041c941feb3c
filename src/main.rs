//! The `gaitlab` command line: parses flags (clap), calls the library, reports errors
//! in one line naming the file and field, and exits non-zero on failure. The commands
//! are in cli/, one file each.

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    let parsed = cli::Cli::parse();
    if let Err(e) = cli::signals::install() {
        eprintln!("error: {e:#}");
        return ExitCode::FAILURE;
    }
    match cli::run(parsed) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            // A graceful command stopped by a signal may fail on the way out; the
            // signal still decides the exit status.
            match cli::signals::interrupted() {
                Some((message, code)) => {
                    eprintln!("{message}");
                    code
                }
                None => ExitCode::FAILURE,
            }
        }
    }
}
