//! Frames recorded within moves, for the 3D replay (docs/replay.md): what the robot's
//! links, feet and support polygon looked like every few physics steps, and the
//! geometry to draw the links with, taken from the URDF the model was built from.
//!
//! Recording is off by default ([`crate::PhysicsModel::record_frames`]); when off, the
//! only cost is one test of an `Option` per physics step. A frame is taken every
//! `every` steps counted from the start of each command (and of each reset), plus one
//! with the state a command ends in: counting from the command's start makes the
//! frames of a fall that is replayed from its record (see `Body::execute` in
//! `model.rs`) the same as if it had been simulated again.

use nalgebra::{Isometry3, UnitQuaternion};
use rapier3d_urdf::urdf_rs;
use serde::Serialize;

use gaitlab_core::action::N_LEGS;
use gaitlab_core::urdf::isometry;

/// A link's pose in the world frame: position (m) and unit quaternion, as
/// `[x, y, z, qx, qy, qz, qw]`. f32: the replay draws it, nothing is computed from it.
pub type LinkPose = [f32; 7];

/// The robot at one physics step.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Physics steps since the last reset began.
    pub step: u64,
    /// Simulated time since the last reset began, s (`step × dt`).
    pub time: f64,
    /// Index (from 0, since the reset) of the command being executed; `None` while the
    /// robot settles after the reset.
    pub command: Option<usize>,
    /// The pose of every link, in [`crate::PhysicsModel::link_geometry`] order.
    pub links: Vec<LinkPose>,
    /// Which feet touch the ground (real contacts), leg order.
    pub contacts: [bool; N_LEGS],
    /// The whole-robot centre of mass projected on the ground (x, y), m.
    pub com: [f32; 2],
    /// The support polygon of the feet in contact (x, y, counter-clockwise; fewer than
    /// three corners when they span none), m: `gaitlab_core::stability::support_polygon`
    /// of the foot-sphere centres, as the stability test uses.
    pub support: Vec<[f32; 2]>,
}

/// A drawable shape of a link, in the link's frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Shape {
    /// Full edge lengths along the shape's x, y, z, m.
    Box {
        size: [f64; 3],
    },
    /// Along the shape's z axis (URDF convention), m.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// Along the shape's z axis; `length` without the end caps, m.
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
}

/// One shape and where it sits in its link's frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlacedShape {
    #[serde(flatten)]
    pub shape: Shape,
    /// `[x, y, z, qx, qy, qz, qw]` in the link frame (the URDF `<origin>`).
    pub origin: [f64; 7],
}

/// A link of the simulated robot and what to draw it with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkGeometry {
    /// The URDF link's name.
    pub name: String,
    /// Its `<visual>` shapes, or its `<collision>` shapes when it has no visual; fixed
    /// leaves (the feet) merged into their parents as the simulation merges them
    /// (`urdf_prep`). Meshes are left out (OCT1-b has none; the physics refuses a
    /// collision mesh anyway, docs/limits.md).
    pub shapes: Vec<PlacedShape>,
}

/// The geometry of every link of `links` (URDF link indices, in the simulation's link
/// order).
pub(crate) fn link_geometry(urdf: &urdf_rs::Robot, links: &[usize]) -> Vec<LinkGeometry> {
    links
        .iter()
        .map(|&i| {
            let link = &urdf.links[i];
            let visual: Vec<_> = link
                .visual
                .iter()
                .filter_map(|v| placed(&v.geometry, &v.origin))
                .collect();
            let shapes = if visual.is_empty() {
                link.collision
                    .iter()
                    .filter_map(|c| placed(&c.geometry, &c.origin))
                    .collect()
            } else {
                visual
            };
            LinkGeometry {
                name: link.name.clone(),
                shapes,
            }
        })
        .collect()
}

fn placed(g: &urdf_rs::Geometry, origin: &urdf_rs::Pose) -> Option<PlacedShape> {
    let shape = match g {
        urdf_rs::Geometry::Box { size } => Shape::Box { size: size.0 },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { .. } => return None,
    };
    Some(PlacedShape {
        shape,
        origin: pose7(&isometry(origin)),
    })
}

fn pose7(iso: &Isometry3<f64>) -> [f64; 7] {
    let t = iso.translation.vector;
    let q: &UnitQuaternion<f64> = &iso.rotation;
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// The recording state of a model.
#[derive(Clone, Debug)]
pub(crate) struct Recording {
    /// A frame every this many physics steps (≥ 1).
    pub(crate) every: u64,
    /// The step the present command (or reset) began at: frames are counted from it.
    pub(crate) origin: u64,
    /// The command being executed (`Frame::command`).
    pub(crate) command: Option<usize>,
    pub(crate) frames: Vec<Frame>,
}

impl Recording {
    pub(crate) fn new(every: u64) -> Self {
        Recording {
            every: every.max(1),
            origin: 0,
            command: None,
            frames: Vec::new(),
        }
    }

    /// Whether the frame schedule takes a frame at `step`.
    pub(crate) fn due(&self, step: u64) -> bool {
        step >= self.origin && (step - self.origin) % self.every == 0
    }

    /// Whether the last frame already shows `step` of the present command.
    pub(crate) fn has(&self, step: u64) -> bool {
        self.frames
            .last()
            .is_some_and(|f| f.step == step && f.command == self.command)
    }
}
