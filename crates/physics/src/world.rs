//! A fresh rapier world with OCT1-b in it, and the handles into it: the ground, the
//! robot's links, colliders, feet and actuated joints, in either joint formulation
//! (`PhysicsParams::joints`, docs/physics.md "Convergence"). The model (`model.rs`)
//! drives it; this file knows how the robot is laid out and how each formulation reads
//! a joint angle, sets a motor and places the robot.
//!
//! Multibody joints (reduced coordinates) keep the tree exact: a joint can only turn
//! about its axis. Impulse joints make each link a free rigid body held to its parent
//! by constraints that the solver enforces only as well as its iterations allow; the
//! convergence study measures what that costs.
use rapier3d::math::{Pose as RPose, Real, Vector};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, Group, ImpulseJointHandle,
    InteractionGroups, InteractionTestMode, JointAxesMask, JointAxis, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_urdf::{urdf_rs, UrdfMultibodyOptions, UrdfRobot};

use crate::error::PhysicsError;
use crate::params::{JointModel, PhysicsParams};
use gaitlab_core::action::{N_JOINTS, N_LEGS};
use gaitlab_core::robot::RobotSpec;

/// Half extents of the ground box (m). Large enough that no trial walks off it (500
/// commands of a brisk tetrapod gait cover about 13 m); its top face is the plane z = 0.
const GROUND_HALF_EXTENT: Real = 50.0;
const GROUND_HALF_THICKNESS: Real = 0.5;

/// Collision groups for impulse joints: the robot's colliders meet the ground only.
/// (The multibody disables its self-contacts itself.)
const ROBOT: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
const GROUND: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// One actuated joint, in sensor order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct JointInfo {
    /// Index into the loaded robot's joints, and into the URDF's.
    pub(crate) urdf_joint: usize,
    pub(crate) urdf_joint_index: usize,
    /// URDF velocity limit, rad/s (the effort limit is set on the motor once, in `find`).
    pub(crate) velocity: Real,
}

/// The actuated joints of a world, in sensor order.
enum Joints {
    /// All links of the body's one multibody, with their multibody link ids.
    Multibody {
        handles: [MultibodyJointHandle; N_JOINTS],
        link_ids: [usize; N_JOINTS],
    },
    Impulse {
        handles: [ImpulseJointHandle; N_JOINTS],
    },
}

/// A live simulation: the rapier world and the handles into it.
pub(crate) struct World {
    pub(crate) pw: PhysicsWorld,
    pub(crate) ground: ColliderHandle,
    /// Rigid body of every link, in the loaded robot's link order.
    pub(crate) links: Vec<RigidBodyHandle>,
    /// Colliders of every link, same order.
    pub(crate) colliders: Vec<Vec<ColliderHandle>>,
    /// The foot sphere of each leg, leg order.
    pub(crate) feet: [ColliderHandle; N_LEGS],
    joints: Joints,
}

/// Where the loaded robot's parts are: indices into the template's links and colliders.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub(crate) joints: [JointInfo; N_JOINTS],
    pub(crate) body_link: usize,
    /// (link, collider index within the link) of each foot sphere, leg order.
    pub(crate) feet: [(usize, usize); N_LEGS],
}

impl World {
    /// Measured joint angles, rad, sensor order.
    pub(crate) fn measured(&self) -> [Real; N_JOINTS] {
        let mut q = [0.0; N_JOINTS];
        match &self.joints {
            Joints::Multibody { handles, link_ids } => {
                if let Some((mb, _)) = self.pw.multibody_joints.get(handles[0]) {
                    for (slot, &id) in q.iter_mut().zip(link_ids) {
                        // A revolute joint's angle is its angular-X generalized coordinate.
                        if let Some(link) = mb.link(id) {
                            *slot = link.joint().coords()[3];
                        }
                    }
                }
            }
            Joints::Impulse { handles } => {
                for (slot, h) in q.iter_mut().zip(handles) {
                    if let Some(j) = self.pw.impulse_joints.get(*h) {
                        let r1 = *self.pw.bodies[j.body1()].rotation();
                        let r2 = *self.pw.bodies[j.body2()].rotation();
                        *slot = revolute_angle(
                            r1 * j.data.local_frame1.rotation,
                            r2 * j.data.local_frame2.rotation,
                        );
                    }
                }
            }
        }
        q
    }

    /// Point joint `j`'s motor at `target` (rad) moving at `velocity` (rad/s).
    pub(crate) fn set_motor(&mut self, j: usize, target: Real, velocity: Real, kp: Real, kd: Real) {
        match &self.joints {
            Joints::Multibody { handles, .. } => {
                if let Some((mb, id)) = self.pw.multibody_joints.get_mut(handles[j]) {
                    if let Some(link) = mb.link_mut(id) {
                        link.joint
                            .data
                            .set_motor(JointAxis::AngX, target, velocity, kp, kd);
                    }
                }
            }
            Joints::Impulse { handles } => {
                if let Some(joint) = self.pw.impulse_joints.get_mut(handles[j], false) {
                    joint
                        .data
                        .set_motor(JointAxis::AngX, target, velocity, kp, kd);
                }
            }
        }
    }

    /// Pose every link at its joint angles `q` (sensor order), with the body at `at`
    /// lowered (or raised) so that the lowest collider rests on z = 0. Only a multibody
    /// has the forward kinematics for this; an impulse world copies the poses from one
    /// (`copy_link_poses`).
    pub(crate) fn pose_multibody(&mut self, body_link: usize, q: &[Real; N_JOINTS], at: RPose) {
        let Joints::Multibody { handles, link_ids } = &self.joints else {
            return;
        };
        let (handles, link_ids) = (*handles, *link_ids);
        let root = self.links[body_link];
        // rapier-urdf inserts multibodies at q = 0 (rapier issue #942): displace the
        // generalized coordinates to the command's angles, then forward kinematics moves
        // the links there.
        self.pw.bodies[root].set_position(at, false);
        if let Some((mb, _)) = self.pw.multibody_joints.get_mut(handles[0]) {
            let mut disp = vec![0.0; mb.ndofs()];
            for (&id, &qj) in link_ids.iter().zip(q) {
                if let Some(link) = mb.link(id) {
                    disp[link.assembly_id()] = qj;
                }
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&self.pw.bodies, true);
            mb.update_rigid_bodies(&mut self.pw.bodies, true);
        }
        // Then lower (or raise) it so that its lowest collider rests on z = 0.
        let mut lowest = Real::INFINITY;
        for (link, colliders) in self.links.iter().zip(&self.colliders) {
            let body_pose = *self.pw.bodies[*link].position();
            for c in colliders {
                let co = &self.pw.colliders[*c];
                let local = co.position_wrt_parent().copied().unwrap_or(RPose::IDENTITY);
                lowest = lowest.min(co.shape().compute_aabb(&(body_pose * local)).mins.z);
            }
        }
        if lowest.is_finite() {
            let mut lowered = at;
            lowered.translation.z -= lowest;
            self.pw.bodies[root].set_position(lowered, false);
        }
        if let Some((mb, _)) = self.pw.multibody_joints.get_mut(handles[0]) {
            mb.forward_kinematics(&self.pw.bodies, true);
            mb.update_rigid_bodies(&mut self.pw.bodies, true);
        }
    }

    /// Give every link of this world the pose it has in `from` (same template), at rest.
    pub(crate) fn copy_link_poses(&mut self, from: &World) {
        for (to, src) in self.links.iter().zip(&from.links) {
            let pose = *from.pw.bodies[*src].position();
            let rb = &mut self.pw.bodies[*to];
            rb.set_position(pose, false);
            rb.set_linvel(Vector::ZERO, false);
            rb.set_angvel(Vector::ZERO, false);
        }
    }
}

/// Angle about the common X axis from joint frame 1 to joint frame 2 (world rotations),
/// in [−π, π]: rapier's `RevoluteJoint::angle`, which the generic joint lacks.
fn revolute_angle(frame1: rapier3d::math::Rotation, frame2: rapier3d::math::Rotation) -> Real {
    let err = frame1.inverse() * frame2;
    let half = err.x.clamp(-1.0, 1.0).asin() * 2.0;
    if frame1.dot(frame2) < 0.0 {
        -half
    } else {
        half
    }
}

impl Layout {
    /// Find the robot spec's joints, body and feet in the loaded robot, and configure the
    /// joint motors of the template.
    pub(crate) fn find(
        robot: &RobotSpec,
        urdf: &urdf_rs::Robot,
        template: &mut UrdfRobot,
        params: &PhysicsParams,
        label: &str,
    ) -> Result<Self, PhysicsError> {
        let body_link = link_index(urdf, template, &robot.body_link, label)?;
        let feet = find_feet(robot, urdf, template, label)?;
        let joints = find_joints(robot, urdf, template, params, label)?;
        Ok(Layout {
            joints,
            body_link,
            feet,
        })
    }
}

/// A link or joint of the spec that the loaded robot lacks.
fn missing(label: &str, kind: &'static str, name: &str) -> PhysicsError {
    PhysicsError::Missing {
        file: label.to_string(),
        kind,
        name: name.to_string(),
    }
}

/// Index in the template of the link named `name` in the URDF.
fn link_index(
    urdf: &urdf_rs::Robot,
    template: &UrdfRobot,
    name: &str,
    label: &str,
) -> Result<usize, PhysicsError> {
    template
        .links
        .iter()
        .position(|l| urdf.links[l.urdf_link_index].name == name)
        .ok_or_else(|| missing(label, "link", name))
}

/// (link, collider index within the link) of each leg's foot sphere, leg order.
fn find_feet(
    robot: &RobotSpec,
    urdf: &urdf_rs::Robot,
    template: &UrdfRobot,
    label: &str,
) -> Result<[(usize, usize); N_LEGS], PhysicsError> {
    let mut feet = [(0, 0); N_LEGS];
    for (slot, leg) in feet.iter_mut().zip(&robot.legs) {
        // After lumping, the foot sphere is a collider of the alpha joint's child link,
        // at the foot centre of the spec (which lumps the same way).
        let leg_link = urdf
            .joints
            .iter()
            .find(|j| j.name == leg.alpha.name)
            .map(|j| j.child.link.clone())
            .ok_or_else(|| missing(label, "joint", &leg.alpha.name))?;
        let li = link_index(urdf, template, &leg_link, label)?;
        let centre = Vector::new(
            leg.foot_centre.x as Real,
            leg.foot_centre.y as Real,
            leg.foot_centre.z as Real,
        );
        let ci = template.links[li]
            .colliders
            .iter()
            .position(|c| {
                let co = &c.collider;
                // Not yet attached to a body: its position is the one in the link frame.
                let at = co
                    .position_wrt_parent()
                    .unwrap_or(co.position())
                    .translation;
                co.shape()
                    .as_ball()
                    .is_some_and(|b| (f64::from(b.radius) - leg.foot_radius).abs() < FOOT_MATCH)
                    && f64::from((at - centre).length()) < FOOT_MATCH
            })
            .ok_or_else(|| PhysicsError::NoFootSphere {
                file: label.to_string(),
                link: leg_link.clone(),
            })?;
        *slot = (li, ci);
    }
    Ok(feet)
}

/// Each actuated joint of the spec in the template, sensor order, its motor configured.
fn find_joints(
    robot: &RobotSpec,
    urdf: &urdf_rs::Robot,
    template: &mut UrdfRobot,
    params: &PhysicsParams,
    label: &str,
) -> Result<[JointInfo; N_JOINTS], PhysicsError> {
    let mut joints = [JointInfo {
        urdf_joint: 0,
        urdf_joint_index: 0,
        velocity: 0.0,
    }; N_JOINTS];
    let specs = robot.legs.iter().flat_map(|l| [&l.beta, &l.alpha]);
    for (info, spec) in joints.iter_mut().zip(specs) {
        let urdf_joint = template
            .joints
            .iter()
            .position(|j| urdf.joints[j.urdf_joint_index].name == spec.name)
            .ok_or_else(|| missing(label, "joint", &spec.name))?;
        let joint = &mut template.joints[urdf_joint].joint;
        if joint.locked_axes != JointAxesMask::LOCKED_REVOLUTE_AXES {
            return Err(PhysicsError::NotRevolute {
                file: label.to_string(),
                joint: spec.name.clone(),
            });
        }
        // The loader ignores limit.effort and limit.velocity: the effort caps the motor
        // force here, the velocity limit paces the target ramp in `run`. ForceBased:
        // stiffness and damping are absolute gains (N·m/rad, N·m·s/rad) whatever the
        // link inertia, like a servo's position loop.
        joint
            .set_motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .set_motor_position(
                JointAxis::AngX,
                0.0,
                params.motor_stiffness as Real,
                params.motor_damping as Real,
            )
            .set_motor_max_force(JointAxis::AngX, spec.effort as Real);
        *info = JointInfo {
            urdf_joint,
            urdf_joint_index: template.joints[urdf_joint].urdf_joint_index,
            velocity: spec.velocity as Real,
        };
    }
    Ok(joints)
}

/// How closely (m) a collider must match the spec's foot sphere (radius and centre); the
/// loader works in f32.
const FOOT_MATCH: f64 = 1e-5;

/// A fresh world: the ground and the robot at q = 0 at the origin, its actuated joints
/// in the formulation `joints`. Fails (with the sensor index of the joint) if an
/// actuated joint did not become a joint of the body's multibody.
pub(crate) fn build_world(
    template: &UrdfRobot,
    layout: &Layout,
    params: &PhysicsParams,
    joints: JointModel,
) -> Result<World, usize> {
    let mut pw = PhysicsWorld {
        // URDF is Z-up; rapier's default gravity is −Y.
        gravity: Vector::new(0.0, 0.0, -9.81),
        ..PhysicsWorld::default()
    };
    let ip = &mut pw.integration_parameters;
    // Each step of `dt` runs as `solver_iterations` rapier steps of one substep each, so
    // that the model can move the servo ramp's targets at every substep (model.rs `run`).
    ip.dt = (params.dt / params.solver_iterations as f64) as Real;
    ip.num_solver_iterations = 1;
    ip.num_internal_pgs_iterations = params.pgs_iterations;
    // Recycled contacts keep their `dist` from the last full update: a resting foot's
    // distance would freeze and the contact filter read stale values (docs/decisions.md §8).
    ip.contact_recycling = false;
    ip.normalized_prediction_distance = params.prediction_distance as Real;

    let ground_body = pw.bodies.insert(RigidBodyBuilder::fixed());
    let mut ground_builder = ColliderBuilder::cuboid(
        GROUND_HALF_EXTENT,
        GROUND_HALF_EXTENT,
        GROUND_HALF_THICKNESS,
    )
    .translation(Vector::new(0.0, 0.0, -GROUND_HALF_THICKNESS))
    .friction(params.ground_friction as Real)
    .friction_combine_rule(CoefficientCombineRule::Average);
    if joints == JointModel::Impulse {
        ground_builder = ground_builder.collision_groups(GROUND);
    }
    let ground = pw
        .colliders
        .insert_with_parent(ground_builder, ground_body, &mut pw.bodies);

    let (links, colliders, handles) = match joints {
        JointModel::Multibody => {
            // Self-contacts off: each coxa box sits flush against the body's side and each
            // femur against its coxa, so the links of a leg and the body touch at every
            // hip by construction, and adjacent legs never cross at Table 1 angles (URDF
            // header). Contacts among the robot's own links would only add spurious
            // forces and solver work.
            let handles = template.clone().insert_using_multibody_joints(
                &mut pw.bodies,
                &mut pw.colliders,
                &mut pw.multibody_joints,
                UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
            );
            let (links, colliders) = link_handles(&handles.links);
            // The actuated joints must all be links of one multibody (the body's):
            // `measured` and `pose_multibody` address them through the first one's.
            let mut found = Vec::with_capacity(N_JOINTS);
            let mut link_ids = [0; N_JOINTS];
            let mut first = None;
            for (j, info) in layout.joints.iter().enumerate() {
                let handle = handles.joints[info.urdf_joint].joint.ok_or(j)?;
                let (mb, id) = pw.multibody_joints.get(handle).ok_or(j)?;
                let mb: *const _ = mb;
                if *first.get_or_insert(mb) != mb {
                    return Err(j);
                }
                found.push(handle);
                link_ids[j] = id;
            }
            let handles = found.try_into().map_err(|_| 0usize)?;
            (links, colliders, Joints::Multibody { handles, link_ids })
        }
        JointModel::Impulse => {
            let handles = template.clone().insert_using_impulse_joints(
                &mut pw.bodies,
                &mut pw.colliders,
                &mut pw.impulse_joints,
            );
            let (links, colliders) = link_handles(&handles.links);
            // The same rule as the multibody's: the robot touches the ground only.
            for c in colliders.iter().flatten() {
                pw.colliders[*c].set_collision_groups(ROBOT);
            }
            let handles = layout
                .joints
                .map(|info| handles.joints[info.urdf_joint].joint);
            (links, colliders, Joints::Impulse { handles })
        }
    };
    let feet = layout.feet.map(|(l, c)| colliders[l][c]);
    Ok(World {
        pw,
        ground,
        links,
        colliders,
        feet,
        joints: handles,
    })
}

/// The rigid body and the colliders of every link, in link order.
fn link_handles(
    links: &[rapier3d_urdf::UrdfLinkHandle],
) -> (Vec<RigidBodyHandle>, Vec<Vec<ColliderHandle>>) {
    let bodies = links.iter().map(|l| l.body).collect();
    let colliders = links
        .iter()
        .map(|l| l.colliders.iter().map(|c| c.handle).collect())
        .collect();
    (bodies, colliders)
}
