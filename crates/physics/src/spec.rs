//! The physics recipe: which robot a physics model simulates and how. URDF text with
//! the label that names where it came from, the `--set` overrides and the physics
//! parameters before the overrides. Every physics model of a study (vetting, calibration,
//! cross-check, walks, grounding, experiments, the gate's re-run) is built from one of
//! these, in one place ([`PhysicsSpec::robot_and_model`]).

use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::robot::RobotSpec;

use crate::{Overrides, PhysicsError, PhysicsModel, PhysicsParams};

/// The robot a physics model simulates: URDF text with where it came from, the `--set`
/// overrides and the physics parameters (before overrides). Borrowed and `Copy`: a
/// sweep or a family changes only the overrides ([`PhysicsSpec::with_overrides`]).
#[derive(Clone, Copy, Debug)]
pub struct PhysicsSpec<'a> {
    pub urdf_xml: &'a str,
    pub urdf_label: &'a str,
    pub overrides: &'a Overrides,
    pub physics: &'a PhysicsParams,
}

impl<'a> PhysicsSpec<'a> {
    /// The embedded OCT1-b (`models/oct1b.urdf`) with `overrides` and `physics`.
    pub fn embedded(overrides: &'a Overrides, physics: &'a PhysicsParams) -> Self {
        Self {
            urdf_xml: OCT1B_URDF,
            urdf_label: EMBEDDED_URDF_LABEL,
            overrides,
            physics,
        }
    }

    /// The same robot and physics with other overrides.
    pub fn with_overrides(self, overrides: &'a Overrides) -> Self {
        Self { overrides, ..self }
    }

    /// Build the physics model (checks the URDF, the overrides and the parameters).
    pub fn model(&self) -> Result<PhysicsModel, PhysicsError> {
        Ok(self.robot_and_model()?.1)
    }

    /// The robot spec of the overridden robot, with its physics model.
    pub fn robot_and_model(&self) -> Result<(RobotSpec, PhysicsModel), PhysicsError> {
        PhysicsModel::with_overrides(
            self.urdf_xml,
            self.urdf_label,
            self.overrides,
            self.physics.clone(),
        )
    }
}

/// What a [`PhysicsSpec`] borrows, owned: the URDF text and its label, the overrides and
/// the physics parameters as read once from the user's files (the lab's
/// `inputs::load_physics_inputs`).
#[derive(Clone, Debug)]
pub struct PhysicsInputs {
    pub urdf_xml: String,
    pub urdf_label: String,
    pub overrides: Overrides,
    pub physics: PhysicsParams,
}

impl PhysicsInputs {
    /// The recipe these inputs make.
    pub fn spec(&self) -> PhysicsSpec<'_> {
        PhysicsSpec {
            urdf_xml: &self.urdf_xml,
            urdf_label: &self.urdf_label,
            overrides: &self.overrides,
            physics: &self.physics,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn other_overrides_keep_the_robot_and_the_physics() {
        let none = Overrides::default();
        let heavy = Overrides::parse(&["body_mass=2".to_string()]).unwrap();
        let physics = PhysicsParams::default();
        let spec = PhysicsSpec::embedded(&none, &physics).with_overrides(&heavy);
        assert_eq!(spec.urdf_label, EMBEDDED_URDF_LABEL);
        assert!(std::ptr::eq(spec.overrides, &heavy));
        let (robot, _) = spec.robot_and_model().unwrap();
        let (nominal, _) = PhysicsSpec::embedded(&none, &physics)
            .robot_and_model()
            .unwrap();
        assert!(robot.total_mass() > nominal.total_mass());
    }
}
