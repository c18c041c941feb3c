//! The hardware map: the shipped `models/oct1b.hardware.toml` against the embedded robot,
//! the degree/tick conversion, and broken variants of the shipped file (edited as text,
//! so the tests follow the file when it changes), each of which must fail with an error
//! that starts with the file's path and names the field and the joint.

use std::path::{Path, PathBuf};

use gaitlab_core::robot::RobotSpec;
use gaitlab_servo::hardware::{
    Direction, HardwareError, HardwareMap, LightSource, TargetError, DEG_PER_TICK,
};

/// The label every edited variant is parsed under; each error must start with it.
const LABEL: &str = "edited/oct1b.hardware.toml";

fn model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/oct1b.hardware.toml")
}

fn shipped() -> String {
    std::fs::read_to_string(model_path()).expect("models/oct1b.hardware.toml is readable")
}

fn parse(text: &str) -> Result<HardwareMap, HardwareError> {
    HardwareMap::from_toml(text, Path::new(LABEL), &RobotSpec::oct1b())
}

/// Parse, expect failure, check the message starts with the label and names `needles`.
fn fails(text: &str, needles: &[&str]) -> HardwareError {
    let e = match parse(text) {
        Ok(_) => panic!("expected an error naming {needles:?}"),
        Err(e) => e,
    };
    let m = e.to_string();
    assert!(m.starts_with(LABEL), "does not start with the path: {m}");
    for n in needles {
        assert!(m.contains(n), "does not mention {n:?}: {m}");
    }
    e
}

/// Byte range of the `[[joint]]` table of `name` (up to the next table or the end).
fn joint_block(text: &str, name: &str) -> std::ops::Range<usize> {
    let key = format!("name = \"{name}\"");
    let at = text
        .find(&key)
        .unwrap_or_else(|| panic!("no {key} in the map"));
    let start = text[..at].rfind("[[joint]]").expect("a [[joint]] header");
    let end = text[at..]
        .find("[[joint]]")
        .map(|e| at + e)
        .unwrap_or(text.len());
    start..end
}

/// Replace `from` by `to` in the table of joint `name` (which must contain `from`).
fn edit_joint(text: &str, name: &str, from: &str, to: &str) -> String {
    let r = joint_block(text, name);
    let block = &text[r.clone()];
    assert!(block.contains(from), "`{from}` not in joint {name}");
    format!(
        "{}{}{}",
        &text[..r.start],
        block.replacen(from, to, 1),
        &text[r.end..]
    )
}

/// Replace `from` by `to` in the top-level settings (before the first joint).
fn edit_top(text: &str, from: &str, to: &str) -> String {
    let end = text.find("[[joint]]").expect("joints");
    assert!(text[..end].contains(from), "`{from}` not in the settings");
    format!("{}{}", text[..end].replacen(from, to, 1), &text[end..])
}

#[test]
fn shipped_map_loads_with_every_joint_in_sensor_order() {
    let robot = RobotSpec::oct1b();
    let map = HardwareMap::load(&model_path(), &robot).expect("the shipped map is valid");
    assert_eq!(map.port, "/dev/ttyUSB0");
    assert_eq!(map.baud_rate, 1_000_000);
    assert_eq!(map.light_source, LightSource::None);
    let ordered = map.joints_in_sensor_order(&robot);
    let names: Vec<&str> = ordered.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, robot.joint_names());
    let ids: Vec<u8> = ordered.iter().map(|j| j.id).collect();
    assert_eq!(ids, (1..=16).collect::<Vec<u8>>());
    for (j, leg_joint) in ordered
        .iter()
        .zip(robot.legs.iter().flat_map(|l| [&l.beta, &l.alpha]))
    {
        assert_eq!(j.zero_offset_ticks, 2048, "{}", j.name);
        assert!(
            (j.min_deg - leg_joint.lower.to_degrees()).abs() < 1e-9,
            "{}",
            j.name
        );
        assert!(
            (j.max_deg - leg_joint.upper.to_degrees()).abs() < 1e-9,
            "{}",
            j.name
        );
        // The documented choice: only the right side's β is reversed.
        let reversed = j.name.starts_with('R') && j.name.ends_with("_beta");
        let expected = if reversed {
            Direction::Reversed
        } else {
            Direction::Normal
        };
        assert_eq!(j.direction, expected, "{}", j.name);
    }
    assert_eq!(map.joint("L1_beta").unwrap().min_deg, -45.0);
    assert_eq!(map.joint("L1_alpha").unwrap().min_deg, -20.0);
}

#[test]
fn degrees_round_trip_through_ticks_for_every_joint() {
    let robot = RobotSpec::oct1b();
    let map = HardwareMap::load(&model_path(), &robot).unwrap();
    for j in &map.joints {
        let steps = 200;
        for k in 0..=steps {
            let deg = j.min_deg + (j.max_deg - j.min_deg) * k as f64 / steps as f64;
            let t = j.to_ticks(deg).unwrap();
            assert!(t <= 4095, "{}: {t}", j.name);
            let back = j.from_ticks(t);
            assert!(
                (back - deg).abs() <= DEG_PER_TICK,
                "{}: {deg}° -> {t} -> {back}°",
                j.name
            );
            assert!(
                back >= j.min_deg - 1e-9 && back <= j.max_deg + 1e-9,
                "{}: {deg}° -> {back}° crosses a limit",
                j.name
            );
        }
        let t = j.to_ticks(39.0).unwrap();
        assert!((j.from_ticks(t) - 39.0).abs() <= DEG_PER_TICK / 2.0);
        assert_eq!(j.to_ticks(0.0).unwrap(), 2048, "{}", j.name);
    }
}

#[test]
fn reversed_direction_mirrors_ticks_about_the_offset() {
    let map = HardwareMap::load(&model_path(), &RobotSpec::oct1b()).unwrap();
    let (l, r) = (map.joint("L1_beta").unwrap(), map.joint("R1_beta").unwrap());
    for deg in [-45.0, -39.0, -7.0, 7.0, 39.0, 45.0] {
        let (tl, tr) = (l.to_ticks(deg).unwrap(), r.to_ticks(deg).unwrap());
        assert_eq!(tl as i64 - 2048, 2048 - tr as i64, "{deg}°");
        assert_eq!(l.from_ticks(tl), r.from_ticks(tr), "{deg}°");
    }
    // 39° is 443.7 ticks: up on the left, down on the right.
    assert_eq!(l.to_ticks(39.0).unwrap(), 2048 + 444);
    assert_eq!(r.to_ticks(39.0).unwrap(), 2048 - 444);
    assert_eq!(l.to_ticks(45.0).unwrap(), 2560);
    assert_eq!(r.to_ticks(45.0).unwrap(), 1536);
}

#[test]
fn to_ticks_refuses_targets_beyond_the_limits_naming_the_joint() {
    let map = HardwareMap::load(&model_path(), &RobotSpec::oct1b()).unwrap();
    let a = map.joint("R3_alpha").unwrap();
    for deg in [-20.5, 45.5, 90.0, -180.0] {
        let e = a.to_ticks(deg).unwrap_err();
        assert!(matches!(e, TargetError::OutOfLimits { .. }), "{e:?}");
        let m = e.to_string();
        assert!(
            m.contains("R3_alpha") && m.contains("-20") && m.contains("45"),
            "{m}"
        );
    }
    let e = a.to_ticks(f64::NAN).unwrap_err();
    assert!(matches!(e, TargetError::NotFinite { .. }), "{e:?}");
    assert!(e.to_string().contains("R3_alpha"));
    // The limits themselves are allowed, including after a radians round trip.
    a.to_ticks(45f64.to_radians().to_degrees()).unwrap();
    a.to_ticks((-20f64).to_radians().to_degrees()).unwrap();
}

#[test]
fn entries_may_come_in_any_order() {
    let text = shipped();
    let first = text.find("[[joint]]").unwrap();
    let tables: Vec<String> = text[first..]
        .split("[[joint]]")
        .filter(|b| !b.trim().is_empty())
        .map(|b| format!("[[joint]]{b}\n"))
        .collect();
    let reversed: String = tables.iter().rev().map(String::as_str).collect();
    let text = format!("{}{}", &text[..first], reversed);
    let robot = RobotSpec::oct1b();
    let map = HardwareMap::from_toml(&text, Path::new(LABEL), &robot).unwrap();
    assert_eq!(map.joints[0].name, "R4_alpha");
    let names: Vec<&str> = map
        .joints_in_sensor_order(&robot)
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(names, robot.joint_names());
}

#[test]
fn omitted_settings_take_their_documented_defaults() {
    let mut text = shipped();
    for line in [
        "baud_rate = 1000000\n",
        "read_timeout_ms = 20\n",
        "retries = 3\n",
        "position_tolerance_deg = 1.0\n",
        "move_timeout_ms = 2000\n",
        "light_source = \"none\"\n",
    ] {
        text = edit_top(&text, line, "");
    }
    let text = edit_joint(&text, "L1_beta", "zero_offset_ticks = 2048\n", "");
    let map = parse(&text).unwrap();
    assert_eq!(map.baud_rate, 1_000_000);
    assert_eq!(map.read_timeout_ms, 20);
    assert_eq!(map.retries, 3);
    assert_eq!(map.position_tolerance_deg, 1.0);
    assert_eq!(map.move_timeout_ms, 2000);
    assert_eq!(map.light_source, LightSource::None);
    assert_eq!(map.joint("L1_beta").unwrap().zero_offset_ticks, 2048);
}

#[test]
fn numeric_directions_are_accepted() {
    let text = edit_joint(&shipped(), "R1_beta", "\"reversed\"", "-1");
    let text = edit_joint(&text, "L1_beta", "\"normal\"", "1");
    let map = parse(&text).unwrap();
    assert_eq!(map.joint("R1_beta").unwrap().direction, Direction::Reversed);
    assert_eq!(map.joint("L1_beta").unwrap().direction, Direction::Normal);
}

#[test]
fn duplicate_servo_id_names_both_joints() {
    let text = edit_joint(&shipped(), "L2_alpha", "id = 4", "id = 3");
    let e = fails(&text, &["L2_alpha", "L2_beta", "id 3"]);
    assert!(
        matches!(e, HardwareError::DuplicateId { id: 3, .. }),
        "{e:?}"
    );
}

#[test]
fn unknown_joint_name_is_rejected() {
    let text = edit_joint(&shipped(), "L1_beta", "\"L1_beta\"", "\"L9_beta\"");
    let e = fails(&text, &["L9_beta", "oct1b"]);
    assert!(matches!(e, HardwareError::UnknownJoint { .. }), "{e:?}");
}

#[test]
fn joint_missing_from_the_map_is_rejected() {
    let text = shipped();
    let r = joint_block(&text, "R4_alpha");
    let text = format!("{}{}", &text[..r.start], &text[r.end..]);
    let e = fails(&text, &["R4_alpha", "missing"]);
    assert!(matches!(e, HardwareError::MissingJoint { .. }), "{e:?}");
}

#[test]
fn joint_listed_twice_is_rejected() {
    let text = shipped();
    let r = joint_block(&text, "L3_beta");
    let copy = text[r].replace("id = 5", "id = 17");
    let text = format!("{text}\n{copy}");
    let e = fails(&text, &["L3_beta", "more than once"]);
    assert!(matches!(e, HardwareError::DuplicateJoint { .. }), "{e:?}");
}

#[test]
fn limits_beyond_the_urdf_are_rejected() {
    let text = edit_joint(&shipped(), "L1_alpha", "min_deg = -20.0", "min_deg = -25.0");
    let e = fails(&text, &["L1_alpha", "min_deg", "-25", "URDF"]);
    assert!(matches!(e, HardwareError::OutsideUrdf { .. }), "{e:?}");
    let text = edit_joint(&shipped(), "R2_beta", "max_deg = 45.0", "max_deg = 45.1");
    fails(&text, &["R2_beta", "max_deg", "45.1", "URDF"]);
    // A hair inside the URDF limit (rounding) is fine.
    let text = edit_joint(
        &shipped(),
        "R2_beta",
        "max_deg = 45.0",
        "max_deg = 45.0000000001",
    );
    parse(&text).unwrap();
}

#[test]
fn min_not_below_max_is_rejected() {
    let text = edit_joint(&shipped(), "L4_beta", "min_deg = -45.0", "min_deg = 45.0");
    let e = fails(&text, &["L4_beta", "min_deg", "max_deg"]);
    assert!(matches!(e, HardwareError::EmptyRange { .. }), "{e:?}");
    let text = edit_joint(&shipped(), "L4_alpha", "min_deg = -20.0", "min_deg = 30.0");
    let text = edit_joint(&text, "L4_alpha", "max_deg = 45.0", "max_deg = 10.0");
    fails(&text, &["L4_alpha", "min_deg 30", "max_deg 10"]);
}

#[test]
fn offsets_and_limits_beyond_the_servo_range_are_rejected() {
    let text = edit_joint(
        &shipped(),
        "L1_beta",
        "zero_offset_ticks = 2048",
        "zero_offset_ticks = 5000",
    );
    let e = fails(&text, &["L1_beta", "zero_offset_ticks", "5000", "0..=4095"]);
    assert!(matches!(e, HardwareError::OutsideTicks { .. }), "{e:?}");
    // 4000 + 45° (512 ticks) = 4512.
    let text = edit_joint(
        &shipped(),
        "L1_beta",
        "zero_offset_ticks = 2048",
        "zero_offset_ticks = 4000",
    );
    fails(&text, &["L1_beta", "max_deg", "4512"]);
    // Reversed: 100 − 512 = −412.
    let text = edit_joint(
        &shipped(),
        "R1_beta",
        "zero_offset_ticks = 2048",
        "zero_offset_ticks = 100",
    );
    fails(&text, &["R1_beta", "max_deg", "-412"]);
    // At the edge of the range is fine: 512 − 512 = 0.
    let text = edit_joint(
        &shipped(),
        "R1_beta",
        "zero_offset_ticks = 2048",
        "zero_offset_ticks = 512",
    );
    let map = parse(&text).unwrap();
    assert_eq!(map.joint("R1_beta").unwrap().to_ticks(45.0).unwrap(), 0);
}

#[test]
fn non_finite_numbers_are_rejected() {
    let text = edit_joint(&shipped(), "R3_beta", "min_deg = -45.0", "min_deg = nan");
    let e = fails(&text, &["R3_beta", "min_deg", "finite"]);
    assert!(matches!(e, HardwareError::NotFinite { .. }), "{e:?}");
    let text = edit_joint(&shipped(), "R3_beta", "max_deg = 45.0", "max_deg = inf");
    fails(&text, &["R3_beta", "max_deg", "finite"]);
    let text = edit_top(
        &shipped(),
        "position_tolerance_deg = 1.0",
        "position_tolerance_deg = nan",
    );
    fails(&text, &["position_tolerance_deg", "NaN"]);
}

#[test]
fn bad_settings_are_rejected_naming_the_field() {
    let cases: [(&str, &str, &[&str]); 9] = [
        ("baud_rate = 1000000", "baud_rate = 0", &["baud_rate", "0"]),
        (
            "baud_rate = 1000000",
            "baud_rate = 12345",
            &["baud_rate", "12345"],
        ),
        ("retries = 3", "retries = 1000", &["retries", "1000"]),
        (
            "read_timeout_ms = 20",
            "read_timeout_ms = 0",
            &["read_timeout_ms"],
        ),
        (
            "move_timeout_ms = 2000",
            "move_timeout_ms = 10",
            &["move_timeout_ms", "read_timeout_ms"],
        ),
        (
            "position_tolerance_deg = 1.0",
            "position_tolerance_deg = 0.01",
            &["position_tolerance_deg"],
        ),
        (
            "position_tolerance_deg = 1.0",
            "position_tolerance_deg = 90.0",
            &["position_tolerance_deg"],
        ),
        (
            "position_tolerance_deg = 1.0",
            "position_tolerance_deg = -1.0",
            &["position_tolerance_deg"],
        ),
        ("port = \"/dev/ttyUSB0\"", "port = \"  \"", &["port"]),
    ];
    for (from, to, needles) in cases {
        let e = fails(&edit_top(&shipped(), from, to), needles);
        assert!(matches!(e, HardwareError::Setting { .. }), "{to}: {e:?}");
    }
}

#[test]
fn bad_servo_ids_are_rejected_naming_the_joint() {
    for (id, why) in [
        ("0", "refused"),
        ("253", "reserved"),
        ("254", "broadcast"),
        ("255", "header"),
    ] {
        let text = edit_joint(&shipped(), "L2_beta", "id = 3", &format!("id = {id}"));
        let e = fails(&text, &["L2_beta", &format!("id {id}"), why, "1..=252"]);
        assert!(matches!(e, HardwareError::BadId { .. }), "{e:?}");
    }
    // Beyond a byte: toml rejects it, pointing at the field.
    let text = edit_joint(&shipped(), "L2_beta", "id = 3", "id = 300");
    let e = fails(&text, &["id = 300"]);
    assert!(matches!(e, HardwareError::Toml { .. }), "{e:?}");
}

#[test]
fn bad_current_limit_is_rejected() {
    for v in ["0", "60000"] {
        let text = edit_joint(
            &shipped(),
            "L1_alpha",
            "current_limit_ma = 1000",
            &format!("current_limit_ma = {v}"),
        );
        let e = fails(&text, &["L1_alpha", "current_limit_ma", v]);
        assert!(matches!(e, HardwareError::CurrentLimit { .. }), "{e:?}");
    }
}

#[test]
fn unknown_fields_are_rejected_naming_the_field() {
    let text = edit_top(&shipped(), "retries = 3", "retries = 3\nbaudrate = 57600");
    let e = fails(&text, &["unknown field `baudrate`"]);
    assert!(matches!(e, HardwareError::Toml { .. }), "{e:?}");
    let text = edit_joint(&shipped(), "L1_beta", "id = 1", "id = 1\noffset = 12");
    fails(&text, &["unknown field `offset`"]);
}

#[test]
fn bad_values_and_missing_fields_are_toml_errors_naming_the_field() {
    let text = edit_joint(&shipped(), "L1_beta", "direction = \"normal\"\n", "");
    fails(&text, &["missing field `direction`"]);
    let text = edit_joint(&shipped(), "L1_beta", "\"normal\"", "2");
    fails(&text, &["direction = 2", "\"reversed\""]);
    let text = edit_joint(&shipped(), "L1_beta", "\"normal\"", "\"backwards\"");
    fails(&text, &["backwards", "\"reversed\""]);
    let text = edit_top(
        &shipped(),
        "light_source = \"none\"",
        "light_source = \"camera\"",
    );
    fails(&text, &["light_source", "camera", "none"]);
    fails("port = \"/dev/ttyUSB0\"\n", &["missing field `joint`"]);
    fails("not toml [", &[]);
}

#[test]
fn load_names_a_missing_file() {
    let p = Path::new("/nonexistent/oct1b.hardware.toml");
    let e = HardwareMap::load(p, &RobotSpec::oct1b()).unwrap_err();
    assert!(matches!(e, HardwareError::Read { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("/nonexistent/oct1b.hardware.toml"),
        "{e}"
    );
}

#[test]
fn load_reports_the_path_it_was_given() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, edit_joint(&shipped(), "L2_alpha", "id = 4", "id = 3")).unwrap();
    let e = HardwareMap::load(&p, &RobotSpec::oct1b()).unwrap_err();
    assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
}
