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
//! On a linear-quadratic problem one full step reaches the optimum.
//!
//! **The merit, in closed form.** On the local model the Q function of the
//! information state `N(x̂, V)` is `(1/σ) log ∫ N(x; x̂, V) exp(σQ(x, u)) dx`
//! plus constants that do not depend on `u` or `x̂` (`Q` the
//! perfect-information Q function of part 1; the measurement integrates out,
//! and the value of the information state is `(1/σ) log ∫ N exp(σ·value)`
//! by induction). Hence:
//! - a deterministic deviation `d_t` of the control from the Whittle law
//!   costs exactly `½d_tᵀ𝒬_td_t`, independently across knots, with
//!   `𝒬 = Quu + σQux(V⁻¹ − σQxx)⁻¹Qxu = Quu𝒢⁻¹Quu`,
//!   `𝒢 = Quu − σQuxVccQxu` (Woodbury, `Qxx = Π + QxuQuu⁻¹Qux`);
//! - `E exp(σL)` of the closed loop exists iff `𝒢 ≻ 0` at every knot
//!   (`RiskCondition::ClosedLoop`): for σ > 0 this is `V⁻¹ − σQxx ≻ 0`,
//!   stronger than the coupling's `V⁻¹ − σΠ ≻ 0` in discrete time;
//! - the optimum of the local model is the perfect-information one (the
//!   control sweep's) plus `Σ_t −(1/2σ) log det E_t`,
//!   `E = I − σLᵀK_σVccK_σᵀL`, `Quu = LLᵀ` (at σ → 0,
//!   `½ tr(K_σᵀQuuK_σV)`, LQG's cost of estimation).
//!
//! The iteration's `J` after the full step is that optimum, the nominal's
//! is that plus `Δ = ½Σ_t k_tᵀ𝒬_tk_t` (the step is the deviation), and the
//! expected improvement of a step α is `Δ(2α − α²)`. All of it costs
//! `O(nu²·ndx)` per knot. The exact evaluation of the closed loop
//! ([`super::closed_loop`], on `2·ndx`) is what `evaluate_policy` and
//! `crocus evaluate` run, and what the tests compare these formulas with
//! (the objective, and the breakdown σ to 1e-6).
//!
//! **Playback.** The solution's gains are `K_w` (`solution.json`'s `K`): the
//! simulator applies them to the true state, as if the estimate were exact.
#![allow(non_snake_case)]

use super::closed_loop::{sym_into, ClosedLoop, ClosedLoopFailure, EstimatorKnot};
use super::filter::Filter;
use super::sweep::Sweep;
use super::{check, sweep_failure, PolicyEvaluation};
use crate::linalg::{
    add_diagonal, copy, copy_transpose, gemm, gemm_lower, gemv, mirror_lower, psd_factor, symv_lower, zeros, Cholesky,
    Mat, MatMut, Op,
};
use crate::noise::{Measurement, MeasurementForm, Noise, NoiseError};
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
    /// Per knot: `Ṽ_t = (V_a⁻¹ − σLxx)⁻¹`, and the Kalman gain of the
    /// knot's measurement (`G_a` of `y_t`, predictor; `G` of `y_{t+1}`,
    /// filtered). The estimator's matrices are formed from them on demand
    /// ([`Self::estimator`]); the iteration applies them as products.
    vt: Vec<Mat<f64>>,
    gain: Vec<Mat<f64>>,
    /// The factor `F_t` of the covariance `V_t = F_tF_tᵀ` the coupling sees
    /// (predictor: before the measurement of `x_t`; filtered: after it).
    fc: Vec<Mat<f64>>,
    /// Per knot: whether `H` is the identity and `D_f`, `C_f` diagonal (the
    /// products with them are then skipped or scalings).
    shapes: Vec<Shapes>,
    // Scratch.
    v: Mat<f64>,
    va: Mat<f64>,
    fa: Mat<f64>,
    tmp: Mat<f64>,
    tmp2: Mat<f64>,
    /// `I − σFᵀLxxF` with a panel of `n` rows for `F R⁻ᵀ`.
    chol_n: Cholesky,
    /// `S_y = HVHᵀ + D_fD_fᵀ`, one per measurement size, with a panel of
    /// `n` rows for `VHᵀR⁻ᵀ`.
    chol_y: Vec<Cholesky>,
}

/// The structure of a knot's measurement and noise matrices.
#[derive(Clone, Copy)]
struct Shapes {
    h_identity: bool,
    d_diagonal: bool,
    c_diagonal: bool,
}

/// Whether `a` is square with zero off-diagonal entries.
fn is_diagonal(a: &Mat<f64>) -> bool {
    a.nrows() == a.ncols() && (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| i == j || a[(i, j)] == 0.0))
}

/// `(V⁻¹ − σX)⁻¹` for `V = FFᵀ` (semi-definite) and symmetric `X`, as
/// `F(I − σFᵀXF)⁻¹Fᵀ = ZZᵀ` with `I − σFᵀXF = RRᵀ` and `Z = FR⁻ᵀ` (one
/// factorisation with its panel, `chol` of size `n` with `n` panel rows),
/// into `out`; `tmp` is scratch (`n × n`). `Err` when `I − σFᵀXF` is not
/// positive definite (the condition of the inverse's existence as a
/// covariance).
fn tilted_inverse(
    chol: &mut Cholesky,
    f: &Mat<f64>,
    x: &Mat<f64>,
    sigma: f64,
    tmp: &mut Mat<f64>,
    out: &mut Mat<f64>,
) -> Result<(), ()> {
    gemm(tmp.as_mut(), Op::Set, x.as_ref(), f.as_ref(), 1.0);
    {
        let (mut cm, panel) = chol.storage_and_panel_mut();
        gemm_lower(cm.rb_mut(), Op::Set, f.transpose(), tmp.as_ref(), -sigma);
        add_diagonal(cm, 1.0);
        copy(panel, f.as_ref());
    }
    chol.factor_in_place().map_err(|_| ())?;
    let z = chol.panel();
    gemm_lower(out.as_mut(), Op::Set, z, z.transpose(), 1.0);
    mirror_lower(out.as_mut());
    Ok(())
}

/// `dst += a aᵀ` on the lower triangle (`a` diagonal: its squares).
fn add_outer_lower(mut dst: MatMut<'_, f64>, a: &Mat<f64>, diagonal: bool) {
    if diagonal {
        for i in 0..a.nrows() {
            dst[(i, i)] += a[(i, i)] * a[(i, i)];
        }
    } else {
        gemm_lower(dst, Op::Add, a.as_ref(), a.transpose(), 1.0);
    }
}

impl WhittleFilter {
    fn new(problem: &ShootingProblem, noise: &Noise) -> Self {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let (form, ms) = noise.measurement.as_ref().expect("checked by the solver");
        let mut chol_y: Vec<Cholesky> = Vec::new();
        for m in ms {
            let ny = m.jacobian.nrows();
            if !chol_y.iter().any(|c| c.dim() == ny) {
                chol_y.push(Cholesky::with_panel(ny, n));
            }
        }
        let shapes = (0..horizon)
            .map(|t| {
                let h = &ms[t].jacobian;
                Shapes {
                    h_identity: is_diagonal(h) && (0..h.nrows()).all(|i| h[(i, i)] == 1.0),
                    d_diagonal: is_diagonal(ms[t].noise.factor()),
                    c_diagonal: is_diagonal(noise.process[t].factor()),
                }
            })
            .collect();
        Self {
            form: *form,
            vt: vec![zeros(n, n); horizon],
            gain: (0..horizon).map(|t| zeros(n, ms[t].jacobian.nrows())).collect(),
            fc: vec![zeros(n, n); horizon],
            shapes,
            v: zeros(n, n),
            va: zeros(n, n),
            fa: zeros(n, n),
            tmp: zeros(n, n),
            tmp2: zeros(n, n),
            chol_n: Cholesky::with_panel(n, n),
            chol_y,
        }
    }

    /// The Kalman update of the covariance `v` by the measurement `(H, D_f)`:
    /// with `S_y = HVHᵀ + D_fD_fᵀ = RRᵀ` and `Z = VHᵀR⁻ᵀ` (one factorisation
    /// with its panel), the gain `G_a = ZR⁻¹` into `ga` (`n × ny`) and
    /// `V_a = V − ZZᵀ` into `out`.
    fn update(
        chol_y: &mut [Cholesky],
        ga: &mut Mat<f64>,
        v: &Mat<f64>,
        m: &Measurement,
        shapes: Shapes,
        out: &mut Mat<f64>,
    ) -> Result<(), ()> {
        let (H, dg) = (&m.jacobian, m.noise.factor());
        let (ny, n) = (H.nrows(), H.ncols());
        let i = chol_y
            .iter()
            .position(|c| c.dim() == ny)
            .expect("sized at construction");
        let chol = &mut chol_y[i];
        {
            let (mut sy, mut panel) = chol.storage_and_panel_mut();
            if shapes.h_identity {
                copy(sy.rb_mut(), v.as_ref());
                copy(panel.rb_mut(), v.as_ref());
            } else {
                gemm(panel.rb_mut(), Op::Set, v.as_ref(), H.transpose(), 1.0);
                gemm_lower(sy.rb_mut(), Op::Set, H.as_ref(), panel.rb(), 1.0);
            }
            add_outer_lower(sy, dg, shapes.d_diagonal);
        }
        chol.factor_in_place().map_err(|_| ())?;
        let z = chol.panel();
        copy(out.as_mut(), v.as_ref());
        gemm_lower(out.as_mut(), Op::Add, z, z.transpose(), -1.0);
        mirror_lower(out.as_mut());
        debug_assert_eq!((ga.nrows(), ga.ncols()), (n, ny));
        copy(ga.as_mut(), z);
        chol.solve_right_lower_in_place(ga.as_mut());
        Ok(())
    }

    /// The filter along the knots' current derivatives: `V_t`, `Ṽ_t` and the
    /// gains.
    fn run(&mut self, problem: &ShootingProblem, noise: &Noise, sigma: f64) -> Result<(), FilterFailure> {
        let (_, ms) = noise.measurement.as_ref().expect("checked by the solver");
        let l0 = noise.initial.factor();
        gemm(self.v.as_mut(), Op::Set, l0.as_ref(), l0.transpose(), 1.0);
        let filtered = self.form == MeasurementForm::Filtered;
        for t in 0..problem.horizon() {
            let d = problem.node(t).data();
            let A = &d.Fx;
            let (m, shapes) = (&ms[t], self.shapes[t]);
            psd_factor(self.fc[t].as_mut(), self.v.as_ref(), PSD_TOL);
            if filtered {
                copy(self.va.as_mut(), self.v.as_ref());
            } else {
                Self::update(&mut self.chol_y, &mut self.gain[t], &self.v, m, shapes, &mut self.va)
                    .map_err(|_| FilterFailure::Singular(t))?;
            }
            // Ṽ = (V_a⁻¹ − σLxx)⁻¹.
            psd_factor(self.fa.as_mut(), self.va.as_ref(), PSD_TOL);
            sym_into(self.tmp.as_mut(), d.Lxx.as_ref());
            tilted_inverse(
                &mut self.chol_n,
                &self.fa,
                &self.tmp,
                sigma,
                &mut self.tmp2,
                &mut self.vt[t],
            )
            .map_err(|_| FilterFailure::Breakdown(t))?;
            // V⁻ = AṼAᵀ + C_fC_fᵀ (into v).
            gemm(self.tmp2.as_mut(), Op::Set, A.as_ref(), self.vt[t].as_ref(), 1.0);
            gemm_lower(self.v.as_mut(), Op::Set, self.tmp2.as_ref(), A.transpose(), 1.0);
            add_outer_lower(self.v.as_mut(), noise.process[t].factor(), shapes.c_diagonal);
            mirror_lower(self.v.as_mut());
            if filtered {
                // The measurement of x_{t+1}: V⁺ = V⁻ − GHV⁻.
                copy(self.tmp.as_mut(), self.v.as_ref());
                Self::update(&mut self.chol_y, &mut self.gain[t], &self.tmp, m, shapes, &mut self.v)
                    .map_err(|_| FilterFailure::Singular(t))?;
            }
        }
        Ok(())
    }

    /// `V_t = F_tF_tᵀ` per knot.
    fn covariances(&self) -> Vec<Mat<f64>> {
        self.fc
            .iter()
            .map(|f| {
                let mut v = zeros(f.nrows(), f.nrows());
                gemm(v.as_mut(), Op::Set, f.as_ref(), f.transpose(), 1.0);
                v
            })
            .collect()
    }

    /// The estimator's linear part at the knots' current derivatives (after
    /// [`Self::run`]): predictor `Â = AM − ĜH`, `B̂ = B + σAṼLxu`,
    /// `Ĝ = AMG_a`; filtered `Â = UAM`, `B̂ = U(B + σAṼLxu)`, `Ĝ = G`,
    /// `U = I − GH`; `M = I + σṼLxx`.
    fn estimator(&self, problem: &ShootingProblem, noise: &Noise, sigma: f64) -> Vec<EstimatorKnot> {
        let n = problem.ndx();
        let (_, ms) = noise.measurement.as_ref().expect("checked by the solver");
        let (mut lxx, mut av, mut am) = (zeros(n, n), zeros(n, n), zeros(n, n));
        (0..problem.horizon())
            .map(|t| {
                let node = problem.node(t);
                let (d, nu) = (node.data(), node.nu());
                let (A, B, H) = (&d.Fx, &d.Fu, &ms[t].jacobian);
                let g = &self.gain[t];
                let mut k = EstimatorKnot::new(n, nu, H.nrows(), self.form);
                sym_into(lxx.as_mut(), d.Lxx.as_ref());
                gemm(av.as_mut(), Op::Set, A.as_ref(), self.vt[t].as_ref(), 1.0);
                copy(am.as_mut(), A.as_ref());
                gemm(am.as_mut(), Op::Add, av.as_ref(), lxx.as_ref(), sigma);
                let mut bh = B.clone();
                gemm(bh.as_mut(), Op::Add, av.as_ref(), d.Lxu.as_ref(), sigma);
                if self.form == MeasurementForm::Filtered {
                    copy(k.ghat.as_mut(), g.as_ref());
                    gemm(k.uf.as_mut(), Op::Set, g.as_ref(), H.as_ref(), -1.0);
                    add_diagonal(k.uf.as_mut(), 1.0);
                    gemm(k.ahat.as_mut(), Op::Set, k.uf.as_ref(), am.as_ref(), 1.0);
                    gemm(k.bhat.as_mut(), Op::Set, k.uf.as_ref(), bh.as_ref(), 1.0);
                } else {
                    gemm(k.ghat.as_mut(), Op::Set, am.as_ref(), g.as_ref(), 1.0);
                    copy(k.ahat.as_mut(), am.as_ref());
                    gemm(k.ahat.as_mut(), Op::Add, k.ghat.as_ref(), H.as_ref(), -1.0);
                    copy(k.bhat.as_mut(), bh.as_ref());
                }
                k
            })
            .collect()
    }
}

/// The `whittle` direction: the filter, the control Riccati (the exact
/// sweep without measurement), the coupling, the step and the merit.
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
    /// The knot's `K_σFR⁻ᵀ` (`nu × n`; `RRᵀ = I − σFᵀΠF`).
    ky: Mat<f64>,
    /// Per knot: `R_E⁻¹Lᵀ` (`nu × nu`), with `Quu = LLᵀ` and
    /// `E = I − σLᵀK_σVccK_σᵀL = R_ER_Eᵀ`, so that a feed-forward deviation
    /// `d` costs `½‖R_E⁻¹Lᵀd‖² = ½dᵀ𝒬d`.
    dev: Vec<Mat<f64>>,
    /// `Σ_t −(1/2σ) log det E_t` (at σ = 0, `Σ_t ½ tr(K_σVccK_σᵀQuu)`):
    /// what the output feedback adds to the perfect-information optimum.
    coupling_cost: f64,
    /// `J` at the nominal and after the full step.
    merit: f64,
    predicted: f64,
    // Scratch.
    tmp: Mat<f64>,
    /// `I − σFᵀΠF`.
    chol_n: Cholesky,
    /// The factors of `Quu` and of `E`, one per control size.
    chol_u: Vec<(Cholesky, Cholesky)>,
    lq: Mat<f64>,
    pu: Mat<f64>,
    pl: Mat<f64>,
    diag_u: Vec<f64>,
    kt: Mat<f64>,
    xh: Vec<f64>,
    xn: Vec<f64>,
    gx: Vec<f64>,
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
            ky: zeros(nu_max, n),
            dev: (0..horizon)
                .map(|t| zeros(problem.node(t).nu(), problem.node(t).nu()))
                .collect(),
            coupling_cost: 0.0,
            merit: 0.0,
            predicted: 0.0,
            tmp: zeros(n, n),
            chol_n: Cholesky::new(n),
            chol_u: {
                let mut pool: Vec<(Cholesky, Cholesky)> = Vec::new();
                for t in 0..horizon {
                    let nu = problem.node(t).nu();
                    if !pool.iter().any(|c| c.0.dim() == nu) {
                        pool.push((Cholesky::new(nu), Cholesky::new(nu)));
                    }
                }
                pool
            },
            lq: zeros(nu_max, nu_max),
            pu: zeros(nu_max, nu_max),
            pl: zeros(nu_max, nu_max),
            diag_u: vec![0.0; nu_max],
            kt: zeros(nu_max, n),
            xh: vec![0.0; n],
            xn: vec![0.0; n],
            gx: vec![0.0; n],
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

    /// The coupling at every knot: `K_w = K_σ(I + σVccΠ)` into `ws.K`, the
    /// offset `σK_σVccπ`, and the deviation factors and cost of the output
    /// feedback ([`Self::dev`], [`Self::coupling_cost`]).
    fn couple(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), (usize, RiskCondition)> {
        let sigma = self.sigma;
        self.coupling_cost = 0.0;
        // The first knot without E exp(σL): the gains are still completed,
        // so that the failed policy can be inspected and evaluated.
        let mut unbounded = None;
        for t in 0..problem.horizon() {
            let nu = problem.node(t).nu();
            let pi = &ws.Vxx[t];
            let fc = &self.filter.fc[t];
            // Vcc = (V⁻¹ − σΠ)⁻¹ = FR⁻ᵀR⁻¹Fᵀ, RRᵀ = I − σFᵀΠF; only its
            // products with K_σ are needed: Y = K_σFR⁻ᵀ, K_σVcc = (YR⁻¹)Fᵀ,
            // K_σVccK_σᵀ = YYᵀ.
            let n = problem.ndx();
            gemm(self.tmp.as_mut(), Op::Set, pi.as_ref(), fc.as_ref(), 1.0);
            {
                let mut cm = self.chol_n.storage_mut();
                gemm_lower(cm.rb_mut(), Op::Set, fc.transpose(), self.tmp.as_ref(), -sigma);
                add_diagonal(cm, 1.0);
            }
            self.chol_n
                .factor_in_place()
                .map_err(|_| (t, RiskCondition::Coupling))?;
            if nu == 0 {
                continue;
            }
            let mut y = self.ky.as_mut().submatrix_mut(0, 0, nu, n);
            gemm(y.rb_mut(), Op::Set, ws.K[t].as_ref(), fc.as_ref(), 1.0);
            self.chol_n.solve_right_lower_transpose_in_place(y.rb_mut());
            gemm(
                self.pu.as_mut().submatrix_mut(0, 0, nu, nu),
                Op::Set,
                y.rb(),
                y.rb().transpose(),
                1.0,
            );
            self.chol_n.solve_right_lower_in_place(y.rb_mut());
            // K_σ Vcc (nu × n), then K_w = K_σ + σ(K_σVcc)Π, offset σ(K_σVcc)π.
            let mut kv = self.kt.as_mut().submatrix_mut(0, 0, nu, n);
            gemm(kv.rb_mut(), Op::Set, y.rb(), fc.transpose(), 1.0);
            gemv(
                &mut self.ko[t],
                Op::Set,
                kv.rb(),
                &self.sweep.s[t][..problem.ndx()],
                sigma,
            );
            match self.deviation(t, nu, &ws.Quu[t], sigma) {
                Ok(c) => self.coupling_cost += c,
                Err(f @ (_, RiskCondition::ClosedLoop)) => {
                    unbounded.get_or_insert(f);
                }
                Err(f) => return Err(f),
            }
            let kv = self.kt.as_ref().submatrix(0, 0, nu, problem.ndx());
            gemm(ws.K[t].as_mut(), Op::Add, kv, pi.as_ref(), sigma);
        }
        unbounded.map_or(Ok(()), Err)
    }

    /// The cost of a feed-forward deviation at knot `t` and the knot's share
    /// of the output feedback's cost, from `K_σVccK_σᵀ` (in `pu`) and the
    /// (regularised) `Quu`.
    ///
    /// With the estimate the policy sees, the Q function of the information
    /// state is `(1/σ) log ∫ N(x; x̂, V) exp(σQ(x, u)) dx`, `Q` the
    /// perfect-information one; its Hessian in `u` is
    /// `𝒬 = Quu + σQux(V⁻¹ − σQxx)⁻¹Qxu = Quu𝒢⁻¹Quu`,
    /// `𝒢 = Quu − σQuxVccQxu` (Woodbury, with `Qxx = Π + QxuQuu⁻¹Qux` and
    /// `Qux = QuuK_σ`). A deterministic deviation `d_t` from the Whittle
    /// control costs exactly `½d_tᵀ𝒬_td_t`, independently across knots, and
    /// the integral exists iff `𝒢 ≻ 0`, i.e. `E = I − σLᵀK_σVccK_σᵀL ≻ 0`
    /// (`Quu = LLᵀ`, `𝒢 = LELᵀ`): the existence of `E exp(σL)` for the
    /// closed loop. Comparing this integral with the one of the
    /// perfect-information value `Π` gives the knot's constant
    /// `−(1/2σ) log det E`. Returns that constant; writes `R_E⁻¹Lᵀ` into
    /// `dev[t]`.
    fn deviation(&mut self, t: usize, nu: usize, quu: &Mat<f64>, sigma: f64) -> Result<f64, (usize, RiskCondition)> {
        let i = self
            .chol_u
            .iter()
            .position(|c| c.0.dim() == nu)
            .expect("sized at construction");
        let (cq, ce) = &mut self.chol_u[i];
        cq.factor(quu.as_ref()).map_err(|_| (t, RiskCondition::Control))?;
        // L with its strict upper triangle zero.
        let mut l = self.lq.as_mut().submatrix_mut(0, 0, nu, nu);
        l.fill(0.0);
        let lf = cq.lower();
        for j in 0..nu {
            for r in j..nu {
                l[(r, j)] = lf[(r, j)];
            }
        }
        // P = K_σVccK_σᵀ (in pu), then PL and E = I − σLᵀ(PL).
        let p = self.pu.as_ref().submatrix(0, 0, nu, nu);
        let mut pl = self.pl.as_mut().submatrix_mut(0, 0, nu, nu);
        gemm(pl.rb_mut(), Op::Set, p, l.rb(), 1.0);
        let scale = if sigma == 0.0 { 1.0 } else { -sigma };
        let mut em = ce.storage_mut();
        gemm_lower(em.rb_mut(), Op::Set, l.rb().transpose(), pl.rb(), scale);
        let diag = &mut self.diag_u[..nu];
        for (k, dk) in diag.iter_mut().enumerate() {
            *dk = em[(k, k)];
        }
        if sigma == 0.0 {
            // No tilt: 𝒬 = Quu, the constant ½ tr(LᵀPL).
            copy_transpose(self.dev[t].as_mut(), l.rb());
            return Ok(0.5 * diag.iter().sum::<f64>());
        }
        add_diagonal(em.rb_mut(), 1.0);
        ce.factor_in_place().map_err(|_| (t, RiskCondition::ClosedLoop))?;
        let ld = ce.log_det_identity_plus(diag);
        copy_transpose(self.dev[t].as_mut(), l.rb());
        ce.solve_lower_in_place(self.dev[t].as_mut());
        Ok(-ld / (2.0 * sigma))
    }

    /// The noise-free closed loop of the Whittle policy on the linearised
    /// model from the nominal: `k = −(d_u + K_w d)` into `ws.k`. The
    /// estimate follows the filter's products (the estimator's matrices are
    /// not formed): predictor `x̂_a = x̂ + G_a(y − Hx̂)`; both forms
    /// `m = x̂_a + σṼ(Lxx x̂_a + Lxu δu + Lx)`, `p = A m + B δu + f̄'`;
    /// then `x̂' = p` (predictor) or `x̂' = p + G(y' − Hp)` (filtered).
    fn step(&mut self, problem: &ShootingProblem, ws: &mut Workspace) {
        let (_, ms) = self.noise.measurement.as_ref().expect("checked by the solver");
        let filtered = self.filter.form == MeasurementForm::Filtered;
        let sigma = self.sigma;
        self.d.copy_from_slice(&ws.fs[0]);
        self.xh.copy_from_slice(&ws.fs[0]);
        for t in 0..problem.horizon() {
            let node = problem.node(t);
            let data = node.data();
            let nu = node.nu();
            let H = &ms[t].jacobian;
            let g = &self.filter.gain[t];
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
            // x̂_a (into xh) and m = x̂_a + σṼ(Lxx x̂_a + Lxu δu + Lx) (into xn).
            if !filtered {
                gemv(y, Op::Set, H.as_ref(), &self.d, 1.0);
                gemv(y, Op::Add, H.as_ref(), &self.xh, -1.0);
                gemv(&mut self.xh, Op::Add, g.as_ref(), y, 1.0);
            }
            self.gx.copy_from_slice(&data.Lx);
            symv_lower(&mut self.gx, data.Lxx.as_ref(), &self.xh);
            if nu > 0 {
                gemv(&mut self.gx, Op::Add, data.Lxu.as_ref(), du, 1.0);
            }
            self.xn.copy_from_slice(&self.xh);
            gemv(&mut self.xn, Op::Add, self.filter.vt[t].as_ref(), &self.gx, sigma);
            // p = A m + B δu + f̄' (into xh).
            gemv(&mut self.xh, Op::Set, data.Fx.as_ref(), &self.xn, 1.0);
            if nu > 0 {
                gemv(&mut self.xh, Op::Add, data.Fu.as_ref(), du, 1.0);
            }
            self.xh.iter_mut().zip(f1).for_each(|(a, b)| *a += b);
            if filtered {
                gemv(y, Op::Set, H.as_ref(), &self.dn, 1.0);
                gemv(y, Op::Add, H.as_ref(), &self.xh, -1.0);
                gemv(&mut self.xh, Op::Add, g.as_ref(), y, 1.0);
            }
            std::mem::swap(&mut self.d, &mut self.dn);
        }
    }
}

impl Direction for WhittleDirection {
    fn name(&self) -> &'static str {
        "RiskSensitiveWhittle"
    }

    /// The noise replaced (it must have a measurement): the direction
    /// rebuilt for it.
    fn set_noise(&mut self, problem: &ShootingProblem, noise: Noise) -> Result<(), NoiseError> {
        check(problem, &noise, self.sigma)?;
        if noise.measurement.is_none() {
            return Err(NoiseError::Unsupported {
                what: "recursion whittle".into(),
                why: "it needs a measurement".into(),
            });
        }
        *self = Self::new(problem, noise, self.sigma);
        Ok(())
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
        let objective = self
            .sweep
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
            .map_err(|(t, c)| DirectionFailure::Fatal(Self::breakdown(iter, Some(t), sigma, c)))?;
        self.step(problem, ws);
        self.sweep.deterministic_prediction(problem, ws);
        // J of the full step is the optimum of the local model: the
        // perfect-information one plus the output feedback's constants; the
        // nominal's is that plus the feed-forward deviation's cost.
        let delta: f64 = (0..problem.horizon())
            .filter(|&t| problem.node(t).nu() > 0)
            .map(|t| {
                let nu = problem.node(t).nu();
                gemv(&mut self.du[..nu], Op::Set, self.dev[t].as_ref(), &ws.k[t], 1.0);
                0.5 * self.du[..nu].iter().map(|v| v * v).sum::<f64>()
            })
            .sum();
        self.predicted = objective.predicted + self.coupling_cost;
        self.merit = self.predicted + delta;
        if !(self.merit.is_finite() && self.predicted.is_finite()) {
            return Err(DirectionFailure::Backward(BackwardFailure::NonFinite(0)));
        }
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

    fn solution_extras(&self, problem: &ShootingProblem) -> Option<RiskSummary> {
        Some(RiskSummary {
            sigma: self.sigma,
            recursion: "whittle",
            objective: Some(self.merit),
            covariances: self.filter.covariances(),
            filter_gains: self
                .filter
                .estimator(problem, &self.noise, self.sigma)
                .into_iter()
                .map(|k| k.ghat)
                .collect(),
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

    /// The objective `J(σ)` at the iterate of the last backward pass: the
    /// local model's optimum plus the cost of the step as a deviation from
    /// it (the closed form of the module documentation). At a converged
    /// iterate it is the exact `J` of the policy, `K_w` on the estimator
    /// ([`Self::evaluate_policy`]).
    pub fn objective(&self) -> f64 {
        self.0.dir.merit
    }

    /// The objective after the last backward pass's full step (the Whittle
    /// policy's on the local model).
    pub fn predicted_objective(&self) -> f64 {
        self.0.dir.predicted
    }

    /// The covariances `V_t` of the filter that the coupling sees (as
    /// `F_tF_tᵀ`, the factor the coupling uses).
    pub fn covariances(&self) -> Vec<Mat<f64>> {
        self.0.dir.filter.covariances()
    }

    /// The policy around the iterate after its last backward pass: the
    /// gains `K_w` and the estimator's linear part (see [`OutputFeedback`]).
    pub fn policy(&self) -> OutputFeedback {
        let dir = &self.0.dir;
        let est = dir.filter.estimator(&self.0.problem, &dir.noise, dir.sigma);
        let mut out = OutputFeedback {
            form: dir.filter.form,
            xs: self.0.ws.xs.clone(),
            us: self.0.ws.us.clone(),
            gains: self.0.ws.K.clone(),
            estimator_a: Vec::with_capacity(est.len()),
            estimator_b: Vec::with_capacity(est.len()),
            estimator_g: Vec::with_capacity(est.len()),
        };
        for k in est {
            out.estimator_a.push(k.ahat);
            out.estimator_b.push(k.bhat);
            out.estimator_g.push(k.ghat);
        }
        out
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
        let est = dir.filter.estimator(&self.0.problem, &dir.noise, sigma);
        let mut values = [0.0; 2];
        for (v, s) in values.iter_mut().zip([sigma, 0.0]) {
            *v = dir
                .eval
                .objective(&self.0.problem, &dir.noise, &est, gains, &self.0.ws.fs, s)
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
