//! Experiment 1 of the paper (§IV-A): a single step onto an unexpected
//! block, DDP against the risk-sensitive solver with the four noise models
//! (Uniform, SwingJoints, Unconstrained, Contact), under each recursion and
//! σ the file lists. Every policy is played back at the control rate in the
//! penalty simulator, with the block under the landing spot of the swinging
//! foot; the floor is at the plan's foot height. The policies share DDP's
//! nominal trajectory and feed-forward (`nominal: shared`, the default), so
//! that only the gains differ.
//!
//! Outputs: `table.md` and `summary.json` (per controller: `|Kp|`, `|Kd|` at
//! the impact time and their ratios DDP / controller, the first contact of
//! the swinging foot, its peak normal force, the largest base position
//! error, whether the run stayed upright), `front_feet_forces.svg` (the
//! paper's Fig. 3), `schedules.svg` (its Fig. 2: `|δq|`, `|δv|`, `|Kp|`,
//! `|Kd|` against time, the gap between the unexpected and the planned
//! contact shaded) and `gains_at_impact.svg` (its Figs. 4–5: heat maps of
//! DDP's and Risk-Contact's `K` at the impact time).

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot::{at_knot_starts, error_norms, figure, Drawn, Lines};
use super::{
    contact_noise, controllers, create, noise_section, simulator, solve_risk, variance_pair, write, write_logs,
    ExperimentError, Outcome, Reference,
};
use crate::dsl::tree::Node;
use crate::dsl::Source;
use crate::linalg::Mat;
use crate::noise::contact::{landing_window, ContactModel, FootVariances};
use crate::report::impedance;
use crate::sim::{play, Block, Playback, PlaybackOptions, Policy, Simulator, Terrain};

const KEYS: &[&str] = &[
    "experiment",
    "description",
    "problem",
    "block",
    "noise",
    "controllers",
    "impact_time",
    "simulator",
    "nominal",
];

/// The noise of the four models (paper §IV).
#[derive(Clone, Copy, Debug)]
struct NoiseSpec {
    process: f64,
    full_state: f64,
    after_touchdown: usize,
    joints: (f64, f64),
    foot: (f64, f64),
}

struct Run {
    name: String,
    kp: f64,
    kd: f64,
    touch: Option<f64>,
    peak: f64,
    base_error: f64,
    upright: bool,
    log: Playback,
    /// `(|Kp|, |Kd|)` per knot.
    schedule: Vec<(f64, f64)>,
}

pub(super) fn run(src: &Source, root: &Node, out: &Path, logs: bool) -> Result<Outcome, ExperimentError> {
    let e = |e| src.tree_error(e);
    let f = root.fields("the experiment", KEYS).map_err(e)?;
    let problem_path = src.resolve(&f.with("problem", |n, w| n.string(w)).map_err(e)?.value);
    let (params, control_dt) = simulator(&f, src)?;
    let impact_time = f
        .opt("impact_time", |n, w| n.positive(w))
        .map_err(e)?
        .map_or(0.43, |a| a.value);
    // The block.
    let b = f.req("block").map_err(e)?;
    let bf = b.fields("block", &["under", "offset", "size", "height"]).map_err(e)?;
    let under = bf.with("under", |n, w| n.string(w)).map_err(e)?;
    let offset = bf
        .opt("offset", |n, w| n.fixed::<2>(w))
        .map_err(e)?
        .map_or([0.0; 2], |a| a.value);
    let size = bf.with("size", |n, w| n.fixed::<2>(w)).map_err(e)?;
    let height = bf.with("height", |n, w| n.positive(w)).map_err(e)?.value;
    if size.value.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(src.error_at(size.pos, "block.size: two positive numbers").into());
    }
    // The noise.
    let section = noise_section(&f, src, &["swing_joints"], 4)?;
    let noise = NoiseSpec {
        process: section.process,
        full_state: section.full_state,
        after_touchdown: section.after_touchdown,
        joints: variance_pair(
            section.fields.req("swing_joints").map_err(e)?,
            "noise.swing_joints",
            src,
        )?,
        foot: section.foot,
    };
    // The controllers besides DDP.
    let risks = controllers(&f, src)?;

    // The reference: FDDP on flat ground.
    let reference = Reference::solve(&problem_path, src, root.pos)?;
    let knot_times = reference.knot_times();
    let names = reference.feet();
    let Reference {
        ref model,
        ref durations,
        ref plan,
        feet: ref contact_frames,
        horizon,
        ref ddp,
        ..
    } = reference;
    let frame = model.frame_id(&under.value).ok_or_else(|| {
        src.error_at(
            under.pos,
            format!("block.under: no frame '{}' in the robot", under.value),
        )
    })?;
    let window = landing_window(plan, noise.after_touchdown);
    if !window.iter().any(|k| k.swing.contains(&frame)) {
        return Err(src
            .error_at(
                under.pos,
                format!("block.under: '{}' never swings in the problem", under.value),
            )
            .into());
    }
    // The planned touchdown: the first knot where the foot is in stance
    // again after swinging.
    let landing_knot = (1..plan.len())
        .find(|&t| plan[t].stance.contains(&frame) && plan[t - 1].swing.contains(&frame))
        .unwrap_or(horizon);
    let planned_touchdown: f64 = durations[..landing_knot].iter().sum();

    let models = [
        ("Uniform", ContactModel::Uniform),
        (
            "SwingJoints",
            ContactModel::SwingJoints {
                position: noise.joints.0,
                velocity: noise.joints.1,
            },
        ),
        (
            "Unconstrained",
            ContactModel::Unconstrained(FootVariances::isotropic(noise.foot.0, noise.foot.1)),
        ),
        (
            "Contact",
            ContactModel::Contact(FootVariances::isotropic(noise.foot.0, noise.foot.1)),
        ),
    ];
    let mut controllers = vec![("DDP".to_string(), ddp.clone(), false)];
    for risk in &risks {
        for (name, m) in &models {
            let label = risk.label(&format!("Risk-{name}"));
            let n = contact_noise(
                &label,
                model,
                &ddp.xs[..horizon],
                &window,
                (noise.process, noise.full_state),
                *m,
            )?;
            let solution = solve_risk(&label, &problem_path, n, *risk, ddp)?;
            controllers.push((label, solution, risk.own));
        }
    }

    // The block under the landing spot: where the plan puts the foot at its
    // first touchdown, on the floor at the plan's foot height.
    let mut sim = Simulator::new(model.clone(), &names, Terrain::flat(), params)?;
    let nq = model.nq;
    sim.reset(&ddp.xs[0][..nq], &ddp.xs[0][nq..])?;
    let start = sim.frame_position(frame);
    let last = ddp.xs.last().expect("a trajectory");
    sim.reset(&last[..nq], &last[nq..])?;
    let landing = sim.frame_position(frame);
    let terrain = Terrain {
        floor: start.z,
        blocks: vec![Block::on_floor(
            landing.x + offset[0],
            landing.y + offset[1],
            size.value[0],
            size.value[1],
            height,
            start.z,
        )],
    };
    let foot = contact_frames.iter().position(|n| *n == under.value).unwrap_or(0);
    let options = PlaybackOptions {
        control_dt,
        ..PlaybackOptions::default()
    };
    let impact_knot = ((impact_time / durations[0]).round() as usize).min(horizon - 1);
    let mut runs = Vec::new();
    for (name, solution, own) in &controllers {
        let mut sim = Simulator::new(model.clone(), &names, terrain.clone(), params)?;
        // Around DDP's nominal trajectory and feed-forward, so that only the
        // gains differ (or, with `nominal: own`, around the controller's own).
        let nominal = if *own { solution } else { ddp };
        let policy = Policy {
            xs: &nominal.xs,
            us: &nominal.us,
            gains: &solution.K,
            durations,
        };
        let log = play(&mut sim, &policy, &options)?;
        let (kp, kd) = impedance(&solution.K[impact_knot], model.nv);
        // Loaded, lifted off, then the first contact after lift-off.
        let fz = |i: usize| log.forces(i)[foot][2];
        let loaded = (0..log.len()).find(|&i| fz(i) > 0.0).unwrap_or(0);
        let lift = (loaded..log.len()).find(|&i| fz(i) == 0.0).unwrap_or(log.len());
        let touch = (lift..log.len()).find(|&i| fz(i) > 0.0).map(|i| log.t[i]);
        let peak = (0..log.len()).map(|i| log.forces(i)[foot][2]).fold(0.0, f64::max);
        let base_error = (0..log.knots_played())
            .map(|k| log.error(k)[..3].iter().map(|e| e * e).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        let upright = log.diverged_at.is_none() && log.knots_played() == horizon && base_error < 0.05;
        let schedule = solution.K.iter().map(|k| impedance(k, model.nv)).collect();
        runs.push(Run {
            name: name.clone(),
            kp,
            kd,
            touch,
            peak,
            base_error,
            upright,
            log,
            schedule,
        });
    }

    // Outputs.
    create(out)?;
    let (kp0, kd0) = (runs[0].kp, runs[0].kd);
    let mut table = format!(
        "| controller | \\|Kp\\| at {impact_time} s | \\|Kd\\| | \\|Kp_DDP\\|/\\|Kp\\| | \\|Kd_DDP\\|/\\|Kd\\| | first {0} contact (s) | peak {0} force (N) | max base error (m) | upright |\n|---|---|---|---|---|---|---|---|---|\n",
        under.value
    );
    for r in &runs {
        let _ = writeln!(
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
        );
    }
    let rows: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            serde_json::json!({
                "controller": r.name, "kp": r.kp, "kd": r.kd, "kp_ratio": kp0 / r.kp, "kd_ratio": kd0 / r.kd,
                "first_contact": r.touch, "peak_force": r.peak, "max_base_error": r.base_error, "upright": r.upright,
            })
        })
        .collect();
    let summary = serde_json::json!({
        "experiment": "noise_models",
        "problem": problem_path.display().to_string(),
        "swing_foot": under.value,
        "block": {"center": [landing.x + offset[0], landing.y + offset[1]], "size": size.value, "height": height},
        "impact_time": impact_time,
        "runs": rows,
    });
    let mut files = Vec::new();
    write(out, "table.md", &table, &mut files)?;
    let json = serde_json::to_string_pretty(&summary).expect("a JSON value");
    write(out, "summary.json", &json, &mut files)?;
    if logs {
        let played: Vec<_> = runs
            .iter()
            .zip(&controllers)
            .map(|(r, (_, s, _))| (r.name.as_str(), s, &r.log))
            .collect();
        write_logs(out, &reference, &played, (control_dt, params.dt), &mut files)?;
    }
    // The front feet (FL and FR, or whichever frames the robot has), the
    // swinging one first.
    let mut front = vec![(foot, under.value.as_str())];
    for name in ["FL_FOOT", "FR_FOOT"] {
        if let Some(i) = contact_frames.iter().position(|n| n == name) {
            if i != foot {
                front.push((i, name));
            }
        }
    }
    figure!(
        out,
        "front_feet_forces",
        (960, 380 * front.len() as u32),
        &mut files,
        |root| plot_forces(&root, &runs, &front)
    );
    let rows: Vec<(&str, &Mat<f64>)> = controllers
        .iter()
        .filter(|(name, _, _)| name == "DDP" || name.starts_with("Risk-Contact"))
        .map(|(name, s, _)| (name.as_str(), &s.K[impact_knot]))
        .collect();
    figure!(
        out,
        "gains_at_impact",
        (1200, 230 * rows.len() as u32 + 40),
        &mut files,
        |root| plot_heat_maps(&root, &rows, model.nv, impact_time)
    );
    let gap = (runs[0].touch.unwrap_or(planned_touchdown), planned_touchdown);
    figure!(out, "schedules", (1100, 760), &mut files, |root| plot_schedules(
        &root,
        &runs,
        &knot_times,
        gap,
        model.nv
    ));
    Ok(Outcome { summary, table, files })
}

/// The paper's Fig. 2: `|δq|` and `|δv|` (the position and velocity parts of
/// `x ⊖ x̄` at the end of each knot) and the impedance schedule `|Kp|`,
/// `|Kd|` of every run against time, the gap between the unexpected and the
/// planned contact shaded.
fn plot_schedules<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Run],
    knot_times: &[f64],
    gap: (f64, f64),
    nv: usize,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 2));
    let t_end = knot_times.last().copied().unwrap_or(1.0);
    let titles = ["|δq| (end of each knot)", "|δv|", "|Kp|", "|Kd|"];
    for (p, (panel, title)) in panels.iter().zip(titles).enumerate() {
        let data: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .map(|r| {
                let points = match p {
                    0 => error_norms(&r.log, knot_times, 0..nv),
                    1 => error_norms(&r.log, knot_times, nv..2 * nv),
                    _ => at_knot_starts(knot_times, r.schedule.iter().map(|g| if p == 2 { g.0 } else { g.1 })),
                };
                (r.name.clone(), points)
            })
            .collect();
        Lines {
            caption_size: 16,
            shade: Some(gap),
            legend: title.starts_with("|Kp|").then_some(SeriesLabelPosition::UpperLeft),
            ..Lines::new(title, (0.0, t_end), &data)
        }
        .draw(panel)?;
    }
    Ok(())
}

/// The paper's Fig. 3: the normal forces of the front feet (one panel each)
/// of every run from 0.4 s on.
fn plot_forces<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, runs: &[Run], feet: &[(usize, &str)]) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let panels = root.split_evenly((feet.len(), 1));
    let t_end = runs.iter().filter_map(|r| r.log.t.last().copied()).fold(0.5, f64::max);
    for (panel, &(foot, name)) in panels.iter().zip(feet) {
        // The largest force of every 0.5 ms (the impact transients last a
        // few ms, their peaks a sample).
        let data: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .map(|r| {
                let from = r.log.t.partition_point(|&t| t < 0.4);
                let points = (from..r.log.len())
                    .step_by(5)
                    .map(|i| {
                        let f = (i..(i + 5).min(r.log.len()))
                            .map(|j| r.log.forces(j)[foot][2])
                            .fold(0.0, f64::max);
                        (r.log.t[i], f)
                    })
                    .collect();
                (r.name.clone(), points)
            })
            .collect();
        let caption = format!("Single step onto the block: {name} normal force");
        Lines {
            caption_size: 18,
            y_desc: "f_z (N)",
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Lines::new(&caption, (0.4, t_end), &data)
        }
        .draw(panel)?;
    }
    Ok(())
}

/// The paper's Figs. 4–5: heat maps of the gain `K` at the impact knot, one
/// row per controller, split into its four blocks (`Kp` base, `Kp` joints,
/// `Kd` base, `Kd` joints; columns `0:6`, `6:nv`, `nv:nv+6`, `nv+6:2nv`),
/// in a diverging scale symmetric about 0 and saturated at the 98th
/// percentile of `|K|` of the row (the original plots' `robust` scale).
fn plot_heat_maps<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[(&str, &Mat<f64>)],
    nv: usize,
    time: f64,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&format!("Feedback gains K at t = {time} s"), ("sans-serif", 18))?;
    let bands = root.split_evenly((rows.len(), 1));
    let blocks = [
        ("Kp base", 0, 6),
        ("Kp joints", 6, nv),
        ("Kd base", nv, nv + 6),
        ("Kd joints", nv + 6, 2 * nv),
    ];
    for (band, (name, k)) in bands.iter().zip(rows) {
        let mut mags: Vec<f64> = (0..k.ncols())
            .flat_map(|j| (0..k.nrows()).map(move |i| k[(i, j)].abs()))
            .filter(|v| v.is_finite())
            .collect();
        mags.sort_by(f64::total_cmp);
        let scale = mags
            .get(((mags.len() as f64 * 0.98) as usize).min(mags.len().saturating_sub(1)))
            .copied()
            .unwrap_or(1.0)
            .max(1e-300);
        // Each block's width in proportion to its columns.
        let widths: Vec<u32> = blocks.iter().map(|b| (b.2 - b.1) as u32).collect();
        let total: u32 = widths.iter().sum();
        let (w, _) = band.dim_in_pixel();
        let mut rest = band.clone();
        for (b, bw) in blocks.iter().zip(&widths) {
            let (cell, r) = rest.split_horizontally(w * bw / total);
            rest = r;
            let (c0, c1) = (b.1, b.2);
            let mut chart = ChartBuilder::on(&cell)
                .caption(format!("{name}: {}", b.0), ("sans-serif", 13))
                .margin(6)
                .x_label_area_size(18)
                .y_label_area_size(24)
                .build_cartesian_2d(0.0..(c1 - c0) as f64, 0.0..k.nrows() as f64)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(4)
                .y_labels(4)
                .label_style(("sans-serif", 10))
                .draw()?;
            chart.draw_series((c0..c1).flat_map(|j| {
                (0..k.nrows()).map(move |i| {
                    let v = (k[(i, j)] / scale).clamp(-1.0, 1.0);
                    let x = (j - c0) as f64;
                    // Row 0 at the top.
                    let y = (k.nrows() - 1 - i) as f64;
                    Rectangle::new([(x, y), (x + 1.0, y + 1.0)], diverging(v).filled())
                })
            }))?;
        }
        let _ = rest;
        band.draw(&Text::new(
            format!("scale ±{scale:.3e}"),
            (w as i32 - 110, 4),
            ("sans-serif", 11),
        ))?;
    }
    Ok(())
}

/// A brown–white–teal scale for `v ∈ [−1, 1]` (negative brown, positive
/// teal).
fn diverging(v: f64) -> RGBColor {
    let (end, t) = if v < 0.0 {
        ((140.0, 81.0, 10.0), -v)
    } else {
        ((1.0, 102.0, 94.0), v)
    };
    let mix = |a: f64| (245.0 + (a - 245.0) * t).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}
