//! Solo12 trotting: a multibody problem assembled from contact knots,
//! impulse knots and cost sums, solved by FDDP from Crocoddyl's quasi-static
//! initial guess; prints the feedback-gain norms of a few knots (the
//! impedance schedule the solver computes).
//!
//! `cargo run --release --example solo12_trot`

// ANCHOR: all
use std::sync::Arc;

use crocus::gait::QuadrupedGait;
use crocus::multibody::{from_urdf_file, srdf, RootJoint};
use crocus::solver::{Fddp, Solver};
use crocus::state::StateMultibody;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The robot, with a free-flyer base, and its standing posture from the SRDF.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots");
    let model = from_urdf_file(format!("{dir}/solo12.urdf"), RootJoint::FreeFlyer)?;
    let postures = srdf::read_postures(&model, format!("{dir}/solo12.srdf"))?;
    let mut x0 = postures
        .into_iter()
        .find(|(n, _)| n == "standing")
        .ok_or("no standing posture")?
        .1;
    x0.extend(vec![0.0; model.nv]);
    let state = Arc::new(StateMultibody::new(Arc::new(model)));

    // Gait knots as Crocoddyl's SimpleQuadrupedalGaitProblem builds them.
    let gait = QuadrupedGait::new(state, ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"], x0.clone())?;
    // 2 cycles, 15 cm steps, 10 cm high, 10 ms knots, 25 swing and 5 support knots per step.
    let trot = gait.trotting(&x0, 0.15, 0.10, 1e-2, 25, 5, 2)?;
    let (xs, us) = trot.initial_guess(&gait);

    let mut solver = Fddp::new(trot.build()?);
    let report = solver.solve_from(&xs, &us, false)?;
    println!(
        "FDDP: {:?} after {} iterations, cost {:.6}",
        report.status,
        report.iter + 1,
        report.cost
    );

    // The feedback gains u = ū − K (x ⊖ x̄): position part Kp = K[:, :nv], velocity part Kd = K[:, nv:].
    let nv = 18;
    for t in [0, 10, 20, 40, 70] {
        let k = &solver.K()[t];
        let norm = |c0: usize| {
            let mut s = 0.0;
            for r in 0..k.nrows() {
                for c in c0..c0 + nv {
                    s += k[(r, c)] * k[(r, c)];
                }
            }
            s.sqrt()
        };
        println!("knot {t:3}: |Kp| = {:9.2}, |Kd| = {:7.2}", norm(0), norm(nv));
    }
    assert!(report.converged());
    Ok(())
}
// ANCHOR_END: all
