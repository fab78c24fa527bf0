//! The YAML problems of `problems/` (the Solo12 ones are checked in
//! `language/dsl_solo12.rs`): each loads, builds and converges with the solver its
//! file configures; `unicycle.yaml` and `lqr.yaml` are the bundled Rust
//! problems (`crocus::bundled`). `examples/point_mass.yaml` needs the model
//! that `examples/custom_model.rs` registers.

use crocus::dsl::spec::{Init, Recursion, SolverKind, WarmStart};
use crocus::multibody::algorithms::center_of_mass;
use crocus::multibody::Data;
use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances, KnotContacts};
use crocus::noise::{Channel, MeasurementForm, Noise};
use crocus::problem::ShootingProblem;
use crocus::solver::{BoxFddp, Ddp, Fddp, RiskSensitive, SolveReport, Solver};

fn path(name: &str) -> String {
    format!("{}/problems/{name}.yaml", env!("CARGO_MANIFEST_DIR"))
}

fn yaml(name: &str) -> crocus::dsl::Problem {
    crocus::dsl::load(path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Solves `p` as its file says: the solver, its settings and the initial guess.
fn solve(p: crocus::dsl::Problem) -> (Box<dyn Solver>, SolveReport) {
    let options = p.solver_options();
    let sqp = p.sqp_settings();
    let mut s: Box<dyn Solver> = match p.solver.kind.value {
        SolverKind::Sqp => Box::new(crocus::solver::Sqp::with_settings(p.problem, options, sqp)),
        SolverKind::Ddp => Box::new(Ddp::with_options(p.problem, options)),
        SolverKind::Fddp => Box::new(Fddp::with_options(p.problem, options)),
        SolverKind::BoxFddp => Box::new(BoxFddp::with_options(p.problem, options)),
        SolverKind::RiskSensitive => {
            let (s, report) = solve_risk(p);
            return (Box::new(s), report);
        }
    };
    let report = match &p.guess {
        Some((xs, us)) => s.solve_from(xs, us, false),
        None => s.solve(),
    }
    .unwrap_or_else(|e| panic!("{}: {e}", p.name));
    (s, report)
}

/// The risk-sensitive protocol of `crocus solve`: FDDP from the guess
/// (with `warm_start: fddp`), the noise evaluated at the start, the
/// risk-sensitive solver from there.
fn solve_risk(p: crocus::dsl::Problem) -> (RiskSensitive, SolveReport) {
    let options = p.solver_options();
    let plan = p.noise.expect("a noise section");
    let (xs, us) = p.guess.clone().expect("an initial guess");
    let (problem, (xs, us, feasible)) = match plan.warm_start() {
        WarmStart::Fddp => {
            let mut f = Fddp::with_options(p.problem, options.clone());
            let r = f.solve_from(&xs, &us, false).unwrap();
            let start = (f.xs().to_vec(), f.us().to_vec(), r.is_feasible);
            (f.into_problem(), start)
        }
        WarmStart::None => (p.problem, (xs, us, false)),
    };
    let noise = plan.noise(&xs).unwrap_or_else(|e| panic!("{}: {e}", p.name));
    let sigma = plan.sigma().expect("σ");
    let mut rs = RiskSensitive::with_options(problem, noise, sigma, options).unwrap();
    let report = rs
        .solve_from(&xs, &us, feasible)
        .unwrap_or_else(|e| panic!("{}: {e}", p.name));
    (rs, report)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// The YAML problem is the bundled one: the same shape, the same cost and
/// derivatives at the cold start, and the same DDP run.
fn same_as_bundled(name: &str, mut y: ShootingProblem, mut b: ShootingProblem) {
    assert_eq!(y.horizon(), b.horizon(), "{name}: horizon");
    assert_eq!(y.x0(), b.x0(), "{name}: x0");
    assert_eq!(
        (y.nx(), y.ndx(), y.nu_max()),
        (b.nx(), b.ndx(), b.nu_max()),
        "{name}: dimensions"
    );
    let (xs, us) = b.zero_trajectory();
    let (cy, cb) = (y.calc(&xs, &us), b.calc(&xs, &us));
    assert!(close(cy, cb, 1e-12), "{name}: cost at the cold start {cy} vs {cb}");
    y.calc_diff(&xs, &us);
    b.calc_diff(&xs, &us);
    for k in 0..=b.horizon() {
        let (p, q) = if k < b.horizon() {
            (y.node(k).data(), b.node(k).data())
        } else {
            (y.terminal().data(), b.terminal().data())
        };
        assert!(
            close(p.cost, q.cost, 1e-12),
            "{name}, knot {k}: cost {} vs {}",
            p.cost,
            q.cost
        );
        for (u, v) in p.Lx.iter().zip(&q.Lx).chain(p.Lu.iter().zip(&q.Lu)) {
            assert!(close(*u, *v, 1e-12), "{name}, knot {k}: gradient {u} vs {v}");
        }
    }
    let mut sy = Ddp::new(y);
    let mut sb = Ddp::new(b);
    let ry = sy.solve().unwrap();
    let rb = sb.solve().unwrap();
    assert!(ry.converged() && rb.converged(), "{name}: DDP converges");
    assert_eq!(ry.iter, rb.iter, "{name}: DDP iterations");
    assert_eq!(ry.history.len(), rb.history.len(), "{name}: DDP history");
    assert!(
        close(ry.cost, rb.cost, 1e-12),
        "{name}: DDP final cost {} vs {}",
        ry.cost,
        rb.cost
    );
    for (a, b) in sy.xs().iter().zip(sb.xs()) {
        for (x, z) in a.iter().zip(b) {
            assert!(close(*x, *z, 1e-12), "{name}: DDP solution {x} vs {z}");
        }
    }
}

#[test]
fn unicycle_is_the_bundled_unicycle() {
    let y = yaml("unicycle");
    assert_eq!(y.name, "unicycle");
    assert_eq!(y.solver.kind.value, SolverKind::Ddp);
    assert_eq!(y.solver.init.as_ref().map(|i| i.value), Some(Init::Cold));
    assert!(y.guess.is_none(), "cold start");
    same_as_bundled("unicycle", y.problem, crocus::bundled::unicycle());
}

#[test]
fn unicycle_converges() {
    let (s, r) = solve(yaml("unicycle"));
    assert!(r.converged(), "unicycle: {r:?}");
    let xt = s.xs().last().unwrap();
    assert!(
        xt.iter().all(|v| v.abs() < 0.1),
        "unicycle ends near the origin: {xt:?}"
    );
}

#[test]
fn lqr_is_the_bundled_lqr() {
    let y = yaml("lqr");
    assert!(y.guess.is_none(), "cold start");
    same_as_bundled("lqr", y.problem, crocus::bundled::lqr());
}

#[test]
fn lqr_converges() {
    let (_, r) = solve(yaml("lqr"));
    assert!(r.converged(), "lqr: {r:?}");
    assert!(r.iter <= 2, "an LQR takes one Newton step: {} iterations", r.iter);
}

#[test]
fn pendulum_swings_up() {
    let y = yaml("pendulum");
    let model = y.model.clone().expect("a multibody problem");
    assert_eq!((model.nq, model.nv), (1, 1), "one revolute joint on a fixed base");
    assert_eq!(y.problem.nu_max(), 1, "the hinge is actuated (full actuation)");
    assert_eq!(y.problem.horizon(), 100);
    assert_eq!(y.phases.len(), 2, "the swing-up and the terminal knot");
    assert_eq!(y.phases[0].costs, ["upright", "effort", "torque_limit"]);
    let (xs, us) = y.guess.clone().expect("quasi-static guess");
    assert!(xs.iter().all(|x| x == &[0.0, 0.0]), "x0 at every knot");
    assert!(
        us.iter().all(|u| u.len() == 1 && u[0].abs() < 1e-12),
        "hanging: no torque"
    );
    let (s, r) = solve(y);
    assert!(r.converged(), "pendulum: {r:?}");
    assert!(r.iter < 60, "pendulum: {} iterations", r.iter);
    let xt = s.xs().last().unwrap();
    assert!(
        (xt[0] - std::f64::consts::PI).abs() < 0.02 && xt[1].abs() < 0.1,
        "upright at rest: {xt:?}"
    );
    let peak = s.us().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    assert!(peak < 1.05, "the torque stays within ±1 N m: {peak}");
    // With the torque below m g L / 2, the pendulum has to swing: it goes
    // the other way before it goes up.
    let (lo, hi) = s
        .xs()
        .iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), x| (lo.min(x[0]), hi.max(x[0])));
    assert!(
        lo < -0.2 || hi > std::f64::consts::PI + 0.2,
        "a swing: q in [{lo}, {hi}]"
    );
}

/// The example's model, registry and problem file.
#[allow(dead_code)]
#[path = "../../examples/custom_model.rs"]
mod custom_model;

/// Writing a custom action model takes at most 40 lines: the model of
/// `examples/custom_model.rs` (between its `ANCHOR: model` markers, the part
/// the book shows), with the trait's default terminal methods.
#[test]
fn the_custom_model_example_is_at_most_40_lines() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/custom_model.rs")).unwrap();
    let start = text.find("// ANCHOR: model\n").expect("the model's start marker");
    let end = text.find("// ANCHOR_END: model").expect("the model's end marker");
    let body = &text[start..end];
    let lines = body.lines().count() - 1;
    assert!(body.contains("impl ActionModel for PointMass"), "{body}");
    assert!(lines <= 40, "the custom model takes {lines} lines");
    // And it is a whole model: the solver runs on it (the example's main).
    let model = custom_model::PointMass {
        state: crocus::state::StateVector::new(2),
        mass: 2.0,
        dt: 0.05,
        target: 1.0,
        weights: [1.0, 0.0, 0.01],
    };
    assert!(custom_model::numdiff_error(&model, &[0.3, -0.2], &[0.7]) < 1e-6);
}

#[test]
fn point_mass_needs_its_registration() {
    let path = path("examples/point_mass");
    let e = match crocus::dsl::load(&path) {
        Ok(_) => panic!("point_mass is not a built-in model"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("no model named 'point_mass'"), "{e}");
    assert!(
        e.contains("unicycle, lqr, linear, cartpole"),
        "the registered models are listed: {e}"
    );
    let p = crocus::dsl::load_with(&path, &custom_model::registry()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.problem.horizon(), 40);
    let (s, r) = solve(p);
    assert!(r.converged(), "point_mass: {r:?}");
    let xt = s.xs().last().unwrap();
    assert!(
        (xt[0] - 1.0).abs() < 0.05 && xt[1].abs() < 0.05,
        "at rest at the target: {xt:?}"
    );
}

#[test]
fn point_mass_parameters_are_checked_where_written() {
    let registry = custom_model::registry();
    let cases = [
        ("mass: -2, target: 1", "4:37", "mass: -2 must be positive"),
        ("mass: 2", "4:12", "the key 'target' is missing"),
        ("mass: 2, target: 1, weigths: {}", "4:51", "did you mean 'weights'?"),
        (
            "mass: 2, target: 1, weights: {control: 0}",
            "4:70",
            "the control weight must be positive",
        ),
        ("mass: 2, target: 1, weights: {position: -1}", "4:71", "-1 is negative"),
    ];
    for (params, at, message) in cases {
        let text = format!("x0: [0, 0]\nphases:\n  - knots: 40\n    model: {{type: point_mass, {params}}}\n");
        let e = match crocus::dsl::Document::from_text("p.yaml", text).and_then(|d| d.build_with(&registry)) {
            Ok(_) => panic!("{params}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(&format!("p.yaml:{at}:")) && e.contains(message),
            "{params}: {e}"
        );
    }
}

/// Every YAML problem of `problems/` is tested (here or where the list says).
#[test]
fn every_problem_is_tested() {
    let dir = format!("{}/problems", env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    for sub in ["", "/crocoddyl", "/examples", "/solo12"] {
        for e in std::fs::read_dir(format!("{dir}{sub}")).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "yaml") {
                found.push(p.strip_prefix(&dir).unwrap().display().to_string());
            }
        }
    }
    found.sort();
    assert_eq!(
        found,
        [
            "crocoddyl/anymal_bounding.yaml",         // solvers/crocoddyl_examples.rs
            "crocoddyl/anymal_jumping.yaml",          // solvers/crocoddyl_examples.rs
            "crocoddyl/anymal_pacing.yaml",           // solvers/crocoddyl_examples.rs
            "crocoddyl/anymal_trotting.yaml",         // solvers/crocoddyl_examples.rs
            "crocoddyl/anymal_walking.yaml",          // solvers/crocoddyl_examples.rs
            "crocoddyl/hyq_bounding.yaml",            // solvers/crocoddyl_examples.rs
            "crocoddyl/hyq_jumping.yaml",             // solvers/crocoddyl_examples.rs
            "crocoddyl/hyq_pacing.yaml",              // solvers/crocoddyl_examples.rs
            "crocoddyl/hyq_trotting.yaml",            // solvers/crocoddyl_examples.rs
            "crocoddyl/hyq_walking.yaml",             // solvers/crocoddyl_examples.rs
            "crocoddyl/kinova_arm_manipulation.yaml", // solvers/crocoddyl_examples.rs
            "crocoddyl/talos_arm_manipulation.yaml",  // solvers/crocoddyl_examples.rs
            "crocoddyl/talos_legs_jumping.yaml",      // solvers/crocoddyl_examples.rs
            "crocoddyl/talos_legs_walking.yaml",      // solvers/crocoddyl_examples.rs
            "examples/point_mass.yaml",
            "linear_gaussian.yaml", // here
            "lqr.yaml",
            "pendulum.yaml",
            "solo12/jump.yaml",             // dsl_solo12.rs
            "solo12/jump_constrained.yaml", // sqp_solo12.rs
            "solo12/jump_csqp.yaml",        // sqp_csqp.rs
            "solo12/jump_flight.yaml",      // experiment_jump.rs
            "solo12/single_step.yaml",      // sim_playback.rs
            "solo12/swing.yaml",            // dsl_solo12.rs
            "solo12/swing_ral2021.yaml",    // cli.rs
            "solo12/swing_risk.yaml",       // here
            "solo12/trot.yaml",             // dsl_solo12.rs
            "solo12/trot_3s.yaml",          // experiment_trot.rs
            "solo12/trot_constrained.yaml", // sqp_solo12.rs
            "solo12/trot_long.yaml",        // here
            "solo12/trot_stock.yaml",       // dsl_solo12.rs
            "solo12/trot_tracking.yaml",    // here and sim_playback.rs
            "unicycle.yaml",
        ]
    );
}

/// `linear_gaussian.yaml`: a linear-Gaussian study as a file (linear knots
/// varying by phase, explicit noise matrices, the position measured only).
/// Whittle's controller from it converges in one full step (two passes),
/// its objective equals the exact evaluation of its policy, and its gains
/// differ from DDP's in the stiff window at first order in σ.
#[test]
fn the_bundled_linear_gaussian_study_is_whittles() {
    let p = yaml("linear_gaussian");
    let plan = p.noise.as_ref().expect("a noise section");
    assert_eq!(plan.recursion(), Recursion::Whittle);
    let sigma = plan.sigma().expect("σ");
    let horizon = p.problem.horizon();
    let (xs, _) = p.problem.zero_trajectory();
    let noise = plan.noise(&xs[..horizon]).unwrap();
    let mut ddp = Ddp::new(yaml("linear_gaussian").problem);
    ddp.solve().unwrap();
    // Without the regularisation floor (μ = 1e-9 on Quu moves the gains,
    // and the closed form's Woodbury step, at O(μ)).
    let options = crocus::solver::SolverOptions {
        reg_init: Some(0.0),
        reg_min: 0.0,
        ..Default::default()
    };
    let mut w = crocus::solver::RiskSensitiveWhittle::with_options(p.problem, noise, sigma, options).unwrap();
    let report = w.solve().unwrap();
    assert!(report.converged() && report.iter <= 2, "{report:?}");
    w.calc_diff();
    w.backward_pass().unwrap();
    let policy = w.policy();
    let ev = w.evaluate_policy(&policy.xs, &policy.us, &policy.gains).unwrap();
    let j = w.objective();
    assert!((ev.objective - j).abs() <= 1e-12 * (1.0 + j.abs()), "{j} vs {ev:?}");
    // In the window (knots 8–11) the velocity gain moves, and not by rounding.
    let moved: f64 = (8..12)
        .map(|t| (policy.gains[t][(0, 1)] - ddp.K()[t][(0, 1)]).abs())
        .sum();
    assert!(moved > 1e-3, "{moved}");
}

/// `solo12/trot_long.yaml`: a 3 s trot written with `repeat:` — 300 contact
/// knots, 14 contact switches (7 lift-offs, 7 touch-downs, each with its
/// impulse knot) — converges, and its CoM follows the feet.
#[test]
fn long_trot_has_14_switches_and_converges() {
    let y = yaml("solo12/trot_long");
    let contact: usize = y.phases.iter().filter(|p| p.kind == "contact").map(|p| p.knots).sum();
    let impulses = y.phases.iter().filter(|p| p.kind == "impulse").count();
    assert_eq!((contact, impulses), (300, 7));
    assert_eq!(y.problem.horizon(), 307);
    // Contact switches: changes of the contact set between consecutive
    // contact phases.
    let sets: Vec<&Vec<String>> = y
        .phases
        .iter()
        .filter(|p| p.kind == "contact")
        .map(|p| &p.contacts)
        .collect();
    let switches: usize = sets
        .windows(2)
        .map(|w| {
            w[0].iter().filter(|f| !w[1].contains(f)).count().min(1)
                + w[1].iter().filter(|f| !w[0].contains(f)).count().min(1)
        })
        .sum();
    assert_eq!(switches, 14, "{sets:?}");
    // Touch-down knots of the steps.
    let touchdowns: Vec<usize> = y
        .phases
        .iter()
        .filter(|p| p.swing.len() == 2)
        .map(|p| p.first + p.knots)
        .collect();
    assert_eq!(touchdowns.len(), 7);
    let model = y.model.clone().unwrap();
    let mut data = Data::new(&model);
    let mut com = |x: &[f64]| center_of_mass(&model, &mut data, &x[..model.nq]);
    let (s, r) = solve(y);
    assert!(r.converged(), "trot_long: {r:?}");
    // Over the last gait cycle (two steps) the CoM targets advance by
    // 0.15 m: half of each step (two of the four feet move 0.15 m); the
    // CoM follows them within millimetres (observed 3 mm).
    let advance = com(&s.xs()[touchdowns[6]]) - com(&s.xs()[touchdowns[4]]);
    assert!(
        (advance.x - 0.15).abs() < 5e-3 && advance.y.abs() < 5e-3 && advance.z.abs() < 5e-3,
        "over the last cycle the CoM moved by {advance:?}, its targets by [0.15, 0, 0]"
    );
}

/// The contact plan of a built problem, as `tests/solvers/risk_solo12.rs` writes it
/// by hand: per running knot the frames in contact (impulse knots: their
/// frames) and those swinging.
fn plan(p: &crocus::dsl::Problem) -> Vec<KnotContacts> {
    let model = p.model.as_ref().unwrap();
    let ids = |names: &[String]| names.iter().map(|n| model.frame_id(n).unwrap()).collect::<Vec<_>>();
    let mut plan = vec![];
    for ph in p.phases.iter().filter(|ph| ph.kind != "terminal") {
        for _ in 0..ph.knots {
            plan.push(KnotContacts {
                stance: ids(&ph.contacts),
                swing: ids(&ph.swing),
            });
        }
    }
    plan
}

/// `solo12/swing_risk.yaml` is `swing.yaml` with the risk-sensitive solver,
/// and its `solver.noise` section builds exactly the noise that
/// `tests/solvers/risk_solo12.rs` builds by hand: Ω = 1e-6·I, the full state
/// measured with Γ_fs = 5e-3·I in the predictor form, the Contact model
/// with the paper's foot variances on the landing window from the apex to 4
/// knots after touchdown; the same channels and measurements at every knot,
/// at the initial guess and along FDDP's solution.
#[test]
fn swing_risk_noise_is_the_hand_built_noise() {
    let p = yaml("solo12/swing_risk");
    let swing = yaml("solo12/swing");
    assert_eq!(p.phases, swing.phases);
    assert_eq!(p.solver.kind.value, SolverKind::RiskSensitive);
    let plan_noise = p.noise.as_ref().expect("a noise section");
    assert_eq!(plan_noise.sigma(), Some(1e-3));
    assert_eq!(plan_noise.warm_start(), WarmStart::Fddp);
    assert_eq!(plan_noise.form(), Some(MeasurementForm::Predictor));
    assert_eq!(
        plan_noise.contact_model(),
        Some(ContactModel::Contact(FootVariances::paper()))
    );
    let schedule = landing_window(&plan(&swing), 4);
    assert_eq!(plan_noise.schedule(), Some(schedule.as_slice()));
    let fl = p.model.as_ref().unwrap().frame_id("FL_FOOT").unwrap();
    // The swing is knots 5..55: from its apex (30) to 4 knots after touchdown (55..59).
    let on: Vec<usize> = (0..schedule.len()).filter(|&t| schedule[t].swing == [fl]).collect();
    assert_eq!(on, (30..59).collect::<Vec<_>>());

    let (horizon, ndx) = (p.problem.horizon(), p.problem.ndx());
    let model = p.model.clone().unwrap();
    let by_hand = |xs: &[Vec<f64>]| -> Noise {
        let full = Channel::isotropic("Γ_fs", ndx, 5e-3).unwrap();
        let ms = ContactNoise::new(full, ContactModel::Contact(FootVariances::paper()))
            .measurements(&model, &xs[..horizon], &schedule)
            .unwrap();
        Noise {
            process: vec![Channel::isotropic("Ω", ndx, 1e-6).unwrap(); horizon],
            measurement: Some((MeasurementForm::Predictor, ms)),
            initial: Channel::none(ndx),
        }
    };
    let (xs0, us0) = p.guess.clone().unwrap();
    let mut fddp = Fddp::new(swing.problem);
    assert!(fddp.solve_from(&xs0, &us0, false).unwrap().converged());
    for (what, xs) in [("the guess", xs0.as_slice()), ("FDDP's solution", fddp.xs())] {
        let yaml = plan_noise.noise(xs).unwrap();
        let hand = by_hand(xs);
        assert_eq!(yaml.process, hand.process, "{what}: process noise");
        assert_eq!(yaml.initial, hand.initial, "{what}: initial covariance");
        let (Some((fy, my)), Some((fh, mh))) = (&yaml.measurement, &hand.measurement) else {
            panic!("{what}: no measurement");
        };
        assert_eq!(fy, fh);
        assert_eq!(my.len(), horizon);
        for t in 0..horizon {
            assert_eq!(my[t], mh[t], "{what}: measurement of knot {t}");
        }
        // The contact term is there on the window only.
        assert_eq!(my[40].noise.sources(), ndx + 6, "{what}");
        assert_eq!(my[10].noise.sources(), ndx, "{what}");
    }
}

/// `solo12/swing_risk.yaml` converges as `crocus solve` runs it (FDDP, then
/// the risk-sensitive solver from FDDP's solution) to a stationary point of
/// the risk-sensitive model, with a finite objective above the cost.
#[test]
fn swing_risk_converges() {
    let (rs, report) = solve_risk(yaml("solo12/swing_risk"));
    assert!(report.converged(), "{report:?}");
    assert_eq!(rs.sigma(), 1e-3);
    assert!(
        rs.objective().is_finite() && rs.objective() > report.cost,
        "{}",
        rs.objective()
    );
    assert_eq!(rs.covariances().len(), 62);
    assert_eq!(rs.filter_gains().len(), 61);
}

/// `reference: {trajectory: FILE}`: a state cost tracks a planned reference
/// knot by knot (here the plan file, planned when the problem is built, and
/// the `reference.json` that `crocus plan` writes give the same problem);
/// a missing file or a reference of another robot is a located error.
#[test]
fn state_costs_track_a_planned_reference_knot_by_knot() {
    use crocus::dsl::reference::Reference;
    use crocus::plan::kinodynamic;
    let root = env!("CARGO_MANIFEST_DIR");
    let pf = crocus::dsl::plan_file::read_plan(format!("{root}/problems/plans/solo12_trot.yaml")).unwrap();
    let kd = kinodynamic(&pf.problem, &pf.robot, &pf.q0, &pf.settings).unwrap();
    let r = Reference::from_plan(&pf.problem.plan, &kd);
    let p = yaml("solo12/trot_tracking");
    assert_eq!(p.problem.horizon(), 300);
    assert_eq!(p.problem.x0(), r.state(0).as_slice());
    // At knot k the tracking cost vanishes on the reference's state, and
    // moving the base 1 cm up adds exactly its quadratic cost.
    let mut problem = p.problem;
    let k = 137;
    let node = problem.node_mut(k);
    let u = vec![0.0; node.nu()];
    node.calc(&r.state(k), &u);
    let on = node.data().cost;
    let mut off = r.state(k);
    off[2] += 0.01;
    node.calc(&off, &u);
    // ½ · 1e5 · 0.1 · (1 cm)², times dt = 0.01 (Euler's running cost).
    let want = 0.5 * 1e5 * 0.1 * 1e-4 * 0.01;
    assert!(
        (node.data().cost - on - want).abs() < 1e-3 * want,
        "{} vs {on}",
        node.data().cost
    );
    // Errors point at the line.
    let dir = std::env::temp_dir().join(format!("crocus-trajectory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(path("solo12/trot_tracking"))
        .unwrap()
        .replace("../robots/", &format!("{root}/problems/robots/"))
        .replace("../plans/", &format!("{root}/problems/plans/"));
    let bad = text.replacen(
        &format!("reference: {{trajectory: {root}/problems/plans/solo12_trot.yaml}}"),
        "reference: {trajectory: missing.json}",
        1,
    );
    assert_ne!(bad, text);
    let f = dir.join("bad.yaml");
    std::fs::write(&f, bad).unwrap();
    let Err(e) = crocus::dsl::load(&f) else {
        panic!("a missing trajectory file is an error")
    };
    assert!(e.position.is_some() && e.message.contains("missing.json"), "{e}");
    // A problem longer than its reference.
    let long = text.replacen("terminal:", "  - {use: support, knots: 19}\nterminal:", 1);
    assert_ne!(long, text);
    std::fs::write(&f, long).unwrap();
    let Err(e) = crocus::dsl::load(&f) else {
        panic!("a problem longer than its reference is an error")
    };
    assert!(
        e.position.is_some() && e.message.contains("beyond the trajectory's 300 knots"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `schedule: {trajectory: FILE}` (the bundled `trot_tracking.yaml`) makes
/// the phases the file used to list by hand (one per run of knots with the
/// same feet down, the lifted feet as swing frames): the same knots,
/// contacts and costs, so the same solution to the bit; the `*_ANKLE`
/// frames, which in this URDF are the `*_FOOT` points, give the same
/// problem too. A schedule in the terminal phase, a reference of another
/// knot duration and a missing reference are located errors.
#[test]
fn a_schedule_phase_takes_the_contacts_of_its_reference() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("crocus-schedule-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(path("solo12/trot_tracking"))
        .unwrap()
        .replace("../robots/", &format!("{root}/problems/robots/"))
        .replace("../plans/", &format!("{root}/problems/plans/"));
    let schedule_start = text.find("phases:\n").unwrap();
    let schedule_end = text.find("terminal:").unwrap();
    // The swings [26,50) [61,85) [96,120) [131,155) [166,190) [201,224)
    // [235,259), FR+HL first, written out.
    let mut listed = String::from("  fl_hr:\n    contacts: [FL_FOOT, HR_FOOT]\n    swing: {frames: [FR_FOOT, HL_FOOT]}\n    costs: [stateTrack, frictionCone, ctrlReg]\n  fr_hl:\n    contacts: [FR_FOOT, HL_FOOT]\n    swing: {frames: [FL_FOOT, HR_FOOT]}\n    costs: [stateTrack, frictionCone, ctrlReg]\nphases:\n");
    let swings = [
        (26, 50),
        (61, 85),
        (96, 120),
        (131, 155),
        (166, 190),
        (201, 224),
        (235, 259),
    ];
    let mut t = 0;
    for (i, (a, b)) in swings.iter().enumerate() {
        listed += &format!("  - {{use: support, knots: {}}}\n", a - t);
        listed += &format!(
            "  - {{use: {}, knots: {}}}\n",
            if i % 2 == 0 { "fl_hr" } else { "fr_hl" },
            b - a
        );
        t = *b;
    }
    listed += &format!("  - {{use: support, knots: {}}}\n", 300 - t);
    let by_hand = format!("{}{listed}{}", &text[..schedule_start], &text[schedule_end..]);
    let load = |name: &str, text: &str| {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        crocus::dsl::load(&f)
    };
    let scheduled = load("scheduled.yaml", &text).unwrap();
    let listed = load("listed.yaml", &by_hand).unwrap();
    let ankles = load("ankles.yaml", &by_hand.replace("_FOOT", "_ANKLE")).unwrap();
    assert_eq!(scheduled.phases.len(), 16);
    assert_eq!(scheduled.phases[1].name, "trot: swing FR_FOOT HL_FOOT");
    for p in [&listed, &ankles] {
        assert_eq!(p.phases.len(), scheduled.phases.len());
        for (a, b) in scheduled.phases.iter().zip(&p.phases) {
            assert_eq!((a.first, a.knots), (b.first, b.knots));
        }
    }
    for (a, b) in scheduled.phases.iter().zip(&listed.phases) {
        assert_eq!(
            (&a.contacts, &a.swing, &a.costs),
            (&b.contacts, &b.swing, &b.costs),
            "{}",
            a.name
        );
    }
    let solution = |p: crocus::dsl::Problem| {
        let (s, r) = solve(p);
        (s.xs().to_vec(), s.us().to_vec(), r.cost)
    };
    let want = solution(scheduled);
    assert_eq!(solution(listed), want, "the listed phases");
    assert_eq!(solution(ankles), want, "the ankle frames");
    // Errors point at the line.
    let cases = [
        (
            text.replacen(
                "terminal: {use: support, costs: [stateTrack]}",
                &format!("terminal: {{schedule: {{trajectory: {root}/problems/plans/solo12_trot.yaml}}}}"),
                1,
            ),
            "the terminal knot cannot be a schedule",
        ),
        (
            text.replacen("dt: 0.01", "dt: 0.02", 1),
            "the reference's knots last 0.01 s, the problem's dt is 0.02 s",
        ),
        (
            text.replacen(
                &format!("schedule: {{trajectory: {root}/problems/plans/solo12_trot.yaml}}"),
                "schedule: {trajectory: nowhere.json}",
                1,
            ),
            "nowhere.json",
        ),
        (
            text.replacen("schedule: {trajectory:", "schedule: {trajectroy:", 1),
            "did you mean 'trajectory'?",
        ),
    ];
    for (bad, want) in cases {
        assert_ne!(bad, text, "{want}");
        let Err(e) = load("bad.yaml", &bad) else {
            panic!("expected an error with `{want}`")
        };
        assert!(e.position.is_some() && e.message.contains(want), "{want}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `model: {type: linear, A, B, f, Q, R, N, q, r}`: explicit time-varying
/// linear-quadratic knots (three phases of different matrices, a terminal
/// `Q`, `q`) are the problem built in Rust from the same matrices
/// (`crocus::action::toy::Lqr`): the same cost, derivatives and DDP run.
/// Wrong shapes and unknown keys are located errors.
#[test]
fn a_linear_model_is_its_matrices() {
    use crocus::action::toy::{Lqr, QuadraticCost};
    use crocus::linalg::Mat;
    use std::sync::Arc;
    let (n, m) = (3, 2);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 2000) as f64 / 1000.0 - 1.0
    };
    let rows = |a: &Mat<f64>| {
        let r: Vec<String> = (0..a.nrows())
            .map(|i| {
                format!(
                    "[{}]",
                    (0..a.ncols())
                        .map(|j| format!("{:?}", a[(i, j)]))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        format!("[{}]", r.join(", "))
    };
    let list = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ")
        )
    };
    let mut yaml = String::from("name: linear-test\nx0: [0.5, -0.2, 0.1]\nphases:\n");
    let mut running: Vec<Arc<Lqr>> = Vec::new();
    for knots in [3, 2, 4] {
        let a = Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 } + 0.1 * rnd());
        let b = Mat::from_fn(n, m, |_, _| 0.5 * rnd());
        let f: Vec<f64> = (0..n).map(|_| 0.1 * rnd()).collect();
        let g = Mat::from_fn(n, n, |_, _| rnd());
        let q = Mat::from_fn(n, n, |i, j| {
            (0..n).map(|k| g[(i, k)] * g[(j, k)]).sum::<f64>() + if i == j { 0.1 } else { 0.0 }
        });
        let r = Mat::from_fn(m, m, |i, j| if i == j { 0.5 + 0.1 * rnd().abs() } else { 0.0 });
        let nn = Mat::from_fn(n, m, |_, _| 0.05 * rnd());
        let ql: Vec<f64> = (0..n).map(|_| 0.2 * rnd()).collect();
        let rl: Vec<f64> = (0..m).map(|_| 0.2 * rnd()).collect();
        yaml +=
            &format!(
            "  - knots: {knots}\n    model: {{type: linear, A: {}, B: {}, f: {}, Q: {}, R: {}, N: {}, q: {}, r: {}}}\n",
            rows(&a), rows(&b), list(&f), rows(&q), rows(&r), rows(&nn), list(&ql), list(&rl)
        );
        let cost = QuadraticCost::new(q, r, nn, ql, rl).unwrap();
        let model = Arc::new(Lqr::new(a, b, f, cost).unwrap());
        running.extend(std::iter::repeat_n(model, knots));
    }
    let qt = Mat::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.1 });
    let qtl = vec![0.3, -0.1, 0.2];
    yaml += &format!(
        "terminal:\n  model: {{type: linear, Q: {}, q: {}}}\nsolver: {{kind: ddp}}\n",
        rows(&qt),
        list(&qtl)
    );
    let cost = QuadraticCost::new(qt, Mat::zeros(0, 0), Mat::zeros(n, 0), qtl, Vec::new()).unwrap();
    let terminal = Arc::new(Lqr::new(Mat::identity(n, n), Mat::zeros(n, 0), vec![0.0; n], cost).unwrap());
    let rust = ShootingProblem::new(vec![0.5, -0.2, 0.1], running, terminal).unwrap();
    let dir = std::env::temp_dir().join(format!("crocus-linear-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("linear.yaml");
    std::fs::write(&file, &yaml).unwrap();
    let p = crocus::dsl::load(&file).unwrap_or_else(|e| panic!("{e}\n{yaml}"));
    assert_eq!(p.problem.horizon(), 9);
    same_as_bundled("linear", p.problem, rust);
    // Errors point at the key.
    let cases = [
        (
            "B: [[",
            "B: [[9.0], [",
            "model 'linear'.B[1]: 2 numbers, but row 0 has 1",
        ),
        ("type: linear, A:", "type: linear, Z: 1, A:", "unknown key 'Z'"),
        (
            "terminal:\n  model: {type: linear, Q:",
            "terminal:\n  model: {type: linear, R:",
            "unknown key 'R'",
        ),
    ];
    assert_located_errors(&file, &yaml, &cases);
    std::fs::remove_dir_all(&dir).ok();
}

/// A linear-Gaussian study as a YAML file: `linear` knots and the noise
/// written as matrices (a process covariance, `measurement: {jacobian,
/// covariance}` of two measured rows, an initial covariance) give the
/// risk-sensitive solve of the same problem and `Noise` built in Rust, to
/// the bit. Bad matrices are located errors.
#[test]
fn a_linear_gaussian_study_is_a_yaml_file() {
    use crocus::action::toy::{Lqr, QuadraticCost};
    use crocus::linalg::Mat;
    use crocus::noise::Measurement;
    use std::sync::Arc;
    let a = Mat::from_fn(3, 3, |i, j| {
        if i == j {
            1.0
        } else if j == i + 1 {
            0.1
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(3, 1, |i, _| [0.0, 0.05, 0.1][i]);
    let q = Mat::from_fn(3, 3, |i, j| if i == j { [1.0, 0.5, 0.1][i] } else { 0.0 });
    let r = Mat::from_fn(1, 1, |_, _| 0.1);
    let om = Mat::from_fn(3, 3, |i, j| if i == j { 1e-3 } else { 2e-4 });
    let f = Mat::from_fn(2, 3, |i, j| [[1.0, 0.0, 0.0], [0.0, 1.0, 0.5]][i][j]);
    let ga = Mat::from_fn(2, 2, |i, j| if i == j { 4e-3 } else { 1e-3 });
    let p0 = Mat::from_fn(3, 3, |i, j| if i == j { 1e-2 } else { 0.0 });
    let yaml = "name: linear-gaussian\nx0: [1.0, 0.0, 0.0]\nphases:\n  - knots: 8\n    model: {type: linear, A: [[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 1.0]], B: [[0.0], [0.05], [0.1]], Q: [[1.0, 0, 0], [0, 0.5, 0], [0, 0, 0.1]], R: [[0.1]]}\nterminal:\n  model: {type: linear, Q: [[1.0, 0, 0], [0, 0.5, 0], [0, 0, 0.1]]}\nsolver:\n  kind: risk_sensitive\n  sigma: 0.5\n  warm_start: none\n  noise:\n    process: [[1.0e-3, 2.0e-4, 2.0e-4], [2.0e-4, 1.0e-3, 2.0e-4], [2.0e-4, 2.0e-4, 1.0e-3]]\n    measurement: {form: filtered, jacobian: [[1, 0, 0], [0, 1, 0.5]], covariance: [[4.0e-3, 1.0e-3], [1.0e-3, 4.0e-3]]}\n    initial: [[1.0e-2, 0, 0], [0, 1.0e-2, 0], [0, 0, 1.0e-2]]\n";
    let dir = std::env::temp_dir().join(format!("crocus-linear-gaussian-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("study.yaml");
    std::fs::write(&file, yaml).unwrap();
    let p = crocus::dsl::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let horizon = p.problem.horizon();
    let (xs, us) = p.problem.zero_trajectory();
    let noise = p.noise.as_ref().unwrap().noise(&xs[..horizon]).unwrap();
    let mut from_file = RiskSensitive::new(p.problem, noise, 0.5).unwrap();
    // The same in Rust.
    let cost = QuadraticCost::new(q.clone(), r, Mat::zeros(3, 1), vec![0.0; 3], vec![0.0]).unwrap();
    let model = Arc::new(Lqr::new(a, b, vec![0.0; 3], cost).unwrap());
    let tcost = QuadraticCost::new(q, Mat::zeros(0, 0), Mat::zeros(3, 0), vec![0.0; 3], Vec::new()).unwrap();
    let terminal = Arc::new(Lqr::new(Mat::identity(3, 3), Mat::zeros(3, 0), vec![0.0; 3], tcost).unwrap());
    let problem = ShootingProblem::new(vec![1.0, 0.0, 0.0], vec![model; 8], terminal).unwrap();
    let m = Measurement::new(f, Channel::covariance("Γ", &ga).unwrap()).unwrap();
    let noise = Noise {
        process: vec![Channel::covariance("Ω", &om).unwrap(); 8],
        measurement: Some((MeasurementForm::Filtered, vec![m; 8])),
        initial: Channel::covariance("P₀", &p0).unwrap(),
    };
    let mut in_rust = RiskSensitive::new(problem, noise, 0.5).unwrap();
    let ra = from_file.solve_from(&xs, &us, false).unwrap();
    let rb = in_rust.solve_from(&xs, &us, false).unwrap();
    assert!(ra.converged(), "{ra:?}");
    assert_eq!(ra.cost, rb.cost);
    assert_eq!(from_file.objective(), in_rust.objective());
    assert_eq!(from_file.K(), in_rust.K());
    // Errors point at the matrix.
    let cases = [
        (
            "[2.0e-4, 1.0e-3, 2.0e-4]",
            "[2.0e-4, 1.0e-3, 9.0e-4]",
            "solver.noise.process: a covariance must be symmetric",
        ),
        (
            "jacobian: [[1, 0, 0], [0, 1, 0.5]]",
            "jacobian: [[1, 0], [0, 1]]",
            "expected ny × ndx",
        ),
        (
            "covariance: [[4.0e-3, 1.0e-3], [1.0e-3, 4.0e-3]]",
            "full_state: 1.0e-3",
            "with a `jacobian` the measurement noise is `covariance`",
        ),
        (
            "jacobian: [[1, 0, 0], [0, 1, 0.5]], covariance:",
            "covariance:",
            "`covariance` is the noise of `y = F x + …` with a `jacobian`",
        ),
        (
            "covariance: [[4.0e-3, 1.0e-3], [1.0e-3, 4.0e-3]]",
            "covariance: [[4.0e-3, 1.0e-3, 0], [1.0e-3, 4.0e-3, 0], [0, 0, 1]]",
            "the measurement has 2 coordinates",
        ),
        (
            "initial: [[1.0e-2, 0, 0], [0, 1.0e-2, 0], [0, 0, 1.0e-2]]",
            "initial: [[1.0e-2, 0, 0], [0, -1.0, 0], [0, 0, 1.0e-2]]",
            "solver.noise.initial",
        ),
    ];
    assert_located_errors(&file, yaml, &cases);
    std::fs::remove_dir_all(&dir).ok();
}

/// Each `(from, to, want)`: `yaml` with `from` replaced by `to`, written to
/// `file`, is an error with a position whose message contains `want`.
fn assert_located_errors(file: &std::path::Path, yaml: &str, cases: &[(&str, &str, &str)]) {
    for (from, to, want) in cases {
        let bad = yaml.replacen(from, to, 1);
        assert_ne!(bad, yaml, "{want}");
        std::fs::write(file, &bad).unwrap();
        let Err(e) = crocus::dsl::load(file) else {
            panic!("expected `{want}`")
        };
        assert!(e.position.is_some() && e.to_string().contains(want), "{want}: {e}");
    }
}

/// A robot whose URDF loads with warnings: the problem carries them
/// (`crocus solve` prints them), and `robot.strict: true` refuses the file
/// with an error at the `urdf:` key that lists them.
#[test]
fn urdf_warnings_reach_the_problem_and_strict_refuses_them() {
    let urdf = format!(
        "{}/tests/fixtures/odd_urdf/revolute_without_limit.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let dir = std::env::temp_dir().join(format!("crocus-strict-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("p.yaml");
    let yaml = |strict: bool| {
        format!(
            "name: odd\nrobot:\n  urdf: {urdf}\n  strict: {strict}\nx0: [0, 0]\ndt: 0.02\nphases:\n  - knots: 5\n    costs:\n      - {{residual: control, weight: 1.0}}\nsolver: {{kind: fddp}}\n"
        )
    };
    std::fs::write(&file, yaml(false)).unwrap();
    let p = crocus::dsl::load(&file).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    assert!(
        p.warnings[0].contains("joint `elbow` (revolute) has no <limit>: unbounded"),
        "{:?}",
        p.warnings
    );
    assert!(p.warnings[0].starts_with(&format!("{urdf}:3:")), "{:?}", p.warnings);
    std::fs::write(&file, yaml(true)).unwrap();
    let e = match crocus::dsl::load(&file) {
        Ok(_) => panic!("strict accepted the warnings"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains(":3:") && e.contains("robot.urdf (strict)") && e.contains("refused as errors"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A CoM cost on a robot without moving mass (its only moving body is
/// massless: the centre of mass is 0/0) is a located error.
#[test]
fn a_com_cost_needs_a_moving_mass() {
    let urdf = format!(
        "{}/tests/fixtures/odd_urdf/moving_link_without_inertial.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let dir = std::env::temp_dir().join(format!("crocus-massless-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("p.yaml");
    let yaml = format!(
        "name: massless\nrobot:\n  urdf: {urdf}\nx0: [0, 0]\ndt: 0.02\nphases:\n  - knots: 5\n    costs:\n      - {{residual: com_position, reference: [0, 0, 0], weight: 1.0}}\nsolver: {{kind: fddp}}\n"
    );
    std::fs::write(&file, &yaml).unwrap();
    let e = match crocus::dsl::load(&file) {
        Ok(_) => panic!("accepted a CoM cost without a moving mass"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("no moving mass") && e.contains("p.yaml:9:"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The `solver.noise` section of a file.
fn noise_section(name: &str) -> crocus::dsl::Node {
    let src = crocus::dsl::source::Source::read(path(name)).unwrap();
    let tree = src.tree().unwrap();
    let child = |n: &crocus::dsl::Node, key: &str| match &n.value {
        crocus::dsl::Value::Map(entries) => entries.iter().find(|(k, _)| k.name == key).map(|(_, v)| v.clone()),
        _ => None,
    };
    child(&child(&tree, "solver").unwrap(), "noise").unwrap()
}

/// A noise section built apart from its file ([`crocus::dsl::NoiseTarget`],
/// what `RiskSensitive(noise=…)` in Python uses) against the file's problem
/// is the file's noise: with the contact model on Solo12's swing (the
/// robot, the phases, the guess's states) and with explicit matrices; a
/// plain target (no robot) refuses the contact model by name.
#[test]
fn a_noise_section_built_apart_is_the_files() {
    for name in ["solo12/swing_risk", "linear_gaussian"] {
        let p = yaml(name);
        let section = noise_section(name);
        let apart = p
            .noise_target()
            .build(&section, "apart")
            .unwrap_or_else(|e| panic!("{e}"));
        let file = p.noise.as_ref().unwrap();
        let (xs, _) = p.guess.clone().unwrap_or_else(|| p.problem.zero_trajectory());
        assert_eq!(apart.noise(&xs).unwrap(), file.noise(&xs).unwrap(), "{name}");
        assert_eq!(
            (apart.sigma(), apart.recursion()),
            (file.sigma(), file.recursion()),
            "{name}"
        );
        assert_eq!(apart.summary(), file.summary(), "{name}");
    }
    let p = yaml("solo12/swing_risk");
    let plain = crocus::dsl::NoiseTarget::plain(p.problem.horizon(), p.problem.ndx(), vec![]);
    let e = plain
        .build(&noise_section("solo12/swing_risk"), "RiskSensitive(noise=...)")
        .err()
        .expect("no robot");
    let e = e.to_string();
    assert!(
        e.starts_with("RiskSensitive(noise=...):")
            && e.contains("solver.noise.measurement.contact.model: the contact-uncertainty models need a `robot:`"),
        "{e}"
    );
    // The sizes are the target's: the double integrator's noise does not fit Solo12.
    let mismatch = plain
        .build(&noise_section("linear_gaussian"), "apart")
        .err()
        .map(|e| e.to_string());
    assert!(
        mismatch.as_deref().is_some_and(|e| e.contains("ndx = 36")),
        "{mismatch:?}"
    );
    // Without a file the solver settings are the defaults: no σ, the FDDP warm start.
    let lg = yaml("linear_gaussian");
    let plain = crocus::dsl::NoiseTarget::plain(lg.problem.horizon(), lg.problem.ndx(), vec![]);
    let n = plain.build(&noise_section("linear_gaussian"), "apart").unwrap();
    assert_eq!(n.sigma(), None);
    assert_eq!(n.warm_start(), WarmStart::Fddp);
}
