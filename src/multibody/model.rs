//! The kinematic tree: joints, bodies, frames.

use nalgebra::Vector3;

use super::joint::JointKind;
use crate::spatial::{Inertia, Motion, Se3};

/// A joint of the tree. Index 0 of [`Model::joints`] is the fixed `universe`.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Its name (the URDF joint name; `root_joint` for the free-flyer).
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// The parent joint's index (0 for the universe).
    pub parent: usize,
    /// Placement of this joint's frame in the parent joint's frame (at q = neutral).
    pub placement: Se3<f64>,
    /// Offset of its configuration in `q`.
    pub idx_q: usize,
    /// Offset of its velocity in `v`.
    pub idx_v: usize,
    /// Lower position limits (length nq; −∞ if none).
    pub lower: Vec<f64>,
    /// Upper position limits (length nq; +∞ if none).
    pub upper: Vec<f64>,
    /// Effort limits (length nv).
    pub effort: Vec<f64>,
    /// Velocity limits (length nv).
    pub velocity: Vec<f64>,
    /// Armature (length nv, zero unless set): the inertia of the rotor seen
    /// through its gearbox, `I_rotor r²`, added to the joint's diagonal of
    /// `M` (Pinocchio's `armature`; every algorithm includes it).
    pub armature: Vec<f64>,
    /// Number of velocity dofs of the subtree rooted here (itself included);
    /// the subtree's dofs are `idx_v .. idx_v + nv_subtree` (joints are in
    /// depth-first order).
    pub nv_subtree: usize,
}

impl Joint {
    /// Configuration dimension.
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    /// Velocity dimension.
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}

/// What a frame is attached to (Pinocchio's frame types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The universe (world) frame.
    Universe,
    /// A joint's frame.
    Joint,
    /// A fixed joint, merged into its parent body.
    FixedJoint,
    /// A link (body) frame.
    Body,
}

/// A frame rigidly attached to a joint.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Its name (URDF link or joint name).
    pub name: String,
    /// The joint it moves with.
    pub parent_joint: usize,
    /// Its placement in that joint's frame. Fixed once the frame exists (the
    /// algorithms cache whether it is the identity); change it with
    /// [`Model::set_frame_placement`].
    pub placement: Se3<f64>,
    /// Its kind.
    pub kind: FrameKind,
    /// `placement` is the identity: the frame sits at its joint.
    pub(crate) at_joint: bool,
}

/// A rigid-body model: immutable, shared by any number of [`super::Data`].
#[derive(Clone, Debug)]
pub struct Model {
    /// The robot's name.
    pub name: String,
    /// Joints in topological order (a parent before its children); 0 is the universe.
    pub joints: Vec<Joint>,
    /// The body inertia carried by each joint, in the joint frame (0: universe, zero).
    pub inertias: Vec<Inertia<f64>>,
    /// Frames; 0 is the universe.
    pub frames: Vec<Frame>,
    /// Configuration dimension.
    pub nq: usize,
    /// Velocity dimension.
    pub nv: usize,
    /// Gravity, as a spatial acceleration of the world (default `(0, 0, −9.81)`).
    pub gravity: Motion<f64>,
}

impl Model {
    /// An empty model (only the universe).
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            joints: vec![Joint {
                name: "universe".into(),
                kind: JointKind::Revolute { axis: Vector3::z() },
                parent: 0,
                placement: Se3::identity(),
                idx_q: 0,
                idx_v: 0,
                lower: vec![],
                upper: vec![],
                effort: vec![],
                velocity: vec![],
                armature: vec![],
                nv_subtree: 0,
            }],
            inertias: vec![Inertia::zero()],
            frames: vec![Frame {
                name: "universe".into(),
                parent_joint: 0,
                placement: Se3::identity(),
                kind: FrameKind::Universe,
                at_joint: true,
            }],
            nq: 0,
            nv: 0,
            gravity: Motion::new(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros()),
        }
    }

    /// Number of joints, the universe included (Pinocchio's `njoints`).
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Appends a joint and returns its index. Joints must be added in
    /// depth-first order (a parent, then its whole subtree).
    pub fn add_joint(&mut self, name: &str, kind: JointKind, parent: usize, placement: Se3<f64>) -> usize {
        let (nq, nv) = (kind.nq(), kind.nv());
        self.joints.push(Joint {
            name: name.into(),
            kind,
            parent,
            placement,
            idx_q: self.nq,
            idx_v: self.nv,
            lower: vec![f64::NEG_INFINITY; nq],
            upper: vec![f64::INFINITY; nq],
            effort: vec![f64::INFINITY; nv],
            velocity: vec![f64::INFINITY; nv],
            armature: vec![0.0; nv],
            nv_subtree: nv,
        });
        let mut a = parent;
        while a != 0 {
            self.joints[a].nv_subtree += nv;
            a = self.joints[a].parent;
        }
        self.inertias.push(Inertia::zero());
        self.nq += nq;
        self.nv += nv;
        self.joints.len() - 1
    }

    /// Appends a frame and returns its index.
    pub fn add_frame(&mut self, name: &str, parent_joint: usize, placement: Se3<f64>, kind: FrameKind) -> usize {
        self.frames.push(Frame {
            name: name.into(),
            parent_joint,
            placement,
            kind,
            at_joint: placement == Se3::identity(),
        });
        self.frames.len() - 1
    }

    /// Moves frame `frame` to `placement` in its joint's frame.
    pub fn set_frame_placement(&mut self, frame: usize, placement: Se3<f64>) {
        let f = &mut self.frames[frame];
        f.placement = placement;
        f.at_joint = placement == Se3::identity();
    }

    /// The index of the frame named `name`.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// The index of the joint named `name`.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The effort limits of every dof (length nv; Pinocchio's `effortLimit`):
    /// from the URDF `<limit effort>`, +∞ where there is none (the free-flyer,
    /// a continuous joint without `<limit>`).
    pub fn effort_limit(&self) -> Vec<f64> {
        let mut e = vec![f64::INFINITY; self.nv];
        for j in &self.joints[1..] {
            e[j.idx_v..j.idx_v + j.nv()].copy_from_slice(&j.effort);
        }
        e
    }

    /// The armature of every dof (length nv; Pinocchio's `armature`).
    pub fn armature(&self) -> Vec<f64> {
        let mut a = vec![0.0; self.nv];
        for j in &self.joints[1..] {
            a[j.idx_v..j.idx_v + j.nv()].copy_from_slice(&j.armature);
        }
        a
    }

    /// Sets the armature of every dof from `armature` (length nv; finite, ≥ 0).
    pub fn set_armature(&mut self, armature: &[f64]) -> Result<(), String> {
        if armature.len() != self.nv {
            return Err(format!(
                "the armature needs nv = {} numbers, got {}",
                self.nv,
                armature.len()
            ));
        }
        if let Some(a) = armature.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
            return Err(format!("an armature must be finite and ≥ 0, got {a}"));
        }
        for j in &mut self.joints[1..] {
            let (i, n) = (j.idx_v, j.kind.nv());
            j.armature.copy_from_slice(&armature[i..i + n]);
        }
        Ok(())
    }

    /// The model without the subtrees rooted at the joints named in `roots`:
    /// each such joint, its body and everything below it are removed (their
    /// mass with them), and the frames they carry; the rest keeps its order,
    /// limits, armature and frames. (example-robot-data's `talos_legs` is
    /// Talos without the subtree of `torso_1_joint`.) An unknown name, or
    /// the universe, is an error.
    pub fn without_subtrees(&self, roots: &[&str]) -> Result<Model, String> {
        let mut removed = vec![false; self.njoints()];
        for name in roots {
            match self.joint_id(name) {
                Some(0) | None => {
                    return Err(format!("no joint `{name}` to remove the subtree of"));
                }
                Some(id) => removed[id] = true,
            }
        }
        let mut m = Model::new(&self.name);
        m.gravity = self.gravity;
        let mut new_id = vec![0usize; self.njoints()];
        for (i, j) in self.joints.iter().enumerate().skip(1) {
            if removed[j.parent] {
                removed[i] = true;
            }
            if removed[i] {
                continue;
            }
            let id = m.add_joint(&j.name, j.kind, new_id[j.parent], j.placement);
            let nj = &mut m.joints[id];
            nj.lower.clone_from(&j.lower);
            nj.upper.clone_from(&j.upper);
            nj.effort.clone_from(&j.effort);
            nj.velocity.clone_from(&j.velocity);
            nj.armature.clone_from(&j.armature);
            m.inertias[id] = self.inertias[i];
            new_id[i] = id;
        }
        for f in &self.frames[1..] {
            if !removed[f.parent_joint] {
                m.add_frame(&f.name, new_id[f.parent_joint], f.placement, f.kind);
            }
        }
        Ok(m)
    }

    /// The neutral configuration (zero angles, identity base orientation).
    pub fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for j in &self.joints[1..] {
            j.kind.neutral(&mut q[j.idx_q..j.idx_q + j.nq()]);
        }
        q
    }

    /// Total mass.
    pub fn mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }
}
