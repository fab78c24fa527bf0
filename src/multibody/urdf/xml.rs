//! The elements of a URDF that dynamics reads, with their places in the
//! file, read with roxmltree: `<robot name>`, its `<link>`s (name and
//! `<inertial>`: origin, mass, inertia) and `<joint>`s (name, type, origin,
//! parent, child, axis, limit, mimic). Nothing else is read — visual and
//! collision geometry, materials, Gazebo and transmission tags, unknown
//! elements — so nothing else can fail a load. As urdfdom does, an absent
//! `<origin>` is the identity, an absent `xyz` or `rpy` zero, an absent
//! `<axis>` `1 0 0`, and of repeated elements the first counts.

use roxmltree::{Document, Node};

/// A place in the file: 1-based line and column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pos {
    /// The line.
    pub line: u32,
    /// The column.
    pub column: u32,
}

/// Why the text is not a URDF, and where.
#[derive(Debug)]
pub(super) struct ReadError {
    pub at: Option<Pos>,
    pub message: String,
}

pub(super) struct Robot {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
}

pub(super) struct Link {
    pub name: String,
    pub at: Pos,
    pub inertial: Option<Inertial>,
}

pub(super) struct Inertial {
    pub at: Pos,
    pub origin: Origin,
    pub mass: f64,
    /// `ixx, ixy, ixz, iyy, iyz, izz`.
    pub inertia: [f64; 6],
}

#[derive(Clone, Copy)]
pub(super) struct Origin {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
}

impl JointType {
    pub fn word(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Floating => "floating",
            JointType::Planar => "planar",
        }
    }
}

pub(super) struct Joint {
    pub name: String,
    pub at: Pos,
    pub kind: JointType,
    pub origin: Origin,
    pub parent: String,
    pub child: String,
    pub axis: [f64; 3],
    pub axis_at: Pos,
    pub limit: Option<Limit>,
    pub mimic: Option<Mimic>,
}

/// `<limit>`: absent `lower`, `upper` are 0 (urdfdom's defaults), absent
/// `effort`, `velocity` are `None`.
pub(super) struct Limit {
    pub at: Pos,
    pub lower: f64,
    pub upper: f64,
    pub effort: Option<f64>,
    pub velocity: Option<f64>,
}

pub(super) struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

fn pos(doc: &Document, n: Node) -> Pos {
    let p = doc.text_pos_at(n.range().start);
    Pos {
        line: p.row,
        column: p.col,
    }
}

struct Reader<'a, 'input> {
    doc: &'a Document<'input>,
}

impl<'a, 'input> Reader<'a, 'input> {
    fn err(&self, n: Node, message: String) -> ReadError {
        ReadError {
            at: Some(pos(self.doc, n)),
            message,
        }
    }

    fn attr(&self, n: Node<'a, 'input>, what: &str, name: &str) -> Result<&'a str, ReadError> {
        n.attribute(name).ok_or_else(|| {
            self.err(
                n,
                format!("{what}: <{}> has no `{name}` attribute", n.tag_name().name()),
            )
        })
    }

    fn number(&self, n: Node, what: &str, name: &str, text: &str) -> Result<f64, ReadError> {
        text.trim().parse::<f64>().map_err(|_| {
            self.err(
                n,
                format!("{what}: <{}> `{name}` is `{text}`, not a number", n.tag_name().name()),
            )
        })
    }

    fn opt_number(&self, n: Node, what: &str, name: &str) -> Result<Option<f64>, ReadError> {
        n.attribute(name).map(|t| self.number(n, what, name, t)).transpose()
    }

    fn vec3(&self, n: Node, what: &str, name: &str, default: [f64; 3]) -> Result<[f64; 3], ReadError> {
        let Some(text) = n.attribute(name) else {
            return Ok(default);
        };
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.err(
                n,
                format!(
                    "{what}: <{}> `{name}` is `{text}`, not three numbers",
                    n.tag_name().name()
                ),
            ));
        }
        let mut v = [0.0; 3];
        for (vi, p) in v.iter_mut().zip(parts) {
            *vi = self.number(n, what, name, p)?;
        }
        Ok(v)
    }

    fn child(n: Node<'a, 'input>, tag: &str) -> Option<Node<'a, 'input>> {
        n.children().find(|c| c.is_element() && c.tag_name().name() == tag)
    }

    fn origin(&self, n: Node<'a, 'input>, what: &str) -> Result<Origin, ReadError> {
        match Self::child(n, "origin") {
            None => Ok(Origin {
                xyz: [0.0; 3],
                rpy: [0.0; 3],
            }),
            Some(o) => Ok(Origin {
                xyz: self.vec3(o, what, "xyz", [0.0; 3])?,
                rpy: self.vec3(o, what, "rpy", [0.0; 3])?,
            }),
        }
    }

    fn link(&self, n: Node<'a, 'input>) -> Result<Link, ReadError> {
        let name = self.attr(n, "a link", "name")?.to_string();
        let what = format!("link `{name}`");
        let inertial = match Self::child(n, "inertial") {
            None => None,
            Some(i) => {
                let origin = self.origin(i, &what)?;
                let m =
                    Self::child(i, "mass").ok_or_else(|| self.err(i, format!("{what}: <inertial> has no <mass>")))?;
                let mass = self.number(m, &what, "value", self.attr(m, &what, "value")?)?;
                let t = Self::child(i, "inertia")
                    .ok_or_else(|| self.err(i, format!("{what}: <inertial> has no <inertia>")))?;
                let mut inertia = [0.0; 6];
                for (v, k) in inertia.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
                    *v = self.number(t, &what, k, self.attr(t, &what, k)?)?;
                }
                Some(Inertial {
                    at: pos(self.doc, i),
                    origin,
                    mass,
                    inertia,
                })
            }
        };
        Ok(Link {
            name,
            at: pos(self.doc, n),
            inertial,
        })
    }

    fn joint(&self, n: Node<'a, 'input>) -> Result<Joint, ReadError> {
        let name = self.attr(n, "a joint", "name")?.to_string();
        let what = format!("joint `{name}`");
        let type_text = self.attr(n, &what, "type")?;
        let kind = match type_text {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            "floating" => JointType::Floating,
            "planar" => JointType::Planar,
            other => {
                return Err(self.err(
                    n,
                    format!(
                        "{what} has type `{other}`; a URDF joint is revolute, continuous, prismatic, fixed, floating or planar"
                    ),
                ))
            }
        };
        let link_of = |tag: &str| -> Result<String, ReadError> {
            let e = Self::child(n, tag).ok_or_else(|| self.err(n, format!("{what} has no <{tag}>")))?;
            Ok(self.attr(e, &what, "link")?.to_string())
        };
        let (parent, child) = (link_of("parent")?, link_of("child")?);
        let (axis, axis_at) = match Self::child(n, "axis") {
            Some(a) => (self.vec3(a, &what, "xyz", [1.0, 0.0, 0.0])?, pos(self.doc, a)),
            None => ([1.0, 0.0, 0.0], pos(self.doc, n)),
        };
        let limit = match Self::child(n, "limit") {
            None => None,
            Some(l) => Some(Limit {
                at: pos(self.doc, l),
                lower: self.opt_number(l, &what, "lower")?.unwrap_or(0.0),
                upper: self.opt_number(l, &what, "upper")?.unwrap_or(0.0),
                effort: self.opt_number(l, &what, "effort")?,
                velocity: self.opt_number(l, &what, "velocity")?,
            }),
        };
        let mimic = match Self::child(n, "mimic") {
            None => None,
            Some(m) => Some(Mimic {
                joint: self.attr(m, &what, "joint")?.to_string(),
                multiplier: self.opt_number(m, &what, "multiplier")?.unwrap_or(1.0),
                offset: self.opt_number(m, &what, "offset")?.unwrap_or(0.0),
            }),
        };
        Ok(Joint {
            name,
            at: pos(self.doc, n),
            kind,
            origin: self.origin(n, &what)?,
            parent,
            child,
            axis,
            axis_at,
            limit,
            mimic,
        })
    }
}

/// Reads the dynamics elements of a URDF text.
pub(super) fn read(text: &str) -> Result<Robot, ReadError> {
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        ReadError {
            at: Some(Pos {
                line: p.row,
                column: p.col,
            }),
            message: e.to_string(),
        }
    })?;
    let r = Reader { doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(r.err(
            root,
            format!("the root element is <{}>, not <robot>", root.tag_name().name()),
        ));
    }
    let mut robot = Robot {
        name: root.attribute("name").unwrap_or("").to_string(),
        links: Vec::new(),
        joints: Vec::new(),
    };
    for n in root.children().filter(|c| c.is_element()) {
        match n.tag_name().name() {
            "link" => robot.links.push(r.link(n)?),
            "joint" => robot.joints.push(r.joint(n)?),
            _ => {}
        }
    }
    Ok(robot)
}
