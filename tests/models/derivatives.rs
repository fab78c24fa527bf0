//! Every analytical derivative against the finite-difference wrapper, at random points.

use crate::common;

use common::*;
use crocus::action::integrator::{Euler, Rk4};
use crocus::action::toy::{CartPole, CartPoleParams, LinearDifferential, Lqr, StateControlCost, Unicycle};
use crocus::action::ActionModel;
use crocus::state::{numdiff, JacobianOp, State, StateVector};

const TOL: f64 = 1e-6;
const POINTS: u64 = 20;

fn cartpole(seed: u64) -> CartPole {
    let mut r = rng(seed);
    CartPole::new(
        CartPoleParams {
            cart_mass: 1.0 + 0.5 * r_pos(&mut r),
            pole_mass: 0.2 + 0.1 * r_pos(&mut r),
            length: 0.5 + 0.2 * r_pos(&mut r),
            gravity: 9.81,
        },
        StateControlCost {
            x_ref: random_vec(&mut r, 4, 1.0),
            x_weights: random_vec(&mut r, 4, 1.0).iter().map(|v| v.abs() + 0.1).collect(),
            u_weight: 0.3,
        },
    )
    .unwrap()
}

fn r_pos(r: &mut rand_chacha::ChaCha8Rng) -> f64 {
    random_vec(r, 1, 1.0)[0].abs()
}

fn check_at_random_points<M: ActionModel + Clone>(model: &M, seed: u64, hessians: bool) {
    let mut r = rng(seed);
    for _ in 0..POINTS {
        let x = random_vec(&mut r, model.state().nx(), 2.0);
        let u = random_vec(&mut r, model.nu(), 2.0);
        check_action_derivatives(model, &x, &u, TOL, hessians);
    }
}

#[test]
fn lqr_with_cross_terms() {
    check_at_random_points(&Lqr::random(5, 3, 1), 10, true);
}

#[test]
fn unicycle() {
    check_at_random_points(&Unicycle::new(), 11, true);
}

#[test]
fn cartpole_euler() {
    for s in 0..3 {
        let m = Euler::new(cartpole(s), 0.02).unwrap();
        check_at_random_points(&m, 12 + s, true);
    }
}

#[test]
fn cartpole_rk4_first_order() {
    // RK4 cost Hessians are Gauss–Newton (exact only for linear dynamics); the
    // first derivatives are exact and checked here.
    for s in 0..3 {
        let m = Rk4::new(cartpole(s), 0.05).unwrap();
        check_at_random_points(&m, 20 + s, false);
    }
}

#[test]
fn linear_differential_euler_and_rk4_with_hessians() {
    let d = LinearDifferential::random(3, 2, 5);
    check_at_random_points(&Euler::new(d.clone(), 0.1).unwrap(), 30, true);
    check_at_random_points(&Rk4::new(d, 0.1).unwrap(), 31, true);
}

#[test]
fn state_vector_jacobians() {
    let s = StateVector::new(5);
    let mut r = rng(40);
    for _ in 0..POINTS {
        let x0 = random_vec(&mut r, 5, 3.0);
        let x1 = random_vec(&mut r, 5, 3.0);
        let (n1, n2) = numdiff::jdiff(&s, &x0, &x1);
        let mut j1 = crocus::linalg::zeros(5, 5);
        let mut j2 = crocus::linalg::zeros(5, 5);
        s.jdiff(&x0, &x1, Some(j1.as_mut()), Some(j2.as_mut()));
        assert_mat_close("Jdiff first", j1.as_ref(), n1.as_ref(), TOL);
        assert_mat_close("Jdiff second", j2.as_ref(), n2.as_ref(), TOL);
        let (n1, n2) = numdiff::jintegrate(&s, &x0, &x1);
        s.jintegrate(&x0, &x1, Some(j1.as_mut()), Some(j2.as_mut()), JacobianOp::Set);
        assert_mat_close("Jintegrate first", j1.as_ref(), n1.as_ref(), TOL);
        assert_mat_close("Jintegrate second", j2.as_ref(), n2.as_ref(), TOL);
        // Add and Remove accumulate.
        s.jintegrate(&x0, &x1, Some(j1.as_mut()), None, JacobianOp::Add);
        assert_eq!(j1[(2, 2)], 2.0);
        s.jintegrate(&x0, &x1, Some(j1.as_mut()), None, JacobianOp::Remove);
        assert_eq!(j1[(2, 2)], 1.0);
    }
}

#[test]
fn numdiff_detects_a_wrong_derivative() {
    // The checker itself must be able to fail: a model with a deliberately wrong Fu.
    #[derive(Clone)]
    struct Wrong(Unicycle);
    impl ActionModel for Wrong {
        type Workspace = ();
        fn state(&self) -> &dyn State {
            self.0.state()
        }
        fn nu(&self) -> usize {
            2
        }
        fn create_workspace(&self) {}
        fn calc(&self, d: &mut crocus::action::ActionData, w: &mut (), x: &[f64], u: &[f64]) {
            self.0.calc(d, w, x, u)
        }
        fn calc_diff(&self, d: &mut crocus::action::ActionData, w: &mut (), x: &[f64], u: &[f64]) {
            self.0.calc_diff(d, w, x, u);
            d.Fu[(0, 0)] *= 1.001;
        }
        fn calc_terminal(&self, d: &mut crocus::action::ActionData, w: &mut (), x: &[f64]) {
            self.0.calc_terminal(d, w, x)
        }
        fn calc_diff_terminal(&self, d: &mut crocus::action::ActionData, w: &mut (), x: &[f64]) {
            self.0.calc_diff_terminal(d, w, x)
        }
    }
    let r = std::panic::catch_unwind(|| {
        check_action_derivatives(&Wrong(Unicycle::new()), &[0.1, 0.2, 0.3], &[1.0, 0.5], TOL, true)
    });
    assert!(r.is_err(), "a 0.1 % error in Fu must be detected");

    // `errors` names the wrong derivative, and only it.
    let e = crocus::action::numdiff::NumDiff::new(Wrong(Unicycle::new())).errors(&[0.1, 0.2, 0.3], &[1.0, 0.5]);
    for (name, err) in e.named() {
        if name == "Fu" {
            assert!(err > 1e-5, "Fu: {err}");
        } else {
            assert!(err < TOL, "{name}: {err}");
        }
    }
    assert_eq!(e.max(), e.running[1]);
    // A NaN error is not hidden by the maximum.
    let nan = crocus::action::numdiff::DerivativeErrors {
        running: [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        terminal: [1.0, 0.0],
    };
    assert!(nan.max().is_nan());
}
