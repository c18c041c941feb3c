//! Reading a URDF, from a file, a string or an already parsed `urdf_rs::Robot`: parse,
//! check in a fixed order and convert into a [`RobotSpec`].

use std::path::Path;

use super::error::UrdfError;
use super::locate::failing_element;
use super::tree::{Model, BODY_LINK};
use crate::action::Leg;
use crate::robot::RobotSpec;

/// Parse URDF text and convert it. `source` names where the text came from (a path or a
/// label) and appears in every error.
pub fn robot_from_str(xml: &str, source: &str) -> Result<RobotSpec, UrdfError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| {
        let message = e.to_string();
        UrdfError::Parse {
            file: source.to_string(),
            element: failing_element(xml),
            message: crate::limits::shorten(message.strip_prefix("custom: ").unwrap_or(&message)),
        }
    })?;
    robot_spec(&robot, source)
}

/// Read (at most [`crate::limits::MAX_FILE_BYTES`]), parse and convert a URDF file.
pub fn robot_from_file(path: &Path) -> Result<RobotSpec, UrdfError> {
    let file = path.display().to_string();
    let xml = crate::limits::read_bounded_string(path).map_err(|error| UrdfError::Read {
        file: file.clone(),
        error,
    })?;
    robot_from_str(&xml, &file)
}

/// Check a parsed URDF and convert it; `file` labels the errors.
pub fn robot_spec(robot: &urdf_rs::Robot, file: &str) -> Result<RobotSpec, UrdfError> {
    let model = Model::new(robot, file)?;
    // Order matters only for which error a badly broken file reports first: the leg
    // joints are checked before the rest of the tree, so that a deleted `R3_alpha` is
    // reported as such rather than as an orphaned `R3_leg`.
    model.check_root()?;
    for leg in Leg::ALL {
        model.leg_joints(leg)?;
    }
    model.check_connected()?;
    for link in &robot.links {
        model.check_link(link)?;
    }
    for joint in &robot.joints {
        model.check_joint(joint)?;
    }
    let [l1, l2, l3, l4, r1, r2, r3, r4] = Leg::ALL.map(|leg| model.leg(leg));
    let legs = [l1?, l2?, l3?, l4?, r1?, r2?, r3?, r4?];
    Ok(RobotSpec {
        name: robot.name.clone(),
        body_link: BODY_LINK.to_string(),
        body: model.lumped_mass(BODY_LINK),
        legs,
    })
}

impl TryFrom<&urdf_rs::Robot> for RobotSpec {
    type Error = UrdfError;

    /// Errors are labelled with the robot's name, there being no file.
    fn try_from(robot: &urdf_rs::Robot) -> Result<Self, UrdfError> {
        robot_spec(robot, &format!("URDF robot `{}`", robot.name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OCT1B: &str = crate::oct1b::OCT1B_URDF;

    #[test]
    fn try_from_labels_errors_with_the_robot_name() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        assert!(RobotSpec::try_from(&robot).is_ok());
        robot.joints.retain(|j| j.name != "R3_alpha");
        let e = RobotSpec::try_from(&robot).unwrap_err().to_string();
        assert!(e.contains("oct1b") && e.contains("R3_alpha"), "{e}");
    }

    #[test]
    fn parse_errors_point_at_the_element() {
        let cases = [
            (
                "<mass value=\"0.08\"/>",
                "<mass value=\"0,08\"/>",
                "link `L1_leg`",
            ),
            ("<parent link=\"L1_leg\"/>", "", "joint `L1_foot_joint`"),
            ("xyz=\"0.03 0 0\"", "xyz=\"0.03 0\"", "joint `L1_alpha`"),
            ("type=\"fixed\"", "type=\"welded\"", "joint `L1_foot_joint`"),
        ];
        for (from, to, element) in cases {
            let xml = OCT1B.replacen(from, to, 1);
            let e = robot_from_str(&xml, "f.urdf").unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("f.urdf: not a valid URDF (in {element}): ")),
                "{e}"
            );
        }
        // An unclosed element is found too: it is the one that fails alone.
        let e = robot_from_str("<robot><link name=\"a\"></robot>", "g").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("g: not a valid URDF (in link `a`): "),
            "{e}"
        );
        // Nothing to point at: urdf_rs's message alone.
        for text in ["", "not xml", "<robot"] {
            let e = robot_from_str(text, "h").unwrap_err();
            assert!(e.to_string().starts_with("h: not a valid URDF: "), "{e}");
        }
    }

    #[test]
    fn all_error_messages_start_with_the_file() {
        let broken = OCT1B.replace("<link name=\"body\">", "<link name=\"hull\">");
        let e = robot_from_str(&broken, "here.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("here.urdf: "), "{e}");
    }
}
