//! The `solver.noise` section of a problem file, built against the problem:
//! the risk-sensitive solver's uncertainty ([`crate::noise::Noise`]) as far
//! as it is known before solving.
//!
//! The process noise `Ω`, the full-state measurement noise `Γ_fs` and the
//! initial covariance `P₀` are fixed by the file. A contact-uncertainty
//! model (paper §IV, [`crate::noise::contact`]) also needs the nominal
//! states, where the swing foot's Jacobians are evaluated: its schedule of
//! stance and swing frames is built from the problem's phases (a swing
//! phase's frames from its apex until `after_touchdown` knots past the
//! planned touchdown, [`landing_window`]), and [`ProblemNoise::noise`] makes
//! the measurements along a trajectory. The build checks every length
//! against the problem and evaluates the model once at the initial guess,
//! so that a file that builds yields a noise at any regular state. With
//! `recursion: ral2021` it also checks there that the measurement is the
//! full state (an identity Jacobian), which that recursion needs.

use std::sync::Arc;

use super::phases::PhaseSummary;
use super::robot::state_parts;
use super::source::{Source, SpecError};
use super::spec::{
    ContactNoiseKind, FormSpec, MeasurementSpec, NoiseSpec, Recursion, SolverSpec, Variances, WarmStart,
};
use super::tree::{At, Node};
use crate::multibody::Model;
use crate::noise::{
    landing_window, Channel, ContactModel, ContactNoise, ContactNoiseError, FootVariances, KnotContacts, Measurement,
    MeasurementForm, Noise,
};
use crate::problem::{ShootingProblem, Trajectory};
use crate::solver::{Fddp, OnBreakdown, SolveReport, Solver, SolverError, SolverOptions};

/// The uncertainty of a problem file (`solver.noise`), built against the
/// problem (see the module documentation).
#[derive(Clone)]
pub struct ProblemNoise {
    sigma: Option<f64>,
    warm_start: WarmStart,
    recursion: Recursion,
    on_breakdown: OnBreakdown,
    horizon: usize,
    process: Channel,
    measurement: Option<MeasurementNoise>,
    initial: Channel,
    /// How the file describes it, for `crocus check`.
    summary: String,
}

#[derive(Clone)]
struct MeasurementNoise {
    form: MeasurementForm,
    full_state: Channel,
    /// `jacobian:` with its `covariance:` (instead of the full state).
    explicit: Option<Measurement>,
    contact: Option<ContactPart>,
}

#[derive(Clone)]
struct ContactPart {
    noise: ContactNoise,
    schedule: Vec<KnotContacts>,
    model: Arc<Model>,
}

impl ProblemNoise {
    /// The file's σ (`None`: not given; the command line may give it).
    pub fn sigma(&self) -> Option<f64> {
        self.sigma
    }

    /// How the risk-sensitive solver starts.
    pub fn warm_start(&self) -> WarmStart {
        self.warm_start
    }

    /// The recursion of the risk-sensitive solver (the file's `solver.recursion`).
    pub fn recursion(&self) -> Recursion {
        self.recursion
    }

    /// What the `ral2021` recursion does at its regularisation cap (the
    /// file's `solver.on_breakdown`).
    pub fn on_breakdown(&self) -> OnBreakdown {
        self.on_breakdown
    }

    /// The measurement form (`None`: the state is measured exactly).
    pub fn form(&self) -> Option<MeasurementForm> {
        self.measurement.as_ref().map(|m| m.form)
    }

    /// The contact-uncertainty model, if the file gives one other than `uniform`.
    pub fn contact_model(&self) -> Option<ContactModel> {
        self.contact().map(|c| c.noise.model())
    }

    /// The frames of each running knot for the contact model: `swing` those
    /// whose uncertainty is on, `stance` the feet it must not move.
    pub fn schedule(&self) -> Option<&[KnotContacts]> {
        self.contact().map(|c| c.schedule.as_slice())
    }

    fn contact(&self) -> Option<&ContactPart> {
        self.measurement.as_ref().and_then(|m| m.contact.as_ref())
    }

    /// The noise along the nominal states `xs` (one per running knot at
    /// least; a terminal state is ignored): the contact model's
    /// measurements are evaluated there, the rest does not depend on them.
    pub fn noise(&self, xs: &[Vec<f64>]) -> Result<Noise, ContactNoiseError> {
        let measurement = match &self.measurement {
            None => None,
            Some(m) => {
                let ms = match &m.contact {
                    None => match &m.explicit {
                        Some(e) => vec![e.clone(); self.horizon],
                        None => vec![Measurement::full_state(m.full_state.clone()); self.horizon],
                    },
                    Some(c) => {
                        if xs.len() < self.horizon {
                            return Err(ContactNoiseError::Length {
                                what: "states xs (one per running knot)".into(),
                                got: xs.len(),
                                expected: self.horizon,
                            });
                        }
                        c.noise.measurements(&c.model, &xs[..self.horizon], &c.schedule)?
                    }
                };
                Some((m.form, ms))
            }
        };
        Ok(Noise {
            process: vec![self.process.clone(); self.horizon],
            measurement,
            initial: self.initial.clone(),
        })
    }

    /// The risk-sensitive solver of this noise built at the start trajectory
    /// `xs` (the contact-uncertainty measurements depend on it), with the
    /// sensitivity `sigma`, and the file's recursion and breakdown rule
    /// unless `recursion` or `on_breakdown` override them. `crocus solve`
    /// and the Python package build it this way.
    pub fn choice(
        &self,
        xs: &[Vec<f64>],
        sigma: f64,
        recursion: Option<Recursion>,
        on_breakdown: Option<OnBreakdown>,
    ) -> Result<crate::solver::SolverChoice, ContactNoiseError> {
        Ok(crate::solver::SolverChoice::RiskSensitive {
            noise: self.noise(xs)?,
            sigma,
            recursion: risk_recursion(recursion.unwrap_or(self.recursion)),
            on_breakdown: on_breakdown.unwrap_or(self.on_breakdown),
        })
    }

    /// The start of the risk-sensitive solve that the file asks for
    /// (`solver.warm_start`). With `fddp` (the paper's protocol) an FDDP
    /// solver with `options` on `problem` is handed to `run`, which solves it
    /// (from the guess, with whatever progress output the caller wants) and
    /// the start is FDDP's solution; with `none` it is `guess` (the
    /// problem's zero trajectory if `None`), not feasible. `crocus solve`
    /// and the Python package start this way.
    pub fn start(
        &self,
        problem: ShootingProblem,
        options: &SolverOptions,
        guess: Option<Trajectory>,
        run: impl FnOnce(&mut Fddp) -> Result<SolveReport, SolverError>,
    ) -> Result<RiskStart, SolverError> {
        match self.warm_start {
            WarmStart::Fddp => {
                let mut f = Fddp::with_options(problem, options.clone());
                let report = run(&mut f)?;
                let (xs, us) = (f.xs().to_vec(), f.us().to_vec());
                Ok(RiskStart {
                    problem: f.into_problem(),
                    xs,
                    us,
                    is_feasible: report.is_feasible,
                })
            }
            WarmStart::None => {
                let (xs, us) = guess.unwrap_or_else(|| problem.zero_trajectory());
                Ok(RiskStart {
                    problem,
                    xs,
                    us,
                    is_feasible: false,
                })
            }
        }
    }

    /// A description of the noise, as `crocus check` prints it.
    pub fn summary(&self) -> &str {
        &self.summary
    }
}

/// Where a risk-sensitive solve starts ([`ProblemNoise::start`]): the
/// problem back, and the trajectory `(xs, us)` with its feasibility.
pub struct RiskStart {
    pub problem: ShootingProblem,
    pub xs: Vec<Vec<f64>>,
    pub us: Vec<Vec<f64>>,
    pub is_feasible: bool,
}

fn measurement_form(f: FormSpec) -> MeasurementForm {
    match f {
        FormSpec::Predictor => MeasurementForm::Predictor,
        FormSpec::Filtered => MeasurementForm::Filtered,
    }
}

fn form_word(f: MeasurementForm) -> &'static str {
    match f {
        MeasurementForm::Predictor => "predictor",
        MeasurementForm::Filtered => "filtered",
    }
}

/// A short form of variances for summaries: `1e-6·I`, `diag(36)`, …
fn describe(v: &Variances) -> String {
    match v {
        Variances::Scalar(x) => format!("{x:e}·I"),
        Variances::List(l) => format!("diag of {} variances", l.len()),
        Variances::Matrix(m) => format!("a {}×{} covariance", m.len(), m.first().map_or(0, Vec::len)),
        Variances::Groups(g) => {
            let parts: Vec<String> = g
                .iter()
                .map(|(n, v)| match v.value.as_slice() {
                    [x] => format!("{} {x:e}", n.value),
                    l => format!("{} ({} values)", n.value, l.len()),
                })
                .collect();
            format!("{{{}}}", parts.join(", "))
        }
    }
}

/// What a `solver.noise` section is built against, kept apart from the
/// file's build: the robot and phases (for the contact-uncertainty models),
/// the sizes, the states of the initial guess, and the solver settings (σ,
/// warm start, recursion). The Python package builds a noise given as a
/// dict (`RiskSensitive(noise=…)`) this way, with the file's rules and
/// messages.
#[derive(Clone)]
pub struct NoiseTarget {
    pub(crate) model: Option<Arc<Model>>,
    pub(crate) phases: Vec<PhaseSummary>,
    pub(crate) horizon: usize,
    pub(crate) ndx: usize,
    pub(crate) guess: Vec<Vec<f64>>,
    pub(crate) solver: SolverSpec,
}

impl NoiseTarget {
    /// A problem of `horizon` knots in a tangent space of dimension `ndx`
    /// without a robot (its knots built elsewhere), the solver's settings
    /// the defaults; `guess` the states of its initial guess.
    pub fn plain(horizon: usize, ndx: usize, guess: Vec<Vec<f64>>) -> Self {
        Self {
            model: None,
            phases: Vec::new(),
            horizon,
            ndx,
            guess,
            solver: SolverSpec::default(),
        }
    }

    /// The noise of the section `noise` (a `solver.noise` mapping), built
    /// against this problem; errors name `label` as their file.
    pub fn build(&self, noise: &Node, label: &str) -> Result<ProblemNoise, SpecError> {
        let src = Source::from_text(label, "");
        let mut solver = self.solver.clone();
        solver.noise = Some(NoiseSpec::from_tree(noise, "noise").map_err(|e| src.tree_error(e))?);
        let cx = Context {
            src: &src,
            model: self.model.as_ref(),
            phases: &self.phases,
            horizon: self.horizon,
            ndx: self.ndx,
            guess: &self.guess,
        };
        Ok(build(&solver, &cx)?.unwrap_or_else(|| unreachable!("the section is given")))
    }
}

/// What [`build`] works with.
pub(crate) struct Context<'a> {
    pub src: &'a Source,
    pub model: Option<&'a Arc<Model>>,
    pub phases: &'a [PhaseSummary],
    pub horizon: usize,
    pub ndx: usize,
    /// The states of the initial guess (running knots at least).
    pub guess: &'a [Vec<f64>],
}

impl Context<'_> {
    /// The channel of variances `v` on the `ndx` tangent coordinates.
    fn channel(&self, name: &str, v: &At<Variances>, what: &str) -> Result<Channel, SpecError> {
        self.channel_of(name, v, what, None)
    }

    /// [`Self::channel`] of `ny` measured rows (`Some(ny)`: the covariance
    /// of a `jacobian` measurement), or of the `ndx` tangent coordinates.
    fn channel_of(&self, name: &str, v: &At<Variances>, what: &str, rows: Option<usize>) -> Result<Channel, SpecError> {
        let ndx = rows.unwrap_or(self.ndx);
        let coordinates = match rows {
            Some(ny) => format!("the measurement has {ny} coordinates"),
            None => format!("the state has ndx = {ndx} tangent coordinates"),
        };
        let list = match &v.value {
            Variances::Scalar(x) => vec![*x; ndx],
            Variances::List(l) if l.len() == ndx => l.clone(),
            Variances::List(l) => {
                return Err(self.src.error_at(
                    v.pos,
                    format!(
                        "{what}: {} variances, but {coordinates}; \
                         give one number (the same on each) or {ndx}",
                        l.len()
                    ),
                ))
            }
            Variances::Matrix(m) => {
                if m.len() != ndx || m.iter().any(|r| r.len() != ndx) {
                    return Err(self.src.error_at(
                        v.pos,
                        format!(
                            "{what}: a {}×{} matrix, but {coordinates}: give {ndx}×{ndx}",
                            m.len(),
                            m.first().map_or(0, Vec::len)
                        ),
                    ));
                }
                let c = crate::linalg::Mat::from_fn(ndx, ndx, |i, j| m[i][j]);
                if (0..ndx).any(|i| (0..i).any(|j| (c[(i, j)] - c[(j, i)]).abs() > 1e-12 * (1.0 + c[(i, j)].abs()))) {
                    return Err(self
                        .src
                        .error_at(v.pos, format!("{what}: a covariance must be symmetric")));
                }
                return Channel::covariance(name, &c).map_err(|e| self.src.error_at(v.pos, format!("{what}: {e}")));
            }
            Variances::Groups(_) if rows.is_some() => {
                return Err(self.src.error_at(
                    v.pos,
                    format!("{what}: variances by state part are for the state, not for measured rows"),
                ))
            }
            Variances::Groups(groups) => {
                let Some(model) = self.model else {
                    return Err(self.src.error_at(
                        v.pos,
                        format!("{what}: variances by state part need a `robot:` section"),
                    ));
                };
                let parts = state_parts(self.src, model, groups, what)?;
                let mut l = Vec::with_capacity(ndx);
                for (name, size) in parts {
                    match groups.iter().find(|(g, _)| g.value == name) {
                        None => l.extend(std::iter::repeat_n(0.0, size)),
                        Some((_, v)) => match v.value.len() {
                            1 => l.extend(std::iter::repeat_n(v.value[0], size)),
                            n if n == size => l.extend_from_slice(&v.value),
                            n => {
                                return Err(self.src.error_at(
                                    v.pos,
                                    format!(
                                        "{what}: '{name}' has {size} coordinates; give one variance or {size}, not {n}"
                                    ),
                                ))
                            }
                        },
                    }
                }
                if l.len() != ndx {
                    return Err(self.src.error_at(
                        v.pos,
                        format!(
                            "{what}: the state parts have {} coordinates, the knots' tangent ndx = {ndx}",
                            l.len()
                        ),
                    ));
                }
                l
            }
        };
        Channel::diagonal(name, &list).map_err(|e| self.src.error_at(v.pos, format!("{what}: {e}")))
    }

    /// The contact plan of the running knots ([`contact_plan`]).
    fn plan(&self, model: &Model) -> Vec<KnotContacts> {
        contact_plan(model, self.phases)
    }
}

/// The contact plan of the running knots of `phases` (as built): the
/// contact (or impact) frames and the swing frames of each; names the
/// model does not know are left out (the build has checked them).
pub fn contact_plan(model: &Model, phases: &[PhaseSummary]) -> Vec<KnotContacts> {
    let ids = |names: &[String]| -> Vec<usize> { names.iter().filter_map(|n| model.frame_id(n)).collect() };
    let mut plan = Vec::new();
    for ph in phases.iter().filter(|ph| ph.kind != "terminal") {
        let knot = KnotContacts {
            stance: ids(&ph.contacts),
            swing: ids(&ph.swing),
        };
        plan.extend(std::iter::repeat_n(knot, ph.knots));
    }
    plan
}

/// The noise of the solver section `spec` (`None` without `noise:`).
pub(crate) fn build(spec: &SolverSpec, cx: &Context<'_>) -> Result<Option<ProblemNoise>, SpecError> {
    let Some(n) = &spec.noise else { return Ok(None) };
    let src = cx.src;
    let process = cx.channel("Ω", &n.process, "solver.noise.process")?;
    let mut summary = format!("process Ω = {}", describe(&n.process.value));
    let initial = match &n.initial {
        Some(v) => {
            summary.push_str(&format!("; initial P₀ = {}", describe(&v.value)));
            cx.channel("P₀", v, "solver.noise.initial")?
        }
        None => Channel::none(cx.ndx),
    };
    let measurement = match &n.measurement {
        None => {
            summary.push_str("; the state is measured exactly (iterative LEQG)");
            None
        }
        Some(m @ MeasurementSpec { jacobian: Some(j), .. }) => {
            let what = "solver.noise.measurement.jacobian";
            let ny = j.value.len();
            if ny == 0 || j.value.iter().any(|r| r.len() != cx.ndx) {
                return Err(src.error_at(
                    j.pos,
                    format!(
                        "{what}: {ny}×{} rows, expected ny × ndx = ny × {} (at least one row)",
                        j.value.first().map_or(0, Vec::len),
                        cx.ndx
                    ),
                ));
            }
            let jac = crate::linalg::Mat::from_fn(ny, cx.ndx, |i, c| j.value[i][c]);
            let noise = cx.channel_of("Γ", &m.full_state, "solver.noise.measurement.covariance", Some(ny))?;
            let explicit =
                Measurement::new(jac, noise.clone()).map_err(|e| src.error_at(j.pos, format!("{what}: {e}")))?;
            let form = measurement_form(m.form.value);
            summary.push_str(&format!(
                "; measurement: {ny} rows y = F x + noise, {} form, Γ = {}",
                form_word(form),
                describe(&m.full_state.value)
            ));
            Some(MeasurementNoise {
                form,
                full_state: noise,
                explicit: Some(explicit),
                contact: None,
            })
        }
        Some(m) => {
            let full_state = cx.channel("Γ_fs", &m.full_state, "solver.noise.measurement.full_state")?;
            let form = measurement_form(m.form.value);
            summary.push_str(&format!(
                "; measurement: full state, {} form, Γ_fs = {}",
                form_word(form),
                describe(&m.full_state.value)
            ));
            let contact = match &m.contact {
                None => None,
                Some(c) if c.model.value == ContactNoiseKind::Uniform => {
                    summary.push_str(" (contact model `uniform`: Γ = Γ_fs)");
                    None
                }
                Some(c) => {
                    let what = "solver.noise.measurement.contact";
                    let Some(model) = cx.model else {
                        return Err(src.error_at(
                            c.model.pos,
                            format!("{what}.model: the contact-uncertainty models need a `robot:` section"),
                        ));
                    };
                    let plan = cx.plan(model);
                    if plan.len() != cx.horizon {
                        return Err(src.error_at(
                            c.model.pos,
                            format!(
                                "{what}: the phases describe {} running knots, the problem has {}",
                                plan.len(),
                                cx.horizon
                            ),
                        ));
                    }
                    if plan.iter().all(|k| k.swing.is_empty()) {
                        return Err(src.error_at(
                            c.model.pos,
                            format!(
                                "{what}.model: the contact models describe the uncertainty of a swing foot's \
                                 landing, but no phase of this problem swings a frame (`swing:`); use `uniform` \
                                 or remove `contact:`"
                            ),
                        ));
                    }
                    let value = |v: &Option<At<Vec<f64>>>, default: f64| -> [f64; 3] {
                        match v.as_ref().map(|v| v.value.as_slice()) {
                            Some([x, y, z]) => [*x, *y, *z],
                            Some([x, ..]) => [*x; 3],
                            _ => [default; 3],
                        }
                    };
                    let (p, v) = (value(&c.position, 5e-4), value(&c.velocity, 1e-4));
                    let (kind, contact_model) = match c.model.value {
                        ContactNoiseKind::SwingJoints => (
                            "swing_joints",
                            ContactModel::SwingJoints {
                                position: p[0],
                                velocity: v[0],
                            },
                        ),
                        ContactNoiseKind::Unconstrained => (
                            "unconstrained",
                            ContactModel::Unconstrained(FootVariances {
                                position: p,
                                velocity: v,
                            }),
                        ),
                        _ => (
                            "contact",
                            ContactModel::Contact(FootVariances {
                                position: p,
                                velocity: v,
                            }),
                        ),
                    };
                    let schedule = landing_window(&plan, c.after_touchdown.value);
                    let on: Vec<usize> = (0..schedule.len()).filter(|&t| !schedule[t].swing.is_empty()).collect();
                    summary.push_str(&format!(
                        " + contact model `{kind}` (position {:e}, velocity {:e}) on {} knots, from the apex to {} \
                         after touchdown",
                        p[0],
                        v[0],
                        on.len(),
                        c.after_touchdown.value
                    ));
                    Some(ContactPart {
                        noise: ContactNoise::new(full_state.clone(), contact_model),
                        schedule,
                        model: model.clone(),
                    })
                }
            };
            Some(MeasurementNoise {
                form,
                full_state,
                explicit: None,
                contact,
            })
        }
    };
    let warm_start = spec.warm_start.as_ref().map_or(WarmStart::Fddp, |w| w.value);
    let recursion = spec.recursion.as_ref().map_or(Recursion::Exact, |r| r.value);
    let on_breakdown = match spec.on_breakdown.as_ref().map(|b| b.value) {
        Some(super::spec::OnBreakdown::KeepLastGains) => OnBreakdown::KeepLastGains,
        _ => OnBreakdown::Fail,
    };
    let noise = ProblemNoise {
        sigma: spec.sigma.as_ref().map(|s| s.value),
        warm_start,
        recursion,
        on_breakdown,
        horizon: cx.horizon,
        process,
        measurement,
        initial,
        summary,
    };
    // Evaluate the contact model once, at the initial guess.
    if let (Some(c), Some(m)) = (n.measurement.as_ref().and_then(|m| m.contact.as_ref()), noise.contact()) {
        let xs = cx.guess;
        if xs.len() >= cx.horizon {
            m.noise
                .measurements(&m.model, &xs[..cx.horizon], &m.schedule)
                .map_err(|e| {
                    src.error_at(
                        c.model.pos,
                        format!("solver.noise.measurement.contact: at the initial guess, {e}"),
                    )
                })?;
        }
    }
    // The `ral2021` recursion measures the full state (an identity Jacobian):
    // what the measurement section writes, checked here at the initial guess.
    if let (Some(r), true) = (&spec.recursion, noise.measurement.is_some()) {
        if r.value == Recursion::Ral2021 && cx.guess.len() >= cx.horizon {
            if let Ok(n) = noise.noise(cx.guess) {
                full_state(&n, cx.ndx).map_err(|why| src.error_at(r.pos, format!("solver.recursion: {why}")))?;
            }
        }
    }
    Ok(Some(noise))
}

/// `Err`: why the measurement of `noise` is not the full state (an identity
/// `ndx × ndx` Jacobian at every knot), as the `ral2021` recursion needs.
fn full_state(noise: &Noise, ndx: usize) -> Result<(), String> {
    let Some((_, ms)) = &noise.measurement else {
        return Ok(());
    };
    for (t, m) in ms.iter().enumerate() {
        let j = &m.jacobian;
        let identity = j.nrows() == ndx
            && j.ncols() == ndx
            && (0..ndx).all(|c| (0..ndx).all(|r| j[(r, c)] == if r == c { 1.0 } else { 0.0 }));
        if !identity {
            return Err(format!(
                "`ral2021` needs the full state measured (an identity {ndx}×{ndx} Jacobian), but the measurement \
                 at knot {t} has a {}×{} Jacobian{}; use `recursion: exact`",
                j.nrows(),
                j.ncols(),
                if j.nrows() == ndx {
                    " that is not the identity"
                } else {
                    ""
                }
            ));
        }
    }
    Ok(())
}

/// The solver's recursion for a problem file's `recursion:` word.
pub fn risk_recursion(r: Recursion) -> crate::solver::RiskRecursion {
    match r {
        Recursion::Exact => crate::solver::RiskRecursion::Exact,
        Recursion::Ral2021 => crate::solver::RiskRecursion::Ral2021,
        Recursion::Whittle => crate::solver::RiskRecursion::Whittle,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{identity, zeros};

    /// The guard of `recursion: ral2021`: the full state (an identity
    /// Jacobian) passes, a partial or non-identity measurement is refused
    /// with its knot. No `measurement:` section writes one; the library
    /// refuses it too (`NoiseError::Unsupported`).
    #[test]
    fn ral2021_needs_the_full_state() {
        let n = 4;
        let noise = |jacobians: Vec<crate::linalg::Mat<f64>>| Noise {
            process: vec![Channel::isotropic("Ω", n, 1e-6).unwrap(); jacobians.len()],
            measurement: Some((
                MeasurementForm::Filtered,
                jacobians
                    .into_iter()
                    .map(|j| {
                        let ny = j.nrows();
                        Measurement::new(j, Channel::isotropic("Γ", ny, 1e-3).unwrap()).unwrap()
                    })
                    .collect(),
            )),
            initial: Channel::none(n),
        };
        assert!(full_state(&noise(vec![identity(n), identity(n)]), n).is_ok());
        let mut partial = zeros(2, n);
        partial[(0, 0)] = 1.0;
        partial[(1, 1)] = 1.0;
        let e = full_state(&noise(vec![identity(n), partial]), n).unwrap_err();
        assert!(e.contains("knot 1 has a 2×4 Jacobian;"), "{e}");
        let mut scaled = identity(n);
        scaled[(2, 2)] = 2.0;
        let e = full_state(&noise(vec![scaled]), n).unwrap_err();
        assert!(e.contains("knot 0 has a 4×4 Jacobian that is not the identity"), "{e}");
        let mut none = noise(vec![]);
        none.measurement = None;
        assert!(full_state(&none, n).is_ok());
    }
}
