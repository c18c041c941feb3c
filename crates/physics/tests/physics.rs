//! Behaviour of the rapier3d model of OCT1-b (src/physics.rs): standing, the paper's
//! Example 1 and the turning sign, falls, real foot contacts, determinism, bad input.

mod common;
use common::{cmd, model, rng};

use gaitlab_core::action::{Command, Leg, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::command_margin;
use gaitlab_physics::Overrides;
use gaitlab_physics::{PhysicsError, PhysicsModel, PhysicsParams};

fn pose(o: &Observation) -> Pose {
    o.pose.expect("the physics model knows its pose")
}

/// Largest |measured − Table 1| joint angle, degrees.
fn joint_error_deg(o: &Observation, c: &Command) -> f64 {
    o.joints_deg
        .iter()
        .zip(c.joint_angles_deg())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The motion of `to` executed from a fresh reset in `from`, in the starting body frame:
/// (forward, left, yaw).
fn motion(from: &str, to: &str) -> (f64, f64, f64, Observation) {
    let mut m = model();
    let start = pose(&m.reset(&cmd(from), Pose::default()).unwrap());
    let o = m.execute(&cmd(to), &mut rng()).unwrap();
    let end = pose(&o);
    let (s, c) = start.theta.sin_cos();
    let (dx, dy) = (end.x - start.x, end.y - start.y);
    (
        c * dx + s * dy,
        -s * dx + c * dy,
        end.theta - start.theta,
        o,
    )
}

#[test]
fn standing_is_stable_on_all_eight_feet_at_hip_height() {
    let mut m = model();
    let o = m.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(o.stable, "{o:?}");
    assert_eq!(o.contacts, [true; N_LEGS]);
    let margin = o.margin.expect("eight feet span a polygon");
    let expected = command_margin(&RobotSpec::oct1b(), &Command::STANDING).unwrap();
    assert!(
        (margin - expected).abs() < 0.01,
        "{margin} vs geometry {expected}"
    );
    let (roll, pitch, height) = m.roll_pitch_height();
    // URDF header: the hip plane sits 0.144 m up at alpha = -10 deg (minus a fraction of a
    // millimetre of contact penetration).
    assert!((height - 0.144).abs() < 0.002, "height {height}");
    assert!(roll.abs() < 0.005 && pitch.abs() < 0.005, "{roll} {pitch}");
    assert!(!m.body_touches_ground() && !m.fallen());
    let err = joint_error_deg(&o, &Command::STANDING);
    assert!(
        err < m.params().joint_tolerance.to_degrees(),
        "joint error {err}°"
    );
    assert!(m.steps_taken() > 0 && m.sim_time() >= m.params().min_settle_time);
}

#[test]
fn reset_places_the_robot_at_the_requested_pose() {
    let mut m = model();
    let at = Pose {
        x: 0.5,
        y: -0.2,
        theta: 1.0,
    };
    let p = pose(&m.reset(&Command::STANDING, at).unwrap());
    assert!(
        (p.x - at.x).abs() < 0.005 && (p.y - at.y).abs() < 0.005,
        "{p:?}"
    );
    assert!((p.theta - at.theta).abs() < 0.01, "{p:?}");
}

#[test]
fn feet_sit_where_the_robot_spec_puts_them() {
    // Checks the joint sign conventions of the rapier model against the spec's kinematics.
    let robot = RobotSpec::oct1b();
    let c = cmd("13133131");
    let mut m = model();
    m.reset(&c, Pose::default()).unwrap();
    let stance = robot.stance(&c);
    let feet = m.foot_positions();
    let body_z = m.roll_pitch_height().2;
    for (i, leg) in Leg::ALL.iter().enumerate() {
        let spec = &robot.legs[i];
        let q = c.joint_angles_deg().map(f64::to_radians);
        let sole = spec.foot_sole(q[2 * i], q[2 * i + 1]);
        let (x, y, z) = (feet[i][0], feet[i][1], feet[i][2] - spec.foot_radius);
        assert!(
            (x - sole.x).abs() < 0.003 && (y - sole.y).abs() < 0.003,
            "{leg}: {feet:?}"
        );
        assert!((z - (body_z + sole.z)).abs() < 0.003, "{leg}: z {z}");
        assert!((stance.feet[i].z > 0.01) != c.0[i].is_down(), "{leg}");
    }
}

#[test]
fn example_1_all_feet_pushing_back_moves_the_body_forward() {
    // Paper §4, Example 1: 11111111 → 22222222, every leg swings back on the ground.
    let (fwd, left, yaw, o) = motion("11111111", "22222222");
    println!("Example 1: forward {fwd:+.4} m, left {left:+.4} m, yaw {yaw:+.4} rad");
    assert!(fwd > 0.03, "forward {fwd}");
    assert!(
        left.abs() < 0.02 && yaw.abs() < 0.05,
        "left {left}, yaw {yaw}"
    );
    assert!(o.stable && o.contacts == [true; N_LEGS], "{o:?}");
}

/// Example 1's forward motion under `params`.
fn example_1_forward(params: PhysicsParams) -> f64 {
    let mut m =
        PhysicsModel::new(&RobotSpec::oct1b(), OCT1B_URDF, EMBEDDED_URDF_LABEL, params).unwrap();
    let a = m.reset(&cmd("11111111"), Pose::default()).unwrap();
    let b = m.move_to(&cmd("22222222")).unwrap();
    pose(&a).displacement_to(&pose(&b)).forward_cm
}

#[test]
fn the_servo_ramp_is_exact_within_a_step_so_the_stride_does_not_depend_on_dt() {
    // Every substep gets the ramp's target and velocity at its own end
    // (docs/physics.md "How a command runs"). When the targets moved once per step of
    // 10 ms with 8 substeps, the motors caught up at the start of each step, stop and
    // go, and the feet slipped: Example 1 made 6.73 cm at 10 ms against 7.55 at 2 ms.
    let at = |dt: f64, substeps: usize| {
        example_1_forward(PhysicsParams {
            dt,
            solver_iterations: substeps,
            pgs_iterations: 8,
            ..PhysicsParams::default()
        })
    };
    let fine = at(0.002, 4);
    for (dt, substeps) in [(0.01, 8), (0.005, 4), (0.004, 2), (0.01, 1)] {
        let f = at(dt, substeps);
        println!(
            "Example 1 at {} ms, {substeps} substeps: {f:.3} cm (2 ms, 4: {fine:.3})",
            dt * 1e3
        );
        assert!(
            (f - fine).abs() < 0.02 * fine,
            "{dt} s × {substeps}: {f} cm vs {fine}"
        );
    }
}

#[test]
fn left_legs_pushing_back_and_right_legs_pulling_turn_the_body() {
    // Paper §4, Example 2: left legs 1 → 2 (push back while down), right legs 2 → 1 (swing
    // forward on the ground). Eq (20) as printed calls this a left turn.
    let (fwd, left, yaw, o) = motion("11112222", "22221111");
    let sense = if yaw < 0.0 {
        "right (clockwise)"
    } else {
        "left (counter-clockwise)"
    };
    println!("Example 2: yaw {yaw:+.4} rad = {:+.1}°, a {sense} turn; forward {fwd:+.4} m, left {left:+.4} m", yaw.to_degrees());
    assert!(yaw.abs() > 0.1, "yaw {yaw}");
    assert!(
        fwd.abs() < 0.02 && left.abs() < 0.02,
        "forward {fwd}, left {left}"
    );
    assert!(o.stable, "{o:?}");
}

#[test]
fn lifting_all_right_legs_is_a_fall_and_the_robot_is_set_back() {
    let mut m = model();
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    // One stable step first, so that "set back" has somewhere to go that is not the start.
    let stood = pose(&m.execute(&cmd("22222222"), &mut rng()).unwrap());
    assert!(stood.x > 0.03, "{stood:?}");
    let o = m.execute(&cmd("11113333"), &mut rng()).unwrap();
    let out = m.last_outcome();
    println!("11113333: {o:?}, {out:?}");
    // OCT1-b tips over onto its lifted right legs: the body stays clear of the ground,
    // and the feet then in contact may even enclose the centre of mass, but it has fallen.
    assert!(!o.stable, "{o:?}");
    assert!(
        out.fell && out.restored && out.tilt > m.params().fall_tilt,
        "{out:?}"
    );
    // Set back where it stood, in the configuration it had (the boat model's rule).
    let p = pose(&o);
    assert!(
        (p.x - stood.x).abs() < 0.005 && p.y.abs() < 0.01 && p.theta.abs() < 0.02,
        "{p:?} vs {stood:?}"
    );
    assert!(joint_error_deg(&o, &cmd("22222222")) < 1.0, "{o:?}");
    assert_eq!(o.contacts, [true; N_LEGS]);
    assert!(!m.fallen());
    // And it walks on from there.
    let o = m.execute(&cmd("11111111"), &mut rng()).unwrap();
    assert!(o.stable && !m.last_outcome().restored, "{o:?}");
}

#[test]
fn feet_in_codes_1_and_2_touch_and_feet_in_codes_3_and_4_do_not() {
    let robot = RobotSpec::oct1b();
    // Statically stable by the geometry with four legs lifted (tetrapod stances).
    for c in ["13133131", "31311313", "14144141"].map(cmd) {
        assert!(command_margin(&robot, &c).is_some_and(|m| m > 0.05), "{c}");
        let mut m = model();
        m.reset(&Command::STANDING, Pose::default()).unwrap();
        let o = m.execute(&c, &mut rng()).unwrap();
        assert!(o.stable, "{c}: {o:?}");
        for leg in Leg::ALL {
            assert_eq!(
                o.contacts[leg.index()],
                c.leg(leg).is_down(),
                "{c} {leg}: {o:?}"
            );
        }
        assert!(o.margin.is_some_and(|x| x > 0.0));
    }
}

const SEQUENCE: [&str; 10] = [
    "13133131", "24244242", "21211212", "31311313", "42422424", "12122121", "22221111", "11113333",
    "11111111", "22222222",
];

fn trajectory(m: &mut PhysicsModel) -> Vec<(Vec<u64>, [bool; N_LEGS], bool)> {
    let mut rng = rng();
    let mut out = Vec::new();
    let mut record = |o: Observation, m: &PhysicsModel| {
        let p = pose(&o);
        let (r, pi, h) = m.roll_pitch_height();
        let mut bits: Vec<u64> = o.joints_deg.iter().map(|x| x.to_bits()).collect();
        bits.extend([p.x, p.y, p.theta, r, pi, h].map(f64::to_bits));
        bits.push(o.margin.map_or(u64::MAX, f64::to_bits));
        out.push((bits, o.contacts, o.stable));
    };
    let o = m.reset(&Command::STANDING, Pose::default()).unwrap();
    record(o, m);
    for c in SEQUENCE {
        let o = m.execute(&cmd(c), &mut rng).unwrap();
        record(o, m);
    }
    out
}

#[test]
fn same_inputs_give_a_bit_identical_trajectory() {
    let (mut a, mut b) = (model(), model());
    let ta = trajectory(&mut a);
    assert_eq!(ta, trajectory(&mut b));
    assert_eq!(a.steps_taken(), b.steps_taken());
    // A reset forgets everything: a used model replays the same trajectory.
    b.execute(&cmd("44444444"), &mut rng()).unwrap();
    assert_eq!(ta, trajectory(&mut b));
}

fn load_error(xml: &str, params: PhysicsParams) -> PhysicsError {
    match PhysicsModel::new(&RobotSpec::oct1b(), xml, "test.urdf", params) {
        Ok(_) => panic!("bad input accepted"),
        Err(e) => e,
    }
}

#[test]
fn malformed_urdf_is_an_error() {
    let e = load_error(
        &OCT1B_URDF[..OCT1B_URDF.len() / 2],
        PhysicsParams::default(),
    );
    assert!(matches!(e, PhysicsError::Urdf(_)), "{e:?}");
    assert!(e.to_string().contains("test.urdf"), "{e}");
}

#[test]
fn urdf_link_without_inertial_is_an_error() {
    let start = OCT1B_URDF.find("<link name=\"R3_coxa\">").unwrap();
    let open = start + OCT1B_URDF[start..].find("<inertial>").unwrap();
    let close = open + OCT1B_URDF[open..].find("</inertial>").unwrap() + "</inertial>".len();
    let xml = format!("{}{}", &OCT1B_URDF[..open], &OCT1B_URDF[close..]);
    let e = load_error(&xml, PhysicsParams::default());
    assert!(matches!(e, PhysicsError::Urdf(_)), "{e:?}");
    assert!(e.to_string().contains("R3_coxa"), "{e}");
}

#[test]
fn invalid_params_are_an_error_naming_the_field() {
    let params = PhysicsParams {
        dt: -0.01,
        ..PhysicsParams::default()
    };
    let e = load_error(OCT1B_URDF, params);
    assert!(matches!(e, PhysicsError::Params { .. }), "{e:?}");
    assert!(e.to_string().contains("physics.dt"), "{e}");
}

#[test]
fn spec_joint_missing_from_the_urdf_is_an_error() {
    let mut robot = RobotSpec::oct1b();
    robot.legs[6].alpha.name = "R3_knee".into();
    match PhysicsModel::new(&robot, OCT1B_URDF, "test.urdf", PhysicsParams::default()) {
        Ok(_) => panic!("accepted a spec the URDF does not match"),
        Err(e) => assert!(e.to_string().contains("R3_knee"), "{e}"),
    }
}

fn overridden(items: &[&str]) -> (RobotSpec, PhysicsModel) {
    let o = Overrides::parse(items).expect("valid overrides");
    PhysicsModel::with_overrides(
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        &o,
        PhysicsParams::default(),
    )
    .expect("the overridden robot loads")
}

#[test]
fn overrides_reach_the_simulated_robot() {
    let (_, mut nominal) = overridden(&[]);
    nominal.reset(&Command::STANDING, Pose::default()).unwrap();
    let h0 = nominal.roll_pitch_height().2;
    let m0 = nominal.centre_of_mass();

    // Longer legs stand the body higher: hip height 0.144 m at alpha = -10 deg comes
    // from the legs (the foot sphere included), so it scales with them.
    let (spec, mut long) = overridden(&["leg_scale=1.3"]);
    long.reset(&Command::STANDING, Pose::default()).unwrap();
    let h = long.roll_pitch_height().2;
    assert!((h / h0 - 1.3).abs() < 0.02, "height {h} vs {h0}");
    let foot = long.foot_positions()[0];
    let stance = spec.stance(&Command::STANDING);
    assert!((foot[0] - stance.feet[0].x).abs() < 0.003, "{foot:?}");

    // A heavier body pulls the centre of mass toward the body's own centre and sinks
    // the feet no deeper than contact penetration.
    let (spec, mut heavy) = overridden(&["body_mass=3"]);
    assert!((spec.total_mass() - (RobotSpec::oct1b().total_mass() + 2.0)).abs() < 1e-9);
    let o = heavy.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(o.stable && o.contacts == [true; N_LEGS], "{o:?}");
    let m = heavy.centre_of_mass();
    assert!(
        m[2] > m0[2],
        "the body sits above the legs' mass: {m:?} vs {m0:?}"
    );

    // Friction and motor gains land in the physics parameters.
    let (_, m) = overridden(&["friction=0.3", "kp=400", "kd=2"]);
    let p = m.params();
    assert_eq!(
        (p.ground_friction, p.motor_stiffness, p.motor_damping),
        (0.3, 400.0, 2.0)
    );

    // The effort limit caps the motors: at 0.01 N m the joints cannot hold their
    // targets under the robot's weight and sag by degrees (friction at the splayed feet
    // still holds the robot up); at the URDF's 1.5 N m they hold within 0.1 degree.
    let (_, mut weak) = overridden(&["effort=0.01"]);
    let o = weak.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(joint_error_deg(&o, &Command::STANDING) > 2.0, "{o:?}");
    let o = nominal.reset(&Command::STANDING, Pose::default()).unwrap();
    assert!(joint_error_deg(&o, &Command::STANDING) < 0.1, "{o:?}");
}

#[test]
fn slower_servos_take_longer_for_the_same_move() {
    let run = |items: &[&str]| {
        let (_, mut m) = overridden(items);
        m.reset(&Command::STANDING, Pose::default()).unwrap();
        m.execute(&cmd("22222222"), &mut rng()).unwrap();
        m.last_outcome().duration
    };
    let (fast, slow) = (run(&[]), run(&["velocity=1"]));
    // beta moves 46 deg = 0.80 rad: 0.16 s at 5 rad/s, 0.80 s at 1 rad/s.
    assert!(slow > fast + 0.5, "{slow} vs {fast}");
}

#[test]
fn bad_overrides_are_errors_naming_the_parameter() {
    for (items, needle) in [
        (vec!["frction=0.5"], "frction"),
        (vec!["leg_scale=-1"], "leg_scale"),
        (vec!["kp=nan"], "kp"),
        (vec!["body_mass"], "NAME=VALUE"),
    ] {
        let e = Overrides::parse(&items).unwrap_err().to_string();
        assert!(e.contains(needle), "{items:?}: {e}");
    }
}

#[test]
fn move_to_leaves_a_fallen_robot_where_it_fell() {
    let mut m = model();
    m.reset(&Command::STANDING, Pose::default()).unwrap();
    let o = m.move_to(&cmd("11113333")).unwrap();
    assert!(!o.stable && m.fallen(), "{o:?}");
    assert!(m.last_outcome().fell && m.last_outcome().restored);
    // Lying on its lifted right legs, not set back into 11111111.
    assert!(joint_error_deg(&o, &cmd("11113333")) < 5.0, "{o:?}");
}

/// A move ends once the body has stayed at rest for `rest_window`: a longer window
/// makes the same move last about that much longer, and changes nothing else.
#[test]
fn a_move_ends_after_the_body_has_rested_for_the_window() {
    let timed = |rest_window: f64| {
        let mut m = PhysicsModel::new(
            &RobotSpec::oct1b(),
            OCT1B_URDF,
            EMBEDDED_URDF_LABEL,
            PhysicsParams {
                rest_window,
                ..PhysicsParams::default()
            },
        )
        .unwrap();
        m.reset(&Command::STANDING, Pose::default()).unwrap();
        let o = m.move_to(&cmd("22222222")).unwrap();
        (m.last_outcome().duration, pose(&o).x, o.stable)
    };
    let dt = PhysicsParams::default().dt;
    let (short, x_short, stable_short) = timed(0.05);
    let (long, x_long, stable_long) = timed(0.25);
    assert!(stable_short && stable_long);
    assert!(
        long - short >= 0.2 - dt - 1e-9,
        "a 0.2 s longer window lengthened the move by {:.3} s",
        long - short
    );
    // At rest means at rest: waiting longer does not move the robot.
    assert!((x_long - x_short).abs() < 1e-4, "{x_short} vs {x_long}");
}

/// The same fall from the same set-back stance is replayed, not simulated again: the
/// replay must report exactly what simulating it reports, step count included.
#[test]
fn a_repeated_fall_from_a_set_back_stance_reports_what_simulating_it_does() {
    let fall = cmd("11113333"); // every right leg lifted: tips to the right
    let mut replayed = model();
    replayed.reset(&Command::STANDING, Pose::default()).unwrap();
    let first = replayed.execute(&fall, &mut rng()).unwrap();
    assert!(!first.stable && replayed.last_outcome().fell);
    let t1 = replayed.sim_time();
    let again = replayed.execute(&fall, &mut rng()).unwrap();
    let t2 = replayed.sim_time();
    // A second model, its second fall simulated: a set-back stance differs from the
    // reset's placement, so fall once, then a different fall, then this one.
    let mut simulated = model();
    simulated
        .reset(&Command::STANDING, Pose::default())
        .unwrap();
    simulated.execute(&fall, &mut rng()).unwrap();
    assert_eq!(simulated.sim_time(), t1);
    let other = cmd("33331111");
    simulated.execute(&other, &mut rng()).unwrap();
    let before = simulated.steps_taken();
    let fresh = simulated.execute(&fall, &mut rng()).unwrap();
    assert_eq!(again, fresh);
    assert_eq!(replayed.last_outcome(), simulated.last_outcome());
    assert_eq!(
        ((t2 - t1) / PhysicsParams::default().dt).round() as u64,
        simulated.steps_taken() - before
    );
}

/// Seed 4's move `41423132 → 42124224` leans (about 0.09 rad at 0.3 s, near
/// `fall_tilt`; past it at coarser settings) and rocks back onto its feet: the move ends
/// once the robot is at rest again, upright, and it is no fall. (A one-step rest test
/// that also accepted "still and tilted" could end it at the lean and score a fall.)
#[test]
fn a_lean_the_robot_recovers_from_is_not_a_fall() {
    let run = |max_command_time: f64| {
        let params = PhysicsParams {
            max_command_time,
            ..PhysicsParams::default()
        };
        let mut m = PhysicsModel::new(&RobotSpec::oct1b(), OCT1B_URDF, EMBEDDED_URDF_LABEL, params)
            .unwrap();
        m.reset(&cmd("41423132"), Pose::default()).unwrap();
        let o = m.move_to(&cmd("42124224")).unwrap();
        (o.stable, m.last_outcome())
    };
    // Cut off at 0.3 s, the body is leaning.
    let (_, lean) = run(0.3);
    assert!(lean.tilt > 0.05, "{lean:?}");
    let (stable, out) = run(1.0);
    assert!(stable && !out.fell, "{out:?}");
    assert!(out.tilt < 0.02, "ends level: {out:?}");
    assert!(out.duration > 0.4, "{out:?}");
}
