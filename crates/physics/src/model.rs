//! The rigid-body model of OCT1-b: rapier3d multibody loaded from the URDF, as a [`Body`].
//!
//! This module owns everything rapier: loading `models/oct1b.urdf` with rapier3d-urdf,
//! the ground, the servo-like execution of a command, and reading back what the episode
//! loop needs (measured joint angles, pose, real foot contacts, falls, the static
//! stability margin). No rapier type leaves it: the output is an [`Observation`] and a few
//! plain numbers (docs/decisions.md §7).
//!
//! A command is executed as the servos would: every joint's motor target moves from the
//! joint's present angle toward its Table 1 angle at the joint's URDF velocity limit, the
//! motor force is capped at the URDF effort limit, and the step ends when every joint is
//! within tolerance of its target and the body has come to rest, or when a time limit
//! passes. Nothing here reads a clock or a global RNG: the same inputs give a bit-identical
//! trajectory.
use std::path::Path;

use rand::RngCore;
use rapier3d::glamx::EulerRot;
use rapier3d::math::{Pose as RPose, Real, Rotation, Vector};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, JointAxesMask, JointAxis, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_urdf::{urdf_rs, UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use serde::Serialize;

use crate::error::PhysicsError;
use crate::overrides::Overrides;
use crate::params::PhysicsParams;
use crate::urdf_prep::{lump_fixed_leaves, parse_checked};
use gaitlab_core::action::{Command, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::support_margin;
/// Half extents of the ground box (m). Large enough that no trial walks off it (500
/// commands of a brisk tetrapod gait cover about 13 m); its top face is the plane z = 0.
const GROUND_HALF_EXTENT: Real = 50.0;
const GROUND_HALF_THICKNESS: Real = 0.5;

/// One actuated joint, in sensor order.
#[derive(Clone, Copy, Debug)]
struct JointInfo {
    /// Index into the loaded robot's joints, and into the URDF's.
    urdf_joint: usize,
    urdf_joint_index: usize,
    /// URDF velocity limit, rad/s (the effort limit is set on the motor once, in `new`).
    velocity: Real,
}

/// A live simulation: the rapier world and the handles into it.
struct World {
    pw: PhysicsWorld,
    ground: ColliderHandle,
    /// Rigid body of every link, in the loaded robot's link order.
    links: Vec<RigidBodyHandle>,
    /// Colliders of every link, same order.
    colliders: Vec<Vec<ColliderHandle>>,
    /// The foot sphere of each leg, leg order.
    feet: [ColliderHandle; N_LEGS],
    /// Multibody joint of each actuated joint, in sensor order (all in one multibody).
    joints: [MultibodyJointHandle; N_JOINTS],
    /// The multibody link id of each actuated joint, sensor order.
    link_ids: [usize; N_JOINTS],
}

/// Where the loaded robot's parts are: indices into the template's links and colliders.
#[derive(Clone, Debug)]
struct Layout {
    joints: [JointInfo; N_JOINTS],
    body_link: usize,
    /// (link, collider index within the link) of each foot sphere, leg order.
    feet: [(usize, usize); N_LEGS],
}

/// OCT1-b on flat ground, simulated with rapier3d.
pub struct PhysicsModel {
    params: PhysicsParams,
    label: String,
    /// The URDF as rapier objects; cloned into a fresh world on every reset, so that a
    /// reset forgets everything (warm-start caches included) and a trial depends only on
    /// its own inputs.
    template: UrdfRobot,
    layout: Layout,
    world: World,
    steps: u64,
    /// The configuration and pose the robot last stood stably in: where a fall puts it
    /// back (see [`Body::execute`]).
    stance: (Command, Pose),
    /// What the last executed command did (diagnostics for vetting).
    last: CommandOutcome,
}

/// What one executed command did to the physics model, beyond its [`Observation`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CommandOutcome {
    /// The robot physically fell (body on the ground, or tilted beyond `fall_tilt`)
    /// before it was set back.
    pub fell: bool,
    /// The configuration reached was not statically stable (fell, fewer than three feet
    /// in contact, or the centre of mass outside their polygon), so the robot was set back
    /// into its last stable stance.
    pub restored: bool,
    /// Largest roll or pitch of the body at the end of the command, before any reset, rad.
    pub tilt: f64,
    /// Simulated time the command took (until settled or the time limit), s.
    pub duration: f64,
}

impl PhysicsModel {
    /// Build the model from `urdf_xml` (labelled `source_label` in errors). `robot` gives
    /// the joint order, the effort and velocity limits and the names of the body and the
    /// legs; it is normally the spec read from the same file. The robot stands in
    /// `11111111` at the origin, not yet settled: call [`Body::reset`] before a trial.
    pub fn new(
        robot: &RobotSpec,
        urdf_xml: &str,
        source_label: &str,
        params: PhysicsParams,
    ) -> Result<Self, PhysicsError> {
        let urdf = parse_checked(urdf_xml, source_label)?;
        Self::from_urdf(robot, urdf, source_label, params)
    }

    /// The robot described by `urdf_xml` with `overrides` applied (`--set`): URDF-level
    /// ones (body mass, leg scale, joint limits) edit the parsed description, the others
    /// (friction, motor gains) replace the matching `params`. Returns the robot spec of the
    /// modified description with the model.
    pub fn with_overrides(
        urdf_xml: &str,
        source_label: &str,
        overrides: &Overrides,
        params: PhysicsParams,
    ) -> Result<(RobotSpec, Self), PhysicsError> {
        let mut urdf = parse_checked(urdf_xml, source_label)?;
        overrides.apply_to_urdf(&mut urdf)?;
        let robot = gaitlab_core::urdf::robot_spec(&urdf, source_label)?;
        let params = overrides.apply_to_physics(params);
        let model = Self::from_urdf(&robot, urdf, source_label, params)?;
        Ok((robot, model))
    }

    fn from_urdf(
        robot: &RobotSpec,
        mut urdf: urdf_rs::Robot,
        source_label: &str,
        params: PhysicsParams,
    ) -> Result<Self, PhysicsError> {
        params
            .validate()
            .map_err(|message| PhysicsError::Params { message })?;
        let label = source_label.to_string();
        // Each link of a multibody costs a mass-matrix update per solver substep, and
        // the mass matrix dominates the step: a link rigidly fixed to its parent (the
        // feet) is merged into it, as the robot spec does for its mass points.
        lump_fixed_leaves(&mut urdf);

        let friction = params.ground_friction as Real;
        let options = UrdfLoaderOptions {
            // The root must be free: the robot walks.
            make_roots_fixed: false,
            // Masses come from the <inertial> elements alone (colliders get density 0).
            apply_imported_mass_props: true,
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Average),
            // A resting robot must respond to new motor targets at once.
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        // No mesh format is enabled in rapier3d-urdf: a <mesh> collision gives no collider
        // (OCT1-b has none), so the mesh directory is never read.
        let mut template = UrdfRobot::from_robot(&urdf, options, Path::new("."));
        let layout = Layout::find(robot, &urdf, &mut template, &params, &label)?;
        // Every reset builds its world from this same template, so only this first build
        // can fail.
        let world =
            build_world(&template, &layout, &params).map_err(|joint| PhysicsError::NotATree {
                file: label.clone(),
                joint: urdf.joints[layout.joints[joint].urdf_joint_index]
                    .name
                    .clone(),
            })?;
        let mut model = PhysicsModel {
            params,
            label,
            template,
            layout,
            world,
            steps: 0,
            stance: (Command::STANDING, Pose::default()),
            last: CommandOutcome::default(),
        };
        model.place(&Command::STANDING, Pose::default())?;
        Ok(model)
    }

    /// The parameters in use.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// Roll, pitch (rad, Z-Y-X Euler angles of the body) and height (m, body origin above
    /// the ground plane).
    pub fn roll_pitch_height(&self) -> (f64, f64, f64) {
        let p = self.body_pose();
        let (_yaw, pitch, roll) = p.rotation.to_euler(EulerRot::ZYX);
        (roll as f64, pitch as f64, p.translation.z as f64)
    }

    /// Largest of |roll| and |pitch|, rad.
    fn tilt(&self) -> f64 {
        let (roll, pitch, _) = self.roll_pitch_height();
        roll.abs().max(pitch.abs())
    }

    /// Whether the body link touches the ground (a fall).
    pub fn body_touches_ground(&self) -> bool {
        let w = &self.world;
        w.colliders[self.layout.body_link]
            .iter()
            .any(|c| self.touches_ground(*c))
    }

    /// Whether the robot has fallen: its body touches the ground or is tilted more than
    /// `fall_tilt` (it lies on its lifted legs).
    pub fn fallen(&self) -> bool {
        let (roll, pitch, _) = self.roll_pitch_height();
        self.body_touches_ground() || roll.abs().max(pitch.abs()) > self.params.fall_tilt
    }

    /// Simulated time since the last reset began (its settling, and the settling after
    /// every set-back, included), s.
    pub fn sim_time(&self) -> f64 {
        self.steps as f64 * self.params.dt
    }

    /// Execute a command as the servos would and report the state the move ends in,
    /// without the set-back rule of [`Body::execute`]: a fallen robot stays where it fell
    /// (the stability cross-check looks at it). [`last_outcome`](Self::last_outcome)
    /// tells what happened; `restored` there says whether `execute` would set it back.
    pub fn move_to(&mut self, command: &Command) -> Result<Observation, PhysicsError> {
        let t0 = self.steps;
        self.run(command_radians(command), true, 0, true)?;
        let o = self.observe();
        self.last = CommandOutcome {
            fell: self.fallen(),
            restored: !o.stable,
            tilt: self.tilt(),
            duration: (self.steps - t0) as f64 * self.params.dt,
        };
        Ok(o)
    }

    /// What the last executed command did (falls, set-backs, tilt, duration).
    pub fn last_outcome(&self) -> CommandOutcome {
        self.last
    }

    /// Physics steps since the last reset began.
    pub fn steps_taken(&self) -> u64 {
        self.steps
    }

    /// Advance the simulation by `n` raw steps, motor targets unchanged (benchmarks,
    /// diagnostics).
    pub fn step_raw(&mut self, n: usize) {
        for _ in 0..n {
            self.step_once();
        }
    }

    /// Measured joint angles, rad, sensor order.
    pub fn joint_angles(&self) -> [f64; N_JOINTS] {
        self.measured().map(f64::from)
    }

    /// Whole-robot centre of mass (mass-weighted over all links) in the world frame, m.
    pub fn centre_of_mass(&self) -> [f64; 3] {
        let c = self.com();
        [c.x, c.y, c.z].map(f64::from)
    }

    /// Centres of the foot spheres in the world frame, m, leg order.
    pub fn foot_positions(&self) -> [[f64; 3]; N_LEGS] {
        self.world.feet.map(|c| {
            let t = self.world.pw.colliders[c].translation();
            [t.x, t.y, t.z].map(f64::from)
        })
    }

    /// Which feet touch the ground (real contacts only), in leg order.
    pub fn foot_contacts(&self) -> [bool; N_LEGS] {
        self.world.feet.map(|c| self.touches_ground(c))
    }

    /// Place the robot (see `place`) and let it settle. Placed at rest with the feet
    /// exactly on the ground, the robot passes the rest test at once; it is held long
    /// enough for the contacts to take its weight (and for an unstable stance to start
    /// tipping) before the test.
    fn settle_at(&mut self, command: &Command, pose: Pose) -> Result<Observation, PhysicsError> {
        self.place(command, pose)?;
        let hold = (self.params.min_settle_time / self.params.dt).ceil() as u64;
        self.run(command_radians(command), false, hold, false)?;
        Ok(self.observe())
    }

    /// A fresh world with the robot at `pose`, its joints at the command's angles and its
    /// lowest collider on the ground plane, motors holding; nothing settled yet.
    fn place(&mut self, command: &Command, pose: Pose) -> Result<(), PhysicsError> {
        self.world = build_world(&self.template, &self.layout, &self.params).map_err(|j| {
            PhysicsError::NotATree {
                file: self.label.clone(),
                joint: format!("#{j}"),
            }
        })?;
        let q = command_radians(command);
        let w = &mut self.world;
        let root = w.links[self.layout.body_link];
        let yaw = Rotation::from_rotation_z(pose.theta as Real);
        let at = |z: Real| RPose::from_parts(Vector::new(pose.x as Real, pose.y as Real, z), yaw);

        // rapier-urdf inserts multibodies at q = 0 (rapier issue #942): displace the
        // generalized coordinates to the command's angles, then forward kinematics moves
        // the links there.
        w.pw.bodies[root].set_position(at(0.0), false);
        if let Some((mb, _)) = w.pw.multibody_joints.get_mut(w.joints[0]) {
            let mut disp = vec![0.0; mb.ndofs()];
            for (&id, &qj) in w.link_ids.iter().zip(&q) {
                if let Some(link) = mb.link(id) {
                    disp[link.assembly_id()] = qj;
                }
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&w.pw.bodies, true);
            mb.update_rigid_bodies(&mut w.pw.bodies, true);
        }
        // Then lower (or raise) it so that its lowest collider rests on z = 0.
        let mut lowest = Real::INFINITY;
        for (link, colliders) in w.links.iter().zip(&w.colliders) {
            let body_pose = *w.pw.bodies[*link].position();
            for c in colliders {
                let co = &w.pw.colliders[*c];
                let local = co.position_wrt_parent().copied().unwrap_or(RPose::IDENTITY);
                lowest = lowest.min(co.shape().compute_aabb(&(body_pose * local)).mins.z);
            }
        }
        if lowest.is_finite() {
            w.pw.bodies[root].set_position(at(-lowest), false);
        }
        if let Some((mb, _)) = w.pw.multibody_joints.get_mut(w.joints[0]) {
            mb.forward_kinematics(&w.pw.bodies, true);
            mb.update_rigid_bodies(&mut w.pw.bodies, true);
        }
        for (j, &qj) in q.iter().enumerate() {
            self.set_motor(j, qj, 0.0);
        }
        Ok(())
    }

    fn set_motor(&mut self, j: usize, target: Real, velocity: Real) {
        let w = &mut self.world;
        if let Some((mb, id)) = w.pw.multibody_joints.get_mut(w.joints[j]) {
            if let Some(link) = mb.link_mut(id) {
                link.joint.data.set_motor(
                    JointAxis::AngX,
                    target,
                    velocity,
                    self.params.motor_stiffness as Real,
                    self.params.motor_damping as Real,
                );
            }
        }
    }

    fn step_once(&mut self) {
        self.world.pw.step();
        self.steps += 1;
    }

    /// Drive the motor targets toward `goal`, ramped from the present angles at the
    /// velocity limits when `ramp`, and step until every joint is within tolerance and the
    /// body is at rest (after at least `min_steps`), or the time limit. With `stop_on_fall`
    /// it also ends once the body tilts beyond `fall_stop_tilt`.
    fn run(
        &mut self,
        goal: [Real; N_JOINTS],
        ramp: bool,
        min_steps: u64,
        stop_on_fall: bool,
    ) -> Result<(), PhysicsError> {
        let dt = self.params.dt as Real;
        let max_steps = (self.params.max_command_time / self.params.dt).ceil() as u64;
        let mut target = if ramp { self.measured() } else { goal };
        for n in 1..=max_steps {
            let mut ramping = false;
            for j in 0..N_JOINTS {
                let speed = self.layout.joints[j].velocity;
                let d = goal[j] - target[j];
                // The servo profile: constant speed to the goal, then hold. The ramp's speed
                // is the motor's target velocity too, so the damping term does not drag.
                let vel = if d.abs() <= speed * dt {
                    target[j] = goal[j];
                    0.0
                } else {
                    ramping = true;
                    target[j] += speed * dt * d.signum();
                    speed * d.signum()
                };
                self.set_motor(j, target[j], vel);
            }
            self.step_once();
            if stop_on_fall && self.tilt() > self.params.fall_stop_tilt {
                break;
            }
            if !ramping && n >= min_steps && self.settled(&goal) {
                break;
            }
        }
        let p = self.body_pose();
        if !(p.translation.is_finite() && p.rotation.is_finite()) {
            return Err(PhysicsError::Diverged {
                file: self.label.clone(),
                time: self.sim_time(),
            });
        }
        Ok(())
    }

    /// At rest: the body is still and every joint is at its target, or the body is still
    /// and the robot has fallen (lying on its lifted legs loads them off their targets, so
    /// the joint test would hold a fallen robot to the time limit).
    fn settled(&self, goal: &[Real; N_JOINTS]) -> bool {
        let rb = &self.world.pw.bodies[self.world.links[self.layout.body_link]];
        let still = f64::from(rb.linvel().length()) < self.params.settle_linear_speed
            && f64::from(rb.angvel().length()) < self.params.settle_angular_speed;
        if !still {
            return false;
        }
        let tol = self.params.joint_tolerance as Real;
        let q = self.measured();
        q.iter().zip(goal).all(|(a, b)| (a - b).abs() <= tol) || self.fallen()
    }

    /// Measured joint angles, rad, sensor order.
    fn measured(&self) -> [Real; N_JOINTS] {
        let w = &self.world;
        let mut q = [0.0; N_JOINTS];
        if let Some((mb, _)) = w.pw.multibody_joints.get(w.joints[0]) {
            for (slot, &id) in q.iter_mut().zip(&w.link_ids) {
                // A revolute joint's angle is its angular-X generalized coordinate.
                if let Some(link) = mb.link(id) {
                    *slot = link.joint().coords()[3];
                }
            }
        }
        q
    }

    fn body_pose(&self) -> RPose {
        *self.world.pw.bodies[self.world.links[self.layout.body_link]].position()
    }

    fn com(&self) -> Vector {
        let mut mass = 0.0;
        let mut moment = Vector::ZERO;
        for h in &self.world.links {
            let rb = &self.world.pw.bodies[*h];
            mass += rb.mass();
            moment += rb.center_of_mass() * rb.mass();
        }
        moment / mass
    }

    /// A real contact between `collider` and the ground: a solver contact at most
    /// `contact_distance` apart. Rapier's own `has_any_active_contact` also counts the
    /// predictive contacts of a collider that is merely near the ground (docs/decisions.md §8).
    fn touches_ground(&self, collider: ColliderHandle) -> bool {
        let thr = self.params.contact_distance as Real;
        self.world
            .pw
            .narrow_phase
            .contact_pair(collider, self.world.ground)
            .is_some_and(|pair| {
                pair.solver_manifolds()
                    .iter()
                    .flat_map(|m| m.data.solver_contacts.iter())
                    .any(|s| s.dist <= thr)
            })
    }

    fn observe(&self) -> Observation {
        let mut joints_deg = [0.0; N_JOINTS];
        for (d, r) in joints_deg.iter_mut().zip(self.measured()) {
            *d = f64::from(r).to_degrees();
        }
        let p = self.body_pose();
        let (yaw, _, _) = p.rotation.to_euler(EulerRot::ZYX);
        let contacts = self.foot_contacts();
        let feet: Vec<(f64, f64)> = (0..N_LEGS)
            .filter(|&i| contacts[i])
            .map(|i| {
                // The sphere's centre is above its contact point on flat ground.
                let c = self.world.pw.colliders[self.world.feet[i]].translation();
                (f64::from(c.x), f64::from(c.y))
            })
            .collect();
        let com = self.com();
        let margin = if feet.len() >= 3 {
            support_margin(&feet, (f64::from(com.x), f64::from(com.y)))
        } else {
            None
        };
        let stable = !self.fallen() && margin.is_some_and(|m| m > 0.0);
        Observation {
            joints_deg,
            pose: Some(Pose {
                x: f64::from(p.translation.x),
                y: f64::from(p.translation.y),
                theta: f64::from(yaw),
            }),
            contacts,
            stable,
            margin,
        }
    }
}

impl Body for PhysicsModel {
    type Error = PhysicsError;

    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, Self::Error> {
        self.steps = 0;
        let o = self.settle_at(command, pose)?;
        self.stance = (*command, o.pose.unwrap_or(pose));
        self.last = CommandOutcome::default();
        Ok(o)
    }

    /// Execute the command as the servos would. If the configuration reached is not
    /// statically stable, the robot is set back, as a handler would pick it up after a
    /// fall: at the pose it stood in before the command, in the configuration it had,
    /// settled. The observation then reports that stance with `stable = false` and the
    /// margin of the configuration that failed. This is the boat model's rule ("the body
    /// does not move and the legs return to the previous configuration"), so the
    /// classifier system sees a fall the same way on both models; without it a tipped
    /// OCT1-b lies on its lifted legs and no later command can right it.
    fn execute(
        &mut self,
        command: &Command,
        _rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error> {
        let o = self.move_to(command)?;
        if o.stable {
            self.stance = (*command, o.pose.unwrap_or_default());
            return Ok(o);
        }
        let (before, at) = self.stance;
        let back = self.settle_at(&before, at)?;
        Ok(Observation {
            stable: false,
            margin: o.margin,
            ..back
        })
    }
}

impl Layout {
    /// Find the robot spec's joints, body and feet in the loaded robot, and configure the
    /// joint motors of the template.
    fn find(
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

/// Table 1 angles of a command in radians, sensor order.
fn command_radians(command: &Command) -> [Real; N_JOINTS] {
    command.joint_angles_deg().map(|d| d.to_radians() as Real)
}

/// A fresh world: the ground and the robot at q = 0 at the origin. Fails (with the
/// sensor index of the joint) if an actuated joint did not become a multibody joint.
fn build_world(
    template: &UrdfRobot,
    layout: &Layout,
    params: &PhysicsParams,
) -> Result<World, usize> {
    let mut pw = PhysicsWorld {
        // URDF is Z-up; rapier's default gravity is −Y.
        gravity: Vector::new(0.0, 0.0, -9.81),
        ..PhysicsWorld::default()
    };
    let ip = &mut pw.integration_parameters;
    ip.dt = params.dt as Real;
    ip.num_solver_iterations = params.solver_iterations;
    ip.num_internal_pgs_iterations = params.pgs_iterations;
    // Recycled contacts keep their `dist` from the last full update: a resting foot's
    // distance would freeze and the contact filter read stale values (docs/decisions.md §8).
    ip.contact_recycling = false;
    ip.normalized_prediction_distance = params.prediction_distance as Real;

    let ground_body = pw.bodies.insert(RigidBodyBuilder::fixed());
    let ground = pw.colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            GROUND_HALF_EXTENT,
            GROUND_HALF_EXTENT,
            GROUND_HALF_THICKNESS,
        )
        .translation(Vector::new(0.0, 0.0, -GROUND_HALF_THICKNESS))
        .friction(params.ground_friction as Real)
        .friction_combine_rule(CoefficientCombineRule::Average),
        ground_body,
        &mut pw.bodies,
    );

    // Self-contacts off: each coxa box sits flush against the body's side and each femur
    // against its coxa, so the links of a leg and the body touch at every hip by
    // construction, and adjacent legs never cross at Table 1 angles (URDF header).
    // Contacts among the robot's own links would only add spurious forces and solver work.
    let handles = template.clone().insert_using_multibody_joints(
        &mut pw.bodies,
        &mut pw.colliders,
        &mut pw.multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let links = handles.links.iter().map(|l| l.body).collect();
    let colliders: Vec<Vec<ColliderHandle>> = handles
        .links
        .iter()
        .map(|l| l.colliders.iter().map(|c| c.handle).collect())
        .collect();
    let feet = layout.feet.map(|(l, c)| colliders[l][c]);
    // The actuated joints must all be links of one multibody (the body's): `measured` and
    // `place` address them through the first one's.
    let mut joints = Vec::with_capacity(N_JOINTS);
    let mut link_ids = [0; N_JOINTS];
    let mut first = None;
    for (j, info) in layout.joints.iter().enumerate() {
        let handle = handles.joints[info.urdf_joint].joint.ok_or(j)?;
        let (mb, id) = pw.multibody_joints.get(handle).ok_or(j)?;
        let mb: *const _ = mb;
        if *first.get_or_insert(mb) != mb {
            return Err(j);
        }
        joints.push(handle);
        link_ids[j] = id;
    }
    let joints = joints.try_into().map_err(|_| 0usize)?;
    Ok(World {
        pw,
        ground,
        links,
        colliders,
        feet,
        joints,
        link_ids,
    })
}
