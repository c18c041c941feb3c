//! Writing a vetting: the report, the step log and the plots of the trials.

use std::path::Path;

use crate::files;
use crate::outputs::OutputError;
use crate::vetting::report::{VetStep, Vetting};
use crate::vetting::trace;
use gaitlab_core::action::{Command, N_JOINTS};
use gaitlab_core::history::{falls, path};
use gaitlab_core::task::TaskParams;
use gaitlab_plot::{self as plot, Trajectory};

/// Columns of the step log.
const STEP_HEADER: [&str; 13] = [
    "trial",
    "step",
    "command",
    "winner",
    "x",
    "y",
    "theta",
    "payoff",
    "stable",
    "fell",
    "feet_down",
    "margin",
    "duration",
];

/// Write the report (`vetting.json`), the step log (`steps.csv`: per command the pose,
/// stability, feet in contact as eight 0/1 digits in leg order, margin, the measured joint
/// angles), the leg-angle history of trial 1 (`leg_angles.svg`, paper Fig 15), the gait
/// diagram of trial 1 and the trajectories of every trial with their falls marked
/// (`trajectory.svg`, Fig 14); when the vetting recorded frames, `trace-<trial>.json`
/// and `replay.html` too.
pub fn write_vetting(dir: &Path, v: &Vetting, task: &TaskParams) -> Result<(), OutputError> {
    files::write_atomic(&dir.join("vetting.json"), v.report.to_json().as_bytes())?;
    files::write_atomic(&dir.join("steps.csv"), &step_csv(v)?)?;
    let first: Vec<&VetStep> = v.steps.iter().filter(|s| s.trial == 1).collect();
    let angles: Vec<[f64; N_JOINTS]> = first.iter().map(|s| s.observation.joints_deg).collect();
    let seed = v.report.parameters.seed;
    files::write_plot(
        &dir.join("leg_angles.svg"),
        plot::leg_angles(
            &format!("Leg angles on the physics model, trial 1 (seed {seed})"),
            &angles,
        ),
    )?;
    let commands: Vec<Command> = first.iter().map(|s| s.record.command).collect();
    files::write_plot(
        &dir.join("gait.svg"),
        plot::gait_diagram(
            &format!("Leg action history on the physics model, trial 1 (seed {seed})"),
            &commands,
        ),
    )?;
    let trajs: Vec<Trajectory> = v
        .report
        .trials
        .iter()
        .map(|t| {
            let steps = || {
                v.steps
                    .iter()
                    .filter(|s| s.trial == t.trial)
                    .map(|s| &s.record)
            };
            Trajectory {
                label: format!("trial {}", t.trial),
                points: path(task.start_pose(), steps()),
                falls: falls(steps()),
            }
        })
        .collect();
    files::write_plot(
        &dir.join("trajectory.svg"),
        plot::trajectories(
            &format!("Trajectory on the physics model (seed {seed})"),
            &trajs,
            (task.light_x, task.light_y),
            task.goal_radius,
        ),
    )?;
    // With `replay`, the traces and the page (docs/replay.md); nothing otherwise.
    trace::write_traces(dir, v, task)?;
    Ok(())
}

fn step_csv(v: &Vetting) -> Result<Vec<u8>, OutputError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = STEP_HEADER.iter().map(|s| s.to_string()).collect();
    for leg in gaitlab_core::action::Leg::ALL {
        header.push(format!("{leg}_beta_deg"));
        header.push(format!("{leg}_alpha_deg"));
    }
    let csv_err = |source: csv::Error| OutputError::Csv {
        path: "steps.csv".into(),
        source,
    };
    w.write_record(&header).map_err(csv_err)?;
    for s in &v.steps {
        let r = &s.record;
        let o = &s.observation;
        let mut row = vec![
            s.trial.to_string(),
            r.step.to_string(),
            r.command.to_string(),
            r.winner.to_string(),
            r.x.to_string(),
            r.y.to_string(),
            r.theta.to_string(),
            r.payoff.to_string(),
            (o.stable as u8).to_string(),
            (s.outcome.fell as u8).to_string(),
            o.contacts
                .iter()
                .map(|&c| if c { '1' } else { '0' })
                .collect(),
            o.margin.map_or(String::new(), |m| m.to_string()),
            s.outcome.duration.to_string(),
        ];
        row.extend(o.joints_deg.iter().map(|a| a.to_string()));
        w.write_record(&row).map_err(csv_err)?;
    }
    w.into_inner().map_err(|e| OutputError::Csv {
        path: "steps.csv".into(),
        source: e.into_error().into(),
    })
}
