//! The paper's experiments (§IV) as files run by `crocus experiment FILE
//! --out DIR` (the layer above `report`: it solves, simulates and writes).
//! Each file names its kind (`experiment: noise_models`), the problem it
//! solves, the simulator and the controllers; bad input is a located error
//! (`file:line:column`), like a problem file.

pub mod noise_models;
pub mod trot_monte_carlo;

use std::path::{Path, PathBuf};

use crate::dsl::tree::{Fields, Node};
use crate::dsl::{Source, SpecError};
use crate::noise::contact::{ContactModel, ContactNoise, KnotContacts};
use crate::noise::{Channel, MeasurementForm, Noise};
use crate::report::Solution;
use crate::sim::{ContactParams, SimError, SimParams};
use crate::solver::{RiskSensitive, RiskSensitiveRal2021, Solver};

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
    /// A shard file that cannot be merged.
    #[error("{file}: {message}")]
    Merge { file: PathBuf, message: String },
    /// A command-line override the experiment does not take.
    #[error("{0}")]
    Usage(String),
}

/// Overrides and settings of a run from the command line.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Samples per batch, instead of the file's (Monte Carlo studies).
    pub samples: Option<usize>,
    /// The seed, instead of the file's.
    pub seed: Option<u64>,
    /// The share of the samples to run (`--shard I/N`); with `N > 1` only
    /// the shard's file is written, for `crocus experiment merge`.
    pub shard: crate::sim::monte_carlo::Shard,
    /// Progress on standard error (a bar on a terminal).
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            samples: None,
            seed: None,
            shard: crate::sim::monte_carlo::Shard::ALL,
            progress: false,
        }
    }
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
    run_file_with(file, out, &RunOptions::default())
}

/// [`run_file`] with command-line overrides.
pub fn run_file_with(file: &Path, out: &Path, options: &RunOptions) -> Result<Outcome, ExperimentError> {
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
        "noise_models" => {
            if options.samples.is_some() || options.seed.is_some() || options.shard.count > 1 {
                return Err(ExperimentError::Usage(format!(
                    "{}: a noise_models experiment has no samples (--samples, --seed and --shard are for trot_monte_carlo)",
                    file.display()
                )));
            }
            noise_models::run(&src, &root, out)
        }
        "trot_monte_carlo" => trot_monte_carlo::run(&src, &root, out, options),
        _ => unreachable!("checked against KINDS"),
    }
}

/// The experiments there are.
pub const KINDS: &[&str] = &["noise_models", "trot_monte_carlo"];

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

/// One risk-sensitive configuration of an experiment: the recursion (the
/// exact one or the original code's, `ral2021`) and σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Risk {
    pub exact: bool,
    pub sigma: f64,
}

impl Risk {
    /// Reads `{recursion: exact | ral2021, sigma: S}`.
    fn read(n: &Node, what: &str, src: &Source) -> Result<Self, SpecError> {
        let e = |e| src.tree_error(e);
        let cf = n.fields(what, &["recursion", "sigma"]).map_err(e)?;
        let rec = cf
            .with("recursion", |n, w| n.word(w, &["exact", "ral2021"]))
            .map_err(e)?;
        let sigma = cf.with("sigma", |n, w| n.number(w)).map_err(e)?.value;
        Ok(Self {
            exact: rec.value == "exact",
            sigma,
        })
    }

    /// `exact` or `ral2021`.
    pub fn recursion(&self) -> &'static str {
        if self.exact {
            "exact"
        } else {
            "ral2021"
        }
    }
}

/// The noise of a contact-uncertainty controller: isotropic process noise
/// `Ω` (0: none), full-state measurement noise `Γ_fs` and the contact term of
/// `model`, active over `window` (paper §III-C, eqs. 22–24), evaluated along
/// the nominal states `xs` (`T` of them).
pub(crate) fn contact_noise(
    label: &str,
    model: &crate::multibody::Model,
    xs: &[Vec<f64>],
    window: &[KnotContacts],
    (process, full_state): (f64, f64),
    contact: ContactModel,
) -> Result<Noise, ExperimentError> {
    let horizon = xs.len();
    let ndx = 2 * model.nv;
    let bad = |message: String| ExperimentError::Controller {
        controller: label.to_string(),
        message,
    };
    let channel = |what: &str, v: f64| Channel::isotropic(what, ndx, v).map_err(|e| bad(e.to_string()));
    let ms = ContactNoise::new(channel("Γ_fs", full_state)?, contact)
        .measurements(model, xs, window)
        .map_err(|e| bad(e.to_string()))?;
    let process = if process > 0.0 {
        channel("Ω", process)?
    } else {
        Channel::none(ndx)
    };
    Ok(Noise {
        process: vec![process; horizon],
        measurement: Some((MeasurementForm::Predictor, ms)),
        initial: Channel::none(ndx),
    })
}

/// Solves the problem of `problem_path` with the risk-sensitive solver
/// (`risk`) under `noise`, warm-started from the DDP solution (the original
/// code's procedure, research note §2.1).
pub(crate) fn solve_risk(
    label: &str,
    problem_path: &Path,
    noise: Noise,
    risk: Risk,
    ddp: &Solution,
) -> Result<Solution, ExperimentError> {
    let problem = crate::dsl::load(problem_path)?.problem;
    let fail = |message: String| ExperimentError::Controller {
        controller: label.to_string(),
        message,
    };
    if risk.exact {
        let mut rs = RiskSensitive::new(problem, noise, risk.sigma).map_err(|e| fail(e.to_string()))?;
        let r = rs.solve_from(&ddp.xs, &ddp.us, true).map_err(|e| fail(e.to_string()))?;
        Ok(Solution::from_risk_sensitive(label, &rs, &r))
    } else {
        let mut rs = RiskSensitiveRal2021::new(problem, noise, risk.sigma).map_err(|e| fail(e.to_string()))?;
        let r = rs.solve_from(&ddp.xs, &ddp.us, true).map_err(|e| fail(e.to_string()))?;
        Ok(Solution::from_ral2021(label, &rs, &r))
    }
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
