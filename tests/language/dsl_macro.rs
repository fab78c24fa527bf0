//! The `problem!` macro: `problems/solo12/trot.yaml` written as Rust tokens
//! is the same specification (once file paths are resolved) and builds the
//! same problem; errors found when building point at the Rust token.
//! Compile-time errors are checked in `dsl_macro_ui.rs`.

use crocus::dsl::{Document, Value};
use crocus::problem;

/// `problems/solo12/trot.yaml`, with its paths relative to the crate root.
fn trot() -> Document {
    problem! {
        name: "solo12-trot",
        description: "Solo12 trotting, 2 cycles of 25-knot steps (Crocoddyl's reference `trot`, 125 knots)",

        robot: {
            urdf: "problems/robots/solo12.urdf",
            srdf: "problems/robots/solo12.srdf",
            base: free_flyer,
        },
        x0: standing,
        dt: 0.01,

        contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]},
        com0: over_feet,

        costs: {
            comTrack: {residual: com_position, weight: 1.0e6},
            frictionCone: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10},
            footTrack: {residual: frame_translation, for_each: swing, weight: 1.0e6},
            stateReg: {
                residual: state,
                weight: 10,
                activation: {
                    weighted_quad: {
                        base_position: 0,
                        base_orientation: 250000,
                        joints: 1.0e-4,
                        base_linear_velocity: 100,
                        base_angular_velocity: 100,
                        joint_velocities: 1,
                    },
                },
            },
            ctrlReg: {residual: control, weight: 0.1},
            stateBounds: {
                residual: state,
                reference: neutral,
                activation: {barrier: state_limits},
                weight: 1000,
            },
            impactFootTrack: {name: footTrack, residual: frame_translation, for_each: contact, weight: 1.0e7},
            impactStateReg: {
                name: stateReg,
                residual: state,
                weight: 10,
                activation: {
                    weighted_quad: {base_position: 1, base_orientation: 1, joints: 100,
                                    base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100},
                },
            },
        },

        // An impulse knot wherever feet touch down.
        impact: {costs: [impactFootTrack, impactStateReg]},

        templates: {
            support: {
                knots: 5,
                contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT],
                costs: [frictionCone, stateReg, ctrlReg, stateBounds],
            },
            step: {
                knots: 25,
                com: follow_feet,
                costs: [comTrack, frictionCone, footTrack, stateReg, ctrlReg, stateBounds],
            },
            // Right-front and left-hind feet swing.
            step_rf_lh: {
                use: step,
                contacts: [FL_FOOT, HR_FOOT],
                swing: {frames: [FR_FOOT, HL_FOOT], step: [0.15, 0, 0], height: 0.1},
            },
            // Left-front and right-hind feet swing.
            step_lf_rh: {
                use: step,
                contacts: [FR_FOOT, HL_FOOT],
                swing: {frames: [FL_FOOT, HR_FOOT], step: [0.15, 0, 0], height: 0.1},
            },
        },

        phases: [
            // First cycle: a half step to start.
            {use: support},
            {use: step_rf_lh, swing: {frames: [FR_FOOT, HL_FOOT], step: [0.075, 0, 0], height: 0.1}},
            {use: support},
            {use: step_lf_rh},
            // Second cycle.
            {use: support},
            {use: step_rf_lh},
            {use: support},
            {use: step_lf_rh},
        ],

        terminal: {use: support},

        solver: {kind: fddp, max_iter: 100, init: quasi_static},
    }
}

fn trot_yaml() -> Document {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot.yaml");
    Document::read(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn trot_is_the_yaml_specification() {
    let m = trot();
    let y = trot_yaml();
    assert_eq!(m.resolved_spec(), y.resolved_spec());
    let stock = Document::read(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot_stock.yaml")).unwrap();
    assert_ne!(m.resolved_spec(), stock.resolved_spec());
    // Paths are relative to the crate root, messages name the Rust file.
    assert_eq!(m.source.path(), std::path::Path::new("tests/language/dsl_macro.rs"));
    let robot = m.spec.robot.as_ref().unwrap();
    assert_eq!(robot.urdf.value, "problems/robots/solo12.urdf");
    // Every value sits at its token: `x0: standing` is on line 20 of this file.
    assert_eq!((m.spec.x0.pos.line, m.spec.x0.pos.column), (20, 13));
}

#[test]
fn trot_builds_the_same_problem() {
    let mut m = trot().build().unwrap_or_else(|e| panic!("{e}"));
    let mut y = trot_yaml().build().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.name, "solo12-trot");
    assert_eq!(m.problem.horizon(), y.problem.horizon());
    assert_eq!(m.phases, y.phases);
    let (xs, us) = y.guess.clone().expect("a quasi-static guess");
    assert_eq!(m.guess, y.guess);
    let cm = m.problem.calc(&xs, &us);
    let cy = y.problem.calc(&xs, &us);
    assert_eq!(cm, cy, "total cost");
    for k in 0..m.problem.horizon() {
        assert_eq!(m.problem.node(k).data().cost, y.problem.node(k).data().cost, "knot {k}");
    }
    assert_eq!(m.problem.terminal().data().cost, y.problem.terminal().data().cost);
}

/// An unknown frame is found when the problem is built, against the robot:
/// the error names this file and the line and column of the frame's token.
#[test]
fn build_errors_point_at_the_token() {
    let line = line!() + 9;
    let doc = problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: 0.01,
        costs: {ctrlReg: {residual: control, weight: 0.1}},
        phases: [
            {
                knots: 3,
                contacts: [FL_FOOT, FR_FOTO],
                costs: [ctrlReg],
            },
        ],
    };
    let Err(e) = doc.build() else {
        panic!("an unknown frame was accepted")
    };
    assert_eq!(e.file, "tests/language/dsl_macro.rs");
    let p = e.position.expect("a position");
    assert_eq!((p.line, p.column), (line, 37), "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "tests/language/dsl_macro.rs:{line}:37: phases[0].contacts[1]: the robot has no frame named 'FR_FOTO'; \
             did you mean 'FR_FOOT'?"
        )
    );
}

/// Scalars read as the YAML reader reads the same text.
#[test]
fn scalars() {
    let doc = problem! {
        x0: [1, -2, 3.0, -4.5e-1, 1e3, 0x10, 1_000],
        phases: [{knots: 1, model: {type: lqr, a: true, b: null, c: ~, d: -inf, e: inf, f: .inf, g: -.inf,
                  "quoted key": "a \"b\"\n\\ é", h: r#"raw "x""#, r#type2: word, i: 9223372036854775808,
                  j: -9223372036854775808, k: ["", r#true, yes]}}],
    };
    let crocus::dsl::spec::StateRef::Values(x0) = &doc.spec.x0.value else {
        panic!("x0: {:?}", doc.spec.x0)
    };
    assert_eq!(x0, &[1.0, -2.0, 3.0, -0.45, 1000.0, 16.0, 1000.0]);
    let crocus::dsl::spec::PhaseKind::Model(m) = &doc.spec.phases[0].kind else {
        panic!("not a model phase")
    };
    let Value::Map(params) = &m.params.value else {
        panic!("params: {:?}", m.params)
    };
    let get = |k: &str| &params.iter().find(|(key, _)| key.name == k).unwrap().1.value;
    assert!(matches!(get("a"), Value::Bool(true)));
    assert!(matches!(get("b"), Value::Null));
    assert!(matches!(get("c"), Value::Null));
    assert!(matches!(get("d"), Value::Float(x) if *x == f64::NEG_INFINITY));
    assert!(matches!(get("e"), Value::Float(x) if *x == f64::INFINITY));
    assert!(matches!(get("f"), Value::Float(x) if *x == f64::INFINITY));
    assert!(matches!(get("g"), Value::Float(x) if *x == f64::NEG_INFINITY));
    assert!(matches!(get("quoted key"), Value::Str(s) if s == "a \"b\"\n\\ é"));
    assert!(matches!(get("h"), Value::Str(s) if s == "raw \"x\""));
    assert!(matches!(get("type2"), Value::Str(s) if s == "word"));
    assert!(matches!(get("i"), Value::Float(x) if *x == 9223372036854775808.0));
    assert!(matches!(get("j"), Value::Int(i64::MIN)));
    let Value::Seq(k) = get("k") else { panic!("k") };
    assert!(matches!(&k[0].value, Value::Str(s) if s.is_empty()));
    assert!(matches!(&k[1].value, Value::Str(s) if s == "true"));
    assert!(
        matches!(&k[2].value, Value::Str(s) if s == "yes"),
        "YAML 1.2: `yes` is a string"
    );

    // The same text in YAML gives the same values (`.inf` is YAML's spelling).
    let yaml = Document::from_text(
        "p.yaml",
        "x0: [1, -2, 3.0, -4.5e-1, 1e3, 0x10, 1_000]\nphases: [{knots: 1, model: {type: lqr, f: .inf, i: 9223372036854775808}}]\n",
    )
    .unwrap();
    assert_eq!(yaml.spec.x0, doc.spec.x0);
}

/// Values can come from `macro_rules!` fragments.
#[test]
fn through_macro_rules() {
    macro_rules! lqr_with_dt {
        ($dt:expr, $knots:literal) => {
            problem! { x0: [0.0], dt: $dt, phases: [{knots: $knots, model: lqr}] }
        };
    }
    let doc = lqr_with_dt!(0.02, 3);
    assert_eq!(doc.spec.dt.map(|d| d.value), Some(0.02));
    let crocus::dsl::spec::PhaseKind::Model(m) = &doc.spec.phases[0].kind else {
        panic!("not a model phase")
    };
    assert_eq!(m.knots.as_ref().map(|k| k.value), Some(3));
}

/// The risk-sensitive solver's section (`solver.noise`) in the macro: the
/// same specification as in YAML, and the same noise once built.
#[test]
fn the_noise_section_is_the_yaml_one() {
    let m = problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: 0.01,
        costs: {stateReg: {residual: state, weight: 10}, ctrlReg: {residual: control, weight: 0.1}},
        phases: [
            {knots: 2, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg, ctrlReg]},
            {knots: 6, contacts: [FR_FOOT, HL_FOOT, HR_FOOT], swing: {frames: [FL_FOOT], step: [0.05, 0, 0], height: 0.05},
             costs: [stateReg, ctrlReg]},
            {knots: 3, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg, ctrlReg]},
        ],
        solver: {
            kind: risk_sensitive,
            sigma: -2.0e-5,
            warm_start: none,
            noise: {
                process: {joints: 1.0e-6, joint_velocities: 1.0e-4},
                measurement: {
                    form: filtered,
                    full_state: 5.0e-3,
                    contact: {model: unconstrained, position: [5.0e-4, 5.0e-4, 1.0e-3], velocity: 1.0e-4, after_touchdown: 2},
                },
                initial: 1.0e-8,
            },
        },
    };
    let text = "robot: {urdf: problems/robots/solo12.urdf, srdf: problems/robots/solo12.srdf, base: free_flyer}
x0: standing
dt: 0.01
costs: {stateReg: {residual: state, weight: 10}, ctrlReg: {residual: control, weight: 0.1}}
phases:
  - {knots: 2, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg, ctrlReg]}
  - {knots: 6, contacts: [FR_FOOT, HL_FOOT, HR_FOOT], swing: {frames: [FL_FOOT], step: [0.05, 0, 0], height: 0.05},
     costs: [stateReg, ctrlReg]}
  - {knots: 3, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg, ctrlReg]}
solver:
  kind: risk_sensitive
  sigma: -2.0e-5
  warm_start: none
  noise:
    process: {joints: 1.0e-6, joint_velocities: 1.0e-4}
    measurement:
      form: filtered
      full_state: 5.0e-3
      contact: {model: unconstrained, position: [5.0e-4, 5.0e-4, 1.0e-3], velocity: 1.0e-4, after_touchdown: 2}
    initial: 1.0e-8
";
    let y = Document::from_text(concat!(env!("CARGO_MANIFEST_DIR"), "/inline.yaml"), text).unwrap();
    assert_eq!(m.resolved_spec(), y.resolved_spec());
    let (m, y) = (m.build().unwrap(), y.build().unwrap());
    let (nm, ny) = (m.noise.as_ref().unwrap(), y.noise.as_ref().unwrap());
    assert_eq!(nm.sigma(), Some(-2.0e-5));
    let (xs, _) = y.guess.clone().unwrap();
    let noise = nm.noise(&xs).unwrap();
    assert_eq!(noise, ny.noise(&xs).unwrap());
    // Ω on the joints and their velocities only: 12 + 12 of the 36 coordinates.
    let omega = noise.process[0].covariance_matrix();
    let diag: Vec<f64> = (0..36).map(|i| omega[(i, i)]).collect();
    assert!(diag[..6].iter().chain(&diag[18..24]).all(|&v| v == 0.0));
    assert!(diag[6..18].iter().all(|&v| (v - 1e-6).abs() < 1e-18));
    assert!(diag[24..].iter().all(|&v| (v - 1e-4).abs() < 1e-16));
    // The contact term on the window: knots 2 + 3 … 2 + 6 + 2 (apex to 2 after touchdown).
    let on: Vec<usize> = (0..y.problem.horizon())
        .filter(|&t| !nm.schedule().unwrap()[t].swing.is_empty())
        .collect();
    assert_eq!(on, (5..10).collect::<Vec<_>>());
}
