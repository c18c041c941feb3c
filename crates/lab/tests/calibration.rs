//! Calibration of the boat model (src/calibration.rs): the fit recovers known parameters
//! from the boat itself under noise, in every regime of eq (18) and in both turn
//! conventions; against physics it reports its residuals.

use gaitlab_boat::{motion, BoatParams, TurnConvention};
use gaitlab_core::action::Command;
use gaitlab_core::execution::{Controller, Execution};
use gaitlab_core::progress::Silent;
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::calibration::{self, design, DesignSettings, Measurement, Sample, Transition};
use gaitlab_physics::Overrides;
use gaitlab_physics::PhysicsParams;
use gaitlab_physics::PhysicsSpec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn designed() -> Vec<Transition> {
    design(
        &RobotSpec::oct1b(),
        &DesignSettings::default(),
        Execution::Simultaneous,
    )
}

/// The boat's own motion for every designed transition, plus Gaussian noise (cm, deg).
fn synthetic(truth: &BoatParams, sd_cm: f64, sd_deg: f64, seed: u64) -> Vec<Measurement> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (nv, nt) = (
        Normal::new(0.0, sd_cm).unwrap(),
        Normal::new(0.0, sd_deg).unwrap(),
    );
    designed()
        .into_iter()
        .map(|t| {
            let m = motion(&t.from, &t.to, truth);
            Measurement {
                dv_cm: m.dv_cm + nv.sample(&mut rng),
                lateral_cm: 0.0,
                dtheta_deg: m.dtheta_deg + nt.sample(&mut rng),
                fell: false,
                execution: Execution::Simultaneous,
                transition: t,
            }
        })
        .collect()
}

fn truth(p: f64, q: f64, c_v: f64, c_theta: f64, turn: TurnConvention) -> BoatParams {
    BoatParams {
        p,
        q,
        c_v,
        c_theta,
        turn,
        ..BoatParams::default()
    }
}

fn assert_close(name: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{name}: got {got}, want {want} within {rel}"
    );
}

#[test]
fn noise_free_boat_data_are_fitted_exactly() {
    let t = truth(1.6, 1.0, 0.7, 1.1, TurnConvention::Physical);
    let c = calibration::calibrate(&synthetic(&t, 1e-300, 1e-300, 1), &t);
    assert!(c.fit.objective < 1e-12, "{:?}", c.fit);
    assert_close("p", c.params.p, 1.6, 1e-6);
    assert_close("c_v", c.params.c_v, 0.7, 1e-6);
    assert_close("c_theta", c.params.c_theta, 1.1, 1e-6);
    assert!(c.residuals.rms_error_dv_cm < 1e-6 && c.residuals.explained_dv > 1.0 - 1e-10);
}

#[test]
fn known_parameters_are_recovered_under_noise_in_every_regime() {
    // p/q below 1/2, between 1/2 and 1, between 1 and 2, and above 3 (eq 18's regimes as
    // in Example 4), in both moment conventions.
    for (p, turn) in [
        (0.4, TurnConvention::Physical),
        (0.75, TurnConvention::Paper),
        (1.6, TurnConvention::Physical),
        (3.5, TurnConvention::Paper),
    ] {
        let t = truth(p, 1.0, 0.7, 1.1, turn);
        let c = calibration::calibrate(&synthetic(&t, 0.05, 0.1, 7), &t);
        assert_close("p", c.params.p, p, 0.03);
        assert_close("c_v", c.params.c_v, 0.7, 0.02);
        assert_close("c_theta", c.params.c_theta, 1.1, 0.02);
        // The residuals are the noise.
        assert!(
            (c.residuals.rms_error_dv_cm - 0.05).abs() < 0.01,
            "{:?}",
            c.residuals
        );
        assert!((c.residuals.rms_error_dtheta_deg - 0.1).abs() < 0.02);
    }
}

#[test]
fn q_is_the_gauge_and_the_fit_keeps_it() {
    // (2p, 2q, c_v/2, c_θ/2) predicts the same motion: fitted with q held at 2 it comes back.
    let t = truth(3.2, 2.0, 0.35, 0.55, TurnConvention::Physical);
    let c = calibration::calibrate(&synthetic(&t, 0.05, 0.1, 3), &t);
    assert_eq!(c.params.q, 2.0);
    assert_close("p", c.params.p, 3.2, 0.03);
    assert_close("c_v", c.params.c_v, 0.35, 0.02);
    // The same data fitted in the gauge q = 1 give the same predictions.
    let one = BoatParams {
        q: 1.0,
        ..t.clone()
    };
    let d = calibration::calibrate(&synthetic(&t, 0.05, 0.1, 3), &one);
    assert_close("p/q", d.params.p, 1.6, 0.03);
    assert_close("c_v q", d.params.c_v, 0.7, 0.02);
    for (a, b) in c.rows.iter().zip(&d.rows) {
        assert!(
            (a.predicted_dv_cm - b.predicted_dv_cm).abs() < 0.05,
            "{a:?} {b:?}"
        );
    }
}

#[test]
fn falls_are_left_out_of_the_fit() {
    let t = truth(1.6, 1.0, 0.7, 1.1, TurnConvention::Physical);
    let mut m = synthetic(&t, 1e-300, 1e-300, 1);
    // A wild measurement that fell must not move the fit.
    m[5].dv_cm = 1e3;
    m[5].fell = true;
    let c = calibration::calibrate(&m, &t);
    assert_close("p", c.params.p, 1.6, 1e-6);
    assert_eq!(c.residuals.transitions_fell, 1);
    assert_eq!(c.residuals.transitions_fitted, m.len() - 1);
}

#[test]
fn force_moment_follow_eqs_19_and_20() {
    let (from, to): (Command, Command) = ("11111111".parse().unwrap(), "11112222".parse().unwrap());
    let s = Sample::of(&from, &to, 0.0, 0.0);
    // Example 3: F = 4p, M = −4p as printed (right legs push), +4p physically.
    assert_eq!(s.force_moment(2.0, 1.0, TurnConvention::Paper), (8.0, -8.0));
    assert_eq!(
        s.force_moment(2.0, 1.0, TurnConvention::Physical),
        (8.0, 8.0)
    );
}

#[test]
fn against_physics_the_fit_reports_its_residuals() {
    let d = design(
        &RobotSpec::oct1b(),
        &DesignSettings {
            transitions: 60,
            ..DesignSettings::default()
        },
        Execution::Simultaneous,
    );
    let o = Overrides::default();
    let p = PhysicsParams::default();
    let target = PhysicsSpec::embedded(&o, &p);
    let m = calibration::measure(&target, &d, &Controller::default(), &Silent).unwrap();
    assert_eq!(m.len(), 60);
    // Example 1 on physics: 7.6 cm forward (docs/physics.md).
    let e1 = &m[0];
    assert_eq!(e1.transition.name, "Example 1");
    assert!((e1.dv_cm - 7.57).abs() < 0.2, "{e1:?}");
    let c = calibration::calibrate(&m, &BoatParams::default());
    let r = &c.residuals;
    println!("physics fit: {:?}\n{r:#?}", c.fit);
    assert_eq!(r.transitions_fell, 0, "the design keeps 2 cm of margin");
    assert!(c.params.validate().is_ok());
    assert!(c.params.p > 0.0 && c.params.c_v > 0.0 && c.params.c_theta > 0.0);
    assert!(r.explained_dv > 0.3 && r.explained_dtheta > 0.3, "{r:?}");
    assert!(r.rms_error_dv_cm > 0.0 && r.groups[0].transitions == 60);
    // Deterministic.
    let again = calibration::measure(&target, &d, &Controller::default(), &Silent).unwrap();
    assert_eq!(m, again);
}

#[test]
fn the_bootstrap_interval_holds_the_truth_and_shrinks_with_the_noise() {
    let t = truth(1.6, 1.0, 0.7, 1.1, TurnConvention::Physical);
    let noisy = synthetic(&t, 0.3, 0.6, 11);
    let u = calibration::bootstrap(&noisy, &t, 200, 4).unwrap();
    for (name, s, want) in [
        ("p", u.p, 1.6),
        ("c_v", u.c_v, 0.7),
        ("c_theta", u.c_theta, 1.1),
    ] {
        assert!(
            s.ci95[0] < want && want < s.ci95[1] && s.sd > 0.0,
            "{name}: {s:?}"
        );
    }
    let quiet = calibration::bootstrap(&synthetic(&t, 0.03, 0.06, 11), &t, 200, 4).unwrap();
    assert!(quiet.c_v.sd < u.c_v.sd / 5.0, "{quiet:?} vs {u:?}");
    let exact = calibration::bootstrap(&synthetic(&t, 1e-300, 1e-300, 1), &t, 50, 4).unwrap();
    assert!(exact.c_v.ci95[1] - exact.c_v.ci95[0] < 1e-6, "{exact:?}");
    assert_eq!(
        calibration::bootstrap(&noisy, &t, 200, 4),
        Some(u),
        "reproducible"
    );
    assert_eq!(calibration::bootstrap(&noisy, &t, 0, 4), None);
}
