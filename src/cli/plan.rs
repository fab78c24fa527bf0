//! `crocus plan FILE.yaml [--out DIR]`: the kino-dynamic planner on a plan
//! file; writes the reference (`reference.json`), the motion for `crocus
//! view` (`motion.json`) and the figure (`plan.svg`, `plan.png`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use crocus::dsl::plan_file::read_plan;
use crocus::dsl::RobotSource;
use crocus::plan::kinodynamic;

/// Plans; exit 0 on success, 1 when the planner fails or misses its
/// tolerance, 2 for a bad file.
pub fn run(file: &Path, out: Option<&Path>, quiet: bool) -> ExitCode {
    let pf = match read_plan(file) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let plan = &pf.problem.plan;
    if !quiet {
        println!(
            "plan `{}`: {} knots of {} s, {} feet, {} stances, mass {:.3} kg",
            pf.name,
            plan.knots(),
            plan.dt(),
            plan.feet().len(),
            plan.stances().len(),
            pf.problem.mass
        );
    }
    let start = Instant::now();
    let kd = match kinodynamic(&pf.problem, &pf.robot, &pf.q0, &pf.settings) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            return ExitCode::from(1);
        }
    };
    let elapsed = start.elapsed().as_secs_f64();
    if !quiet {
        for (i, r) in kd.rounds.iter().enumerate() {
            println!(
                "round {i}: centroidal {} subproblems, whole body {} FDDP iterations; momentum mismatch {:.2e} kg·m/s, {:.2e} kg·m²/s",
                r.scp_iterations, r.fddp_iterations, r.lmom_error, r.amom_error
            );
        }
    }
    let wb = &kd.whole_body;
    println!(
        "{} in {:.2} s ({} rounds): dynamics defect {:.1e}, CoM error {:.1e} m, stance feet within {:.1e} m, momentum mismatch {:.1e} / {:.1e}",
        if kd.converged { "planned" } else { "not converged" },
        elapsed,
        kd.rounds.len(),
        kd.centroidal.scp_defect,
        wb.com_error,
        wb.stance_error,
        wb.lmom_error,
        wb.amom_error
    );
    let dir: PathBuf = match out {
        Some(d) => d.to_path_buf(),
        None => {
            if !quiet {
                println!("(the plan is not written: give --out DIR)");
            }
            return if kd.converged {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            };
        }
    };
    let robot = RobotSource {
        urdf: std::fs::canonicalize(&pf.urdf).unwrap_or_else(|_| pf.urdf.clone()),
        free_flyer: true,
    };
    let mut written = match crocus::report::write_reference(&dir, &pf.name, plan, &kd, &robot) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match crocus::experiment::plan_figure::plan_figure(&dir, plan, &kd) {
        Ok(f) => written.extend(f),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    }
    for w in &written {
        println!("wrote {}", w.display());
    }
    if kd.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
