//! The paper's experiments (§IV) as files run by `crocus experiment FILE
//! --out DIR` (the layer above `report`: it solves, simulates and writes).
//! Each file names its kind (`experiment: noise_models`), the problem it
//! solves, the simulator and the controllers; bad input is a located error
//! (`file:line:column`), like a problem file.

pub mod noise_models;

use std::path::{Path, PathBuf};

use crate::dsl::tree::Fields;
use crate::dsl::{Source, SpecError};
use crate::sim::{ContactParams, SimError, SimParams};

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The file (or the problem it names) is not valid.
    #[error("{0}")]
    Spec(#[from] SpecError),
    #[error("{controller}: {message}")]
    Controller { controller: String, message: String },
    #[error("the simulation: {0}")]
    Sim(#[from] SimError),
    #[error("cannot write {path}: {message}")]
    Write { path: PathBuf, message: String },
}

/// What a run wrote.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The machine-readable summary (also in `summary.json`).
    pub summary: serde_json::Value,
    /// The Markdown table (also in `table.md`).
    pub table: String,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Runs the experiment of `file`, writing its outputs into `out`.
pub fn run_file(file: &Path, out: &Path) -> Result<Outcome, ExperimentError> {
    let src = Source::read(file)?;
    let root = src.tree()?;
    let entries = root.entries("the experiment").map_err(|e| src.tree_error(e))?;
    let kind = entries
        .iter()
        .find(|(k, _)| k.name == "experiment")
        .map(|(_, n)| n.word("experiment", KINDS))
        .ok_or_else(|| {
            src.error_at(
                root.pos,
                format!("the key 'experiment' is missing (one of: {})", KINDS.join(", ")),
            )
        })?
        .map_err(|e| src.tree_error(e))?;
    match kind.value.as_str() {
        "noise_models" => noise_models::run(&src, &root, out),
        _ => unreachable!("checked against KINDS"),
    }
}

/// The experiments there are.
pub const KINDS: &[&str] = &["noise_models"];

/// The `simulator:` section: `dt`, `stiffness`, `damping`, `friction`,
/// `control_dt` (defaults: the paper's).
fn simulator(f: &Fields<'_>, src: &Source) -> Result<(SimParams, f64), SpecError> {
    let mut params = SimParams::default();
    let mut control_dt = 1e-3;
    if let Some(n) = f.get("simulator") {
        let s = n
            .fields("simulator", &["dt", "stiffness", "damping", "friction", "control_dt"])
            .map_err(|e| src.tree_error(e))?;
        let c = &mut params.contact;
        let read = |key: &str, positive: bool| -> Result<Option<f64>, SpecError> {
            s.opt(key, |n, w| if positive { n.positive(w) } else { n.non_negative(w) })
                .map(|v| v.map(|a| a.value))
                .map_err(|e| src.tree_error(e))
        };
        if let Some(v) = read("dt", true)? {
            params.dt = v;
        }
        let ContactParams {
            stiffness,
            damping,
            friction,
        } = c;
        if let Some(v) = read("stiffness", true)? {
            *stiffness = v;
        }
        if let Some(v) = read("damping", false)? {
            *damping = v;
        }
        if let Some(v) = read("friction", false)? {
            *friction = v;
        }
        if let Some(v) = read("control_dt", true)? {
            control_dt = v;
        }
    }
    Ok((params, control_dt))
}

/// Writes `text` to `dir/name`.
fn write(dir: &Path, name: &str, text: &str, files: &mut Vec<PathBuf>) -> Result<(), ExperimentError> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| ExperimentError::Write {
        path: path.clone(),
        message: e.to_string(),
    })?;
    files.push(path);
    Ok(())
}
