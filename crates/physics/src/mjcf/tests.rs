//! Unit tests of the MJCF writer: the exported values against the URDF, the parameters
//! and the overrides, read back from the XML.
use super::*;
use gaitlab_core::oct1b::{EMBEDDED_URDF_LABEL, OCT1B_URDF};
use std::collections::HashMap;

/// An element of the parsed MJCF: name, attributes, children.
#[derive(Debug)]
struct El {
    name: String,
    attrs: HashMap<String, String>,
    children: Vec<El>,
}

impl El {
    fn all<'a>(&'a self, name: &str, out: &mut Vec<&'a El>) {
        if self.name == name {
            out.push(self);
        }
        for c in &self.children {
            c.all(name, out);
        }
    }

    fn find(&self, name: &str) -> Vec<&El> {
        let mut v = Vec::new();
        self.all(name, &mut v);
        v
    }

    fn get(&self, attr: &str) -> &str {
        self.attrs
            .get(attr)
            .unwrap_or_else(|| panic!("<{}> has no {attr}", self.name))
    }

    fn nums(&self, attr: &str) -> Vec<f64> {
        self.get(attr)
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect()
    }
}

/// Parse with an XML reader independent of the writer (xml-rs); panics on
/// malformed XML, which is the point.
fn parse(xml: &str) -> (El, Vec<String>) {
    use xml::reader::{ParserConfig, XmlEvent};
    let mut stack = vec![El {
        name: "#document".into(),
        attrs: HashMap::new(),
        children: vec![],
    }];
    let mut comments = vec![];
    let reader = ParserConfig::new()
        .ignore_comments(false)
        .create_reader(xml.as_bytes());
    for e in reader {
        match e.unwrap() {
            XmlEvent::StartElement {
                name, attributes, ..
            } => stack.push(El {
                name: name.local_name,
                attrs: attributes
                    .into_iter()
                    .map(|a| (a.name.local_name, a.value))
                    .collect(),
                children: vec![],
            }),
            XmlEvent::EndElement { .. } => {
                let el = stack.pop().unwrap();
                stack.last_mut().unwrap().children.push(el);
            }
            XmlEvent::Comment(c) => comments.push(c),
            _ => {}
        }
    }
    let mut doc = stack.pop().unwrap();
    (doc.children.remove(0), comments)
}

fn export(set: &[&str]) -> String {
    let o = Overrides::parse(set).unwrap();
    to_mjcf(
        OCT1B_URDF,
        EMBEDDED_URDF_LABEL,
        &o,
        PhysicsParams::default(),
    )
    .unwrap()
}

#[test]
fn sixteen_servos_in_sensor_order_with_the_motor_law() {
    let (doc, _) = parse(&export(&[]));
    let p = PhysicsParams::default();
    let robot = RobotSpec::oct1b();
    let acts = doc.find("general");
    let names: Vec<&str> = acts.iter().map(|a| a.get("joint")).collect();
    assert_eq!(names, robot.joint_names());
    for (a, j) in acts
        .iter()
        .zip(robot.legs.iter().flat_map(|l| [&l.beta, &l.alpha]))
    {
        assert_eq!(a.nums("gainprm"), vec![p.motor_stiffness]);
        assert_eq!(a.get("biastype"), "affine");
        assert_eq!(
            a.nums("biasprm"),
            vec![0.0, -p.motor_stiffness, -p.motor_damping]
        );
        assert_eq!(a.get("forcelimited"), "true");
        assert_eq!(a.nums("forcerange"), vec![-j.effort, j.effort]);
        assert_eq!(j.effort, 1.5);
    }
}

#[test]
fn joint_ranges_axes_and_masses_are_the_urdfs() {
    let (doc, _) = parse(&export(&[]));
    let urdf = urdf_rs::read_from_string(OCT1B_URDF).unwrap();
    let joints = doc.find("joint");
    let revolute: Vec<_> = urdf
        .joints
        .iter()
        .filter(|j| j.joint_type == JointType::Revolute)
        .collect();
    assert_eq!(joints.len(), revolute.len());
    assert_eq!(revolute.len(), 16);
    for u in revolute {
        let m = joints.iter().find(|j| j.get("name") == u.name).unwrap();
        assert_eq!(m.get("limited"), "true");
        assert_eq!(m.nums("range"), vec![u.limit.lower, u.limit.upper]);
        assert_eq!(m.nums("axis"), u.axis.xyz.0.to_vec());
    }
    let mjcf_mass: f64 = doc.find("inertial").iter().map(|i| i.nums("mass")[0]).sum();
    let urdf_mass: f64 = urdf.links.iter().map(|l| l.inertial.mass.value).sum();
    assert!(
        (mjcf_mass - urdf_mass).abs() < 1e-12,
        "{mjcf_mass} vs {urdf_mass}"
    );
    assert!((urdf_mass - RobotSpec::oct1b().total_mass()).abs() < 1e-12);
    // One body per link (the feet kept, welded), one free joint at the root.
    assert_eq!(doc.find("body").len(), urdf.links.len());
    assert_eq!(doc.find("freejoint").len(), 1);
    // The leg link's off-diagonal inertia survives.
    let leg = doc
        .find("body")
        .into_iter()
        .find(|b| b.get("name") == "L1_leg")
        .unwrap();
    let inertial = &leg.children.iter().find(|c| c.name == "inertial").unwrap();
    assert_eq!(inertial.nums("fullinertia")[4], 5.382954e-05);
    assert_eq!(inertial.nums("pos"), vec![0.066236, 0.0, -0.028314]);
}

#[test]
fn every_geom_has_the_ground_friction_and_meets_the_ground_only() {
    let p = PhysicsParams::default();
    for (set, f) in [(vec![], p.ground_friction), (vec!["friction=0.35"], 0.35)] {
        let (doc, _) = parse(&export(&set));
        let geoms = doc.find("geom");
        // 17 links: body 1, per leg coxa 1, leg 2 (femur, tibia), foot 1; and the ground.
        assert_eq!(geoms.len(), 1 + 1 + 8 * 4);
        for g in &geoms {
            assert_eq!(g.nums("friction")[0], f, "{:?}", g.attrs);
            assert_eq!(g.get("condim"), "3");
            let ground = g.get("name") == "ground";
            let (ct, ca): (u32, u32) = (
                g.get("contype").parse().unwrap(),
                g.get("conaffinity").parse().unwrap(),
            );
            if ground {
                assert_eq!((ct, ca), (GROUND_CONTYPE, 0));
            } else {
                // No robot pair collides; every robot geom meets the ground.
                assert_eq!(ct & ROBOT_CONAFFINITY, 0);
                assert_ne!(GROUND_CONTYPE & ca, 0);
            }
        }
    }
}

#[test]
fn set_values_change_what_is_emitted_and_are_recorded() {
    let (doc, comments) = parse(&export(&["body_mass=2.5", "kp=400", "effort=0.8"]));
    let body = doc
        .find("body")
        .into_iter()
        .find(|b| b.get("name") == "body")
        .unwrap();
    let inertial = body.children.iter().find(|c| c.name == "inertial").unwrap();
    assert_eq!(inertial.nums("mass"), vec![2.5]);
    // Inertia scaled with the mass: 2.341667e-03 × 2.5.
    assert!((inertial.nums("diaginertia")[0] - 2.341667e-03 * 2.5).abs() < 1e-15);
    for a in doc.find("general") {
        assert_eq!(a.nums("gainprm"), vec![400.0]);
        assert_eq!(a.nums("biasprm")[1], -400.0);
        assert_eq!(a.nums("forcerange"), vec![-0.8, 0.8]);
    }
    let header = &comments[0];
    assert!(header.contains(EMBEDDED_URDF_LABEL), "{header}");
    assert!(header.contains(env!("CARGO_PKG_VERSION")), "{header}");
    assert!(
        header.contains("body_mass=2.5 effort=0.8 kp=400"),
        "{header}"
    );
    let (_, plain) = parse(&export(&[]));
    assert!(plain[0].contains("Overrides (set NAME=VALUE): none"));
}

#[test]
fn time_step_and_gravity_are_the_physics_models() {
    let p = PhysicsParams {
        dt: 0.002,
        ..PhysicsParams::default()
    };
    let xml = to_mjcf(OCT1B_URDF, "x.urdf", &Overrides::default(), p).unwrap();
    let (doc, _) = parse(&xml);
    let option = &doc.find("option")[0];
    assert_eq!(option.nums("timestep"), vec![0.002]);
    assert_eq!(option.nums("gravity"), vec![0.0, 0.0, -9.81]);
}

#[test]
fn joint_frames_follow_the_urdf_rpy_convention() {
    let (doc, _) = parse(&export(&[]));
    let coxa = |name: &str| {
        doc.find("body")
            .into_iter()
            .find(|b| b.get("name") == name)
            .unwrap()
            .nums("quat")
    };
    // L1_beta: rpy (0, 0, +90°), yaw about z; R1_beta: −90°.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (name, sign) in [("L1_coxa", 1.0), ("R1_coxa", -1.0)] {
        let q = coxa(name);
        let want = [h, 0.0, 0.0, sign * h];
        for k in 0..4 {
            assert!((q[k] - want[k]).abs() < 1e-15, "{name}: {q:?}");
        }
    }
    // A general rpy: the quaternion is Rz(y) Ry(p) Rx(r).
    let pose = urdf_rs::Pose {
        xyz: urdf_rs::Vec3([0.0; 3]),
        rpy: urdf_rs::Vec3([0.3, -0.4, 1.2]),
    };
    let text = pose_attrs(&pose);
    let q: Vec<f64> = text
        .split('"')
        .nth(1)
        .unwrap()
        .split(' ')
        .map(|t| t.parse().unwrap())
        .collect();
    let composed = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 1.2)
        * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), -0.4)
        * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.3);
    let c = [composed.w, composed.i, composed.j, composed.k];
    for k in 0..4 {
        assert!((q[k] - c[k]).abs() < 1e-12, "{q:?} vs {c:?}");
    }
}

#[test]
fn the_standing_key_puts_the_feet_on_the_ground() {
    let (doc, _) = parse(&export(&[]));
    let key = &doc.find("key")[0];
    let qpos = key.nums("qpos");
    assert_eq!(qpos.len(), 7 + 16);
    // Hip plane 0.144 m up at alpha = −10° (the URDF header).
    assert!((qpos[2] - 0.144).abs() < 1e-3, "{}", qpos[2]);
    let ctrl = key.nums("ctrl");
    let want = standing_radians();
    assert_eq!(ctrl, want.to_vec());
    // The tree is depth first, leg by leg, beta then alpha: sensor order here.
    assert_eq!(&qpos[7..], &want[..]);
}

#[test]
fn bad_input_is_refused_naming_the_file_and_element() {
    let o = Overrides::default();
    let p = PhysicsParams::default();
    let broken = OCT1B_URDF.replace(r#"<joint name="R3_alpha""#, r#"<joint name="R3_x""#);
    let e = to_mjcf(&broken, "bad.urdf", &o, p.clone())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("bad.urdf: ") && e.contains("R3_alpha"), "{e}");
    let e = to_mjcf("<robot", "trunc.urdf", &o, p.clone())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("trunc.urdf: "), "{e}");
    let mut bad = p.clone();
    bad.dt = -1.0;
    let e = to_mjcf(OCT1B_URDF, "x", &o, bad).unwrap_err().to_string();
    assert!(e.contains("physics.dt"), "{e}");
    // A planar joint (on a part beyond the legs) has no counterpart here.
    let planar = with_extra_part("planar", "");
    let e = to_mjcf(&planar, "p.urdf", &o, p).unwrap_err().to_string();
    assert_eq!(
        e,
        "p.urdf: joint `camera_mount`: type planar has no counterpart in the MJCF export \
         (revolute, continuous, prismatic, spherical and fixed do)"
    );
}

/// The embedded robot with one more link, `camera`, on the body by a joint of type
/// `kind`, with `collision` inside the link.
fn with_extra_part(kind: &str, collision: &str) -> String {
    let part = format!(
        r#"<link name="camera"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01"/>
        <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>{collision}</link>
        <joint name="camera_mount" type="{kind}"><parent link="body"/><child link="camera"/>
        <origin xyz="0.1 0 0.05" rpy="0 0 0"/><axis xyz="0 0 1"/></joint></robot>"#
    );
    OCT1B_URDF.replace("</robot>", &part)
}

#[test]
fn parts_beyond_the_legs_keep_their_joint_and_a_collision_mesh_is_refused() {
    let mesh = r#"<collision><geometry><mesh filename="cam.stl"/></geometry></collision>"#;
    let e = to_mjcf(
        &with_extra_part("continuous", mesh),
        "cam.urdf",
        &Overrides::default(),
        PhysicsParams::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("cam.urdf: link `camera`: <collision> 0 is a <mesh> (cam.stl)"),
        "{e}"
    );
    let urdf = with_extra_part("continuous", "");
    let xml = to_mjcf(
        &urdf,
        "cam.urdf",
        &Overrides::default(),
        PhysicsParams::default(),
    )
    .unwrap();
    let (doc, _) = parse(&xml);
    let joint = doc
        .find("joint")
        .into_iter()
        .find(|j| j.get("name") == "camera_mount")
        .unwrap();
    assert_eq!(
        (joint.get("type"), joint.get("limited")),
        ("hinge", "false")
    );
    let camera = doc
        .find("body")
        .into_iter()
        .find(|b| b.get("name") == "camera")
        .unwrap();
    assert!(camera.children.iter().all(|c| c.name != "geom"));
    // Still 16 servos, and the keyframe holds the extra joint at zero, after the legs
    // (URDF joint order: the camera's comes last).
    assert_eq!(doc.find("general").len(), 16);
    let qpos = doc.find("key")[0].nums("qpos");
    assert_eq!(qpos.len(), 7 + 17);
    assert_eq!(qpos[7 + 16], 0.0);
}

#[test]
fn labels_with_double_hyphens_stay_valid_xml() {
    let xml = to_mjcf(
        OCT1B_URDF,
        "my--robot-.urdf",
        &Overrides::default(),
        PhysicsParams::default(),
    )
    .unwrap();
    let (_, comments) = parse(&xml);
    assert!(comments[0].contains("my- -robot-.urdf"), "{}", comments[0]);
    assert_eq!(comment_safe("a---b-"), "a- - -b- ");
}
