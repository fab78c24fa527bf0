//! Experiment 3 of the paper (§IV-C, Table I): a trot planned on flat
//! ground, played back by DDP's policy and by a risk-sensitive one over
//! terrains with unexpected blocks at some of the planned footholds.
//!
//! Each sample of a batch draws a number of blocks uniform in
//! `blocks.count`, as many planned footholds (the touchdowns of the
//! reference, or the `[x, y]` points of `blocks.at`; distinct ones, or with
//! `blocks.draw: original` the original code's draw: with repetition, never
//! the first foothold), and for each a height uniform in
//! `[blocks.min_height, h_max]`; every controller meets the same blocks. A run succeeds if the simulation stays finite and the base
//! linear-velocity error `‖(x ⊖ x̄)_{v, base}‖` stays below
//! `success.base_velocity_error` after every knot (the original code's
//! criterion, research note §3.4); a run is stopped at the first knot that
//! breaks it. The controllers share DDP's nominal trajectory and
//! feed-forward, so that only the gains differ, as in the paper (or, with
//! `nominal: own`, for the file or one controller, each plays around its
//! own, as the original code did). The noise's contact term starts at each
//! swing's apex (`noise.from: apex`, the paper's "landing") or at lift-off
//! (`from: lift_off`, the original trot script's whole swing).
//!
//! Receding horizons (`mpc:`, a list of `{horizon, max_iter, period,
//! delay, time_budget}` as in `experiment: mpc`, [`super::mpc`]) run
//! beside the fixed policies on the same blocks: FDDP re-solved in the loop
//! from the simulator's state ([`crate::mpc::ClosedLoop`]), warm-started
//! from DDP's solution. Their impedance schedule in `gains.svg` is the one
//! they applied on flat ground, and their solve times go to `timing.md` and
//! `timing.json` (median, p99 and largest ms per tick, real-time factor:
//! they depend on the machine, the samples running one per core).
//!
//! Samples run in parallel; sample `i` of batch `b` draws from its own
//! stream ([`sample_rng`]`(seed, b·2³² + i)`), so results do not depend on
//! the thread count, and `--shard I/N` runs a contiguous share of the
//! samples of every batch, written to `shard-I-of-N.json`, which
//! `crocus experiment merge` combines. The statistics of Fig. 11 (mean and
//! standard deviation over the successful runs of four base error norms at
//! every knot) are kept as sums in fixed point, so that they add exactly
//! whatever the split.
//!
//! Outputs: `table.md` (Table I), `summary.json`, `samples.json` (per sample:
//! its blocks and, per controller, success, the knot where it failed and the
//! worst velocity error), `tracking_<h_max>.svg` and `.png` per batch (Fig. 11),
//! and `gains.svg` and `.png` (per knot `|Kp|`, `|Kd|` of every controller and
//! their ratios to DDP's). A `ral2021` controller with `on_breakdown:
//! keep_last_gains` that reached its regularisation cap is named with the
//! knots whose gains come from a failed pass, below the table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::mpc::{MpcController, MpcSection, Timing};
use super::plot::{colour, figure, key, legend, Drawn};
use super::{
    breakdown_sigma, contact_noise, controllers, create, evaluate_solution, noise_section, simulator, solve_risk,
    window_start, write, ExperimentError, Outcome, Reference, Risk, RunOptions,
};
use crate::dsl::tree::Node;
use crate::dsl::Source;
use crate::noise::contact::{swing_window, ContactModel, FootVariances, WindowStart};
use crate::report::impedance;
use crate::sim::monte_carlo::{blocks_at_footholds, sample_rng, uniform_index, BlockDraw, Shard};
use crate::sim::{
    play_controlled, play_observed, Block, KnotObserver, PlaybackOptions, Policy, SimParams, Simulator, Terrain,
};

const KEYS: &[&str] = &[
    "experiment",
    "description",
    "problem",
    "seed",
    "samples",
    "batches",
    "blocks",
    "noise",
    "controllers",
    "success",
    "nominal",
    "simulator",
    "evaluate",
    "mpc",
];

/// The four base error norms of Fig. 11: position, orientation, linear and
/// angular velocity (of `x ⊖ x̄`, tangent blocks 0:3, 3:6, nv:nv+3,
/// nv+3:nv+6).
const NORMS: [&str; 4] = [
    "position (m)",
    "orientation (rad)",
    "linear velocity (m/s)",
    "angular velocity (rad/s)",
];

/// The fixed-point scale of the statistics' sums (2⁻³² ≈ 2e-10 resolution).
const SCALE: f64 = 4_294_967_296.0;

/// What a study is: everything that determines its results, recorded in
/// every shard so that a merge can check that the shards belong together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The experiment file.
    pub file: String,
    pub seed: u64,
    /// Samples per batch.
    pub samples: usize,
    /// The largest block height of each batch (m).
    pub h_max: Vec<f64>,
    /// The smallest block height (m).
    pub min_height: f64,
    /// The number of blocks per sample, `[min, max]`.
    pub count: [usize; 2],
    /// The blocks' side (m).
    pub size: f64,
    /// How the disturbed footholds are drawn (omitted in the records when distinct).
    #[serde(default, skip_serializing_if = "BlockDraw::is_distinct")]
    pub draw: BlockDraw,
    /// The success threshold on the base linear-velocity error (m/s).
    pub threshold: f64,
    /// The controllers, DDP first, the receding horizons (`mpc`) last.
    pub controllers: Vec<String>,
    /// How many of the controllers, at the end, are receding horizons
    /// (their gains are those applied on flat ground).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub mpc: usize,
    /// Per controller, the mean over the knots of `(|Kp|, |Kd|)` (Frobenius
    /// norms of the position and velocity columns of `K`).
    pub mean_gains: Vec<[f64; 2]>,
    /// Per controller and knot, `(|Kp|, |Kd|)`: the impedance schedule.
    #[serde(default)]
    pub knot_gains: Vec<Vec<[f64; 2]>>,
    /// Per controller, how its solve ended when it kept its last gains
    /// (`on_breakdown: keep_last_gains`; [`crate::solver::KeptGains::summary`]).
    #[serde(default)]
    pub kept_gains: Vec<Option<String>>,
    /// The end time of every knot (s).
    pub knot_times: Vec<f64>,
    /// The planned footholds `[x, y, z]`, in touchdown order.
    pub footholds: Vec<[f64; 3]>,
    /// The floor height (m).
    pub floor: f64,
    /// Per controller, its run on flat ground (no blocks).
    pub flat: Vec<RunRecord>,
    /// The σ of the policy evaluation (`evaluate: {of_breakdown: F}`: F times
    /// the exact recursion's breakdown σ*), if asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluation_sigma: Option<f64>,
    /// Per controller, the exact `[J(σ), E[L]]` of its policy on the local
    /// linear-Gaussian model of the study's noise (`None`: `E exp(σL)` is
    /// infinite for it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub evaluation: Vec<Option<[f64; 2]>>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// One controller's run on one sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub success: bool,
    /// The knot after which the run failed (the criterion broken, or the
    /// simulation no longer finite).
    pub failed_at: Option<usize>,
    /// The largest base linear-velocity error over the knots played (m/s;
    /// none if the simulation stopped being finite).
    pub worst_velocity_error: Option<f64>,
    /// The largest and the smallest normal contact force `f·n` (on the
    /// surface touched: a block's side, top, or the floor) over the contact
    /// points at the start of every knot played (N; the original code's
    /// 100 Hz log).
    pub normal_force: [f64; 2],
}

/// One sample: its blocks (`[x, y, height]`) and a run per controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleRecord {
    pub batch: usize,
    pub sample: usize,
    pub blocks: Vec<[f64; 3]>,
    pub runs: Vec<RunRecord>,
}

/// Sums over the successful runs of one controller in one batch, per knot
/// and norm, in fixed point (exact, so order-independent).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    pub count: u64,
    /// `Σ round(e·2³²)` per knot and norm (decimal strings: they exceed
    /// JSON's exact integers).
    pub sum: Vec<[String; 4]>,
    /// `Σ round(e²·2³²)`.
    pub sum_sq: Vec<[String; 4]>,
}

#[derive(Clone, Debug, Default)]
struct Acc {
    count: u64,
    sum: Vec<[i128; 4]>,
    sum_sq: Vec<[i128; 4]>,
}

impl Acc {
    fn new(knots: usize) -> Self {
        Self {
            count: 0,
            sum: vec![[0; 4]; knots],
            sum_sq: vec![[0; 4]; knots],
        }
    }

    fn add(&mut self, norms: &[[f64; 4]]) {
        self.count += 1;
        for (k, n) in norms.iter().enumerate() {
            for j in 0..4 {
                self.sum[k][j] += (n[j] * SCALE).round() as i128;
                self.sum_sq[k][j] += (n[j] * n[j] * SCALE).round() as i128;
            }
        }
    }

    fn merge(&mut self, other: &Acc) {
        self.count += other.count;
        for k in 0..self.sum.len() {
            for j in 0..4 {
                self.sum[k][j] += other.sum[k][j];
                self.sum_sq[k][j] += other.sum_sq[k][j];
            }
        }
    }

    fn to_moments(&self) -> Moments {
        let s = |v: &[[i128; 4]]| v.iter().map(|a| a.map(|x| x.to_string())).collect();
        Moments {
            count: self.count,
            sum: s(&self.sum),
            sum_sq: s(&self.sum_sq),
        }
    }

    fn from_moments(m: &Moments, knots: usize) -> Result<Self, String> {
        let p = |v: &[[String; 4]]| -> Result<Vec<[i128; 4]>, String> {
            v.iter()
                .map(|a| {
                    let mut out = [0i128; 4];
                    for (o, s) in out.iter_mut().zip(a) {
                        *o = s
                            .parse()
                            .map_err(|_| format!("a moment that is not an integer: `{s}`"))?;
                    }
                    Ok(out)
                })
                .collect()
        };
        let (sum, sum_sq) = (p(&m.sum)?, p(&m.sum_sq)?);
        if sum.len() != knots || sum_sq.len() != knots {
            return Err(format!("moments over {} knots, expected {knots}", sum.len()));
        }
        Ok(Self {
            count: m.count,
            sum,
            sum_sq,
        })
    }

    /// Mean and standard deviation per knot and norm.
    fn stats(&self) -> Vec<[(f64, f64); 4]> {
        let n = self.count.max(1) as f64;
        self.sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, q)| {
                let mut out = [(0.0, 0.0); 4];
                for j in 0..4 {
                    let mean = s[j] as f64 / SCALE / n;
                    let var = (q[j] as f64 / SCALE / n - mean * mean).max(0.0);
                    out[j] = (mean, var.sqrt());
                }
                out
            })
            .collect()
    }
}

/// A shard's results: the study, which share it ran, its samples and, per
/// batch and controller, the statistics' sums.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShardFile {
    pub experiment: String,
    pub study: Study,
    pub shard: String,
    pub records: Vec<SampleRecord>,
    /// `[batch][controller]`.
    pub moments: Vec<Vec<Moments>>,
}

/// Stops a run at the first knot whose base linear-velocity error reaches
/// the threshold, and keeps the base error norms of every knot.
struct Judge {
    nv: usize,
    threshold: f64,
    norms: Vec<[f64; 4]>,
    worst: f64,
    failed_at: Option<usize>,
    force: [f64; 2],
}

impl KnotObserver for Judge {
    fn before_knot(&mut self, _k: usize, sim: &mut Simulator) -> Result<(), crate::sim::SimError> {
        for c in sim.contacts() {
            self.force[0] = self.force[0].max(c.normal_force());
            self.force[1] = self.force[1].min(c.normal_force());
        }
        Ok(())
    }

    fn after_knot(&mut self, k: usize, e: &[f64]) -> bool {
        let nv = self.nv;
        let n = |a: usize| (e[a] * e[a] + e[a + 1] * e[a + 1] + e[a + 2] * e[a + 2]).sqrt();
        let norms = [n(0), n(3), n(nv), n(nv + 3)];
        // A NaN fails too.
        if norms[2] >= self.threshold || norms.iter().any(|x| !x.is_finite()) {
            self.failed_at = Some(k);
            self.worst = if norms[2].is_finite() {
                self.worst.max(norms[2])
            } else {
                f64::INFINITY
            };
            return false;
        }
        self.worst = self.worst.max(norms[2]);
        self.norms.push(norms);
        true
    }
}

pub(super) fn run(src: &Source, root: &Node, out: &Path, options: &RunOptions) -> Result<Outcome, ExperimentError> {
    let e = |e| src.tree_error(e);
    let f = root.fields("the experiment", KEYS).map_err(e)?;
    let problem_path = src.resolve(&f.with("problem", |n, w| n.string(w)).map_err(e)?.value);
    let (params, control_dt) = simulator(&f, src)?;
    let seed = match options.seed {
        Some(s) => s,
        None => f.opt("seed", |n, w| n.count(w)).map_err(e)?.map_or(0, |a| a.value) as u64,
    };
    let samples = match options.samples {
        Some(s) => s,
        None => f.with("samples", |n, w| n.positive_count(w)).map_err(e)?.value,
    };
    let batches = f.with("batches", |n, w| n.seq(w)).map_err(e)?;
    let mut h_max = Vec::new();
    for (i, b) in batches.iter().enumerate() {
        let what = format!("batches[{i}]");
        let bf = b.fields(&what, &["max_height"]).map_err(e)?;
        h_max.push(bf.with("max_height", |n, w| n.positive(w)).map_err(e)?.value);
    }
    if h_max.is_empty() {
        return Err(src.error_at(f.pos(), "batches: at least one batch").into());
    }
    let bn = f.req("blocks").map_err(e)?;
    let bf = bn
        .fields("blocks", &["count", "size", "min_height", "draw", "at"])
        .map_err(e)?;
    // Where the blocks may go instead of the planned touchdowns: `[x, y]`
    // per foothold, in touchdown order (e.g. the original code's 14).
    let at: Option<Vec<[f64; 2]>> = match bf.get("at") {
        None => None,
        Some(n) => {
            let items = n.seq("blocks.at").map_err(e)?;
            if items.is_empty() {
                return Err(src.error_at(n.pos, "blocks.at: at least one foothold").into());
            }
            let mut v = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                v.push(item.fixed::<2>(&format!("blocks.at[{i}]")).map_err(e)?.value);
            }
            Some(v)
        }
    };
    let draw = match bf.opt("draw", |n, w| n.word(w, &["distinct", "original"])).map_err(e)? {
        Some(w) if w.value == "original" => BlockDraw::Original,
        _ => BlockDraw::Distinct,
    };
    let count = bf.with("count", |n, w| n.fixed::<2>(w)).map_err(e)?;
    let size = bf.with("size", |n, w| n.positive(w)).map_err(e)?.value;
    let min_height = bf.with("min_height", |n, w| n.non_negative(w)).map_err(e)?;
    let [c0, c1] = count.value;
    if !(c0.fract() == 0.0 && c1.fract() == 0.0 && c0 >= 1.0 && c1 >= c0) {
        return Err(src
            .error_at(count.pos, "blocks.count: [min, max], whole numbers with 1 ≤ min ≤ max")
            .into());
    }
    if let Some((i, h)) = h_max.iter().enumerate().find(|(_, h)| **h <= min_height.value) {
        return Err(src
            .error_at(
                batches[i].pos,
                format!(
                    "batches[{i}].max_height ({h}) must exceed blocks.min_height ({})",
                    min_height.value
                ),
            )
            .into());
    }
    let noise = noise_section(&f, src, &["from"], 0)?;
    let start = window_start(&noise, src, WindowStart::Apex)?;
    let (process, full_state, after, foot) = (noise.process, noise.full_state, noise.after_touchdown, noise.foot);
    let risks = controllers(&f, src)?;
    let mpc_sections = match f.get("mpc") {
        None => Vec::new(),
        Some(n) => {
            let items = n.seq("mpc").map_err(e)?;
            if items.is_empty() {
                return Err(src
                    .error_at(n.pos, "mpc: a list of receding horizons (or no `mpc` key)")
                    .into());
            }
            items
                .iter()
                .enumerate()
                .map(|(i, m)| MpcSection::read(m, &format!("mpc[{i}]"), src))
                .collect::<Result<Vec<_>, _>>()?
        }
    };
    // `evaluate: {of_breakdown: F}`: every policy's exact J(σ) and E[L] at
    // σ = F·σ*, σ* the exact recursion's breakdown.
    let evaluate = match f.get("evaluate") {
        Some(n) => {
            let ef = n.fields("evaluate", &["of_breakdown"]).map_err(e)?;
            Some(ef.with("of_breakdown", |n, w| n.positive(w)).map_err(e)?.value)
        }
        None => None,
    };
    let threshold = match f.get("success") {
        Some(n) => {
            let sf = n.fields("success", &["base_velocity_error"]).map_err(e)?;
            sf.with("base_velocity_error", |n, w| n.positive(w)).map_err(e)?.value
        }
        None => 0.3,
    };

    // The reference: FDDP on flat ground.
    let progress = |msg: &str| {
        if options.progress {
            eprintln!("{msg}");
        }
    };
    let reference = Reference::solve(&problem_path, src, root.pos)?;
    let knot_times = reference.knot_times();
    let Reference {
        model,
        durations,
        plan,
        feet,
        horizon,
        ddp,
        seconds,
        problem: plan_problem,
        ..
    } = reference;
    let mpcs = mpc_sections
        .iter()
        .enumerate()
        .map(|(i, m)| m.controller(&format!("mpc[{i}]"), &durations, src))
        .collect::<Result<Vec<_>, _>>()?;
    let window = swing_window(&plan, start, after);
    progress(&format!(
        "DDP: {} iterations, cost {:.6e} ({seconds:.1} s)",
        ddp.report.iter, ddp.report.cost
    ));
    // The study's noise, along DDP's states: what every controller plans
    // against and every policy is evaluated under.
    let noise = contact_noise(
        "the study's noise",
        &model,
        &ddp.xs[..horizon],
        &window,
        (process, full_state),
        ContactModel::Contact(FootVariances::isotropic(foot.0, foot.1)),
    )?;
    let mut solutions = vec![ddp];
    for risk in &risks {
        let label = risk.label("Risk-Contact");
        let started = Instant::now();
        let risky = solve_risk(&label, &problem_path, noise.clone(), *risk, &solutions[0])?;
        if risk.scaled_ddp.is_some() {
            progress(&format!("{label}: DDP's gains scaled"));
        } else {
            progress(&format!(
                "{}: {} iterations, final regularisation {:e} ({:.1} s)",
                risky.problem,
                risky.report.iter,
                risky.report.preg,
                started.elapsed().as_secs_f64()
            ));
        }
        if let Some(k) = risky.risk.as_ref().and_then(|r| r.kept_gains.as_ref()) {
            progress(&format!("{label}: {}", k.summary()));
        }
        solutions.push(risky);
    }
    let ddp = &solutions[0];
    let (evaluation_sigma, evaluation) = match evaluate {
        None => (None, Vec::new()),
        Some(fraction) => {
            let started = Instant::now();
            let exact = Risk {
                recursion: crate::solver::RiskRecursion::Exact,
                sigma: 1.0,
                of_breakdown: true,
                process_only: false,
                scaled_ddp: None,
                keep_last_gains: false,
                own: false,
                form: crate::noise::MeasurementForm::Predictor,
            };
            let star = breakdown_sigma("the evaluation", &problem_path, &noise, &exact, ddp)?;
            let sigma = fraction * star;
            let mut values = Vec::new();
            for (i, s) in solutions.iter().enumerate() {
                let nominal = if i > 0 && risks[i - 1].own { s } else { ddp };
                values.push(evaluate_solution(&problem_path, &noise, sigma, nominal, s)?);
            }
            progress(&format!(
                "policy evaluation at σ = {sigma:.3e} ({fraction} σ*, σ* = {star:.3e} of the exact recursion; {:.1} s)",
                started.elapsed().as_secs_f64()
            ));
            (Some(sigma), values)
        }
    };

    // The planned footholds and the floor.
    let names: Vec<&str> = feet.iter().map(String::as_str).collect();
    let mut sim = Simulator::new(model.clone(), &names, Terrain::flat(), params)?;
    let nq = model.nq;
    let ids: Vec<usize> = sim.contacts().iter().map(|c| c.frame).collect();
    sim.reset(&ddp.xs[0][..nq], &ddp.xs[0][nq..])?;
    let floor = sim.frame_position(ids[0]).z;
    let mut footholds = Vec::new();
    for t in 1..plan.len() {
        for &id in &ids {
            if plan[t].stance.contains(&id) && plan[t - 1].swing.contains(&id) {
                sim.reset(&ddp.xs[t][..nq], &ddp.xs[t][nq..])?;
                let p = sim.frame_position(id);
                footholds.push([p.x, p.y, p.z]);
            }
        }
    }
    if footholds.is_empty() {
        return Err(src
            .error_at(root.pos, "the problem's feet never touch down after a swing")
            .into());
    }
    if let Some(at) = &at {
        footholds = at.iter().map(|&[x, y]| [x, y, floor]).collect();
    }
    let study = Study {
        file: src.path().display().to_string(),
        seed,
        samples,
        h_max,
        min_height: min_height.value,
        count: [c0 as usize, c1 as usize],
        size,
        draw,
        threshold,
        controllers: solutions
            .iter()
            .map(|s| s.problem.clone())
            .chain(mpcs.iter().map(|m| m.label(durations[0])))
            .collect(),
        mpc: mpcs.len(),
        mean_gains: solutions
            .iter()
            .map(|s| {
                let n = s.K.len().max(1) as f64;
                let (kp, kd) =
                    s.K.iter()
                        .map(|k| impedance(k, model.nv))
                        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
                [kp / n, kd / n]
            })
            .collect(),
        knot_gains: solutions
            .iter()
            .map(|s| {
                s.K.iter()
                    .map(|k| {
                        let (kp, kd) = impedance(k, model.nv);
                        [kp, kd]
                    })
                    .collect()
            })
            .collect(),
        kept_gains: solutions
            .iter()
            .map(|s| s.risk.as_ref().and_then(|r| r.kept_gains.as_ref()).map(|k| k.summary()))
            .collect(),
        knot_times,
        footholds,
        floor,
        flat: Vec::new(),
        evaluation_sigma,
        evaluation,
    };
    // Both policies around DDP's nominal trajectory and feed-forward (or,
    // with `nominal: own`, each around its own).
    let policies: Vec<Played<'_>> = solutions
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let nominal = if i > 0 && risks[i - 1].own { s } else { ddp };
            Played::Fixed(Policy {
                xs: &nominal.xs,
                us: &nominal.us,
                gains: &s.K,
                durations: &durations,
            })
        })
        .chain(mpcs.iter().map(Played::Mpc))
        .collect();
    let playback = PlaybackOptions {
        control_dt,
        log_every: 0,
        ..PlaybackOptions::default()
    };
    let runner = Runner {
        study: &study,
        model: &model,
        names: &names,
        params,
        policies: &policies,
        playback: &playback,
        plan: &std::sync::Mutex::new(plan_problem),
        warm: (&ddp.xs, &ddp.us),
        durations: &durations,
        noise: &noise,
    };
    let flat = Terrain {
        floor,
        blocks: Vec::new(),
    };
    let mut flat_runs = Vec::new();
    let mut study = study.clone();
    for (c, p) in policies.iter().enumerate() {
        let run = runner.play(p, &flat)?;
        if let Some(applied) = run.2.applied {
            // A receding horizon's impedance schedule: the gains it applied on flat ground.
            let n = applied.len().max(1) as f64;
            let (kp, kd) = applied.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
            study.mean_gains.push([kp / n, kd / n]);
            study.knot_gains.push(applied.iter().map(|&(p, d)| [p, d]).collect());
            study.kept_gains.push(None);
            debug_assert_eq!(study.mean_gains.len(), c + 1);
        }
        flat_runs.push(run.0);
    }
    for (name, r) in study.controllers.iter().zip(&flat_runs) {
        progress(&format!(
            "{name} on flat ground: {} (worst base velocity error {} m/s)",
            if r.success { "success" } else { "failure" },
            velocity(r)
        ));
    }
    study.flat = flat_runs;
    let runner = Runner {
        study: &study,
        ..runner
    };
    let started = Instant::now();
    let (shard_file, times) = runner.run(options.shard, options.progress)?;
    let elapsed = started.elapsed().as_secs_f64();
    let runs = shard_file.records.len() * policies.len();
    progress(&format!(
        "{runs} runs in {elapsed:.1} s ({:.1} ms per run)",
        1e3 * elapsed / runs.max(1) as f64
    ));
    create(out)?;
    let mut files = Vec::new();
    if !times.is_empty() {
        let stem = if options.shard.count > 1 {
            format!("timing-shard-{}-of-{}", options.shard.index, options.shard.count)
        } else {
            "timing".to_string()
        };
        let mpc_names = &shard_file.study.controllers[policies.len() - times.len()..];
        write_timing(out, &stem, mpc_names, &times, durations[0], &mut files)?;
    }
    if options.shard.count > 1 {
        let name = format!("shard-{}-of-{}.json", options.shard.index, options.shard.count);
        let json = serde_json::to_string(&shard_file).expect("a shard serialises");
        write(out, &name, &json, &mut files)?;
        let summary = serde_json::json!({"experiment": "trot_monte_carlo", "shard": shard_file.shard, "samples": shard_file.records.len()});
        return Ok(Outcome {
            summary,
            table: String::new(),
            files,
        });
    }
    let mut outcome = finish(&shard_file.study, &shard_file.records, &accumulators(&shard_file)?, out)?;
    files.append(&mut outcome.files);
    outcome.files = files;
    Ok(outcome)
}

/// A controller of the study: a fixed policy, or a receding horizon
/// re-solved in the loop.
enum Played<'a> {
    Fixed(Policy<'a>),
    Mpc(&'a MpcController),
}

/// The solve times of one receding horizon's ticks over the runs (s), and
/// the simulated time they covered.
#[derive(Clone, Debug, Default)]
struct TickTimes {
    seconds: Vec<f64>,
    simulated: f64,
}

/// What a run gives besides its record and norms: a receding horizon's
/// tick times and the impedance it applied.
#[derive(Default)]
struct RunExtras {
    ticks: Option<TickTimes>,
    applied: Option<Vec<(f64, f64)>>,
}

/// `<stem>.md` and `<stem>.json`: per receding horizon, the median, p99 and
/// largest ms per tick over every tick of every run, and the real-time
/// factor (simulated time over solve time). They depend on the machine and
/// on its load (the samples run in parallel, one per core).
fn write_timing(
    out: &Path,
    stem: &str,
    names: &[String],
    times: &[TickTimes],
    knot: f64,
    files: &mut Vec<PathBuf>,
) -> Result<(), ExperimentError> {
    let mut md = String::from(
        "| controller | ticks | ms per tick (median) | p99 | max | real-time factor |\n|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    for (name, t) in names.iter().zip(times) {
        let timing = Timing::of_seconds(&t.seconds, t.simulated);
        let ticks = t.seconds.len();
        let _ = writeln!(
            md,
            "| {name} | {ticks} | {:.2} | {:.2} | {:.2} | {:.2} |",
            timing.median_ms, timing.p99_ms, timing.max_ms, timing.real_time_factor
        );
        json.push(serde_json::json!({"controller": name, "ticks": ticks, "timing": timing}));
    }
    let _ = writeln!(
        md,
        "\nOn this machine, the samples running in parallel (one per core); the real-time budget is {} ms per tick.",
        (knot * 1e6).round() / 1e3
    );
    write(out, &format!("{stem}.md"), &md, files)?;
    let json = serde_json::json!({"knot_seconds": knot, "controllers": json});
    write(
        out,
        &format!("{stem}.json"),
        &(serde_json::to_string_pretty(&json).expect("JSON") + "\n"),
        files,
    )
}

/// A sample's record and, per controller, the base error norms of every
/// knot played.
type SampleRun = (SampleRecord, Vec<Vec<[f64; 4]>>, Vec<TickTimes>);

/// What runs the samples.
struct Runner<'a> {
    study: &'a Study,
    model: &'a std::sync::Arc<crate::multibody::Model>,
    names: &'a [&'a str],
    params: SimParams,
    policies: &'a [Played<'a>],
    playback: &'a PlaybackOptions,
    /// The plan, its solution and knot durations (the receding horizons' set-up).
    /// (Behind a lock: its knots' data are not shared between threads; each
    /// run clones it.)
    plan: &'a std::sync::Mutex<crate::problem::ShootingProblem>,
    warm: (&'a [Vec<f64>], &'a [Vec<f64>]),
    durations: &'a [f64],
    /// The study's noise (a risk-sensitive receding horizon's).
    noise: &'a crate::noise::Noise,
}

impl Runner<'_> {
    fn run(&self, shard: Shard, show: bool) -> Result<(ShardFile, Vec<TickTimes>), ExperimentError> {
        let s = self.study;
        let range = shard.range(s.samples);
        let jobs: Vec<(usize, usize)> = (0..s.h_max.len())
            .flat_map(|b| range.clone().map(move |i| (b, i)))
            .collect();
        let bar = if show {
            indicatif::ProgressBar::new(jobs.len() as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} samples, {elapsed} (eta {eta})")
                .expect("a valid template"),
        );
        let done = AtomicUsize::new(0);
        let footholds: Vec<Vector3<f64>> = s.footholds.iter().map(|p| Vector3::new(p[0], p[1], p[2])).collect();
        let results: Vec<Result<SampleRun, ExperimentError>> = jobs
            .par_iter()
            .map(|&(b, i)| {
                let mut rng = sample_rng(s.seed, (b << 32) | i);
                let n = uniform_index(&mut rng, s.count[0]..s.count[1] + 1);
                let heights = (s.min_height, s.h_max[b]);
                let blocks = blocks_at_footholds(&mut rng, &footholds, n, heights, s.size, s.floor, s.draw);
                let terrain = Terrain {
                    floor: s.floor,
                    blocks: blocks.clone(),
                };
                let mut runs = Vec::new();
                let mut norms = Vec::new();
                let mut ticks = Vec::new();
                for policy in self.policies {
                    let (r, nm, extras) = self.play(policy, &terrain)?;
                    runs.push(r);
                    norms.push(nm);
                    ticks.extend(extras.ticks);
                }
                bar.set_position(done.fetch_add(1, Ordering::Relaxed) as u64 + 1);
                let record = SampleRecord {
                    batch: b,
                    sample: i,
                    blocks: blocks.iter().map(block_record).collect(),
                    runs,
                };
                Ok((record, norms, ticks))
            })
            .collect();
        bar.finish_and_clear();
        let knots = s.knot_times.len();
        let mut acc = vec![vec![Acc::new(knots); self.policies.len()]; s.h_max.len()];
        let mut records = Vec::with_capacity(results.len());
        let mut times: Vec<TickTimes> = Vec::new();
        for r in results {
            let (record, norms, ticks) = r?;
            times.resize(ticks.len(), TickTimes::default());
            for (all, t) in times.iter_mut().zip(ticks) {
                all.seconds.extend(t.seconds);
                all.simulated += t.simulated;
            }
            for (c, (run, nm)) in record.runs.iter().zip(&norms).enumerate() {
                if run.success {
                    acc[record.batch][c].add(nm);
                }
            }
            records.push(record);
        }
        let file = ShardFile {
            experiment: "trot_monte_carlo".into(),
            study: s.clone(),
            shard: shard.to_string(),
            records,
            moments: acc.iter().map(|a| a.iter().map(Acc::to_moments).collect()).collect(),
        };
        Ok((file, times))
    }

    fn play(
        &self,
        played: &Played<'_>,
        terrain: &Terrain,
    ) -> Result<(RunRecord, Vec<[f64; 4]>, RunExtras), ExperimentError> {
        let mut sim = Simulator::new(self.model.clone(), self.names, terrain.clone(), self.params)?;
        let horizon = self.durations.len();
        let mut judge = Judge {
            nv: self.model.nv,
            threshold: self.study.threshold,
            norms: Vec::with_capacity(horizon),
            worst: 0.0,
            failed_at: None,
            force: [0.0, f64::INFINITY],
        };
        let mut extras = RunExtras::default();
        let log = match played {
            Played::Fixed(policy) => play_observed(&mut sim, policy, self.playback, &mut judge)?,
            Played::Mpc(m) => {
                let plan = self.plan.lock().expect("no run panics holding the plan").clone();
                let mut lp = m.closed_loop(plan, self.warm, self.durations, Some(self.noise))?;
                let log = play_controlled(&mut sim, &mut lp, self.playback, &mut judge)?;
                let played: f64 = self.durations[..log.knots_played()].iter().sum();
                extras.ticks = Some(TickTimes {
                    seconds: lp.solve_times().iter().map(|t| t.1).collect(),
                    simulated: played,
                });
                extras.applied = Some(lp.applied_impedance().to_vec());
                log
            }
        };
        let failed_at = judge.failed_at.or_else(|| log.diverged_at.map(|_| log.knots_played()));
        let success = failed_at.is_none() && log.knots_played() == horizon;
        let worst = if log.diverged_at.is_some() || !judge.worst.is_finite() {
            None
        } else {
            Some(judge.worst)
        };
        let force = if judge.force[1].is_finite() {
            judge.force
        } else {
            [judge.force[0], 0.0]
        };
        Ok((
            RunRecord {
                success,
                failed_at,
                worst_velocity_error: worst,
                normal_force: force,
            },
            judge.norms,
            extras,
        ))
    }
}

/// The worst base velocity error of a run, for the table.
fn velocity(r: &RunRecord) -> String {
    r.worst_velocity_error
        .map_or("not finite".into(), |v| format!("{v:.3}"))
}

fn block_record(b: &Block) -> [f64; 3] {
    [b.center.x, b.center.y, 2.0 * b.half.z]
}

fn accumulators(f: &ShardFile) -> Result<Vec<Vec<Acc>>, ExperimentError> {
    let knots = f.study.knot_times.len();
    f.moments
        .iter()
        .map(|b| {
            b.iter()
                .map(|m| Acc::from_moments(m, knots))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|message| ExperimentError::Merge {
            file: PathBuf::from(&f.shard),
            message,
        })
}

/// Combines the shard files of one study (every share `I/N` once) and writes
/// the study's outputs into `out`.
pub fn merge(files: &[PathBuf], out: &Path) -> Result<Outcome, ExperimentError> {
    let mut shards: Vec<(PathBuf, ShardFile)> = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::Merge {
            file: path.clone(),
            message: e.to_string(),
        })?;
        let shard: ShardFile = serde_json::from_str(&text).map_err(|e| ExperimentError::Merge {
            file: path.clone(),
            message: format!("not a trot_monte_carlo shard ({e})"),
        })?;
        shards.push((path.clone(), shard));
    }
    let Some((first_path, first)) = shards.first() else {
        return Err(ExperimentError::Merge {
            file: PathBuf::new(),
            message: "no shard files given".into(),
        });
    };
    let count = Shard::parse(&first.shard)
        .map_err(|message| ExperimentError::Merge {
            file: first_path.clone(),
            message,
        })?
        .count;
    let mut seen = vec![None::<&PathBuf>; count];
    for (path, s) in &shards {
        let bad = |message: String| ExperimentError::Merge {
            file: path.clone(),
            message,
        };
        if s.study != first.study {
            return Err(bad(format!(
                "not the same study as {} (file, seed, samples, batches or plan differ)",
                first_path.display()
            )));
        }
        let shard = Shard::parse(&s.shard).map_err(&bad)?;
        if shard.count != count {
            return Err(bad(format!("shard {} of a split in {count}", s.shard)));
        }
        if let Some(other) = seen[shard.index] {
            return Err(bad(format!("shard {} is also {}", s.shard, other.display())));
        }
        seen[shard.index] = Some(path);
    }
    if let Some(i) = seen.iter().position(Option::is_none) {
        return Err(ExperimentError::Merge {
            file: first_path.clone(),
            message: format!("shard {i}/{count} is missing"),
        });
    }
    let study = first.study.clone();
    let mut acc: Vec<Vec<Acc>> = Vec::new();
    let mut records = Vec::new();
    for (_, s) in &shards {
        let a = accumulators(s)?;
        if acc.is_empty() {
            acc = a;
        } else {
            for (x, y) in acc.iter_mut().flatten().zip(a.iter().flatten()) {
                x.merge(y);
            }
        }
        records.extend(s.records.iter().cloned());
    }
    records.sort_by_key(|r| (r.batch, r.sample));
    create(out)?;
    finish(&study, &records, &acc, out)
}

/// Writes Table I, `summary.json`, `samples.json` and the Fig. 11 plots.
fn finish(study: &Study, records: &[SampleRecord], acc: &[Vec<Acc>], out: &Path) -> Result<Outcome, ExperimentError> {
    let nc = study.controllers.len();
    let mut table = String::from("| batch | max height (mm) | samples | blocks |");
    for c in &study.controllers {
        let _ = write!(table, " {c} successes | {c} rate |");
    }
    table.push_str("\n|---|---|---|---|");
    table.push_str(&"---|---|".repeat(nc));
    table.push('\n');
    let mut batches = Vec::new();
    for (b, h) in study.h_max.iter().enumerate() {
        let rs: Vec<&SampleRecord> = records.iter().filter(|r| r.batch == b).collect();
        let blocks: usize = rs.iter().map(|r| r.blocks.len()).sum();
        let successes: Vec<usize> = (0..nc)
            .map(|c| rs.iter().filter(|r| r.runs[c].success).count())
            .collect();
        let _ = write!(table, "| {} | {:.0} | {} | {} |", b + 1, 1e3 * h, rs.len(), blocks);
        for s in &successes {
            let _ = write!(table, " {s} | {:.1} % |", 100.0 * *s as f64 / rs.len().max(1) as f64);
        }
        table.push('\n');
        let mut per = serde_json::Map::new();
        per.insert("ddp".into(), successes[0].into());
        per.insert("risk".into(), successes.get(1).copied().unwrap_or(0).into());
        // `ddp` and `risk` (the first risk-sensitive controller), then every
        // controller in order.
        batches.push(serde_json::json!({
            "h_max": h, "samples": rs.len(), "blocks": blocks, "success": per, "success_by_controller": successes,
        }));
    }
    let _ = writeln!(table, "\n| controller | mean \\|Kp\\| | mean \\|Kd\\| | \\|Kp_DDP\\|/\\|Kp\\| | \\|Kd_DDP\\|/\\|Kd\\| | flat ground | worst base velocity error on flat ground (m/s) |\n|---|---|---|---|---|---|---|");
    let g0 = study.mean_gains[0];
    for ((c, g), f) in study.controllers.iter().zip(&study.mean_gains).zip(&study.flat) {
        let _ = writeln!(
            table,
            "| {c} | {:.2} | {:.3} | {:.3} | {:.3} | {} | {} |",
            g[0],
            g[1],
            g0[0] / g[0],
            g0[1] / g[1],
            if f.success { "success" } else { "failure" },
            velocity(f)
        );
    }
    for (c, k) in study.controllers.iter().zip(&study.kept_gains) {
        if let Some(k) = k {
            let _ = writeln!(table, "\n{c}: {k}.");
        }
    }
    // The arena: one row per controller.
    let mut arena = String::from("| controller |");
    for h in &study.h_max {
        let _ = write!(arena, " success, ≤ {:.0} mm |", 1e3 * h);
    }
    let _ = write!(arena, " \\|Kp\\|/\\|Kp_DDP\\| | \\|Kd\\|/\\|Kd_DDP\\| |");
    if let Some(s) = study.evaluation_sigma {
        let _ = write!(arena, " J(σ = {s:.3e}) | E[L] |");
    }
    let _ = write!(arena, "\n|---|{}---|---|", "---|".repeat(study.h_max.len()));
    if study.evaluation_sigma.is_some() {
        arena.push_str("---|---|");
    }
    arena.push('\n');
    for (c, name) in study.controllers.iter().enumerate() {
        let _ = write!(arena, "| {name} |");
        for b in 0..study.h_max.len() {
            let rs: Vec<&SampleRecord> = records.iter().filter(|r| r.batch == b).collect();
            let s = rs.iter().filter(|r| r.runs[c].success).count();
            let _ = write!(arena, " {:.1} % |", 100.0 * s as f64 / rs.len().max(1) as f64);
        }
        let g = study.mean_gains[c];
        let _ = write!(arena, " {:.3} | {:.3} |", g[0] / g0[0], g[1] / g0[1]);
        if study.evaluation_sigma.is_some() && c >= nc - study.mpc {
            // A receding horizon has no fixed policy to evaluate.
            arena.push_str(" — | — |");
        } else if study.evaluation_sigma.is_some() {
            match study.evaluation.get(c).copied().flatten() {
                Some([j, el]) => {
                    let _ = write!(arena, " {j:.6e} | {el:.6e} |");
                }
                None => arena.push_str(" ∞ (breakdown) | |"),
            }
        }
        arena.push('\n');
    }
    let summary = serde_json::json!({
        "experiment": "trot_monte_carlo",
        "file": study.file,
        "seed": study.seed,
        "controllers": study.controllers,
        "mean_gains": study.mean_gains,
        "kept_gains": study.kept_gains,
        "criterion": {"base_velocity_error_below": study.threshold},
        "batches": batches,
    });
    let mut summary = summary;
    if let Some(sigma) = study.evaluation_sigma {
        summary["evaluation_sigma"] = sigma.into();
        summary["evaluation"] = serde_json::json!(study.evaluation);
    }
    let mut files = Vec::new();
    write(out, "table.md", &table, &mut files)?;
    write(out, "arena.md", &arena, &mut files)?;
    write(
        out,
        "summary.json",
        &serde_json::to_string_pretty(&summary).expect("JSON"),
        &mut files,
    )?;
    let samples = serde_json::json!({"study": study, "records": records});
    write(
        out,
        "samples.json",
        &serde_json::to_string(&samples).expect("JSON"),
        &mut files,
    )?;
    if !study.knot_gains.is_empty() {
        figure!(out, "gains", (1100, 760), &mut files, |root| plot_gains(&root, study));
    }
    for (b, h) in study.h_max.iter().enumerate() {
        let stem = format!("tracking_{:.0}mm", 1e3 * h);
        figure!(out, stem, (1100, 760), &mut files, |root| plot_tracking(
            &root, study, &acc[b], *h
        ));
    }
    let table = format!("{table}\n{arena}");
    Ok(Outcome { summary, table, files })
}

/// The controllers' impedance schedules: per knot `|Kp|` and `|Kd|`
/// (Frobenius norms of the position and velocity columns of `K`), and their
/// ratios to DDP's.
fn plot_gains<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, study: &Study) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(
        "Impedance schedules: the gains each controller plays",
        ("sans-serif", 18),
    )?;
    let panels = root.split_evenly((2, 2));
    let ddp = &study.knot_gains[0];
    let captions = [
        "|Kp| per knot",
        "|Kd| per knot",
        "|Kp| / |Kp| of DDP",
        "|Kd| / |Kd| of DDP",
    ];
    for (j, panel) in panels.iter().enumerate() {
        let (col, ratio) = (j % 2, j >= 2);
        // A receding horizon that fell on flat ground has gains up to its fall.
        let value = |c: usize, t: usize| {
            let v = study.knot_gains[c].get(t).map_or(f64::NAN, |g| g[col]);
            if ratio {
                v / ddp[t][col]
            } else {
                v
            }
        };
        let knots = ddp.len().min(study.knot_times.len());
        let values = || (0..study.knot_gains.len()).flat_map(move |c| (0..knots).map(move |t| value(c, t)));
        let lo = values().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
        let hi = values().filter(|v| v.is_finite()).fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
        } else if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            (0.0, 1.0)
        };
        let t_end = study.knot_times.last().copied().unwrap_or(1.0);
        let mut chart = ChartBuilder::on(panel)
            .caption(captions[j], ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, lo..hi)?;
        chart.configure_mesh().x_desc("t (s)").light_line_style(WHITE).draw()?;
        for c in 0..study.knot_gains.len() {
            let colour = colour(c);
            let line = chart.draw_series(LineSeries::new(
                (0..knots)
                    .map(|t| (study.knot_times[t], value(c, t)))
                    .filter(|p| p.1.is_finite()),
                colour,
            ))?;
            if j == 0 {
                line.label(study.controllers[c].as_str()).legend(key(colour));
            }
        }
        if j == 0 {
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
}

/// Fig. 11: the mean ± one standard deviation over the successful runs of
/// the four base error norms against time, per controller.
fn plot_tracking<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, study: &Study, acc: &[Acc], h: f64) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!(
            "Base tracking errors over the successful runs (blocks up to {:.0} mm)",
            1e3 * h
        ),
        ("sans-serif", 18),
    )?;
    let panels = root.split_evenly((2, 2));
    let stats: Vec<Vec<[(f64, f64); 4]>> = acc.iter().map(Acc::stats).collect();
    let t_end = study.knot_times.last().copied().unwrap_or(1.0);
    for (j, panel) in panels.iter().enumerate() {
        let hi = stats
            .iter()
            .flatten()
            .map(|s| s[j].0 + s[j].1)
            .filter(|v| v.is_finite())
            .fold(1e-9, f64::max);
        let mut chart = ChartBuilder::on(panel)
            .caption(NORMS[j], ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, 0.0..1.05 * hi)?;
        chart.configure_mesh().x_desc("t (s)").light_line_style(WHITE).draw()?;
        for (c, s) in stats.iter().enumerate() {
            if acc[c].count == 0 {
                continue;
            }
            let colour = colour(c);
            let band: Vec<(f64, f64)> = study
                .knot_times
                .iter()
                .zip(s)
                .map(|(t, v)| (*t, v[j].0 + v[j].1))
                .chain(
                    study
                        .knot_times
                        .iter()
                        .zip(s)
                        .rev()
                        .map(|(t, v)| (*t, (v[j].0 - v[j].1).max(0.0))),
                )
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.15).filled())))?;
            let line = chart.draw_series(LineSeries::new(
                study.knot_times.iter().zip(s).map(|(t, v)| (*t, v[j].0)),
                colour,
            ))?;
            if j == 0 {
                let name = format!("{} ({} runs)", study.controllers[c], acc[c].count);
                line.label(name).legend(key(colour));
            }
        }
        if j == 0 {
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
}
