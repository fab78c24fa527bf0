//! Plan the Solo12 trot of the paper's Table I with the kino-dynamic
//! planner: the contact plan from `problems/plans/solo12_trot.yaml`, the
//! centroidal momentum plan (SCP on clarabel), then the whole-body motion
//! (FDDP on kinematic models) that follows it. Run with
//! `cargo run --release --example plan_trot [-- --figure DIR]`.

use crocus::dsl::plan_file::read_plan;
use crocus::plan::{kinodynamic, CentroidalProblem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ANCHOR: plan
    let root = env!("CARGO_MANIFEST_DIR");
    let file = read_plan(format!("{root}/problems/plans/solo12_trot.yaml"))?;
    let problem: &CentroidalProblem = &file.problem;
    let plan = kinodynamic(problem, &file.robot, &file.q0, &file.settings)?;
    // ANCHOR_END: plan
    // ANCHOR: check
    let cp = &plan.centroidal;
    let wb = &plan.whole_body;
    println!(
        "{} knots, {} stances; centroidal: {} subproblems, exact dynamics defect {:.1e} before the rollout",
        problem.plan.knots(),
        problem.plan.stances().len(),
        cp.iterations.len(),
        cp.scp_defect
    );
    println!(
        "whole body: {} FDDP iterations; CoM within {:.1e} m, stance feet within {:.1e} m, \
         momentum within {:.1e} kg·m/s and {:.1e} kg·m²/s of the plan",
        wb.iterations, wb.com_error, wb.stance_error, wb.lmom_error, wb.amom_error
    );
    // ANCHOR_END: check
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--figure") {
        let dir = std::path::PathBuf::from(args.get(i + 1).ok_or("--figure needs a directory")?);
        std::fs::create_dir_all(&dir)?;
        for f in crocus::experiment::plan_figure::plan_figure(&dir, &problem.plan, &plan)? {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}
