//! The exact risk-sensitive backward pass on the augmented system of
//! [`super::filter`] (discrete LEQG, Jacobson 1973; with measurement noise
//! through the estimator, Ponton et al., paper §II-D).
//!
//! The cost-to-go is `J_t(z) = (1/σ) log E exp(σ·(cost from t))` for the
//! applied policy, quadratic in `z = (δx, e)` (`e = δx − δx̂` the estimation
//! error): `J_t(z) = ½zᵀS_t z + s_tᵀz + c_t`. In these coordinates `Ã` is
//! block diagonal, `B̃ = [B; 0]`, the cost sees the first block only and the
//! measurement noise the second. One step back from `(S', s', c')` at `t + 1`:
//!
//! 1. The expectation over `ξ ~ N(0, I)` of the next state `μ + L̃ξ`
//!    (paper eq. 12): with `P = S'L̃`, `RRᵀ = I − σL̃ᵀS'L̃` (Cholesky; its
//!    failure is the risk breakdown: the expectation is infinite) and
//!    `Z = P R⁻ᵀ`, `w = R⁻¹L̃ᵀs'`,
//!    `Ŝ = S' + σZZᵀ`, `ŝ = s' + σZw`,
//!    `ĉ = c' + (σ/2)‖w‖² − (1/2σ) log det(I − σL̃ᵀS'L̃)`
//!    (this is `Ŝ = S' + σS'L̃WL̃ᵀS'`, `W = (I − σL̃ᵀS'L̃)⁻¹`; the log-det is
//!    taken from the factor without cancellation; at `σ = 0`,
//!    `ĉ = c' + ½ tr L̃ᵀS'L̃`). The sources `ξ = (ω, γ)` are independent,
//!    `L̃ = [L_ω, L_γ]`, so `E_ξ = E_γ E_ω` exactly: the step is applied with
//!    `L_ω = [C_f; X_e]` to `(S', s', c')` and then with `L_γ = [0; −Y]` to
//!    the result, two factorisations of sizes `nω`, `nγ` instead of one of
//!    `nω + nγ` (the log-dets add up). With `X_e = C_f` (predictor) and
//!    `C_f` diagonal, `P_ω = (S'_{·x} + S'_{·e})C_f` is a scaling;
//!    `P_γ = −Ŝ_{·e}Y` ([`Block::products`]). At σ = 0 on a stationary,
//!    feasible nominal `S_{xe} = 0` and `s_e = 0` (the value is
//!    `½δxᵀVδx + ½eᵀNe + Vxᵀδx + c`), so `P_γ = [0; −NY]` and `L_γᵀs' = 0`:
//!    to first order in σ the measurement noise moves only the e–e block,
//!    which the gains of step 3 do not read, and it changes them at O(σ²)
//!    (the book's worked example).
//! 2. The Q function of `μ = Ãz + B̃δu + f̃`, `Ã = diag(A, A_e)`
//!    (`A_e = A − G Mx`): `Quu = Luu + BᵀŜ_{xx}B`, `Qu = Lu + Bᵀŝ_{f,x}`,
//!    `Quz = [Lux + BᵀŜ_{xx}A, BᵀŜ_{xe}A_e]`, `Qzz = [[Lxx + AᵀŜ_{xx}A,
//!    AᵀŜ_{xe}A_e], [·, A_eᵀŜ_{ee}A_e]]`, `Qz = [Lx + Aᵀŝ_{f,x}; A_eᵀŝ_{f,e}]`
//!    with `ŝ_f = ŝ + Ŝ_{·x}f` (gaps, as FDDP).
//! 3. The policy of eq. (16): `δu = −k − K δx̂ = −k − K̃z`, `K̃ = [K, −K]`,
//!    with `K = Quu⁻¹Qux` (the derivative along `δx̂` at fixed `e` is the
//!    one along `δx`) and `k = Quu⁻¹Qu` (Crocoddyl's signs; regularisation
//!    `μ` on `Quu`). In the paper's coordinates `(δx, δx̂)` this is
//!    `K = Kˣ + Kˣ̂`.
//! 4. The value of that policy (not of the unconstrained minimiser):
//!    `S = Qzz − K̃ᵀQuz − QuzᵀK̃ + K̃ᵀQuuK̃`, `s = Qz − K̃ᵀQu − Quzᵀk +
//!    K̃ᵀQuu k`, `c = Q₀ − Quᵀk + ½kᵀQuu k` (with the true `Quu`).
//!
//! Without a measurement (`nz = ndx`) the same recursion is iterative LEQG
//! on `δx` alone. A second linear recursion `(s⁰, c⁰)` evaluates the same
//! feedback without the feed-forward step: the objective of the current
//! nominal trajectory, the line search's merit.
#![allow(non_snake_case)]

use super::filter::{Filter, KnotFilter};
use crate::linalg::small::{gemv_cols, gemv_t_cols, Prefetch};
use crate::linalg::{
    add_diagonal, col_slice, col_slice_mut, copy, copy_transpose, dot, fill_zero, gemm, gemm_lower, mat_finite,
    mirror_lower, quad_form, quad_form_lower, slice_finite, zeros, Cholesky, Mat, MatMut, MatRef, Op,
};
use crate::noise::Noise;
use crate::problem::ShootingProblem;
use crate::solver::gains::feedback_gains;
use crate::solver::workspace::Workspace;

/// Why a risk-sensitive sweep failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SweepFailure {
    /// `I − σL̃ᵀS'L̃` is not positive definite at this knot (`None`: at the
    /// initial-state uncertainty).
    Breakdown(Option<usize>),
    /// `Quu` is not positive definite.
    NotPositiveDefinite(usize),
    /// The value function is not finite.
    NonFinite(usize),
}

/// The objective of the local model: `merit` for the nominal trajectory
/// under the feedback, `predicted` after the full feed-forward step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Objective {
    pub merit: f64,
    pub predicted: f64,
}

pub(crate) struct Sweep {
    /// The value Hessians `S_t`, kept only on request
    /// ([`Self::keep_value_hessians`]; empty otherwise).
    pub S: Vec<Mat<f64>>,
    /// The sweep's working value Hessians: `S_t` being formed, and
    /// `S_{t+1}`, on which the expectation works in place.
    cur: Mat<f64>,
    next: Mat<f64>,
    pub s: Vec<Vec<f64>>,
    pub c: Vec<f64>,
    s0: Vec<Vec<f64>>,
    c0: Vec<f64>,
    /// `Quz` of the knot (`nu × nz`, the largest `nu`).
    Quz: Mat<f64>,
    /// `A − G` and `Y` of the knot when the filter leaves them to the sweep
    /// ([`KnotFilter::error_blocks`]).
    ae: Mat<f64>,
    y: Mat<f64>,
    /// The factors of `Quu`, one per size, reused across the knots (kept
    /// hot in cache).
    chols: CholPool,
    /// The factors of `I − σL_bᵀŜL_b` (ω and γ blocks), one per size, with a
    /// panel of `nz` rows for `Z = P R⁻ᵀ`.
    panels: CholPool,
    chol_0: Cholesky,
    // Scratch.
    t_: Mat<f64>,
    zt: Mat<f64>,
    wm: Mat<f64>,
    w: Vec<f64>,
    diag: Vec<f64>,
    qu0: Vec<f64>,
    quu_kv: Vec<f64>,
    sv: [Vec<f64>; 4],
    quu: Mat<f64>,
    fut_sh: Mat<f64>,
    quu_k: Mat<f64>,
    quu_k2: Mat<f64>,
    p0: Mat<f64>,
    g0: Vec<f64>,
    g1: Vec<f64>,
    dmat: Mat<f64>,
    dp: Mat<f64>,
    /// The deterministic model's predicted cost change along the step,
    /// `α a₁ + ½α² a₂` (`[a₁, a₂]`), and the rollout's scratch.
    det: [f64; 2],
    dl: Vec<f64>,
    dl_next: Vec<f64>,
    du: Vec<f64>,
}

impl Sweep {
    pub(crate) fn new(problem: &ShootingProblem, filter: &Filter, noise: &Noise) -> Self {
        let n = problem.ndx();
        let nz = filter.nz;
        let horizon = problem.horizon();
        let nb_max = filter.knots.iter().map(|k| k.nw.max(k.ng)).max().unwrap_or(0);
        let nu_max = problem.nu_max();
        let n0 = noise.initial.sources();
        Self {
            S: Vec::new(),
            cur: zeros(nz, nz),
            next: zeros(nz, nz),
            s: vec![vec![0.0; nz]; horizon + 1],
            c: vec![0.0; horizon + 1],
            s0: vec![vec![0.0; nz]; horizon + 1],
            c0: vec![0.0; horizon + 1],
            Quz: zeros(problem.nu_max(), nz),
            ae: zeros(n, n),
            y: zeros(n, nb_max),
            chols: CholPool::new((0..horizon).map(|t| problem.node(t).nu()), 0),
            panels: CholPool::new(filter.knots.iter().flat_map(|k| [k.nw, k.ng]), nz),
            chol_0: Cholesky::new(n0),
            t_: zeros(nz, nz),
            zt: zeros(nb_max.max(n0), nz),
            wm: zeros(nb_max.max(n0), nb_max.max(n0)),
            w: vec![0.0; nb_max.max(n0)],
            diag: vec![0.0; nb_max.max(n0)],
            qu0: vec![0.0; nu_max],
            quu_kv: vec![0.0; nu_max],
            sv: std::array::from_fn(|_| vec![0.0; nz]),
            quu: zeros(nu_max, nu_max),
            fut_sh: zeros(nu_max, n),
            quu_k: zeros(nu_max, n),
            quu_k2: zeros(nu_max, n),
            p0: zeros(n, n0),
            g0: vec![0.0; n],
            g1: vec![0.0; n],
            dmat: zeros(nz, n),
            dp: zeros(n, nb_max),
            det: [0.0; 2],
            dl: vec![0.0; n],
            dl_next: vec![0.0; n],
            du: vec![0.0; nu_max],
        }
    }

    /// Keeps (or stops keeping) every knot's value Hessian `S_t` for
    /// inspection after each pass (allocated here, once).
    pub(crate) fn keep_value_hessians(&mut self, keep: bool, horizon: usize) {
        let nz = self.cur.nrows();
        self.S = if keep {
            vec![zeros(nz, nz); horizon + 1]
        } else {
            Vec::new()
        };
    }

    /// One backward pass at the knots' current derivatives, the filter's
    /// channels and the gaps `ws.fs` (if `!ws.is_feasible`); writes the
    /// gains and the DDP-shaped quantities (`Qu`, `Quu`, `Quu k`, `Vx = s_x +
    /// S_{xx}f`, `Vxx = S_{xx}`) into `ws`. With `given_gains` the gains are
    /// not computed: the pass evaluates the policy `δu = −K δx̂` of the `K`
    /// already in `ws` (`k = 0`), and its objective is that policy's.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run(
        &mut self,
        problem: &ShootingProblem,
        filter: &Filter,
        noise: &Noise,
        ws: &mut Workspace,
        sigma: f64,
        preg: f64,
        given_gains: bool,
    ) -> Result<Objective, SweepFailure> {
        // The element-wise loops of the sweep vectorise wider with AVX2; the
        // results are the same bits.
        crate::linalg::cpu::with_avx2(
            #[inline(always)]
            || self.run_body(problem, filter, noise, ws, sigma, preg, given_gains),
        )
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run_body(
        &mut self,
        problem: &ShootingProblem,
        filter: &Filter,
        noise: &Noise,
        ws: &mut Workspace,
        sigma: f64,
        preg: f64,
        given_gains: bool,
    ) -> Result<Objective, SweepFailure> {
        let n = problem.ndx();
        let nz = filter.nz;
        let ne = nz - n;
        let horizon = problem.horizon();
        let gaps = !ws.is_feasible;

        // Terminal: J_T(z) = l_T(δx).
        let dt = problem.terminal().data();
        let keep = !self.S.is_empty();
        {
            let S = &mut self.next;
            fill_zero(S.as_mut());
            copy(S.as_mut().submatrix_mut(0, 0, n, n), dt.Lxx.as_ref());
            mirror_lower(S.as_mut().submatrix_mut(0, 0, n, n));
            let s = &mut self.s[horizon];
            s[..n].copy_from_slice(&dt.Lx);
            s[n..].fill(0.0);
            self.s0[horizon].copy_from_slice(s);
            self.c[horizon] = dt.cost;
            self.c0[horizon] = dt.cost;
            if keep {
                copy(self.S[horizon].as_mut(), S.as_ref());
            }
            copy(ws.Vxx[horizon].as_mut(), S.as_ref().submatrix(0, 0, n, n));
        }

        for t in (0..horizon).rev() {
            // The next knot's matrices, brought into L2 a few at a time
            // between the stages of this one (see `Prefetch`).
            let mut pf = Prefetch::new();
            if t > 0 {
                let dn = problem.node(t - 1).data();
                for m in filter.knots[t - 1].stored() {
                    pf.push(m);
                }
                for m in [&dn.Fx, &dn.Lxx, &dn.Fu, &dn.Lxu, &dn.Luu, &ws.Vxx[t - 1], &ws.K[t - 1]] {
                    pf.push(m.as_ref());
                }
            }
            pf.issue(1);
            let node = problem.node(t);
            let d = node.data();
            let nu = node.nu();
            let kf = &filter.knots[t];
            let cw = noise.process[t].factor();
            let (A, B) = (&d.Fx, &d.Fu);
            let (ae, y) = if ne > 0 {
                kf.error_blocks(A, &mut self.ae, &mut self.y)
            } else {
                (self.ae.as_ref(), self.y.as_ref())
            };
            // The expectation works in place on S_{t+1} (next); S_t is
            // formed in cur.
            let S = &mut self.cur;
            let (sc, sn) = self.s.split_at_mut(t + 1);
            let (s, sn) = (&mut sc[t], &sn[0]);
            let (s0c, s0n) = self.s0.split_at_mut(t + 1);
            let (s0, s0n) = (&mut s0c[t], &s0n[0]);
            let [sh, sh0, shf, shf0] = &mut self.sv;

            // 1. Expectation over the noise, one independent block of ξ at
            //    a time (process noise ω, then measurement noise γ).
            let mut ch = self.c[t + 1];
            let mut ch0 = self.c0[t + 1];
            sh.copy_from_slice(sn);
            sh0.copy_from_slice(s0n);
            let ng = if ne > 0 { kf.ng } else { 0 };
            for (process, nb) in [(true, kf.nw), (false, ng)] {
                if nb == 0 {
                    continue;
                }
                // The factorisation's panel: W⁻¹ = I + scale·L_bᵀŜL_b on top,
                // P = ŜL_b below, factored together into R and Z = P R⁻ᵀ.
                let chol = self.panels.get(nb);
                let scale = if sigma == 0.0 { 1.0 } else { -sigma };
                let block = Block { kf, cw, y, process, n };
                {
                    let (m, p) = chol.storage_and_panel_mut();
                    block.products(
                        self.next.as_ref(),
                        p,
                        m,
                        scale,
                        self.dmat.as_mut(),
                        self.dp.as_mut().submatrix_mut(0, 0, n, nb),
                    );
                }
                pf.issue(1);
                let mut wm = chol.storage_mut();
                if sigma == 0.0 {
                    let tr: f64 = (0..nb).map(|i| wm[(i, i)]).sum();
                    ch += 0.5 * tr;
                    ch0 += 0.5 * tr;
                    continue;
                }
                // log det uses the diagonal of −σL_bᵀŜL_b, read before adding I.
                let diag = &mut self.diag[..nb];
                for (i, di) in diag.iter_mut().enumerate() {
                    *di = wm[(i, i)];
                }
                add_diagonal(wm.rb_mut(), 1.0);
                chol.factor_in_place().map_err(|_| SweepFailure::Breakdown(Some(t)))?;
                let ld = chol.log_det_identity_plus(diag);
                let z = chol.panel();
                for (acc, cc) in [(&mut *sh, &mut ch), (&mut *sh0, &mut ch0)] {
                    let w = &mut self.w[..nb];
                    block.transpose_times(acc, w, &mut self.g0);
                    chol.solve_lower_vec_in_place(w);
                    gemv_cols(acc, Op::Add, z, w, sigma);
                    *cc += 0.5 * sigma * dot(w, w) - ld / (2.0 * sigma);
                }
                // Ŝ += σZZᵀ by blocks: the diagonal blocks' lower triangles
                // (mirrored) and S_xe; S_ex is not read after the first stage
                // (it is restored with S_t at the end of the knot).
                let mut sn = self.next.as_mut();
                if ne > 0 {
                    let (zx, ze) = (z.submatrix(0, 0, n, nb), z.submatrix(n, 0, n, nb));
                    gemm_lower(
                        sn.rb_mut().submatrix_mut(0, 0, n, n),
                        Op::Add,
                        zx,
                        zx.transpose(),
                        sigma,
                    );
                    gemm(
                        sn.rb_mut().submatrix_mut(0, n, n, n),
                        Op::Add,
                        zx,
                        ze.transpose(),
                        sigma,
                    );
                    gemm_lower(
                        sn.rb_mut().submatrix_mut(n, n, n, n),
                        Op::Add,
                        ze,
                        ze.transpose(),
                        sigma,
                    );
                    lower_to_full_block(sn.rb_mut(), 0, n);
                    lower_to_full_block(sn, n, n);
                } else {
                    gemm_lower(sn.rb_mut(), Op::Add, z, z.transpose(), sigma);
                    mirror_lower(sn);
                }
                pf.issue(1);
            }
            let Sh = self.next.as_ref();
            let sh_xx = Sh.submatrix(0, 0, n, n);

            // 2. Gap shift and the Q function.
            shf.copy_from_slice(sh);
            shf0.copy_from_slice(sh0);
            let mut q0 = d.cost + ch;
            let mut q00 = d.cost + ch0;
            if gaps {
                let f = &ws.fs[t + 1];
                let fsf = {
                    gemv_cols(&mut self.g0, Op::Set, sh_xx, f, 1.0);
                    dot(f, &self.g0)
                };
                q0 += dot(f, &sh[..n]) + 0.5 * fsf;
                q00 += dot(f, &sh0[..n]) + 0.5 * fsf;
                // ŝ_f = ŝ + Ŝ_{·x}f, with Ŝ_{ex} = Ŝ_{xe}ᵀ.
                for v in [&mut *shf, &mut *shf0] {
                    v[..n].iter_mut().zip(&self.g0).for_each(|(a, b)| *a += b);
                    if ne > 0 {
                        gemv_t_cols(&mut v[n..], Op::Add, Sh.submatrix(0, n, n, n), f, 1.0);
                    }
                }
            }
            // T = ŜÃ = [Ŝ_{·x}A, Ŝ_{·e}A_e]; its block T_{ex} = Ŝ_{ex}A is never
            // read (Qzz is symmetric, Quz sees the rows x), so only
            // T_{xx} = Ŝ_{xx}A of the first column.
            let mut tm = self.t_.as_mut();
            gemm(tm.rb_mut().submatrix_mut(0, 0, n, n), Op::Set, sh_xx, A.as_ref(), 1.0);
            if ne > 0 {
                gemm(
                    tm.rb_mut().submatrix_mut(0, n, nz, n),
                    Op::Set,
                    Sh.submatrix(0, n, nz, n),
                    ae,
                    1.0,
                );
            }
            let T = self.t_.as_ref();
            // Qzz = Q̃ + ÃᵀT (into S; lower triangles of the diagonal blocks,
            // the whole block S_{xe}).
            copy(S.as_mut().submatrix_mut(0, 0, n, n), d.Lxx.as_ref());
            gemm_lower(
                S.as_mut().submatrix_mut(0, 0, n, n),
                Op::Add,
                A.transpose(),
                T.submatrix(0, 0, n, n),
                1.0,
            );
            if ne > 0 {
                gemm(
                    S.as_mut().submatrix_mut(0, n, n, n),
                    Op::Set,
                    A.transpose(),
                    T.submatrix(0, n, n, n),
                    1.0,
                );
                gemm_lower(
                    S.as_mut().submatrix_mut(n, n, n, n),
                    Op::Set,
                    ae.transpose(),
                    T.submatrix(n, n, n, n),
                    1.0,
                );
            }
            // Qz = q̃ + Ãᵀŝ_f (into s, s0).
            for (q, sf) in [(&mut *s, &*shf), (&mut *s0, &*shf0)] {
                q[..n].copy_from_slice(&d.Lx);
                gemv_t_cols(&mut q[..n], Op::Add, A.as_ref(), &sf[..n], 1.0);
                if ne > 0 {
                    gemv_t_cols(&mut q[n..], Op::Set, ae, &sf[n..], 1.0);
                }
            }
            let mut c = q0;
            let c0 = q00;
            pf.issue(1);

            if nu > 0 {
                // Quu, Qu, Quz.
                let mut quu = self.quu.as_mut().submatrix_mut(0, 0, nu, nu);
                let mut fut_sh = self.fut_sh.as_mut().submatrix_mut(0, 0, nu, n);
                gemm(fut_sh.rb_mut(), Op::Set, B.transpose(), sh_xx, 1.0);
                copy(quu.rb_mut(), d.Luu.as_ref());
                gemm(quu.rb_mut(), Op::Add, fut_sh.rb(), B.as_ref(), 1.0);
                let Qu = &mut ws.Qu[t];
                Qu.copy_from_slice(&d.Lu);
                gemv_t_cols(Qu, Op::Add, B.as_ref(), &shf[..n], 1.0);
                let qu0 = &mut self.qu0[..nu];
                qu0.copy_from_slice(&d.Lu);
                gemv_t_cols(qu0, Op::Add, B.as_ref(), &shf0[..n], 1.0);
                let Quz = &mut self.Quz;
                copy(Quz.as_mut().submatrix_mut(0, 0, nu, n), d.Lxu.transpose());
                gemm(
                    Quz.as_mut().submatrix_mut(0, 0, nu, n),
                    Op::Add,
                    B.transpose(),
                    T.submatrix(0, 0, n, n),
                    1.0,
                );
                if ne > 0 {
                    gemm(
                        Quz.as_mut().submatrix_mut(0, n, nu, n),
                        Op::Set,
                        B.transpose(),
                        T.submatrix(0, n, n, n),
                        1.0,
                    );
                }
                // The gains, with μ on Quu.
                let Quu = &mut ws.Quu[t];
                copy(Quu.as_mut(), quu.rb());
                add_diagonal(Quu.as_mut(), preg);
                let (K, k) = (&mut ws.K[t], &mut ws.k[t]);
                let qux = Quz.as_ref().submatrix(0, 0, nu, n);
                if given_gains {
                    k.fill(0.0);
                } else {
                    feedback_gains(self.chols.get(nu), Quu.as_ref(), qux, None, Qu, K.as_mut(), k)
                        .map_err(|_| SweepFailure::NotPositiveDefinite(t))?;
                }
                gemv_cols(&mut ws.Quuk[t], Op::Set, Quu.as_ref(), k, 1.0);
                // The value of δu = −k − K̃z, K̃ = [K, −K] (with the true Quu):
                // with U = Quu K − Qux and U' = Quu K + Que,
                // S_xx += KᵀU − QuxᵀK, S_xe −= UᵀK + KᵀQue, S_ee += KᵀU' + QueᵀK.
                pf.issue(1);
                let qux = Quz.as_ref().submatrix(0, 0, nu, n);
                let mut u = self.quu_k.as_mut().submatrix_mut(0, 0, nu, n);
                gemm(u.rb_mut(), Op::Set, quu.rb(), K.as_ref(), 1.0);
                if ne > 0 {
                    let que = Quz.as_ref().submatrix(0, n, nu, n);
                    let mut u2 = self.quu_k2.as_mut().submatrix_mut(0, 0, nu, n);
                    for j in 0..n {
                        col_slice_mut(u2.rb_mut(), j)
                            .iter_mut()
                            .zip(col_slice(u.rb(), j))
                            .zip(col_slice(que, j))
                            .for_each(|((a, b), c)| *a = b + c);
                    }
                    let mut see = S.as_mut().submatrix_mut(n, n, n, n);
                    gemm_lower(see.rb_mut(), Op::Add, K.transpose(), u2.rb(), 1.0);
                    gemm_lower(see.rb_mut(), Op::Add, que.transpose(), K.as_ref(), 1.0);
                }
                for j in 0..n {
                    col_slice_mut(u.rb_mut(), j)
                        .iter_mut()
                        .zip(col_slice(qux, j))
                        .for_each(|(a, b)| *a -= b);
                }
                let mut s11 = S.as_mut().submatrix_mut(0, 0, n, n);
                gemm_lower(s11.rb_mut(), Op::Add, K.transpose(), u.rb(), 1.0);
                gemm_lower(s11.rb_mut(), Op::Add, qux.transpose(), K.as_ref(), -1.0);
                // s_x += Kᵀ(Quu k − Qu) − Quxᵀk, s_e += −Kᵀ(Quu k − Qu) − Queᵀk;
                // s⁰_x −= KᵀQu⁰, s⁰_e += KᵀQu⁰.
                let quu_kv = &mut self.quu_kv[..nu];
                gemv_cols(quu_kv, Op::Set, quu.rb(), k, 1.0);
                c += -dot(Qu, k) + 0.5 * dot(k, quu_kv);
                quu_kv.iter_mut().zip(Qu.iter()).for_each(|(a, b)| *a -= b);
                let g = &mut self.g0;
                gemv_t_cols(g, Op::Set, K.as_ref(), quu_kv, 1.0);
                let g0 = &mut self.g1;
                gemv_t_cols(g0, Op::Set, K.as_ref(), qu0, 1.0);
                s[..n].iter_mut().zip(g.iter()).for_each(|(a, b)| *a += b);
                gemv_t_cols(&mut s[..n], Op::Add, qux, k, -1.0);
                s0[..n].iter_mut().zip(g0.iter()).for_each(|(a, b)| *a -= b);
                if ne > 0 {
                    let que = Quz.as_ref().submatrix(0, n, nu, n);
                    let su = S.as_mut().submatrix_mut(0, n, n, n);
                    gemm(su, Op::Add, u.rb().transpose(), K.as_ref(), -1.0);
                    gemm(S.as_mut().submatrix_mut(0, n, n, n), Op::Add, K.transpose(), que, -1.0);
                    s[n..].iter_mut().zip(g.iter()).for_each(|(a, b)| *a -= b);
                    gemv_t_cols(&mut s[n..], Op::Add, que, k, -1.0);
                    s0[n..].iter_mut().zip(g0.iter()).for_each(|(a, b)| *a += b);
                }
            }
            pf.issue(12);
            // Full symmetric S from its lower diagonal blocks and S_xe.
            lower_to_full_block(S.as_mut(), 0, n);
            if ne > 0 {
                lower_to_full_block(S.as_mut(), n, n);
                transpose_s12(S.as_mut(), n);
            }
            self.c[t] = c;
            self.c0[t] = c0;
            // What the DDP-family line search reads.
            copy(ws.Vxx[t].as_mut(), S.as_ref().submatrix(0, 0, n, n));
            ws.Vx[t].copy_from_slice(&s[..n]);
            if gaps {
                gemv_cols(&mut ws.Vx[t], Op::Add, ws.Vxx[t].as_ref(), &ws.fs[t], 1.0);
            }
            if !slice_finite(s) || !mat_finite(S) || !c.is_finite() {
                return Err(SweepFailure::NonFinite(t));
            }
            if keep {
                copy(self.S[t].as_mut(), self.cur.as_ref());
            }
            std::mem::swap(&mut self.cur, &mut self.next);
        }
        ws.Vx[horizon].copy_from_slice(&self.s[horizon][..n]);
        if gaps {
            gemv_cols(
                &mut ws.Vx[horizon],
                Op::Add,
                ws.Vxx[horizon].as_ref(),
                &ws.fs[horizon],
                1.0,
            );
        }

        self.deterministic_prediction(problem, ws);

        // The initial state: δx̂₀ = f̄₀ and e₀ ~ N(0, P₀), so z₀ = (f̄₀, 0) +
        // [L_P; L_P]ξ (without a measurement, δx₀ ~ N(f̄₀, P₀), known to
        // the policy: z₀ = f̄₀ + L_Pξ).
        let f0: &[f64] = &ws.fs[0];
        let S = self.next.as_ref();
        let mut merit = self.c0[0];
        let mut predicted = self.c[0];
        if gaps {
            gemv_cols(&mut self.g0, Op::Set, S.submatrix(0, 0, n, n), f0, 1.0);
            let q = 0.5 * dot(f0, &self.g0);
            merit += dot(f0, &self.s0[0][..n]) + q;
            predicted += dot(f0, &self.s[0][..n]) + q;
        }
        let l0 = noise.initial.factor();
        let n0 = l0.ncols();
        if n0 > 0 {
            // The quadratic form seen by ξ, Σ_{ij} S_{ij} over the blocks
            // (into the scratch T), and the linear term g = L_Pᵀ Σ_i (S_{i x}f̄₀ + s_i).
            let mut suu = self.t_.as_mut().submatrix_mut(0, 0, n, n);
            copy(suu.rb_mut(), S.submatrix(0, 0, n, n));
            if ne > 0 {
                for (i0, j0) in [(0, n), (n, 0), (n, n)] {
                    for j in 0..n {
                        col_slice_mut(suu.rb_mut(), j)
                            .iter_mut()
                            .zip(&col_slice(S, j0 + j)[i0..i0 + n])
                            .for_each(|(a, b)| *a += b);
                    }
                }
            }
            let suu = self.t_.as_ref().submatrix(0, 0, n, n);
            let mut p0 = self.p0.as_mut();
            gemm(p0.rb_mut(), Op::Set, suu, l0.as_ref(), 1.0);
            let mut wm = self.wm.as_mut().submatrix_mut(0, 0, n0, n0);
            gemm_lower(wm.rb_mut(), Op::Set, l0.transpose(), p0.rb(), -sigma);
            for (which, sv) in [(0, &self.s0[0]), (1, &self.s[0])] {
                let g = &mut self.g0;
                g.copy_from_slice(&sv[..n]);
                if ne > 0 {
                    g.iter_mut().zip(&sv[n..]).for_each(|(a, b)| *a += b);
                }
                if gaps {
                    gemv_cols(g, Op::Add, S.submatrix(0, 0, n, n), f0, 1.0);
                    if ne > 0 {
                        gemv_cols(g, Op::Add, S.submatrix(n, 0, n, n), f0, 1.0);
                    }
                }
                let term = if sigma == 0.0 {
                    let mut tr = 0.0;
                    for j in 0..n0 {
                        for i in 0..n {
                            tr += l0[(i, j)] * p0[(i, j)];
                        }
                    }
                    0.5 * tr
                } else {
                    let mut m = self.zt.as_mut().submatrix_mut(0, 0, n0, n0);
                    copy(m.rb_mut(), wm.rb());
                    for i in 0..n0 {
                        self.diag[i] = m[(i, i)];
                    }
                    add_diagonal(m.rb_mut(), 1.0);
                    self.chol_0.factor(m.rb()).map_err(|_| SweepFailure::Breakdown(None))?;
                    let ld = self.chol_0.log_det_identity_plus(&mut self.diag[..n0]);
                    let w = &mut self.w[..n0];
                    gemv_t_cols(w, Op::Set, l0.as_ref(), g, 1.0);
                    self.chol_0.solve_lower_vec_in_place(w);
                    0.5 * sigma * dot(w, w) - ld / (2.0 * sigma)
                };
                if which == 0 {
                    merit += term;
                } else {
                    predicted += term;
                }
            }
        }
        Ok(Objective { merit, predicted })
    }
}

impl Sweep {
    /// The deterministic local model's prediction of the cost change along
    /// the step, for the line search (the part of the step's predicted
    /// improvement that the deterministic cost sees). The linearised
    /// closed-loop rollout of FDDP's step, `δx_t = α d_t`, `δu_t = α d_{u,t}`
    /// with `d₀ = f̄₀`, `d_{u,t} = −k_t − K_t d_t`, `d_{t+1} = A_t d_t +
    /// B_t d_{u,t} + f̄_{t+1}` (the gaps closed with the step), is linear in
    /// `α`, so the quadratic model's change is exactly `α a₁ + ½α² a₂`,
    /// `a₁ = Σ Lxᵀd + Luᵀd_u`, `a₂ = Σ dᵀLxx d + 2 d_uᵀLux d + d_uᵀLuu d_u`
    /// (the same quantity as the policy evaluation of FDDP's expected
    /// improvement, for `O(ndx²)` per knot).
    #[inline(always)]
    pub(crate) fn deterministic_prediction(&mut self, problem: &ShootingProblem, ws: &Workspace) {
        let gaps = !ws.is_feasible;
        let (mut a1, mut a2) = (0.0, 0.0);
        let d = &mut self.dl;
        let dn = &mut self.dl_next;
        if gaps {
            d.copy_from_slice(&ws.fs[0]);
        } else {
            d.fill(0.0);
        }
        for t in 0..problem.horizon() {
            let node = problem.node(t);
            let data = node.data();
            let nu = node.nu();
            let du = &mut self.du[..nu];
            if nu > 0 {
                du.copy_from_slice(&ws.k[t]);
                gemv_cols(du, Op::Add, ws.K[t].as_ref(), d, 1.0);
                du.iter_mut().for_each(|v| *v = -*v);
            }
            a1 += dot(&data.Lx, d) + dot(&data.Lu, du);
            a2 += quad_form_lower(data.Lxx.as_ref(), d)
                + 2.0 * quad_form(d, &data.Lxu, du)
                + quad_form_lower(data.Luu.as_ref(), du);
            gemv_cols(dn, Op::Set, data.Fx.as_ref(), d, 1.0);
            if nu > 0 {
                gemv_cols(dn, Op::Add, data.Fu.as_ref(), du, 1.0);
            }
            if gaps {
                dn.iter_mut().zip(&ws.fs[t + 1]).for_each(|(a, b)| *a += b);
            }
            std::mem::swap(d, dn);
        }
        let dt = problem.terminal().data();
        a1 += dot(&dt.Lx, d);
        a2 += quad_form_lower(dt.Lxx.as_ref(), d);
        self.det = [a1, a2];
    }

    /// The deterministic expected improvement of the trial of step `alpha`
    /// (the decrease the quadratic model predicts, `−(α a₁ + ½α² a₂)`; see
    /// [`Self::deterministic_prediction`]).
    pub(crate) fn deterministic_expected(&self, alpha: f64) -> f64 {
        let [a1, a2] = self.det;
        -alpha * (a1 + 0.5 * alpha * a2)
    }
}

/// Mirrors the lower triangle of the diagonal block at `(o, o)` of size `n`.
fn lower_to_full_block(mut a: MatMut<'_, f64>, o: usize, n: usize) {
    mirror_lower(a.rb_mut().submatrix_mut(o, o, n, n));
}

/// `S_{ex} := S_{xe}ᵀ` (both `n × n`, `S` of size `2n`).
fn transpose_s12(a: MatMut<'_, f64>, n: usize) {
    let (left, right) = a.split_at_col_mut(n);
    copy_transpose(left.submatrix_mut(n, 0, n, n), right.rb().submatrix(0, 0, n, n));
}

/// Factorisations, one per matrix size, shared by the knots.
struct CholPool {
    chols: Vec<Cholesky>,
    panel: usize,
}

impl CholPool {
    /// One factorisation of each size, each with a panel of `panel` rows.
    fn new(sizes: impl Iterator<Item = usize>, panel: usize) -> Self {
        let mut pool = Self {
            chols: Vec::new(),
            panel,
        };
        for n in sizes {
            pool.get(n);
        }
        pool
    }

    /// The factorisation of size `n`, made on first use (every size the
    /// sweep asks for is made at construction, so a solve allocates none).
    fn get(&mut self, n: usize) -> &mut Cholesky {
        let i = match self.chols.iter().position(|c| c.dim() == n) {
            Some(i) => i,
            None => {
                self.chols.push(Cholesky::with_panel(n, self.panel));
                self.chols.len() - 1
            }
        };
        &mut self.chols[i]
    }
}

/// One independent block `L_b` of the columns of `L̃ = [[C_f, 0], [X_e, −Y]]`
/// (rows `δx` then `e`; [`KnotFilter`]): the process-noise columns
/// `[C_f; X_e]` or the measurement-noise columns `[0; −Y]`. Without a
/// measurement `L̃ = C_f`.
struct Block<'a> {
    kf: &'a KnotFilter,
    /// `C_f` of the knot.
    cw: &'a Mat<f64>,
    /// `Y = G D_f` of the knot ([`KnotFilter::error_blocks`]).
    y: MatRef<'a, f64>,
    process: bool,
    /// `ndx`.
    n: usize,
}

impl Block<'_> {
    /// `w = L_bᵀv`: for ω, `C_fᵀv_x + X_eᵀv_e` (`C_fᵀ(v_x + v_e)` when
    /// `X_e = C_f`, a scaling when `C_f` is diagonal); for γ, `−Yᵀv_e`
    /// (`tmp`: `n` entries of scratch).
    #[inline(always)]
    fn transpose_times(&self, v: &[f64], w: &mut [f64], tmp: &mut [f64]) {
        let n = self.n;
        let measured = v.len() > n;
        if !self.process {
            gemv_t_cols(w, Op::Set, self.y, &v[n..], -1.0);
            return;
        }
        let vx: &[f64] = if measured && self.kf.xe_is_cw {
            let tmp = &mut tmp[..n];
            for ((ti, a), b) in tmp.iter_mut().zip(&v[..n]).zip(&v[n..]) {
                *ti = a + b;
            }
            tmp
        } else {
            &v[..n]
        };
        match &self.kf.cw_diag {
            Some(c) => w.iter_mut().zip(c).zip(vx).for_each(|((wi, ci), vi)| *wi = ci * vi),
            None => gemv_t_cols(w, Op::Set, self.cw.as_ref(), vx, 1.0),
        }
        if measured && !self.kf.xe_is_cw {
            gemv_t_cols(w, Op::Add, self.kf.xe.as_ref(), &v[n..], 1.0);
        }
    }

    /// `P = ŜL_b` and `scale · L_bᵀŜL_b` (lower triangle). For ω with
    /// `X_e = C_f`: `P = (Ŝ_{·x} + Ŝ_{·e})C_f` (`d` holds the sum; a column
    /// scaling when `C_f` is diagonal) and `M = C_fᵀ(P_x + P_e)`; otherwise
    /// `P = Ŝ_{·x}C_f + Ŝ_{·e}X_e`, `M = C_fᵀP_x + X_eᵀP_e`. For γ,
    /// `P = −Ŝ_{·e}Y`, `M = −YᵀP_e`. `dp`: `n × nb` scratch.
    #[inline(always)]
    fn products(
        &self,
        sn: MatRef<'_, f64>,
        mut p: MatMut<'_, f64>,
        mut m: MatMut<'_, f64>,
        scale: f64,
        mut d: MatMut<'_, f64>,
        mut dp: MatMut<'_, f64>,
    ) {
        let n = self.n;
        let nz = sn.nrows();
        let measured = nz > n;
        let kf = self.kf;
        let nb = p.ncols();
        if !self.process {
            let y = self.y;
            gemm(p.rb_mut(), Op::Set, sn.submatrix(0, n, nz, n), y, -1.0);
            gemm_lower(m, Op::Set, y.transpose(), p.rb().submatrix(n, 0, n, nb), -scale);
            return;
        }
        if measured && !kf.xe_is_cw {
            gemm(p.rb_mut(), Op::Set, sn.submatrix(0, 0, nz, n), self.cw.as_ref(), 1.0);
            gemm(p.rb_mut(), Op::Add, sn.submatrix(0, n, nz, n), kf.xe.as_ref(), 1.0);
            gemm_lower(
                m.rb_mut(),
                Op::Set,
                self.cw.transpose(),
                p.rb().submatrix(0, 0, n, nb),
                scale,
            );
            gemm_lower(m, Op::Add, kf.xe.transpose(), p.rb().submatrix(n, 0, n, nb), scale);
            return;
        }
        if let (true, Some(c)) = (measured, &kf.cw_diag) {
            // P = (Ŝ_{·x} + Ŝ_{·e}) diag(c) in one pass.
            for (j, cj) in c.iter().enumerate() {
                let (a, b) = (col_slice(sn, j), col_slice(sn, n + j));
                for ((pi, ai), bi) in col_slice_mut(p.rb_mut(), j).iter_mut().zip(a).zip(b) {
                    *pi = (ai + bi) * cj;
                }
            }
            for j in 0..nb {
                let (top, bottom) = col_slice(p.rb(), j).split_at(n);
                let mj = col_slice_mut(m.rb_mut(), j);
                for i in j..nb {
                    mj[i] = scale * c[i] * (top[i] + bottom[i]);
                }
            }
            return;
        }
        // S̄ = Ŝ_{·x} (+ Ŝ_{·e}): the rows of Ŝ seen by C_f.
        let sbar = if measured {
            for j in 0..n {
                let (a, b) = (col_slice(sn, j), col_slice(sn, n + j));
                for ((di, ai), bi) in col_slice_mut(d.rb_mut(), j).iter_mut().zip(a).zip(b) {
                    *di = ai + bi;
                }
            }
            d.rb()
        } else {
            sn
        };
        match &kf.cw_diag {
            Some(c) => {
                for (j, cj) in c.iter().enumerate() {
                    let src = col_slice(sbar, j);
                    for (pi, si) in col_slice_mut(p.rb_mut(), j).iter_mut().zip(src) {
                        *pi = si * cj;
                    }
                }
                for j in 0..nb {
                    let pj = col_slice(p.rb(), j);
                    let mj = col_slice_mut(m.rb_mut(), j);
                    for i in j..nb {
                        let pe = if measured { pj[i] + pj[n + i] } else { pj[i] };
                        mj[i] = scale * c[i] * pe;
                    }
                }
            }
            None => {
                gemm(p.rb_mut(), Op::Set, sbar, self.cw.as_ref(), 1.0);
                let pr = p.rb();
                let psum = if measured {
                    for j in 0..nb {
                        let (top, bottom) = col_slice(pr, j).split_at(n);
                        for ((di, ai), bi) in col_slice_mut(dp.rb_mut(), j).iter_mut().zip(top).zip(bottom) {
                            *di = ai + bi;
                        }
                    }
                    dp.rb()
                } else {
                    pr
                };
                gemm_lower(m, Op::Set, self.cw.transpose(), psum, scale);
            }
        }
    }
}
