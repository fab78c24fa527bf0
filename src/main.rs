//! The `crocus` command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crocus::bundled;
use crocus::solver::{Ddp, Fddp, Sci, Solver, Verbose};

#[derive(Parser)]
#[command(
    name = "crocus",
    version,
    about = "Multi-contact optimal control: DDP, FDDP and risk-sensitive impedance optimisation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a bundled problem and print Crocoddyl's iteration table.
    Solve {
        /// Name of a bundled problem (see `crocus list`).
        problem: String,
        /// Solver to use.
        #[arg(long, value_enum, default_value_t = SolverKind::Fddp)]
        solver: SolverKind,
        /// Maximum number of iterations.
        #[arg(long, default_value_t = 100)]
        max_iter: usize,
        /// Do not print the iteration table.
        #[arg(long)]
        quiet: bool,
        /// Evaluate the knots on one thread only.
        #[arg(long)]
        serial: bool,
    },
    /// List the bundled problems.
    List,
}

#[derive(Clone, Copy, ValueEnum)]
enum SolverKind {
    Ddp,
    Fddp,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::List => {
            for p in bundled::PROBLEMS {
                println!("{:<10} {}", p.name, p.description);
            }
            ExitCode::SUCCESS
        }
        Command::Solve {
            problem,
            solver,
            max_iter,
            quiet,
            serial,
        } => {
            let Some(entry) = bundled::find(&problem) else {
                let names: Vec<&str> = bundled::PROBLEMS.iter().map(|p| p.name).collect();
                let hint = bundled::closest(&problem)
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                eprintln!(
                    "error: unknown problem `{problem}`{hint}; bundled problems are: {}",
                    names.join(", ")
                );
                return ExitCode::from(2);
            };
            let mut p = (entry.build)();
            p.set_parallel(!serial);
            println!(
                "problem `{}`: T = {}, nx = {}, ndx = {}, nu = {}",
                entry.name,
                p.horizon(),
                p.nx(),
                p.ndx(),
                p.nu_max()
            );
            let mut s: Box<dyn Solver> = match solver {
                SolverKind::Ddp => Box::new(Ddp::new(p)),
                SolverKind::Fddp => Box::new(Fddp::new(p)),
            };
            s.options_mut().max_iter = max_iter;
            if !quiet {
                s.add_callback(Box::new(Verbose::new()));
            }
            let start = std::time::Instant::now();
            let result = match entry.guess {
                Some(g) => {
                    let (xs, us, feasible) = g(s.problem());
                    s.solve_from(&xs, &us, feasible)
                }
                None => s.solve(),
            };
            match result {
                Ok(report) => {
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
                    let xt = s.xs().last().map(|x| x.as_slice()).unwrap_or(&[]);
                    println!("final state: {xt:.4?}");
                    if report.converged() {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::from(1)
                    }
                }
                Err(e) => {
                    eprintln!("error: {} failed: {e}", s.name());
                    ExitCode::from(1)
                }
            }
        }
    }
}
