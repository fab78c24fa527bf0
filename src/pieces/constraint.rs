//! Hard constraints beside the costs: rows `g(x, u) ∈ ℝ^ng` with their
//! Jacobians `Gx = ∂g/∂x` (ng × ndx) and `Gu = ∂g/∂u` (ng × nu), grouped in
//! named blocks of two kinds:
//!
//! - **bounds** `lb ≤ g ≤ ub` row by row (an infinite side is absent; an
//!   equality where `lb = ub`);
//! - **friction cones** on a 3D contact force `g = (f_x, f_y, f_z)` in a
//!   frame whose z axis is the surface normal: the exact second-order cone
//!   `‖(f_x, f_y)‖ ≤ μ f_z`, and `f_z ≥ f_min` when `f_min > 0`.
//!
//! A [`ConstraintLayout`] says which rows are what; an action model that
//! has constraints returns it from
//! [`crate::action::ActionModel::constraints`] and writes `g`, `Gx`, `Gu`
//! into its [`crate::action::ActionData`]. Multibody models build theirs
//! from residuals with a [`ConstraintSet`]. Only the constrained solver
//! ([`crate::solver::Sqp`]) enforces them; the other solvers ignore them.
#![allow(non_snake_case)]

use std::ops::Range;

use super::residual::{Collector, Residual, ResidualData};
use crate::linalg::MatMut;

/// Errors declaring a constraint.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ConstraintError {
    /// A lower bound above its upper bound, or a NaN bound.
    #[error("constraint '{name}': row {row} has lower bound {lb} above upper bound {ub} (or a NaN bound)")]
    Bounds {
        /// The block.
        name: String,
        /// The row in the block.
        row: usize,
        /// Lower bound.
        lb: f64,
        /// Upper bound.
        ub: f64,
    },
    /// A bound at the wrong infinity (`lb = +∞` or `ub = −∞`): no value satisfies it.
    #[error("constraint '{name}': row {row} cannot be satisfied (lower bound {lb}, upper bound {ub})")]
    Unsatisfiable {
        /// The block.
        name: String,
        /// The row in the block.
        row: usize,
        /// Lower bound.
        lb: f64,
        /// Upper bound.
        ub: f64,
    },
    /// A friction coefficient that is not finite and positive.
    #[error("constraint '{name}': the friction coefficient μ = {mu} must be finite and positive")]
    FrictionCoefficient {
        /// The block.
        name: String,
        /// The coefficient.
        mu: f64,
    },
    /// A minimum normal force that is not finite and non-negative.
    #[error("constraint '{name}': the minimum normal force {min_normal} must be finite and non-negative")]
    MinNormalForce {
        /// The block.
        name: String,
        /// The value.
        min_normal: f64,
    },
    /// The residual's size does not fit the constraint.
    #[error("constraint '{name}': the residual has {nr} entries, the constraint needs {expected}")]
    Dimension {
        /// The block.
        name: String,
        /// Residual dimension.
        nr: usize,
        /// What the constraint needs.
        expected: usize,
    },
    /// Two blocks with one name.
    #[error("constraint '{0}' is defined twice")]
    Duplicate(String),
}

/// What a block of constraint rows requires.
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintKind {
    /// `lb ≤ g ≤ ub` row by row; `±∞` for an absent side, `lb = ub` for an equality.
    Bounds {
        /// Lower bounds.
        lb: Vec<f64>,
        /// Upper bounds.
        ub: Vec<f64>,
    },
    /// `‖(g₀, g₁)‖ ≤ μ g₂` and `g₂ ≥ min_normal` (3 rows: tangential, tangential, normal).
    FrictionCone {
        /// Friction coefficient `μ > 0`.
        mu: f64,
        /// Minimum normal force (0: only the cone).
        min_normal: f64,
    },
}

impl ConstraintKind {
    /// Lower and upper bounds on every row.
    pub fn bounds(lb: Vec<f64>, ub: Vec<f64>) -> Self {
        Self::Bounds { lb, ub }
    }

    /// `g = value` on every row.
    pub fn equality(value: Vec<f64>) -> Self {
        Self::Bounds {
            lb: value.clone(),
            ub: value,
        }
    }

    /// The exact friction cone with coefficient `mu` and minimum normal force `min_normal`.
    pub fn friction_cone(mu: f64, min_normal: f64) -> Self {
        Self::FrictionCone { mu, min_normal }
    }

    /// The number of rows it constrains.
    pub fn rows(&self) -> usize {
        match self {
            Self::Bounds { lb, .. } => lb.len(),
            Self::FrictionCone { .. } => 3,
        }
    }

    /// The violation of each row group of `g` (its rows), as a sum of
    /// positive parts: `Σ max(0, lb − g, g − ub)` for bounds,
    /// `max(0, ‖g_t‖ − μ g_n) + max(0, f_min − g_n)` for a cone.
    pub fn violation(&self, g: &[f64]) -> f64 {
        match self {
            Self::Bounds { lb, ub } => g
                .iter()
                .zip(lb.iter().zip(ub))
                .map(|(&g, (&l, &u))| (l - g).max(g - u).max(0.0))
                .sum(),
            Self::FrictionCone { mu, min_normal } => {
                let cone = (g[0].hypot(g[1]) - mu * g[2]).max(0.0);
                cone + (min_normal - g[2]).max(0.0)
            }
        }
    }

    fn validate(&self, name: &str, nr: Option<usize>) -> Result<(), ConstraintError> {
        if let Some(nr) = nr {
            if nr != self.rows() {
                return Err(ConstraintError::Dimension {
                    name: name.into(),
                    nr,
                    expected: self.rows(),
                });
            }
        }
        match self {
            Self::Bounds { lb, ub } => {
                if lb.len() != ub.len() {
                    return Err(ConstraintError::Dimension {
                        name: name.into(),
                        nr: ub.len(),
                        expected: lb.len(),
                    });
                }
                for (row, (&l, &u)) in lb.iter().zip(ub).enumerate() {
                    let err = |unsat: bool| {
                        let (name, lb, ub) = (name.into(), l, u);
                        if unsat {
                            ConstraintError::Unsatisfiable { name, row, lb, ub }
                        } else {
                            ConstraintError::Bounds { name, row, lb, ub }
                        }
                    };
                    if l.is_nan() || u.is_nan() || l > u {
                        return Err(err(false));
                    }
                    if l == f64::INFINITY || u == f64::NEG_INFINITY {
                        return Err(err(true));
                    }
                }
                Ok(())
            }
            &Self::FrictionCone { mu, min_normal } => {
                if !(mu.is_finite() && mu > 0.0) {
                    return Err(ConstraintError::FrictionCoefficient { name: name.into(), mu });
                }
                if !(min_normal.is_finite() && min_normal >= 0.0) {
                    return Err(ConstraintError::MinNormalForce {
                        name: name.into(),
                        min_normal,
                    });
                }
                Ok(())
            }
        }
    }
}

/// One named block of rows.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintBlock {
    /// Its name (unique in the layout).
    pub name: String,
    /// Its first row in `g`.
    pub start: usize,
    /// What it requires.
    pub kind: ConstraintKind,
}

impl ConstraintBlock {
    /// Its rows in `g`.
    pub fn rows(&self) -> Range<usize> {
        self.start..self.start + self.kind.rows()
    }
}

/// The rows of a knot's constraint vector `g`, block by block.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConstraintLayout {
    blocks: Vec<ConstraintBlock>,
    ng: usize,
}

impl ConstraintLayout {
    /// No constraints.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a validated block; returns its rows.
    pub fn push(&mut self, name: &str, kind: ConstraintKind) -> Result<Range<usize>, ConstraintError> {
        self.push_checked(name, kind, None)
    }

    fn push_checked(
        &mut self,
        name: &str,
        kind: ConstraintKind,
        nr: Option<usize>,
    ) -> Result<Range<usize>, ConstraintError> {
        if self.blocks.iter().any(|b| b.name == name) {
            return Err(ConstraintError::Duplicate(name.into()));
        }
        kind.validate(name, nr)?;
        let block = ConstraintBlock {
            name: name.into(),
            start: self.ng,
            kind,
        };
        let rows = block.rows();
        self.ng = rows.end;
        self.blocks.push(block);
        Ok(rows)
    }

    /// The number of rows.
    pub fn ng(&self) -> usize {
        self.ng
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.ng == 0
    }

    /// The blocks, in row order.
    pub fn blocks(&self) -> &[ConstraintBlock] {
        &self.blocks
    }

    /// The total violation `Σ_blocks violation(g[rows])` (ℓ1 over rows).
    pub fn violation(&self, g: &[f64]) -> f64 {
        self.blocks.iter().map(|b| b.kind.violation(&g[b.rows()])).sum()
    }

    /// The largest violation of a single row or cone.
    pub fn max_violation(&self, g: &[f64]) -> f64 {
        let mut m: f64 = 0.0;
        for b in &self.blocks {
            match &b.kind {
                ConstraintKind::Bounds { lb, ub } => {
                    for ((&g, &l), &u) in g[b.rows()].iter().zip(lb).zip(ub) {
                        m = m.max((l - g).max(g - u));
                    }
                }
                k => m = m.max(k.violation(&g[b.rows()])),
            }
        }
        m
    }
}

/// One residual-based constraint block.
#[derive(Debug)]
pub struct ConstraintTerm {
    /// Its name.
    pub name: String,
    /// `g` of this block.
    pub residual: Box<dyn Residual>,
}

/// Constraints built from residuals (Crocoddyl's `ConstraintModelManager`
/// of `ConstraintModelResidual`s, plus exact cones): each block is a
/// [`Residual`] whose value is constrained by a [`ConstraintKind`]. The
/// residuals read the knot's shared evaluation ([`Collector`]), as costs do.
#[derive(Debug)]
pub struct ConstraintSet {
    terms: Vec<ConstraintTerm>,
    layout: ConstraintLayout,
    nv: usize,
    nu: usize,
}

/// What a [`ConstraintSet`] computes, one per knot.
#[derive(Clone, Debug)]
pub struct ConstraintSetData {
    /// One per block.
    pub residuals: Vec<ResidualData>,
}

impl ConstraintSet {
    /// No constraints, for a state with `nv` velocities and `nu` controls.
    pub fn new(nv: usize, nu: usize) -> Self {
        Self {
            terms: Vec::new(),
            layout: ConstraintLayout::new(),
            nv,
            nu,
        }
    }

    /// Appends the block `kind(residual)` under `name`.
    pub fn add(
        &mut self,
        name: &str,
        residual: impl Residual + 'static,
        kind: ConstraintKind,
    ) -> Result<(), ConstraintError> {
        self.add_boxed(name, Box::new(residual), kind)
    }

    /// [`ConstraintSet::add`] for a boxed residual.
    pub fn add_boxed(
        &mut self,
        name: &str,
        residual: Box<dyn Residual>,
        kind: ConstraintKind,
    ) -> Result<(), ConstraintError> {
        self.layout.push_checked(name, kind, Some(residual.nr()))?;
        self.terms.push(ConstraintTerm {
            name: name.into(),
            residual,
        });
        Ok(())
    }

    /// The row layout.
    pub fn layout(&self) -> &ConstraintLayout {
        &self.layout
    }

    /// The blocks' residuals.
    pub fn terms(&self) -> &[ConstraintTerm] {
        &self.terms
    }

    /// Whether there are no constraints.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// Whether a block reads the contact forces.
    pub fn reads_contact_forces(&self) -> Option<&str> {
        self.terms
            .iter()
            .find(|t| t.residual.reads_contact_forces())
            .map(|t| t.name.as_str())
    }

    /// Buffers for one knot.
    pub fn create_data(&self) -> ConstraintSetData {
        ConstraintSetData {
            residuals: self
                .terms
                .iter()
                .map(|t| ResidualData::new(t.residual.nr(), self.nv, self.nu))
                .collect(),
        }
    }

    /// `g` (length `ng`) at the collector's point.
    pub fn calc(&self, d: &mut ConstraintSetData, c: &Collector<'_>, g: &mut [f64]) {
        for ((t, rd), b) in self.terms.iter().zip(&mut d.residuals).zip(self.layout.blocks()) {
            t.residual.calc(rd, c);
            g[b.rows()].copy_from_slice(&rd.r);
        }
    }

    /// `Gx` (ng × ndx) and, unless the collector is terminal, `Gu` (ng × nu),
    /// after [`ConstraintSet::calc`] at the same point. Columns outside a
    /// residual's [`crate::pieces::residual::Dependence`] are zero.
    pub fn calc_diff(
        &self,
        d: &mut ConstraintSetData,
        c: &Collector<'_>,
        mut Gx: MatMut<'_, f64>,
        mut Gu: MatMut<'_, f64>,
    ) {
        let nv = self.nv;
        for ((t, rd), b) in self.terms.iter().zip(&mut d.residuals).zip(self.layout.blocks()) {
            t.residual.calc_diff(rd, c);
            let dep = t.residual.dependence();
            for (k, row) in b.rows().enumerate() {
                for j in 0..2 * nv {
                    let used = if j < nv { dep.q } else { dep.v };
                    Gx[(row, j)] = if used { rd.Rx[(k, j)] } else { 0.0 };
                }
                for j in 0..Gu.ncols() {
                    Gu[(row, j)] = if dep.u && !c.terminal { rd.Ru[(k, j)] } else { 0.0 };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violations() {
        let b = ConstraintKind::bounds(vec![-1.0, f64::NEG_INFINITY], vec![1.0, 0.5]);
        assert_eq!(b.violation(&[2.0, 1.0]), 1.5);
        assert_eq!(b.violation(&[0.0, -9.0]), 0.0);
        let c = ConstraintKind::friction_cone(0.5, 1.0);
        assert!((c.violation(&[3.0, 4.0, 2.0]) - 4.0).abs() < 1e-15);
        assert!((c.violation(&[0.0, 0.0, 0.5]) - 0.5).abs() < 1e-15);
        assert_eq!(c.violation(&[0.3, 0.4, 2.0]), 0.0);
        let mut l = ConstraintLayout::new();
        l.push("b", b).unwrap();
        l.push("c", c).unwrap();
        assert_eq!(l.ng(), 5);
        assert!((l.violation(&[2.0, 1.0, 3.0, 4.0, 2.0]) - 5.5).abs() < 1e-15);
        assert!((l.max_violation(&[2.0, 1.0, 3.0, 4.0, 2.0]) - 4.0).abs() < 1e-15);
    }

    #[test]
    fn bad_declarations() {
        let mut l = ConstraintLayout::new();
        assert!(matches!(
            l.push("x", ConstraintKind::bounds(vec![1.0], vec![0.0])),
            Err(ConstraintError::Bounds { row: 0, .. })
        ));
        assert!(matches!(
            l.push("x", ConstraintKind::bounds(vec![f64::NAN], vec![0.0])),
            Err(ConstraintError::Bounds { .. })
        ));
        assert!(matches!(
            l.push("x", ConstraintKind::bounds(vec![f64::INFINITY], vec![f64::INFINITY])),
            Err(ConstraintError::Unsatisfiable { .. })
        ));
        assert!(matches!(
            l.push("x", ConstraintKind::friction_cone(-0.7, 0.0)),
            Err(ConstraintError::FrictionCoefficient { .. })
        ));
        assert!(matches!(
            l.push("x", ConstraintKind::friction_cone(0.7, -1.0)),
            Err(ConstraintError::MinNormalForce { .. })
        ));
        l.push("x", ConstraintKind::equality(vec![0.0])).unwrap();
        assert_eq!(
            l.push("x", ConstraintKind::equality(vec![0.0])),
            Err(ConstraintError::Duplicate("x".into()))
        );
    }
}
