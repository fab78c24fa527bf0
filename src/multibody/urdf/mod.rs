//! Building a [`Model`] from URDF.
//!
//! The dynamics elements are read with roxmltree (the `xml` module): nothing that
//! dynamics does not read can fail a load, and every error names the file,
//! the line and the column. The tree is built exactly as Pinocchio's URDF
//! parser does: depth-first from the root link, the child joints of each
//! link in alphabetical order of their names (urdfdom's order), fixed joints
//! merged into their parent body, a `JOINT` frame per joint and a `BODY`
//! frame per link with the URDF names.
//!
//! What Pinocchio loads, this loads, with a [`UrdfWarning`] for what is
//! physically odd or not modelled: a mimic joint (loaded as an independent
//! joint, Pinocchio's default), a revolute or prismatic joint without
//! `<limit>` (unbounded), a moving body without mass, an inertia that is not
//! positive definite. Each is reported once, naming the link or joint;
//! [`Urdf::strict`] turns them into an error.

mod xml;

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::joint::JointKind;
use super::model::{FrameKind, Model};
use crate::spatial::{Inertia, Se3};
pub use xml::Pos;
use xml::{JointType, Origin};

/// How the root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootJoint {
    /// The root link is fixed to the world.
    Fixed,
    /// A free-flyer joint `root_joint` (nq 7, nv 6) carries the root link.
    FreeFlyer,
}

/// `:line:column` of an optional place.
fn place(p: &Option<Pos>) -> String {
    match p {
        Some(p) => format!(":{}:{}", p.line, p.column),
        None => String::new(),
    }
}

/// A URDF that cannot be loaded; every message names the file and, where
/// known, the line and column and the offending link or joint.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    /// The file cannot be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a URDF (XML or schema error).
    #[error("{file}{}: not a valid URDF: {message}", place(.at))]
    Parse {
        /// The file.
        file: String,
        /// Where.
        at: Option<Pos>,
        /// What is wrong.
        message: String,
    },
    /// A semantic error.
    #[error("{file}{}: {message}", place(.at))]
    Invalid {
        /// The file.
        file: String,
        /// Where.
        at: Option<Pos>,
        /// What is wrong, naming the link or joint.
        message: String,
    },
    /// Warnings refused by [`Urdf::strict`].
    #[error("{file}: {} warning(s), refused as errors: {}", .warnings.len(), list(.warnings))]
    Strict {
        /// The file.
        file: String,
        /// The warnings.
        warnings: Vec<UrdfWarning>,
    },
}

fn list(w: &[UrdfWarning]) -> String {
    w.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("; ")
}

/// Something physically odd or not modelled in a URDF that loads.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfWarning {
    /// Where.
    pub at: Pos,
    /// What, naming the link or joint.
    pub message: String,
}

impl std::fmt::Display for UrdfWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.at.line, self.at.column, self.message)
    }
}

/// A loaded URDF: the model and the warnings of its file.
#[derive(Debug)]
pub struct Urdf {
    /// The model.
    pub model: Model,
    /// The warnings, in file order.
    pub warnings: Vec<UrdfWarning>,
    file: String,
}

impl Urdf {
    /// The model, or [`UrdfError::Strict`] if the file had warnings.
    pub fn strict(self) -> Result<Model, UrdfError> {
        if self.warnings.is_empty() {
            Ok(self.model)
        } else {
            Err(UrdfError::Strict {
                file: self.file,
                warnings: self.warnings,
            })
        }
    }

    /// The warnings as `file:line:column: message` lines.
    pub fn warning_lines(&self) -> impl Iterator<Item = String> + '_ {
        self.warnings.iter().map(|w| format!("{}:{w}", self.file))
    }
}

/// Loads a URDF file, with its warnings.
pub fn read_urdf_file(path: impl AsRef<Path>, root: RootJoint) -> Result<Urdf, UrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
        file: file.clone(),
        source,
    })?;
    read_urdf_str_named(&text, root, &file)
}

/// Loads a URDF text (`file` names it in messages), with its warnings.
pub fn read_urdf_str_named(text: &str, root: RootJoint, file: &str) -> Result<Urdf, UrdfError> {
    let robot = xml::read(text).map_err(|e| UrdfError::Parse {
        file: file.to_string(),
        at: e.at,
        message: e.message,
    })?;
    let mut b = Builder {
        file,
        robot: &robot,
        warnings: Vec::new(),
    };
    let model = b.build(root)?;
    let mut warnings = b.warnings;
    warnings.sort_by_key(|w| (w.at.line, w.at.column));
    warnings.dedup();
    Ok(Urdf {
        model,
        warnings,
        file: file.to_string(),
    })
}

/// Loads a URDF file (its warnings dropped: [`read_urdf_file`] has them).
pub fn from_urdf_file(path: impl AsRef<Path>, root: RootJoint) -> Result<Model, UrdfError> {
    read_urdf_file(path, root).map(|u| u.model)
}

/// Loads a URDF from a string (its warnings dropped).
pub fn from_urdf_str(text: &str, root: RootJoint) -> Result<Model, UrdfError> {
    read_urdf_str_named(text, root, "<string>").map(|u| u.model)
}

struct Builder<'a> {
    file: &'a str,
    robot: &'a xml::Robot,
    warnings: Vec<UrdfWarning>,
}

impl Builder<'_> {
    fn err(&self, at: Pos, message: String) -> UrdfError {
        UrdfError::Invalid {
            file: self.file.to_string(),
            at: Some(at),
            message,
        }
    }

    fn warn(&mut self, at: Pos, message: String) {
        self.warnings.push(UrdfWarning { at, message });
    }

    fn build(&mut self, root: RootJoint) -> Result<Model, UrdfError> {
        let r = self.robot;
        if r.links.is_empty() {
            return Err(UrdfError::Invalid {
                file: self.file.to_string(),
                at: None,
                message: "the robot has no link".into(),
            });
        }
        let mut link_index = HashMap::new();
        for (i, l) in r.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(self.err(l.at, format!("link `{}` is defined twice", l.name)));
            }
        }
        let mut joint_names = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; r.links.len()];
        let mut children: Vec<Vec<(usize, usize)>> = vec![Vec::new(); r.links.len()];
        for (ji, j) in r.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                return Err(self.err(j.at, format!("joint `{}` is defined twice", j.name)));
            }
            let p = *link_index.get(j.parent.as_str()).ok_or_else(|| {
                self.err(
                    j.at,
                    format!(
                        "joint `{}` names parent link `{}`, which is not defined",
                        j.name, j.parent
                    ),
                )
            })?;
            let c = *link_index.get(j.child.as_str()).ok_or_else(|| {
                self.err(
                    j.at,
                    format!(
                        "joint `{}` names child link `{}`, which is not defined",
                        j.name, j.child
                    ),
                )
            })?;
            if let Some(other) = parent_of[c] {
                return Err(self.err(
                    j.at,
                    format!(
                        "link `{}` is the child of two joints, `{}` and `{}`",
                        j.child, r.joints[other].name, j.name
                    ),
                ));
            }
            parent_of[c] = Some(ji);
            children[p].push((ji, c));
        }
        let roots: Vec<usize> = (0..r.links.len()).filter(|&i| parent_of[i].is_none()).collect();
        let root_link = match roots.as_slice() {
            [one] => *one,
            [] => {
                return Err(self.err(
                    r.joints[0].at,
                    "the joints form a cycle: every link has a parent".into(),
                ))
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&i| r.links[i].name.as_str()).collect();
                return Err(self.err(
                    r.links[many[1]].at,
                    format!(
                        "the robot has several root links ({}); a URDF must be one tree",
                        names.join(", ")
                    ),
                ));
            }
        };
        for ch in children.iter_mut() {
            ch.sort_by(|a, b| r.joints[a.0].name.cmp(&r.joints[b.0].name));
        }

        let mut model = Model::new(&r.name);
        let root_inertia = self.link_inertia(root_link)?;
        let root_joint = match root {
            RootJoint::FreeFlyer => {
                let j = model.add_joint("root_joint", JointKind::FreeFlyer, 0, Se3::identity());
                model.add_frame("root_joint", j, Se3::identity(), FrameKind::Joint);
                j
            }
            RootJoint::Fixed => 0,
        };
        model.add_frame(&r.links[root_link].name, root_joint, Se3::identity(), FrameKind::Body);
        model.inertias[root_joint] = model.inertias[root_joint].add(&root_inertia);
        let mut visited = 1;
        // The joint (URDF index) that makes each model joint, for warnings.
        let mut made_by: Vec<Option<usize>> = vec![None; model.joints.len()];
        self.visit(
            &mut model,
            &children,
            root_link,
            root_joint,
            Se3::identity(),
            &mut visited,
            &mut made_by,
        )?;
        if visited != r.links.len() {
            let unreached: Vec<&str> = (0..r.links.len())
                .filter(|&i| i != root_link && !reachable(&children, root_link, i))
                .map(|i| r.links[i].name.as_str())
                .collect();
            let first = (0..r.links.len())
                .find(|&i| i != root_link && !reachable(&children, root_link, i))
                .map_or(r.links[0].at, |i| r.links[i].at);
            return Err(self.err(
                first,
                format!("the joints form a cycle through link(s) {}", unreached.join(", ")),
            ));
        }
        for (ji, j) in model.joints.iter().enumerate().skip(1) {
            if model.inertias[ji].mass <= 0.0 && !matches!(j.kind, JointKind::FreeFlyer) {
                let at = made_by[ji].map_or(r.links[root_link].at, |u| r.joints[u].at);
                self.warn(
                    at,
                    format!(
                        "the body moved by joint `{}` has no mass (its link has no <inertial>, and no massive link is \
                         fixed to it): dynamics through it needs the bodies beyond it to have mass",
                        j.name
                    ),
                );
            }
        }
        if root == RootJoint::FreeFlyer && model.inertias[root_joint].mass <= 0.0 {
            let at = r.links[root_link].at;
            self.warn(
                at,
                format!(
                    "the root link `{}` of a floating-base robot has no mass (no <inertial>, and no massive link is \
                     fixed to it)",
                    r.links[root_link].name
                ),
            );
        }
        Ok(model)
    }

    /// Depth-first: the child joints of `link`, which is attached to joint
    /// `parent_joint` at `body_placement`.
    #[allow(clippy::too_many_arguments)]
    fn visit(
        &mut self,
        model: &mut Model,
        children: &[Vec<(usize, usize)>],
        link: usize,
        parent_joint: usize,
        body_placement: Se3<f64>,
        visited: &mut usize,
        made_by: &mut Vec<Option<usize>>,
    ) -> Result<(), UrdfError> {
        let robot = self.robot;
        for &(ji, child) in &children[link] {
            let j = &robot.joints[ji];
            *visited += 1;
            if *visited > robot.links.len() {
                return Err(self.err(j.at, format!("the joints form a cycle through joint `{}`", j.name)));
            }
            match &j.mimic {
                Some(m) if j.kind == JointType::Fixed => self.warn(
                    j.at,
                    format!(
                        "joint `{}` is fixed: its <mimic> of `{}` is ignored, as Pinocchio does",
                        j.name, m.joint
                    ),
                ),
                Some(m) => self.warn(
                    j.at,
                    format!(
                        "joint `{}` mimics `{}` (×{} + {}): loaded as an independent joint, as Pinocchio does by default",
                        j.name, m.joint, m.multiplier, m.offset
                    ),
                ),
                None => {}
            }
            let origin = self.pose(&j.origin, j.at, &format!("joint `{}`", j.name))?;
            let placement = body_placement.compose(&origin);
            let inertia = self.link_inertia(child)?;
            let kind = match j.kind {
                JointType::Fixed => None,
                JointType::Revolute => Some(JointKind::Revolute { axis: self.axis(j)? }),
                JointType::Continuous => Some(JointKind::RevoluteUnbounded { axis: self.axis(j)? }),
                JointType::Prismatic => Some(JointKind::Prismatic { axis: self.axis(j)? }),
                JointType::Floating => Some(JointKind::FreeFlyer),
                JointType::Planar => {
                    // Pinocchio's planar joint moves in the xy-plane of the
                    // joint frame, whatever the URDF's axis says.
                    let a = self.axis(j)?;
                    if a != Vector3::z() {
                        self.warn(
                            j.axis_at,
                            format!(
                                "planar joint `{}` has axis {:?}: Pinocchio's planar joint (and ours) moves in the \
                                 xy-plane of the joint frame, normal z, whatever the axis",
                                j.name, j.axis
                            ),
                        );
                    }
                    Some(JointKind::Planar)
                }
            };
            let child_name = &robot.links[child].name;
            match kind {
                None => {
                    model.add_frame(&j.name, parent_joint, placement, FrameKind::FixedJoint);
                    model.add_frame(child_name, parent_joint, placement, FrameKind::Body);
                    model.inertias[parent_joint] = model.inertias[parent_joint].add(&inertia.act(&placement));
                    self.visit(model, children, child, parent_joint, placement, visited, made_by)?;
                }
                Some(kind) => {
                    let id = model.add_joint(&j.name, kind, parent_joint, placement);
                    made_by.push(Some(ji));
                    self.limits(model, id, j)?;
                    model.add_frame(&j.name, id, Se3::identity(), FrameKind::Joint);
                    model.add_frame(child_name, id, Se3::identity(), FrameKind::Body);
                    model.inertias[id] = model.inertias[id].add(&inertia);
                    self.visit(model, children, child, id, Se3::identity(), visited, made_by)?;
                }
            }
        }
        Ok(())
    }

    /// Position, effort and velocity limits: Pinocchio's, `±∞` where the
    /// URDF gives none (a revolute or prismatic joint without `<limit>` is
    /// unbounded, with a warning).
    fn limits(&mut self, model: &mut Model, id: usize, j: &xml::Joint) -> Result<(), UrdfError> {
        let Some(l) = &j.limit else {
            if j.kind != JointType::Continuous {
                self.warn(
                    j.at,
                    format!("joint `{}` ({}) has no <limit>: unbounded", j.name, j.kind.word()),
                );
            }
            return Ok(());
        };
        let joint = &mut model.joints[id];
        if let Some(e) = l.effort {
            joint.effort = vec![e];
        }
        if let Some(v) = l.velocity {
            joint.velocity = vec![v];
        }
        if j.kind == JointType::Continuous {
            return Ok(());
        }
        if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
            return Err(self.err(
                l.at,
                format!(
                    "joint `{}`: lower limit {} is above upper limit {}",
                    j.name, l.lower, l.upper
                ),
            ));
        }
        joint.lower = vec![l.lower];
        joint.upper = vec![l.upper];
        Ok(())
    }

    fn axis(&self, j: &xml::Joint) -> Result<Vector3<f64>, UrdfError> {
        let a = Vector3::from_column_slice(&j.axis);
        let n = a.norm();
        if !n.is_finite() || n < 1e-12 {
            return Err(self.err(
                j.axis_at,
                format!("joint `{}` has a zero or non-finite axis {:?}", j.name, j.axis),
            ));
        }
        Ok(a / n)
    }

    fn pose(&self, p: &Origin, at: Pos, what: &str) -> Result<Se3<f64>, UrdfError> {
        if p.xyz.iter().chain(p.rpy.iter()).any(|v| !v.is_finite()) {
            return Err(self.err(at, format!("{what} has a non-finite origin")));
        }
        Ok(Se3::from_rpy_xyz(p.rpy, p.xyz))
    }

    /// The link's inertia in the link frame (zero without `<inertial>`).
    fn link_inertia(&mut self, link: usize) -> Result<Inertia<f64>, UrdfError> {
        let l = &self.robot.links[link];
        let Some(i) = &l.inertial else {
            return Ok(Inertia::zero());
        };
        let what = format!("link `{}`", l.name);
        let origin = self.pose(&i.origin, i.at, &what)?;
        let m = i.mass;
        let [ixx, ixy, ixz, iyy, iyz, izz] = i.inertia;
        if std::iter::once(m).chain(i.inertia).any(|v| !v.is_finite()) {
            return Err(self.err(i.at, format!("{what} has a non-finite mass or inertia")));
        }
        if m < 0.0 {
            return Err(self.err(i.at, format!("{what} has a negative mass {m}")));
        }
        let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let zero = ixx == 0.0 && iyy == 0.0 && izz == 0.0 && ixy == 0.0 && ixz == 0.0 && iyz == 0.0;
        if !zero && m > 0.0 && ic.symmetric_eigenvalues().iter().any(|&e| e < 0.0) {
            let at = i.at;
            self.warn(
                at,
                format!(
                    "{what} has an inertia that is not positive semi-definite (ixx {ixx}, iyy {iyy}, izz {izz}, \
                     ixy {ixy}, ixz {ixz}, iyz {iyz}): physically impossible, loaded as written"
                ),
            );
        }
        let r = origin.rotation;
        Ok(Inertia::new(m, origin.translation, r * ic * r.transpose()))
    }
}

/// Whether link `to` is below link `from`.
fn reachable(children: &[Vec<(usize, usize)>], from: usize, to: usize) -> bool {
    let mut stack = vec![from];
    let mut seen = vec![false; children.len()];
    while let Some(l) = stack.pop() {
        if l == to {
            return true;
        }
        if std::mem::replace(&mut seen[l], true) {
            continue;
        }
        stack.extend(children[l].iter().map(|&(_, c)| c));
    }
    false
}
