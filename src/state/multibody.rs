//! The state of a rigid-body system: `x = (q, v)`, `q` on the configuration
//! manifold of a [`Model`], `v ∈ ℝ^nv` (Crocoddyl's `StateMultibody`).
//!
//! `x1 ⊖ x0 = (q1 ⊖ q0, v1 − v0)` and `x ⊕ dx = (q ⊕ dq, v + dv)`, with the
//! free-flyer's SE(3) exponential in the local frame (Pinocchio's
//! `difference` and `integrate`). All Jacobians are block diagonal: an
//! `nv × nv` configuration block (itself block diagonal by joint: 6 × 6 for a
//! free-flyer, 1 otherwise) and `±I` on the velocity.

use std::sync::Arc;

use nalgebra::Matrix6;

use super::{Jacobian, JacobianOp, State};
use crate::linalg::MatMut;
use crate::multibody::configuration::{self, Argument};
use crate::multibody::Model;

/// `x = (q, v)` for a rigid-body model; `nx = nq + nv`, `ndx = 2 nv`. Or,
/// built by [`StateMultibody::configuration`], the configuration alone:
/// `x = q`, `nx = nq`, `ndx = nv` (the state of kinematic models, whose
/// control is the velocity).
#[derive(Clone, Debug)]
pub struct StateMultibody {
    model: Arc<Model>,
    /// The size of the velocity part: `nv`, or 0 for the configuration alone.
    nvel: usize,
}

impl StateMultibody {
    /// The state space `(q, v)` of `model`.
    pub fn new(model: Arc<Model>) -> Self {
        let nvel = model.nv;
        Self { model, nvel }
    }

    /// The configuration space of `model` alone (`x = q`).
    pub fn configuration(model: Arc<Model>) -> Self {
        Self { model, nvel: 0 }
    }

    /// Whether the state is the configuration alone.
    pub fn is_configuration(&self) -> bool {
        self.nvel == 0
    }

    /// The rigid-body model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The shared rigid-body model.
    pub fn model_arc(&self) -> &Arc<Model> {
        &self.model
    }
}

/// Writes `s · b` into the block `(r0, r0)` of `j` according to `op`.
fn put_block(j: &mut MatMut<'_, f64>, r0: usize, b: &Matrix6<f64>, n: usize, op: JacobianOp) {
    for c in 0..n {
        for r in 0..n {
            let x = b[(r, c)];
            let e = &mut j[(r0 + r, r0 + c)];
            match op {
                JacobianOp::Set => *e = x,
                JacobianOp::Add => *e += x,
                JacobianOp::Remove => *e -= x,
            }
        }
    }
}

impl StateMultibody {
    /// Writes `∂(x ⊕ dx)/∂(x or dx)` into `j` (ndx × ndx) according to `op`.
    fn write_jintegrate(&self, dx: &[f64], mut j: MatMut<'_, f64>, which: Jacobian, op: JacobianOp) {
        let nv = self.model.nv;
        if op == JacobianOp::Set {
            j.fill(0.0);
        }
        let one = Matrix6::identity();
        for joint in &self.model.joints[1..] {
            let (iv, n) = (joint.idx_v, joint.nv());
            let b = joint.kind.integrate_block(&dx[iv..iv + n], which == Jacobian::First);
            put_block(&mut j, iv, &b, n, op);
        }
        for k in nv..nv + self.nvel {
            put_block(&mut j, k, &one, 1, op);
        }
    }
}

impl State for StateMultibody {
    fn nx(&self) -> usize {
        self.model.nq + self.nvel
    }
    fn ndx(&self) -> usize {
        self.model.nv + self.nvel
    }
    fn nq(&self) -> usize {
        self.model.nq
    }
    fn nv(&self) -> usize {
        self.nvel
    }
    fn jdiff_second_blocks(&self, x0: &[f64], x1: &[f64], mut j: MatMut<'_, f64>) {
        let (nq, nv) = (self.model.nq, self.model.nv);
        configuration::d_difference_blocks(
            &self.model,
            &x0[..nq],
            &x1[..nq],
            Argument::Second,
            j.rb_mut().submatrix_mut(0, 0, nv, nv),
        );
        for k in nv..nv + self.nvel {
            j[(k, k)] = 1.0;
        }
    }
    /// One block per joint (its `nv` velocity coordinates) for `q`, the identity for `v`.
    fn tangent_blocks(&self) -> Vec<(usize, usize)> {
        let nv = self.model.nv;
        let joints = self.model.joints[1..].iter().map(|j| (j.idx_v, j.nv()));
        joints
            .filter(|b| b.1 > 0)
            .chain((0..self.nvel).map(|k| (nv + k, 1)))
            .collect()
    }

    fn zero_into(&self, x: &mut [f64]) {
        x.fill(0.0);
        for j in &self.model.joints[1..] {
            j.kind.neutral(&mut x[j.idx_q..j.idx_q + j.nq()]);
        }
    }

    fn diff(&self, x0: &[f64], x1: &[f64], dxout: &mut [f64]) {
        let (nq, nv) = (self.model.nq, self.model.nv);
        configuration::difference(&self.model, &x0[..nq], &x1[..nq], &mut dxout[..nv]);
        for k in 0..self.nvel {
            dxout[nv + k] = x1[nq + k] - x0[nq + k];
        }
    }

    fn integrate(&self, x: &[f64], dx: &[f64], xout: &mut [f64]) {
        let (nq, nv) = (self.model.nq, self.model.nv);
        configuration::integrate(&self.model, &x[..nq], &dx[..nv], &mut xout[..nq]);
        for k in 0..self.nvel {
            xout[nq + k] = x[nq + k] + dx[nv + k];
        }
    }

    fn jdiff(&self, x0: &[f64], x1: &[f64], jfirst: Option<MatMut<'_, f64>>, jsecond: Option<MatMut<'_, f64>>) {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q0, q1) = (&x0[..nq], &x1[..nq]);
        for (j, arg, sign) in [(jfirst, Argument::First, -1.0), (jsecond, Argument::Second, 1.0)] {
            if let Some(mut j) = j {
                j.fill(0.0);
                configuration::d_difference(&self.model, q0, q1, arg, j.rb_mut().submatrix_mut(0, 0, nv, nv));
                for k in nv..nv + self.nvel {
                    j[(k, k)] = sign;
                }
            }
        }
    }

    fn jintegrate(
        &self,
        _x: &[f64],
        dx: &[f64],
        jfirst: Option<MatMut<'_, f64>>,
        jsecond: Option<MatMut<'_, f64>>,
        op: JacobianOp,
    ) {
        if let Some(j) = jfirst {
            self.write_jintegrate(dx, j, Jacobian::First, op);
        }
        if let Some(j) = jsecond {
            self.write_jintegrate(dx, j, Jacobian::Second, op);
        }
    }

    fn jintegrate_transport(&self, _x: &[f64], dx: &[f64], mut jin: MatMut<'_, f64>, which: Jacobian) {
        // Only the Lie-group joints' rows change: rows iv..iv+n ← B · rows
        // iv..iv+n (the one-dof joints' blocks are 1).
        for joint in &self.model.joints[1..] {
            let (iv, n) = (joint.idx_v, joint.nv());
            if n == 1 {
                continue;
            }
            let b = joint.kind.integrate_block(&dx[iv..iv + n], which == Jacobian::First);
            for c in 0..jin.ncols() {
                let mut col = [0.0; 6];
                for r in 0..n {
                    col[r] = jin[(iv + r, c)];
                }
                for r in 0..n {
                    let mut s = 0.0;
                    for k in 0..n {
                        s += b[(r, k)] * col[k];
                    }
                    jin[(iv + r, c)] = s;
                }
            }
        }
    }
}
