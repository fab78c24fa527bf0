//! Joint models: configuration, transform, motion subspace.

use nalgebra::{Matrix6, UnitQuaternion, Vector3};

use super::link::LinkShape;
use crate::spatial::{explog, trig, Motion, Se3};

/// The kinds of joints crocus supports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// A free-floating base: `q = (x, y, z, qx, qy, qz, qw)` (Pinocchio's
    /// order), `v = (v, ω)` in the joint's local frame; nq 7, nv 6.
    FreeFlyer,
    /// Rotation by `q` about a unit axis (in the joint frame); nq 1, nv 1.
    Revolute {
        /// The unit axis.
        axis: Vector3<f64>,
    },
    /// Unbounded rotation about a unit axis, `q = (cos θ, sin θ)`; nq 2, nv 1
    /// (URDF `continuous`, Pinocchio's `RUB` joints).
    RevoluteUnbounded {
        /// The unit axis.
        axis: Vector3<f64>,
    },
    /// Translation by `q` along a unit axis; nq 1, nv 1.
    Prismatic {
        /// The unit axis.
        axis: Vector3<f64>,
    },
    /// Motion in the joint frame's xy-plane: `q = (x, y, cos θ, sin θ)`,
    /// `v = (vx, vy, ω)` in the joint's local frame (Pinocchio's
    /// `JointModelPlanar`, URDF `planar`); nq 4, nv 3.
    Planar,
}

/// The coordinates of a planar joint's velocity in a spatial motion
/// `(v, ω)`: `vx`, `vy`, `ωz`.
const PLANAR: [usize; 3] = [0, 1, 5];

/// A planar velocity `(vx, vy, ω)` as a spatial motion.
fn planar_motion(v: &[f64]) -> Motion<f64> {
    Motion::new(Vector3::new(v[0], v[1], 0.0), Vector3::new(0.0, 0.0, v[2]))
}

/// The planar rows and columns of a 6 × 6 block of SE(3) (planar motions
/// are a subgroup: the block maps them to themselves), in its top-left 3 × 3.
fn planar_block(b: &Matrix6<f64>) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    for (r, &i) in PLANAR.iter().enumerate() {
        for (c, &k) in PLANAR.iter().enumerate() {
            out[(r, c)] = b[(i, k)];
        }
    }
    out
}

impl JointKind {
    /// Configuration dimension.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 7,
            JointKind::Planar => 4,
            JointKind::RevoluteUnbounded { .. } => 2,
            _ => 1,
        }
    }

    /// Velocity dimension.
    pub fn nv(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 6,
            JointKind::Planar => 3,
            _ => 1,
        }
    }

    /// The joint transform `M_J(q)` (joint frame after motion, in the joint frame before).
    pub fn transform(&self, q: &[f64]) -> Se3<f64> {
        match *self {
            JointKind::FreeFlyer => {
                let quat = nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]);
                let uq = UnitQuaternion::from_quaternion(quat);
                Se3::from_quaternion(&uq, Vector3::new(q[0], q[1], q[2]))
            }
            JointKind::Revolute { axis } => {
                let (s, c) = trig::sin_cos(q[0]);
                Se3::new(axis_rotation(&axis, c, s), Vector3::zeros())
            }
            JointKind::RevoluteUnbounded { axis } => {
                let n = (q[0] * q[0] + q[1] * q[1]).sqrt();
                Se3::new(axis_rotation(&axis, q[0] / n, q[1] / n), Vector3::zeros())
            }
            JointKind::Prismatic { axis } => Se3::new(nalgebra::Matrix3::identity(), axis * q[0]),
            JointKind::Planar => {
                let n = (q[2] * q[2] + q[3] * q[3]).sqrt();
                Se3::new(
                    axis_rotation(&Vector3::z(), q[2] / n, q[3] / n),
                    Vector3::new(q[0], q[1], 0.0),
                )
            }
        }
    }

    /// The joint's placements for configuration `q`: `liMi = jMi · M_J(q)`
    /// (with `jMi` = `placement`) and `oMi = oMλ · liMi`. Rotations about a
    /// principal axis behind a pure-translation placement, the common case of
    /// URDF robots, take the sparse path (a column rotation, 12 products
    /// instead of 63); the result equals the general formula.
    #[inline]
    pub(crate) fn placements(
        &self,
        placement: &Se3<f64>,
        omp: &Se3<f64>,
        q: &[f64],
    ) -> (Se3<f64>, Se3<f64>, LinkShape) {
        let (axis, c, s) = match *self {
            JointKind::Revolute { axis } => {
                let (s, c) = trig::sin_cos(q[0]);
                (axis, c, s)
            }
            JointKind::RevoluteUnbounded { axis } => {
                let n = (q[0] * q[0] + q[1] * q[1]).sqrt();
                (axis, q[0] / n, q[1] / n)
            }
            _ => {
                let li = placement.compose(&self.transform(q));
                return (li, omp.compose(&li), LinkShape::General);
            }
        };
        match principal_axis(&axis) {
            Some((k, sign)) => {
                let s = s * sign;
                let pure = placement.rotation == nalgebra::Matrix3::identity();
                let li_rot = if pure {
                    rotate_columns(&nalgebra::Matrix3::identity(), k, c, s)
                } else {
                    rotate_columns(&placement.rotation, k, c, s)
                };
                let li = Se3::new(li_rot, placement.translation);
                let o = if pure {
                    Se3::new(
                        rotate_columns(&omp.rotation, k, c, s),
                        omp.rotation * placement.translation + omp.translation,
                    )
                } else {
                    omp.compose(&li)
                };
                let shape = if pure {
                    LinkShape::Axis { k, c, s }
                } else {
                    LinkShape::General
                };
                (li, o, shape)
            }
            None => {
                let li = Se3::new(placement.rotation * axis_rotation(&axis, c, s), placement.translation);
                (li, omp.compose(&li), LinkShape::General)
            }
        }
    }

    /// Column `k` of the motion subspace `S` (in the joint frame).
    #[inline]
    pub fn subspace(&self, k: usize) -> Motion<f64> {
        match *self {
            JointKind::FreeFlyer => {
                let mut s = [0.0; 6];
                s[k] = 1.0;
                Motion::from_slice(&s)
            }
            JointKind::Revolute { axis } | JointKind::RevoluteUnbounded { axis } => Motion::new(Vector3::zeros(), axis),
            JointKind::Prismatic { axis } => Motion::new(axis, Vector3::zeros()),
            JointKind::Planar => {
                let mut s = [0.0; 6];
                s[PLANAR[k]] = 1.0;
                Motion::from_slice(&s)
            }
        }
    }

    /// `m.act(S_k)`: column `k` of the motion subspace expressed through the
    /// placement `m` (with `m = oMi`, the world Jacobian column of the dof).
    #[inline]
    pub fn subspace_act(&self, k: usize, m: &Se3<f64>) -> Motion<f64> {
        match *self {
            JointKind::FreeFlyer => {
                let col = m.rotation.column(k % 3).into_owned();
                if k < 3 {
                    Motion::new(col, Vector3::zeros())
                } else {
                    Motion::new(m.translation.cross(&col), col)
                }
            }
            JointKind::Revolute { axis } | JointKind::RevoluteUnbounded { axis } => {
                let w = m.rotation * axis;
                Motion::new(m.translation.cross(&w), w)
            }
            JointKind::Prismatic { axis } => Motion::new(m.rotation * axis, Vector3::zeros()),
            JointKind::Planar => {
                let col = m.rotation.column(PLANAR[k] % 3).into_owned();
                if k < 2 {
                    Motion::new(col, Vector3::zeros())
                } else {
                    Motion::new(m.translation.cross(&col), col)
                }
            }
        }
    }

    /// `S_kᵀ f`: the generalised force of dof `k` for the spatial force `f`
    /// (in the joint frame).
    #[inline]
    pub fn project(&self, k: usize, f: &crate::spatial::Force<f64>) -> f64 {
        match *self {
            JointKind::FreeFlyer => {
                if k < 3 {
                    f.linear[k]
                } else {
                    f.angular[k - 3]
                }
            }
            JointKind::Revolute { axis } | JointKind::RevoluteUnbounded { axis } => axis.dot(&f.angular),
            JointKind::Prismatic { axis } => axis.dot(&f.linear),
            JointKind::Planar => {
                if k < 2 {
                    f.linear[k]
                } else {
                    f.angular[2]
                }
            }
        }
    }

    /// `S q̇` for the joint's velocity `v` (length nv).
    pub fn motion(&self, v: &[f64]) -> Motion<f64> {
        match *self {
            JointKind::FreeFlyer => Motion::from_slice(v),
            JointKind::Revolute { axis } | JointKind::RevoluteUnbounded { axis } => {
                Motion::new(Vector3::zeros(), axis * v[0])
            }
            JointKind::Prismatic { axis } => Motion::new(axis * v[0], Vector3::zeros()),
            JointKind::Planar => planar_motion(v),
        }
    }

    /// Writes the neutral configuration into `q` (length nq).
    pub fn neutral(&self, q: &mut [f64]) {
        q.fill(0.0);
        match self {
            JointKind::FreeFlyer => q[6] = 1.0,
            JointKind::Planar => q[2] = 1.0,
            JointKind::RevoluteUnbounded { .. } => q[0] = 1.0,
            _ => {}
        }
    }

    /// `q ⊕ v`: the configuration reached from `q` with velocity `v` in unit time.
    /// Free-flyer: `M(q) · exp6(v)` (the SE(3) exponential in the local frame).
    pub fn integrate(&self, q: &[f64], v: &[f64], out: &mut [f64]) {
        match *self {
            JointKind::FreeFlyer => {
                let m = self.transform(q).compose(&explog::exp6(&Motion::from_slice(v)));
                write_free_flyer(&m, q, out);
            }
            JointKind::Planar => {
                // M(q) · exp(v): a planar motion stays in the plane.
                let m = self.transform(q).compose(&explog::exp6(&planar_motion(v)));
                let (c, s) = (m.rotation[(0, 0)], m.rotation[(1, 0)]);
                let n = (c * c + s * s).sqrt();
                out[0] = m.translation.x;
                out[1] = m.translation.y;
                out[2] = c / n;
                out[3] = s / n;
            }
            JointKind::RevoluteUnbounded { .. } => {
                let (s, c) = v[0].sin_cos();
                let (c0, s0) = (q[0], q[1]);
                let (c1, s1) = (c0 * c - s0 * s, s0 * c + c0 * s);
                let n = (c1 * c1 + s1 * s1).sqrt();
                out[0] = c1 / n;
                out[1] = s1 / n;
            }
            _ => out[0] = q[0] + v[0],
        }
    }

    /// `q1 ⊖ q0`: the velocity that takes `q0` to `q1` in unit time.
    /// Free-flyer: `log6(M(q0)⁻¹ M(q1))`.
    pub fn difference(&self, q0: &[f64], q1: &[f64], out: &mut [f64]) {
        match *self {
            JointKind::FreeFlyer => {
                let m = self.transform(q0).inverse_compose(&self.transform(q1));
                let xi = explog::log6(&m);
                out[..3].copy_from_slice(xi.linear.as_slice());
                out[3..6].copy_from_slice(xi.angular.as_slice());
            }
            JointKind::Planar => {
                let m = self.transform(q0).inverse_compose(&self.transform(q1));
                let xi = explog::log6(&m);
                out[0] = xi.linear.x;
                out[1] = xi.linear.y;
                out[2] = xi.angular.z;
            }
            JointKind::RevoluteUnbounded { .. } => {
                // angle(q1) − angle(q0), wrapped: atan2(s1c0 − c1s0, c1c0 + s1s0).
                out[0] = (q1[1] * q0[0] - q1[0] * q0[1]).atan2(q1[0] * q0[0] + q1[1] * q0[1]);
            }
            _ => out[0] = q1[0] - q0[0],
        }
    }
}

impl JointKind {
    /// The joint's block of `∂(q ⊕ v)/∂q` (`first`) or `∂(q ⊕ v)/∂v`, in
    /// the top-left `nv × nv` of a 6 × 6 matrix (Pinocchio's `dIntegrate`):
    /// for the Lie-group joints `Ad(exp(v))⁻¹` and `Jexp(v)` (planar: the
    /// planar rows and columns of SE(3)'s), 1 for the others.
    pub(crate) fn integrate_block(&self, v: &[f64], first: bool) -> Matrix6<f64> {
        let se3 = |xi: Motion<f64>| {
            if first {
                explog::exp6(&xi).action_matrix_inverse()
            } else {
                explog::jexp6(&xi)
            }
        };
        match self {
            JointKind::FreeFlyer => se3(Motion::from_slice(v)),
            JointKind::Planar => planar_block(&se3(planar_motion(v))),
            _ => {
                let mut b = Matrix6::zeros();
                b[(0, 0)] = 1.0;
                b
            }
        }
    }

    /// The joint's block of `∂(q1 ⊖ q0)/∂q0` (`first`) or `/∂q1`, as
    /// [`Self::integrate_block`] (Pinocchio's `dDifference`): with
    /// `M = M(q0)⁻¹M(q1)`, `∂/∂q1 = Jlog(M)`, `∂/∂q0 = −Jlog(M) Ad(M⁻¹)`;
    /// ∓1 for the one-dof joints.
    pub(crate) fn difference_block(&self, q0: &[f64], q1: &[f64], first: bool) -> Matrix6<f64> {
        let se3 = || {
            let m = self.transform(q0).inverse_compose(&self.transform(q1));
            let jl = explog::jlog6(&m);
            if first {
                -(jl * m.action_matrix_inverse())
            } else {
                jl
            }
        };
        match self {
            JointKind::FreeFlyer => se3(),
            JointKind::Planar => planar_block(&se3()),
            _ => {
                let mut b = Matrix6::zeros();
                b[(0, 0)] = if first { -1.0 } else { 1.0 };
                b
            }
        }
    }
}

/// Rodrigues' formula for a unit axis `a` and angle with cosine `c`, sine `s`:
/// `R = c I + s [a]× + (1 − c) a aᵀ`.
#[inline]
fn axis_rotation(a: &Vector3<f64>, c: f64, s: f64) -> nalgebra::Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    nalgebra::Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// `Some((k, ±1))` if `a` is `±e_k`.
#[inline]
fn principal_axis(a: &Vector3<f64>) -> Option<(usize, f64)> {
    let z = [a.x == 0.0, a.y == 0.0, a.z == 0.0];
    match z {
        [false, true, true] => Some((0, a.x.signum())),
        [true, false, true] => Some((1, a.y.signum())),
        [true, true, false] => Some((2, a.z.signum())),
        _ => None,
    }
}

/// `R · R_k(θ)` for the rotation `R_k` about the principal axis `e_k` with
/// cosine `c`, sine `s`: with `(a, b)` the two other axes in cyclic order,
/// column a becomes `c R_a + s R_b` and column b `c R_b − s R_a`.
#[inline]
fn rotate_columns(r: &nalgebra::Matrix3<f64>, k: usize, c: f64, s: f64) -> nalgebra::Matrix3<f64> {
    let (r0, r1, r2) = (
        r.column(0).into_owned(),
        r.column(1).into_owned(),
        r.column(2).into_owned(),
    );
    // Fixed column indices: no run-time indexing through memory.
    match k {
        0 => nalgebra::Matrix3::from_columns(&[r0, r1 * c + r2 * s, r2 * c - r1 * s]),
        1 => nalgebra::Matrix3::from_columns(&[r0 * c - r2 * s, r1, r2 * c + r0 * s]),
        _ => nalgebra::Matrix3::from_columns(&[r0 * c + r1 * s, r1 * c - r0 * s, r2]),
    }
}

/// Writes `(p, quaternion xyzw)` of `m` into `out`, choosing the quaternion
/// sign closest to the one of `q_ref` (so that small steps stay continuous).
fn write_free_flyer(m: &Se3<f64>, q_ref: &[f64], out: &mut [f64]) {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(m.rotation);
    let uq = UnitQuaternion::from_rotation_matrix(&rot);
    let mut c = [uq.i, uq.j, uq.k, uq.w];
    let dot = c[0] * q_ref[3] + c[1] * q_ref[4] + c[2] * q_ref[5] + c[3] * q_ref[6];
    if dot < 0.0 {
        c.iter_mut().for_each(|x| *x = -*x);
    }
    out[..3].copy_from_slice(m.translation.as_slice());
    out[3..7].copy_from_slice(&c);
}
