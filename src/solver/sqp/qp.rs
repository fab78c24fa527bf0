//! The SQP subproblem over the whole horizon, as one sparse conic QP for
//! clarabel: `min ½ δᵀPδ + qᵀδ` s.t. `Aδ + s = b`, `s ∈ K`, with
//! `δ = (δx₀, δu₀, δx₁, δu₁, …, δx_T)` in the tangent spaces of the iterate.
//!
//! Rows, in cone order:
//! 1. zero cone: `δx₀ = x₀ ⊖ x̄₀` (the initial gap), the linearised dynamics
//!    `δx_{t+1} = Fx δx_t + Fu δu_t + f̄_{t+1}` (`f̄_{t+1} = f(x̄_t, ū_t) ⊖ x̄_{t+1}`,
//!    the gaps of multiple shooting), and the equality rows `lb = ub`;
//! 2. non-negative orthant: every finite side of the bounds, `ub − (g + Gδ) ≥ 0`
//!    and `(g + Gδ) − lb ≥ 0`, and the minimum normal forces `f_z − f_min ≥ 0`;
//! 3. one second-order cone per friction cone: `(μ f_z, f_x, f_y) ∈ SOC₃`
//!    with `f = g + Gδ`.
//!
//! Every constraint row is an affine form of one row `r` of a knot's `g`,
//! `s = c + σ (g_r + G_r δ)`, so `A_row = −σ G_r` and `b_row = c + σ g_r`.
//! The sparsity pattern (dense blocks per knot) is built once; each SQP
//! iteration rewrites the values in place and hands them to clarabel
//! through its data-update interface.
#![allow(non_snake_case)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::pieces::constraint::ConstraintKind;
use crate::problem::ShootingProblem;

/// Where one nonzero of `A` takes its value from.
#[derive(Clone, Copy, Debug)]
enum Entry {
    /// A constant.
    Const(f64),
    /// `−Fx_t[i, j]`.
    NegFx(u32, u32, u32),
    /// `−Fu_t[i, j]`.
    NegFu(u32, u32, u32),
    /// `s · Gx_t[i, j]`.
    Gx(u32, u32, u32, f64),
    /// `s · Gu_t[i, j]`.
    Gu(u32, u32, u32, f64),
}

/// Where one entry of `b` takes its value from.
#[derive(Clone, Copy, Debug)]
enum Rhs {
    /// The gap `f̄_t[i]` (t = 0: the initial gap).
    Gap(u32, u32),
    /// `c + σ g_t[r]`.
    Row { t: u32, r: u32, c: f64, sigma: f64 },
}

/// One constraint row of the QP: knot `t`, row `r` of its `g`, `s = c + σ(g_r + G_r δ)`.
#[derive(Clone, Copy, Debug)]
struct RowSpec {
    t: usize,
    r: usize,
    c: f64,
    sigma: f64,
}

/// Why a QP solve failed.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum QpFailure {
    /// Certified infeasible; the knots whose rows carry the certificate.
    Infeasible(Vec<usize>),
    /// Any other status (numerical error, iteration limit, …).
    Status(String),
}

/// The assembled QP and its clarabel solver.
pub(crate) struct HorizonQp {
    /// Offset of `δx_t` (and `δu_t` at `ox[t] + ndx`) in `δ`.
    pub ox: Vec<usize>,
    ndx: usize,
    nus: Vec<usize>,
    /// Number of variables.
    pub n: usize,
    p_pattern: CscMatrix<f64>,
    p_src: Vec<(u32, u32, u32)>,
    a_pattern: CscMatrix<f64>,
    a_src: Vec<Entry>,
    rhs: Vec<Rhs>,
    /// The knot of each row of `A` (T for the terminal knot; the dynamics
    /// rows of `t → t+1` belong to `t`).
    row_knot: Vec<usize>,
    q: Vec<f64>,
    b: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    /// The QP solution `δ`.
    pub x: Vec<f64>,
    /// The multipliers of the rows of `A` (clarabel's `z`).
    pub z: Vec<f64>,
    /// `q + Aᵀz` (the gradient of the QP's Lagrangian at `δ = 0`).
    pub grad_lagrangian: Vec<f64>,
    /// Interior-point iterations of the last solve.
    pub iterations: u32,
    /// `(knot, first row in g, first row in A)` of every friction cone, sorted.
    cone_rows: Vec<(usize, usize, usize)>,
}

impl HorizonQp {
    /// Builds the pattern of `problem`'s QP (its constraint layouts must not change afterwards).
    pub(crate) fn new(problem: &ShootingProblem, settings: DefaultSettings<f64>) -> Self {
        let t_max = problem.horizon();
        let ndx = problem.ndx();
        let nus: Vec<usize> = (0..t_max).map(|t| problem.node(t).nu()).collect();
        let mut ox = Vec::with_capacity(t_max + 1);
        let mut n = 0;
        for t in 0..=t_max {
            ox.push(n);
            n += ndx + if t < t_max { nus[t] } else { 0 };
        }
        // P: the upper triangle of each knot's dense block [Lxx Lxu; Lxuᵀ Luu].
        let mut p_trip: Vec<(usize, usize, (u32, u32, u32))> = Vec::new();
        for t in 0..=t_max {
            let m = ndx + if t < t_max { nus[t] } else { 0 };
            for j in 0..m {
                for i in 0..=j {
                    p_trip.push((ox[t] + i, ox[t] + j, (t as u32, i as u32, j as u32)));
                }
            }
        }
        // A, b, cones.
        let mut a_trip: Vec<(usize, usize, Entry)> = Vec::new();
        let mut rhs = Vec::new();
        let mut row_knot = Vec::new();
        let mut row = 0usize;
        for i in 0..ndx {
            a_trip.push((row, ox[0] + i, Entry::Const(1.0)));
            rhs.push(Rhs::Gap(0, i as u32));
            row_knot.push(0);
            row += 1;
        }
        for t in 0..t_max {
            for i in 0..ndx {
                for j in 0..ndx {
                    a_trip.push((row, ox[t] + j, Entry::NegFx(t as u32, i as u32, j as u32)));
                }
                for j in 0..nus[t] {
                    a_trip.push((row, ox[t] + ndx + j, Entry::NegFu(t as u32, i as u32, j as u32)));
                }
                a_trip.push((row, ox[t + 1] + i, Entry::Const(1.0)));
                rhs.push(Rhs::Gap(t as u32 + 1, i as u32));
                row_knot.push(t);
                row += 1;
            }
        }
        let node = |t: usize| if t < t_max { problem.node(t) } else { problem.terminal() };
        let (mut zero, mut nonneg, mut socs) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..=t_max {
            let Some(layout) = node(t).constraints() else { continue };
            for b in layout.blocks() {
                match &b.kind {
                    ConstraintKind::Bounds { lb, ub } => {
                        for (k, r) in b.rows().enumerate() {
                            let (l, u) = (lb[k], ub[k]);
                            if l == u {
                                zero.push(RowSpec {
                                    t,
                                    r,
                                    c: l,
                                    sigma: -1.0,
                                });
                                continue;
                            }
                            if u.is_finite() {
                                nonneg.push(RowSpec {
                                    t,
                                    r,
                                    c: u,
                                    sigma: -1.0,
                                });
                            }
                            if l.is_finite() {
                                nonneg.push(RowSpec {
                                    t,
                                    r,
                                    c: -l,
                                    sigma: 1.0,
                                });
                            }
                        }
                    }
                    &ConstraintKind::FrictionCone { mu, min_normal } => {
                        let r0 = b.start;
                        if min_normal > 0.0 {
                            nonneg.push(RowSpec {
                                t,
                                r: r0 + 2,
                                c: -min_normal,
                                sigma: 1.0,
                            });
                        }
                        socs.push([
                            RowSpec {
                                t,
                                r: r0 + 2,
                                c: 0.0,
                                sigma: mu,
                            },
                            RowSpec {
                                t,
                                r: r0,
                                c: 0.0,
                                sigma: 1.0,
                            },
                            RowSpec {
                                t,
                                r: r0 + 1,
                                c: 0.0,
                                sigma: 1.0,
                            },
                        ]);
                    }
                }
            }
        }
        let mut cones = vec![SupportedConeT::ZeroConeT(row + zero.len())];
        if !nonneg.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(nonneg.len()));
        }
        cones.extend(socs.iter().map(|_| SupportedConeT::SecondOrderConeT(3)));
        let first_soc = row + zero.len() + nonneg.len();
        let cone_rows = socs
            .iter()
            .enumerate()
            .map(|(k, s)| (s[0].t, s[1].r, first_soc + 3 * k))
            .collect();
        let all = zero.iter().chain(&nonneg).chain(socs.iter().flatten());
        for s in all {
            // A_row = −σ G_r, b_row = c + σ g_r.
            for j in 0..ndx {
                a_trip.push((row, ox[s.t] + j, Entry::Gx(s.t as u32, s.r as u32, j as u32, -s.sigma)));
            }
            if s.t < t_max {
                for j in 0..nus[s.t] {
                    a_trip.push((
                        row,
                        ox[s.t] + ndx + j,
                        Entry::Gu(s.t as u32, s.r as u32, j as u32, -s.sigma),
                    ));
                }
            }
            rhs.push(Rhs::Row {
                t: s.t as u32,
                r: s.r as u32,
                c: s.c,
                sigma: s.sigma,
            });
            row_knot.push(s.t);
            row += 1;
        }
        let (p_pattern, p_src) = to_csc(n, n, p_trip);
        let (a_pattern, a_src) = to_csc(row, n, a_trip);
        Self {
            ox,
            ndx,
            nus,
            n,
            p_pattern,
            p_src,
            a_pattern,
            a_src,
            q: vec![0.0; n],
            b: vec![0.0; row],
            rhs,
            row_knot,
            solver: None,
            cones,
            settings,
            x: vec![0.0; n],
            z: vec![0.0; row],
            grad_lagrangian: vec![0.0; n],
            iterations: 0,
            cone_rows,
        }
    }

    /// Writes the values at the problem's last `calc_diff` and the gaps `fs`.
    pub(crate) fn fill(&mut self, problem: &ShootingProblem, fs: &[Vec<f64>]) {
        let t_max = problem.horizon();
        let node = |t: u32| {
            let t = t as usize;
            if t < t_max {
                problem.node(t).data()
            } else {
                problem.terminal().data()
            }
        };
        let ndx = self.ndx as u32;
        for (v, &(t, i, j)) in self.p_pattern.nzval.iter_mut().zip(&self.p_src) {
            let d = node(t);
            *v = match (i < ndx, j < ndx) {
                (true, true) => 0.5 * (d.Lxx[(i as usize, j as usize)] + d.Lxx[(j as usize, i as usize)]),
                (true, false) => d.Lxu[(i as usize, (j - ndx) as usize)],
                _ => {
                    let (i, j) = ((i - ndx) as usize, (j - ndx) as usize);
                    0.5 * (d.Luu[(i, j)] + d.Luu[(j, i)])
                }
            };
        }
        for t in 0..=t_max {
            let d = node(t as u32);
            let o = self.ox[t];
            self.q[o..o + self.ndx].copy_from_slice(&d.Lx);
            if t < t_max {
                self.q[o + self.ndx..o + self.ndx + self.nus[t]].copy_from_slice(&d.Lu);
            }
        }
        for (v, e) in self.a_pattern.nzval.iter_mut().zip(&self.a_src) {
            *v = match *e {
                Entry::Const(c) => c,
                Entry::NegFx(t, i, j) => -node(t).Fx[(i as usize, j as usize)],
                Entry::NegFu(t, i, j) => -node(t).Fu[(i as usize, j as usize)],
                Entry::Gx(t, i, j, s) => s * node(t).Gx[(i as usize, j as usize)],
                Entry::Gu(t, i, j, s) => s * node(t).Gu[(i as usize, j as usize)],
            };
        }
        for (v, r) in self.b.iter_mut().zip(&self.rhs) {
            *v = match *r {
                Rhs::Gap(t, i) => fs[t as usize][i as usize],
                Rhs::Row { t, r, c, sigma } => c + sigma * node(t).g[r as usize],
            };
        }
    }

    /// Solves the QP with the values of the last [`HorizonQp::fill`].
    pub(crate) fn solve(&mut self) -> Result<(), QpFailure> {
        // clarabel's equilibration is computed when the solver is created and
        // kept by its data updates; the knots' values change by orders of
        // magnitude between SQP iterations (cold start to solution), and the
        // updated problems then fail numerically. So every QP is set up
        // afresh from the pattern (built once) and the values.
        let s = DefaultSolver::new(
            &self.p_pattern,
            &self.q,
            &self.a_pattern,
            &self.b,
            &self.cones,
            self.settings.clone(),
        )
        .map_err(|e| QpFailure::Status(format!("clarabel refused the problem: {e}")))?;
        let solver = self.solver.insert(s);
        solver.solve();
        let sol = &solver.solution;
        self.iterations = sol.iterations;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                let zmax = sol.z.iter().fold(0.0f64, |m, z| m.max(z.abs()));
                let mut knots: Vec<usize> = sol
                    .z
                    .iter()
                    .zip(&self.row_knot)
                    .filter(|(z, _)| z.abs() > 1e-6 * zmax)
                    .map(|(_, &k)| k)
                    .collect();
                knots.sort_unstable();
                knots.dedup();
                return Err(QpFailure::Infeasible(knots));
            }
            other => return Err(QpFailure::Status(format!("{other:?}"))),
        }
        self.x.copy_from_slice(&sol.x);
        self.z.copy_from_slice(&sol.z);
        // q + Aᵀz, column by column.
        let a = &self.a_pattern;
        for j in 0..self.n {
            let mut s = self.q[j];
            for k in a.colptr[j]..a.colptr[j + 1] {
                s += a.nzval[k] * self.z[a.rowval[k]];
            }
            self.grad_lagrangian[j] = s;
        }
        Ok(())
    }

    /// The multiplier `λ ≥ 0` of the friction cone whose rows start at `r0`
    /// in knot `t`'s `g`, as a scalar constraint `‖f_t‖ − μ f_z ≤ 0`: the
    /// first entry of its conic dual (`z = λ (1, −f_t/‖f_t‖)` on the surface).
    pub(crate) fn cone_multiplier(&self, t: usize, r0: usize) -> f64 {
        match self.cone_rows.binary_search_by_key(&(t, r0), |&(t, r, _)| (t, r)) {
            Ok(k) => self.z[self.cone_rows[k].2],
            Err(_) => 0.0,
        }
    }

    /// `‖q + Aᵀz‖∞ / max(1, ‖q‖∞)`: the stationarity of the last solution's
    /// Lagrangian at `δ = 0`, relative to the cost gradient.
    pub(crate) fn relative_stationarity(&self) -> f64 {
        crate::linalg::norm_inf(&self.grad_lagrangian) / crate::linalg::norm_inf(&self.q).max(1.0)
    }

    /// `qᵀδ` of the last solution (the first-order change of the cost along δ).
    pub(crate) fn cost_slope(&self) -> f64 {
        self.q.iter().zip(&self.x).map(|(a, b)| a * b).sum()
    }
}

/// Sorts triplets into CSC order (column-major, rows ascending) and returns
/// the pattern (values zero) with the source of each stored entry.
fn to_csc<S: Copy>(m: usize, n: usize, mut trip: Vec<(usize, usize, S)>) -> (CscMatrix<f64>, Vec<S>) {
    trip.sort_by_key(|&(i, j, _)| (j, i));
    let mut colptr = vec![0usize; n + 1];
    for &(_, j, _) in &trip {
        colptr[j + 1] += 1;
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    let rowval = trip.iter().map(|&(i, _, _)| i).collect();
    let src = trip.iter().map(|&(_, _, s)| s).collect();
    let nnz = trip.len();
    (CscMatrix::new(m, n, colptr, rowval, vec![0.0; nnz]), src)
}
