//! The centroidal (momentum) planner: CoM `c`, linear momentum `l`, angular
//! momentum about the CoM `k`, and one force per stance and knot, for a
//! [`ContactPlan`], by sequential convex programming on clarabel.
//!
//! Per knot `t` (duration `dt`), with `F_t = Σᵢ fᵢ,t` over the feet on the
//! ground and `pᵢ` their contact points:
//!
//! ```text
//! l_{t+1} = l_t + dt (m g + F_t)
//! c_{t+1} = c_t + dt l_{t+1} / m                 (semi-implicit Euler)
//! k_{t+1} = k_t + dt Σᵢ (pᵢ − c_t) × fᵢ,t
//! ```
//!
//! with every force in its exact friction cone `‖(f_x, f_y)‖ ≤ μ f_z`
//! (second-order cone; it implies `f_z ≥ 0`), no force off contact, the
//! initial `(c, l, k)` given, optionally `l_N = 0` at the end, and
//! optionally a reach `‖c_t − pᵢ‖ ≤ r` for every foot on the ground.
//!
//! The torque is bilinear in `c` and `f`. Each iteration linearises it
//! around the previous iterate `(c̄, f̄)`,
//! `Σᵢ (pᵢ − c) × fᵢ ≈ Σᵢ (pᵢ − c̄) × fᵢ + F̄ × c + c̄ × F̄`,
//! and solves the convex QP (quadratic cost, linear dynamics, the cones)
//! within a trust region `|c_t − c̄_t|∞ ≤ Δ`. A step is taken when the
//! exact-penalty merit `J + ρ‖d‖₁` (`d` the exact dynamics defects, `ρ`
//! above the multipliers of the linearised rows) decreases by at least a
//! tenth of its predicted decrease; `Δ` doubles when the ratio exceeds 3/4
//! and halves below 1/4 or on a rejected step. It stops when the largest
//! defect is at most `defect_tol` and the CoM moved by at most `step_tol`.
//!
//! Only `c`, `l` and `f` are constrained, and `k` absorbs any torque, so a
//! QP is infeasible exactly when the plan is (for any linearisation point):
//! infeasibility is a property of the plan and is reported with the knots
//! that carry the certificate ([`PlanError::Infeasible`]).
//!
//! The returned trajectory is the exact rollout of the final forces (after
//! projecting them onto their cones to round-off), so its dynamics hold to
//! round-off; the SCP's own last defect is reported beside it.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::{ContactPlan, PlanError};

/// Weights of the planner's cost `J = ½ Σ w ‖·‖²` (see [`CentroidalProblem`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CentroidalWeights {
    /// CoM against its reference (by default a minimum-jerk path from the
    /// initial to the goal CoM), per axis.
    pub com: [f64; 3],
    /// Final CoM against the goal.
    pub com_final: f64,
    /// Linear momentum against the reference's.
    pub lmom: f64,
    /// Angular momentum against its reference (by default zero).
    pub amom: f64,
    /// Each force against its share `−m g / n` of the weight (`n` feet on the ground).
    pub force: f64,
    /// Change of a stance's force from one knot to the next.
    pub force_rate: f64,
}

impl Default for CentroidalWeights {
    fn default() -> Self {
        Self {
            com: [1e1, 1e1, 1e3],
            com_final: 1e4,
            lmom: 1e1,
            amom: 1e3,
            force: 1e-3,
            force_rate: 1e-2,
        }
    }
}

/// Settings of the sequential convex programme.
#[derive(Clone, Debug, PartialEq)]
pub struct ScpSettings {
    /// Most convex subproblems solved.
    pub max_iter: usize,
    /// Initial trust region on the CoM (m), from the second iteration on
    /// (the first linearises around the guess without one).
    pub trust_region: f64,
    /// Smallest trust region before giving up (m).
    pub min_trust_region: f64,
    /// Largest exact dynamics defect at convergence (momentum units, N·s and N·m·s).
    pub defect_tol: f64,
    /// Largest CoM step at convergence (m).
    pub step_tol: f64,
}

impl Default for ScpSettings {
    fn default() -> Self {
        Self {
            max_iter: 50,
            trust_region: 0.05,
            min_trust_region: 1e-9,
            defect_tol: 1e-8,
            step_tol: 1e-6,
        }
    }
}

/// A centroidal planning problem (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct CentroidalProblem {
    /// Which feet touch where and when.
    pub plan: ContactPlan,
    /// Total mass (kg).
    pub mass: f64,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Friction coefficient μ of every contact (flat ground, normal `+z`).
    pub friction: f64,
    /// Initial CoM (m).
    pub com0: [f64; 3],
    /// Initial linear momentum (kg·m/s).
    pub lmom0: [f64; 3],
    /// Initial angular momentum about the CoM (kg·m²/s).
    pub amom0: [f64; 3],
    /// Goal CoM (m).
    pub com_goal: [f64; 3],
    /// Whether the linear momentum must vanish at the end.
    pub final_rest: bool,
    /// Largest distance from the CoM to a foot on the ground (m), if any.
    pub max_reach: Option<f64>,
    /// The CoM reference per knot (`N + 1` entries) instead of the straight
    /// line to the goal; the momentum reference is then its finite difference.
    pub com_ref: Option<Vec<[f64; 3]>>,
    /// The angular-momentum reference per knot (`N + 1` entries) instead of
    /// zero (the kino-dynamic loop passes the whole-body motion's).
    pub amom_ref: Option<Vec<[f64; 3]>>,
    /// The cost's weights.
    pub weights: CentroidalWeights,
    /// The SCP's settings.
    pub settings: ScpSettings,
}

/// One convex subproblem of the SCP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScpIteration {
    /// Cost `J` at the subproblem's solution.
    pub cost: f64,
    /// Merit `J + ρ‖d‖₁` there.
    pub merit: f64,
    /// Largest exact dynamics defect there.
    pub defect: f64,
    /// Largest CoM change from the linearisation point (m).
    pub step: f64,
    /// Trust region used (infinite at the first iteration).
    pub trust_region: f64,
    /// Whether the step was taken.
    pub accepted: bool,
    /// clarabel's iterations.
    pub qp_iterations: u32,
}

/// A centroidal plan: per knot `t = 0..=N` the CoM and momenta, per knot
/// `t < N` one force per foot (zero off contact), feet in the plan's order.
#[derive(Clone, Debug, PartialEq)]
pub struct CentroidalPlan {
    /// CoM (m), `N + 1` entries.
    pub com: Vec<[f64; 3]>,
    /// Linear momentum (kg·m/s), `N + 1` entries.
    pub lmom: Vec<[f64; 3]>,
    /// Angular momentum about the CoM (kg·m²/s), `N + 1` entries.
    pub amom: Vec<[f64; 3]>,
    /// Contact forces (N), `N` entries of one per foot.
    pub forces: Vec<Vec<[f64; 3]>>,
    /// The cost `J` of the returned trajectory.
    pub cost: f64,
    /// The SCP's largest exact defect at its last iterate, before the rollout.
    pub scp_defect: f64,
    /// Largest change of the CoM made by the final projection and rollout (m).
    pub rollout_change: f64,
    /// One record per convex subproblem.
    pub iterations: Vec<ScpIteration>,
}

/// Per-knot references of the cost (see `CentroidalProblem::references`).
struct References {
    com: Vec<[f64; 3]>,
    lmom: Vec<[f64; 3]>,
    amom: Vec<[f64; 3]>,
}

/// `a × b`.
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The matrix `[a]ₓ` with `[a]ₓ b = a × b`, row by row.
fn skew(a: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm_inf3(a: [f64; 3]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The knot of each row of the QP and what it is, for the certificate.
#[derive(Clone, Copy)]
enum RowKind {
    Initial,
    Dynamics(usize),
    FinalRest,
    Trust(usize),
    Cone(usize),
    Reach(usize),
}

impl RowKind {
    fn knot(self, horizon: usize) -> usize {
        match self {
            RowKind::Initial => 0,
            RowKind::FinalRest => horizon,
            RowKind::Dynamics(t) | RowKind::Trust(t) | RowKind::Cone(t) | RowKind::Reach(t) => t,
        }
    }
}

/// The QP `min ½xᵀPx + qᵀx, Ax + s = b, s ∈ K` of one SCP iteration.
struct Qp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    rows: Vec<RowKind>,
    /// First row of the angular-momentum dynamics of knot 0 (then 9 per knot).
    dyn_row0: usize,
}

/// The constraint rows as they are written: `A`'s triplets, `b`, and what
/// each row is.
#[derive(Default)]
struct Rows {
    at: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    kinds: Vec<RowKind>,
}

impl Rows {
    /// Appends the row `Σ v·x_j + s = rhs`.
    fn push(&mut self, entries: &[(usize, f64)], rhs: f64, kind: RowKind) {
        let r = self.b.len();
        self.at.extend(entries.iter().map(|&(j, v)| (r, j, v)));
        self.b.push(rhs);
        self.kinds.push(kind);
    }
}

/// Column-compressed matrix from triplets (duplicates summed).
fn csc(m: usize, n: usize, mut trip: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    trip.sort_by_key(|&(i, j, _)| (j, i));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(trip.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(trip.len());
    let mut last = None;
    for (i, j, v) in trip {
        if last == Some((i, j)) {
            *nzval.last_mut().expect("a previous entry") += v;
            continue;
        }
        last = Some((i, j));
        rowval.push(i);
        nzval.push(v);
        colptr[j + 1] += 1;
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The variables: per knot `(c, l, k)` at `9t`, then the forces.
struct Layout {
    horizon: usize,
    /// Per knot, the column of each active stance's force (plan order).
    force: Vec<Vec<usize>>,
    n: usize,
}

impl Layout {
    fn new(plan: &ContactPlan) -> Self {
        let horizon = plan.knots();
        let mut next = 9 * (horizon + 1);
        let force = (0..horizon)
            .map(|t| {
                plan.active(t)
                    .iter()
                    .map(|_| {
                        let c = next;
                        next += 3;
                        c
                    })
                    .collect()
            })
            .collect();
        Self {
            horizon,
            force,
            n: next,
        }
    }

    fn c(&self, t: usize) -> usize {
        9 * t
    }
    fn l(&self, t: usize) -> usize {
        9 * t + 3
    }
    fn k(&self, t: usize) -> usize {
        9 * t + 6
    }
}

fn get3(x: &[f64], o: usize) -> [f64; 3] {
    [x[o], x[o + 1], x[o + 2]]
}

impl CentroidalProblem {
    /// A problem with the default gravity (−9.81 z), friction (0.7), weights
    /// and settings, starting and ending at rest (`l_N = 0`), without reach
    /// limit.
    ///
    /// # Errors
    /// [`PlanError::Input`] for a mass that is not positive and finite, or a
    /// non-finite CoM.
    pub fn new(plan: ContactPlan, mass: f64, com0: [f64; 3], com_goal: [f64; 3]) -> Result<Self, PlanError> {
        let p = Self {
            plan,
            mass,
            gravity: [0.0, 0.0, -9.81],
            friction: 0.7,
            com0,
            lmom0: [0.0; 3],
            amom0: [0.0; 3],
            com_goal,
            final_rest: true,
            max_reach: None,
            com_ref: None,
            amom_ref: None,
            weights: CentroidalWeights::default(),
            settings: ScpSettings::default(),
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the numbers (also done by [`Self::solve`]).
    ///
    /// # Errors
    /// [`PlanError::Input`] naming the first bad value.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |m: String| Err(PlanError::Input(m));
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad(format!("the mass {} kg must be positive", self.mass));
        }
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return bad(format!("the friction coefficient {} must be positive", self.friction));
        }
        if let Some(r) = self.max_reach {
            if !(r.is_finite() && r > 0.0) {
                return bad(format!("the reach {r} m must be positive"));
            }
        }
        for (name, v) in [
            ("gravity", self.gravity),
            ("initial CoM", self.com0),
            ("initial linear momentum", self.lmom0),
            ("initial angular momentum", self.amom0),
            ("goal CoM", self.com_goal),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return bad(format!("the {name} {v:?} is not finite"));
            }
        }
        for (name, r) in [("CoM", &self.com_ref), ("angular momentum", &self.amom_ref)] {
            if let Some(r) = r {
                if r.len() != self.plan.knots() + 1 {
                    return bad(format!(
                        "the {name} reference has {} entries for {} knots (needs {})",
                        r.len(),
                        self.plan.knots(),
                        self.plan.knots() + 1
                    ));
                }
                if r.iter().flatten().any(|x| !x.is_finite()) {
                    return bad(format!("the {name} reference is not finite"));
                }
            }
        }
        let w = &self.weights;
        let ws = [
            w.com[0],
            w.com[1],
            w.com[2],
            w.com_final,
            w.lmom,
            w.amom,
            w.force,
            w.force_rate,
        ];
        if ws.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return bad(format!("the weights {w:?} must be finite and non-negative"));
        }
        let s = &self.settings;
        if s.max_iter == 0 || !(s.trust_region > 0.0 && s.defect_tol > 0.0 && s.step_tol > 0.0) {
            return bad(format!(
                "the SCP settings {s:?} need max_iter ≥ 1 and positive tolerances"
            ));
        }
        Ok(())
    }

    /// With a reach `r`: the initial CoM within `r` of every foot on the
    /// ground at knot 0, and at every knot any two feet on the ground at
    /// most `2r` apart (the reach balls must meet).
    ///
    /// # Errors
    /// [`PlanError::OutOfReach`] at the first knot where this fails.
    pub fn check_reach(&self) -> Result<(), PlanError> {
        let Some(r) = self.max_reach else {
            return Ok(());
        };
        let dist = |a: [f64; 3], b: [f64; 3]| {
            let d = sub(a, b);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        };
        let st = self.plan.stances();
        let feet = self.plan.feet();
        for &i in self.plan.active(0) {
            let d = dist(self.com0, st[i].position);
            if d > r {
                return Err(PlanError::OutOfReach {
                    knot: 0,
                    what: format!("the initial CoM is {d:.3} m from {}, beyond", feet[st[i].foot]),
                    reach: r,
                });
            }
        }
        for t in 0..self.plan.knots() {
            let a = self.plan.active(t);
            for (x, &i) in a.iter().enumerate() {
                for &j in &a[x + 1..] {
                    let d = dist(st[i].position, st[j].position);
                    if d > 2.0 * r {
                        return Err(PlanError::OutOfReach {
                            knot: t,
                            what: format!(
                                "the footholds of {} and {} are {d:.3} m apart, more than twice",
                                feet[st[i].foot], feet[st[j].foot]
                            ),
                            reach: r,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The references per knot: CoM (from the initial CoM to the goal along
    /// the minimum-jerk profile `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, at rest at both
    /// ends; or `com_ref`), linear momentum (the profile's `m ċ`, or
    /// `com_ref`'s finite difference `m (c_t − c_{t−1}) / dt`), angular
    /// momentum (zero, or `amom_ref`).
    fn references(&self) -> References {
        let n = self.plan.knots();
        let (m, dt) = (self.mass, self.plan.dt());
        let (com, lmom) = match &self.com_ref {
            Some(c) => {
                let l = (0..=n)
                    .map(|t| {
                        if t == 0 {
                            self.lmom0
                        } else {
                            [0, 1, 2].map(|k| m * (c[t][k] - c[t - 1][k]) / dt)
                        }
                    })
                    .collect();
                (c.clone(), l)
            }
            None => {
                // Minimum jerk from rest to rest: s(τ) = 10τ³ − 15τ⁴ + 6τ⁵.
                let tf = n as f64 * dt;
                let (mut c, mut l) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
                for t in 0..=n {
                    let tau = t as f64 / n as f64;
                    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
                    let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / tf;
                    c.push([0, 1, 2].map(|k| self.com0[k] + s * (self.com_goal[k] - self.com0[k])));
                    l.push([0, 1, 2].map(|k| m * ds * (self.com_goal[k] - self.com0[k])));
                }
                (c, l)
            }
        };
        let amom = self.amom_ref.clone().unwrap_or_else(|| vec![[0.0; 3]; n + 1]);
        References { com, lmom, amom }
    }

    /// Each foot's share of the weight at knot `t`.
    fn force_ref(&self, t: usize) -> [f64; 3] {
        let n = self.plan.active(t).len().max(1) as f64;
        self.gravity.map(|g| -self.mass * g / n)
    }

    /// The cost `J(x)`.
    fn cost(&self, lay: &Layout, r: &References, x: &[f64]) -> f64 {
        let w = &self.weights;
        let mut j = 0.0;
        for t in 0..=lay.horizon {
            let c = get3(x, lay.c(t));
            let l = get3(x, lay.l(t));
            let k = get3(x, lay.k(t));
            for a in 0..3 {
                j += 0.5 * w.com[a] * (c[a] - r.com[t][a]).powi(2);
                j += 0.5 * w.lmom * (l[a] - r.lmom[t][a]).powi(2);
                j += 0.5 * w.amom * (k[a] - r.amom[t][a]).powi(2);
            }
        }
        let cn = get3(x, lay.c(lay.horizon));
        j += 0.5 * w.com_final * (0..3).map(|a| (cn[a] - self.com_goal[a]).powi(2)).sum::<f64>();
        for t in 0..lay.horizon {
            let fr = self.force_ref(t);
            for (s, &o) in self.plan.active(t).iter().zip(&lay.force[t]) {
                let f = get3(x, o);
                j += 0.5 * w.force * (0..3).map(|a| (f[a] - fr[a]).powi(2)).sum::<f64>();
                if let Some(o1) = self.next_force(lay, t, *s) {
                    let f1 = get3(x, o1);
                    j += 0.5 * w.force_rate * (0..3).map(|a| (f1[a] - f[a]).powi(2)).sum::<f64>();
                }
            }
        }
        j
    }

    /// The column of stance `s`'s force at knot `t + 1`, if it is still active.
    fn next_force(&self, lay: &Layout, t: usize, s: usize) -> Option<usize> {
        if t + 1 >= lay.horizon {
            return None;
        }
        let i = self.plan.active(t + 1).iter().position(|&a| a == s)?;
        Some(lay.force[t + 1][i])
    }

    /// The exact dynamics defects (9 per knot: l, c, k).
    fn defects(&self, lay: &Layout, x: &[f64]) -> Vec<f64> {
        let (m, dt) = (self.mass, self.plan.dt());
        let mut d = Vec::with_capacity(9 * lay.horizon);
        for t in 0..lay.horizon {
            let (c0, l0, k0) = (get3(x, lay.c(t)), get3(x, lay.l(t)), get3(x, lay.k(t)));
            let (c1, l1, k1) = (get3(x, lay.c(t + 1)), get3(x, lay.l(t + 1)), get3(x, lay.k(t + 1)));
            let mut f = [0.0; 3];
            let mut tau = [0.0; 3];
            for (s, &o) in self.plan.active(t).iter().zip(&lay.force[t]) {
                let fi = get3(x, o);
                let r = sub(self.plan.stances()[*s].position, c0);
                let ti = cross(r, fi);
                for a in 0..3 {
                    f[a] += fi[a];
                    tau[a] += ti[a];
                }
            }
            for a in 0..3 {
                d.push(l1[a] - l0[a] - dt * (m * self.gravity[a] + f[a]));
            }
            for a in 0..3 {
                d.push(c1[a] - c0[a] - dt * l1[a] / m);
            }
            for a in 0..3 {
                d.push(k1[a] - k0[a] - dt * tau[a]);
            }
        }
        d
    }

    /// The QP around `bar` (the previous iterate), with trust region `delta`.
    fn qp(&self, lay: &Layout, refs: &References, bar: &[f64], delta: Option<f64>) -> Qp {
        let (m, dt, mu) = (self.mass, self.plan.dt(), self.friction);
        let w = &self.weights;
        let n = lay.n;
        // Cost: P (upper triangle), q.
        let mut pt = Vec::new();
        let mut q = vec![0.0; n];
        for t in 0..=lay.horizon {
            for a in 0..3 {
                let mut wc = w.com[a];
                let mut target = w.com[a] * refs.com[t][a];
                if t == lay.horizon {
                    wc += w.com_final;
                    target += w.com_final * self.com_goal[a];
                }
                pt.push((lay.c(t) + a, lay.c(t) + a, wc));
                q[lay.c(t) + a] = -target;
                pt.push((lay.l(t) + a, lay.l(t) + a, w.lmom));
                q[lay.l(t) + a] = -w.lmom * refs.lmom[t][a];
                pt.push((lay.k(t) + a, lay.k(t) + a, w.amom));
                q[lay.k(t) + a] = -w.amom * refs.amom[t][a];
            }
        }
        for t in 0..lay.horizon {
            let fr = self.force_ref(t);
            for (s, &o) in self.plan.active(t).iter().zip(&lay.force[t]) {
                for a in 0..3 {
                    pt.push((o + a, o + a, w.force));
                    q[o + a] = -w.force * fr[a];
                }
                if let Some(o1) = self.next_force(lay, t, *s) {
                    for a in 0..3 {
                        pt.push((o + a, o + a, w.force_rate));
                        pt.push((o1 + a, o1 + a, w.force_rate));
                        pt.push((o + a, o1 + a, -w.force_rate));
                    }
                }
            }
        }
        // Constraints, row by row: equalities, trust region, cones.
        let mut r = Rows::default();
        let mut cones = Vec::new();
        for a in 0..3 {
            r.push(&[(lay.c(0) + a, 1.0)], self.com0[a], RowKind::Initial);
            r.push(&[(lay.l(0) + a, 1.0)], self.lmom0[a], RowKind::Initial);
            r.push(&[(lay.k(0) + a, 1.0)], self.amom0[a], RowKind::Initial);
        }
        let dyn_row0 = r.b.len();
        for t in 0..lay.horizon {
            let kind = RowKind::Dynamics(t);
            let forces: Vec<(usize, [f64; 3])> = self
                .plan
                .active(t)
                .iter()
                .zip(&lay.force[t])
                .map(|(s, &o)| (o, self.plan.stances()[*s].position))
                .collect();
            // l_{t+1} − l_t − dt Σf = dt m g
            for a in 0..3 {
                let mut e = vec![(lay.l(t + 1) + a, 1.0), (lay.l(t) + a, -1.0)];
                e.extend(forces.iter().map(|&(o, _)| (o + a, -dt)));
                r.push(&e, dt * m * self.gravity[a], kind);
            }
            // c_{t+1} − c_t − dt/m l_{t+1} = 0
            for a in 0..3 {
                r.push(
                    &[
                        (lay.c(t + 1) + a, 1.0),
                        (lay.c(t) + a, -1.0),
                        (lay.l(t + 1) + a, -dt / m),
                    ],
                    0.0,
                    kind,
                );
            }
            // k_{t+1} − k_t − dt Σ [pᵢ − c̄]ₓ fᵢ − dt [F̄]ₓ c = dt c̄ × F̄
            let cbar = get3(bar, lay.c(t));
            let mut fbar = [0.0; 3];
            for &(o, _) in &forces {
                let f = get3(bar, o);
                for a in 0..3 {
                    fbar[a] += f[a];
                }
            }
            let sf = skew(fbar);
            let rhs = cross(cbar, fbar);
            for a in 0..3 {
                let mut e = vec![(lay.k(t + 1) + a, 1.0), (lay.k(t) + a, -1.0)];
                for &(o, p) in &forces {
                    let sr = skew(sub(p, cbar));
                    e.extend((0..3).map(|j| (o + j, -dt * sr[a][j])));
                }
                e.extend((0..3).map(|j| (lay.c(t) + j, -dt * sf[a][j])));
                r.push(&e, dt * rhs[a], kind);
            }
        }
        if self.final_rest {
            for a in 0..3 {
                r.push(&[(lay.l(lay.horizon) + a, 1.0)], 0.0, RowKind::FinalRest);
            }
        }
        cones.push(SupportedConeT::ZeroConeT(r.b.len()));
        if let Some(d) = delta {
            let start = r.b.len();
            for t in 1..=lay.horizon {
                for a in 0..3 {
                    let cb = bar[lay.c(t) + a];
                    r.push(&[(lay.c(t) + a, 1.0)], cb + d, RowKind::Trust(t));
                    r.push(&[(lay.c(t) + a, -1.0)], d - cb, RowKind::Trust(t));
                }
            }
            cones.push(SupportedConeT::NonnegativeConeT(r.b.len() - start));
        }
        for t in 0..lay.horizon {
            for (s, &o) in self.plan.active(t).iter().zip(&lay.force[t]) {
                // (μ f_z, f_x, f_y) in the second-order cone.
                r.push(&[(o + 2, -mu)], 0.0, RowKind::Cone(t));
                r.push(&[(o, -1.0)], 0.0, RowKind::Cone(t));
                r.push(&[(o + 1, -1.0)], 0.0, RowKind::Cone(t));
                cones.push(SupportedConeT::SecondOrderConeT(3));
                if let Some(reach) = self.max_reach {
                    // (r, c_t − pᵢ) in the second-order cone.
                    let p = self.plan.stances()[*s].position;
                    r.push(&[], reach, RowKind::Reach(t));
                    for a in 0..3 {
                        r.push(&[(lay.c(t) + a, -1.0)], -p[a], RowKind::Reach(t));
                    }
                    cones.push(SupportedConeT::SecondOrderConeT(4));
                }
            }
        }
        let mrows = r.b.len();
        Qp {
            p: csc(n, n, pt),
            q,
            a: csc(mrows, n, r.at),
            b: r.b,
            cones,
            rows: r.kinds,
            dyn_row0,
        }
    }

    /// The initial linearisation point: the CoM on its reference line, each
    /// force its share of the weight, the momenta of the line.
    fn guess(&self, lay: &Layout, r: &References) -> Vec<f64> {
        let mut x = vec![0.0; lay.n];
        for t in 0..=lay.horizon {
            x[lay.c(t)..lay.c(t) + 3].copy_from_slice(&r.com[t]);
            x[lay.l(t)..lay.l(t) + 3].copy_from_slice(&r.lmom[t]);
        }
        for t in 0..lay.horizon {
            let fr = self.force_ref(t);
            for &o in &lay.force[t] {
                x[o..o + 3].copy_from_slice(&fr);
            }
        }
        x
    }

    /// Plans (see the module documentation).
    ///
    /// # Errors
    /// [`PlanError::Input`] for bad numbers, [`PlanError::Infeasible`] with
    /// the knots of the infeasibility certificate, [`PlanError::Solver`] when
    /// clarabel fails otherwise, [`PlanError::NotConverged`] when the SCP
    /// stops short of its tolerances.
    pub fn solve(&self) -> Result<CentroidalPlan, PlanError> {
        self.validate()?;
        self.check_reach()?;
        let lay = Layout::new(&self.plan);
        let s = &self.settings;
        let refs = self.references();
        let mut bar = self.guess(&lay, &refs);
        let mut rho = 1.0f64;
        let mut delta: Option<f64> = None;
        let mut iterations = Vec::new();
        let l1 = |d: &[f64]| d.iter().map(|v| v.abs()).sum::<f64>();
        let dmax = |d: &[f64]| d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The accepted iterate's cost, ℓ1 and largest defect.
        let (mut cost_bar, mut l1_bar, mut defect_bar) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for _ in 0..s.max_iter {
            let qp = self.qp(&lay, &refs, &bar, delta);
            let (x, z, qp_iterations) = solve_qp(&qp, lay.horizon)?;
            // ρ above the multipliers of the linearised (angular-momentum) rows.
            for t in 0..lay.horizon {
                for a in 0..3 {
                    rho = rho.max(1.5 * z[qp.dyn_row0 + 9 * t + 6 + a].abs());
                }
            }
            let d = self.defects(&lay, &x);
            let cost = self.cost(&lay, &refs, &x);
            let merit = cost + rho * l1(&d);
            let step = (0..=lay.horizon)
                .map(|t| norm_inf3(sub(get3(&x, lay.c(t)), get3(&bar, lay.c(t)))))
                .fold(0.0, f64::max);
            let used = delta.unwrap_or(f64::INFINITY);
            let accepted = match delta {
                None => true,
                Some(dl) => {
                    let phi_bar = cost_bar + rho * l1_bar;
                    let predicted = phi_bar - cost;
                    let actual = phi_bar - merit;
                    let ratio = if predicted > 0.0 { actual / predicted } else { 0.0 };
                    let ok = ratio >= 0.1 || (predicted.abs() <= 1e-12 * (1.0 + cost.abs()) && actual >= 0.0);
                    delta = Some(if ratio > 0.75 && step >= 0.5 * dl {
                        2.0 * dl
                    } else if ratio < 0.25 {
                        0.5 * dl
                    } else {
                        dl
                    });
                    ok
                }
            };
            iterations.push(ScpIteration {
                cost,
                merit,
                defect: dmax(&d),
                step,
                trust_region: used,
                accepted,
                qp_iterations,
            });
            if accepted {
                bar = x;
                (cost_bar, l1_bar, defect_bar) = (cost, l1(&d), dmax(&d));
                if delta.is_none() {
                    delta = Some(s.trust_region);
                } else if defect_bar <= s.defect_tol && step <= s.step_tol {
                    return Ok(self.finish(&lay, &refs, &bar, defect_bar, iterations));
                }
            }
            if delta.is_some_and(|dl| dl < s.min_trust_region) {
                break;
            }
        }
        if defect_bar <= s.defect_tol {
            return Ok(self.finish(&lay, &refs, &bar, defect_bar, iterations));
        }
        Err(PlanError::NotConverged {
            iterations: iterations.len(),
            defect: defect_bar,
        })
    }

    /// The exact rollout of the iterate's forces, projected onto their cones.
    fn finish(
        &self,
        lay: &Layout,
        refs: &References,
        x: &[f64],
        scp_defect: f64,
        iterations: Vec<ScpIteration>,
    ) -> CentroidalPlan {
        let (m, dt, mu) = (self.mass, self.plan.dt(), self.friction);
        let nf = self.plan.feet().len();
        let n = lay.horizon;
        let mut forces = vec![vec![[0.0; 3]; nf]; n];
        let mut y = x.to_vec();
        for t in 0..n {
            for (s, &o) in self.plan.active(t).iter().zip(&lay.force[t]) {
                let f = project_cone(get3(x, o), mu);
                forces[t][self.plan.stances()[*s].foot] = f;
                y[o..o + 3].copy_from_slice(&f);
            }
        }
        let mut com = vec![self.com0];
        let mut lmom = vec![self.lmom0];
        let mut amom = vec![self.amom0];
        for t in 0..n {
            let (c, l, k) = (com[t], lmom[t], amom[t]);
            let mut f = [0.0; 3];
            let mut tau = [0.0; 3];
            for s in self.plan.active(t) {
                let st = &self.plan.stances()[*s];
                let fi = forces[t][st.foot];
                let ti = cross(sub(st.position, c), fi);
                for a in 0..3 {
                    f[a] += fi[a];
                    tau[a] += ti[a];
                }
            }
            let l1 = [0, 1, 2].map(|a| l[a] + dt * (m * self.gravity[a] + f[a]));
            let c1 = [0, 1, 2].map(|a| c[a] + dt * l1[a] / m);
            let k1 = [0, 1, 2].map(|a| k[a] + dt * tau[a]);
            com.push(c1);
            lmom.push(l1);
            amom.push(k1);
        }
        let mut rollout_change = 0.0f64;
        for t in 0..=n {
            rollout_change = rollout_change.max(norm_inf3(sub(com[t], get3(x, lay.c(t)))));
            y[lay.c(t)..lay.c(t) + 3].copy_from_slice(&com[t]);
            y[lay.l(t)..lay.l(t) + 3].copy_from_slice(&lmom[t]);
            y[lay.k(t)..lay.k(t) + 3].copy_from_slice(&amom[t]);
        }
        CentroidalPlan {
            cost: self.cost(lay, refs, &y),
            com,
            lmom,
            amom,
            forces,
            scp_defect,
            rollout_change,
            iterations,
        }
    }
}

/// `f` moved onto the friction cone `‖(f_x, f_y)‖ ≤ μ f_z`: the Euclidean
/// projection in the coordinates `(μ f_z, f_x, f_y)` (`f` unchanged when
/// inside; the QP's solutions are outside by its tolerance at most).
fn project_cone(f: [f64; 3], mu: f64) -> [f64; 3] {
    let t = (f[0] * f[0] + f[1] * f[1]).sqrt();
    if t <= mu * f[2] {
        return f;
    }
    // The cone (μ f_z ≥ ‖f_t‖) in the coordinates (s, u) = (μ f_z, f_t).
    let s = mu * f[2];
    if t <= -s {
        return [0.0; 3];
    }
    let a = 0.5 * (s + t); // the projection's s = ‖u‖ = a
    let scale = a / t;
    [f[0] * scale, f[1] * scale, a / mu]
}

/// Solves one QP; the solution, the multipliers and clarabel's iterations.
fn solve_qp(qp: &Qp, horizon: usize) -> Result<(Vec<f64>, Vec<f64>, u32), PlanError> {
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        max_iter: 200,
        max_threads: 1,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&qp.p, &qp.q, &qp.a, &qp.b, &qp.cones, settings)
        .map_err(|e| PlanError::Solver(format!("clarabel refused the problem: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok((sol.x.clone(), sol.z.clone(), sol.iterations)),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            // The certificate's inequality and cone rows name the
            // constraints in conflict (the dynamics rows, equalities, carry
            // it along the horizon); without any, its equality rows.
            let zmax = sol.z.iter().fold(0.0f64, |m, z| m.max(z.abs()));
            let in_cert: Vec<RowKind> = sol
                .z
                .iter()
                .zip(&qp.rows)
                .filter(|(z, _)| z.abs() > 1e-6 * zmax)
                .map(|(_, r)| *r)
                .collect();
            let conic = |r: &RowKind| matches!(r, RowKind::Trust(_) | RowKind::Cone(_) | RowKind::Reach(_));
            let cmax = sol
                .z
                .iter()
                .zip(&qp.rows)
                .filter(|(_, r)| conic(r))
                .fold(0.0f64, |m, (z, _)| m.max(z.abs()));
            // Interior-point certificates are dense: the knots whose cone
            // rows carry at least a tenth of the largest weight.
            let mut knots: Vec<usize> = if cmax > 1e-6 * zmax {
                sol.z
                    .iter()
                    .zip(&qp.rows)
                    .filter(|(z, r)| conic(r) && z.abs() >= 0.1 * cmax)
                    .map(|(_, r)| r.knot(horizon))
                    .collect()
            } else {
                in_cert.iter().map(|r| r.knot(horizon)).collect()
            };
            knots.sort_unstable();
            knots.dedup();
            Err(PlanError::Infeasible { knots })
        }
        other => Err(PlanError::Solver(format!("clarabel stopped with {other:?}"))),
    }
}
