//! Measuring the designed transitions on the physics model, each from a settled stance,
//! in the starting body frame.

use gaitlab_core::body::{Body, Pose};
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::progress::Progress;
use gaitlab_physics::PhysicsError;
use gaitlab_physics::PhysicsSpec;
use rayon::prelude::*;

use crate::calibration::design::Transition;

/// What the physics model did with one transition, in the starting body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    pub transition: Transition,
    /// Forward displacement along the starting heading, cm (eq 21's Δv).
    pub dv_cm: f64,
    /// Sideways displacement, to the left, cm (the boat has none).
    pub lateral_cm: f64,
    /// Rotation, counter-clockwise positive, degrees (eq 22's Δθ).
    pub dtheta_deg: f64,
    /// The move ended statically unstable (left out of the fit).
    pub fell: bool,
    /// How the controller executed it (the fit counts that mode's power stroke).
    pub execution: Execution,
}

/// Execute every transition on the physics model under `controller`, each on a fresh
/// model settled in its `from` stance, in parallel; `progress` ticks after each. Results
/// keep the design's order and do not depend on scheduling.
pub fn measure(
    target: &PhysicsSpec,
    transitions: &[Transition],
    controller: &Controller,
    progress: &dyn Progress,
) -> Result<Vec<Measurement>, PhysicsError> {
    target.model()?; // a bad URDF or override fails before any thread starts
    let runs: Vec<_> = transitions
        .par_iter()
        .map(|t: &Transition| {
            let mut m = target.model()?.with_controller(controller.clone());
            let start = m.reset(&t.from, Pose::default())?.pose.unwrap_or_default();
            let o = m.move_to(&t.to)?;
            let end = o.pose.unwrap_or_default();
            progress.tick();
            let d = start.displacement_to(&end);
            Ok(Measurement {
                transition: t.clone(),
                dv_cm: d.forward_cm,
                lateral_cm: d.lateral_cm,
                dtheta_deg: d.rotation_deg,
                fell: !o.stable || m.last_outcome().fell,
                execution: controller.execution,
            })
        })
        .collect();
    runs.into_iter().collect()
}
