//! [`UrdfError`]: why a URDF was rejected, naming the file (or label) and the link,
//! joint or field at fault.

use crate::action::Leg;

/// Why a URDF was rejected. `file` is the path or label the URDF was read from.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    /// The OS error is in the message, not also the `source` (printed with its chain it
    /// would appear twice).
    #[error("{file}: cannot read the URDF: {error}")]
    Read { file: String, error: std::io::Error },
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
    /// A collision geometry the physics model cannot load: rapier3d-urdf loads meshes
    /// only with its mesh-file feature, which gaitlab does not build, and a mesh it
    /// skipped would leave the link without contacts (docs/limits.md).
    #[error(
        "{file}: link `{link}`: <collision> {index} is a <mesh> ({filename}); collision meshes are not loaded (docs/limits.md): give a <box>, <cylinder>, <capsule> or <sphere>"
    )]
    CollisionMesh {
        file: String,
        link: String,
        index: usize,
        filename: String,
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

/// ` (in …)` in a parse error's message, when the failing element is known.
fn in_element(element: &Option<String>) -> String {
    match element {
        Some(e) => format!(" (in {e})"),
        None => String::new(),
    }
}
