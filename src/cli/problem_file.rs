//! `crocus solve FILE.yaml` and `crocus check FILE.yaml`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crocus::dsl::spec::{Init, Recursion, SolverKind, WarmStart};
use crocus::dsl::{Document, Problem};
use crocus::report::Solution;
use crocus::solver::{OnBreakdown, RiskRecursion, SolveReport, Solver, SolverOptions, Verbose};

use super::solve;

/// Whether a `solve` argument names a problem file rather than a bundled problem.
pub fn is_file(target: &str) -> bool {
    target.ends_with(".yaml") || target.ends_with(".yml") || Path::new(target).is_file()
}

/// Options of `crocus solve` for a problem file.
pub struct SolveArgs<'a> {
    pub file: &'a str,
    pub solver: Option<SolverKind>,
    pub sigma: Option<f64>,
    pub recursion: Option<Recursion>,
    pub on_breakdown: Option<OnBreakdown>,
    pub max_iter: Option<usize>,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    pub serial: bool,
}

/// Reads and builds `file`; a spec error is printed and gives exit code 2.
fn load(file: &str) -> Result<(Document, Problem), ExitCode> {
    let doc = Document::read(file).map_err(report)?;
    let problem = doc.build().map_err(report)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    Ok((doc, problem))
}

fn report(e: crocus::dsl::SpecError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// `crocus solve FILE.yaml`.
pub fn solve(args: &SolveArgs<'_>) -> ExitCode {
    let (_, built) = match load(args.file) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let mut built_options = built.solver_options();
    let sqp_settings = built.sqp_settings();
    if let Some(kind) = args.solver {
        // A solver chosen on the command line starts from its own defaults.
        let mut spec = built.solver.clone();
        spec.kind.value = kind;
        built_options = crocus::dsl::Problem::options_for(&spec);
    }
    // What solution.json records for `crocus view` and `crocus simulate`.
    let (robot, timeline) = (built.robot.clone(), crocus::report::Timeline::of(&built));
    let Problem {
        name,
        mut problem,
        solver: spec,
        guess,
        output_dir,
        output,
        noise,
        ..
    } = built;
    problem.set_parallel(!args.serial);
    let kind = args.solver.unwrap_or(spec.kind.value);
    // The risk-sensitive settings: the file's noise, σ from the file or the command line.
    let risk = if kind == SolverKind::RiskSensitive {
        let Some(noise) = noise else {
            eprintln!(
                "error: --solver risk_sensitive: {} has no `solver.noise` section; the risk-sensitive solver \
                 needs the uncertainty it plans against (see the book's problem file reference)",
                args.file
            );
            return ExitCode::from(2);
        };
        let Some(sigma) = args.sigma.or(noise.sigma()) else {
            eprintln!(
                "error: --solver risk_sensitive: {} gives no `solver.sigma`; give the risk sensitivity with --sigma",
                args.file
            );
            return ExitCode::from(2);
        };
        if !sigma.is_finite() {
            eprintln!("error: --sigma {sigma}: σ must be a finite number");
            return ExitCode::from(2);
        }
        let recursion = args.recursion.unwrap_or(noise.recursion());
        Some((noise, sigma, recursion))
    } else {
        for (flag, given) in [
            ("--sigma", args.sigma.is_some()),
            ("--recursion", args.recursion.is_some()),
            ("--on-breakdown", args.on_breakdown.is_some()),
        ] {
            if given {
                eprintln!("error: {flag} is a setting of the risk-sensitive solver; the solver is {kind:?}");
                return ExitCode::from(2);
            }
        }
        None
    };
    solve::print_sizes(&name, &problem);
    let mut o: SolverOptions = built_options;
    if let Some(m) = args.max_iter {
        o.max_iter = m;
    }
    let (solution, report) = match risk {
        None => {
            let Some(choice) = crocus::dsl::plain_choice(kind, sqp_settings) else {
                eprintln!("error: the risk-sensitive solver needs its noise");
                return ExitCode::from(2);
            };
            let mut s = match solve::solver(choice, problem, o, args.quiet) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(1);
                }
            };
            let report = match solve::run(s.as_mut(), |_| guess.map(|(xs, us)| (xs, us, false))) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {} failed on `{name}`: {e}", s.name());
                    return ExitCode::from(1);
                }
            };
            (Solution::from_solver(&name, s.as_ref(), &report), report)
        }
        Some((noise, sigma, recursion)) => {
            // The start: FDDP's solution (the paper's protocol) or the guess.
            let fddp_guess = guess.clone();
            let start = noise.start(problem, &o, guess, |f| {
                if !args.quiet {
                    println!("warm start: FDDP from the initial guess");
                    f.add_callback(Box::new(Verbose::new()));
                }
                solve::run(f, |_| fddp_guess.map(|(xs, us)| (xs, us, false)))
            });
            let crocus::dsl::RiskStart {
                problem,
                xs,
                us,
                is_feasible: feasible,
            } = match start {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: the FDDP warm start failed on `{name}`: {e}");
                    return ExitCode::from(1);
                }
            };
            let on_breakdown = args.on_breakdown.unwrap_or(noise.on_breakdown());
            let choice = match noise.choice(&xs, sigma, Some(recursion), Some(on_breakdown)) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: the contact-uncertainty model failed at the start of `{name}`: {e}");
                    return ExitCode::from(1);
                }
            };
            let recursion = crocus::dsl::risk_recursion(recursion);
            // The risk-sensitive solver prints its own header below.
            let mut rs = match solve::solver(choice, problem, o, true) {
                Ok(s) => s,
                Err(_) if recursion != RiskRecursion::Ral2021 && on_breakdown == OnBreakdown::KeepLastGains => {
                    eprintln!(
                        "error: `{name}` asks for `on_breakdown: keep_last_gains`, a setting of the ral2021 \
                         recursion; the {} recursion fails with a typed error instead",
                        recursion.word()
                    );
                    return ExitCode::from(2);
                }
                Err(e) if recursion == RiskRecursion::Ral2021 => {
                    eprintln!(
                        "error: the risk-sensitive solver's `ral2021` recursion refused the noise of \
                         `{name}`: {e} (it needs the full state measured; use `recursion: exact`)"
                    );
                    return ExitCode::from(1);
                }
                Err(e) => {
                    eprintln!("error: the risk-sensitive solver refused the noise of `{name}`: {e}");
                    return ExitCode::from(1);
                }
            };
            if !args.quiet {
                match recursion {
                    RiskRecursion::Exact => println!("risk-sensitive solver, σ = {sigma:e}"),
                    RiskRecursion::Whittle => {
                        println!("risk-sensitive solver, whittle recursion (optimal output feedback), σ = {sigma:e}")
                    }
                    RiskRecursion::Ral2021 => {
                        println!("risk-sensitive solver, ral2021 recursion (first order, no objective), σ = {sigma:e}")
                    }
                }
                rs.add_callback(Box::new(Verbose::new()));
            }
            let report = match solve::run(rs.as_mut(), |_| Some((xs, us, feasible))) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {} failed on `{name}`: {e}", rs.name());
                    return ExitCode::from(1);
                }
            };
            if let Some(kept) = rs.risk().and_then(|r| r.kept_gains) {
                // Said even with --quiet: the gains are not a solver's answer.
                eprintln!("warning: {}", kept.summary());
            }
            if !args.quiet {
                if let Some(objective) = rs.risk().and_then(|r| r.objective) {
                    println!("risk-sensitive objective {objective:.6e}");
                }
            }
            (Solution::from_solver(&name, rs.as_ref(), &report), report)
        }
    };
    let solution = Solution {
        robot,
        timeline,
        problem_file: std::fs::canonicalize(args.file).ok(),
        ..solution
    };
    write_solution(args, &solution, &report, output_dir, output.csv)
}

/// Writes the solution where asked; the exit code of the solve.
fn write_solution(
    args: &SolveArgs<'_>,
    solution: &Solution,
    report: &SolveReport,
    output_dir: Option<PathBuf>,
    csv: bool,
) -> ExitCode {
    let dir = args.out.clone().or(output_dir);
    match dir {
        Some(dir) => match solution.write(&dir, csv) {
            Ok(files) => {
                let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
                println!("wrote {}", names.join(", "));
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        },
        None if !args.quiet => println!("(the solution is not written: give --out DIR)"),
        None => {}
    }
    if report.converged() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// `crocus check FILE.yaml`: validates, builds, and prints a summary.
pub fn check(file: &str) -> ExitCode {
    let (doc, built) = match load(file) {
        Ok(x) => x,
        Err(code) => return code,
    };
    println!("{}", summary(&doc, &built));
    ExitCode::SUCCESS
}

fn summary(doc: &Document, p: &Problem) -> String {
    let mut s = String::new();
    let spec = &doc.spec;
    let _ = writeln!(s, "{}: problem `{}` is valid", doc.source.path().display(), p.name);
    if let Some(d) = &p.description {
        let _ = writeln!(s, "  {d}");
    }
    if let (Some(r), Some(m)) = (&spec.robot, &p.model) {
        let base = match r.base {
            crocus::dsl::spec::Base::FreeFlyer => "free-flyer",
            crocus::dsl::spec::Base::Fixed => "fixed",
        };
        let _ = writeln!(
            s,
            "robot: {} ({base} base, {} joints, {} frames; nq = {}, nv = {})",
            r.urdf.value,
            m.joints.len() - 1,
            m.frames.len(),
            m.nq,
            m.nv
        );
    }
    let sp = &p.problem;
    let _ = writeln!(
        s,
        "knots: T = {} running + terminal; nx = {}, ndx = {}, nu = {}",
        sp.horizon(),
        sp.nx(),
        sp.ndx(),
        sp.nu_max()
    );
    let _ = writeln!(s, "phases: {}", p.phases.len());
    let mut rows = vec![[
        "name".to_string(),
        "first".into(),
        "knots".into(),
        "kind".into(),
        "contacts".into(),
        "swing".into(),
        "costs".into(),
    ]];
    for ph in &p.phases {
        let list = |v: &[String]| if v.is_empty() { "-".to_string() } else { v.join(" ") };
        rows.push([
            ph.name.clone(),
            ph.first.to_string(),
            ph.knots.to_string(),
            ph.kind.to_string(),
            list(&ph.contacts),
            list(&ph.swing),
            compact_costs(&ph.terms),
        ]);
    }
    let widths: Vec<usize> = (0..7)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for r in &rows {
        let mut line = String::from(" ");
        for (c, cell) in r.iter().enumerate() {
            let pad = widths[c] - cell.chars().count();
            if c == 1 || c == 2 {
                line.push_str(&format!(" {}{cell}", " ".repeat(pad)));
            } else if c == 6 {
                line.push_str(&format!(" {cell}"));
            } else {
                line.push_str(&format!(" {cell}{}", " ".repeat(pad)));
            }
        }
        let _ = writeln!(s, "{line}");
    }
    let init = match spec.solver.init.as_ref().map(|i| i.value) {
        Some(Init::Cold) => "cold start",
        Some(Init::X0) => "x0 everywhere, zero controls",
        Some(Init::QuasiStatic) => "x0 everywhere, quasi-static controls",
        None if p.model.is_some() => "x0 everywhere, quasi-static controls",
        None => "cold start",
    };
    let _ = write!(
        s,
        "solver: {}, max_iter {}, threshold {}; initial guess: {init}",
        match spec.solver.kind.value {
            SolverKind::Ddp => "ddp",
            SolverKind::Fddp => "fddp",
            SolverKind::BoxFddp => "box_fddp",
            SolverKind::RiskSensitive => "risk_sensitive",
            SolverKind::Sqp => "sqp",
        },
        spec.solver.max_iter.value,
        spec.solver
            .threshold
            .as_ref()
            .map_or_else(|| "the solver's default".to_string(), |t| format!("{:e}", t.value))
    );
    if let Some(n) = &p.noise {
        let used = if spec.solver.kind.value == SolverKind::RiskSensitive {
            ""
        } else {
            " (for --solver risk_sensitive)"
        };
        let _ = write!(
            s,
            "\nrisk-sensitive{used}: σ = {}, warm start {}, recursion {}",
            n.sigma()
                .map_or_else(|| "not given (--sigma)".to_string(), |x| format!("{x:e}")),
            match n.warm_start() {
                WarmStart::Fddp => "fddp",
                WarmStart::None => "none",
            },
            n.recursion().word()
        );
        let _ = write!(s, "\nnoise: {}", n.summary());
    }
    s
}

/// `frictionCone×4 stateReg …`.
fn compact_costs(terms: &[(String, usize)]) -> String {
    terms
        .iter()
        .map(|(b, c)| if *c == 1 { b.clone() } else { format!("{b}×{c}") })
        .collect::<Vec<_>>()
        .join(" ")
}
