//! From a [`Spec`] to a [`ShootingProblem`]: the robot is loaded, every
//! name and length is checked against it, the generated references are
//! computed knot by knot, and the knots are assembled.
//!
//! # Generated references
//!
//! Every frame that a phase puts in contact, swings or hits the ground with
//! has an *anchor*: its position at `x0`, moved by the swings that end on
//! it. The CoM has an anchor too (`com0:`). Within a phase of `n` knots,
//! at knot `k = 0 … n−1`:
//!
//! - a swinging frame's target is `a + s·σ(k) + h(k) e_z`, with `s` the
//!   phase's `step` (its z replaced by `land_z − a_z` when `land_z` is given),
//!   `h` the height profile and `σ(k)` the fraction of the step covered
//!   (`(k+1)/n`; eased for the cycloid); at the end of the phase `a ← a + s`;
//! - any other frame's target is its last target (the end of its last
//!   swing), or its anchor;
//! - `com: follow_feet` gives `c + (Σ_f s_f·(k+1)/n) / |F|` over the
//!   phase's contact and swing frames `F` (stance frames contribute zero),
//!   and the anchor then advances by `Σ_f s_f / |F|`; `ramp: d` gives
//!   `c + d·((k+1)/n)`, `offset: d` gives `c + d`, `anchor` gives `c`.
//!
//! These reproduce Crocoddyl's `SimpleQuadrupedalGaitProblem` bit for bit
//! when written as in `problems/solo12/` (see `tests/language/dsl_solo12.rs`).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector6};

use super::noise::ProblemNoise;
use super::phases::PhaseSummary;
use super::reference::{read_reference, Reference};
use super::registry::{ModelArgs, Registry};
use super::robot::{self, state_parts, Robot};
use super::source::{Source, SpecError};
use super::spec::{
    ActivationSpec, Bounds, Com0, ComSpec, ConstraintSpec, ConstraintSpecKind, ContactPhase, ContactSpec, ContactType,
    CostSpec, ForceFrame, FrameSel, ImpulsePhase, Init, Integrator, ModelPhase, OutputSpec, PhaseKind, PhaseSpec,
    Profile, ResidualSpec, SolverSpec, Spec, StateRef, SwingSpec, Weights,
};
use super::tree::{hint_or_list, At, Pos};
use crate::action::integrator::{Euler, Rk4};
use crate::action::multibody::{ContactFwdDynamics, ContactItem, ImpulseFwdDynamics};
use crate::multibody::algorithms::{center_of_mass, forward_kinematics, update_frame_placements};
use crate::multibody::contact::{Contact, ContactKind};
use crate::multibody::jacobians::ReferenceFrame;
use crate::multibody::{Data, Model};
use crate::pieces::activation::Activation;
use crate::pieces::actuation::Actuation;
use crate::pieces::constraint::{ConstraintKind, ConstraintSet};
use crate::pieces::cost::CostSum;
use crate::pieces::residual::{
    CentroidalMomentum, CoMPosition, ContactForce, Control, FramePlacement, FrameRotation, FrameTranslation,
    FrameVelocity, FrictionCone, FrictionConeResidual, ImpulseCoM, Residual, StateResidual, WrenchCone,
    WrenchConeResidual,
};
use crate::problem::{KnotModel, ShootingProblem};
use crate::spatial::{Motion, Se3};
use crate::state::{State, StateMultibody};

/// A problem built from a file: the shooting problem, how to solve it, and
/// a description of its phases.
pub struct Problem {
    /// The problem's name.
    pub name: String,
    /// Its description.
    pub description: Option<String>,
    /// The shooting problem.
    pub problem: ShootingProblem,
    /// The solver settings.
    pub solver: SolverSpec,
    /// The initial guess `(xs, us)` (`None`: the solver's cold start).
    pub guess: Option<Guess>,
    /// The output directory (resolved), if the file names one.
    pub output_dir: Option<PathBuf>,
    /// The output settings.
    pub output: OutputSpec,
    /// The phases as built (impulses inserted), in order.
    pub phases: Vec<PhaseSummary>,
    /// The robot model, for multibody problems.
    pub model: Option<Arc<Model>>,
    /// The risk-sensitive solver's uncertainty (`solver.noise`), if the file gives one.
    pub noise: Option<ProblemNoise>,
    /// Where the robot comes from (for multibody problems): what a viewer or
    /// a simulator needs to rebuild the model from a solution file.
    pub robot: Option<RobotSource>,
    /// The robot's URDF warnings (`file:line:column: message`; `robot.strict`
    /// refuses them).
    pub warnings: Vec<String>,
}

/// The robot description a problem was built on.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSource {
    /// The URDF file (as resolved from the problem file, made absolute when possible).
    pub urdf: PathBuf,
    /// Whether a free-flyer joint carries the root link.
    pub free_flyer: bool,
}

impl Problem {
    /// What its `solver.noise` section is built against, to build another
    /// noise for it ([`super::NoiseTarget::build`]).
    pub fn noise_target(&self) -> super::NoiseTarget {
        let guess = match &self.guess {
            Some((xs, _)) => xs.clone(),
            None => vec![self.problem.x0().to_vec(); self.problem.horizon()],
        };
        super::NoiseTarget {
            model: self.model.clone(),
            phases: self.phases.clone(),
            horizon: self.problem.horizon(),
            ndx: self.problem.ndx(),
            guess,
            solver: self.solver.clone(),
        }
    }

    /// The duration of each running knot (s; 0 at an impulse), from the
    /// phases: what a simulator needs to play a policy back in time.
    /// `None` if a phase is an action model given by name.
    pub fn knot_durations(&self) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(self.problem.horizon());
        for p in self.phases.iter().filter(|p| p.kind != "terminal") {
            out.extend(std::iter::repeat_n(p.dt?, p.knots));
        }
        (out.len() == self.problem.horizon()).then_some(out)
    }

    /// The contact plan of the running knots (stance and swing frames of
    /// each; an impulse knot has its frames in stance), for the contact
    /// noise models; `None` for a problem without a robot.
    pub fn contact_plan(&self) -> Option<Vec<crate::noise::contact::KnotContacts>> {
        let model = self.model.as_ref()?;
        Some(super::noise::contact_plan(model, &self.phases))
    }

    /// The first knot of the first impulse phase (the first planned touch-down), if any.
    pub fn first_touchdown(&self) -> Option<usize> {
        self.phases.iter().find(|ph| ph.kind == "impulse").map(|ph| ph.first)
    }

    /// The solver settings of the file: the chosen solver's defaults
    /// (Crocoddyl's) with `max_iter`, `threshold` and `reg_init` applied.
    pub fn solver_options(&self) -> crate::solver::SolverOptions {
        Self::options_for(&self.solver)
    }

    /// The constrained solver's settings of the file (`solver.feasibility`, `solver.qp`).
    pub fn sqp_settings(&self) -> crate::solver::SqpSettings {
        let mut s = crate::solver::SqpSettings::default();
        if let Some(f) = &self.solver.feasibility {
            s.th_feas = f.value;
        }
        if let Some(q) = &self.solver.qp {
            if let Some(t) = &q.tolerance {
                s.qp.tol_gap_abs = t.value;
                s.qp.tol_gap_rel = t.value;
                s.qp.tol_feas = t.value;
            }
            if let Some(m) = &q.max_iter {
                s.qp.max_iter = m.value.min(u32::MAX as usize) as u32;
            }
            s.qp.verbose = q.verbose;
        }
        s
    }

    /// The settings of `spec`: its solver's defaults (Crocoddyl's) with
    /// `max_iter`, `threshold` and `reg_init` applied.
    pub fn options_for(spec: &SolverSpec) -> crate::solver::SolverOptions {
        let mut o = match spec.kind.value {
            super::spec::SolverKind::BoxFddp => crate::solver::SolverOptions::box_fddp(),
            super::spec::SolverKind::Sqp => crate::solver::Sqp::default_options(),
            _ => crate::solver::SolverOptions::default(),
        };
        o.max_iter = spec.max_iter.value;
        if let Some(t) = &spec.threshold {
            o.th_stop = t.value;
        }
        if let Some(r) = &spec.reg_init {
            o.reg_init = Some(r.value);
        }
        o
    }
}

/// An initial guess: states (T + 1) and controls (T).
pub type Guess = crate::problem::Trajectory;

/// The solver of `kind` when it needs nothing but the problem (and, for
/// the constrained solver, `sqp`); `None` for the risk-sensitive solver,
/// which needs its noise ([`SolverChoice::RiskSensitive`](crate::solver::SolverChoice::RiskSensitive)).
pub fn plain_choice(
    kind: super::spec::SolverKind,
    sqp: crate::solver::SqpSettings,
) -> Option<crate::solver::SolverChoice> {
    use super::spec::SolverKind as K;
    use crate::solver::SolverChoice as C;
    match kind {
        K::Ddp => Some(C::Ddp),
        K::Fddp => Some(C::Fddp),
        K::BoxFddp => Some(C::BoxFddp),
        K::Sqp => Some(C::Sqp(sqp)),
        K::RiskSensitive => None,
    }
}

/// One knot as built, typed where the initial guess needs it.
#[derive(Clone)]
enum Built {
    /// Multibody knot with its active contacts.
    Contact(KnotModel, Vec<ContactItem>),
    /// Impulse knot.
    Impulse(KnotModel),
    /// A registered model's knot.
    Model(KnotModel),
}

impl Built {
    fn model(&self) -> &KnotModel {
        match self {
            Built::Contact(m, _) | Built::Impulse(m) | Built::Model(m) => m,
        }
    }
}

/// Builds the problem of `spec`, read from `src` (for paths and messages),
/// with the models of `registry`.
pub fn build(spec: &Spec, src: &Source, registry: &Registry) -> Result<Problem, SpecError> {
    let expanded = expand_schedules(spec, src)?;
    let spec = expanded.as_ref();
    let mut b = Builder::new(spec, src, registry)?;
    let mut running: Vec<Built> = Vec::new();
    let mut phases = Vec::new();
    let mut prev_contacts: Option<Vec<usize>> = None;
    // The first knot of each phase, for messages about knots.
    let mut starts: Vec<(usize, Pos, String)> = Vec::new();
    for (i, phase) in spec.phases.iter().enumerate() {
        let name = Names {
            label: phase
                .name
                .as_ref()
                .map_or_else(|| format!("phase {i}"), |n| n.value.clone()),
            path: format!("phases[{i}]"),
        };
        starts.push((running.len(), phase.pos, name.path.clone()));
        b.phase(phase, &name, false, &mut prev_contacts, &mut running, &mut phases)?;
    }
    let terminal = match &spec.terminal {
        Some(t) => {
            let mut knots = Vec::new();
            let name = Names {
                label: t
                    .name
                    .as_ref()
                    .map_or_else(|| "terminal".to_string(), |n| n.value.clone()),
                path: "terminal".to_string(),
            };
            starts.push((running.len(), t.pos, name.path.clone()));
            b.phase(t, &name, true, &mut prev_contacts, &mut running, &mut phases)?;
            std::mem::swap(&mut knots, &mut b.terminal_knot);
            knots
                .pop()
                .ok_or_else(|| src.error_at(t.pos, "the terminal phase built no knot"))?
        }
        None => running
            .last()
            .cloned()
            .ok_or_else(|| src.error_at(Pos::default(), "the problem has no knots"))?,
    };
    let x0 = b.x0.clone();
    // Every knot has the state space of x0 (nx) and of the first knot (ndx).
    let ndx = running.first().unwrap_or(&terminal).model().ndx();
    let mut knots = running.iter().chain([&terminal]).enumerate();
    if let Some((k, m)) = knots.find(|(_, k)| k.model().nx() != x0.len() || k.model().ndx() != ndx) {
        let m = m.model();
        let (_, pos, path) = starts
            .iter()
            .rev()
            .find(|(first, ..)| *first <= k)
            .unwrap_or(&starts[0]);
        return Err(if m.nx() != x0.len() && b.rc.is_some() {
            // x0 was checked against the robot: the phase is the odd one.
            src.error_at(
                *pos,
                format!(
                    "{path}: the model '{}' has nx = {}, but x0 (the robot's state) has {} entries; \
                     all knots share the state of x0",
                    m.name(),
                    m.nx(),
                    x0.len()
                ),
            )
        } else if m.nx() != x0.len() {
            src.error_at(
                spec.x0.pos,
                format!(
                    "x0 has {} entries, but the model '{}' of {path} has nx = {}",
                    x0.len(),
                    m.name(),
                    m.nx()
                ),
            )
        } else {
            src.error_at(
                *pos,
                format!(
                    "{path}: the model '{}' has a state of tangent dimension ndx = {}, the knots before it {ndx}; \
                     all knots share one state space",
                    m.name(),
                    m.ndx()
                ),
            )
        });
    }
    let mut pb = ShootingProblem::builder(x0.clone());
    for k in &running {
        pb = pb.running_knot(k.model());
    }
    let problem = pb
        .terminal_knot(terminal.model())
        .map_err(|e| src.error_at(Pos::default(), e.to_string()))?;
    let init = match &spec.solver.init {
        Some(i) => i.value,
        None if b.rc.is_some() => Init::QuasiStatic,
        None => Init::Cold,
    };
    let guess = match init {
        Init::Cold => None,
        Init::X0 | Init::QuasiStatic => {
            let xs = vec![x0.clone(); running.len() + 1];
            let mut us: Vec<Vec<f64>> = running.iter().map(|k| vec![0.0; k.model().nu()]).collect();
            if init == Init::QuasiStatic {
                if let Some(r) = b.rc.as_ref().map(|rc| &rc.robot) {
                    let contacts: Vec<Option<&[ContactItem]>> = running
                        .iter()
                        .map(|k| match k {
                            Built::Contact(_, c) => Some(c.as_slice()),
                            _ => None,
                        })
                        .collect();
                    let nu = b.nu();
                    let qs = crate::gait::quasi_static(&r.model, nu, &contacts, &x0);
                    for (t, k) in running.iter().enumerate() {
                        if matches!(k, Built::Contact(..)) {
                            us[t] = qs[t].clone();
                        }
                    }
                }
            }
            Some((xs, us))
        }
    };
    let name = match &spec.name {
        Some(n) => n.value.clone(),
        None => src
            .path()
            .file_stem()
            .map_or_else(|| "problem".to_string(), |s| s.to_string_lossy().into_owned()),
    };
    let model = b.rc.as_ref().map(|rc| rc.robot.model.clone());
    let warnings = b.rc.as_ref().map(|rc| rc.robot.warnings.clone()).unwrap_or_default();
    let guess_states = match &guess {
        Some((xs, _)) => xs.clone(),
        None => vec![x0.clone(); running.len()],
    };
    let noise = super::noise::build(
        &spec.solver,
        &super::noise::Context {
            src,
            model: model.as_ref(),
            phases: &phases,
            horizon: problem.horizon(),
            ndx: problem.ndx(),
            guess: &guess_states,
        },
    )?;
    Ok(Problem {
        name,
        description: spec.description.clone(),
        problem,
        solver: spec.solver.clone(),
        guess,
        output_dir: spec.output.dir.as_ref().map(|d| src.resolve(&d.value)),
        output: spec.output.clone(),
        phases,
        model,
        noise,
        robot: spec.robot.as_ref().map(|r| {
            let urdf = src.resolve(&r.urdf.value);
            RobotSource {
                urdf: std::fs::canonicalize(&urdf).unwrap_or(urdf),
                free_flyer: r.base == super::spec::Base::FreeFlyer,
            }
        }),
        warnings,
    })
}

/// How a phase is named: in the summary (its `name:`, or `phase N`) and in
/// messages (its key path: `phases[2]`, `terminal`, `impact`; phases are
/// counted after repetitions are unrolled, as in the schema's messages).
struct Names {
    label: String,
    path: String,
}

/// The robot-dependent context of the build and the generated references' state.
/// What the multibody knots of a problem with a robot are built from: all
/// of it or (without a `robot:` section) none of it.
struct RobotContext {
    robot: Robot,
    state: Arc<StateMultibody>,
    actuation: Actuation,
    /// Kinematics at `x0`.
    data0: Data,
}

struct Builder<'a> {
    spec: &'a Spec,
    src: &'a Source,
    registry: &'a Registry,
    rc: Option<RobotContext>,
    x0: Vec<f64>,
    anchors: HashMap<usize, Vector3<f64>>,
    targets: HashMap<usize, Vector3<f64>>,
    com: Option<Vector3<f64>>,
    knot: usize,
    terminal_knot: Vec<Built>,
    /// The planned references read so far, by path as written.
    trajectories: HashMap<String, Arc<Reference>>,
}

/// A frame's motion in one phase.
struct SwingPlan {
    frame: usize,
    step: Vector3<f64>,
    height: f64,
    profile: Profile,
}

impl<'a> Builder<'a> {
    fn new(spec: &'a Spec, src: &'a Source, registry: &'a Registry) -> Result<Self, SpecError> {
        let robot = spec.robot.as_ref().map(|r| robot::load(r, src)).transpose()?;
        let (rc, x0) = match robot {
            Some(r) => {
                let x0 = match &spec.x0.value {
                    StateRef::Trajectory(file) => {
                        let reference = load_reference(file, spec.x0.pos, src)?;
                        check_reference(&reference, &r.model, spec.x0.pos, src, "x0")?;
                        reference.state(0)
                    }
                    _ => r.state(&spec.x0, None, "x0", src)?,
                };
                let model = &r.model;
                let actuation = if model.joints.len() > 1 && model.joints[1].nv() == 6 && model.joints[1].nq() == 7 {
                    Actuation::floating_base(model).map_err(|e| src.error_at(Pos::default(), e.to_string()))?
                } else {
                    Actuation::full(model)
                };
                let mut d = Data::new(model);
                forward_kinematics(model, &mut d, &x0[..model.nq]);
                update_frame_placements(model, &mut d);
                let finite = |m: &Se3<f64>| m.translation.iter().chain(m.rotation.iter()).all(|v| v.is_finite());
                if !d.oMf.iter().all(finite) {
                    return Err(src.error_at(
                        spec.x0.pos,
                        "x0: the robot's kinematics at this state are not finite; are its numbers too large?",
                    ));
                }
                let state = Arc::new(StateMultibody::new(model.clone()));
                let rc = RobotContext {
                    robot: r,
                    state,
                    actuation,
                    data0: d,
                };
                (Some(rc), x0)
            }
            None => match &spec.x0.value {
                StateRef::Values(v) => (None, v.clone()),
                _ => {
                    return Err(src.error_at(
                        spec.x0.pos,
                        "x0: without a `robot:`, the initial state must be given as numbers",
                    ))
                }
            },
        };
        Ok(Self {
            spec,
            src,
            registry,
            rc,
            x0,
            anchors: HashMap::new(),
            targets: HashMap::new(),
            com: None,
            knot: 0,
            terminal_knot: Vec::new(),
            trajectories: HashMap::new(),
        })
    }

    fn err(&self, pos: Pos, message: impl Into<String>) -> SpecError {
        self.src.error_at(pos, message)
    }

    /// For `map_err`: an error `e` becomes "{what}: {e}" at `pos`.
    fn fail<'w, E: std::fmt::Display>(&self, pos: Pos, what: &'w str) -> impl Fn(E) -> SpecError + use<'a, 'w, E> {
        let src = self.src;
        move |e| src.error_at(pos, format!("{what}: {e}"))
    }

    fn robot(&self, pos: Pos, what: &str) -> Result<(&Robot, &Arc<StateMultibody>), SpecError> {
        match &self.rc {
            Some(rc) => Ok((&rc.robot, &rc.state)),
            None => Err(self.err(pos, format!("{what} needs a `robot:` section"))),
        }
    }

    /// The robot context of a multibody phase (whose robot was checked
    /// where the phase starts; an error, not a panic, if it is missing).
    fn rc(&self) -> Result<&RobotContext, SpecError> {
        self.rc
            .as_ref()
            .ok_or_else(|| self.err(Pos::default(), "a multibody phase needs a `robot:` section"))
    }

    fn model(&self) -> Result<&Model, SpecError> {
        Ok(&self.rc()?.robot.model)
    }

    /// The control dimension of the multibody knots (0 without a robot).
    fn nu(&self) -> usize {
        self.rc.as_ref().map_or(0, |rc| rc.actuation.nu())
    }

    /// The id of the frame `name`, or an error at it with a "did you mean".
    fn frame(&self, name: &At<String>, what: &str) -> Result<usize, SpecError> {
        let (r, _) = self.robot(name.pos, what)?;
        r.model.frame_id(&name.value).ok_or_else(|| {
            let known: Vec<&str> = r.model.frames.iter().map(|f| f.name.as_str()).collect();
            let hint = hint_or_list(&name.value, &known).replace("known keys", "frames");
            self.err(
                name.pos,
                format!("{what}: the robot has no frame named '{}'{hint}", name.value),
            )
        })
    }

    fn anchor(&mut self, f: usize) -> Result<Vector3<f64>, SpecError> {
        let at_x0 = self.rc()?.data0.oMf[f].translation;
        Ok(*self.anchors.entry(f).or_insert(at_x0))
    }

    fn target(&mut self, f: usize) -> Result<Vector3<f64>, SpecError> {
        match self.targets.get(&f) {
            Some(t) => Ok(*t),
            None => self.anchor(f),
        }
    }

    /// The CoM anchor, fixed at the first phase that needs it (`com0:`).
    fn com_anchor(&mut self, pos: Pos) -> Result<Vector3<f64>, SpecError> {
        if let Some(c) = self.com {
            return Ok(c);
        }
        let first_contacts: Vec<usize> = match self.spec.phases.first().map(|p| &p.kind) {
            Some(PhaseKind::Contact(c)) => c
                .contacts
                .iter()
                .map(|s| self.frame(&s.frame, "com0"))
                .collect::<Result<_, _>>()?,
            _ => Vec::new(),
        };
        let model = self.model()?.clone();
        let mut d = Data::new(&model);
        let com_x0 = center_of_mass(&model, &mut d, &self.x0[..model.nq]);
        let c = match &self.spec.com0.value {
            Com0::X0 => com_x0,
            Com0::Point(p) => Vector3::from(*p),
            Com0::OverFeet => {
                if first_contacts.is_empty() {
                    return Err(self.err(
                        self.spec.com0.pos.max(pos),
                        "com0: over_feet needs contacts in the first phase",
                    ));
                }
                let mut sum = Vector3::zeros();
                for &f in &first_contacts {
                    sum += self.anchor(f)?;
                }
                let mut c = sum / first_contacts.len() as f64;
                c.z = com_x0.z;
                c
            }
        };
        self.com = Some(c);
        Ok(c)
    }

    #[allow(clippy::too_many_arguments)]
    fn phase(
        &mut self,
        phase: &PhaseSpec,
        name: &Names,
        terminal: bool,
        prev_contacts: &mut Option<Vec<usize>>,
        running: &mut Vec<Built>,
        phases: &mut Vec<PhaseSummary>,
    ) -> Result<(), SpecError> {
        match &phase.kind {
            // `build` expands every schedule first (`expand_schedules`).
            PhaseKind::Schedule(_) => {
                return Err(self.err(phase.pos, format!("{}: a schedule phase was not expanded", name.path)))
            }
            PhaseKind::Model(m) => {
                let built = self.model_phase(m, terminal, &name.path)?;
                let n = if terminal {
                    1
                } else {
                    m.knots.as_ref().map_or(1, |k| k.value)
                };
                phases.push(PhaseSummary {
                    name: name.label.clone(),
                    kind: if terminal { "terminal" } else { "model" },
                    first: self.knot,
                    knots: n,
                    dt: None,
                    contacts: Vec::new(),
                    swing: Vec::new(),
                    costs: Vec::new(),
                    terms: Vec::new(),
                    constraints: Vec::new(),
                });
                self.push(Built::Model(built), n, terminal, running);
                *prev_contacts = None;
            }
            PhaseKind::Impulse(p) => {
                let mut frames: Vec<usize> = Vec::with_capacity(p.frames.len());
                for (i, f) in p.frames.iter().enumerate() {
                    frames.push(self.frame(f, &format!("{}.impulse[{i}]", name.path))?);
                }
                self.impulse(p, &frames, name, terminal, running, phases)?;
                *prev_contacts = Some(frames);
            }
            PhaseKind::Contact(c) => {
                self.robot(phase.pos, &format!("{}: a multibody phase", name.path))?;
                let mut contacts: Vec<usize> = Vec::with_capacity(c.contacts.len());
                for (i, s) in c.contacts.iter().enumerate() {
                    let what = format!("{}.contacts[{i}]", name.path);
                    let f = self.frame(&s.frame, &what)?;
                    if contacts.contains(&f) {
                        return Err(self.err(
                            s.frame.pos,
                            format!("{what}: the contact '{}' is listed twice", s.frame.value),
                        ));
                    }
                    contacts.push(f);
                }
                if let (Some(impact), Some(prev)) = (&self.spec.impact, prev_contacts.as_ref()) {
                    let landing: Vec<usize> = contacts.iter().copied().filter(|f| !prev.contains(f)).collect();
                    if !landing.is_empty() {
                        let p = ImpulsePhase {
                            frames: Vec::new(),
                            costs: impact.costs.clone(),
                            restitution: impact.restitution.clone(),
                            damping: impact.damping.clone(),
                        };
                        let impact = Names {
                            label: format!("impact before {}", name.label),
                            path: "impact".to_string(),
                        };
                        self.impulse(&p, &landing, &impact, false, running, phases)?;
                    }
                }
                self.contact_phase(c, &contacts, name, terminal, phase.pos, running, phases)?;
                *prev_contacts = Some(contacts);
            }
        }
        Ok(())
    }

    fn push(&mut self, k: Built, n: usize, terminal: bool, running: &mut Vec<Built>) {
        if terminal {
            self.terminal_knot.push(k);
        } else {
            for _ in 0..n {
                running.push(k.clone());
            }
            self.knot += n;
        }
    }

    fn model_phase(&self, m: &ModelPhase, terminal: bool, path: &str) -> Result<KnotModel, SpecError> {
        let Some(builder) = self.registry.get(&m.model.value) else {
            let names = self.registry.names();
            let hint = hint_or_list(&m.model.value, &names).replace("known keys", "registered models");
            return Err(self.err(
                m.model.pos,
                format!(
                    "{path}.model: no model named '{}'{hint} (a model written in Python is named after \
                     `crocus.register_model`, and the file loaded from Python)",
                    m.model.value
                ),
            ));
        };
        let args = ModelArgs {
            params: &m.params,
            terminal,
            name: &m.model.value,
        };
        builder(&args).map_err(|e| self.src.tree_error(e))
    }

    /// An impulse knot on `frames`: point or frame impulses as the file's
    /// `contact.type`, in its `contact.force_frame`.
    fn impulse(
        &mut self,
        p: &ImpulsePhase,
        frames: &[usize],
        name: &Names,
        terminal: bool,
        running: &mut Vec<Built>,
        phases: &mut Vec<PhaseSummary>,
    ) -> Result<(), SpecError> {
        let (_, state) = self.robot(Pos::default(), &format!("{}: an impulse", name.path))?;
        let state = state.clone();
        let nv = self.model()?.nv;
        let mut costs = CostSum::new(nv, 0);
        let defaults = &self.spec.contact;
        let dim = if defaults.kind == ContactType::Frame { 6 } else { 3 };
        let impulse_spec = ContactSpec {
            frame: At::new(String::new(), Pos::default()),
            kind: defaults.kind,
            gains: At::new([0.0, 0.0], defaults.gains.pos), // an impulse has no Baumgarte term
            force_frame: defaults.force_frame,
        };
        let ctx = Knot {
            path: &name.path,
            index: self.knot,
            contacts: frames,
            contact_dims: frames.iter().map(|_| dim).collect(),
            swing: &[],
            com: None,
            impulse: true,
        };
        let (names, terms) = self.add_costs(&mut costs, &p.costs, &ctx)?;
        let items = self.items(frames, &vec![Some(&impulse_spec); frames.len()], "impulse")?;
        let model = ImpulseFwdDynamics::new(state, items, costs, p.restitution.value, p.damping.value)
            .map_err(self.fail(p.restitution.pos, &name.path))?;
        let model_frames = &self.model()?.frames;
        phases.push(PhaseSummary {
            name: name.label.clone(),
            kind: if terminal { "terminal" } else { "impulse" },
            first: self.knot,
            knots: 1,
            dt: Some(0.0),
            contacts: frames.iter().map(|&f| model_frames[f].name.clone()).collect(),
            swing: Vec::new(),
            terms,
            costs: names,
            constraints: Vec::new(),
        });
        self.push(Built::Impulse(KnotModel::new(Arc::new(model))), 1, terminal, running);
        Ok(())
    }

    fn items(
        &self,
        frames: &[usize],
        specs: &[Option<&ContactSpec>],
        suffix: &str,
    ) -> Result<Vec<ContactItem>, SpecError> {
        let rc = self.rc()?;
        let (model, d) = (&rc.robot.model, &rc.data0);
        Ok(frames
            .iter()
            .zip(specs)
            .map(|(&f, s)| {
                let (kind, gains, ff) = match s {
                    Some(s) => (s.kind, Some(s.gains.value), s.force_frame),
                    None => (ContactType::Point, None, ForceFrame::LocalWorldAligned),
                };
                let kind = match kind {
                    ContactType::Point => ContactKind::Point3D,
                    ContactType::Frame => ContactKind::Frame6D,
                };
                let mut contact = Contact::new(f, kind);
                if let Some(g) = gains {
                    let mut reference = if kind == ContactKind::Frame6D {
                        d.oMf[f]
                    } else {
                        Se3::identity()
                    };
                    if kind == ContactKind::Frame6D || g[0] != 0.0 {
                        reference.translation = self.anchors.get(&f).copied().unwrap_or(d.oMf[f].translation);
                    }
                    contact = contact.with_baumgarte(g, reference);
                }
                ContactItem {
                    name: format!("{}_{suffix}", model.frames[f].name),
                    contact,
                    frame: match ff {
                        ForceFrame::Local => ReferenceFrame::Local,
                        _ => ReferenceFrame::LocalWorldAligned,
                    },
                }
            })
            .collect())
    }

    #[allow(clippy::too_many_arguments)]
    fn contact_phase(
        &mut self,
        c: &ContactPhase,
        contacts: &[usize],
        names: &Names,
        terminal: bool,
        pos: Pos,
        running: &mut Vec<Built>,
        phases: &mut Vec<PhaseSummary>,
    ) -> Result<(), SpecError> {
        let n = if terminal {
            1
        } else {
            c.knots.as_ref().map_or(1, |k| k.value)
        };
        let dt = match (&c.dt, &self.spec.dt) {
            (Some(d), _) | (None, Some(d)) => d.value,
            (None, None) => return Err(self.err(pos, format!("{}: no time step (`dt:`)", names.path))),
        };
        let path = names.path.as_str();
        // Swing plans.
        let mut plans: Vec<SwingPlan> = Vec::new();
        for s in &c.swing {
            for name in &s.frames {
                let f = self.frame(name, &format!("{path}.swing"))?;
                if contacts.contains(&f) {
                    return Err(self.err(
                        name.pos,
                        format!(
                            "{path}.swing: '{}' is also in the phase's contacts; a frame either stands or swings",
                            name.value
                        ),
                    ));
                }
                if plans.iter().any(|p| p.frame == f) {
                    return Err(self.err(name.pos, format!("{path}.swing: '{}' swings twice", name.value)));
                }
                let a = self.anchor(f)?;
                let mut step = Vector3::from(s.step.value);
                if let Some(z) = &s.land_z {
                    step.z = z.value - a.z;
                }
                plans.push(SwingPlan {
                    frame: f,
                    step,
                    height: s.height.value,
                    profile: s.profile,
                });
            }
        }
        let swing_frames: Vec<usize> = plans.iter().map(|p| p.frame).collect();
        let com_anchor = match &c.com {
            Some(_) => Some(self.com_anchor(pos)?),
            None => None,
        };
        let specs: Vec<Option<&ContactSpec>> = c.contacts.iter().map(Some).collect();
        let items = self.items(contacts, &specs, "contact")?;
        let dims: Vec<usize> = c
            .contacts
            .iter()
            .map(|s| if s.kind == ContactType::Frame { 6 } else { 3 })
            .collect();
        let tracks = c.costs.iter().any(|cost| {
            matches!(
                &cost.residual.value,
                ResidualSpec::State { reference: Some(r) } if matches!(r.value, StateRef::Trajectory(_))
            )
        });
        let moving = tracks || !plans.is_empty() || matches!(c.com.as_ref().map(|c| &c.value), Some(ComSpec::Ramp(_)));
        let knots_to_build = if moving { n } else { 1 };
        let feet = (contacts.len() + plans.len()).max(1) as f64;
        let mut built: Vec<Built> = Vec::with_capacity(knots_to_build);
        let mut cost_names = Vec::new();
        let mut cost_terms = Vec::new();
        let mut constraint_names = Vec::new();
        let mut last_targets: Vec<(usize, Vector3<f64>)> = Vec::new();
        for k in 0..knots_to_build {
            let kf = k as f64;
            let progress = (kf + 1.0) / n as f64;
            let mut swing_targets: Vec<(usize, Vector3<f64>)> = Vec::with_capacity(plans.len());
            let mut moved = Vector3::zeros();
            for p in &plans {
                let a = self.anchor(p.frame)?;
                let lin = p.step * along(p.profile, k, n);
                moved += lin;
                let z = height(p.profile, p.height, k, n);
                swing_targets.push((p.frame, a + Vector3::new(lin.x, lin.y, lin.z + z)));
            }
            let com = match (&c.com, com_anchor) {
                (Some(spec), Some(anchor)) => Some(match &spec.value {
                    ComSpec::FollowFeet => anchor + moved / feet,
                    ComSpec::Anchor => anchor,
                    ComSpec::Ramp(d) => Vector3::from(*d) * progress + anchor,
                    ComSpec::Offset(d) => anchor + Vector3::from(*d),
                    ComSpec::Point(p) => Vector3::from(*p),
                }),
                _ => None,
            };
            let ctx = Knot {
                path,
                index: self.knot + k,
                contacts,
                contact_dims: dims.clone(),
                swing: &swing_targets,
                com,
                impulse: false,
            };
            let (nv, nu) = (self.model()?.nv, self.nu());
            let mut costs = CostSum::new(nv, nu);
            let (names, terms) = self.add_costs(&mut costs, &c.costs, &ctx)?;
            let mut constraints = ConstraintSet::new(nv, nu);
            let cnames = self.add_constraints(&mut constraints, &c.constraints, &ctx)?;
            if k == 0 {
                cost_names = names;
                cost_terms = terms;
                constraint_names = cnames;
            }
            let dynamics = ContactFwdDynamics::new(
                self.rc()?.state.clone(),
                self.rc()?.actuation.clone(),
                items.clone(),
                costs,
                self.spec.contact.damping.value,
            )
            .and_then(|d| d.with_constraints(constraints))
            .map_err(self.fail(pos, path))?;
            let model = match self.spec.integrator {
                Integrator::Euler => KnotModel::new(Arc::new(Euler::new(dynamics, dt).map_err(self.fail(pos, path))?)),
                Integrator::Rk4 => KnotModel::new(Arc::new(Rk4::new(dynamics, dt).map_err(self.fail(pos, path))?)),
            };
            built.push(Built::Contact(model, items.clone()));
            last_targets = swing_targets;
        }
        let model_frames = &self.model()?.frames;
        phases.push(PhaseSummary {
            name: names.label.clone(),
            kind: if terminal { "terminal" } else { "contact" },
            first: self.knot,
            knots: n,
            dt: Some(dt),
            contacts: contacts.iter().map(|&f| model_frames[f].name.clone()).collect(),
            swing: swing_frames.iter().map(|&f| model_frames[f].name.clone()).collect(),
            terms: cost_terms,
            costs: cost_names,
            constraints: constraint_names,
        });
        if moving {
            for k in built {
                self.push(k, 1, terminal, running);
            }
        } else if let Some(k) = built.pop() {
            self.push(k, n, terminal, running);
        }
        // Advance the anchors, the targets and the CoM anchor.
        let mut total = Vector3::zeros();
        for p in &plans {
            let a = self.anchor(p.frame)?;
            self.anchors.insert(p.frame, a + p.step);
            total += p.step;
        }
        for (f, t) in last_targets {
            self.targets.insert(f, t);
        }
        if let (Some(spec), Some(anchor)) = (&c.com, com_anchor) {
            if spec.value == ComSpec::FollowFeet {
                self.com = Some(anchor + total / feet);
            }
        }
        Ok(())
    }

    /// Adds the terms of `specs` at knot `ctx` to `costs`; returns their
    /// names, and per entry of `specs` its name and number of terms.
    fn add_costs(&mut self, costs: &mut CostSum, specs: &[CostSpec], ctx: &Knot<'_>) -> Result<Terms, SpecError> {
        let mut names = Vec::new();
        let mut terms = Vec::new();
        for (j, c) in specs.iter().enumerate() {
            // Messages name the cost by its key path and its name (a cost of
            // the library is written elsewhere: the name finds it).
            let what = format!("{}.costs[{j}] ('{}')", ctx.path, c.name.value);
            // The frames, each with its term's name and where it is named.
            let frames = self.frames_of(frame_sel(&c.residual.value), &c.name.value, c.residual.pos, &what, ctx)?;
            terms.push((c.name.value.clone(), frames.len()));
            for (frame, name, at) in frames {
                let (residual, default_activation) = self.residual(c, frame, at, &what, ctx)?;
                let nr = residual.nr();
                let activation = match &c.activation {
                    Some(a) => self.activation(a, c, nr, &what)?,
                    None => match default_activation {
                        Some(a) => a,
                        None => Activation::Quad { nr },
                    },
                };
                costs
                    .add_boxed(&name, residual, activation, c.weight.value)
                    .map_err(self.fail(c.name.pos, &what))?;
                names.push(name);
            }
        }
        Ok((names, terms))
    }

    /// The frames a frame selection names at knot `ctx`, each with its
    /// term's name (`{frame}_{name}` for `for_each`) and where it is named;
    /// `[(None, name, pos)]` without a selection.
    fn frames_of(
        &self,
        sel: Option<&FrameSel>,
        name: &str,
        pos: Pos,
        what: &str,
        ctx: &Knot<'_>,
    ) -> Result<Vec<(Option<usize>, String, Pos)>, SpecError> {
        let frames = &self.model()?.frames;
        Ok(match sel {
            None => vec![(None, name.to_string(), pos)],
            Some(FrameSel::Named(f)) => vec![(Some(self.frame(f, what)?), name.to_string(), f.pos)],
            Some(FrameSel::EachContact) => ctx
                .contacts
                .iter()
                .map(|&f| (Some(f), format!("{}_{name}", frames[f].name), pos))
                .collect(),
            Some(FrameSel::EachSwing) => {
                if ctx.impulse {
                    return Err(self.err(
                        pos,
                        format!("{what}: `for_each: swing` in an impulse, which has no swinging frames"),
                    ));
                }
                ctx.swing
                    .iter()
                    .map(|&(f, _)| (Some(f), format!("{}_{name}", frames[f].name), pos))
                    .collect()
            }
        })
    }

    /// Adds the constraint blocks of `specs` at knot `ctx` to `set`; returns their names.
    fn add_constraints(
        &mut self,
        set: &mut ConstraintSet,
        specs: &[ConstraintSpec],
        ctx: &Knot<'_>,
    ) -> Result<Vec<String>, SpecError> {
        let mut names = Vec::new();
        let (nv, nu) = (self.model()?.nv, self.nu());
        for (j, c) in specs.iter().enumerate() {
            let what = format!("{}.constraints[{j}] ('{}')", ctx.path, c.name.value);
            let pos = c.kind.pos;
            let mut blocks: Vec<(String, Box<dyn Residual>, ConstraintKind, Pos)> = Vec::new();
            match &c.kind.value {
                ConstraintSpecKind::FrictionCone { frame, mu, min_normal } => {
                    // `frames_of` with a frame selection gives a frame for each entry.
                    let framed = self.frames_of(Some(frame), &c.name.value, pos, &what, ctx)?;
                    for (f, name, at) in framed.into_iter().filter_map(|(f, n, at)| Some((f?, n, at))) {
                        self.active(f, ctx, &what, at)?;
                        blocks.push((
                            name,
                            Box::new(ContactForce::new(f, vec![0.0; 3])),
                            ConstraintKind::friction_cone(mu.value, min_normal.value),
                            mu.pos,
                        ));
                    }
                }
                ConstraintSpecKind::ControlBounds { bounds } => {
                    if nu == 0 {
                        return Err(self.err(pos, format!("{what}: the robot has no actuated joints")));
                    }
                    let (lb, ub, at) = match bounds {
                        Some((l, u)) => {
                            let (l, u) = if l.value.len() == 1 && nu > 1 {
                                (vec![l.value[0]; nu], vec![u.value[0]; nu])
                            } else {
                                (l.value.clone(), u.value.clone())
                            };
                            if l.len() != nu {
                                return Err(self.err(
                                    bounds.as_ref().map_or(pos, |b| b.0.pos),
                                    format!(
                                        "{what}: {} bounds; expected one (for every control) or nu = {nu}",
                                        l.len()
                                    ),
                                ));
                            }
                            (l, u, bounds.as_ref().map_or(pos, |b| b.0.pos))
                        }
                        None => {
                            let e = self.model()?.effort_limit();
                            let e = &e[nv - nu..];
                            if let Some(k) = e.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                                return Err(self.err(
                                    pos,
                                    format!(
                                        "{what}: the URDF gives no positive effort limit for control {k} \
                                         ({}); give `limit:` or `lower:`/`upper:`",
                                        e[k]
                                    ),
                                ));
                            }
                            (e.iter().map(|v| -v).collect(), e.to_vec(), pos)
                        }
                    };
                    blocks.push((
                        c.name.value.clone(),
                        Box::new(Control::new(vec![0.0; nu])),
                        ConstraintKind::bounds(lb, ub),
                        at,
                    ));
                }
                ConstraintSpecKind::JointLimits { velocity } => {
                    let state: Arc<dyn State> = self.rc()?.state.clone();
                    let (lb, mut ub) = crate::gait::state_limits(self.model()?);
                    let mut lb = lb;
                    if !velocity {
                        for i in nv..2 * nv {
                            lb[i] = f64::NEG_INFINITY;
                            ub[i] = f64::INFINITY;
                        }
                    }
                    let r = StateResidual::new(state.clone(), state.zero()).map_err(self.fail(pos, &what))?;
                    blocks.push((c.name.value.clone(), Box::new(r), ConstraintKind::bounds(lb, ub), pos));
                }
                ConstraintSpecKind::Bounds { residual, .. } | ConstraintSpecKind::Equality { residual } => {
                    let cost = CostSpec {
                        name: c.name.clone(),
                        residual: residual.clone(),
                        activation: None,
                        weight: At::unplaced(1.0),
                    };
                    for (f, name, at) in
                        self.frames_of(frame_sel(&residual.value), &c.name.value, residual.pos, &what, ctx)?
                    {
                        let (r, _) = self.residual(&cost, f, at, &what, ctx)?;
                        let nr = r.nr();
                        let (kind, at) = match &c.kind.value {
                            ConstraintSpecKind::Bounds { lower, upper, .. } => {
                                if lower.value.len() != nr {
                                    return Err(self.err(
                                        lower.pos,
                                        format!(
                                            "{what}: {} bounds for a residual of dimension {nr}; give one per residual row",
                                            lower.value.len()
                                        ),
                                    ));
                                }
                                (
                                    ConstraintKind::bounds(lower.value.clone(), upper.value.clone()),
                                    lower.pos,
                                )
                            }
                            _ => (ConstraintKind::equality(vec![0.0; nr]), residual.pos),
                        };
                        blocks.push((name, r, kind, at));
                    }
                }
            }
            for (name, r, kind, at) in blocks {
                set.add_boxed(&name, r, kind).map_err(self.fail(at, &what))?;
                names.push(name);
            }
        }
        Ok(names)
    }

    /// The planned reference `file`, read once per problem.
    fn trajectory(&mut self, file: &str, pos: Pos, what: &str) -> Result<Arc<Reference>, SpecError> {
        if let Some(t) = self.trajectories.get(file) {
            return Ok(t.clone());
        }
        let t = load_reference(file, pos, self.src)?;
        check_reference(&t, self.model()?, pos, self.src, &format!("{what}: the reference"))?;
        let t = Arc::new(t);
        self.trajectories.insert(file.to_string(), t.clone());
        Ok(t)
    }

    fn residual(
        &mut self,
        c: &CostSpec,
        frame: Option<usize>,
        frame_pos: Pos,
        what: &str,
        ctx: &Knot<'_>,
    ) -> Result<(Box<dyn Residual>, Option<Activation>), SpecError> {
        let pos = c.residual.pos;
        let state: Arc<dyn State> = self.rc()?.state.clone();
        let nu = self.nu();
        let f = frame.unwrap_or(0);
        let data0 = &self.rc()?.data0;
        Ok(match &c.residual.value {
            ResidualSpec::State { reference } => {
                let r = &self.rc()?.robot;
                let xref = match reference {
                    None => self.x0.clone(),
                    Some(At {
                        value: StateRef::Trajectory(file),
                        pos,
                    }) => {
                        let t = self.trajectory(file, *pos, what)?;
                        if ctx.index >= t.q.len() {
                            return Err(self.err(
                                *pos,
                                format!(
                                    "{what}: knot {} is beyond the trajectory's {} knots (its states 0..={})",
                                    ctx.index,
                                    t.q.len() - 1,
                                    t.q.len() - 1
                                ),
                            ));
                        }
                        t.state(ctx.index)
                    }
                    Some(s) => r.state(s, Some(&self.x0), &format!("{what}: the reference"), self.src)?,
                };
                (
                    Box::new(StateResidual::new(state, xref).map_err(self.fail(pos, what))?),
                    None,
                )
            }
            ResidualSpec::Control { reference } => {
                if ctx.impulse {
                    return Err(self.err(pos, format!("{what}: an impulse knot has no control")));
                }
                let uref = match reference {
                    None => vec![0.0; nu],
                    Some(u) if u.value.len() == nu => u.value.clone(),
                    Some(u) => {
                        return Err(self.err(
                            u.pos,
                            format!(
                                "{what}: the reference has {} entries; expected nu = {nu}, one per actuated joint",
                                u.value.len()
                            ),
                        ))
                    }
                };
                (Box::new(Control::new(uref)), None)
            }
            ResidualSpec::FrameTranslation { reference, .. } => {
                let p = match reference {
                    Some(p) => Vector3::from(p.value),
                    None => match ctx.swing.iter().find(|(g, _)| *g == f) {
                        Some((_, t)) => *t,
                        None => self.target(f)?,
                    },
                };
                (Box::new(FrameTranslation::new(f, p)), None)
            }
            ResidualSpec::FramePlacement {
                reference,
                rotation: fixed_rotation,
                ..
            } => {
                let m = match reference {
                    Some(r) => {
                        let (t, q) = &r.value;
                        Se3::new(rotation(q), Vector3::from(*t))
                    }
                    // The translation as frame_translation's: the swing target, or the last one.
                    None => {
                        let r = fixed_rotation
                            .as_ref()
                            .map_or(data0.oMf[f].rotation, |q| rotation(&q.value));
                        let t = match ctx.swing.iter().find(|(g, _)| *g == f) {
                            Some((_, t)) => *t,
                            None => self.target(f)?,
                        };
                        Se3::new(r, t)
                    }
                };
                (Box::new(FramePlacement::new(f, m)), None)
            }
            ResidualSpec::FrameRotation { reference, .. } => {
                let r = match reference {
                    Some(q) => rotation(&q.value),
                    None => data0.oMf[f].rotation,
                };
                (Box::new(FrameRotation::new(f, r)), None)
            }
            ResidualSpec::FrameVelocity {
                reference,
                reference_frame,
                ..
            } => {
                let v = reference.as_ref().map_or([0.0; 6], |r| r.value);
                let m = Motion {
                    linear: Vector3::new(v[0], v[1], v[2]),
                    angular: Vector3::new(v[3], v[4], v[5]),
                };
                let rf = match reference_frame {
                    ForceFrame::Local => ReferenceFrame::Local,
                    ForceFrame::World => ReferenceFrame::World,
                    ForceFrame::LocalWorldAligned => ReferenceFrame::LocalWorldAligned,
                };
                (
                    Box::new(FrameVelocity::new(self.model()?, f, m, rf).map_err(self.fail(pos, what))?),
                    None,
                )
            }
            ResidualSpec::ComPosition { reference } => {
                let model = self.model()?;
                if (1..model.njoints()).all(|j| model.inertias[j].mass <= 0.0) {
                    return Err(self.err(
                        pos,
                        format!("{what}: the robot has no moving mass, so it has no centre of mass to follow"),
                    ));
                }
                let p = match (reference, ctx.com) {
                    (Some(p), _) => Vector3::from(p.value),
                    (None, Some(c)) => c,
                    (None, None) => {
                        return Err(self.err(
                            pos,
                            format!("{what}: no CoM reference: give `reference: [x, y, z]` or a `com:` in the phase"),
                        ))
                    }
                };
                (Box::new(CoMPosition::new(p)), None)
            }
            ResidualSpec::ContactForce { reference, .. } => {
                let k = self.active(f, ctx, what, frame_pos)?;
                let dim = ctx.contact_dims[k];
                let fref = match reference {
                    None => vec![0.0; dim],
                    Some(r) if r.value.len() == dim => r.value.clone(),
                    Some(r) => {
                        return Err(self.err(
                            r.pos,
                            format!(
                                "{what}: the reference has {} entries; the contact has {dim}",
                                r.value.len()
                            ),
                        ))
                    }
                };
                (Box::new(ContactForce::new(f, fref)), None)
            }
            ResidualSpec::FrictionCone {
                mu,
                facets,
                inner,
                normal_force,
                ..
            } => {
                self.active(f, ctx, what, frame_pos)?;
                let cone = FrictionCone::new(
                    &Matrix3::identity(),
                    mu.value,
                    facets.value,
                    *inner,
                    normal_force.value[0],
                    normal_force.value[1],
                )
                .map_err(self.fail(pos, what))?;
                let barrier = Activation::quadratic_barrier(&cone.lb, &cone.ub).map_err(self.fail(pos, what))?;
                (Box::new(FrictionConeResidual::new(f, &cone)), Some(barrier))
            }
            ResidualSpec::WrenchCone { .. } => {
                let k = self.active(f, ctx, what, frame_pos)?;
                if ctx.contact_dims[k] != 6 {
                    let name = &self.model()?.frames[f].name;
                    let fix = if ctx.impulse {
                        "impulses take the file's `contact.type`: make it `frame`, or use `friction_cone`"
                    } else {
                        "give the contact `type: frame`, or use `friction_cone`"
                    };
                    return Err(self.err(
                        frame_pos,
                        format!(
                            "{what}: the wrench cone needs a 6D contact, but '{name}' is a point (3D) {} here; {fix}",
                            if ctx.impulse { "impulse" } else { "contact" }
                        ),
                    ));
                }
                let cone = wrench_cone(&c.residual.value).map_err(self.fail(pos, what))?;
                let barrier = Activation::quadratic_barrier(&cone.lb, &cone.ub).map_err(self.fail(pos, what))?;
                (Box::new(WrenchConeResidual::new(f, &cone)), Some(barrier))
            }
            ResidualSpec::CentroidalMomentum { reference } => {
                let h = Vector6::from(reference.as_ref().map_or([0.0; 6], |r| r.value));
                (
                    Box::new(CentroidalMomentum::new(h).map_err(self.fail(pos, what))?),
                    None,
                )
            }
            ResidualSpec::ImpulseCom => {
                if !ctx.impulse {
                    return Err(self.err(pos, format!("{what}: impulse_com is for impulse phases")));
                }
                (Box::new(ImpulseCoM::new()), None)
            }
        })
    }

    /// The index of `f` among the knot's active contacts.
    fn active(&self, f: usize, ctx: &Knot<'_>, what: &str, pos: Pos) -> Result<usize, SpecError> {
        let frames = &self.model()?.frames;
        ctx.contacts.iter().position(|&g| g == f).ok_or_else(|| {
            let name = &frames[f].name;
            let active: Vec<&str> = ctx.contacts.iter().map(|&g| frames[g].name.as_str()).collect();
            self.err(
                pos,
                format!(
                    "{what}: '{name}' is not in contact in this phase (contacts: {})",
                    if active.is_empty() {
                        "none".to_string()
                    } else {
                        active.join(", ")
                    }
                ),
            )
        })
    }

    fn activation(&self, a: &At<ActivationSpec>, c: &CostSpec, nr: usize, what: &str) -> Result<Activation, SpecError> {
        let is_state = matches!(c.residual.value, ResidualSpec::State { .. });
        let weights = |w: &At<Weights>| -> Result<Vec<f64>, SpecError> {
            let v = match &w.value {
                Weights::List(v) => v.clone(),
                Weights::Groups(groups) => {
                    if !is_state {
                        return Err(self.err(w.pos, format!("{what}: grouped weights are for state residuals")));
                    }
                    self.state_weights(groups, what, w.pos)?
                }
            };
            if v.len() != nr {
                return Err(self.err(
                    w.pos,
                    format!(
                        "{what}: {} weights for a residual of dimension {nr}; give one per residual row",
                        v.len()
                    ),
                ));
            }
            Ok(v)
        };
        let bounds = |b: &At<Bounds>| -> Result<(Vec<f64>, Vec<f64>), SpecError> {
            let (lb, ub) = match &b.value {
                Bounds::Given { lower, upper } => (lower.clone(), upper.clone()),
                Bounds::StateLimits if is_state => crate::gait::state_limits(self.model()?),
                Bounds::StateLimits => {
                    return Err(self.err(b.pos, format!("{what}: state_limits bound state residuals only")))
                }
                Bounds::Cone => match &c.residual.value {
                    ResidualSpec::FrictionCone { .. } => self.cone_bounds(c).map_err(self.fail(b.pos, what))?,
                    r @ ResidualSpec::WrenchCone { .. } => {
                        let cone = wrench_cone(r).map_err(self.fail(b.pos, what))?;
                        (cone.lb, cone.ub)
                    }
                    _ => {
                        return Err(self.err(
                            b.pos,
                            format!("{what}: `cone` bounds are for friction- and wrench-cone residuals"),
                        ))
                    }
                },
            };
            if lb.len() != nr {
                return Err(self.err(
                    b.pos,
                    format!(
                        "{what}: {} bounds for a residual of dimension {nr}; give one per residual row",
                        lb.len()
                    ),
                ));
            }
            Ok((lb, ub))
        };
        Ok(match &a.value {
            ActivationSpec::Quad => Activation::Quad { nr },
            ActivationSpec::WeightedQuad(w) => {
                Activation::weighted_quad(weights(w)?).map_err(self.fail(a.pos, what))?
            }
            ActivationSpec::Barrier(b) => {
                let (lb, ub) = bounds(b)?;
                Activation::quadratic_barrier(&lb, &ub).map_err(self.fail(a.pos, what))?
            }
            ActivationSpec::WeightedBarrier(b, w) => {
                let (lb, ub) = bounds(b)?;
                Activation::weighted_quadratic_barrier(&lb, &ub, weights(w)?).map_err(self.fail(a.pos, what))?
            }
            ActivationSpec::Smooth1Norm(eps) => {
                Activation::smooth_1norm(nr, eps.value).map_err(self.fail(a.pos, what))?
            }
            ActivationSpec::Smooth2Norm(eps) => {
                Activation::smooth_2norm(nr, eps.value).map_err(self.fail(a.pos, what))?
            }
        })
    }

    fn cone_bounds(&self, c: &CostSpec) -> Result<(Vec<f64>, Vec<f64>), String> {
        let ResidualSpec::FrictionCone {
            mu,
            facets,
            inner,
            normal_force,
            ..
        } = &c.residual.value
        else {
            return Err("not a friction cone".into());
        };
        let cone = FrictionCone::new(
            &Matrix3::identity(),
            mu.value,
            facets.value,
            *inner,
            normal_force.value[0],
            normal_force.value[1],
        )?;
        Ok((cone.lb, cone.ub))
    }

    /// Grouped state weights as one vector over the tangent `(dq, dv)`.
    fn state_weights(
        &self,
        groups: &[(At<String>, At<Vec<f64>>)],
        what: &str,
        pos: Pos,
    ) -> Result<Vec<f64>, SpecError> {
        let model = self.model()?;
        let nv = model.nv;
        let sizes = state_parts(self.src, model, groups, what)?;
        let mut w = Vec::with_capacity(2 * nv);
        for (name, size) in sizes {
            let Some((_, v)) = groups.iter().find(|(g, _)| g.value == name) else {
                return Err(self.err(pos, format!("{what}: the weights of '{name}' are missing")));
            };
            match v.value.len() {
                1 => w.extend(std::iter::repeat_n(v.value[0], size)),
                n if n == size => w.extend_from_slice(&v.value),
                n => {
                    return Err(self.err(
                        v.pos,
                        format!("{what}: '{name}' has {size} coordinates; give one weight or {size}, not {n}"),
                    ))
                }
            }
        }
        Ok(w)
    }
}

/// Cost names of a knot, and per cost entry its name and term count.
type Terms = (Vec<String>, Vec<(String, usize)>);

/// What the costs of one knot are built against.
struct Knot<'a> {
    /// The phase's key path (`phases[2]`, `terminal`, `impact`).
    path: &'a str,
    /// The knot's index in the problem (the terminal knot's is the horizon).
    index: usize,
    contacts: &'a [usize],
    contact_dims: Vec<usize>,
    swing: &'a [(usize, Vector3<f64>)],
    com: Option<Vector3<f64>>,
    impulse: bool,
}

/// The wrench cone of a `wrench_cone` residual, in the axes of the contact's
/// force frame (`R = I`, as the friction cone's).
fn wrench_cone(r: &ResidualSpec) -> Result<WrenchCone, String> {
    let ResidualSpec::WrenchCone {
        mu,
        sole,
        facets,
        inner,
        normal_force,
        ..
    } = r
    else {
        return Err("not a wrench cone".into());
    };
    WrenchCone::new(
        &Matrix3::identity(),
        mu.value,
        sole.value,
        facets.value,
        *inner,
        normal_force.value[0],
        normal_force.value[1],
    )
}

fn frame_sel(r: &ResidualSpec) -> Option<&FrameSel> {
    match r {
        ResidualSpec::FrameTranslation { frame, .. }
        | ResidualSpec::FramePlacement { frame, .. }
        | ResidualSpec::FrameRotation { frame, .. }
        | ResidualSpec::FrameVelocity { frame, .. }
        | ResidualSpec::ContactForce { frame, .. }
        | ResidualSpec::FrictionCone { frame, .. }
        | ResidualSpec::WrenchCone { frame, .. } => Some(frame),
        _ => None,
    }
}

/// Reads the planned reference `file` (relative to the problem file): a
/// `reference.json` of `crocus plan`, or a plan file (`.yaml`), planned here.
fn load_reference(file: &str, pos: Pos, src: &Source) -> Result<Reference, SpecError> {
    let path = src.resolve(file);
    if matches!(path.extension().and_then(|e| e.to_str()), Some("yaml" | "yml")) {
        // Plans are memoised by file and text: building many problems on
        // one plan (a study, the mutation tests) plans it once.
        static PLANS: std::sync::OnceLock<std::sync::Mutex<HashMap<(std::path::PathBuf, String), Reference>>> =
            std::sync::OnceLock::new();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let key = (path.clone(), text);
        let plans = PLANS.get_or_init(Default::default);
        if let Some(r) = plans.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return Ok(r);
        }
        let pf = super::plan_file::read_plan(&path)?;
        let kd = crate::plan::kinodynamic(&pf.problem, &pf.robot, &pf.q0, &pf.settings)
            .map_err(|e| src.error_at(pos, format!("reference: planning {}: {e}", path.display())))?;
        let r = Reference::from_plan(&pf.problem.plan, &kd);
        if let Ok(mut m) = plans.lock() {
            m.insert(key, r.clone());
        }
        return Ok(r);
    }
    read_reference(&path).map_err(|e| src.error_at(pos, format!("reference: {e}")))
}

/// `spec` with every `schedule: {trajectory: FILE}` phase replaced by its
/// contact phases: one per run of running knots with the same feet on the
/// ground in the reference (its `N + 1` contact rows; knot `t` takes row
/// `t`), those feet as contacts with the phase's contact settings, the
/// others as swing frames without a swing cost, and the phase's costs and
/// constraints. Named `NAME: support` or `NAME: swing F1 F2` (`NAME`: the
/// phase's name, else `schedule`).
fn expand_schedules<'s>(spec: &'s Spec, src: &Source) -> Result<std::borrow::Cow<'s, Spec>, SpecError> {
    if !spec.phases.iter().any(|p| matches!(p.kind, PhaseKind::Schedule(_))) {
        return Ok(std::borrow::Cow::Borrowed(spec));
    }
    let mut out = spec.clone();
    out.phases.clear();
    for p in &spec.phases {
        let PhaseKind::Schedule(sp) = &p.kind else {
            out.phases.push(p.clone());
            continue;
        };
        let pos = sp.trajectory.pos;
        let r = load_reference(&sp.trajectory.value, pos, src)?;
        // Without `dt:` the phases' builder says so.
        let dt = spec.dt.as_ref().map_or(r.dt, |d| d.value);
        if (r.dt - dt).abs() > 1e-12 * dt {
            return Err(src.error_at(
                pos,
                format!(
                    "schedule.trajectory: the reference's knots last {} s, the problem's dt is {dt} s",
                    r.dt
                ),
            ));
        }
        let knots = r.contact.len().saturating_sub(1);
        if knots == 0 {
            return Err(src.error_at(pos, "schedule.trajectory: the reference has no knots"));
        }
        let base = p.name.as_ref().map_or("schedule", |n| n.value.as_str());
        let mut t = 0;
        while t < knots {
            let row = &r.contact[t];
            let end = (t..knots).find(|&e| r.contact[e] != *row).unwrap_or(knots);
            let frames = |down: bool| -> Vec<At<String>> {
                r.feet
                    .iter()
                    .zip(row)
                    .filter(|(_, &c)| c == down)
                    .map(|(f, _)| At::new(f.clone(), pos))
                    .collect()
            };
            let contacts = frames(true)
                .into_iter()
                .map(|frame| ContactSpec {
                    frame,
                    ..sp.contact.clone()
                })
                .collect();
            let lifted = frames(false);
            let name = if lifted.is_empty() {
                format!("{base}: support")
            } else {
                let names: Vec<&str> = lifted.iter().map(|f| f.value.as_str()).collect();
                format!("{base}: swing {}", names.join(" "))
            };
            let swing = if lifted.is_empty() {
                Vec::new()
            } else {
                vec![SwingSpec {
                    frames: lifted,
                    step: At::unplaced([0.0; 3]),
                    height: At::unplaced(0.0),
                    profile: Profile::Triangle,
                    land_z: None,
                }]
            };
            out.phases.push(PhaseSpec {
                name: Some(At::new(name, p.pos)),
                kind: PhaseKind::Contact(ContactPhase {
                    knots: Some(At::new(end - t, pos)),
                    dt: None,
                    contacts,
                    swing,
                    com: None,
                    costs: sp.costs.clone(),
                    constraints: sp.constraints.clone(),
                }),
                pos: p.pos,
            });
            t = end;
        }
    }
    Ok(std::borrow::Cow::Owned(out))
}

/// The reference's states fit `model`.
fn check_reference(r: &Reference, model: &Model, pos: Pos, src: &Source, what: &str) -> Result<(), SpecError> {
    let (nq, nv) = (r.q[0].len(), r.v[0].len());
    if nq != model.nq || nv != model.nv {
        return Err(src.error_at(
            pos,
            format!(
                "{what}: the trajectory's states have nq = {nq}, nv = {nv}; this robot has nq = {}, nv = {}",
                model.nq, model.nv
            ),
        ));
    }
    Ok(())
}

/// The height profile at knot `k` of `n`.
fn height(profile: Profile, h: f64, k: usize, n: usize) -> f64 {
    if h == 0.0 {
        return 0.0;
    }
    let kf = k as f64;
    match profile {
        Profile::Triangle => {
            let half = n as f64 / 2.0;
            if kf < half {
                h * kf / half
            } else if kf == half {
                h
            } else {
                h * (1.0 - (kf - half) / half)
            }
        }
        Profile::Sine => h * (std::f64::consts::PI * (kf + 1.0) / n as f64).sin(),
        Profile::Cycloid => h * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * (kf + 1.0) / n as f64).cos()),
    }
}

/// The fraction of the step covered at knot `k` of `n`: `s = (k+1)/n`, or
/// `s − sin(2πs)/(2π)` for the cycloid.
fn along(profile: Profile, k: usize, n: usize) -> f64 {
    let s = (k as f64 + 1.0) / n as f64;
    match profile {
        Profile::Cycloid => s - (2.0 * std::f64::consts::PI * s).sin() / (2.0 * std::f64::consts::PI),
        Profile::Triangle | Profile::Sine => s,
    }
}

fn rotation(q: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
        .to_rotation_matrix()
        .into_inner()
}

#[cfg(test)]
mod profile_tests {
    use super::*;

    /// The cycloid lifts off and lands with zero velocity: its first and
    /// last knots move O(1/n²) of the height and of the step, where the
    /// triangle moves O(1/n).
    #[test]
    fn the_cycloid_lands_softly() {
        let (h, n) = (0.1, 36);
        let z = |p, k| height(p, h, k, n);
        assert!((z(Profile::Cycloid, n - 1)).abs() < 1e-15 && (z(Profile::Cycloid, n / 2 - 1) - h).abs() < 1e-15);
        assert!((along(Profile::Cycloid, n - 1, n) - 1.0).abs() < 1e-15);
        let dz = z(Profile::Cycloid, n - 2) - z(Profile::Cycloid, n - 1);
        let dx = along(Profile::Cycloid, n - 1, n) - along(Profile::Cycloid, n - 2, n);
        assert!(dz < 0.02 * h && dx < 0.01, "last step moves {dz} up, {dx} along");
        let dz_triangle = z(Profile::Triangle, n - 2) - z(Profile::Triangle, n - 1);
        assert!(dz_triangle > 5.0 * dz);
        // Monotone progress along the step.
        assert!((1..n).all(|k| along(Profile::Cycloid, k, n) > along(Profile::Cycloid, k - 1, n)));
    }
}
