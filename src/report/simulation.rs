//! A playback in the simulator as data: `simulation.json`, what `crocus
//! view` animates.
//!
//! Keys: `kind` (`"simulation"`), `controller`, `problem`, `robot`
//! (`{"urdf", "base"}`, as in `solution.json`), `contacts` (the contact
//! frames, in the order of the forces), `dt` (the sampling period, s), `t`
//! (sample times), `q` and `v` (per sample, `nq` and `nv` numbers), `u` (the
//! torques applied, `nu`), `forces` (per sample the world force on each
//! contact point, `fx fy fz` of each in turn: `3 × contacts` numbers),
//! `fz_max` (per sample and contact point, the largest normal force since
//! the previous sample: the impact peaks that sampling would miss),
//! `terrain` (the ground from each time on: `[{"from", "floor", "blocks":
//! [{"center", "size"}]}]`; a block that appears mid-run starts a new entry),
//! `knot_times` (the start of each knot and the end of the last, s),
//! `Kp_norm` and `Kd_norm` (per knot, the impedance schedule played),
//! `diverged_at` and `stopped_at` (`null` unless the run diverged or an
//! observer stopped it).

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::solution::{number, numbers, pretty, robot_json};
use super::WriteError;
use crate::dsl::RobotSource;
use crate::sim::{Playback, Terrain};

/// A playback with what is needed to show it.
#[derive(Clone, Debug)]
#[allow(non_snake_case)]
pub struct SimulationLog<'a> {
    /// The controller's name (`DDP`, `Risk-Contact`, …).
    pub controller: String,
    /// The problem the policy solves.
    pub problem: String,
    /// The robot, to rebuild its model.
    pub robot: Option<RobotSource>,
    /// The contact frames' names, in the playback's order.
    pub contacts: Vec<String>,
    /// What was recorded.
    pub playback: &'a Playback,
    /// Keep every this many samples of the playback (1: all).
    pub every: usize,
    /// The start of each knot and the end of the last (s).
    pub knot_times: Vec<f64>,
    /// `|Kp|` per knot.
    pub Kp_norm: Vec<f64>,
    /// `|Kd|` per knot.
    pub Kd_norm: Vec<f64>,
}

/// `[{"from", "floor", "blocks": [{"center", "size"}]}]`.
pub fn terrain_json(terrains: &[(f64, Terrain)]) -> Value {
    Value::Array(
        terrains
            .iter()
            .map(|(from, t)| {
                let blocks: Vec<Value> = t
                    .blocks
                    .iter()
                    .map(|b| {
                        json!({
                            "center": [number(b.center.x), number(b.center.y), number(b.center.z)],
                            "size": [number(2.0 * b.half.x), number(2.0 * b.half.y), number(2.0 * b.half.z)],
                        })
                    })
                    .collect();
                json!({"from": number(*from), "floor": number(t.floor), "blocks": blocks})
            })
            .collect(),
    )
}

impl SimulationLog<'_> {
    /// The JSON document (see the module documentation for its keys).
    pub fn to_json(&self) -> Value {
        let p = self.playback;
        let every = self.every.max(1);
        // The samples at multiples of `every` steps (the playback records
        // after each step: index i is step i + 1).
        let samples: Vec<usize> = (every - 1..p.len()).step_by(every).collect();
        let rows = |f: &dyn Fn(usize) -> Vec<f64>| Value::Array(samples.iter().map(|&i| numbers(&f(i))).collect());
        let dt = if samples.len() > 1 {
            number(p.t[samples[1]] - p.t[samples[0]])
        } else {
            Value::Null
        };
        json!({
            "kind": "simulation",
            "controller": self.controller,
            "problem": self.problem,
            "robot": self.robot.as_ref().map_or(Value::Null, robot_json),
            "contacts": self.contacts,
            "dt": dt,
            "t": Value::Array(samples.iter().map(|&i| number(p.t[i])).collect()),
            "q": rows(&|i| p.q(i).to_vec()),
            "v": rows(&|i| p.v(i).to_vec()),
            "u": rows(&|i| p.u(i).to_vec()),
            "forces": rows(&|i| p.forces(i).iter().flatten().copied().collect()),
            "fz_max": rows(&|i| {
                let from = (i + 1).saturating_sub(every);
                (0..p.contacts)
                    .map(|c| (from..=i).map(|j| p.forces(j)[c][2]).fold(f64::NEG_INFINITY, f64::max))
                    .collect()
            }),
            "terrain": terrain_json(&p.terrains),
            "knot_times": numbers(&self.knot_times),
            "Kp_norm": numbers(&self.Kp_norm),
            "Kd_norm": numbers(&self.Kd_norm),
            "diverged_at": p.diverged_at.map_or(Value::Null, number),
            "stopped_at": p.stopped_at,
        })
    }

    /// Writes the log to `path` (creating its directory).
    pub fn write(&self, path: &Path) -> Result<PathBuf, WriteError> {
        let fail = |path: &Path| {
            let path = path.to_path_buf();
            move |source| WriteError { path, source }
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(fail(dir))?;
        }
        let mut text = String::new();
        pretty(&self.to_json(), 0, &mut text);
        std::fs::write(path, text + "\n").map_err(fail(path))?;
        Ok(path.to_path_buf())
    }
}

/// A file name made from a controller's label: `Risk-Contact (exact, σ =
/// 0.01)` → `risk-contact-exact-0.01`.
pub fn slug(label: &str) -> String {
    let mut s = String::new();
    let chars: Vec<char> = label.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        // A minus sign (before a digit, not inside a word) is kept as `minus`.
        let minus = c == '-'
            && chars.get(i + 1).is_some_and(char::is_ascii_digit)
            && (i == 0 || !chars[i - 1].is_ascii_alphanumeric());
        if minus {
            if !s.ends_with('-') && !s.is_empty() {
                s.push('-');
            }
            s.push_str("minus");
        } else if c.is_ascii_alphanumeric() || c == '.' {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') && !s.is_empty() {
            s.push('-');
        }
    }
    while s.ends_with('-') {
        s.pop();
    }
    if s.is_empty() {
        s.push_str("run");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::slug;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("Risk-Contact (exact, σ = 0.01)"), "risk-contact-exact-0.01");
        assert_eq!(slug("DDP"), "ddp");
        assert_eq!(
            slug("Risk-Contact (ral2021, σ = -7.5)"),
            "risk-contact-ral2021-minus7.5"
        );
        assert_eq!(slug("σ"), "run");
    }
}
