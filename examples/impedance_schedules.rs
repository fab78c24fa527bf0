//! The impedance schedules of the Solo12 single-leg swing
//! (`problems/solo12/swing.yaml`: the front-left foot steps 8 cm forward
//! with a 10 cm apex, planned touch-down at 0.55 s) for DDP and for the
//! risk-sensitive solver with the paper's four noise models (§III-C, §IV):
//! Ω = 1e-6·I process noise, the full state measured with Γ_fs = 5e-3·I
//! (predictor form), and from the swing's apex until 4 knots after the
//! planned touch-down
//! - Uniform: nothing more;
//! - SwingJoints: 5e-2 (rad²) on the swing leg's joint positions and 1e-2
//!   on their velocities;
//! - Unconstrained: Γ_c = 5e-4 (position), 1e-4 (velocity) at the foot,
//!   mapped by the minimum-norm inverse of eq. (22);
//! - Contact: the same, projected into the null space of the stance feet
//!   (eqs. 23–24).
//!
//! Each risk-sensitive solve starts from DDP's solution (the paper's
//! protocol) and converges. Prints `|Kp|`, `|Kd|` (Frobenius norms of the
//! position and velocity columns of `K`) around the landing and, with
//! `--svg FILE`, plots them against time with their ratios to DDP's.
//!
//! `cargo run --release --example impedance_schedules -- [--sigma S] [--svg FILE]`

use crocus::linalg::Mat;
use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances, KnotContacts};
use crocus::noise::{Channel, MeasurementForm, Noise};
use crocus::solver::{Ddp, RiskSensitive, Solver};
use plotters::prelude::*;

const PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/swing.yaml");

/// `(|Kp|, |Kd|)`: Frobenius norms of `K[:, :nv]` and `K[:, nv:]`.
fn impedance(k: &Mat<f64>) -> (f64, f64) {
    crocus::report::impedance(k, k.ncols() / 2)
}

/// One controller's schedule: its name and `(|Kp|, |Kd|)` per knot.
struct Schedule {
    name: &'static str,
    sigma: String,
    gains: Vec<(f64, f64)>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sigma = 5e-5;
    let mut svg = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--sigma" => sigma = args.next().ok_or("--sigma needs a value")?.parse()?,
            "--svg" => svg = Some(args.next().ok_or("--svg needs a file")?),
            _ => return Err(format!("unknown argument `{a}` (expected --sigma S, --svg FILE)").into()),
        }
    }
    let p = crocus::dsl::load(PATH)?;
    let (xs0, us0) = p.guess.clone().ok_or("the swing has a quasi-static guess")?;
    let model = p.model.clone().ok_or("a multibody problem")?;
    let plan = p.contact_plan().ok_or("a multibody problem")?;
    let touchdown = p.first_touchdown().ok_or("the swing lands")?;
    let window = landing_window(&plan, 4);
    let (horizon, ndx, dt) = (p.problem.horizon(), p.problem.ndx(), 0.01);

    let mut ddp = Ddp::new(p.problem);
    let r = ddp.solve_from(&xs0, &us0, false)?;
    println!("DDP: {} iterations, cost {:.6e}", r.iter, r.cost);
    let mut schedules = vec![Schedule {
        name: "DDP",
        sigma: String::new(),
        gains: ddp.K().iter().map(impedance).collect(),
    }];

    let models = [
        ("Risk-Uniform", ContactModel::Uniform),
        (
            "Risk-SwingJoints",
            ContactModel::SwingJoints {
                position: 5e-2,
                velocity: 1e-2,
            },
        ),
        (
            "Risk-Unconstrained",
            ContactModel::Unconstrained(FootVariances::paper()),
        ),
        ("Risk-Contact", ContactModel::Contact(FootVariances::paper())),
    ];
    for (name, contact) in models {
        // The measurement noise along DDP's trajectory, as the paper's
        // models evaluate it at the nominal states.
        let measurements = ContactNoise::new(Channel::isotropic("Γ_fs", ndx, 5e-3)?, contact).measurements(
            &model,
            &ddp.xs()[..horizon],
            &window,
        )?;
        let noise = Noise {
            process: vec![Channel::isotropic("Ω", ndx, 1e-6)?; horizon],
            measurement: Some((MeasurementForm::Predictor, measurements)),
            initial: Channel::none(ndx),
        };
        let mut rs = RiskSensitive::new(crocus::dsl::load(PATH)?.problem, noise, sigma)?;
        let r = rs.solve_from(ddp.xs(), ddp.us(), true)?;
        println!(
            "{name} (σ = {sigma:e}): {} iterations, objective {:.6e}, deterministic cost {:.6e}",
            r.iter,
            rs.objective(),
            r.cost
        );
        schedules.push(Schedule {
            name,
            sigma: format!("{sigma:e}"),
            gains: rs.K().iter().map(impedance).collect(),
        });
    }

    println!("\n{:>6} {:>19}  |Kp| (and |Kd|) of", "t (s)", "");
    print!("{:>6}", "");
    for s in &schedules {
        print!(" {:>19}", s.name);
    }
    println!();
    for t in (touchdown - 8..touchdown + 4).filter(|&t| t < horizon && ddp.K()[t].nrows() > 0) {
        print!("{:>6.2}", t as f64 * dt);
        for s in &schedules {
            let (kp, kd) = s.gains[t];
            print!(" {:>10.4} ({:>6.2})", kp, kd);
        }
        println!();
    }
    if let Some(file) = svg {
        plot(&file, &schedules, &window, touchdown, dt)?;
        println!("\nwrote {file}");
    }
    Ok(())
}

/// Four panels: `|Kp|`, `|Kd|` against time, and their ratios to DDP's,
/// the uncertain window (apex to touch-down + 4 knots) shaded.
fn plot(
    file: &str,
    schedules: &[Schedule],
    window: &[KnotContacts],
    touchdown: usize,
    dt: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    // plotters measures text with a registered font: crocus bundles one.
    crocus::experiment::register_font();
    let root = SVGBackend::new(file, (960, 680)).into_drawing_area();
    root.fill(&WHITE)?;
    let sigma = schedules.get(1).map_or(String::new(), |s| s.sigma.clone());
    let (title, body) = root.split_vertically(36);
    title.draw_text(
        &format!("Solo12 swing: impedance schedules of DDP and the risk-sensitive solver, σ = {sigma} (shaded: uncertain landing)"),
        &("sans-serif", 16).into_text_style(&title),
        (12, 10),
    )?;
    let panels = body.split_evenly((2, 2));
    let colours = [BLACK, BLUE, GREEN, MAGENTA, RED];
    // Knots with gains (the impulse knot has no control).
    let knots: Vec<usize> = (0..schedules[0].gains.len())
        .filter(|&t| schedules[0].gains[t].0 > 0.0)
        .collect();
    let apex = window.iter().position(|k| !k.swing.is_empty()).unwrap_or(0);
    let t_end = schedules[0].gains.len() as f64 * dt;
    for (panel, (title, which, ratio)) in panels.iter().zip([
        ("|Kp|", 0, false),
        ("|Kd|", 1, false),
        ("|Kp| / |Kp| of DDP − 1", 0, true),
        ("|Kd| / |Kd| of DDP − 1", 1, true),
    ]) {
        let value = |s: &Schedule, t: usize| {
            let g = if which == 0 { s.gains[t].0 } else { s.gains[t].1 };
            let d = if which == 0 {
                schedules[0].gains[t].0
            } else {
                schedules[0].gains[t].1
            };
            if ratio {
                g / d - 1.0
            } else {
                g
            }
        };
        let shown = if ratio { &schedules[1..] } else { schedules };
        let (lo, hi) = shown
            .iter()
            .flat_map(|s| knots.iter().map(move |&t| value(s, t)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let pad = 0.05 * (hi - lo).max(1e-12);
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .light_line_style(WHITE)
            .y_label_formatter(&|v| if ratio { format!("{v:.1e}") } else { format!("{v:.0}") })
            .draw()?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(apex as f64 * dt, lo - pad), ((touchdown + 4) as f64 * dt, hi + pad)],
            RGBColor(255, 200, 120).mix(0.3).filled(),
        )))?;
        for (s, c) in schedules.iter().zip(colours).skip(if ratio { 1 } else { 0 }) {
            chart
                .draw_series(LineSeries::new(knots.iter().map(|&t| (t as f64 * dt, value(s, t))), c))?
                .label(s.name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(match (which, ratio) {
                (0, false) => SeriesLabelPosition::LowerLeft,
                (_, false) => SeriesLabelPosition::UpperLeft,
                _ => SeriesLabelPosition::MiddleLeft,
            })
            .draw()?;
    }
    root.present()?;
    Ok(())
}
