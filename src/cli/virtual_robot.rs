//! `gaitlab virtual-robot`: the servos of a hardware map answering on a pseudo-terminal,
//! moved by a body model (on a thread of its own, so that replies never wait for the
//! simulation), until SIGINT or SIGTERM; for testing `deploy` without hardware.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;

use super::common::{stop_flag, BodyArg, HardwareArgs};
use gaitlab_boat::{BoatModel, BoatParams};
use gaitlab_core::body::Body;
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::robot::RobotSpec;
use gaitlab_physics::{PhysicsModel, PhysicsParams};
use gaitlab_servo::virtual_robot::{self, Faults, Pty, ServeStats};
use gaitlab_servo::virtual_servos::VirtualServos;

/// Serve 16 simulated Dynamixel servos on a pseudo-terminal, to test deploy without hardware.
///
/// Answer as the 16 Dynamixel servos of a hardware map on a pseudo-terminal, their
/// motion from a body model: prints the device path as the first line of stdout,
/// then serves until interrupted (SIGINT or SIGTERM). The body simulates each move on
/// its own thread; reads are answered from the last state meanwhile, as moving servos
/// report where they are. For testing `deploy` without
/// hardware; the fault flags exercise its safety paths.
#[derive(Args, Debug)]
pub struct VirtualRobotArgs {
    #[command(flatten)]
    pub hardware: HardwareArgs,
    /// The body model behind the servos: `boat` (Table 1 angles exactly) or `physics`
    /// (the rapier model of the embedded URDF).
    #[arg(long, value_enum, default_value_t = BodyArg::Boat)]
    pub body: BodyArg,
    /// Probability that a reply is lost, 0..1.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    pub drop: f64,
    /// Probability that a reply is corrupted (one byte flipped), 0..1.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    pub corrupt: f64,
    /// Delay before every reply, milliseconds.
    #[arg(long, default_value_t = 0, value_name = "MS")]
    pub delay_ms: u64,
    /// Report a present current over its limit on this joint (URDF name, e.g. R1_alpha).
    #[arg(long, value_name = "JOINT")]
    pub over_current: Option<String>,
    /// Answer this many instruction packets, then go silent.
    #[arg(long, value_name = "N")]
    pub stop_after: Option<u64>,
    /// Seed of the fault injection.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// When stopped, write the Table 1 commands the body executed to this file, one per
    /// line in order (each goal-position write maps to its nearest command; one line per
    /// move of the body, so a phased deployment shows one line per phase).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
}

pub fn run(a: VirtualRobotArgs) -> Result<()> {
    let robot = RobotSpec::oct1b();
    let (map, _) = gaitlab_deploy::load_hardware(a.hardware.hardware.as_deref(), &robot)?;
    let mut faults = Faults {
        drop: a.drop,
        corrupt: a.corrupt,
        delay: Duration::from_millis(a.delay_ms),
        over_current: None,
        stop_after: a.stop_after,
    };
    faults.validate().map_err(anyhow::Error::msg)?;
    if let Some(name) = &a.over_current {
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
            let servos = VirtualServos::new(&map, &robot, body, a.seed)
                .unwrap_or_else(|never| match never {});
            serve_and_log(&mut pty, servos, &faults, &a, &stop)?
        }
        BodyArg::Physics => {
            let body = PhysicsModel::new(
                &robot,
                OCT1B_URDF,
                EMBEDDED_URDF_LABEL,
                PhysicsParams::default(),
            )?;
            let servos = VirtualServos::new(&map, &robot, body, a.seed)?;
            serve_and_log(&mut pty, servos, &faults, &a, &stop)?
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

/// Serve until stopped, then write `--log` (also when serving failed: what the body did
/// up to the failure is what one wants to see then); the stats and whether torque is on.
fn serve_and_log<B: Body + Send>(
    pty: &mut Pty,
    mut servos: VirtualServos<B>,
    faults: &Faults,
    a: &VirtualRobotArgs,
    stop: &AtomicBool,
) -> Result<(ServeStats, bool)> {
    let served = virtual_robot::serve(&mut pty.master, &mut servos, faults, a.seed, stop);
    if let Some(path) = &a.log {
        write_log(path, servos.executed())?;
    }
    Ok((served?, servos.any_torque_on()))
}

fn write_log(path: &Path, executed: &[gaitlab_core::action::Command]) -> Result<()> {
    let text: String = executed.iter().map(|c| format!("{c}\n")).collect();
    gaitlab_lab::files::write_atomic(path, text.as_bytes()).context("--log")?;
    Ok(())
}
