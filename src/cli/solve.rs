//! Solving with a chosen solver, shared by `crocus solve NAME` (a bundled
//! problem) and `crocus solve FILE.yaml`.

use crocus::bundled::Guess;
use crocus::noise::NoiseError;
use crocus::problem::ShootingProblem;
use crocus::solver::{Sci, SolveReport, SolveStatus, Solver, SolverChoice, SolverError, SolverOptions, Verbose};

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

/// The solver `choice` on `problem` with the settings `options`, printing
/// the iteration table unless `quiet`.
pub fn solver(
    choice: SolverChoice,
    problem: ShootingProblem,
    options: SolverOptions,
    quiet: bool,
) -> Result<Box<dyn Solver>, NoiseError> {
    let mut s = choice.build(problem, options)?;
    if !quiet {
        s.add_callback(Box::new(Verbose::new()));
    }
    Ok(s)
}

/// Solves from the initial guess that `guess` gives for the problem (the cold
/// start if none), timing it from before the guess; on success prints
/// "SOLVER: converged in N iterations (… ms), cost …, stop …", then where
/// the time went (derivatives, backward passes, rollouts, the rest: the
/// initial guess and bookkeeping).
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
        match report.status {
            SolveStatus::Converged => "converged",
            SolveStatus::MaxIterations => "not converged",
            SolveStatus::KeptLastGains => "stopped at its regularisation cap, kept its last gains,",
            SolveStatus::TimeLimit => "stopped at its time limit",
        },
        report.history.len(),
        elapsed.as_secs_f64() * 1e3,
        Sci(report.cost, 6),
        Sci(report.stop, 3)
    );
    let p = &report.phases;
    if p.calc_diff_count > 0 {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let per = |d: std::time::Duration, n: usize| ms(d) / n.max(1) as f64;
        println!(
            "  time: derivatives {} × {:.3} ms, backward passes {} × {:.3} ms, rollouts {} × {:.3} ms, rest {:.3} ms",
            p.calc_diff_count,
            per(p.calc_diff, p.calc_diff_count),
            p.backward_count,
            per(p.backward, p.backward_count),
            p.rollout_count,
            per(p.rollouts, p.rollout_count),
            ms(elapsed) - ms(p.calc_diff) - ms(p.backward) - ms(p.rollouts)
        );
    }
    Ok(report)
}
