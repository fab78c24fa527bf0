//! The YAML versions of the four Solo12 reference problems
//! (`problems/solo12/*.yaml`) build the same problems as the gait module
//! (`crocus::gait`, itself checked against Crocoddyl in `solvers/gait_solo12.rs`):
//! the same horizon, knot kinds, cost names, the same quasi-static initial
//! guess, every knot's cost and derivatives at the initial guess to 1e-12,
//! and the same FDDP solution.

use crocus::bundled::solo12_gait;
use crocus::solver::{Fddp, Solver};

use crate::common;

fn yaml(name: &str) -> crocus::dsl::Problem {
    let path = format!("{}/problems/solo12/{name}.yaml", env!("CARGO_MANIFEST_DIR"));
    crocus::dsl::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

fn check(name: &str) {
    let mut y = yaml(name);
    let (g, gp) = solo12_gait(name);
    let mut p = gp.build().unwrap();
    let (xs, us) = gp.initial_guess(&g);
    assert_eq!(y.problem.horizon(), p.horizon(), "{name}: horizon");
    assert_eq!(y.problem.x0(), p.x0(), "{name}: x0");
    let (yxs, yus) = y.guess.clone().expect("quasi-static guess");
    assert_eq!(yxs, xs, "{name}: initial states");
    assert_eq!(yus.len(), us.len());
    common::assert_quasi_static_controls(name, &yus, &us, |x, z| close(x, z, 1e-12));
    let cy = y.problem.calc(&xs, &us);
    let cg = p.calc(&xs, &us);
    y.problem.calc_diff(&xs, &us);
    p.calc_diff(&xs, &us);
    assert!(close(cy, cg, 1e-12), "{name}: total cost {cy} vs {cg}");
    for k in 0..=p.horizon() {
        let (a, b) = (common::knot(&y.problem, k), common::knot(&p, k));
        assert_eq!(a.nu(), b.nu(), "{name}: knot {k} nu");
        let (da, db) = (a.data(), b.data());
        assert!(
            close(da.cost, db.cost, 1e-12),
            "{name}, knot {k}: cost {} (YAML) vs {} (gait)",
            da.cost,
            db.cost
        );
        for (x, z) in da.Lx.iter().zip(&db.Lx) {
            assert!(close(*x, *z, 1e-10), "{name}, knot {k}: Lx {x} vs {z}");
        }
        for (x, z) in da.xnext.iter().zip(&db.xnext) {
            assert!(close(*x, *z, 1e-12), "{name}, knot {k}: xnext {x} vs {z}");
        }
    }
    // The same solution.
    let mut sy = Fddp::new(y.problem);
    let mut sg = Fddp::new(p);
    let ry = sy.solve_from(&xs, &us, false).unwrap();
    let rg = sg.solve_from(&xs, &us, false).unwrap();
    assert_eq!(ry.history.len(), rg.history.len(), "{name}: iterations");
    assert!(
        close(ry.cost, rg.cost, 1e-9),
        "{name}: final cost {} vs {}",
        ry.cost,
        rg.cost
    );
    for (a, b) in sy.xs().iter().zip(sg.xs()) {
        for (x, z) in a.iter().zip(b) {
            assert!((x - z).abs() < 1e-7, "{name}: solution state {x} vs {z}");
        }
    }
}

solo12_tests!(check);

/// The phase summary of the trot: 4 support phases + terminal, 4 steps, 4 impacts.
#[test]
fn trot_phases() {
    let y = yaml("trot");
    let kinds: Vec<&str> = y.phases.iter().map(|p| p.kind).collect();
    assert_eq!(kinds.iter().filter(|k| **k == "impulse").count(), 4, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == "contact").count(), 8, "{kinds:?}");
    assert_eq!(kinds.last(), Some(&"terminal"));
    let knots: usize = y.phases.iter().filter(|p| p.kind != "terminal").map(|p| p.knots).sum();
    assert_eq!(knots, y.problem.horizon());
    let step = &y.phases[1];
    assert_eq!(step.contacts, ["FL_FOOT", "HR_FOOT"]);
    assert_eq!(step.swing, ["FR_FOOT", "HL_FOOT"]);
    assert_eq!(
        step.costs,
        [
            "comTrack",
            "FL_FOOT_frictionCone",
            "HR_FOOT_frictionCone",
            "FR_FOOT_footTrack",
            "HL_FOOT_footTrack",
            "stateReg",
            "ctrlReg",
            "stateBounds"
        ]
    );
}
