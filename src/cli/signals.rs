//! SIGINT and SIGTERM for every command (docs/decisions.md §10): one handler,
//! installed by `main` before a command runs, that tells the two signals apart.
//!
//! A command that stops gracefully (deploy, virtual-robot) asks for [`stop_flag`]: the
//! signal then only sets that flag, and once the command has returned the CLI names the
//! signal ([`interrupted`]) and exits 130 or 143. Every other command is stopped at once
//! by the handler thread, which prints one line (the command's own, if it gave one with
//! [`on_interrupt`]) and exits: safe, because every output is written atomically and an
//! experiment marks each unit complete only after all its files are written. A second
//! signal always exits at once.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// What an interrupted command says after "interrupted by SIG…" (e.g. where its outputs
/// stand and how to resume).
type Note = Box<dyn Fn() -> String + Send>;

/// The flag of a graceful command, if one asked for it.
static GRACEFUL: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);
/// The command's note for the interruption message.
static NOTE: Mutex<Option<Note>> = Mutex::new(None);
/// The first signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// Install the handler of SIGINT and SIGTERM (once, from `main`).
pub fn install() -> Result<()> {
    let mut signals =
        Signals::new([SIGINT, SIGTERM]).context("cannot install the SIGINT/SIGTERM handler")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            for sig in signals.forever() {
                let first = RECEIVED
                    .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                    .is_ok();
                let graceful = GRACEFUL.lock().ok().and_then(|g| g.clone());
                match graceful {
                    Some(flag) if first => flag.store(true, Ordering::SeqCst),
                    _ => {
                        // Below a progress bar's line, on a terminal.
                        let gap = if std::io::stderr().is_terminal() {
                            "\n"
                        } else {
                            ""
                        };
                        eprintln!("{gap}{}", message(sig));
                        std::process::exit(exit_status(sig));
                    }
                }
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}

/// A flag set by SIGINT or SIGTERM: the command stops at its next safe point and returns;
/// the CLI then names the signal and exits 130 or 143.
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    *GRACEFUL
        .lock()
        .map_err(|_| anyhow::anyhow!("the signal state is poisoned"))? = Some(stop.clone());
    Ok(stop)
}

/// Say `note()` after "interrupted by SIG…" if the command is stopped by a signal.
pub fn on_interrupt(note: impl Fn() -> String + Send + 'static) {
    if let Ok(mut n) = NOTE.lock() {
        *n = Some(Box::new(note));
    }
}

/// The signal a graceful command was stopped by, with its exit status: `None` if none came.
pub fn interrupted() -> Option<(String, ExitCode)> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        sig => Some((message(sig), ExitCode::from(exit_status(sig) as u8))),
    }
}

fn name(sig: i32) -> &'static str {
    match sig {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// 128 + the signal's number, the shells' convention: 130 for SIGINT, 143 for SIGTERM.
fn exit_status(sig: i32) -> i32 {
    128 + sig
}

/// "gaitlab: interrupted by SIGTERM", then the command's note, on one line.
fn message(sig: i32) -> String {
    let note = NOTE
        .try_lock()
        .ok()
        .and_then(|n| n.as_ref().map(|f| f()))
        .unwrap_or_default();
    if note.is_empty() {
        format!("gaitlab: interrupted by {}", name(sig))
    } else {
        format!("gaitlab: interrupted by {}; {note}", name(sig))
    }
}
