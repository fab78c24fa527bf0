//! A cart with a pole: a small nonlinear differential model.

use super::{check_len, ToyModelError};
use crate::action::{DifferentialActionData, DifferentialActionModel};
use crate::linalg::fill_zero;
use crate::state::{State, StateVector};

/// Physical parameters of the cart-pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPoleParams {
    /// Cart mass `M` (kg).
    pub cart_mass: f64,
    /// Pole tip mass `m` (kg), a point mass at distance `l`.
    pub pole_mass: f64,
    /// Pole length `l` (m).
    pub length: f64,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
}

impl Default for CartPoleParams {
    fn default() -> Self {
        Self {
            cart_mass: 1.0,
            pole_mass: 0.1,
            length: 0.5,
            gravity: 9.81,
        }
    }
}

/// `ℓ = ½ Σ wᵢ (xᵢ − x_refᵢ)² + ½ w_u ‖u‖²` (terminal: the state term only).
#[derive(Clone, Debug, PartialEq)]
pub struct StateControlCost {
    /// Reference state.
    pub x_ref: Vec<f64>,
    /// Per-coordinate state weights (non-negative).
    pub x_weights: Vec<f64>,
    /// Control weight (non-negative).
    pub u_weight: f64,
}

/// Cart-pole with the pole angle `θ` measured from upright:
/// `x = (p, θ, ṗ, θ̇)`, `u = (F)` (horizontal force on the cart),
/// `p̈ = (F + m sin θ (l θ̇² − g cos θ)) / (M + m sin² θ)`,
/// `θ̈ = (g sin θ − cos θ · p̈) / l`.
#[derive(Clone, Debug)]
pub struct CartPole {
    state: StateVector,
    params: CartPoleParams,
    cost: StateControlCost,
}

impl CartPole {
    /// Checks the parameters (positive masses, length and gravity) and the cost
    /// (four finite references and non-negative weights).
    pub fn new(params: CartPoleParams, cost: StateControlCost) -> Result<Self, ToyModelError> {
        for (what, v) in [
            ("cart_mass", params.cart_mass),
            ("pole_mass", params.pole_mass),
            ("length", params.length),
            ("gravity", params.gravity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ToyModelError::Value {
                    what,
                    requirement: "positive and finite",
                    value: v,
                });
            }
        }
        check_len("x_ref", &cost.x_ref, 4)?;
        check_len("x_weights", &cost.x_weights, 4)?;
        for &w in cost.x_weights.iter().chain([cost.u_weight].iter()) {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ToyModelError::Value {
                    what: "weight",
                    requirement: "non-negative and finite",
                    value: w,
                });
            }
        }
        Ok(Self {
            state: StateVector::new(4),
            params,
            cost,
        })
    }

    /// The physical parameters.
    pub fn params(&self) -> &CartPoleParams {
        &self.params
    }

    fn accel(&self, x: &[f64], f: f64) -> (f64, f64) {
        let CartPoleParams {
            cart_mass: mc,
            pole_mass: m,
            length: l,
            gravity: g,
        } = self.params;
        let (s, c) = x[1].sin_cos();
        let w = x[3];
        let den = mc + m * s * s;
        let pdd = (f + m * s * (l * w * w - g * c)) / den;
        let tdd = (g * s - c * pdd) / l;
        (pdd, tdd)
    }

    fn state_cost(&self, x: &[f64]) -> f64 {
        let c = &self.cost;
        0.5 * (0..4)
            .map(|i| c.x_weights[i] * (x[i] - c.x_ref[i]).powi(2))
            .sum::<f64>()
    }

    fn state_cost_derivatives(&self, d: &mut DifferentialActionData, x: &[f64]) {
        fill_zero(d.Lxx.as_mut());
        for i in 0..4 {
            let w = self.cost.x_weights[i];
            d.Lx[i] = w * (x[i] - self.cost.x_ref[i]);
            d.Lxx[(i, i)] = w;
        }
    }
}

impl DifferentialActionModel for CartPole {
    type Workspace = ();

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        1
    }
    fn name(&self) -> &str {
        "cartpole"
    }
    fn create_workspace(&self) {}

    fn calc(&self, d: &mut DifferentialActionData, _: &mut (), x: &[f64], u: &[f64]) {
        let (pdd, tdd) = self.accel(x, u[0]);
        d.xout[0] = pdd;
        d.xout[1] = tdd;
        d.cost = self.state_cost(x) + 0.5 * self.cost.u_weight * u[0] * u[0];
    }

    fn calc_diff(&self, d: &mut DifferentialActionData, _: &mut (), x: &[f64], u: &[f64]) {
        let CartPoleParams {
            cart_mass: mc,
            pole_mass: m,
            length: l,
            gravity: g,
        } = self.params;
        let f = u[0];
        let (s, c) = x[1].sin_cos();
        let w = x[3];
        let den = mc + m * s * s;
        let num = f + m * s * (l * w * w - g * c);
        let pdd = num / den;
        // ∂num/∂θ = m (c l ω² − g cos 2θ), ∂den/∂θ = 2 m s c.
        let dnum_dth = m * (c * l * w * w - g * (c * c - s * s));
        let dden_dth = 2.0 * m * s * c;
        let dpdd_dth = (dnum_dth * den - num * dden_dth) / (den * den);
        let dpdd_dw = 2.0 * m * s * l * w / den;
        let dpdd_df = 1.0 / den;
        fill_zero(d.Fx.as_mut());
        d.Fx[(0, 1)] = dpdd_dth;
        d.Fx[(0, 3)] = dpdd_dw;
        d.Fx[(1, 1)] = (g * c + s * pdd - c * dpdd_dth) / l;
        d.Fx[(1, 3)] = -c * dpdd_dw / l;
        d.Fu[(0, 0)] = dpdd_df;
        d.Fu[(1, 0)] = -c * dpdd_df / l;
        self.state_cost_derivatives(d, x);
        d.Lu[0] = self.cost.u_weight * f;
        d.Luu[(0, 0)] = self.cost.u_weight;
        fill_zero(d.Lxu.as_mut());
    }

    fn calc_terminal(&self, d: &mut DifferentialActionData, _: &mut (), x: &[f64]) {
        d.cost = self.state_cost(x);
    }

    fn calc_diff_terminal(&self, d: &mut DifferentialActionData, _: &mut (), x: &[f64]) {
        self.state_cost_derivatives(d, x);
    }
}
