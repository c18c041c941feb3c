//! The deployment's log: `run.csv`, streamed as the robot runs (the header when the
//! directory is prepared, before the robot moves; one row per command cycle, flushed as
//! it ends), so that a run stopped at any point leaves a valid log; and, at the end
//! (also of a run that stopped), `leg_angles.svg` and `deploy.json`, written atomically.
//!
//! run.csv is the one output of the lab not written through `files::write_atomic`: a
//! log that must survive the process is appended to. Every row is one `write` of a whole
//! line followed by a flush, so a reader sees whole rows.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use gaitlab_core::action::N_JOINTS;
use gaitlab_core::execution::Controller;
use gaitlab_lab::files::{self, FileError};
use gaitlab_lab::outputs::write_json;
use gaitlab_servo::serial_robot::Cycle;

use crate::DeployError;

/// One row of the run log.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct LogRow {
    pub cycle: usize,
    pub command: String,
    /// The targets sent, one goal-position write each, space-separated (the command's
    /// phases under the controller; the command alone when simultaneous).
    pub phases: String,
    pub reached: bool,
    pub polls: u32,
    pub duration_ms: f64,
    /// 16 measured angles, degrees, then 16 currents, mA, space-separated, sensor order.
    pub angles_deg: String,
    pub currents_ma: String,
}

/// The columns of run.csv: [`LogRow`]'s fields, in order (a test checks they agree).
pub(crate) const LOG_HEADER: [&str; 8] = [
    "cycle",
    "command",
    "phases",
    "reached",
    "polls",
    "duration_ms",
    "angles_deg",
    "currents_ma",
];

impl LogRow {
    /// The row of cycle number `i`.
    pub(crate) fn new(i: usize, c: &Cycle) -> Self {
        let join = |v: &[f64; N_JOINTS]| {
            v.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        LogRow {
            cycle: i,
            command: c.command.to_string(),
            phases: c
                .phases
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join(" "),
            reached: c.reached,
            polls: c.polls,
            duration_ms: c.duration.as_secs_f64() * 1000.0,
            angles_deg: join(&c.angles_deg),
            currents_ma: join(&c.currents_ma),
        }
    }
}

/// What a deployment did (`deploy.json`).
#[derive(Clone, Debug, Serialize)]
pub struct DeployRecord {
    pub rules: String,
    pub rules_sha256: String,
    pub report: Option<String>,
    /// Deployed without passing the gate (`--force-unvetted`).
    pub forced_unvetted: bool,
    /// When forced: why the gate would have refused (`null`: it would have let the rule
    /// set through). `null` when not forced: the gate let it through.
    pub gate_refusal: Option<String>,
    /// How the robot executed the commands: the rule set's `params.controller`.
    pub controller: Controller,
    pub port: String,
    pub commands: usize,
    pub cycles: usize,
    pub retries: u32,
    /// Empty when the run completed; else why it stopped.
    pub stopped: String,
    /// Servos (IDs) that did not read back torque off at the end; empty when every one
    /// did.
    pub torque_off_unconfirmed: Vec<u8>,
    pub seed: u64,
}

/// run.csv, open for appending rows.
pub(crate) struct RunLog {
    path: PathBuf,
    file: std::fs::File,
    rows: usize,
}

impl RunLog {
    /// Create `path` (it must not exist) and write the header.
    pub(crate) fn create(path: &Path) -> Result<Self, FileError> {
        let err = |source| FileError::Write {
            path: path.to_path_buf(),
            error: source,
        };
        let file = std::fs::File::create_new(path).map_err(err)?;
        let mut log = RunLog {
            path: path.to_path_buf(),
            file,
            rows: 0,
        };
        log.line(csv_line(&LOG_HEADER).map_err(err)?)?;
        Ok(log)
    }

    /// Append the rows of the cycles not yet logged (`cycles` is every cycle so far).
    pub(crate) fn append(&mut self, cycles: &[Cycle]) -> Result<(), FileError> {
        while self.rows < cycles.len() {
            let row = LogRow::new(self.rows, &cycles[self.rows]);
            let line = row_line(&row).map_err(|source| FileError::Write {
                path: self.path.clone(),
                error: source,
            })?;
            self.line(line)?;
            self.rows += 1;
        }
        Ok(())
    }

    fn line(&mut self, bytes: Vec<u8>) -> Result<(), FileError> {
        let err = |source| FileError::Write {
            path: self.path.clone(),
            error: source,
        };
        self.file.write_all(&bytes).map_err(err)?;
        self.file.flush().map_err(err)
    }
}

/// One CSV record, as the csv crate writes it (quoted where needed, `\n` ended).
fn csv_line(fields: &[&str]) -> std::io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(fields)?;
    w.into_inner().map_err(|e| e.into_error())
}

fn row_line(row: &LogRow) -> std::io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(row).map_err(std::io::Error::other)?;
    w.into_inner().map_err(|e| e.into_error())
}

/// leg_angles.svg and deploy.json of a deployment, in `dir` (run.csv is already there).
pub(crate) fn write_end(
    dir: &Path,
    record: &DeployRecord,
    cycles: &[Cycle],
) -> Result<(), DeployError> {
    let angles: Vec<[f64; N_JOINTS]> = cycles.iter().map(|c| c.angles_deg).collect();
    files::write_plot(
        &dir.join("leg_angles.svg"),
        gaitlab_plot::leg_angles(
            &format!(
                "Measured leg angles on the robot ({} commands, seed {})",
                cycles.len(),
                record.seed
            ),
            &angles,
        ),
    )?;
    write_json(&dir.join("deploy.json"), record)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_core::action::Command;
    use std::time::Duration;

    fn cycle() -> Cycle {
        Cycle {
            command: Command::STANDING,
            phases: vec![Command::STANDING],
            angles_deg: [1.5; N_JOINTS],
            currents_ma: [60.0; N_JOINTS],
            polls: 2,
            reached: true,
            duration: Duration::from_micros(1500),
        }
    }

    #[test]
    fn the_streamed_log_is_the_csv_of_its_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.csv");
        let mut log = RunLog::create(&path).unwrap();
        // The header alone, before any command.
        let header = std::fs::read_to_string(&path).unwrap();
        assert_eq!(header, format!("{}\n", LOG_HEADER.join(",")));
        let cycles = vec![cycle(), cycle()];
        log.append(&cycles[..1]).unwrap();
        log.append(&cycles).unwrap();
        log.append(&cycles).unwrap();
        // Byte for byte what the whole-file writer gives (the header from serde's names).
        let rows: Vec<LogRow> = cycles
            .iter()
            .enumerate()
            .map(|(i, c)| LogRow::new(i, c))
            .collect();
        let whole = files::csv_bytes(&rows).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), whole);
        // An existing file is not written over.
        assert!(RunLog::create(&path).is_err());
    }
}
