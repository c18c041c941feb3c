//! The replay traces of a vetting: `trace-<trial>.json` beside `vetting.json`, schema
//! `gaitlab.trace/1` (documented field by field in docs/replay.md), and the page that
//! plays them (`replay.html`, crate `gaitlab-replay`).
//!
//! Numbers are rounded to fixed decimals (positions and quaternions to 1e-4, times to
//! 1e-6) so that the file stays small and its bytes are the same on every run of the
//! same trial: the frames are f32 values of a deterministic simulation.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::files::{self, FileError};
use crate::outputs::OutputError;
use crate::provenance::Hashed;
use crate::vetting::report::{TrialFrames, VetStep, Vetting};
use gaitlab_core::action::Leg;
use gaitlab_core::task::TaskParams;
use gaitlab_physics::{Frame, LinkGeometry};

/// Schema tag of a trace file.
pub const TRACE_SCHEMA: &str = "gaitlab.trace/1";

/// The page written beside the traces.
pub const REPLAY_PAGE: &str = "replay.html";

/// File name of trial `trial`'s trace.
pub(crate) fn trace_name(trial: usize) -> String {
    format!("trace-{trial}.json")
}

#[derive(Serialize)]
struct TraceFile<'a> {
    schema: &'static str,
    gaitlab_version: &'static str,
    trial: usize,
    seed: u64,
    mode: gaitlab_lcs::episode::Mode,
    rules: &'a Hashed,
    urdf: &'a Hashed,
    parameters_sha256: &'a str,
    passed: bool,
    dt: f64,
    frame_every: usize,
    legs: Vec<String>,
    feet: &'a [usize],
    light: [f64; 2],
    goal: Goal,
    start: [f64; 3],
    links: &'a [LinkGeometry],
    commands: Vec<CommandRecord>,
    frames: Vec<FrameRecord>,
}

#[derive(Serialize)]
struct Goal {
    centre: [f64; 2],
    radius: f64,
}

#[derive(Serialize)]
struct CommandRecord {
    index: usize,
    step: usize,
    command: String,
    winner: u64,
    stable: bool,
    fell: bool,
    x: f64,
    y: f64,
    theta: f64,
    payoff: f64,
    duration: f64,
}

#[derive(Serialize)]
struct FrameRecord {
    t: f64,
    step: u64,
    cmd: Option<usize>,
    links: Vec<[f64; 7]>,
    contacts: String,
    com: [f64; 2],
    support: Vec<[f64; 2]>,
}

/// `v` rounded to `1/scale`, without a negative zero (so "-0.0" never appears).
fn round(v: f64, scale: f64) -> f64 {
    let r = (v * scale).round() / scale;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

fn r4(v: f32) -> f64 {
    round(f64::from(v), 1e4)
}

fn frame_record(f: &Frame) -> FrameRecord {
    FrameRecord {
        t: round(f.time, 1e6),
        step: f.step,
        cmd: f.command,
        links: f.links.iter().map(|p| p.map(r4)).collect(),
        contacts: f
            .contacts
            .iter()
            .map(|&c| if c { '1' } else { '0' })
            .collect(),
        com: f.com.map(r4),
        support: f.support.iter().map(|c| c.map(r4)).collect(),
    }
}

fn command_record(index: usize, s: &VetStep) -> CommandRecord {
    let r = &s.record;
    CommandRecord {
        index,
        step: r.step,
        command: r.command.to_string(),
        winner: r.winner,
        stable: s.observation.stable,
        fell: s.outcome.fell,
        x: round(r.x, 1e6),
        y: round(r.y, 1e6),
        theta: round(r.theta, 1e6),
        payoff: r.payoff,
        duration: round(s.outcome.duration, 1e6),
    }
}

/// The trace of one trial of `v` as JSON text (one line, ending in a newline).
pub fn trace_json(v: &Vetting, t: &TrialFrames, task: &TaskParams) -> String {
    let r = &v.report;
    let start = task.start_pose();
    let passed = r
        .trials
        .iter()
        .find(|x| x.trial == t.trial)
        .is_some_and(|x| x.passed);
    let file = TraceFile {
        schema: TRACE_SCHEMA,
        gaitlab_version: env!("CARGO_PKG_VERSION"),
        trial: t.trial,
        seed: r.parameters.seed,
        mode: r.parameters.mode,
        rules: &r.rules,
        urdf: &r.urdf,
        parameters_sha256: &r.parameters_sha256,
        passed,
        dt: r.parameters.physics.dt,
        frame_every: t.frame_every,
        legs: Leg::ALL.iter().map(|l| l.to_string()).collect(),
        feet: &t.feet,
        light: [task.light_x, task.light_y],
        goal: Goal {
            centre: [task.light_x, task.light_y],
            radius: task.goal_radius,
        },
        start: [start.x, start.y, start.theta],
        links: &t.links,
        commands: v
            .steps
            .iter()
            .filter(|s| s.trial == t.trial)
            .enumerate()
            .map(|(i, s)| command_record(i, s))
            .collect(),
        frames: t.frames.iter().map(frame_record).collect(),
    };
    let mut s = serde_json::to_string(&file).expect("a trace serializes");
    s.push('\n');
    s
}

/// Write `trace-<trial>.json` for every recorded trial of `v` and the page playing them
/// (`replay.html`) into `dir`; nothing when the vetting recorded no frames.
pub(crate) fn write_traces(dir: &Path, v: &Vetting, task: &TaskParams) -> Result<(), OutputError> {
    if v.traces.is_empty() {
        return Ok(());
    }
    let mut texts = Vec::new();
    for t in &v.traces {
        let json = trace_json(v, t, task);
        files::write_atomic(&dir.join(trace_name(t.trial)), json.as_bytes())?;
        texts.push((format!("trial {}", t.trial), json));
    }
    let page = gaitlab_replay::page(&texts).map_err(|e| OutputError::Replay {
        path: dir.join(REPLAY_PAGE),
        message: e.to_string(),
    })?;
    files::write_atomic(&dir.join(REPLAY_PAGE), page.as_bytes())?;
    Ok(())
}

/// Why the traces of a replay could not be found or read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: {message}")]
    Input { path: PathBuf, message: String },
}

/// The traces `gaitlab replay` plays: `input` is a vetting directory holding
/// `trace-*.json`, or a `vetting.json` (its directory is used), or one trace file.
/// Returns (label, JSON text) in trial order and the directory they came from.
pub fn read_traces(input: &Path) -> Result<(Vec<(String, String)>, PathBuf), TraceError> {
    let invalid = |message: String| TraceError::Input {
        path: input.to_path_buf(),
        message,
    };
    let is_trace = |p: &Path| {
        p.file_name()
            .and_then(|n| n.to_str())
            .and_then(trial_of)
            .is_some()
    };
    let (dir, mut found): (PathBuf, Vec<(usize, PathBuf)>) = if input.is_dir() {
        let entries = std::fs::read_dir(input).map_err(|e| invalid(e.to_string()))?;
        let mut found = Vec::new();
        for entry in entries {
            let p = entry.map_err(|e| invalid(e.to_string()))?.path();
            if let Some(k) = p.file_name().and_then(|n| n.to_str()).and_then(trial_of) {
                found.push((k, p));
            }
        }
        (input.to_path_buf(), found)
    } else if input.is_file() && is_trace(input) {
        let k = input
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(trial_of)
            .unwrap_or(1);
        let dir = input.parent().unwrap_or(Path::new(".")).to_path_buf();
        (dir, vec![(k, input.to_path_buf())])
    } else if input.is_file() {
        let dir = input.parent().unwrap_or(Path::new(".")).to_path_buf();
        return read_traces(&dir).map_err(|e| match e {
            TraceError::Input { message, .. } => invalid(message),
            e => e,
        });
    } else {
        return Err(invalid(
            "no such file or directory (give a vetting directory, its vetting.json, or a trace-N.json)".into(),
        ));
    };
    if found.is_empty() {
        return Err(invalid(format!(
            "no trace-N.json in {}: vet with --replay (or `[vet] replay = true` in an experiment) to record one",
            dir.display()
        )));
    }
    found.sort();
    let mut texts = Vec::new();
    for (k, p) in found {
        texts.push((format!("trial {k}"), files::read_to_string(&p)?));
    }
    Ok((texts, dir))
}

/// The trial number of a file named `trace-<trial>.json`.
fn trial_of(name: &str) -> Option<usize> {
    name.strip_prefix("trace-")?
        .strip_suffix(".json")?
        .parse()
        .ok()
}

/// What [`write_replay`] wrote.
#[derive(Debug)]
pub struct ReplayWritten {
    pub page: PathBuf,
    pub traces: usize,
    pub bytes: usize,
}

/// `gaitlab replay`: the page playing the traces found at `input` (see
/// [`read_traces`]), written atomically to `out` [default: `replay.html` in the traces'
/// directory].
pub fn write_replay(input: &Path, out: Option<&Path>) -> Result<ReplayWritten, TraceError> {
    let (texts, dir) = read_traces(input)?;
    let page_path = out.map_or_else(|| dir.join(REPLAY_PAGE), Path::to_path_buf);
    let page = gaitlab_replay::page(&texts).map_err(|e| TraceError::Input {
        path: input.to_path_buf(),
        message: e.to_string(),
    })?;
    files::write_atomic(&page_path, page.as_bytes())?;
    Ok(ReplayWritten {
        page: page_path,
        traces: texts.len(),
        bytes: page.len(),
    })
}
