//! Classical fourth-order Runge–Kutta integration on the state manifold.

use super::euler::{scale_into, scale_mat_into};
use super::{check_dt, pass_constraints, IntegratorError};
use crate::action::{ActionData, ActionModel, DifferentialActionData, DifferentialActionModel};
use crate::linalg::{copy, fill_zero, gemm, gemv_t, zeros, Mat, Op};
use crate::state::{Jacobian, JacobianOp, State};

const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
const B: [f64; 4] = [1.0, 2.0, 2.0, 1.0];

/// RK4: `k_0 = [v(x), a(x, u)]`, `y_i = x ⊕ c_i·dt·k_{i−1}` (c = 0, ½, ½, 1),
/// `k_i = [v(y_i), a(y_i, u)]`, `x' = x ⊕ dt/6·Σ b_i k_i` (b = 1, 2, 2, 1),
/// `cost = dt/6·Σ b_i ℓ(y_i, u)`.
///
/// `Fx`, `Fu`, `Lx`, `Lu` are exact (chain rule through every stage with the
/// Jacobians of `⊕`). The cost Hessians are Gauss–Newton: each stage's `ℓxx`,
/// `ℓxu`, `ℓuu` is mapped through the stage Jacobians `∂y_i/∂(x, u)`, and the
/// curvature of `y_i(x, u)` itself is neglected (as in Crocoddyl's RK model),
/// so they are exact only when the dynamics are linear.
#[derive(Clone, Debug)]
pub struct Rk4<D> {
    diff: D,
    dt: f64,
    name: String,
}

/// Per-knot workspace of [`Rk4`].
pub struct Rk4Workspace<W> {
    /// The differential model's outputs at each stage.
    pub differential: [DifferentialActionData; 4],
    /// The differential model's workspaces, one per stage.
    pub differential_workspace: [W; 4],
    y: [Vec<f64>; 4],
    inc: [Vec<f64>; 4],
    k: [Vec<f64>; 4],
    dx: Vec<f64>,
    dy_dx: [Mat<f64>; 4],
    dy_du: [Mat<f64>; 4],
    dk_dx: [Mat<f64>; 4],
    dk_du: [Mat<f64>; 4],
    ddx_dx: Mat<f64>,
    ddx_du: Mat<f64>,
    lxx_dy_dx: Mat<f64>,
    lxx_dy_du: Mat<f64>,
}

impl<D: DifferentialActionModel> Rk4<D> {
    /// Integrates `diff` with time step `dt` (seconds).
    pub fn new(diff: D, dt: f64) -> Result<Self, IntegratorError> {
        let name = format!("rk4({})", diff.name());
        Ok(Self {
            diff,
            dt: check_dt(dt)?,
            name,
        })
    }
    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The differential model.
    pub fn differential(&self) -> &D {
        &self.diff
    }
}

/// `k = [v(y), a]` where `v(y)` is the velocity part of `y`.
fn stage_rate(k: &mut [f64], y: &[f64], a: &[f64], nv: usize) {
    let nx = y.len();
    let ndx = k.len();
    k[..ndx - nv].copy_from_slice(&y[nx - nv..]);
    k[ndx - nv..].copy_from_slice(a);
}

impl<D: DifferentialActionModel> ActionModel for Rk4<D> {
    type Workspace = Rk4Workspace<D::Workspace>;

    fn state(&self) -> &dyn State {
        self.diff.state()
    }
    fn nu(&self) -> usize {
        self.diff.nu()
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        self.diff.control_limits()
    }
    fn constraints(&self) -> Option<&crate::pieces::constraint::ConstraintLayout> {
        self.diff.constraints()
    }
    fn create_workspace(&self) -> Self::Workspace {
        let s = self.diff.state();
        let (nx, ndx, nu) = (s.nx(), s.ndx(), self.diff.nu());
        Rk4Workspace {
            differential: std::array::from_fn(|_| self.diff.create_data()),
            differential_workspace: std::array::from_fn(|_| self.diff.create_workspace()),
            y: std::array::from_fn(|_| vec![0.0; nx]),
            inc: std::array::from_fn(|_| vec![0.0; ndx]),
            k: std::array::from_fn(|_| vec![0.0; ndx]),
            dx: vec![0.0; ndx],
            dy_dx: std::array::from_fn(|_| zeros(ndx, ndx)),
            dy_du: std::array::from_fn(|_| zeros(ndx, nu)),
            dk_dx: std::array::from_fn(|_| zeros(ndx, ndx)),
            dk_du: std::array::from_fn(|_| zeros(ndx, nu)),
            ddx_dx: zeros(ndx, ndx),
            ddx_du: zeros(ndx, nu),
            lxx_dy_dx: zeros(ndx, ndx),
            lxx_dy_du: zeros(ndx, nu),
        }
    }

    fn calc(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let s = self.diff.state();
        let nv = s.nv();
        let dt = self.dt;
        w.y[0].copy_from_slice(x);
        for i in 0..4 {
            if i > 0 {
                scale_into(&mut w.inc[i], &w.k[i - 1], C[i] * dt);
                s.integrate(x, &w.inc[i], &mut w.y[i]);
            }
            self.diff
                .calc(&mut w.differential[i], &mut w.differential_workspace[i], &w.y[i], u);
            stage_rate(&mut w.k[i], &w.y[i], &w.differential[i].xout, nv);
        }
        let h = dt / 6.0;
        for j in 0..w.dx.len() {
            w.dx[j] = h * (w.k[0][j] + 2.0 * w.k[1][j] + 2.0 * w.k[2][j] + w.k[3][j]);
        }
        s.integrate(x, &w.dx, &mut d.xnext);
        pass_constraints(d, &w.differential[0], false);
        d.cost = h
            * (B[0] * w.differential[0].cost
                + B[1] * w.differential[1].cost
                + B[2] * w.differential[2].cost
                + B[3] * w.differential[3].cost);
    }

    fn calc_diff(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let s = self.diff.state();
        let (ndx, nv) = (s.ndx(), s.nv());
        let dt = self.dt;
        let h = dt / 6.0;
        fill_zero(w.ddx_dx.as_mut());
        fill_zero(w.ddx_du.as_mut());
        d.Lx.fill(0.0);
        d.Lu.fill(0.0);
        fill_zero(d.Lxx.as_mut());
        fill_zero(d.Lxu.as_mut());
        fill_zero(d.Luu.as_mut());
        for i in 0..4 {
            self.diff
                .calc_diff(&mut w.differential[i], &mut w.differential_workspace[i], &w.y[i], u);
            // Stage Jacobians ∂y_i/∂x, ∂y_i/∂u.
            if i == 0 {
                s.jintegrate(x, &w.inc[0], Some(w.dy_dx[0].as_mut()), None, JacobianOp::Set);
                fill_zero(w.dy_du[0].as_mut());
            } else {
                let c = C[i] * dt;
                scale_mat_into(&mut w.dy_dx[i], &w.dk_dx[i - 1], c);
                scale_mat_into(&mut w.dy_du[i], &w.dk_du[i - 1], c);
                s.jintegrate_transport(x, &w.inc[i], w.dy_dx[i].as_mut(), Jacobian::Second);
                s.jintegrate(x, &w.inc[i], Some(w.dy_dx[i].as_mut()), None, JacobianOp::Add);
                s.jintegrate_transport(x, &w.inc[i], w.dy_du[i].as_mut(), Jacobian::Second);
            }
            // Stage rates ∂k_i/∂x = [∂v/∂y; ∂a/∂y]·∂y_i/∂x (and likewise for u, plus ∂a/∂u).
            let dd = &w.differential[i];
            let nq_t = ndx - nv;
            {
                let dkx = &mut w.dk_dx[i];
                for j in 0..ndx {
                    for r in 0..nv {
                        dkx[(r, j)] = w.dy_dx[i][(nq_t + r, j)];
                    }
                }
                gemm(
                    dkx.as_mut().subrows_mut(nq_t, nv),
                    Op::Set,
                    dd.Fx.as_ref(),
                    w.dy_dx[i].as_ref(),
                    1.0,
                );
                let dku = &mut w.dk_du[i];
                for j in 0..dku.ncols() {
                    for r in 0..nv {
                        dku[(r, j)] = w.dy_du[i][(nq_t + r, j)];
                    }
                }
                let mut lower = dku.as_mut().subrows_mut(nq_t, nv);
                copy(lower.as_mut(), dd.Fu.as_ref());
                gemm(lower, Op::Add, dd.Fx.as_ref(), w.dy_du[i].as_ref(), 1.0);
            }
            let wi = h * B[i];
            for j in 0..ndx {
                for r in 0..ndx {
                    w.ddx_dx[(r, j)] += wi * w.dk_dx[i][(r, j)];
                }
            }
            for j in 0..w.ddx_du.ncols() {
                for r in 0..ndx {
                    w.ddx_du[(r, j)] += wi * w.dk_du[i][(r, j)];
                }
            }
            // Cost: gradients exact, Hessians Gauss–Newton.
            gemv_t(&mut d.Lx, Op::Add, w.dy_dx[i].as_ref(), &dd.Lx, wi);
            gemv_t(&mut d.Lu, Op::Add, w.dy_du[i].as_ref(), &dd.Lx, wi);
            for (a, b) in d.Lu.iter_mut().zip(&dd.Lu) {
                *a += wi * b;
            }
            gemm(w.lxx_dy_dx.as_mut(), Op::Set, dd.Lxx.as_ref(), w.dy_dx[i].as_ref(), 1.0);
            gemm(
                d.Lxx.as_mut(),
                Op::Add,
                w.dy_dx[i].transpose(),
                w.lxx_dy_dx.as_ref(),
                wi,
            );
            copy(w.lxx_dy_du.as_mut(), dd.Lxu.as_ref());
            gemm(w.lxx_dy_du.as_mut(), Op::Add, dd.Lxx.as_ref(), w.dy_du[i].as_ref(), 1.0);
            gemm(
                d.Lxu.as_mut(),
                Op::Add,
                w.dy_dx[i].transpose(),
                w.lxx_dy_du.as_ref(),
                wi,
            );
            gemm(
                d.Luu.as_mut(),
                Op::Add,
                w.dy_du[i].transpose(),
                w.lxx_dy_du.as_ref(),
                wi,
            );
            gemm(d.Luu.as_mut(), Op::Add, dd.Lxu.transpose(), w.dy_du[i].as_ref(), wi);
            for c in 0..d.Luu.ncols() {
                for r in 0..d.Luu.nrows() {
                    d.Luu[(r, c)] += wi * dd.Luu[(r, c)];
                }
            }
        }
        pass_constraints(d, &w.differential[0], true);
        // Fx = J₁ + J₂·∂dx/∂x, Fu = J₂·∂dx/∂u.
        copy(d.Fx.as_mut(), w.ddx_dx.as_ref());
        s.jintegrate_transport(x, &w.dx, d.Fx.as_mut(), Jacobian::Second);
        s.jintegrate(x, &w.dx, Some(d.Fx.as_mut()), None, JacobianOp::Add);
        copy(d.Fu.as_mut(), w.ddx_du.as_ref());
        s.jintegrate_transport(x, &w.dx, d.Fu.as_mut(), Jacobian::Second);
    }

    fn calc_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        self.diff
            .calc_terminal(&mut w.differential[0], &mut w.differential_workspace[0], x);
        w.dx.fill(0.0);
        d.xnext.copy_from_slice(x);
        d.cost = w.differential[0].cost;
        pass_constraints(d, &w.differential[0], false);
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        let s = self.diff.state();
        self.diff
            .calc_diff_terminal(&mut w.differential[0], &mut w.differential_workspace[0], x);
        w.dx.fill(0.0);
        s.jintegrate(x, &w.dx, Some(d.Fx.as_mut()), None, JacobianOp::Set);
        fill_zero(d.Fu.as_mut());
        let dd = &w.differential[0];
        d.Lx.copy_from_slice(&dd.Lx);
        copy(d.Lxx.as_mut(), dd.Lxx.as_ref());
        pass_constraints(d, dd, true);
        d.Lu.fill(0.0);
        fill_zero(d.Lxu.as_mut());
        fill_zero(d.Luu.as_mut());
    }
}
