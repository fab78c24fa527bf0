//! Playing a feedback policy back in the simulator: the law of the
//! solvers' forward pass, `u = ū_t − K_t (x ⊖ x̄(t))` (design, "policy
//! sign"), at a control rate of 1 kHz between knots of 10 ms.
//!
//! Over knot `t` the feed-forward `ū_t` and the gain `K_t` are held, and the
//! reference is interpolated on the state manifold, `x̄(t + s) = (q̄_t ⊕
//! s (q̄_{t+1} ⊖ q̄_t), (1 − s) v̄_t + s v̄_{t+1})`, `s ∈ [0, 1)` (the
//! original code's playback, research note §3.2). The torques act on the
//! last `nu` velocity coordinates (a floating base is unactuated), within
//! optional limits.

use crate::linalg::Mat;

use super::simulator::{SimError, Simulator};
use super::terrain::Terrain;
use crate::multibody::configuration::interpolate;
use crate::state::{State, StateMultibody};

/// A time-varying affine policy around a nominal trajectory (from a solution:
/// [`crate::report::Solution::policy`]).
#[derive(Clone, Copy, Debug)]
pub struct Policy<'a> {
    /// Nominal states `x̄_0 … x̄_T` (`nq + nv` each).
    pub xs: &'a [Vec<f64>],
    /// Feed-forward controls `ū_0 … ū_{T−1}`.
    pub us: &'a [Vec<f64>],
    /// Gains `K_0 … K_{T−1}` (`nu × 2nv`).
    pub gains: &'a [Mat<f64>],
    /// The duration of each knot (s): a multiple of the control period, or
    /// 0 for an impulse knot (skipped: the impact happens in the simulator).
    pub durations: &'a [f64],
}

impl Policy<'_> {
    /// The number of knots `T`.
    pub fn horizon(&self) -> usize {
        self.us.len()
    }
}

/// How a policy is played back.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaybackOptions {
    /// The control period (s): 1e-3 by default; a multiple of the
    /// simulator's step and a divisor of the knots' durations.
    pub control_dt: f64,
    /// Symmetric torque limits per actuated coordinate (`|u_i| ≤ l_i`).
    pub torque_limit: Option<Vec<f64>>,
    /// Log every this many simulator steps (1: at the simulator's rate;
    /// 0: no log).
    pub log_every: usize,
}

impl Default for PlaybackOptions {
    fn default() -> Self {
        Self {
            control_dt: 1e-3,
            torque_limit: None,
            log_every: 1,
        }
    }
}

/// What a playback recorded: at the logging rate, the time, state, contact
/// forces (world, per contact point) and controls; at the end of every knot,
/// the tracking error `x ⊖ x̄`.
#[derive(Clone, Debug, Default)]
pub struct Playback {
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub contacts: usize,
    pub t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    forces: Vec<[f64; 3]>,
    u: Vec<f64>,
    /// `x(t_{k+1}) ⊖ x̄_{k+1}` after each knot `k` (`2nv` each; after an
    /// impulse knot, which takes no time, against the plan's post-impact
    /// state).
    errors: Vec<f64>,
    /// The knot after which an observer stopped the playback.
    pub stopped_at: Option<usize>,
    /// The time at which the state stopped being finite, if it did.
    pub diverged_at: Option<f64>,
    /// The terrain from each time on: the one at the start, then each one an
    /// observer set before a knot (`(time, terrain)`, in time order).
    pub terrains: Vec<(f64, Terrain)>,
}

impl Playback {
    /// The number of logged samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.nq..(i + 1) * self.nq]
    }

    pub fn v(&self, i: usize) -> &[f64] {
        &self.v[i * self.nv..(i + 1) * self.nv]
    }

    /// The contact forces of sample `i`, one per contact point.
    pub fn forces(&self, i: usize) -> &[[f64; 3]] {
        &self.forces[i * self.contacts..(i + 1) * self.contacts]
    }

    pub fn u(&self, i: usize) -> &[f64] {
        &self.u[i * self.nu..(i + 1) * self.nu]
    }

    /// The number of knots played to their end.
    pub fn knots_played(&self) -> usize {
        self.errors.len() / (2 * self.nv).max(1)
    }

    /// The tracking error at the end of knot `k`.
    pub fn error(&self, k: usize) -> &[f64] {
        let n = 2 * self.nv;
        &self.errors[k * n..(k + 1) * n]
    }
}

/// Plays `policy` from its first state: resets the simulator there, then
/// runs every knot. A state that stops being finite ends the playback
/// (`diverged_at`); inconsistent dimensions or rates are errors.
pub fn play(sim: &mut Simulator, policy: &Policy<'_>, options: &PlaybackOptions) -> Result<Playback, SimError> {
    play_observed(sim, policy, options, &mut ())
}

/// What a playback tells its caller between knots, and what the caller may
/// do there (change the terrain, stop a run that has failed).
pub trait KnotObserver {
    /// Before knot `k` is played (the simulator at its start time).
    fn before_knot(&mut self, _k: usize, _sim: &mut Simulator) -> Result<(), SimError> {
        Ok(())
    }
    /// After knot `k`, with its tracking error `x ⊖ x̄_{k+1}`; `false` stops
    /// the playback there (`Playback::stopped_at`).
    fn after_knot(&mut self, _k: usize, _error: &[f64]) -> bool {
        true
    }
}

/// Observes nothing.
impl KnotObserver for () {}

/// The law a controller applies over one knot: `u = ū − K (x ⊖ x̄(s))`,
/// `ū` and `K` held, `x̄` interpolated from `from` to `to` (module
/// documentation).
#[derive(Clone, Copy, Debug)]
pub struct KnotLaw<'a> {
    pub from: &'a [f64],
    pub to: &'a [f64],
    pub u: &'a [f64],
    pub gain: &'a Mat<f64>,
}

/// What the simulator plays knot by knot: a fixed [`Policy`], or a
/// controller that re-plans from the measured state
/// ([`crate::mpc::ClosedLoop`]).
pub trait Controller {
    /// The number of knots `T` it plays.
    fn knots(&self) -> usize;
    /// The duration of knot `k` (s; 0 for an impulse knot).
    fn duration(&self, k: usize) -> f64;
    /// The number of controls of the knots with a duration.
    fn nu(&self) -> usize;
    /// The state the playback starts from (`nq + nv`).
    fn start(&self) -> &[f64];
    /// The law over knot `k`, from the state `x` measured at its start.
    fn law(&mut self, k: usize, x: &[f64]) -> Result<KnotLaw<'_>, SimError>;
    /// The planned state at the end of knot `k`, against which the tracking
    /// error `x(t_{k+1}) ⊖ x̄_{k+1}` is recorded.
    fn target(&self, k: usize) -> &[f64];
}

/// A fixed policy plays its own arrays.
impl Controller for Policy<'_> {
    fn knots(&self) -> usize {
        self.horizon()
    }
    fn duration(&self, k: usize) -> f64 {
        self.durations[k]
    }
    fn nu(&self) -> usize {
        actuated(self)
    }
    fn start(&self) -> &[f64] {
        &self.xs[0]
    }
    fn law(&mut self, k: usize, _x: &[f64]) -> Result<KnotLaw<'_>, SimError> {
        Ok(KnotLaw {
            from: &self.xs[k],
            to: &self.xs[k + 1],
            u: &self.us[k],
            gain: &self.gains[k],
        })
    }
    fn target(&self, k: usize) -> &[f64] {
        &self.xs[k + 1]
    }
}

/// [`play`], calling `observer` before and after each knot.
pub fn play_observed(
    sim: &mut Simulator,
    policy: &Policy<'_>,
    options: &PlaybackOptions,
    observer: &mut dyn KnotObserver,
) -> Result<Playback, SimError> {
    check_policy(policy, sim.model().nq, sim.model().nv)?;
    play_controlled(sim, &mut policy.clone(), options, observer)
}

/// Plays `controller` from its start state: resets the simulator there,
/// then over each knot asks the controller for its law from the measured
/// state and applies it at the control rate, calling `observer` before and
/// after each knot. A state that stops being finite ends the playback
/// (`diverged_at`); inconsistent dimensions or rates are errors.
pub fn play_controlled(
    sim: &mut Simulator,
    controller: &mut dyn Controller,
    options: &PlaybackOptions,
    observer: &mut dyn KnotObserver,
) -> Result<Playback, SimError> {
    let model = sim.model().clone();
    let (nq, nv) = (model.nq, model.nv);
    let horizon = controller.knots();
    let nu = controller.nu();
    if nu > nv {
        return Err(SimError::Dimension {
            what: "a policy control",
            got: nu,
            expected: nv,
        });
    }
    if controller.start().len() != nq + nv {
        return Err(SimError::Dimension {
            what: "the start state",
            got: controller.start().len(),
            expected: nq + nv,
        });
    }
    if let Some(l) = &options.torque_limit {
        if l.len() != nu || l.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(SimError::Setting(format!(
                "torque limits: {} non-negative finite entries needed, got {:?}",
                nu, l
            )));
        }
    }
    let dt = sim.params().dt;
    let steps_per_control = ratio("control_dt / dt", options.control_dt, dt)?;
    let controls: Vec<usize> = (0..horizon)
        .map(|k| {
            let d = controller.duration(k);
            if d == 0.0 {
                Ok(0)
            } else {
                ratio("a knot's duration / control_dt", d, options.control_dt)
            }
        })
        .collect::<Result<_, _>>()?;
    let state = StateMultibody::new(model.clone());
    let x0 = controller.start();
    sim.reset(&x0[..nq], &x0[nq..])?;
    let mut log = Playback {
        nq,
        nv,
        nu,
        contacts: sim.contacts().len(),
        terrains: vec![(sim.time(), sim.terrain().clone())],
        ..Playback::default()
    };
    let (mut xref, mut x, mut dx) = (vec![0.0; nq + nv], vec![0.0; nq + nv], vec![0.0; 2 * nv]);
    let mut scratch = vec![0.0; nv];
    let mut u = vec![0.0; nu];
    let mut tau = vec![0.0; nv];
    let record = |log: &mut Playback, sim: &Simulator, u: &[f64]| {
        log.t.push(sim.time());
        log.q.extend_from_slice(sim.q());
        log.v.extend_from_slice(sim.v());
        log.forces
            .extend(sim.contacts().iter().map(|c| [c.force.x, c.force.y, c.force.z]));
        log.u.extend_from_slice(u);
    };
    let mut step = 0usize;
    for (t, &n) in controls.iter().enumerate() {
        observer.before_knot(t, sim)?;
        if log.terrains.last().is_none_or(|(_, last)| last != sim.terrain()) {
            log.terrains.push((sim.time(), sim.terrain().clone()));
        }
        x[..nq].copy_from_slice(sim.q());
        x[nq..].copy_from_slice(sim.v());
        let law = controller.law(t, &x)?;
        let (x_a, x_b, gain) = (law.from, law.to, law.gain);
        if x_a.len() != nq + nv || x_b.len() != nq + nv {
            return Err(SimError::Setting(format!(
                "knot {t}: the nominal states need {} entries (got {} and {})",
                nq + nv,
                x_a.len(),
                x_b.len()
            )));
        }
        if n > 0 && (law.u.len() != nu || gain.nrows() != nu || gain.ncols() != 2 * nv) {
            return Err(SimError::Setting(format!(
                "knot {t}: the control needs {nu} entries and the gain {nu} × {} (got {} and {} × {})",
                2 * nv,
                law.u.len(),
                gain.nrows(),
                gain.ncols()
            )));
        }
        for c in 0..n {
            let s = c as f64 / n as f64;
            interpolate(&model, &x_a[..nq], &x_b[..nq], s, &mut scratch, &mut xref[..nq]);
            for ((r, a), b) in xref[nq..].iter_mut().zip(&x_a[nq..]).zip(&x_b[nq..]) {
                *r = (1.0 - s) * a + s * b;
            }
            x[..nq].copy_from_slice(sim.q());
            x[nq..].copy_from_slice(sim.v());
            state.diff(&xref, &x, &mut dx);
            // u = ū − K (x ⊖ x̄), within the limits.
            for (i, ui) in u.iter_mut().enumerate() {
                let mut v = law.u[i];
                for (j, d) in dx.iter().enumerate() {
                    v -= gain[(i, j)] * d;
                }
                if let Some(l) = &options.torque_limit {
                    v = v.clamp(-l[i], l[i]);
                }
                *ui = v;
            }
            tau[nv - nu..].copy_from_slice(&u);
            for _ in 0..steps_per_control {
                match sim.step(&tau) {
                    Ok(()) => {}
                    Err(SimError::Diverged { time, .. }) => {
                        log.diverged_at = Some(time);
                        return Ok(log);
                    }
                    Err(e) => return Err(e),
                }
                step += 1;
                if options.log_every > 0 && step.is_multiple_of(options.log_every) {
                    record(&mut log, sim, &u);
                }
            }
        }
        x[..nq].copy_from_slice(sim.q());
        x[nq..].copy_from_slice(sim.v());
        let target = controller.target(t);
        if target.len() != nq + nv {
            return Err(SimError::Setting(format!(
                "knot {t}: the target state needs {} entries (got {})",
                nq + nv,
                target.len()
            )));
        }
        state.diff(target, &x, &mut dx);
        log.errors.extend_from_slice(&dx);
        if !observer.after_knot(t, &dx) {
            log.stopped_at = Some(t);
            return Ok(log);
        }
    }
    Ok(log)
}

fn check_policy(p: &Policy<'_>, nq: usize, nv: usize) -> Result<(), SimError> {
    let horizon = p.horizon();
    if p.xs.len() != horizon + 1 || p.gains.len() != horizon || p.durations.len() != horizon {
        return Err(SimError::Setting(format!(
            "a policy of {horizon} knots needs {} states, {horizon} gains and {horizon} durations (got {}, {} and {})",
            horizon + 1,
            p.xs.len(),
            p.gains.len(),
            p.durations.len()
        )));
    }
    if p.durations.iter().any(|d| !(d.is_finite() && *d >= 0.0)) {
        return Err(SimError::Setting(
            "knot durations must be finite and non-negative".into(),
        ));
    }
    let nu = actuated(p);
    for x in p.xs {
        if x.len() != nq + nv {
            return Err(SimError::Dimension {
                what: "a policy state",
                got: x.len(),
                expected: nq + nv,
            });
        }
    }
    if nu > nv {
        return Err(SimError::Dimension {
            what: "a policy control",
            got: nu,
            expected: nv,
        });
    }
    for ((u, k), d) in p.us.iter().zip(p.gains).zip(p.durations) {
        if *d == 0.0 {
            continue;
        }
        if u.len() != nu || k.nrows() != nu || k.ncols() != 2 * nv {
            return Err(SimError::Setting(format!(
                "every control needs {nu} entries and every gain {nu} × {} (got {} and {} × {})",
                2 * nv,
                u.len(),
                k.nrows(),
                k.ncols()
            )));
        }
    }
    let finite = p.xs.iter().chain(p.us).all(|v| v.iter().all(|x| x.is_finite()))
        && p.gains
            .iter()
            .all(|k| (0..k.ncols()).all(|j| (0..k.nrows()).all(|i| k[(i, j)].is_finite())));
    if !finite {
        return Err(SimError::NonFiniteInput("the policy"));
    }
    Ok(())
}

/// The number of controls: that of the knots with a duration.
fn actuated(p: &Policy<'_>) -> usize {
    p.us.iter()
        .zip(p.durations)
        .find(|(_, d)| **d > 0.0)
        .map_or(0, |(u, _)| u.len())
}

/// `a / b` as a positive integer (to 1e-9 relative), or an error naming it.
fn ratio(what: &str, a: f64, b: f64) -> Result<usize, SimError> {
    let r = a / b;
    let n = r.round();
    if !(r.is_finite() && n >= 1.0 && (r - n).abs() <= 1e-9 * n) {
        return Err(SimError::Setting(format!(
            "{what} must be a positive whole number (got {r})"
        )));
    }
    Ok(n as usize)
}
