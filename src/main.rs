//! The `gaitlab` command line: parses flags (clap), calls the library, reports errors
//! in one line naming the file and field, and exits non-zero on failure.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use gaitlab_boat::boat::{BoatModel, BoatParams, TurnConvention};
use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::oct1b::EMBEDDED_URDF_LABEL;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability;
use gaitlab_core::urdf;
use gaitlab_lab::calibration;
use gaitlab_lab::calibration::params_file as boat_params;
use gaitlab_lab::crosscheck;
use gaitlab_lab::experiment::comparison;
use gaitlab_lab::experiment::{self, ExperimentFile};
use gaitlab_lab::files;
use gaitlab_lab::learning::learn;
use gaitlab_lab::outputs;
use gaitlab_lab::ruleset::RuleSetFile;
use gaitlab_lab::trial;
use gaitlab_lab::vetting::{self, PhysicsTarget, VetReport, VetSettings};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::overrides::{self, Overrides};
use gaitlab_physics::{PhysicsModel, PhysicsParams};
use gaitlab_plot as plot;
use gaitlab_servo::hardware::{self, HardwareMap};
use gaitlab_servo::link::{LoopbackLink, SerialLink};
use gaitlab_servo::serial_robot::SerialRobot;
use gaitlab_servo::virtual_robot::{self, Faults, Pty};
use gaitlab_servo::virtual_servos::VirtualServos;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Emergent gaits for the eight-legged OCT1-b: a learning classifier system (Svinin,
/// Yamada & Ueda 2001) learns to walk toward a light on the paper's "virtual boat" model.
#[derive(Parser, Debug)]
#[command(name = "gaitlab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run a hand-written gait on the boat model and print each step as CSV.
    ///
    /// Prints `step,command,F,M,dv,dtheta,x,y,theta,stable`: F and M in the paper's force
    /// units, dv in cm and dtheta in degrees (eqs 21-22), x and y in metres, theta in
    /// radians, stable 0/1. Row 0 is the starting configuration at the origin, heading 0.
    Boat {
        /// File with one command per line (8 leg codes 1-4 in leg order
        /// L1 L2 L3 L4 R1 R2 R3 R4, e.g. 12341234). The first line is the starting
        /// configuration; blank lines and lines starting with `#` are skipped.
        #[arg(long, value_name = "FILE")]
        commands: PathBuf,
        /// Sign of the turning moment: `physical` (M = F^r - F^l, the way the physics
        /// model turns) or `paper` (eq 20 as printed, M = F^l - F^r).
        #[arg(long, value_enum, default_value_t = TurnArg::Physical)]
        turn: TurnArg,
        /// Robot description for the stability check [default: the embedded
        /// models/oct1b.urdf].
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
    },
    /// Count the statically unstable commands among all 65 536 (paper: "roughly half,
    /// 125 x 2^8").
    ///
    /// With --physics, cross-checks the boat's geometric verdict against the physics model
    /// on a random sample of commands (does the body stay up, the margin's sign, which
    /// feet touch): prints the agreement table, writes crosscheck.json, crosscheck.csv
    /// and margins.svg to --out.
    Stability {
        /// Robot description [default: the embedded models/oct1b.urdf].
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// Smallest margin (m) of the centre of mass inside the support polygon that
        /// counts as stable.
        #[arg(long, value_name = "METRES", default_value_t = BoatParams::default().min_margin)]
        min_margin: f64,
        /// Cross-check against the rapier physics model instead of counting.
        #[arg(long)]
        physics: bool,
        /// Commands in the physics sample, drawn without replacement (at most 65536).
        #[arg(long, default_value_t = 2000, value_name = "N", requires = "physics")]
        samples: usize,
        /// Seed of the sample.
        #[arg(long, default_value_t = 1, requires = "physics")]
        seed: u64,
        /// How the physics model reaches each command: `static` (placed in it and left to
        /// settle: static stability, what the boat judges) or `from-standing` (the servos
        /// move there from 11111111, adding the move's dynamics).
        #[arg(long, value_enum, default_value_t = PlacementArg::Static, requires = "physics")]
        placement: PlacementArg,
        /// Override a model parameter, NAME=VALUE, repeatable (applies to both models'
        /// robot; friction and gains to physics only).
        #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help(), requires = "physics")]
        set: Vec<String>,
        /// Output directory of the cross-check [default: results/stability].
        #[arg(long, value_name = "DIR", requires = "physics")]
        out: Option<PathBuf>,
        /// TOML file of physics parameters (any subset of the `[physics]` table of an
        /// experiment file) [default: built-in].
        #[arg(long = "physics-params", value_name = "FILE", requires = "physics")]
        physics_params: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// One learning run on the boat model: writes rules.json, history.csv, steps.csv and
    /// the plots (paper Figs 10-13) to the output directory.
    Learn {
        /// Seed of the run; the same seed gives byte-identical outputs.
        #[arg(long)]
        seed: u64,
        /// Number of episodes [default: the experiment's, 90 for the paper].
        #[arg(long)]
        episodes: Option<usize>,
        /// Output directory (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Experiment file (TOML) with the parameters [default: the paper's values].
        #[arg(long, value_name = "FILE")]
        experiment: Option<PathBuf>,
        /// Boat parameter file (`[boat]` table, e.g. written by `gaitlab calibrate`);
        /// replaces the experiment's `[boat]` table.
        #[arg(long = "boat-params", value_name = "FILE")]
        boat_params: Option<PathBuf>,
    },
    /// Run a learned rule set on the boat model for one episode (the paper's trial motion,
    /// on the model it learned on): prints the outcome, writes the step log and plots.
    Trial {
        /// Rule set written by `learn` or `experiment` (rules.json).
        #[arg(long, value_name = "FILE")]
        rules: PathBuf,
        /// Evaluate without learning (no credit assignment, no new rules); by default
        /// the classifier system keeps learning during the trial, as in the paper.
        #[arg(long)]
        frozen: bool,
        /// Seed of the trial's random stream [default: the rule set's seed].
        #[arg(long)]
        seed: Option<u64>,
        /// Output directory for steps.csv, gait.svg and trajectory.svg.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Vet a learned rule set on the rapier3d physics model of OCT1-b (the paper's trial
    /// motion, with the physics model standing in for the robot): writes vetting.json
    /// (verdict, figures, SHA-256 of rule set, URDF and parameters), steps.csv,
    /// leg_angles.svg (Fig 15), gait.svg and trajectory.svg (Fig 14).
    ///
    /// Exit status: 0 when the rule set passes, 2 when it was vetted and failed, 1 on an
    /// error.
    Vet {
        /// Rule set written by `learn` or `experiment` (rules.json).
        #[arg(long, value_name = "FILE")]
        rules: PathBuf,
        /// Robot description to vet on [default: the one the rule set was learned with].
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// Number of trials, each from the rule set as learned, run in parallel; the rule
        /// set passes only if every trial passes.
        #[arg(long, default_value_t = 1, value_name = "N")]
        trials: usize,
        /// Output directory [default: `vet/` beside the rule set].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Evaluate without learning (no credit assignment, no new rules); by default
        /// the classifier system keeps learning during each trial, as in the paper.
        #[arg(long)]
        frozen: bool,
        /// Seed of the trials' random streams [default: the rule set's seed].
        #[arg(long)]
        seed: Option<u64>,
        /// Override a model parameter, NAME=VALUE, repeatable. Names: friction, body_mass,
        /// leg_scale, effort, velocity, kp, kd (see `gaitlab vet --help`).
        #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help())]
        set: Vec<String>,
        /// TOML file of physics parameters (any subset of the `[physics]` table of an
        /// experiment file: dt, ground_friction, motor_stiffness, ...) [default: built-in].
        #[arg(long, value_name = "FILE")]
        physics: Option<PathBuf>,
        /// Boat parameter file (e.g. from `gaitlab calibrate`) whose per-move predictions
        /// are checked against the physics trials (`boat_prediction` in vetting.json, not
        /// part of the verdict) [default: the boat the rule set learned on].
        #[arg(long = "boat-params", value_name = "FILE")]
        boat_params: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Answer as the 16 Dynamixel servos of a hardware map on a pseudo-terminal, their
    /// motion from a body model: prints the device path as the first line of stdout,
    /// then serves until interrupted (Ctrl-C or SIGTERM). For testing `deploy` without
    /// hardware; the fault flags exercise its safety paths.
    VirtualRobot {
        /// Hardware map (TOML) [default: the shipped models/oct1b.hardware.toml].
        #[arg(long, value_name = "FILE")]
        hardware: Option<PathBuf>,
        /// The body model behind the servos: `boat` (Table 1 angles exactly) or `physics`
        /// (the rapier model of the embedded URDF).
        #[arg(long, value_enum, default_value_t = BodyArg::Boat)]
        body: BodyArg,
        /// Probability that a reply is lost, 0..1.
        #[arg(long, default_value_t = 0.0, value_name = "P")]
        drop: f64,
        /// Probability that a reply is corrupted (one byte flipped), 0..1.
        #[arg(long, default_value_t = 0.0, value_name = "P")]
        corrupt: f64,
        /// Delay before every reply, milliseconds.
        #[arg(long, default_value_t = 0, value_name = "MS")]
        delay_ms: u64,
        /// Report a present current over its limit on this joint (URDF name, e.g. R1_alpha).
        #[arg(long, value_name = "JOINT")]
        over_current: Option<String>,
        /// Answer this many instruction packets, then go silent.
        #[arg(long, value_name = "N")]
        stop_after: Option<u64>,
        /// Seed of the fault injection.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Run a vetted rule set on the servos over a serial port (or on the virtual robot's
    /// pseudo-terminal): refuses a rule set without a passing vetting report, or one whose
    /// rule set, URDF or parameters changed since vetting. There is no pose sensor: the
    /// rule set runs --commands commands, learning frozen. Writes run.csv (per command the
    /// measured angles and currents), leg_angles.svg and deploy.json to --out.
    Deploy {
        /// Rule set (rules.json).
        #[arg(long, value_name = "FILE")]
        rules: PathBuf,
        /// Its vetting report (vetting.json from `vet` or `experiment`).
        #[arg(long, value_name = "FILE", required_unless_present = "force_unvetted")]
        report: Option<PathBuf>,
        /// Hardware map (TOML) [default: the shipped models/oct1b.hardware.toml].
        #[arg(long, value_name = "FILE")]
        hardware: Option<PathBuf>,
        /// Serial port [default: the hardware map's `port`].
        #[arg(long, value_name = "PATH")]
        port: Option<String>,
        /// Do not open a port: run against built-in virtual servos and print every packet
        /// that would be sent, as hex, one per line.
        #[arg(long)]
        dry_run: bool,
        /// Deploy without a passing, matching vetting report. Loud, and recorded in
        /// deploy.json.
        #[arg(long)]
        force_unvetted: bool,
        /// Commands to run.
        #[arg(long, default_value_t = 50, value_name = "N")]
        commands: usize,
        /// Output directory [default: `deploy/` beside the rule set].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Seed of the classifier system's choices [default: the rule set's seed].
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Run an experiment file: one learning run per seed on the boat model (the paper: 10
    /// seeds x 90 episodes), then each learned rule set vetted on the physics model (the
    /// transfer table; paper: 7 of 10 ran the real robot), an optional sweep of one model
    /// parameter and an optional family of perturbed robots. Prints the table; writes
    /// summary.csv, summary.md, every run's outputs in seed-<n>/ and its vetting in
    /// seed-<n>/vet/. With [[arm]] tables (experiments/reality-gap.toml) it does all of
    /// this once per boat model, in <arm>/, and writes comparison.md, .csv and .svg.
    Experiment {
        /// The experiment file, e.g. experiments/paper.toml.
        file: PathBuf,
        /// Output directory [default: results/<name>].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Override a model parameter of the physics model the rule sets are vetted on,
        /// NAME=VALUE, repeatable; replaces the same name in the file's [set] table.
        #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help())]
        set: Vec<String>,
        /// Boat parameter file (`[boat]` table, e.g. written by `gaitlab calibrate`);
        /// replaces the experiment's `[boat]` table (arms that name their own keep them).
        #[arg(long = "boat-params", value_name = "FILE")]
        boat_params: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Fit the boat model's p, c_v and c_θ (q held: the scale gauge) to the physics model
    /// by least squares, from a designed set of leg transitions (the paper's Examples 1-4
    /// and every regime of eq 18), each executed from a settled stance. Writes the
    /// parameter file (for `--boat-params`) with the residuals and every transition,
    /// calibration.csv and calibration.svg (predicted vs measured) beside it, and prints
    /// where the boat's linear form fits and where it fails.
    Calibrate {
        /// Robot description to measure [default: the embedded OCT1-b].
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// Override a model parameter of the physics robot, NAME=VALUE, repeatable.
        #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help())]
        set: Vec<String>,
        /// TOML file of physics parameters (any subset of the `[physics]` table of an
        /// experiment file) [default: built-in].
        #[arg(long, value_name = "FILE")]
        physics: Option<PathBuf>,
        /// Boat parameter file to start from: its q (the gauge), turn convention,
        /// min_margin, support and noise are kept [default: the paper's].
        #[arg(long = "boat-params", value_name = "FILE")]
        boat_params: Option<PathBuf>,
        /// Number of transitions to measure, the paper's Examples included (at least 8).
        #[arg(long, default_value_t = 240, value_name = "N")]
        transitions: usize,
        /// Seed of the transition design.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Smallest stability margin (m) of every stance and move support designed, so
        /// that no move falls.
        #[arg(long = "min-margin", default_value_t = 0.02, value_name = "METRES")]
        min_margin: f64,
        /// Bootstrap resamples of the transitions for 95 % intervals of p, c_v and c_θ
        /// (0: none).
        #[arg(long, default_value_t = 200, value_name = "N")]
        bootstrap: usize,
        /// The parameter file to write [default: results/calibration/boat-params.toml];
        /// calibration.csv and calibration.svg go beside it.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

/// `--turn` of `boat`: which way a positive moment turns the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum TurnArg {
    /// Eq (20) as printed, M = F^l − F^r, positive M turns left (reproduces Examples 2–4
    /// literally, although left legs pushing forward physically turn the body right).
    Paper,
    /// M = F^r − F^l: the side that pushes harder turns the body toward the other side.
    /// The default: the rapier model of OCT1-b turns this way (docs/physics.md).
    Physical,
}

/// `--body` of `virtual-robot`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BodyArg {
    Boat,
    Physics,
}

/// `--placement` of `stability --physics`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum PlacementArg {
    Static,
    FromStanding,
}

/// Print a line to stdout; a closed pipe (`gaitlab stability | head -1`) is not an error.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

fn load_robot(path: &Option<PathBuf>) -> Result<RobotSpec> {
    Ok(gaitlab_core::oct1b::robot_or_embedded(path.as_deref())?.0)
}

/// Parse a command file: (line number, command) for each non-blank, non-comment line.
fn read_commands(path: &Path) -> Result<Vec<(usize, Command)>> {
    let text = files::read_to_string(path)?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let c: Command = t
            .parse()
            .with_context(|| format!("{}:{}: bad command", path.display(), i + 1))?;
        out.push((i + 1, c));
    }
    if out.is_empty() {
        bail!(
            "{}: no commands (the first line is the starting configuration)",
            path.display()
        );
    }
    Ok(out)
}

fn boat(commands: &Path, turn: TurnConvention, urdf: &Option<PathBuf>) -> Result<()> {
    let cmds = read_commands(commands)?;
    let params = BoatParams {
        turn,
        ..BoatParams::default()
    };
    let mut body = BoatModel::new(load_robot(urdf)?, params);
    let start = cmds[0].1;
    let first = body.reset(&start, Pose::default())?;
    let mut out = String::from("step,command,F,M,dv,dtheta,x,y,theta,stable\n");
    out.push_str(&format!("0,{start},0,0,0,0,0,0,0,{}\n", first.stable as u8));
    for (step, (_, c)) in cmds.iter().enumerate().skip(1) {
        let s = body.step(c);
        out.push_str(&format!(
            "{step},{c},{},{},{},{},{},{},{},{}\n",
            s.motion.f,
            s.motion.m,
            s.motion.dv_cm,
            s.motion.dtheta_deg,
            s.pose.x,
            s.pose.y,
            s.pose.theta,
            s.stable as u8
        ));
    }
    say!("{}", out.trim_end());
    Ok(())
}

fn stability_cmd(urdf: &Option<PathBuf>, min_margin: f64) -> Result<()> {
    if !min_margin.is_finite() {
        bail!("--min-margin must be a finite number, got {min_margin}");
    }
    let robot = load_robot(urdf)?;
    let c = stability::census(&robot, min_margin);
    let pct = |n: usize, of: usize| 100.0 * n as f64 / of as f64;
    say!(
        "unstable commands: {} of 65536 ({:.1} %)",
        c.unstable_commands,
        pct(c.unstable_commands, 65536)
    );
    say!(
        "lift patterns (of 256): {} always unstable, {} depend on the beta choices, {} always stable",
        c.unstable_patterns, c.mixed_patterns, c.stable_patterns
    );
    say!(
        "paper (section 3): roughly half, 125 x 2^8 = 32000 ({:.1} %)",
        pct(32000, 65536)
    );
    Ok(())
}

struct CrossCheckArgs<'a> {
    urdf: &'a Option<PathBuf>,
    min_margin: f64,
    samples: usize,
    seed: u64,
    placement: PlacementArg,
    set: &'a [String],
    out: &'a Option<PathBuf>,
    physics_params: &'a Option<PathBuf>,
    quiet: bool,
}

fn physics_stability_cmd(a: &CrossCheckArgs) -> Result<()> {
    if !a.min_margin.is_finite() {
        bail!("--min-margin must be a finite number, got {}", a.min_margin);
    }
    if a.samples == 0 || a.samples > 65536 {
        bail!("--samples must be between 1 and 65536, got {}", a.samples);
    }
    let overrides = Overrides::parse(a.set)?;
    let (xml, label) = gaitlab_core::oct1b::urdf_text_or_embedded(a.urdf.as_deref())?;
    let physics = load_physics(a.physics_params)?;
    // Both judges see the same (overridden) robot.
    let (robot, _) = PhysicsModel::with_overrides(&xml, &label, &overrides, physics.clone())?;
    let make =
        || PhysicsModel::with_overrides(&xml, &label, &overrides, physics.clone()).map(|m| m.1);
    let commands = crosscheck::sample_commands(a.samples, a.seed);
    let options = crosscheck::CrossCheckOptions {
        min_margin: a.min_margin,
        placement: match a.placement {
            PlacementArg::Static => crosscheck::Placement::Static,
            PlacementArg::FromStanding => crosscheck::Placement::FromStanding,
        },
        chunks: None,
    };
    let pb = progress(commands.len() as u64, a.quiet, "commands");
    pb.set_message("boat vs physics");
    let ticker = Ticker::new(&pb);
    let started = std::time::Instant::now();
    let (mut check, rows) =
        crosscheck::cross_check_with(&robot, &make, &commands, &options, &|| ticker.tick())?;
    pb.finish_and_clear();
    check.seed = Some(a.seed);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("stability"));
    #[derive(serde::Serialize)]
    struct Report<'a> {
        urdf: &'a str,
        overrides: &'a Overrides,
        physics: &'a PhysicsParams,
        #[serde(flatten)]
        check: &'a crosscheck::CrossCheck,
    }
    let report = Report {
        urdf: &label,
        overrides: &overrides,
        physics: &physics.clone(),
        check: &check,
    };
    let mut json = serde_json::to_string_pretty(&report)?;
    json.push('\n');
    files::write_atomic(&dir.join("crosscheck.json"), json.as_bytes())?;
    outputs::write_csv(&dir.join("crosscheck.csv"), &rows)?;
    // A robot lying on its lifted legs has a support polygon of other feet and a
    // margin that says nothing about the commanded stance: compare upright robots only.
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| !r.physics_fell)
        .filter_map(|r| Some((r.boat_margin? * 1000.0, r.physics_margin? * 1000.0)))
        .collect();
    files::write_plot(
        &dir.join("margins.svg"),
        plot::margin_scatter(
            &format!(
                "Stability margin, boat vs physics: {} upright commands (seed {})",
                points.len(),
                a.seed
            ),
            &points,
        ),
    )?;
    say!("{}", check.markdown().trim_end());
    say!(
        "\nOutputs in {} ({:.2} s)",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

struct CalibrateArgs<'a> {
    urdf: &'a Option<PathBuf>,
    set: &'a [String],
    physics: &'a Option<PathBuf>,
    boat_params: &'a Option<PathBuf>,
    settings: calibration::DesignSettings,
    out: &'a Option<PathBuf>,
    quiet: bool,
}

fn calibrate_cmd(a: &CalibrateArgs) -> Result<()> {
    a.settings.validate().map_err(|e| {
        anyhow::anyhow!(
            "--{}",
            e.trim_start_matches("calibration.").replace('_', "-")
        )
    })?;
    let overrides = Overrides::parse(a.set)?;
    let physics = load_physics(a.physics)?;
    let base = match a.boat_params {
        Some(p) => boat_params::load_params(p)?,
        None => BoatParams::default(),
    };
    let (xml, label) = gaitlab_core::oct1b::urdf_text_or_embedded(a.urdf.as_deref())?;
    let target = PhysicsTarget {
        urdf_xml: &xml,
        urdf_label: &label,
        overrides: &overrides,
        physics: &physics,
    };
    let out = a.out.clone().unwrap_or_else(|| {
        Path::new("results")
            .join("calibration")
            .join("boat-params.toml")
    });
    let pb = progress(a.settings.transitions as u64, a.quiet, "transitions");
    pb.set_message("calibrating the boat on physics");
    let started = std::time::Instant::now();
    let (c, record) = calibration::run(&target, &base, &a.settings, &|| pb.inc(1))?;
    pb.finish_and_clear();
    calibration::write(&out, &c, record)?;
    say!("{}", c.markdown().trim_end());
    say!(
        "\nWrote {} (use it with --boat-params), calibration.csv and calibration.svg beside it ({:.2} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn progress(total: u64, quiet: bool, unit: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{elapsed}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb
}

/// Counts events from many threads and moves a progress bar now and then: a bar update
/// takes a lock and may redraw, and one per physics command from every worker serialized
/// the workers (a vetting ran at 97 % CPU on two cores instead of 190 %).
struct Ticker<'a> {
    pb: &'a ProgressBar,
    count: std::sync::atomic::AtomicU64,
}

impl<'a> Ticker<'a> {
    fn new(pb: &'a ProgressBar) -> Self {
        Ticker {
            pb,
            count: std::sync::atomic::AtomicU64::new(0),
        }
    }

    fn reset(&self) {
        self.count.store(0, std::sync::atomic::Ordering::Relaxed);
    }

    fn tick(&self) {
        let n = self
            .count
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1;
        if n % 50 == 0 {
            self.pb.set_position(n);
        }
    }
}

fn learn_cmd(
    seed: u64,
    episodes: Option<usize>,
    out: &Path,
    experiment: &Option<PathBuf>,
    boat_params: &Option<PathBuf>,
) -> Result<()> {
    let mut exp = match experiment {
        Some(p) => ExperimentFile::load(p)?,
        None => ExperimentFile::default(),
    };
    if let Some(b) = boat_params {
        exp.boat = boat_params::load_params(b)?;
    }
    let episodes = episodes.unwrap_or(exp.episodes);
    if episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let (robot, label) = exp.robot()?;
    let pb = progress(episodes as u64, false, "episodes");
    pb.set_message(format!("seed {seed}"));
    let run = learn(&robot, &exp.learning_params(), seed, episodes, &mut |_| {
        pb.inc(1)
    });
    pb.finish_and_clear();
    let (s, _) = outputs::write_run(out, &run, &label, &exp.trajectory_episodes)?;
    say!(
        "seed {seed}: goal reached in {} of {episodes} episodes ({} of the last {}); steps stabilized at episode {}; {} rules. Outputs in {}",
        s.goals,
        s.late_goals,
        s.late_window,
        s.stabilized_episode.map_or("-".into(), |e| e.to_string()),
        s.final_rules,
        out.display()
    );
    Ok(())
}

/// A rule set file: its exact bytes (vetting and deployment hash them) and its contents.
fn read_rule_set(rules: &Path) -> Result<(Vec<u8>, RuleSetFile)> {
    let bytes =
        std::fs::read(rules).with_context(|| format!("{}: cannot read", rules.display()))?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|_| anyhow::anyhow!("{}: not UTF-8 text", rules.display()))?;
    let file = RuleSetFile::from_json(&text, rules)?;
    Ok((bytes, file))
}

/// The text and label of the URDF a rule set was learned with.
fn recorded_urdf(file: &RuleSetFile, rules: &Path) -> Result<(String, String)> {
    gaitlab_core::oct1b::urdf_text_or_embedded(file.urdf_path())
        .with_context(|| format!("{}: field `urdf`", rules.display()))
}

fn trial_cmd(rules: &Path, frozen: bool, seed: Option<u64>, out: &Option<PathBuf>) -> Result<()> {
    let file = RuleSetFile::load(rules)?;
    let (robot, _) = gaitlab_core::oct1b::robot_or_embedded(file.urdf_path())
        .with_context(|| format!("{}: field `urdf`", rules.display()))?;
    let mode = if frozen { Mode::Frozen } else { Mode::Learning };
    let seed = seed.unwrap_or(file.seed);
    let t = trial::run_boat_trial(&file, &robot, mode, seed);
    say!(
        "{}: {} in {} steps ({} falls, {} steps back), {} rules at the end, seed {seed}",
        rules.display(),
        if t.record.reached_goal {
            "reached the goal"
        } else {
            "did not reach the goal"
        },
        t.record.steps,
        t.record.falls,
        t.record.punishments - t.record.falls,
        t.record.rules
    );
    if let Some(dir) = out {
        trial::write_trial(dir, &t, &file.params.task)?;
        say!("Outputs in {}", dir.display());
    }
    Ok(())
}

fn experiment_cmd(
    file: &Path,
    out: &Option<PathBuf>,
    set: &[String],
    boat: &Option<PathBuf>,
    quiet: bool,
) -> Result<()> {
    let mut exp = ExperimentFile::load(file)?;
    exp.set = exp.set.merged(&Overrides::parse(set)?);
    if let Some(b) = boat {
        exp.boat = boat_params::load_params(b)?;
    }
    let out = out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&exp.name));
    let pb = progress((exp.seeds.len() * exp.episodes) as u64, quiet, "episodes");
    pb.set_message(format!("{}: learning, {} seeds", exp.name, exp.seeds.len()));
    let started = std::time::Instant::now();
    // The phase of a comparison, so that the vetting message names its arm.
    let phase = std::sync::Mutex::new(exp.name.clone());
    let vet_start = |budget: u64| {
        // Trials end at the goal, so the bar is an upper bound of the work left.
        pb.set_position(0);
        pb.set_length(budget);
        let what = phase.lock().map(|p| p.clone()).unwrap_or_default();
        pb.set_message(format!("{what}: vetting on physics"));
        pb.set_style(
            ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} commands at most ({elapsed})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    };
    let ticker = Ticker::new(&pb);
    let on_arm = |arm: &str, units: u64| {
        // Each phase of a comparison (the calibration, then every arm's learning and
        // vetting) starts the bar over.
        ticker.reset();
        let what = format!("{}: {arm}", exp.name);
        if let Ok(mut p) = phase.lock() {
            p.clone_from(&what);
        }
        pb.set_position(0);
        pb.set_length(units.max(1));
        pb.set_message(what);
        pb.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed})")
                .expect("valid template")
                .progress_chars("=> "),
        );
    };
    let progress = experiment::Progress {
        on_arm: &on_arm,
        on_episode: &|| pb.inc(1),
        on_vet_start: &vet_start,
        on_command: &|| ticker.tick(),
    };
    let text = if exp.arms.is_empty() {
        experiment::run(&exp, &out, &progress)?.markdown()
    } else {
        comparison::run(&exp, &out, &progress)?.markdown()
    };
    pb.finish_and_clear();
    say!("{}", text.trim_end());
    say!(
        "\nOutputs in {} ({:.2} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The long help of `--set`: every known name with its meaning.
fn set_help() -> String {
    let mut s = String::from(
        "Override a model parameter without editing the URDF, NAME=VALUE; repeatable. The \
         values used are recorded in every report. Names:",
    );
    for (name, meaning) in overrides::KNOWN {
        s.push_str(&format!("\n  {name:<10} {meaning}"));
    }
    s
}

fn load_physics(path: &Option<PathBuf>) -> Result<PhysicsParams> {
    let Some(p) = path else {
        return Ok(PhysicsParams::default());
    };
    let text = files::read_to_string(p)?;
    let params: PhysicsParams = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: {}", p.display(), e.to_string().trim_end()))?;
    params
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    Ok(params)
}

#[allow(clippy::too_many_arguments)]
fn vet_cmd(
    rules: &Path,
    urdf_arg: &Option<PathBuf>,
    trials: usize,
    out: &Option<PathBuf>,
    frozen: bool,
    seed: Option<u64>,
    set: &[String],
    physics: &Option<PathBuf>,
    boat_params: &Option<PathBuf>,
    quiet: bool,
) -> Result<bool> {
    if trials == 0 {
        bail!("--trials must be at least 1");
    }
    let overrides = Overrides::parse(set)?;
    let physics = load_physics(physics)?;
    let (bytes, file) = read_rule_set(rules)?;
    let (xml, label) = match urdf_arg {
        Some(p) => gaitlab_core::oct1b::urdf_text_or_embedded(Some(p))?,
        None => recorded_urdf(&file, rules)?,
    };
    let target = PhysicsTarget {
        urdf_xml: &xml,
        urdf_label: &label,
        overrides: &overrides,
        physics: &physics,
    };
    let settings = VetSettings {
        enabled: true,
        trials,
        mode: if frozen { Mode::Frozen } else { Mode::Learning },
        seed,
    };
    let total = (trials * file.params.task.max_steps) as u64;
    let pb = progress(total, quiet, "commands");
    pb.set_message(format!("vetting {}", rules.display()));
    let started = std::time::Instant::now();
    let ticker = Ticker::new(&pb);
    let (boat, boat_source) = match boat_params {
        Some(p) => (boat_params::load_params(p)?, p.display().to_string()),
        None => (file.params.boat.clone(), "rule set".to_string()),
    };
    let v = vetting::vet_with_boat(
        &file,
        &bytes,
        &rules.display().to_string(),
        &target,
        &settings,
        (&boat, &boat_source),
        &|| ticker.tick(),
    )?;
    pb.finish_and_clear();
    let dir = out
        .clone()
        .unwrap_or_else(|| rules.parent().unwrap_or(Path::new(".")).join("vet"));
    vetting::write_vetting(&dir, &v, &file.params.task)?;
    say!("{}: {}", rules.display(), v.report.headline());
    if !v.report.verdict.passed {
        say!("  {}", v.report.verdict.reason);
    }
    say!(
        "Report in {} ({:.2} s)",
        dir.join("vetting.json").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(v.report.verdict.passed)
}

fn load_hardware(path: &Option<PathBuf>, robot: &RobotSpec) -> Result<(HardwareMap, String)> {
    Ok(match path {
        Some(p) => (HardwareMap::load(p, robot)?, p.display().to_string()),
        None => (
            HardwareMap::from_toml(
                hardware::OCT1B_HARDWARE,
                Path::new(hardware::EMBEDDED_HARDWARE_LABEL),
                robot,
            )?,
            hardware::EMBEDDED_HARDWARE_LABEL.to_string(),
        ),
    })
}

/// A flag set by Ctrl-C or SIGTERM.
fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;
    Ok(stop)
}

struct VirtualRobotArgs<'a> {
    hardware: &'a Option<PathBuf>,
    body: BodyArg,
    faults: Faults,
    over_current: &'a Option<String>,
    seed: u64,
}

fn virtual_robot_cmd(a: VirtualRobotArgs) -> Result<()> {
    let robot = RobotSpec::oct1b();
    let (map, _) = load_hardware(a.hardware, &robot)?;
    let mut faults = a.faults;
    faults.validate().map_err(anyhow::Error::msg)?;
    if let Some(name) = a.over_current {
        let names = robot.joint_names();
        faults.over_current = Some(names.iter().position(|n| n == name).with_context(|| {
            format!(
                "--over-current {name}: no such joint; joints: {}",
                names.join(", ")
            )
        })?);
    }
    let stop = stop_flag()?;
    let mut pty = Pty::open()?;
    say!("{}", pty.path);
    let (stats, torque) = match a.body {
        BodyArg::Boat => {
            let body = BoatModel::new(robot.clone(), BoatParams::default());
            let mut servos = VirtualServos::new(&map, &robot, body, a.seed)
                .unwrap_or_else(|never| match never {});
            let stats = virtual_robot::serve(&mut pty.master, &mut servos, &faults, a.seed, &stop)?;
            (stats, servos.any_torque_on())
        }
        BodyArg::Physics => {
            let body = PhysicsModel::new(
                &robot,
                gaitlab_core::oct1b::OCT1B_URDF,
                EMBEDDED_URDF_LABEL,
                PhysicsParams::default(),
            )?;
            let mut servos = VirtualServos::new(&map, &robot, body, a.seed)?;
            let stats = virtual_robot::serve(&mut pty.master, &mut servos, &faults, a.seed, &stop)?;
            (stats, servos.any_torque_on())
        }
    };
    eprintln!(
        "virtual robot stopped: {} instructions, {} replies ({} dropped, {} corrupted), {} undecodable; torque {}",
        stats.instructions,
        stats.replies,
        stats.dropped,
        stats.corrupted,
        stats.undecodable,
        if torque { "ON" } else { "off" }
    );
    Ok(())
}

struct DeployArgs<'a> {
    rules: &'a Path,
    report: &'a Option<PathBuf>,
    hardware: &'a Option<PathBuf>,
    port: &'a Option<String>,
    dry_run: bool,
    force_unvetted: bool,
    commands: usize,
    out: &'a Option<PathBuf>,
    seed: Option<u64>,
}

fn deploy_cmd(a: DeployArgs) -> Result<()> {
    use gaitlab_lab::deploy;
    use rand::SeedableRng;
    if a.commands == 0 {
        bail!("--commands must be at least 1");
    }
    let (bytes, file) = read_rule_set(a.rules)?;
    let (xml, label) = recorded_urdf(&file, a.rules)?;
    let robot = urdf::robot_from_str(&xml, &label)?;
    let rules_label = a.rules.display().to_string();
    match (a.report, a.force_unvetted) {
        (Some(report_path), false) => {
            let report_text = files::read_to_string(report_path)?;
            let report =
                VetReport::from_json(&report_text, report_path).map_err(anyhow::Error::msg)?;
            deploy::check(
                &rules_label,
                &bytes,
                &report_path.display().to_string(),
                &report,
                &label,
                &xml,
            )?;
        }
        (_, true) => {
            eprintln!(
                "WARNING: --force-unvetted: deploying {} WITHOUT a passing vetting report. The robot may fall or fight its own legs. This is recorded in deploy.json.",
                a.rules.display()
            );
        }
        (None, false) => bail!("--report is required (or --force-unvetted)"),
    }
    let (map, _) = load_hardware(a.hardware, &robot)?;
    let port = a.port.clone().unwrap_or_else(|| map.port.clone());
    let stop = stop_flag()?;
    let seed = a.seed.unwrap_or(file.seed);
    let mut system = file.system().map_err(anyhow::Error::msg)?;
    let task = deploy::frozen_task(&file, a.commands);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| a.rules.parent().unwrap_or(Path::new(".")).join("deploy"));
    // Run, then drop the robot (torque off) before anything is written.
    let (cycles, retries, stopped) = if a.dry_run {
        let body = BoatModel::new(robot.clone(), BoatParams::default());
        let servos =
            VirtualServos::new(&map, &robot, body, seed).unwrap_or_else(|never| match never {});
        let link = gaitlab_servo::link::DryRunLink {
            inner: LoopbackLink::new(Arc::new(std::sync::Mutex::new(servos))),
            out: Box::new(std::io::stdout()),
        };
        run_robot(
            SerialRobot::new(&map, &robot, link),
            &stop,
            &mut system,
            &task,
            &mut rng,
        )
    } else {
        let link = SerialLink::open(&port, map.baud_rate)
            .with_context(|| format!("cannot open the serial port {port}"))?;
        run_robot(
            SerialRobot::new(&map, &robot, link),
            &stop,
            &mut system,
            &task,
            &mut rng,
        )
    };
    let record = deploy::DeployRecord {
        rules: rules_label,
        rules_sha256: gaitlab_lab::provenance::sha256_hex(&bytes),
        report: a.report.as_ref().map(|p| p.display().to_string()),
        forced_unvetted: a.force_unvetted,
        port: if a.dry_run {
            "dry run".into()
        } else {
            port.clone()
        },
        commands: a.commands,
        cycles: cycles.len(),
        retries,
        stopped: stopped.clone().unwrap_or_default(),
        seed,
    };
    outputs::write_csv(&dir.join("run.csv"), &deploy::log_rows(&cycles))?;
    let angles: Vec<[f64; 16]> = cycles.iter().map(|c| c.angles_deg).collect();
    files::write_plot(
        &dir.join("leg_angles.svg"),
        plot::leg_angles(
            &format!(
                "Measured leg angles on the robot ({} commands, seed {seed})",
                cycles.len()
            ),
            &angles,
        ),
    )?;
    let mut json = serde_json::to_string_pretty(&record)?;
    json.push('\n');
    files::write_atomic(&dir.join("deploy.json"), json.as_bytes())?;
    match stopped {
        Some(why) => bail!(
            "the robot stopped after {} commands: {why}. Log in {}",
            cycles.len(),
            dir.display()
        ),
        None => {
            if !a.dry_run {
                say!(
                    "{}: {} commands on {port}, torque off. Log in {}",
                    a.rules.display(),
                    cycles.len(),
                    dir.display()
                );
            }
            Ok(())
        }
    }
}

/// Run the episode on the robot; returns its cycles, the retries and why it stopped
/// early. The robot is dropped (torque off) before this returns.
fn run_robot<L: gaitlab_servo::link::Link>(
    robot: SerialRobot<L>,
    stop: &Arc<AtomicBool>,
    system: &mut gaitlab_lcs::classifier::ClassifierSystem,
    task: &gaitlab_core::task::TaskParams,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> (Vec<gaitlab_servo::serial_robot::Cycle>, u32, Option<String>) {
    let mut body = gaitlab_lab::deploy::Interruptible {
        body: robot,
        stop: stop.clone(),
    };
    let r = gaitlab_lcs::episode::run_episode(
        1,
        system,
        &mut body,
        task,
        Mode::Frozen,
        rng,
        &mut |_| {},
    );
    let cycles = body.body.cycles().to_vec();
    let retries = body.body.retries_used();
    drop(body);
    (cycles, retries, r.err().map(|e| e.to_string()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match &cli.command {
        Cmd::Boat {
            commands,
            turn,
            urdf,
        } => boat(
            commands,
            match turn {
                TurnArg::Physical => TurnConvention::Physical,
                TurnArg::Paper => TurnConvention::Paper,
            },
            urdf,
        ),
        Cmd::Stability {
            urdf,
            min_margin,
            physics,
            samples,
            seed,
            placement,
            set,
            out,
            physics_params,
            quiet,
        } => {
            if *physics {
                physics_stability_cmd(&CrossCheckArgs {
                    urdf,
                    min_margin: *min_margin,
                    samples: *samples,
                    seed: *seed,
                    placement: *placement,
                    set,
                    out,
                    physics_params,
                    quiet: *quiet,
                })
            } else {
                stability_cmd(urdf, *min_margin)
            }
        }
        Cmd::Learn {
            seed,
            episodes,
            out,
            experiment,
            boat_params,
        } => learn_cmd(*seed, *episodes, out, experiment, boat_params),
        Cmd::Trial {
            rules,
            frozen,
            seed,
            out,
        } => trial_cmd(rules, *frozen, *seed, out),
        Cmd::Experiment {
            file,
            out,
            set,
            boat_params,
            quiet,
        } => experiment_cmd(file, out, set, boat_params, *quiet),
        Cmd::Calibrate {
            urdf,
            set,
            physics,
            boat_params,
            transitions,
            seed,
            min_margin,
            bootstrap,
            out,
            quiet,
        } => calibrate_cmd(&CalibrateArgs {
            urdf,
            set,
            physics,
            boat_params,
            settings: calibration::DesignSettings {
                transitions: *transitions,
                seed: *seed,
                min_margin: *min_margin,
                bootstrap: *bootstrap,
            },
            out,
            quiet: *quiet,
        }),
        Cmd::VirtualRobot {
            hardware,
            body,
            drop,
            corrupt,
            delay_ms,
            over_current,
            stop_after,
            seed,
        } => virtual_robot_cmd(VirtualRobotArgs {
            hardware,
            body: *body,
            faults: Faults {
                drop: *drop,
                corrupt: *corrupt,
                delay: std::time::Duration::from_millis(*delay_ms),
                over_current: None,
                stop_after: *stop_after,
            },
            over_current,
            seed: *seed,
        }),
        Cmd::Deploy {
            rules,
            report,
            hardware,
            port,
            dry_run,
            force_unvetted,
            commands,
            out,
            seed,
        } => deploy_cmd(DeployArgs {
            rules,
            report,
            hardware,
            port,
            dry_run: *dry_run,
            force_unvetted: *force_unvetted,
            commands: *commands,
            out,
            seed: *seed,
        }),
        Cmd::Vet {
            rules,
            urdf,
            trials,
            out,
            frozen,
            seed,
            set,
            physics,
            boat_params,
            quiet,
        } => match vet_cmd(
            rules,
            urdf,
            *trials,
            out,
            *frozen,
            *seed,
            set,
            physics,
            boat_params,
            *quiet,
        ) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(2),
            Err(e) => Err(e),
        },
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
