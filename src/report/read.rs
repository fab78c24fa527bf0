//! Reading `solution.json` and `simulation.json` back, for `crocus view`
//! and `crocus simulate`: every missing key, wrong type, wrong length or
//! non-finite number is an error naming the file and the key path
//! (`xs[12][3]`); malformed JSON names the line and column.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde_json::Value;

use crate::dsl::RobotSource;
use crate::linalg::Mat;
use crate::sim::{Block, Terrain};

/// A results file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be opened or read.
    #[error("cannot read {file}: {message}")]
    Io { file: PathBuf, message: String },
    /// The file is not JSON.
    #[error("{file}:{line}:{column}: not valid JSON: {message}")]
    Json {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// The JSON is not a crocus solution or simulation.
    #[error("{file}: {message}")]
    Schema { file: PathBuf, message: String },
}

/// A contact phase of a solution.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseRecord {
    pub name: String,
    /// `contact`, `impulse`, `model` or `terminal`.
    pub kind: String,
    pub first: usize,
    pub knots: usize,
    /// The frames in contact.
    pub contacts: Vec<String>,
}

/// A `solution.json`.
#[derive(Clone, Debug)]
#[allow(non_snake_case)]
pub struct SolutionFile {
    pub problem: String,
    pub solver: String,
    pub robot: Option<RobotSource>,
    pub xs: Vec<Vec<f64>>,
    pub us: Vec<Vec<f64>>,
    pub K: Vec<Mat<f64>>,
    /// The time of each state (absent in files written before crocus recorded it).
    pub times: Option<Vec<f64>>,
    pub phases: Vec<PhaseRecord>,
    pub Kp_norm: Vec<f64>,
    pub Kd_norm: Vec<f64>,
    /// The problem file it solves (absent for bundled problems and in files
    /// written before crocus recorded it).
    pub problem_file: Option<PathBuf>,
    /// A risk-sensitive solution's σ.
    pub sigma: Option<f64>,
    /// A risk-sensitive solution's recursion (`"exact"`, `"ral2021"`, `"whittle"`).
    pub recursion: Option<String>,
}

/// A `simulation.json`.
#[derive(Clone, Debug)]
#[allow(non_snake_case)]
pub struct SimulationFile {
    pub controller: String,
    pub problem: String,
    pub robot: Option<RobotSource>,
    /// The contact frames, in the order of `forces`.
    pub contacts: Vec<String>,
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    /// Per sample, the world force on each contact point.
    pub forces: Vec<Vec<[f64; 3]>>,
    /// Per sample, the largest normal force of each contact point since the
    /// previous sample (absent in logs that did not record it).
    pub fz_max: Option<Vec<Vec<f64>>>,
    /// The ground from each time on.
    pub terrain: Vec<(f64, Terrain)>,
    pub knot_times: Vec<f64>,
    pub Kp_norm: Vec<f64>,
    pub Kd_norm: Vec<f64>,
}

/// What a results file holds.
#[derive(Clone, Debug)]
pub enum ResultsFile {
    Solution(SolutionFile),
    Simulation(SimulationFile),
}

/// The robot model of a results file: `robot` given explicitly (`--robot`),
/// else the file's own.
pub fn load_robot(
    file: &Path,
    recorded: Option<&RobotSource>,
    given: Option<&RobotSource>,
) -> Result<(RobotSource, crate::multibody::Model), ReadError> {
    let schema = |message: String| ReadError::Schema {
        file: file.to_path_buf(),
        message,
    };
    let Some(r) = given.or(recorded) else {
        return Err(schema(
            "no `robot` recorded (a solution of a problem without a robot, or written by an older crocus): \
             give the robot with --robot URDF [--free-flyer]"
                .into(),
        ));
    };
    if !r.urdf.is_file() {
        return Err(schema(format!(
            "its robot's URDF {} does not exist (moved?): give it with --robot URDF [--free-flyer]",
            r.urdf.display()
        )));
    }
    let root = if r.free_flyer {
        crate::multibody::RootJoint::FreeFlyer
    } else {
        crate::multibody::RootJoint::Fixed
    };
    let model = crate::multibody::from_urdf_file(&r.urdf, root).map_err(|e| schema(format!("its robot: {e}")))?;
    Ok((r.clone(), model))
}

/// Reads a `solution.json` or a `simulation.json`.
pub fn read(path: &Path) -> Result<ResultsFile, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReadError::Io {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse(&text, path)
}

/// [`read`] on the text of the file `path`.
pub fn parse(text: &str, path: &Path) -> Result<ResultsFile, ReadError> {
    let v: Value = serde_json::from_str(text).map_err(|e| ReadError::Json {
        file: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: e.to_string().split(" at line ").next().unwrap_or_default().to_string(),
    })?;
    let schema = |message: String| ReadError::Schema {
        file: path.to_path_buf(),
        message,
    };
    let root = At {
        v: &v,
        path: String::new(),
    };
    if !v.is_object() {
        return Err(schema(
            "not a crocus solution or simulation (expected a JSON object)".into(),
        ));
    }
    if v.get("kind").and_then(Value::as_str) == Some("simulation") {
        simulation(&root).map(ResultsFile::Simulation).map_err(schema)
    } else if v.get("xs").is_some() {
        solution(&root).map(ResultsFile::Solution).map_err(schema)
    } else {
        Err(schema(
            "not a crocus solution or simulation: a solution has `xs`, `us` and `K` (crocus solve --out), a \
             simulation has `\"kind\": \"simulation\"` (crocus simulate, crocus experiment --logs)"
                .into(),
        ))
    }
}

/// A JSON value and its key path, for messages.
struct At<'a> {
    v: &'a Value,
    path: String,
}

impl<'a> At<'a> {
    fn key(&self, k: &str) -> Result<At<'a>, String> {
        let path = if self.path.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.path)
        };
        match self.v.get(k) {
            Some(v) => Ok(At { v, path }),
            None => Err(format!("`{path}` is missing")),
        }
    }

    fn opt(&self, k: &str) -> Option<At<'a>> {
        self.key(k).ok().filter(|a| !a.v.is_null())
    }

    fn items(&self) -> Result<Vec<At<'a>>, String> {
        let a = self
            .v
            .as_array()
            .ok_or_else(|| format!("`{}`: expected an array", self.path))?;
        Ok(a.iter()
            .enumerate()
            .map(|(i, v)| At {
                v,
                path: format!("{}[{i}]", self.path),
            })
            .collect())
    }

    fn number(&self) -> Result<f64, String> {
        match self.v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(format!(
                "`{}`: expected a finite number, got {}",
                self.path,
                brief(self.v)
            )),
        }
    }

    fn count(&self) -> Result<usize, String> {
        self.v
            .as_u64()
            .map(|n| n as usize)
            .ok_or_else(|| format!("`{}`: expected a whole number, got {}", self.path, brief(self.v)))
    }

    fn string(&self) -> Result<String, String> {
        self.v
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| format!("`{}`: expected a string, got {}", self.path, brief(self.v)))
    }

    fn numbers(&self) -> Result<Vec<f64>, String> {
        self.items()?.iter().map(At::number).collect()
    }

    fn strings(&self) -> Result<Vec<String>, String> {
        self.items()?.iter().map(At::string).collect()
    }

    /// An array of rows of `width` numbers (any width if `None`).
    fn rows(&self, width: Option<usize>) -> Result<Vec<Vec<f64>>, String> {
        let rows: Vec<Vec<f64>> = self.items()?.iter().map(At::numbers).collect::<Result<_, _>>()?;
        if let Some(w) = width {
            if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != w) {
                return Err(format!(
                    "`{}[{i}]`: expected {w} numbers (like the first), got {}",
                    self.path,
                    r.len()
                ));
            }
        }
        Ok(rows)
    }
}

fn brief(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!("{}…", &s[..s.char_indices().nth(40).map_or(s.len(), |(i, _)| i)])
    } else {
        s
    }
}

fn robot(root: &At<'_>) -> Result<Option<RobotSource>, String> {
    let Some(r) = root.opt("robot") else {
        return Ok(None);
    };
    let urdf = PathBuf::from(r.key("urdf")?.string()?);
    let base = r.key("base")?.string()?;
    let free_flyer = match base.as_str() {
        "free_flyer" => true,
        "fixed" => false,
        other => {
            return Err(format!(
                "`robot.base`: expected \"free_flyer\" or \"fixed\", got \"{other}\""
            ))
        }
    };
    Ok(Some(RobotSource { urdf, free_flyer }))
}

fn increasing(v: &[f64], what: &str) -> Result<(), String> {
    match v.windows(2).position(|w| w[1] < w[0]) {
        Some(i) => Err(format!(
            "`{what}[{}]`: times must not decrease ({} after {})",
            i + 1,
            v[i + 1],
            v[i]
        )),
        None => Ok(()),
    }
}

fn solution(root: &At<'_>) -> Result<SolutionFile, String> {
    let xs = root.key("xs")?.rows(None)?;
    if xs.is_empty() {
        return Err("`xs`: no states".into());
    }
    let nx = xs[0].len();
    if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| x.len() != nx) {
        return Err(format!(
            "`xs[{i}]`: expected {nx} numbers (like xs[0]), got {}",
            x.len()
        ));
    }
    let horizon = xs.len() - 1;
    let us = root.key("us")?.rows(None)?;
    if us.len() != horizon {
        return Err(format!(
            "`us`: expected {horizon} controls (one per knot: xs has {} states), got {}",
            xs.len(),
            us.len()
        ));
    }
    // No gains at all (`K: []`): a motion without feedback, as `crocus plan` writes.
    let gains = root.key("K")?.items()?;
    if !gains.is_empty() && gains.len() != horizon {
        return Err(format!("`K`: expected {horizon} gains (or none), got {}", gains.len()));
    }
    let mut k = Vec::with_capacity(horizon);
    for (t, g) in gains.iter().enumerate() {
        let rows = g.rows(None)?;
        let cols = rows.first().map_or(0, Vec::len);
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != cols) {
            return Err(format!("`K[{t}][{i}]`: expected {cols} numbers, got {}", r.len()));
        }
        if rows.len() != us[t].len() {
            return Err(format!(
                "`K[{t}]`: expected {} rows (the size of us[{t}]), got {}",
                us[t].len(),
                rows.len()
            ));
        }
        k.push(Mat::from_fn(rows.len(), cols, |i, j| rows[i][j]));
    }
    let times = match root.opt("times") {
        Some(t) => {
            let times = t.numbers()?;
            if times.len() != xs.len() {
                return Err(format!(
                    "`times`: expected {} times (one per state), got {}",
                    xs.len(),
                    times.len()
                ));
            }
            increasing(&times, "times")?;
            Some(times)
        }
        None => None,
    };
    let mut phases = Vec::new();
    if let Some(ps) = root.opt("phases") {
        for p in ps.items()? {
            let record = PhaseRecord {
                name: p.key("name")?.string()?,
                kind: p.key("kind")?.string()?,
                first: p.key("first")?.count()?,
                knots: p.key("knots")?.count()?,
                contacts: p.key("contacts")?.strings()?,
            };
            if record.first + record.knots > xs.len() {
                return Err(format!(
                    "`{}`: knots {}..{} beyond the {} states",
                    p.path,
                    record.first,
                    record.first + record.knots,
                    xs.len()
                ));
            }
            phases.push(record);
        }
    }
    let norms = |key: &str| -> Result<Vec<f64>, String> {
        match root.opt(key) {
            Some(a) => {
                let v = a.numbers()?;
                // Empty with the gains of a motion without feedback.
                if v.len() != k.len() {
                    return Err(format!(
                        "`{key}`: expected {} numbers (one per gain), got {}",
                        k.len(),
                        v.len()
                    ));
                }
                Ok(v)
            }
            None => Ok(Vec::new()),
        }
    };
    Ok(SolutionFile {
        problem: root.opt("problem").map(|p| p.string()).transpose()?.unwrap_or_default(),
        solver: root.opt("solver").map(|p| p.string()).transpose()?.unwrap_or_default(),
        robot: robot(root)?,
        Kp_norm: norms("Kp_norm")?,
        Kd_norm: norms("Kd_norm")?,
        xs,
        us,
        K: k,
        times,
        phases,
        problem_file: root
            .opt("problem_file")
            .map(|p| p.string())
            .transpose()?
            .map(PathBuf::from),
        sigma: match root.opt("sigma") {
            Some(s) if !s.v.is_null() => Some(s.number()?),
            _ => None,
        },
        recursion: root.opt("recursion").map(|p| p.string()).transpose()?,
    })
}

fn simulation(root: &At<'_>) -> Result<SimulationFile, String> {
    let t = root.key("t")?.numbers()?;
    if t.is_empty() {
        return Err("`t`: no samples".into());
    }
    increasing(&t, "t")?;
    let q = root.key("q")?.rows(None)?;
    let nq = q.first().map_or(0, Vec::len);
    if q.len() != t.len() {
        return Err(format!("`q`: expected {} samples (like `t`), got {}", t.len(), q.len()));
    }
    if let Some((i, x)) = q.iter().enumerate().find(|(_, x)| x.len() != nq) {
        return Err(format!("`q[{i}]`: expected {nq} numbers (like q[0]), got {}", x.len()));
    }
    let contacts = root.key("contacts")?.strings()?;
    let raw = root.key("forces")?.rows(Some(3 * contacts.len()))?;
    if raw.len() != t.len() {
        return Err(format!(
            "`forces`: expected {} samples (like `t`), got {}",
            t.len(),
            raw.len()
        ));
    }
    let forces = raw
        .iter()
        .map(|r| r.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
        .collect();
    let fz_max = match root.opt("fz_max") {
        Some(a) => {
            let rows = a.rows(Some(contacts.len()))?;
            if rows.len() != t.len() {
                return Err(format!(
                    "`fz_max`: expected {} samples (like `t`), got {}",
                    t.len(),
                    rows.len()
                ));
            }
            Some(rows)
        }
        None => None,
    };
    let mut terrain = Vec::new();
    if let Some(ts) = root.opt("terrain") {
        for entry in ts.items()? {
            let from = entry.key("from")?.number()?;
            let floor = entry.key("floor")?.number()?;
            let mut blocks = Vec::new();
            for b in entry.key("blocks")?.items()? {
                let c = b.key("center")?;
                let s = b.key("size")?;
                let (c, s) = (c.numbers()?, s.numbers()?);
                if c.len() != 3 || s.len() != 3 || s.iter().any(|x| *x <= 0.0) {
                    return Err(format!(
                        "`{}`: a block has a 3D `center` and 3 positive `size`s",
                        b.path
                    ));
                }
                blocks.push(Block {
                    center: Vector3::new(c[0], c[1], c[2]),
                    half: Vector3::new(0.5 * s[0], 0.5 * s[1], 0.5 * s[2]),
                });
            }
            terrain.push((from, Terrain { floor, blocks }));
        }
    }
    let knot_times = root
        .opt("knot_times")
        .map(|a| a.numbers())
        .transpose()?
        .unwrap_or_default();
    increasing(&knot_times, "knot_times")?;
    let horizon = knot_times.len().saturating_sub(1);
    let norms = |key: &str| -> Result<Vec<f64>, String> {
        match root.opt(key) {
            Some(a) => {
                let v = a.numbers()?;
                if v.len() != horizon {
                    return Err(format!(
                        "`{key}`: expected {horizon} numbers (one per knot of `knot_times`), got {}",
                        v.len()
                    ));
                }
                Ok(v)
            }
            None => Ok(Vec::new()),
        }
    };
    Ok(SimulationFile {
        controller: root
            .opt("controller")
            .map(|p| p.string())
            .transpose()?
            .unwrap_or_default(),
        problem: root.opt("problem").map(|p| p.string()).transpose()?.unwrap_or_default(),
        robot: robot(root)?,
        Kp_norm: norms("Kp_norm")?,
        Kd_norm: norms("Kd_norm")?,
        contacts,
        t,
        q,
        forces,
        fz_max,
        terrain,
        knot_times,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse(text, Path::new("f.json")).unwrap_err().to_string()
    }

    #[test]
    fn malformed_json_names_line_and_column() {
        let e = err("{\n  \"xs\": [1,\n}");
        assert!(e.starts_with("f.json:3:1: not valid JSON"), "{e}");
    }

    #[test]
    fn schema_errors_name_the_key_path() {
        assert!(err("[1]").contains("expected a JSON object"));
        assert!(err("{\"a\": 1}").contains("not a crocus solution or simulation"));
        let e = err(r#"{"xs": [[0, 1], [0, 1, 2]], "us": [[0]], "K": [[[0, 0]]]}"#);
        assert!(e.contains("`xs[1]`: expected 2 numbers"), "{e}");
        let e = err(r#"{"xs": [[0, 1], [0, null]], "us": [[0]], "K": [[[0, 0]]]}"#);
        assert!(e.contains("`xs[1][1]`: expected a finite number, got null"), "{e}");
        let e = err(r#"{"xs": [[0], [1]], "us": [[0]], "K": [[[0]]], "times": [0.1, 0.0]}"#);
        assert!(e.contains("`times[1]`: times must not decrease"), "{e}");
        let e = err(r#"{"kind": "simulation", "t": [0, 1], "q": [[0]], "contacts": [], "forces": [[], []]}"#);
        assert!(e.contains("`q`: expected 2 samples"), "{e}");
        let e = err(r#"{"kind": "simulation", "t": [0], "q": [[0]], "contacts": ["F"], "forces": [[0, 1]]}"#);
        assert!(e.contains("`forces[0]`: expected 3 numbers"), "{e}");
    }

    #[test]
    fn a_minimal_solution_reads() {
        let s = r#"{"xs": [[0, 1], [2, 3]], "us": [[4]], "K": [[[5, 6]]], "times": [0, 0.01],
                    "robot": {"urdf": "r.urdf", "base": "fixed"},
                    "phases": [{"name": "p", "kind": "contact", "first": 0, "knots": 1, "contacts": ["F"]}]}"#;
        let ResultsFile::Solution(f) = parse(s, Path::new("f.json")).unwrap() else {
            panic!("a solution")
        };
        assert_eq!(f.xs, vec![vec![0.0, 1.0], vec![2.0, 3.0]]);
        assert_eq!(f.K[0][(0, 1)], 6.0);
        assert_eq!(f.times, Some(vec![0.0, 0.01]));
        assert_eq!(f.phases[0].contacts, vec!["F".to_string()]);
        assert!(!f.robot.unwrap().free_flyer);
    }
}
