//! Writing your own action model: a point mass pushed by a force, with a
//! quadratic cost, checked against finite differences and solved with FDDP.
//!
//! `cargo run --release --example custom_model`

use std::sync::Arc;

use crocus::action::numdiff::NumDiff;
use crocus::action::{ActionData, ActionModel};
use crocus::linalg::fill_zero;
use crocus::problem::ShootingProblem;
use crocus::solver::{Fddp, Solver};
use crocus::state::{State, StateVector};

/// x = (position, velocity), u = (force); `x' = (p + v·dt, v + u/m·dt)`,
/// `ℓ = ½ w_p (p − p*)² + ½ w_u u²`, terminal `½ w_T ((p − p*)² + v²)`.
#[derive(Clone)]
struct PointMass {
    state: StateVector,
    mass: f64,
    dt: f64,
    target: f64,
    w_p: f64,
    w_u: f64,
    w_t: f64,
}

impl ActionModel for PointMass {
    // Nothing to keep between calc and calc_diff: no workspace.
    type Workspace = ();

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        1
    }
    fn name(&self) -> &str {
        "point mass"
    }
    fn create_workspace(&self) {}

    fn calc(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        d.xnext[0] = x[0] + x[1] * self.dt;
        d.xnext[1] = x[1] + u[0] / self.mass * self.dt;
        d.cost = 0.5 * self.w_p * (x[0] - self.target).powi(2) + 0.5 * self.w_u * u[0] * u[0];
    }

    fn calc_diff(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        // Fx = [1 dt; 0 1], Fu = [0; dt/m].
        d.Fx[(0, 0)] = 1.0;
        d.Fx[(0, 1)] = self.dt;
        d.Fx[(1, 0)] = 0.0;
        d.Fx[(1, 1)] = 1.0;
        d.Fu[(0, 0)] = 0.0;
        d.Fu[(1, 0)] = self.dt / self.mass;
        d.Lx[0] = self.w_p * (x[0] - self.target);
        d.Lx[1] = 0.0;
        d.Lu[0] = self.w_u * u[0];
        fill_zero(d.Lxx.as_mut());
        d.Lxx[(0, 0)] = self.w_p;
        fill_zero(d.Lxu.as_mut());
        d.Luu[(0, 0)] = self.w_u;
    }

    fn calc_terminal(&self, d: &mut ActionData, _: &mut (), x: &[f64]) {
        d.xnext.copy_from_slice(x);
        d.cost = 0.5 * self.w_t * ((x[0] - self.target).powi(2) + x[1] * x[1]);
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, _: &mut (), x: &[f64]) {
        fill_zero(d.Fx.as_mut());
        d.Fx[(0, 0)] = 1.0;
        d.Fx[(1, 1)] = 1.0;
        d.Lx[0] = self.w_t * (x[0] - self.target);
        d.Lx[1] = self.w_t * x[1];
        fill_zero(d.Lxx.as_mut());
        d.Lxx[(0, 0)] = self.w_t;
        d.Lxx[(1, 1)] = self.w_t;
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = PointMass {
        state: StateVector::new(2),
        mass: 2.0,
        dt: 0.05,
        target: 1.0,
        w_p: 1.0,
        w_u: 0.01,
        w_t: 100.0,
    };

    // 1. Check the hand-written derivatives against finite differences.
    let numeric = NumDiff::new(model.clone());
    let (x, u) = ([0.3, -0.2], [0.7]);
    let (mut da, mut dn) = (model.create_data(), numeric.create_data());
    let mut wn = numeric.create_workspace();
    model.calc(&mut da, &mut (), &x, &u);
    model.calc_diff(&mut da, &mut (), &x, &u);
    numeric.calc(&mut dn, &mut wn, &x, &u);
    numeric.calc_diff(&mut dn, &mut wn, &x, &u);
    let err = (0..2)
        .flat_map(|i| (0..2).map(move |j| (i, j)))
        .map(|(i, j)| (da.Fx[(i, j)] - dn.Fx[(i, j)]).abs())
        .fold(0.0, f64::max);
    println!("max |Fx − Fx_numdiff| = {err:.2e}");
    assert!(err < 1e-6);

    // 2. Solve: move from rest at 0 to rest at the target in 2 s.
    let model = Arc::new(model);
    let problem = ShootingProblem::new(vec![0.0, 0.0], vec![model.clone(); 40], model)?;
    let mut fddp = Fddp::new(problem);
    let report = fddp.solve()?;
    let xt = fddp.xs().last().unwrap();
    println!(
        "{} iterations, cost {:.6}, final position {:.4}, velocity {:.4}",
        report.history.len(),
        report.cost,
        xt[0],
        xt[1]
    );
    assert!(report.converged() && (xt[0] - 1.0).abs() < 0.05);
    Ok(())
}
