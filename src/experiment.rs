//! Experiment files (TOML in `experiments/`) and the paper's protocol (§5): several
//! learning runs differing only in their seed, run in parallel, each writing its own
//! outputs, then one summary table (CSV and Markdown) across seeds.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::boat::BoatParams;
use crate::classifier::ClassifierParams;
use crate::files::{self, FileError};
use crate::learning::{learn, LearningParams, LearningRun, RunSummary};
use crate::outputs::{self, OutputError};
use crate::plot::{self, Trajectory};
use crate::robot::RobotSpec;
use crate::task::TaskParams;
use crate::urdf::{self, UrdfError};

/// An experiment file. Every field is optional; the defaults are the paper's protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentFile {
    /// Name, used in titles and as the default output directory `results/<name>`.
    /// Default "experiment".
    pub name: String,
    /// One learning run per seed. Default 1..=10 (the paper's ten runs).
    pub seeds: Vec<u64>,
    /// Episodes per run. Default 90 (the paper keeps the rules after the 90th episode).
    pub episodes: usize,
    /// Robot description, relative to the experiment file. Default: the embedded
    /// `models/oct1b.urdf`.
    pub urdf: Option<PathBuf>,
    /// Episodes whose trajectories each run plots (Fig 10). Default: first, middle, last.
    pub trajectory_episodes: Vec<usize>,
    /// Classifier system parameters (§2, §5).
    pub classifier: ClassifierParams,
    /// Boat model parameters (§4).
    pub boat: BoatParams,
    /// Arena and episode rules.
    pub task: TaskParams,
}

impl Default for ExperimentFile {
    fn default() -> Self {
        ExperimentFile {
            name: "experiment".into(),
            seeds: (1..=10).collect(),
            episodes: 90,
            urdf: None,
            trajectory_episodes: Vec::new(),
            classifier: ClassifierParams::default(),
            boat: BoatParams::default(),
            task: TaskParams::default(),
        }
    }
}

/// Why an experiment could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl ExperimentFile {
    /// Parse an experiment document; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ExperimentError> {
        let file: ExperimentFile = toml::from_str(text).map_err(|e| ExperimentError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        file.validate()
            .map_err(|message| ExperimentError::Invalid {
                path: path.to_path_buf(),
                message,
            })?;
        Ok(file)
    }

    /// Read an experiment file. A relative `urdf` is resolved against its directory.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = files::read_to_string(path)?;
        let mut file = Self::from_toml(&text, path)?;
        if let Some(u) = &file.urdf {
            if u.is_relative() {
                let base = path.parent().unwrap_or(Path::new("."));
                file.urdf = Some(base.join(u));
            }
        }
        Ok(file)
    }

    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.seeds.is_empty() {
            return Err("seeds: at least one seed is needed".into());
        }
        let mut sorted = self.seeds.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err("seeds: each seed may appear once".into());
        }
        if self.episodes == 0 {
            return Err("episodes must be at least 1".into());
        }
        if let Some(e) = self
            .trajectory_episodes
            .iter()
            .find(|&&e| e == 0 || e > self.episodes)
        {
            return Err(format!(
                "trajectory_episodes: episode {e} is outside 1..={}",
                self.episodes
            ));
        }
        self.learning_params().validate()
    }

    /// The parameters a run uses.
    pub fn learning_params(&self) -> LearningParams {
        LearningParams {
            classifier: self.classifier.clone(),
            boat: self.boat.clone(),
            task: self.task.clone(),
        }
    }

    /// Load the robot this experiment names; returns it with a label for the outputs.
    pub fn robot(&self) -> Result<(RobotSpec, String), ExperimentError> {
        Ok(urdf::robot_or_embedded(self.urdf.as_deref())?)
    }
}

/// The result of the protocol: one summary per seed, in seed order of the file.
#[derive(Clone, Debug)]
pub struct ExperimentResult {
    pub name: String,
    pub episodes: usize,
    pub runs: Vec<RunSummary>,
}

/// Apply `f` to every item on up to `available_parallelism` threads; results keep the
/// items' order, so the outcome does not depend on scheduling.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(items.len())
        .max(1);
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = {
                    let mut n = next.lock().expect("no worker panics holding the lock");
                    let i = *n;
                    *n += 1;
                    i
                };
                let Some(item) = items.get(i) else { break };
                let r = f(item);
                results.lock().expect("no worker panics holding the lock")[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("workers finished")
        .into_iter()
        .map(|r| r.expect("every item was processed"))
        .collect()
}

/// The learning part of the protocol: one run per seed, in parallel, no outputs.
pub fn learn_all(
    exp: &ExperimentFile,
    robot: &RobotSpec,
    on_episode: &(dyn Fn() + Sync),
) -> Vec<LearningRun> {
    let params = exp.learning_params();
    parallel_map(&exp.seeds, &|&seed| {
        learn(robot, &params, seed, exp.episodes, &mut |_| on_episode())
    })
}

/// Run every seed, writing each run's outputs to `out/seed-<n>/` and the summary to
/// `out/`. `on_episode` is called after every episode of every run (progress bars).
pub fn run(
    exp: &ExperimentFile,
    out: &Path,
    on_episode: &(dyn Fn() + Sync),
) -> Result<ExperimentResult, ExperimentError> {
    let (robot, urdf_label) = exp.robot()?;
    let runs = learn_all(exp, &robot, on_episode);
    let written = parallel_map(&runs, &|run: &LearningRun| {
        let dir = out.join(format!("seed-{}", run.seed));
        outputs::write_run(&dir, run, &urdf_label, &exp.trajectory_episodes)
    });
    let mut summaries = Vec::new();
    for w in written {
        summaries.push(w?);
    }
    let trajs: Vec<Trajectory> = runs
        .iter()
        .map(|run| {
            let mut t = outputs::episode_trajectory(run, exp.episodes);
            t.label = format!("seed {}", run.seed);
            t
        })
        .collect();
    let result = ExperimentResult {
        name: exp.name.clone(),
        episodes: exp.episodes,
        runs: summaries,
    };
    outputs::write_csv(&out.join("summary.csv"), &result.runs)?;
    files::write_atomic(&out.join("summary.md"), result.markdown().as_bytes())?;
    let t = &exp.task;
    plot::trajectories(
        &out.join("trajectories.svg"),
        &format!("{}: last episode of each seed", exp.name),
        &trajs,
        (t.light_x, t.light_y),
        t.goal_radius,
    )
    .map_err(OutputError::from)?;
    Ok(result)
}

fn opt(v: Option<usize>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

impl ExperimentResult {
    /// Runs whose robot reached the goal in every episode of the late window.
    pub fn learned(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.late_goals == r.late_window)
            .count()
    }

    /// The summary as a Markdown table with a headline.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "# {}: {} runs × {} episodes on the boat model\n\n",
            self.name,
            self.runs.len(),
            self.episodes
        );
        let w = self.runs.first().map_or(0, |r| r.late_window);
        s.push_str(&format!(
            "| seed | goals | goals in last {w} | first goal | steps stabilized at | median steps (last {w}) | final rules |\n"
        ));
        s.push_str("|---:|---:|---:|---:|---:|---:|---:|\n");
        for r in &self.runs {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                r.seed,
                r.goals,
                r.late_goals,
                opt(r.first_goal),
                opt(r.stabilized_episode),
                r.late_median_steps,
                r.final_rules
            ));
        }
        s.push_str(&format!(
            "\n**{} of {} runs** reach the goal in every one of the last {w} episodes.\n",
            self.learned(),
            self.runs.len()
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_paper_protocol() {
        let e = ExperimentFile::from_toml("", Path::new("x.toml")).unwrap();
        assert_eq!(e.seeds, (1..=10).collect::<Vec<_>>());
        assert_eq!(e.episodes, 90);
        assert_eq!(e.classifier, ClassifierParams::default());
    }

    #[test]
    fn unknown_fields_are_named() {
        let e = ExperimentFile::from_toml("[classifier]\ntemprature = 3\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.toml") && e.contains("temprature"), "{e}");
        let e = ExperimentFile::from_toml("episodes = -3\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("episodes"), "{e}");
        let e = ExperimentFile::from_toml("[classifier]\ngamma = 1.5\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("classifier.gamma"), "{e}");
        let e = ExperimentFile::from_toml("seeds = []\n", Path::new("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("seeds"), "{e}");
    }
}
