//! A small dense box-constrained QP, `min ½ xᵀHx + qᵀx + ½ρ‖x‖²` s.t.
//! `lb ≤ x ≤ ub`, by projected Newton (Bertsekas 1982), as Crocoddyl's
//! `BoxQP`: the semantics, defaults and stopping rule are Crocoddyl 3.2.1's.
//!
//! Each iteration splits the coordinates, at the gradient
//! `g = q + (H + ρI)x`, into *clamped* ones (at a bound with the gradient
//! pushing outwards: `x_i = lb_i, g_i > 0` or `x_i = ub_i, g_i < 0`) and
//! *free* ones, and takes the Newton step on the free set with the clamped
//! coordinates fixed: `Δx_f = −H_ff⁻¹ g_f` (`H_ff` with `ρI`), `Δx_c = 0`.
//! A projected backtracking line search follows: `x⁺ = clamp(x + αΔx)` for
//! `α = 1, ½, …, 2⁻⁹`, the first `x⁺` with `f(x) − f(x⁺) > th_acceptstep ·
//! g̃ᵀ(x − x⁺)` is taken, where (as in Crocoddyl) `g̃` is `g` with its free
//! part negated — so the threshold is negative and about any step of the
//! Newton direction passes; if none does, `x` stays. The iteration stops when
//! the free part of the gradient at the start of the iteration satisfies
//! `‖g_f‖∞ ≤ th_grad` (an empty free set included), after its step, or after
//! `max_iter` iterations.
//!
//! The result: `x`, the free and clamped index sets of the last iteration and
//! `(H_ff + ρI)⁻¹` on that free set (what the box-constrained DDP uses for
//! its feedback gains). Everything is preallocated for a maximum dimension;
//! a solve allocates nothing.

use crate::linalg::{add_diagonal, fill_zero, zeros, Cholesky, Mat, MatRef, NotPositiveDefinite};

/// Settings of [`BoxQp`]. The defaults are those of Crocoddyl's `BoxQP`
/// constructor (100 iterations, acceptance 0.1, gradient threshold 1e-9,
/// regularisation 1e-9, step lengths 2⁻ⁿ for n = 0…9);
/// [`BoxQpOptions::box_fddp`] gives those `SolverBoxFDDP` uses.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxQpOptions {
    /// Maximum number of Newton iterations.
    pub max_iter: usize,
    /// Armijo-like acceptance ratio of the projected line search.
    pub th_acceptstep: f64,
    /// Stop when `‖q + Hx‖∞` is at most this.
    pub th_grad: f64,
    /// Added to the diagonal of `H_ff` before its factorisation.
    pub reg: f64,
    /// Step lengths of the line search, strictly decreasing from 1.
    pub alphas: Vec<f64>,
}

impl Default for BoxQpOptions {
    fn default() -> Self {
        Self {
            max_iter: 100,
            th_acceptstep: 0.1,
            th_grad: 1e-9,
            reg: 1e-9,
            alphas: (0..10).map(|n| 0.5f64.powi(n)).collect(),
        }
    }
}

impl BoxQpOptions {
    /// The settings of Crocoddyl's `SolverBoxFDDP` for its QP:
    /// `BoxQP(nu, 100, 0.1, 1e-5, 0)`.
    pub fn box_fddp() -> Self {
        Self {
            th_grad: 1e-5,
            reg: 0.0,
            ..Self::default()
        }
    }

    /// Checks the settings; the message names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_iter == 0 {
            return Err("box QP: max_iter must be at least 1".into());
        }
        if !(self.th_acceptstep > 0.0 && self.th_acceptstep < 0.5) {
            return Err(format!(
                "box QP: th_acceptstep must lie in (0, 0.5), got {}",
                self.th_acceptstep
            ));
        }
        if !(self.th_grad.is_finite() && self.th_grad >= 0.0) {
            return Err(format!(
                "box QP: th_grad must be non-negative and finite, got {}",
                self.th_grad
            ));
        }
        if !(self.reg.is_finite() && self.reg >= 0.0) {
            return Err(format!("box QP: reg must be non-negative and finite, got {}", self.reg));
        }
        if self.alphas.first() != Some(&1.0) || self.alphas.windows(2).any(|w| !(w[1] < w[0] && w[1] > 0.0)) {
            return Err("box QP: alphas must start with 1 and decrease strictly, staying positive".into());
        }
        Ok(())
    }
}

/// How a [`BoxQp::solve`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxQpStatus {
    /// `‖g‖∞ ≤ th_grad`, or every coordinate is clamped.
    Converged,
    /// `max_iter` iterations ran.
    MaxIterations,
}

/// The free Hessian `H_ff` (plus `reg`) is not positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("box QP: the free-set Hessian is not positive definite (iteration {iter})")]
pub struct BoxQpNotPositiveDefinite {
    /// The QP iteration at which the factorisation failed.
    pub iter: usize,
}

/// A preallocated projected-Newton box-QP solver for dimensions up to a capacity.
#[derive(Clone, Debug)]
pub struct BoxQp {
    options: BoxQpOptions,
    cap: usize,
    n: usize,
    x: Vec<f64>,
    xnew: Vec<f64>,
    g: Vec<f64>,
    dx: Vec<f64>,
    /// Free-set right-hand side / solution (first `nf` entries).
    rhs: Vec<f64>,
    free: Vec<usize>,
    clamped: Vec<usize>,
    /// Free part of the gradient (first `nf` entries).
    gf: Vec<f64>,
    /// Size of the free set the factor and `hff_inv` belong to.
    nf: usize,
    /// Cholesky factorisations of `H_ff`, one per free-set size `0..=capacity`
    /// (the shared [`Cholesky`]; `chol[nf]` holds the current one).
    chol: Vec<Cholesky>,
    hff_inv: Mat<f64>,
    iterations: usize,
    status: BoxQpStatus,
}

impl BoxQp {
    /// A solver for problems of dimension up to `capacity`, with Crocoddyl's default settings.
    pub fn new(capacity: usize) -> Self {
        Self::with_options(capacity, BoxQpOptions::default())
    }

    /// A solver with the given settings.
    pub fn with_options(capacity: usize, options: BoxQpOptions) -> Self {
        Self {
            options,
            cap: capacity,
            n: 0,
            x: vec![0.0; capacity],
            xnew: vec![0.0; capacity],
            g: vec![0.0; capacity],
            dx: vec![0.0; capacity],
            rhs: vec![0.0; capacity],
            free: Vec::with_capacity(capacity),
            clamped: Vec::with_capacity(capacity),
            gf: vec![0.0; capacity],
            nf: 0,
            chol: (0..=capacity).map(Cholesky::new).collect(),
            hff_inv: zeros(capacity, capacity),
            iterations: 0,
            status: BoxQpStatus::Converged,
        }
    }

    /// The settings.
    pub fn options(&self) -> &BoxQpOptions {
        &self.options
    }

    /// The settings, mutably.
    pub fn options_mut(&mut self) -> &mut BoxQpOptions {
        &mut self.options
    }

    /// The largest dimension this solver takes.
    pub fn capacity(&self) -> usize {
        self.cap
    }

    /// Solves `min ½ xᵀHx + qᵀx` s.t. `lb ≤ x ≤ ub` from `xinit` (projected
    /// onto the box first). `H` is `n × n` (symmetric; its lower triangle is
    /// factorised, the whole matrix multiplies), the vectors have length
    /// `n ≤ capacity`; bounds may be infinite. The solution is read back
    /// with [`BoxQp::x`], [`BoxQp::free`], [`BoxQp::clamped`], [`BoxQp::hff_inv`].
    ///
    /// # Panics
    /// If the dimensions do not agree or exceed the capacity.
    pub fn solve(
        &mut self,
        h: MatRef<'_, f64>,
        q: &[f64],
        lb: &[f64],
        ub: &[f64],
        xinit: &[f64],
    ) -> Result<BoxQpStatus, BoxQpNotPositiveDefinite> {
        let n = q.len();
        assert!(n <= self.cap, "box QP: dimension {n} above the capacity {}", self.cap);
        assert!(
            h.nrows() == n && h.ncols() == n && lb.len() == n && ub.len() == n && xinit.len() == n,
            "box QP: H is {}×{}, q {n}, lb {}, ub {}, xinit {}",
            h.nrows(),
            h.ncols(),
            lb.len(),
            ub.len(),
            xinit.len()
        );
        self.n = n;
        for i in 0..n {
            self.x[i] = xinit[i].min(ub[i]).max(lb[i]);
        }
        let (max_iter, th_grad, reg) = (self.options.max_iter, self.options.th_grad, self.options.reg);
        for k in 0..max_iter {
            self.iterations = k + 1;
            // Gradient and active set.
            mul_add(&mut self.g[..n], h, &self.x[..n], q);
            if reg != 0.0 {
                for (g, x) in self.g[..n].iter_mut().zip(&self.x[..n]) {
                    *g += reg * x;
                }
            }
            self.free.clear();
            self.clamped.clear();
            for j in 0..n {
                let (gj, xj) = (self.g[j], self.x[j]);
                if (xj == lb[j] && gj > 0.0) || (xj == ub[j] && gj < 0.0) {
                    self.clamped.push(j);
                } else {
                    self.free.push(j);
                }
            }

            // Newton step on the free set: Δx_f = −H_ff⁻¹ g_f, with
            // g_f = q_f + H_ff x_f + H_fc x_c (H_ff regularised).
            self.factor_free(h).map_err(|_| BoxQpNotPositiveDefinite { iter: k })?;
            let nf = self.free.len();
            let mut gf_max: f64 = 0.0;
            for (a, &fi) in self.free.iter().enumerate() {
                let mut r = q[fi];
                for &fj in &self.free {
                    r += h[(fi, fj)] * self.x[fj];
                }
                r += reg * self.x[fi];
                for &cj in &self.clamped {
                    r += h[(fi, cj)] * self.x[cj];
                }
                self.gf[a] = r;
                self.rhs[a] = -r;
                gf_max = if r.is_nan() || gf_max.is_nan() {
                    f64::NAN
                } else {
                    gf_max.max(r.abs())
                };
            }
            self.chol[nf].solve_vec_in_place(&mut self.rhs[..nf]);
            self.dx[..n].fill(0.0);
            for (a, &fi) in self.free.iter().enumerate() {
                self.dx[fi] = self.rhs[a];
                // Crocoddyl's acceptance test reads −g_f on the free set.
                self.g[fi] = -self.gf[a];
            }

            // Projected backtracking line search.
            let fold = objective(h, q, reg, &self.x[..n], &mut self.rhs[..n]);
            for &alpha in &self.options.alphas {
                for i in 0..n {
                    self.xnew[i] = (self.x[i] + alpha * self.dx[i]).min(ub[i]).max(lb[i]);
                }
                let fnew = objective(h, q, reg, &self.xnew[..n], &mut self.rhs[..n]);
                let mut gdx = 0.0;
                for i in 0..n {
                    gdx += self.g[i] * (self.x[i] - self.xnew[i]);
                }
                if fold - fnew > self.options.th_acceptstep * gdx {
                    self.x[..n].copy_from_slice(&self.xnew[..n]);
                    break;
                }
            }
            if gf_max <= th_grad {
                self.status = BoxQpStatus::Converged;
                return Ok(self.status);
            }
        }
        self.status = BoxQpStatus::MaxIterations;
        Ok(self.status)
    }

    /// Cholesky factor and inverse of `H_ff + reg·I` on the current free set.
    fn factor_free(&mut self, h: MatRef<'_, f64>) -> Result<(), NotPositiveDefinite> {
        let nf = self.free.len();
        let chol = &mut self.chol[nf];
        let mut l = chol.storage_mut();
        for (b, &fj) in self.free.iter().enumerate() {
            for (a, &fi) in self.free.iter().enumerate().skip(b) {
                l[(a, b)] = h[(fi, fj)];
            }
            l[(b, b)] += self.options.reg;
        }
        self.nf = 0;
        chol.factor_in_place()?;
        self.nf = nf;
        // H_ff⁻¹ = (L Lᵀ)⁻¹ I.
        let mut inv = self.hff_inv.as_mut().submatrix_mut(0, 0, nf, nf);
        fill_zero(inv.rb_mut());
        add_diagonal(inv.rb_mut(), 1.0);
        chol.solve_in_place(inv);
        Ok(())
    }

    /// The free set of the last solve and the Cholesky factorisation of
    /// `H_ff + reg·I` on it, for solves with it such as the
    /// feedback gains of Box-FDDP ([`crate::solver::gains`]).
    pub(crate) fn free_and_factor(&mut self) -> (&[usize], &mut Cholesky) {
        (&self.free, &mut self.chol[self.nf])
    }

    /// The solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// The free coordinates of the last iteration, in increasing order.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// The clamped coordinates of the last iteration, in increasing order.
    pub fn clamped(&self) -> &[usize] {
        &self.clamped
    }

    /// `(H_ff + reg·I)⁻¹` on [`BoxQp::free`] (`nf × nf`, in that order).
    pub fn hff_inv(&self) -> MatRef<'_, f64> {
        self.hff_inv.as_ref().submatrix(0, 0, self.nf, self.nf)
    }

    /// Iterations of the last solve (the one that met the stopping test included).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// How the last solve ended.
    pub fn status(&self) -> BoxQpStatus {
        self.status
    }
}

/// `g = q + H x`.
fn mul_add(g: &mut [f64], h: MatRef<'_, f64>, x: &[f64], q: &[f64]) {
    g.copy_from_slice(q);
    for (j, &xj) in x.iter().enumerate() {
        for (i, gi) in g.iter_mut().enumerate() {
            *gi += h[(i, j)] * xj;
        }
    }
}

/// `½ xᵀHx + qᵀx + ½ρ‖x‖²` (`tmp` receives `Hx`).
fn objective(h: MatRef<'_, f64>, q: &[f64], reg: f64, x: &[f64], tmp: &mut [f64]) -> f64 {
    tmp.fill(0.0);
    for (j, &xj) in x.iter().enumerate() {
        for (i, t) in tmp.iter_mut().enumerate() {
            *t += h[(i, j)] * xj;
        }
    }
    let mut xhx = 0.0;
    let mut qx = 0.0;
    for i in 0..x.len() {
        xhx += x[i] * tmp[i];
        qx += q[i] * x[i];
    }
    let f = 0.5 * xhx + qx;
    if reg != 0.0 {
        f + 0.5 * reg * x.iter().map(|v| v * v).sum::<f64>()
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action::toy::SplitMix as Rng;

    fn random_spd(n: usize, rng: &mut Rng) -> Mat<f64> {
        let a = Mat::from_fn(n, n, |_, _| rng.next());
        let mut h = zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += a[(k, i)] * a[(k, j)];
                }
                h[(i, j)] = s + if i == j { 0.1 } else { 0.0 };
            }
        }
        h
    }

    /// KKT conditions of the box QP at `x`: feasibility, and the gradient
    /// vanishes on the interior, points outwards at active bounds.
    fn kkt_residual(h: &Mat<f64>, q: &[f64], lb: &[f64], ub: &[f64], x: &[f64]) -> f64 {
        let n = q.len();
        let mut worst: f64 = 0.0;
        for i in 0..n {
            assert!(x[i] >= lb[i] && x[i] <= ub[i], "x outside the box");
            let mut g = q[i];
            for j in 0..n {
                g += h[(i, j)] * x[j];
            }
            let r = if x[i] == lb[i] {
                (-g).max(0.0)
            } else if x[i] == ub[i] {
                g.max(0.0)
            } else {
                g.abs()
            };
            worst = worst.max(r);
        }
        worst
    }

    /// Brute force: for every partition into free / at-lb / at-ub, solve the
    /// free system and keep the feasible point of least objective.
    fn brute_force(h: &Mat<f64>, q: &[f64], lb: &[f64], ub: &[f64]) -> (Vec<f64>, f64) {
        let n = q.len();
        let mut best = (vec![], f64::INFINITY);
        let mut code = vec![0usize; n];
        loop {
            let mut x = vec![0.0; n];
            let free: Vec<usize> = (0..n).filter(|&i| code[i] == 0).collect();
            for i in 0..n {
                x[i] = match code[i] {
                    1 => lb[i],
                    2 => ub[i],
                    _ => 0.0,
                };
            }
            let nf = free.len();
            let mut a = zeros(n.max(1), n.max(1));
            let mut b = vec![0.0; nf];
            for (p, &fi) in free.iter().enumerate() {
                b[p] = -q[fi];
                for j in 0..n {
                    if code[j] != 0 {
                        b[p] -= h[(fi, j)] * x[j];
                    }
                }
                for (r, &fj) in free.iter().enumerate() {
                    a[(p, r)] = h[(fi, fj)];
                }
            }
            let mut chol = Cholesky::new(nf);
            chol.factor(a.as_ref().submatrix(0, 0, nf, nf)).unwrap();
            chol.solve_vec_in_place(&mut b);
            for (p, &fi) in free.iter().enumerate() {
                x[fi] = b[p];
            }
            if (0..n).all(|i| x[i] >= lb[i] - 1e-12 && x[i] <= ub[i] + 1e-12) {
                let mut tmp = vec![0.0; n];
                let f = objective(h.as_ref(), q, 0.0, &x, &mut tmp);
                if f < best.1 {
                    best = (x, f);
                }
            }
            // Next partition.
            let mut i = 0;
            while i < n && code[i] == 2 {
                code[i] = 0;
                i += 1;
            }
            if i == n {
                return best;
            }
            code[i] += 1;
        }
    }

    #[test]
    fn matches_brute_force_and_kkt_on_random_problems() {
        let mut rng = Rng::new(7);
        let mut qp = BoxQp::with_options(5, BoxQpOptions::box_fddp());
        let mut active = 0;
        for trial in 0..300 {
            let n = 1 + trial % 5;
            let h = random_spd(n, &mut rng);
            let q: Vec<f64> = (0..n).map(|_| 3.0 * rng.next()).collect();
            let lb: Vec<f64> = (0..n).map(|_| -0.2 - rng.next().abs()).collect();
            let ub: Vec<f64> = (0..n)
                .map(|_| {
                    if rng.next() > 0.8 {
                        f64::INFINITY
                    } else {
                        0.2 + rng.next().abs()
                    }
                })
                .collect();
            let x0: Vec<f64> = (0..n).map(|_| 2.0 * rng.next()).collect();
            qp.solve(h.as_ref(), &q, &lb, &ub, &x0).unwrap();
            let x = qp.x().to_vec();
            let (xb, fb) = brute_force(&h, &q, &lb, &ub);
            let mut tmp = vec![0.0; n];
            let f = objective(h.as_ref(), &q, 0.0, &x, &mut tmp);
            assert!(
                (f - fb).abs() <= 1e-9 * (1.0 + fb.abs()),
                "trial {trial}: f {f} vs brute force {fb}"
            );
            for i in 0..n {
                assert!((x[i] - xb[i]).abs() < 1e-6, "trial {trial}: x {x:?} vs {xb:?}");
            }
            assert!(kkt_residual(&h, &q, &lb, &ub, &x) < 1e-7, "trial {trial}: KKT");
            // The sets partition the coordinates, and H_ff⁻¹ inverts H on the free set.
            let (free, clamped) = (qp.free(), qp.clamped());
            assert_eq!(free.len() + clamped.len(), n);
            active += clamped.len();
            let inv = qp.hff_inv();
            assert_eq!(inv.nrows(), free.len());
            for (a, &fa) in free.iter().enumerate() {
                for (b, &fb) in free.iter().enumerate() {
                    let mut s = 0.0;
                    for (c, &fc) in free.iter().enumerate() {
                        s += h[(fa, fc)] * inv[(c, b)];
                    }
                    let e = if a == b { 1.0 } else { 0.0 };
                    assert!((s - e).abs() < 1e-8, "trial {trial}: H_ff·H_ff⁻¹ ≠ I ({fb})");
                }
            }
        }
        assert!(active > 100, "the random problems should activate bounds ({active})");
    }

    #[test]
    fn unconstrained_is_one_newton_step() {
        let mut rng = Rng::new(3);
        let h = random_spd(4, &mut rng);
        let q: Vec<f64> = (0..4).map(|_| rng.next()).collect();
        let inf = vec![f64::INFINITY; 4];
        let ninf = vec![f64::NEG_INFINITY; 4];
        let mut qp = BoxQp::with_options(
            4,
            BoxQpOptions {
                reg: 0.0,
                ..BoxQpOptions::default()
            },
        );
        assert_eq!(
            qp.solve(h.as_ref(), &q, &ninf, &inf, &[0.0; 4]).unwrap(),
            BoxQpStatus::Converged
        );
        assert_eq!(qp.iterations(), 2);
        assert!(qp.clamped().is_empty());
        assert!(kkt_residual(&h, &q, &ninf, &inf, qp.x()) < 1e-12);
    }

    #[test]
    fn crocoddyl_cases() {
        // Same outcomes as crocoddyl 3.2.1's Python `BoxQP(…).solve`.
        // One step, then a converged gradient: x = 1 exactly (no "tiny step" early exit).
        let mut qp = BoxQp::new(1);
        let h = Mat::from_fn(1, 1, |_, _| 1e12);
        qp.solve(h.as_ref(), &[-1e12], &[-10.0], &[10.0], &[1.0 + 1e-11])
            .unwrap();
        assert_eq!(qp.x(), &[1.0]);
        // Everything clamped at the start: converged at once, empty H_ff⁻¹.
        let h = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.5 });
        let st = qp_solve(&h, &[5.0, 5.0], &[-1.0, -1.0], &[1.0, 1.0], &[-3.0, -3.0]);
        assert_eq!(st.0, vec![-1.0, -1.0]);
        assert_eq!(st.1, 1);
        // Non-positive-definite free Hessian.
        let h = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 2.0 });
        let mut qp = BoxQp::new(2);
        assert!(qp
            .solve(h.as_ref(), &[1.0, 1.0], &[-1.0; 2], &[1.0; 2], &[0.0; 2])
            .is_err());
    }

    fn qp_solve(h: &Mat<f64>, q: &[f64], lb: &[f64], ub: &[f64], x0: &[f64]) -> (Vec<f64>, usize) {
        let mut qp = BoxQp::new(q.len());
        qp.solve(h.as_ref(), q, lb, ub, x0).unwrap();
        assert_eq!(qp.hff_inv().nrows(), qp.free().len());
        (qp.x().to_vec(), qp.iterations())
    }

    #[test]
    fn options_are_validated() {
        assert!(BoxQpOptions::default().validate().is_ok());
        assert!(BoxQpOptions::box_fddp().validate().is_ok());
        let o = BoxQpOptions {
            th_acceptstep: 0.7,
            ..BoxQpOptions::default()
        };
        assert!(o.validate().is_err());
    }
}
