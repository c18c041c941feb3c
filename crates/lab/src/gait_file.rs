//! A hand-written gait: a file of commands, one per line, run on the boat model
//! (`gaitlab boat`). The result is CSV text, one row per step, for the caller to print.

use std::path::{Path, PathBuf};

use crate::files::{self, FileError};
use gaitlab_boat::{BoatModel, BoatParams, TurnConvention};
use gaitlab_core::action::{Command, CommandParseError};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::limits;
use gaitlab_core::urdf::UrdfError;

/// The header of [`run_on_boat`]'s CSV.
pub(crate) const HEADER: &str = "step,command,F,M,dv,dtheta,x,y,theta,stable";

/// Why a gait file could not be run.
#[derive(Debug, thiserror::Error)]
pub enum GaitFileError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{}:{line}: bad command", .path.display())]
    BadCommand {
        path: PathBuf,
        line: usize,
        source: CommandParseError,
    },
    #[error("{}: more than {} commands (docs/limits.md)", .path.display(), limits::MAX_COMMANDS)]
    TooMany { path: PathBuf },
    #[error("{}: no commands (the first line is the starting configuration)", .path.display())]
    Empty { path: PathBuf },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
}

/// Parse a command file (at most `limits::MAX_FILE_BYTES` and `limits::MAX_COMMANDS`):
/// (line number, command) for each non-blank, non-comment line.
/// A file without any command is an error: its first command is the starting
/// configuration.
pub(crate) fn read_commands(path: &Path) -> Result<Vec<(usize, Command)>, GaitFileError> {
    let text = files::read_to_string(path)?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if out.len() == limits::MAX_COMMANDS {
            return Err(GaitFileError::TooMany {
                path: path.to_path_buf(),
            });
        }
        let c: Command = t.parse().map_err(|source| GaitFileError::BadCommand {
            path: path.to_path_buf(),
            line: i + 1,
            source,
        })?;
        out.push((i + 1, c));
    }
    if out.is_empty() {
        return Err(GaitFileError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(out)
}

/// Run the commands of the file at `commands` on the boat model (default parameters but
/// `turn`) of the robot at `urdf` (the embedded OCT1-b when `None`): the CSV text, header
/// [`HEADER`], with step 0 the starting configuration at the origin, heading 0. F and M
/// are in the paper's force units, dv in cm and dtheta in degrees (eqs 21-22), x and y
/// in metres, theta in radians, stable 0/1. Every line ends in a newline.
pub fn run_on_boat(
    commands: &Path,
    turn: TurnConvention,
    urdf: Option<&Path>,
) -> Result<String, GaitFileError> {
    let cmds = read_commands(commands)?;
    let params = BoatParams {
        turn,
        ..BoatParams::default()
    };
    let robot = gaitlab_core::oct1b::robot_or_embedded(urdf)?.0;
    let mut body = BoatModel::new(robot, params);
    let start = cmds[0].1;
    let first = body
        .reset(&start, Pose::default())
        .unwrap_or_else(|never| match never {});
    let mut out = format!("{HEADER}\n");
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
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_blank_lines_are_skipped_and_errors_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gait.txt");
        std::fs::write(&p, "# start\n11111111\n\n31111111\n").unwrap();
        let c = read_commands(&p).unwrap();
        assert_eq!(c.iter().map(|(l, _)| *l).collect::<Vec<_>>(), vec![2, 4]);
        std::fs::write(&p, "11111111\nzz\n").unwrap();
        let e = read_commands(&p).unwrap_err();
        assert_eq!(e.to_string(), format!("{}:2: bad command", p.display()));
        std::fs::write(&p, "# nothing\n").unwrap();
        assert!(matches!(
            read_commands(&p).unwrap_err(),
            GaitFileError::Empty { .. }
        ));
    }

    #[test]
    fn the_csv_has_a_row_per_command_and_starts_at_the_origin() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gait.txt");
        std::fs::write(&p, "11111111\n31111111\n11111111\n").unwrap();
        let csv = run_on_boat(&p, TurnConvention::Physical, None).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], HEADER);
        assert_eq!(lines[1], "0,11111111,0,0,0,0,0,0,0,1");
        assert_eq!(lines.len(), 4);
        assert!(csv.ends_with('\n'));
    }
}
