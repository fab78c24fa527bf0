//! Planned references as files: `reference.json` (the kino-dynamic plan:
//! states at the knot rate, contact schedule, forces, footholds, the
//! centroidal plan and how well the two stages agree) and `motion.json` (the
//! same motion as a solution file, which `crocus view` animates).

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::solution::{number, numbers, pretty};
use super::{Solution, Timeline, WriteError};
use crate::dsl::{PhaseSummary, RobotSource};
use crate::plan::{ContactPlan, KinodynamicPlan};
use crate::solver::{PhaseTimes, SolveReport, SolveStatus};

/// The identifier of the reference format (`"format"` in the file).
pub const REFERENCE_FORMAT: &str = "crocus-reference";

/// `[[x, y, z], …]`.
fn rows3(v: &[[f64; 3]]) -> Value {
    Value::Array(v.iter().map(|r| numbers(r)).collect())
}

/// The JSON of a kino-dynamic plan named `name` (see the module documentation).
pub fn reference_json(name: &str, plan: &ContactPlan, kd: &KinodynamicPlan, robot: &RobotSource) -> Value {
    let n = plan.knots();
    let wb = &kd.whole_body;
    let contact = plan.contact_rows();
    let stances: Vec<Value> = plan
        .stances()
        .iter()
        .map(|s| json!({"foot": plan.feet()[s.foot], "start": s.start, "end": s.end, "position": numbers(&s.position)}))
        .collect();
    let cp = &kd.centroidal;
    let rounds: Vec<Value> = kd
        .rounds
        .iter()
        .map(|r| {
            json!({"scp_iterations": r.scp_iterations, "fddp_iterations": r.fddp_iterations,
                   "lmom_error": number(r.lmom_error), "amom_error": number(r.amom_error)})
        })
        .collect();
    json!({
        "format": REFERENCE_FORMAT,
        "version": 1,
        "name": name,
        "robot": super::robot_json(robot),
        "dt": plan.dt(),
        "knots": n,
        "feet": plan.feet(),
        "q": Value::Array(wb.q.iter().map(|q| numbers(q)).collect()),
        "v": Value::Array(wb.v.iter().map(|v| numbers(v)).collect()),
        "contact": contact,
        "forces": Value::Array(cp.forces.iter().map(|f| rows3(f)).collect()),
        "stances": stances,
        "centroidal": {
            "com": rows3(&cp.com), "lmom": rows3(&cp.lmom), "amom": rows3(&cp.amom),
            "cost": number(cp.cost), "scp_defect": number(cp.scp_defect),
        },
        "whole_body": {
            "com": rows3(&wb.com),
            "momentum": Value::Array(wb.momentum.iter().map(|h| numbers(h)).collect()),
        },
        "check": {
            "converged": kd.converged, "rounds": rounds,
            "lmom_error": number(wb.lmom_error), "amom_error": number(wb.amom_error),
            "com_error": number(wb.com_error), "stance_error": number(wb.stance_error),
        },
    })
}

/// The planned motion as a solution (states `(q, v)`, the velocities as the
/// controls of its kinematic stage, no gains), with its contact phases, for
/// `crocus view`.
pub fn motion_solution(name: &str, plan: &ContactPlan, kd: &KinodynamicPlan, robot: &RobotSource) -> Solution {
    let wb = &kd.whole_body;
    let n = plan.knots();
    let xs: Vec<Vec<f64>> =
        wb.q.iter()
            .zip(&wb.v)
            .map(|(q, v)| q.iter().chain(v).copied().collect())
            .collect();
    let times = (0..=n).map(|t| t as f64 * plan.dt()).collect();
    // One phase per run of knots with the same feet on the ground.
    let mut phases: Vec<PhaseSummary> = Vec::new();
    let feet_at = |t: usize| -> Vec<usize> { (0..plan.feet().len()).filter(|&f| plan.in_contact(t, f)).collect() };
    let mut first = 0;
    for t in 1..=n {
        if t == n || feet_at(t) != feet_at(first) {
            let on = feet_at(first);
            let name_of = |f: &usize| plan.feet()[*f].clone();
            phases.push(PhaseSummary {
                name: format!("phase {}", phases.len()),
                kind: "contact",
                first,
                knots: t - first,
                dt: Some(plan.dt()),
                contacts: on.iter().map(name_of).collect(),
                swing: (0..plan.feet().len())
                    .filter(|f| !on.contains(f))
                    .map(|f| name_of(&f))
                    .collect(),
                costs: Vec::new(),
                terms: Vec::new(),
                constraints: Vec::new(),
            });
            first = t;
        }
    }
    Solution {
        problem: name.to_string(),
        solver: "kino-dynamic planner".to_string(),
        report: SolveReport {
            status: if kd.converged {
                SolveStatus::Converged
            } else {
                SolveStatus::MaxIterations
            },
            iter: kd.rounds.len(),
            cost: kd.centroidal.cost,
            stop: wb.lmom_error.max(wb.amom_error),
            preg: 0.0,
            is_feasible: true,
            history: Vec::new(),
            phases: PhaseTimes::default(),
        },
        xs,
        // The kinematic stage's controls: the joint velocities.
        us: wb.v[..n].to_vec(),
        K: Vec::new(),
        k: Vec::new(),
        Kp_norm: Vec::new(),
        Kd_norm: Vec::new(),
        risk: None,
        robot: Some(robot.clone()),
        timeline: Some(Timeline { times, phases }),
        problem_file: None,
    }
}

/// Writes `reference.json` and `motion.json` into `dir`; the paths written.
///
/// # Errors
/// [`WriteError`] naming the file that could not be written.
pub fn write_reference(
    dir: &Path,
    name: &str,
    plan: &ContactPlan,
    kd: &KinodynamicPlan,
    robot: &RobotSource,
) -> Result<Vec<PathBuf>, WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = dir.join("reference.json");
    let mut text = String::new();
    pretty(&reference_json(name, plan, kd, robot), 0, &mut text);
    std::fs::write(&path, text + "\n").map_err(|source| WriteError {
        path: path.clone(),
        source,
    })?;
    let motion = motion_solution(name, plan, kd, robot).write_json(&dir.join("motion.json"))?;
    Ok(vec![path, motion])
}
