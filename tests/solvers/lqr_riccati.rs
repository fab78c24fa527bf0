//! DDP on an LQR against an independent dense discrete Riccati solution (nalgebra).

use std::sync::Arc;

use crocus::action::toy::Lqr;
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, Fddp, Solver, SolverOptions};
use nalgebra::{DMatrix, DVector};

fn to_na(m: &crocus::linalg::Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Textbook backward Riccati recursion for `x' = Ax + Bu + f`,
/// `ℓ = ½xᵀQx + ½uᵀRu + xᵀNu + qᵀx + rᵀu`, terminal `½xᵀQx + qᵀx`, and the
/// forward simulation of the optimal affine policy `u = −Kx − j`.
#[allow(non_snake_case, clippy::type_complexity)]
fn dense_riccati(m: &Lqr, x0: &[f64], horizon: usize) -> (Vec<DMatrix<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let (A, B) = (to_na(&m.A), to_na(&m.B));
    let Q = to_na(&m.cost.Q);
    let Q = (&Q + Q.transpose()) * 0.5;
    let R = to_na(&m.cost.R);
    let R = (&R + R.transpose()) * 0.5;
    let N = to_na(&m.cost.N);
    let (f, q, r) = (
        DVector::from_column_slice(&m.f),
        DVector::from_column_slice(&m.cost.q),
        DVector::from_column_slice(&m.cost.r),
    );
    let mut P = Q.clone();
    let mut p = q.clone();
    let mut Ks = vec![DMatrix::zeros(0, 0); horizon];
    let mut js = vec![DVector::zeros(0); horizon];
    for t in (0..horizon).rev() {
        let pf = &p + &P * &f;
        let Quu = &R + B.transpose() * &P * &B;
        let Qux = N.transpose() + B.transpose() * &P * &A;
        let qx = &q + A.transpose() * &pf;
        let qu = &r + B.transpose() * &pf;
        let Qxx = &Q + A.transpose() * &P * &A;
        let inv = Quu.clone().try_inverse().expect("Quu invertible");
        let K = &inv * &Qux;
        let j = &inv * &qu;
        P = &Qxx - Qux.transpose() * &K;
        P = (&P + P.transpose()) * 0.5;
        p = &qx - Qux.transpose() * &j;
        Ks[t] = K;
        js[t] = j;
    }
    let mut xs = vec![DVector::from_column_slice(x0)];
    let mut us = Vec::new();
    for t in 0..horizon {
        let u = -(&Ks[t] * &xs[t]) - &js[t];
        xs.push(&A * &xs[t] + &B * &u + &f);
        us.push(u);
    }
    (Ks, xs, us)
}

fn exact_options() -> SolverOptions {
    // Without regularisation, so that the Riccati gains are exact.
    SolverOptions {
        reg_init: Some(0.0),
        reg_min: 0.0,
        ..SolverOptions::default()
    }
}

#[test]
fn ddp_solves_an_lqr_in_one_iteration_with_exact_gains() {
    for (nx, nu, seed) in [(4, 2, 1), (8, 3, 2), (12, 12, 3)] {
        let m = Arc::new(Lqr::random(nx, nu, seed));
        let horizon = 30;
        let x0: Vec<f64> = (0..nx).map(|i| (i as f64 * 0.7).sin()).collect();
        let problem = ShootingProblem::new(x0.clone(), vec![m.clone(); horizon], m.clone()).unwrap();
        let mut ddp = Ddp::with_options(problem, exact_options());
        let report = ddp.solve().unwrap();
        assert!(report.converged());
        assert_eq!(report.iter, 1, "one Newton step, then the stopping test");
        assert_eq!(report.history[0].step, 1.0);

        let (ks, xs, us) = dense_riccati(&m, &x0, horizon);
        let mut err: f64 = 0.0;
        for t in 0..horizon {
            let k = &ddp.K()[t];
            for i in 0..nu {
                for j in 0..nx {
                    err = err.max((k[(i, j)] - ks[t][(i, j)]).abs() / ks[t].amax().max(1.0));
                }
                err = err.max((ddp.us()[t][i] - us[t][i]).abs() / us[t].amax().max(1.0));
            }
        }
        for t in 0..=horizon {
            for i in 0..nx {
                err = err.max((ddp.xs()[t][i] - xs[t][i]).abs() / xs[t].amax().max(1.0));
            }
        }
        assert!(err < 1e-10, "nx={nx} nu={nu}: max relative error {err:e}");
    }
}

#[test]
fn fddp_agrees_with_ddp_on_an_lqr() {
    let m = Arc::new(Lqr::random(6, 3, 9));
    let x0 = vec![0.3; 6];
    let p1 = ShootingProblem::new(x0.clone(), vec![m.clone(); 25], m.clone()).unwrap();
    let p2 = ShootingProblem::new(x0, vec![m.clone(); 25], m).unwrap();
    let mut ddp = Ddp::with_options(p1, exact_options());
    let mut fddp = Fddp::with_options(p2, exact_options());
    let a = ddp.solve().unwrap();
    let b = fddp.solve().unwrap();
    assert!(a.converged() && b.converged());
    assert_eq!(b.iter, 1);
    assert!((a.cost - b.cost).abs() <= 1e-12 * a.cost.abs().max(1.0));
}
