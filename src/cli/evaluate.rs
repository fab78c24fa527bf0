//! `crocus evaluate SOLUTION.json [--problem FILE.yaml] [--sigma S]`: the
//! exact risk-sensitive objective `J(σ)` and expected cost `E[L]` of a
//! solution's feedback policy `u = us[t] − K[t] (x̂ ⊖ xs[t])`, with the
//! Kalman estimator of the problem file's noise, on the local
//! linear-Gaussian model ([`crocus::solver::RiskSensitive::evaluate_policy`]);
//! a `whittle` solution's gains act on its own estimator, the risk-sensitive
//! filter ([`crocus::solver::RiskSensitiveWhittle::evaluate_policy`]).

use std::path::PathBuf;
use std::process::ExitCode;

use crocus::report::read::{read, ResultsFile};
use crocus::solver::{PolicyEvaluation, RiskSensitive, RiskSensitiveWhittle, SolverError};

/// Options of `crocus evaluate`.
pub struct Args {
    pub file: PathBuf,
    pub problem: Option<PathBuf>,
    pub sigma: Option<f64>,
}

/// Runs the command: exit 0 with `J` and `E[L]` printed, 1 when the
/// evaluation fails (a breakdown), 2 for bad input.
pub fn run(args: &Args) -> ExitCode {
    let usage = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    let solution = match read(&args.file) {
        Ok(ResultsFile::Solution(s)) => s,
        Ok(ResultsFile::Simulation(_)) => {
            return usage(format!(
                "{}: a simulation log; `crocus evaluate` takes a solution.json",
                args.file.display()
            ))
        }
        Err(e) => return usage(e.to_string()),
    };
    let Some(problem_file) = args.problem.clone().or(solution.problem_file.clone()) else {
        return usage(format!(
            "{}: no `problem_file` recorded (a bundled problem, or written by an older crocus): give the \
             problem file with --problem FILE.yaml",
            args.file.display()
        ));
    };
    let built = match crocus::dsl::load(&problem_file) {
        Ok(p) => p,
        Err(e) => return usage(e.to_string()),
    };
    let Some(noise) = built.noise.as_ref() else {
        return usage(format!(
            "{}: no `solver.noise` section: the evaluation needs the uncertainty the policy faces",
            problem_file.display()
        ));
    };
    let Some(sigma) = args.sigma.or(solution.sigma).or(noise.sigma()) else {
        return usage(format!(
            "no σ: give --sigma (neither {} nor {} records one)",
            args.file.display(),
            problem_file.display()
        ));
    };
    if !sigma.is_finite() {
        return usage(format!("--sigma {sigma}: σ must be a finite number"));
    }
    let horizon = built.problem.horizon();
    if solution.xs.len() != horizon + 1 || solution.K.len() != horizon {
        return usage(format!(
            "{}: {} states and {} gains, but {} has {horizon} knots",
            args.file.display(),
            solution.xs.len(),
            solution.K.len(),
            problem_file.display()
        ));
    }
    let n = match noise.noise(&solution.xs[..horizon]) {
        Ok(n) => n,
        Err(e) => {
            return usage(format!(
                "the noise of {} along the solution: {e}",
                problem_file.display()
            ))
        }
    };
    let whittle = solution.recursion.as_deref() == Some("whittle");
    let evaluation: Result<PolicyEvaluation, SolverError> = if whittle {
        match RiskSensitiveWhittle::new(built.problem, n, sigma) {
            Ok(mut w) => w.evaluate_policy(&solution.xs, &solution.us, &solution.K),
            Err(e) => return usage(format!("the noise of {}: {e}", problem_file.display())),
        }
    } else {
        match RiskSensitive::new(built.problem, n, sigma) {
            Ok(mut rs) => rs.evaluate_policy(&solution.xs, &solution.us, &solution.K),
            Err(e) => return usage(format!("the noise of {}: {e}", problem_file.display())),
        }
    };
    match evaluation {
        Ok(e) => {
            println!(
                "policy of {} ({}) on {}, with {}:",
                args.file.display(),
                solution.solver,
                problem_file.display(),
                if whittle {
                    "its risk-sensitive filter (whittle)"
                } else {
                    "the Kalman estimator of its noise"
                }
            );
            println!("  J(σ = {sigma:e}) = (1/σ) log E exp(σL) = {:.10e}", e.objective);
            println!("  E[L] = {:.10e}", e.expected);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
