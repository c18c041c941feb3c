//! The robot the physics model simulates, written as MuJoCo MJCF: a second engine for
//! cross-model checks (`gaitlab export-mjcf`, `tests/mujoco.rs`). The project's own
//! physics stays rapier; this file only describes the same robot to another engine.
//!
//! The URDF goes through the same preparation as [`crate::PhysicsModel::with_overrides`]:
//! gaitlab's adapter checks it (naming the element at fault), the `--set` overrides edit
//! it, and the physics-level ones replace the matching [`PhysicsParams`]. What is written:
//!
//! - `<option>`: the time step `dt`, gravity −9.81 m/s² along −z (URDF is z-up), the
//!   `implicitfast` integrator and the elliptic friction cone (see [`write_option`]).
//! - the ground: a plane at z = 0 with `ground_friction`. MuJoCo combines two geoms'
//!   friction by taking the larger, rapier (as the model sets it) by averaging; every robot
//!   geom carries the same coefficient, so both give a foot-ground pair exactly that value.
//! - the robot: a free-floating root body (`<freejoint/>`) and one MJCF body per URDF link,
//!   nested along the joints. A body's frame is its link's frame, placed by the joint's
//!   `<origin>`; a fixed joint gives a body without a joint, welded to its parent, which
//!   MuJoCo treats exactly as one rigid part (the rapier model lumps those links into their
//!   parent instead: the same rigid body). Masses and inertias come from `<inertial>` only
//!   (`inertiafromgeom="false"`). Collision geometry: box, sphere, cylinder and capsule;
//!   a collision mesh is refused by the URDF check before the export, as by every
//!   physics command (docs/limits.md). Robot geoms
//!   collide with the ground only (`contype`/`conaffinity`), as the rapier model disables
//!   the robot's self-contacts.
//! - one `<general>` actuator per actuated joint, in sensor order (per leg β then α, legs
//!   in [`RobotSpec::legs`] order), reproducing rapier's ForceBased position motor, see
//!   [`write_actuators`].
//! - a keyframe `standing`: `11111111` with the lowest foot on the ground.
//!
//! MuJoCo has no servo ramp: the joints' velocity limits are recorded in comments, and the
//! program that drives the model moves the targets itself (as `tests/mujoco/check_mjcf.py`
//! does, the way `PhysicsModel` does). MuJoCo needs a finer step than rapier for these
//! servos, and the header says so: it computes the clamped servo torque once, at the start
//! of a step, so a servo saturated at 10 ms overshoots its target within the step and the
//! joints chatter, where rapier bounds the motor impulse inside its velocity solve
//! (docs/physics.md, "A second engine: MuJoCo"). Not exported: rapier's solver settings
//! (`solver_iterations`, `pgs_iterations`, `prediction_distance`, the `joints`
//! formulation: MJCF joints are exact, as the multibody's are) and the model's rest and
//! fall thresholds, which belong to the driver; URDF `<dynamics>` and `<mimic>`, which the
//! rapier loader ignores too; visuals.

use std::collections::HashSet;
use std::fmt::Write as _;

use nalgebra::UnitQuaternion;
use urdf_rs::{Geometry, JointType};

use crate::error::PhysicsError;
use crate::overrides::{Overrides, KNOWN};
use crate::params::PhysicsParams;
use crate::urdf_prep::parse_checked;
use gaitlab_core::action::Command;
use gaitlab_core::robot::RobotSpec;

/// MuJoCo's default torsional and rolling friction coefficients, written out because the
/// `friction` attribute takes all three. With `condim="3"` (sliding friction only, what
/// rapier models) MuJoCo does not use them.
const TORSIONAL_ROLLING: &str = "0.005 0.0001";

/// Contact bits: the ground's `contype` matches the robot geoms' `conaffinity`, and
/// nothing matches the robot's `contype` (0), so robot geoms touch the ground only.
const GROUND_CONTYPE: u32 = 1;
const ROBOT_CONAFFINITY: u32 = 1;

/// Why the MJCF could not be written. Every message names the URDF file (or label), and
/// the element when one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum MjcfError {
    /// The URDF, the overrides or the parameters were refused, exactly as the rapier model
    /// would refuse them.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error("{file}: joint `{joint}`: type {kind} has no counterpart in the MJCF export (revolute, continuous, prismatic, spherical and fixed do)")]
    UnsupportedJoint {
        file: String,
        joint: String,
        kind: String,
    },
}

/// The MJCF of the robot described by `urdf_xml` (labelled `source_label` in errors and
/// in the file's header), with `overrides` applied as [`crate::PhysicsModel::with_overrides`]
/// applies them, and the physics parameters `params` (before the overrides).
pub fn to_mjcf(
    urdf_xml: &str,
    source_label: &str,
    overrides: &Overrides,
    params: PhysicsParams,
) -> Result<String, MjcfError> {
    let mut urdf = parse_checked(urdf_xml, source_label)?;
    overrides
        .apply_to_urdf(&mut urdf)
        .map_err(PhysicsError::from)?;
    let robot = gaitlab_core::urdf::robot_spec(&urdf, source_label).map_err(PhysicsError::from)?;
    let params = overrides.apply_to_physics(params);
    params
        .validate()
        .map_err(|message| PhysicsError::Params { message })?;
    Writer {
        urdf: &urdf,
        robot: &robot,
        params: &params,
        label: source_label,
        out: String::new(),
        qpos_joints: Vec::new(),
    }
    .write(overrides)
}

/// One joint of the MJCF tree, in the order MuJoCo lays out `qpos` (depth first), for the
/// keyframe.
enum QposJoint {
    /// A hinge or slide: one coordinate, named by the URDF joint.
    Scalar(String),
    /// A ball joint: a unit quaternion.
    Ball,
}

struct Writer<'a> {
    urdf: &'a urdf_rs::Robot,
    robot: &'a RobotSpec,
    params: &'a PhysicsParams,
    label: &'a str,
    out: String,
    qpos_joints: Vec<QposJoint>,
}

impl Writer<'_> {
    /// The whole file. (The servos' joints are revolute: `robot_spec` has checked that.)
    fn write(mut self, overrides: &Overrides) -> Result<String, MjcfError> {
        self.line(0, r#"<?xml version="1.0" encoding="utf-8"?>"#);
        self.write_header(overrides);
        let model = attr(&self.urdf.name);
        self.line(0, &format!(r#"<mujoco model="{model}">"#));
        // Radians and metres as in the URDF; masses and inertias from <inertial> only.
        self.line(
            1,
            r#"<compiler angle="radian" inertiafromgeom="false" autolimits="false"/>"#,
        );
        self.write_option();
        self.line(1, "<worldbody>");
        let f = self.friction();
        self.line(
            2,
            &format!(
                r#"<geom name="ground" type="plane" size="50 50 0.1" friction="{f}" condim="3" contype="{GROUND_CONTYPE}" conaffinity="0"/>"#
            ),
        );
        let height = self.standing_height();
        self.write_root(height)?;
        self.line(1, "</worldbody>");
        self.write_actuators();
        self.write_keyframe(height);
        self.line(0, "</mujoco>");
        Ok(self.out)
    }

    /// The comment at the top: where the file came from, and how to drive its actuators.
    fn write_header(&mut self, overrides: &Overrides) {
        let set: Vec<String> = KNOWN
            .iter()
            .filter_map(|(name, _)| overrides.get(name).map(|v| format!("{name}={v}")))
            .collect();
        let set = if set.is_empty() {
            "none".to_string()
        } else {
            set.join(" ")
        };
        let p = self.params;
        let (kp, kd) = (p.motor_stiffness, p.motor_damping);
        let text = format!(
            "\n  {robot} as MuJoCo MJCF, written by gaitlab {version} (gaitlab export-mjcf).\
             \n  Source URDF: {label}\
             \n  Overrides (set NAME=VALUE): {set}\
             \n  Physics parameters used: dt {dt} s, ground_friction {f}, motor_stiffness {kp} N m/rad,\
             \n  motor_damping {kd} N m s/rad.\
             \n\
             \n  Each actuator is the physics model's servo: torque = kp (q_target - q) + kd (v_target - qdot),\
             \n  clamped at the joint's URDF effort limit. Drive it with ctrl = q_target + (kd/kp) v_target.\
             \n  Move q_target toward the goal at the joint's velocity limit (given beside each actuator),\
             \n  with v_target that speed, as the physics model does; MuJoCo itself has no ramp.\
             \n\
             \n  The time step is the physics model's dt, but MuJoCo needs a finer one here: it clamps\
             \n  the servo torque explicitly, so at 10 ms a saturated servo overshoots its target within\
             \n  one step and the joints chatter. Integrate at 6.25e-5 s or less (model.opt.timestep),\
             \n  moving the targets at that step; gaitlab's check does (tests/mujoco/check_mjcf.py).\
             \n",
            robot = self.urdf.name,
            version = env!("CARGO_PKG_VERSION"),
            label = self.label,
            dt = p.dt,
            f = p.ground_friction,
        );
        let text = comment_safe(&text);
        self.line(0, &format!("<!--{text}-->"));
    }

    /// Time step and gravity as in the rapier world. `implicitfast` integrates the
    /// actuators' velocity term (−kd q̇) implicitly: with the default gains a leg's
    /// kd·dt/I is about 60, and explicit Euler diverges on it (rapier solves its motors
    /// as constraints). MuJoCo drops that term's derivative while an actuator is
    /// saturated, which is why it needs a finer step than rapier (module doc). The
    /// elliptic cone is the Coulomb friction disc, as rapier clamps the tangential impulse
    /// to it; MuJoCo's default pyramid approximates it.
    fn write_option(&mut self) {
        let dt = self.params.dt;
        self.line(
            1,
            &format!(
                r#"<option timestep="{dt}" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic"/>"#
            ),
        );
    }

    fn friction(&self) -> String {
        format!("{} {TORSIONAL_ROLLING}", self.params.ground_friction)
    }

    /// Height of the root link's origin above the ground in `11111111` with the lowest
    /// foot on the ground (where the rapier model places it; its feet are its lowest parts).
    fn standing_height(&self) -> f64 {
        let q = standing_radians();
        let lowest = self
            .robot
            .legs
            .iter()
            .enumerate()
            .map(|(i, leg)| leg.foot_sole(q[2 * i], q[2 * i + 1]).z)
            .fold(f64::INFINITY, f64::min);
        -lowest
    }

    fn write_root(&mut self, height: f64) -> Result<(), MjcfError> {
        let root = self.robot.body_link.clone();
        let name = attr(&root);
        self.line(2, &format!(r#"<body name="{name}" pos="0 0 {height}">"#));
        self.line(3, r#"<freejoint name="root"/>"#);
        self.write_link(&root, 3)?;
        self.line(2, "</body>");
        Ok(())
    }

    /// A link's inertial and geoms, then its child links as nested bodies.
    fn write_link(&mut self, link_name: &str, depth: usize) -> Result<(), MjcfError> {
        let link = self
            .urdf
            .links
            .iter()
            .find(|l| l.name == link_name)
            .ok_or_else(|| self.missing("link", link_name))?;
        self.write_inertial(&link.inertial, depth);
        self.write_geoms(link, depth);
        let children: Vec<&urdf_rs::Joint> = self
            .urdf
            .joints
            .iter()
            .filter(|j| j.parent.link == link_name)
            .collect();
        for joint in children {
            let name = attr(&joint.child.link);
            let frame = pose_attrs(&joint.origin);
            self.line(depth, &format!(r#"<body name="{name}"{frame}>"#));
            self.write_joint(joint, depth + 1)?;
            self.write_link(&joint.child.link, depth + 1)?;
            self.line(depth, "</body>");
        }
        Ok(())
    }

    fn write_joint(&mut self, joint: &urdf_rs::Joint, depth: usize) -> Result<(), MjcfError> {
        let name = attr(&joint.name);
        let [x, y, z] = joint.axis.xyz.0;
        let (lower, upper) = (joint.limit.lower, joint.limit.upper);
        // The joint sits at the child body's origin (the URDF joint frame), with the
        // URDF's axis in that frame.
        let element = match joint.joint_type {
            JointType::Fixed => return Ok(()),
            JointType::Revolute => format!(
                r#"<joint name="{name}" type="hinge" axis="{x} {y} {z}" limited="true" range="{lower} {upper}"/>"#
            ),
            JointType::Continuous => {
                format!(r#"<joint name="{name}" type="hinge" axis="{x} {y} {z}" limited="false"/>"#)
            }
            JointType::Prismatic => format!(
                r#"<joint name="{name}" type="slide" axis="{x} {y} {z}" limited="true" range="{lower} {upper}"/>"#
            ),
            JointType::Spherical => format!(r#"<joint name="{name}" type="ball"/>"#),
            JointType::Floating | JointType::Planar => {
                return Err(MjcfError::UnsupportedJoint {
                    file: self.label.to_string(),
                    joint: joint.name.clone(),
                    kind: joint_type_name(&joint.joint_type),
                })
            }
        };
        self.qpos_joints.push(match joint.joint_type {
            JointType::Spherical => QposJoint::Ball,
            _ => QposJoint::Scalar(joint.name.clone()),
        });
        self.line(depth, &element);
        Ok(())
    }

    /// `<inertial>`: the URDF's centre of mass, frame, mass and inertia tensor (about the
    /// centre of mass, in the `<inertial><origin>` frame, as MJCF's `fullinertia` is).
    fn write_inertial(&mut self, inertial: &urdf_rs::Inertial, depth: usize) {
        // MJCF requires the position of the centre of mass, even at the origin.
        let [x, y, z] = inertial.origin.xyz.0;
        let frame = format!(
            r#" pos="{x} {y} {z}"{}"#,
            pose_attrs(&urdf_rs::Pose {
                xyz: urdf_rs::Vec3([0.0; 3]),
                rpy: inertial.origin.rpy,
            })
        );
        let m = inertial.mass.value;
        let i = &inertial.inertia;
        let tensor = if i.ixy == 0.0 && i.ixz == 0.0 && i.iyz == 0.0 {
            format!(r#"diaginertia="{} {} {}""#, i.ixx, i.iyy, i.izz)
        } else {
            format!(
                r#"fullinertia="{} {} {} {} {} {}""#,
                i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
            )
        };
        self.line(depth, &format!(r#"<inertial{frame} mass="{m}" {tensor}/>"#));
    }

    /// One geom per `<collision>` the rapier loader turns into a collider.
    fn write_geoms(&mut self, link: &urdf_rs::Link, depth: usize) {
        let f = self.friction();
        let mut names = HashSet::new();
        for (k, c) in link.collision.iter().enumerate() {
            let (kind, size) = match &c.geometry {
                Geometry::Box { size } => {
                    let [x, y, z] = size.0;
                    // The loader's stand-in for an empty <geometry>: no collider.
                    if x == 0.0 && y == 0.0 && z == 0.0 {
                        continue;
                    }
                    ("box", format!("{} {} {}", x / 2.0, y / 2.0, z / 2.0))
                }
                Geometry::Sphere { radius } => ("sphere", format!("{radius}")),
                // URDF cylinders and capsules lie along z like MJCF's; MJCF takes half
                // lengths (of the cylindrical part, for a capsule, as URDF gives it).
                Geometry::Cylinder { radius, length } => {
                    ("cylinder", format!("{radius} {}", length / 2.0))
                }
                Geometry::Capsule { radius, length } => {
                    ("capsule", format!("{radius} {}", length / 2.0))
                }
                // Refused by the URDF check before the export (docs/limits.md); should a
                // mesh get here, it is named in a comment rather than given a geom.
                Geometry::Mesh { filename, .. } => {
                    let text = comment_safe(&format!(
                        " collision mesh {filename} skipped: the rapier model has no mesh loader "
                    ));
                    self.line(depth, &format!("<!--{text}-->"));
                    continue;
                }
            };
            // Names must be unique among geoms; the URDF's collision names repeat from
            // link to link, so they are prefixed with the link's.
            let mut name = match c.name.as_deref() {
                Some(n) if !n.is_empty() => format!("{}/{n}", link.name),
                _ => format!("{}/{k}", link.name),
            };
            if !names.insert(name.clone()) {
                name = format!("{}/{k}", link.name);
                names.insert(name.clone());
            }
            let name = attr(&name);
            let frame = pose_attrs(&c.origin);
            self.line(
                depth,
                &format!(
                    r#"<geom name="{name}" type="{kind}" size="{size}"{frame} friction="{f}" condim="3" contype="0" conaffinity="{ROBOT_CONAFFINITY}"/>"#
                ),
            );
        }
    }

    /// The 16 servos in sensor order. rapier's ForceBased motor applies
    ///     τ = kp (q_target − q) + kd (v_target − q̇),  clamped to ±effort.
    /// A `<general>` actuator applies τ = gain·ctrl + bias with gain = gainprm[0] = kp and
    /// bias = biasprm[0] + biasprm[1] q + biasprm[2] q̇ = −kp q − kd q̇, clamped to
    /// forcerange: so ctrl = q_target + (kd/kp) v_target gives the same law exactly.
    /// (MuJoCo's `<position>` shortcut would fix the velocity target at zero.)
    fn write_actuators(&mut self) {
        let (kp, kd) = (self.params.motor_stiffness, self.params.motor_damping);
        self.line(1, "<actuator>");
        let joints: Vec<_> = self
            .robot
            .legs
            .iter()
            .flat_map(|l| [l.beta.clone(), l.alpha.clone()])
            .collect();
        for j in &joints {
            let name = attr(&j.name);
            let (e, v) = (j.effort, j.velocity);
            let note = comment_safe(&format!(
                " {}: effort limit {e} N m, velocity limit {v} rad/s ",
                j.name
            ));
            self.line(2, &format!("<!--{note}-->"));
            self.line(
                2,
                &format!(
                    r#"<general name="{name}" joint="{name}" gaintype="fixed" gainprm="{kp}" biastype="affine" biasprm="0 {} {}" ctrllimited="false" forcelimited="true" forcerange="{} {e}"/>"#,
                    -kp, -kd, -e
                ),
            );
        }
        self.line(1, "</actuator>");
    }

    /// `standing`: the root at `height`, level, every servo at its `11111111` angle and
    /// any other joint at zero; `ctrl` holds the servos there.
    fn write_keyframe(&mut self, height: f64) {
        let q = standing_radians();
        let names = self.robot.joint_names();
        let angle = |name: &str| names.iter().position(|n| *n == name).map_or(0.0, |i| q[i]);
        let mut qpos = format!("0 0 {height} 1 0 0 0");
        for j in &self.qpos_joints {
            match j {
                QposJoint::Scalar(name) => {
                    let _ = write!(qpos, " {}", angle(name));
                }
                QposJoint::Ball => qpos.push_str(" 1 0 0 0"),
            }
        }
        let ctrl: Vec<String> = q.iter().map(|a| a.to_string()).collect();
        self.line(1, "<keyframe>");
        self.line(
            2,
            &format!(
                r#"<key name="standing" qpos="{qpos}" ctrl="{}"/>"#,
                ctrl.join(" ")
            ),
        );
        self.line(1, "</keyframe>");
    }

    fn missing(&self, kind: &'static str, name: &str) -> MjcfError {
        MjcfError::Physics(PhysicsError::Missing {
            file: self.label.to_string(),
            kind,
            name: name.to_string(),
        })
    }

    fn line(&mut self, depth: usize, text: &str) {
        for _ in 0..depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }
}

/// The `11111111` joint angles, rad, sensor order.
fn standing_radians() -> [f64; gaitlab_core::action::N_JOINTS] {
    Command::STANDING.joint_angles_deg().map(f64::to_radians)
}

/// ` pos="x y z" quat="w x y z"` of a URDF `<origin>`, each left out when it is the
/// identity. URDF rpy is fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll),
/// nalgebra's `from_euler_angles(roll, pitch, yaw)`; MJCF quaternions are w first.
fn pose_attrs(pose: &urdf_rs::Pose) -> String {
    let mut s = String::new();
    let [x, y, z] = pose.xyz.0;
    if [x, y, z] != [0.0; 3] {
        let _ = write!(s, r#" pos="{x} {y} {z}""#);
    }
    let [roll, pitch, yaw] = pose.rpy.0;
    if [roll, pitch, yaw] != [0.0; 3] {
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let _ = write!(s, r#" quat="{} {} {} {}""#, q.w, q.i, q.j, q.k);
    }
    s
}

fn joint_type_name(t: &JointType) -> String {
    format!("{t:?}").to_lowercase()
}

/// Text for an XML attribute value in double quotes.
fn attr(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Text that may stand inside `<!-- -->`: XML forbids `--` there (a path or label may hold
/// one) and a `-` just before the closing `-->`.
fn comment_safe(text: &str) -> String {
    let mut s = text.to_string();
    while s.contains("--") {
        s = s.replace("--", "- -");
    }
    if s.ends_with('-') {
        s.push(' ');
    }
    s
}

#[cfg(test)]
mod tests;
