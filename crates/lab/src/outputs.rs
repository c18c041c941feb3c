//! The files one learning run leaves in its directory: `rules.json`, `history.csv`,
//! `steps.csv` and the SVG plots of the paper's Figs 10–13.

use std::path::{Path, PathBuf};

use crate::files::{self, FileError, PlotWriteError};
use crate::learning::{LearningRun, RunSummary};
use crate::ruleset::{RuleSetError, RuleSetFile};
use gaitlab_core::action::Command;
use gaitlab_core::history::path;
use gaitlab_plot::{self as plot, Trajectory};

/// Why a run's outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    RuleSet(#[from] RuleSetError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
    #[error("cannot encode {path} as CSV: {source}")]
    Csv { path: PathBuf, source: csv::Error },
    #[error("cannot encode {path} as JSON: {source}")]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("cannot write the replay page {path}: {message}")]
    Replay { path: PathBuf, message: String },
}

/// Write rows as CSV atomically.
pub fn write_csv<T: serde::Serialize>(path: &Path, rows: &[T]) -> Result<(), OutputError> {
    let bytes = files::csv_bytes(rows).map_err(|source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    })?;
    files::write_atomic(path, &bytes)?;
    Ok(())
}

/// Write `value` as pretty JSON with a final newline, atomically (the reports that are
/// not the lab's own schema-versioned documents: crosscheck.json, deploy.json).
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut json = serde_json::to_string_pretty(value).map_err(|source| OutputError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    json.push('\n');
    files::write_atomic(path, json.as_bytes())?;
    Ok(())
}

/// Episodes whose trajectories Fig 10 shows: the first, the middle and the last.
pub(crate) fn default_trajectory_episodes(episodes: usize) -> Vec<usize> {
    let mut v = vec![1, episodes.div_ceil(2), episodes];
    v.retain(|&e| e >= 1);
    v.dedup();
    v
}

/// The trajectory of one episode from the step log, starting at the task's start.
pub fn episode_trajectory(run: &LearningRun, episode: usize) -> Trajectory {
    Trajectory {
        label: format!("seed {} episode {episode}", run.seed),
        points: path(
            run.params.task.start_pose(),
            run.steps.iter().filter(|s| s.episode == episode),
        ),
        // Falls are not marked here: a learning episode is exploration (episode 1 of
        // the paper's run has 182 falls in 500 steps), a field of crosses hiding the path.
        falls: Vec::new(),
    }
}

/// Write everything for one run into `dir`; returns the run's summary and the rule set
/// as saved.
pub fn write_run(
    dir: &Path,
    run: &LearningRun,
    urdf_label: &str,
    trajectory_episodes: &[usize],
) -> Result<(RunSummary, RuleSetFile), OutputError> {
    let episodes = run.history.len();
    let file = RuleSetFile::from_run(run, urdf_label);
    let summary = file.summary.clone();
    file.save(&dir.join("rules.json"))?;
    write_csv(&dir.join("history.csv"), &run.history)?;
    write_csv(&dir.join("steps.csv"), &run.steps)?;

    let tag = format!("seed {}", run.seed);
    files::write_plot(
        &dir.join("learning.svg"),
        plot::learning_history(&format!("Learning history ({tag})"), &run.history),
    )?;
    files::write_plot(
        &dir.join("rules.svg"),
        plot::rule_history(&format!("Rule reproduction history ({tag})"), &run.history),
    )?;
    let last: Vec<Command> = run
        .steps
        .iter()
        .filter(|s| s.episode == episodes)
        .map(|s| s.command)
        .collect();
    files::write_plot(
        &dir.join("gait.svg"),
        plot::gait_diagram(
            &format!("Leg action history, episode {episodes} ({tag})"),
            &last,
        ),
    )?;
    let wanted: Vec<usize> = if trajectory_episodes.is_empty() {
        default_trajectory_episodes(episodes)
    } else {
        trajectory_episodes.to_vec()
    };
    let trajs: Vec<Trajectory> = wanted
        .iter()
        .filter(|&&e| e >= 1 && e <= episodes)
        .map(|&e| episode_trajectory(run, e))
        .collect();
    let t = &run.params.task;
    files::write_plot(
        &dir.join("trajectories.svg"),
        plot::trajectories(
            &format!("Trajectories ({tag})"),
            &trajs,
            (t.light_x, t.light_y),
            t.goal_radius,
        ),
    )?;
    Ok((summary, file))
}
