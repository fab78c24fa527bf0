//! Finite-difference checks of the constraint Jacobians `Gx`, `Gu` as the
//! solvers see them: through the Euler integrator, at the knots of a Solo12
//! problem with exact friction cones, torque limits and joint limits, at
//! random states and controls.

use crate::common;

use crocus::problem::Node;

fn check_node(n: &mut dyn Node, x: &[f64], u: &[f64], what: &str) {
    n.calc(x, u);
    n.calc_diff(x, u);
    let d = n.data();
    let (ng, ndx, nu) = (d.g.len(), d.Gx.ncols(), d.Gu.ncols());
    assert!(ng > 0, "{what}: no constraints");
    let (gx, gu) = (d.Gx.clone(), d.Gu.clone());
    let h = 1e-6;
    let mut xp = vec![0.0; x.len()];
    let mut xm = vec![0.0; x.len()];
    let mut worst: f64 = 0.0;
    for j in 0..ndx + nu {
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        if j < ndx {
            let mut dx = vec![0.0; ndx];
            dx[j] = h;
            n.state().integrate(x, &dx, &mut xp);
            dx[j] = -h;
            n.state().integrate(x, &dx, &mut xm);
        } else {
            xp.copy_from_slice(x);
            xm.copy_from_slice(x);
            up[j - ndx] += h;
            um[j - ndx] -= h;
        }
        n.calc(&xp, &up);
        let gp = n.data().g.clone();
        n.calc(&xm, &um);
        let gm = n.data().g.clone();
        for i in 0..ng {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let an = if j < ndx { gx[(i, j)] } else { gu[(i, j - ndx)] };
            worst = worst.max((fd - an).abs() / (1.0 + fd.abs()));
        }
    }
    assert!(worst < 1e-5, "{what}: |G − finite differences| up to {worst:e}");
}

#[test]
fn constraint_jacobians_match_finite_differences() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/solo12/jump_constrained.yaml"
    ))
    .unwrap();
    // The exact cones and torque limits of the file, plus joint limits.
    let text = text.replace(
        "      - {name: torque, constraint: control_bounds, limit: 2.7}\n\nphases:",
        "      - {name: torque, constraint: control_bounds, limit: 2.7}\n      - {name: joints, constraint: joint_limits, velocity: true}\n\nphases:",
    );
    assert!(text.contains("joint_limits"));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/jump_constrained_fd.yaml");
    let mut p = crocus::dsl::Document::from_text(path, &text)
        .and_then(|d| d.build())
        .unwrap_or_else(|e| panic!("{e}"))
        .problem;
    let mut rng = common::rng(11);
    let x0 = p.x0().to_vec();
    let last = p.horizon() - 1;
    for t in [0, 15, last] {
        for _ in 0..3 {
            let n = p.node_mut(t);
            let mut x = vec![0.0; x0.len()];
            let dx = common::random_vec(&mut rng, n.state().ndx(), 0.1);
            n.state().integrate(&x0, &dx, &mut x);
            let u = common::random_vec(&mut rng, n.nu(), 1.0);
            check_node(n, &x, &u, &format!("knot {t}"));
        }
    }
}
