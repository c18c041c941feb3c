//! The physics model's numerical and physical settings ([`PhysicsParams`]): time step,
//! solver, servo gains, settle and fall thresholds. Every field has a default; a TOML
//! table may give any subset of them.

use serde::{Deserialize, Serialize};

/// The joint formulation of the rapier model (`PhysicsParams::joints`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointModel {
    /// One rapier multibody in reduced coordinates: the joints cannot open.
    Multibody,
    /// Impulse joints: every link a free rigid body, the joints solver constraints.
    Impulse,
}

impl JointModel {
    /// The name in TOML and in reports.
    pub fn name(self) -> &'static str {
        match self {
            JointModel::Multibody => "multibody",
            JointModel::Impulse => "impulse",
        }
    }
}

/// Parameters of the physics model. Every field has a default; a TOML table may give
/// any subset of them.
///
/// The step defaults (2 ms, four solver iterations of eight Gauss-Seidel sweeps,
/// multibody joints) come from the convergence study (`gaitlab converge`,
/// docs/physics.md "Convergence"): against a 1 ms, 8 × 8 reference it is the one
/// setting that keeps the mirror-symmetric Example 1 straight (−0.02 mm sideways,
/// −0.009°), agrees on 99.25 % of 2 000 from-standing verdicts and gives the same frozen
/// and learning verdicts on the paper's ten rule sets. No setting met the per-move
/// criterion (RMS ≤ 0.2 cm and 0.5°); this one comes nearest. The old default (10 ms,
/// 1 × 4) turned Example 1 0.35° and moved it 8.8 mm sideways.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
    /// Physics time step, s: the controller's period (the servo ramp's targets, the rest
    /// and fall tests, the replay's frames count in steps). Default 0.002 s (500 Hz),
    /// with 2 substeps: the cheapest setting that meets every criterion of the
    /// convergence study (`experiments/convergence.toml`, docs/physics.md "Convergence").
    /// What coarser settings cost in fidelity is tabled there.
    pub dt: f64,
    /// Substeps per step. Each is one rapier step of `dt / solver_iterations` with one
    /// solver iteration (rapier's `num_solver_iterations` counts substeps too), given the
    /// servo ramp's target and velocity at the substep's end, so that the ramp is exact
    /// whatever the step. Default 2 (1 ms substeps). Each one rebuilds the multibody's
    /// mass matrix, most of a step's cost.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel sweeps within each substep, rapier's
    /// `num_internal_pgs_iterations`. Default 8: cheap next to the substeps, and with
    /// too few a symmetric move drifts sideways.
    pub pgs_iterations: usize,
    /// How the robot's joints are simulated: `multibody` (reduced coordinates, exact
    /// joints; the default) or `impulse` (each link a rigid body held by solver
    /// constraints). The convergence study compares them (docs/physics.md).
    pub joints: JointModel,
    /// Coulomb friction coefficient between the robot (every collider, the feet in
    /// practice) and the ground, dimensionless. Default 0.8 (rubber foot on linoleum,
    /// the paper's floor).
    pub ground_friction: f64,
    /// Position gain of the joint motors (ForceBased: an absolute gain), N·m/rad.
    /// Default 1000: a joint holds its target within 0.001 rad under the robot's weight.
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
    /// A move ends once the body has stayed still (below both settle speeds) for this
    /// long, with every joint in tolerance, s. Default 0.05 s: a rocking body is still
    /// for an instant at each turning point, and a one-step test ended moves there,
    /// mid-lean (docs/physics.md "Rest and fall").
    pub rest_window: f64,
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
    /// of the cost of a trial full of falls. Default 0.35 rad (20°), past the 0.2 rad
    /// at which a tipping OCT1-b lands on its lifted legs; no move that tilts this far ends upright (checked
    /// on the 2 000-command cross-check executed from standing: identical verdicts).
    pub fall_stop_tilt: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            dt: 0.002,
            solver_iterations: 2,
            pgs_iterations: 8,
            joints: JointModel::Multibody,
            ground_friction: 0.8,
            motor_stiffness: 1000.0,
            motor_damping: 5.0,
            joint_tolerance: 0.01,
            settle_linear_speed: 0.005,
            settle_angular_speed: 0.05,
            rest_window: 0.05,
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
            ("rest_window", self.rest_window),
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
        if self.rest_window > self.max_command_time {
            return Err(format!(
                "physics.rest_window ({} s) must be at most physics.max_command_time ({} s)",
                self.rest_window, self.max_command_time
            ));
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

#[cfg(test)]
mod tests {
    use super::*;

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
        let impulse: PhysicsParams = toml::from_str("joints = \"impulse\"").unwrap();
        assert_eq!(impulse.joints, JointModel::Impulse);
        assert!(toml::from_str::<PhysicsParams>("joints = \"hinge\"").is_err());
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
        bad(|p| p.rest_window = -0.01, "rest_window must be");
        bad(|p| p.rest_window = 5.0, "rest_window (5 s)");
    }
}
