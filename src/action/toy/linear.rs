//! Linear continuous-time dynamics with a quadratic cost.
#![allow(non_snake_case)]

use super::quadratic::QuadraticScratch;
use super::{check_len, check_shape, QuadraticCost, SplitMix, ToyModelError};
use crate::action::{DifferentialActionData, DifferentialActionModel};
use crate::linalg::Mat;
use crate::state::{State, StateVector};

/// `a = A x + B u + f` (`A: nv × nx`, `x = (q, v)` with `nq = nv`) and a
/// [`QuadraticCost`]: the linear-quadratic differential model, on which every
/// integrator's derivatives (Hessians included) are exact.
#[derive(Clone, Debug)]
pub struct LinearDifferential {
    state: StateVector,
    /// `A` (`nv × nx`).
    pub A: Mat<f64>,
    /// `B` (`nv × nu`).
    pub B: Mat<f64>,
    /// `f` (length `nv`).
    pub f: Vec<f64>,
    /// The cost rate.
    pub cost: QuadraticCost,
}

impl LinearDifferential {
    /// Checks the shapes: `A` is `nv × 2nv`, `B` is `nv × nu`, the cost acts on `2nv` and `nu`.
    pub fn new(A: Mat<f64>, B: Mat<f64>, f: Vec<f64>, cost: QuadraticCost) -> Result<Self, ToyModelError> {
        let nv = A.nrows();
        let nu = B.ncols();
        check_shape("A", &A, nv, 2 * nv)?;
        check_shape("B", &B, nv, nu)?;
        check_len("f", &f, nv)?;
        if cost.n() != 2 * nv || cost.nu() != nu {
            return Err(ToyModelError::Shape {
                what: "cost",
                got: format!("n={}, nu={}", cost.n(), cost.nu()),
                expected: format!("n={}, nu={nu}", 2 * nv),
            });
        }
        Ok(Self {
            state: StateVector::new(2 * nv),
            A,
            B,
            f,
            cost,
        })
    }

    /// A random model, reproducible from `seed`.
    pub fn random(nv: usize, nu: usize, seed: u64) -> Self {
        let mut rng = SplitMix::new(seed);
        let A = Mat::from_fn(nv, 2 * nv, |_, _| rng.next());
        let B = Mat::from_fn(nv, nu, |_, _| rng.next());
        let f = (0..nv).map(|_| rng.next()).collect();
        let cost = QuadraticCost::random_with(2 * nv, nu, &mut rng);
        Self {
            state: StateVector::new(2 * nv),
            A,
            B,
            f,
            cost,
        }
    }
}

impl DifferentialActionModel for LinearDifferential {
    type Workspace = QuadraticScratch;

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        self.B.ncols()
    }
    fn name(&self) -> &str {
        "linear"
    }
    fn create_workspace(&self) -> QuadraticScratch {
        self.cost.scratch()
    }

    fn calc(&self, d: &mut DifferentialActionData, w: &mut QuadraticScratch, x: &[f64], u: &[f64]) {
        super::quadratic::affine_into(&mut d.xout, &self.f, &self.A, x, &self.B, u);
        d.cost = self.cost.value_with(w, x, u);
    }

    fn calc_diff(&self, d: &mut DifferentialActionData, _: &mut QuadraticScratch, x: &[f64], u: &[f64]) {
        d.Fx.copy_from(&self.A);
        d.Fu.copy_from(&self.B);
        self.cost
            .derivatives(x, u, &mut d.Lx, &mut d.Lu, &mut d.Lxx, &mut d.Lxu, &mut d.Luu);
    }

    fn calc_terminal(&self, d: &mut DifferentialActionData, w: &mut QuadraticScratch, x: &[f64]) {
        d.cost = self.cost.value_terminal_with(w, x);
    }

    fn calc_diff_terminal(&self, d: &mut DifferentialActionData, _: &mut QuadraticScratch, x: &[f64]) {
        self.cost.derivatives_terminal(x, &mut d.Lx, &mut d.Lxx);
    }
}
