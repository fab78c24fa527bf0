//! Solver failures and bad input are typed errors, never panics.

use std::sync::Arc;

use crocus::action::toy::{CartPole, CartPoleParams, Lqr, QuadraticCost, StateControlCost, Unicycle};
use crocus::action::{ActionData, ActionModel};
use crocus::linalg::Mat;
use crocus::problem::{ProblemError, ShootingProblem};
use crocus::solver::{Ddp, Fddp, Solver, SolverError, SolverOptions};
use crocus::state::State;

#[test]
fn indefinite_quu_is_reported_with_its_knot() {
    // R = −1e12·I: no regularisation up to 1e9 makes Quu positive definite.
    let mut m = Lqr::random(3, 2, 4);
    m.cost = QuadraticCost::new(
        Mat::identity(3, 3),
        Mat::from_fn(2, 2, |i, j| if i == j { -1e12 } else { 0.0 }),
        Mat::zeros(3, 2),
        vec![0.0; 3],
        vec![0.0; 2],
    )
    .unwrap();
    let m = Arc::new(m);
    let p = ShootingProblem::new(vec![1.0; 3], vec![m.clone(); 5], m).unwrap();
    let err = Ddp::new(p).solve().unwrap_err();
    match err {
        SolverError::QuuNotPositiveDefinite { node, preg, iter } => {
            assert_eq!(node, 4, "the sweep fails first at the last running knot");
            assert_eq!(iter, 0);
            assert_eq!(preg, 1e9);
        }
        e => panic!("unexpected error {e:?}"),
    }
}

/// A unicycle whose dynamics return NaN as soon as the forward speed is not zero.
#[derive(Clone)]
struct Fragile(Unicycle);

impl ActionModel for Fragile {
    type Workspace = ();
    fn state(&self) -> &dyn State {
        self.0.state()
    }
    fn nu(&self) -> usize {
        2
    }
    fn create_workspace(&self) {}
    fn calc(&self, d: &mut ActionData, w: &mut (), x: &[f64], u: &[f64]) {
        self.0.calc(d, w, x, u);
        if u[0] != 0.0 {
            d.xnext[0] = f64::NAN;
        }
    }
    fn calc_diff(&self, d: &mut ActionData, w: &mut (), x: &[f64], u: &[f64]) {
        self.0.calc_diff(d, w, x, u)
    }
    fn calc_terminal(&self, d: &mut ActionData, w: &mut (), x: &[f64]) {
        self.0.calc_terminal(d, w, x)
    }
    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut (), x: &[f64]) {
        self.0.calc_diff_terminal(d, w, x)
    }
}

#[test]
fn non_finite_rollouts_are_reported() {
    let m = Arc::new(Fragile(Unicycle::new()));
    let p = ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![m.clone(); 10], m).unwrap();
    let mut s = Fddp::new(p);
    let (xs, us) = s.problem().zero_trajectory();
    let mut xs = xs;
    s.problem_mut().rollout(&us, &mut xs);
    match s.solve_from(&xs, &us, true).unwrap_err() {
        SolverError::NonFiniteRollout { node, .. } => assert_eq!(node, 0),
        e => panic!("unexpected error {e:?}"),
    }
}

#[test]
fn non_finite_initial_cost_is_reported() {
    let m = Arc::new(Unicycle::new());
    let p = ShootingProblem::new(vec![0.0; 3], vec![m.clone(); 4], m).unwrap();
    let mut s = Ddp::new(p);
    let (mut xs, us) = s.problem().zero_trajectory();
    xs[2][1] = f64::INFINITY;
    match s.solve_from(&xs, &us, false).unwrap_err() {
        SolverError::NonFiniteInitialCost { node, .. } => assert_eq!(node, Some(2)),
        e => panic!("unexpected error {e:?}"),
    }
}

#[test]
fn bad_warm_starts_and_options_are_rejected() {
    let m = Arc::new(Unicycle::new());
    let p = ShootingProblem::new(vec![0.0; 3], vec![m.clone(); 4], m).unwrap();
    let mut s = Ddp::new(p);
    let (xs, us) = s.problem().zero_trajectory();
    assert!(matches!(
        s.solve_from(&xs[..3], &us, false),
        Err(SolverError::WarmStart(ProblemError::Trajectory { what: "xs", .. }))
    ));
    let mut bad_u = us.clone();
    bad_u[1] = vec![0.0; 3];
    assert!(matches!(
        s.solve_from(&xs, &bad_u, false),
        Err(SolverError::WarmStart(ProblemError::Trajectory { what: "us", .. }))
    ));
    *s.options_mut() = SolverOptions {
        alphas: vec![1.0, 0.7, 0.8],
        ..SolverOptions::default()
    };
    let e = s.solve().unwrap_err();
    assert!(matches!(e, SolverError::InvalidOptions(_)));
    assert!(e.to_string().contains("alphas"));
    s.options_mut().alphas = SolverOptions::default().alphas;
    s.options_mut().reg_max = f64::NAN;
    assert!(matches!(s.solve(), Err(SolverError::InvalidOptions(_))));
}

#[test]
fn bad_problem_definitions_are_rejected() {
    let m = Arc::new(Unicycle::new());
    assert_eq!(
        ShootingProblem::new(vec![0.0; 4], vec![m.clone(); 2], m.clone()).err(),
        Some(ProblemError::InitialState { got: 4, expected: 3 })
    );
    assert_eq!(
        ShootingProblem::new(vec![0.0, f64::NAN, 0.0], vec![m.clone(); 2], m.clone()).err(),
        Some(ProblemError::NonFiniteInitialState { index: 1 })
    );
    let l = Arc::new(Lqr::random(4, 2, 1));
    let e = ShootingProblem::builder(vec![0.0; 3])
        .running(m.clone())
        .running(l)
        .terminal(m)
        .err()
        .unwrap();
    assert!(matches!(e, ProblemError::StateMismatch { knot: 1, .. }), "{e:?}");
    assert!(e.to_string().contains("knot 1 (lqr)"));
}

#[test]
fn bad_model_parameters_are_rejected() {
    let cost = StateControlCost {
        x_ref: vec![0.0; 4],
        x_weights: vec![1.0; 4],
        u_weight: 1.0,
    };
    let bad = CartPoleParams {
        length: -1.0,
        ..CartPoleParams::default()
    };
    assert!(CartPole::new(bad, cost.clone()).is_err());
    let short = StateControlCost {
        x_ref: vec![0.0; 3],
        ..cost.clone()
    };
    assert!(CartPole::new(CartPoleParams::default(), short).is_err());
    let neg = StateControlCost { u_weight: -1.0, ..cost };
    assert!(CartPole::new(CartPoleParams::default(), neg).is_err());
    assert!(crocus::action::integrator::Euler::new(
        CartPole::new(
            CartPoleParams::default(),
            StateControlCost {
                x_ref: vec![0.0; 4],
                x_weights: vec![1.0; 4],
                u_weight: 1.0
            }
        )
        .unwrap(),
        0.0
    )
    .is_err());
    assert!(Lqr::new(
        Mat::identity(3, 3),
        Mat::zeros(2, 1),
        vec![0.0; 3],
        QuadraticCost::random(3, 1, 0)
    )
    .is_err());
}
