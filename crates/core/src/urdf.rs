//! The URDF adapter: where `urdf_rs` types meet gaitlab's core types.
//!
//! This module owns reading a URDF (a file or a string), checking it against what gaitlab
//! needs of OCT1-b, and converting it into a [`RobotSpec`]. No other module of the core
//! names `urdf_rs`, and no core type carries one (docs/decisions.md §7); the physics
//! crate edits and loads the parsed `urdf_rs::Robot` itself (its `overrides`, `urdf_prep`
//! and `model`), after this adapter has checked the text. Every [`UrdfError`] names the file (or the label the caller
//! gave) and the link, joint or field at fault, so a tweaked URDF fails with a message
//! that says where to look, never with a panic.
//!
//! What is checked:
//! - structure: unique link and joint names, every joint's links exist, each link has at
//!   most one parent joint, and the links form one tree whose root is the link `body`;
//! - every number is finite; masses, lengths and radii are positive; effort, velocity,
//!   damping and friction are not negative; `lower <= upper`; movable joints have a
//!   non-zero axis;
//! - every link, including ones the spec does not use, has an `<inertial>` with a positive
//!   mass and a physically valid inertia tensor (positive definite, principal moments obey
//!   the triangle inequality): the rapier loader needs one on every link (docs/decisions.md §8),
//!   and the physics model reads this same file;
//! - for each leg `{L}` in `L1..L4 R1..R4`: revolute `{L}_beta` (`body` → `{L}_coxa`),
//!   revolute `{L}_alpha` (`{L}_coxa` → `{L}_leg`) with positive effort and velocity
//!   limits, fixed `{L}_foot_joint` (`{L}_leg` → `{L}_foot`), and exactly one `<sphere>`
//!   collision on `{L}_foot`.
//!
//! Links and joints beyond these (sensors, markers) are allowed. Links attached through
//! fixed joints are lumped into the mass of the body, coxa or leg link they hang from;
//! links behind any other extra movable joint are not part of the spec (their mass is
//! not counted).
//!
//! URDF `rpy` is roll, pitch, yaw about the fixed parent axes, R = Rz(yaw)·Ry(pitch)·Rx(roll);
//! nalgebra's `UnitQuaternion::from_euler_angles(roll, pitch, yaw)` is the same rotation
//! (tested below).

use std::collections::{HashMap, HashSet, VecDeque};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{Geometry, Joint, JointType, Link};

use crate::action::Leg;
use crate::robot::{LegSpec, MassPoint, RevoluteJoint, RobotSpec};

/// Name of the root link, the body of OCT1-b.
pub const BODY_LINK: &str = "body";

/// Axes shorter than this are taken as zero (no direction to normalise).
const MIN_AXIS_NORM: f64 = 1e-9;

/// Relative slack on the triangle inequality of principal moments: a flat plate sits
/// exactly on the bound, and the file's values are rounded.
const TRIANGLE_SLACK: f64 = 1e-6;

/// Why a URDF was rejected. `file` is the path or label the URDF was read from.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    #[error("{file}: cannot read the URDF: {error}")]
    Read {
        file: String,
        #[source]
        error: std::io::Error,
    },
    #[error("{file}: not a valid URDF{}: {message}", in_element(.element))]
    Parse {
        file: String,
        /// The top-level `<link>`, `<joint>` or `<material>` that fails to parse on its
        /// own, when one does (urdf_rs's own messages give no position).
        element: Option<String>,
        message: String,
    },
    #[error("{file}: {kind} name `{name}` is used more than once")]
    DuplicateName {
        file: String,
        kind: &'static str,
        name: String,
    },
    #[error("{file}: joint `{joint}` has {role} link `{link}`, which does not exist")]
    UnknownLink {
        file: String,
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("{file}: link `{link}` is the child of two joints, `{first}` and `{second}`")]
    TwoParents {
        file: String,
        link: String,
        first: String,
        second: String,
    },
    #[error("{file}: there is no link `{link}` ({wanted})")]
    MissingLink {
        file: String,
        link: String,
        wanted: &'static str,
    },
    #[error(
        "{file}: the root link is `{root}`; gaitlab needs the body link, named `body`, as the root"
    )]
    RootNotBody { file: String, root: String },
    #[error(
        "{file}: link `body` must be the root, but joint `{joint}` attaches it to link `{parent}`"
    )]
    BodyNotRoot {
        file: String,
        joint: String,
        parent: String,
    },
    #[error("{file}: link(s) {links} have no parent joint; the only root may be `body`")]
    SeveralRoots { file: String, links: String },
    #[error("{file}: link `{link}` is not connected to the root `body` (its joints form a cycle)")]
    Unreachable { file: String, link: String },
    #[error("{file}: leg {leg} has no joint `{joint}`")]
    MissingLeg {
        file: String,
        leg: Leg,
        joint: String,
    },
    #[error("{file}: joint `{joint}`: {field} is `{found}`, expected `{expected}`")]
    WrongJoint {
        file: String,
        joint: String,
        field: &'static str,
        expected: String,
        found: String,
    },
    #[error("{file}: link `{link}` has no <inertial> (or zero mass)")]
    NoInertial { file: String, link: String },
    #[error("{file}: {element}: {field} is `{value}`, not a finite number")]
    NotFinite {
        file: String,
        element: String,
        field: String,
        value: String,
    },
    #[error("{file}: {element}: {field} is {value}, but must be {expected}")]
    OutOfRange {
        file: String,
        element: String,
        field: String,
        value: f64,
        expected: &'static str,
    },
    #[error("{file}: link `{link}`: the inertia tensor is not physically valid: {reason}")]
    BadInertia {
        file: String,
        link: String,
        reason: String,
    },
    #[error("{file}: joint `{joint}` has a zero <axis>")]
    ZeroAxis { file: String, joint: String },
    #[error("{file}: joint `{joint}`: <limit> lower {lower} is above upper {upper}")]
    LimitOrder {
        file: String,
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("{file}: link `{link}` needs exactly one <collision> with a <sphere> (the foot), found {found}")]
    FootSphere {
        file: String,
        link: String,
        found: usize,
    },
}

/// Parse URDF text and convert it. `source` names where the text came from (a path or a
/// label) and appears in every error.
pub fn robot_from_str(xml: &str, source: &str) -> Result<RobotSpec, UrdfError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| {
        let message = e.to_string();
        UrdfError::Parse {
            file: source.to_string(),
            element: failing_element(xml),
            message: message
                .strip_prefix("custom: ")
                .unwrap_or(&message)
                .to_string(),
        }
    })?;
    robot_spec(&robot, source)
}

/// Read, parse and convert a URDF file.
pub fn robot_from_file(path: &Path) -> Result<RobotSpec, UrdfError> {
    let file = path.display().to_string();
    let xml = std::fs::read_to_string(path).map_err(|error| UrdfError::Read {
        file: file.clone(),
        error,
    })?;
    robot_from_str(&xml, &file)
}

/// Check a parsed URDF and convert it; `file` labels the errors.
pub fn robot_spec(robot: &urdf_rs::Robot, file: &str) -> Result<RobotSpec, UrdfError> {
    let model = Model::new(robot, file)?;
    // Order matters only for which error a badly broken file reports first: the leg
    // joints are checked before the rest of the tree, so that a deleted `R3_alpha` is
    // reported as such rather than as an orphaned `R3_leg`.
    model.check_root()?;
    for leg in Leg::ALL {
        model.leg_joints(leg)?;
    }
    model.check_connected()?;
    for link in &robot.links {
        model.check_link(link)?;
    }
    for joint in &robot.joints {
        model.check_joint(joint)?;
    }
    let [l1, l2, l3, l4, r1, r2, r3, r4] = Leg::ALL.map(|leg| model.leg(leg));
    let legs = [l1?, l2?, l3?, l4?, r1?, r2?, r3?, r4?];
    Ok(RobotSpec {
        name: robot.name.clone(),
        body_link: BODY_LINK.to_string(),
        body: model.lumped_mass(BODY_LINK),
        legs,
    })
}

impl TryFrom<&urdf_rs::Robot> for RobotSpec {
    type Error = UrdfError;

    /// Errors are labelled with the robot's name, there being no file.
    fn try_from(robot: &urdf_rs::Robot) -> Result<Self, UrdfError> {
        robot_spec(robot, &format!("URDF robot `{}`", robot.name))
    }
}

fn in_element(element: &Option<String>) -> String {
    match element {
        Some(e) => format!(" (in {e})"),
        None => String::new(),
    }
}

/// Best effort to say where a parse error is: the first element directly under
/// `<robot>` that urdf_rs rejects when parsed alone.
fn failing_element(xml: &str) -> Option<String> {
    top_level_elements(xml).into_iter().find_map(|(tag, text)| {
        let probe = format!("<robot name=\"probe\">{text}</robot>");
        urdf_rs::read_from_string(&probe).is_err().then(|| {
            let open = &text[..tag_end(text).unwrap_or(text.len())];
            match attribute(open, "name") {
                Some(name) => format!("{tag} `{name}`"),
                None => format!("a <{tag}> element"),
            }
        })
    })
}

/// The elements directly under the root element, as (tag name, full text), found by a
/// minimal scan that skips comments, processing instructions, CDATA and declarations.
/// It only has to be good enough to point at an element; urdf_rs does the parsing.
fn top_level_elements(xml: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let (mut open_at, mut open_name) = (0usize, "");
    let mut i = 0;
    while let Some(offset) = xml[i..].find('<') {
        let start = i + offset;
        let rest = &xml[start..];
        let skip = |end: &str| rest.find(end).map(|e| start + e + end.len());
        let next = if rest.starts_with("<!--") {
            skip("-->")
        } else if rest.starts_with("<?") {
            skip("?>")
        } else if rest.starts_with("<![CDATA[") {
            skip("]]>")
        } else if rest.starts_with("<!") {
            skip(">")
        } else {
            tag_end(rest).map(|e| {
                let end = start + e + 1;
                let tag = &xml[start..end];
                if tag.starts_with("</") {
                    depth = depth.saturating_sub(1);
                    if depth == 1 {
                        out.push((open_name, &xml[open_at..end]));
                    }
                } else {
                    let name = tag[1..]
                        .split(|c: char| c.is_whitespace() || c == '/' || c == '>')
                        .next()
                        .unwrap_or("");
                    let self_closing = tag.ends_with("/>");
                    if depth == 1 {
                        (open_at, open_name) = (start, name);
                        if self_closing {
                            out.push((name, tag));
                        }
                    }
                    if !self_closing {
                        depth += 1;
                    }
                }
                end
            })
        };
        match next {
            Some(n) => i = n,
            None => break,
        }
    }
    out
}

/// Index of the `>` closing the tag that `text` starts with, outside quoted values.
fn tag_end(text: &str) -> Option<usize> {
    let mut quote = None;
    for (k, c) in text.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(k),
            _ => {}
        }
    }
    None
}

/// Value of attribute `key` in an opening tag (simple quoted values only).
fn attribute<'t>(tag: &'t str, key: &str) -> Option<&'t str> {
    let mut rest = tag;
    while let Some(k) = rest.find(key) {
        let before = rest[..k].chars().last();
        let after = rest[k + key.len()..].trim_start();
        rest = &rest[k + key.len()..];
        if !before.is_some_and(char::is_whitespace) {
            continue;
        }
        if let Some(value) = after.strip_prefix('=') {
            let value = value.trim_start();
            let quote = value.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &value[1..];
                return body.find(quote).map(|e| &body[..e]);
            }
        }
    }
    None
}

/// URDF `<origin>` as a rigid transform, child frame to parent frame (URDF rpy:
/// R = Rz(yaw) Ry(pitch) Rx(roll), which is nalgebra's `from_euler_angles(roll, pitch,
/// yaw)`). The physics crate prepares its URDF with it too.
pub fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn point(v: &urdf_rs::Vec3) -> Point3<f64> {
    Point3::new(v[0], v[1], v[2])
}

fn joint_type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

fn has_axis(t: &JointType) -> bool {
    matches!(
        t,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic | JointType::Planar
    )
}

/// The parsed robot indexed by name, with the file label for errors.
struct Model<'a> {
    file: &'a str,
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a Link>,
    joints: HashMap<&'a str, &'a Joint>,
    /// For each child link, the joint that attaches it to its parent.
    parent_joint: HashMap<&'a str, &'a Joint>,
    /// For each link, the joints of which it is the parent, in file order.
    child_joints: HashMap<&'a str, Vec<&'a Joint>>,
}

impl<'a> Model<'a> {
    /// Index names; reject duplicates, dangling link references and double parents.
    fn new(robot: &'a urdf_rs::Robot, file: &'a str) -> Result<Self, UrdfError> {
        let mut links = HashMap::new();
        for link in &robot.links {
            if links.insert(link.name.as_str(), link).is_some() {
                return Err(UrdfError::DuplicateName {
                    file: file.to_string(),
                    kind: "link",
                    name: link.name.clone(),
                });
            }
        }
        let mut joints = HashMap::new();
        let mut parent_joint: HashMap<&str, &Joint> = HashMap::new();
        let mut child_joints: HashMap<&str, Vec<&Joint>> = HashMap::new();
        for joint in &robot.joints {
            if joints.insert(joint.name.as_str(), joint).is_some() {
                return Err(UrdfError::DuplicateName {
                    file: file.to_string(),
                    kind: "joint",
                    name: joint.name.clone(),
                });
            }
            for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !links.contains_key(link.as_str()) {
                    return Err(UrdfError::UnknownLink {
                        file: file.to_string(),
                        joint: joint.name.clone(),
                        role,
                        link: link.clone(),
                    });
                }
            }
            if let Some(first) = parent_joint.insert(joint.child.link.as_str(), joint) {
                return Err(UrdfError::TwoParents {
                    file: file.to_string(),
                    link: joint.child.link.clone(),
                    first: first.name.clone(),
                    second: joint.name.clone(),
                });
            }
            child_joints
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(joint);
        }
        Ok(Model {
            file,
            robot,
            links,
            joints,
            parent_joint,
            child_joints,
        })
    }

    fn file(&self) -> String {
        self.file.to_string()
    }

    fn roots(&self) -> Vec<&'a str> {
        self.robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|name| !self.parent_joint.contains_key(name))
            .collect()
    }

    /// The link `body` exists and has no parent.
    fn check_root(&self) -> Result<(), UrdfError> {
        if !self.links.contains_key(BODY_LINK) {
            let roots = self.roots();
            return Err(match roots.as_slice() {
                [root] => UrdfError::RootNotBody {
                    file: self.file(),
                    root: root.to_string(),
                },
                _ => UrdfError::MissingLink {
                    file: self.file(),
                    link: BODY_LINK.to_string(),
                    wanted: "the root link",
                },
            });
        }
        if let Some(joint) = self.parent_joint.get(BODY_LINK) {
            return Err(UrdfError::BodyNotRoot {
                file: self.file(),
                joint: joint.name.clone(),
                parent: joint.parent.link.clone(),
            });
        }
        Ok(())
    }

    /// `body` is the only root and every link hangs from it: one tree.
    fn check_connected(&self) -> Result<(), UrdfError> {
        let others: Vec<String> = self
            .roots()
            .iter()
            .filter(|r| **r != BODY_LINK)
            .map(|r| format!("`{r}`"))
            .collect();
        if !others.is_empty() {
            return Err(UrdfError::SeveralRoots {
                file: self.file(),
                links: others.join(", "),
            });
        }
        let mut reached = HashSet::from([BODY_LINK]);
        let mut queue = VecDeque::from([BODY_LINK]);
        while let Some(link) = queue.pop_front() {
            for joint in self.child_joints.get(link).into_iter().flatten() {
                if reached.insert(joint.child.link.as_str()) {
                    queue.push_back(joint.child.link.as_str());
                }
            }
        }
        match self
            .robot
            .links
            .iter()
            .find(|l| !reached.contains(l.name.as_str()))
        {
            Some(link) => Err(UrdfError::Unreachable {
                file: self.file(),
                link: link.name.clone(),
            }),
            None => Ok(()),
        }
    }

    fn finite(&self, element: &str, field: &str, values: &[f64]) -> Result<(), UrdfError> {
        if values.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        let value: Vec<String> = values.iter().map(f64::to_string).collect();
        Err(UrdfError::NotFinite {
            file: self.file(),
            element: element.to_string(),
            field: field.to_string(),
            value: value.join(" "),
        })
    }

    /// Finite and, with `strict`, > 0, otherwise >= 0.
    fn sized(&self, element: &str, field: &str, value: f64, strict: bool) -> Result<(), UrdfError> {
        let expected = if strict {
            "positive"
        } else {
            "zero or positive"
        };
        self.bounded(element, field, value, strict, expected)
    }

    /// Like [`Model::sized`], with the requirement spelled out in the message.
    fn bounded(
        &self,
        element: &str,
        field: &str,
        value: f64,
        strict: bool,
        expected: &'static str,
    ) -> Result<(), UrdfError> {
        self.finite(element, field, &[value])?;
        let ok = if strict { value > 0.0 } else { value >= 0.0 };
        if ok {
            return Ok(());
        }
        Err(UrdfError::OutOfRange {
            file: self.file(),
            element: element.to_string(),
            field: field.to_string(),
            value,
            expected,
        })
    }

    fn pose(&self, element: &str, what: &str, pose: &urdf_rs::Pose) -> Result<(), UrdfError> {
        self.finite(element, &format!("{what} xyz"), &pose.xyz.0)?;
        self.finite(element, &format!("{what} rpy"), &pose.rpy.0)
    }

    fn geometry(&self, element: &str, what: &str, geometry: &Geometry) -> Result<(), UrdfError> {
        match geometry {
            Geometry::Box { size } => {
                for v in size.0 {
                    self.sized(element, &format!("{what} box size"), v, true)?;
                }
                Ok(())
            }
            Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                self.sized(element, &format!("{what} radius"), *radius, true)?;
                self.sized(element, &format!("{what} length"), *length, true)
            }
            Geometry::Sphere { radius } => {
                self.sized(element, &format!("{what} sphere radius"), *radius, true)
            }
            Geometry::Mesh { scale, .. } => match scale {
                Some(s) => self.finite(element, &format!("{what} mesh scale"), &s.0),
                None => Ok(()),
            },
        }
    }

    /// Numbers of one link: inertial, visuals and collisions.
    fn check_link(&self, link: &Link) -> Result<(), UrdfError> {
        let element = format!("link `{}`", link.name);
        let inertial = &link.inertial;
        self.pose(&element, "<inertial> origin", &inertial.origin)?;
        let mass = inertial.mass.value;
        self.finite(&element, "<inertial> mass", &[mass])?;
        if mass == 0.0 {
            return Err(UrdfError::NoInertial {
                file: self.file(),
                link: link.name.clone(),
            });
        }
        self.sized(&element, "<inertial> mass", mass, true)?;
        let i = &inertial.inertia;
        for (key, v) in [
            ("ixx", i.ixx),
            ("ixy", i.ixy),
            ("ixz", i.ixz),
            ("iyy", i.iyy),
            ("iyz", i.iyz),
            ("izz", i.izz),
        ] {
            self.finite(&element, &format!("<inertia> {key}"), &[v])?;
        }
        self.inertia(link)?;
        for (k, visual) in link.visual.iter().enumerate() {
            let what = format!("<visual> {k}");
            self.pose(&element, &format!("{what} origin"), &visual.origin)?;
            self.geometry(&element, &what, &visual.geometry)?;
        }
        for (k, collision) in link.collision.iter().enumerate() {
            let what = format!("<collision> {k}");
            self.pose(&element, &format!("{what} origin"), &collision.origin)?;
            self.geometry(&element, &what, &collision.geometry)?;
        }
        Ok(())
    }

    /// Positive-definite tensor whose principal moments obey a + b >= c.
    fn inertia(&self, link: &Link) -> Result<(), UrdfError> {
        let i = &link.inertial.inertia;
        let tensor = Matrix3::new(
            i.ixx, i.ixy, i.ixz, //
            i.ixy, i.iyy, i.iyz, //
            i.ixz, i.iyz, i.izz,
        );
        let eig = tensor.symmetric_eigenvalues();
        let mut m = [eig[0], eig[1], eig[2]];
        m.sort_by(f64::total_cmp);
        let bad = |reason: String| UrdfError::BadInertia {
            file: self.file(),
            link: link.name.clone(),
            reason,
        };
        if !m.iter().all(|v| v.is_finite()) || m[0] <= 0.0 {
            return Err(bad(format!(
                "not positive definite (principal moments {:.3e}, {:.3e}, {:.3e})",
                m[0], m[1], m[2]
            )));
        }
        if m[0] + m[1] < m[2] * (1.0 - TRIANGLE_SLACK) {
            return Err(bad(format!(
                "principal moments {:.3e} + {:.3e} < {:.3e} break the triangle inequality",
                m[0], m[1], m[2]
            )));
        }
        Ok(())
    }

    /// Numbers of one joint: origin, axis, limits, dynamics, mimic.
    fn check_joint(&self, joint: &Joint) -> Result<(), UrdfError> {
        let element = format!("joint `{}`", joint.name);
        self.pose(&element, "<origin>", &joint.origin)?;
        self.finite(&element, "<axis> xyz", &joint.axis.xyz.0)?;
        if has_axis(&joint.joint_type) && self.axis(joint).is_none() {
            return Err(UrdfError::ZeroAxis {
                file: self.file(),
                joint: joint.name.clone(),
            });
        }
        let limit = &joint.limit;
        self.finite(&element, "<limit> lower", &[limit.lower])?;
        self.finite(&element, "<limit> upper", &[limit.upper])?;
        self.sized(&element, "<limit> effort", limit.effort, false)?;
        self.sized(&element, "<limit> velocity", limit.velocity, false)?;
        if matches!(joint.joint_type, JointType::Revolute | JointType::Prismatic)
            && limit.lower > limit.upper
        {
            return Err(UrdfError::LimitOrder {
                file: self.file(),
                joint: joint.name.clone(),
                lower: limit.lower,
                upper: limit.upper,
            });
        }
        if let Some(d) = &joint.dynamics {
            self.sized(&element, "<dynamics> damping", d.damping, false)?;
            self.sized(&element, "<dynamics> friction", d.friction, false)?;
        }
        if let Some(m) = &joint.mimic {
            let values: Vec<f64> = m
                .multiplier
                .iter()
                .chain(m.offset.iter())
                .copied()
                .collect();
            self.finite(&element, "<mimic>", &values)?;
        }
        Ok(())
    }

    fn axis(&self, joint: &Joint) -> Option<Unit<Vector3<f64>>> {
        let [x, y, z] = joint.axis.xyz.0;
        Unit::try_new(Vector3::new(x, y, z), MIN_AXIS_NORM)
    }

    /// The named joint of a leg, checked for type, parent and child.
    fn leg_joint(
        &self,
        leg: Leg,
        name: &str,
        joint_type: JointType,
        parent: &str,
        child: &str,
    ) -> Result<&'a Joint, UrdfError> {
        let joint = *self.joints.get(name).ok_or_else(|| UrdfError::MissingLeg {
            file: self.file(),
            leg,
            joint: name.to_string(),
        })?;
        let wrong = |field, expected: &str, found: &str| UrdfError::WrongJoint {
            file: self.file(),
            joint: name.to_string(),
            field,
            expected: expected.to_string(),
            found: found.to_string(),
        };
        if joint.joint_type != joint_type {
            return Err(wrong(
                "type",
                joint_type_name(&joint_type),
                joint_type_name(&joint.joint_type),
            ));
        }
        if joint.parent.link != parent {
            return Err(wrong("parent link", parent, &joint.parent.link));
        }
        if joint.child.link != child {
            return Err(wrong("child link", child, &joint.child.link));
        }
        Ok(joint)
    }

    /// β or α: a revolute joint that a servo must be able to drive.
    fn revolute(&self, joint: &Joint) -> Result<RevoluteJoint, UrdfError> {
        let element = format!("joint `{}`", joint.name);
        let limit = &joint.limit;
        const NEEDED: &str = "positive (β and α need <limit lower upper effort velocity>)";
        self.bounded(&element, "<limit> effort", limit.effort, true, NEEDED)?;
        self.bounded(&element, "<limit> velocity", limit.velocity, true, NEEDED)?;
        let axis = self.axis(joint).ok_or_else(|| UrdfError::ZeroAxis {
            file: self.file(),
            joint: joint.name.clone(),
        })?;
        Ok(RevoluteJoint {
            name: joint.name.clone(),
            origin: isometry(&joint.origin),
            axis,
            lower: limit.lower,
            upper: limit.upper,
            effort: limit.effort,
            velocity: limit.velocity,
        })
    }

    fn link(&self, name: &str, wanted: &'static str) -> Result<&'a Link, UrdfError> {
        self.links
            .get(name)
            .copied()
            .ok_or_else(|| UrdfError::MissingLink {
                file: self.file(),
                link: name.to_string(),
                wanted,
            })
    }

    /// The β, α and foot joints of a leg, checked for type, parent and child.
    fn leg_joints(&self, leg: Leg) -> Result<[&'a Joint; 3], UrdfError> {
        let n = leg.name();
        let (coxa, shank, foot) = (format!("{n}_coxa"), format!("{n}_leg"), format!("{n}_foot"));
        let beta = self.leg_joint(
            leg,
            &format!("{n}_beta"),
            JointType::Revolute,
            BODY_LINK,
            &coxa,
        )?;
        let alpha = self.leg_joint(
            leg,
            &format!("{n}_alpha"),
            JointType::Revolute,
            &coxa,
            &shank,
        )?;
        let foot_joint = self.leg_joint(
            leg,
            &format!("{n}_foot_joint"),
            JointType::Fixed,
            &shank,
            &foot,
        )?;
        Ok([beta, alpha, foot_joint])
    }

    fn leg(&self, leg: Leg) -> Result<LegSpec, UrdfError> {
        let n = leg.name();
        let (coxa, shank, foot) = (format!("{n}_coxa"), format!("{n}_leg"), format!("{n}_foot"));
        let [beta, alpha, foot_joint] = self.leg_joints(leg)?;
        let foot_link = self.link(&foot, "the foot")?;
        let spheres: Vec<(Point3<f64>, f64)> = foot_link
            .collision
            .iter()
            .filter_map(|c| match c.geometry {
                Geometry::Sphere { radius } => Some((point(&c.origin.xyz), radius)),
                _ => None,
            })
            .collect();
        let (centre, foot_radius) = match spheres.as_slice() {
            [one] => *one,
            _ => {
                return Err(UrdfError::FootSphere {
                    file: self.file(),
                    link: foot,
                    found: spheres.len(),
                })
            }
        };
        Ok(LegSpec {
            leg,
            beta: self.revolute(beta)?,
            alpha: self.revolute(alpha)?,
            coxa: self.lumped_mass(&coxa),
            shank: self.lumped_mass(&shank),
            foot_centre: isometry(&foot_joint.origin) * centre,
            foot_radius,
        })
    }

    /// Mass and centre of mass of a link together with everything attached to it through
    /// fixed joints, in the link's frame. The tree is checked, so the walk ends.
    fn lumped_mass(&self, root: &str) -> MassPoint {
        let mut mass = 0.0;
        let mut moment = Vector3::zeros();
        let mut stack = vec![(root, Isometry3::identity())];
        while let Some((name, frame)) = stack.pop() {
            if let Some(link) = self.links.get(name) {
                let m = link.inertial.mass.value;
                mass += m;
                moment += (frame * point(&link.inertial.origin.xyz)).coords * m;
            }
            for joint in self.child_joints.get(name).into_iter().flatten() {
                if joint.joint_type == JointType::Fixed {
                    stack.push((joint.child.link.as_str(), frame * isometry(&joint.origin)));
                }
            }
        }
        let com = if mass > 0.0 {
            Point3::from(moment / mass)
        } else {
            Point3::origin()
        };
        MassPoint { mass, com }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use std::f64::consts::FRAC_PI_2;

    const OCT1B: &str = include_str!("../../../models/oct1b.urdf");

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> urdf_rs::Pose {
        urdf_rs::Pose {
            xyz: urdf_rs::Vec3(xyz),
            rpy: urdf_rs::Vec3(rpy),
        }
    }

    fn close(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn rpy_is_fixed_axis_roll_then_pitch_then_yaw() {
        for &(r, p, y) in &[(0.3, -0.7, 1.9), (-2.0, 0.4, 0.1), (1.0, 1.2, -2.5)] {
            let q = UnitQuaternion::from_euler_angles(r, p, y);
            let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), y)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
            assert!(
                (q.to_rotation_matrix().matrix() - expected.matrix()).norm() < 1e-12,
                "rpy ({r}, {p}, {y})"
            );
        }
        // Concrete: roll 90° about fixed x takes y to z, then yaw 90° about fixed z takes
        // x to y and leaves z alone.
        let iso = isometry(&pose([0.0; 3], [FRAC_PI_2, 0.0, FRAC_PI_2]));
        assert!(close(&(iso * Vector3::x()), &Vector3::y()));
        assert!(close(&(iso * Vector3::y()), &Vector3::z()));
        assert!(close(&(iso * Vector3::z()), &Vector3::x()));
    }

    #[test]
    fn origin_rotates_then_translates() {
        let iso = isometry(&pose([1.0, 2.0, 3.0], [0.0, 0.0, FRAC_PI_2]));
        let p = iso * Point3::new(1.0, 0.0, 0.0);
        assert!((p - Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12, "{p}");
    }

    #[test]
    fn shipped_urdf_converts_with_leg_frames_and_masses() {
        let r = robot_from_str(OCT1B, "oct1b.urdf").unwrap();
        assert_eq!(r.name, "oct1b");
        assert_eq!(r.body_link, "body");
        assert!((r.body.mass - 1.0).abs() < 1e-12);
        assert!(r.body.com.coords.norm() < 1e-12);
        let xs = [0.165, 0.055, -0.055, -0.165];
        for (i, leg) in r.legs.iter().enumerate() {
            assert_eq!(leg.leg, Leg::ALL[i]);
            assert_eq!(leg.beta.name, format!("{}_beta", leg.leg));
            assert_eq!(leg.alpha.name, format!("{}_alpha", leg.leg));
            let side = if leg.leg.is_left() { 1.0 } else { -1.0 };
            let hip = leg.beta.origin.translation.vector;
            assert!(
                close(&hip, &Vector3::new(xs[i % 4], 0.08 * side, 0.0)),
                "{hip}"
            );
            // β = 0: the coxa frame's x points straight out sideways.
            let out = leg.beta.transform(0.0) * Vector3::x();
            assert!(close(&out, &Vector3::new(0.0, side, 0.0)), "{out}");
            assert!((leg.beta.axis.norm() - 1.0).abs() < 1e-12);
            // Leg link plus foot, the foot's COM moved through the fixed joint.
            assert!((leg.shank.mass - 0.09).abs() < 1e-12);
            let com = (leg.shank.com.coords * 0.09 - Vector3::new(0.066236, 0.0, -0.028314) * 0.08)
                / 0.01;
            assert!(close(&com, &Vector3::new(0.09, 0.0, -0.12)), "{com}");
            assert!((leg.coxa.mass - 0.06).abs() < 1e-12);
            assert!((leg.foot_centre - Point3::new(0.09, 0.0, -0.12)).norm() < 1e-12);
            assert_eq!(leg.foot_radius, 0.01);
            assert!((leg.beta.upper - 45f64.to_radians()).abs() < 1e-12);
            assert!((leg.alpha.lower + 20f64.to_radians()).abs() < 1e-12);
            assert_eq!(leg.alpha.effort, 1.5);
            assert_eq!(leg.alpha.velocity, 5.0);
        }
        assert!((r.total_mass() - 2.2).abs() < 1e-9);
    }

    #[test]
    fn feet_sit_below_the_hip_at_table1_down_angle() {
        let r = robot_from_str(OCT1B, "oct1b.urdf").unwrap();
        for leg in &r.legs {
            let hip = leg.beta.origin.translation.vector.z;
            let drop = hip - leg.foot_sole(0.0, (-10f64).to_radians()).z;
            assert!((drop - 0.1438).abs() < 1e-3, "{}: {drop}", leg.leg);
        }
    }

    #[test]
    fn try_from_labels_errors_with_the_robot_name() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        assert!(RobotSpec::try_from(&robot).is_ok());
        robot.joints.retain(|j| j.name != "R3_alpha");
        let e = RobotSpec::try_from(&robot).unwrap_err().to_string();
        assert!(e.contains("oct1b") && e.contains("R3_alpha"), "{e}");
    }

    #[test]
    fn axis_is_normalised() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        for j in &mut robot.joints {
            if j.name == "L2_alpha" {
                j.axis.xyz = urdf_rs::Vec3([0.0, -3.0, 0.0]);
            }
        }
        let r = robot_spec(&robot, "t").unwrap();
        assert!(close(&r.legs[1].alpha.axis, &Vector3::new(0.0, -1.0, 0.0)));
    }

    #[test]
    fn fixed_extras_are_lumped_and_movable_extras_ignored() {
        let extra = r#"
  <link name="imu"><inertial><origin xyz="0 0 0"/><mass value="1.0"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="imu_joint" type="fixed"><origin xyz="0.1 0 0.03"/>
    <parent link="body"/><child link="imu"/></joint>
  <link name="whisker"><inertial><mass value="0.5"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="whisker_joint" type="continuous"><parent link="body"/><child link="whisker"/>
    <axis xyz="0 0 1"/></joint>
  <link name="pad"><inertial><origin xyz="0 0 -0.01"/><mass value="0.02"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="pad_joint" type="fixed"><origin xyz="0 0 0"/>
    <parent link="L1_foot"/><child link="pad"/></joint>
</robot>"#;
        let xml = OCT1B.replace("</robot>", extra);
        let r = robot_from_str(&xml, "t").unwrap();
        // Body: 1.0 kg at the origin and 1.0 kg at (0.1, 0, 0.03); whisker not counted.
        assert!((r.body.mass - 2.0).abs() < 1e-12);
        assert!((r.body.com - Point3::new(0.05, 0.0, 0.015)).norm() < 1e-12);
        // L1 shank: leg 0.08 + foot 0.01 + pad 0.02, the pad 0.01 below the foot centre.
        let l1 = &r.legs[0];
        assert!((l1.shank.mass - 0.11).abs() < 1e-12);
        let expected = (Vector3::new(0.066236, 0.0, -0.028314) * 0.08
            + Vector3::new(0.09, 0.0, -0.12) * 0.01
            + Vector3::new(0.09, 0.0, -0.13) * 0.02)
            / 0.11;
        assert!(close(&l1.shank.com.coords, &expected));
        assert_eq!(r.legs[1].shank.mass, 0.09);
    }

    #[test]
    fn foot_collision_origin_moves_the_foot_centre() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        for link in &mut robot.links {
            if link.name == "R2_foot" {
                link.collision[0].origin.xyz = urdf_rs::Vec3([0.0, 0.0, -0.005]);
            }
        }
        let r = robot_spec(&robot, "t").unwrap();
        assert!((r.legs[5].foot_centre - Point3::new(0.09, 0.0, -0.125)).norm() < 1e-12);
    }

    #[test]
    fn inertia_must_be_positive_definite_and_triangular() {
        let mut robot = urdf_rs::read_from_string(OCT1B).unwrap();
        let set = |robot: &mut urdf_rs::Robot, d: [f64; 3], ixy: f64| {
            for link in &mut robot.links {
                if link.name == "L3_coxa" {
                    let i = &mut link.inertial.inertia;
                    (i.ixx, i.iyy, i.izz, i.ixy) = (d[0], d[1], d[2], ixy);
                }
            }
        };
        set(&mut robot, [1e-5, 1e-5, 3e-5], 0.0);
        let e = robot_spec(&robot, "t").unwrap_err().to_string();
        assert!(e.contains("L3_coxa") && e.contains("triangle"), "{e}");
        set(&mut robot, [1e-5, 1e-5, 1e-5], 2e-5);
        let e = robot_spec(&robot, "t").unwrap_err().to_string();
        assert!(
            e.contains("L3_coxa") && e.contains("positive definite"),
            "{e}"
        );
        set(&mut robot, [1e-5, 1e-5, 2e-5], 0.0);
        assert!(
            robot_spec(&robot, "t").is_ok(),
            "a flat plate is on the bound"
        );
    }

    #[test]
    fn parse_errors_point_at_the_element() {
        let cases = [
            (
                "<mass value=\"0.08\"/>",
                "<mass value=\"0,08\"/>",
                "link `L1_leg`",
            ),
            ("<parent link=\"L1_leg\"/>", "", "joint `L1_foot_joint`"),
            ("xyz=\"0.03 0 0\"", "xyz=\"0.03 0\"", "joint `L1_alpha`"),
            ("type=\"fixed\"", "type=\"welded\"", "joint `L1_foot_joint`"),
        ];
        for (from, to, element) in cases {
            let xml = OCT1B.replacen(from, to, 1);
            let e = robot_from_str(&xml, "f.urdf").unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("f.urdf: not a valid URDF (in {element}): ")),
                "{e}"
            );
        }
        // An unclosed element is found too: it is the one that fails alone.
        let e = robot_from_str("<robot><link name=\"a\"></robot>", "g").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("g: not a valid URDF (in link `a`): "),
            "{e}"
        );
        // Nothing to point at: urdf_rs's message alone.
        for text in ["", "not xml", "<robot"] {
            let e = robot_from_str(text, "h").unwrap_err();
            assert!(e.to_string().starts_with("h: not a valid URDF: "), "{e}");
        }
    }

    #[test]
    fn scanner_finds_top_level_elements_only() {
        let xml = r#"<?xml version="1.0"?>
<!-- <link name="commented"/> -->
<robot name="r">
  <link name="a" note='x > y'><visual><material name="m"/></visual></link>
  <transmission name="t"><joint name="inner"/></transmission>
  <joint name="j" type="fixed"/>
</robot>"#;
        let found: Vec<(&str, Option<&str>)> = top_level_elements(xml)
            .into_iter()
            .map(|(tag, text)| (tag, attribute(text, "name")))
            .collect();
        assert_eq!(
            found,
            [
                ("link", Some("a")),
                ("transmission", Some("t")),
                ("joint", Some("j"))
            ]
        );
        assert_eq!(
            attribute("<joint xname=\"no\" name = 'yes'>", "name"),
            Some("yes")
        );
        // Truncated input ends the scan without panicking.
        assert!(top_level_elements("<robot><link name=\"a").is_empty());
    }

    #[test]
    fn all_error_messages_start_with_the_file() {
        let broken = OCT1B.replace("<link name=\"body\">", "<link name=\"hull\">");
        let e = robot_from_str(&broken, "here.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("here.urdf: "), "{e}");
    }
}
