//! `gaitlab walk` as a user runs it: the paper's Example 1 on both bodies, a fall on the
//! physics model, agreement with `gaitlab boat`, determinism, and clear errors for bad
//! command files, `--set`, physics parameter files and flags that do not fit the body.

mod common;
use common::*;

use std::collections::HashMap;

const HEADER: &str = "step,command,stable,fell,x,y,theta,roll,pitch,height,feet,margin,duration";
const EXAMPLE_1: &str = "experiments/example-1.commands";

/// The CSV of a successful `walk` as one map column -> field per row.
fn rows(args: &[&str]) -> Vec<HashMap<String, String>> {
    let mut all = vec!["walk"];
    all.extend_from_slice(args);
    let o = gaitlab(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some(HEADER), "{out}");
    let names: Vec<&str> = HEADER.split(',').collect();
    lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), names.len(), "{l}");
            names
                .iter()
                .zip(fields)
                .map(|(n, f)| (n.to_string(), f.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = {:?} is not a number", row[col]))
}

#[test]
fn example_1_on_physics_walks_about_7_6_cm_straight_ahead() {
    let r = rows(&["--commands", EXAMPLE_1]);
    assert_eq!(r.len(), 2);
    assert_eq!(
        (r[0]["step"].as_str(), r[0]["command"].as_str()),
        ("0", "11111111")
    );
    assert_eq!(
        (r[1]["step"].as_str(), r[1]["command"].as_str()),
        ("1", "22222222")
    );
    for row in &r {
        assert_eq!(
            (row["stable"].as_str(), row["fell"].as_str()),
            ("1", "0"),
            "{row:?}"
        );
        assert_eq!(row["feet"], "11111111", "{row:?}");
        assert!(num(row, "margin") > 0.05, "{row:?}");
        assert!(num(row, "duration") > 0.0, "{row:?}");
        assert!(num(row, "height") > 0.05, "{row:?}");
        assert!(num(row, "roll").abs() < 0.05 && num(row, "pitch").abs() < 0.05);
    }
    let dx = num(&r[1], "x") - num(&r[0], "x");
    let dy = num(&r[1], "y") - num(&r[0], "y");
    assert!((0.065..0.085).contains(&dx), "moved {dx} m forward");
    assert!(dy.abs() < 0.02, "moved {dy} m sideways");
    assert!(num(&r[1], "theta").abs() < 0.05, "{:?}", r[1]);
}

#[test]
fn example_1_on_the_boat_moves_8_cm_and_leaves_what_it_cannot_know_empty() {
    for turn in ["physical", "paper"] {
        let r = rows(&["--commands", EXAMPLE_1, "--body", "boat", "--turn", turn]);
        assert_eq!(r.len(), 2);
        assert_eq!((r[0]["x"].as_str(), r[0]["y"].as_str()), ("0", "0"));
        assert_eq!(
            (
                r[1]["x"].as_str(),
                r[1]["y"].as_str(),
                r[1]["theta"].as_str()
            ),
            ("0.08", "0", "0"),
            "the paper's Example 1: 8 cm ahead ({turn})"
        );
        for row in &r {
            assert_eq!(row["stable"], "1");
            assert_eq!(row["feet"], "11111111");
            assert!(num(row, "margin") > 0.05, "{row:?}");
            for col in ["fell", "roll", "pitch", "height", "duration"] {
                assert_eq!(row[col], "", "the boat has no {col}");
            }
        }
    }
}

#[test]
fn a_fall_on_physics_is_marked_and_the_robot_walks_on_from_the_set_back_stance() {
    let dir = tempfile::tempdir().unwrap();
    // 33331111 lifts all four left legs: the robot tips onto its left side.
    let f = write(
        dir.path(),
        "fall.commands",
        "11111111\n33331111\n22222222\n",
    );
    let r = rows(&["--commands", s(&f)]);
    assert_eq!(r.len(), 3);
    assert_eq!(
        (r[1]["stable"].as_str(), r[1]["fell"].as_str()),
        ("0", "1"),
        "{:?}",
        r[1]
    );
    // Set back into 11111111 where it stood: upright, every foot down, hardly moved.
    assert_eq!(r[1]["feet"], "11111111");
    for col in ["x", "y", "theta", "roll", "pitch"] {
        assert!(
            (num(&r[1], col) - num(&r[0], col)).abs() < 0.005,
            "{col}: {:?}",
            r[1]
        );
    }
    assert!((num(&r[1], "height") - num(&r[0], "height")).abs() < 0.005);
    // The fall is simulated until the robot has tipped, not cut short: the legs lift at
    // 5 rad/s and the body takes about a quarter of a second to tip past 0.35 rad.
    assert!(num(&r[1], "duration") > 0.15, "{r:?}");
    // Then Example 1 from there.
    assert_eq!((r[2]["stable"].as_str(), r[2]["fell"].as_str()), ("1", "0"));
    assert!(num(&r[2], "x") - num(&r[1], "x") > 0.06, "{:?}", r[2]);
    // The boat calls the same command a fall, and stays where it was.
    let b = rows(&["--commands", s(&f), "--body", "boat"]);
    assert_eq!((b[1]["stable"].as_str(), b[1]["fell"].as_str()), ("0", ""));
    assert_eq!(
        (b[1]["x"].as_str(), b[1]["feet"].as_str()),
        ("0", "11111111")
    );
}

#[test]
fn the_boat_walk_agrees_with_the_boat_command() {
    let dir = tempfile::tempdir().unwrap();
    // Examples 1 and 2, a turn, an all-legs-up fall, and back.
    let f = write(
        dir.path(),
        "gait.commands",
        "11111111\n# comment\n22222222\n\n11112222\n22221111\n33333333\n12341234\n",
    );
    for turn in ["physical", "paper"] {
        let w = rows(&["--commands", s(&f), "--body", "boat", "--turn", turn]);
        let o = gaitlab(&["boat", "--commands", s(&f), "--turn", turn]);
        assert!(o.status.success(), "{}", stderr(&o));
        let boat: Vec<Vec<String>> = stdout(&o)
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        assert_eq!(w.len(), boat.len());
        for (w, b) in w.iter().zip(&boat) {
            // boat: step,command,F,M,dv,dtheta,x,y,theta,stable
            let same = [
                ("step", 0),
                ("command", 1),
                ("x", 6),
                ("y", 7),
                ("theta", 8),
                ("stable", 9),
            ];
            for (col, i) in same {
                assert_eq!(w[col], b[i], "{col} ({turn}): walk {w:?}, boat {b:?}");
            }
        }
        assert_eq!(w[5]["stable"], "0", "33333333 has no foot down");
        assert_ne!(w[4]["theta"], "0", "Example 2 turns");
    }
}

#[test]
fn a_physics_walk_is_deterministic_and_set_changes_it() {
    let args = ["walk", "--commands", EXAMPLE_1];
    let (a, b) = (gaitlab(&args), gaitlab(&args));
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(stdout(&a), stdout(&b));
    let slippery = rows(&["--commands", EXAMPLE_1, "--set", "friction=0.1"]);
    let usual = rows(&["--commands", EXAMPLE_1]);
    assert_ne!(slippery[1]["x"], usual[1]["x"], "--set reaches the model");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "p.toml", "ground_friction = 0.1\n");
    let from_file = rows(&["--commands", EXAMPLE_1, "--physics", s(&p)]);
    assert_eq!(from_file, slippery, "--physics reaches the model");
}

#[test]
fn bad_command_files_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "code.commands",
            "11111111\n12341235\n",
            &["code.commands:2", "leg R4"][..],
        ),
        (
            "length.commands",
            "11111111\n\n1234123\n",
            &["length.commands:3", "8 leg codes"][..],
        ),
        (
            "start.commands",
            "# start\nstand\n",
            &["start.commands:2", "8 leg codes"][..],
        ),
        (
            "empty.commands",
            "# nothing\n\n",
            &["empty.commands", "no commands"][..],
        ),
        ("void.commands", "", &["void.commands", "no commands"][..]),
    ];
    for (name, text, needles) in cases {
        let f = write(dir.path(), name, text);
        for body in ["physics", "boat"] {
            let o = gaitlab(&["walk", "--commands", s(&f), "--body", body]);
            assert_error(&o, needles);
            assert!(stdout(&o).is_empty(), "{name}: no partial CSV");
        }
    }
    let missing = dir.path().join("missing.commands");
    assert_error(
        &gaitlab(&["walk", "--commands", s(&missing)]),
        &[s(&missing), "cannot read"],
    );
}

#[test]
fn bad_physics_settings_name_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let walk = |extra: &[&str]| {
        let mut args = vec!["walk", "--commands", EXAMPLE_1];
        args.extend_from_slice(extra);
        gaitlab(&args)
    };
    assert_error(
        &walk(&["--set", "frction=0.5"]),
        &["frction", "friction", "leg_scale"],
    );
    assert_error(&walk(&["--set", "friction=-1"]), &["friction=-1"]);
    assert_error(&walk(&["--set", "kp=fast"]), &["kp=fast"]);
    assert_error(&walk(&["--set", "friction"]), &["NAME=VALUE"]);
    assert_error(&walk(&["--set", "kp=1", "--set", "kp=2"]), &["kp", "twice"]);
    let p = write(dir.path(), "p.toml", "time_step = 0.01\n");
    assert_error(&walk(&["--physics", s(&p)]), &["p.toml", "time_step"]);
    let q = write(dir.path(), "q.toml", "dt = -1\n");
    assert_error(&walk(&["--physics", s(&q)]), &["q.toml", "physics.dt"]);
    let t = write(dir.path(), "t.toml", "ground_friction = \"high\"\n");
    assert_error(&walk(&["--physics", s(&t)]), &["t.toml", "ground_friction"]);
    let u = write(dir.path(), "robot.urdf", "<robot name=");
    assert_error(&walk(&["--urdf", s(&u)]), &["robot.urdf"]);
    // A flag for the other body is refused, not ignored.
    assert_error(
        &walk(&["--body", "boat", "--set", "kp=1"]),
        &["--set", "--body boat"],
    );
    assert_error(
        &walk(&["--body", "boat", "--physics", s(&q)]),
        &["--physics"],
    );
    assert_error(&walk(&["--turn", "paper"]), &["--turn", "--body boat"]);
    let o = walk(&["--body", "legs"]);
    assert!(!o.status.success() && stderr(&o).contains("--body"));
}

#[test]
fn walk_help_explains_every_flag_and_the_units() {
    let o = gaitlab(&["walk", "--help"]);
    assert!(o.status.success());
    let h = stdout(&o);
    for needle in [
        "--commands",
        "--body",
        "--urdf",
        "--set",
        "--physics",
        "--turn",
        HEADER,
        "theta in rad",
        "L1 L2 L3 L4 R1 R2 R3",
        "set-back stance",
        "duration in s",
        "margin in m",
    ] {
        assert!(
            h.contains(needle),
            "walk --help does not mention {needle:?}:\n{h}"
        );
    }
    assert!(stdout(&gaitlab(&["--help"])).contains("walk"));
}
