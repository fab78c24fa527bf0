//! The Euclidean state `ℝⁿ`: `x ⊕ dx = x + dx`, `x1 ⊖ x0 = x1 − x0`.

use super::{Jacobian, JacobianOp, State};
use crate::linalg::MatMut;

/// Euclidean state of dimension `nx = ndx`; `nq = nv = nx / 2` (rounded down for
/// `nq`, as Crocoddyl's `StateVector`), so that a Euclidean state can carry
/// second-order dynamics (position, velocity).
#[derive(Clone, Debug)]
pub struct StateVector {
    nx: usize,
}

impl StateVector {
    /// A Euclidean state of dimension `nx`.
    pub fn new(nx: usize) -> Self {
        Self { nx }
    }
}

fn set_identity(mut j: MatMut<'_, f64>, scale: f64, op: JacobianOp) {
    let n = j.nrows();
    match op {
        JacobianOp::Set => {
            j.fill(0.0);
            for i in 0..n {
                j[(i, i)] = scale;
            }
        }
        JacobianOp::Add => {
            for i in 0..n {
                j[(i, i)] += scale;
            }
        }
        JacobianOp::Remove => {
            for i in 0..n {
                j[(i, i)] -= scale;
            }
        }
    }
}

impl State for StateVector {
    fn nx(&self) -> usize {
        self.nx
    }
    fn ndx(&self) -> usize {
        self.nx
    }
    fn nq(&self) -> usize {
        self.nx - self.nx / 2
    }
    fn nv(&self) -> usize {
        self.nx / 2
    }
    fn tangent_blocks(&self) -> Vec<(usize, usize)> {
        (0..self.nx).map(|k| (k, 1)).collect()
    }

    fn zero_into(&self, x: &mut [f64]) {
        x.fill(0.0);
    }

    fn diff(&self, x0: &[f64], x1: &[f64], dxout: &mut [f64]) {
        for ((d, a), b) in dxout.iter_mut().zip(x0).zip(x1) {
            *d = b - a;
        }
    }

    fn integrate(&self, x: &[f64], dx: &[f64], xout: &mut [f64]) {
        for ((o, a), d) in xout.iter_mut().zip(x).zip(dx) {
            *o = a + d;
        }
    }

    fn jdiff(&self, _x0: &[f64], _x1: &[f64], jfirst: Option<MatMut<'_, f64>>, jsecond: Option<MatMut<'_, f64>>) {
        if let Some(j) = jfirst {
            set_identity(j, -1.0, JacobianOp::Set);
        }
        if let Some(j) = jsecond {
            set_identity(j, 1.0, JacobianOp::Set);
        }
    }

    fn jintegrate(
        &self,
        _x: &[f64],
        _dx: &[f64],
        jfirst: Option<MatMut<'_, f64>>,
        jsecond: Option<MatMut<'_, f64>>,
        op: JacobianOp,
    ) {
        if let Some(j) = jfirst {
            set_identity(j, 1.0, op);
        }
        if let Some(j) = jsecond {
            set_identity(j, 1.0, op);
        }
    }

    fn jintegrate_transport(&self, _x: &[f64], _dx: &[f64], _jin: MatMut<'_, f64>, _which: Jacobian) {}
}
