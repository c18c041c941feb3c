//! Behaviour of the URDF adapter on the shipped model and on broken variants of it.
//!
//! Broken files are made by editing `models/oct1b.urdf` as text, so the tests follow the
//! model when it changes; the two fixtures in `tests/data/urdf/` cover what cannot be made
//! that way (a file that ends mid-element, a file without legs) and the file-reading path.

use std::path::{Path, PathBuf};

use gaitlab_core::action::{Command, Leg};
use gaitlab_core::urdf::{robot_from_file, robot_from_str, UrdfError};
use proptest::prelude::*;

/// The label every edited variant is loaded under; each error must name it.
const LABEL: &str = "edited/oct1b.urdf";

fn model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/oct1b.urdf")
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/urdf")
        .join(name)
}

fn shipped() -> String {
    std::fs::read_to_string(model_path()).expect("models/oct1b.urdf is readable")
}

/// Byte range of `<tag name="name" ...> ... </tag>` in `xml`.
fn element(xml: &str, tag: &str, name: &str) -> std::ops::Range<usize> {
    let open = format!("<{tag} name=\"{name}\"");
    let start = xml
        .find(&open)
        .unwrap_or_else(|| panic!("no {open} in the model"));
    let close = format!("</{tag}>");
    let len = xml[start..]
        .find(&close)
        .unwrap_or_else(|| panic!("no {close} after {open}"));
    start..start + len + close.len()
}

/// Replace every `from` by `to` inside one element (which must contain `from`).
fn edit(xml: &str, tag: &str, name: &str, from: &str, to: &str) -> String {
    let r = element(xml, tag, name);
    let inner = &xml[r.clone()];
    assert!(inner.contains(from), "`{from}` not in {tag} {name}");
    format!(
        "{}{}{}",
        &xml[..r.start],
        inner.replace(from, to),
        &xml[r.end..]
    )
}

/// Delete one element.
fn remove(xml: &str, tag: &str, name: &str) -> String {
    let r = element(xml, tag, name);
    format!("{}{}", &xml[..r.start], &xml[r.end..])
}

/// Delete the first `<child>...</child>` block inside one element.
fn remove_child(xml: &str, tag: &str, name: &str, child: &str) -> String {
    let r = element(xml, tag, name);
    let inner = &xml[r.clone()];
    let (open, close) = (format!("<{child}"), format!("</{child}>"));
    let a = inner.find(&open).expect("child element present");
    let b = inner[a..].find(&close).expect("child element closed") + a + close.len();
    format!("{}{}{}", &xml[..r.start + a], &inner[b..], &xml[r.end..])
}

/// Add elements just before `</robot>`.
fn append(xml: &str, extra: &str) -> String {
    xml.replace("</robot>", &format!("{extra}\n</robot>"))
}

fn inertial(mass: f64) -> String {
    format!(
        "<inertial><mass value=\"{mass}\"/>\
         <inertia ixx=\"1e-5\" ixy=\"0\" ixz=\"0\" iyy=\"1e-5\" iyz=\"0\" izz=\"1e-5\"/></inertial>"
    )
}

/// Load under [`LABEL`], expect failure, and check the message names the file and `names`.
fn rejected(xml: &str, names: &[&str]) -> UrdfError {
    let e = match robot_from_str(xml, LABEL) {
        Ok(_) => panic!("accepted a broken URDF (expected an error naming {names:?})"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{LABEL}: ")), "{msg}");
    for n in names {
        assert!(msg.contains(n), "`{n}` missing from: {msg}");
    }
    e
}

#[test]
fn shipped_model_loads_with_sixteen_joints_and_feet_below_the_hips() {
    let r = robot_from_file(&model_path()).expect("the shipped URDF loads");
    assert_eq!(r.name, "oct1b");
    let names = r.joint_names();
    assert_eq!(names.len(), 16);
    for (leg, pair) in Leg::ALL.iter().zip(names.chunks(2)) {
        assert_eq!(pair, [format!("{leg}_beta"), format!("{leg}_alpha")]);
    }
    assert!(r.body.mass > 0.0);
    for leg in &r.legs {
        assert!(leg.coxa.mass > 0.0 && leg.shank.mass > 0.0, "{}", leg.leg);
        assert!(leg.foot_radius > 0.0);
        assert!(leg.beta.lower < leg.beta.upper && leg.alpha.lower < leg.alpha.upper);
        let hip = leg.beta.origin.translation.vector.z;
        // Every Table 1 β of this leg, feet down (α = −10°).
        let betas: &[f64] = if leg.leg.is_front() {
            &[39.0, -7.0]
        } else {
            &[7.0, -39.0]
        };
        for beta in betas {
            let sole = leg.foot_sole(beta.to_radians(), (-10f64).to_radians());
            let drop = hip - sole.z;
            assert!((0.12..=0.15).contains(&drop), "{}: {drop} m", leg.leg);
        }
    }
    assert!((r.total_mass() - 2.2).abs() < 1e-9, "{}", r.total_mass());
    let s = r.stance(&Command::STANDING);
    assert!(s.feet.iter().all(|f| f.z.abs() < 1e-12));
    assert!(s.com.z > 0.1 && s.com.z < 0.16, "COM height {}", s.com.z);
}

#[test]
fn embedded_copy_matches_the_file() {
    assert_eq!(gaitlab_core::oct1b::OCT1B_URDF, shipped());
}

#[test]
fn link_without_inertial_is_named() {
    let xml = remove_child(&shipped(), "link", "L2_leg", "inertial");
    let e = rejected(&xml, &["link `L2_leg`", "<inertial>"]);
    assert!(matches!(e, UrdfError::NoInertial { ref link, .. } if link == "L2_leg"));
}

#[test]
fn extra_link_without_inertial_is_rejected_too() {
    let xml = append(
        &shipped(),
        r#"<link name="camera"/>
  <joint name="camera_joint" type="fixed"><parent link="body"/><child link="camera"/></joint>"#,
    );
    rejected(&xml, &["camera", "<inertial>"]);
}

#[test]
fn renamed_beta_joint_is_a_missing_leg() {
    let xml = shipped().replace("name=\"R3_beta\"", "name=\"R3_yaw\"");
    let e = rejected(&xml, &["leg R3", "`R3_beta`"]);
    assert!(matches!(e, UrdfError::MissingLeg { leg: Leg::R3, .. }));
}

#[test]
fn leg_removed_entirely_is_named() {
    let mut xml = shipped();
    for j in ["R3_beta", "R3_alpha", "R3_foot_joint"] {
        xml = remove(&xml, "joint", j);
    }
    for l in ["R3_coxa", "R3_leg", "R3_foot"] {
        xml = remove(&xml, "link", l);
    }
    let e = rejected(&xml, &["leg R3", "`R3_beta`"]);
    assert!(matches!(e, UrdfError::MissingLeg { leg: Leg::R3, .. }));
}

#[test]
fn deleted_alpha_joint_is_named_not_its_orphan() {
    let xml = remove(&shipped(), "joint", "L4_alpha");
    rejected(&xml, &["leg L4", "`L4_alpha`"]);
}

#[test]
fn nan_in_a_joint_origin_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "L3_beta",
        "xyz=\"-0.055 0.08 0\"",
        "xyz=\"-0.055 nan 0\"",
    );
    let e = rejected(&xml, &["joint `L3_beta`", "<origin> xyz", "NaN"]);
    assert!(matches!(e, UrdfError::NotFinite { .. }));
}

#[test]
fn infinite_mass_is_named() {
    let xml = edit(
        &shipped(),
        "link",
        "L1_foot",
        "<mass value=\"0.01\"/>",
        "<mass value=\"inf\"/>",
    );
    rejected(&xml, &["link `L1_foot`", "mass", "inf"]);
}

#[test]
fn nan_in_an_inertia_is_named() {
    let xml = edit(
        &shipped(),
        "link",
        "R1_coxa",
        "iyy=\"9.000000e-06\"",
        "iyy=\"NaN\"",
    );
    rejected(&xml, &["link `R1_coxa`", "<inertia> iyy", "NaN"]);
}

#[test]
fn negative_mass_is_named() {
    let xml = edit(
        &shipped(),
        "link",
        "body",
        "<mass value=\"1.0\"/>",
        "<mass value=\"-1.0\"/>",
    );
    let e = rejected(&xml, &["link `body`", "mass", "-1", "positive"]);
    assert!(matches!(e, UrdfError::OutOfRange { .. }));
}

#[test]
fn unphysical_inertia_is_named() {
    let xml = edit(
        &shipped(),
        "link",
        "R2_coxa",
        "izz=\"7.625000e-06\"",
        "izz=\"1e-3\"",
    );
    rejected(&xml, &["link `R2_coxa`", "triangle inequality"]);
}

#[test]
fn malformed_xml_names_the_file() {
    let xml = shipped().replacen("</link>", "", 1);
    let e = rejected(&xml, &["not a valid URDF"]);
    assert!(matches!(e, UrdfError::Parse { .. }));
}

#[test]
fn unparsable_number_names_the_link() {
    let xml = edit(
        &shipped(),
        "link",
        "R4_leg",
        "<mass value=\"0.08\"/>",
        "<mass value=\"0,08\"/>",
    );
    let e = rejected(&xml, &["not a valid URDF (in link `R4_leg`)", "float"]);
    assert!(matches!(e, UrdfError::Parse { .. }));
}

#[test]
fn truncated_fixture_names_its_path() {
    let path = fixture("truncated.urdf");
    let e = robot_from_file(&path).expect_err("truncated file rejected");
    assert!(matches!(e, UrdfError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("truncated.urdf"), "{e}");
}

#[test]
fn fixture_without_legs_names_the_first_missing_joint() {
    let e = robot_from_file(&fixture("body_only.urdf")).expect_err("no legs rejected");
    let msg = e.to_string();
    assert!(
        msg.contains("body_only.urdf") && msg.contains("`L1_beta`"),
        "{msg}"
    );
}

#[test]
fn missing_file_names_the_path() {
    let path = Path::new("no/such/dir/oct1b.urdf");
    let e = robot_from_file(path).expect_err("missing file rejected");
    assert!(matches!(e, UrdfError::Read { .. }));
    assert!(e.to_string().contains("no/such/dir/oct1b.urdf"), "{e}");
    // The OS error is printed once: in the message, not again as a source.
    assert!(std::error::Error::source(&e).is_none());
    assert_eq!(e.to_string().matches("os error 2").count(), 1, "{e}");
}

#[test]
fn wrong_joint_type_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "L1_alpha",
        "type=\"revolute\"",
        "type=\"continuous\"",
    );
    let e = rejected(
        &xml,
        &["joint `L1_alpha`", "type", "continuous", "revolute"],
    );
    assert!(matches!(e, UrdfError::WrongJoint { .. }));
}

#[test]
fn wrong_parent_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "R2_alpha",
        "<parent link=\"R2_coxa\"/>",
        "<parent link=\"body\"/>",
    );
    rejected(&xml, &["joint `R2_alpha`", "parent link", "`R2_coxa`"]);
}

#[test]
fn wrong_child_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "L2_foot_joint",
        "<child link=\"L2_foot\"/>",
        "<child link=\"spare\"/>",
    );
    let xml = append(
        &xml,
        &format!(
            "<link name=\"spare\">{}</link>\n\
             <joint name=\"L2_foot_fix\" type=\"fixed\"><parent link=\"L2_leg\"/>\
             <child link=\"L2_foot\"/></joint>",
            inertial(0.01)
        ),
    );
    rejected(&xml, &["joint `L2_foot_joint`", "child link", "`L2_foot`"]);
}

#[test]
fn zero_axis_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "R4_beta",
        "<axis xyz=\"0 0 1\"/>",
        "<axis xyz=\"0 0 0\"/>",
    );
    let e = rejected(&xml, &["joint `R4_beta`", "zero <axis>"]);
    assert!(matches!(e, UrdfError::ZeroAxis { .. }));
}

#[test]
fn lower_above_upper_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "L4_alpha",
        "lower=\"-0.3490658503988659\"",
        "lower=\"1.0\"",
    );
    let e = rejected(&xml, &["joint `L4_alpha`", "lower 1"]);
    assert!(matches!(e, UrdfError::LimitOrder { .. }));
}

#[test]
fn zero_effort_is_named() {
    let xml = edit(
        &shipped(),
        "joint",
        "L1_beta",
        "effort=\"1.5\"",
        "effort=\"0\"",
    );
    rejected(&xml, &["joint `L1_beta`", "effort", "positive"]);
}

#[test]
fn missing_limit_is_caught() {
    let r = element(&shipped(), "joint", "R1_alpha");
    let xml = shipped();
    let inner = &xml[r.clone()];
    let a = inner.find("<limit").expect("limit present");
    let b = inner[a..].find("/>").expect("limit closed") + a + 2;
    let xml = format!("{}{}{}", &xml[..r.start + a], &inner[b..], &xml[r.end..]);
    rejected(
        &xml,
        &["joint `R1_alpha`", "<limit> effort is 0", "need <limit"],
    );
}

#[test]
fn missing_foot_sphere_is_named() {
    let xml = remove_child(&shipped(), "link", "L1_foot", "collision");
    let e = rejected(&xml, &["link `L1_foot`", "<sphere>", "found 0"]);
    assert!(matches!(e, UrdfError::FootSphere { found: 0, .. }));
}

#[test]
fn negative_foot_radius_is_named() {
    let xml = edit(
        &shipped(),
        "link",
        "L2_foot",
        "radius=\"0.01\"",
        "radius=\"-0.01\"",
    );
    rejected(&xml, &["link `L2_foot`", "sphere radius", "-0.01"]);
}

#[test]
fn root_not_named_body_is_named() {
    let xml = shipped()
        .replace("<link name=\"body\">", "<link name=\"base\">")
        .replace("<parent link=\"body\"/>", "<parent link=\"base\"/>");
    let e = rejected(&xml, &["root link is `base`", "`body`"]);
    assert!(matches!(e, UrdfError::RootNotBody { .. }));
}

#[test]
fn body_below_another_link_is_named() {
    let xml = append(
        &shipped(),
        &format!(
            "<link name=\"world\">{}</link>\n\
             <joint name=\"world_joint\" type=\"fixed\"><parent link=\"world\"/>\
             <child link=\"body\"/></joint>",
            inertial(1.0)
        ),
    );
    let e = rejected(&xml, &["link `body`", "`world_joint`", "`world`"]);
    assert!(matches!(e, UrdfError::BodyNotRoot { .. }));
}

#[test]
fn second_root_is_named() {
    let xml = append(
        &shipped(),
        &format!("<link name=\"imu\">{}</link>", inertial(0.02)),
    );
    let e = rejected(&xml, &["`imu`", "no parent joint"]);
    assert!(matches!(e, UrdfError::SeveralRoots { .. }));
}

#[test]
fn cycle_is_named() {
    let xml = append(
        &shipped(),
        &format!(
            "<link name=\"a\">{m}</link><link name=\"b\">{m}</link>\n\
             <joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
             <joint name=\"ba\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>",
            m = inertial(0.01)
        ),
    );
    let e = rejected(&xml, &["link `a`", "cycle"]);
    assert!(matches!(e, UrdfError::Unreachable { .. }));
}

#[test]
fn duplicate_link_is_named() {
    let xml = append(
        &shipped(),
        &format!("<link name=\"R1_foot\">{}</link>", inertial(0.01)),
    );
    rejected(&xml, &["link name `R1_foot`", "more than once"]);
}

#[test]
fn joint_to_unknown_link_is_named() {
    let xml = append(
        &shipped(),
        "<joint name=\"lidar_joint\" type=\"fixed\"><parent link=\"body\"/>\
         <child link=\"lidar\"/></joint>",
    );
    rejected(&xml, &["joint `lidar_joint`", "child link `lidar`"]);
}

#[test]
fn extra_movable_joints_are_accepted() {
    let xml = append(
        &shipped(),
        &format!(
            "<link name=\"whisker\">{}</link>\n\
             <joint name=\"whisker_joint\" type=\"revolute\"><parent link=\"body\"/>\
             <child link=\"whisker\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-0.1\" upper=\"0.1\" effort=\"0.1\" velocity=\"1\"/></joint>",
            inertial(0.005)
        ),
    );
    let r = robot_from_str(&xml, LABEL).expect("extra sensor joint accepted");
    assert_eq!(r.joint_names().len(), 16);
}

/// Char boundary at or before byte `i` (the model may contain non-ASCII text).
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any damage to the file is an error naming the file, never a panic.
    #[test]
    fn mangled_model_gives_an_error_not_a_panic(
        at in 0usize..1 << 20,
        len in 0usize..64,
        junk in "[<>/=\"a-z0-9 .-]{0,6}",
    ) {
        let xml = shipped();
        let a = boundary(&xml, at % xml.len());
        let b = boundary(&xml, a + len);
        let mangled = format!("{}{}{}", &xml[..a], junk, &xml[b..]);
        if let Err(e) = robot_from_str(&mangled, LABEL) {
            prop_assert!(e.to_string().starts_with(LABEL), "{}", e);
        }
    }
}

#[test]
fn a_collision_mesh_is_refused_by_link_and_element() {
    let xml = edit(
        &shipped(),
        "link",
        "body",
        "<box size=\"0.40 0.16 0.05\"/>",
        "<mesh filename=\"body.stl\"/>",
    );
    let e = robot_from_str(&xml, LABEL).expect_err("a collision mesh is refused");
    assert!(matches!(e, UrdfError::CollisionMesh { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        format!("{LABEL}: link `body`: <collision> 0 is a <mesh> (body.stl); collision meshes are not loaded (docs/limits.md): give a <box>, <cylinder>, <capsule> or <sphere>")
    );
}
