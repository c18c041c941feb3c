//! The URDF prepared for rapier: checked by gaitlab's own adapter first (which names the
//! element at fault), then fixed leaf links (the feet) merged into their parents so that
//! the multibody has fewer links. This file and `model.rs` are the only ones in the crate
//! that name `urdf_rs` types.

use nalgebra::{Isometry3, Matrix3, Vector3};
use rapier3d_urdf::urdf_rs;

use crate::error::PhysicsError;
use gaitlab_core::urdf::isometry;

/// Parse URDF text for rapier, after gaitlab's own adapter has checked it: the adapter
/// checks what rapier's loader does not (every link has a valid <inertial>, the links
/// form one tree) and names the element at fault.
pub(crate) fn parse_checked(
    urdf_xml: &str,
    source_label: &str,
) -> Result<urdf_rs::Robot, PhysicsError> {
    gaitlab_core::urdf::robot_from_str(urdf_xml, source_label)?;
    urdf_rs::read_from_string(urdf_xml).map_err(|e| PhysicsError::Loader {
        file: source_label.to_string(),
        message: gaitlab_core::limits::shorten(&e.to_string()),
    })
}
/// Merge every link attached to its parent by a fixed joint and with no children of its
/// own into the parent: mass, centre of mass and inertia combined exactly, collisions and
/// visuals moved into the parent's frame. Repeats until none is left, so fixed chains
/// collapse from the leaves up.
pub(crate) fn lump_fixed_leaves(robot: &mut urdf_rs::Robot) {
    loop {
        let leaf = robot.joints.iter().position(|j| {
            j.joint_type == urdf_rs::JointType::Fixed
                && !robot.joints.iter().any(|k| k.parent.link == j.child.link)
        });
        let Some(ji) = leaf else { return };
        let joint = robot.joints[ji].clone();
        let (Some(ci), Some(pi)) = (
            robot.links.iter().position(|l| l.name == joint.child.link),
            robot.links.iter().position(|l| l.name == joint.parent.link),
        ) else {
            return; // not a tree: the adapter rejects it before we get here
        };
        robot.joints.remove(ji);
        let child = robot.links.remove(ci);
        let pi = if ci < pi { pi - 1 } else { pi };
        let parent = &mut robot.links[pi];
        let t = isometry(&joint.origin);
        parent.inertial = combine_inertials(&parent.inertial, &child.inertial, &t);
        for mut c in child.collision {
            c.origin = urdf_pose(&(t * isometry(&c.origin)));
            parent.collision.push(c);
        }
        for mut v in child.visual {
            v.origin = urdf_pose(&(t * isometry(&v.origin)));
            parent.visual.push(v);
        }
    }
}

/// `a` (in the parent frame) plus `b` (in a frame placed by `t` in the parent frame).
fn combine_inertials(
    a: &urdf_rs::Inertial,
    b: &urdf_rs::Inertial,
    t: &Isometry3<f64>,
) -> urdf_rs::Inertial {
    let part = |i: &urdf_rs::Inertial, t: &Isometry3<f64>| {
        let frame = t * isometry(&i.origin);
        let r = frame.rotation.to_rotation_matrix();
        let n = &i.inertia;
        let local = Matrix3::new(
            n.ixx, n.ixy, n.ixz, n.ixy, n.iyy, n.iyz, n.ixz, n.iyz, n.izz,
        );
        (
            i.mass.value,
            frame.translation.vector,
            r.matrix() * local * r.matrix().transpose(),
        )
    };
    let (ma, ca, ia) = part(a, &Isometry3::identity());
    let (mb, cb, ib) = part(b, t);
    let m = ma + mb;
    let c = if m > 0.0 { (ca * ma + cb * mb) / m } else { ca };
    // Parallel-axis theorem: I about c of a mass at offset d is m (|d|² E − d dᵀ).
    let shift =
        |m: f64, d: Vector3<f64>| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
    let i = ia + ib + shift(ma, ca - c) + shift(mb, cb - c);
    urdf_rs::Inertial {
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3([c.x, c.y, c.z]),
            rpy: urdf_rs::Vec3([0.0; 3]),
        },
        mass: urdf_rs::Mass { value: m },
        inertia: urdf_rs::Inertia {
            ixx: i[(0, 0)],
            ixy: i[(0, 1)],
            ixz: i[(0, 2)],
            iyy: i[(1, 1)],
            iyz: i[(1, 2)],
            izz: i[(2, 2)],
        },
    }
}

fn urdf_pose(iso: &Isometry3<f64>) -> urdf_rs::Pose {
    let (roll, pitch, yaw) = iso.rotation.euler_angles();
    let v = iso.translation.vector;
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([v.x, v.y, v.z]),
        rpy: urdf_rs::Vec3([roll, pitch, yaw]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitlab_core::oct1b::OCT1B_URDF;
    use gaitlab_core::robot::RobotSpec;

    #[test]
    fn lumping_the_feet_keeps_mass_and_centre_of_mass() {
        let spec = RobotSpec::oct1b();
        let mut urdf = urdf_rs::read_from_string(OCT1B_URDF).unwrap();
        let before: f64 = urdf.links.iter().map(|l| l.inertial.mass.value).sum();
        lump_fixed_leaves(&mut urdf);
        assert_eq!(urdf.links.len(), 17, "body, 8 coxas, 8 legs");
        assert!(urdf
            .joints
            .iter()
            .all(|j| j.joint_type != urdf_rs::JointType::Fixed));
        let after: f64 = urdf.links.iter().map(|l| l.inertial.mass.value).sum();
        assert!((before - after).abs() < 1e-12);
        // The robot spec lumps the foot into the leg the same way.
        for leg in &spec.legs {
            let name = format!("{}_leg", leg.leg.name());
            let link = urdf.links.iter().find(|l| l.name == name).unwrap();
            assert!((link.inertial.mass.value - leg.shank.mass).abs() < 1e-12);
            let c = &link.inertial.origin.xyz;
            for k in 0..3 {
                assert!((c[k] - leg.shank.com[k]).abs() < 1e-9, "{name} com {c:?}");
            }
            assert_eq!(link.collision.len(), 3, "femur, tibia and the foot sphere");
        }
    }

    #[test]
    fn combined_inertia_follows_the_parallel_axis_theorem() {
        // Two 1 kg points (tiny inertia) 2 m apart along x: about the midpoint, iyy = izz
        // = 2 · 1 · 1² and ixx ≈ 0.
        let point = |x: f64| urdf_rs::Inertial {
            origin: urdf_rs::Pose {
                xyz: urdf_rs::Vec3([x, 0.0, 0.0]),
                rpy: urdf_rs::Vec3([0.0; 3]),
            },
            mass: urdf_rs::Mass { value: 1.0 },
            inertia: urdf_rs::Inertia {
                ixx: 1e-9,
                iyy: 1e-9,
                izz: 1e-9,
                ..Default::default()
            },
        };
        let t = Isometry3::translation(1.0, 0.0, 0.0);
        let c = combine_inertials(&point(0.0), &point(1.0), &t);
        assert!((c.origin.xyz[0] - 1.0).abs() < 1e-12);
        assert!((c.inertia.iyy - 2.0).abs() < 1e-6 && (c.inertia.izz - 2.0).abs() < 1e-6);
        assert!(c.inertia.ixx < 1e-6 && c.inertia.ixy.abs() < 1e-12);
    }

    #[test]
    fn urdf_origins_survive_the_round_trip() {
        let pose = urdf_rs::Pose {
            xyz: urdf_rs::Vec3([0.1, -0.2, 0.3]),
            rpy: urdf_rs::Vec3([0.3, -0.4, 1.2]),
        };
        let back = urdf_pose(&isometry(&pose));
        for k in 0..3 {
            assert!((back.xyz[k] - pose.xyz[k]).abs() < 1e-12);
            assert!((back.rpy[k] - pose.rpy[k]).abs() < 1e-12);
        }
    }
}
