//! How a robot is drawn: primitive shapes fixed to its bodies.
//!
//! A body is a joint of the model (0: the world) and everything rigidly
//! attached to it. A link's shapes are its URDF `<visual>` boxes, cylinders,
//! spheres and capsules (its `<collision>` ones if it has no drawable visual;
//! meshes are not drawn), placed at the link's frame composed with the
//! element's origin. A body none of whose links has a drawable shape is drawn
//! as sticks and joints: a ball at the joint, a rod to each child joint and
//! to each frame further on the body (a foot), and, for a floating base, a
//! flat box spanning the joints it carries.

use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{json, Value};

use crate::multibody::algorithms::{forward_kinematics, update_frame_placements};
use crate::multibody::{Data, FrameKind, Model};
use crate::spatial::Se3;

/// A primitive shape in its body's frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Full extents along the shape's axes.
    Box {
        size: [f64; 3],
    },
    /// Along the shape's z axis, centred.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A cylinder of `length` along z with half-spheres at its ends.
    Capsule {
        radius: f64,
        length: f64,
    },
}

/// A shape placed on a body, with its colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    pub shape: Shape,
    /// In the body's (joint's) frame.
    pub at: Se3<f64>,
    pub color: [f64; 3],
}

/// The drawing of a robot.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The shapes of each body (index: joint; 0 is the world).
    pub bodies: Vec<Vec<Placed>>,
    /// Whether the shapes came from the URDF's geometry (else sticks only).
    pub from_urdf: bool,
    /// The stick radius: 2 % of the robot's extent at its neutral configuration.
    pub radius: f64,
}

const STICK: [f64; 3] = [0.55, 0.6, 0.68];
const JOINT: [f64; 3] = [0.3, 0.34, 0.42];
const BASE: [f64; 3] = [0.22, 0.32, 0.52];
const SHAPE: [f64; 3] = [0.62, 0.64, 0.7];

impl Figure {
    /// The drawing of `model`, with the geometry of `urdf` where it has some.
    pub fn new(model: &Model, urdf: Option<&urdf_rs::Robot>) -> Self {
        let n = model.njoints();
        let mut bodies = vec![Vec::new(); n];
        let mut drawn = vec![false; n];
        if let Some(robot) = urdf {
            let materials: Vec<(&str, [f64; 3])> = robot
                .materials
                .iter()
                .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), rgb(&c.rgba.0))))
                .collect();
            for link in &robot.links {
                let Some(frame) = model
                    .frames
                    .iter()
                    .find(|f| f.name == link.name && matches!(f.kind, FrameKind::Body | FrameKind::Universe))
                else {
                    continue;
                };
                let visuals: Vec<(Shape, Se3<f64>, [f64; 3])> = link
                    .visual
                    .iter()
                    .filter_map(|v| {
                        let color = v.material.as_ref().and_then(|m| {
                            m.color
                                .as_ref()
                                .map(|c| rgb(&c.rgba.0))
                                .or_else(|| materials.iter().find(|(name, _)| *name == m.name).map(|(_, c)| *c))
                        });
                        shape(&v.geometry).map(|s| (s, pose(&v.origin), color.unwrap_or(SHAPE)))
                    })
                    .collect();
                let shapes = if visuals.is_empty() {
                    link.collision
                        .iter()
                        .filter_map(|c| shape(&c.geometry).map(|s| (s, pose(&c.origin), SHAPE)))
                        .collect()
                } else {
                    visuals
                };
                for (shape, origin, color) in shapes {
                    bodies[frame.parent_joint].push(Placed {
                        shape,
                        at: frame.placement.compose(&origin),
                        color,
                    });
                    drawn[frame.parent_joint] = true;
                }
            }
        }
        let from_urdf = drawn.iter().any(|d| *d);
        let radius = 0.02 * extent(model).max(1e-3);
        for j in 1..n {
            if !drawn[j] {
                bodies[j] = sticks(model, j, radius);
            }
        }
        Self {
            bodies,
            from_urdf,
            radius,
        }
    }

    /// The JSON of the bodies that have shapes: `[{"body", "name", "shapes"}]`.
    pub fn to_json(&self, model: &Model) -> Value {
        Value::Array(
            self.bodies
                .iter()
                .enumerate()
                .filter(|(_, s)| !s.is_empty())
                .map(|(j, shapes)| {
                    let shapes: Vec<Value> = shapes
                        .iter()
                        .map(|p| {
                            let mut v = match p.shape {
                                Shape::Box { size } => json!({"type": "box", "size": size}),
                                Shape::Cylinder { radius, length } => {
                                    json!({"type": "cylinder", "radius": radius, "length": length})
                                }
                                Shape::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
                                Shape::Capsule { radius, length } => {
                                    json!({"type": "capsule", "radius": radius, "length": length})
                                }
                            };
                            v["at"] = pose_json(&p.at);
                            v["color"] = json!(p.color.map(|c| (c * 1000.0).round() / 1000.0));
                            v
                        })
                        .collect();
                    json!({"body": j, "name": model.joints[j].name, "shapes": shapes})
                })
                .collect(),
        )
    }
}

/// `[x, y, z, qx, qy, qz, qw]`, rounded to 10 µm and 1e-6.
pub fn pose_json(m: &Se3<f64>) -> Value {
    let q = UnitQuaternion::from_matrix(&m.rotation);
    let r = |x: f64, s: f64| (x * s).round() / s;
    json!([
        r(m.translation.x, 1e5),
        r(m.translation.y, 1e5),
        r(m.translation.z, 1e5),
        r(q.i, 1e6),
        r(q.j, 1e6),
        r(q.k, 1e6),
        r(q.w, 1e6)
    ])
}

fn rgb(rgba: &[f64; 4]) -> [f64; 3] {
    [rgba[0], rgba[1], rgba[2]].map(|c| if c.is_finite() { c.clamp(0.0, 1.0) } else { 0.5 })
}

fn pose(p: &urdf_rs::Pose) -> Se3<f64> {
    let (xyz, rpy) = (p.xyz.0, p.rpy.0);
    if xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
        Se3::from_rpy_xyz(rpy, xyz)
    } else {
        Se3::identity()
    }
}

/// The drawable shape of a URDF geometry (`None` for meshes and degenerate sizes).
fn shape(g: &urdf_rs::Geometry) -> Option<Shape> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    match g {
        urdf_rs::Geometry::Box { size } if size.iter().all(|s| ok(*s)) => Some(Shape::Box { size: size.0 }),
        urdf_rs::Geometry::Cylinder { radius, length } if ok(*radius) && ok(*length) => Some(Shape::Cylinder {
            radius: *radius,
            length: *length,
        }),
        urdf_rs::Geometry::Sphere { radius } if ok(*radius) => Some(Shape::Sphere { radius: *radius }),
        urdf_rs::Geometry::Capsule { radius, length } if ok(*radius) && ok(*length) => Some(Shape::Capsule {
            radius: *radius,
            length: *length,
        }),
        _ => None,
    }
}

/// The largest distance between two joint or frame origins at the neutral configuration.
fn extent(model: &Model) -> f64 {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.neutral());
    update_frame_placements(model, &mut data);
    let points: Vec<Vector3<f64>> = data
        .oMi
        .iter()
        .chain(data.oMf.iter())
        .map(|m| m.translation)
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    let mut e: f64 = 0.0;
    for a in &points {
        for b in &points {
            e = e.max((a - b).norm());
        }
    }
    e
}

/// The sticks of body `j`: a ball at the joint, rods to the points it
/// carries; a box over them for a floating base.
fn sticks(model: &Model, j: usize, r: f64) -> Vec<Placed> {
    let mut ends: Vec<Vector3<f64>> = Vec::new();
    let mut add = |p: Vector3<f64>| {
        if p.norm() > 1e-6 && !ends.iter().any(|e| (e - p).norm() < 1e-6) {
            ends.push(p);
        }
    };
    for c in model.joints.iter().skip(1).filter(|c| c.parent == j) {
        add(c.placement.translation);
    }
    for f in model.frames.iter().filter(|f| f.parent_joint == j) {
        if matches!(f.kind, FrameKind::Body | FrameKind::FixedJoint) {
            add(f.placement.translation);
        }
    }
    let mut out = Vec::new();
    let floating = model.joints[j].nq() == 7 && model.joints[j].nv() == 6;
    if floating && ends.len() >= 2 {
        let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
        for e in &ends {
            lo = lo.inf(e);
            hi = hi.sup(e);
        }
        let mut size = hi - lo;
        let thickness = 0.3 * size.x.min(size.y).max(4.0 * r);
        for s in size.iter_mut() {
            *s = s.max(thickness);
        }
        let centre = 0.5 * (lo + hi);
        out.push(Placed {
            shape: Shape::Box {
                size: [size.x, size.y, size.z],
            },
            at: Se3::new(nalgebra::Matrix3::identity(), centre),
            color: BASE,
        });
        return out;
    }
    out.push(Placed {
        shape: Shape::Sphere { radius: 1.4 * r },
        at: Se3::identity(),
        color: JOINT,
    });
    for e in ends {
        let len = e.norm();
        // A rod along z rotated onto e, centred halfway.
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &e)
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
        out.push(Placed {
            shape: Shape::Cylinder {
                radius: 0.8 * r,
                length: len,
            },
            at: Se3::from_quaternion(&rot, 0.5 * e),
            color: STICK,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multibody::{from_urdf_str, RootJoint};

    const ARM: &str = r#"<robot name="arm">
      <material name="red"><color rgba="1 0 0 1"/></material>
      <link name="base"><visual><geometry><box size="0.2 0.2 0.1"/></geometry><material name="red"/></visual></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="l1">
        <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
        <visual><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.02" length="0.4"/></geometry></visual>
        <visual><geometry><mesh filename="l1.stl"/></geometry></visual>
      </link>
      <joint name="j2" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0 0 0.4"/></joint>
      <link name="tool"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
      <joint name="j3" type="revolute"><parent link="tool"/><child link="l2"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="l2"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="j4" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
      <link name="tip"/>
    </robot>"#;

    #[test]
    fn urdf_primitives_are_placed_on_their_bodies_and_the_rest_is_sticks() {
        let model = from_urdf_str(ARM, RootJoint::Fixed).unwrap();
        let robot = urdf_rs::read_from_string(ARM).unwrap();
        let fig = Figure::new(&model, Some(&robot));
        assert!(fig.from_urdf);
        // The world carries the base's red box.
        assert_eq!(fig.bodies[0].len(), 1);
        assert_eq!(fig.bodies[0][0].shape, Shape::Box { size: [0.2, 0.2, 0.1] });
        assert_eq!(fig.bodies[0][0].color, [1.0, 0.0, 0.0]);
        // j1 carries l1's cylinder (the mesh is skipped) and, through the
        // fixed joint, the tool's collision sphere 0.4 m up.
        let j1 = model.joint_id("j1").unwrap();
        let shapes = &fig.bodies[j1];
        assert_eq!(shapes.len(), 2);
        assert_eq!(
            shapes[0].shape,
            Shape::Cylinder {
                radius: 0.02,
                length: 0.4
            }
        );
        assert!((shapes[0].at.translation - Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-12);
        assert_eq!(shapes[1].shape, Shape::Sphere { radius: 0.03 });
        assert!((shapes[1].at.translation - Vector3::new(0.0, 0.0, 0.4)).norm() < 1e-12);
        // j3 has no geometry: a ball and a rod to the tip, along x.
        let j3 = model.joint_id("j3").unwrap();
        let sticks = &fig.bodies[j3];
        assert_eq!(sticks.len(), 2);
        let Shape::Cylinder { length, .. } = sticks[1].shape else {
            panic!("a rod")
        };
        assert!((length - 0.3).abs() < 1e-12);
        let axis = sticks[1].at.rotation * Vector3::z();
        assert!((axis - Vector3::x()).norm() < 1e-12, "{axis}");
        assert!((sticks[1].at.translation - Vector3::new(0.15, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_floating_base_without_geometry_is_a_box_over_its_hips() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf")).unwrap();
        let model = from_urdf_str(&text, RootJoint::FreeFlyer).unwrap();
        let fig = Figure::new(&model, Some(&urdf_rs::read_from_string(&text).unwrap()));
        assert!(!fig.from_urdf);
        let Shape::Box { size } = fig.bodies[1][0].shape else {
            panic!("a box")
        };
        // The hips are at x = ±0.1946, y = ±0.0875.
        assert!(
            (size[0] - 0.3892).abs() < 1e-9 && (size[1] - 0.175).abs() < 1e-9,
            "{size:?}"
        );
        // Every leg body: a ball and one rod.
        for j in 2..model.njoints() {
            assert_eq!(fig.bodies[j].len(), 2, "{}", model.joints[j].name);
        }
    }
}
