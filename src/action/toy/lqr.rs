//! Discrete linear-quadratic regulator.
#![allow(non_snake_case)]

use super::{check_len, check_shape, QuadraticCost, SplitMix, ToyModelError};
use crate::action::{ActionData, ActionModel};
use crate::linalg::{gemv, Mat, Op};
use crate::state::{State, StateVector};

/// `x' = A x + B u + f`, `ℓ = ½ xᵀQx + ½ uᵀRu + xᵀNu + qᵀx + rᵀu`
/// (terminal: `½ xᵀQx + qᵀx`), as Crocoddyl's `ActionModelLQR`.
#[derive(Clone, Debug)]
pub struct Lqr {
    state: StateVector,
    /// `A` (`nx × nx`).
    pub A: Mat<f64>,
    /// `B` (`nx × nu`).
    pub B: Mat<f64>,
    /// `f` (length `nx`).
    pub f: Vec<f64>,
    /// The cost.
    pub cost: QuadraticCost,
}

impl Lqr {
    /// Checks every dimension against `A` (`nx × nx`) and `B` (`nx × nu`).
    pub fn new(A: Mat<f64>, B: Mat<f64>, f: Vec<f64>, cost: QuadraticCost) -> Result<Self, ToyModelError> {
        let nx = A.nrows();
        let nu = B.ncols();
        check_shape("A", &A, nx, nx)?;
        check_shape("B", &B, nx, nu)?;
        check_len("f", &f, nx)?;
        if cost.n() != nx || cost.nu() != nu {
            return Err(ToyModelError::Shape {
                what: "cost",
                got: format!("n={}, nu={}", cost.n(), cost.nu()),
                expected: format!("n={nx}, nu={nu}"),
            });
        }
        Ok(Self {
            state: StateVector::new(nx),
            A,
            B,
            f,
            cost,
        })
    }

    /// A random, stable-ish LQR (`A` near the identity) with positive-definite
    /// cost Hessian, reproducible from `seed`.
    pub fn random(nx: usize, nu: usize, seed: u64) -> Self {
        let mut rng = SplitMix::new(seed);
        let A = Mat::from_fn(nx, nx, |i, j| if i == j { 1.0 } else { 0.0 } + 0.1 * rng.next());
        let B = Mat::from_fn(nx, nu, |_, _| rng.next());
        let f = (0..nx).map(|_| 0.1 * rng.next()).collect();
        let cost = QuadraticCost::random_with(nx, nu, &mut rng);
        Self {
            state: StateVector::new(nx),
            A,
            B,
            f,
            cost,
        }
    }
}

impl ActionModel for Lqr {
    type Workspace = ();

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        self.B.ncols()
    }
    fn name(&self) -> &str {
        "lqr"
    }
    fn create_workspace(&self) {}

    fn calc(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        d.xnext.copy_from_slice(&self.f);
        gemv(&mut d.xnext, Op::Add, self.A.as_ref(), x, 1.0);
        gemv(&mut d.xnext, Op::Add, self.B.as_ref(), u, 1.0);
        d.cost = self.cost.value(x, u);
    }

    fn calc_diff(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        d.Fx.copy_from(&self.A);
        d.Fu.copy_from(&self.B);
        self.cost
            .derivatives(x, u, &mut d.Lx, &mut d.Lu, &mut d.Lxx, &mut d.Lxu, &mut d.Luu);
    }

    fn calc_terminal(&self, d: &mut ActionData, _: &mut (), x: &[f64]) {
        d.xnext.copy_from_slice(x);
        d.cost = self.cost.value_terminal(x);
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, _: &mut (), x: &[f64]) {
        let n = x.len();
        crate::linalg::fill_zero(d.Fx.as_mut());
        for i in 0..n {
            d.Fx[(i, i)] = 1.0;
        }
        self.cost.derivatives_terminal(x, &mut d.Lx, &mut d.Lxx);
    }
}
