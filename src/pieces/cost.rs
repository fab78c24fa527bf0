//! Sums of weighted cost terms `ℓ = Σ_i w_i a_i(r_i(x, u))` (Crocoddyl's
//! `CostModelSum` of `CostModelResidual`s), with the Gauss–Newton derivatives
//!
//! `ℓ_x = Σ w Rxᵀ A_r`, `ℓ_u = Σ w Ruᵀ A_r`,
//! `ℓ_xx = Σ w Rxᵀ A_rr Rx`, `ℓ_xu = Σ w Rxᵀ A_rr Ru`, `ℓ_uu = Σ w Ruᵀ A_rr Ru`.
//!
//! Terms are named, kept in insertion order and can be switched off and on.
//! Products only touch the columns a residual depends on (a frame residual
//! has no velocity or control columns).
#![allow(non_snake_case)]

use super::activation::{Activation, ActivationData};
use super::residual::{Collector, Dependence, Residual, ResidualData, Structure};
use crate::linalg::{gemm, zeros, Mat, MatRef, Op};

/// Errors assembling a cost sum.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CostError {
    /// The residual and the activation disagree on `nr`.
    #[error("cost '{name}': the residual has {nr} entries but the activation expects {na}")]
    Dimension {
        /// The term.
        name: String,
        /// Residual dimension.
        nr: usize,
        /// Activation dimension.
        na: usize,
    },
    /// Two terms with one name.
    #[error("cost '{0}' is defined twice")]
    Duplicate(String),
    /// No term of that name.
    #[error("no cost named '{0}'")]
    Unknown(String),
    /// A negative or non-finite weight.
    #[error("cost '{name}': weight {weight} must be finite and non-negative")]
    Weight {
        /// The term.
        name: String,
        /// Its weight.
        weight: f64,
    },
}

/// One weighted term.
#[derive(Debug)]
pub struct CostTerm {
    /// Its name (unique in the sum).
    pub name: String,
    /// Its weight.
    pub weight: f64,
    /// Whether it counts.
    pub active: bool,
    /// The residual.
    pub residual: Box<dyn Residual>,
    /// The activation.
    pub activation: Activation,
}

/// A sum of cost terms over a state with `nv` velocities and `nu` controls.
#[derive(Debug)]
pub struct CostSum {
    terms: Vec<CostTerm>,
    nv: usize,
    nu: usize,
}

/// The data of one term.
#[derive(Clone, Debug)]
pub struct TermData {
    /// The residual's outputs.
    pub residual: ResidualData,
    /// The activation's outputs.
    pub activation: ActivationData,
    /// `w a(r)` at the last `calc` (0 when inactive).
    pub cost: f64,
}

/// What a cost sum computes, preallocated once per knot.
#[derive(Clone, Debug)]
pub struct CostSumData {
    /// One per term, in the sum's order.
    pub terms: Vec<TermData>,
    /// `ℓ`.
    pub cost: f64,
    /// `ℓ_x` (ndx).
    pub Lx: Vec<f64>,
    /// `ℓ_u` (nu).
    pub Lu: Vec<f64>,
    /// `ℓ_xx` (ndx × ndx).
    pub Lxx: Mat<f64>,
    /// `ℓ_xu` (ndx × nu).
    pub Lxu: Mat<f64>,
    /// `ℓ_uu` (nu × nu).
    pub Luu: Mat<f64>,
    wx: Mat<f64>,
    wu: Mat<f64>,
    rx: Mat<f64>,
    ru: Mat<f64>,
}

/// The columns of `Rx` a dependence touches.
fn x_columns(dep: Dependence, nv: usize) -> (usize, usize) {
    match (dep.q, dep.v) {
        (true, true) => (0, 2 * nv),
        (true, false) => (0, nv),
        (false, true) => (nv, nv),
        (false, false) => (0, 0),
    }
}

impl CostSum {
    /// An empty sum for a state with `nv` velocities and `nu` controls.
    pub fn new(nv: usize, nu: usize) -> Self {
        Self {
            terms: Vec::new(),
            nv,
            nu,
        }
    }

    /// Appends the term `weight · activation(residual)` under `name`.
    pub fn add(
        &mut self,
        name: &str,
        residual: impl Residual + 'static,
        activation: Activation,
        weight: f64,
    ) -> Result<(), CostError> {
        self.add_boxed(name, Box::new(residual), activation, weight)
    }

    /// [`CostSum::add`] for a boxed residual.
    pub fn add_boxed(
        &mut self,
        name: &str,
        residual: Box<dyn Residual>,
        activation: Activation,
        weight: f64,
    ) -> Result<(), CostError> {
        if self.terms.iter().any(|t| t.name == name) {
            return Err(CostError::Duplicate(name.into()));
        }
        if residual.nr() != activation.nr() {
            return Err(CostError::Dimension {
                name: name.into(),
                nr: residual.nr(),
                na: activation.nr(),
            });
        }
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(CostError::Weight {
                name: name.into(),
                weight,
            });
        }
        self.terms.push(CostTerm {
            name: name.into(),
            weight,
            active: true,
            residual,
            activation,
        });
        Ok(())
    }

    /// Switches the term `name` on or off.
    pub fn set_active(&mut self, name: &str, active: bool) -> Result<(), CostError> {
        let t = self
            .terms
            .iter_mut()
            .find(|t| t.name == name)
            .ok_or_else(|| CostError::Unknown(name.into()))?;
        t.active = active;
        Ok(())
    }

    /// The terms, in insertion order.
    pub fn terms(&self) -> &[CostTerm] {
        &self.terms
    }

    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// Buffers for one knot.
    pub fn create_data(&self) -> CostSumData {
        let (nv, nu) = (self.nv, self.nu);
        // The gather scratch serves the terms that can take the dense path.
        let nr_max = self
            .terms
            .iter()
            .filter(|t| self.may_be_dense(t))
            .map(|t| t.residual.nr())
            .max()
            .unwrap_or(0);
        CostSumData {
            terms: self
                .terms
                .iter()
                .map(|t| TermData {
                    residual: ResidualData::new(t.residual.nr(), nv, nu),
                    activation: t.activation.create_data(),
                    cost: 0.0,
                })
                .collect(),
            cost: 0.0,
            Lx: vec![0.0; 2 * nv],
            Lu: vec![0.0; nu],
            Lxx: zeros(2 * nv, 2 * nv),
            Lxu: zeros(2 * nv, nu),
            Luu: zeros(nu, nu),
            wx: zeros(nr_max, 2 * nv),
            wu: zeros(nr_max, nu),
            rx: zeros(nr_max, 2 * nv),
            ru: zeros(nr_max, nu),
        }
    }

    /// Whether `calc_diff` may add term `t` through [`Self::add_dense`]
    /// (the only user of the gather scratch `wx`, `wu`, `rx`, `ru`).
    fn may_be_dense(&self, t: &CostTerm) -> bool {
        match t.residual.structure() {
            Structure::BlockDiagonalX(_) => !t.activation.hessian_is_diagonal(),
            // (with a shorter `u` than `nu`, a control term falls back to it)
            Structure::IdentityU | Structure::Dense => true,
        }
    }

    /// Whether term `t` counts at this evaluation: active, and at a terminal
    /// knot only if it depends on the state (a control term is then 0).
    fn counts(t: &CostTerm, c: &Collector<'_>) -> bool {
        let dep = t.residual.dependence();
        t.active && !(c.terminal && !dep.q && !dep.v)
    }

    /// `ℓ` into `d.cost` (and returned).
    pub fn calc(&self, d: &mut CostSumData, c: &Collector<'_>) -> f64 {
        let mut total = 0.0;
        for (t, td) in self.terms.iter().zip(&mut d.terms) {
            td.cost = 0.0;
            if !Self::counts(t, c) {
                continue;
            }
            t.residual.calc(&mut td.residual, c);
            t.activation.calc(&mut td.activation, &td.residual.r);
            td.cost = t.weight * td.activation.a;
            total += td.cost;
        }
        d.cost = total;
        total
    }

    /// The derivatives into `d` (after [`CostSum::calc`] at the same point).
    ///
    /// Structural zeros are skipped: block-diagonal state Jacobians
    /// ([`Structure::BlockDiagonalX`]), identity control Jacobians, and the
    /// rows of a diagonal activation Hessian that vanish (inactive barrier
    /// rows). A term whose activation gradient and Hessian vanish altogether
    /// (a barrier inside its bounds) contributes nothing and does not
    /// evaluate its residual Jacobians (its `Rx`, `Ru` keep older values).
    pub fn calc_diff(&self, d: &mut CostSumData, c: &Collector<'_>) {
        d.Lx.fill(0.0);
        d.Lu.fill(0.0);
        d.Lxx.fill(0.0);
        d.Lxu.fill(0.0);
        d.Luu.fill(0.0);
        let nu = if c.terminal { 0 } else { self.nu.min(c.u.len()) };
        // The term data moves out while the sums accumulate (no allocation).
        let mut terms = std::mem::take(&mut d.terms);
        for (t, td) in self.terms.iter().zip(&mut terms) {
            if !Self::counts(t, c) {
                continue;
            }
            t.activation.calc_diff(&mut td.activation, &td.residual.r);
            let diagonal = t.activation.hessian_is_diagonal();
            if diagonal
                && td
                    .activation
                    .Ar
                    .iter()
                    .chain(&td.activation.Arr_diag)
                    .all(|&a| a == 0.0)
            {
                // A flat activation (e.g. a barrier inside its bounds): the
                // term adds nothing, and its Jacobians are not needed.
                continue;
            }
            t.residual.calc_diff(&mut td.residual, c);
            match t.residual.structure() {
                Structure::BlockDiagonalX(blocks) if diagonal => {
                    add_block_diagonal(d, blocks, td, t.weight);
                }
                Structure::IdentityU if t.residual.nr() == nu => add_identity_u(d, td, t.weight, diagonal),
                Structure::IdentityU if nu == 0 => {}
                _ => self.add_dense(d, t, td, nu, diagonal),
            }
        }
        d.terms = terms;
    }

    /// `w Rxᵀ A_r`, `w Rxᵀ A_rr Rx` and the control blocks for a residual
    /// without known structure (restricted to its dependence columns and, for
    /// a diagonal `A_rr`, to its non-zero rows).
    fn add_dense(&self, d: &mut CostSumData, t: &CostTerm, td: &TermData, nu: usize, diagonal: bool) {
        let dep = t.residual.dependence();
        let nr = t.residual.nr();
        let (w, ar) = (t.weight, &td.activation.Ar);
        let (c0, nc) = x_columns(dep, self.nv);
        let use_u = dep.u && nu > 0;
        let rx = td.residual.Rx.as_ref().subcols(c0, nc);
        let ru = td.residual.Ru.as_ref().subcols(0, nu);
        for k in 0..nc {
            d.Lx[c0 + k] += w * dot_col(rx, k, ar);
        }
        if use_u {
            for k in 0..nu {
                d.Lu[k] += w * dot_col(ru, k, ar);
            }
        }
        if diagonal {
            // Gather the rows with a non-zero Hessian entry: W = A_rr R on them.
            let h = &td.activation.Arr_diag;
            let mut m = 0;
            for i in 0..nr {
                if h[i] == 0.0 {
                    continue;
                }
                for k in 0..nc {
                    d.rx[(m, k)] = rx[(i, k)];
                    d.wx[(m, k)] = h[i] * rx[(i, k)];
                }
                if use_u {
                    for k in 0..nu {
                        d.ru[(m, k)] = ru[(i, k)];
                        d.wu[(m, k)] = h[i] * ru[(i, k)];
                    }
                }
                m += 1;
            }
            if m == 0 {
                return;
            }
            let (rx, wx) = (
                d.rx.as_ref().submatrix(0, 0, m, nc),
                d.wx.as_ref().submatrix(0, 0, m, nc),
            );
            gemm(
                d.Lxx.as_mut().submatrix_mut(c0, c0, nc, nc),
                Op::Add,
                rx.transpose(),
                wx,
                w,
            );
            if use_u {
                let (ru, wu) = (
                    d.ru.as_ref().submatrix(0, 0, m, nu),
                    d.wu.as_ref().submatrix(0, 0, m, nu),
                );
                gemm(
                    d.Lxu.as_mut().submatrix_mut(c0, 0, nc, nu),
                    Op::Add,
                    rx.transpose(),
                    wu,
                    w,
                );
                gemm(d.Luu.as_mut(), Op::Add, ru.transpose(), wu, w);
            }
        } else {
            let h = td.activation.Arr.as_ref();
            let mut wx = d.wx.as_mut().submatrix_mut(0, 0, nr, nc);
            gemm(wx.as_mut(), Op::Set, h, rx, 1.0);
            gemm(
                d.Lxx.as_mut().submatrix_mut(c0, c0, nc, nc),
                Op::Add,
                rx.transpose(),
                wx.as_ref(),
                w,
            );
            if use_u {
                let mut wu = d.wu.as_mut().submatrix_mut(0, 0, nr, nu);
                gemm(wu.as_mut(), Op::Set, h, ru, 1.0);
                gemm(
                    d.Lxu.as_mut().submatrix_mut(c0, 0, nc, nu),
                    Op::Add,
                    rx.transpose(),
                    wu.as_ref(),
                    w,
                );
                gemm(d.Luu.as_mut(), Op::Add, ru.transpose(), wu.as_ref(), w);
            }
        }
    }
}

/// A block-diagonal `Rx` with a diagonal `A_rr`: per block `B`,
/// `ℓ_x += w Bᵀ A_r`, `ℓ_xx += w Bᵀ diag(h) B`; blocks whose activation
/// gradient and Hessian vanish are skipped.
fn add_block_diagonal(d: &mut CostSumData, blocks: &[(usize, usize)], td: &TermData, w: f64) {
    let (rx, ar, h) = (&td.residual.Rx, &td.activation.Ar, &td.activation.Arr_diag);
    for &(o, n) in blocks {
        if n == 1 {
            let r = rx[(o, o)];
            d.Lx[o] += w * r * ar[o];
            d.Lxx[(o, o)] += w * h[o] * r * r;
            continue;
        }
        if (o..o + n).all(|i| h[i] == 0.0 && ar[i] == 0.0) {
            continue;
        }
        for a in 0..n {
            let mut g = 0.0;
            for i in 0..n {
                g += rx[(o + i, o + a)] * ar[o + i];
            }
            d.Lx[o + a] += w * g;
            for b in 0..n {
                let mut s = 0.0;
                for i in 0..n {
                    s += rx[(o + i, o + a)] * h[o + i] * rx[(o + i, o + b)];
                }
                d.Lxx[(o + a, o + b)] += w * s;
            }
        }
    }
}

/// `Ru = I`: `ℓ_u += w A_r`, `ℓ_uu += w A_rr`.
fn add_identity_u(d: &mut CostSumData, td: &TermData, w: f64, diagonal: bool) {
    let a = &td.activation;
    for k in 0..a.Ar.len() {
        d.Lu[k] += w * a.Ar[k];
    }
    if diagonal {
        for k in 0..a.Ar.len() {
            d.Luu[(k, k)] += w * a.Arr_diag[k];
        }
    } else {
        for j in 0..a.Ar.len() {
            for i in 0..a.Ar.len() {
                d.Luu[(i, j)] += w * a.Arr[(i, j)];
            }
        }
    }
}

/// `Σ_i m[i, k] v[i]`.
#[inline]
fn dot_col(m: MatRef<'_, f64>, k: usize, v: &[f64]) -> f64 {
    (0..m.nrows()).map(|i| m[(i, k)] * v[i]).sum()
}
