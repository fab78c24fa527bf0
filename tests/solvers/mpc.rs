//! The receding horizon (`crocus::mpc`): the window's knots are the plan's,
//! shifted in place; the warm start is the previous solution shifted; a
//! changed measured state changes the policy; bad settings are errors.

use std::sync::Arc;
use std::time::Duration;

use crocus::action::toy::{Lqr, Unicycle};
use crocus::mpc::{ClosedLoop, LoopSettings, Mpc, MpcError, MpcSettings};
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::problem::ShootingProblem;
use crocus::sim::Controller;
use crocus::solver::{
    Ddp, Fddp, OnBreakdown, RiskRecursion, RiskSensitive, SolveStatus, Solver, SolverChoice, SolverError, SolverOptions,
};

const NX: usize = 4;
const NU: usize = 2;

/// A time-varying plan: a different random LQR at every knot.
fn plan(t: usize) -> ShootingProblem {
    let mut b = ShootingProblem::builder(vec![0.3, -0.2, 0.1, 0.5]);
    for k in 0..t {
        b = b.running(Arc::new(Lqr::random(NX, NU, 100 + k as u64)));
    }
    b.terminal(Arc::new(Lqr::random(NX, NU, 7))).unwrap()
}

fn mpc(t: usize, n: usize) -> Mpc {
    let p = plan(t);
    let (xs, us) = p.zero_trajectory();
    let settings = MpcSettings {
        horizon: n,
        max_iter: 10,
        time_budget: None,
    };
    Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &settings).unwrap()
}

/// `(cost, xnext)` of a knot at a fixed point, as a running or a terminal knot.
fn evaluate(p: &mut ShootingProblem, k: Option<usize>, terminal: bool) -> (f64, Vec<f64>) {
    let x = [0.1, -0.4, 0.25, 0.7];
    let u = [0.3, -0.6];
    let node = match k {
        Some(k) => p.node_mut(k),
        None => p.terminal_mut(),
    };
    if terminal {
        node.calc_terminal(&x);
    } else {
        node.calc(&x, &u);
    }
    (node.data().cost, node.data().xnext.clone())
}

#[test]
fn the_window_is_the_plans_knots_shifted_and_held_past_the_end() {
    let (t_plan, n) = (12, 5);
    let mut reference = plan(t_plan); // the same models, data of its own
    let mut m = mpc(t_plan, n);
    let mut x = reference.x0().to_vec();
    for tick in 0..t_plan {
        m.step(tick, &x).unwrap();
        assert_eq!(m.tick(), tick);
        let mut window = m.solver().problem().clone();
        for i in 0..n {
            // Past the plan's end the window holds its last running knot.
            let k = (tick + i).min(t_plan - 1);
            assert_eq!(
                evaluate(&mut window, Some(i), false),
                evaluate(&mut reference, Some(k), false),
                "tick {tick}, window knot {i}"
            );
        }
        // The terminal knot: the plan's knot t + N as a terminal, or the plan's terminal.
        let expected = if tick + n < t_plan {
            evaluate(&mut reference, Some(tick + n), true)
        } else {
            evaluate(&mut reference, None, true)
        };
        assert_eq!(evaluate(&mut window, None, true), expected, "tick {tick}, terminal");
        x = m.policy().xs[1].clone();
    }
    let e = m.step(t_plan, &x).unwrap_err();
    assert_eq!(
        e,
        MpcError::PastTheEnd {
            tick: t_plan,
            plan: t_plan
        }
    );
}

#[test]
fn the_warm_start_is_the_previous_solution_shifted() {
    let (t_plan, n) = (20, 6);
    let mut m = mpc(t_plan, n);
    let x0 = plan(t_plan).x0().to_vec();
    m.step(0, &x0).unwrap();
    let (xs, us) = (m.solver().xs().to_vec(), m.solver().us().to_vec());
    // Nothing changed: the measured state is the predicted one.
    m.step(1, &xs[1]).unwrap();
    let (wx, wu) = m.warm_start();
    let mut ex: Vec<Vec<f64>> = xs[1..].to_vec();
    ex.push(xs[n].clone());
    let mut eu: Vec<Vec<f64>> = us[1..].to_vec();
    eu.push(us[n - 1].clone());
    assert_eq!(wx, &ex[..]);
    assert_eq!(wu, &eu[..]);
}

#[test]
fn a_changed_measured_state_changes_the_next_policy() {
    let (t_plan, n) = (20, 6);
    let (mut a, mut b) = (mpc(t_plan, n), mpc(t_plan, n));
    let x0 = plan(t_plan).x0().to_vec();
    a.step(0, &x0).unwrap();
    b.step(0, &x0).unwrap();
    let predicted = a.policy().xs[1].clone();
    let mut pushed = predicted.clone();
    pushed[0] += 0.05;
    a.step(1, &predicted).unwrap();
    b.step(1, &pushed).unwrap();
    assert_eq!(a.policy().xs[0], predicted);
    assert_eq!(b.policy().xs[0], pushed);
    let du: f64 = a.policy().us[0]
        .iter()
        .zip(&b.policy().us[0])
        .map(|(p, q)| (p - q).abs())
        .sum();
    assert!(du > 1e-3, "{du}");
    // Same gains: on an LQR they do not depend on the state.
    assert_eq!(a.policy().gains[0], b.policy().gains[0]);
}

#[test]
fn a_window_as_long_as_the_plan_solves_the_plan() {
    let t_plan = 15;
    let mut m = mpc(t_plan, t_plan);
    let mut ddp = Ddp::new(plan(t_plan));
    ddp.solve().unwrap();
    let x0 = plan(t_plan).x0().to_vec();
    let r = m.step(0, &x0).unwrap();
    assert!(r.converged && r.iterations <= 3, "{r:?}");
    for (a, b) in m.policy().us.iter().zip(ddp.us()) {
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "{p} vs {q}");
        }
    }
}

#[test]
fn bad_settings_are_errors() {
    let settings = |horizon, max_iter| MpcSettings {
        horizon,
        max_iter,
        time_budget: None,
    };
    let build = |p: ShootingProblem, s: MpcSettings| {
        let (xs, us) = p.zero_trajectory();
        Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &s)
            .err()
            .map(|e| e.to_string())
    };
    let e = build(plan(10), settings(11, 5)).unwrap();
    assert!(e.contains("horizon = 11 knots is longer than the plan's 10"), "{e}");
    let e = build(plan(10), settings(0, 5)).unwrap();
    assert!(e.contains("horizon = 0"), "{e}");
    let e = build(plan(10), settings(5, 0)).unwrap();
    assert!(e.contains("max_iter = 0"), "{e}");
    let zero = MpcSettings {
        time_budget: Some(Duration::ZERO),
        ..settings(5, 5)
    };
    let e = build(plan(10), zero).unwrap();
    assert!(e.contains("time_budget = 0"), "{e}");
    // Knots of different nu (a unicycle among 1-control LQRs of the same nx).
    let mixed = ShootingProblem::builder(vec![0.0; 3])
        .running(Arc::new(Lqr::random(3, 1, 1)))
        .running(Arc::new(Unicycle::new()))
        .terminal(Arc::new(Lqr::random(3, 1, 2)))
        .unwrap();
    let e = build(mixed, settings(1, 5)).unwrap();
    assert!(
        e.contains("knot 1 of the plan (unicycle) has nu = 2, knot 0 has 1"),
        "{e}"
    );
    // A guess that does not fit the plan.
    let p = plan(10);
    let (xs, us) = p.zero_trajectory();
    let e = Mpc::new(
        p,
        (&xs[1..], &us),
        SolverChoice::Fddp,
        SolverOptions::default(),
        &settings(5, 5),
    )
    .err()
    .unwrap();
    assert!(matches!(e, MpcError::Problem(_)), "{e}");
    // A measured state of the wrong size, or not finite.
    let mut m = mpc(10, 5);
    assert!(matches!(m.step(0, &[0.0; 3]), Err(MpcError::Problem(_))));
    assert!(matches!(
        m.step(0, &[f64::NAN, 0.0, 0.0, 0.0]),
        Err(MpcError::Problem(_))
    ));
}

/// A time budget ends a tick's solve after the first iteration past it,
/// and the engine's `time_limit` does the same for any solve.
#[test]
fn a_time_budget_ends_the_solve() {
    // The unicycle takes 8 DDP iterations: a budget of 1 ns allows one.
    let unicycle = || {
        let m = Arc::new(Unicycle::new());
        ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![m.clone(); 20], m).unwrap()
    };
    let mut ddp = Ddp::new(unicycle());
    ddp.options_mut().time_limit = Some(Duration::from_nanos(1));
    let r = ddp.solve().unwrap();
    assert_eq!((r.status, r.history.len()), (SolveStatus::TimeLimit, 1));
    ddp.options_mut().time_limit = Some(Duration::ZERO);
    assert!(matches!(ddp.solve(), Err(SolverError::InvalidOptions(m)) if m.contains("time_limit")));
    ddp.options_mut().time_limit = None;
    assert!(ddp.solve().unwrap().converged());

    let p = unicycle();
    let (xs, us) = p.zero_trajectory();
    let settings = MpcSettings {
        horizon: 10,
        max_iter: 50,
        time_budget: Some(Duration::from_nanos(1)),
    };
    let mut m = Mpc::new(p, (&xs, &us), SolverChoice::Ddp, SolverOptions::default(), &settings).unwrap();
    let tick = m.step(0, &[-1.0, -1.0, 1.0]).unwrap();
    assert!(tick.timed_out && !tick.converged && tick.iterations == 1, "{tick:?}");
}

/// The states of the LQR plan's rollout from `x0` with zero controls (a
/// stand-in for the plan's trajectory: the loop's start and targets).
fn plan_states(t: usize) -> Vec<Vec<f64>> {
    plan(t).zero_trajectory().0
}

/// `(ū, x̄_from, x̄_to, K)` of the law the loop gives at knot `k` from `x`.
type Law = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn law(lp: &mut ClosedLoop, k: usize, x: &[f64]) -> Law {
    let l = lp.law(k, x).unwrap();
    let mut gain = Vec::new();
    for r in 0..l.gain.nrows() {
        for c in 0..l.gain.ncols() {
            gain.push(l.gain[(r, c)]);
        }
    }
    (l.u.to_vec(), l.from.to_vec(), l.to.to_vec(), gain)
}

fn window_law(m: &Mpc, i: usize) -> Law {
    let p = m.policy();
    let mut gain = Vec::new();
    for r in 0..p.gains[i].nrows() {
        for c in 0..p.gains[i].ncols() {
            gain.push(p.gains[i][(r, c)]);
        }
    }
    (p.us[i].clone(), p.xs[i].clone(), p.xs[i + 1].clone(), gain)
}

/// The measured states a loop is fed in these tests: the plan's, pushed.
fn measured(k: usize) -> Vec<f64> {
    let mut x = plan_states(12)[k].clone();
    x[0] += 0.01 * (k as f64 + 1.0);
    x
}

/// Re-solving at every knot, the loop plays entry 0 of the solve made from
/// the state it was given; every 3 knots, entries 1 and 2 of the last solve
/// play in between; with a delay, a solve acts from the knot after it and
/// the previous solve plays one knot further meanwhile.
#[test]
fn the_closed_loop_plays_the_latest_solve_at_its_rate_and_delay() {
    let (t_plan, n) = (12, 5);
    let durations = vec![0.01; t_plan];
    for (every, delay) in [(1, false), (3, false), (1, true), (2, true)] {
        let settings = LoopSettings { every, delay };
        let mut lp = ClosedLoop::new(mpc(t_plan, n), &plan_states(t_plan), &durations, settings).unwrap();
        assert_eq!(lp.knots(), t_plan);
        assert_eq!(lp.start(), &plan_states(t_plan)[0][..]);
        // The reference: the same receding horizon stepped by hand, its
        // policy after each solve kept.
        let mut reference = mpc(t_plan, n);
        let mut solves: Vec<(usize, Vec<Law>)> = Vec::new();
        for k in 0..t_plan {
            let x = measured(k);
            let got = law(&mut lp, k, &x);
            if k.is_multiple_of(every) {
                reference.step(k, &x).unwrap();
                solves.push((k, (0..n).map(|i| window_law(&reference, i)).collect()));
            }
            // The solve that acts over knot k.
            let (s, laws) = solves
                .iter()
                .rev()
                .find(|(s, _)| !delay || *s == 0 || *s < k)
                .expect("the first solve acts from knot 0");
            assert_eq!(got, laws[k - s], "every {every}, delay {delay}, knot {k}");
            if delay && k > 0 && k.is_multiple_of(every) {
                // The solve made at k is not what plays over k.
                assert_ne!(got, solves.last().unwrap().1[0], "knot {k}");
            }
            assert_eq!(lp.target(k), &plan_states(t_plan)[k + 1][..]);
        }
        assert_eq!(lp.ticks().len(), t_plan.div_ceil(every));
        assert!(lp.failures().is_empty());
        assert_eq!(lp.applied_impedance().len(), t_plan);
    }
}

#[test]
fn closed_loop_settings_that_do_not_fit_the_window_are_errors() {
    let (t_plan, n) = (12, 5);
    let durations = vec![0.01; t_plan];
    let build = |every, delay| {
        ClosedLoop::new(
            mpc(t_plan, n),
            &plan_states(t_plan),
            &durations,
            LoopSettings { every, delay },
        )
        .err()
        .map(|e| e.to_string())
    };
    assert!(build(0, false)
        .unwrap()
        .contains("re-solving every 0 knots: it must be 1 to 5"));
    assert!(build(6, false)
        .unwrap()
        .contains("re-solving every 6 knots: it must be 1 to 5"));
    assert!(build(5, false).is_none());
    let e = build(5, true).unwrap();
    assert!(e.contains("it must be 1 to 4") && e.contains("delay"), "{e}");
    let e = ClosedLoop::new(
        mpc(t_plan, n),
        &plan_states(t_plan)[1..],
        &durations,
        LoopSettings::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("12 states for 12 knots (needs 13)"), "{e}");
}

/// A noise that differs from knot to knot: process variance `0.01 (1 + k)`
/// at knot `k`, the full state measured with variance 0.05.
fn knot_noise(t: usize) -> Noise {
    Noise {
        process: (0..t)
            .map(|k| Channel::isotropic("Ω", NX, 0.01 * (1.0 + k as f64)).unwrap())
            .collect(),
        measurement: Some((
            MeasurementForm::Predictor,
            vec![Measurement::full_state(Channel::isotropic("Γ", NX, 0.05).unwrap()); t],
        )),
        initial: Channel::none(NX),
    }
}

/// Window `t` of the plan built by hand: the plan's knots `t … t+N−1`
/// (the last one held past the end) and knot `t+N` as the terminal (or the
/// plan's terminal).
fn window_by_hand(t_plan: usize, n: usize, tick: usize, x0: Vec<f64>) -> ShootingProblem {
    let mut b = ShootingProblem::builder(x0);
    for i in 0..n {
        b = b.running(Arc::new(Lqr::random(NX, NU, 100 + (tick + i).min(t_plan - 1) as u64)));
    }
    let terminal = if tick + n < t_plan {
        Lqr::random(NX, NU, 100 + (tick + n) as u64)
    } else {
        Lqr::random(NX, NU, 7)
    };
    b.terminal(Arc::new(terminal)).unwrap()
}

/// The noise of a window is the plan's noise of its knots, held past the end.
#[test]
fn a_windows_noise_is_the_plans_slice_held_past_the_end() {
    let noise = knot_noise(10);
    let w = noise.window(7, 5);
    assert_eq!(w.horizon(), 5);
    for (i, k) in [7, 8, 9, 9, 9].into_iter().enumerate() {
        assert_eq!(w.process[i], noise.process[k], "window knot {i}");
    }
    assert_eq!(w.measurement.as_ref().unwrap().1.len(), 5);
    assert_eq!(w.initial, noise.initial);
}

/// A risk-sensitive receding horizon: at every tick its policy is the
/// risk-sensitive solver's on the window with the window's noise (on an LQ
/// problem both solve it exactly); the gains differ from FDDP's, and
/// solvers without noise refuse one.
#[test]
fn a_risk_sensitive_receding_horizon_solves_each_window_with_its_noise() {
    let (t_plan, n, sigma) = (12, 5, 0.5);
    let p = plan(t_plan);
    let (xs, us) = p.zero_trajectory();
    let settings = MpcSettings {
        horizon: n,
        max_iter: 20,
        time_budget: None,
    };
    let choice = SolverChoice::RiskSensitive {
        noise: knot_noise(t_plan),
        sigma,
        recursion: RiskRecursion::Exact,
        on_breakdown: OnBreakdown::Fail,
    };
    let mut m = Mpc::new(p, (&xs, &us), choice, SolverOptions::default(), &settings).unwrap();
    let mut fddp = mpc(t_plan, n);
    let mut x = plan(t_plan).x0().to_vec();
    for tick in [0, 1, 2, 5, 8, 11] {
        m.step(tick, &x).unwrap();
        fddp.step(tick, &x).unwrap();
        let mut exact = RiskSensitive::new(
            window_by_hand(t_plan, n, tick, x.clone()),
            knot_noise(t_plan).window(tick, n),
            sigma,
        )
        .unwrap();
        exact.options_mut().max_iter = 20;
        exact.solve().unwrap();
        let mut differs = 0.0f64;
        for i in 0..n {
            let (a, b, d) = (&m.policy().gains[i], &exact.K()[i], &fddp.policy().gains[i]);
            for r in 0..a.nrows() {
                for c in 0..a.ncols() {
                    assert!(
                        (a[(r, c)] - b[(r, c)]).abs() <= 1e-9 * (1.0 + b[(r, c)].abs()),
                        "tick {tick}, K_{i}"
                    );
                    differs = differs.max((a[(r, c)] - d[(r, c)]).abs());
                }
            }
            for (p, q) in m.policy().us[i].iter().zip(&exact.us()[i]) {
                assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "tick {tick}, u_{i}");
            }
        }
        assert!(
            differs > 1e-3,
            "tick {tick}: the risk-sensitive gains are FDDP's ({differs})"
        );
        x = m.policy().xs[1].clone();
        x[0] += 0.02;
    }
    // A plan's noise of the wrong length; a noise handed to FDDP.
    let p = plan(t_plan);
    let (xs, us) = p.zero_trajectory();
    let short = SolverChoice::RiskSensitive {
        noise: knot_noise(t_plan - 1),
        sigma,
        recursion: RiskRecursion::Exact,
        on_breakdown: OnBreakdown::Fail,
    };
    let e = Mpc::new(p, (&xs, &us), short, SolverOptions::default(), &settings)
        .err()
        .unwrap();
    assert!(e.to_string().contains("the plan's noise"), "{e}");
    let mut f = Fddp::new(plan(t_plan));
    assert!(f
        .set_noise(knot_noise(t_plan))
        .unwrap_err()
        .to_string()
        .contains("no noise"));
}

/// A tick whose solve fails is a typed error naming the tick, and the policy
/// stays the last good one, shifted to the tick (the documented fallback);
/// in the closed loop the failure is recorded with its solve time and the
/// previous policy plays on over the knot.
#[test]
fn a_failed_tick_keeps_the_previous_policy_shifted() {
    let (t_plan, n) = (12, 5);
    let mut m = mpc(t_plan, n);
    m.step(0, &measured(0)).unwrap();
    let before: Vec<Law> = (0..n).map(|i| window_law(&m, i)).collect();
    let mut broken = measured(1);
    broken[2] = 1e200; // finite, but its cost overflows
    match m.step(1, &broken) {
        Err(MpcError::Tick {
            tick: 1,
            error: SolverError::NonFiniteInitialCost { node: Some(0), .. },
        }) => {}
        other => panic!("expected a failed tick 1, got {other:?}"),
    }
    assert_eq!(m.tick(), 1);
    for i in 0..n - 1 {
        assert_eq!(window_law(&m, i), before[i + 1], "window knot {i}");
    }
    // The next tick solves again, from the fallback's warm start.
    m.step(2, &measured(2)).unwrap();

    let durations = vec![0.01; t_plan];
    let settings = LoopSettings { every: 1, delay: false };
    let mut lp = ClosedLoop::new(mpc(t_plan, n), &plan_states(t_plan), &durations, settings).unwrap();
    let first = law(&mut lp, 0, &measured(0));
    let mut reference = mpc(t_plan, n);
    reference.step(0, &measured(0)).unwrap();
    assert_eq!(first, window_law(&reference, 0));
    let fallback = law(&mut lp, 1, &broken);
    assert_eq!(
        fallback,
        window_law(&reference, 1),
        "the tick-0 policy plays on over knot 1"
    );
    law(&mut lp, 2, &measured(2));
    assert_eq!(lp.ticks().iter().map(|t| t.tick).collect::<Vec<_>>(), [0, 2]);
    let failures = lp.failures();
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0].tick, 1);
    assert!(failures[0].error.starts_with("tick 1: "), "{}", failures[0].error);
    assert!(failures[0].error.ends_with("(the previous policy is kept)"));
    assert!(failures[0].seconds >= 0.0 && failures[0].seconds.is_finite());
    let times = lp.solve_times();
    assert_eq!(times.iter().map(|t| t.0).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(times[1].1, failures[0].seconds);
}

/// Beside every tick the converged reference is solved from the same
/// state: its gaps are those of the tick's policy to an independent
/// converged receding horizon stepped by hand with the same states; they
/// are zero when the tick converges too, and the reference does not act.
#[test]
fn a_converged_reference_measures_each_ticks_gap() {
    let (t_plan, n) = (10, 6);
    let plan = || {
        let mut b = ShootingProblem::builder(vec![0.0, 0.0, 0.0]);
        for _ in 0..t_plan {
            b = b.running(Arc::new(Unicycle::new()));
        }
        b.terminal(Arc::new(Unicycle::new())).unwrap()
    };
    let receding = |max_iter| {
        let p = plan();
        let (xs, us) = p.zero_trajectory();
        let settings = MpcSettings {
            horizon: n,
            max_iter,
            time_budget: None,
        };
        Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &settings).unwrap()
    };
    let states = plan().zero_trajectory().0;
    let durations = vec![0.1; t_plan];
    let settings = LoopSettings { every: 1, delay: false };
    let x = |k: usize| vec![1.0 - 0.05 * k as f64, 0.5 + 0.02 * k as f64, 0.3];
    let norm = |v: Vec<f64>| v.iter().map(|a| a * a).sum::<f64>().sqrt();

    for (max_iter, zero) in [(1, false), (50, true)] {
        let bare = ClosedLoop::new(receding(max_iter), &states, &durations, settings).unwrap();
        let mut lp = bare.with_converged_reference(receding(50)).unwrap();
        let mut alone = ClosedLoop::new(receding(max_iter), &states, &durations, settings).unwrap();
        let (mut one, mut converged) = (receding(max_iter), receding(50));
        for k in 0..t_plan {
            let played = law(&mut lp, k, &x(k));
            assert_eq!(
                played,
                law(&mut alone, k, &x(k)),
                "the reference does not act (knot {k})"
            );
            let r1 = one.step(k, &x(k)).unwrap();
            let rc = converged.step(k, &x(k)).unwrap();
            let g = lp.gaps()[k];
            assert_eq!(g.tick, k);
            let (p, q) = (one.policy(), converged.policy());
            let du: Vec<f64> = p.us[0].iter().zip(&q.us[0]).map(|(a, b)| a - b).collect();
            let dk: Vec<f64> = (0..2)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| p.gains[0][(i, j)] - q.gains[0][(i, j)])
                .collect();
            let kc: Vec<f64> = (0..2)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| q.gains[0][(i, j)])
                .collect();
            assert!(
                (g.control - norm(du) / norm(q.us[0].clone())).abs() <= 1e-15,
                "knot {k}"
            );
            assert!((g.gain - norm(dk) / norm(kc)).abs() <= 1e-15, "knot {k}");
            assert_eq!(g.cost, (r1.cost - rc.cost).abs() / rc.cost.abs());
            assert_eq!((g.iterations, g.converged), (rc.iterations, rc.converged));
            if zero {
                assert!(g.cost <= 1e-9 && g.control <= 1e-6 && g.gain <= 1e-6, "{g:?}");
            }
        }
        if !zero {
            assert!(
                lp.gaps().iter().any(|g| g.control > 1e-6),
                "one iteration from a moved state is not converged"
            );
        }
    }
    let short = ClosedLoop::new(receding(1), &states, &durations, settings).unwrap();
    let other = {
        let p = plan();
        let (xs, us) = p.zero_trajectory();
        let s = MpcSettings {
            horizon: n - 1,
            max_iter: 50,
            time_budget: None,
        };
        Mpc::new(p, (&xs, &us), SolverChoice::Fddp, SolverOptions::default(), &s).unwrap()
    };
    assert!(matches!(short.with_converged_reference(other), Err(MpcError::Settings(m)) if m.contains("5 knots")));
}
