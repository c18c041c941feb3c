//! The parsed robot indexed by name ([`Model`]) and the checks of its structure: unique
//! names, existing links, one parent joint per link, one tree rooted at `body`, and the
//! β, α and foot joints of every leg.

use std::collections::{HashMap, HashSet, VecDeque};

use urdf_rs::{Joint, JointType, Link};

use super::error::UrdfError;
use crate::action::Leg;

/// Name of the root link, the body of OCT1-b.
pub(crate) const BODY_LINK: &str = "body";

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

/// The parsed robot indexed by name, with the file label for errors.
pub(crate) struct Model<'a> {
    file: &'a str,
    robot: &'a urdf_rs::Robot,
    pub(crate) links: HashMap<&'a str, &'a Link>,
    joints: HashMap<&'a str, &'a Joint>,
    /// For each child link, the joint that attaches it to its parent.
    parent_joint: HashMap<&'a str, &'a Joint>,
    /// For each link, the joints of which it is the parent, in file order.
    pub(crate) child_joints: HashMap<&'a str, Vec<&'a Joint>>,
}

impl<'a> Model<'a> {
    /// Index names; reject duplicates, dangling link references and double parents.
    pub(crate) fn new(robot: &'a urdf_rs::Robot, file: &'a str) -> Result<Self, UrdfError> {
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

    /// The file label, for an error.
    pub(crate) fn file(&self) -> String {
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
    pub(crate) fn check_root(&self) -> Result<(), UrdfError> {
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
    pub(crate) fn check_connected(&self) -> Result<(), UrdfError> {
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

    /// The named link, which must exist.
    pub(crate) fn link(&self, name: &str, wanted: &'static str) -> Result<&'a Link, UrdfError> {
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
    pub(crate) fn leg_joints(&self, leg: Leg) -> Result<[&'a Joint; 3], UrdfError> {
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
}
