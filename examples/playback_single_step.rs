//! Playing a solved policy back in the simulator: the FDDP single step of
//! Solo12 (`problems/solo12/single_step.yaml`, the paper's first experiment)
//! on flat ground and with a 3 cm block under the front-left landing spot.
//! Prints when the foot first touches and the largest tracking error of the
//! base.
//!
//! `cargo run --release --example playback_single_step`

use crocus::report::Solution;
use crocus::sim::{play, Block, Playback, PlaybackOptions, SimParams, Simulator, Terrain};
use crocus::solver::{Fddp, Solver};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ANCHOR: solve
    let p = crocus::dsl::load(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/single_step.yaml"))?;
    let model = p.model.clone().ok_or("a multibody problem")?;
    let durations = p.knot_durations().ok_or("knots of known duration")?;
    let (xs, us) = p.guess.clone().ok_or("a guess")?;
    let mut fddp = Fddp::new(p.problem);
    let report = fddp.solve_from(&xs, &us, false)?;
    let solution = Solution::from_solver("single_step", &fddp, &report);
    let policy = solution.policy(&durations);
    // ANCHOR_END: solve

    // ANCHOR: play
    // The plan stands on its foot frames: the floor goes at their height.
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let mut sim = Simulator::new(model.clone(), &feet, Terrain::flat(), SimParams::default())?;
    let x0 = &solution.xs[0];
    sim.reset(&x0[..model.nq], &x0[model.nq..])?;
    let fl = sim.frame_position(model.frame_id("FL_FOOT").ok_or("no FL_FOOT")?);
    let flat = Terrain {
        floor: fl.z,
        blocks: vec![],
    };
    let block = Terrain {
        floor: fl.z,
        blocks: vec![Block::on_floor(fl.x + 0.08, fl.y, 0.1, 0.1, 0.03, fl.z)],
    };
    // u = ū − K (x ⊖ x̄) at 1 kHz.
    let options = PlaybackOptions::default();
    for (name, terrain) in [("flat ground", flat), ("3 cm block", block)] {
        let mut sim = Simulator::new(model.clone(), &feet, terrain, SimParams::default())?;
        let log = play(&mut sim, &policy, &options)?;
        report_run(name, &log);
    }
    // ANCHOR_END: play
    Ok(())
}

fn report_run(name: &str, log: &Playback) {
    let touch = (0..log.len()).find(|&i| log.t[i] > 0.15 && log.forces(i)[0][2] > 0.0);
    let base = (0..log.knots_played())
        .map(|k| log.error(k)[..3].iter().map(|e| e * e).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    match touch {
        Some(i) => println!("{name}: front-left contact at {:.3} s", log.t[i]),
        None => println!("{name}: no front-left contact"),
    }
    println!(
        "  largest base position error {base:.4} m; diverged: {:?}",
        log.diverged_at
    );
}
