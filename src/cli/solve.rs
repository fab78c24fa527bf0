//! Solving with a chosen solver, shared by `crocus solve NAME` (a bundled
//! problem) and `crocus solve FILE.yaml`.

use crocus::bundled::Guess;
use crocus::dsl::spec::SolverKind;
use crocus::problem::ShootingProblem;
use crocus::solver::{
    BoxFddp, Ddp, Fddp, Sci, SolveReport, Solver, SolverError, SolverOptions, Sqp, SqpSettings, Verbose,
};

/// Prints the sizes of `problem`: "problem `name`: T = …, nx = …, ndx = …, nu = …".
pub fn print_sizes(name: &str, problem: &ShootingProblem) {
    println!(
        "problem `{name}`: T = {}, nx = {}, ndx = {}, nu = {}",
        problem.horizon(),
        problem.nx(),
        problem.ndx(),
        problem.nu_max()
    );
}

/// The solver `kind` on `problem`, its options set by `options` (and, for
/// the constrained solver, `sqp`), printing the iteration table unless `quiet`.
pub fn solver(
    kind: SolverKind,
    problem: ShootingProblem,
    options: impl FnOnce(&mut SolverOptions),
    sqp: SqpSettings,
    quiet: bool,
) -> Box<dyn Solver> {
    let mut s: Box<dyn Solver> = match kind {
        SolverKind::Ddp => Box::new(Ddp::new(problem)),
        SolverKind::Fddp => Box::new(Fddp::new(problem)),
        SolverKind::BoxFddp => Box::new(BoxFddp::new(problem)),
        SolverKind::Sqp => Box::new(Sqp::with_settings(problem, Sqp::default_options(), sqp)),
        // It needs its noise: `problem_file::solve` builds it, and `main`
        // refuses it for bundled problems.
        SolverKind::RiskSensitive => unreachable!("the risk-sensitive solver is built with its noise"),
    };
    options(s.options_mut());
    if !quiet {
        s.add_callback(Box::new(Verbose::new()));
    }
    s
}

/// Solves from the initial guess that `guess` gives for the problem (the cold
/// start if none), timing it from before the guess; on success prints
/// "SOLVER: converged in N iterations (… ms), cost …, stop …".
pub fn run(
    s: &mut dyn Solver,
    guess: impl FnOnce(&ShootingProblem) -> Option<Guess>,
) -> Result<SolveReport, SolverError> {
    let start = std::time::Instant::now();
    let report = match guess(s.problem()) {
        Some((xs, us, feasible)) => s.solve_from(&xs, &us, feasible),
        None => s.solve(),
    }?;
    let elapsed = start.elapsed();
    println!(
        "{}: {} in {} iterations ({:.3} ms), cost {}, stop {}",
        s.name(),
        if report.converged() {
            "converged"
        } else {
            "not converged"
        },
        report.history.len(),
        elapsed.as_secs_f64() * 1e3,
        Sci(report.cost, 6),
        Sci(report.stop, 3)
    );
    Ok(report)
}
