//! `gaitlab export-mjcf`: the robot the physics model simulates, as MuJoCo MJCF, for
//! cross-model checks with a second engine; written by the lab, or printed.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::args::RobotArgs;
use gaitlab_lab::export_mjcf;

/// Write the robot as MuJoCo MJCF, to check the physics model in a second engine.
///
/// The MJCF holds a free-floating body on a ground plane with the physics model's
/// friction, the 16 servos as position actuators with the physics model's gains, the
/// URDF's effort caps, joint limits, masses and inertias, and the --set values applied.
/// The file's header comment records the URDF, the gaitlab version and the overrides,
/// and says how to drive the servos and why MuJoCo needs a finer time step than the
/// physics model's dt for them (docs/physics.md, "A second engine: MuJoCo"). The
/// project's own physics stays rapier.
#[derive(Args, Debug)]
pub struct ExportMjcfArgs {
    /// The robot: --physics's dt becomes the MJCF time step, its ground_friction,
    /// motor_stiffness and motor_damping the friction and servo gains.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The MJCF file to write (atomically) [default: print it to standard output].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(a: ExportMjcfArgs) -> Result<()> {
    let done = export_mjcf(&a.robot.load()?, a.out.as_deref())?;
    match &done.written {
        Some(path) => say!("{} as MJCF in {}", done.urdf_label, path.display()),
        None => {
            // A closed pipe (`gaitlab export-mjcf | head`) is not an error.
            let _ = std::io::stdout().lock().write_all(done.xml.as_bytes());
        }
    }
    Ok(())
}
