//! The figure of a kino-dynamic plan (`crocus plan`): CoM, momenta and
//! contact forces against time, the centroidal plan beside the whole-body
//! motion's own.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::plot::{figure, Drawn, Lines};
use super::ExperimentError;
use crate::plan::{ContactPlan, KinodynamicPlan};

/// Draws `DIR/plan.svg` and `DIR/plan.png`; the files written.
///
/// # Errors
/// [`ExperimentError::Write`] when a file cannot be drawn.
pub fn plan_figure(out: &Path, plan: &ContactPlan, kd: &KinodynamicPlan) -> Result<Vec<PathBuf>, ExperimentError> {
    let mut files = Vec::new();
    figure!(out, "plan", (1100, 900), &mut files, |root| draw(&root, plan, kd));
    Ok(files)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    plan: &ContactPlan,
    kd: &KinodynamicPlan,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(
        "Kino-dynamic plan: the centroidal plan and the whole-body motion (the lines overlap where they agree)",
        ("sans-serif", 18),
    )?;
    let panels = root.split_evenly((2, 2));
    let (dt, n) = (plan.dt(), plan.knots());
    let tf = n as f64 * dt;
    let cp = &kd.centroidal;
    let wb = &kd.whole_body;
    let axes = ["x", "y", "z"];
    let series = |f: &dyn Fn(usize, usize) -> f64, len: usize, label: &str| -> Vec<(String, Vec<(f64, f64)>)> {
        (0..3)
            .map(|a| {
                (
                    format!("{label} {}", axes[a]),
                    (0..len).map(|t| (t as f64 * dt, f(t, a))).collect(),
                )
            })
            .collect()
    };
    // CoM relative to its start, plan and whole body.
    let mut com = series(&|t, a| cp.com[t][a] - cp.com[0][a], n + 1, "plan");
    com.extend(series(&|t, a| wb.com[t][a] - cp.com[0][a], n + 1, "whole body"));
    let mut p = Lines::new("CoM − CoM(0) (m)", (0.0, tf), &com);
    p.legend = Some(SeriesLabelPosition::UpperLeft);
    p.draw(&panels[0])?;
    // Linear momentum: the plan's l_{t+1} against A_g(q_t) v_t.
    let mut l = series(&|t, a| cp.lmom[t + 1][a], n, "plan");
    l.extend(series(&|t, a| wb.momentum[t][a], n, "whole body"));
    let mut p = Lines::new("linear momentum (kg·m/s)", (0.0, tf), &l);
    p.legend = Some(SeriesLabelPosition::UpperRight);
    p.draw(&panels[1])?;
    let mut k = series(&|t, a| cp.amom[t + 1][a], n, "plan");
    k.extend(series(&|t, a| wb.momentum[t][3 + a], n, "whole body"));
    let mut p = Lines::new("angular momentum about the CoM (kg·m²/s)", (0.0, tf), &k);
    p.legend = Some(SeriesLabelPosition::UpperRight);
    p.draw(&panels[2])?;
    let forces: Vec<(String, Vec<(f64, f64)>)> = plan
        .feet()
        .iter()
        .enumerate()
        .map(|(f, name)| {
            (
                name.clone(),
                (0..n).map(|t| (t as f64 * dt, cp.forces[t][f][2])).collect(),
            )
        })
        .collect();
    let mut p = Lines::new("normal contact forces (N)", (0.0, tf), &forces);
    p.legend = Some(SeriesLabelPosition::UpperRight);
    p.draw(&panels[3])?;
    Ok(())
}
