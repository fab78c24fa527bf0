//! The configuration manifold: `q ⊕ v` and `q1 ⊖ q0` joint by joint
//! (Pinocchio's `integrate`, `difference`, `neutral`).

use super::Model;

/// `qout = q ⊕ v`.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], qout: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q..j.idx_q + j.nq(), j.idx_v..j.idx_v + j.nv());
        j.kind.integrate(&q[iq.clone()], &v[iv], &mut qout[iq]);
    }
}

/// `vout = q1 ⊖ q0`.
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], vout: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q..j.idx_q + j.nq(), j.idx_v..j.idx_v + j.nv());
        j.kind.difference(&q0[iq.clone()], &q1[iq], &mut vout[iv]);
    }
}

/// `q0 ⊕ α (q1 ⊖ q0)`.
pub fn interpolate(model: &Model, q0: &[f64], q1: &[f64], alpha: f64, qout: &mut [f64]) {
    let mut v = vec![0.0; model.nv];
    difference(model, q0, q1, &mut v);
    v.iter_mut().for_each(|x| *x *= alpha);
    integrate(model, q0, &v, qout);
}
