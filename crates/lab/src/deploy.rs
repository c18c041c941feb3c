//! Deployment: the last hop. A rule set runs the robot (or the virtual robot) over the
//! servo bus, but only with a passing vetting report whose hashes match what is deployed
//! now (the exact rule set bytes, the URDF text, the report's own parameters) and whose
//! controller is the rule set's: the robot executes every command as the phases of the
//! controller it was vetted under (`params.controller`), nothing else. Without a
//! pose sensor the task gives no light input (`light_source = "none"`): the rule set runs
//! a fixed number of commands, learning frozen. [`deploy`] is `gaitlab deploy`: check,
//! run, switch the torque off, then write the log.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::files::{self, FileError, PlotWriteError};
use crate::inputs::{self, InputError};
use crate::outputs::{write_csv, write_json, OutputError};
use crate::provenance::sha256_hex;
use crate::ruleset::RuleSetFile;
use crate::vetting::VetReport;
use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::action::N_JOINTS;
use gaitlab_core::execution::Controller;
use gaitlab_core::interruptible::Interruptible;
use gaitlab_core::task::TaskParams;
use gaitlab_core::urdf::{self, UrdfError};
use gaitlab_lcs::classifier::ClassifierSystem;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_servo::hardware::{HardwareError, HardwareMap};
use gaitlab_servo::link::{DryRunLink, Link, LoopbackLink, SerialLink};
use gaitlab_servo::serial_robot::{self, Cycle, SerialError, SerialRobot};
use gaitlab_servo::virtual_servos::VirtualServos;

/// Why a deployment was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("{report}: the rule set failed vetting ({reason}); deploy only what passed")]
    Failed { report: String, reason: String },
    #[error("{rules}: SHA-256 {found} is not the vetted {expected} (the rule set changed since vetting)")]
    RulesChanged {
        rules: String,
        expected: String,
        found: String,
    },
    #[error("{urdf}: SHA-256 {found} is not the vetted {expected} (the robot description changed since vetting)")]
    UrdfChanged {
        urdf: String,
        expected: String,
        found: String,
    },
    #[error("{report}: its parameters do not match its parameters_sha256 (the report was edited)")]
    ParametersChanged { report: String },
    #[error("{report}: parameters.controller ({vetted}) is not the controller of {rules} (params.controller: {found}); the robot must execute commands as they were vetted")]
    ControllerChanged {
        report: String,
        rules: String,
        vetted: String,
        found: String,
    },
}

/// A controller as one line, for messages: `land-sweep-lift, stroke_speed 1`.
fn describe(c: &Controller) -> String {
    format!("{}, stroke_speed {}", c.execution, c.stroke_speed)
}

/// Check that `report` vouches for deploying `rules_bytes` (whose controller is
/// `rules_controller`) on `urdf_xml`.
pub fn check(
    rules_path: &str,
    rules_bytes: &[u8],
    rules_controller: &Controller,
    report_path: &str,
    report: &VetReport,
    urdf_label: &str,
    urdf_xml: &str,
) -> Result<(), Refusal> {
    if report.parameters.sha256() != report.parameters_sha256 {
        return Err(Refusal::ParametersChanged {
            report: report_path.into(),
        });
    }
    // Before the rule set's hash: an edited controller is the likelier change, and this
    // names it.
    if report.parameters.controller != *rules_controller {
        return Err(Refusal::ControllerChanged {
            report: report_path.into(),
            rules: rules_path.into(),
            vetted: describe(&report.parameters.controller),
            found: describe(rules_controller),
        });
    }
    let found = sha256_hex(rules_bytes);
    if found != report.rules.sha256 {
        return Err(Refusal::RulesChanged {
            rules: rules_path.into(),
            expected: report.rules.sha256.clone(),
            found,
        });
    }
    let found = sha256_hex(urdf_xml.as_bytes());
    if found != report.urdf.sha256 {
        return Err(Refusal::UrdfChanged {
            urdf: urdf_label.into(),
            expected: report.urdf.sha256.clone(),
            found,
        });
    }
    if !report.verdict.passed {
        return Err(Refusal::Failed {
            report: report_path.into(),
            reason: report.verdict.reason.clone(),
        });
    }
    Ok(())
}

/// One row of the run log.
#[derive(Clone, Debug, Serialize)]
pub struct LogRow {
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

/// The run log rows of the cycles.
pub(crate) fn log_rows(cycles: &[Cycle]) -> Vec<LogRow> {
    let join = |v: &[f64; N_JOINTS]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    cycles
        .iter()
        .enumerate()
        .map(|(i, c)| LogRow {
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
        })
        .collect()
}

/// What a deployment did (`deploy.json`).
#[derive(Clone, Debug, Serialize)]
pub struct DeployRecord {
    pub rules: String,
    pub rules_sha256: String,
    pub report: Option<String>,
    /// Deployed without a passing, matching vetting report (`--force-unvetted`).
    pub forced_unvetted: bool,
    /// How the robot executed the commands: the rule set's `params.controller`.
    pub controller: Controller,
    pub port: String,
    pub commands: usize,
    pub cycles: usize,
    pub retries: u32,
    /// Empty when the run completed; else why it stopped.
    pub stopped: String,
    pub seed: u64,
}

/// The rule set's own parameters for a frozen run of `commands` commands.
pub(crate) fn frozen_task(rules: &RuleSetFile, commands: usize) -> gaitlab_core::task::TaskParams {
    gaitlab_core::task::TaskParams {
        max_steps: commands,
        ..rules.params.task.clone()
    }
}

/// A deployment as `gaitlab deploy` asks for it.
#[derive(Clone, Copy, Debug)]
pub struct DeployRequest<'a> {
    /// The rule set (rules.json).
    pub rules: &'a Path,
    /// Its vetting report; required unless `force_unvetted`.
    pub report: Option<&'a Path>,
    /// Hardware map; `None`: the shipped models/oct1b.hardware.toml.
    pub hardware: Option<&'a Path>,
    /// Serial port; `None`: the hardware map's `port`.
    pub port: Option<&'a str>,
    /// Open no port: run against built-in virtual servos, printing every packet to
    /// [`DeployIo::packets`].
    pub dry_run: bool,
    /// Deploy without a passing, matching vetting report (recorded in deploy.json).
    pub force_unvetted: bool,
    /// Commands to run, at least 1.
    pub commands: usize,
    /// Output directory; `None`: `deploy/` beside the rule set.
    pub out: Option<&'a Path>,
    /// Seed of the classifier system's choices; `None`: the rule set's.
    pub seed: Option<u64>,
}

/// What a deployment shares with the operator.
pub struct DeployIo<'a> {
    /// Set by Ctrl-C or SIGTERM: the run stops at the next command, torque off.
    pub stop: Arc<AtomicBool>,
    /// Told the --force-unvetted warning, before the robot moves.
    pub warn: &'a dyn Fn(&str),
    /// Where a dry run prints every packet, as hex, one per line.
    pub packets: Box<dyn std::io::Write + Send>,
}

/// A deployment that ran all its commands; the robot's torque is off.
#[derive(Clone, Debug)]
pub struct DeployOutcome {
    /// As written to deploy.json.
    pub record: DeployRecord,
    /// Where run.csv, leg_angles.svg and deploy.json are.
    pub dir: PathBuf,
}

/// Why a deployment did not happen or did not complete.
#[derive(Debug, thiserror::Error)]
pub enum DeployError {
    #[error("--commands must be at least 1")]
    NoCommands,
    #[error("--report is required (or --force-unvetted)")]
    NoReport,
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    File(#[from] FileError),
    /// The vetting report does not parse.
    #[error("{0}")]
    Report(String),
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// The rule set's controller cannot run on the servo bus.
    #[error("{rules}: params.controller cannot be deployed: {source}")]
    Controller { rules: String, source: SerialError },
    #[error(transparent)]
    Hardware(#[from] HardwareError),
    /// The rule set's classifier state is inconsistent.
    #[error("{0}")]
    Rules(String),
    #[error("cannot open the serial port {port}")]
    Port {
        port: String,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
    /// The robot stopped before the last command (a fault, or Ctrl-C); the log was
    /// written.
    #[error("the robot stopped after {cycles} commands: {why}. Log in {}", .dir.display())]
    Stopped {
        cycles: usize,
        why: String,
        dir: PathBuf,
    },
}

/// The loud warning of a deployment without a vetting report.
pub(crate) fn unvetted_warning(rules: &Path) -> String {
    format!(
        "WARNING: --force-unvetted: deploying {} WITHOUT a passing vetting report. The robot may fall or fight its own legs. This is recorded in deploy.json.",
        rules.display()
    )
}

/// Deploy: check the rule set against its report (or warn, when forced), run it for
/// `request.commands` commands on the port (or dry), drop the robot so that its torque
/// is off, then write run.csv, leg_angles.svg and deploy.json. A run that stopped early
/// is written too, and then returned as [`DeployError::Stopped`].
pub fn deploy(request: &DeployRequest, io: DeployIo) -> Result<DeployOutcome, DeployError> {
    let r = request;
    if r.commands == 0 {
        return Err(DeployError::NoCommands);
    }
    let (bytes, file) = inputs::read_rule_set(r.rules)?;
    let (xml, label) = inputs::recorded_urdf(&file, r.rules)?;
    let robot = urdf::robot_from_str(&xml, &label)?;
    let rules_label = r.rules.display().to_string();
    match (r.report, r.force_unvetted) {
        (Some(report_path), false) => {
            let report_text = files::read_to_string(report_path)?;
            let report =
                VetReport::from_json(&report_text, report_path).map_err(DeployError::Report)?;
            check(
                &rules_label,
                &bytes,
                &file.params.controller,
                &report_path.display().to_string(),
                &report,
                &label,
                &xml,
            )?;
        }
        (_, true) => (io.warn)(&unvetted_warning(r.rules)),
        (None, false) => return Err(DeployError::NoReport),
    }
    // The bus refuses what it cannot execute before any port is opened or packet printed.
    let controller = file.params.controller.clone();
    let refused = |source| DeployError::Controller {
        rules: rules_label.clone(),
        source,
    };
    serial_robot::check_controller(&controller).map_err(refused)?;
    let (map, _) = inputs::load_hardware(r.hardware, &robot)?;
    let port = r.port.map_or_else(|| map.port.clone(), str::to_string);
    let seed = r.seed.unwrap_or(file.seed);
    let mut episode = Episode {
        system: file.system().map_err(DeployError::Rules)?,
        task: frozen_task(&file, r.commands),
        rng: ChaCha8Rng::seed_from_u64(seed),
        stop: io.stop,
    };
    let dir = r.out.map_or_else(
        || r.rules.parent().unwrap_or(Path::new(".")).join("deploy"),
        Path::to_path_buf,
    );
    // Run, then drop the robot (torque off) before anything is written.
    let (cycles, retries, stopped) = if r.dry_run {
        let body = BoatModel::new(robot.clone(), BoatParams::default());
        let servos =
            VirtualServos::new(&map, &robot, body, seed).unwrap_or_else(|never| match never {});
        let link = DryRunLink {
            inner: LoopbackLink::new(Arc::new(Mutex::new(servos))),
            out: io.packets,
        };
        let robot = SerialRobot::new(&map, &robot, link)
            .with_controller(controller.clone())
            .map_err(refused)?;
        run_robot(robot, &mut episode)
    } else {
        let link = open_port(&port, &map)?;
        let robot = SerialRobot::new(&map, &robot, link)
            .with_controller(controller.clone())
            .map_err(refused)?;
        run_robot(robot, &mut episode)
    };
    let record = DeployRecord {
        rules: rules_label,
        rules_sha256: sha256_hex(&bytes),
        report: r.report.map(|p| p.display().to_string()),
        forced_unvetted: r.force_unvetted,
        controller,
        port: if r.dry_run { "dry run".into() } else { port },
        commands: r.commands,
        cycles: cycles.len(),
        retries,
        stopped: stopped.clone().unwrap_or_default(),
        seed,
    };
    write_deployment(&dir, &record, &cycles)?;
    match stopped {
        Some(why) => Err(DeployError::Stopped {
            cycles: cycles.len(),
            why,
            dir,
        }),
        None => Ok(DeployOutcome { record, dir }),
    }
}

/// The serial link to the servos of `map` on `port`.
fn open_port(port: &str, map: &HardwareMap) -> Result<SerialLink, DeployError> {
    SerialLink::open(port, map.baud_rate).map_err(|e| DeployError::Port {
        port: port.to_string(),
        source: Box::new(e),
    })
}

/// What the deployed episode runs with, the robot aside.
struct Episode {
    system: ClassifierSystem,
    task: TaskParams,
    rng: ChaCha8Rng,
    stop: Arc<AtomicBool>,
}

/// Run the episode on the robot; returns its cycles, the retries and why it stopped
/// early. The robot is dropped (torque off) before this returns.
fn run_robot<L: Link>(
    robot: SerialRobot<L>,
    episode: &mut Episode,
) -> (Vec<Cycle>, u32, Option<String>) {
    let mut body = Interruptible {
        body: robot,
        stop: episode.stop.clone(),
    };
    let r = run_episode(
        1,
        &mut episode.system,
        &mut body,
        &episode.task,
        Mode::Frozen,
        &mut episode.rng,
        &mut |_| {},
    );
    let cycles = body.body.cycles().to_vec();
    let retries = body.body.retries_used();
    drop(body);
    (cycles, retries, r.err().map(|e| e.to_string()))
}

/// run.csv, leg_angles.svg and deploy.json of a deployment, in `dir`.
fn write_deployment(
    dir: &Path,
    record: &DeployRecord,
    cycles: &[Cycle],
) -> Result<(), DeployError> {
    write_csv(&dir.join("run.csv"), &log_rows(cycles))?;
    let angles: Vec<[f64; 16]> = cycles.iter().map(|c| c.angles_deg).collect();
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
