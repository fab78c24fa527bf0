//! Model-predictive control in the simulator (`experiment: mpc`, and the
//! `crocus mpc` command): the problem solved by FDDP over its whole horizon
//! (the plan, and the fixed policy), then played twice in the
//! penalty-contact simulator: by the fixed policy, and by a receding
//! horizon over the plan re-solved from the measured state
//! ([`crate::mpc::ClosedLoop`]).
//!
//! The file:
//!
//! ```yaml
//! experiment: mpc
//! problem: ../solo12/trot_tracking.yaml
//! mpc: {horizon: 100, max_iter: 1, period: 0.01, delay: false, time_budget: 0.01}
//! blocks: [[0.3, 0.1, 0.1, 0.1, 0.02]]   # optional boxes (x, y, sx, sy, h) on the floor
//! against_converged: true                # optional: the gaps to a converged receding horizon
//! simulator: {dt: 1.0e-4}                # as the other experiments
//! ```
//!
//! `mpc` (every key optional): `horizon` (knots, default 100 or the plan's
//! length), `max_iter` (iterations per tick, default 1), `period` (s, the
//! re-solve period: a whole number of knots, default one knot), `delay`
//! (a solve acts one knot late), `time_budget` (s per tick; none by
//! default). Each is checked against the plan where it is written.
//! `against_converged` (or `crocus mpc --against-converged`) solves, beside
//! every tick and from the same measured state, the same window to
//! convergence ([`CONVERGED_MAX_ITER`] iterations at most, no time
//! budget), and reports how far each tick's solve is from it
//! ([`crate::mpc::TickGap`]: cost, coming control, coming gain), in
//! `table.md`, `summary.json` and `ticks.json`.
//!
//! Outputs: `table.md` and `summary.json` (tracking error of both, ticks,
//! convergence), `ticks.json` (every tick's report but its time),
//! `timing.md`, `timing.json` and `timing.svg`/`.png` (ms per tick, median,
//! p99 and real-time factor; the only outputs that depend on the machine),
//! `tracking.svg`/`.png` (base position and velocity error of both against
//! the plan) and, with `--logs` (always with `crocus mpc`),
//! `logs/<controller>.json` for `crocus view`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use plotters::prelude::*;
use serde::Serialize;

use super::plot::{figure, key, legend, Lines};
use super::{create, simulator, write, ExperimentError, Outcome, Reference, RunOptions};
use crate::dsl::tree::{Node, Pos};
use crate::dsl::{Source, SpecError};
use crate::mpc::{ClosedLoop, LoopSettings, Mpc, MpcSettings, TickGap};
use crate::noise::Noise;
use crate::problem::ShootingProblem;
use crate::sim::{
    block_is_valid, play_controlled, play_observed, Block, KnotObserver, Playback, PlaybackOptions, Policy, SimParams,
    Simulator, Terrain,
};
use crate::solver::{OnBreakdown, RiskRecursion, SolverChoice, SolverOptions};

const KEYS: &[&str] = &[
    "experiment",
    "description",
    "problem",
    "mpc",
    "blocks",
    "against_converged",
    "simulator",
];
const MPC_KEYS: &[&str] = &[
    "horizon",
    "max_iter",
    "period",
    "delay",
    "time_budget",
    "recursion",
    "sigma",
];

/// A receding horizon as an experiment's controller: its settings, checked
/// against the plan.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MpcController {
    pub settings: MpcSettings,
    pub every: usize,
    pub delay: bool,
    /// The risk-sensitive recursion and σ at every tick (`None`: FDDP).
    pub risk: Option<(RiskRecursion, f64)>,
}

/// The `mpc:` settings as written, each with where (for errors).
#[derive(Clone, Debug, Default)]
pub(crate) struct MpcSection {
    pub horizon: Option<(usize, Pos)>,
    pub max_iter: Option<(usize, Pos)>,
    pub period: Option<(f64, Pos)>,
    pub delay: Option<bool>,
    pub time_budget: Option<(f64, Pos)>,
    /// `recursion` and `sigma`: a risk-sensitive receding horizon, and
    /// where it was asked for.
    pub risk: Option<(RiskRecursion, f64, Pos)>,
    pub pos: Pos,
}

impl MpcSection {
    /// Reads `{horizon, max_iter, period, delay, time_budget}` (all
    /// optional) and `recursion: exact | ral2021` with its `sigma` (both or
    /// neither).
    pub fn read(n: &Node, what: &str, src: &Source) -> Result<Self, SpecError> {
        let e = |e| src.tree_error(e);
        let f = n.fields(what, MPC_KEYS).map_err(e)?;
        let recursion = f.opt("recursion", |n, w| n.word(w, &["exact", "ral2021"])).map_err(e)?;
        let sigma = f.opt("sigma", |n, w| n.number(w)).map_err(e)?;
        let risk = match (recursion, sigma) {
            (None, None) => None,
            (Some(r), Some(s)) => {
                if s.value == 0.0 {
                    return Err(src.error_at(s.pos, format!("{what}.sigma: σ = 0 is FDDP (leave out `recursion`)")));
                }
                let recursion = if r.value == "exact" {
                    RiskRecursion::Exact
                } else {
                    RiskRecursion::Ral2021
                };
                Some((recursion, s.value, r.pos))
            }
            (Some(r), None) => return Err(src.error_at(r.pos, format!("{what}: `recursion` needs its `sigma`"))),
            (None, Some(s)) => return Err(src.error_at(s.pos, format!("{what}: `sigma` needs a `recursion`"))),
        };
        let at = |a: crate::dsl::At<usize>| (a.value, a.pos);
        let atf = |a: crate::dsl::At<f64>| (a.value, a.pos);
        Ok(Self {
            horizon: f.opt("horizon", |n, w| n.positive_count(w)).map_err(e)?.map(at),
            max_iter: f.opt("max_iter", |n, w| n.positive_count(w)).map_err(e)?.map(at),
            period: f.opt("period", |n, w| n.positive(w)).map_err(e)?.map(atf),
            delay: f.opt("delay", |n, w| n.bool(w)).map_err(e)?.map(|a| a.value),
            time_budget: f.opt("time_budget", |n, w| n.positive(w)).map_err(e)?.map(atf),
            risk,
            pos: n.pos,
        })
    }

    /// The controller over a plan of `durations` (s per knot), or an error
    /// at the setting that does not fit it.
    pub fn controller(&self, what: &str, durations: &[f64], src: &Source) -> Result<MpcController, SpecError> {
        let t = durations.len();
        let dt = durations.first().copied().unwrap_or(0.0);
        if let Some(k) = durations
            .iter()
            .position(|d| (d - dt).abs() > 1e-12 * dt.max(1.0) || *d == 0.0)
        {
            return Err(src.error_at(
                self.pos,
                format!(
                    "{what}: a receding horizon needs knots of one duration; the plan's knot {k} lasts {} s, knot 0 {dt} s",
                    durations[k]
                ),
            ));
        }
        let horizon = match self.horizon {
            Some((n, pos)) if n > t => {
                return Err(src.error_at(pos, format!("{what}.horizon: {n} knots is longer than the plan's {t}")))
            }
            Some((n, _)) => n,
            None => t.min(100),
        };
        let every = match self.period {
            None => 1,
            Some((p, pos)) => {
                let r = p / dt;
                let n = r.round();
                if n < 1.0 || (r - n).abs() > 1e-9 * n.max(1.0) {
                    return Err(src.error_at(
                        pos,
                        format!(
                            "{what}.period: {p} s is not a whole number of the plan's {dt} s knots (a window starts at a knot)"
                        ),
                    ));
                }
                n as usize
            }
        };
        let delay = self.delay.unwrap_or(false);
        let most = if delay { horizon.saturating_sub(1) } else { horizon };
        if every > most {
            let pos = self.period.map_or(self.pos, |p| p.1);
            return Err(src.error_at(
                pos,
                format!(
                    "{what}.period: re-solving every {every} knots needs a window longer than that{} (horizon {horizon})",
                    if delay { " plus the delay" } else { "" }
                ),
            ));
        }
        Ok(MpcController {
            settings: MpcSettings {
                horizon,
                max_iter: self.max_iter.map_or(1, |m| m.0),
                time_budget: self.time_budget.map(|b| Duration::from_secs_f64(b.0)),
            },
            every,
            delay,
            risk: self.risk.map(|(r, s, _)| (r, s)),
        })
    }
}

impl MpcController {
    /// `MPC (FDDP, N = 100, 1 iteration[, every 20 ms][, delay][, budget
    /// 5 ms])`, or `MPC (Risk-Contact exact, σ = 1, N = …)`.
    pub fn label(&self, knot: f64) -> String {
        let s = &self.settings;
        let solver = match self.risk {
            None => "FDDP".to_string(),
            Some((RiskRecursion::Exact, sigma)) => format!("Risk-Contact exact, σ = {sigma}"),
            Some((_, sigma)) => format!("Risk-Contact ral2021, σ = {sigma}"),
        };
        let mut l = format!(
            "MPC ({solver}, N = {}, {} iteration{}",
            s.horizon,
            s.max_iter,
            if s.max_iter == 1 { "" } else { "s" }
        );
        if self.every > 1 {
            let _ = write!(l, ", every {} ms", ms(self.every as f64 * knot));
        }
        if self.delay {
            l.push_str(", delay");
        }
        if let Some(b) = s.time_budget {
            let _ = write!(l, ", budget {} ms", ms(b.as_secs_f64()));
        }
        l.push(')');
        l
    }

    /// Plays the receding horizon over `reference`'s plan (warm-started
    /// from its FDDP solution, the knots evaluated on the calling thread) on
    /// `sim`, calling `observer` at every knot; with `against_converged`,
    /// beside a converged receding horizon ([`CONVERGED_MAX_ITER`]
    /// iterations per tick, no time budget) solved from the same states
    /// ([`ClosedLoop::gaps`]).
    pub fn play(
        &self,
        reference: &Reference,
        sim: &mut Simulator,
        playback: &PlaybackOptions,
        observer: &mut dyn KnotObserver,
        against_converged: bool,
    ) -> Result<(Playback, ClosedLoop), ExperimentError> {
        let ddp = &reference.ddp;
        let warm = (&ddp.xs[..], &ddp.us[..]);
        let mut lp = self.closed_loop(reference.problem.clone(), warm, &reference.durations, None)?;
        if against_converged {
            let converged = MpcController {
                settings: MpcSettings {
                    max_iter: CONVERGED_MAX_ITER,
                    time_budget: None,
                    ..self.settings
                },
                ..self.clone()
            };
            let fail = |e: crate::mpc::MpcError| ExperimentError::Controller {
                controller: self.label(reference.durations[0]),
                message: format!("the converged reference: {e}"),
            };
            let mpc = converged.receding_horizon(reference.problem.clone(), warm, &reference.durations, None)?;
            lp = lp.with_converged_reference(mpc).map_err(fail)?;
        }
        let log = play_controlled(sim, &mut lp, playback, observer)?;
        Ok((log, lp))
    }

    /// The receding horizon over `plan` (its knots evaluated on the
    /// calling thread) warm-started from `warm` (the plan's solution: the
    /// start and the targets of the loop), FDDP at every tick or the
    /// risk-sensitive solver with the plan's `noise`, as a controller of
    /// the simulator.
    pub fn closed_loop(
        &self,
        plan: ShootingProblem,
        warm: (&[Vec<f64>], &[Vec<f64>]),
        durations: &[f64],
        noise: Option<&Noise>,
    ) -> Result<ClosedLoop, ExperimentError> {
        let mpc = self.receding_horizon(plan, warm, durations, noise)?;
        let settings = LoopSettings {
            every: self.every,
            delay: self.delay,
        };
        ClosedLoop::new(mpc, warm.0, durations, settings).map_err(|e| ExperimentError::Controller {
            controller: self.label(durations[0]),
            message: e.to_string(),
        })
    }

    /// The receding horizon of [`Self::closed_loop`], on its own.
    fn receding_horizon(
        &self,
        mut plan: ShootingProblem,
        warm: (&[Vec<f64>], &[Vec<f64>]),
        durations: &[f64],
        noise: Option<&Noise>,
    ) -> Result<Mpc, ExperimentError> {
        let fail = |message: String| ExperimentError::Controller {
            controller: self.label(durations[0]),
            message,
        };
        plan.set_parallel(false);
        let choice = match (self.risk, noise) {
            (None, _) => SolverChoice::Fddp,
            (Some((recursion, sigma)), Some(noise)) => SolverChoice::RiskSensitive {
                noise: noise.clone(),
                sigma,
                recursion,
                on_breakdown: OnBreakdown::Fail,
            },
            (Some(_), None) => return Err(fail("a risk-sensitive receding horizon needs the study's noise".into())),
        };
        Mpc::new(plan, warm, choice, SolverOptions::default(), &self.settings).map_err(|e| fail(e.to_string()))
    }
}

/// The iteration budget of the converged reference (`against_converged`):
/// FDDP's stopping test is met well within it on the Solo12 trots (in at
/// most 9 iterations per tick).
pub const CONVERGED_MAX_ITER: usize = 100;

/// Milliseconds, without trailing zeros.
fn ms(s: f64) -> String {
    let v = (s * 1e6).round() / 1e3;
    format!("{v}")
}

/// The solve times of a loop's ticks: median and 99th percentile (ms), and
/// the real-time factor (plan time re-solved per second of solving).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub(crate) struct Timing {
    pub median_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
    /// Simulated time over the total solve time (> 1: faster than real time).
    pub real_time_factor: f64,
}

impl Timing {
    /// Over the solve times of `lp`'s ticks (the failed ones included), for
    /// a loop that played `simulated` seconds.
    pub fn of(lp: &ClosedLoop, simulated: f64) -> Self {
        let seconds: Vec<f64> = lp.solve_times().iter().map(|t| t.1).collect();
        Self::of_seconds(&seconds, simulated)
    }

    /// Over solve times of `seconds` (s each) that covered `simulated` seconds.
    pub fn of_seconds(seconds: &[f64], simulated: f64) -> Self {
        let mut t: Vec<f64> = seconds.iter().map(|s| s * 1e3).collect();
        t.sort_by(f64::total_cmp);
        let at = |q: f64| quantile(&t, q).unwrap_or(0.0);
        let total: f64 = t.iter().sum::<f64>() * 1e-3;
        Self {
            median_ms: at(0.5),
            p99_ms: at(0.99),
            max_ms: at(1.0),
            real_time_factor: if total > 0.0 { simulated / total } else { f64::INFINITY },
        }
    }
}

/// The base tracking error of a playback against its targets: RMS and
/// largest of the position and the linear-velocity error norms over the
/// knots played.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub(crate) struct Tracking {
    pub knots: usize,
    pub position_rms: f64,
    pub position_max: f64,
    pub velocity_rms: f64,
    pub velocity_max: f64,
    pub diverged_at: Option<f64>,
}

impl Tracking {
    pub fn of(log: &Playback) -> Self {
        let nv = log.nv;
        let n3 = |e: &[f64], a: usize| (e[a] * e[a] + e[a + 1] * e[a + 1] + e[a + 2] * e[a + 2]).sqrt();
        let (mut p2, mut v2, mut pm, mut vm) = (0.0, 0.0, 0.0f64, 0.0f64);
        let k = log.knots_played();
        for i in 0..k {
            let e = log.error(i);
            let (p, v) = (n3(e, 0), n3(e, nv));
            p2 += p * p;
            v2 += v * v;
            pm = pm.max(p);
            vm = vm.max(v);
        }
        let n = k.max(1) as f64;
        Self {
            knots: k,
            position_rms: (p2 / n).sqrt(),
            position_max: pm,
            velocity_rms: (v2 / n).sqrt(),
            velocity_max: vm,
            diverged_at: log.diverged_at,
        }
    }
}

/// One tick, as `ticks.json` records it.
#[derive(Serialize)]
struct TickRecord {
    tick: usize,
    iterations: usize,
    cost: f64,
    stop: f64,
    converged: bool,
    timed_out: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    against_converged: Option<GapRecord>,
}

/// A tick's gaps to the converged reference, in `ticks.json`.
#[derive(Serialize)]
struct GapRecord {
    cost: f64,
    control: f64,
    gain: f64,
    iterations: usize,
    converged: bool,
}

/// The median and the largest of a gap over the ticks.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
struct Spread {
    median: f64,
    max: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Self {
        v.sort_by(f64::total_cmp);
        Self {
            median: quantile(&v, 0.5).unwrap_or(f64::NAN),
            max: quantile(&v, 1.0).unwrap_or(f64::NAN),
        }
    }
}

/// The `q`-quantile of `sorted` (ascending) by the nearest rank,
/// `sorted[round((n − 1) q)]`; `None` when it is empty.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    (n > 0).then(|| sorted[((n - 1) as f64 * q).round() as usize])
}

/// The gaps of a loop's ticks to the converged reference, summarised.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
struct GapSummary {
    /// Ticks compared (solved, with their reference).
    ticks: usize,
    /// Ticks whose reference met the stopping test.
    reference_converged: usize,
    reference_iterations_max: usize,
    cost: Spread,
    control: Spread,
    gain: Spread,
    /// Ticks with every gap at most 1e-3.
    within_1e3: usize,
}

impl GapSummary {
    fn of(gaps: &[TickGap]) -> Self {
        let spread = |f: fn(&TickGap) -> f64| Spread::of(gaps.iter().map(f).collect());
        Self {
            ticks: gaps.len(),
            reference_converged: gaps.iter().filter(|g| g.converged).count(),
            reference_iterations_max: gaps.iter().map(|g| g.iterations).max().unwrap_or(0),
            cost: spread(|g| g.cost),
            control: spread(|g| g.control),
            gain: spread(|g| g.gain),
            within_1e3: gaps
                .iter()
                .filter(|g| g.cost <= 1e-3 && g.control <= 1e-3 && g.gain <= 1e-3)
                .count(),
        }
    }
}

/// Settings given on the command line (`crocus mpc`), over the file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MpcOverrides {
    pub horizon: Option<usize>,
    pub max_iter: Option<usize>,
    /// The re-solve period (s).
    pub period: Option<f64>,
    pub delay: bool,
    /// The time budget per tick (s).
    pub time_budget: Option<f64>,
    /// Solve a converged receding horizon beside every tick and report the
    /// gaps (`against_converged: true`).
    pub against_converged: bool,
}

impl MpcOverrides {
    /// The section with the overrides in place (each placed nowhere: an
    /// error about one names the setting, not a line).
    fn apply(&self, mut s: MpcSection) -> Result<MpcSection, ExperimentError> {
        let none = Pos::default();
        if let Some(h) = self.horizon {
            s.horizon = Some((h, none));
        }
        if let Some(m) = self.max_iter {
            s.max_iter = Some((m, none));
        }
        for (name, v) in [("--period", self.period), ("--time-budget", self.time_budget)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ExperimentError::Usage(format!(
                        "{name} {v}: a positive number of seconds"
                    )));
                }
            }
        }
        if self.horizon == Some(0) || self.max_iter == Some(0) {
            return Err(ExperimentError::Usage(
                "--horizon and --max-iter must be at least 1".into(),
            ));
        }
        if let Some(p) = self.period {
            s.period = Some((p, none));
        }
        if self.delay {
            s.delay = Some(true);
        }
        if let Some(b) = self.time_budget {
            s.time_budget = Some((b, none));
        }
        Ok(s)
    }
}

/// `crocus mpc FILE`: the `mpc` experiment of an `experiment: mpc` file, or
/// the default one of a problem file, with the command line's overrides.
pub fn run_file(file: &Path, out: &Path, progress: bool, overrides: &MpcOverrides) -> Result<Outcome, ExperimentError> {
    let src = Source::read(file)?;
    let root = src.tree()?;
    let entries = root.entries("the file").map_err(|e| src.tree_error(e))?;
    let options = RunOptions {
        progress,
        logs: true,
        ..RunOptions::default()
    };
    if let Some((_, kind)) = entries.iter().find(|(k, _)| k.name == "experiment") {
        if kind.string("experiment").ok().map(|a| a.value).as_deref() != Some("mpc") {
            return Err(src
                .error_at(
                    kind.pos,
                    "`crocus mpc` runs an `experiment: mpc` file or a problem file; \
                     run other experiments with `crocus experiment`",
                )
                .into());
        }
        return run(&src, Some(&root), out, &options, overrides);
    }
    run(&src, None, out, &options, overrides)
}

/// Runs the `mpc` experiment of `root` (or, `root = None`, of the problem
/// file `src` with the default settings): see the module documentation.
pub fn run(
    src: &Source,
    root: Option<&Node>,
    out: &Path,
    options: &RunOptions,
    overrides: &MpcOverrides,
) -> Result<Outcome, ExperimentError> {
    let e = |e| src.tree_error(e);
    let (problem_path, section, blocks, against, (params, control_dt)) = match root {
        Some(root) => {
            let f = root.fields("the experiment", KEYS).map_err(e)?;
            let problem = src.resolve(&f.with("problem", |n, w| n.string(w)).map_err(e)?.value);
            let section = match f.get("mpc") {
                Some(n) => MpcSection::read(n, "mpc", src)?,
                None => MpcSection {
                    pos: root.pos,
                    ..MpcSection::default()
                },
            };
            let mut blocks = Vec::new();
            if let Some(n) = f.get("blocks") {
                for (i, b) in n.seq("blocks").map_err(e)?.iter().enumerate() {
                    let v = b.fixed::<5>(&format!("blocks[{i}]")).map_err(e)?;
                    if !block_is_valid(&v.value) {
                        return Err(src
                            .error_at(
                                v.pos,
                                format!("blocks[{i}]: [x, y, sx, sy, h] with positive sizes and height"),
                            )
                            .into());
                    }
                    blocks.push(v.value);
                }
            }
            let against = f
                .opt("against_converged", |n, w| n.bool(w))
                .map_err(e)?
                .is_some_and(|a| a.value);
            (problem, section, blocks, against, simulator(&f, src)?)
        }
        None => (
            src.path().to_path_buf(),
            MpcSection::default(),
            Vec::new(),
            false,
            (SimParams::default(), 1e-3),
        ),
    };
    let section = overrides.apply(section)?;
    let against = against || overrides.against_converged;
    if let Some((_, _, pos)) = section.risk {
        return Err(src
            .error_at(
                pos,
                "mpc.recursion: a risk-sensitive receding horizon needs a noise: give it in the `mpc` list of a \
                 trot_monte_carlo file",
            )
            .into());
    }
    let progress = |msg: &str| {
        if options.progress {
            eprintln!("{msg}");
        }
    };
    let started = Instant::now();
    let reference = Reference::solve(&problem_path, src, root.map_or(Pos::default(), |r| r.pos))?;
    let controller = section.controller("mpc", &reference.durations, src)?;
    let knot = reference.durations[0];
    let label = controller.label(knot);
    progress(&format!(
        "{}: FDDP over the whole plan, {} iterations, cost {:.6e} ({:.1} s)",
        reference.name,
        reference.ddp.report.iter,
        reference.ddp.report.cost,
        started.elapsed().as_secs_f64()
    ));

    // The floor under the first stance, as `crocus simulate` puts it.
    let names = reference.feet();
    let nq = reference.model.nq;
    let mut probe = Simulator::new(reference.model.clone(), &names, Terrain::flat(), params)?;
    let x0 = &reference.ddp.xs[0];
    probe.reset(&x0[..nq], &x0[nq..])?;
    let floor = reference.plan.first().map_or(0.0, |k| {
        k.stance
            .iter()
            .map(|&f| probe.frame_position(f).z)
            .fold(f64::INFINITY, f64::min)
    });
    let floor = if floor.is_finite() { floor } else { 0.0 };
    let terrain = Terrain {
        floor,
        blocks: blocks
            .iter()
            .map(|b| Block::on_floor(b[0], b[1], b[2], b[3], b[4], floor))
            .collect(),
    };
    let playback = PlaybackOptions {
        control_dt,
        ..PlaybackOptions::default()
    };
    let ddp = &reference.ddp;
    let policy = Policy {
        xs: &ddp.xs,
        us: &ddp.us,
        gains: &ddp.K,
        durations: &reference.durations,
    };
    let mut sim = Simulator::new(reference.model.clone(), &names, terrain.clone(), params)?;
    let fixed = play_observed(&mut sim, &policy, &playback, &mut ())?;
    let mut sim = Simulator::new(reference.model.clone(), &names, terrain, params)?;
    let bar = if options.progress {
        indicatif::ProgressBar::new(reference.horizon as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} knots, {elapsed} (eta {eta})")
            .expect("a valid template"),
    );
    let mut ticker = Ticker { bar: &bar };
    let wall = Instant::now();
    let (log, lp) = controller.play(&reference, &mut sim, &playback, &mut ticker, against)?;
    let wall = wall.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let simulated = reference.knot_times()[..log.knots_played()]
        .last()
        .copied()
        .unwrap_or(0.0);
    let timing = Timing::of(&lp, simulated);
    let (fixed_err, mpc_err) = (Tracking::of(&fixed), Tracking::of(&log));
    let ticks = lp.ticks();
    let converged = ticks.iter().filter(|t| t.converged).count();
    let timed_out = ticks.iter().filter(|t| t.timed_out).count();
    progress(&format!(
        "{label}: {} ticks, {converged} converged within their budget, {} failed; {:.2} ms per tick (median), \
         {:.2} ms (p99), real-time factor {:.2} ({wall:.1} s in all)",
        ticks.len() + lp.failures().len(),
        lp.failures().len(),
        timing.median_ms,
        timing.p99_ms,
        timing.real_time_factor
    ));

    create(out)?;
    let mut files = Vec::new();
    let row = |name: &str, t: &Tracking| {
        format!(
            "| {name} | {}/{} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n",
            t.knots, reference.horizon, t.position_rms, t.position_max, t.velocity_rms, t.velocity_max
        )
    };
    let mut table = format!(
        "{} ({} knots of {} ms), in the penalty-contact simulator{}: the base error against FDDP's plan\n\n\
         | controller | knots played | position RMS (m) | position max (m) | velocity RMS (m/s) | velocity max (m/s) |\n\
         |---|---|---|---|---|---|\n",
        reference.name,
        reference.horizon,
        ms(knot),
        if blocks.is_empty() {
            String::new()
        } else {
            format!(" with {} block(s)", blocks.len())
        }
    );
    table.push_str(&row("DDP (fixed policy)", &fixed_err));
    table.push_str(&row(&label, &mpc_err));
    let _ = writeln!(
        table,
        "\n{label}: {} ticks; {converged} ({:.1} %) met the stopping test within their budget, {timed_out} ended at \
         the time budget, {} failed (the previous policy played on).",
        ticks.len() + lp.failures().len(),
        100.0 * converged as f64 / (ticks.len() + lp.failures().len()).max(1) as f64,
        lp.failures().len()
    );
    let gaps = against.then(|| GapSummary::of(lp.gaps()));
    if let Some(g) = &gaps {
        let _ = writeln!(
            table,
            "\nAgainst a converged receding horizon solved from the same states (up to {CONVERGED_MAX_ITER} iterations \
             per tick; {} of {} ticks met the stopping test, in {} iterations at most): the coming knot's control \
             within {:.2e} of the converged one's (median; largest {:.2e}), its gain within {:.2e} (largest {:.2e}), \
             the window's cost within {:.2e} (largest {:.2e}); {} ticks ({:.1} %) with every gap below 1e-3.",
            g.reference_converged,
            g.ticks,
            g.reference_iterations_max,
            g.control.median,
            g.control.max,
            g.gain.median,
            g.gain.max,
            g.cost.median,
            g.cost.max,
            g.within_1e3,
            100.0 * g.within_1e3 as f64 / g.ticks.max(1) as f64
        );
    }
    let mut summary = serde_json::json!({
        "experiment": "mpc",
        "problem": reference.name,
        "controller": label,
        "horizon": controller.settings.horizon,
        "max_iter": controller.settings.max_iter,
        "every": controller.every,
        "delay": controller.delay,
        "ticks": ticks.len() + lp.failures().len(),
        "converged": converged,
        "timed_out": timed_out,
        "failures": lp.failures().iter().map(|f| serde_json::json!({"tick": f.tick, "error": f.error})).collect::<Vec<_>>(),
        "fixed": fixed_err,
        "mpc": mpc_err,
    });
    if let Some(g) = &gaps {
        summary["against_converged"] = serde_json::json!(g);
    }
    let timing_json = serde_json::json!({
        "controller": label,
        "timing": timing,
        "wall_seconds": wall,
        "ms_per_tick": lp.solve_times().iter().map(|t| t.1 * 1e3).collect::<Vec<_>>(),
    });
    write(out, "table.md", &table, &mut files)?;
    write(out, "summary.json", &pretty(&summary), &mut files)?;
    let timing_md = format!(
        "{label} on this machine: {:.2} ms per tick (median), {:.2} ms (p99), {:.2} ms (max); the real-time budget \
         is {} ms per re-solve; real-time factor {:.2}.\n",
        timing.median_ms,
        timing.p99_ms,
        timing.max_ms,
        ms(controller.every as f64 * knot),
        timing.real_time_factor
    );
    write(out, "timing.md", &timing_md, &mut files)?;
    write(out, "timing.json", &pretty(&timing_json), &mut files)?;
    let records: Vec<TickRecord> = ticks
        .iter()
        .map(|t| TickRecord {
            tick: t.tick,
            iterations: t.iterations,
            cost: t.cost,
            stop: t.stop,
            converged: t.converged,
            timed_out: t.timed_out,
            against_converged: lp.gaps().iter().find(|g| g.tick == t.tick).map(|g| GapRecord {
                cost: g.cost,
                control: g.control,
                gain: g.gain,
                iterations: g.iterations,
                converged: g.converged,
            }),
        })
        .collect();
    write(out, "ticks.json", &pretty(&records), &mut files)?;
    figures(
        out,
        &reference,
        (&fixed, &log),
        &lp.solve_times(),
        controller.every as f64 * knot,
        &label,
        &mut files,
    )?;
    let fixed_gains: Vec<(f64, f64)> = ddp
        .K
        .iter()
        .map(|k| crate::report::impedance(k, reference.model.nv))
        .collect();
    let sampling = (control_dt, params.dt);
    if options.logs {
        super::write_log(out, &reference, "DDP", &fixed_gains, &fixed, sampling, &mut files)?;
        super::write_log(
            out,
            &reference,
            &label,
            lp.applied_impedance(),
            &log,
            sampling,
            &mut files,
        )?;
    }
    Ok(Outcome { summary, table, files })
}

fn pretty(v: &impl Serialize) -> String {
    serde_json::to_string_pretty(v).expect("serialises") + "\n"
}

/// Moves the progress bar at every knot.
struct Ticker<'a> {
    bar: &'a indicatif::ProgressBar,
}

impl KnotObserver for Ticker<'_> {
    fn after_knot(&mut self, k: usize, _error: &[f64]) -> bool {
        self.bar.set_position(k as u64 + 1);
        true
    }
}

/// `timing.svg` (ms per tick, the period dashed) and `tracking.svg`
/// (the base position and velocity error of both playbacks).
fn figures(
    out: &Path,
    reference: &Reference,
    (fixed, mpc): (&Playback, &Playback),
    solve_times: &[(usize, f64)],
    period: f64,
    label: &str,
    files: &mut Vec<PathBuf>,
) -> Result<(), ExperimentError> {
    let times = reference.knot_times();
    let start = |k: usize| if k == 0 { 0.0 } else { times[k - 1] };
    let points: Vec<(f64, f64)> = solve_times.iter().map(|&(k, s)| (start(k), s * 1e3)).collect();
    let end = times.last().copied().unwrap_or(1.0);
    let top = points.iter().map(|p| p.1).fold(period * 1e3, f64::max) * 1.1;
    figure!(out, "timing", (720, 320), files, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{label}: solve time per tick"), ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("ms")
            .light_line_style(WHITE)
            .draw()?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 2, BLUE.filled())))?
            .label("solve time")
            .legend(key(BLUE));
        let c = RGBColor(200, 120, 0);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, period * 1e3), (end, period * 1e3)],
                6,
                4,
                c.stroke_width(1),
            ))?
            .label(format!("real-time budget ({} ms)", ms(period)))
            .legend(key(c));
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    });
    let nv = reference.model.nv;
    let series = |part: std::ops::Range<usize>| -> Vec<(String, Vec<(f64, f64)>)> {
        [("DDP (fixed policy)", fixed), (label, mpc)]
            .iter()
            .map(|(n, log)| (n.to_string(), super::plot::error_norms(log, &times, part.clone())))
            .collect()
    };
    let (position, velocity) = (series(0..3), series(nv..nv + 3));
    figure!(out, "tracking", (720, 520), files, |root| {
        root.fill(&WHITE)?;
        let panels = root.split_evenly((2, 1));
        let mut p = Lines::new("base position error ‖δp‖ against FDDP's plan", (0.0, end), &position);
        p.y_desc = "m";
        p.legend = Some(SeriesLabelPosition::UpperRight);
        p.draw(&panels[0])?;
        let mut v = Lines::new("base linear-velocity error ‖δv‖", (0.0, end), &velocity);
        v.y_desc = "m/s";
        v.draw(&panels[1])
    });
    Ok(())
}
