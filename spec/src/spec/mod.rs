//! The problem specification: the typed form of a problem file, read from
//! a [`Node`] tree (YAML or `problem!`) with every structural check —
//! unknown keys, wrong types, missing keys, non-finite numbers, negative
//! weights, empty phase sequences — reported at the offending node.
//! Checks that need the robot (frame names, vector lengths) are made when
//! the problem is built (crocus's `dsl::build`).
//!
//! Templates (`templates:` + `use:`), repetitions (`repeat:`) and the cost
//! library (`costs:`) are expanded here, so a [`Spec`] holds the flat list
//! of phases, each with its resolved costs. The schema is documented in the
//! book's *Problem file reference*; `tests/language/dsl_schema.rs` checks that the
//! two agree.
//!
//! This module holds the types and the key tables (the schema); `read`
//! holds the readers.

use crate::tree::{At, Node, Pos, Value};

/// A whole problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// The problem's name (default: the file's stem).
    pub name: Option<At<String>>,
    /// A one-line description.
    pub description: Option<String>,
    /// The robot, for multibody phases.
    pub robot: Option<RobotSpec>,
    /// The initial state.
    pub x0: At<StateRef>,
    /// The time step of multibody phases (s).
    pub dt: Option<At<f64>>,
    /// How multibody phases are integrated.
    pub integrator: Integrator,
    /// Defaults of every contact.
    pub contact: ContactDefaults,
    /// Automatic impacts: an impulse knot wherever frames come into contact.
    pub impact: Option<ImpactSpec>,
    /// The CoM anchor at the start.
    pub com0: At<Com0>,
    /// The phases, templates and repetitions expanded.
    pub phases: Vec<PhaseSpec>,
    /// The terminal knot (`None`: the model of the last running knot).
    pub terminal: Option<PhaseSpec>,
    /// The solver.
    pub solver: SolverSpec,
    /// Where and what to write.
    pub output: OutputSpec,
}

/// Top-level keys, in the order the reference documents them.
pub const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "robot",
    "x0",
    "dt",
    "integrator",
    "contact",
    "impact",
    "com0",
    "costs",
    "templates",
    "phases",
    "terminal",
    "solver",
    "output",
];

/// The robot section.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSpec {
    /// The URDF, relative to the problem file.
    pub urdf: At<String>,
    /// An SRDF with named postures, relative to the problem file.
    pub srdf: Option<At<String>>,
    /// Fixed or free-flyer base.
    pub base: Base,
    /// Refuse a URDF that loads with warnings.
    pub strict: bool,
    /// The joints' armature, if given.
    pub armature: Option<At<Armature>>,
    /// Joints whose subtrees (the joint, its body and all below) are removed.
    pub remove_subtrees: Vec<At<String>>,
}

/// The armature of the joints (the rotors' inertia seen through the gearboxes).
#[derive(Clone, Debug, PartialEq)]
pub enum Armature {
    /// From the SRDF's `<rotor_params>`: rotor inertia × gear ratio².
    Srdf,
    /// nv numbers.
    Values(Vec<f64>),
}

/// How the robot is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// The root link is fixed.
    Fixed,
    /// A free-flyer joint carries the root link.
    FreeFlyer,
}

/// A state: a posture, the initial state, the neutral state or numbers.
#[derive(Clone, Debug, PartialEq)]
pub enum StateRef {
    /// An SRDF posture at zero velocity.
    Posture(String),
    /// `x0` (only as a cost reference).
    X0,
    /// The neutral configuration at zero velocity.
    Neutral,
    /// `nq + nv` numbers.
    Values(Vec<f64>),
    /// Knot `k` of a planned reference (`reference: {trajectory: FILE}`,
    /// a `reference.json` of `crocus plan`): its `(q_k, v_k)`; only as a
    /// cost reference.
    Trajectory(String),
}

/// Integrators of multibody phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Semi-implicit Euler (Crocoddyl's `IntegratedActionModelEuler`).
    Euler,
    /// Runge–Kutta 4.
    Rk4,
}

/// A contact type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactType {
    /// A 3D point contact (force only).
    Point,
    /// A 6D frame contact (force and moment).
    Frame,
}

/// The frame in which contact forces are expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceFrame {
    /// The contact frame.
    Local,
    /// The contact frame's origin, world axes.
    LocalWorldAligned,
    /// The world frame (as `LocalWorldAligned`, like Crocoddyl 3.2.1).
    World,
}

/// The `contact:` defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactDefaults {
    /// Point or frame contact.
    pub kind: ContactType,
    /// Baumgarte gains `[kp, kd]`.
    pub gains: At<[f64; 2]>,
    /// Frame of the forces.
    pub force_frame: ForceFrame,
    /// Damping of the contact KKT system (Crocoddyl's `JMinvJt_damping`).
    pub damping: At<f64>,
}

/// One active contact of a phase.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSpec {
    /// The frame.
    pub frame: At<String>,
    /// Point or frame contact.
    pub kind: ContactType,
    /// Baumgarte gains `[kp, kd]`.
    pub gains: At<[f64; 2]>,
    /// Frame of the forces.
    pub force_frame: ForceFrame,
}

/// The `impact:` section (automatic impulses).
#[derive(Clone, Debug)]
pub struct ImpactSpec {
    /// The impulse knots' costs.
    pub costs: Vec<CostSpec>,
    /// Restitution coefficient.
    pub restitution: At<f64>,
    /// Damping of the impulse KKT system.
    pub damping: At<f64>,
    /// Where the section is.
    pub pos: Pos,
}

/// Equality ignores where the section is written (as [`At`]'s does).
impl PartialEq for ImpactSpec {
    fn eq(&self, other: &Self) -> bool {
        self.costs == other.costs && self.restitution == other.restitution && self.damping == other.damping
    }
}

/// The CoM anchor at the start.
#[derive(Clone, Debug, PartialEq)]
pub enum Com0 {
    /// The CoM at `x0`.
    X0,
    /// The mean of the first phase's contact frames in x and y, at the CoM
    /// height of `x0` (Crocoddyl's gait convention).
    OverFeet,
    /// A point.
    Point([f64; 3]),
}

/// A phase.
#[derive(Clone, Debug)]
pub struct PhaseSpec {
    /// Its name, for messages and summaries.
    pub name: Option<At<String>>,
    /// What it is.
    pub kind: PhaseKind,
    /// Where it is written.
    pub pos: Pos,
}

/// Equality ignores where the phase is written (as [`At`]'s does).
impl PartialEq for PhaseSpec {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.kind == other.kind
    }
}

/// The kinds of phase.
#[derive(Clone, Debug, PartialEq)]
pub enum PhaseKind {
    /// Multibody knots with (or without) contacts.
    Contact(ContactPhase),
    /// One impulse knot.
    Impulse(ImpulsePhase),
    /// Knots of a registered action model.
    Model(ModelPhase),
    /// Contact phases read from a planned reference's contact schedule
    /// (`schedule: {trajectory: FILE}`), expanded when the problem is built.
    Schedule(SchedulePhase),
}

/// `schedule: {trajectory: FILE}`: one contact phase per run of knots with
/// the same feet on the ground in the reference `FILE` (a `reference.json`
/// of `crocus plan`, or a plan file planned at build time), over its whole
/// horizon. Each phase has those feet as contacts (the file's `contact:`
/// settings), the others as `swing` frames (no swing cost), and the costs
/// and constraints given here.
#[derive(Clone, Debug, PartialEq)]
pub struct SchedulePhase {
    /// The reference file, as written.
    pub trajectory: At<String>,
    /// Each contact's settings (its `frame` is filled in per foot).
    pub contact: ContactSpec,
    /// The costs of every phase.
    pub costs: Vec<CostSpec>,
    /// The hard constraints of every phase.
    pub constraints: Vec<ConstraintSpec>,
}

/// Multibody knots (contact forward dynamics on the active contacts).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPhase {
    /// Number of knots (`None` in a terminal phase).
    pub knots: Option<At<usize>>,
    /// A time step for this phase only.
    pub dt: Option<At<f64>>,
    /// Active contacts.
    pub contacts: Vec<ContactSpec>,
    /// Moving frames.
    pub swing: Vec<SwingSpec>,
    /// The CoM reference.
    pub com: Option<At<ComSpec>>,
    /// Costs.
    pub costs: Vec<CostSpec>,
    /// Hard constraints (enforced by `solver.kind: sqp` only).
    pub constraints: Vec<ConstraintSpec>,
}

/// One hard constraint of a phase (`constraints:` entries).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintSpec {
    /// Its name (per frame: `{frame}_{name}`).
    pub name: At<String>,
    /// What it constrains (positioned at its `constraint:` word).
    pub kind: At<ConstraintSpecKind>,
}

/// `(lower, upper)` bound lists, where each is written.
pub type BoundLists = (At<Vec<f64>>, At<Vec<f64>>);

/// The kinds of constraint.
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintSpecKind {
    /// The exact friction cone `‖f_t‖ ≤ μ f_n` of contact forces, `f_n ≥ min_normal`.
    FrictionCone {
        /// The contact frame(s).
        frame: FrameSel,
        /// Friction coefficient (> 0).
        mu: At<f64>,
        /// Minimum normal force (≥ 0).
        min_normal: At<f64>,
    },
    /// `lower ≤ u ≤ upper` (`None`: the URDF effort limits `∓τ_max`).
    ControlBounds {
        /// `(lower, upper)`, or `None`.
        bounds: Option<BoundLists>,
    },
    /// The URDF joint position limits (and velocity limits if `velocity`).
    JointLimits {
        /// Also the velocity limits.
        velocity: bool,
    },
    /// `lower ≤ r(x, u) ≤ upper` on any residual.
    Bounds {
        /// The residual (as in a cost).
        residual: At<ResidualSpec>,
        /// Lower bounds (`-.inf` for none).
        lower: At<Vec<f64>>,
        /// Upper bounds (`.inf` for none).
        upper: At<Vec<f64>>,
    },
    /// `r(x, u) = 0` on any residual (its reference is the target).
    Equality {
        /// The residual (as in a cost).
        residual: At<ResidualSpec>,
    },
}

/// One impulse knot.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpulsePhase {
    /// The frames that hit the ground.
    pub frames: Vec<At<String>>,
    /// Costs.
    pub costs: Vec<CostSpec>,
    /// Restitution coefficient.
    pub restitution: At<f64>,
    /// Damping of the impulse KKT system.
    pub damping: At<f64>,
}

/// Knots of a registered action model.
#[derive(Clone, Debug)]
pub struct ModelPhase {
    /// Number of knots (`None` in a terminal phase).
    pub knots: Option<At<usize>>,
    /// The registered name.
    pub model: At<String>,
    /// The model's parameters (the `model:` mapping without `type`), read by
    /// the model's builder.
    pub params: Node,
}

impl PartialEq for ModelPhase {
    fn eq(&self, other: &Self) -> bool {
        self.knots == other.knots && self.model == other.model && same_tree(&self.params, &other.params)
    }
}

/// Whether two trees hold the same values (positions ignored).
pub fn same_tree(a: &Node, b: &Node) -> bool {
    match (&a.value, &b.value) {
        (Value::Null, Value::Null) => true,
        (Value::Bool(x), Value::Bool(y)) => x == y,
        (Value::Str(x), Value::Str(y)) => x == y,
        (Value::Int(_) | Value::Float(_), Value::Int(_) | Value::Float(_)) => as_f64(&a.value) == as_f64(&b.value),
        (Value::Seq(x), Value::Seq(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_tree(p, q)),
        (Value::Map(x), Value::Map(y)) => {
            x.len() == y.len()
                && x.iter()
                    .zip(y)
                    .all(|((k, p), (l, q))| k.name == l.name && same_tree(p, q))
        }
        _ => false,
    }
}

fn as_f64(v: &Value) -> f64 {
    match *v {
        Value::Int(i) => i as f64,
        Value::Float(x) => x,
        _ => f64::NAN,
    }
}

/// Frames moving along generated trajectories during a phase.
#[derive(Clone, Debug, PartialEq)]
pub struct SwingSpec {
    /// The frames.
    pub frames: Vec<At<String>>,
    /// Displacement over the phase.
    pub step: At<[f64; 3]>,
    /// Apex height above the straight line.
    pub height: At<f64>,
    /// The height profile.
    pub profile: Profile,
    /// Land at this height instead of `start.z + step.z`.
    pub land_z: Option<At<f64>>,
}

/// Swing height profiles over the `n` knots `k = 0 … n−1` of a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    /// Crocoddyl's: `h·k/(n/2)` up to `k = n/2`, then down by the same
    /// slope, so the last knot is `h/(n/2)` above the landing point.
    Triangle,
    /// `h·sin(π (k+1)/n)`: zero at the last knot.
    Sine,
    /// A cycloid: height `h·(1 − cos 2πs)/2` and horizontal progress
    /// `s − sin(2πs)/(2π)` along the step, `s = (k+1)/n`: the foot leaves
    /// and lands with zero velocity.
    Cycloid,
}

/// The CoM reference of a phase.
#[derive(Clone, Debug, PartialEq)]
pub enum ComSpec {
    /// The anchor plus the mean displacement of the phase's contact and
    /// swing frames (the anchor advances with them).
    FollowFeet,
    /// The anchor.
    Anchor,
    /// The anchor plus `d·(k+1)/n` at knot `k` of `n`.
    Ramp([f64; 3]),
    /// The anchor plus a constant.
    Offset([f64; 3]),
    /// A fixed point.
    Point([f64; 3]),
}

/// One cost term.
#[derive(Clone, Debug, PartialEq)]
pub struct CostSpec {
    /// Its name (per frame: `{frame}_{name}`).
    pub name: At<String>,
    /// The residual.
    pub residual: At<ResidualSpec>,
    /// The activation (`None`: the residual's default).
    pub activation: Option<At<ActivationSpec>>,
    /// The weight (≥ 0).
    pub weight: At<f64>,
}

/// Which frames a frame residual applies to.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameSel {
    /// One named frame.
    Named(At<String>),
    /// Each active contact (each impact frame in an impulse phase).
    EachContact,
    /// Each swinging frame.
    EachSwing,
}

/// Residuals.
#[derive(Clone, Debug, PartialEq)]
pub enum ResidualSpec {
    /// `x ⊖ x_ref` (default reference: `x0`).
    State {
        /// The reference.
        reference: Option<At<StateRef>>,
    },
    /// `u − u_ref` (default: zero).
    Control {
        /// The reference.
        reference: Option<At<Vec<f64>>>,
    },
    /// A frame's position minus a reference (default: the frame's target in the phase).
    FrameTranslation {
        /// The frame(s).
        frame: FrameSel,
        /// The reference.
        reference: Option<At<[f64; 3]>>,
    },
    /// `log(M_ref⁻¹ M)` of a frame's placement (default reference: at `x0`).
    FramePlacement {
        /// The frame(s).
        frame: FrameSel,
        /// Translation and quaternion `(x, y, z, w)`.
        reference: Option<At<([f64; 3], [f64; 4])>>,
        /// Without `reference`: the target's rotation (default: at `x0`);
        /// the translation is generated, as `frame_translation`'s.
        rotation: Option<At<[f64; 4]>>,
    },
    /// `log(R_ref⁻¹ R)` of a frame's orientation (default: at `x0`).
    FrameRotation {
        /// The frame(s).
        frame: FrameSel,
        /// Quaternion `(x, y, z, w)`.
        reference: Option<At<[f64; 4]>>,
    },
    /// A frame's spatial velocity minus a reference (default zero).
    FrameVelocity {
        /// The frame(s).
        frame: FrameSel,
        /// `(linear, angular)`.
        reference: Option<At<[f64; 6]>>,
        /// Where the velocity is expressed.
        reference_frame: ForceFrame,
    },
    /// CoM position minus a reference (default: the phase's CoM reference).
    ComPosition {
        /// The reference.
        reference: Option<At<[f64; 3]>>,
    },
    /// A contact's force minus a reference (default zero).
    ContactForce {
        /// The contact frame(s).
        frame: FrameSel,
        /// The reference (3 or 6 numbers).
        reference: Option<At<Vec<f64>>>,
    },
    /// A contact's linearised friction cone.
    FrictionCone {
        /// The contact frame(s).
        frame: FrameSel,
        /// Friction coefficient.
        mu: At<f64>,
        /// Number of facets (even).
        facets: At<usize>,
        /// Inner (true) or outer approximation.
        inner: bool,
        /// Normal-force bounds.
        normal_force: At<[f64; 2]>,
    },
    /// A 6D contact's linearised wrench cone (Crocoddyl's `WrenchCone`).
    WrenchCone {
        /// The contact frame(s).
        frame: FrameSel,
        /// Friction coefficient.
        mu: At<f64>,
        /// The sole's full `[length, width]` (along the contact's x and y).
        sole: At<[f64; 2]>,
        /// Number of friction facets (even).
        facets: At<usize>,
        /// Inner (true) or outer approximation of the friction cone.
        inner: bool,
        /// Normal-force bounds.
        normal_force: At<[f64; 2]>,
    },
    /// Centroidal momentum minus a reference (default zero).
    CentroidalMomentum {
        /// `(linear, angular)`.
        reference: Option<At<[f64; 6]>>,
    },
    /// The CoM velocity after an impact (impulse phases).
    ImpulseCom,
}

/// Residual kinds and the keys each takes besides the common ones.
pub const RESIDUALS: &[(&str, &[&str])] = &[
    ("state", &["reference"]),
    ("control", &["reference"]),
    ("frame_translation", &["frame", "for_each", "reference"]),
    ("frame_placement", &["frame", "for_each", "reference", "rotation"]),
    ("frame_rotation", &["frame", "for_each", "reference"]),
    ("frame_velocity", &["frame", "for_each", "reference", "reference_frame"]),
    ("com_position", &["reference"]),
    ("contact_force", &["frame", "for_each", "reference"]),
    (
        "friction_cone",
        &["frame", "for_each", "mu", "facets", "inner", "normal_force"],
    ),
    (
        "wrench_cone",
        &["frame", "for_each", "mu", "box", "facets", "inner", "normal_force"],
    ),
    ("centroidal_momentum", &["reference"]),
    ("impulse_com", &[]),
];

/// Keys of the `robot` section.
pub const ROBOT_KEYS: &[&str] = &["urdf", "srdf", "base", "strict", "armature", "remove_subtrees"];
/// Keys of the `contact` defaults.
pub const CONTACT_DEFAULT_KEYS: &[&str] = &["type", "gains", "force_frame", "damping"];
/// Keys of a contact given as a mapping.
pub const CONTACT_KEYS: &[&str] = &["frame", "type", "gains", "force_frame"];
/// Keys of the `impact` section.
pub const IMPACT_KEYS: &[&str] = &["costs", "restitution", "damping"];
/// Keys of a repetition.
pub const REPEAT_KEYS: &[&str] = &["repeat", "phases"];
/// Keys of a multibody phase (a terminal one has no `knots`).
pub const CONTACT_PHASE_KEYS: &[&str] = &[
    "name",
    "knots",
    "dt",
    "contacts",
    "swing",
    "com",
    "costs",
    "constraints",
];
/// Constraint kinds of `constraint:` and the keys each takes besides `name` and `constraint`
/// (`bounds` and `equality` also take their residual's keys).
pub const CONSTRAINTS: &[(&str, &[&str])] = &[
    ("friction_cone", &["frame", "for_each", "mu", "min_normal"]),
    ("control_bounds", &["lower", "upper", "limit"]),
    ("joint_limits", &["velocity"]),
    ("bounds", &["residual", "lower", "upper"]),
    ("equality", &["residual"]),
];
/// Keys of a schedule phase (`schedule: {trajectory: FILE}`).
pub const SCHEDULE_PHASE_KEYS: &[&str] = &["name", "schedule", "costs", "constraints"];
/// Keys of `schedule`.
pub const SCHEDULE_KEYS: &[&str] = &["trajectory"];
/// Keys of a `swing` entry.
pub const SWING_KEYS: &[&str] = &["frames", "step", "height", "profile", "land_z"];
/// The word forms of `com`.
pub const COM_WORDS: &[&str] = &["follow_feet", "anchor"];
/// The mapping forms of `com`.
pub const COM_KEYS: &[&str] = &["ramp", "offset"];
/// Keys of an impulse phase.
pub const IMPULSE_PHASE_KEYS: &[&str] = &["name", "impulse", "costs", "restitution", "damping"];
/// Keys of a model phase (a terminal one has no `knots`).
pub const MODEL_PHASE_KEYS: &[&str] = &["name", "knots", "model"];
/// Keys of the `solver` section.
pub const SOLVER_KEYS: &[&str] = &[
    "kind",
    "max_iter",
    "threshold",
    "reg_init",
    "init",
    "sigma",
    "warm_start",
    "recursion",
    "on_breakdown",
    "noise",
    "feasibility",
    "qp",
];
/// Solvers of `solver.kind`.
pub const SOLVER_KINDS: &[&str] = &["ddp", "fddp", "box_fddp", "risk_sensitive", "sqp"];
/// Keys of `solver.qp` (the constrained solver's QP, clarabel).
pub const QP_KEYS: &[&str] = &["tolerance", "max_iter", "verbose"];
/// Warm starts of the risk-sensitive solver (`solver.warm_start`).
pub const WARM_STARTS: &[&str] = &["fddp", "none"];
/// Recursions of the risk-sensitive solver (`solver.recursion`).
pub const RECURSIONS: &[&str] = &["exact", "ral2021", "whittle"];
/// What the `ral2021` recursion does at its regularisation cap (`solver.on_breakdown`).
pub const ON_BREAKDOWN: &[&str] = &["fail", "keep_last_gains"];
/// Keys of `solver.noise`.
pub const NOISE_KEYS: &[&str] = &["process", "measurement", "initial"];
/// Keys of `solver.noise.measurement`.
pub const MEASUREMENT_KEYS: &[&str] = &["form", "full_state", "jacobian", "covariance", "contact"];
/// Forms of `solver.noise.measurement.form`.
pub const MEASUREMENT_FORMS: &[&str] = &["predictor", "filtered"];
/// Keys of `solver.noise.measurement.contact`.
pub const CONTACT_NOISE_KEYS: &[&str] = &["model", "position", "velocity", "after_touchdown"];
/// The contact-uncertainty models of `solver.noise.measurement.contact.model` (paper §IV).
pub const CONTACT_NOISE_MODELS: &[&str] = &["uniform", "swing_joints", "unconstrained", "contact"];
/// Keys of the `output` section.
pub const OUTPUT_KEYS: &[&str] = &["dir", "csv"];

/// `keys` without `knots` for a terminal phase.
fn phase_keys(keys: &[&'static str], terminal: bool) -> Vec<&'static str> {
    keys.iter().copied().filter(|k| !terminal || *k != "knots").collect()
}

/// Keys of every cost.
pub const COST_KEYS: &[&str] = &["name", "residual", "activation", "weight"];

/// Activations.
#[derive(Clone, Debug, PartialEq)]
pub enum ActivationSpec {
    /// `½‖r‖²`.
    Quad,
    /// `½ Σ wᵢ rᵢ²`.
    WeightedQuad(At<Weights>),
    /// The quadratic barrier on bounds.
    Barrier(At<Bounds>),
    /// The weighted quadratic barrier.
    WeightedBarrier(At<Bounds>, At<Weights>),
    /// `Σ √(ε + rᵢ²)`.
    Smooth1Norm(At<f64>),
    /// `√(ε + ‖r‖²)`.
    Smooth2Norm(At<f64>),
}

/// Activation kinds.
pub const ACTIVATIONS: &[&str] = &[
    "quad",
    "weighted_quad",
    "barrier",
    "weighted_barrier",
    "smooth1_norm",
    "smooth2_norm",
];

/// Activation weights.
#[derive(Clone, Debug, PartialEq)]
pub enum Weights {
    /// One per residual row.
    List(Vec<f64>),
    /// Per part of a multibody state's tangent (state residuals): each
    /// entry one number (repeated) or one per coordinate.
    Groups(Vec<(At<String>, At<Vec<f64>>)>),
}

/// Parts of a multibody state's tangent `(dq, dv)`, for grouped weights.
pub const STATE_GROUPS: &[&str] = &[
    "base_position",
    "base_orientation",
    "joints",
    "base_linear_velocity",
    "base_angular_velocity",
    "joint_velocities",
];

/// Barrier bounds.
#[derive(Clone, Debug, PartialEq)]
pub enum Bounds {
    /// Given bounds.
    Given {
        /// Lower bounds.
        lower: Vec<f64>,
        /// Upper bounds.
        upper: Vec<f64>,
    },
    /// The robot's joint position and velocity limits (state residuals).
    StateLimits,
    /// The cone's own bounds (friction- and wrench-cone residuals).
    Cone,
}

/// The solver section.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSpec {
    /// Which solver.
    pub kind: At<SolverKind>,
    /// Maximum iterations.
    pub max_iter: At<usize>,
    /// Stopping threshold (`None`: the solver's default, Crocoddyl's).
    pub threshold: Option<At<f64>>,
    /// Initial regularisation.
    pub reg_init: Option<At<f64>>,
    /// The initial guess (`None`: quasi-static with a robot, cold without).
    pub init: Option<At<Init>>,
    /// The risk sensitivity σ of the risk-sensitive solver.
    pub sigma: Option<At<f64>>,
    /// How the risk-sensitive solver starts (`None`: [`WarmStart::Fddp`]).
    pub warm_start: Option<At<WarmStart>>,
    /// The risk-sensitive solver's recursion (`None`: [`Recursion::Exact`]).
    pub recursion: Option<At<Recursion>>,
    /// What the `ral2021` recursion does when its regularisation reaches
    /// its cap (`None`: [`OnBreakdown::Fail`]).
    pub on_breakdown: Option<At<OnBreakdown>>,
    /// The uncertainty the risk-sensitive solver plans against.
    pub noise: Option<NoiseSpec>,
    /// The constrained solver's feasibility tolerance (largest gap and constraint violation).
    pub feasibility: Option<At<f64>>,
    /// The constrained solver's QP settings.
    pub qp: Option<QpSpec>,
}

impl Default for SolverSpec {
    /// The settings of a file without a `solver:` section: FDDP, 100
    /// iterations, the rest unset (the solvers' defaults).
    fn default() -> Self {
        read::solver_defaults()
    }
}

/// `solver.qp`: clarabel's settings in the constrained solver.
#[derive(Clone, Debug, PartialEq)]
pub struct QpSpec {
    /// Duality-gap and feasibility tolerance (clarabel `tol_gap_abs`, `tol_gap_rel`, `tol_feas`).
    pub tolerance: Option<At<f64>>,
    /// Interior-point iteration limit.
    pub max_iter: Option<At<usize>>,
    /// clarabel's own log.
    pub verbose: bool,
}

/// The recursion of the risk-sensitive solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recursion {
    /// The exact risk-sensitive recursion (`crocus::solver::RiskSensitive`).
    Exact,
    /// The first-order recursion and outer loop of the code behind the RA-L
    /// 2021 paper, for comparison (`crocus::solver::RiskSensitiveRal2021`):
    /// the measurement must be the full state; no objective.
    Ral2021,
    /// The optimal output-feedback LEQG controller (Whittle 1981;
    /// `crocus::solver::RiskSensitiveWhittle`): needs a measurement.
    Whittle,
}

impl Recursion {
    /// Its word in a problem file.
    pub fn word(self) -> &'static str {
        match self {
            Recursion::Exact => "exact",
            Recursion::Ral2021 => "ral2021",
            Recursion::Whittle => "whittle",
        }
    }
}

/// What the `ral2021` recursion does when its regularisation reaches its
/// cap (`crocus::solver::OnBreakdown`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnBreakdown {
    /// Fail with the typed error.
    Fail,
    /// Keep the last iterate and gains, as the RA-L code did.
    KeepLastGains,
}

/// How the risk-sensitive solver starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WarmStart {
    /// Solve with FDDP from the initial guess first, and start from its
    /// solution (the paper's protocol).
    Fddp,
    /// Start from the initial guess.
    None,
}

/// Variances of a Gaussian noise on the `ndx` tangent coordinates of the state.
#[derive(Clone, Debug, PartialEq)]
pub enum Variances {
    /// The same variance on every coordinate (isotropic).
    Scalar(f64),
    /// One variance per tangent coordinate (`ndx`).
    List(Vec<f64>),
    /// Per part of a multibody state's tangent ([`STATE_GROUPS`]): one
    /// variance (repeated) or one per coordinate; parts not listed get none.
    Groups(Vec<(At<String>, At<Vec<f64>>)>),
    /// A full covariance matrix, as a list of rows.
    Matrix(Vec<Vec<f64>>),
}

/// `solver.noise`: the uncertainty of the risk-sensitive solver (paper eqs. 10, 13).
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseSpec {
    /// The process noise `Ω` of every running knot.
    pub process: At<Variances>,
    /// The measurement (`None`: the state is measured exactly, iterative LEQG).
    pub measurement: Option<MeasurementSpec>,
    /// The initial-state covariance `P₀` (`None`: known exactly).
    pub initial: Option<At<Variances>>,
}

impl NoiseSpec {
    /// A `solver.noise` section read on its own (the Python package's
    /// `RiskSensitive(noise=…)`); `what` names it in the errors.
    pub fn from_tree(n: &Node, what: &str) -> crate::tree::Read<Self> {
        read::noise(n, what)
    }
}

/// The measurement form (`crocus::noise::MeasurementForm`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormSpec {
    /// `y_{t+1} = F_t δx_t + D_t γ_t` (paper eq. 13).
    Predictor,
    /// `y_{t+1} = H_{t+1} δx_{t+1} + D_t γ_t`.
    Filtered,
}

/// `solver.noise.measurement`: the full state measured with noise `Γ_fs`,
/// to which a contact-uncertainty model may add (paper eq. 24).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasurementSpec {
    /// Predictor or filtered.
    pub form: At<FormSpec>,
    /// `Γ_fs` (the full state measured), or the covariance of `y` when
    /// `jacobian` is given.
    pub full_state: At<Variances>,
    /// The measurement Jacobian (`ny × ndx` rows; `None`: the full state,
    /// the identity).
    pub jacobian: Option<At<Vec<Vec<f64>>>>,
    /// A contact-uncertainty model.
    pub contact: Option<ContactNoiseSpec>,
}

/// The contact-uncertainty models (`crocus::noise::ContactModel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactNoiseKind {
    /// Risk-Uniform: `Γ = Γ_fs`.
    Uniform,
    /// Risk-SwingJoints: variances added on the swing legs' joints.
    SwingJoints,
    /// Risk-Unconstrained: the foot's deviation mapped into the state (eq. 22).
    Unconstrained,
    /// Risk-Contact: the same, projected so as not to move the stance feet (eqs. 23–24).
    Contact,
}

/// `solver.noise.measurement.contact`.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactNoiseSpec {
    /// The model.
    pub model: At<ContactNoiseKind>,
    /// `Γ_c,p`: one variance or three (x, y, z; m²), or for `swing_joints`
    /// one (rad²); `None`: the paper's 5e-4 (`swing_joints`: required).
    pub position: Option<At<Vec<f64>>>,
    /// `Γ_c,ṗ`: as `position` (m²/s², rad²/s²); `None`: the paper's 1e-4.
    pub velocity: Option<At<Vec<f64>>>,
    /// Knots after the planned touchdown the window lasts (it starts at the swing's apex).
    pub after_touchdown: At<usize>,
}

/// Solvers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// DDP.
    Ddp,
    /// Feasibility-driven DDP.
    Fddp,
    /// Box-constrained FDDP (control limits of the models).
    BoxFddp,
    /// The risk-sensitive solver (`crocus::solver::RiskSensitive`).
    RiskSensitive,
    /// The constrained SQP on clarabel (`crocus::solver::Sqp`).
    Sqp,
}

/// Initial guesses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Init {
    /// The solver's cold start (zero states and controls).
    Cold,
    /// `x0` at every knot, zero controls.
    X0,
    /// `x0` at every knot, quasi-static controls (multibody knots).
    QuasiStatic,
}

/// The output section.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    /// Directory (relative to the problem file).
    pub dir: Option<At<String>>,
    /// Write `xs.csv` and `us.csv`.
    pub csv: bool,
}

// ----------------------------------------------------------------------------
// Reading.

mod read;
