//! A trial motion (paper §5): a learned rule set drives a body for one episode, "governed
//! by the same classifier system with the same parameters", learning on by default.
//! Here on the boat model; the physics model and the robot use the same episode loop.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::files;
use crate::outputs::{write_csv, OutputError};
use crate::ruleset::RuleSetFile;
use gaitlab_boat::BoatModel;
use gaitlab_core::history::{falls, path};
use gaitlab_core::history::{EpisodeRecord, StepRecord};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::task::TaskParams;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_plot::{self as plot, Trajectory};

/// The outcome of one trial.
#[derive(Clone, Debug)]
pub struct Trial {
    pub seed: u64,
    pub record: EpisodeRecord,
    pub steps: Vec<StepRecord>,
}

/// Run the rule set on the boat model with the parameters it learned with.
pub fn run_boat_trial(file: &RuleSetFile, robot: &RobotSpec, mode: Mode, seed: u64) -> Trial {
    let mut system = file
        .system()
        .expect("RuleSetFile::load validated the rules");
    let mut body = BoatModel::for_run(robot.clone(), file.params.boat.clone(), seed)
        .with_controller(file.params.controller.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut steps = Vec::new();
    let record = run_episode(
        1,
        &mut system,
        &mut body,
        &file.params.task,
        mode,
        &mut rng,
        &mut |s| steps.push(s.clone()),
    )
    .unwrap_or_else(|never| match never {});
    Trial {
        seed,
        record,
        steps,
    }
}

/// Write the trial's step log, gait diagram and trajectory.
pub fn write_trial(dir: &Path, trial: &Trial, task: &TaskParams) -> Result<(), OutputError> {
    write_csv(&dir.join("steps.csv"), &trial.steps)?;
    let commands: Vec<_> = trial.steps.iter().map(|s| s.command).collect();
    files::write_plot(
        &dir.join("gait.svg"),
        plot::gait_diagram(
            &format!("Leg action history, trial (seed {})", trial.seed),
            &commands,
        ),
    )?;
    let points = path(task.start_pose(), &trial.steps);
    files::write_plot(
        &dir.join("trajectory.svg"),
        plot::trajectories(
            &format!("Trial trajectory (seed {})", trial.seed),
            &[Trajectory {
                label: "trial".into(),
                points,
                falls: falls(&trial.steps),
            }],
            (task.light_x, task.light_y),
            task.goal_radius,
        ),
    )?;
    Ok(())
}
