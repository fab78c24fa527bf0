//! Writing your own action model: a point mass pushed by a force, with a
//! quadratic cost. Its derivatives are checked against finite differences,
//! it is solved with FDDP from Rust, then registered under the name
//! `point_mass` so that a YAML problem file can use it
//! (`problems/examples/point_mass.yaml`), which is solved too.
//!
//! `cargo run --release --example custom_model`
//!
//! The book's chapter *Write a custom action model in Rust* walks through this file.

use std::sync::Arc;

use crocus::dsl::tree::Read;
use crocus::dsl::{Document, ModelArgs, Registry};
use crocus::prelude::*;

// ANCHOR: model
/// x = (position, velocity), u = (force); `x' = (p + v·dt, v + u/m·dt)`,
/// `ℓ = ½ w_p (p − p*)² + ½ w_v v² + ½ w_u u²` with `weights = [w_p, w_v, w_u]`.
/// As a terminal knot it is `ℓ(x, 0)` (the trait's default terminal methods).
#[derive(Clone)]
pub struct PointMass {
    pub state: StateVector,
    pub mass: f64,
    pub dt: f64,
    pub target: f64,
    pub weights: [f64; 3],
}

impl ActionModel for PointMass {
    type Workspace = (); // nothing kept between calc and calc_diff
    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        1
    }
    fn create_workspace(&self) {}
    fn calc(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        let [wp, wv, wu] = self.weights;
        d.xnext[0] = x[0] + x[1] * self.dt;
        d.xnext[1] = x[1] + u[0] / self.mass * self.dt;
        d.cost = 0.5 * (wp * (x[0] - self.target).powi(2) + wv * x[1] * x[1] + wu * u[0] * u[0]);
    }
    fn calc_diff(&self, d: &mut ActionData, _: &mut (), x: &[f64], u: &[f64]) {
        // The data start at zero: only the non-zero entries are written.
        let [wp, wv, wu] = self.weights;
        (d.Fx[(0, 0)], d.Fx[(0, 1)], d.Fx[(1, 1)]) = (1.0, self.dt, 1.0);
        d.Fu[(1, 0)] = self.dt / self.mass;
        (d.Lx[0], d.Lx[1], d.Lu[0]) = (wp * (x[0] - self.target), wv * x[1], wu * u[0]);
        (d.Lxx[(0, 0)], d.Lxx[(1, 1)], d.Luu[(0, 0)]) = (wp, wv, wu);
    }
}
// ANCHOR_END: model

// ANCHOR: numdiff
/// The largest difference between the derivatives of `model` and of its
/// finite-difference twin, at `(x, u)` (running knot) and at `x` (terminal).
pub fn numdiff_error(model: &PointMass, x: &[f64], u: &[f64]) -> f64 {
    NumDiff::new(model.clone()).max_error(x, u)
}
// ANCHOR_END: numdiff

// ANCHOR: builder
/// Builds a point mass from the parameters written under
/// `model: {type: point_mass, …}`:
///
/// ```yaml
/// model: {type: point_mass, mass: 2.0, dt: 0.05, target: 1.0,
///         weights: {position: 1, control: 0.01, terminal: 100}}
/// ```
///
/// `mass` and `target` are required; `dt` defaults to 0.05 s and each
/// weight to 1. Every error points at the offending parameter.
pub fn point_mass(args: &ModelArgs<'_>) -> Read<KnotModel> {
    // Unknown keys are errors at the key, with a "did you mean".
    let f = args.fields(&["mass", "dt", "target", "weights"])?;
    let mass = f.with("mass", |n, what| n.positive(what))?; // required, > 0
    let dt = f.opt("dt", |n, what| n.positive(what))?.map_or(0.05, |d| d.value);
    let target = f.with("target", |n, what| n.f64(what))?.value;
    let weights = match f.get("weights") {
        None => [1.0; 3],
        Some(node) => {
            let g = node.fields(&f.name("weights"), &["position", "control", "terminal"])?;
            let weight = |key: &str| g.opt(key, |n, what| n.non_negative(what));
            let control = weight("control")?;
            // A check of our own, reported at the value (`At::error`).
            if let Some(c) = control.as_ref().filter(|c| c.value == 0.0) {
                return c.error(format!(
                    "{}: the control weight must be positive (FDDP inverts Luu = w_u)",
                    g.name("control")
                ));
            }
            [
                weight("position")?.map_or(1.0, |w| w.value),
                control.map_or(1.0, |w| w.value),
                weight("terminal")?.map_or(1.0, |w| w.value),
            ]
        }
    };
    // `args.terminal` says whether this is the terminal knot: there the
    // cost is `½ w_T ((p − p*)² + v²)`, elsewhere `½ w_p (p − p*)² + ½ w_u u²`.
    let [w_p, w_u, w_t] = weights;
    Ok(KnotModel::new(Arc::new(PointMass {
        state: StateVector::new(2),
        mass: mass.value,
        dt,
        target,
        weights: if args.terminal {
            [w_t, w_t, 0.0]
        } else {
            [w_p, 0.0, w_u]
        },
    })))
}

/// The built-in models and the point mass.
pub fn registry() -> Registry {
    let mut registry = Registry::with_builtins();
    registry.register(
        "point_mass",
        "a point mass pushed by a force: `mass`, `dt`, `target`, `weights: {position, control, terminal}`",
        point_mass,
    );
    registry
}
// ANCHOR_END: builder

/// `problems/examples/point_mass.yaml`.
pub const YAML: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/examples/point_mass.yaml");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ANCHOR: check
    // 1. Check the hand-written derivatives against finite differences.
    let model = PointMass {
        state: StateVector::new(2),
        mass: 2.0,
        dt: 0.05,
        target: 1.0,
        weights: [1.0, 0.0, 0.01],
    };
    // The terminal knot: `½ w_T ((p − p*)² + v²)`, w_T = 100.
    let terminal = PointMass {
        weights: [100.0, 100.0, 0.0],
        ..model.clone()
    };
    let err = numdiff_error(&model, &[0.3, -0.2], &[0.7]).max(numdiff_error(&terminal, &[0.3, -0.2], &[0.7]));
    println!("largest |analytic − finite-difference| derivative: {err:.2e}");
    assert!(err < 1e-5);
    // ANCHOR_END: check

    // ANCHOR: rust
    // 2. Solve from Rust: move from rest at 0 to rest at the target in 2 s.
    let model = Arc::new(model);
    let problem = ShootingProblem::new(vec![0.0, 0.0], vec![model.clone(); 40], Arc::new(terminal))?;
    let mut fddp = Fddp::new(problem);
    let report = fddp.solve()?;
    let xt = fddp.xs().last().unwrap();
    println!(
        "Rust: {} iterations, cost {:.6}, final position {:.4}, velocity {:.4}",
        report.history.len(),
        report.cost,
        xt[0],
        xt[1]
    );
    assert!(report.converged() && (xt[0] - 1.0).abs() < 0.05);
    // ANCHOR_END: rust

    // ANCHOR: yaml
    // 3. The same problem written in YAML, with the model registered by name.
    let registry = registry();
    let p = Document::read(YAML)?.build_with(&registry)?;
    let options = p.solver_options();
    let mut solver = Fddp::with_options(p.problem, options);
    let from_yaml = match &p.guess {
        Some((xs, us)) => solver.solve_from(xs, us, false)?,
        None => solver.solve()?,
    };
    println!(
        "YAML ({}): {} knots, {} iterations, cost {:.6}",
        p.name,
        solver.problem().horizon(),
        from_yaml.history.len(),
        from_yaml.cost
    );
    assert!(from_yaml.converged());
    assert!((from_yaml.cost - report.cost).abs() <= 1e-9 * report.cost);
    // ANCHOR_END: yaml

    // ANCHOR: errors
    // 4. A mistake in a parameter is reported at the parameter.
    let text = "x0: [0, 0]\nphases:\n  - knots: 40\n    model: {type: point_mass, mass: -2, target: 1}\n";
    match Document::from_text("typo.yaml", text)?.build_with(&registry) {
        Ok(_) => unreachable!("a negative mass is refused"),
        Err(e) => println!("\na negative mass:\n{e}"),
    }
    // ANCHOR_END: errors
    Ok(())
}
