//! The paper's experiments (§IV) as files run by `crocus experiment FILE
//! --out DIR` (the layer above `report`: it solves, simulates and writes).
//! Each file names its kind (`experiment: noise_models`), the problem it
//! solves, the simulator and the controllers; bad input is a located error
//! (`file:line:column`), like a problem file.

pub mod jump;
pub mod mpc;
pub mod noise_models;
pub mod plan_figure;
mod plot;
pub use plot::register_font;
pub mod trot_monte_carlo;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::dsl::tree::{Fields, Node};
use crate::dsl::{Source, SpecError};
use crate::multibody::Model;
use crate::noise::contact::{ContactModel, ContactNoise, KnotContacts, WindowStart};
use crate::noise::{Channel, MeasurementForm, Noise};
use crate::report::Solution;
use crate::sim::{ContactParams, SimError, SimParams};
use crate::solver::{Fddp, OnBreakdown, RiskRecursion, Solver, SolverChoice, SolverOptions};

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
    /// Also write each controller's simulation to `OUT/logs/NAME.json` at
    /// the control rate (`crocus experiment --logs`, for `crocus view`).
    pub logs: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            samples: None,
            seed: None,
            shard: crate::sim::monte_carlo::Shard::ALL,
            progress: false,
            logs: false,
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
            no_samples(file, "noise_models", options)?;
            noise_models::run(&src, &root, out, options.logs)
        }
        "mpc" => {
            no_samples(file, "mpc", options)?;
            mpc::run(&src, Some(&root), out, options, &mpc::MpcOverrides::default())
        }
        "jump" => {
            no_samples(file, "jump", options)?;
            jump::run(&src, &root, out, options.logs)
        }
        "trot_monte_carlo" => {
            if options.logs {
                return Err(ExperimentError::Usage(format!(
                    "{}: --logs is for the noise_models, jump and mpc experiments; to see a trot, solve it and run \
                     `crocus simulate OUT/solution.json`",
                    file.display()
                )));
            }
            trot_monte_carlo::run(&src, &root, out, options)
        }
        _ => unreachable!("checked against KINDS"),
    }
}

/// The experiments there are.
pub const KINDS: &[&str] = &["jump", "mpc", "noise_models", "trot_monte_carlo"];

/// Refuses the Monte Carlo overrides for an experiment without samples.
fn no_samples(file: &Path, kind: &str, options: &RunOptions) -> Result<(), ExperimentError> {
    if options.samples.is_some() || options.seed.is_some() || options.shard.count > 1 {
        return Err(ExperimentError::Usage(format!(
            "{}: a {kind} experiment has no samples (--samples, --seed and --shard are for trot_monte_carlo)",
            file.display()
        )));
    }
    Ok(())
}

/// The reference of an experiment: its problem solved by FDDP on flat
/// ground (from the file's initial guess if it has one), with what the
/// simulator and the noise models need to know about it.
pub(crate) struct Reference {
    pub model: Arc<Model>,
    /// The duration of each running knot (s).
    pub durations: Vec<f64>,
    /// The stance and swing frames of each running knot.
    pub plan: Vec<KnotContacts>,
    /// Every frame that is in contact at some knot, sorted by name.
    pub feet: Vec<String>,
    /// The number of running knots `T`.
    pub horizon: usize,
    /// The FDDP solution, labelled `DDP`.
    pub ddp: Solution,
    /// The problem (the plan of a receding horizon).
    pub problem: crate::problem::ShootingProblem,
    /// The wall time of the solve (s).
    pub seconds: f64,
    /// Where the robot comes from (for the simulation logs).
    pub robot: Option<crate::dsl::RobotSource>,
    /// The problem's name.
    pub name: String,
}

impl Reference {
    /// Loads and solves the problem of `path`; `src` and `pos` locate errors
    /// about what the problem lacks (a robot, knot durations).
    pub fn solve(path: &Path, src: &Source, pos: crate::dsl::tree::Pos) -> Result<Self, ExperimentError> {
        let p = crate::dsl::load(path)?;
        let model = p
            .model
            .clone()
            .ok_or_else(|| src.error_at(pos, "the problem has no robot"))?;
        let durations = p
            .knot_durations()
            .ok_or_else(|| src.error_at(pos, "the problem has knots of unknown duration"))?;
        let plan = p.contact_plan().unwrap_or_default();
        let mut feet: Vec<String> = p.phases.iter().flat_map(|ph| ph.contacts.iter().cloned()).collect();
        feet.sort();
        feet.dedup();
        let horizon = p.problem.horizon();
        let (xs, us) = p.guess.clone().unwrap_or_default();
        let started = Instant::now();
        let mut fddp = Fddp::new(p.problem);
        let report = if xs.is_empty() {
            fddp.solve()
        } else {
            fddp.solve_from(&xs, &us, false)
        }
        .map_err(|e| ExperimentError::Controller {
            controller: "DDP".into(),
            message: e.to_string(),
        })?;
        Ok(Self {
            model,
            durations,
            plan,
            feet,
            horizon,
            ddp: Solution::from_solver("DDP", &fddp, &report),
            seconds: started.elapsed().as_secs_f64(),
            problem: fddp.into_problem(),
            robot: p.robot.clone(),
            name: p.name.clone(),
        })
    }

    /// The end time of each running knot (s).
    pub fn knot_times(&self) -> Vec<f64> {
        self.durations
            .iter()
            .scan(0.0, |t, d| {
                *t += d;
                Some(*t)
            })
            .collect()
    }

    /// The contact frames as `&str`, for [`crate::sim::Simulator::new`].
    pub fn feet(&self) -> Vec<&str> {
        self.feet.iter().map(String::as_str).collect()
    }
}

/// The `simulator:` section: `dt`, `stiffness`, `damping`, `friction`,
/// `control_dt` (defaults: the paper's), `integrator: semi_implicit |
/// explicit` (the Euler variant, [`crate::sim::Integrator`]).
fn simulator(f: &Fields<'_>, src: &Source) -> Result<(SimParams, f64), SpecError> {
    let mut params = SimParams::default();
    let mut control_dt = 1e-3;
    if let Some(n) = f.get("simulator") {
        let s = n
            .fields(
                "simulator",
                &["dt", "stiffness", "damping", "friction", "control_dt", "integrator"],
            )
            .map_err(|e| src.tree_error(e))?;
        if let Some(w) = s
            .opt("integrator", |n, w| n.word(w, &["semi_implicit", "explicit"]))
            .map_err(|e| src.tree_error(e))?
        {
            params.integrator = if w.value == "explicit" {
                crate::sim::Integrator::Explicit
            } else {
                crate::sim::Integrator::SemiImplicit
            };
        }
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

/// `{position: P, velocity: V}`: the variances of a position and of a
/// velocity (both ≥ 0).
fn variance_pair(n: &Node, what: &str, src: &Source) -> Result<(f64, f64), SpecError> {
    let e = |e| src.tree_error(e);
    let f = n.fields(what, &["position", "velocity"]).map_err(e)?;
    let p = f.with("position", |n, w| n.non_negative(w)).map_err(e)?.value;
    let v = f.with("velocity", |n, w| n.non_negative(w)).map_err(e)?.value;
    Ok((p, v))
}

/// The `noise:` section of a contact-uncertainty experiment: `process` (Ω,
/// ≥ 0), `full_state` (Γ_fs, > 0), `after_touchdown` (knots, default
/// `default_after`), `foot` (Γ_c, [`variance_pair`]), and the keys `extra`
/// that the caller reads from the returned fields.
struct NoiseSection<'a> {
    process: f64,
    full_state: f64,
    after_touchdown: usize,
    foot: (f64, f64),
    fields: Fields<'a>,
}

/// The section's `from: lift_off | apex` (where each swing's contact term
/// starts, [`crate::noise::WindowStart`]; `default` when absent): the caller
/// lists `"from"` among its extra keys.
fn window_start(noise: &NoiseSection<'_>, src: &Source, default: WindowStart) -> Result<WindowStart, SpecError> {
    let w = noise
        .fields
        .opt("from", |n, w| n.word(w, &["lift_off", "apex"]))
        .map_err(|e| src.tree_error(e))?;
    Ok(match w.as_ref().map(|a| a.value.as_str()) {
        Some("apex") => WindowStart::Apex,
        Some(_) => WindowStart::LiftOff,
        None => default,
    })
}

fn noise_section<'a>(
    f: &Fields<'a>,
    src: &Source,
    extra: &[&'static str],
    default_after: usize,
) -> Result<NoiseSection<'a>, SpecError> {
    let e = |e| src.tree_error(e);
    let mut keys = vec!["process", "full_state", "after_touchdown", "foot"];
    keys.extend_from_slice(extra);
    let nf = f.req("noise").map_err(e)?.fields("noise", &keys).map_err(e)?;
    Ok(NoiseSection {
        process: nf.with("process", |n, w| n.non_negative(w)).map_err(e)?.value,
        full_state: nf.with("full_state", |n, w| n.positive(w)).map_err(e)?.value,
        after_touchdown: nf
            .opt("after_touchdown", |n, w| n.count(w))
            .map_err(e)?
            .map_or(default_after, |a| a.value),
        foot: variance_pair(nf.req("foot").map_err(e)?, "noise.foot", src)?,
        fields: nf,
    })
}

/// The risk-sensitive controllers besides DDP (`controllers:`, at least
/// one), each with whether it runs around its own nominal trajectory
/// (`nominal: own`) rather than DDP's (`shared`): the controller's
/// `nominal`, else the file's, else `shared`.
fn controllers(f: &Fields<'_>, src: &Source) -> Result<Vec<Risk>, SpecError> {
    let e = |e| src.tree_error(e);
    let list = f.with("controllers", |n, w| n.seq(w)).map_err(e)?;
    let own = f
        .opt("nominal", |n, w| n.word(w, &["shared", "own"]))
        .map_err(e)?
        .is_some_and(|a| a.value == "own");
    let mut risks = Vec::new();
    for (i, c) in list.iter().enumerate() {
        risks.push(Risk::read(c, &format!("controllers[{i}]"), src, own)?);
    }
    if risks.is_empty() {
        return Err(src.error_at(f.pos(), "controllers: at least one risk-sensitive controller"));
    }
    Ok(risks)
}

/// One risk-sensitive configuration of an experiment: the recursion (the
/// exact one, the original code's `ral2021`, or the optimal output feedback
/// `whittle`) and σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Risk {
    pub recursion: RiskRecursion,
    /// σ, or with `of_breakdown` the fraction of the breakdown σ* to run at.
    pub sigma: f64,
    /// `sigma: {of_breakdown: F}`: σ = F·σ*, σ* the smallest σ > 0 at which
    /// the controller's first iteration from DDP's solution breaks down
    /// (found by the command; F < 0 mirrors it: with positive semi-definite
    /// costs a risk-seeking σ has no breakdown).
    pub of_breakdown: bool,
    /// `measurement: none`: the process noise only (the state known):
    /// iterative LEQG.
    pub process_only: bool,
    /// `{scaled_ddp: s}`: DDP's gains times `s`, around DDP's nominal (what
    /// softening alone does); no solve.
    pub scaled_ddp: Option<f64>,
    /// `ral2021` only: keep the last gains at the regularisation cap, as
    /// the RA-L code did (`on_breakdown: keep_last_gains`).
    pub keep_last_gains: bool,
    /// Played around its own nominal trajectory and feed-forward (`nominal:
    /// own`, as the RA-L code did) rather than DDP's.
    pub own: bool,
    /// When the measurement is taken (`form: predictor`, the default: the
    /// current state; `filtered`: the next one, `F = A_t` for `ral2021`, as
    /// the RA-L code at cab8a29).
    pub form: MeasurementForm,
}

impl Risk {
    /// Reads `{recursion: exact | ral2021 | whittle, sigma: S[, on_breakdown: fail |
    /// keep_last_gains][, nominal: shared | own][, form: predictor |
    /// filtered]}` (`own`: the file's default).
    fn read(n: &Node, what: &str, src: &Source, own: bool) -> Result<Self, SpecError> {
        let e = |e| src.tree_error(e);
        if n.is_map() {
            if let Some(s) = n.fields(what, &["scaled_ddp"]).ok().and_then(|f| f.get("scaled_ddp")) {
                let scale = s.positive(&format!("{what}.scaled_ddp")).map_err(e)?.value;
                return Ok(Self {
                    recursion: RiskRecursion::Exact,
                    sigma: 0.0,
                    of_breakdown: false,
                    process_only: false,
                    scaled_ddp: Some(scale),
                    keep_last_gains: false,
                    own: false,
                    form: MeasurementForm::Predictor,
                });
            }
        }
        let cf = n
            .fields(
                what,
                &["recursion", "sigma", "on_breakdown", "nominal", "form", "measurement"],
            )
            .map_err(e)?;
        let process_only = cf
            .opt("measurement", |n, w| n.word(w, &["none", "contact"]))
            .map_err(e)?
            .is_some_and(|m| m.value == "none");
        let form = match cf
            .opt("form", |n, w| n.word(w, &["predictor", "filtered"]))
            .map_err(e)?
        {
            Some(f) if f.value == "filtered" => MeasurementForm::Filtered,
            _ => MeasurementForm::Predictor,
        };
        let own = cf
            .opt("nominal", |n, w| n.word(w, &["shared", "own"]))
            .map_err(e)?
            .map_or(own, |a| a.value == "own");
        let rec = cf
            .with("recursion", |n, w| n.word(w, &["exact", "ral2021", "whittle"]))
            .map_err(e)?;
        let recursion = match rec.value.as_str() {
            "ral2021" => RiskRecursion::Ral2021,
            "whittle" => RiskRecursion::Whittle,
            _ => RiskRecursion::Exact,
        };
        let sn = cf.req("sigma").map_err(e)?;
        let (sigma, of_breakdown) = if sn.is_map() {
            let sf = sn.fields(&format!("{what}.sigma"), &["of_breakdown"]).map_err(e)?;
            let f = sf.with("of_breakdown", |n, w| n.number(w)).map_err(e)?;
            if f.value == 0.0 || !f.value.is_finite() {
                return Err(src.error_at(f.pos, format!("{what}.sigma.of_breakdown: a non-zero fraction of σ*")));
            }
            if recursion == RiskRecursion::Ral2021 {
                return Err(src.error_at(
                    f.pos,
                    format!("{what}.sigma.of_breakdown: the ral2021 recursion has no breakdown check; give σ"),
                ));
            }
            (f.value, true)
        } else {
            (sn.number(&format!("{what}.sigma")).map_err(e)?.value, false)
        };
        if process_only && recursion != RiskRecursion::Exact {
            return Err(src.error_at(
                sn.pos,
                format!(
                    "{what}.measurement: `none` (process noise only) is iterative LEQG, the exact recursion's case; \
                     give `recursion: exact`"
                ),
            ));
        }
        let keep = cf
            .opt("on_breakdown", |n, w| n.word(w, &["fail", "keep_last_gains"]))
            .map_err(e)?;
        let keep_last_gains = match keep {
            Some(k) if k.value == "keep_last_gains" => {
                if recursion != RiskRecursion::Ral2021 {
                    return Err(src.error_at(
                        k.pos,
                        format!(
                            "{what}.on_breakdown: `keep_last_gains` is what the ral2021 recursion can do at its \
                             regularisation cap (the RA-L code's behaviour); the {} recursion fails instead",
                            recursion.word()
                        ),
                    ));
                }
                true
            }
            _ => false,
        };
        Ok(Self {
            recursion,
            sigma,
            of_breakdown,
            process_only,
            scaled_ddp: None,
            keep_last_gains,
            own,
            form,
        })
    }

    /// `exact`, `ral2021` or `whittle`.
    pub fn recursion(&self) -> &'static str {
        self.recursion.word()
    }

    /// The controller's name in tables: `Risk-Contact (ral2021, σ = 10,
    /// filtered, last gains, own nominal)`.
    pub fn label(&self, model: &str) -> String {
        if let Some(s) = self.scaled_ddp {
            return format!("DDP ×{s}");
        }
        let (model, sigma) = (
            if self.process_only { "LEQG" } else { model },
            if self.of_breakdown {
                format!("{}σ*", self.sigma)
            } else {
                self.sigma.to_string()
            },
        );
        format!(
            "{model} ({}, σ = {sigma}{}{}{})",
            self.recursion(),
            if self.form == MeasurementForm::Filtered {
                ", filtered"
            } else {
                ""
            },
            if self.keep_last_gains { ", last gains" } else { "" },
            if self.own { ", own nominal" } else { "" }
        )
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
    if let Some(scale) = risk.scaled_ddp {
        let mut s = ddp.clone();
        for k in s.K.iter_mut() {
            k.as_mut_slice().iter_mut().for_each(|v| *v *= scale);
        }
        s.Kp_norm
            .iter_mut()
            .chain(s.Kd_norm.iter_mut())
            .for_each(|v| *v *= scale);
        s.problem = label.to_string();
        return Ok(s);
    }
    let noise = controller_noise(noise, &risk);
    let fail = |message: String| ExperimentError::Controller {
        controller: label.to_string(),
        message,
    };
    let (sigma, label) = if risk.of_breakdown {
        let star = breakdown_sigma(label, problem_path, &noise, &risk, ddp)?;
        let sigma = risk.sigma * star;
        (sigma, label.replacen("σ*", &format!("σ* = {sigma:.3e}"), 1))
    } else {
        (risk.sigma, label.to_string())
    };
    let problem = crate::dsl::load(problem_path)?.problem;
    let mut rs = risk_choice(noise, sigma, &risk)
        .build(problem, SolverOptions::default())
        .map_err(|e| fail(e.to_string()))?;
    let r = rs.solve_from(&ddp.xs, &ddp.us, true).map_err(|e| fail(e.to_string()))?;
    Ok(Solution::from_solver(&label, rs.as_ref(), &r))
}

/// The noise a controller plans against: the study's, in the controller's
/// measurement form, or its process noise alone (`measurement: none`).
fn controller_noise(mut noise: Noise, risk: &Risk) -> Noise {
    if risk.process_only {
        noise.measurement = None;
    }
    if let Some((form, _)) = &mut noise.measurement {
        *form = risk.form;
    }
    noise
}

fn risk_choice(noise: Noise, sigma: f64, risk: &Risk) -> SolverChoice {
    SolverChoice::RiskSensitive {
        noise,
        sigma,
        recursion: risk.recursion,
        on_breakdown: if risk.keep_last_gains {
            OnBreakdown::KeepLastGains
        } else {
            OnBreakdown::Fail
        },
    }
}

/// The breakdown σ* of a controller: the smallest σ > 0 at which its first
/// iteration from DDP's solution fails with a `RiskBreakdown` (bracketed by
/// doubling or halving from σ = 1, then bisected in log scale to 0.1 %;
/// the largest σ found to exist is returned).
pub(crate) fn breakdown_sigma(
    label: &str,
    problem_path: &Path,
    noise: &Noise,
    risk: &Risk,
    ddp: &Solution,
) -> Result<f64, ExperimentError> {
    let fail = |message: String| ExperimentError::Controller {
        controller: label.to_string(),
        message,
    };
    let exists = |sigma: f64| -> Result<bool, ExperimentError> {
        let options = SolverOptions {
            max_iter: 1,
            ..SolverOptions::default()
        };
        let problem = crate::dsl::load(problem_path)?.problem;
        let mut rs = risk_choice(noise.clone(), sigma, risk)
            .build(problem, options)
            .map_err(|e| fail(e.to_string()))?;
        Ok(!matches!(
            rs.solve_from(&ddp.xs, &ddp.us, true),
            Err(crate::solver::SolverError::RiskBreakdown { .. })
        ))
    };
    let (mut lo, mut hi) = (1.0_f64, 1.0_f64);
    if exists(1.0)? {
        while exists(2.0 * hi)? {
            hi *= 2.0;
            if hi > 1e12 {
                return Err(fail("no risk breakdown up to σ = 1e12: give σ".into()));
            }
        }
        lo = hi;
        hi *= 2.0;
    } else {
        while !exists(0.5 * lo)? {
            lo *= 0.5;
            if lo < 1e-12 {
                return Err(fail("the expectation does not exist even at σ = 1e-12".into()));
            }
        }
        hi = lo;
        lo *= 0.5;
    }
    while hi / lo > 1.001 {
        let mid = (lo * hi).sqrt();
        if exists(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// The exact `J(σ)` and `E[L]` of a solution's policy on the local
/// linear-Gaussian model of `problem_path` under `noise` (the study's, with
/// its measurement): a `whittle` solution's gains on its own estimator, any
/// other's on the Kalman filter. `None` when `E exp(σL)` is infinite.
pub(crate) fn evaluate_solution(
    problem_path: &Path,
    noise: &Noise,
    sigma: f64,
    nominal: &Solution,
    gains: &Solution,
) -> Result<Option<[f64; 2]>, ExperimentError> {
    use crate::solver::{RiskSensitive, RiskSensitiveWhittle, SolverError};
    let problem = crate::dsl::load(problem_path)?.problem;
    let fail = |message: String| ExperimentError::Controller {
        controller: gains.problem.clone(),
        message,
    };
    let whittle = gains.risk.as_ref().is_some_and(|r| r.recursion == "whittle");
    let result = if whittle {
        RiskSensitiveWhittle::new(problem, noise.clone(), sigma)
            .map_err(|e| fail(e.to_string()))?
            .evaluate_policy(&nominal.xs, &nominal.us, &gains.K)
    } else {
        RiskSensitive::new(problem, noise.clone(), sigma)
            .map_err(|e| fail(e.to_string()))?
            .evaluate_policy(&nominal.xs, &nominal.us, &gains.K)
    };
    match result {
        Ok(e) => Ok(Some([e.objective, e.expected])),
        Err(SolverError::RiskBreakdown { .. }) => Ok(None),
        Err(e) => Err(fail(e.to_string())),
    }
}

/// Creates the output directory `out` (and its parents) if needed.
fn create(out: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(out).map_err(|e| ExperimentError::Write {
        path: out.to_path_buf(),
        message: e.to_string(),
    })
}

/// Writes the simulation of each controller `(name, solution whose gains
/// were played, playback)` to `out/logs/<slug>.json` ([`write_log`]).
fn write_logs(
    out: &Path,
    reference: &Reference,
    runs: &[(&str, &Solution, &crate::sim::Playback)],
    sampling: (f64, f64),
    files: &mut Vec<PathBuf>,
) -> Result<(), ExperimentError> {
    for (controller, solution, log) in runs {
        let gains: Vec<(f64, f64)> = solution
            .K
            .iter()
            .map(|k| crate::report::impedance(k, reference.model.nv))
            .collect();
        write_log(out, reference, controller, &gains, log, sampling, files)?;
    }
    Ok(())
}

/// Writes the simulation of `controller` (which played the gains of
/// `(|Kp|, |Kd|)` per knot) to `out/logs/<slug>.json`, sampled at the
/// control rate (`sampling`: the control period and the simulator's step).
fn write_log(
    out: &Path,
    reference: &Reference,
    controller: &str,
    gains: &[(f64, f64)],
    log: &crate::sim::Playback,
    sampling: (f64, f64),
    files: &mut Vec<PathBuf>,
) -> Result<(), ExperimentError> {
    let mut knot_times = vec![0.0];
    knot_times.extend(reference.knot_times());
    let (kp, kd): (Vec<f64>, Vec<f64>) = gains.iter().copied().unzip();
    let record = crate::report::SimulationLog {
        controller: controller.to_string(),
        problem: reference.name.clone(),
        robot: reference.robot.clone(),
        contacts: reference.feet.clone(),
        playback: log,
        every: ((sampling.0 / sampling.1).round() as usize).max(1),
        knot_times,
        Kp_norm: kp,
        Kd_norm: kd,
    };
    let path = out
        .join("logs")
        .join(format!("{}.json", crate::report::slug(controller)));
    let written = record.write(&path).map_err(|e| ExperimentError::Write {
        path: e.path.clone(),
        message: e.source.to_string(),
    })?;
    files.push(written);
    Ok(())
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
