//! `gaitlab export-mjcf` as a user runs it: the file it writes (or prints), the flags
//! reaching it, and one clear error with exit status 1 for a bad URDF, `--set`,
//! `--physics` file or `--out`, with nothing written. (Whether MuJoCo agrees with the
//! physics model on the file is tests/mujoco.rs.)

mod common;
use common::*;

#[test]
fn writes_the_mjcf_to_out_or_prints_it_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sub/oct1b.xml");
    let o = gaitlab(&["export-mjcf", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains(s(&out)), "{}", stdout(&o));
    let xml = std::fs::read_to_string(&out).unwrap();
    assert!(xml.starts_with("<?xml"), "{xml}");
    assert!(xml.contains(r#"<mujoco model="oct1b">"#));
    assert!(xml.contains("Source URDF: models/oct1b.urdf (embedded)"));
    assert_eq!(xml.matches("<general ").count(), 16);
    assert_eq!(xml.matches("<freejoint").count(), 1);
    // Printed, it is the same file, byte for byte.
    let printed = gaitlab(&["export-mjcf"]);
    assert!(printed.status.success(), "{}", stderr(&printed));
    assert_eq!(stdout(&printed), xml);
}

#[test]
fn urdf_set_and_physics_reach_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = write(
        dir.path(),
        "robot.urdf",
        &gaitlab_core::oct1b::OCT1B_URDF
            .replace(r#"<mass value="1.0"/>"#, r#"<mass value="1.25"/>"#),
    );
    let physics = write(
        dir.path(),
        "physics.toml",
        "dt = 0.002\nmotor_damping = 3.5\n",
    );
    let out = dir.path().join("robot.xml");
    let o = gaitlab(&[
        "export-mjcf",
        "--urdf",
        s(&urdf),
        "--set",
        "friction=0.3",
        "--set",
        "effort=0.9",
        "--physics",
        s(&physics),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&out).unwrap();
    assert!(xml.contains(&format!("Source URDF: {}", urdf.display())));
    assert!(xml.contains("Overrides (set NAME=VALUE): friction=0.3 effort=0.9"));
    assert!(xml.contains(r#"timestep="0.002""#), "{xml}");
    assert!(
        xml.contains(r#"<inertial pos="0 0 0" mass="1.25""#),
        "{xml}"
    );
    assert_eq!(xml.matches(r#"friction="0.3 "#).count(), 1 + 1 + 8 * 4);
    assert_eq!(xml.matches(r#"forcerange="-0.9 0.9""#).count(), 16);
    assert_eq!(xml.matches(r#"biasprm="0 -1000 -3.5""#).count(), 16);
}

#[test]
fn help_explains_every_flag() {
    let o = gaitlab(&["export-mjcf", "--help"]);
    assert!(o.status.success());
    let help = stdout(&o);
    for flag in ["--urdf", "--set", "--physics", "--out"] {
        assert!(help.contains(flag), "{flag}: {help}");
    }
    // `--set` lists the names it takes.
    for name in ["friction", "body_mass", "kp", "kd"] {
        assert!(help.contains(name), "{name}: {help}");
    }
}

#[test]
fn bad_input_gives_one_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.xml");
    let run = |extra: &[&str]| {
        let mut args = vec!["export-mjcf", "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = gaitlab(&args);
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
        o
    };

    let broken = write(
        dir.path(),
        "broken.urdf",
        &gaitlab_core::oct1b::OCT1B_URDF.replace(r#"name="R3_alpha""#, r#"name="R3_lift""#),
    );
    assert_error(&run(&["--urdf", s(&broken)]), &[s(&broken), "R3_alpha"]);
    let missing = dir.path().join("missing.urdf");
    assert_error(&run(&["--urdf", s(&missing)]), &[s(&missing)]);
    let not_xml = write(dir.path(), "not.urdf", "<robot name=");
    assert_error(&run(&["--urdf", s(&not_xml)]), &[s(&not_xml)]);

    assert_error(&run(&["--set", "frction=0.3"]), &["frction", "friction"]);
    assert_error(&run(&["--set", "kp=-1"]), &["kp=-1"]);
    assert_error(&run(&["--set", "friction"]), &["NAME=VALUE"]);

    let physics = write(dir.path(), "physics.toml", "motor_stiffness = 0\n");
    assert_error(
        &run(&["--physics", s(&physics)]),
        &[s(&physics), "physics.motor_stiffness"],
    );
    let typo = write(dir.path(), "typo.toml", "timestep = 0.01\n");
    assert_error(&run(&["--physics", s(&typo)]), &[s(&typo), "timestep"]);

    // An --out that cannot be written: its parent is a file.
    let blocker = write(dir.path(), "file", "x");
    let under = blocker.join("robot.xml");
    let o = gaitlab(&["export-mjcf", "--out", s(&under)]);
    assert_error(&o, &["cannot write", s(&under)]);
}
