//! Model parameter overrides, `--set NAME=VALUE`: change the robot or the physics without
//! editing the URDF, so that users can see what breaks transfer. URDF-level overrides are
//! applied to the parsed `urdf_rs::Robot` the physics model loads (the boat keeps the URDF
//! as given); every report records the values used.

use serde::{Deserialize, Serialize};

/// The names `--set` accepts, with their meaning (shown in errors and `--help`).
pub const KNOWN: &[(&str, &str)] = &[
    ("friction", "ground friction coefficient (physics), > 0"),
    (
        "body_mass",
        "mass of the body link in kg (inertia scaled with it), > 0",
    ),
    (
        "leg_scale",
        "factor on every leg length (coxa, femur, tibia, foot), > 0",
    ),
    ("effort", "effort limit of all 16 joints in N m, > 0"),
    ("velocity", "velocity limit of all 16 joints in rad/s, > 0"),
    ("kp", "motor stiffness of all joints (physics), > 0"),
    ("kd", "motor damping of all joints (physics), >= 0"),
];

/// The rule a known override name follows, or the error listing the known names.
pub fn rule_of(name: &str) -> Result<&'static str, OverrideError> {
    KNOWN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, r)| *r)
        .ok_or_else(|| OverrideError::Unknown {
            name: name.into(),
            known: KNOWN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
        })
}

/// Overrides given on the command line; `None` keeps the model's value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Overrides {
    pub friction: Option<f64>,
    pub body_mass: Option<f64>,
    pub leg_scale: Option<f64>,
    pub effort: Option<f64>,
    pub velocity: Option<f64>,
    pub kp: Option<f64>,
    pub kd: Option<f64>,
}

/// Why an override was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    #[error("--set {text:?}: expected NAME=VALUE")]
    Syntax { text: String },
    #[error("--set {name}: unknown parameter; known: {known}")]
    Unknown { name: String, known: String },
    #[error("--set {name}={value}: {rule}")]
    Value {
        name: String,
        value: String,
        rule: String,
    },
    #[error("--set {name} given twice")]
    Twice { name: String },
    #[error("--set leg_scale: the URDF has no link `{link}`")]
    MissingLink { link: String },
}

impl Overrides {
    /// Parse `NAME=VALUE` items.
    pub fn parse<S: AsRef<str>>(items: &[S]) -> Result<Self, OverrideError> {
        let mut o = Overrides::default();
        for item in items {
            let text = item.as_ref();
            let (name, value) = text
                .split_once('=')
                .map(|(n, v)| (n.trim(), v.trim()))
                .ok_or_else(|| OverrideError::Syntax { text: text.into() })?;
            let rule = rule_of(name)?;
            let v: f64 = value.parse().map_err(|_| OverrideError::Value {
                name: name.into(),
                value: value.into(),
                rule: rule.into(),
            })?;
            if o.get(name).is_some() {
                return Err(OverrideError::Twice { name: name.into() });
            }
            o.set(name, v)?;
        }
        Ok(o)
    }

    /// Check every value set (a `[set]` table is deserialized, not parsed); the error
    /// names the parameter.
    pub fn validate(&self) -> Result<(), OverrideError> {
        let mut check = Overrides::default();
        for (name, _) in KNOWN {
            if let Some(v) = self.get(name) {
                check.set(name, v)?;
            }
        }
        Ok(())
    }

    /// Set one override by name (replacing any value it had), checking the value.
    pub fn set(&mut self, name: &str, v: f64) -> Result<(), OverrideError> {
        let rule = rule_of(name)?;
        let ok = v.is_finite() && if name == "kd" { v >= 0.0 } else { v > 0.0 };
        if !ok {
            return Err(OverrideError::Value {
                name: name.into(),
                value: v.to_string(),
                rule: rule.into(),
            });
        }
        *self.slot(name) = Some(v);
        Ok(())
    }

    /// The value of one override by name (`None`: not set, or not a known name).
    pub fn get(&self, name: &str) -> Option<f64> {
        match name {
            "friction" => self.friction,
            "body_mass" => self.body_mass,
            "leg_scale" => self.leg_scale,
            "effort" => self.effort,
            "velocity" => self.velocity,
            "kp" => self.kp,
            "kd" => self.kd,
            _ => None,
        }
    }

    /// `self` with every override `other` sets replacing this one's.
    pub fn merged(&self, other: &Overrides) -> Overrides {
        let mut o = self.clone();
        for (name, _) in KNOWN {
            if let Some(v) = other.get(name) {
                *o.slot(name) = Some(v);
            }
        }
        o
    }

    fn slot(&mut self, name: &str) -> &mut Option<f64> {
        match name {
            "friction" => &mut self.friction,
            "body_mass" => &mut self.body_mass,
            "leg_scale" => &mut self.leg_scale,
            "effort" => &mut self.effort,
            "velocity" => &mut self.velocity,
            "kp" => &mut self.kp,
            _ => &mut self.kd,
        }
    }

    /// The physics parameters with the physics-level overrides (friction, motor gains)
    /// applied.
    pub(crate) fn apply_to_physics(
        &self,
        mut p: crate::params::PhysicsParams,
    ) -> crate::params::PhysicsParams {
        if let Some(f) = self.friction {
            p.ground_friction = f;
        }
        if let Some(k) = self.kp {
            p.motor_stiffness = k;
        }
        if let Some(k) = self.kd {
            p.motor_damping = k;
        }
        p
    }

    /// Apply the URDF-level overrides (body mass, leg scale, joint limits) in place.
    /// The robot must already be a valid OCT1-b description (see `urdf.rs`).
    pub(crate) fn apply_to_urdf(&self, robot: &mut urdf_rs::Robot) -> Result<(), OverrideError> {
        if let Some(m) = self.body_mass {
            let body = robot.links.iter_mut().find(|l| l.name == "body").ok_or(
                OverrideError::MissingLink {
                    link: "body".into(),
                },
            )?;
            let k = m / body.inertial.mass.value;
            let i = &mut body.inertial.inertia;
            for v in [
                &mut i.ixx, &mut i.ixy, &mut i.ixz, &mut i.iyy, &mut i.iyz, &mut i.izz,
            ] {
                *v *= k;
            }
            body.inertial.mass.value = m;
        }
        if let Some(s) = self.leg_scale {
            scale_legs(robot, s)?;
        }
        for j in robot
            .joints
            .iter_mut()
            .filter(|j| j.name.ends_with("_beta") || j.name.ends_with("_alpha"))
        {
            if let Some(e) = self.effort {
                j.limit.effort = e;
            }
            if let Some(v) = self.velocity {
                j.limit.velocity = v;
            }
        }
        Ok(())
    }
}

/// Scale every leg's lengths by `s`: joint origins inside the leg (α joint, foot joint),
/// link geometry and inertial origins of coxa, leg and foot links. Masses stay; inertias
/// scale with s² (same mass, lengths × s).
fn scale_legs(robot: &mut urdf_rs::Robot, s: f64) -> Result<(), OverrideError> {
    use gaitlab_core::action::Leg;
    let scale3 = |v: &mut urdf_rs::Vec3| {
        for c in v.0.iter_mut() {
            *c *= s;
        }
    };
    for leg in Leg::ALL {
        for suffix in ["coxa", "leg", "foot"] {
            let name = format!("{leg}_{suffix}");
            let link = robot
                .links
                .iter_mut()
                .find(|l| l.name == name)
                .ok_or(OverrideError::MissingLink { link: name.clone() })?;
            scale3(&mut link.inertial.origin.xyz);
            let i = &mut link.inertial.inertia;
            for v in [
                &mut i.ixx, &mut i.ixy, &mut i.ixz, &mut i.iyy, &mut i.iyz, &mut i.izz,
            ] {
                *v *= s * s;
            }
            for g in link
                .visual
                .iter_mut()
                .map(|v| (&mut v.origin, &mut v.geometry))
                .chain(
                    link.collision
                        .iter_mut()
                        .map(|c| (&mut c.origin, &mut c.geometry)),
                )
            {
                scale3(&mut g.0.xyz);
                scale_geometry(g.1, s);
            }
        }
        for j in robot
            .joints
            .iter_mut()
            .filter(|j| j.name == format!("{leg}_alpha") || j.name == format!("{leg}_foot_joint"))
        {
            scale3(&mut j.origin.xyz);
        }
    }
    Ok(())
}

fn scale_geometry(g: &mut urdf_rs::Geometry, s: f64) {
    match g {
        urdf_rs::Geometry::Box { size } => {
            for c in size.0.iter_mut() {
                *c *= s;
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => {
            *radius *= s;
            *length *= s;
        }
        urdf_rs::Geometry::Sphere { radius } => *radius *= s,
        urdf_rs::Geometry::Mesh { scale, .. } => {
            let base = scale.get_or_insert(urdf_rs::Vec3([1.0; 3]));
            for c in base.0.iter_mut() {
                *c *= s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_core::oct1b::OCT1B_URDF;
    use gaitlab_core::robot::RobotSpec;

    #[test]
    fn parses_known_names_and_rejects_the_rest() {
        let o = Overrides::parse(&["friction=0.5", "leg_scale = 1.2", "kd=0"]).unwrap();
        assert_eq!(o.friction, Some(0.5));
        assert_eq!(o.leg_scale, Some(1.2));
        assert_eq!(o.kd, Some(0.0));
        let e = Overrides::parse(&["frction=0.5"]).unwrap_err().to_string();
        assert!(e.contains("frction") && e.contains("friction"), "{e}");
        let e = Overrides::parse(&["friction"]).unwrap_err().to_string();
        assert!(e.contains("NAME=VALUE"), "{e}");
        for bad in [
            "friction=-1",
            "body_mass=0",
            "effort=nan",
            "velocity=inf",
            "kp=x",
        ] {
            let e = Overrides::parse(&[bad]).unwrap_err().to_string();
            assert!(e.contains(bad.split('=').next().unwrap()), "{e}");
        }
        assert!(Overrides::parse(&["kp=1", "kp=2"]).is_err());
    }

    fn spec_with(o: &Overrides) -> RobotSpec {
        let mut r = urdf_rs::read_from_string(OCT1B_URDF).unwrap();
        o.apply_to_urdf(&mut r).unwrap();
        gaitlab_core::urdf::robot_spec(&r, "test").unwrap()
    }

    #[test]
    fn body_mass_and_limits_reach_the_robot_spec() {
        let base = RobotSpec::oct1b();
        let o = Overrides::parse(&["body_mass=2.0", "effort=0.5", "velocity=3"]).unwrap();
        let r = spec_with(&o);
        assert!((r.total_mass() - base.total_mass() - 1.0).abs() < 1e-12);
        for l in &r.legs {
            assert_eq!((l.beta.effort, l.alpha.velocity), (0.5, 3.0));
        }
    }

    #[test]
    fn leg_scale_scales_the_reach_and_keeps_the_hips() {
        let base = RobotSpec::oct1b();
        let r = spec_with(&Overrides::parse(&["leg_scale=1.5"]).unwrap());
        for (a, b) in base.legs.iter().zip(&r.legs) {
            assert_eq!(a.beta.origin, b.beta.origin, "hips stay");
            let hip = a.beta.origin.translation.vector;
            let fa = a.foot_sole(0.0, 0.0).coords - hip;
            let fb = b.foot_sole(0.0, 0.0).coords - hip;
            assert!((fb - fa * 1.5).norm() < 1e-12, "{fa} vs {fb}");
        }
        assert!((r.total_mass() - base.total_mass()).abs() < 1e-12);
    }
}
