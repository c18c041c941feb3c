//! The hardware map a deploy or a virtual robot uses: the user's file, or the shipped
//! `models/oct1b.hardware.toml` (embedded), checked against the robot.

use std::path::Path;

use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::{self, HardwareError, HardwareMap};

/// The hardware map at `path`, or the shipped `models/oct1b.hardware.toml` (embedded),
/// checked against `robot`; with the label that names it.
pub fn load_hardware(
    path: Option<&Path>,
    robot: &RobotSpec,
) -> Result<(HardwareMap, String), HardwareError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_hardware_map_loads() {
        let (map, label) = load_hardware(None, &RobotSpec::oct1b()).unwrap();
        assert_eq!(label, hardware::EMBEDDED_HARDWARE_LABEL);
        assert!(!map.port.is_empty());
    }
}
