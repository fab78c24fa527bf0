//! Feedback gains of a constrained solution: the Riccati recursion of the
//! final QP with its active constraints held as equalities.
//!
//! At knot `t`, with `Q` the quadratic model of `ℓ_t + V_{t+1}` and the
//! active rows `C_x δx + C_u δu = 0` (those that involve the control), the
//! policy `δu = −K δx − k` solves the equality-constrained problem
//!
//! `[Quu C_uᵀ; C_u 0] [K; M] = [Qux; C_x]`,  `[Quu C_uᵀ; C_u 0] [k; m] = [Qu; 0]`,
//!
//! and `V_t(δx) = Q(δx, −Kδx − k)` is propagated backwards. Active rows
//! that involve only the state are carried to the previous knot through
//! the dynamics (`N δx_{t+1} = 0` ⇒ `N Fx δx_t + N Fu δu_t = 0`, the
//! "constraint-to-go" of Laine & Tomlin, ICRA 2019): at every knot the
//! stacked rows (the knot's own first) are split, by Gram–Schmidt on their
//! control parts, into the combinations the control can meet (enforced)
//! and those it cannot (carried on); at knot 0 the latter bind only `δx₀`
//! and are dropped.
//! An active friction cone contributes one row (the normal of the cone's
//! surface at the force) or, at the apex, its three rows.
//!
//! This runs once, after the solve; it allocates.
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use super::qp::HorizonQp;
use crate::linalg::Mat;
use crate::pieces::constraint::ConstraintKind;
use crate::problem::ShootingProblem;

/// Gains and value function of the active-set LQR.
pub(crate) struct Gains {
    pub K: Vec<Mat<f64>>,
    pub k: Vec<Vec<f64>>,
    pub Vx: Vec<Vec<f64>>,
    pub Vxx: Vec<Mat<f64>>,
}

fn dm(m: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn to_mat(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The active rows `[C_x C_u]` of knot `t` (T: the terminal knot, no
/// control) at the last QP solution.
/// Also returns the curvature `Σ λ Gᵀ ∇²(‖f_t‖) G` of the active cones
/// (on `(δx, δu)`, size `ndx + nu`), which the Lagrangian's Hessian carries.
fn active_rows(
    problem: &ShootingProblem,
    qp: &HorizonQp,
    t: usize,
    tol: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let terminal = t == problem.horizon();
    let node = if terminal { problem.terminal() } else { problem.node(t) };
    let (ndx, nu) = (problem.ndx(), if terminal { 0 } else { node.nu() });
    let mut rows: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut curvature = DMatrix::zeros(ndx + nu, ndx + nu);
    let Some(layout) = node.constraints() else {
        return (DMatrix::zeros(0, ndx), DMatrix::zeros(0, nu), curvature);
    };
    let d = node.data();
    let ox = qp.ox[t];
    // The constraint values at the QP step: g + G δ.
    let moved = |r: usize| -> f64 {
        let mut v = d.g[r];
        for j in 0..ndx {
            v += d.Gx[(r, j)] * qp.x[ox + j];
        }
        for j in 0..nu {
            v += d.Gu[(r, j)] * qp.x[ox + ndx + j];
        }
        v
    };
    let row_of = |r: usize, w: f64| -> (Vec<f64>, Vec<f64>) {
        (
            (0..ndx).map(|j| w * d.Gx[(r, j)]).collect(),
            (0..nu).map(|j| w * d.Gu[(r, j)]).collect(),
        )
    };
    for b in layout.blocks() {
        match &b.kind {
            ConstraintKind::Bounds { lb, ub } => {
                for (k, r) in b.rows().enumerate() {
                    let v = moved(r);
                    let scale = 1.0 + lb[k].abs().min(ub[k].abs()).min(v.abs());
                    let near = |bound: f64| bound.is_finite() && (v - bound).abs() <= tol * scale;
                    if lb[k] == ub[k] || near(lb[k]) || near(ub[k]) {
                        rows.push(row_of(r, 1.0));
                    }
                }
            }
            &ConstraintKind::FrictionCone { mu, min_normal } => {
                let r0 = b.start;
                let f = [moved(r0), moved(r0 + 1), moved(r0 + 2)];
                let ft = f[0].hypot(f[1]);
                let scale = 1.0 + f[2].abs();
                if min_normal > 0.0 && (f[2] - min_normal).abs() <= tol * scale {
                    rows.push(row_of(r0 + 2, 1.0));
                }
                if f[2].abs() + ft <= tol * scale {
                    // At the apex: the whole force is pinned.
                    for r in r0..r0 + 3 {
                        rows.push(row_of(r, 1.0));
                    }
                } else if (mu * f[2] - ft).abs() <= tol * scale {
                    // On the surface: its normal (−f_t/‖f_t‖, μ).
                    let (a, bb, c) = (-f[0] / ft, -f[1] / ft, mu);
                    let (x0, u0) = row_of(r0, a);
                    let (x1, u1) = row_of(r0 + 1, bb);
                    let (x2, u2) = row_of(r0 + 2, c);
                    let x = (0..ndx).map(|j| x0[j] + x1[j] + x2[j]).collect();
                    let u = (0..nu).map(|j| u0[j] + u1[j] + u2[j]).collect();
                    rows.push((x, u));
                    // λ ∇²‖f_t‖ = λ (I − t̂t̂ᵀ)/‖f_t‖ on the tangential rows.
                    let lambda = qp.cone_multiplier(t, r0).max(0.0);
                    let that = [f[0] / ft, f[1] / ft];
                    let gt = DMatrix::from_fn(2, ndx + nu, |i, j| {
                        if j < ndx {
                            d.Gx[(r0 + i, j)]
                        } else {
                            d.Gu[(r0 + i, j - ndx)]
                        }
                    });
                    let h = DMatrix::from_fn(2, 2, |i, j| lambda * ((i == j) as u8 as f64 - that[i] * that[j]) / ft);
                    curvature += gt.transpose() * h * &gt;
                }
            }
        }
    }
    let na = rows.len();
    let cx = DMatrix::from_fn(na, ndx, |i, j| rows[i].0[j]);
    let cu = DMatrix::from_fn(na, nu, |i, j| rows[i].1[j]);
    (cx, cu, curvature)
}

/// The gains at the problem's last `calc_diff` and the QP's last solution;
/// `fs` are the gaps of that iterate; `tol` the activity tolerance.
pub(crate) fn active_set_gains(problem: &ShootingProblem, qp: &HorizonQp, fs: &[Vec<f64>], tol: f64) -> Gains {
    let t_max = problem.horizon();
    let ndx = problem.ndx();
    let term = problem.terminal().data();
    let (mut pending, _, curvature) = active_rows(problem, qp, t_max, tol);
    let mut Vxx = dm(&term.Lxx) + curvature;
    Vxx = 0.5 * (&Vxx + Vxx.transpose());
    let mut Vx = DVector::from_column_slice(&term.Lx);
    let mut out = Gains {
        K: Vec::with_capacity(t_max),
        k: Vec::with_capacity(t_max),
        Vx: vec![Vec::new(); t_max + 1],
        Vxx: vec![Mat::zeros(ndx, ndx); t_max + 1],
    };
    out.Vx[t_max] = Vx.as_slice().to_vec();
    out.Vxx[t_max] = to_mat(&Vxx);
    let mut Ks = vec![Mat::zeros(0, 0); t_max];
    let mut ks = vec![Vec::new(); t_max];
    // `pending`: pure-state rows on δx_{t+1} still to be met.
    for t in (0..t_max).rev() {
        let d = problem.node(t).data();
        let nu = d.Lu.len();
        let (Fx, Fu) = (dm(&d.Fx), dm(&d.Fu));
        // V'(δx') with δx' = Fx δx + Fu δu + f̄: gradient Vx + Vxx f̄.
        let vxp = &Vx + &Vxx * DVector::from_column_slice(&fs[t + 1]);
        let Qx = DVector::from_column_slice(&d.Lx) + Fx.transpose() * &vxp;
        let Qu = DVector::from_column_slice(&d.Lu) + Fu.transpose() * &vxp;
        let VF = &Vxx * &Fx;
        let VFu = &Vxx * &Fu;
        let (own_x, own_u, c) = active_rows(problem, qp, t, tol);
        let Qxx = dm(&d.Lxx) + Fx.transpose() * &VF + c.view((0, 0), (ndx, ndx));
        let Qxx = 0.5 * (&Qxx + Qxx.transpose());
        let Qxu = dm(&d.Lxu) + Fx.transpose() * &VFu + c.view((0, ndx), (ndx, nu));
        let Quu = dm(&d.Luu) + Fu.transpose() * &VFu + c.view((ndx, ndx), (nu, nu));
        let Quu = 0.5 * (&Quu + Quu.transpose());
        let (np, no) = (pending.nrows(), own_x.nrows());
        let mut all_x = DMatrix::zeros(no + np, ndx);
        let mut all_u = DMatrix::zeros(no + np, nu);
        all_x.view_mut((0, 0), (no, ndx)).copy_from(&own_x);
        all_u.view_mut((0, 0), (no, nu)).copy_from(&own_u);
        all_x.view_mut((no, 0), (np, ndx)).copy_from(&(&pending * &Fx));
        all_u.view_mut((no, 0), (np, nu)).copy_from(&(&pending * &Fu));
        let (cx, cu, rest) = split_rows(all_x, all_u);
        pending = rest;
        let na = cu.nrows();
        let scale = 1.0 + Quu.diagonal().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut kkt = DMatrix::zeros(nu + na, nu + na);
        kkt.view_mut((0, 0), (nu, nu)).copy_from(&Quu);
        for i in 0..nu {
            kkt[(i, i)] += 1e-12 * scale;
        }
        kkt.view_mut((nu, 0), (na, nu)).copy_from(&cu);
        kkt.view_mut((0, nu), (nu, na)).copy_from(&cu.transpose());
        for i in 0..na {
            kkt[(nu + i, nu + i)] = -1e-12 * scale;
        }
        let mut rhs = DMatrix::zeros(nu + na, ndx + 1);
        rhs.view_mut((0, 0), (nu, ndx)).copy_from(&Qxu.transpose());
        rhs.view_mut((nu, 0), (na, ndx)).copy_from(&cx);
        rhs.view_mut((0, ndx), (nu, 1)).copy_from(&Qu);
        // (An impulse knot has no control: nothing to solve.)
        let sol = if nu + na == 0 {
            rhs
        } else {
            kkt.lu().solve(&rhs).unwrap_or_else(|| DMatrix::zeros(nu + na, ndx + 1))
        };
        let K = sol.view((0, 0), (nu, ndx)).into_owned();
        let k = sol.view((0, ndx), (nu, 1)).into_owned();
        // V(δx) = Q(δx, −Kδx − k).
        let QuuK = &Quu * &K;
        let v2 = &Qxx - &Qxu * &K - K.transpose() * Qxu.transpose() + K.transpose() * &QuuK;
        Vxx = 0.5 * (&v2 + v2.transpose());
        Vx = &Qx - K.transpose() * &Qu - &Qxu * &k + K.transpose() * (&Quu * &k);
        out.Vx[t] = Vx.as_slice().to_vec();
        out.Vxx[t] = to_mat(&Vxx);
        Ks[t] = to_mat(&K);
        ks[t] = k.as_slice().to_vec();
    }
    out.K = Ks;
    out.k = ks;
    out
}

/// Splits the rows `[C_x C_u]`, taken in order (a row's priority is its
/// position: the knot's own rows before those carried from later knots),
/// into combinations the control can meet — `(E_x, E_u)` with the rows of
/// `E_u` orthonormal — and pure-state remainders `N_x` (Gram–Schmidt on
/// the control parts: each row minus its projection on the rows kept
/// before it is kept if its control part survives, carried on otherwise).
fn split_rows(cx: DMatrix<f64>, cu: DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (na, ndx, nu) = (cu.nrows(), cx.ncols(), cu.ncols());
    let mut keep: Vec<(DVector<f64>, DVector<f64>)> = Vec::new();
    let mut rest: Vec<DVector<f64>> = Vec::new();
    for i in 0..na {
        let mut rx: DVector<f64> = cx.row(i).transpose();
        let mut ru: DVector<f64> = cu.row(i).transpose();
        let size = ru.norm().max(rx.norm());
        if size == 0.0 {
            continue;
        }
        for (ex, eu) in &keep {
            let a = ru.dot(eu);
            rx -= a * ex;
            ru -= a * eu;
        }
        let n = ru.norm();
        if n > 1e-9 * size {
            keep.push((rx / n, ru / n));
        } else if rx.amax() > 1e-12 * size {
            rest.push(rx);
        }
    }
    let ex = DMatrix::from_fn(keep.len(), ndx, |i, j| keep[i].0[j]);
    let eu = DMatrix::from_fn(keep.len(), nu, |i, j| keep[i].1[j]);
    let nx = DMatrix::from_fn(rest.len(), ndx, |i, j| rest[i][j]);
    (ex, eu, nx)
}
