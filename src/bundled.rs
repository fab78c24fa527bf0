//! Problems bundled with crocus, runnable by name (`crocus solve unicycle`).
//!
//! Until YAML problem files land, these are built in Rust; each is also the
//! subject of a test.

use std::sync::Arc;

use crate::action::integrator::Euler;
use crate::action::toy::{CartPole, CartPoleParams, Lqr, StateControlCost, Unicycle};
use crate::problem::ShootingProblem;

/// A bundled problem: its name, a one-line description, and its builder.
pub struct Bundled {
    /// The name used on the command line.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Builds the problem.
    pub build: fn() -> ShootingProblem,
    /// The initial guess `(xs, us, is_feasible)` to start from; `None`: the cold start.
    pub guess: Option<fn(&ShootingProblem) -> Guess>,
}

/// An initial guess: states, controls, and whether the states are a rollout of the controls.
pub type Guess = (Vec<Vec<f64>>, Vec<Vec<f64>>, bool);

/// Every bundled problem.
pub const PROBLEMS: &[Bundled] = &[
    Bundled {
        name: "unicycle",
        description: "Crocoddyl's unicycle example: 20 knots from (-1, -1, 1) to the origin",
        build: unicycle,
        guess: None,
    },
    Bundled {
        name: "cartpole",
        description: "cart-pole swing-up: 100 knots of semi-implicit Euler at 20 ms, from an infeasible guess",
        build: cartpole,
        guess: Some(cartpole_guess),
    },
    Bundled {
        name: "lqr",
        description: "a random LQR with cross terms: nx = 6, nu = 3, 50 knots",
        build: lqr,
        guess: None,
    },
    Bundled {
        name: "solo12-trot",
        description: "Solo12 trotting, 2 cycles of 25-knot steps (Crocoddyl's reference `trot`, 125 knots)",
        build: || solo12_problem("trot"),
        guess: Some(|_| solo12_guess("trot")),
    },
    Bundled {
        name: "solo12-jump",
        description: "Solo12 forward jump of 0.3 m, 0.15 m high (Crocoddyl's reference `jump`, 61 knots)",
        build: || solo12_problem("jump"),
        guess: Some(|_| solo12_guess("jump")),
    },
    Bundled {
        name: "solo12-swing",
        description: "Solo12 front-left leg swing, 8 cm forward, 10 cm apex (Crocoddyl's reference `swing`, 62 knots)",
        build: || solo12_problem("swing"),
        guess: Some(|_| solo12_guess("swing")),
    },
];

/// The Solo12 model (free-flyer) bundled in the binary, and its standing state.
pub fn solo12() -> (crate::gait::QuadrupedGait, Vec<f64>) {
    use crate::multibody::{from_urdf_str, srdf, RootJoint};
    const URDF: &str = include_str!("../problems/robots/solo12.urdf");
    const SRDF: &str = include_str!("../problems/robots/solo12.srdf");
    let model = from_urdf_str(URDF, RootJoint::FreeFlyer).expect("the bundled Solo12 URDF is valid");
    let postures = srdf::postures_from_str(&model, SRDF, "solo12.srdf").expect("the bundled SRDF is valid");
    let mut x0 = postures
        .into_iter()
        .find(|(n, _)| n == "standing")
        .expect("the bundled SRDF has `standing`")
        .1;
    x0.extend(std::iter::repeat_n(0.0, model.nv));
    let state = Arc::new(crate::state::StateMultibody::new(Arc::new(model)));
    let gait = crate::gait::QuadrupedGait::new(state, ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"], x0.clone())
        .expect("Solo12 has these feet");
    (gait, x0)
}

/// The knots of a Solo12 reference problem (`trot`, `trot_stock`, `jump`, `swing`).
pub fn solo12_gait(name: &str) -> (crate::gait::QuadrupedGait, crate::gait::GaitProblem) {
    let (g, x0) = solo12();
    let dt = 1e-2;
    let p = match name {
        "trot" => g.trotting(&x0, 0.15, 0.1, dt, 25, 5, 2),
        "trot_stock" => g.trotting(&x0, 0.15, 0.1, dt, 25, 5, 1),
        "jump" => g.jumping(&x0, 0.15, nalgebra::Vector3::new(0.3, 0.0, 0.0), dt, 10, 20),
        _ => g.single_leg_swing(&x0, 0, 0.08, 0.10, dt, 50, 5),
    }
    .expect("the Solo12 gaits are well defined");
    (g, p)
}

fn solo12_problem(name: &str) -> ShootingProblem {
    solo12_gait(name).1.build().expect("the Solo12 gaits are well defined")
}

fn solo12_guess(name: &str) -> Guess {
    let (g, p) = solo12_gait(name);
    let (xs, us) = p.initial_guess(&g);
    (xs, us, false)
}

/// Looks a bundled problem up by name.
pub fn find(name: &str) -> Option<&'static Bundled> {
    PROBLEMS.iter().find(|p| p.name == name)
}

/// The bundled name closest to `name` (edit distance at most 3), for "did you mean" hints.
pub fn closest(name: &str) -> Option<&'static str> {
    crocus_spec::names::nearest(name, PROBLEMS.iter().map(|p| p.name), 3)
}

/// Crocoddyl's unicycle example.
pub fn unicycle() -> ShootingProblem {
    let m = Arc::new(Unicycle::new());
    ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![m.clone(); 20], m).expect("valid by construction")
}

/// The cart-pole models of the swing-up: (running, terminal).
pub fn cartpole_models() -> (Euler<CartPole>, Euler<CartPole>) {
    let p = CartPoleParams::default();
    let running = CartPole::new(
        p,
        StateControlCost {
            x_ref: vec![0.0; 4],
            x_weights: vec![1e-2, 1e-2, 1e-3, 1e-3],
            u_weight: 1e-2,
        },
    )
    .expect("valid by construction");
    let terminal = CartPole::new(
        p,
        StateControlCost {
            x_ref: vec![0.0; 4],
            x_weights: vec![100.0, 100.0, 10.0, 10.0],
            u_weight: 0.0,
        },
    )
    .expect("valid by construction");
    (
        Euler::new(running, 0.02).expect("valid dt"),
        Euler::new(terminal, 0.02).expect("valid dt"),
    )
}

/// Cart-pole swing-up from the hanging position.
pub fn cartpole() -> ShootingProblem {
    let (r, t) = cartpole_models();
    let r = Arc::new(r);
    ShootingProblem::new(vec![0.0, std::f64::consts::PI, 0.0, 0.0], vec![r; 100], Arc::new(t))
        .expect("valid by construction")
}

/// The cart-pole's infeasible initial guess: the pole angle interpolated
/// linearly from hanging (π) to upright (0), everything else zero.
pub fn cartpole_guess(problem: &ShootingProblem) -> Guess {
    let (mut xs, us) = problem.zero_trajectory();
    let n = xs.len();
    for (i, x) in xs.iter_mut().enumerate() {
        x[1] = std::f64::consts::PI * (1.0 - i as f64 / (n - 1) as f64);
    }
    (xs, us, false)
}

/// A random LQR.
pub fn lqr() -> ShootingProblem {
    let m = Arc::new(Lqr::random(6, 3, 7));
    let x0 = vec![1.0, -1.0, 0.5, 0.0, 0.2, -0.3];
    ShootingProblem::new(x0, vec![m.clone(); 50], m).expect("valid by construction")
}
