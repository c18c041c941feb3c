//! The numbers of a URDF checked: every value finite; masses, lengths and radii
//! positive; effort, velocity, damping and friction not negative; `lower <= upper`;
//! movable joints with a non-zero axis; every link with a physically valid inertia.

use nalgebra::Matrix3;
use urdf_rs::{Geometry, Joint, JointType, Link};

use super::error::UrdfError;
use super::frames::axis;
use super::tree::Model;

/// Relative slack on the triangle inequality of principal moments: a flat plate sits
/// exactly on the bound, and the file's values are rounded.
const TRIANGLE_SLACK: f64 = 1e-6;

fn has_axis(t: &JointType) -> bool {
    matches!(
        t,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic | JointType::Planar
    )
}

impl Model<'_> {
    fn finite(&self, element: &str, field: &str, values: &[f64]) -> Result<(), UrdfError> {
        if values.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        let value: Vec<String> = values.iter().map(f64::to_string).collect();
        Err(UrdfError::NotFinite {
            file: self.file(),
            element: element.to_string(),
            field: field.to_string(),
            value: value.join(" "),
        })
    }

    /// Finite and, with `strict`, > 0, otherwise >= 0.
    fn sized(&self, element: &str, field: &str, value: f64, strict: bool) -> Result<(), UrdfError> {
        let expected = if strict {
            "positive"
        } else {
            "zero or positive"
        };
        self.bounded(element, field, value, strict, expected)
    }

    /// Like [`Model::sized`], with the requirement spelled out in the message.
    pub(crate) fn bounded(
        &self,
        element: &str,
        field: &str,
        value: f64,
        strict: bool,
        expected: &'static str,
    ) -> Result<(), UrdfError> {
        self.finite(element, field, &[value])?;
        let ok = if strict { value > 0.0 } else { value >= 0.0 };
        if ok {
            return Ok(());
        }
        Err(UrdfError::OutOfRange {
            file: self.file(),
            element: element.to_string(),
            field: field.to_string(),
            value,
            expected,
        })
    }

    fn pose(&self, element: &str, what: &str, pose: &urdf_rs::Pose) -> Result<(), UrdfError> {
        self.finite(element, &format!("{what} xyz"), &pose.xyz.0)?;
        self.finite(element, &format!("{what} rpy"), &pose.rpy.0)
    }

    fn geometry(&self, element: &str, what: &str, geometry: &Geometry) -> Result<(), UrdfError> {
        match geometry {
            Geometry::Box { size } => {
                for v in size.0 {
                    self.sized(element, &format!("{what} box size"), v, true)?;
                }
                Ok(())
            }
            Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                self.sized(element, &format!("{what} radius"), *radius, true)?;
                self.sized(element, &format!("{what} length"), *length, true)
            }
            Geometry::Sphere { radius } => {
                self.sized(element, &format!("{what} sphere radius"), *radius, true)
            }
            Geometry::Mesh { scale, .. } => match scale {
                Some(s) => self.finite(element, &format!("{what} mesh scale"), &s.0),
                None => Ok(()),
            },
        }
    }

    /// Numbers of one link: inertial, visuals and collisions.
    pub(crate) fn check_link(&self, link: &Link) -> Result<(), UrdfError> {
        let element = format!("link `{}`", link.name);
        let inertial = &link.inertial;
        self.pose(&element, "<inertial> origin", &inertial.origin)?;
        let mass = inertial.mass.value;
        self.finite(&element, "<inertial> mass", &[mass])?;
        if mass == 0.0 {
            return Err(UrdfError::NoInertial {
                file: self.file(),
                link: link.name.clone(),
            });
        }
        self.sized(&element, "<inertial> mass", mass, true)?;
        let i = &inertial.inertia;
        for (key, v) in [
            ("ixx", i.ixx),
            ("ixy", i.ixy),
            ("ixz", i.ixz),
            ("iyy", i.iyy),
            ("iyz", i.iyz),
            ("izz", i.izz),
        ] {
            self.finite(&element, &format!("<inertia> {key}"), &[v])?;
        }
        self.inertia(link)?;
        for (k, visual) in link.visual.iter().enumerate() {
            let what = format!("<visual> {k}");
            self.pose(&element, &format!("{what} origin"), &visual.origin)?;
            self.geometry(&element, &what, &visual.geometry)?;
        }
        for (k, collision) in link.collision.iter().enumerate() {
            let what = format!("<collision> {k}");
            self.pose(&element, &format!("{what} origin"), &collision.origin)?;
            self.geometry(&element, &what, &collision.geometry)?;
            if let Geometry::Mesh { filename, .. } = &collision.geometry {
                return Err(UrdfError::CollisionMesh {
                    file: self.file(),
                    link: link.name.clone(),
                    index: k,
                    filename: crate::limits::excerpt(filename),
                });
            }
        }
        Ok(())
    }

    /// Positive-definite tensor whose principal moments obey a + b >= c.
    fn inertia(&self, link: &Link) -> Result<(), UrdfError> {
        let i = &link.inertial.inertia;
        let tensor = Matrix3::new(
            i.ixx, i.ixy, i.ixz, //
            i.ixy, i.iyy, i.iyz, //
            i.ixz, i.iyz, i.izz,
        );
        let eig = tensor.symmetric_eigenvalues();
        let mut m = [eig[0], eig[1], eig[2]];
        m.sort_by(f64::total_cmp);
        let bad = |reason: String| UrdfError::BadInertia {
            file: self.file(),
            link: link.name.clone(),
            reason,
        };
        if !m.iter().all(|v| v.is_finite()) || m[0] <= 0.0 {
            return Err(bad(format!(
                "not positive definite (principal moments {:.3e}, {:.3e}, {:.3e})",
                m[0], m[1], m[2]
            )));
        }
        if m[0] + m[1] < m[2] * (1.0 - TRIANGLE_SLACK) {
            return Err(bad(format!(
                "principal moments {:.3e} + {:.3e} < {:.3e} break the triangle inequality",
                m[0], m[1], m[2]
            )));
        }
        Ok(())
    }

    /// Numbers of one joint: origin, axis, limits, dynamics, mimic.
    pub(crate) fn check_joint(&self, joint: &Joint) -> Result<(), UrdfError> {
        let element = format!("joint `{}`", joint.name);
        self.pose(&element, "<origin>", &joint.origin)?;
        self.finite(&element, "<axis> xyz", &joint.axis.xyz.0)?;
        if has_axis(&joint.joint_type) && axis(joint).is_none() {
            return Err(UrdfError::ZeroAxis {
                file: self.file(),
                joint: joint.name.clone(),
            });
        }
        let limit = &joint.limit;
        self.finite(&element, "<limit> lower", &[limit.lower])?;
        self.finite(&element, "<limit> upper", &[limit.upper])?;
        self.sized(&element, "<limit> effort", limit.effort, false)?;
        self.sized(&element, "<limit> velocity", limit.velocity, false)?;
        if matches!(joint.joint_type, JointType::Revolute | JointType::Prismatic)
            && limit.lower > limit.upper
        {
            return Err(UrdfError::LimitOrder {
                file: self.file(),
                joint: joint.name.clone(),
                lower: limit.lower,
                upper: limit.upper,
            });
        }
        if let Some(d) = &joint.dynamics {
            self.sized(&element, "<dynamics> damping", d.damping, false)?;
            self.sized(&element, "<dynamics> friction", d.friction, false)?;
        }
        if let Some(m) = &joint.mimic {
            let values: Vec<f64> = m
                .multiplier
                .iter()
                .chain(m.offset.iter())
                .copied()
                .collect();
            self.finite(&element, "<mimic>", &values)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::urdf::robot_spec;

    const OCT1B: &str = crate::oct1b::OCT1B_URDF;

    #[test]
    fn inertia_must_be_positive_definite_and_triangular() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        let set = |robot: &mut urdf_rs::Robot, d: [f64; 3], ixy: f64| {
            for link in &mut robot.links {
                if link.name == "L3_coxa" {
                    let i = &mut link.inertial.inertia;
                    (i.ixx, i.iyy, i.izz, i.ixy) = (d[0], d[1], d[2], ixy);
                }
            }
        };
        set(&mut robot, [1e-5, 1e-5, 3e-5], 0.0);
        let e = robot_spec(&robot, "t").unwrap_err().to_string();
        assert!(e.contains("L3_coxa") && e.contains("triangle"), "{e}");
        set(&mut robot, [1e-5, 1e-5, 1e-5], 2e-5);
        let e = robot_spec(&robot, "t").unwrap_err().to_string();
        assert!(
            e.contains("L3_coxa") && e.contains("positive definite"),
            "{e}"
        );
        set(&mut robot, [1e-5, 1e-5, 2e-5], 0.0);
        assert!(
            robot_spec(&robot, "t").is_ok(),
            "a flat plate is on the bound"
        );
    }
}
