//! Calibration of the boat model against the physics model (the paper's closing problem:
//! p, q, c_v, c_θ "must be established experimentally in advance"). A designed set of leg
//! transitions is executed on the physics model, each from a settled stance; the body's
//! forward displacement and rotation are measured in the starting body frame; and the
//! boat's eqs (16)–(22) are fitted to them by least squares.
//!
//! The fit has a scale gauge: eq (18) is homogeneous in (p, q), so (p, q, c_v, c_θ) and
//! (kp, kq, c_v/k, c_θ/k) predict exactly the same motion. Only p/q, c_v·q and c_θ·q are
//! identifiable; q is held at the base parameters' value (the paper's 1.0) and p, c_v, c_θ
//! are fitted. For a given ratio r = p/q the forces are fixed and c_v, c_θ have closed
//! forms (one-parameter linear least squares each); r is found by a log-spaced grid
//! search refined by golden section. The objective weighs both channels equally: the
//! sum of each channel's squared residuals over its sum of squared measurements.
//!
//! Files: `design` (the transitions), `measure` (on physics), `fit` (least squares and
//! bootstrap), `table` (the measured motion table, a minimal model beyond the linear
//! form, with held-out statistics), `residuals` (the result and where the fit fails),
//! `params_file` (the `--boat-params` file calibration writes and learning reads). The
//! dependencies run one way: params_file -> residuals -> {fit, table} -> measure -> design.

mod design;
mod fit;
mod measure;
mod params_file;
mod residuals;
mod table;

pub(crate) use design::MIN_TRANSITIONS;
pub use design::{design, DesignSettings, Transition};
pub use fit::{bootstrap, fit, Fit, Sample, Spread, Uncertainty};
pub use measure::{measure, Measurement};
pub use params_file::{load_params, BoatParamsError, BoatParamsFile, CalibrationRecord};
pub use residuals::{calibrate, Calibration, GroupResiduals, Residuals, TransitionRow};

use gaitlab_physics::PhysicsSpec;
use std::path::Path;

use crate::files::{self, PlotWriteError};
use crate::outputs::{self, OutputError};
use crate::provenance::{sha256_hex, Hashed};
use gaitlab_boat::BoatParams;
use gaitlab_core::execution::Controller;
use gaitlab_core::progress::Progress;
use gaitlab_physics::PhysicsError;
use gaitlab_plot::{self as plot, PredictionPanel};

/// Why a calibration could not be run or written.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("invalid calibration settings: {0}")]
    Settings(String),
    /// Too few moves to fit: nothing is written (docs/limits.md).
    #[error("the calibration kept {fitted} transitions without a fall ({designed} designed with min_margin {min_margin} m, {fell} fell), fewer than the {MIN_TRANSITIONS} the fit needs: nothing written (a smaller min_margin keeps more stances)")]
    TooFewTransitions {
        designed: usize,
        fell: usize,
        fitted: usize,
        min_margin: f64,
    },
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error(transparent)]
    Params(#[from] BoatParamsError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
}

/// Design (on the robot `target` describes), measure on `target` with its moves executed
/// as `controller` does, and fit, from the `base` parameters (see [`calibrate`]);
/// returns the calibration with the record of what was measured.
pub fn run(
    target: &PhysicsSpec,
    base: &BoatParams,
    settings: &DesignSettings,
    controller: &Controller,
    progress: &dyn Progress,
) -> Result<(Calibration, CalibrationRecord), CalibrationError> {
    settings.validate().map_err(CalibrationError::Settings)?;
    // The design's stability filter uses the robot measured, overrides included.
    let (robot, model) = target.robot_and_model()?;
    let physics = model.params().clone();
    let transitions = design(&robot, settings, controller.execution);
    let measured = measure(target, &transitions, controller, progress)?;
    let fitted = measured.iter().filter(|m| !m.fell).count();
    if fitted < MIN_TRANSITIONS {
        return Err(CalibrationError::TooFewTransitions {
            designed: transitions.len(),
            fell: measured.len() - fitted,
            fitted,
            min_margin: settings.min_margin,
        });
    }
    let mut c = calibrate(&measured, base);
    c.uncertainty = bootstrap(&measured, base, settings.bootstrap, settings.seed);
    if settings.table_moves > 0 {
        let (entries, fit) = table::measure_table(
            target,
            &robot,
            controller,
            &c.params,
            (settings.table_moves, settings.min_margin, settings.seed),
            progress,
        )?;
        c.params.table = entries;
        c.table_fit = Some(fit);
    }
    let record = CalibrationRecord {
        gaitlab_version: env!("CARGO_PKG_VERSION").into(),
        urdf: Hashed {
            source: target.urdf_label.into(),
            sha256: sha256_hex(target.urdf_xml.as_bytes()),
        },
        overrides: target.overrides.clone(),
        physics_sha256: sha256_hex(
            serde_json::to_string(&physics)
                .expect("physics parameters serialize")
                .as_bytes(),
        ),
        design: settings.clone(),
        controller: controller.clone(),
        fit: c.fit,
        residuals: c.residuals.clone(),
        uncertainty: c.uncertainty.clone(),
        table_fit: c.table_fit.clone(),
    };
    Ok((c, record))
}

/// Write the parameter file at `path`, and beside it `calibration.csv` (one row per
/// transition) and `calibration.svg` (predicted against measured Δv and Δθ).
pub fn write(
    path: &Path,
    c: &Calibration,
    record: CalibrationRecord,
) -> Result<(), CalibrationError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    BoatParamsFile::from_calibration(c, record).write(path)?;
    outputs::write_csv(&dir.join("calibration.csv"), &c.rows)?;
    let fitted: Vec<&TransitionRow> = c.rows.iter().filter(|r| !r.fell).collect();
    let dv: Vec<(f64, f64)> = fitted
        .iter()
        .map(|r| (r.predicted_dv_cm, r.measured_dv_cm))
        .collect();
    let dt: Vec<(f64, f64)> = fitted
        .iter()
        .map(|r| (r.predicted_dtheta_deg, r.measured_dtheta_deg))
        .collect();
    files::write_plot(
        &dir.join("calibration.svg"),
        plot::prediction_scatter(
            &format!(
                "Boat fitted to physics: p = {:.3}, q = {}, c_v = {:.3}, c_θ = {:.3}",
                c.params.p, c.params.q, c.params.c_v, c.params.c_theta
            ),
            &[
                PredictionPanel {
                    title: "forward displacement Δv",
                    unit: "cm",
                    points: &dv,
                },
                PredictionPanel {
                    title: "rotation Δθ",
                    unit: "°",
                    points: &dt,
                },
            ],
        ),
    )?;
    Ok(())
}
