//! Discrete linear-quadratic regulator.
#![allow(non_snake_case)]

use super::quadratic::QuadraticScratch;
use super::{check_len, check_shape, QuadraticCost, SplitMix, ToyModelError};
use crate::action::{ActionData, ActionModel, ControlLimits, ControlLimitsError};
use crate::linalg::{gemv, Mat, Op};
use crate::pieces::constraint::ConstraintLayout;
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
    limits: Option<ControlLimits>,
    constraints: Option<LinearConstraints>,
}

/// Linear constraints `g = Cx x + Cu u + c` of an [`Lqr`] (terminal:
/// `g = Cx x + c`), laid out by a [`ConstraintLayout`].
#[derive(Clone, Debug)]
pub struct LinearConstraints {
    /// The rows.
    pub layout: ConstraintLayout,
    /// `Cx` (`ng × nx`).
    pub Cx: Mat<f64>,
    /// `Cu` (`ng × nu`).
    pub Cu: Mat<f64>,
    /// `c` (length `ng`).
    pub c: Vec<f64>,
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
            limits: None,
            constraints: None,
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
            limits: None,
            constraints: None,
        }
    }

    /// The same LQR with control bounds `lb ≤ u ≤ ub`, read by [`crate::solver::BoxFddp`].
    pub fn with_control_limits(mut self, lb: Vec<f64>, ub: Vec<f64>) -> Result<Self, ControlLimitsError> {
        self.limits = Some(ControlLimits::new(self.B.ncols(), lb, ub)?);
        Ok(self)
    }

    /// The same LQR with the linear constraints `lb ≤ Cx x + Cu u + c ≤ ub`
    /// (or cones) of `layout`, read by [`crate::solver::Sqp`].
    pub fn with_constraints(
        mut self,
        layout: ConstraintLayout,
        Cx: Mat<f64>,
        Cu: Mat<f64>,
        c: Vec<f64>,
    ) -> Result<Self, ToyModelError> {
        let (ng, nx, nu) = (layout.ng(), self.A.nrows(), self.B.ncols());
        check_shape("Cx", &Cx, ng, nx)?;
        check_shape("Cu", &Cu, ng, nu)?;
        check_len("c", &c, ng)?;
        self.constraints = Some(LinearConstraints { layout, Cx, Cu, c });
        Ok(self)
    }
}

impl ActionModel for Lqr {
    type Workspace = QuadraticScratch;

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        self.B.ncols()
    }
    fn name(&self) -> &str {
        "lqr"
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        self.limits.as_ref().map(ControlLimits::as_slices)
    }
    fn create_workspace(&self) -> QuadraticScratch {
        self.cost.scratch()
    }
    fn constraints(&self) -> Option<&ConstraintLayout> {
        self.constraints.as_ref().map(|c| &c.layout)
    }

    /// The constant derivatives (`Fx = A`, `Fu = B`, `Lxx = Q`, `Lxu = N`,
    /// `Luu = R`) are written once, here; `calc_diff` only updates `Lx`, `Lu`.
    fn create_data(&self) -> ActionData {
        let (nx, nu) = (self.A.nrows(), self.B.ncols());
        let ng = self.constraints.as_ref().map_or(0, |c| c.layout.ng());
        let mut d = ActionData::new(nx, nx, nu).with_constraints(ng);
        d.Fx.copy_from(&self.A);
        d.Fu.copy_from(&self.B);
        self.cost.derivatives(
            &vec![0.0; nx],
            &vec![0.0; nu],
            &mut d.Lx,
            &mut d.Lu,
            &mut d.Lxx,
            &mut d.Lxu,
            &mut d.Luu,
        );
        d
    }

    fn calc(&self, d: &mut ActionData, w: &mut QuadraticScratch, x: &[f64], u: &[f64]) {
        super::quadratic::affine_into(&mut d.xnext, &self.f, &self.A, x, &self.B, u);
        d.cost = self.cost.value_with(w, x, u);
        if let Some(c) = &self.constraints {
            super::quadratic::affine_into(&mut d.g, &c.c, &c.Cx, x, &c.Cu, u);
        }
    }

    fn calc_diff(&self, d: &mut ActionData, _: &mut QuadraticScratch, x: &[f64], u: &[f64]) {
        self.cost.gradients(x, u, &mut d.Lx, &mut d.Lu);
        if let Some(c) = &self.constraints {
            d.Gx.copy_from(&c.Cx);
            d.Gu.copy_from(&c.Cu);
        }
    }

    fn calc_terminal(&self, d: &mut ActionData, w: &mut QuadraticScratch, x: &[f64]) {
        d.xnext.copy_from_slice(x);
        d.cost = self.cost.value_terminal_with(w, x);
        if let Some(c) = &self.constraints {
            d.g.copy_from_slice(&c.c);
            gemv(&mut d.g, Op::Add, c.Cx.as_ref(), x, 1.0);
        }
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, _: &mut QuadraticScratch, x: &[f64]) {
        self.cost.gradient_terminal(x, &mut d.Lx);
        if let Some(c) = &self.constraints {
            d.Gx.copy_from(&c.Cx);
            d.Gu.fill(0.0);
        }
    }
}
