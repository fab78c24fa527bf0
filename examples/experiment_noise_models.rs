//! The paper's first experiment (§IV-A) in its first form: the Solo12 single
//! step (`problems/solo12/single_step.yaml`) with a 3 cm block under the
//! front-left landing spot, played back at 1 kHz in the penalty simulator
//! for DDP and the four noise models, with both recursions of the
//! risk-sensitive solver:
//! - `exact` at σ = 1 (σ = 5 and above break down for this noise);
//! - `ral2021`, the original code's recursion, at σ = −7.5 (the committed
//!   script's value; research note §2.6).
//!
//! Noise (paper §IV): Ω = 1e-6·I; the full state measured with
//! Γ_fs = 5e-3·I (predictor form); from the swing's apex until 4 knots
//! after the planned touchdown, SwingJoints adds 5e-2 / 1e-2 on the swing
//! leg's joints, Unconstrained and Contact add Γ_c = 5e-4 / 1e-4 at the
//! foot (eqs. 22–24). Each risk-sensitive solve starts from DDP's solution.
//!
//! Prints the table: |Kp| and |Kd| at 0.43 s, their ratio DDP / model, the
//! first front-left contact, the peak front-left normal force, and whether
//! the base stayed on its plan. With `--out DIR` it also writes
//! `summary.json`, `table.md` and `fl_force.svg`.
//!
//! `cargo run --release --example experiment_noise_models [-- --out DIR]`

use std::fmt::Write as _;

use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances};
use crocus::noise::{Channel, MeasurementForm, Noise};
use crocus::report::{impedance, Solution};
use crocus::sim::{play, Block, Playback, PlaybackOptions, SimParams, Simulator, Terrain};
use crocus::solver::{Fddp, RiskSensitive, RiskSensitiveRal2021, Solver};
use plotters::prelude::*;

const PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/single_step.yaml");
const FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
/// The knot of the paper's heat maps (0.43 s: the block's contact there).
const IMPACT_KNOT: usize = 43;

struct Run {
    name: String,
    kp: f64,
    kd: f64,
    touch: Option<f64>,
    peak: f64,
    base_error: f64,
    upright: bool,
    log: Playback,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(std::path::PathBuf::from(args.next().ok_or("--out needs a directory")?)),
            _ => return Err(format!("unknown argument `{a}` (expected --out DIR)").into()),
        }
    }
    let p = crocus::dsl::load(PATH)?;
    let model = p.model.clone().ok_or("a multibody problem")?;
    let durations = p.knot_durations().ok_or("knots of known duration")?;
    let window = landing_window(&p.contact_plan().ok_or("a contact plan")?, 4);
    let (xs, us) = p.guess.clone().ok_or("a guess")?;
    let (horizon, ndx) = (p.problem.horizon(), p.problem.ndx());
    let mut fddp = Fddp::new(p.problem);
    let report = fddp.solve_from(&xs, &us, false)?;
    let ddp = Solution::from_solver("single_step", &fddp, &report);

    // ANCHOR: controllers
    let models = [
        ("Uniform", ContactModel::Uniform),
        (
            "SwingJoints",
            ContactModel::SwingJoints {
                position: 5e-2,
                velocity: 1e-2,
            },
        ),
        ("Unconstrained", ContactModel::Unconstrained(FootVariances::paper())),
        ("Contact", ContactModel::Contact(FootVariances::paper())),
    ];
    let mut controllers = vec![("DDP".to_string(), ddp.clone())];
    for (recursion, sigma) in [("exact", 1.0), ("ral2021", -7.5)] {
        for (name, m) in &models {
            let full = Channel::isotropic("Γ_fs", ndx, 5e-3)?;
            let ms = ContactNoise::new(full, *m).measurements(&model, &ddp.xs[..horizon], &window)?;
            let noise = Noise {
                process: vec![Channel::isotropic("Ω", ndx, 1e-6)?; horizon],
                measurement: Some((MeasurementForm::Predictor, ms)),
                initial: Channel::none(ndx),
            };
            let problem = crocus::dsl::load(PATH)?.problem;
            let label = format!("Risk-{name} ({recursion}, σ = {sigma})");
            let solution = if recursion == "exact" {
                let mut rs = RiskSensitive::new(problem, noise, sigma)?;
                let r = rs.solve_from(&ddp.xs, &ddp.us, true)?;
                Solution::from_risk_sensitive(&label, &rs, &r)
            } else {
                let mut rs = RiskSensitiveRal2021::new(problem, noise, sigma)?;
                let r = rs.solve_from(&ddp.xs, &ddp.us, true)?;
                Solution::from_ral2021(&label, &rs, &r)
            };
            controllers.push((label, solution));
        }
    }
    // ANCHOR_END: controllers

    // ANCHOR: simulate
    // The floor at the plan's foot height, the block under the landing spot.
    let mut sim = Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default())?;
    sim.reset(&ddp.xs[0][..model.nq], &ddp.xs[0][model.nq..])?;
    let fl = sim.frame_position(model.frame_id("FL_FOOT").ok_or("no FL_FOOT")?);
    let terrain = Terrain {
        floor: fl.z,
        blocks: vec![Block::on_floor(fl.x + 0.08, fl.y, 0.1, 0.1, 0.03, fl.z)],
    };
    let mut runs = Vec::new();
    for (name, solution) in &controllers {
        let mut sim = Simulator::new(model.clone(), &FEET, terrain.clone(), SimParams::default())?;
        let log = play(&mut sim, &solution.policy(&durations), &PlaybackOptions::default())?;
        let (kp, kd) = impedance(&solution.K[IMPACT_KNOT], model.nv);
        let touch = (0..log.len())
            .find(|&i| log.t[i] > 0.15 && log.forces(i)[0][2] > 0.0)
            .map(|i| log.t[i]);
        let peak = (0..log.len()).map(|i| log.forces(i)[0][2]).fold(0.0, f64::max);
        let base_error = (0..log.knots_played())
            .map(|k| log.error(k)[..3].iter().map(|e| e * e).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        // Upright: played to the end, the base within 5 cm of its plan.
        let upright = log.diverged_at.is_none() && log.knots_played() == horizon && base_error < 0.05;
        runs.push(Run {
            name: name.clone(),
            kp,
            kd,
            touch,
            peak,
            base_error,
            upright,
            log,
        });
    }
    // ANCHOR_END: simulate

    let mut table = String::from(
        "| controller | \\|Kp\\| at 0.43 s | \\|Kd\\| | \\|Kp_DDP\\|/\\|Kp\\| | \\|Kd_DDP\\|/\\|Kd\\| | first FL contact (s) | peak FL force (N) | max base error (m) | upright |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let (kp0, kd0) = (runs[0].kp, runs[0].kd);
    for r in &runs {
        writeln!(
            table,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {:.1} | {:.4} | {} |",
            r.name,
            r.kp,
            r.kd,
            kp0 / r.kp,
            kd0 / r.kd,
            r.touch.map_or("—".into(), |t| format!("{t:.3}")),
            r.peak,
            r.base_error,
            if r.upright { "yes" } else { "no" }
        )?;
    }
    print!("{table}");
    if let Some(dir) = out {
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("table.md"), &table)?;
        let rows: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                serde_json::json!({
                    "controller": r.name, "kp": r.kp, "kd": r.kd, "kp_ratio": kp0 / r.kp, "kd_ratio": kd0 / r.kd,
                    "first_contact": r.touch, "peak_fl_force": r.peak, "max_base_error": r.base_error, "upright": r.upright,
                })
            })
            .collect();
        let summary = serde_json::json!({ "experiment": "noise_models", "impact_knot": IMPACT_KNOT, "runs": rows });
        std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
        plot_forces(&dir.join("fl_force.svg"), &runs)?;
        println!("wrote {}", dir.display());
    }
    Ok(())
}

/// The front-left normal force of every run around the landing.
fn plot_forces(file: &std::path::Path, runs: &[Run]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(file, (960, 540)).into_drawing_area();
    root.fill(&WHITE)?;
    let peak = runs.iter().map(|r| r.peak).fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Solo12 single step onto a 3 cm block: front-left normal force",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.4..0.66, 0.0..1.05 * peak)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("f_z (N)")
        .light_line_style(WHITE)
        .draw()?;
    let colours = [
        BLACK,
        BLUE,
        GREEN,
        MAGENTA,
        RED,
        CYAN,
        RGBColor(200, 120, 0),
        RGBColor(120, 0, 200),
        RGBColor(0, 120, 120),
    ];
    for (r, &c) in runs.iter().zip(colours.iter().cycle()) {
        // Every 0.5 ms (the impact transients last a few ms).
        let points = (0..r.log.len())
            .step_by(5)
            .filter(|&i| r.log.t[i] >= 0.4)
            .map(|i| (r.log.t[i], r.log.forces(i)[0][2]));
        chart
            .draw_series(LineSeries::new(points, c))?
            .label(r.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
