//! Conversion of a checked URDF into a [`RobotSpec`]'s parts: the leg joints, the foot
//! sphere, and masses lumped over fixed joints.
//!
//! [`RobotSpec`]: crate::robot::RobotSpec

use nalgebra::{Isometry3, Point3, Vector3};
use urdf_rs::{Geometry, Joint, JointType};

use super::error::UrdfError;
use super::frames::{axis, isometry, point};
use super::tree::Model;
use crate::action::Leg;
use crate::robot::{LegSpec, MassPoint, RevoluteJoint};

impl Model<'_> {
    /// β or α: a revolute joint that a servo must be able to drive.
    fn revolute(&self, joint: &Joint) -> Result<RevoluteJoint, UrdfError> {
        let element = format!("joint `{}`", joint.name);
        let limit = &joint.limit;
        const NEEDED: &str = "positive (β and α need <limit lower upper effort velocity>)";
        self.bounded(&element, "<limit> effort", limit.effort, true, NEEDED)?;
        self.bounded(&element, "<limit> velocity", limit.velocity, true, NEEDED)?;
        let axis = axis(joint).ok_or_else(|| UrdfError::ZeroAxis {
            file: self.file(),
            joint: joint.name.clone(),
        })?;
        Ok(RevoluteJoint {
            name: joint.name.clone(),
            origin: isometry(&joint.origin),
            axis,
            lower: limit.lower,
            upper: limit.upper,
            effort: limit.effort,
            velocity: limit.velocity,
        })
    }

    /// One leg's spec: its β and α joints, coxa and shank masses and foot sphere.
    pub(crate) fn leg(&self, leg: Leg) -> Result<LegSpec, UrdfError> {
        let n = leg.name();
        let (coxa, shank, foot) = (format!("{n}_coxa"), format!("{n}_leg"), format!("{n}_foot"));
        let [beta, alpha, foot_joint] = self.leg_joints(leg)?;
        let foot_link = self.link(&foot, "the foot")?;
        let spheres: Vec<(Point3<f64>, f64)> = foot_link
            .collision
            .iter()
            .filter_map(|c| match c.geometry {
                Geometry::Sphere { radius } => Some((point(&c.origin.xyz), radius)),
                _ => None,
            })
            .collect();
        let (centre, foot_radius) = match spheres.as_slice() {
            [one] => *one,
            _ => {
                return Err(UrdfError::FootSphere {
                    file: self.file(),
                    link: foot,
                    found: spheres.len(),
                })
            }
        };
        Ok(LegSpec {
            leg,
            beta: self.revolute(beta)?,
            alpha: self.revolute(alpha)?,
            coxa: self.lumped_mass(&coxa),
            shank: self.lumped_mass(&shank),
            foot_centre: isometry(&foot_joint.origin) * centre,
            foot_radius,
        })
    }

    /// Mass and centre of mass of a link together with everything attached to it through
    /// fixed joints, in the link's frame. The tree is checked, so the walk ends.
    pub(crate) fn lumped_mass(&self, root: &str) -> MassPoint {
        let mut mass = 0.0;
        let mut moment = Vector3::zeros();
        let mut stack = vec![(root, Isometry3::identity())];
        while let Some((name, frame)) = stack.pop() {
            if let Some(link) = self.links.get(name) {
                let m = link.inertial.mass.value;
                mass += m;
                moment += (frame * point(&link.inertial.origin.xyz)).coords * m;
            }
            for joint in self.child_joints.get(name).into_iter().flatten() {
                if joint.joint_type == JointType::Fixed {
                    stack.push((joint.child.link.as_str(), frame * isometry(&joint.origin)));
                }
            }
        }
        let com = if mass > 0.0 {
            Point3::from(moment / mass)
        } else {
            Point3::origin()
        };
        MassPoint { mass, com }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use crate::action::Leg;
    use crate::urdf::{robot_from_str, robot_spec};

    const OCT1B: &str = crate::oct1b::OCT1B_URDF;

    fn close(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn shipped_urdf_converts_with_leg_frames_and_masses() {
        let r = robot_from_str(OCT1B, "oct1b.urdf").unwrap();
        assert_eq!(r.name, "oct1b");
        assert_eq!(r.body_link, "body");
        assert!((r.body.mass - 1.0).abs() < 1e-12);
        assert!(r.body.com.coords.norm() < 1e-12);
        let xs = [0.165, 0.055, -0.055, -0.165];
        for (i, leg) in r.legs.iter().enumerate() {
            assert_eq!(leg.leg, Leg::ALL[i]);
            assert_eq!(leg.beta.name, format!("{}_beta", leg.leg));
            assert_eq!(leg.alpha.name, format!("{}_alpha", leg.leg));
            let side = if leg.leg.is_left() { 1.0 } else { -1.0 };
            let hip = leg.beta.origin.translation.vector;
            assert!(
                close(&hip, &Vector3::new(xs[i % 4], 0.08 * side, 0.0)),
                "{hip}"
            );
            // β = 0: the coxa frame's x points straight out sideways.
            let out = leg.beta.transform(0.0) * Vector3::x();
            assert!(close(&out, &Vector3::new(0.0, side, 0.0)), "{out}");
            assert!((leg.beta.axis.norm() - 1.0).abs() < 1e-12);
            // Leg link plus foot, the foot's COM moved through the fixed joint.
            assert!((leg.shank.mass - 0.09).abs() < 1e-12);
            let com = (leg.shank.com.coords * 0.09 - Vector3::new(0.066236, 0.0, -0.028314) * 0.08)
                / 0.01;
            assert!(close(&com, &Vector3::new(0.09, 0.0, -0.12)), "{com}");
            assert!((leg.coxa.mass - 0.06).abs() < 1e-12);
            assert!((leg.foot_centre - Point3::new(0.09, 0.0, -0.12)).norm() < 1e-12);
            assert_eq!(leg.foot_radius, 0.01);
            assert!((leg.beta.upper - 45f64.to_radians()).abs() < 1e-12);
            assert!((leg.alpha.lower + 20f64.to_radians()).abs() < 1e-12);
            assert_eq!(leg.alpha.effort, 1.5);
            assert_eq!(leg.alpha.velocity, 5.0);
        }
        assert!((r.total_mass() - 2.2).abs() < 1e-9);
    }

    #[test]
    fn feet_sit_below_the_hip_at_table1_down_angle() {
        let r = robot_from_str(OCT1B, "oct1b.urdf").unwrap();
        for leg in &r.legs {
            let hip = leg.beta.origin.translation.vector.z;
            let drop = hip - leg.foot_sole(0.0, (-10f64).to_radians()).z;
            assert!((drop - 0.1438).abs() < 1e-3, "{}: {drop}", leg.leg);
        }
    }

    #[test]
    fn axis_is_normalised() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        for j in &mut robot.joints {
            if j.name == "L2_alpha" {
                j.axis.xyz = urdf_rs::Vec3([0.0, -3.0, 0.0]);
            }
        }
        let r = robot_spec(&robot, "t").unwrap();
        assert!(close(&r.legs[1].alpha.axis, &Vector3::new(0.0, -1.0, 0.0)));
    }

    #[test]
    fn fixed_extras_are_lumped_and_movable_extras_ignored() {
        let extra = r#"
  <link name="imu"><inertial><origin xyz="0 0 0"/><mass value="1.0"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="imu_joint" type="fixed"><origin xyz="0.1 0 0.03"/>
    <parent link="body"/><child link="imu"/></joint>
  <link name="whisker"><inertial><mass value="0.5"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="whisker_joint" type="continuous"><parent link="body"/><child link="whisker"/>
    <axis xyz="0 0 1"/></joint>
  <link name="pad"><inertial><origin xyz="0 0 -0.01"/><mass value="0.02"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="pad_joint" type="fixed"><origin xyz="0 0 0"/>
    <parent link="L1_foot"/><child link="pad"/></joint>
</robot>"#;
        let xml = OCT1B.replace("</robot>", extra);
        let r = robot_from_str(&xml, "t").unwrap();
        // Body: 1.0 kg at the origin and 1.0 kg at (0.1, 0, 0.03); whisker not counted.
        assert!((r.body.mass - 2.0).abs() < 1e-12);
        assert!((r.body.com - Point3::new(0.05, 0.0, 0.015)).norm() < 1e-12);
        // L1 shank: leg 0.08 + foot 0.01 + pad 0.02, the pad 0.01 below the foot centre.
        let l1 = &r.legs[0];
        assert!((l1.shank.mass - 0.11).abs() < 1e-12);
        let expected = (Vector3::new(0.066236, 0.0, -0.028314) * 0.08
            + Vector3::new(0.09, 0.0, -0.12) * 0.01
            + Vector3::new(0.09, 0.0, -0.13) * 0.02)
            / 0.11;
        assert!(close(&l1.shank.com.coords, &expected));
        assert_eq!(r.legs[1].shank.mass, 0.09);
    }

    #[test]
    fn foot_collision_origin_moves_the_foot_centre() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        for link in &mut robot.links {
            if link.name == "R2_foot" {
                link.collision[0].origin.xyz = urdf_rs::Vec3([0.0, 0.0, -0.005]);
            }
        }
        let r = robot_spec(&robot, "t").unwrap();
        assert!((r.legs[5].foot_centre - Point3::new(0.09, 0.0, -0.125)).norm() < 1e-12);
    }
}
