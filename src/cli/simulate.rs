//! `crocus simulate SOLUTION.json`: plays a solution's feedback policy in
//! the penalty-contact simulator and writes `simulation.json`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use crocus::dsl::RobotSource;
use crocus::report::read::{self, ResultsFile};
use crocus::report::{slug, SimulationLog};
use crocus::sim::{block_is_valid, play_solution, SimParams, SolutionPlay, CONTROL_DT};

/// The command's arguments.
pub struct Args {
    pub file: PathBuf,
    pub out: Option<PathBuf>,
    /// `x,y,sx,sy,h` each: boxes on the floor.
    pub blocks: Vec<String>,
    pub torque_limit: Option<f64>,
    pub robot: Option<RobotSource>,
    pub quiet: bool,
}

/// Runs the command; the message of a failure.
pub fn run(args: &Args) -> Result<ExitCode, String> {
    let file = &args.file;
    let solution = match read::read(file).map_err(|e| e.to_string())? {
        ResultsFile::Solution(s) => s,
        ResultsFile::Simulation(_) => {
            return Err(format!(
            "{}: this is a simulation already; `crocus simulate` plays a solution.json (`crocus view` shows this file)",
            file.display()
        ))
        }
    };
    let (robot, model) =
        read::load_robot(file, solution.robot.as_ref(), args.robot.as_ref()).map_err(|e| e.to_string())?;
    let model = Arc::new(model);
    let Some(times) = &solution.times else {
        return Err(format!(
            "{}: no `times` recorded (written by an older crocus, or a problem whose knots have no duration): \
             solve its problem file again with `crocus solve FILE.yaml --out DIR`",
            file.display()
        ));
    };
    let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if solution.xs[0].len() != model.nq + model.nv {
        return Err(format!(
            "{}: its states have {} numbers but the robot {} has nq + nv = {}",
            file.display(),
            solution.xs[0].len(),
            robot.urdf.display(),
            model.nq + model.nv
        ));
    }
    let mut feet: Vec<String> = solution
        .phases
        .iter()
        .flat_map(|p| p.contacts.iter().cloned())
        .collect();
    feet.sort();
    feet.dedup();
    let first: Vec<String> = solution.phases.first().map(|p| p.contacts.clone()).unwrap_or_default();
    let mut blocks = Vec::new();
    for b in &args.blocks {
        let v: Vec<f64> = b
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| block_usage(b))?;
        let v: [f64; 5] = v.try_into().map_err(|_| block_usage(b))?;
        if !block_is_valid(&v) {
            return Err(block_usage(b));
        }
        blocks.push(v);
    }
    if solution.K.is_empty() {
        return Err(format!(
            "{}: the file holds a motion without feedback gains (a planned reference); \
             solve a problem on it and simulate that solution",
            file.display()
        ));
    }
    let play = SolutionPlay {
        xs: &solution.xs,
        us: &solution.us,
        gains: &solution.K,
        durations: &durations,
        feet: &feet,
        stance: &first,
        blocks: &blocks,
        torque_limit: args.torque_limit,
    };
    let (log, _) = play_solution(model.clone(), &play).map_err(|e| format!("{}: {e}", file.display()))?;
    let params = SimParams::default();
    let controller = if solution.solver.is_empty() {
        "policy".to_string()
    } else {
        solution.solver.clone()
    };
    let (kp, kd) = if solution.Kp_norm.len() == solution.K.len() {
        (solution.Kp_norm.clone(), solution.Kd_norm.clone())
    } else {
        solution
            .K
            .iter()
            .map(|k| crocus::report::impedance(k, model.nv))
            .unzip()
    };
    let record = SimulationLog {
        controller: controller.clone(),
        problem: solution.problem.clone(),
        robot: Some(robot),
        contacts: feet,
        playback: &log,
        every: (CONTROL_DT / params.dt).round() as usize,
        knot_times: times.clone(),
        Kp_norm: kp,
        Kd_norm: kd,
    };
    let out = args.out.clone().unwrap_or_else(|| default_out(file, &controller));
    let written = record.write(&out).map_err(|e| e.to_string())?;
    if !args.quiet {
        let end = log.t.last().copied().unwrap_or(0.0);
        println!(
            "played {} of {} knots ({end:.3} s at 1 kHz){}",
            log.knots_played(),
            solution.us.len(),
            match log.diverged_at {
                Some(t) => format!("; the state diverged at {t:.4} s"),
                None => String::new(),
            }
        );
    }
    println!("wrote {}", written.display());
    Ok(if log.diverged_at.is_some() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn block_usage(b: &str) -> String {
    format!("--block {b}: five numbers x,y,sx,sy,h (m), finite, the sizes and height positive")
}

/// `DIR/simulation.json` beside `DIR/solution.json`, else `STEM.simulation.json`.
fn default_out(file: &Path, controller: &str) -> PathBuf {
    let dir = file.parent().unwrap_or(Path::new("."));
    if file.file_name().is_some_and(|n| n == "solution.json") {
        dir.join("simulation.json")
    } else {
        let stem = file
            .file_stem()
            .map_or_else(|| slug(controller), |s| s.to_string_lossy().into_owned());
        dir.join(format!("{stem}.simulation.json"))
    }
}
