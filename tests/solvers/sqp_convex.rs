//! The constrained SQP on convex problems: a linear-quadratic problem with
//! box, equality and second-order-cone constraints is one QP, so the SQP
//! must solve it in one iteration, to the solution of the same problem
//! posed directly to clarabel (written here independently, in the original
//! coordinates `(x_0..x_T, u_0..u_{T-1})`).

use std::sync::Arc;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use crocus::action::toy::{Lqr, QuadraticCost};
use crocus::linalg::Mat;
use crocus::pieces::constraint::{ConstraintKind, ConstraintLayout};
use crocus::problem::ShootingProblem;
use crocus::solver::{Solver, SolverError, Sqp};

const NX: usize = 4;
const NU: usize = 2;
const T: usize = 12;
const MU: f64 = 0.5;
const C0: f64 = 0.2;
const UMAX: f64 = 0.6;
const DT: f64 = 0.1;

/// A planar double integrator `x = (p_x, p_y, v_x, v_y)`, `u = a`.
/// Running rows: `|u_i| ≤ UMAX` (2 rows) and the cone
/// `‖(v_x, v_y)‖ ≤ μ (p_x + C0)` (3 rows: v_x, v_y, p_x + C0).
/// Terminal rows: `p_y = 0.2`, and the same cone.
fn running_constraints() -> (ConstraintLayout, Mat<f64>, Mat<f64>, Vec<f64>) {
    let mut l = ConstraintLayout::new();
    l.push("u_box", ConstraintKind::bounds(vec![-UMAX; NU], vec![UMAX; NU]))
        .unwrap();
    l.push("cone", ConstraintKind::friction_cone(MU, 0.0)).unwrap();
    let ng = l.ng();
    let mut cx = Mat::zeros(ng, NX);
    let mut cu = Mat::zeros(ng, NU);
    cu[(0, 0)] = 1.0;
    cu[(1, 1)] = 1.0;
    cx[(2, 2)] = 1.0;
    cx[(3, 3)] = 1.0;
    cx[(4, 0)] = 1.0;
    let mut c = vec![0.0; ng];
    c[4] = C0;
    (l, cx, cu, c)
}

fn terminal_constraints() -> (ConstraintLayout, Mat<f64>, Mat<f64>, Vec<f64>) {
    let mut l = ConstraintLayout::new();
    l.push("p_y", ConstraintKind::equality(vec![0.2])).unwrap();
    l.push("cone", ConstraintKind::friction_cone(MU, 0.0)).unwrap();
    let mut cx = Mat::zeros(4, NX);
    cx[(0, 1)] = 1.0;
    cx[(1, 2)] = 1.0;
    cx[(2, 3)] = 1.0;
    cx[(3, 0)] = 1.0;
    (l, cx, Mat::zeros(4, NU), vec![0.0, 0.0, 0.0, C0])
}

fn double_integrator() -> Lqr {
    let a = Mat::from_fn(NX, NX, |i, j| match (i, j) {
        _ if i == j => 1.0,
        (0, 2) | (1, 3) => DT,
        _ => 0.0,
    });
    let b = Mat::from_fn(NX, NU, |i, j| match (i, j) {
        (0, 0) | (1, 1) => 0.5 * DT * DT,
        (2, 0) | (3, 1) => DT,
        _ => 0.0,
    });
    Lqr::new(a, b, vec![0.0; NX], QuadraticCost::random(NX, NU, 7)).unwrap()
}

fn models() -> (Lqr, Lqr) {
    let base = double_integrator();
    let (l, cx, cu, c) = running_constraints();
    let run = base.clone().with_constraints(l, cx, cu, c).unwrap();
    let (l, cx, cu, c) = terminal_constraints();
    let term = base.with_constraints(l, cx, cu, c).unwrap();
    (run, term)
}

fn x0() -> Vec<f64> {
    vec![1.0, 0.5, 0.0, 0.0]
}

fn problem() -> ShootingProblem {
    let (run, term) = models();
    ShootingProblem::new(
        x0(),
        {
            let m = Arc::new(run);
            vec![m; T]
        },
        Arc::new(term),
    )
    .unwrap()
}

/// The same problem written directly for clarabel: returns `(xs, us, cost)`.
fn direct(model: &Lqr) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    direct_from(model, &x0(), T)
}

/// [`direct`] from `x0` over `T` knots (the tail of the problem).
fn direct_from(model: &Lqr, x0: &[f64], h: usize) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let nvar = (h + 1) * NX + h * NU;
    let xi = |t: usize, i: usize| t * NX + i;
    let ui = |t: usize, i: usize| (h + 1) * NX + t * NU + i;
    let c = &model.cost;
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    let mut q = vec![0.0; nvar];
    let mut push_p = |i: usize, j: usize, v: f64| {
        if i <= j && v != 0.0 {
            pi.push(i);
            pj.push(j);
            pv.push(v);
        }
    };
    for t in 0..=h {
        for i in 0..NX {
            for j in 0..NX {
                push_p(xi(t, i), xi(t, j), c.Q[(i, j)]);
            }
            q[xi(t, i)] = c.q[i];
        }
        if t < h {
            for i in 0..NU {
                for j in 0..NU {
                    push_p(ui(t, i), ui(t, j), c.R[(i, j)]);
                }
                q[ui(t, i)] = c.r[i];
            }
            for i in 0..NX {
                for j in 0..NU {
                    push_p(xi(t, i), ui(t, j), c.N[(i, j)]);
                }
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nvar, nvar, pi, pj, pv);
    // Rows: x_0 = x0, dynamics (zero cone), equality x3_T = 0.2 (zero),
    // u boxes (non-negative), cones.
    let (mut ai, mut aj, mut av, mut b) = (vec![], vec![], vec![], vec![]);
    let mut row = 0;
    for i in 0..NX {
        ai.push(row);
        aj.push(xi(0, i));
        av.push(1.0);
        b.push(x0[i]);
        row += 1;
    }
    for t in 0..h {
        for i in 0..NX {
            // x_{t+1} − A x_t − B u_t = f
            ai.push(row);
            aj.push(xi(t + 1, i));
            av.push(1.0);
            for j in 0..NX {
                ai.push(row);
                aj.push(xi(t, j));
                av.push(-model.A[(i, j)]);
            }
            for j in 0..NU {
                ai.push(row);
                aj.push(ui(t, j));
                av.push(-model.B[(i, j)]);
            }
            b.push(model.f[i]);
            row += 1;
        }
    }
    ai.push(row);
    aj.push(xi(h, 1));
    av.push(1.0);
    b.push(0.2);
    row += 1;
    let nzero = row;
    for t in 0..h {
        for j in 0..NU {
            // u ≤ UMAX and −u ≤ UMAX
            for s in [1.0, -1.0] {
                ai.push(row);
                aj.push(ui(t, j));
                av.push(s);
                b.push(UMAX);
                row += 1;
            }
        }
    }
    let nnonneg = row - nzero;
    for t in 0..=h {
        // s = (μ (p_x + C0), v_x, v_y) = b − A z
        ai.push(row);
        aj.push(xi(t, 0));
        av.push(-MU);
        b.push(MU * C0);
        ai.push(row + 1);
        aj.push(xi(t, 2));
        av.push(-1.0);
        b.push(0.0);
        ai.push(row + 2);
        aj.push(xi(t, 3));
        av.push(-1.0);
        b.push(0.0);
        row += 3;
    }
    let a = CscMatrix::new_from_triplets(row, nvar, ai, aj, av);
    let mut cones = vec![
        SupportedConeT::ZeroConeT(nzero),
        SupportedConeT::NonnegativeConeT(nnonneg),
    ];
    cones.extend((0..=h).map(|_| SupportedConeT::SecondOrderConeT(3)));
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    s.solve();
    assert!(
        matches!(s.solution.status, SolverStatus::Solved),
        "{:?}",
        s.solution.status
    );
    let z = &s.solution.x;
    let xs = (0..=h).map(|t| z[xi(t, 0)..xi(t, 0) + NX].to_vec()).collect();
    let us = (0..h).map(|t| z[ui(t, 0)..ui(t, 0) + NU].to_vec()).collect();
    (xs, us, s.solution.obj_val)
}

#[test]
fn convex_problem_is_solved_in_one_iteration_as_clarabel_does() {
    let (run, _) = models();
    let (xs_ref, us_ref, obj) = direct(&run);
    let mut sqp = Sqp::new(problem());
    let report = sqp.solve().unwrap();
    assert!(report.converged(), "{report:?}");
    assert_eq!(
        report.iter, 1,
        "one step, then the KKT test holds: {:?}",
        report.history
    );
    assert!(report.history[0].accepted && report.history[0].step == 1.0);
    let mut err: f64 = 0.0;
    for (a, b) in sqp.xs().iter().zip(&xs_ref).chain(sqp.us().iter().zip(&us_ref)) {
        for (x, y) in a.iter().zip(b) {
            err = err.max((x - y).abs());
        }
    }
    assert!(err < 1e-7, "max |SQP − clarabel| = {err:e}");
    // The problem's cost = clarabel's objective (same quadratic, same constants: none).
    assert!(
        (report.cost - obj).abs() < 1e-7 * (1.0 + obj.abs()),
        "{} vs {obj}",
        report.cost
    );
    // Some constraints are active, or the test would not test them.
    let umax = sqp.us().iter().flatten().fold(0.0f64, |m, u| m.max(u.abs()));
    assert!(
        (umax - UMAX).abs() < 1e-7,
        "the control box is active: max |u| = {umax}"
    );
    let x = &sqp.xs()[T];
    assert!((x[1] - 0.2).abs() < 1e-8);
    let on_cone = sqp
        .xs()
        .iter()
        .filter(|x| (x[2].hypot(x[3]) - MU * (x[0] + C0)).abs() < 1e-6)
        .count();
    assert!(on_cone >= 1, "the cone is active somewhere");
    for v in sqp.constraint_violations() {
        assert!(v < 1e-8, "violation {v:e}");
    }
}

#[test]
fn active_set_gains_respect_active_control_bounds() {
    let mut sqp = Sqp::new(problem());
    sqp.solve().unwrap();
    // At a knot whose control is at a bound, the gain row of that control is
    // zero (the bound stays active under small deviations).
    let mut checked = 0;
    for (u, k) in sqp.us().iter().zip(sqp.K()) {
        for i in 0..NU {
            if (u[i].abs() - UMAX).abs() < 1e-8 {
                let row = (0..NX).map(|j| k[(i, j)].abs()).fold(0.0, f64::max);
                assert!(row < 1e-6, "gain row of a clamped control: {row:e}");
                checked += 1;
            }
        }
    }
    assert!(checked > 0);
    // Away from the bounds the gains are those of the LQR: not all zero.
    assert!(sqp
        .K()
        .iter()
        .any(|k| (0..NU).any(|i| (0..NX).any(|j| k[(i, j)].abs() > 1e-3))));
}

#[test]
fn active_set_gains_are_the_sensitivity_of_the_constrained_optimum() {
    // By the principle of optimality, u_t of the tail problem started at
    // x_t is the solution's u_t; the policy u = ū − K (x − x̄) must predict
    // how it moves with x_t, active constraints (control box, cones, the
    // terminal equality) included, as long as the active set does not change.
    // From knot 5 on, u_y sits at its bound to the end, so the terminal
    // p_y = 0.2 cannot absorb a perturbation of the state there: the tail
    // problem is infeasible and only knots 0..=4 have a sensitivity.
    let (run, _) = models();
    let mut sqp = Sqp::new(problem());
    sqp.solve().unwrap();
    let eps = 1e-6;
    for t in [0, 2, 4] {
        let xt = sqp.xs()[t].clone();
        for j in 0..NX {
            let mut plus = xt.clone();
            let mut minus = xt.clone();
            plus[j] += eps;
            minus[j] -= eps;
            let up = direct_from(&run, &plus, T - t).1[0].clone();
            let um = direct_from(&run, &minus, T - t).1[0].clone();
            for i in 0..NU {
                let fd = -(up[i] - um[i]) / (2.0 * eps);
                let k = sqp.K()[t][(i, j)];
                assert!(
                    (fd - k).abs() < 1e-4 * (1.0 + fd.abs()),
                    "K_{t}[{i},{j}] = {k} but the optimum moves as {fd}"
                );
            }
        }
    }
}

#[test]
fn infeasible_constraints_are_a_typed_error_naming_the_knots() {
    // x3 = 0.2 at the end and, at the last running knot, a contradicting
    // equality through the dynamics is hard to write; instead: u ≥ 1 with
    // |u| ≤ 0.4 at every knot.
    let base = double_integrator();
    let mut l = ConstraintLayout::new();
    l.push("u_box", ConstraintKind::bounds(vec![-0.4; NU], vec![0.4; NU]))
        .unwrap();
    l.push("u_min", ConstraintKind::bounds(vec![1.0], vec![f64::INFINITY]))
        .unwrap();
    let mut cu = Mat::zeros(3, NU);
    cu[(0, 0)] = 1.0;
    cu[(1, 1)] = 1.0;
    cu[(2, 0)] = 1.0;
    let run = base
        .clone()
        .with_constraints(l, Mat::zeros(3, NX), cu, vec![0.0; 3])
        .unwrap();
    let p = ShootingProblem::new(
        x0(),
        {
            let m = Arc::new(run);
            vec![m; 3]
        },
        Arc::new(base),
    )
    .unwrap();
    let mut sqp = Sqp::new(p);
    match sqp.solve() {
        Err(SolverError::QpInfeasible { iter: 0, knots }) => {
            assert!(!knots.is_empty() && knots.iter().all(|&k| k < 3), "{knots:?}")
        }
        other => panic!("expected an infeasible QP, got {other:?}"),
    }
}
