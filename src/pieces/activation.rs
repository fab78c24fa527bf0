//! Activations `a(r)`: the scalar cost of a residual `r ∈ ℝ^nr`, with its
//! gradient `A_r` and Hessian `A_rr` (Crocoddyl's activation models).
//!
//! | activation | `a(r)` | `A_rr` |
//! |---|---|---|
//! | [`Activation::Quad`] | `½ rᵀr` | `1` |
//! | [`Activation::WeightedQuad`] | `½ Σ wᵢ rᵢ²` | `diag(w)` |
//! | [`Activation::QuadraticBarrier`] | `½‖min(r − lb, 0)‖² + ½‖max(r − ub, 0)‖²` | 1 outside `(lb, ub)`, bounds included |
//! | [`Activation::WeightedQuadraticBarrier`] | the barrier with weights `wᵢ` | `wᵢ` outside `(lb, ub)` |
//! | [`Activation::Smooth1Norm`] | `Σ √(ε + rᵢ²)` | `ε / (ε + rᵢ²)^{3/2}` |
//! | [`Activation::Smooth2Norm`] | `√(ε + rᵀr)` | `(1 − A_r A_rᵀ) / a` (full) |
//!
//! The barrier's Hessian is the Gauss–Newton one of its two squared ramps, as
//! in Crocoddyl (where the ramp is exactly zero the diagonal is still 1 on the
//! bound itself). Non-finite bounds are replaced by `∓f64::MAX` when the barrier
//! is built (Crocoddyl's `ActivationBounds`), so `±∞` means "no bound".

#![allow(non_snake_case)]

use crate::linalg::{zeros, Mat};

/// Errors in the parameters of an activation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ActivationError {
    /// Vectors of different lengths.
    #[error("activation: {what} has {got} entries, expected {expected}")]
    Dimension {
        /// Which parameter.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The residual dimension.
        expected: usize,
    },
    /// A lower bound above its upper bound, a negative weight or smoothing, or a NaN.
    #[error("activation: {0}")]
    Invalid(String),
}

/// An activation model (see the module documentation for the formulas).
#[derive(Clone, Debug, PartialEq)]
pub enum Activation {
    /// `½ rᵀr`.
    Quad {
        /// Residual dimension.
        nr: usize,
    },
    /// `½ Σ wᵢ rᵢ²`.
    WeightedQuad {
        /// Weights (`nr` of them, non-negative).
        weights: Vec<f64>,
    },
    /// `½‖min(r − lb, 0)‖² + ½‖max(r − ub, 0)‖²`.
    QuadraticBarrier {
        /// Lower bounds.
        lb: Vec<f64>,
        /// Upper bounds.
        ub: Vec<f64>,
    },
    /// The quadratic barrier with per-coordinate weights.
    WeightedQuadraticBarrier {
        /// Lower bounds.
        lb: Vec<f64>,
        /// Upper bounds.
        ub: Vec<f64>,
        /// Weights.
        weights: Vec<f64>,
    },
    /// `Σ √(ε + rᵢ²)`.
    Smooth1Norm {
        /// Residual dimension.
        nr: usize,
        /// Smoothing `ε > 0`.
        eps: f64,
    },
    /// `√(ε + rᵀr)`.
    Smooth2Norm {
        /// Residual dimension.
        nr: usize,
        /// Smoothing `ε > 0`.
        eps: f64,
    },
}

/// What an activation computes, preallocated once per cost term.
#[derive(Clone, Debug)]
pub struct ActivationData {
    /// `a(r)`.
    pub a: f64,
    /// `∂a/∂r` (nr).
    pub Ar: Vec<f64>,
    /// The diagonal of `∂²a/∂r²` (nr), for the activations whose Hessian is diagonal.
    pub Arr_diag: Vec<f64>,
    /// The full `∂²a/∂r²` (nr × nr) for the others ([`Activation::hessian_is_diagonal`]); 0 × 0 otherwise.
    pub Arr: Mat<f64>,
}

fn finite_or_max(v: &[f64], sign: f64) -> Vec<f64> {
    v.iter()
        .map(|&b| if b.is_finite() { b } else { sign * f64::MAX })
        .collect()
}

fn check_bounds(lb: &[f64], ub: &[f64]) -> Result<(), ActivationError> {
    if lb.len() != ub.len() {
        return Err(ActivationError::Dimension {
            what: "ub",
            got: ub.len(),
            expected: lb.len(),
        });
    }
    for (i, (l, u)) in lb.iter().zip(ub).enumerate() {
        if l > u {
            return Err(ActivationError::Invalid(format!(
                "bound {i}: lower {l} above upper {u}"
            )));
        }
    }
    Ok(())
}

fn check_weights(w: &[f64], nr: usize) -> Result<(), ActivationError> {
    if w.len() != nr {
        return Err(ActivationError::Dimension {
            what: "weights",
            got: w.len(),
            expected: nr,
        });
    }
    if let Some((i, x)) = w.iter().enumerate().find(|(_, x)| !x.is_finite() || **x < 0.0) {
        return Err(ActivationError::Invalid(format!(
            "weight {i} is {x}: weights must be finite and non-negative"
        )));
    }
    Ok(())
}

impl Activation {
    /// `½ Σ wᵢ rᵢ²` (weights checked: finite, non-negative).
    pub fn weighted_quad(weights: Vec<f64>) -> Result<Self, ActivationError> {
        check_weights(&weights, weights.len())?;
        Ok(Activation::WeightedQuad { weights })
    }

    /// The quadratic barrier of `[lb, ub]`; non-finite bounds (`±∞`, NaN)
    /// mean "no bound" and are stored as `∓f64::MAX`, as Crocoddyl does.
    pub fn quadratic_barrier(lb: &[f64], ub: &[f64]) -> Result<Self, ActivationError> {
        let (lb, ub) = (finite_or_max(lb, -1.0), finite_or_max(ub, 1.0));
        check_bounds(&lb, &ub)?;
        Ok(Activation::QuadraticBarrier { lb, ub })
    }

    /// The weighted quadratic barrier of `[lb, ub]`.
    pub fn weighted_quadratic_barrier(lb: &[f64], ub: &[f64], weights: Vec<f64>) -> Result<Self, ActivationError> {
        let (lb, ub) = (finite_or_max(lb, -1.0), finite_or_max(ub, 1.0));
        check_bounds(&lb, &ub)?;
        check_weights(&weights, lb.len())?;
        Ok(Activation::WeightedQuadraticBarrier { lb, ub, weights })
    }

    /// `Σ √(ε + rᵢ²)` (`ε > 0`).
    pub fn smooth_1norm(nr: usize, eps: f64) -> Result<Self, ActivationError> {
        if !(eps > 0.0 && eps.is_finite()) {
            return Err(ActivationError::Invalid(format!("smoothing {eps} must be positive")));
        }
        Ok(Activation::Smooth1Norm { nr, eps })
    }

    /// `√(ε + rᵀr)` (`ε > 0`).
    pub fn smooth_2norm(nr: usize, eps: f64) -> Result<Self, ActivationError> {
        if !(eps > 0.0 && eps.is_finite()) {
            return Err(ActivationError::Invalid(format!("smoothing {eps} must be positive")));
        }
        Ok(Activation::Smooth2Norm { nr, eps })
    }

    /// Residual dimension.
    pub fn nr(&self) -> usize {
        match self {
            Activation::Quad { nr } | Activation::Smooth1Norm { nr, .. } | Activation::Smooth2Norm { nr, .. } => *nr,
            Activation::WeightedQuad { weights } => weights.len(),
            Activation::QuadraticBarrier { lb, .. } | Activation::WeightedQuadraticBarrier { lb, .. } => lb.len(),
        }
    }

    /// Whether `A_rr` is diagonal (then only `Arr_diag` is written).
    pub fn hessian_is_diagonal(&self) -> bool {
        !matches!(self, Activation::Smooth2Norm { .. })
    }

    /// Buffers for this activation.
    pub fn create_data(&self) -> ActivationData {
        let nr = self.nr();
        let full = if self.hessian_is_diagonal() { 0 } else { nr };
        ActivationData {
            a: 0.0,
            Ar: vec![0.0; nr],
            Arr_diag: vec![0.0; nr],
            Arr: zeros(full, full),
        }
    }

    /// `a(r)` into `d.a`.
    pub fn calc(&self, d: &mut ActivationData, r: &[f64]) {
        d.a = match self {
            Activation::Quad { .. } => 0.5 * r.iter().map(|x| x * x).sum::<f64>(),
            Activation::WeightedQuad { weights } => 0.5 * r.iter().zip(weights).map(|(x, w)| w * x * x).sum::<f64>(),
            Activation::QuadraticBarrier { lb, ub } => {
                0.5 * (0..r.len()).map(|i| ramp(r[i], lb[i], ub[i]).powi(2)).sum::<f64>()
            }
            Activation::WeightedQuadraticBarrier { lb, ub, weights } => {
                0.5 * (0..r.len())
                    .map(|i| weights[i] * ramp(r[i], lb[i], ub[i]).powi(2))
                    .sum::<f64>()
            }
            Activation::Smooth1Norm { eps, .. } => r.iter().map(|x| (eps + x * x).sqrt()).sum(),
            Activation::Smooth2Norm { eps, .. } => (eps + r.iter().map(|x| x * x).sum::<f64>()).sqrt(),
        };
    }

    /// `A_r`, `A_rr` at `r` (after [`Activation::calc`] at the same `r`).
    pub fn calc_diff(&self, d: &mut ActivationData, r: &[f64]) {
        match self {
            Activation::Quad { .. } => {
                d.Ar.copy_from_slice(r);
                d.Arr_diag.fill(1.0);
            }
            Activation::WeightedQuad { weights } => {
                for i in 0..r.len() {
                    d.Ar[i] = weights[i] * r[i];
                }
                d.Arr_diag.copy_from_slice(weights);
            }
            Activation::QuadraticBarrier { lb, ub } => {
                for i in 0..r.len() {
                    d.Ar[i] = ramp(r[i], lb[i], ub[i]);
                    d.Arr_diag[i] = if r[i] <= lb[i] || r[i] >= ub[i] { 1.0 } else { 0.0 };
                }
            }
            Activation::WeightedQuadraticBarrier { lb, ub, weights } => {
                for i in 0..r.len() {
                    d.Ar[i] = weights[i] * ramp(r[i], lb[i], ub[i]);
                    d.Arr_diag[i] = if r[i] <= lb[i] || r[i] >= ub[i] {
                        weights[i]
                    } else {
                        0.0
                    };
                }
            }
            Activation::Smooth1Norm { eps, .. } => {
                for i in 0..r.len() {
                    let s = (eps + r[i] * r[i]).sqrt();
                    d.Ar[i] = r[i] / s;
                    d.Arr_diag[i] = eps / (s * s * s);
                }
            }
            Activation::Smooth2Norm { .. } => {
                let a = d.a;
                for i in 0..r.len() {
                    d.Ar[i] = r[i] / a;
                }
                for c in 0..r.len() {
                    for i in 0..r.len() {
                        let delta = if i == c { 1.0 } else { 0.0 };
                        d.Arr[(i, c)] = (delta - d.Ar[i] * d.Ar[c]) / a;
                    }
                    d.Arr_diag[c] = d.Arr[(c, c)];
                }
            }
        }
    }
}

/// `min(r − lb, 0) + max(r − ub, 0)`: how far `r` is outside `[lb, ub]`.
#[inline]
fn ramp(r: f64, lb: f64, ub: f64) -> f64 {
    (r - lb).min(0.0) + (r - ub).max(0.0)
}
