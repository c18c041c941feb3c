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

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rand::RngCore;
use rapier3d::glamx::EulerRot;
use rapier3d::math::{Pose as RPose, Real, Rotation, Vector};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, JointAxesMask, JointAxis, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_urdf::{urdf_rs, UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use serde::{Deserialize, Serialize};

use crate::overrides::{OverrideError, Overrides};
use gaitlab_core::action::{Command, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::support_margin;
use gaitlab_core::urdf::UrdfError;

/// Half extents of the ground box (m). Large enough that no trial walks off it (500
/// commands of a brisk tetrapod gait cover about 13 m); its top face is the plane z = 0.
const GROUND_HALF_EXTENT: Real = 50.0;
const GROUND_HALF_THICKNESS: Real = 0.5;

/// Parameters of the physics model. Every field has a default; a TOML table may give
/// any subset of them.
///
/// The step defaults (100 Hz, one solver iteration of four Gauss-Seidel sweeps) were
/// chosen by profiling: the multibody mass matrix, rebuilt once per solver iteration, is
/// more than half the cost of a step, so what counts is iterations per simulated second.
/// Against a 200 Hz reference, 100 Hz changes the verdict of 13 of 2 000 commands placed
/// statically and 28 executed from standing; 50 Hz, at half the cost, changes 45 and 29.
/// Example 1 moves the body 7.57 cm at 100 Hz (7.25 at 50 Hz, 7.65 at 400 Hz), Example 2
/// turns it −19.1° (−20.3°, −19.8°). So 100 Hz stays the default, and `dt = 0.02` is
/// the documented fast setting (docs/physics.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
    /// Physics time step, s. Default 0.01 s (100 Hz); 0.02 s halves the cost of a trial
    /// at some loss of fidelity in settling (see above).
    pub dt: f64,
    /// Constraint solver iterations (substeps) per step, rapier's `num_solver_iterations`.
    /// Default 1. Each one rebuilds the multibody's mass matrix.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel sweeps within each solver iteration, rapier's
    /// `num_internal_pgs_iterations`. Default 4: cheap, and with 1 the body never comes to
    /// rest (it creeps at ~1 cm/s) and a symmetric gait drifts sideways.
    pub pgs_iterations: usize,
    /// Coulomb friction coefficient between the robot (every collider, the feet in
    /// practice) and the ground, dimensionless. Default 0.8 (rubber foot on linoleum,
    /// the paper's floor).
    pub ground_friction: f64,
    /// Position gain of the joint motors (ForceBased: an absolute gain), N·m/rad.
    /// Default 1000: a joint holds its target within 0.001 rad under the robot's weight,
    /// and follows a 5 rad/s ramp one step behind (0.05 rad at 100 Hz).
    pub motor_stiffness: f64,
    /// Velocity gain of the joint motors, N·m·s/rad. Default 5.
    pub motor_damping: f64,
    /// A joint has reached its target when it is within this angle of it, rad.
    /// Default 0.01 rad (0.57°).
    pub joint_tolerance: f64,
    /// The body has settled when its linear speed is below this, m/s. Default 0.005 m/s.
    pub settle_linear_speed: f64,
    /// ... and its angular speed below this, rad/s. Default 0.05 rad/s. Looser thresholds
    /// end a step while the body still rocks on its feet, with feet momentarily off the
    /// ground.
    pub settle_angular_speed: f64,
    /// Longest simulated time one command (or the settling after a reset) may take, s.
    /// Default 1.0 s; a Table 1 move takes 0.16 s at 5 rad/s, a stable step has usually
    /// settled by 0.5 s, getting up after a fall can take most of a second.
    pub max_command_time: f64,
    /// After a reset the robot is held at least this long before the rest test, s.
    /// Default 0.1 s: placed at rest with its feet exactly on the ground, it would pass
    /// the test at once, before the contacts take its weight.
    pub min_settle_time: f64,
    /// A foot (or the body) touches the ground when a solver contact between them is at
    /// most this far apart, m (negative is penetration). Filters rapier's predictive
    /// contacts, which exist up to `prediction_distance` ahead. Default 0.001 m; a resting
    /// foot sits at about −0.0001 m.
    pub contact_distance: f64,
    /// Rapier generates predictive (speculative) contacts between colliders closer than
    /// this, m. Default 0.005 m. Rapier's default, 0.02 m, is sized for human-scale scenes:
    /// here it keeps 32 contacts alive between the tibias (1 cm above the ground, inside
    /// the foot spheres' shadow, never touching) and the ground, a quarter of the step.
    pub prediction_distance: f64,
    /// The robot has fallen when its body is tilted (roll or pitch) more than this, rad,
    /// even if the body box is clear of the ground. Default 0.1 rad (5.7°). A lifted foot
    /// hangs only 9 cm up, so a tipping OCT1-b lands on its lifted legs (at 0.2 rad or
    /// more) before its body touches; a stable stance stays level within 0.03 rad.
    pub fall_tilt: f64,
    /// A move ends early once the body is tilted more than this, rad: the robot is
    /// falling, the verdict cannot change, and simulating the fall to rest would be most
    /// of the cost of a trial full of falls. Default 0.2 rad (11.5°), where a tipping
    /// OCT1-b lands on its lifted legs; no move that tilts this far ends upright (checked
    /// on the 2 000-command cross-check executed from standing: identical verdicts).
    pub fall_stop_tilt: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            dt: 0.01,
            solver_iterations: 1,
            pgs_iterations: 4,
            ground_friction: 0.8,
            motor_stiffness: 1000.0,
            motor_damping: 5.0,
            joint_tolerance: 0.01,
            settle_linear_speed: 0.005,
            settle_angular_speed: 0.05,
            max_command_time: 1.0,
            min_settle_time: 0.1,
            contact_distance: 1e-3,
            prediction_distance: 0.005,
            fall_tilt: 0.1,
            fall_stop_tilt: 0.35,
        }
    }
}

impl PhysicsParams {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("dt", self.dt),
            ("motor_stiffness", self.motor_stiffness),
            ("joint_tolerance", self.joint_tolerance),
            ("settle_linear_speed", self.settle_linear_speed),
            ("settle_angular_speed", self.settle_angular_speed),
            ("max_command_time", self.max_command_time),
            ("prediction_distance", self.prediction_distance),
            ("fall_tilt", self.fall_tilt),
            ("fall_stop_tilt", self.fall_stop_tilt),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "physics.{name} must be a finite number > 0, got {v}"
                ));
            }
        }
        for (name, v) in [
            ("ground_friction", self.ground_friction),
            ("motor_damping", self.motor_damping),
            ("min_settle_time", self.min_settle_time),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "physics.{name} must be a finite number >= 0, got {v}"
                ));
            }
        }
        if !self.contact_distance.is_finite() {
            return Err(format!(
                "physics.contact_distance must be finite, got {}",
                self.contact_distance
            ));
        }
        if self.fall_stop_tilt < self.fall_tilt {
            return Err(format!(
                "physics.fall_stop_tilt ({}) must be at least physics.fall_tilt ({})",
                self.fall_stop_tilt, self.fall_tilt
            ));
        }
        for (name, v) in [
            ("solver_iterations", self.solver_iterations),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if v == 0 {
                return Err(format!("physics.{name} must be >= 1, got 0"));
            }
        }
        // A step longer than a command, or so short that a command needs billions of
        // steps, is a typo.
        let steps = self.max_command_time.max(self.min_settle_time) / self.dt;
        if !(1.0..=1e7).contains(&steps) {
            return Err(format!(
                "physics.dt ({} s) must be between 1e-7 times and once physics.max_command_time ({} s)",
                self.dt, self.max_command_time
            ));
        }
        Ok(())
    }
}

/// Why the physics model could not be built or run. `file` is the path or label of the URDF.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    #[error("invalid physics parameters: {message}")]
    Params { message: String },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error(transparent)]
    Override(#[from] OverrideError),
    #[error("{file}: the rapier URDF loader rejected it: {message}")]
    Loader { file: String, message: String },
    #[error("{file}: {kind} `{name}` of the robot spec is not in the URDF loaded by rapier")]
    Missing {
        file: String,
        kind: &'static str,
        name: String,
    },
    #[error("{file}: link `{link}` has no sphere collider at the robot spec's foot centre")]
    NoFootSphere { file: String, link: String },
    #[error(
        "{file}: joint `{joint}` is not a one-degree-of-freedom joint in the rapier multibody"
    )]
    NotRevolute { file: String, joint: String },
    #[error("{file}: joint `{joint}` does not fit in one tree-shaped multibody")]
    NotATree { file: String, joint: String },
    #[error("{file}: the simulation diverged (non-finite state) at t = {time} s")]
    Diverged { file: String, time: f64 },
}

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
        let missing = |kind: &'static str, name: &str| PhysicsError::Missing {
            file: label.to_string(),
            kind,
            name: name.to_string(),
        };
        let link_index = |template: &UrdfRobot, name: &str| {
            template
                .links
                .iter()
                .position(|l| urdf.links[l.urdf_link_index].name == name)
                .ok_or_else(|| missing("link", name))
        };
        let body_link = link_index(template, &robot.body_link)?;

        let mut feet = [(0, 0); N_LEGS];
        for (slot, leg) in feet.iter_mut().zip(&robot.legs) {
            // After lumping, the foot sphere is a collider of the alpha joint's child link,
            // at the foot centre of the spec (which lumps the same way).
            let leg_link = urdf
                .joints
                .iter()
                .find(|j| j.name == leg.alpha.name)
                .map(|j| j.child.link.clone())
                .ok_or_else(|| missing("joint", &leg.alpha.name))?;
            let li = link_index(template, &leg_link)?;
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
                .ok_or_else(|| missing("joint", &spec.name))?;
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
        Ok(Layout {
            joints,
            body_link,
            feet,
        })
    }
}

/// Parse URDF text for rapier, after gaitlab's own adapter has checked it: the adapter
/// checks what rapier's loader does not (every link has a valid <inertial>, the links
/// form one tree) and names the element at fault.
fn parse_checked(urdf_xml: &str, source_label: &str) -> Result<urdf_rs::Robot, PhysicsError> {
    gaitlab_core::urdf::robot_from_str(urdf_xml, source_label)?;
    urdf_rs::read_from_string(urdf_xml).map_err(|e| PhysicsError::Loader {
        file: source_label.to_string(),
        message: e.to_string(),
    })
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

/// Merge every link attached to its parent by a fixed joint and with no children of its
/// own into the parent: mass, centre of mass and inertia combined exactly, collisions and
/// visuals moved into the parent's frame. Repeats until none is left, so fixed chains
/// collapse from the leaves up.
fn lump_fixed_leaves(robot: &mut urdf_rs::Robot) {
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

/// URDF `<origin>` as a rigid transform (URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), which
/// is nalgebra's `from_euler_angles(roll, pitch, yaw)`).
fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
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

    #[test]
    fn default_params_are_valid_and_round_trip_through_toml() {
        let p = PhysicsParams::default();
        assert_eq!(p.validate(), Ok(()));
        let text = toml::to_string(&p).unwrap();
        let back: PhysicsParams = toml::from_str(&text).unwrap();
        assert_eq!(back, p);
        // Any subset may be given; the rest keeps its default.
        let some: PhysicsParams = toml::from_str("dt = 0.005\nfall_tilt = 0.2").unwrap();
        assert_eq!(some.dt, 0.005);
        assert_eq!(some.fall_tilt, 0.2);
        assert_eq!(some.ground_friction, p.ground_friction);
    }

    #[test]
    fn unknown_param_fields_are_rejected() {
        let e = toml::from_str::<PhysicsParams>("time_step = 0.01").unwrap_err();
        assert!(e.to_string().contains("time_step"), "{e}");
    }

    #[test]
    fn validate_names_the_field() {
        let bad = |f: fn(&mut PhysicsParams), field: &str| {
            let mut p = PhysicsParams::default();
            f(&mut p);
            let e = p.validate().unwrap_err();
            assert!(e.contains(&format!("physics.{field}")), "{field}: {e}");
        };
        bad(|p| p.dt = 0.0, "dt must be");
        bad(|p| p.dt = f64::NAN, "dt must be");
        bad(|p| p.dt = 2.0, "dt (2 s)");
        bad(|p| p.ground_friction = -0.1, "ground_friction");
        bad(|p| p.motor_stiffness = 0.0, "motor_stiffness");
        bad(|p| p.joint_tolerance = -1.0, "joint_tolerance");
        bad(
            |p| p.settle_angular_speed = f64::INFINITY,
            "settle_angular_speed",
        );
        bad(|p| p.contact_distance = f64::NAN, "contact_distance");
        bad(|p| p.solver_iterations = 0, "solver_iterations");
        bad(|p| p.pgs_iterations = 0, "pgs_iterations");
        bad(|p| p.fall_tilt = 0.0, "fall_tilt");
    }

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
