//! Behaviour of the boat-vs-physics cross-check (src/crosscheck.rs): the sample, the
//! determinism of the parallel run, the 2×2 table, clear-cut commands, and the foot
//! contacts of commands both models call stable.

use std::collections::HashSet;

use gaitlab_boat::BoatParams;
use gaitlab_core::action::{Command, Leg, N_COMMANDS, N_LEGS};
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use gaitlab_core::progress::{Counter, Silent};
use gaitlab_core::robot::RobotSpec;
use gaitlab_lab::crosscheck::{
    cross_check, cross_check_with, sample_commands, CrossCheck, CrossCheckOptions, CrossCheckRow,
    DisagreementKind, Placement,
};
use gaitlab_physics::{PhysicsError, PhysicsModel, PhysicsParams};

fn make_model() -> Result<PhysicsModel, PhysicsError> {
    PhysicsModel::new(
        &RobotSpec::oct1b(),
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        PhysicsParams::default(),
    )
}

fn min_margin() -> f64 {
    BoatParams::default().min_margin
}

fn check(commands: &[Command]) -> (CrossCheck, Vec<CrossCheckRow>) {
    cross_check(
        &RobotSpec::oct1b(),
        &make_model,
        commands,
        min_margin(),
        &Silent,
    )
    .expect("the physics model runs")
}

fn cmd(s: &str) -> Command {
    s.parse().expect("a valid command")
}

#[test]
fn a_physics_model_can_move_to_a_worker_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<PhysicsModel>();
}

#[test]
fn sampling_is_deterministic_distinct_and_seed_dependent() {
    let a = sample_commands(500, 7);
    assert_eq!(a.len(), 500);
    assert_eq!(a, sample_commands(500, 7));
    let distinct: HashSet<_> = a.iter().collect();
    assert_eq!(distinct.len(), 500);
    let b = sample_commands(500, 8);
    assert_ne!(a, b);
    // Two independent 500-samples of 65 536 share about 4 commands, never most of them.
    let common = b.iter().filter(|c| distinct.contains(c)).count();
    assert!(common < 50, "{common} commands in common");
    // Uniform: about a quarter of the sampled legs have each code.
    let ones = a.iter().flat_map(|c| c.0).filter(|l| l.code() == 1).count();
    let share = ones as f64 / (500.0 * N_LEGS as f64);
    assert!((share - 0.25).abs() < 0.03, "code 1 share {share}");
}

#[test]
fn oversized_samples_clamp_to_every_command() {
    let all = sample_commands(N_COMMANDS + 10, 1);
    assert_eq!(all.len(), N_COMMANDS);
    let distinct: HashSet<_> = all.iter().collect();
    assert_eq!(distinct.len(), N_COMMANDS);
    assert!(sample_commands(0, 1).is_empty());
}

#[test]
fn a_cross_check_is_reproducible_and_independent_of_chunking() {
    let commands = sample_commands(40, 3);
    let calls = Counter::default();
    let robot = RobotSpec::oct1b();
    let (a, rows_a) = cross_check(&robot, &make_model, &commands, min_margin(), &calls)
        .expect("the physics model runs");
    assert_eq!(calls.ticks(), 40, "a tick per command");
    let (b, rows_b) = check(&commands);
    assert_eq!(a, b);
    assert_eq!(rows_a, rows_b);
    // One model for all 40 (state carried from command to command, if any) and one
    // model per 3 commands must agree bit for bit with the default split.
    for chunks in [1, 13] {
        let options = CrossCheckOptions {
            chunks: Some(chunks),
            ..CrossCheckOptions::default()
        };
        let (c, rows_c) = cross_check_with(&robot, &make_model, &commands, &options, &Silent)
            .expect("the physics model runs");
        assert_eq!(c, a, "{chunks} chunks");
        for (x, y) in rows_c.iter().zip(&rows_a) {
            assert_eq!(
                x.physics_margin.map(f64::to_bits),
                y.physics_margin.map(f64::to_bits)
            );
            assert_eq!(x.physics_height.to_bits(), y.physics_height.to_bits());
        }
        assert_eq!(rows_c, rows_a);
    }
    // Rows follow the input order.
    let names: Vec<String> = commands.iter().map(|c| c.to_string()).collect();
    let row_names: Vec<String> = rows_a.iter().map(|r| r.command.clone()).collect();
    assert_eq!(row_names, names);
}

#[test]
fn the_table_and_the_kinds_add_up() {
    let commands = sample_commands(40, 5);
    let (s, rows) = check(&commands);
    let t = &s.table;
    assert_eq!(s.sampled, 40);
    assert_eq!(t.total(), 40);
    assert_eq!(
        t.both_stable + t.boat_only + t.physics_only + t.both_unstable,
        40
    );
    let agree = (t.both_stable + t.both_unstable) as f64 / 40.0;
    assert_eq!(s.agreement, agree);
    let by_boat = |boat: bool| -> usize {
        s.disagreements
            .iter()
            .filter(|k| k.kind.boat_stable() == boat)
            .map(|k| k.tally.count)
            .sum()
    };
    assert_eq!(by_boat(true), t.boat_only);
    assert_eq!(by_boat(false), t.physics_only);
    assert_eq!(s.disagreements.len(), DisagreementKind::ALL.len());
    for r in &rows {
        assert_eq!(r.disagreement.is_some(), r.boat_stable != r.physics_stable);
        assert_eq!(r.feet_in_contact, r.physics_contacts.matches('1').count());
        // Physics stable means upright on a support polygon around the centre of mass.
        if r.physics_stable {
            assert!(!r.physics_fell && r.physics_margin.is_some_and(|m| m > 0.0));
        }
    }
    assert_eq!(s.foot_contacts.pairs, 8 * t.both_stable);
    assert_eq!(
        s.foot_contacts.matching_pairs
            + s.foot_contacts.down_foot_off
            + s.foot_contacts.lifted_foot_on,
        s.foot_contacts.pairs
    );
    let md = s.markdown();
    assert!(md.contains("on 40 commands"), "{md}");
    assert!(md.contains(&format!("| stable | {} | {} |", t.both_stable, t.boat_only)));
}

#[test]
fn lifting_a_whole_side_is_unstable_in_both_and_standing_is_stable_in_both() {
    // Command order is L1 L2 L3 L4 R1 R2 R3 R4: 11113333 lifts every right leg.
    let side: Command = cmd("11113333");
    for leg in Leg::ALL {
        assert_eq!(side.leg(leg).is_down(), leg.is_left());
    }
    let (s, rows) = check(&[side, Command::STANDING]);
    let (lifted, standing) = (&rows[0], &rows[1]);

    assert!(!lifted.boat_stable, "{lifted:?}");
    assert!(!lifted.physics_stable, "{lifted:?}");
    // Four collinear-ish left feet: the centre of mass is well outside their polygon.
    assert!(lifted.boat_margin.is_none_or(|m| m < 0.0), "{lifted:?}");

    assert!(
        standing.boat_stable && standing.physics_stable,
        "{standing:?}"
    );
    assert!(!standing.physics_fell);
    assert_eq!(standing.feet_in_contact, 8);
    assert!(standing.contacts_match);
    assert_eq!(standing.physics_contacts, "11111111");
    assert!(standing.physics_margin.is_some_and(|m| m > 0.0));

    assert_eq!(s.table.both_unstable, 1);
    assert_eq!(s.table.both_stable, 1);
    assert_eq!(s.agreement, 1.0);
    assert_eq!(s.foot_contacts.matching_pairs, 8);
}

#[test]
fn executing_from_standing_is_an_option() {
    let options = CrossCheckOptions {
        placement: Placement::FromStanding,
        ..CrossCheckOptions::default()
    };
    let (s, rows) = cross_check_with(
        &RobotSpec::oct1b(),
        &make_model,
        &[Command::STANDING, cmd("11113333")],
        &options,
        &Silent,
    )
    .expect("the physics model runs");
    assert_eq!(s.placement, Placement::FromStanding);
    assert!(rows[0].physics_stable && rows[0].contacts_match);
    assert!(!rows[1].physics_stable);
}

/// Rows of `commands` that both models call stable with a boat margin of at least
/// `min_boat_margin` (m), the first `n` of them, and the descriptions of those whose feet
/// do not touch the ground as coded.
fn coded_contacts(
    commands: &[Command],
    min_boat_margin: f64,
    n: usize,
) -> (Vec<CrossCheckRow>, Vec<String>) {
    let (s, rows) = check(commands);
    let stable: Vec<CrossCheckRow> = rows
        .into_iter()
        .filter(|r| r.boat_stable && r.physics_stable)
        .filter(|r| r.boat_margin.is_some_and(|m| m >= min_boat_margin))
        .take(n)
        .collect();
    assert_eq!(stable.len(), n, "{:?}", s.table);
    let bad = stable
        .iter()
        .filter(|r| !r.contacts_match)
        .map(|r| {
            format!(
                "{} contacts {} boat margin {:?} tilt {:.4}",
                r.command, r.physics_contacts, r.boat_margin, r.physics_tilt
            )
        })
        .collect();
    (stable, bad)
}

/// The requirement where it holds: in a configuration both models call stable
/// with the centre of mass at least 15 mm inside the support polygon, the feet coded down
/// (1–2) touch the ground after settling and the feet coded up (3–4) do not. Over all
/// 65 536 commands the last exception lies 12.0 mm inside.
#[test]
fn feet_of_clearly_stable_commands_touch_the_ground_as_coded() {
    let (stable, bad) = coded_contacts(&sample_commands(200, 11), 0.015, 60);
    assert!(bad.is_empty(), "contacts differ from the codes: {bad:?}");
    for r in &stable {
        let down = r
            .command
            .bytes()
            .filter(|b| matches!(b, b'1' | b'2'))
            .count();
        assert_eq!(r.feet_in_contact, down, "{r:?}");
        // Level: nothing leans on these.
        assert!(r.physics_tilt < 0.005, "{r:?}");
    }
}

/// For any command both models call stable: a foot coded up (3–4) never touches the
/// ground, and where a foot coded down (1–2) does not touch it the configuration is
/// balanced near an edge of its support polygon (boat margin under 15 mm). There the
/// support is statically indeterminate: the feet far from that edge carry nothing and
/// hover 1–8 mm up while the body leans toward the edge (21212134 in this sample: L1 and
/// L2 4 mm up; 488 of 38 235 stable commands over the whole population, all within
/// 12.0 mm of an edge).
#[test]
fn feet_of_every_stable_command_touch_as_coded_except_near_an_edge() {
    let (stable, _) = coded_contacts(&sample_commands(200, 11), f64::NEG_INFINITY, 60);
    for r in &stable {
        let codes: Vec<bool> = r
            .command
            .bytes()
            .map(|b| matches!(b, b'1' | b'2'))
            .collect();
        for (leg, (&down, touch)) in codes.iter().zip(r.physics_contacts.chars()).enumerate() {
            let touches = touch == '1';
            assert!(
                down || !touches,
                "{}: lifted leg {leg} touches: {r:?}",
                r.command
            );
            if down && !touches {
                assert!(
                    r.boat_margin.is_some_and(|m| m < 0.015),
                    "{}: down leg {leg} off the ground far from any edge: {r:?}",
                    r.command
                );
            }
        }
    }
}
