//! A second engine: the MJCF that `gaitlab export-mjcf` writes, driven in MuJoCo by
//! `tests/mujoco/check_mjcf.py` the way the physics model drives its robot, against the
//! rapier model run here in-process at the same `PhysicsParams`. It checks the file's
//! masses and kinematics exactly, then the standing height in `11111111` and Example 1
//! (`11111111` → `22222222`: displacement and turn) within the tolerances below, measured
//! in docs/physics.md ("A second engine: MuJoCo").
//!
//! MuJoCo comes from PyPI, in a venv: `GAITLAB_PYTHON` names its python, else
//! `.venv-mujoco/bin/python` under the repository is used. Without either the test skips,
//! unless `GAITLAB_REQUIRE_MUJOCO=1` (CI sets it, after `.ci/run` makes the venv).

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use gaitlab_core::action::Command;
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::robot::RobotSpec;
use gaitlab_physics::overrides::Overrides;
use gaitlab_physics::{PhysicsModel, PhysicsParams};
use serde_json::{json, Value};

/// MuJoCo's integration step is at most this, s. Its servos' force clamp is explicit:
/// at the physics model's 10 ms a saturated servo overshoots its target within one step
/// and the joints chatter (Example 1 then moves the body 4.5 cm and lifts it 3.5 cm).
/// Example 1 converges as the step shrinks: 7.55, 7.71, 7.74, 7.77 cm at 250, 125, 62.5
/// and 31 µs. 62.5 µs is within 0.4 % of the finest and takes 0.3 s.
const MUJOCO_MAX_STEP: f64 = 6.25e-5;

/// Standing height: the two engines' bodies may differ by this much, m. Measured: MuJoCo
/// 0.82–0.85 mm lower at every rapier setting tried, because its soft contacts (default
/// solref, 0.02 s) let each foot sink 1.0 mm under the robot's weight, while rapier's
/// resting contacts sit 0.1 mm deep.
const HEIGHT_TOLERANCE: f64 = 0.0015;

/// Example 1's forward displacement: relative difference allowed. Converged, the engines
/// differ by 2 % (MuJoCo 7.77 cm, rapier 7.63–7.67 cm at 1 ms or less); at the default
/// physics (2 ms, 2 substeps) by 1.8 %. Since the servo ramp is exact within a step,
/// rapier moves 7.57–7.67 cm at every setting of the convergence study (10 ms with one
/// substep to 0.5 ms with eight; docs/physics.md), so 8 % leaves room only for a wrong
/// export, not for a setting. (Friction, gains and masses barely move this figure: the
/// unit tests in mjcf.rs check those values exactly, and the test below the masses and
/// the kinematic tree.)
const FORWARD_TOLERANCE: f64 = 0.08;

/// Example 1 is mirror-symmetric (left and right legs do the same): MuJoCo must keep it
/// straight, to these bounds (m sideways, rad of turn); it keeps it to 1e-15. A wrong
/// axis or frame on one side of the export would break that. (rapier drifts 0.47 mm and
/// 0.001 rad at the default settings, 7.2 mm at 10 ms with one substep.)
const SIDEWAYS_TOLERANCE: f64 = 0.001;
const YAW_TOLERANCE: f64 = 0.002;

/// The kinematic tree and the masses must be the URDF's exactly (to rounding).
const EXACT: f64 = 1e-9;

/// What the rapier model does: standing height after settling in `11111111`, then
/// Example 1's displacement in the starting heading's frame and its turn.
#[derive(Debug)]
struct Rapier {
    height: f64,
    forward: f64,
    left: f64,
    yaw: f64,
    duration: f64,
}

fn rapier(params: &PhysicsParams) -> Rapier {
    let (_, mut model) = PhysicsModel::with_overrides(
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        &Overrides::default(),
        params.clone(),
    )
    .expect("the embedded URDF loads");
    let pose = |o: &Observation| o.pose.expect("the physics model reports its pose");
    let start = pose(&model.reset(&Command::STANDING, Pose::default()).unwrap());
    let (_, _, height) = model.roll_pitch_height();
    let example_1: Command = "22222222".parse().unwrap();
    let end = pose(&model.move_to(&example_1).unwrap());
    let (s, c) = start.theta.sin_cos();
    let (dx, dy) = (end.x - start.x, end.y - start.y);
    Rapier {
        height,
        forward: c * dx + s * dy,
        left: -s * dx + c * dy,
        yaw: end.theta - start.theta,
        duration: model.last_outcome().duration,
    }
}

/// The venv's python, or `None` when there is none; an explicit `GAITLAB_PYTHON` that
/// does not exist is an error.
fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GAITLAB_PYTHON") {
        let p = PathBuf::from(p);
        assert!(p.exists(), "GAITLAB_PYTHON={} does not exist", p.display());
        return Some(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv-mujoco/bin/python");
    venv.exists().then_some(venv)
}

/// The python to run the check with, or `None` (after saying so) to skip.
fn python_or_skip() -> Option<PathBuf> {
    let found = python();
    if found.is_none() {
        let how = "make one with `python3 -m venv .venv-mujoco && \
                   .venv-mujoco/bin/pip install -r tests/mujoco/requirements.txt`";
        assert!(
            std::env::var("GAITLAB_REQUIRE_MUJOCO").as_deref() != Ok("1"),
            "GAITLAB_REQUIRE_MUJOCO=1 but there is no MuJoCo venv (no GAITLAB_PYTHON, no \
             .venv-mujoco/bin/python); {how}"
        );
        eprintln!("skipped: no MuJoCo venv; {how}");
    }
    found
}

/// Export the MJCF with the binary (with `params` as its `--physics` file) and run the
/// MuJoCo check on it; its JSON report.
fn mujoco(python: &Path, dir: &Path, params: &PhysicsParams) -> Value {
    let physics = write(dir, "physics.toml", &toml::to_string(params).unwrap());
    let mjcf = dir.join("oct1b.xml");
    let o = gaitlab(&["export-mjcf", "--physics", s(&physics), "--out", s(&mjcf)]);
    assert!(o.status.success(), "{}", stderr(&o));

    let robot = RobotSpec::oct1b();
    let radians = |c: &Command| c.joint_angles_deg().map(f64::to_radians).to_vec();
    let velocity: Vec<f64> = robot
        .legs
        .iter()
        .flat_map(|l| [l.beta.velocity, l.alpha.velocity])
        .collect();
    let substeps = (params.dt / MUJOCO_MAX_STEP).ceil();
    let plan = json!({
        "mjcf": s(&mjcf),
        "timestep": params.dt / substeps,
        "standing": radians(&Command::STANDING),
        "goal": radians(&"22222222".parse().unwrap()),
        "velocity": velocity,
        "settle": {
            "min_settle_time": params.min_settle_time,
            "max_command_time": params.max_command_time,
            "rest_window": params.rest_window,
            "joint_tolerance": params.joint_tolerance,
            "settle_linear_speed": params.settle_linear_speed,
            "settle_angular_speed": params.settle_angular_speed,
            "fall_tilt": params.fall_tilt,
            "fall_stop_tilt": params.fall_stop_tilt,
            "contact_distance": params.contact_distance,
        },
        "feet": robot.legs.iter().map(|l| format!("{}_foot", l.leg.name())).collect::<Vec<_>>(),
    });
    let plan_path = write(dir, "plan.json", &plan.to_string());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mujoco/check_mjcf.py");
    let o = Process::new(python)
        .arg(&script)
        .arg(&plan_path)
        .output()
        .expect("the venv's python runs");
    assert!(
        o.status.success(),
        "{} {} failed: {}",
        python.display(),
        script.display(),
        stderr(&o)
    );
    serde_json::from_slice(&o.stdout).expect("the check prints JSON")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for k in path {
        x = &x[*k];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("no number at {path:?} in {v}"))
}

/// Both engines at `params`: print the figures docs/physics.md reports, then check them.
fn compare(params: &PhysicsParams) {
    let Some(python) = python_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mj = mujoco(&python, dir.path(), params);
    let r = rapier(params);
    let (mj_height, mj_forward) = (
        num(&mj, &["standing", "height"]),
        num(&mj, &["example_1", "forward"]),
    );
    let (mj_left, mj_yaw) = (
        num(&mj, &["example_1", "left"]),
        num(&mj, &["example_1", "yaw"]),
    );
    println!(
        "physics dt {} s, solver {} x {}; MuJoCo {} at {} s",
        params.dt,
        params.solver_iterations,
        params.pgs_iterations,
        mj["mujoco_version"],
        mj["timestep"]
    );
    println!(
        "standing height: rapier {:.5} m, MuJoCo {mj_height:.5} m ({:+.2} mm; its lowest foot \
         {:.2} mm deep)",
        r.height,
        (mj_height - r.height) * 1e3,
        -num(&mj, &["standing", "lowest_point"]) * 1e3
    );
    println!(
        "Example 1: rapier forward {:+.4} m, left {:+.2e} m, yaw {:+.2e} rad, {:.2} s; \
         MuJoCo forward {mj_forward:+.4} m, left {mj_left:+.2e} m, yaw {mj_yaw:+.2e} rad, {:.2} s \
         ({:+.1} %)",
        r.forward,
        r.left,
        r.yaw,
        r.duration,
        num(&mj, &["example_1", "time"]),
        100.0 * (mj_forward - r.forward) / r.forward
    );

    // The file itself: the URDF's masses, and the foot centres where the robot spec puts
    // them (joint frames, rpy convention and axes all right).
    let robot = RobotSpec::oct1b();
    assert!((num(&mj, &["total_mass"]) - robot.total_mass()).abs() < EXACT);
    let q = Command::STANDING.joint_angles_deg().map(f64::to_radians);
    for (i, leg) in robot.legs.iter().enumerate() {
        let sole = leg.foot_sole(q[2 * i], q[2 * i + 1]);
        let want = [sole.x, sole.y, sole.z + leg.foot_radius];
        let got = &mj["feet_in_body_frame"][i];
        for k in 0..3 {
            let g = got[k].as_f64().unwrap();
            assert!(
                (g - want[k]).abs() < EXACT,
                "{}: {got} vs {want:?}",
                leg.leg
            );
        }
    }

    // Its `standing` keyframe stands the robot in 11111111 on the ground.
    for k in ["lowest_point", "max_joint_error", "max_ctrl_error"] {
        assert!(
            num(&mj, &["keyframe", k]).abs() < EXACT,
            "keyframe {k}: {mj}"
        );
    }

    // Standing: both at rest, at the same height.
    assert_eq!(mj["standing"]["settled"], true, "{mj}");
    assert_eq!(mj["standing"]["fallen"], false, "{mj}");
    assert!(
        (mj_height - r.height).abs() < HEIGHT_TOLERANCE,
        "standing height: MuJoCo {mj_height}, rapier {}",
        r.height
    );

    // Example 1: the same forward step, and MuJoCo keeps the symmetric move straight.
    assert_eq!(mj["example_1"]["fallen"], false, "{mj}");
    assert_eq!(mj["example_1"]["settled"], true, "{mj}");
    assert!(r.forward > 0.03, "{r:?}");
    assert!(
        ((mj_forward - r.forward) / r.forward).abs() < FORWARD_TOLERANCE,
        "Example 1 forward: MuJoCo {mj_forward}, rapier {}",
        r.forward
    );
    assert!(
        mj_left.abs() < SIDEWAYS_TOLERANCE && mj_yaw.abs() < YAW_TOLERANCE,
        "MuJoCo: left {mj_left}, yaw {mj_yaw}"
    );
}

#[test]
fn mujoco_agrees_with_rapier_at_the_default_physics() {
    compare(&PhysicsParams::default());
}

/// A finer rapier: the convergence study's reference.
#[test]
fn mujoco_agrees_with_rapier_at_a_fine_rapier_step() {
    // The convergence study's reference (docs/physics.md, "Convergence").
    compare(&PhysicsParams {
        dt: 0.001,
        solver_iterations: 8,
        pgs_iterations: 8,
        ..PhysicsParams::default()
    });
}
