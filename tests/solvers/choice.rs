//! `SolverChoice`: the one place where a solver is built from its kind (for
//! the command line, the problem files and the experiments) gives each
//! solver with its own defaults, and the risk-sensitive solvers with their
//! noise, or the noise's error.

use crocus::bundled;
use crocus::noise::{Channel, Noise};
use crocus::solver::{OnBreakdown, RiskRecursion, SolverChoice, SolverOptions, Sqp, SqpSettings};

fn noise(ndx: usize, horizon: usize, variance: f64) -> Noise {
    Noise {
        process: vec![Channel::isotropic("Ω", ndx, variance).unwrap(); horizon],
        measurement: None,
        initial: Channel::none(ndx),
    }
}

#[test]
fn each_choice_builds_its_solver_with_its_defaults() {
    let cases = [
        (SolverChoice::Ddp, "DDP", SolverOptions::default().th_stop),
        (SolverChoice::Fddp, "FDDP", SolverOptions::default().th_stop),
        (SolverChoice::BoxFddp, "BoxFDDP", SolverOptions::box_fddp().th_stop),
        (
            SolverChoice::Sqp(SqpSettings::default()),
            "SQP",
            Sqp::default_options().th_stop,
        ),
    ];
    for (choice, name, th_stop) in cases {
        let options = choice.default_options();
        assert_eq!(options.th_stop, th_stop, "{name}");
        let mut s = choice.build(bundled::unicycle(), options).unwrap();
        assert_eq!(s.name(), name);
        assert!(s.risk().is_none());
        let report = s.solve().unwrap();
        assert!(report.converged(), "{name}: {report:?}");
    }
}

#[test]
fn the_risk_sensitive_choices_carry_their_noise() {
    let p = bundled::unicycle();
    let (ndx, horizon) = (p.ndx(), p.horizon());
    for (recursion, name, has_objective) in [
        (RiskRecursion::Exact, "RiskSensitive", true),
        (RiskRecursion::Ral2021, "RiskSensitiveRal2021", false),
    ] {
        let choice = SolverChoice::RiskSensitive {
            noise: noise(ndx, horizon, 1e-4),
            sigma: 0.1,
            recursion,
            on_breakdown: OnBreakdown::Fail,
        };
        let mut s = choice.build(bundled::unicycle(), SolverOptions::default()).unwrap();
        assert_eq!(s.name(), name);
        s.solve().unwrap();
        let risk = s.risk().expect("a risk-sensitive solver reports its extras");
        assert_eq!(risk.sigma, 0.1);
        assert_eq!(risk.objective.is_some(), has_objective, "{name}");
        assert_eq!(risk.covariances.len(), horizon + 1, "{name}");
        // A noise of the wrong size is the noise's error, not a panic.
        let wrong = SolverChoice::RiskSensitive {
            noise: noise(ndx + 1, horizon, 1e-4),
            sigma: 0.1,
            recursion,
            on_breakdown: OnBreakdown::Fail,
        };
        assert!(
            wrong.build(bundled::unicycle(), SolverOptions::default()).is_err(),
            "{name}"
        );
    }
    // Only ral2021 keeps its last gains.
    let exact = SolverChoice::RiskSensitive {
        noise: noise(ndx, horizon, 1e-4),
        sigma: 0.1,
        recursion: RiskRecursion::Exact,
        on_breakdown: OnBreakdown::KeepLastGains,
    };
    let e = exact
        .build(bundled::unicycle(), SolverOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("keep_last_gains"), "{e}");
}
