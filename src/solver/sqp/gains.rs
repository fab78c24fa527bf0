//! Feedback gains of a constrained solution: the Riccati recursion of the
//! final QP with its active constraints held as equalities.
//!
//! At knot `t`, with `Q` the quadratic model of `ℓ_t + V_{t+1}` and the
//! active rows `E_x δx + E_u δu = 0` that the control can meet, the policy
//! `δu = −K δx − k` solves the equality-constrained problem
//!
//! `[Quu E_uᵀ; E_u 0] [K; M] = [Qux; E_x]`,  `[Quu E_uᵀ; E_u 0] [k; m] = [Qu; 0]`,
//!
//! and `V_t(δx) = Q(δx, −Kδx − k)` is propagated backwards. Active rows
//! that involve only the state are carried to the previous knot through
//! the dynamics (`N δx_{t+1} = 0` ⇒ `N Fx δx_t + N Fu δu_t = 0`, the
//! "constraint-to-go" of Laine & Tomlin, ICRA 2019): at every knot the
//! stacked rows (the knot's own first) are split, by Gram–Schmidt on their
//! control parts, into the combinations the control can meet (`E`, with
//! orthonormal `E_u`) and those it cannot, whose state parts are
//! orthonormalised and carried on (at most `ndx` of them); at knot 0 the
//! latter bind only `δx₀` and are dropped.
//! An active friction cone contributes one row (the normal of the cone's
//! surface at the force) or, at the apex, its three rows.
//!
//! The KKT systems are solved in range-space form on the shared gains
//! kernel ([`crate::solver::gains`]): with `H = Quu + ρE_uᵀE_u` (the same
//! solution, since `E_u K = E_x` and `E_u k = 0`; positive definite when
//! `Quu` is on the null space of `E_u`), `K₀ = H⁻¹(Qux + ρE_uᵀE_x)`,
//! `k₀ = H⁻¹Qu`, `Y = H⁻¹E_uᵀ`, `S = E_uY`, `M = S⁻¹(E_uK₀ − E_x)`,
//! `m = S⁻¹E_uk₀`, `K = K₀ − YM`, `k = k₀ − Ym`.
//!
//! It runs once, after the solve, in buffers allocated with the solver.
#![allow(non_snake_case)]

use super::qp::HorizonQp;
use crate::linalg::{
    add_diagonal, copy, copy_transpose, dot, gemm, gemv, gemv_t, symmetrize, zeros, Cholesky, Mat, MatMut, MatRef, Op,
};
use crate::pieces::constraint::ConstraintKind;
use crate::problem::ShootingProblem;
use crate::solver::gains::{feedback_gains, gains_from_factor, policy_value, PolicyValueScratch};

/// Relative size under which a row's control part counts as zero (it is
/// carried to the previous knot) and a carried row as dependent (dropped).
const DEPENDENT: f64 = 1e-9;

/// Gains and value function of the active-set LQR, with the buffers that
/// compute them.
pub(crate) struct ActiveSetGains {
    pub K: Vec<Mat<f64>>,
    pub k: Vec<Vec<f64>>,
    pub Vx: Vec<Vec<f64>>,
    pub Vxx: Vec<Mat<f64>>,
    /// The stacked active rows of a knot, one per column: state parts
    /// (`ndx × cap`) and control parts (`nu_max × cap`).
    rows_x: Mat<f64>,
    rows_u: Mat<f64>,
    /// The rows the control can meet (`E_xᵀ`, `E_uᵀ`, one per column).
    ex: Mat<f64>,
    eu: Mat<f64>,
    /// The carried pure-state rows (orthonormal columns, at most `ndx`).
    pending: Mat<f64>,
    n_pending: usize,
    /// The cones' curvature on `(δx, δu)`.
    curvature: Mat<f64>,
    Qxx: Mat<f64>,
    Qxu: Mat<f64>,
    Quu: Mat<f64>,
    Qx: Vec<f64>,
    Qu: Vec<f64>,
    vxp: Vec<f64>,
    VF: Mat<f64>,
    VFu: Mat<f64>,
    /// `Qux` and `ρE_uᵀE_x` (`nu_max × ndx`), `Y`, `S`, `M`, `E_u k₀`, `m`.
    Qux: Mat<f64>,
    extra: Mat<f64>,
    Y: Mat<f64>,
    S: Mat<f64>,
    M: Mat<f64>,
    m0: Vec<f64>,
    m: Vec<f64>,
    /// Factorisations of `H` and `S`, one per size `0..=nu_max`.
    chol_h: Vec<Cholesky>,
    chol_s: Vec<Cholesky>,
    value: PolicyValueScratch,
    row_x: Vec<f64>,
    row_u: Vec<f64>,
}

/// The reduced Hessian of the active-set QP is not positive definite at a knot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct NotPositiveOnActiveSet {
    pub knot: usize,
}

impl ActiveSetGains {
    /// Buffers for `problem`.
    pub(crate) fn new(problem: &ShootingProblem) -> Self {
        let t_max = problem.horizon();
        let ndx = problem.ndx();
        let nu_max = problem.nu_max();
        let nus: Vec<usize> = (0..t_max).map(|t| problem.node(t).nu()).collect();
        // A bound row gives at most one active row, a cone block of three at most four.
        let ng_max = (0..t_max)
            .map(|t| problem.node(t).data().g.len())
            .chain(std::iter::once(problem.terminal().data().g.len()))
            .max()
            .unwrap_or(0);
        let cap = 2 * ng_max + ndx;
        Self {
            K: nus.iter().map(|&nu| zeros(nu, ndx)).collect(),
            k: nus.iter().map(|&nu| vec![0.0; nu]).collect(),
            Vx: vec![vec![0.0; ndx]; t_max + 1],
            Vxx: vec![zeros(ndx, ndx); t_max + 1],
            rows_x: zeros(ndx, cap),
            rows_u: zeros(nu_max, cap),
            ex: zeros(ndx, nu_max),
            eu: zeros(nu_max, nu_max),
            pending: zeros(ndx, ndx),
            n_pending: 0,
            curvature: zeros(ndx + nu_max, ndx + nu_max),
            Qxx: zeros(ndx, ndx),
            Qxu: zeros(ndx, nu_max),
            Quu: zeros(nu_max, nu_max),
            Qx: vec![0.0; ndx],
            Qu: vec![0.0; nu_max],
            vxp: vec![0.0; ndx],
            VF: zeros(ndx, ndx),
            VFu: zeros(ndx, nu_max),
            Qux: zeros(nu_max, ndx),
            extra: zeros(nu_max, ndx),
            Y: zeros(nu_max, nu_max),
            S: zeros(nu_max, nu_max),
            M: zeros(nu_max, ndx),
            m0: vec![0.0; nu_max],
            m: vec![0.0; nu_max],
            chol_h: (0..=nu_max).map(Cholesky::new).collect(),
            chol_s: (0..=nu_max).map(Cholesky::new).collect(),
            value: PolicyValueScratch::new(ndx, nu_max),
            row_x: vec![0.0; ndx],
            row_u: vec![0.0; nu_max],
        }
    }

    /// The gains at the problem's last `calc_diff` and the QP's last
    /// solution; `fs` are the gaps of that iterate, `tol` the activity tolerance.
    pub(crate) fn compute(
        &mut self,
        problem: &ShootingProblem,
        qp: &HorizonQp,
        fs: &[Vec<f64>],
        tol: f64,
    ) -> Result<(), NotPositiveOnActiveSet> {
        let t_max = problem.horizon();
        let ndx = problem.ndx();
        let term = problem.terminal().data();
        // The terminal knot: its active rows are all pure-state.
        let n = self.active_rows(problem, qp, t_max, tol);
        let vxx = &mut self.Vxx[t_max];
        copy(vxx.as_mut(), term.Lxx.as_ref());
        add(vxx.as_mut(), self.curvature.as_ref().submatrix(0, 0, ndx, ndx));
        symmetrize(vxx.as_mut());
        self.Vx[t_max].copy_from_slice(&term.Lx);
        self.n_pending = 0;
        for r in 0..n {
            self.row_x.copy_from_slice(self.rows_x.col_as_slice(r));
            let size = norm(&self.row_x);
            if size > 0.0 {
                self.carry(size);
            }
        }
        for t in (0..t_max).rev() {
            self.knot(problem, qp, fs, tol, t)?;
        }
        Ok(())
    }

    /// One knot of the backward recursion.
    fn knot(
        &mut self,
        problem: &ShootingProblem,
        qp: &HorizonQp,
        fs: &[Vec<f64>],
        tol: f64,
        t: usize,
    ) -> Result<(), NotPositiveOnActiveSet> {
        let ndx = problem.ndx();
        let d = problem.node(t).data();
        let nu = d.Lu.len();
        // V'(δx') with δx' = Fx δx + Fu δu + f̄: gradient Vx + Vxx f̄.
        let (Vxx_n, Vx_n) = (&self.Vxx[t + 1], &self.Vx[t + 1]);
        self.vxp.copy_from_slice(Vx_n);
        gemv(&mut self.vxp, Op::Add, Vxx_n.as_ref(), &fs[t + 1], 1.0);
        self.Qx.copy_from_slice(&d.Lx);
        gemv_t(&mut self.Qx, Op::Add, d.Fx.as_ref(), &self.vxp, 1.0);
        let Qu = &mut self.Qu[..nu];
        Qu.copy_from_slice(&d.Lu);
        gemv_t(Qu, Op::Add, d.Fu.as_ref(), &self.vxp, 1.0);
        gemm(self.VF.as_mut(), Op::Set, Vxx_n.as_ref(), d.Fx.as_ref(), 1.0);
        gemm(
            self.VFu.as_mut().subcols_mut(0, nu),
            Op::Set,
            Vxx_n.as_ref(),
            d.Fu.as_ref(),
            1.0,
        );

        let n_own = self.active_rows(problem, qp, t, tol);
        let c = self.curvature.as_ref();
        let mut Qxx = self.Qxx.as_mut();
        copy(Qxx.as_mut(), d.Lxx.as_ref());
        gemm(Qxx.as_mut(), Op::Add, d.Fx.transpose(), self.VF.as_ref(), 1.0);
        add(Qxx.as_mut(), c.submatrix(0, 0, ndx, ndx));
        symmetrize(Qxx.as_mut());
        let mut Qxu = self.Qxu.as_mut().subcols_mut(0, nu);
        copy(Qxu.as_mut(), d.Lxu.as_ref());
        gemm(
            Qxu.as_mut(),
            Op::Add,
            d.Fx.transpose(),
            self.VFu.as_ref().subcols(0, nu),
            1.0,
        );
        add(Qxu.as_mut(), c.submatrix(0, ndx, ndx, nu));
        let mut Quu = self.Quu.as_mut().submatrix_mut(0, 0, nu, nu);
        copy(Quu.as_mut(), d.Luu.as_ref());
        gemm(
            Quu.as_mut(),
            Op::Add,
            d.Fu.transpose(),
            self.VFu.as_ref().subcols(0, nu),
            1.0,
        );
        add(Quu.as_mut(), c.submatrix(ndx, ndx, nu, nu));
        symmetrize(Quu.as_mut());

        // The carried rows through this knot's dynamics, after its own.
        let mut n = n_own;
        for p in 0..self.n_pending {
            let pr = self.pending.col_as_slice(p);
            gemv_t(self.rows_x.col_as_slice_mut(n), Op::Set, d.Fx.as_ref(), pr, 1.0);
            gemv_t(
                &mut self.rows_u.col_as_slice_mut(n)[..nu],
                Op::Set,
                d.Fu.as_ref(),
                pr,
                1.0,
            );
            n += 1;
        }
        let na = self.split(n, nu);
        self.gains(t, ndx, nu, na)?;
        policy_value(
            self.Qxx.as_ref(),
            self.Qxu.as_ref().subcols(0, nu),
            self.Quu.as_ref().submatrix(0, 0, nu, nu),
            &self.Qx,
            &self.Qu[..nu],
            self.K[t].as_ref(),
            &self.k[t],
            &mut self.value,
            self.Vxx[t].as_mut(),
            &mut self.Vx[t],
        );
        Ok(())
    }

    /// `K`, `k` at knot `t` from `Q` and the `na` rows in `ex`, `eu`.
    fn gains(&mut self, t: usize, ndx: usize, nu: usize, na: usize) -> Result<(), NotPositiveOnActiveSet> {
        if nu == 0 {
            return Ok(());
        }
        let fail = NotPositiveOnActiveSet { knot: t };
        let Quu = self.Quu.as_ref().submatrix(0, 0, nu, nu);
        let scale = 1.0 + (0..nu).fold(0.0f64, |m, i| m.max(Quu[(i, i)].abs()));
        let rho = scale;
        let (eu, ex) = (
            self.eu.as_ref().submatrix(0, 0, nu, na),
            self.ex.as_ref().subcols(0, na),
        );
        // H = Quu + 1e-12·scale·I + ρ E_uᵀE_u, in the factor's storage.
        let chol = &mut self.chol_h[nu];
        let mut h = chol.storage_mut();
        copy(h.as_mut(), Quu);
        add_diagonal(h.as_mut(), 1e-12 * scale);
        gemm(h.as_mut(), Op::Add, eu, eu.transpose(), rho);
        chol.factor_in_place().map_err(|_| fail)?;
        let mut Qux = self.Qux.as_mut().subrows_mut(0, nu);
        copy_transpose(Qux.as_mut(), self.Qxu.as_ref().subcols(0, nu));
        let mut extra = self.extra.as_mut().subrows_mut(0, nu);
        gemm(extra.as_mut(), Op::Set, eu, ex.transpose(), rho);
        let K = &mut self.K[t];
        let k = &mut self.k[t];
        gains_from_factor(chol, Qux.as_ref(), Some(extra.as_ref()), K.as_mut());
        k.copy_from_slice(&self.Qu[..nu]);
        chol.solve_vec_in_place(k);
        if na == 0 {
            return Ok(());
        }
        // Y = H⁻¹E_uᵀ, S = E_uY.
        let mut Y = self.Y.as_mut().submatrix_mut(0, 0, nu, na);
        copy(Y.as_mut(), eu);
        chol.solve_in_place(Y.as_mut());
        let mut S = self.S.as_mut().submatrix_mut(0, 0, na, na);
        gemm(S.as_mut(), Op::Set, eu.transpose(), Y.as_ref(), 1.0);
        // M = S⁻¹(E_uK₀ − E_x), m = S⁻¹E_uk₀ (one factorisation, by the kernel).
        let mut M = self.M.as_mut().subrows_mut(0, na);
        copy_transpose(M.as_mut(), ex);
        let mut EuK = self.extra.as_mut().subrows_mut(0, na);
        gemm(EuK.as_mut(), Op::Set, eu.transpose(), K.as_ref(), 1.0);
        for j in 0..ndx {
            for i in 0..na {
                EuK[(i, j)] -= M[(i, j)];
            }
        }
        let m0 = &mut self.m0[..na];
        gemv_t(m0, Op::Set, eu, k, 1.0);
        let m = &mut self.m[..na];
        feedback_gains(&mut self.chol_s[na], S.as_ref(), EuK.as_ref(), None, m0, M.as_mut(), m).map_err(|_| fail)?;
        // K = K₀ − YM, k = k₀ − Ym.
        gemm(K.as_mut(), Op::Add, Y.as_ref(), M.as_ref(), -1.0);
        gemv(k, Op::Add, Y.as_ref(), m, -1.0);
        Ok(())
    }

    /// Writes the active rows `[C_x C_u]` of knot `t` (the terminal one at
    /// `t = T`, without control) at the QP's last solution into the first
    /// columns of `rows_x`, `rows_u`, and the curvature `Σ λ Gᵀ ∇²‖f_t‖ G`
    /// of its active cones (on `(δx, δu)`) into `curvature`; returns the
    /// number of rows.
    fn active_rows(&mut self, problem: &ShootingProblem, qp: &HorizonQp, t: usize, tol: f64) -> usize {
        let terminal = t == problem.horizon();
        let node = if terminal { problem.terminal() } else { problem.node(t) };
        let (ndx, nu) = (problem.ndx(), if terminal { 0 } else { node.nu() });
        self.curvature
            .as_mut()
            .submatrix_mut(0, 0, ndx + nu, ndx + nu)
            .fill(0.0);
        let Some(layout) = node.constraints() else {
            return 0;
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
        // Column `n` of the rows: Σ w_i G[r_i, :].
        let (rows_x, rows_u) = (&mut self.rows_x, &mut self.rows_u);
        let mut push = |n: &mut usize, combo: &[(usize, f64)]| {
            let (cx, cu) = (rows_x.col_as_slice_mut(*n), &mut rows_u.col_as_slice_mut(*n)[..nu]);
            cx.fill(0.0);
            cu.fill(0.0);
            for &(r, w) in combo {
                for j in 0..ndx {
                    cx[j] += w * d.Gx[(r, j)];
                }
                for j in 0..nu {
                    cu[j] += w * d.Gu[(r, j)];
                }
            }
            *n += 1;
        };
        let mut n = 0;
        for b in layout.blocks() {
            match &b.kind {
                ConstraintKind::Bounds { lb, ub } => {
                    for (k, r) in b.rows().enumerate() {
                        let v = moved(r);
                        let scale = 1.0 + lb[k].abs().min(ub[k].abs()).min(v.abs());
                        let near = |bound: f64| bound.is_finite() && (v - bound).abs() <= tol * scale;
                        if lb[k] == ub[k] || near(lb[k]) || near(ub[k]) {
                            push(&mut n, &[(r, 1.0)]);
                        }
                    }
                }
                &ConstraintKind::FrictionCone { mu, min_normal } => {
                    let r0 = b.start;
                    let f = [moved(r0), moved(r0 + 1), moved(r0 + 2)];
                    let ft = f[0].hypot(f[1]);
                    let scale = 1.0 + f[2].abs();
                    if min_normal > 0.0 && (f[2] - min_normal).abs() <= tol * scale {
                        push(&mut n, &[(r0 + 2, 1.0)]);
                    }
                    if f[2].abs() + ft <= tol * scale {
                        // At the apex: the whole force is pinned.
                        for r in r0..r0 + 3 {
                            push(&mut n, &[(r, 1.0)]);
                        }
                    } else if (mu * f[2] - ft).abs() <= tol * scale {
                        // On the surface: its normal (−f_t/‖f_t‖, μ).
                        push(&mut n, &[(r0, -f[0] / ft), (r0 + 1, -f[1] / ft), (r0 + 2, mu)]);
                        // λ ∇²‖f_t‖ = λ (I − t̂t̂ᵀ)/‖f_t‖ on the tangential rows.
                        let lambda = qp.cone_multiplier(t, r0).max(0.0);
                        let that = [f[0] / ft, f[1] / ft];
                        let h = |a: usize, b: usize| lambda * ((a == b) as u8 as f64 - that[a] * that[b]) / ft;
                        let g = |a: usize, j: usize| {
                            if j < ndx {
                                d.Gx[(r0 + a, j)]
                            } else {
                                d.Gu[(r0 + a, j - ndx)]
                            }
                        };
                        for j in 0..ndx + nu {
                            let (g0j, g1j) = (g(0, j), g(1, j));
                            for i in 0..ndx + nu {
                                let (g0i, g1i) = (g(0, i), g(1, i));
                                self.curvature[(i, j)] +=
                                    h(0, 0) * g0i * g0j + h(0, 1) * (g0i * g1j + g1i * g0j) + h(1, 1) * g1i * g1j;
                            }
                        }
                    }
                }
            }
        }
        n
    }

    /// Splits the `n` stacked rows, taken in order (a row's priority is its
    /// position: the knot's own rows before those carried from later
    /// knots), into combinations the control can meet, written to `ex`,
    /// `eu` with orthonormal control parts (Gram–Schmidt: each row minus its
    /// projection on the rows kept before it is kept if its control part
    /// survives), and pure-state remainders, carried on; returns how many
    /// were kept.
    fn split(&mut self, n: usize, nu: usize) -> usize {
        self.n_pending = 0;
        let mut na = 0;
        for i in 0..n {
            self.row_x.copy_from_slice(self.rows_x.col_as_slice(i));
            self.row_u[..nu].copy_from_slice(&self.rows_u.col_as_slice(i)[..nu]);
            let (rx, ru) = (&mut self.row_x, &mut self.row_u[..nu]);
            let size = norm(ru).max(norm(rx));
            if size == 0.0 {
                continue;
            }
            for j in 0..na {
                let (ex, eu) = (self.ex.col_as_slice(j), &self.eu.col_as_slice(j)[..nu]);
                let a = dot(ru, eu);
                axpy(rx, -a, ex);
                axpy(ru, -a, eu);
            }
            let nr = norm(ru);
            if nr > DEPENDENT * size && na < nu {
                for (e, v) in self.ex.col_as_slice_mut(na).iter_mut().zip(rx.iter()) {
                    *e = v / nr;
                }
                for (e, v) in self.eu.col_as_slice_mut(na)[..nu].iter_mut().zip(ru.iter()) {
                    *e = v / nr;
                }
                na += 1;
            } else {
                self.carry(size);
            }
        }
        na
    }

    /// Carries the pure-state row in `row_x` (of original size `size`) to
    /// the previous knot: orthonormalised against the rows carried so far,
    /// dropped if dependent on them.
    fn carry(&mut self, size: f64) {
        let rx = &mut self.row_x;
        for p in 0..self.n_pending {
            let pr = self.pending.col_as_slice(p);
            let a = dot(rx, pr);
            axpy(rx, -a, pr);
        }
        let nr = norm(rx);
        if nr > DEPENDENT * size && self.n_pending < rx.len() {
            for (e, v) in self.pending.col_as_slice_mut(self.n_pending).iter_mut().zip(rx.iter()) {
                *e = v / nr;
            }
            self.n_pending += 1;
        }
    }
}

/// `a += b` (same shapes).
fn add(mut a: MatMut<'_, f64>, b: MatRef<'_, f64>) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            a[(i, j)] += b[(i, j)];
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

/// `y += a x`.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}
