//! A hand-written command sequence walked open loop on the boat or on the physics model
//! (`gaitlab walk`): one row per step with the pose, stability and what the body measured.
//! The result is CSV text for the caller to print; nothing is written to a file.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::gait_file::{read_commands, GaitFileError};
use gaitlab_boat::{BoatModel, BoatParams, TurnConvention};
use gaitlab_core::action::{Command, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::urdf::UrdfError;
use gaitlab_physics::{PhysicsError, PhysicsInputs, PhysicsModel};

/// The header of [`to_csv`]'s text.
pub(crate) const HEADER: &str =
    "step,command,stable,fell,x,y,theta,roll,pitch,height,feet,margin,duration";

/// The body a walk runs on.
#[derive(Clone, Copy, Debug)]
pub enum WalkBody {
    /// The boat model with default parameters but the turning sign, as `gaitlab boat`
    /// runs it (no noise: the default boat has none), on the robot of the inputs' URDF.
    Boat { turn: TurnConvention },
    /// The physics model of the inputs, as `gaitlab vet` builds it.
    Physics,
}

/// Why a walk could not be run.
#[derive(Debug, thiserror::Error)]
pub enum WalkError {
    #[error(transparent)]
    Commands(#[from] GaitFileError),
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Physics(#[from] PhysicsError),
}

// The boat cannot fail; this lets one loop serve both bodies.
impl From<std::convert::Infallible> for WalkError {
    fn from(never: std::convert::Infallible) -> Self {
        match never {}
    }
}

/// One step of a walk. Fields a body has no notion of are `None`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WalkRow {
    /// 0 for the starting configuration, then one per command.
    pub step: usize,
    pub command: Command,
    /// The configuration the command reached is statically stable; `false` is the
    /// paper's fall (the body is then set back into its last stable stance).
    pub stable: bool,
    /// The robot physically tipped over (physics only: the boat cannot tip, it only
    /// judges the configuration, which `stable` already reports).
    pub fell: Option<bool>,
    /// Where the body stands at the end of the step (after a fall: the set-back stance).
    /// The physics model's heading is within ±π; the boat's adds up its turns.
    pub pose: Pose,
    /// Roll and pitch (rad) and height of the body origin (m) at the end of the step
    /// (physics only).
    pub roll_pitch_height: Option<(f64, f64, f64)>,
    /// Feet in contact at the end of the step, leg order.
    pub feet: [bool; N_LEGS],
    /// Static stability margin of the configuration the command reached, m (after a fall,
    /// of the configuration that failed), where the body computes one.
    pub margin: Option<f64>,
    /// Simulated time the step took, s (physics only; row 0: the settling of the start).
    pub duration: Option<f64>,
}

/// Walk the commands of the file at `commands` (its first command is the starting
/// configuration) open loop on `body`, built from `robot` (the boat takes only its
/// URDF). Every input is checked before the first step.
pub(crate) fn walk(
    commands: &Path,
    robot: &PhysicsInputs,
    body: WalkBody,
) -> Result<Vec<WalkRow>, WalkError> {
    let cmds: Vec<Command> = read_commands(commands)?
        .into_iter()
        .map(|(_, c)| c)
        .collect();
    match body {
        WalkBody::Boat { turn } => {
            let robot = gaitlab_core::urdf::robot_from_str(&robot.urdf_xml, &robot.urdf_label)?;
            let params = BoatParams {
                turn,
                ..BoatParams::default()
            };
            let mut boat = BoatModel::new(robot, params);
            run(&mut boat, &cmds, |_, _| Extra::default())
        }
        WalkBody::Physics => {
            let mut model = robot.spec().model()?;
            run(&mut model, &cmds, |m: &PhysicsModel, step| {
                // After a reset `last_outcome` is empty: row 0 reports the start itself.
                let (fell, duration) = if step == 0 {
                    (m.fallen(), m.sim_time())
                } else {
                    let o = m.last_outcome();
                    (o.fell, o.duration)
                };
                Extra {
                    fell: Some(fell),
                    roll_pitch_height: Some(m.roll_pitch_height()),
                    duration: Some(duration),
                }
            })
        }
    }
}

/// [`walk`], as CSV text (see [`to_csv`]).
pub fn walk_csv(
    commands: &Path,
    robot: &PhysicsInputs,
    body: WalkBody,
) -> Result<String, WalkError> {
    Ok(to_csv(&walk(commands, robot, body)?))
}

/// What a body tells beyond its [`Observation`].
#[derive(Default)]
struct Extra {
    fell: Option<bool>,
    roll_pitch_height: Option<(f64, f64, f64)>,
    duration: Option<f64>,
}

/// Reset `body` into the first command at the origin, then execute the others through
/// [`Body::execute`], the way an episode does (so the physics model applies its set-back
/// rule exactly as vetting sees it). `extra` reads what the body measured after each step.
fn run<B: Body>(
    body: &mut B,
    cmds: &[Command],
    extra: impl Fn(&B, usize) -> Extra,
) -> Result<Vec<WalkRow>, WalkError>
where
    WalkError: From<B::Error>,
{
    // Neither body draws from this stream (the boat's noise, off here, has its own and
    // the physics model is deterministic); `Body::execute` needs one all the same.
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut rows = Vec::with_capacity(cmds.len());
    for (step, c) in cmds.iter().enumerate() {
        let o = if step == 0 {
            body.reset(c, Pose::default())?
        } else {
            body.execute(c, &mut rng)?
        };
        rows.push(row(step, *c, &o, extra(body, step)));
    }
    Ok(rows)
}

fn row(step: usize, command: Command, o: &Observation, e: Extra) -> WalkRow {
    WalkRow {
        step,
        command,
        stable: o.stable,
        fell: e.fell,
        // Both bodies know their pose; a body that did not would walk from the origin.
        pose: o.pose.unwrap_or_default(),
        roll_pitch_height: e.roll_pitch_height,
        feet: o.contacts,
        margin: o.margin,
        duration: e.duration,
    }
}

/// The rows as CSV with header [`HEADER`]: stable and fell 0/1; x, y in m; theta in rad
/// (heading from +x, counter-clockwise); roll, pitch in rad; height in m; feet as eight
/// 0/1 digits in leg order L1..L4 R1..R4; margin in m; duration in s. A field the body
/// does not report is empty. Every line ends in a newline.
pub(crate) fn to_csv(rows: &[WalkRow]) -> String {
    fn opt(v: Option<f64>) -> String {
        v.map_or(String::new(), |x| x.to_string())
    }
    let mut out = format!("{HEADER}\n");
    for r in rows {
        let (roll, pitch, height) = match r.roll_pitch_height {
            Some((a, b, c)) => (Some(a), Some(b), Some(c)),
            None => (None, None, None),
        };
        let feet: String = r.feet.iter().map(|&f| if f { '1' } else { '0' }).collect();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.step,
            r.command,
            r.stable as u8,
            r.fell.map_or(String::new(), |f| (f as u8).to_string()),
            r.pose.x,
            r.pose.y,
            r.pose.theta,
            opt(roll),
            opt(pitch),
            opt(height),
            feet,
            opt(r.margin),
            opt(r.duration),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(dir: &Path, text: &str) -> std::path::PathBuf {
        let p = dir.join("gait.commands");
        std::fs::write(&p, text).unwrap();
        p
    }

    const BOAT: WalkBody = WalkBody::Boat {
        turn: TurnConvention::Physical,
    };

    fn oct1b() -> PhysicsInputs {
        crate::inputs::load_physics_inputs(&[], None, None, crate::inputs::embedded_urdf).unwrap()
    }

    #[test]
    fn example_1_on_the_boat_moves_8_cm_and_leaves_physics_fields_empty() {
        let dir = tempfile::tempdir().unwrap();
        let p = file(dir.path(), "11111111\n22222222\n");
        let rows = walk(&p, &oct1b(), BOAT).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].pose, Pose::default());
        assert!((rows[1].pose.x - 0.08).abs() < 1e-12, "{:?}", rows[1]);
        assert_eq!(rows[1].feet, [true; N_LEGS]);
        let csv = to_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], HEADER);
        assert!(
            lines[1].starts_with("0,11111111,1,,0,0,0,,,,11111111,0."),
            "{csv}"
        );
        assert!(lines[1].ends_with(','), "no duration on the boat: {csv}");
        assert!(
            lines[2].starts_with("1,22222222,1,,0.08,0,0,,,,11111111,"),
            "{csv}"
        );
        assert!(csv.ends_with('\n'));
    }

    #[test]
    fn a_boat_fall_stays_put_in_the_previous_configuration() {
        let dir = tempfile::tempdir().unwrap();
        // Every leg lifted: no support at all.
        let p = file(dir.path(), "11111111\n22222222\n33333333\n");
        let rows = walk(&p, &oct1b(), BOAT).unwrap();
        let fall = &rows[2];
        assert!(!fall.stable);
        assert_eq!(fall.fell, None);
        assert_eq!(fall.pose, rows[1].pose);
        assert_eq!(fall.feet, [true; N_LEGS], "legs back down in 22222222");
    }

    #[test]
    fn example_1_on_physics_walks_forward_and_reports_every_field() {
        let dir = tempfile::tempdir().unwrap();
        let p = file(dir.path(), "11111111\n22222222\n");
        let rows = walk(&p, &oct1b(), WalkBody::Physics).unwrap();
        let (start, end) = (&rows[0], &rows[1]);
        assert!(start.stable && end.stable, "{rows:?}");
        assert_eq!(end.fell, Some(false));
        let dx = end.pose.x - start.pose.x;
        assert!((0.06..0.09).contains(&dx), "moved {dx} m");
        assert!(end.pose.y.abs() < 0.02, "{end:?}");
        let (roll, pitch, height) = end.roll_pitch_height.unwrap();
        assert!(roll.abs() < 0.05 && pitch.abs() < 0.05, "{end:?}");
        assert!(height > 0.0, "{end:?}");
        assert!(end.duration.unwrap() > 0.0 && start.duration.unwrap() > 0.0);
        assert!(end.margin.unwrap() > 0.0);
    }

    #[test]
    fn a_bad_command_file_is_named_with_its_line_whichever_the_body() {
        let dir = tempfile::tempdir().unwrap();
        let bad = file(dir.path(), "11111111\n1111111\n");
        for body in [BOAT, WalkBody::Physics] {
            let e = walk(&bad, &oct1b(), body).unwrap_err().to_string();
            assert!(e.contains(&format!("{}:2", bad.display())), "{e}");
        }
    }
}
