//! MPC in the simulator's loop: a receding horizon re-solved every `every`
//! knots from the state the simulator reached, its policy's feedback
//! `u = ū_i − K_i (x ⊖ x̄_i)` applied at the control rate in between
//! ([`crate::sim::play_controlled`]).
//!
//! A solve at knot `s` gives the window policy `(x̄_i, ū_i, K_i)`,
//! `i = 0 … N−1`, whose entry `i` is the plan's knot `s + i`. Without delay
//! it acts at once: knot `k` plays entry `k − s` of the latest solve. With
//! `delay` (the solve's latency, one knot) a solve at `s > 0` acts from knot
//! `s + 1` on, and over knot `s` the previous solve's policy plays on, one
//! knot further (the first solve, at `s = 0`, is made before the start).
//! A failed tick ([`MpcError::Tick`]) is recorded and the last good policy,
//! shifted, plays on.
//!
//! With a converged reference ([`ClosedLoop::with_converged_reference`]) a
//! second receding horizon, with a larger iteration budget, is solved beside
//! every tick from the same measured state; the loop records how far each
//! tick's solve is from it ([`TickGap`]): how close real-time iteration (a
//! few iterations per tick) stays to the receding horizon it approximates.

use std::time::Instant;

use super::{Mpc, MpcError, TickReport};
use crate::linalg::Mat;
use crate::sim::{Controller, KnotLaw, SimError};

/// A tick whose solve failed ([`MpcError::Tick`]): the previous policy
/// played on over it.
#[derive(Clone, Debug, PartialEq)]
pub struct TickFailure {
    /// The knot of the tick.
    pub tick: usize,
    /// Why it failed.
    pub error: String,
    /// The wall time the failed solve took (s): solving time all the same.
    pub seconds: f64,
}

/// How far a tick's solve is from a converged solve of the same window from
/// the same measured state ([`ClosedLoop::with_converged_reference`]), each
/// relative to the converged one's: the cost `|J − J*| / |J*|`, the coming
/// knot's control `‖ū_0 − ū_0*‖ / ‖ū_0*‖` and gain `‖K_0 − K_0*‖_F / ‖K_0*‖_F`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickGap {
    /// The knot of the tick.
    pub tick: usize,
    /// The relative cost gap.
    pub cost: f64,
    /// The relative gap of the coming knot's feed-forward control.
    pub control: f64,
    /// The relative gap of the coming knot's feedback gain.
    pub gain: f64,
    /// The iterations the converged solve took.
    pub iterations: usize,
    /// Whether it met its stopping test (within its own budget).
    pub converged: bool,
}

/// How often the loop re-solves, and whether a solve acts at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoopSettings {
    /// Re-solve every this many knots (≥ 1; ≤ `N`, or `N − 1` with delay).
    pub every: usize,
    /// A solve acts one knot late (its latency).
    pub delay: bool,
}

impl Default for LoopSettings {
    fn default() -> Self {
        Self { every: 1, delay: false }
    }
}

/// A window policy copied out of the solver: `N + 1` states, `N` controls
/// and gains, and the plan's knot of its entry 0.
struct Held {
    tick: usize,
    xs: Vec<Vec<f64>>,
    us: Vec<Vec<f64>>,
    gains: Vec<Mat<f64>>,
}

impl Held {
    fn copy_from(&mut self, tick: usize, mpc: &Mpc) {
        let p = mpc.policy();
        self.tick = tick;
        for (a, b) in self.xs.iter_mut().zip(p.xs) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.us.iter_mut().zip(p.us) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.gains.iter_mut().zip(p.gains) {
            a.copy_from(b);
        }
    }
}

/// A receding horizon as a [`Controller`] of the simulator (module
/// documentation), with the plan's trajectory as the start and the
/// tracking targets.
pub struct ClosedLoop {
    mpc: Mpc,
    settings: LoopSettings,
    /// The plan's states `x̄_0 … x̄_T` (the start, and the targets).
    plan: Vec<Vec<f64>>,
    durations: Vec<f64>,
    active: Held,
    pending: Option<Held>,
    spare: Option<Held>,
    ticks: Vec<TickReport>,
    failures: Vec<TickFailure>,
    /// `(|Kp|, |Kd|)` of the gain played over each knot.
    applied: Vec<(f64, f64)>,
    /// The converged reference solved beside each tick, and the gaps.
    reference: Option<Mpc>,
    gaps: Vec<TickGap>,
}

impl ClosedLoop {
    /// The loop of `mpc` over its plan, whose states are `plan` (`T + 1`)
    /// and knot durations `durations` (`T`).
    pub fn new(mpc: Mpc, plan: &[Vec<f64>], durations: &[f64], settings: LoopSettings) -> Result<Self, MpcError> {
        let t = durations.len();
        if plan.len() != t + 1 {
            return Err(MpcError::Settings(format!(
                "the plan's trajectory has {} states for {t} knots (needs {})",
                plan.len(),
                t + 1
            )));
        }
        let n = mpc.horizon();
        let most = if settings.delay { n.saturating_sub(1) } else { n };
        if settings.every == 0 || settings.every > most {
            return Err(MpcError::Settings(format!(
                "re-solving every {} knots: it must be 1 to {most} with a window of {n} knots{}",
                settings.every,
                if settings.delay {
                    " and a delay (a solve acts one knot late)"
                } else {
                    ""
                }
            )));
        }
        let held = |mpc: &Mpc| {
            let p = mpc.policy();
            Held {
                tick: 0,
                xs: p.xs.to_vec(),
                us: p.us.to_vec(),
                gains: p.gains.to_vec(),
            }
        };
        Ok(Self {
            active: held(&mpc),
            pending: None,
            spare: settings.delay.then(|| held(&mpc)),
            ticks: Vec::with_capacity(t),
            failures: Vec::new(),
            applied: Vec::with_capacity(t),
            reference: None,
            gaps: Vec::new(),
            plan: plan.to_vec(),
            durations: durations.to_vec(),
            settings,
            mpc,
        })
    }

    /// Solves `reference` (the same plan and window with a larger iteration
    /// budget: the converged receding horizon) beside every tick, from the
    /// same measured state, and records how far each tick's solve is from it
    /// ([`Self::gaps`]). The reference is stepped outside the tick's timer,
    /// with its own warm start (its last solution shifted), and does not act
    /// on the loop. Its window must be as long as the loop's.
    pub fn with_converged_reference(mut self, reference: Mpc) -> Result<Self, MpcError> {
        if reference.horizon() != self.mpc.horizon() {
            return Err(MpcError::Settings(format!(
                "the converged reference has a window of {} knots, the loop {}",
                reference.horizon(),
                self.mpc.horizon()
            )));
        }
        self.gaps.reserve(self.durations.len());
        self.reference = Some(reference);
        Ok(self)
    }

    /// The gap of every tick solved to the converged reference (empty
    /// without one; a tick that failed, or whose reference failed, has none).
    pub fn gaps(&self) -> &[TickGap] {
        &self.gaps
    }

    /// The report of every tick solved, in order.
    pub fn ticks(&self) -> &[TickReport] {
        &self.ticks
    }

    /// The ticks whose solve failed, with why and how long they took
    /// (their previous policy played on).
    pub fn failures(&self) -> &[TickFailure] {
        &self.failures
    }

    /// Every tick's solve time `(tick, seconds)` in the order of the ticks,
    /// the failed ones included (their solve took the time all the same).
    pub fn solve_times(&self) -> Vec<(usize, f64)> {
        let mut t: Vec<(usize, f64)> = self.ticks.iter().map(|r| (r.tick, r.seconds)).collect();
        t.extend(self.failures.iter().map(|f| (f.tick, f.seconds)));
        t.sort_by_key(|&(tick, _)| tick);
        t
    }

    /// `(|Kp|, |Kd|)` (Frobenius norms of the position and velocity
    /// columns) of the gain played over each knot so far: the impedance
    /// schedule the loop applied.
    pub fn applied_impedance(&self) -> &[(f64, f64)] {
        &self.applied
    }

    /// The receding horizon.
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }
}

/// The gap of a tick (`report`, `mpc`) to the converged reference's solve
/// of the same window (`r`, `reference`).
fn gap(report: &TickReport, mpc: &Mpc, r: &TickReport, reference: &Mpc) -> TickGap {
    let (p, q) = (mpc.policy(), reference.policy());
    let relative = |d: f64, n: f64| if n > 0.0 { d / n } else { d };
    // ‖a − b‖₂ of two equally long slices (vectors, or matrices column after column).
    let distance = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    let u = q.us[0].iter().map(|v| v * v).sum::<f64>().sqrt();
    let du = distance(&p.us[0], &q.us[0]);
    let dk = distance(p.gains[0].as_slice(), q.gains[0].as_slice());
    let k = q.gains[0].norm_l2();
    TickGap {
        tick: report.tick,
        cost: relative((report.cost - r.cost).abs(), r.cost.abs()),
        control: relative(du, u),
        gain: relative(dk, k),
        iterations: r.iterations,
        converged: r.converged,
    }
}

impl Controller for ClosedLoop {
    fn knots(&self) -> usize {
        self.durations.len()
    }

    fn duration(&self, k: usize) -> f64 {
        self.durations[k]
    }

    fn nu(&self) -> usize {
        self.active.us.first().map_or(0, Vec::len)
    }

    fn start(&self) -> &[f64] {
        &self.plan[0]
    }

    fn law(&mut self, k: usize, x: &[f64]) -> Result<KnotLaw<'_>, SimError> {
        // A delayed solve acts from the knot after it.
        if self.pending.as_ref().is_some_and(|p| p.tick < k) {
            let p = self.pending.take().expect("checked");
            self.spare = Some(std::mem::replace(&mut self.active, p));
        }
        if k.is_multiple_of(self.settings.every) {
            let started = Instant::now();
            match self.mpc.step(k, x) {
                Ok(report) => {
                    self.ticks.push(report);
                    if let Some(reference) = self.reference.as_mut() {
                        if let Ok(r) = reference.step(k, x) {
                            self.gaps.push(gap(&report, &self.mpc, &r, reference));
                        }
                    }
                }
                Err(e @ MpcError::Tick { .. }) => self.failures.push(TickFailure {
                    tick: k,
                    error: e.to_string(),
                    seconds: started.elapsed().as_secs_f64(),
                }),
                Err(e) => {
                    return Err(SimError::Controller {
                        knot: k,
                        message: e.to_string(),
                    })
                }
            }
            if self.settings.delay && k > 0 {
                let mut p = self.spare.take().expect("a spare buffer with delay");
                p.copy_from(k, &self.mpc);
                self.pending = Some(p);
            } else {
                self.active.copy_from(k, &self.mpc);
            }
        }
        let a = &self.active;
        let i = k - a.tick;
        self.applied
            .push(crate::report::impedance(&a.gains[i], a.gains[i].ncols() / 2));
        Ok(KnotLaw {
            from: &a.xs[i],
            to: &a.xs[i + 1],
            u: &a.us[i],
            gain: &a.gains[i],
        })
    }

    fn target(&self, k: usize) -> &[f64] {
        &self.plan[k + 1]
    }
}
