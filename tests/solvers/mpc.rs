//! The receding horizon (`crocus::mpc`): the window's knots are the plan's,
//! shifted in place; the warm start is the previous solution shifted; a
//! changed measured state changes the policy; bad settings are errors.

use std::sync::Arc;
use std::time::Duration;

use crocus::action::toy::{Lqr, Unicycle};
use crocus::mpc::{Mpc, MpcError, MpcSettings};
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, SolveStatus, Solver, SolverChoice, SolverError, SolverOptions};

const NX: usize = 4;
const NU: usize = 2;

/// A time-varying plan: a different random LQR at every knot.
fn plan(t: usize) -> ShootingProblem {
    let mut b = ShootingProblem::builder(vec![0.3, -0.2, 0.1, 0.5]);
    for k in 0..t {
        b = b.running(Arc::new(Lqr::random(NX, NU, 100 + k as u64)));
    }
    b.terminal(Arc::new(Lqr::random(NX, NU, 7))).unwrap()
}

fn mpc(t: usize, n: usize) -> Mpc {
    let p = plan(t);
    let (xs, us) = p.zero_trajectory();
    let settings = MpcSettings {
        horizon: n,
        max_iter: 10,
        time_budget: None,
    };
    Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &settings).unwrap()
}

/// `(cost, xnext)` of a knot at a fixed point, as a running or a terminal knot.
fn evaluate(p: &mut ShootingProblem, k: Option<usize>, terminal: bool) -> (f64, Vec<f64>) {
    let x = [0.1, -0.4, 0.25, 0.7];
    let u = [0.3, -0.6];
    let node = match k {
        Some(k) => p.node_mut(k),
        None => p.terminal_mut(),
    };
    if terminal {
        node.calc_terminal(&x);
    } else {
        node.calc(&x, &u);
    }
    (node.data().cost, node.data().xnext.clone())
}

#[test]
fn the_window_is_the_plans_knots_shifted_and_held_past_the_end() {
    let (t_plan, n) = (12, 5);
    let mut reference = plan(t_plan); // the same models, data of its own
    let mut m = mpc(t_plan, n);
    let mut x = reference.x0().to_vec();
    for tick in 0..t_plan {
        m.step(&x).unwrap();
        assert_eq!(m.tick(), tick);
        let mut window = m.solver().problem().clone();
        for i in 0..n {
            // Past the plan's end the window holds its last running knot.
            let k = (tick + i).min(t_plan - 1);
            assert_eq!(
                evaluate(&mut window, Some(i), false),
                evaluate(&mut reference, Some(k), false),
                "tick {tick}, window knot {i}"
            );
        }
        // The terminal knot: the plan's knot t + N as a terminal, or the plan's terminal.
        let expected = if tick + n < t_plan {
            evaluate(&mut reference, Some(tick + n), true)
        } else {
            evaluate(&mut reference, None, true)
        };
        assert_eq!(evaluate(&mut window, None, true), expected, "tick {tick}, terminal");
        x = m.policy().xs[1].clone();
    }
    let e = m.step(&x).unwrap_err();
    assert_eq!(
        e,
        MpcError::PastTheEnd {
            tick: t_plan,
            plan: t_plan
        }
    );
}

#[test]
fn the_warm_start_is_the_previous_solution_shifted() {
    let (t_plan, n) = (20, 6);
    let mut m = mpc(t_plan, n);
    let x0 = plan(t_plan).x0().to_vec();
    m.step(&x0).unwrap();
    let (xs, us) = (m.solver().xs().to_vec(), m.solver().us().to_vec());
    // Nothing changed: the measured state is the predicted one.
    m.step(&xs[1]).unwrap();
    let (wx, wu) = m.warm_start();
    let mut ex: Vec<Vec<f64>> = xs[1..].to_vec();
    ex.push(xs[n].clone());
    let mut eu: Vec<Vec<f64>> = us[1..].to_vec();
    eu.push(us[n - 1].clone());
    assert_eq!(wx, &ex[..]);
    assert_eq!(wu, &eu[..]);
}

#[test]
fn a_changed_measured_state_changes_the_next_policy() {
    let (t_plan, n) = (20, 6);
    let (mut a, mut b) = (mpc(t_plan, n), mpc(t_plan, n));
    let x0 = plan(t_plan).x0().to_vec();
    a.step(&x0).unwrap();
    b.step(&x0).unwrap();
    let predicted = a.policy().xs[1].clone();
    let mut pushed = predicted.clone();
    pushed[0] += 0.05;
    a.step(&predicted).unwrap();
    b.step(&pushed).unwrap();
    assert_eq!(a.policy().xs[0], predicted);
    assert_eq!(b.policy().xs[0], pushed);
    let du: f64 = a.policy().us[0]
        .iter()
        .zip(&b.policy().us[0])
        .map(|(p, q)| (p - q).abs())
        .sum();
    assert!(du > 1e-3, "{du}");
    // Same gains: on an LQR they do not depend on the state.
    assert_eq!(a.policy().gains[0], b.policy().gains[0]);
}

#[test]
fn a_window_as_long_as_the_plan_solves_the_plan() {
    let t_plan = 15;
    let mut m = mpc(t_plan, t_plan);
    let mut ddp = Ddp::new(plan(t_plan));
    ddp.solve().unwrap();
    let x0 = plan(t_plan).x0().to_vec();
    let r = m.step(&x0).unwrap();
    assert!(r.converged && r.iterations <= 3, "{r:?}");
    for (a, b) in m.policy().us.iter().zip(ddp.us()) {
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "{p} vs {q}");
        }
    }
}

#[test]
fn bad_settings_are_errors() {
    let settings = |horizon, max_iter| MpcSettings {
        horizon,
        max_iter,
        time_budget: None,
    };
    let build = |p: ShootingProblem, s: MpcSettings| {
        let (xs, us) = p.zero_trajectory();
        Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &s)
            .err()
            .map(|e| e.to_string())
    };
    let e = build(plan(10), settings(11, 5)).unwrap();
    assert!(e.contains("horizon = 11 knots is longer than the plan's 10"), "{e}");
    let e = build(plan(10), settings(0, 5)).unwrap();
    assert!(e.contains("horizon = 0"), "{e}");
    let e = build(plan(10), settings(5, 0)).unwrap();
    assert!(e.contains("max_iter = 0"), "{e}");
    let zero = MpcSettings {
        time_budget: Some(Duration::ZERO),
        ..settings(5, 5)
    };
    let e = build(plan(10), zero).unwrap();
    assert!(e.contains("time_budget = 0"), "{e}");
    // Knots of different nu (a unicycle among 1-control LQRs of the same nx).
    let mixed = ShootingProblem::builder(vec![0.0; 3])
        .running(Arc::new(Lqr::random(3, 1, 1)))
        .running(Arc::new(Unicycle::new()))
        .terminal(Arc::new(Lqr::random(3, 1, 2)))
        .unwrap();
    let e = build(mixed, settings(1, 5)).unwrap();
    assert!(
        e.contains("knot 1 of the plan (unicycle) has nu = 2, knot 0 has 1"),
        "{e}"
    );
    // A guess that does not fit the plan.
    let p = plan(10);
    let (xs, us) = p.zero_trajectory();
    let e = Mpc::new(
        p,
        (&xs[1..], &us),
        SolverChoice::Fddp,
        SolverOptions::default(),
        &settings(5, 5),
    )
    .err()
    .unwrap();
    assert!(matches!(e, MpcError::Problem(_)), "{e}");
    // A measured state of the wrong size, or not finite.
    let mut m = mpc(10, 5);
    assert!(matches!(m.step(&[0.0; 3]), Err(MpcError::Problem(_))));
    assert!(matches!(m.step(&[f64::NAN, 0.0, 0.0, 0.0]), Err(MpcError::Problem(_))));
}

/// A time budget ends a tick's solve after the first iteration past it,
/// and the engine's `time_limit` does the same for any solve.
#[test]
fn a_time_budget_ends_the_solve() {
    // The unicycle takes 8 DDP iterations: a budget of 1 ns allows one.
    let unicycle = || {
        let m = Arc::new(Unicycle::new());
        ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![m.clone(); 20], m).unwrap()
    };
    let mut ddp = Ddp::new(unicycle());
    ddp.options_mut().time_limit = Some(Duration::from_nanos(1));
    let r = ddp.solve().unwrap();
    assert_eq!((r.status, r.history.len()), (SolveStatus::TimeLimit, 1));
    ddp.options_mut().time_limit = Some(Duration::ZERO);
    assert!(matches!(ddp.solve(), Err(SolverError::InvalidOptions(m)) if m.contains("time_limit")));
    ddp.options_mut().time_limit = None;
    assert!(ddp.solve().unwrap().converged());

    let p = unicycle();
    let (xs, us) = p.zero_trajectory();
    let settings = MpcSettings {
        horizon: 10,
        max_iter: 50,
        time_budget: Some(Duration::from_nanos(1)),
    };
    let mut m = Mpc::new(p, (&xs, &us), SolverChoice::Ddp, SolverOptions::default(), &settings).unwrap();
    let tick = m.step(&[-1.0, -1.0, 1.0]).unwrap();
    assert!(tick.timed_out && !tick.converged && tick.iterations == 1, "{tick:?}");
}
