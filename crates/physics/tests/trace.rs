//! The frames recorded within moves for the 3D replay (src/trace.rs, docs/replay.md):
//! off by default and without effect on the simulation, taken at the documented steps,
//! with the contacts and support polygon the stability test sees, link poses that place
//! the URDF geometry where the simulation has it, and the same frames for a fall
//! replayed from its record as for one simulated again.

mod common;
use common::{cmd, model, rng};

use gaitlab_core::action::{Command, N_LEGS};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::stability::support_margin;
use gaitlab_physics::{Frame, Shape};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A short walk: two stable moves and a fall (every right leg lifted) with its set-back.
const WALK: [&str; 3] = ["21212121", "12121212", "11113333"];

#[test]
fn recording_is_off_by_default_and_changes_nothing_simulated() {
    let run = |every: Option<u64>| {
        let mut m = model();
        m.record_frames(every);
        let mut obs = vec![m.reset(&Command::STANDING, Pose::default()).unwrap()];
        for c in WALK {
            obs.push(m.execute(&cmd(c), &mut rng()).unwrap());
        }
        (obs, m.steps_taken(), m.take_frames().len())
    };
    let (plain, steps, none) = run(None);
    assert_eq!(none, 0, "no frames unless asked for");
    let (recorded, recorded_steps, frames) = run(Some(10));
    assert_eq!(plain, recorded);
    assert_eq!(steps, recorded_steps);
    assert!(frames > 0);
}

#[test]
fn frames_come_every_n_steps_from_each_command_start_and_at_its_end() {
    let every = 7;
    let mut m = model();
    m.record_frames(Some(every));
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    let settled = m.steps_taken();
    let reset = m.take_frames();
    // Every 7th step of the settling (not the placement: its world has not stepped
    // yet), and where it ends.
    assert_eq!(reset[0].step, every);
    assert!(reset.iter().all(|f| f.command.is_none()));
    assert_eq!(reset.last().unwrap().step, settled);
    for f in &reset[..reset.len() - 1] {
        assert_eq!(f.step % every, 0, "{}", f.step);
    }
    let o = m.execute(&cmd(WALK[0]), &mut rng()).unwrap();
    let end = m.steps_taken();
    let frames = m.take_frames();
    assert!(frames.iter().all(|f| f.command == Some(0)));
    let steps: Vec<u64> = frames.iter().map(|f| f.step).collect();
    let mut expected: Vec<u64> = (1..)
        .map(|k| settled + k * every)
        .take_while(|&s| s <= end)
        .collect();
    if expected.last() != Some(&end) {
        expected.push(end);
    }
    assert_eq!(steps, expected);
    let dt = m.params().dt;
    for f in &frames {
        assert_eq!(f.time, f.step as f64 * dt);
        assert_eq!(f.links.len(), m.link_geometry().len());
    }
    // The last frame is the state the command ended in.
    assert_eq!(frames.last().unwrap().contacts, o.contacts);
    m.execute(&cmd(WALK[1]), &mut rng()).unwrap();
    assert!(m.take_frames().iter().all(|f| f.command == Some(1)));
    // A reset starts the command count again.
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    m.execute(&cmd(WALK[0]), &mut rng()).unwrap();
    assert_eq!(m.take_frames().last().unwrap().command, Some(0));
}

#[test]
fn contacts_support_polygon_and_centre_of_mass_are_those_the_stability_test_uses() {
    let mut m = model();
    m.record_frames(Some(10));
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    // Standing: all eight feet down; the polygon is the hull of the foot centres and
    // holds the centre of mass.
    let last = m.take_frames().pop().unwrap();
    assert_eq!(last.contacts, [true; N_LEGS]);
    let feet: Vec<(f64, f64)> = m.foot_positions().iter().map(|p| (p[0], p[1])).collect();
    let corners: Vec<(f64, f64)> = last
        .support
        .iter()
        .map(|c| (f64::from(c[0]), f64::from(c[1])))
        .collect();
    assert!(corners.len() >= 3 && corners.len() <= N_LEGS);
    for c in &corners {
        assert!(
            feet.iter()
                .any(|f| (f.0 - c.0).abs() < 1e-6 && (f.1 - c.1).abs() < 1e-6),
            "corner {c:?} is no foot"
        );
    }
    let com = m.centre_of_mass();
    assert!((f64::from(last.com[0]) - com[0]).abs() < 1e-6);
    assert!((f64::from(last.com[1]) - com[1]).abs() < 1e-6);
    let inside = support_margin(&corners, (com[0], com[1])).unwrap();
    let all_feet = support_margin(&feet, (com[0], com[1])).unwrap();
    assert!((inside - all_feet).abs() < 1e-6, "{inside} vs {all_feet}");
    // Every frame's polygon is spanned by that frame's feet in contact only.
    m.execute(&cmd(WALK[0]), &mut rng()).unwrap();
    for f in m.take_frames() {
        let down = f.contacts.iter().filter(|c| **c).count();
        assert!(
            f.support.len() <= down,
            "{} corners, {down} feet",
            f.support.len()
        );
    }
}

/// World position of a point given in a link frame posed by `p`.
fn place(p: &[f32; 7], local: [f64; 3]) -> [f64; 3] {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        f64::from(p[6]),
        f64::from(p[3]),
        f64::from(p[4]),
        f64::from(p[5]),
    ));
    let w = q * Vector3::from(local) + Vector3::new(p[0], p[1], p[2]).map(f64::from);
    [w.x, w.y, w.z]
}

#[test]
fn link_poses_put_the_urdf_geometry_where_the_simulation_has_it() {
    let mut m = model();
    m.record_frames(Some(10));
    m.reset(&cmd("21212121"), Pose::default()).unwrap();
    m.execute(&cmd("12121212"), &mut rng()).unwrap();
    let frame = m.take_frames().pop().unwrap();
    let geometry = m.link_geometry().to_vec();
    // Body, eight coxas, eight legs (the feet merged into the legs, as simulated).
    assert_eq!(geometry.len(), 17);
    assert!(geometry.iter().all(|l| !l.shapes.is_empty()));
    // Each foot sphere, drawn from its link's pose, is where the simulation's foot is.
    let mut spheres = Vec::new();
    for (link, g) in geometry.iter().enumerate() {
        for s in &g.shapes {
            if let Shape::Sphere { .. } = s.shape {
                let o = s.origin;
                // A sphere's rotation does not matter: only its centre.
                spheres.push(place(&frame.links[link], [o[0], o[1], o[2]]));
            }
        }
    }
    assert_eq!(spheres.len(), N_LEGS);
    for foot in m.foot_positions() {
        let nearest = spheres
            .iter()
            .map(|s| (0..3).map(|i| (s[i] - foot[i]).powi(2)).sum::<f64>().sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-4,
            "foot {foot:?}: nearest drawn sphere {nearest} m away"
        );
    }
    // Unit quaternions.
    for p in &frame.links {
        let n = (p[3..].iter().map(|v| v * v).sum::<f32>()).sqrt();
        assert!((n - 1.0).abs() < 1e-4, "{n}");
    }
}

/// Frames of the latest command, steps counted from its start, command index dropped.
fn relative(frames: &[Frame]) -> Vec<Frame> {
    let t0 = frames.first().map_or(0, |f| f.step);
    frames
        .iter()
        .map(|f| Frame {
            step: f.step - t0,
            time: 0.0,
            command: None,
            ..f.clone()
        })
        .collect()
}

#[test]
fn a_fall_replayed_from_its_record_has_the_frames_of_one_simulated_again() {
    let fall = cmd("11113333");
    let mut replayed = model();
    replayed.record_frames(Some(10));
    replayed.reset(&Command::STANDING, Pose::default()).unwrap();
    replayed.execute(&fall, &mut rng()).unwrap();
    replayed.take_frames();
    replayed.execute(&fall, &mut rng()).unwrap();
    let again = replayed.take_frames();
    assert!(again.iter().all(|f| f.command == Some(1)));
    // Simulated: fall, a different fall, then this one from the same set-back stance
    // (as in tests/physics.rs).
    let mut simulated = model();
    simulated.record_frames(Some(10));
    simulated
        .reset(&Command::STANDING, Pose::default())
        .unwrap();
    simulated.execute(&fall, &mut rng()).unwrap();
    simulated.execute(&cmd("33331111"), &mut rng()).unwrap();
    simulated.take_frames();
    simulated.execute(&fall, &mut rng()).unwrap();
    let fresh = simulated.take_frames();
    // The first frame of a command is 10 steps in; compare from the command's start.
    let (again, fresh) = (relative(&again), relative(&fresh));
    assert_eq!(again.len(), fresh.len());
    for (k, (a, b)) in again.iter().zip(&fresh).enumerate() {
        assert!(
            a == b,
            "frame {k}: {:?} vs {:?}",
            (a.step, a.contacts),
            (b.step, b.contacts)
        );
    }
    assert!(again.iter().all(|f| f.com.iter().all(|c| c.is_finite())));
    // Within the fall the robot tips: some frame has fewer than three feet down, and
    // the set-back puts it on all eight again.
    assert!(again
        .iter()
        .any(|f| f.contacts.iter().filter(|c| **c).count() < 8));
    assert_eq!(again.last().unwrap().contacts, [true; N_LEGS]);
}
