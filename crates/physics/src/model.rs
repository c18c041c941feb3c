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
//! motor force is capped at the URDF effort limit, and the move ends when every joint is
//! within tolerance of its target and the body has come to rest, or when a time limit
//! passes. Under a phased controller ([`Controller`], docs/transfer.md) the move runs as
//! its phases, each driven the same way and ended when its joints are on target; the
//! last also waits for rest. A step of `dt` is `solver_iterations` rapier steps of one
//! substep each, every one given the ramp's target and velocity at its own end: rapier's
//! implicit motor asks the joint to be at the target by the end of the (sub)step, so a
//! target that moved once per step had the motors catch up in its first substeps, stop
//! and go, and the stride depended on dt (docs/physics.md "How a command runs"). Nothing
//! here reads a clock or a global RNG: the same inputs give a bit-identical trajectory.
use std::collections::HashMap;
use std::path::Path;

use rand::RngCore;
use rapier3d::glamx::EulerRot;
use rapier3d::math::{Pose as RPose, Real, Rotation, Vector};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, RigidBodyBuilder,
};
use rapier3d_urdf::{urdf_rs, UrdfLoaderOptions, UrdfRobot};
use serde::Serialize;

use crate::error::PhysicsError;
use crate::overrides::Overrides;
use crate::params::{JointModel, PhysicsParams};
use crate::trace::{link_geometry, Frame, LinkGeometry, Recording};
use crate::urdf_prep::{lump_fixed_leaves, parse_checked};
use crate::world::{build_world, Layout, World};
use gaitlab_core::action::{Command, N_JOINTS, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::execution::Controller;
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::{support_margin, support_polygon};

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
    /// How a command's joints are sequenced (the robot's low-level controller).
    controller: Controller,
    /// The configuration last commanded (where the next move's phases start).
    at: Command,
    /// The configuration and pose the robot last stood stably in: where a fall puts it
    /// back (see [`Body::execute`]).
    stance: (Command, Pose),
    /// What the last executed command did (diagnostics for vetting).
    last: CommandOutcome,
    /// Where the present world was placed, while it is exactly the settled world of
    /// that placement (after a reset or a set-back; `None` once a move has stood).
    placed: Option<(Command, Pose)>,
    /// Falls from a freshly settled placement, by (placement, command): see
    /// [`Body::execute`].
    falls: HashMap<FallKey, Fall>,
    /// Commands executed since the last reset (the frames' command index).
    commands: usize,
    /// What to draw each link with (the replay), in link order.
    geometry: Vec<LinkGeometry>,
    /// Frames being recorded, when [`record_frames`](Self::record_frames) asked for them.
    recording: Option<Recording>,
}

/// A placement (command, pose bits) and the command executed from it.
type FallKey = (Command, [u64; 3], Command);

/// A fall from a freshly settled placement and the set-back that followed: everything
/// `execute` reports, and the physics steps both took.
#[derive(Clone, Debug)]
struct Fall {
    observation: Observation,
    outcome: CommandOutcome,
    steps: u64,
    /// The frames recorded from the command's start (empty when not recording), steps
    /// counted from it.
    frames: Vec<Frame>,
}

fn fall_key(placed: &(Command, Pose), command: &Command) -> FallKey {
    let p = placed.1;
    (
        placed.0,
        [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()],
        *command,
    )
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
        let link_indices: Vec<usize> = template.links.iter().map(|l| l.urdf_link_index).collect();
        let geometry = link_geometry(&urdf, &link_indices);
        let layout = Layout::find(robot, &urdf, &mut template, &params, &label)?;
        // Every reset builds its world from this same template, so only this first build
        // can fail.
        let world = build_world(&template, &layout, &params, params.joints).map_err(|joint| {
            PhysicsError::NotATree {
                file: label.clone(),
                joint: urdf.joints[layout.joints[joint].urdf_joint_index]
                    .name
                    .clone(),
            }
        })?;
        let mut model = PhysicsModel {
            params,
            label,
            template,
            layout,
            world,
            steps: 0,
            controller: Controller::default(),
            at: Command::STANDING,
            stance: (Command::STANDING, Pose::default()),
            last: CommandOutcome::default(),
            placed: None,
            falls: HashMap::new(),
            commands: 0,
            geometry,
            recording: None,
        };
        model.place(&Command::STANDING, Pose::default())?;
        Ok(model)
    }

    /// Record a [`Frame`] every `every` physics steps from now on (counted from the start
    /// of each command and reset, plus the state each command ends in), or stop with
    /// `None`. Off by default. Frames recorded so far are dropped; `every` of 0 is taken
    /// as 1. See docs/replay.md.
    pub fn record_frames(&mut self, every: Option<u64>) {
        self.recording = every.map(Recording::new);
        // Falls recorded without frames would replay without them; the outputs are the
        // same bytes with or without the record (see `execute`).
        self.falls.clear();
    }

    /// The frames recorded since [`record_frames`](Self::record_frames) or the last
    /// call, oldest first.
    pub fn take_frames(&mut self) -> Vec<Frame> {
        self.recording
            .as_mut()
            .map(|r| std::mem::take(&mut r.frames))
            .unwrap_or_default()
    }

    /// Index (into [`link_geometry`](Self::link_geometry)) of the link holding each
    /// leg's foot sphere, leg order.
    pub fn foot_links(&self) -> [usize; N_LEGS] {
        self.layout.feet.map(|(link, _)| link)
    }

    /// What to draw each link with, in the order of [`Frame::links`].
    pub fn link_geometry(&self) -> &[LinkGeometry] {
        &self.geometry
    }

    /// The parameters in use.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// Execute commands as `controller` does from now on (default: simultaneous).
    pub(crate) fn set_controller(&mut self, controller: Controller) {
        self.controller = controller;
        // Recorded falls were simulated under the old controller.
        self.falls.clear();
    }

    /// The same model with `controller`.
    pub fn with_controller(mut self, controller: Controller) -> Self {
        self.set_controller(controller);
        self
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
        self.placed = None;
        let t0 = self.steps;
        let phases = self.controller.phases(&self.at, command);
        let mut from = self.at;
        for (k, phase) in phases.iter().enumerate() {
            let mut speed = [1.0; N_JOINTS];
            for (leg, sweeps) in Controller::sweeping(&from, &phase.to).iter().enumerate() {
                if *sweeps {
                    speed[2 * leg] = self.controller.stroke_speed as Real;
                }
            }
            let last = k + 1 == phases.len();
            self.run(command_radians(&phase.to), true, 0, true, &speed, last)?;
            from = phase.to;
            if self.tilt() > self.params.fall_stop_tilt {
                break; // falling: the rest of the move cannot change the verdict
            }
        }
        self.at = *command;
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
        self.placed = None;
        for _ in 0..n {
            self.step_once();
        }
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
    pub(crate) fn foot_contacts(&self) -> [bool; N_LEGS] {
        self.world.feet.map(|c| self.touches_ground(c))
    }

    /// Place the robot (see `place`) and let it settle. Placed at rest with the feet
    /// exactly on the ground, the robot passes the rest test at once; it is held long
    /// enough for the contacts to take its weight (and for an unstable stance to start
    /// tipping) before the test.
    fn settle_at(&mut self, command: &Command, pose: Pose) -> Result<Observation, PhysicsError> {
        // No frame of the placement itself: before its first step the world has no
        // contacts and no mass properties yet (the centre of mass is NaN).
        self.place(command, pose)?;
        let hold = (self.params.min_settle_time / self.params.dt).ceil() as u64;
        self.run(
            command_radians(command),
            false,
            hold,
            false,
            &[1.0; N_JOINTS],
            true,
        )?;
        Ok(self.observe())
    }

    /// A fresh world with the robot at `pose`, its joints at the command's angles and its
    /// lowest collider on the ground plane, motors holding; nothing settled yet. The
    /// multibody's forward kinematics places the links; an impulse-joint world takes
    /// their poses from a multibody one.
    fn place(&mut self, command: &Command, pose: Pose) -> Result<(), PhysicsError> {
        let not_a_tree = |j: usize| PhysicsError::NotATree {
            file: self.label.clone(),
            joint: format!("#{j}"),
        };
        self.at = *command;
        let q = command_radians(command);
        let yaw = Rotation::from_rotation_z(pose.theta as Real);
        let at = RPose::from_parts(Vector::new(pose.x as Real, pose.y as Real, 0.0), yaw);
        let mut posed = build_world(
            &self.template,
            &self.layout,
            &self.params,
            JointModel::Multibody,
        )
        .map_err(not_a_tree)?;
        posed.pose_multibody(self.layout.body_link, &q, at);
        self.world = match self.params.joints {
            JointModel::Multibody => posed,
            JointModel::Impulse => {
                let mut w = build_world(
                    &self.template,
                    &self.layout,
                    &self.params,
                    JointModel::Impulse,
                )
                .map_err(not_a_tree)?;
                w.copy_link_poses(&posed);
                w
            }
        };
        for (j, &qj) in q.iter().enumerate() {
            self.set_motor(j, qj, 0.0);
        }
        Ok(())
    }

    fn set_motor(&mut self, j: usize, target: Real, velocity: Real) {
        let (kp, kd) = (
            self.params.motor_stiffness as Real,
            self.params.motor_damping as Real,
        );
        self.world.set_motor(j, target, velocity, kp, kd);
    }

    fn step_once(&mut self) {
        for _ in 0..self.params.solver_iterations {
            self.world.pw.step();
        }
        self.end_step();
    }

    /// Count a finished step of `dt` and record its frame if one is due.
    fn end_step(&mut self) {
        self.steps += 1;
        if self.recording.as_ref().is_some_and(|r| r.due(self.steps)) {
            self.take_frame(true);
        }
    }

    /// Record a frame of the present state, if recording. An end-of-command frame
    /// (`always` false) is not taken twice at one step; a scheduled one always is.
    fn take_frame(&mut self, always: bool) {
        let Some(r) = &self.recording else { return };
        if !always && r.has(self.steps) {
            return;
        }
        let frame = self.frame(r.command);
        if let Some(r) = self.recording.as_mut() {
            r.frames.push(frame);
        }
    }

    /// The present state as a [`Frame`].
    fn frame(&self, command: Option<usize>) -> Frame {
        let links = self
            .world
            .links
            .iter()
            .map(|h| {
                let p = self.world.pw.bodies[*h].position();
                let (t, q) = (p.translation, p.rotation);
                [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
            })
            .collect();
        let contacts = self.foot_contacts();
        let feet = self.feet_down(&contacts);
        let com = self.com();
        Frame {
            step: self.steps,
            time: self.sim_time(),
            command,
            links,
            contacts,
            com: [com.x, com.y],
            support: support_polygon(&feet)
                .into_iter()
                .map(|(x, y)| [x as f32, y as f32])
                .collect(),
        }
    }

    /// Start the frames of a command (or, `None`, of a reset) at the present step.
    fn begin_frames(&mut self, command: Option<usize>) {
        let step = self.steps;
        if let Some(r) = self.recording.as_mut() {
            r.origin = step;
            r.command = command;
        }
    }

    /// The frames recorded since `from` (an index into the recording), for a fall record.
    fn frames_since(&self, from: usize) -> Vec<Frame> {
        self.recording
            .as_ref()
            .map(|r| r.frames[from.min(r.frames.len())..].to_vec())
            .unwrap_or_default()
    }

    fn frame_count(&self) -> usize {
        self.recording.as_ref().map_or(0, |r| r.frames.len())
    }

    /// Drive the motor targets toward `goal`, ramped from the present angles at the
    /// velocity limits (times `speed`, per joint) when `ramp`, and step until every joint
    /// is within tolerance and, with `rest`, the body has been at rest for `rest_window`
    /// (after at least `min_steps`), or the time limit. With `stop_on_fall` it also ends
    /// once the body tilts beyond `fall_stop_tilt`. A phase before a move's last ends on
    /// its joints alone, as a servo controller waits for its servos.
    fn run(
        &mut self,
        goal: [Real; N_JOINTS],
        ramp: bool,
        min_steps: u64,
        stop_on_fall: bool,
        speed: &[Real; N_JOINTS],
        rest: bool,
    ) -> Result<(), PhysicsError> {
        let dt = self.params.dt as Real;
        let max_steps = (self.params.max_command_time / self.params.dt).ceil() as u64;
        let rest_steps = rest_window_steps(&self.params);
        let mut target = if ramp { self.measured() } else { goal };
        // Consecutive steps the body has been still, up to this one.
        let mut still_for = 0u64;
        let substeps = self.params.solver_iterations;
        let h = dt / substeps as Real;
        for n in 1..=max_steps {
            let mut ramping = false;
            for _ in 0..substeps {
                ramping = false;
                for j in 0..N_JOINTS {
                    let speed = self.layout.joints[j].velocity * speed[j];
                    let d = goal[j] - target[j];
                    // The servo profile: constant speed to the goal, then hold. Target
                    // and velocity are the ramp's at the end of the substep, where
                    // rapier's implicit motor asks the joint to be (docs/physics.md).
                    let vel = if d.abs() <= speed * h {
                        target[j] = goal[j];
                        0.0
                    } else {
                        ramping = true;
                        target[j] += speed * h * d.signum();
                        speed * d.signum()
                    };
                    self.set_motor(j, target[j], vel);
                }
                self.world.pw.step();
            }
            self.end_step();
            if stop_on_fall && self.tilt() > self.params.fall_stop_tilt {
                break;
            }
            still_for = if self.still() { still_for + 1 } else { 0 };
            let rested = !rest || still_for >= rest_steps;
            if !ramping && n >= min_steps && rested && self.on_target(&goal) {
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

    /// The body is still this step: linear and angular speed below the settle thresholds.
    /// The move's end asks for `rest_window` of such steps in a row, so that the turning
    /// point of a rocking body (still for an instant) is not taken for rest.
    fn still(&self) -> bool {
        let rb = &self.world.pw.bodies[self.world.links[self.layout.body_link]];
        f64::from(rb.linvel().length()) < self.params.settle_linear_speed
            && f64::from(rb.angvel().length()) < self.params.settle_angular_speed
    }

    /// Every joint is within `joint_tolerance` of its goal. A fallen robot lying on its
    /// lifted legs loads them off their targets, so its move runs to `fall_stop_tilt` or
    /// the time limit: a fall is judged where the move ends, not at a passing lean.
    fn on_target(&self, goal: &[Real; N_JOINTS]) -> bool {
        let tol = self.params.joint_tolerance as Real;
        self.measured()
            .iter()
            .zip(goal)
            .all(|(a, b)| (a - b).abs() <= tol)
    }

    /// Measured joint angles, rad, sensor order.
    fn measured(&self) -> [Real; N_JOINTS] {
        self.world.measured()
    }

    fn body_pose(&self) -> RPose {
        *self.world.pw.bodies[self.world.links[self.layout.body_link]].position()
    }

    /// The ground positions (x, y) of the feet in `contacts`, in leg order: the points
    /// of the support polygon. The sphere's centre is above its contact point on flat
    /// ground.
    fn feet_down(&self, contacts: &[bool; N_LEGS]) -> Vec<(f64, f64)> {
        (0..N_LEGS)
            .filter(|&i| contacts[i])
            .map(|i| {
                let c = self.world.pw.colliders[self.world.feet[i]].translation();
                (f64::from(c.x), f64::from(c.y))
            })
            .collect()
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
        let feet = self.feet_down(&contacts);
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
        self.commands = 0;
        self.begin_frames(None);
        let o = self.settle_at(command, pose)?;
        self.take_frame(false);
        self.stance = (*command, o.pose.unwrap_or(pose));
        self.last = CommandOutcome::default();
        self.placed = Some((*command, pose));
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
    ///
    /// A set-back leaves exactly the world the same placement left before (every
    /// placement builds a fresh world, and the simulation is deterministic), so the same
    /// command from it falls exactly as before. Such a repeat is replayed from a record
    /// of the first, step count included, instead of simulated again: a frozen rule set
    /// that falls keeps choosing the same move, and one 500-command trial simulated the
    /// same fall hundreds of times. The outputs are bit-identical either way (tested).
    fn execute(
        &mut self,
        command: &Command,
        _rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error> {
        let key = self.placed.map(|p| fall_key(&p, command));
        let index = self.commands;
        self.commands += 1;
        self.begin_frames(Some(index));
        let t0 = self.steps;
        if let Some(fall) = key.and_then(|k| self.falls.get(&k)) {
            let (observation, outcome, steps) =
                (fall.observation.clone(), fall.outcome, fall.steps);
            if let Some(r) = self.recording.as_mut() {
                // The recorded frames, moved to this command's steps.
                r.frames.extend(fall.frames.iter().map(|f| {
                    let step = t0 + f.step;
                    Frame {
                        step,
                        time: step as f64 * self.params.dt,
                        command: Some(index),
                        ..f.clone()
                    }
                }));
            }
            self.steps += steps;
            self.last = outcome;
            return Ok(observation);
        }
        let f0 = self.frame_count();
        let o = self.move_to(command)?;
        if o.stable {
            self.take_frame(false);
            self.stance = (*command, o.pose.unwrap_or_default());
            self.placed = None;
            return Ok(o);
        }
        let (before, at) = self.stance;
        let back = self.settle_at(&before, at)?;
        self.take_frame(false);
        self.placed = Some((before, at));
        let observation = Observation {
            stable: false,
            margin: o.margin,
            ..back
        };
        if let Some(k) = key {
            let frames = self
                .frames_since(f0)
                .into_iter()
                .map(|f| Frame {
                    step: f.step - t0,
                    ..f
                })
                .collect();
            let fall = Fall {
                observation: observation.clone(),
                outcome: self.last,
                steps: self.steps - t0,
                frames,
            };
            self.falls.insert(k, fall);
        }
        Ok(observation)
    }
}

/// Table 1 angles of a command in radians, sensor order.
fn command_radians(command: &Command) -> [Real; N_JOINTS] {
    command.joint_angles_deg().map(|d| d.to_radians() as Real)
}

/// The rest window in steps: at least one, rounded up so that the body is still for at
/// least `rest_window` (a tolerance absorbs the rounding of e.g. 0.05 / 0.01).
fn rest_window_steps(params: &PhysicsParams) -> u64 {
    ((params.rest_window / params.dt) - 1e-9).ceil().max(1.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_window_is_a_whole_number_of_steps_no_shorter_than_asked() {
        let steps = |dt: f64, w: f64| {
            rest_window_steps(&PhysicsParams {
                dt,
                rest_window: w,
                ..PhysicsParams::default()
            })
        };
        assert_eq!(steps(0.01, 0.05), 5);
        assert_eq!(steps(0.002, 0.05), 25);
        assert_eq!(steps(0.01, 0.051), 6);
        // A zero window is one still step: the test looks at the step it ends on.
        assert_eq!(steps(0.01, 0.0), 1);
    }
}
