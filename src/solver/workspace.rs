//! The shared state of the DDP-family solvers: iterate, trial, gaps, the
//! quadratic model of the value function and the gains, all preallocated.
#![allow(non_snake_case)]

use super::boxqp::{BoxQp, BoxQpOptions};
use crate::action::has_control_limits;
use crate::linalg::{
    add_diagonal, copy, dot, fill_zero, gemm, gemm_lower, gemv, gemv_t, mat_finite, mirror_lower, norm_inf, zeros,
    Cholesky, Mat, Op,
};
use crate::problem::ShootingProblem;
use crate::solver::gains::{feedback_gains, gains_from_factor};

/// Why a backward pass failed at a knot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BackwardFailure {
    /// `Quu` is not positive definite.
    NotPositiveDefinite(usize),
    /// `Vx` or `Vxx` is not finite.
    NonFinite(usize),
}

/// What the box-constrained variant adds (Crocoddyl's `SolverBoxFDDP` members).
pub(crate) struct BoxGains {
    /// The QP solver, sized for the largest control dimension.
    pub qp: BoxQp,
    /// `Quu⁻¹` restricted to the free controls (zero rows and columns on
    /// the clamped ones), at the knots where the box QP ran.
    pub quu_inv: Vec<Mat<f64>>,
    /// Rows of `Qux` on the free controls, and their gains (nu_max × ndx).
    qux_f: Mat<f64>,
    kf: Mat<f64>,
    /// Bounds of the control step, `u_lb − u`, `u_ub − u` (length nu_max).
    du_lb: Vec<f64>,
    du_ub: Vec<f64>,
}

impl BoxGains {
    /// The box-constrained gains (Box-FDDP) for `problem`, whose workspace is `ws`.
    pub(crate) fn new(problem: &ShootingProblem, ws: &Workspace) -> Self {
        let nu_max = problem.nu_max();
        Self {
            qp: BoxQp::with_options(nu_max, BoxQpOptions::box_fddp()),
            quu_inv: ws.Quu.iter().map(|q| zeros(q.nrows(), q.ncols())).collect(),
            qux_f: zeros(nu_max, problem.ndx()),
            kf: zeros(nu_max, problem.ndx()),
            du_lb: vec![0.0; nu_max],
            du_ub: vec![0.0; nu_max],
        }
    }
}

/// Buffers and scalars of one solver (Crocoddyl's `SolverDDP` members).
pub(crate) struct Workspace {
    pub xs: Vec<Vec<f64>>,
    pub us: Vec<Vec<f64>>,
    pub xs_try: Vec<Vec<f64>>,
    pub us_try: Vec<Vec<f64>>,
    /// Tangent deviations, one per knot including the terminal one.
    pub dx: Vec<Vec<f64>>,
    /// Gaps `f̄_0 = x0 ⊖ x_0`, `f̄_{t+1} = f(x_t, u_t) ⊖ x_{t+1}`.
    pub fs: Vec<Vec<f64>>,
    pub Vxx: Vec<Mat<f64>>,
    pub Vx: Vec<Vec<f64>>,
    pub Qxu: Vec<Mat<f64>>,
    pub Quu: Vec<Mat<f64>>,
    pub Qu: Vec<Vec<f64>>,
    pub K: Vec<Mat<f64>>,
    pub k: Vec<Vec<f64>>,
    pub Quuk: Vec<Vec<f64>>,
    llt: Vec<Cholesky>,
    FxTVxx: Mat<f64>,
    FuTVxx: Vec<Mat<f64>>,
    /// Scratch vectors of size ndx and nx.
    pub tmp_dx: Vec<f64>,
    pub tmp_x: Vec<f64>,

    pub cost: f64,
    pub cost_try: f64,
    pub preg: f64,
    pub stop: f64,
    /// Expected improvement `(d₀, d₁)`: `ΔV(α) = α(d₀ + ½αd₁)`.
    pub d: [f64; 2],
    pub dV: f64,
    pub dV_exp: f64,
    pub steplength: f64,
    pub ffeas: f64,
    pub is_feasible: bool,
    pub was_feasible: bool,
    pub iter: usize,
    /// FDDP's gap terms of the expected improvement.
    pub dg: f64,
    pub dq: f64,
}

impl Workspace {
    pub(crate) fn new(problem: &ShootingProblem) -> Self {
        let t = problem.horizon();
        let (nx, ndx) = (problem.nx(), problem.ndx());
        let nus: Vec<usize> = (0..t).map(|i| problem.node(i).nu()).collect();
        let (xs, us) = problem.zero_trajectory();
        Self {
            xs_try: xs.clone(),
            us_try: us.clone(),
            xs,
            us,
            dx: vec![vec![0.0; ndx]; t + 1],
            fs: vec![vec![0.0; ndx]; t + 1],
            Vxx: vec![zeros(ndx, ndx); t + 1],
            Vx: vec![vec![0.0; ndx]; t + 1],
            Qxu: nus.iter().map(|&nu| zeros(ndx, nu)).collect(),
            Quu: nus.iter().map(|&nu| zeros(nu, nu)).collect(),
            Qu: nus.iter().map(|&nu| vec![0.0; nu]).collect(),
            K: nus.iter().map(|&nu| zeros(nu, ndx)).collect(),
            k: nus.iter().map(|&nu| vec![0.0; nu]).collect(),
            Quuk: nus.iter().map(|&nu| vec![0.0; nu]).collect(),
            llt: nus.iter().map(|&nu| Cholesky::new(nu)).collect(),
            FxTVxx: zeros(ndx, ndx),
            FuTVxx: nus.iter().map(|&nu| zeros(nu, ndx)).collect(),
            tmp_dx: vec![0.0; ndx],
            tmp_x: vec![0.0; nx],
            cost: 0.0,
            cost_try: 0.0,
            preg: 0.0,
            stop: 0.0,
            d: [0.0; 2],
            dV: 0.0,
            dV_exp: 0.0,
            steplength: 1.0,
            ffeas: 0.0,
            is_feasible: false,
            was_feasible: false,
            iter: 0,
            dg: 0.0,
            dq: 0.0,
        }
    }

    /// Copies the trial into the iterate (Crocoddyl's `setCandidate`).
    pub(crate) fn accept_trial(&mut self, is_feasible: bool) {
        for (a, b) in self.xs.iter_mut().zip(&self.xs_try) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.us.iter_mut().zip(&self.us_try) {
            a.copy_from_slice(b);
        }
        self.is_feasible = is_feasible;
    }

    /// Gaps of the current iterate from the knots' last `calc`, and their largest ∞-norm.
    pub(crate) fn compute_gaps(&mut self, problem: &ShootingProblem) {
        let state = problem.terminal().state();
        state.diff(&self.xs[0], problem.x0(), &mut self.fs[0]);
        let mut ffeas = norm_inf(&self.fs[0]);
        for t in 0..problem.horizon() {
            let n = problem.node(t);
            n.state().diff(&self.xs[t + 1], &n.data().xnext, &mut self.fs[t + 1]);
            ffeas = ffeas.max(norm_inf(&self.fs[t + 1]));
        }
        self.ffeas = ffeas;
    }

    /// The Riccati sweep (Crocoddyl's `backwardPass`): the quadratic model of
    /// the Q function at each knot,
    /// `Qx = Lx + FxᵀV'x`, `Qu = Lu + FuᵀV'x`, `Qxx = Lxx + FxᵀV'xxFx`,
    /// `Qxu = Lxu + FxᵀV'xxFu`, `Quu = Luu + FuᵀV'xxFu + μI`,
    /// the gains `K = Quu⁻¹Qxuᵀ`, `k = Quu⁻¹Qu`, and the value function
    /// `Vx = Qx − KᵀQu`, `Vxx = sym(Qxx − QxuK) + μI`, with `Vx += Vxx f̄`
    /// when the iterate has gaps. `Lxx` is taken as symmetric (its lower
    /// triangle is read). With `boxed` (Box-FDDP), knots with control bounds
    /// take their gains from the box QP while the iterate is feasible.
    pub(crate) fn backward_pass(
        &mut self,
        problem: &ShootingProblem,
        mut boxed: Option<&mut BoxGains>,
    ) -> Result<(), BackwardFailure> {
        let horizon = problem.horizon();
        let preg = self.preg;
        let dt = problem.terminal().data();
        copy(self.Vxx[horizon].as_mut(), dt.Lxx.as_ref());
        add_diagonal(self.Vxx[horizon].as_mut(), preg);
        self.Vx[horizon].copy_from_slice(&dt.Lx);
        if !self.is_feasible {
            gemv(
                &mut self.Vx[horizon],
                Op::Add,
                self.Vxx[horizon].as_ref(),
                &self.fs[horizon],
                1.0,
            );
        }
        for t in (0..horizon).rev() {
            let node = problem.node(t);
            let d = node.data();
            let nu = node.nu();
            let (vcur, vnext) = self.Vxx.split_at_mut(t + 1);
            let Vxx_n = &vnext[0];
            let (vxcur, vxnext) = self.Vx.split_at_mut(t + 1);
            let Vx_n = &vxnext[0];

            // Qxx and Qx are built in Vxx and Vx, which the control terms
            // then update (Qxx, Qx are not needed after the knot).
            let Vxx = &mut vcur[t];
            let Vx = &mut vxcur[t];
            copy(Vxx.as_mut(), d.Lxx.as_ref());
            Vx.copy_from_slice(&d.Lx);
            gemm(self.FxTVxx.as_mut(), Op::Set, d.Fx.transpose(), Vxx_n.as_ref(), 1.0);
            gemm_lower(Vxx.as_mut(), Op::Add, self.FxTVxx.as_ref(), d.Fx.as_ref(), 1.0);
            gemv_t(Vx, Op::Add, d.Fx.as_ref(), Vx_n, 1.0);
            if nu > 0 {
                let Qxu = &mut self.Qxu[t];
                let Quu = &mut self.Quu[t];
                let Qu = &mut self.Qu[t];
                copy(Qxu.as_mut(), d.Lxu.as_ref());
                copy(Quu.as_mut(), d.Luu.as_ref());
                Qu.copy_from_slice(&d.Lu);
                let FuTVxx = &mut self.FuTVxx[t];
                gemm(FuTVxx.as_mut(), Op::Set, d.Fu.transpose(), Vxx_n.as_ref(), 1.0);
                gemm(Qxu.as_mut(), Op::Add, self.FxTVxx.as_ref(), d.Fu.as_ref(), 1.0);
                gemm(Quu.as_mut(), Op::Add, FuTVxx.as_ref(), d.Fu.as_ref(), 1.0);
                gemv_t(Qu, Op::Add, d.Fu.as_ref(), Vx_n, 1.0);
                add_diagonal(Quu.as_mut(), preg);

                // Gains: from the box QP at a knot with control bounds when
                // the iterate is feasible (Box-FDDP), else K = Quu⁻¹Qxuᵀ, k = Quu⁻¹Qu.
                let limits = match (&boxed, self.is_feasible) {
                    (Some(_), true) => node.control_limits().filter(|(lb, ub)| has_control_limits(lb, ub)),
                    _ => None,
                };
                let K = &mut self.K[t];
                let k = &mut self.k[t];
                match (limits, boxed.as_deref_mut()) {
                    (Some((lb, ub)), Some(bx)) => {
                        // δu = argmin ½δuᵀQuuδu + Quᵀδu on u_lb − u ≤ δu ≤ u_ub − u,
                        // warm-started (as Crocoddyl does) from the previous k.
                        let u = &self.us[t];
                        for i in 0..nu {
                            bx.du_lb[i] = lb[i] - u[i];
                            bx.du_ub[i] = ub[i] - u[i];
                        }
                        bx.qp
                            .solve(Quu.as_ref(), Qu, &bx.du_lb[..nu], &bx.du_ub[..nu], k)
                            .map_err(|_| BackwardFailure::NotPositiveDefinite(t))?;
                        let qp = &mut bx.qp;
                        let inv = qp.hff_inv();
                        let quu_inv = &mut bx.quu_inv[t];
                        fill_zero(quu_inv.as_mut());
                        for (a, &fa) in qp.free().iter().enumerate() {
                            for (b, &fb) in qp.free().iter().enumerate() {
                                quu_inv[(fa, fb)] = inv[(a, b)];
                            }
                        }
                        // K = Quu⁻¹Qux on the free controls (the QP's factor
                        // of H_ff, through the shared kernel), 0 on the clamped.
                        let (free, factor) = qp.free_and_factor();
                        let nf = free.len();
                        let mut qux_f = bx.qux_f.as_mut().submatrix_mut(0, 0, nf, K.ncols());
                        for (a, &fa) in free.iter().enumerate() {
                            for j in 0..K.ncols() {
                                qux_f[(a, j)] = Qxu[(j, fa)];
                            }
                        }
                        let mut kf = bx.kf.as_mut().submatrix_mut(0, 0, nf, K.ncols());
                        gains_from_factor(factor, qux_f.as_ref(), None, kf.as_mut());
                        fill_zero(K.as_mut());
                        for (a, &fa) in free.iter().enumerate() {
                            for j in 0..K.ncols() {
                                K[(fa, j)] = kf[(a, j)];
                            }
                        }
                        for (ki, xi) in k.iter_mut().zip(qp.x()) {
                            *ki = -xi;
                        }
                        // No first-order progress along clamped controls: this
                        // enters the expected improvement and the stopping test.
                        for &c in qp.clamped() {
                            Qu[c] = 0.0;
                        }
                    }
                    _ => feedback_gains(&mut self.llt[t], Quu.as_ref(), Qxu.transpose(), None, Qu, K.as_mut(), k)
                        .map_err(|_| BackwardFailure::NotPositiveDefinite(t))?,
                }

                // Value function.
                gemv(&mut self.Quuk[t], Op::Set, Quu.as_ref(), k, 1.0);
                gemv_t(Vx, Op::Add, K.as_ref(), Qu, -1.0);
                gemm_lower(Vxx.as_mut(), Op::Add, Qxu.as_ref(), K.as_ref(), -1.0);
            }
            // Qxx and Vxx are symmetric: only their lower triangles are
            // computed, then mirrored (Crocoddyl computes both halves and
            // averages them, which is the same up to rounding).
            mirror_lower(Vxx.as_mut());
            add_diagonal(Vxx.as_mut(), preg);
            if !self.is_feasible {
                gemv(Vx, Op::Add, Vxx.as_ref(), &self.fs[t], 1.0);
            }
            if !norm_inf(Vx).is_finite() || !mat_finite(Vxx) {
                return Err(BackwardFailure::NonFinite(t));
            }
        }
        Ok(())
    }

    /// DDP's expected improvement `d₀ = Σ Quᵀk`, `d₁ = −Σ kᵀQuu k`.
    pub(crate) fn expected_improvement_ddp(&mut self) {
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for t in 0..self.k.len() {
            d0 += dot(&self.Qu[t], &self.k[t]);
            d1 -= dot(&self.k[t], &self.Quuk[t]);
        }
        self.d = [d0, d1];
    }

    /// `μ ← min(μ·factor, max)`; from `μ = 0` (allowed as initial value) it
    /// jumps to `max(min, 1e-9)` so that the schedule can progress.
    pub(crate) fn increase_regularization(&mut self, factor: f64, min: f64, max: f64) {
        let base = if self.preg > 0.0 {
            self.preg * factor
        } else {
            min.max(1e-9)
        };
        self.preg = base.min(max);
    }

    pub(crate) fn decrease_regularization(&mut self, factor: f64, min: f64) {
        self.preg = (self.preg / factor).max(min);
    }
}
