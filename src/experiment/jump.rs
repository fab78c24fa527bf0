//! Experiment 2 of the paper (§IV-B): a jump with a flight phase, and a
//! plate that appears under the feet while the robot is in the air, so that
//! the feet touch down earlier than planned. DDP against Risk-Contact (the
//! contact noise on every airborne foot), under each recursion and σ the
//! file lists; every policy is played back at the control rate in the
//! penalty simulator, on flat ground and with the plate.
//!
//! Outputs: `table.md` and `summary.json` (per controller: the peak normal
//! force of the watched foot at landing, with the plate and on flat ground,
//! and its ratio to DDP's; the impulse `∫ f_z dt` over the 20 ms after the
//! first contact; the first contact with the plate and on flat
//! ground; the smallest normal force of any foot; the bounces (contact lost for
//! more than 5 ms after the first touchdown); the apex of the base; whether
//! it ended upright; the stance stiffness/damping ratios
//! `|Kp|/|Kd|` of the base and of the joints, averaged over the stance
//! after the planned touchdown), and, as SVG and PNG, `gains_and_errors`
//! (the paper's Figs. 6–7: `|Kp|`, `|Kd|` of the base and joint columns and
//! `|δq|`, `|δv|` against time, the flight shaded), `landing_force` (Fig. 8)
//! and `heights` (Fig. 9: the base and the watched foot above the floor,
//! the plate's top marked).

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot::{at_knot_starts, error_norms, figure, Drawn, Lines};
use super::{
    contact_noise, controllers, create, noise_section, simulator, solve_risk, window_start, write, write_logs,
    ExperimentError, Outcome, Reference,
};
use crate::dsl::tree::Node;
use crate::dsl::Source;
use crate::linalg::Mat;
use crate::noise::contact::{airborne, swing_window, ContactModel, FootVariances, WindowStart};
use crate::report::Solution;
use crate::sim::{play_observed, Block, KnotObserver, Playback, PlaybackOptions, Policy, SimError, Simulator, Terrain};

const KEYS: &[&str] = &[
    "experiment",
    "description",
    "problem",
    "watch",
    "plate",
    "noise",
    "controllers",
    "nominal",
    "simulator",
];

/// Contact lost for longer than this after the first touchdown is a bounce (s).
const BOUNCE: f64 = 5e-3;

/// The landing impulse is the normal force integrated over this long after
/// the first contact (s).
const IMPULSE_WINDOW: f64 = 0.02;

/// Sets the terrain with the plate at the start of knot `at`.
struct PlateAt {
    at: usize,
    terrain: Terrain,
}

impl KnotObserver for PlateAt {
    fn before_knot(&mut self, k: usize, sim: &mut Simulator) -> Result<(), SimError> {
        if k == self.at {
            sim.set_terrain(self.terrain.clone())?;
        }
        Ok(())
    }
}

/// One controller's playbacks and figures of merit.
struct Run {
    name: String,
    /// With the plate.
    log: Playback,
    /// Of the watched foot, with the plate: peak normal force (N), first
    /// contact after lift-off (s), bounces.
    peak: f64,
    touch: Option<f64>,
    /// `∫ f_z dt` over [`IMPULSE_WINDOW`] from the first contact (N·s).
    impulse: f64,
    bounces: usize,
    /// The same peak and first contact on flat ground.
    peak_flat: f64,
    touch_flat: Option<f64>,
    /// The smallest normal force of any foot, with the plate and on flat
    /// ground (N; never negative: the contacts are unilateral).
    min_force: f64,
    apex: f64,
    upright: bool,
    upright_flat: bool,
    /// `|Kp|/|Kd|` of the base and of the joint columns over the stance.
    stance_ratio: (f64, f64),
    /// `(|Kp| base, |Kd| base, |Kp| joints, |Kd| joints)` per knot.
    schedule: Vec<[f64; 4]>,
    /// `(t, base height, foot height)` above the floor, every 0.5 ms.
    heights: Vec<(f64, f64, f64)>,
}

/// The Frobenius norms of the four blocks of `K` (`nu × 2nv`): `Kp` base
/// (columns `0..6`), `Kd` base (`nv..nv+6`), `Kp` joints (`6..nv`), `Kd`
/// joints (`nv+6..2nv`), in the order `[Kp base, Kd base, Kp joints, Kd joints]`.
pub(crate) fn block_norms(k: &Mat<f64>, nv: usize) -> [f64; 4] {
    let norm = |c0: usize, c1: usize| {
        (c0..c1)
            .flat_map(|j| (0..k.nrows()).map(move |i| k[(i, j)] * k[(i, j)]))
            .sum::<f64>()
            .sqrt()
    };
    [norm(0, 6), norm(nv, nv + 6), norm(6, nv), norm(nv + 6, 2 * nv)]
}

pub(super) fn run(src: &Source, root: &Node, out: &Path, logs: bool) -> Result<Outcome, ExperimentError> {
    let e = |e| src.tree_error(e);
    let f = root.fields("the experiment", KEYS).map_err(e)?;
    let problem_path = src.resolve(&f.with("problem", |n, w| n.string(w)).map_err(e)?.value);
    let (params, control_dt) = simulator(&f, src)?;
    let watch = f
        .opt("watch", |n, w| n.string(w))
        .map_err(e)?
        .map(|a| (a.value, a.pos))
        .unwrap_or_else(|| ("FL_FOOT".to_string(), root.pos));
    // The plate.
    let pn = f.req("plate").map_err(e)?;
    let pf = pn.fields("plate", &["size", "height", "offset", "at"]).map_err(e)?;
    let size = pf.with("size", |n, w| n.fixed::<2>(w)).map_err(e)?;
    if size.value.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(src.error_at(size.pos, "plate.size: two positive numbers").into());
    }
    let height = pf.with("height", |n, w| n.positive(w)).map_err(e)?.value;
    let offset = pf
        .opt("offset", |n, w| n.fixed::<2>(w))
        .map_err(e)?
        .map_or([0.0; 2], |a| a.value);
    let at = pf.opt("at", |n, w| n.non_negative(w)).map_err(e)?;
    // The noise.
    let noise = noise_section(&f, src, &["from"], 0)?;
    let (process, full_state, after, foot) = (noise.process, noise.full_state, noise.after_touchdown, noise.foot);
    let start = window_start(&noise, src, WindowStart::LiftOff)?;
    let risks = controllers(&f, src)?;

    // The reference: FDDP on flat ground.
    let reference = Reference::solve(&problem_path, src, root.pos)?;
    let knot_times = reference.knot_times();
    let names = reference.feet();
    let Reference {
        ref model,
        ref durations,
        ref plan,
        ref feet,
        horizon,
        ref ddp,
        ..
    } = reference;
    let nq = model.nq;
    let nv = model.nv;
    let watched = feet.iter().position(|n| *n == watch.0).ok_or_else(|| {
        src.error_at(
            watch.1,
            format!(
                "watch: '{}' is not a contact frame of the problem (one of: {})",
                watch.0,
                feet.join(", ")
            ),
        )
    })?;
    // The flight: the knots with no foot in stance.
    let lift_off = plan.iter().position(|k| k.stance.is_empty());
    let touchdown = lift_off.and_then(|a| (a..plan.len()).find(|&t| !plan[t].stance.is_empty()));
    let (Some(lift_off), Some(touchdown)) = (lift_off, touchdown) else {
        return Err(src
            .error_at(
                root.pos,
                "the problem has no flight phase (knots with no foot in stance) followed by a landing",
            )
            .into());
    };
    let start_time = |k: usize| if k == 0 { 0.0 } else { knot_times[k - 1] };
    let flight = (start_time(lift_off), start_time(touchdown));
    let plate_knot = match &at {
        None => (lift_off + touchdown) / 2,
        Some(a) => {
            let k = knot_times.iter().position(|&t| t > a.value + 1e-9).unwrap_or(horizon);
            if !(lift_off..touchdown).contains(&k) {
                return Err(src
                    .error_at(
                        a.pos,
                        format!(
                            "plate.at: {} s is not in the flight ({:.3} s to {:.3} s)",
                            a.value, flight.0, flight.1
                        ),
                    )
                    .into());
            }
            k
        }
    };

    // The controllers: DDP and Risk-Contact on every airborne foot.
    let ids: Vec<usize> = feet.iter().filter_map(|n| model.frame_id(n)).collect();
    let window = swing_window(&airborne(plan, &ids), start, after);
    let mut solutions: Vec<Solution> = vec![ddp.clone()];
    for risk in &risks {
        let label = risk.label("Risk-Contact");
        let noise = contact_noise(
            &label,
            model,
            &ddp.xs[..horizon],
            &window,
            (process, full_state),
            ContactModel::Contact(FootVariances::isotropic(foot.0, foot.1)),
        )?;
        solutions.push(solve_risk(&label, &problem_path, noise, *risk, ddp)?);
    }

    // The floor at the feet's height, the plate centred under the planned
    // landing footprint.
    let mut sim = Simulator::new(model.clone(), &names, Terrain::flat(), params)?;
    let frames: Vec<usize> = sim.contacts().iter().map(|c| c.frame).collect();
    sim.reset(&ddp.xs[0][..nq], &ddp.xs[0][nq..])?;
    let floor = sim.frame_position(frames[0]).z;
    sim.reset(&ddp.xs[touchdown][..nq], &ddp.xs[touchdown][nq..])?;
    let (mut cx, mut cy) = (0.0, 0.0);
    for &id in &frames {
        let p = sim.frame_position(id);
        cx += p.x / frames.len() as f64;
        cy += p.y / frames.len() as f64;
    }
    let flat = Terrain { floor, blocks: vec![] };
    let plate = Block::on_floor(
        cx + offset[0],
        cy + offset[1],
        size.value[0],
        size.value[1],
        height,
        floor,
    );
    let with_plate = Terrain {
        floor,
        blocks: vec![plate],
    };
    let options = PlaybackOptions {
        control_dt,
        ..PlaybackOptions::default()
    };
    let planned_height = ddp.xs[0][2];
    // The stance after the planned touchdown, where the ratios are taken.
    let stance: Vec<usize> = (touchdown..horizon).collect();
    let mut runs = Vec::new();
    for (i, s) in solutions.iter().enumerate() {
        let nominal = if i > 0 && risks[i - 1].own { s } else { ddp };
        let policy = Policy {
            xs: &nominal.xs,
            us: &nominal.us,
            gains: &s.K,
            durations,
        };
        let play = |terrain: &Terrain| -> Result<Playback, ExperimentError> {
            let mut sim = Simulator::new(model.clone(), &names, flat.clone(), params)?;
            let mut observer = PlateAt {
                at: plate_knot,
                terrain: terrain.clone(),
            };
            Ok(play_observed(&mut sim, &policy, &options, &mut observer)?)
        };
        let log = play(&with_plate)?;
        let log_flat = play(&flat)?;
        let fz = |log: &Playback, j: usize| log.forces(j)[watched][2];
        // The first contact after the foot has left the ground (at or
        // after the planned lift-off).
        let first = |log: &Playback| {
            let from = (0..log.len()).find(|&j| log.t[j] >= flight.0 && fz(log, j) == 0.0)?;
            (from..log.len()).find(|&j| fz(log, j) > 0.0)
        };
        let peak_of =
            |log: &Playback| first(log).map_or(0.0, |j0| (j0..log.len()).map(|j| fz(log, j)).fold(0.0, f64::max));
        let touch = first(&log).map(|j| log.t[j]);
        // The rectangle rule on the log's samples.
        let impulse = first(&log).map_or(0.0, |j0| {
            (j0 + 1..log.len())
                .take_while(|&j| log.t[j] <= log.t[j0] + IMPULSE_WINDOW + 1e-12)
                .map(|j| fz(&log, j) * (log.t[j] - log.t[j - 1]))
                .sum()
        });
        let min_force = [&log, &log_flat]
            .iter()
            .flat_map(|l| (0..l.len()).flat_map(move |j| l.forces(j).iter().map(|f| f[2])))
            .fold(f64::INFINITY, f64::min);
        let mut bounces = 0;
        if let Some(j0) = first(&log) {
            let mut off_since: Option<f64> = None;
            for j in j0..log.len() {
                match (fz(&log, j) > 0.0, off_since) {
                    (false, None) => off_since = Some(log.t[j]),
                    (true, Some(t0)) => {
                        if log.t[j] - t0 > BOUNCE {
                            bounces += 1;
                        }
                        off_since = None;
                    }
                    _ => {}
                }
            }
        }
        let apex = (0..log.len()).map(|j| log.q(j)[2]).fold(f64::MIN, f64::max) - planned_height;
        // Upright: played to the end, the base within 5 cm and 0.3 rad of
        // the plan at the last knot.
        let upright_of = |log: &Playback| {
            log.diverged_at.is_none() && log.knots_played() == horizon && {
                let e = log.error(horizon - 1);
                let n = |r: std::ops::Range<usize>| e[r].iter().map(|x| x * x).sum::<f64>().sqrt();
                n(0..3) < 0.05 && n(3..6) < 0.3
            }
        };
        let schedule: Vec<[f64; 4]> = s.K.iter().map(|k| block_norms(k, nv)).collect();
        let mean = |f: &dyn Fn(&[f64; 4]) -> f64| {
            stance.iter().map(|&k| f(&schedule[k])).sum::<f64>() / stance.len().max(1) as f64
        };
        let stance_ratio = (mean(&|g| g[0] / g[1]), mean(&|g| g[2] / g[3]));
        let mut fk = Simulator::new(model.clone(), &names, flat.clone(), params)?;
        let mut heights = Vec::new();
        for j in (0..log.len()).step_by(5) {
            fk.reset(log.q(j), log.v(j))?;
            let z = fk.frame_position(frames[watched]).z;
            heights.push((log.t[j], log.q(j)[2] - floor, z - floor));
        }
        runs.push(Run {
            name: if i == 0 { "DDP".into() } else { s.problem.clone() },
            peak: peak_of(&log),
            peak_flat: peak_of(&log_flat),
            touch_flat: first(&log_flat).map(|j| log_flat.t[j]),
            impulse,
            min_force,
            touch,
            bounces,
            apex,
            upright: upright_of(&log),
            upright_flat: upright_of(&log_flat),
            stance_ratio,
            schedule,
            heights,
            log,
        });
    }

    // Outputs.
    create(out)?;
    let w = &watch.0;
    let r0 = (runs[0].peak, runs[0].stance_ratio);
    let mut table = format!(
        "| controller | peak {w} force (N) | vs DDP | on flat ground (N) | {w} impulse, 20 ms (N·s) | first {w} contact (s) | bounces | base apex (m) | upright (plate / flat) | stance \\|Kp\\|/\\|Kd\\| base | joints | joints vs DDP |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let yes = |b: bool| if b { "yes" } else { "no" };
    for r in &runs {
        let _ = writeln!(
            table,
            "| {} | {:.1} | {:+.1} % | {:.1} | {:.4} | {} | {} | {:.3} | {} / {} | {:.2} | {:.2} | {:.3} |",
            r.name,
            r.peak,
            100.0 * (r.peak / r0.0 - 1.0),
            r.peak_flat,
            r.impulse,
            r.touch.map_or("—".into(), |t| format!("{t:.4}")),
            r.bounces,
            r.apex,
            yes(r.upright),
            yes(r.upright_flat),
            r.stance_ratio.0,
            r.stance_ratio.1,
            r.stance_ratio.1 / r0.1 .1,
        );
    }
    let rows: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            serde_json::json!({
                "controller": r.name,
                "peak_force": r.peak,
                "peak_force_ratio": r.peak / r0.0,
                "peak_force_flat": r.peak_flat,
                "impulse_20ms": r.impulse,
                "first_contact": r.touch,
                "first_contact_flat": r.touch_flat,
                "min_normal_force": r.min_force,
                "bounces": r.bounces,
                "base_apex": r.apex,
                "upright": r.upright,
                "upright_flat": r.upright_flat,
                "stance_ratio_base": r.stance_ratio.0,
                "stance_ratio_joints": r.stance_ratio.1,
                "stance_ratio_base_vs_ddp": r.stance_ratio.0 / r0.1 .0,
                "stance_ratio_joints_vs_ddp": r.stance_ratio.1 / r0.1 .1,
            })
        })
        .collect();
    let plate_time = start_time(plate_knot);
    let summary = serde_json::json!({
        "experiment": "jump",
        "problem": problem_path.display().to_string(),
        "watched_foot": w,
        "flight": [flight.0, flight.1],
        "plate": {"center": [cx + offset[0], cy + offset[1]], "size": size.value, "height": height, "time": plate_time},
        "runs": rows,
    });
    let mut files = Vec::new();
    write(out, "table.md", &table, &mut files)?;
    let json = serde_json::to_string_pretty(&summary).expect("a JSON value");
    write(out, "summary.json", &json, &mut files)?;
    if logs {
        let played: Vec<_> = runs
            .iter()
            .zip(&solutions)
            .map(|(r, s)| (r.name.as_str(), s, &r.log))
            .collect();
        write_logs(out, &reference, &played, (control_dt, params.dt), &mut files)?;
    }
    figure!(out, "gains_and_errors", (1100, 1000), &mut files, |root| {
        plot_gains_and_errors(&root, &runs, &knot_times, flight, nv)
    });
    // From 20 ms before the earliest touchdown to 80 ms after it.
    let touch = runs.iter().filter_map(|r| r.touch).fold(flight.1, f64::min);
    let window = (touch - 0.02, touch + 0.08);
    figure!(out, "landing_force", (960, 420), &mut files, |root| {
        plot_landing_force(&root, &runs, watched, w, window)
    });
    figure!(out, "heights", (960, 640), &mut files, |root| {
        plot_heights(&root, &runs, w, height, plate_time)
    });
    Ok(Outcome { summary, table, files })
}

/// The paper's Figs. 6–7: the norms of the base and joint blocks of `Kp`
/// and `Kd` (from the start of each knot) and of the position and velocity
/// parts of `x ⊖ x̄` (at the end of each knot), with the plate, the flight
/// shaded.
fn plot_gains_and_errors<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Run],
    knot_times: &[f64],
    flight: (f64, f64),
    nv: usize,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(
        "Jump: impedance and tracking errors (plate in flight)",
        ("sans-serif", 18),
    )?;
    let panels = root.split_evenly((3, 2));
    let t_end = knot_times.last().copied().unwrap_or(1.0);
    let titles = ["|Kp| base", "|Kd| base", "|Kp| joints", "|Kd| joints", "|δq|", "|δv|"];
    for (p, (panel, title)) in panels.iter().zip(titles).enumerate() {
        let series: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .map(|r| {
                let points = match p {
                    0..4 => at_knot_starts(knot_times, r.schedule.iter().map(|g| g[p])),
                    4 => error_norms(&r.log, knot_times, 0..nv),
                    _ => error_norms(&r.log, knot_times, nv..2 * nv),
                };
                (r.name.clone(), points)
            })
            .collect();
        Lines {
            shade: Some(flight),
            legend: (p == 0).then_some(SeriesLabelPosition::UpperRight),
            ..Lines::new(title, (0.0, t_end), &series)
        }
        .draw(panel)?;
    }
    Ok(())
}

/// The paper's Fig. 8: the normal force of the watched foot around the
/// landing, with the plate, at the simulator's rate (the impact transient
/// lasts a few ms).
fn plot_landing_force<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Run],
    foot: usize,
    name: &str,
    window: (f64, f64),
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let series: Vec<(String, Vec<(f64, f64)>)> = runs
        .iter()
        .map(|r| {
            let points = (0..r.log.len())
                .filter(|&j| r.log.t[j] >= window.0 && r.log.t[j] <= window.1)
                .map(|j| (r.log.t[j], r.log.forces(j)[foot][2]))
                .collect();
            (r.name.clone(), points)
        })
        .collect();
    let caption = format!("Landing on the plate: {name} normal force");
    Lines {
        caption_size: 18,
        y_desc: "f_z (N)",
        legend: Some(SeriesLabelPosition::UpperRight),
        ..Lines::new(&caption, window, &series)
    }
    .draw(root)
}

/// The paper's Fig. 9: the heights of the base and of the watched foot above
/// the floor, with the plate (its top dashed from the time it appears).
fn plot_heights<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Run],
    name: &str,
    plate: f64,
    plate_time: f64,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 1));
    let t_end = runs
        .iter()
        .filter_map(|r| r.heights.last().map(|h| h.0))
        .fold(0.1, f64::max);
    let captions = [
        "base height above the floor".to_string(),
        format!("{name} height above the floor"),
    ];
    for (p, (panel, caption)) in panels.iter().zip(&captions).enumerate() {
        let series: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .map(|r| {
                let points = r
                    .heights
                    .iter()
                    .map(|h| (h.0, if p == 0 { h.1 } else { h.2 }))
                    .collect();
                (r.name.clone(), points)
            })
            .collect();
        Lines {
            caption_size: 16,
            y_desc: "z (m)",
            level: Some((plate_time, plate, "plate top")),
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Lines::new(caption, (0.0, t_end), &series)
        }
        .draw(panel)?;
    }
    Ok(())
}
