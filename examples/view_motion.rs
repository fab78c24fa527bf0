//! The viewer from Rust: solves the Solo12 single step of
//! `problems/solo12/single_step.yaml`, plays its policy in the simulator
//! with a 2 cm block where the stepping foot lands, writes the solution and
//! the simulation log, and the page that shows both overlaid
//! (what `crocus solve`, `crocus simulate` and `crocus view` do).
//!
//! `cargo run --release --example view_motion [-- OUT_DIR]`

use std::path::PathBuf;

use crocus::report::{SimulationLog, Solution, Timeline};
use crocus::sim::{play, Block, PlaybackOptions, SimParams, Simulator, Terrain};
use crocus::solver::{Fddp, Solver};
use crocus::view::{self, ViewOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| std::env::temp_dir().join("crocus-view-motion"), PathBuf::from);
    // ANCHOR: solve
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/single_step.yaml");
    let problem = crocus::dsl::load(file)?;
    let durations = problem.knot_durations().ok_or("knots of unknown duration")?;
    let model = problem.model.clone().ok_or("no robot")?;
    // What solution.json records for the viewer: the robot, the knots' times, the phases.
    let (robot, timeline) = (problem.robot.clone(), Timeline::of(&problem));
    let (xs, us) = problem.guess.clone().unwrap_or_default();
    let mut fddp = Fddp::new(problem.problem);
    let report = fddp.solve_from(&xs, &us, false)?;
    let solution = Solution {
        robot: robot.clone(),
        timeline,
        ..Solution::from_solver(&problem.name, &fddp, &report)
    };
    solution.write(&out, false)?;
    // ANCHOR_END: solve

    // ANCHOR: simulate
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let mut sim = Simulator::new(model.clone(), &feet, Terrain::flat(), SimParams::default())?;
    let last = solution.xs.last().ok_or("no states")?;
    sim.reset(&last[..model.nq], &last[model.nq..])?;
    let landing = sim.frame_position(model.frame_id("FL_FOOT").ok_or("no FL_FOOT")?);
    let x0 = &solution.xs[0];
    sim.reset(&x0[..model.nq], &x0[model.nq..])?;
    let floor = sim.frame_position(model.frame_id("FL_FOOT").ok_or("no FL_FOOT")?).z;
    let terrain = Terrain {
        floor,
        blocks: vec![Block::on_floor(landing.x, landing.y, 0.1, 0.1, 0.02, floor)],
    };
    let mut sim = Simulator::new(model.clone(), &feet, terrain, SimParams::default())?;
    let log = play(&mut sim, &solution.policy(&durations), &PlaybackOptions::default())?;
    let mut knot_times = vec![0.0];
    knot_times.extend(durations.iter().scan(0.0, |t, d| {
        *t += d;
        Some(*t)
    }));
    let record = SimulationLog {
        controller: "FDDP on a block".into(),
        problem: problem.name.clone(),
        robot,
        contacts: feet.iter().map(|f| f.to_string()).collect(),
        playback: &log,
        every: 10, // the log is at the simulator's 10 kHz: keep 1 kHz
        knot_times,
        Kp_norm: solution.Kp_norm.clone(),
        Kd_norm: solution.Kd_norm.clone(),
    };
    let simulation = record.write(&out.join("simulation.json"))?;
    // ANCHOR_END: simulate

    // ANCHOR: view
    let files = [out.join("solution.json"), simulation];
    let html = view::page(&files, &ViewOptions::default())?.html;
    let page = out.join("single_step.html");
    std::fs::write(&page, &html)?;
    // ANCHOR_END: view
    println!(
        "FDDP: {} iterations, cost {:.6}; simulated {:.3} s{}",
        report.history.len(),
        report.cost,
        log.t.last().copied().unwrap_or(0.0),
        log.diverged_at
            .map_or(String::new(), |t| format!(" (diverged at {t:.3} s)"))
    );
    println!("wrote {} ({:.0} kB)", page.display(), html.len() as f64 / 1e3);
    Ok(())
}
