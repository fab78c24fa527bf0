//! The `whittle` recursion: the optimal output-feedback LEQG controller
//! (Whittle, *Adv. Appl. Prob.* 13, 1981; *Risk-Sensitive Optimal Control*,
//! 1990, ch. 7–8), in discrete time on the linearisation, iterated on the
//! nonlinear problem with FDDP's loop.
//!
//! Sign convention: σ > 0 is risk-averse, the objective is
//! `J(σ) = (1/σ) log E exp(σL)`, minimised over every causal policy (Whittle's
//! θ is our σ). Three parts, each with its existence condition
//! ([`RiskCondition`]):
//!
//! 1. **Control Riccati** of the perfect-information problem: the exact
//!    recursion without measurement (iterative LEQG, Jacobson 1973), giving
//!    the value `½δxᵀΠ_tδx + π_tᵀδx` and the policy `δu = −k_σ − K_σ δx`
//!    (condition `I − σC_fᵀΠ'C_f ≻ 0`).
//! 2. **Risk-sensitive filter** (forward): the conditional density of the
//!    state given the measurements, weighted by `exp(σ · past cost)`, is
//!    Gaussian-shaped, `∝ exp(−½(x − x̂)ᵀV⁻¹(x − x̂))`. A measurement
//!    updates `(x̂, V)` as the Kalman filter does (`G_a = VHᵀ(HVHᵀ + DΓDᵀ)⁻¹`,
//!    `V_a = V − G_aHV`); the stage cost then enters with σ:
//!    `Ṽ = (V_a⁻¹ − σLxx)⁻¹` (condition `V_a⁻¹ − σLxx ≻ 0`), and
//!    `m = x̂_a + σṼ(Lxx x̂_a + Lxu δu + Lx)`; the dynamics propagate
//!    `x̂⁺ = A m + B δu + f̄`, `V⁺ = AṼAᵀ + C_fC_fᵀ`. In the predictor form the
//!    measurement of `x_t` arrives after `u_t` (the update follows the
//!    coupling); in the filtered form the measurement of `x_{t+1}` updates
//!    `(x̂⁺, V⁺)` before `u_{t+1}`.
//! 3. **Coupling**: the policy applies the perfect-information law at the
//!    state that extremises past and future together,
//!    `x̌ = argext [−(1/2σ)(x − x̂)ᵀV⁻¹(x − x̂) + ½xᵀΠx + πᵀx]
//!    = (I − σVΠ)⁻¹(x̂ + σVπ)` (condition `V⁻¹ − σΠ ≻ 0`), `δu = −k_σ − K_σ x̌`.
//!
//! Covariances are semi-definite when a direction is known exactly; the
//! inverses are taken through a factor `V = FFᵀ` ([`psd_factor`]):
//! `(V⁻¹ − σΠ)⁻¹ = F(I − σFᵀΠF)⁻¹Fᵀ`, `(I − σVΠ)⁻¹ = I + σF(I − σFᵀΠF)⁻¹FᵀΠ`.
//!
//! Unlike eq. (16) of the paper, where the measurement noise reaches the
//! gains only at O(σ²) (the error block of the value does not feed the
//! gains), here `V` enters the gain on the estimate at first order:
//! `K_w = K_σ(I − σVΠ)⁻¹ = K_σ + σK_σVΠ + O(σ²)`, larger (stiffer) for
//! σ > 0 and smaller for σ < 0 where `V` grows.
//!
//! **The iteration.** The policy is written, around the nominal, as the gain
//! `K_w` on the estimate with the estimator's linear part
//! `x̃⁺ = Â x̃ + B̂ δu + Ĝ δy + U f̄` ([`EstimatorKnot`]): predictor
//! `Â = AM(I − G_aH)`, `B̂ = B + σAṼLxu`, `Ĝ = AMG_a`; filtered
//! `Â = (I − GH)AM`, `B̂ = (I − GH)(B + σAṼLxu)`, `Ĝ = G`, `U = I − GH`, with
//! `M = I + σṼLxx`. The noise-free closed loop of the Whittle policy from
//! the nominal (the estimator with its cost-gradient terms, `x̂₀ = x₀`) gives
//! the step `(d_t, d_{u,t})`; the engine's rollout takes it with
//! `k = −(d_u + K_w d)`, so that at α = 1 the linearised rollout follows it.
//! The merit is the exact objective `J` of the policy (gain `K_w` and the
//! estimator, [`super::closed_loop`]) on the local model, and the expected
//! improvement of a step α is `Δ(2α − α²)`, `Δ = J(nominal) − J(after the
//! full step)`: `J` is quadratic in α and, the Whittle policy being the
//! optimum of the local model, least at α = 1. On a linear-quadratic
//! problem one full step reaches the optimum. The closed loop's own
//! existence (`E exp(σL)` finite) is checked by that evaluation.
//!
//! **Playback.** The solution's gains are `K_w` (`solution.json`'s `K`): the
//! simulator applies them to the true state, as if the estimate were exact.
#![allow(non_snake_case)]

use super::closed_loop::{sym_into, ClosedLoop, ClosedLoopFailure, EstimatorKnot};
use super::filter::Filter;
use super::sweep::Sweep;
use super::{check, sweep_failure, PolicyEvaluation};
use crate::linalg::{add_diagonal, copy, copy_transpose, gemm, gemv, psd_factor, symmetrize, zeros, Cholesky, Mat, Op};
use crate::noise::{MeasurementForm, Noise, NoiseError};
use crate::problem::ShootingProblem;
use crate::solver::callback::Callback;
use crate::solver::engine::{accepts, Direction, DirectionFailure, Engine};
use crate::solver::options::SolverOptions;
use crate::solver::report::{RiskCondition, RiskSummary, SolveReport, SolverError};
use crate::solver::workspace::{BackwardFailure, Workspace};
use crate::solver::Solver;

/// Relative pivot below which a covariance direction is taken as exact.
const PSD_TOL: f64 = 1e-13;

/// Why the filter pass failed.
enum FilterFailure {
    Singular(usize),
    Breakdown(usize),
}

/// The risk-sensitive filter's storage.
struct WhittleFilter {
    form: MeasurementForm,
    knots: Vec<EstimatorKnot>,
    /// The cost-gradient term of the estimate, `σAṼLx` (`U σAṼLx` filtered).
    bias: Vec<Vec<f64>>,
    /// The covariance `V_t` the coupling sees (predictor: before the
    /// measurement of `x_t`; filtered: after it), and its factor.
    vc: Vec<Mat<f64>>,
    fc: Vec<Mat<f64>>,
    // Scratch.
    v: Mat<f64>,
    va: Mat<f64>,
    vt: Mat<f64>,
    fa: Mat<f64>,
    m: Mat<f64>,
    am: Mat<f64>,
    tmp: Mat<f64>,
    tmp2: Mat<f64>,
    ga: Mat<f64>,
    hv: Mat<f64>,
    bh: Mat<f64>,
    bias0: Vec<f64>,
    chol_n: Cholesky,
    chol_y: Vec<Cholesky>,
}

impl WhittleFilter {
    fn new(problem: &ShootingProblem, noise: &Noise) -> Self {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let (form, ms) = noise.measurement.as_ref().expect("checked by the solver");
        let ny_max = ms.iter().map(|m| m.jacobian.nrows()).max().unwrap_or(0);
        let mut chol_y: Vec<Cholesky> = Vec::new();
        for m in ms {
            let ny = m.jacobian.nrows();
            if !chol_y.iter().any(|c| c.dim() == ny) {
                chol_y.push(Cholesky::new(ny));
            }
        }
        Self {
            form: *form,
            knots: (0..horizon)
                .map(|t| EstimatorKnot::new(n, problem.node(t).nu(), ms[t].jacobian.nrows(), *form))
                .collect(),
            bias: vec![vec![0.0; n]; horizon],
            vc: vec![zeros(n, n); horizon],
            fc: vec![zeros(n, n); horizon],
            v: zeros(n, n),
            va: zeros(n, n),
            vt: zeros(n, n),
            fa: zeros(n, n),
            m: zeros(n, n),
            am: zeros(n, n),
            tmp: zeros(n, n),
            tmp2: zeros(n, n),
            ga: zeros(n, ny_max),
            hv: zeros(ny_max, n),
            bh: zeros(n, problem.nu_max()),
            bias0: vec![0.0; n],
            chol_n: Cholesky::new(n),
            chol_y,
        }
    }

    /// The Kalman update of the covariance `v` by the measurement `(H, D_f)`:
    /// the gain into `ga` (`n × ny`) and `V_a = V − G_aHV` into `out`.
    fn update(
        chol_y: &mut [Cholesky],
        hv: &mut Mat<f64>,
        ga: &mut Mat<f64>,
        v: &Mat<f64>,
        H: &Mat<f64>,
        dg: &Mat<f64>,
        out: &mut Mat<f64>,
    ) -> Result<(), ()> {
        let (ny, n) = (H.nrows(), H.ncols());
        let mut hv = hv.as_mut().submatrix_mut(0, 0, ny, n);
        gemm(hv.rb_mut(), Op::Set, H.as_ref(), v.as_ref(), 1.0);
        let i = chol_y
            .iter()
            .position(|c| c.dim() == ny)
            .expect("sized at construction");
        let chol = &mut chol_y[i];
        {
            let mut sy = chol.storage_mut();
            gemm(sy.rb_mut(), Op::Set, hv.rb(), H.transpose(), 1.0);
            gemm(sy.rb_mut(), Op::Add, dg.as_ref(), dg.transpose(), 1.0);
        }
        chol.factor_in_place().map_err(|_| ())?;
        // G_aᵀ = S_y⁻¹ H V.
        let mut ga = ga.as_mut().submatrix_mut(0, 0, n, ny);
        copy_transpose(ga.rb_mut(), hv.rb());
        chol.solve_right_in_place(ga.rb_mut());
        copy(out.as_mut(), v.as_ref());
        gemm(out.as_mut(), Op::Add, ga.rb(), hv.rb(), -1.0);
        symmetrize(out.as_mut());
        Ok(())
    }

    /// The filter along the knots' current derivatives.
    fn run(&mut self, problem: &ShootingProblem, noise: &Noise, sigma: f64) -> Result<(), FilterFailure> {
        let n = problem.ndx();
        let (_, ms) = noise.measurement.as_ref().expect("checked by the solver");
        let l0 = noise.initial.factor();
        gemm(self.v.as_mut(), Op::Set, l0.as_ref(), l0.transpose(), 1.0);
        let filtered = self.form == MeasurementForm::Filtered;
        for t in 0..problem.horizon() {
            let node = problem.node(t);
            let d = node.data();
            let nu = node.nu();
            let (A, B) = (&d.Fx, &d.Fu);
            let m = &ms[t];
            let (H, dg) = (&m.jacobian, m.noise.factor());
            let ny = H.nrows();
            let cw = noise.process[t].factor();
            copy(self.vc[t].as_mut(), self.v.as_ref());
            psd_factor(self.fc[t].as_mut(), self.v.as_ref(), PSD_TOL);
            if filtered {
                copy(self.va.as_mut(), self.v.as_ref());
            } else {
                Self::update(
                    &mut self.chol_y,
                    &mut self.hv,
                    &mut self.ga,
                    &self.v,
                    H,
                    dg,
                    &mut self.va,
                )
                .map_err(|_| FilterFailure::Singular(t))?;
            }
            // Ṽ = F_a (I − σF_aᵀLxx F_a)⁻¹ F_aᵀ.
            psd_factor(self.fa.as_mut(), self.va.as_ref(), PSD_TOL);
            sym_into(self.tmp.as_mut(), d.Lxx.as_ref());
            gemm(self.tmp2.as_mut(), Op::Set, self.tmp.as_ref(), self.fa.as_ref(), 1.0);
            {
                let mut cm = self.chol_n.storage_mut();
                gemm(cm.rb_mut(), Op::Set, self.fa.transpose(), self.tmp2.as_ref(), -sigma);
                add_diagonal(cm.rb_mut(), 1.0);
            }
            self.chol_n.factor_in_place().map_err(|_| FilterFailure::Breakdown(t))?;
            copy_transpose(self.tmp2.as_mut(), self.fa.as_ref());
            self.chol_n.solve_lower_in_place(self.tmp2.as_mut());
            gemm(
                self.vt.as_mut(),
                Op::Set,
                self.tmp2.transpose(),
                self.tmp2.as_ref(),
                1.0,
            );
            // M = I + σṼLxx, AM; B + σAṼLxu; σAṼLx.
            gemm(self.m.as_mut(), Op::Set, self.vt.as_ref(), self.tmp.as_ref(), sigma);
            add_diagonal(self.m.as_mut(), 1.0);
            gemm(self.am.as_mut(), Op::Set, A.as_ref(), self.m.as_ref(), 1.0);
            gemm(self.tmp2.as_mut(), Op::Set, A.as_ref(), self.vt.as_ref(), 1.0);
            let mut bh = self.bh.as_mut().submatrix_mut(0, 0, n, nu);
            copy(bh.rb_mut(), B.as_ref());
            gemm(bh.rb_mut(), Op::Add, self.tmp2.as_ref(), d.Lxu.as_ref(), sigma);
            gemv(&mut self.bias0, Op::Set, self.tmp2.as_ref(), &d.Lx, sigma);
            // V⁻ = AṼAᵀ + C_fC_fᵀ (into v).
            gemm(self.v.as_mut(), Op::Set, self.tmp2.as_ref(), A.transpose(), 1.0);
            gemm(self.v.as_mut(), Op::Add, cw.as_ref(), cw.transpose(), 1.0);
            symmetrize(self.v.as_mut());
            let k = &mut self.knots[t];
            if filtered {
                // The measurement of x_{t+1}: G, U = I − GH, V⁺ = V⁻ − GHV⁻.
                copy(self.tmp.as_mut(), self.v.as_ref());
                Self::update(
                    &mut self.chol_y,
                    &mut self.hv,
                    &mut self.ga,
                    &self.tmp,
                    H,
                    dg,
                    &mut self.v,
                )
                .map_err(|_| FilterFailure::Singular(t))?;
                copy(k.ghat.as_mut(), self.ga.as_ref().submatrix(0, 0, n, ny));
                gemm(k.uf.as_mut(), Op::Set, k.ghat.as_ref(), H.as_ref(), -1.0);
                add_diagonal(k.uf.as_mut(), 1.0);
                gemm(k.ahat.as_mut(), Op::Set, k.uf.as_ref(), self.am.as_ref(), 1.0);
                gemm(k.bhat.as_mut(), Op::Set, k.uf.as_ref(), bh.rb(), 1.0);
                gemv(&mut self.bias[t], Op::Set, k.uf.as_ref(), &self.bias0, 1.0);
            } else {
                // Ĝ = AMG_a, Â = AM − ĜH, B̂.
                gemm(
                    k.ghat.as_mut(),
                    Op::Set,
                    self.am.as_ref(),
                    self.ga.as_ref().submatrix(0, 0, n, ny),
                    1.0,
                );
                copy(k.ahat.as_mut(), self.am.as_ref());
                gemm(k.ahat.as_mut(), Op::Add, k.ghat.as_ref(), H.as_ref(), -1.0);
                copy(k.bhat.as_mut(), bh.rb());
                self.bias[t].copy_from_slice(&self.bias0);
            }
        }
        Ok(())
    }
}

/// The `whittle` direction: the filter, the control Riccati (the exact
/// sweep without measurement), the coupling and the closed-loop evaluation.
pub(crate) struct WhittleDirection {
    noise: Noise,
    sigma: f64,
    filter: WhittleFilter,
    control_noise: Noise,
    control_filter: Filter,
    sweep: Sweep,
    eval: ClosedLoop,
    /// Per knot: `σK_σ(V⁻¹ − σΠ)⁻¹π` (the coupling's offset through `K_σ`).
    ko: Vec<Vec<f64>>,
    /// Per knot: `(V⁻¹ − σΠ)⁻¹ = F(I − σFᵀΠF)⁻¹Fᵀ`.
    vcc: Vec<Mat<f64>>,
    /// `J` at the nominal and after the full step.
    merit: f64,
    predicted: f64,
    // Scratch.
    tmp: Mat<f64>,
    tmp2: Mat<f64>,
    chol_n: Cholesky,
    kt: Mat<f64>,
    xh: Vec<f64>,
    xn: Vec<f64>,
    d: Vec<f64>,
    dn: Vec<f64>,
    du: Vec<f64>,
    y: Vec<f64>,
}

impl WhittleDirection {
    fn new(problem: &ShootingProblem, noise: Noise, sigma: f64) -> Self {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let nu_max = problem.nu_max();
        let ny_max = noise
            .measurement
            .as_ref()
            .map_or(0, |(_, ms)| ms.iter().map(|m| m.jacobian.nrows()).max().unwrap_or(0));
        let control_noise = Noise {
            process: noise.process.clone(),
            measurement: None,
            initial: noise.initial.clone(),
        };
        let control_filter = Filter::new(problem, &control_noise);
        let sweep = Sweep::new(problem, &control_filter, &control_noise);
        Self {
            filter: WhittleFilter::new(problem, &noise),
            eval: ClosedLoop::new(problem, &noise),
            control_filter,
            sweep,
            control_noise,
            ko: (0..horizon).map(|t| vec![0.0; problem.node(t).nu()]).collect(),
            vcc: vec![zeros(n, n); horizon],
            merit: 0.0,
            predicted: 0.0,
            tmp: zeros(n, n),
            tmp2: zeros(n, n),
            chol_n: Cholesky::new(n),
            kt: zeros(nu_max, n),
            xh: vec![0.0; n],
            xn: vec![0.0; n],
            d: vec![0.0; n],
            dn: vec![0.0; n],
            du: vec![0.0; nu_max],
            y: vec![0.0; ny_max],
            noise,
            sigma,
        }
    }

    fn breakdown(iter: usize, knot: Option<usize>, sigma: f64, condition: RiskCondition) -> SolverError {
        SolverError::RiskBreakdown {
            iter,
            knot,
            sigma,
            condition,
        }
    }

    /// The coupling at every knot: `K_w = K_σ(I + σVccΠ)` into `ws.K`, and
    /// the offset `σK_σVccπ`.
    fn couple(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), usize> {
        let sigma = self.sigma;
        for t in 0..problem.horizon() {
            let nu = problem.node(t).nu();
            let pi = &ws.Vxx[t];
            let fc = &self.filter.fc[t];
            // I − σFᵀΠF.
            gemm(self.tmp.as_mut(), Op::Set, pi.as_ref(), fc.as_ref(), 1.0);
            {
                let mut cm = self.chol_n.storage_mut();
                gemm(cm.rb_mut(), Op::Set, fc.transpose(), self.tmp.as_ref(), -sigma);
                add_diagonal(cm.rb_mut(), 1.0);
            }
            self.chol_n.factor_in_place().map_err(|_| t)?;
            copy_transpose(self.tmp2.as_mut(), fc.as_ref());
            self.chol_n.solve_lower_in_place(self.tmp2.as_mut());
            let vcc = &mut self.vcc[t];
            gemm(vcc.as_mut(), Op::Set, self.tmp2.transpose(), self.tmp2.as_ref(), 1.0);
            if nu == 0 {
                continue;
            }
            // K_σ Vcc (nu × n), then K_w = K_σ + σ(K_σVcc)Π, offset σ(K_σVcc)π.
            let mut kv = self.kt.as_mut().submatrix_mut(0, 0, nu, problem.ndx());
            gemm(kv.rb_mut(), Op::Set, ws.K[t].as_ref(), vcc.as_ref(), 1.0);
            gemv(
                &mut self.ko[t],
                Op::Set,
                kv.rb(),
                &self.sweep.s[t][..problem.ndx()],
                sigma,
            );
            gemm(ws.K[t].as_mut(), Op::Add, kv.rb(), pi.as_ref(), sigma);
        }
        Ok(())
    }

    /// The noise-free closed loop of the Whittle policy on the linearised
    /// model from the nominal: `k = −(d_u + K_w d)` into `ws.k`.
    fn step(&mut self, problem: &ShootingProblem, ws: &mut Workspace) {
        let (_, ms) = self.noise.measurement.as_ref().expect("checked by the solver");
        let filtered = self.filter.form == MeasurementForm::Filtered;
        self.d.copy_from_slice(&ws.fs[0]);
        self.xh.copy_from_slice(&ws.fs[0]);
        for t in 0..problem.horizon() {
            let node = problem.node(t);
            let data = node.data();
            let nu = node.nu();
            let e = &self.filter.knots[t];
            let H = &ms[t].jacobian;
            let y = &mut self.y[..H.nrows()];
            // x̌ = x̂ + σVcc(Πx̂ + π) enters only through K_w x̂ + K_σ·offset.
            let du = &mut self.du[..nu];
            if nu > 0 {
                du.copy_from_slice(&ws.k[t]);
                du.iter_mut().zip(&self.ko[t]).for_each(|(a, b)| *a = -(*a + b));
                gemv(du, Op::Add, ws.K[t].as_ref(), &self.xh, -1.0);
                // k = −(d_u + K_w d).
                let k = &mut ws.k[t];
                k.copy_from_slice(du);
                gemv(k, Op::Add, ws.K[t].as_ref(), &self.d, 1.0);
                k.iter_mut().for_each(|v| *v = -*v);
            }
            // d' = A d + B d_u + f̄'.
            let f1 = &ws.fs[t + 1];
            gemv(&mut self.dn, Op::Set, data.Fx.as_ref(), &self.d, 1.0);
            if nu > 0 {
                gemv(&mut self.dn, Op::Add, data.Fu.as_ref(), du, 1.0);
            }
            self.dn.iter_mut().zip(f1).for_each(|(a, b)| *a += b);
            // x̂' = Âx̂ + B̂d_u + Ĝ δy + bias + U f̄'.
            gemv(y, Op::Set, H.as_ref(), if filtered { &self.dn } else { &self.d }, 1.0);
            gemv(&mut self.xn, Op::Set, e.ahat.as_ref(), &self.xh, 1.0);
            if nu > 0 {
                gemv(&mut self.xn, Op::Add, e.bhat.as_ref(), du, 1.0);
            }
            gemv(&mut self.xn, Op::Add, e.ghat.as_ref(), y, 1.0);
            self.xn.iter_mut().zip(&self.filter.bias[t]).for_each(|(a, b)| *a += b);
            if filtered {
                gemv(&mut self.xn, Op::Add, e.uf.as_ref(), f1, 1.0);
            } else {
                self.xn.iter_mut().zip(f1).for_each(|(a, b)| *a += b);
            }
            std::mem::swap(&mut self.xh, &mut self.xn);
            std::mem::swap(&mut self.d, &mut self.dn);
        }
    }

    /// `J` of the policy (`K` in `ws`) with the estimator, at the nominal
    /// (`k̃ = 0`) and after the full step (`k̃ = ws.k`).
    fn evaluate(&mut self, problem: &ShootingProblem, ws: &Workspace) -> Result<[f64; 2], ClosedLoopFailure> {
        self.eval.objectives(
            problem,
            &self.noise,
            &self.filter.knots,
            &ws.K,
            Some(&ws.k),
            &ws.fs,
            self.sigma,
        )
    }
}

impl Direction for WhittleDirection {
    fn name(&self) -> &'static str {
        "RiskSensitiveWhittle"
    }

    fn feasibility_driven(&self) -> bool {
        true
    }

    /// The risk-sensitive filter at the knots' current derivatives.
    fn prepare(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), SolverError> {
        let (iter, sigma) = (ws.iter, self.sigma);
        self.filter.run(problem, &self.noise, sigma).map_err(|f| match f {
            FilterFailure::Singular(knot) => SolverError::SingularInnovation { iter, knot },
            FilterFailure::Breakdown(t) => Self::breakdown(iter, Some(t), sigma, RiskCondition::Filter),
        })
    }

    /// The control Riccati, the coupling, the step and the merit.
    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure> {
        let (iter, preg, sigma) = (ws.iter, ws.preg, self.sigma);
        self.sweep
            .run(
                problem,
                &self.control_filter,
                &self.control_noise,
                ws,
                sigma,
                preg,
                false,
            )
            .map_err(|f| sweep_failure(f, iter, sigma, RiskCondition::Control))?;
        self.couple(problem, ws)
            .map_err(|t| DirectionFailure::Fatal(Self::breakdown(iter, Some(t), sigma, RiskCondition::Coupling)))?;
        self.step(problem, ws);
        self.sweep.deterministic_prediction(problem, ws);
        let [j0, j1] = self.evaluate(problem, ws).map_err(|f| match f {
            ClosedLoopFailure::Breakdown(knot) => {
                DirectionFailure::Fatal(Self::breakdown(iter, knot, sigma, RiskCondition::ClosedLoop))
            }
            ClosedLoopFailure::NonFinite(t) => DirectionFailure::Backward(BackwardFailure::NonFinite(t)),
        })?;
        self.merit = j0;
        self.predicted = j1;
        Ok(())
    }

    /// `d = [2Δ, −2Δ]`: the expected improvement `α(d₀ + ½αd₁) = Δ(2α − α²)`
    /// (`Δ ≥ 0` at the optimum of the local model; a rounding-level negative
    /// `Δ` at the optimum is taken as 0).
    fn expected_improvement(&mut self, _problem: &ShootingProblem, ws: &mut Workspace) {
        let delta = (self.merit - self.predicted).max(0.0);
        ws.d = [2.0 * delta, -2.0 * delta];
    }

    /// FDDP's test on the merit: the deterministic cost's actual change plus
    /// the risk part's predicted one.
    fn accepts(&mut self, _problem: &ShootingProblem, ws: &mut Workspace, alpha: f64, o: &SolverOptions) -> bool {
        ws.dV_exp = alpha * (ws.d[0] + 0.5 * alpha * ws.d[1]);
        ws.dV += ws.dV_exp - self.sweep.deterministic_expected(alpha);
        accepts(ws, o, true)
    }

    fn solution_extras(&self) -> Option<RiskSummary> {
        Some(RiskSummary {
            sigma: self.sigma,
            recursion: "whittle",
            objective: Some(self.merit),
            covariances: self.filter.vc.clone(),
            filter_gains: self.filter.knots.iter().map(|k| k.ghat.clone()).collect(),
            kept_gains: None,
        })
    }
}

/// The risk-sensitive solver with the `whittle` recursion (see the module
/// documentation): the optimal output-feedback LEQG controller.
pub struct RiskSensitiveWhittle(Engine<WhittleDirection>);

impl RiskSensitiveWhittle {
    /// A solver for `problem` with the uncertainty `noise` (which must have
    /// a measurement: without one the state is known and the optimum is the
    /// `exact` recursion, iterative LEQG) and sensitivity `sigma`.
    pub fn new(problem: ShootingProblem, noise: Noise, sigma: f64) -> Result<Self, NoiseError> {
        check(&problem, &noise, sigma)?;
        if noise.measurement.is_none() {
            return Err(NoiseError::Unsupported {
                what: "recursion whittle".into(),
                why: "it needs a measurement; without one the state is known and the optimal \
                      controller is the exact recursion (iterative LEQG)"
                    .into(),
            });
        }
        let dir = WhittleDirection::new(&problem, noise, sigma);
        let ws = Workspace::new(&problem);
        Ok(Self(Engine::new(dir, problem, ws, SolverOptions::default())))
    }

    /// The exact objective `J(σ)` of the policy at the iterate of the last
    /// backward pass (the gains `K_w` on the estimator).
    pub fn objective(&self) -> f64 {
        self.0.dir.merit
    }

    /// The objective after the last backward pass's full step (the Whittle
    /// policy's on the local model).
    pub fn predicted_objective(&self) -> f64 {
        self.0.dir.predicted
    }

    /// The covariances `V_t` of the filter that the coupling sees.
    pub fn covariances(&self) -> &[Mat<f64>] {
        &self.0.dir.filter.vc
    }

    /// The policy around the iterate after its last backward pass: the
    /// gains `K_w` and the estimator's linear part (see [`OutputFeedback`]).
    pub fn policy(&self) -> OutputFeedback {
        let dir = &self.0.dir;
        OutputFeedback {
            form: dir.filter.form,
            xs: self.0.ws.xs.clone(),
            us: self.0.ws.us.clone(),
            gains: self.0.ws.K.clone(),
            estimator_a: dir.filter.knots.iter().map(|k| k.ahat.clone()).collect(),
            estimator_b: dir.filter.knots.iter().map(|k| k.bhat.clone()).collect(),
            estimator_g: dir.filter.knots.iter().map(|k| k.ghat.clone()).collect(),
        }
    }

    /// The exact `J(σ)` and `E[L]` of the policy with gains `gains` on this
    /// solver's estimator (the risk-sensitive filter at `(xs, us)`) on the
    /// local linear-Gaussian model ([`super::RiskSensitive::evaluate_policy`]
    /// evaluates gains on the Kalman filter). `E[L]` is the same policy's
    /// expected cost (the evaluation at σ = 0 of the same estimator).
    ///
    /// # Errors
    /// [`SolverError::WarmStart`] or [`SolverError::InvalidOptions`] if the
    /// trajectory or the gains do not fit; [`SolverError::SingularInnovation`];
    /// [`SolverError::RiskBreakdown`] (iteration 0) if the filter does not
    /// exist or `E exp(σL)` is infinite for this policy.
    pub fn evaluate_policy(
        &mut self,
        xs: &[Vec<f64>],
        us: &[Vec<f64>],
        gains: &[Mat<f64>],
    ) -> Result<PolicyEvaluation, SolverError> {
        super::check_gains(&self.0.problem, gains)?;
        self.0.set_candidate(xs, us, false)?;
        self.0.calc_diff();
        let dir = &mut self.0.dir;
        let sigma = dir.sigma;
        dir.filter
            .run(&self.0.problem, &dir.noise, sigma)
            .map_err(|f| match f {
                FilterFailure::Singular(knot) => SolverError::SingularInnovation { iter: 0, knot },
                FilterFailure::Breakdown(t) => WhittleDirection::breakdown(0, Some(t), sigma, RiskCondition::Filter),
            })?;
        let mut values = [0.0; 2];
        for (v, s) in values.iter_mut().zip([sigma, 0.0]) {
            *v = dir
                .eval
                .objectives(
                    &self.0.problem,
                    &dir.noise,
                    &dir.filter.knots,
                    gains,
                    None,
                    &self.0.ws.fs,
                    s,
                )
                .map(|[j, _]| j)
                .map_err(|f| match f {
                    ClosedLoopFailure::Breakdown(knot) => {
                        WhittleDirection::breakdown(0, knot, s, RiskCondition::ClosedLoop)
                    }
                    ClosedLoopFailure::NonFinite(t) => SolverError::NonFiniteValueFunction {
                        iter: 0,
                        node: t,
                        preg: 0.0,
                    },
                })?;
        }
        Ok(PolicyEvaluation {
            sigma,
            objective: values[0],
            expected: values[1],
        })
    }
}

engine_solver!(RiskSensitiveWhittle);
risk_solver_common!(RiskSensitiveWhittle);

/// An affine output-feedback policy with a linear estimator, around a
/// nominal `(xs, us)` without gaps: `u_t = ū_t − K_t x̃_t`,
/// `x̃_{t+1} = Â_t x̃_t + B̂_t δu_t + Ĝ_t δy_t`, `x̃_0 = 0`, where `δy_t` is the
/// measurement of knot `t` minus its value on the nominal (`y_t − H_t x̄_t`
/// in the predictor form, `y_t − H_t x̄_{t+1}` in the filtered form, in
/// tangent coordinates).
#[derive(Clone, Debug)]
pub struct OutputFeedback {
    /// The measurement timing.
    pub form: MeasurementForm,
    /// The nominal states.
    pub xs: Vec<Vec<f64>>,
    /// The nominal controls.
    pub us: Vec<Vec<f64>>,
    /// `K_t` (`nu × ndx`).
    pub gains: Vec<Mat<f64>>,
    /// `Â_t` (`ndx × ndx`).
    pub estimator_a: Vec<Mat<f64>>,
    /// `B̂_t` (`ndx × nu`).
    pub estimator_b: Vec<Mat<f64>>,
    /// `Ĝ_t` (`ndx × ny`).
    pub estimator_g: Vec<Mat<f64>>,
}

impl OutputFeedback {
    /// The controls the policy applies for the measurement deviations `dys`
    /// (one per knot; the estimator reads `dys[t]` after `u_t`).
    pub fn controls(&self, dys: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = self.estimator_a.first().map_or(0, |a| a.nrows());
        let mut xh = vec![0.0; n];
        let mut xn = vec![0.0; n];
        let mut out = Vec::with_capacity(self.us.len());
        for (t, u) in self.us.iter().enumerate() {
            let mut du = vec![0.0; u.len()];
            if !u.is_empty() {
                gemv(&mut du, Op::Set, self.gains[t].as_ref(), &xh, -1.0);
            }
            gemv(&mut xn, Op::Set, self.estimator_a[t].as_ref(), &xh, 1.0);
            if !u.is_empty() {
                gemv(&mut xn, Op::Add, self.estimator_b[t].as_ref(), &du, 1.0);
            }
            gemv(&mut xn, Op::Add, self.estimator_g[t].as_ref(), &dys[t], 1.0);
            std::mem::swap(&mut xh, &mut xn);
            out.push(u.iter().zip(&du).map(|(a, b)| a + b).collect());
        }
        out
    }
}
