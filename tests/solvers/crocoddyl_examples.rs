//! Crocoddyl's own example problems, written as problem files
//! (`problems/crocoddyl/*.yaml`), against Crocoddyl 3.2.1 solving them
//! (`tests/fixtures/crocoddyl_examples/`, from `tools/gen_crocoddyl_examples.py`):
//! the same x0 and horizon, the same impulse knots, the initial guess's
//! controls and every knot's cost at it to 1e-9, and FDDP's final cost to
//! 1e-6 with its iterations ±1.
//!
//! - `quadrupedal_gaits_fwddyn.py`: walking, trotting, pacing, bounding and
//!   jumping on ANYmal, and the same gaits on HyQ, each from the standing
//!   posture; and the example as written, the five gaits in a row from one
//!   builder, each from the last state of the previous solve (`*_chain`);
//! - `arm_manipulation_fwddyn.py` on Kinova, from the solver's cold start;
//!   and its Crocoddyl 1.x version on the Talos arm (DDP, with the rotors'
//!   armature), which stops at its 100 iterations in Crocoddyl as here.

use crocus::dsl::spec::SolverKind;
use crocus::solver::{Ddp, Fddp, Solver};
use serde_json::Value;

use crate::common;

use common::{json_num as num, json_nums as nums};

fn fixture(name: &str) -> Value {
    let path = format!(
        "{}/tests/fixtures/crocoddyl_examples/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn yaml_path(name: &str) -> String {
    format!("{}/problems/crocoddyl/{name}.yaml", env!("CARGO_MANIFEST_DIR"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// Checks the problem of `name.yaml` against its fixture, at the fixture's initial guess.
fn check_definition(name: &str, y: &mut crocus::dsl::Problem, r: &Value) {
    let p = &mut y.problem;
    let x0 = nums(&r["x0"]);
    assert_eq!(p.x0().len(), x0.len(), "{name}: nx");
    for (a, b) in p.x0().iter().zip(&x0) {
        assert!((a - b).abs() < 1e-15, "{name}: x0 {:?} vs Crocoddyl {x0:?}", p.x0());
    }
    let t = r["T"].as_u64().unwrap() as usize;
    assert_eq!(p.horizon(), t, "{name}: horizon");
    let knots = r["knots"].as_array().unwrap();
    for k in 0..t {
        // The arm's fixture lists its two distinct models (running, terminal).
        let kind = knots[k.min(knots.len() - 2)]["kind"].as_str().unwrap();
        assert_eq!(p.node(k).nu() == 0, kind == "impulse", "{name}: knot {k} is {kind}");
    }
    let us: Vec<Vec<f64>> = r["us_init"].as_array().unwrap().iter().map(nums).collect();
    let x_init = nums(&r["x_init"]);
    match &y.guess {
        Some((gxs, gus)) => {
            assert!(gxs.iter().all(|x| x == &x0), "{name}: the guess's states are x0");
            common::assert_quasi_static_controls(name, gus, &us, |a, b| close(a, b, 1e-9));
        }
        None => {
            // The cold start: the neutral state, zero controls.
            assert!(us.iter().flatten().all(|u| *u == 0.0));
            let zero = crocus::state::State::zero(p.node(0).state());
            for (a, b) in zero.iter().zip(&x_init) {
                assert!((a - b).abs() < 1e-15, "{name}: cold start {zero:?} vs {x_init:?}");
            }
        }
    }
    let xs = vec![x_init; t + 1];
    let total = p.calc(&xs, &us);
    let expected = nums(&r["knot_costs_at_init"]);
    assert_eq!(expected.len(), t + 1);
    for (k, e) in expected.iter().enumerate() {
        let got = common::knot(p, k).data().cost;
        assert!(close(got, *e, 1e-9), "{name}, knot {k}: cost {got} vs Crocoddyl {e}");
    }
    let initial = num(&r["initial_cost"]);
    assert!(close(total, initial, 1e-9), "{name}: total {total} vs {initial}");
    // The Talos arm: the next state from x0 at rest, zero torques (the armature's effect).
    if let Some(expected) = r.get("xnext_at_x0") {
        let zero_us: Vec<Vec<f64>> = us.iter().map(|u| vec![0.0; u.len()]).collect();
        p.calc(&vec![x0.clone(); t + 1], &zero_us);
        let got = &p.node(0).data().xnext;
        for (a, b) in got.iter().zip(nums(expected)) {
            assert!(
                (a - b).abs() < 1e-12,
                "{name}: next state {got:?} vs Crocoddyl {expected}"
            );
        }
    }
}

/// Solves `y` with its file's solver and settings from its initial guess;
/// the solver's name too.
fn solve(y: crocus::dsl::Problem) -> (crocus::solver::SolveReport, Vec<f64>, &'static str) {
    let guess = y.guess.clone();
    let options = y.solver_options();
    let mut s: Box<dyn Solver> = match y.solver.kind.value {
        SolverKind::Ddp => Box::new(Ddp::with_options(y.problem, options)),
        SolverKind::Fddp => Box::new(Fddp::with_options(y.problem, options)),
        other => panic!("{other:?}: not an example's solver"),
    };
    let report = match guess {
        Some((xs, us)) => s.solve_from(&xs, &us, false),
        None => s.solve(),
    }
    .unwrap();
    let last = s.xs().last().unwrap().clone();
    (report, last, s.name())
}

fn check(name: &str) {
    let r = fixture(name);
    let mut y = crocus::dsl::load(yaml_path(name)).unwrap_or_else(|e| panic!("{e}"));
    check_definition(name, &mut y, &r);
    let (report, _, solver) = solve(y);
    let reference = &r[solver];
    eprintln!(
        "{name}/{solver}: {} iterations (Crocoddyl {}), cost {} (Crocoddyl {})",
        report.iter + 1,
        reference["iterations"],
        report.cost,
        reference["final_cost"]
    );
    if reference["converged"].as_bool().unwrap() {
        common::assert_matches_crocoddyl(name, &report, reference);
    } else {
        // Both stop at the iteration limit, at the same cost and stop criterion.
        assert!(!report.converged(), "{name}: converged, where Crocoddyl did not");
        let iterations = reference["iterations"].as_u64().unwrap() as usize;
        assert_eq!(report.history.len(), iterations, "{name}: iterations");
        let (cost, stop) = (num(&reference["final_cost"]), num(&reference["stop"]));
        assert!(close(report.cost, cost, 1e-6), "{name}: cost {} vs {cost}", report.cost);
        assert!(close(report.stop, stop, 1e-4), "{name}: stop {} vs {stop}", report.stop);
    }
}

/// The examples as written: one builder for all the gaits (so only the
/// first walk starts with a half step: the builder's `firstStep` is spent by
/// then), each gait from the last state of the previous solve. The files are
/// the standalone ones with `x0` replaced by that state, the later gaits'
/// first steps made full ones, and (the biped's second walk) 2 support knots.
fn check_chain(robot: &str) {
    let chain = fixture(&format!("{robot}_chain"));
    let (posture, foot) = match robot {
        "anymal" => ("standing", "RF_FOOT"),
        "hyq" => ("standing", "rf_foot"),
        _ => ("half_sitting", "right_sole_link"),
    };
    let mut x: Option<Vec<f64>> = None;
    for (i, g) in chain["gaits"].as_array().unwrap().iter().enumerate() {
        let gait = g["gait"].as_str().unwrap();
        let name = format!("{robot}_{gait}");
        let mut text = std::fs::read_to_string(yaml_path(&name)).unwrap();
        if let Some(x) = &x {
            let expected = nums(&g["x0"]);
            for (a, b) in x.iter().zip(&expected) {
                assert!(
                    (a - b).abs() < 1e-6,
                    "{name}: chained x0 {x:?} vs Crocoddyl {expected:?}"
                );
            }
            let numbers: Vec<String> = x.iter().map(|v| format!("{v:?}")).collect();
            text = replace_once(
                &text,
                &format!("x0: {posture}"),
                &format!("x0: [{}]", numbers.join(", ")),
            );
        }
        match (robot, gait, i) {
            (_, "trotting" | "pacing", _) => text = replace_once(&text, "step: [0.075, 0, 0]", "step: [0.15, 0, 0]"),
            ("talos_legs", "walking", 2) => {
                text = replace_once(&text, "step: [0.3, 0, 0]", "step: [0.6, 0, 0]");
                text = replace_once(&text, "  support:\n    knots: 4", "  support:\n    knots: 2");
            }
            _ => {}
        }
        if gait == "jumping" && x.is_some() {
            // createJumpingProblem lowers the landed CoM target by the
            // right(-front) foot's height alone (its `df`), where the file's
            // `follow_feet` lowers it by the feet's mean height. From the
            // posture the feet's heights are equal; after other gaits they
            // are not, so here Crocoddyl's target is written out.
            let standalone = crocus::dsl::load(yaml_path(&name)).unwrap();
            let dz = -foot_height(standalone.model.as_ref().unwrap(), foot, x.as_deref().unwrap());
            text = replace_once(&text, "    com: follow_feet\n", "");
            assert!(text.contains("com: anchor"));
            text = text.replace("com: anchor", &format!("com: {{offset: [0, 0.3, {dz:?}]}}"));
        }
        let y = crocus::dsl::Document::from_text(yaml_path(&name), text)
            .and_then(|d| d.build())
            .unwrap_or_else(|e| panic!("{e}"));
        let (report, last, _) = solve(y);
        eprintln!(
            "{robot} chain, {gait}: {} iterations (Crocoddyl {}), cost {} (Crocoddyl {})",
            report.iter + 1,
            g["iterations"],
            report.cost,
            g["final_cost"]
        );
        common::assert_matches_crocoddyl(&format!("{robot} chain, {gait} ({i})"), &report, g);
        x = Some(last);
    }
}

/// The height of frame `foot` of `model` at `x`.
fn foot_height(model: &crocus::multibody::Model, foot: &str, x: &[f64]) -> f64 {
    use crocus::multibody::algorithms::{forward_kinematics, update_frame_placements};
    let mut data = crocus::multibody::Data::new(model);
    forward_kinematics(model, &mut data, &x[..model.nq]);
    update_frame_placements(model, &mut data);
    data.oMf[model.frame_id(foot).unwrap()].translation.z
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` once in the file");
    text.replacen(from, to, 1)
}

macro_rules! examples {
    ($($test:ident),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check(stringify!($test));
            }
        )*
    };
}

examples!(
    anymal_walking,
    anymal_trotting,
    anymal_pacing,
    anymal_bounding,
    anymal_jumping,
    hyq_walking,
    hyq_trotting,
    hyq_pacing,
    hyq_bounding,
    hyq_jumping,
    kinova_arm_manipulation,
    talos_arm_manipulation,
    talos_legs_walking,
    talos_legs_jumping,
);

#[test]
fn anymal_chain() {
    check_chain("anymal");
}

#[test]
fn hyq_chain() {
    check_chain("hyq");
}

#[test]
fn talos_legs_chain() {
    check_chain("talos_legs");
}
