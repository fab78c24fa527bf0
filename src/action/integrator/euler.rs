//! Semi-implicit Euler integration (Crocoddyl's `IntegratedActionModelEuler`).

use super::{check_dt, pass_constraints, IntegratorError};
use crate::action::{ActionData, ActionModel, DifferentialActionData, DifferentialActionModel};
use crate::linalg::{copy, fill_zero};
use crate::state::{Jacobian, JacobianOp, State};

/// Semi-implicit Euler: `v' = v + a·dt`, `q' = q ⊕ v'·dt`, i.e.
/// `dx = [v·dt + a·dt², a·dt]`, `x' = x ⊕ dx`, `cost = dt·ℓ(x, u)`.
///
/// Derivatives: with `A = ∂a/∂x`, `B = ∂a/∂u`,
/// `∂dx/∂x = [dt²·A + dt·[0 I]; dt·A]`, `Fx = J₁ + J₂·∂dx/∂x`, `Fu = J₂·[dt²·B; dt·B]`,
/// where `J₁, J₂` are the Jacobians of `x ⊕ dx` (Crocoddyl, `integrator/euler.hxx`).
#[derive(Clone, Debug)]
pub struct Euler<D> {
    diff: D,
    dt: f64,
    name: String,
}

/// Per-knot workspace of [`Euler`].
pub struct EulerWorkspace<W> {
    /// The differential model's outputs at this knot.
    pub differential: DifferentialActionData,
    /// The differential model's own workspace.
    pub differential_workspace: W,
    /// The tangent increment `dx` of the last `calc`.
    pub dx: Vec<f64>,
}

impl<D: DifferentialActionModel> Euler<D> {
    /// Integrates `diff` with time step `dt` (seconds).
    pub fn new(diff: D, dt: f64) -> Result<Self, IntegratorError> {
        let name = format!("euler({})", diff.name());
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

impl<D: DifferentialActionModel> ActionModel for Euler<D> {
    type Workspace = EulerWorkspace<D::Workspace>;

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
        EulerWorkspace {
            differential: self.diff.create_data(),
            differential_workspace: self.diff.create_workspace(),
            dx: vec![0.0; self.diff.state().ndx()],
        }
    }

    fn calc(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let s = self.diff.state();
        let (nx, nv) = (s.nx(), s.nv());
        let dt = self.dt;
        self.diff.calc(&mut w.differential, &mut w.differential_workspace, x, u);
        let v = &x[nx - nv..];
        let a = &w.differential.xout;
        for i in 0..nv {
            w.dx[i] = v[i] * dt + a[i] * dt * dt;
            w.dx[nv + i] = a[i] * dt;
        }
        s.integrate(x, &w.dx, &mut d.xnext);
        d.cost = dt * w.differential.cost;
        pass_constraints(d, &w.differential, false);
    }

    fn calc_diff(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let s = self.diff.state();
        let (ndx, nv, nu) = (s.ndx(), s.nv(), self.diff.nu());
        let dt = self.dt;
        let dt2 = dt * dt;
        self.diff
            .calc_diff(&mut w.differential, &mut w.differential_workspace, x, u);
        let dd = &w.differential;
        // Fx = [dt² a_x + (0 dt I); dt a_x] + ∂(x ⊕ dx)/∂x, Fu = [dt² a_u; dt a_u]
        // (column by column: contiguous slices).
        for j in 0..ndx {
            let (a, f) = (dd.Fx.col_as_slice(j), d.Fx.col_as_slice_mut(j));
            let (top, bottom) = f.split_at_mut(nv);
            for ((t, b), &a) in top.iter_mut().zip(bottom.iter_mut()).zip(&a[..nv]) {
                *t = a * dt2;
                *b = a * dt;
            }
            if j >= ndx - nv {
                top[j - (ndx - nv)] += dt;
            }
        }
        for j in 0..nu {
            let (a, f) = (dd.Fu.col_as_slice(j), d.Fu.col_as_slice_mut(j));
            let (top, bottom) = f.split_at_mut(nv);
            for ((t, b), &a) in top.iter_mut().zip(bottom.iter_mut()).zip(&a[..nv]) {
                *t = a * dt2;
                *b = a * dt;
            }
        }
        s.jintegrate_transport(x, &w.dx, d.Fx.as_mut(), Jacobian::Second);
        s.jintegrate(x, &w.dx, Some(d.Fx.as_mut()), None, JacobianOp::Add);
        s.jintegrate_transport(x, &w.dx, d.Fu.as_mut(), Jacobian::Second);
        scale_into(&mut d.Lx, &dd.Lx, dt);
        scale_into(&mut d.Lu, &dd.Lu, dt);
        pass_constraints(d, dd, true);
        // The Hessians move out of the differential data (buffer swap, then
        // an in-place scaling): `w.differential`'s are stale afterwards.
        let dd = &mut w.differential;
        for (a, b) in [
            (&mut d.Lxx, &mut dd.Lxx),
            (&mut d.Lxu, &mut dd.Lxu),
            (&mut d.Luu, &mut dd.Luu),
        ] {
            if a.nrows() == b.nrows() && a.ncols() == b.ncols() {
                std::mem::swap(a, b);
                for j in 0..a.ncols() {
                    a.col_as_slice_mut(j).iter_mut().for_each(|x| *x *= dt);
                }
            } else {
                scale_mat_into(a, b, dt);
            }
        }
    }

    fn calc_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        self.diff
            .calc_terminal(&mut w.differential, &mut w.differential_workspace, x);
        w.dx.fill(0.0);
        d.xnext.copy_from_slice(x);
        d.cost = w.differential.cost;
        pass_constraints(d, &w.differential, false);
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        let s = self.diff.state();
        self.diff
            .calc_diff_terminal(&mut w.differential, &mut w.differential_workspace, x);
        w.dx.fill(0.0);
        s.jintegrate(x, &w.dx, Some(d.Fx.as_mut()), None, JacobianOp::Set);
        fill_zero(d.Fu.as_mut());
        let dd = &w.differential;
        d.Lx.copy_from_slice(&dd.Lx);
        copy(d.Lxx.as_mut(), dd.Lxx.as_ref());
        pass_constraints(d, dd, true);
        d.Lu.fill(0.0);
        fill_zero(d.Lxu.as_mut());
        fill_zero(d.Luu.as_mut());
    }
}

pub(super) fn scale_into(dst: &mut [f64], src: &[f64], s: f64) {
    for (a, b) in dst.iter_mut().zip(src) {
        *a = s * b;
    }
}

pub(super) fn scale_mat_into(dst: &mut crate::linalg::Mat<f64>, src: &crate::linalg::Mat<f64>, s: f64) {
    for j in 0..dst.ncols() {
        scale_into(dst.col_as_slice_mut(j), src.col_as_slice(j), s);
    }
}
