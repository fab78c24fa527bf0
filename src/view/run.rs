//! One file to show, as the page's data: the robot's drawing, its body poses
//! and feet over time (forward kinematics here, so that the page only
//! composes transforms), contact forces or planned phases, the impedance
//! schedule and the terrain.

use std::path::Path;

use serde_json::{json, Value};

use super::figure::{pose_json, Figure};
use super::ViewError;
use crate::dsl::RobotSource;
use crate::multibody::algorithms::{forward_kinematics, update_frame_placements};
use crate::multibody::Data;
use crate::report::read::{self, ResultsFile};
use crate::report::terrain_json;
use crate::sim::Terrain;

/// Rounds to `1/s`.
fn r(x: f64, s: f64) -> f64 {
    (x * s).round() / s
}

/// The samples of `t` kept at `rate` (Hz): every `stride`-th, and the last.
fn decimate(t: &[f64], rate: f64) -> Vec<usize> {
    let n = t.len();
    if n < 3 {
        return (0..n).collect();
    }
    let span = t[n - 1] - t[0];
    let dt = span / (n - 1) as f64;
    let stride = if dt > 0.0 && rate > 0.0 {
        ((1.0 / rate) / dt).round().max(1.0) as usize
    } else {
        1
    };
    let mut keep: Vec<usize> = (0..n).step_by(stride).collect();
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    keep
}

/// The page data of `file`: `{label, file, kind, problem, robot, t, poses,
/// feet, forces, plot, phases, gains, terrain}`.
pub fn run(file: &Path, given: Option<&RobotSource>, rate: f64) -> Result<Value, ViewError> {
    let results = read::read(file)?;
    let recorded = match &results {
        ResultsFile::Solution(s) => s.robot.as_ref(),
        ResultsFile::Simulation(s) => s.robot.as_ref(),
    };
    let (source, model) = read::load_robot(file, recorded, given)?;
    let urdf = urdf_rs::read_file(&source.urdf).ok();
    let figure = Figure::new(&model, urdf.as_ref());
    let schema = |message: String| ViewError::Schema {
        file: file.to_path_buf(),
        message,
    };
    let nq = model.nq;
    let mut notes: Vec<String> = Vec::new();
    // Samples: times and configurations; feet; forces.
    let (label, kind, problem, times, qs, feet, forces, phases, gains, terrain) = match &results {
        ResultsFile::Solution(s) => {
            let times = s.times.clone().unwrap_or_else(|| {
                notes.push(format!(
                    "{}: no `times` recorded (an older solution file): shown at 10 ms per knot",
                    file.display()
                ));
                (0..s.xs.len()).map(|i| i as f64 * 0.01).collect()
            });
            let mut feet: Vec<String> = s.phases.iter().flat_map(|p| p.contacts.iter().cloned()).collect();
            feet.sort();
            feet.dedup();
            let last = *times.last().unwrap_or(&0.0);
            let phases: Vec<Value> = s
                .phases
                .iter()
                .map(|p| {
                    let t0 = times[p.first.min(times.len() - 1)];
                    let t1 = times[(p.first + p.knots).min(times.len() - 1)];
                    json!({"name": p.name, "kind": p.kind, "t0": t0, "t1": if p.kind == "terminal" { last } else { t1 }, "contacts": p.contacts})
                })
                .collect();
            let gains = (!s.Kp_norm.is_empty())
                .then(|| json!({"t": &times[..s.Kp_norm.len()], "end": last, "kp": s.Kp_norm, "kd": s.Kd_norm}));
            let qs: Vec<&[f64]> = s.xs.iter().map(|x| &x[..nq.min(x.len())]).collect();
            let label = if s.solver.is_empty() {
                "solution".to_string()
            } else {
                s.solver.clone()
            };
            (
                label,
                "solution",
                s.problem.clone(),
                times,
                qs,
                feet,
                None,
                phases,
                gains,
                Vec::new(),
            )
        }
        ResultsFile::Simulation(s) => {
            let gains = (!s.Kp_norm.is_empty()).then(|| {
                json!({"t": &s.knot_times[..s.Kp_norm.len()], "end": s.knot_times.last(), "kp": s.Kp_norm, "kd": s.Kd_norm})
            });
            let label = if s.controller.is_empty() {
                "simulation".to_string()
            } else {
                s.controller.clone()
            };
            let qs: Vec<&[f64]> = s.q.iter().map(Vec::as_slice).collect();
            (
                label,
                "simulation",
                s.problem.clone(),
                s.t.clone(),
                qs,
                s.contacts.clone(),
                Some((&s.forces, s.fz_max.as_ref())),
                Vec::new(),
                gains,
                s.terrain.clone(),
            )
        }
    };
    if let Some((i, q)) = qs.iter().enumerate().find(|(_, q)| q.len() != nq) {
        return Err(schema(format!(
            "sample {i} has {} configuration numbers but the robot {} has nq = {nq}",
            q.len(),
            source.urdf.display()
        )));
    }
    let foot_ids: Vec<usize> = feet
        .iter()
        .map(|n| {
            model
                .frame_id(n)
                .ok_or_else(|| schema(format!("no frame '{n}' in the robot {}", source.urdf.display())))
        })
        .collect::<Result<_, _>>()?;
    let bodies: Vec<usize> = figure
        .bodies
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.is_empty())
        .map(|(j, _)| j)
        .collect();
    let keep = decimate(&times, rate);
    let mut data = Data::new(&model);
    let (mut poses, mut feet_at) = (Vec::with_capacity(keep.len()), Vec::with_capacity(keep.len()));
    // The lowest joint or frame over the motion: the floor of a plan without contacts.
    let mut lowest = f64::INFINITY;
    for &i in &keep {
        forward_kinematics(&model, &mut data, qs[i]);
        update_frame_placements(&model, &mut data);
        for m in data.oMi.iter().skip(1).chain(data.oMf.iter().skip(1)) {
            lowest = lowest.min(m.translation.z);
        }
        let mut row = Vec::with_capacity(7 * bodies.len());
        for &j in &bodies {
            if let Value::Array(a) = pose_json(&data.oMi[j]) {
                row.extend(a);
            }
        }
        poses.push(Value::Array(row));
        let mut f = Vec::with_capacity(3 * foot_ids.len());
        for &id in &foot_ids {
            f.extend(data.oMf[id].translation.iter().map(|x| json!(r(*x, 1e5))));
        }
        feet_at.push(Value::Array(f));
    }
    let sampled: Vec<f64> = keep.iter().map(|&i| r(times[i], 1e6)).collect();
    // Forces at the poses' samples (arrows), normal forces at every sample (the plot).
    let (forces_json, plot) = match forces {
        Some((fs, peaks)) => {
            let arrows: Vec<Value> = keep
                .iter()
                .map(|&i| Value::Array(fs[i].iter().flatten().map(|x| json!(r(*x, 1e3))).collect()))
                .collect();
            let fz: Vec<Value> = match peaks {
                Some(p) => p
                    .iter()
                    .map(|row| Value::Array(row.iter().map(|v| json!(r(*v, 1e3))).collect()))
                    .collect(),
                None => fs
                    .iter()
                    .map(|f| Value::Array(f.iter().map(|v| json!(r(v[2], 1e3))).collect()))
                    .collect(),
            };
            let t: Vec<f64> = times.iter().map(|x| r(*x, 1e6)).collect();
            (Value::Array(arrows), json!({"t": t, "fz": fz}))
        }
        None => (Value::Null, Value::Null),
    };
    let terrain: Vec<(f64, Terrain)> = if terrain.is_empty() {
        // A solution: the floor under the feet in stance at the start, or
        // below the lowest point of a robot without contacts.
        let stance = feet_at
            .first()
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .skip(2)
                    .step_by(3)
                    .filter_map(Value::as_f64)
                    .fold(f64::INFINITY, f64::min)
            })
            .filter(|z| z.is_finite());
        let z = stance.unwrap_or_else(|| {
            if lowest.is_finite() {
                r(lowest - 2.5 * figure.radius, 1e5)
            } else {
                0.0
            }
        });
        vec![(
            0.0,
            Terrain {
                floor: z,
                blocks: vec![],
            },
        )]
    } else {
        terrain
    };
    Ok(json!({
        "label": label,
        "file": file.display().to_string(),
        "kind": kind,
        "problem": problem,
        "robot": {
            "name": model.name,
            "urdf": source.urdf.display().to_string(),
            "bodies": figure.to_json(&model),
            "feet": feet,
            "radius": figure.radius,
            "extent": figure.radius / 0.02,
            "sticks": !figure.from_urdf,
        },
        "t": sampled,
        "poses": poses,
        "feet": feet_at,
        "forces": forces_json,
        "plot": plot,
        "phases": phases,
        "gains": gains,
        "terrain": terrain_json(&terrain),
        "notes": notes,
    }))
}

#[cfg(test)]
mod tests {
    use super::decimate;

    #[test]
    fn decimation_keeps_the_rate_and_the_last_sample() {
        let t: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
        let k = decimate(&t, 200.0);
        assert_eq!(k[1], 5);
        assert_eq!(*k.last().unwrap(), 3000);
        assert_eq!(k.len(), 601);
        // Knots at 100 Hz are all kept.
        let t: Vec<f64> = (0..=50).map(|i| i as f64 * 1e-2).collect();
        assert_eq!(decimate(&t, 200.0).len(), 51);
    }
}
