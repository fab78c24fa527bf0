//! A solved problem as data: trajectory, feedback policy and solver log,
//! written as `solution.json` (and `xs.csv`, `us.csv`).
//!
//! `solution.json` holds `problem`, `solver`, `converged`, `status`,
//! `iterations`, `cost`, `stop`, `is_feasible`, `xs` (T + 1 states), `us`
//! (T controls), `K` (per knot the `nu × ndx` gain, row-major nested
//! arrays), `k` (per knot the feed-forward term), `Kp_norm` and `Kd_norm`
//! (per knot the Frobenius norms of the configuration and velocity columns
//! of `K`, `K[:, :ndx−nv]` and `K[:, ndx−nv:]` — `K[:, :nv]` and
//! `K[:, nv:]` for a multibody state: the impedance schedule) and
//! `history` (one record per iteration, the columns of the iteration
//! table). The policy is `u = us[t] − K[t] (x ⊖ xs[t])`. The risk-sensitive
//! solver adds ([`RiskSolution`]) `sigma`, `recursion` (`"exact"`,
//! `"ral2021"` or `"whittle"`), `objective` (the risk-sensitive objective of
//! the last backward pass; `null` for `ral2021`, whose first-order recursion
//! has none), `covariances` (Σ₀ … Σ_T of the filter, `ndx × ndx`; for
//! `whittle` the T covariances `V_t` its coupling sees) and
//! `filter_gains` (T Kalman gains, `ndx × ny`, `ndx × 0` without a
//! measurement; for `whittle` the estimator's gains `Ĝ_t`); a `whittle`
//! solution's `K` is the gain on its estimate, `K_σ(I − σVΠ)⁻¹`, which the
//! simulator plays on the true state; a `ral2021` solve that kept its last gains
//! (`status: "kept_last_gains"`, `on_breakdown: keep_last_gains`) adds
//! `kept_gains`: `cause` (the error it would have returned),
//! `failed_knots`, and per knot the `iteration` and `preg` of the backward
//! pass that wrote its gains (`null`: none did) and `from_failed_pass`. A
//! solution of a problem file adds (fields `robot` and
//! `timeline`, from [`Problem::robot`] and [`Timeline::of`])
//! `robot` (`{"urdf": PATH, "base": "free_flyer" | "fixed"}`),
//! `problem_file` (its absolute path, for `crocus evaluate`), `times` (the
//! time of each of the T + 1 states, s; an impulse knot takes none) and
//! `phases` (per phase `name`, `kind`, `first`, `knots`, `dt`, `contacts`,
//! `swing`): what `crocus view` and `crocus simulate` need to rebuild the
//! robot and play the motion in time. Non-finite numbers are
//! written as `null`; innermost arrays (a state, a matrix row) are written
//! on one line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::dsl::build::RobotSource;
use crate::dsl::{PhaseSummary, Problem};
use crate::linalg::Mat;
use crate::solver::{RiskSummary, SolveReport, SolveStatus, Solver};

/// A solution and how it was obtained.
#[derive(Clone, Debug)]
#[allow(non_snake_case)]
pub struct Solution {
    /// The problem's name.
    pub problem: String,
    /// The solver's name.
    pub solver: String,
    /// The solve's outcome.
    pub report: SolveReport,
    /// States, `T + 1`.
    pub xs: Vec<Vec<f64>>,
    /// Controls, `T`.
    pub us: Vec<Vec<f64>>,
    /// Feedback gains, `T` (`nu × ndx`).
    pub K: Vec<Mat<f64>>,
    /// Feed-forward terms, `T`.
    pub k: Vec<Vec<f64>>,
    /// `‖K[:, :ndx−nv]‖_F` per knot (the stiffness of the impedance schedule).
    pub Kp_norm: Vec<f64>,
    /// `‖K[:, ndx−nv:]‖_F` per knot (its damping).
    pub Kd_norm: Vec<f64>,
    /// What the risk-sensitive solver adds.
    pub risk: Option<RiskSolution>,
    /// The robot the problem was built on, if it has one.
    pub robot: Option<RobotSource>,
    /// The knots in time and the contact phases, for a problem file whose
    /// knots all have a duration.
    pub timeline: Option<Timeline>,
    /// The problem file it solves (absolute), for `crocus evaluate`.
    pub problem_file: Option<PathBuf>,
}

/// A solution's knots in time and its phases.
#[derive(Clone, Debug, PartialEq)]
pub struct Timeline {
    /// The time of each state `x_0 … x_T` (s).
    pub times: Vec<f64>,
    /// The phases as built (impulses inserted), in order.
    pub phases: Vec<PhaseSummary>,
}

impl Timeline {
    /// The timeline of a problem built from a file (`None` if a knot's
    /// duration is unknown: an action model given by name).
    pub fn of(problem: &Problem) -> Option<Self> {
        let durations = problem.knot_durations()?;
        let mut times = Vec::with_capacity(durations.len() + 1);
        times.push(0.0);
        let mut t = 0.0;
        for d in durations {
            t += d;
            times.push(t);
        }
        Some(Self {
            times,
            phases: problem.phases.clone(),
        })
    }

    /// The JSON of its phases.
    pub fn phases_json(&self) -> Value {
        Value::Array(
            self.phases
                .iter()
                .map(|p| {
                    json!({
                        "name": p.name, "kind": p.kind, "first": p.first, "knots": p.knots,
                        "dt": p.dt.map_or(Value::Null, number), "contacts": p.contacts, "swing": p.swing,
                    })
                })
                .collect(),
        )
    }
}

/// `{"urdf": PATH, "base": "free_flyer" | "fixed"}`.
pub fn robot_json(r: &RobotSource) -> Value {
    json!({
        "urdf": r.urdf.display().to_string(),
        "base": if r.free_flyer { "free_flyer" } else { "fixed" },
    })
}

/// The risk-sensitive solver's part of a solution (what
/// [`Solver::risk`] gives).
pub type RiskSolution = RiskSummary;

/// `(‖K[:, :split]‖_F, ‖K[:, split:]‖_F)`.
pub fn impedance(k: &Mat<f64>, split: usize) -> (f64, f64) {
    let (mut kp, mut kd) = (0.0, 0.0);
    for j in 0..k.ncols() {
        for i in 0..k.nrows() {
            let v = k[(i, j)] * k[(i, j)];
            if j < split {
                kp += v;
            } else {
                kd += v;
            }
        }
    }
    (kp.sqrt(), kd.sqrt())
}

/// A file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

impl Solution {
    /// The solution held by `solver` after a solve that returned `report`
    /// (with the risk-sensitive part, [`Solver::risk`], of a risk-sensitive solver).
    pub fn from_solver(problem: &str, solver: &dyn Solver, report: &SolveReport) -> Self {
        let p = solver.problem();
        let (kp, kd): (Vec<f64>, Vec<f64>) = solver
            .K()
            .iter()
            .enumerate()
            .map(|(t, k)| {
                let state = p.node(t.min(p.horizon().saturating_sub(1))).state();
                impedance(k, state.ndx() - state.nv())
            })
            .unzip();
        Self {
            problem: problem.to_string(),
            solver: solver.name().to_string(),
            report: report.clone(),
            xs: solver.xs().to_vec(),
            us: solver.us().to_vec(),
            K: solver.K().to_vec(),
            k: solver.k().to_vec(),
            Kp_norm: kp,
            Kd_norm: kd,
            risk: solver.risk(),
            robot: None,
            timeline: None,
            problem_file: None,
        }
    }

    /// The solution's feedback policy (`xs`, `us`, `K`) with the knots'
    /// durations (e.g. [`crate::dsl::Problem::knot_durations`]), to play back
    /// in the simulator ([`crate::sim::play`]).
    pub fn policy<'a>(&'a self, durations: &'a [f64]) -> crate::sim::Policy<'a> {
        crate::sim::Policy {
            xs: &self.xs,
            us: &self.us,
            gains: &self.K,
            durations,
        }
    }

    /// The JSON document (see the module documentation for its keys).
    pub fn to_json(&self) -> Value {
        let gains = matrices(&self.K);
        let history: Vec<Value> = self
            .report
            .history
            .iter()
            .map(|r| {
                json!({
                    "iter": r.iter,
                    "cost": number(r.cost),
                    "stop": number(r.stop),
                    "grad": number(r.grad),
                    "preg": number(r.preg),
                    "step": number(r.step),
                    "ffeas": number(r.ffeas),
                    "dv_exp": number(r.dv_exp),
                    "dv": number(r.dv),
                    "accepted": r.accepted,
                })
            })
            .collect();
        let mut j = json!({
            "problem": self.problem,
            "solver": self.solver,
            "converged": self.report.converged(),
            "status": match self.report.status {
                SolveStatus::Converged => "converged",
                SolveStatus::MaxIterations => "max_iterations",
                SolveStatus::KeptLastGains => "kept_last_gains",
                SolveStatus::TimeLimit => "time_limit",
            },
            "iterations": self.report.history.len(),
            "cost": number(self.report.cost),
            "stop": number(self.report.stop),
            "is_feasible": self.report.is_feasible,
            "xs": vectors(&self.xs),
            "us": vectors(&self.us),
            "K": gains,
            "k": vectors(&self.k),
            "Kp_norm": numbers(&self.Kp_norm),
            "Kd_norm": numbers(&self.Kd_norm),
            "history": history,
        });
        if let Some(r) = &self.robot {
            j["robot"] = robot_json(r);
        }
        if let Some(f) = &self.problem_file {
            j["problem_file"] = json!(f.display().to_string());
        }
        if let Some(tl) = &self.timeline {
            j["times"] = numbers(&tl.times);
            j["phases"] = tl.phases_json();
        }
        if let Some(r) = &self.risk {
            j["sigma"] = number(r.sigma);
            j["recursion"] = json!(r.recursion);
            j["objective"] = r.objective.map_or(Value::Null, number);
            j["covariances"] = matrices(&r.covariances);
            j["filter_gains"] = matrices(&r.filter_gains);
            if let Some(k) = &r.kept_gains {
                j["kept_gains"] = json!({
                    "cause": k.cause.to_string(),
                    "failed_knots": k.failed_knots(),
                    "iteration": k.written.iter().map(|w| w.map(|(i, _)| i)).collect::<Vec<_>>(),
                    "preg": k.written.iter().map(|w| w.map_or(Value::Null, |(_, p)| number(p))).collect::<Vec<_>>(),
                    "from_failed_pass": k.from_failed_pass,
                });
            }
        }
        j
    }

    /// Writes the JSON alone to `path` (its directory must exist); `path`.
    ///
    /// # Errors
    /// [`WriteError`] naming the file.
    pub fn write_json(&self, path: &Path) -> Result<PathBuf, WriteError> {
        let mut text = String::new();
        pretty(&self.to_json(), 0, &mut text);
        std::fs::write(path, text + "\n").map_err(|source| WriteError {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(path.to_path_buf())
    }

    /// Writes `dir/solution.json` and, with `csv`, `dir/xs.csv` and
    /// `dir/us.csv` (creating `dir`); returns the files written.
    pub fn write(&self, dir: &Path, csv: bool) -> Result<Vec<PathBuf>, WriteError> {
        let fail = |path: &Path| {
            let path = path.to_path_buf();
            move |source| WriteError { path, source }
        };
        std::fs::create_dir_all(dir).map_err(fail(dir))?;
        let mut written = vec![self.write_json(&dir.join("solution.json"))?];
        if csv {
            for (name, rows, var) in [("xs.csv", &self.xs, "x"), ("us.csv", &self.us, "u")] {
                let path = dir.join(name);
                std::fs::write(&path, table(rows, var)).map_err(fail(&path))?;
                written.push(path);
            }
        }
        Ok(written)
    }
}

/// A JSON number, `null` when not finite.
pub(crate) fn number(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

pub(crate) fn numbers(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| number(x)).collect())
}

/// Matrices as arrays of rows.
fn matrices(ms: &[Mat<f64>]) -> Value {
    Value::Array(
        ms.iter()
            .map(|m| {
                Value::Array(
                    (0..m.nrows())
                        .map(|i| Value::Array((0..m.ncols()).map(|j| number(m[(i, j)])).collect()))
                        .collect(),
                )
            })
            .collect(),
    )
}

/// Pretty JSON with the arrays of scalars (a state, a row) on one line.
pub(crate) fn pretty(v: &Value, depth: usize, out: &mut String) {
    let pad = |d: usize| "  ".repeat(d);
    let scalar = |v: &Value| !matches!(v, Value::Array(_) | Value::Object(_));
    match v {
        Value::Array(a) if a.is_empty() => out.push_str("[]"),
        Value::Array(a) if a.iter().all(scalar) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&x.to_string());
            }
            out.push(']');
        }
        Value::Array(a) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                pretty(x, depth + 1, out);
                out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(depth));
            out.push(']');
        }
        Value::Object(o) if o.is_empty() => out.push_str("{}"),
        Value::Object(o) => {
            out.push_str("{\n");
            for (i, (k, x)) in o.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                out.push_str(&Value::String(k.clone()).to_string());
                out.push_str(": ");
                pretty(x, depth + 1, out);
                out.push_str(if i + 1 < o.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(depth));
            out.push('}');
        }
        _ => out.push_str(&v.to_string()),
    }
}

pub(crate) fn vectors(v: &[Vec<f64>]) -> Value {
    Value::Array(
        v.iter()
            .map(|r| Value::Array(r.iter().map(|&x| number(x)).collect()))
            .collect(),
    )
}

/// `knot,var0,var1,…` with one row per knot; rows shorter than the widest
/// (impulse knots have no control) leave their last fields empty.
fn table(rows: &[Vec<f64>], var: &str) -> String {
    let width = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut s = String::from("knot");
    for i in 0..width {
        let _ = write!(s, ",{var}{i}");
    }
    s.push('\n');
    for (t, r) in rows.iter().enumerate() {
        let _ = write!(s, "{t}");
        for i in 0..width {
            match r.get(i) {
                Some(x) => {
                    let _ = write!(s, ",{x:?}");
                }
                None => s.push(','),
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretty_json_keeps_rows_on_one_line() {
        let v = json!({"a": [[1.0, 2.5], []], "b": {"c": null}, "d": []});
        let mut s = String::new();
        pretty(&v, 0, &mut s);
        assert_eq!(
            s,
            "{\n  \"a\": [\n    [1.0, 2.5],\n    []\n  ],\n  \"b\": {\n    \"c\": null\n  },\n  \"d\": []\n}"
        );
        assert_eq!(serde_json::from_str::<Value>(&s).unwrap(), v);
    }

    #[test]
    fn impedance_splits_the_columns() {
        let k = Mat::from_fn(2, 4, |i, j| (i * 4 + j) as f64);
        let (kp, kd) = impedance(&k, 2);
        assert_eq!(kp, (0.0f64 + 1.0 + 16.0 + 25.0).sqrt());
        assert_eq!(kd, (4.0f64 + 9.0 + 36.0 + 49.0).sqrt());
    }

    #[test]
    fn csv_pads_short_rows() {
        let t = table(&[vec![1.0, 2.0], vec![], vec![3.0, 0.5]], "u");
        assert_eq!(t, "knot,u0,u1\n0,1.0,2.0\n1,,\n2,3.0,0.5\n");
    }
}
