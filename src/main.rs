//! The `crocus` command line.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

mod cli;

use crocus::bundled;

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
    /// Solve a problem file (or a bundled problem) and print Crocoddyl's iteration table.
    Solve {
        /// A YAML problem file, or the name of a bundled problem (see `crocus list`).
        problem: String,
        /// Solver to use (default: the file's `solver.kind`, else fddp); risk-sensitive
        /// needs a file with a `solver.noise` section.
        #[arg(long, value_enum)]
        solver: Option<SolverKind>,
        /// The risk sensitivity σ of the risk-sensitive solver (default: the file's `solver.sigma`).
        #[arg(long, allow_hyphen_values = true)]
        sigma: Option<f64>,
        /// The recursion of the risk-sensitive solver (default: the file's `solver.recursion`, else exact).
        #[arg(long, value_enum)]
        recursion: Option<Recursion>,
        /// What the ral2021 recursion does when its regularisation reaches its cap (default:
        /// the file's `solver.on_breakdown`, else fail).
        #[arg(long, value_enum)]
        on_breakdown: Option<OnBreakdown>,
        /// Maximum number of iterations (default: the file's `solver.max_iter`, else 100).
        #[arg(long)]
        max_iter: Option<usize>,
        /// Write solution.json, xs.csv and us.csv to this directory (default: the file's `output.dir`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Do not print the iteration table.
        #[arg(long)]
        quiet: bool,
        /// Evaluate the knots on one thread only.
        #[arg(long)]
        serial: bool,
    },
    /// Plan a reference motion (centroidal momentum, then whole body) from a plan file
    /// (problems/plans/), and write it with --out.
    Plan {
        /// The YAML plan file.
        file: std::path::PathBuf,
        /// Write reference.json, motion.json (for `crocus view`) and plan.svg/png here.
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Print the summary line only.
        #[arg(long)]
        quiet: bool,
    },
    /// Check a problem file against its robot without solving, and print a summary.
    Check {
        /// The YAML problem file.
        file: String,
    },
    /// List the bundled problems.
    List,
    /// Run one of the paper's experiments from its file (problems/experiments/),
    /// writing its table, summary.json and figures; or `experiment merge
    /// SHARD.json... --out DIR` to combine the shards of a study run with --shard.
    Experiment {
        /// The experiment file, or `merge` followed by the shard files.
        #[arg(required = true, num_args = 1..)]
        files: Vec<std::path::PathBuf>,
        /// The directory to write into (created if missing).
        #[arg(long)]
        out: std::path::PathBuf,
        /// Samples per batch, instead of the file's (Monte Carlo studies).
        #[arg(long)]
        samples: Option<usize>,
        /// The random seed, instead of the file's.
        #[arg(long)]
        seed: Option<u64>,
        /// Run only share I of N of the samples (0 ≤ I < N) and write
        /// shard-I-of-N.json, for `crocus experiment merge`.
        #[arg(long, value_parser = crocus::sim::monte_carlo::Shard::parse)]
        shard: Option<crocus::sim::monte_carlo::Shard>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
        /// Also write each controller's simulation to OUT/logs/NAME.json
        /// (for `crocus view`; noise_models, jump and mpc).
        #[arg(long)]
        logs: bool,
    },
    /// Run model-predictive control in the penalty-contact simulator: the
    /// problem's plan re-solved from the measured state at every tick, beside
    /// its fixed FDDP policy. FILE is a problem file (the default settings,
    /// or the flags) or an `experiment: mpc` file.
    Mpc {
        /// A YAML problem file, or an `experiment: mpc` file.
        file: std::path::PathBuf,
        /// The directory to write into (default: mpc/<file stem>).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Knots of the receding horizon (default: the file's, else 100).
        #[arg(long)]
        horizon: Option<usize>,
        /// Iterations per tick (default: the file's, else 1).
        #[arg(long)]
        max_iter: Option<usize>,
        /// The re-solve period (s): a whole number of knots (default: one knot).
        #[arg(long)]
        period: Option<f64>,
        /// A solve acts one knot late (its latency).
        #[arg(long)]
        delay: bool,
        /// The wall-time budget per tick (s; default: none).
        #[arg(long)]
        time_budget: Option<f64>,
        /// Also solve a converged receding horizon from the same states at
        /// every tick, and report how far each tick is from it.
        #[arg(long)]
        against_converged: bool,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Play a solution's feedback policy in the penalty-contact simulator
    /// (1 kHz control, 0.1 ms steps) and write its simulation log.
    Simulate {
        /// A solution.json written by `crocus solve FILE.yaml --out DIR`.
        file: std::path::PathBuf,
        /// The log to write (default: simulation.json beside solution.json).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// A box on the floor, `x,y,sx,sy,h` (m); repeat for more.
        #[arg(long, allow_hyphen_values = true)]
        block: Vec<String>,
        /// Symmetric torque limit of every actuated joint (N·m).
        #[arg(long)]
        torque_limit: Option<f64>,
        /// The robot's URDF, instead of the one the solution records.
        #[arg(long)]
        robot: Option<std::path::PathBuf>,
        /// With --robot: the URDF's root link is carried by a free-flyer joint.
        #[arg(long)]
        free_flyer: bool,
        /// Print only the file written.
        #[arg(long)]
        quiet: bool,
    },
    /// The exact risk-sensitive objective J(σ) and expected cost E[L] of a
    /// solution's feedback policy, with the estimator of its problem's noise.
    Evaluate {
        /// A solution.json written by `crocus solve FILE.yaml --out DIR`.
        file: std::path::PathBuf,
        /// The problem file (default: the one the solution records).
        #[arg(long)]
        problem: Option<std::path::PathBuf>,
        /// The sensitivity σ (default: the solution's, else the file's `solver.sigma`).
        #[arg(long, allow_hyphen_values = true)]
        sigma: Option<f64>,
    },
    /// Write a self-contained HTML page (WebGL, works offline) that animates
    /// a solution.json or a simulation log; give two files to compare them.
    View {
        /// One solution or simulation file, or two to compare.
        #[arg(required = true, num_args = 1..=2)]
        files: Vec<std::path::PathBuf>,
        /// The page to write (default: the first file with extension .html).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Open the page in the desktop's browser.
        #[arg(long)]
        open: bool,
        /// How two files are shown.
        #[arg(long, value_enum, default_value = "overlay")]
        layout: LayoutArg,
        /// The robot's URDF, instead of the one the files record.
        #[arg(long)]
        robot: Option<std::path::PathBuf>,
        /// With --robot: the URDF's root link is carried by a free-flyer joint.
        #[arg(long)]
        free_flyer: bool,
        /// At most this many poses per second are kept from a file (the page
        /// interpolates between them).
        #[arg(long, default_value_t = 200.0)]
        rate: f64,
        /// The page's title.
        #[arg(long)]
        title: Option<String>,
    },
    /// Print the dynamics of a robot model at one state (M, nle, rnea, aba, their
    /// derivatives, the CoM, frame placements and Jacobians).
    Inspect {
        /// The URDF file.
        model: String,
        /// Add a free-flyer root joint (nq 7, nv 6; q = x y z qx qy qz qw).
        #[arg(long)]
        free_flyer: bool,
        /// Configuration (nq numbers, comma- or space-separated); default: neutral.
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
        /// Velocity (nv numbers); default: zero.
        #[arg(long, allow_hyphen_values = true)]
        v: Option<String>,
        /// Acceleration for rnea (nv numbers); default: zero.
        #[arg(long, allow_hyphen_values = true)]
        a: Option<String>,
        /// Torque for aba (nv numbers); default: zero.
        #[arg(long, allow_hyphen_values = true)]
        tau: Option<String>,
        /// Frames whose placement and LOCAL_WORLD_ALIGNED Jacobian to print (comma-separated).
        #[arg(long)]
        frames: Option<String>,
        /// Print JSON (row-major nested arrays).
        #[arg(long)]
        json: bool,
        /// Refuse a URDF that loads with warnings (mimic joints, missing
        /// limits, massless bodies, implausible inertias).
        #[arg(long)]
        strict: bool,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum SolverKind {
    Ddp,
    Fddp,
    #[value(alias = "box_fddp")]
    BoxFddp,
    #[value(alias = "risk_sensitive")]
    RiskSensitive,
    /// The constrained SQP (clarabel).
    Sqp,
}

#[derive(Clone, Copy, ValueEnum)]
enum LayoutArg {
    /// Both robots in one view, the second tinted.
    Overlay,
    /// Two views side by side.
    #[value(alias = "side")]
    SideBySide,
}

fn robot_arg(robot: Option<std::path::PathBuf>, free_flyer: bool) -> Option<crocus::dsl::RobotSource> {
    robot.map(|urdf| crocus::dsl::RobotSource { urdf, free_flyer })
}

#[derive(Clone, Copy, ValueEnum)]
enum Recursion {
    /// The exact risk-sensitive recursion.
    Exact,
    /// The first-order recursion of the RA-L 2021 code, for comparison.
    Ral2021,
    /// The optimal output-feedback controller (Whittle's LEQG).
    Whittle,
}

#[derive(Clone, Copy, ValueEnum)]
enum OnBreakdown {
    /// Fail with the typed error.
    Fail,
    /// Keep the last iterate and gains, as the RA-L code did (reported per knot).
    KeepLastGains,
}

impl From<OnBreakdown> for crocus::solver::OnBreakdown {
    fn from(b: OnBreakdown) -> Self {
        match b {
            OnBreakdown::Fail => Self::Fail,
            OnBreakdown::KeepLastGains => Self::KeepLastGains,
        }
    }
}

impl From<Recursion> for crocus::dsl::spec::Recursion {
    fn from(r: Recursion) -> Self {
        match r {
            Recursion::Exact => Self::Exact,
            Recursion::Ral2021 => Self::Ral2021,
            Recursion::Whittle => Self::Whittle,
        }
    }
}

impl From<SolverKind> for crocus::dsl::spec::SolverKind {
    fn from(kind: SolverKind) -> Self {
        match kind {
            SolverKind::Ddp => Self::Ddp,
            SolverKind::Fddp => Self::Fddp,
            SolverKind::BoxFddp => Self::BoxFddp,
            SolverKind::RiskSensitive => Self::RiskSensitive,
            SolverKind::Sqp => Self::Sqp,
        }
    }
}

/// Prints an experiment's table and the files it wrote, or its error (exit 1).
fn print_outcome<E: std::fmt::Display>(result: Result<crocus::experiment::Outcome, E>) -> ExitCode {
    match result {
        Ok(outcome) => {
            print!("{}", outcome.table);
            for f in &outcome.files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect {
            model,
            free_flyer,
            q,
            v,
            a,
            tau,
            frames,
            json,
            strict,
        } => {
            let args = cli::inspect::Args {
                strict,
                urdf: model,
                free_flyer,
                q,
                v,
                a,
                tau,
                frames,
                json,
            };
            match cli::inspect::run(&args) {
                Ok(out) => {
                    println!("{out}");
                    ExitCode::SUCCESS
                }
                Err(cli::inspect::UsageError(msg)) => {
                    eprintln!("error: {msg}");
                    ExitCode::from(2)
                }
            }
        }
        Command::List => {
            for p in bundled::PROBLEMS {
                println!("{:<10} {}", p.name, p.description);
            }
            ExitCode::SUCCESS
        }
        Command::Check { file } => cli::problem_file::check(&file),
        Command::Plan { file, out, quiet } => cli::plan::run(&file, out.as_deref(), quiet),
        Command::Simulate {
            file,
            out,
            block,
            torque_limit,
            robot,
            free_flyer,
            quiet,
        } => {
            let args = cli::simulate::Args {
                file,
                out,
                blocks: block,
                torque_limit,
                robot: robot_arg(robot, free_flyer),
                quiet,
            };
            match cli::simulate::run(&args) {
                Ok(code) => code,
                Err(msg) => {
                    eprintln!("error: {msg}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Mpc {
            file,
            out,
            horizon,
            max_iter,
            period,
            delay,
            time_budget,
            against_converged,
            quiet,
        } => {
            let overrides = crocus::experiment::mpc::MpcOverrides {
                horizon,
                max_iter,
                period,
                delay,
                time_budget,
                against_converged,
            };
            let out = out.unwrap_or_else(|| std::path::Path::new("mpc").join(file.file_stem().unwrap_or_default()));
            print_outcome(crocus::experiment::mpc::run_file(&file, &out, !quiet, &overrides))
        }
        Command::Evaluate { file, problem, sigma } => cli::evaluate::run(&cli::evaluate::Args { file, problem, sigma }),
        Command::View {
            files,
            out,
            open,
            layout,
            robot,
            free_flyer,
            rate,
            title,
        } => cli::view::run(&cli::view::Args {
            files,
            out,
            open,
            options: crocus::view::ViewOptions {
                layout: match layout {
                    LayoutArg::Overlay => crocus::view::Layout::Overlay,
                    LayoutArg::SideBySide => crocus::view::Layout::SideBySide,
                },
                robot: robot_arg(robot, free_flyer),
                rate,
                title,
            },
        }),
        Command::Experiment {
            files,
            out,
            samples,
            seed,
            shard,
            quiet,
            logs,
        } => print_outcome(cli::experiment(&files, &out, samples, seed, shard, quiet, logs)),
        Command::Solve {
            problem,
            solver,
            sigma,
            recursion,
            on_breakdown,
            max_iter,
            out,
            quiet,
            serial,
        } => {
            if cli::problem_file::is_file(&problem) {
                return cli::problem_file::solve(&cli::problem_file::SolveArgs {
                    file: &problem,
                    solver: solver.map(Into::into),
                    sigma,
                    recursion: recursion.map(Into::into),
                    on_breakdown: on_breakdown.map(Into::into),
                    max_iter,
                    out,
                    quiet,
                    serial,
                });
            }
            if out.is_some() {
                eprintln!("error: --out is for problem files; `{problem}` is a bundled problem");
                return ExitCode::from(2);
            }
            if matches!(solver, Some(SolverKind::RiskSensitive))
                || sigma.is_some()
                || recursion.is_some()
                || on_breakdown.is_some()
            {
                eprintln!(
                    "error: the risk-sensitive solver (--solver risk_sensitive, --sigma, --recursion, --on-breakdown) \
                     needs a problem file \
                     with a `solver.noise` section; `{problem}` is a bundled problem \
                     (try problems/solo12/swing_risk.yaml)"
                );
                return ExitCode::from(2);
            }
            let (solver, max_iter) = (solver.unwrap_or(SolverKind::Fddp), max_iter.unwrap_or(100));
            let Some(entry) = bundled::find(&problem) else {
                let names: Vec<&str> = bundled::PROBLEMS.iter().map(|p| p.name).collect();
                let hint = bundled::closest(&problem)
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                eprintln!(
                    "error: unknown problem `{problem}`{hint}; bundled problems are: {} (or give a .yaml file)",
                    names.join(", ")
                );
                return ExitCode::from(2);
            };
            let mut p = (entry.build)();
            p.set_parallel(!serial);
            cli::solve::print_sizes(entry.name, &p);
            // (The risk-sensitive solver was refused above: it needs a noise.)
            let Some(choice) = crocus::dsl::plain_choice(solver.into(), crocus::solver::SqpSettings::default()) else {
                eprintln!("error: the risk-sensitive solver needs a problem file with a `solver.noise` section");
                return ExitCode::from(2);
            };
            let mut options = choice.default_options();
            options.max_iter = max_iter;
            let mut s = match cli::solve::solver(choice, p, options, quiet) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(1);
                }
            };
            match cli::solve::run(s.as_mut(), |p| entry.guess.map(|g| g(p))) {
                Ok(report) => {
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
