//! Deployment: the last hop. A rule set runs the robot (or the virtual robot) over the
//! servo bus, but only through the gate (`gate`): a passing vetting report whose hashes
//! match what is deployed now (the exact rule set bytes, the URDF text, the report's own
//! parameters), whose controller is the rule set's, made the way deploy runs (frozen, the
//! URDF's robot, the built-in physics), and whose vetting, re-run now, reproduces it bit
//! for bit. The robot executes every command as the phases of the controller it was
//! vetted under (`params.controller`), nothing else. Without a pose sensor the task gives
//! no light input (`light_source = "none"`): the rule set runs a fixed number of
//! commands, learning frozen.
//!
//! [`deploy`] is `gaitlab deploy`: everything it needs is checked before the robot moves
//! (the gate, the controller, the hardware map, `--commands`, the output directory, the
//! port); then it runs, streaming run.csv (`log`); on every stop it switches the torque
//! off and reads it back from every servo; then it writes leg_angles.svg and deploy.json.
//!
//! Public surface: [`deploy`] with its [`DeployRequest`], [`DeployIo`], [`DeployOutcome`]
//! and [`DeployError`] (and the [`Refusal`] and [`DeployRecord`] these carry), and
//! [`load_hardware`] (the virtual robot reads the same hardware map); the gate, the log
//! and the hardware map's loading are crate-private modules (`unreachable_pub` keeps
//! them so).

#![warn(unreachable_pub)]

mod gate;
mod hardware;
mod log;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::progress::Progress;
use gaitlab_core::task::TaskParams;
use gaitlab_core::urdf::{self, UrdfError};
use gaitlab_core::Interruptible;
use gaitlab_lab::files::{self, FileError, PlotWriteError};
use gaitlab_lab::inputs::{self, InputError};
use gaitlab_lab::outputs::OutputError;
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::ruleset::RuleSetFile;
use gaitlab_lab::vetting::VetReport;
use gaitlab_lcs::classifier::ClassifierSystem;
use gaitlab_lcs::episode::{run_episode, Mode};
use gaitlab_servo::hardware::{HardwareError, HardwareMap};
use gaitlab_servo::link::{DryRunLink, Link, LoopbackLink, SerialLink};
use gaitlab_servo::serial_robot::{self, Cycle, SerialError, SerialRobot};
use gaitlab_servo::virtual_servos::VirtualServos;

use gate::{check, check_as_deployed, reverify, Deployment, RuleSet, Urdf};
use log::RunLog;

pub use gate::Refusal;
pub use hardware::load_hardware;
pub use log::DeployRecord;

/// Most commands one deployment runs: its log in memory and on disk stays small (run.csv
/// about 300 bytes a command, 30 MB at the bound), and at the bus's 200 cycles a second
/// it is more than eight minutes of walking. A longer run is several deployments.
pub(crate) const MAX_COMMANDS: usize = 100_000;

/// The rule set's own parameters for a frozen run of `commands` commands.
pub(crate) fn frozen_task(rules: &RuleSetFile, commands: usize) -> TaskParams {
    TaskParams {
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
    /// Deploy without passing the gate (the gate's refusal is recorded in deploy.json).
    pub force_unvetted: bool,
    /// Commands to run, 1..=[`MAX_COMMANDS`].
    pub commands: usize,
    /// Output directory, absent or empty; `None`: `deploy/` beside the rule set.
    pub out: Option<&'a Path>,
    /// Seed of the classifier system's choices; `None`: the rule set's.
    pub seed: Option<u64>,
}

/// What a deployment shares with the operator.
pub struct DeployIo<'a> {
    /// Set by SIGINT or SIGTERM: the run stops at the next command, torque off.
    pub stop: Arc<AtomicBool>,
    /// Warned of a deployment without the gate (--force-unvetted) before the robot moves;
    /// noted what takes time before it moves (the re-run of the vetting), and ticked
    /// after every command of that re-run.
    pub progress: &'a dyn Progress,
    /// Where a dry run prints every packet, as hex, one per line.
    pub packets: Box<dyn std::io::Write + Send>,
}

/// A deployment that ran all its commands; every servo read back torque off.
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
    #[error("--commands {0}: must be in 1..={MAX_COMMANDS} (one deployment's bound; run a longer walk as several)")]
    Commands(usize),
    #[error("--report FILE is required: deploy runs only a rule set with a passing vetting report (or, loudly and recorded, with --force-unvetted)")]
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
    /// The output directory cannot take this deployment's log.
    #[error("{flag} {}: {why}", .dir.display())]
    Out {
        flag: &'static str,
        dir: PathBuf,
        why: String,
    },
    #[error("cannot open the serial port {port}")]
    Port {
        port: String,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
    /// The robot stopped before the last command (a fault, or a stop signal); the log
    /// was written.
    #[error("the robot stopped after {cycles} commands: {why}. {}. Log in {}", torque_line(.unconfirmed), .dir.display())]
    Stopped {
        cycles: usize,
        why: String,
        unconfirmed: Vec<u8>,
        dir: PathBuf,
    },
    /// Every command ran, but not every servo read back torque off.
    #[error("all {cycles} commands ran, but {}. Log in {}", torque_line(.unconfirmed), .dir.display())]
    TorqueUnconfirmed {
        cycles: usize,
        unconfirmed: Vec<u8>,
        dir: PathBuf,
    },
}

/// The torque-off result as a sentence part.
fn torque_line(unconfirmed: &[u8]) -> String {
    if unconfirmed.is_empty() {
        "Torque off confirmed on every servo".into()
    } else {
        let ids: Vec<String> = unconfirmed.iter().map(u8::to_string).collect();
        format!(
            "TORQUE OFF NOT CONFIRMED on servo{} {} (no reply, or still on): switch the power off before going near the robot",
            if ids.len() == 1 { "" } else { "s" },
            ids.join(", ")
        )
    }
}

/// The loud warning of a deployment that does not pass the gate.
pub(crate) fn unvetted_warning(rules: &Path, refusal: &str) -> String {
    format!(
        "WARNING: --force-unvetted: deploying {} WITHOUT passing the gate ({refusal}). The robot may fall or fight its own legs. This is recorded in deploy.json.",
        rules.display()
    )
}

/// Deploy: check everything (the gate, or the warning when forced; the controller; the
/// hardware map; the output directory; the port), run the rule set for
/// `request.commands` commands on the port (or dry), streaming run.csv, switch the
/// torque off and confirm it, then write leg_angles.svg and deploy.json. A run that
/// stopped early is written too, and then returned as [`DeployError::Stopped`].
pub fn deploy(request: &DeployRequest, io: DeployIo) -> Result<DeployOutcome, DeployError> {
    let r = request;
    if !(1..=MAX_COMMANDS).contains(&r.commands) {
        return Err(DeployError::Commands(r.commands));
    }
    if r.report.is_none() && !r.force_unvetted {
        return Err(DeployError::NoReport);
    }
    let (bytes, file) = inputs::read_rule_set(r.rules)?;
    let (xml, label) = inputs::recorded_urdf(&file, r.rules)?;
    let robot = urdf::robot_from_str(&xml, &label)?;
    let rules_label = r.rules.display().to_string();
    // The bus refuses what it cannot execute (also when forced), before the gate's re-run.
    let controller = file.params.controller.clone();
    let refused = |source| DeployError::Controller {
        rules: rules_label.clone(),
        source,
    };
    serial_robot::check_controller(&controller).map_err(refused)?;
    let (map, _) = hardware::load_hardware(r.hardware, &robot)?;
    let dir = r.out.map_or_else(
        || r.rules.parent().unwrap_or(Path::new(".")).join("deploy"),
        Path::to_path_buf,
    );
    let flag = if r.out.is_some() {
        "--out"
    } else {
        "the default --out"
    };
    check_out(flag, &dir)?;
    let gate_refusal = match (r.report, r.force_unvetted) {
        (Some(report_path), forced) => {
            let rules = RuleSet {
                label: &rules_label,
                file: &file,
                bytes: &bytes,
            };
            let urdf = Urdf {
                xml: &xml,
                label: &label,
            };
            match pass_gate(rules, urdf, report_path, &io) {
                Ok(()) => None,
                Err(DeployError::Refused(refusal)) if forced => Some(refusal.to_string()),
                Err(e) => return Err(e),
            }
        }
        (None, _) => Some("no vetting report given".to_string()),
    };
    if let Some(why) = &gate_refusal {
        io.progress.warn(&unvetted_warning(r.rules, why));
    }
    let port = r.port.map_or_else(|| map.port.clone(), str::to_string);
    let seed = r.seed.unwrap_or(file.seed);
    let mut episode = Episode {
        system: file.system().map_err(DeployError::Rules)?,
        task: frozen_task(&file, r.commands),
        rng: ChaCha8Rng::seed_from_u64(seed),
        stop: io.stop,
    };
    // The port opens before the log is created (a port that does not open leaves no
    // directory behind); neither sends a byte.
    let link = if r.dry_run {
        None
    } else {
        Some(open_port(&port, &map)?)
    };
    let mut log = create_log(flag, &dir)?;
    let run = match link {
        None => {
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
            run_robot(robot, &mut episode, &mut log)
        }
        Some(link) => {
            let robot = SerialRobot::new(&map, &robot, link)
                .with_controller(controller.clone())
                .map_err(refused)?;
            run_robot(robot, &mut episode, &mut log)
        }
    };
    let record = DeployRecord {
        rules: rules_label,
        rules_sha256: sha256_hex(&bytes),
        report: r.report.map(|p| p.display().to_string()),
        forced_unvetted: r.force_unvetted,
        gate_refusal,
        controller,
        port: if r.dry_run { "dry run".into() } else { port },
        commands: r.commands,
        cycles: run.cycles.len(),
        retries: run.retries,
        stopped: run.stopped.clone().unwrap_or_default(),
        torque_off_unconfirmed: run.unconfirmed.clone(),
        seed,
    };
    log::write_end(&dir, &record, &run.cycles)?;
    match (run.stopped, run.unconfirmed.is_empty()) {
        (Some(why), _) => Err(DeployError::Stopped {
            cycles: run.cycles.len(),
            why,
            unconfirmed: run.unconfirmed,
            dir,
        }),
        (None, false) => Err(DeployError::TorqueUnconfirmed {
            cycles: run.cycles.len(),
            unconfirmed: run.unconfirmed,
            dir,
        }),
        (None, true) => Ok(DeployOutcome { record, dir }),
    }
}

/// The whole gate: the report's fields, then how it was made, then its re-run.
fn pass_gate(
    rules: RuleSet,
    urdf: Urdf,
    report_path: &Path,
    io: &DeployIo,
) -> Result<(), DeployError> {
    let report_text = files::read_to_string(report_path)?;
    let report = VetReport::from_json(&report_text, report_path).map_err(DeployError::Report)?;
    let report_label = report_path.display().to_string();
    // How the report was made first: a learning-mode or lenient report is refused for
    // that, whatever its verdict.
    check_as_deployed(&report_label, &report)?;
    let d = Deployment {
        rules,
        urdf,
        report_label: &report_label,
        report: &report,
    };
    check(&d)?;
    let (trials, rules_label) = (report.parameters.trials, rules.label);
    io.progress.note(&format!(
        "re-running the vetting of {rules_label} ({trials} trial{}, up to {} commands each) before the robot moves…",
        if trials == 1 { "" } else { "s" },
        report.parameters.task.max_steps
    ));
    reverify(&d, io.progress)?;
    Ok(())
}

/// The output directory must be absent or empty: a deployment's log is never written
/// over an earlier one, nor mixed with other files (docs/hardware.md, "Outputs").
fn check_out(flag: &'static str, dir: &Path) -> Result<(), DeployError> {
    let out = |why: String| DeployError::Out {
        flag,
        dir: dir.to_path_buf(),
        why,
    };
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(out(format!("cannot be used ({e})"))),
        Ok(m) if !m.is_dir() => Err(out("exists and is not a directory".into())),
        Ok(_) => {
            let mut names: Vec<String> = std::fs::read_dir(dir)
                .map_err(|e| out(format!("cannot be listed ({e})")))?
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            if names.is_empty() {
                return Ok(());
            }
            names.sort();
            let n = names.len();
            names.truncate(3);
            Err(out(format!(
                "already holds {n} file{} ({}{}), from an earlier deployment or else: a deployment's log is never written over or beside another; remove it or choose another --out",
                if n == 1 { "" } else { "s" },
                names.join(", "),
                if n > 3 { ", …" } else { "" }
            )))
        }
    }
}

/// Create the output directory and run.csv with its header: proves the log can be kept
/// before the robot moves.
fn create_log(flag: &'static str, dir: &Path) -> Result<RunLog, DeployError> {
    std::fs::create_dir_all(dir).map_err(|e| DeployError::Out {
        flag,
        dir: dir.to_path_buf(),
        why: format!("cannot be created ({e})"),
    })?;
    Ok(RunLog::create(&dir.join("run.csv"))?)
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

/// What a run did.
struct Run {
    cycles: Vec<Cycle>,
    retries: u32,
    /// Why it stopped early.
    stopped: Option<String>,
    /// Servos that did not read back torque off.
    unconfirmed: Vec<u8>,
}

/// The robot with its log: every cycle is appended to run.csv as soon as it ends.
struct Logged<'a, L: Link> {
    robot: SerialRobot<L>,
    log: &'a mut RunLog,
}

/// Why a logged robot stopped.
#[derive(Debug, thiserror::Error)]
enum LoggedError {
    #[error(transparent)]
    Serial(SerialError),
    #[error("the run log cannot be written: {0}")]
    Log(FileError),
}

impl<L: Link> Logged<'_, L> {
    fn logged(&mut self, r: Result<Observation, SerialError>) -> Result<Observation, LoggedError> {
        self.log
            .append(self.robot.cycles())
            .map_err(LoggedError::Log)?;
        r.map_err(LoggedError::Serial)
    }
}

impl<L: Link> Body for Logged<'_, L> {
    type Error = LoggedError;

    fn reset(
        &mut self,
        command: &gaitlab_core::action::Command,
        pose: Pose,
    ) -> Result<Observation, LoggedError> {
        let r = self.robot.reset(command, pose);
        self.logged(r)
    }

    fn execute(
        &mut self,
        command: &gaitlab_core::action::Command,
        rng: &mut dyn rand::RngCore,
    ) -> Result<Observation, LoggedError> {
        let r = self.robot.execute(command, rng);
        self.logged(r)
    }
}

/// Run the episode on the robot, then switch its torque off and confirm it (whatever
/// ended the run: the last command, a fault, a stop signal).
fn run_robot<L: Link>(robot: SerialRobot<L>, episode: &mut Episode, log: &mut RunLog) -> Run {
    let mut body = Interruptible {
        body: Logged { robot, log },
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
    let robot = &mut body.body.robot;
    let unconfirmed = robot.switch_off_and_confirm();
    Run {
        cycles: robot.cycles().to_vec(),
        retries: robot.retries_used(),
        stopped: r.err().map(|e| e.to_string()),
        unconfirmed,
    }
}
