//! URDF frames and vectors as nalgebra types: `<origin>` as a rigid transform, points,
//! and a joint's `<axis>` as a unit vector.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::Joint;

/// Axes shorter than this are taken as zero (no direction to normalise).
const MIN_AXIS_NORM: f64 = 1e-9;

/// URDF `<origin>` as a rigid transform, child frame to parent frame (URDF rpy:
/// R = Rz(yaw) Ry(pitch) Rx(roll), which is nalgebra's `from_euler_angles(roll, pitch,
/// yaw)`). The physics crate prepares its URDF with it too.
pub fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// A URDF vector as a point.
pub(crate) fn point(v: &urdf_rs::Vec3) -> Point3<f64> {
    Point3::new(v[0], v[1], v[2])
}

/// A joint's `<axis>` normalised; `None` for a (near) zero axis.
pub(crate) fn axis(joint: &Joint) -> Option<Unit<Vector3<f64>>> {
    let [x, y, z] = joint.axis.xyz.0;
    Unit::try_new(Vector3::new(x, y, z), MIN_AXIS_NORM)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use std::f64::consts::FRAC_PI_2;

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> urdf_rs::Pose {
        urdf_rs::Pose {
            xyz: urdf_rs::Vec3(xyz),
            rpy: urdf_rs::Vec3(rpy),
        }
    }

    fn close(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn rpy_is_fixed_axis_roll_then_pitch_then_yaw() {
        for &(r, p, y) in &[(0.3, -0.7, 1.9), (-2.0, 0.4, 0.1), (1.0, 1.2, -2.5)] {
            let q = UnitQuaternion::from_euler_angles(r, p, y);
            let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), y)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
            assert!(
                (q.to_rotation_matrix().matrix() - expected.matrix()).norm() < 1e-12,
                "rpy ({r}, {p}, {y})"
            );
        }
        // Concrete: roll 90° about fixed x takes y to z, then yaw 90° about fixed z takes
        // x to y and leaves z alone.
        let iso = isometry(&pose([0.0; 3], [FRAC_PI_2, 0.0, FRAC_PI_2]));
        assert!(close(&(iso * Vector3::x()), &Vector3::y()));
        assert!(close(&(iso * Vector3::y()), &Vector3::z()));
        assert!(close(&(iso * Vector3::z()), &Vector3::x()));
    }

    #[test]
    fn origin_rotates_then_translates() {
        let iso = isometry(&pose([1.0, 2.0, 3.0], [0.0, 0.0, FRAC_PI_2]));
        let p = iso * Point3::new(1.0, 0.0, 0.0);
        assert!((p - Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12, "{p}");
    }
}
