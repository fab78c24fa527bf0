//! The readers of the specification: a [`Node`] tree to a [`Spec`], with
//! every structural check, templates, repetitions and the cost library
//! expanded (the types they produce are in the parent module).

use super::*;
use crate::tree::{error, hint_or_list, At, Fields, Key, Node, Pos, Read, Value, ROOT};

impl Spec {
    /// Reads a specification from its tree.
    pub fn from_tree(root: &Node) -> Read<Spec> {
        let f = root.fields(ROOT, TOP_KEYS)?;
        let name = f.opt("name", |n, w| n.string(w))?;
        let description = f.opt("description", |n, w| n.string(w))?.map(|s| s.value);
        let robot = f.opt("robot", robot)?;
        let x0 = f.with("x0", state_ref)?;
        if x0.value == StateRef::X0 {
            return x0.error("x0: `x0` cannot refer to itself; give a posture or numbers");
        }
        let dt = f.opt("dt", |n, w| n.positive(w))?;
        let integrator = match f.opt("integrator", |n, w| n.word(w, &["euler", "rk4"]))? {
            Some(w) if w.value == "rk4" => Integrator::Rk4,
            _ => Integrator::Euler,
        };
        let contact = match f.get("contact") {
            Some(n) => contact_defaults(n)?,
            None => ContactDefaults {
                kind: ContactType::Point,
                gains: At::unplaced([0.0, 0.0]),
                force_frame: ForceFrame::LocalWorldAligned,
                damping: At::unplaced(0.0),
            },
        };
        let library = match f.get("costs") {
            Some(n) => n.entries("costs")?,
            None => &[],
        };
        let templates = match f.get("templates") {
            Some(n) => n.entries("templates")?,
            None => &[],
        };
        let ctx = Context {
            library,
            templates,
            contact: &contact,
        };
        let impact = f.opt("impact", |n, w| ctx.impact(n, w))?;
        let com0 = match f.get("com0") {
            None => At::unplaced(Com0::X0),
            Some(n) if n.is_seq() => {
                let p = n.fixed::<3>("com0")?;
                At::new(Com0::Point(p.value), p.pos)
            }
            Some(n) => {
                let w = n.word("com0", &["x0", "over_feet"])?;
                At::new(if w.value == "x0" { Com0::X0 } else { Com0::OverFeet }, w.pos)
            }
        };
        let items = f.with("phases", |n, w| n.seq(w))?;
        let expanded = ctx.expand(items, "phases", 0)?;
        if expanded.is_empty() {
            return error(f.req("phases")?.pos, "phases: the problem has no phases");
        }
        let mut phases = Vec::with_capacity(expanded.len());
        let mut horizon = 0usize;
        for (i, n) in expanded.iter().enumerate() {
            let p = ctx.phase(n, &format!("phases[{i}]"), false)?;
            let knots = match &p.kind {
                PhaseKind::Contact(ContactPhase { knots: Some(k), .. })
                | PhaseKind::Model(ModelPhase { knots: Some(k), .. }) => k.clone(),
                _ => At::new(1, p.pos),
            };
            horizon = horizon.saturating_add(knots.value);
            if horizon > MAX_KNOTS {
                return knots.error(format!(
                    "phases[{i}]: the horizon reaches {horizon} knots here; a problem has at most {MAX_KNOTS}"
                ));
            }
            phases.push(p);
        }
        if impact.is_some() {
            if let Some(i) = phases.iter().position(|p| matches!(p.kind, PhaseKind::Impulse(_))) {
                return error(
                    phases[i].pos,
                    format!(
                        "phases[{i}]: an explicit impulse phase conflicts with the `impact:` section, \
                         which inserts impulses automatically; remove one of them"
                    ),
                );
            }
        }
        let terminal = match f.get("terminal") {
            None => None,
            Some(n) => {
                let n = ctx.apply_template(n, "terminal", 0)?;
                let n = without_template_knots(&n, f.get("terminal"));
                Some(ctx.phase(&n, "terminal", true)?)
            }
        };
        let solver = solver(f.get("solver"))?;
        let output = output(f.get("output"))?;
        let needs_robot = phases
            .iter()
            .chain(terminal.iter())
            .any(|p| !matches!(p.kind, PhaseKind::Model(_)));
        if needs_robot {
            if robot.is_none() {
                return error(root.pos, "the problem has multibody phases but no `robot:` section");
            }
            if dt.is_none()
                && phases
                    .iter()
                    .any(|p| matches!(&p.kind, PhaseKind::Contact(c) if c.dt.is_none()))
            {
                return error(root.pos, "the problem has multibody phases but no time step `dt:`");
            }
        }
        Ok(Spec {
            name,
            description,
            robot,
            x0,
            dt,
            integrator,
            contact,
            impact,
            com0,
            phases,
            terminal,
            solver,
            output,
        })
    }
}

/// The terminal phase without a `knots:` that came from its template (a
/// `knots:` written in the terminal section itself stays, to be reported).
fn without_template_knots(n: &Node, written: Option<&Node>) -> Node {
    let written_knots = match written.map(|w| &w.value) {
        Some(Value::Map(e)) => e.iter().any(|(k, _)| k.name == "knots"),
        _ => false,
    };
    match &n.value {
        Value::Map(e) if !written_knots => Node::new(
            Value::Map(e.iter().filter(|(k, _)| k.name != "knots").cloned().collect()),
            n.pos,
        ),
        _ => n.clone(),
    }
}

fn robot(n: &Node, what: &str) -> Read<RobotSpec> {
    let f = n.fields(what, ROBOT_KEYS)?;
    let base = match f.opt("base", |n, w| n.word(w, &["fixed", "free_flyer"]))? {
        Some(w) if w.value == "free_flyer" => Base::FreeFlyer,
        _ => Base::Fixed,
    };
    Ok(RobotSpec {
        urdf: f.with("urdf", |n, w| n.string(w))?,
        srdf: f.opt("srdf", |n, w| n.string(w))?,
        base,
        strict: f.opt("strict", |n, w| n.bool(w))?.is_some_and(|b| b.value),
        armature: f.opt("armature", |n, w| {
            if n.is_seq() {
                let v = n.vector(w)?;
                return Ok(At::new(Armature::Values(v.value), v.pos));
            }
            let w = n.word(w, &["srdf"])?;
            Ok(At::new(Armature::Srdf, w.pos))
        })?,
        remove_subtrees: f
            .opt("remove_subtrees", |n, w| {
                n.seq(w)?
                    .iter()
                    .map(|j| j.string(&format!("{w}[]")))
                    .collect::<Read<Vec<_>>>()
            })?
            .unwrap_or_default(),
    })
}

fn state_ref(n: &Node, what: &str) -> Read<At<StateRef>> {
    if n.is_map() {
        let f = n.fields(what, &["trajectory"])?;
        let file = f.with("trajectory", |n, w| n.string(w))?;
        return Ok(At::new(StateRef::Trajectory(file.value), file.pos));
    }
    if n.is_seq() {
        let v = n.vector(what)?;
        return Ok(At::new(StateRef::Values(v.value), v.pos));
    }
    let s = n.string(what)?;
    let r = match s.value.as_str() {
        "x0" => StateRef::X0,
        "neutral" => StateRef::Neutral,
        p => StateRef::Posture(p.to_string()),
    };
    Ok(At::new(r, s.pos))
}

fn force_frame(n: &Node, what: &str) -> Read<ForceFrame> {
    let w = n.word(what, &["local", "local_world_aligned", "world"])?;
    Ok(match w.value.as_str() {
        "local" => ForceFrame::Local,
        "world" => ForceFrame::World,
        _ => ForceFrame::LocalWorldAligned,
    })
}

fn contact_type(n: &Node, what: &str) -> Read<ContactType> {
    let w = n.word(what, &["point", "frame"])?;
    Ok(if w.value == "frame" {
        ContactType::Frame
    } else {
        ContactType::Point
    })
}

fn gains(n: &Node, what: &str) -> Read<At<[f64; 2]>> {
    let g = n.fixed::<2>(what)?;
    if let Some(i) = g.value.iter().position(|&x| x < 0.0) {
        return error(
            n.seq(what)?[i].pos,
            format!(
                "{what}[{i}]: {} is negative; the Baumgarte gains [kp, kd] must be ≥ 0",
                g.value[i]
            ),
        );
    }
    Ok(g)
}

fn contact_defaults(n: &Node) -> Read<ContactDefaults> {
    let f = n.fields("contact", CONTACT_DEFAULT_KEYS)?;
    Ok(ContactDefaults {
        kind: f.opt("type", contact_type)?.unwrap_or(ContactType::Point),
        gains: f.opt("gains", gains)?.unwrap_or(At::unplaced([0.0, 0.0])),
        force_frame: f
            .opt("force_frame", force_frame)?
            .unwrap_or(ForceFrame::LocalWorldAligned),
        damping: f.opt("damping", |n, w| n.non_negative(w))?.unwrap_or(At::unplaced(0.0)),
    })
}

/// The solver settings of a file without a `solver:` section.
pub(super) fn solver_defaults() -> SolverSpec {
    SolverSpec {
        kind: At::unplaced(SolverKind::Fddp),
        max_iter: At::unplaced(100),
        threshold: None,
        reg_init: None,
        init: None,
        sigma: None,
        warm_start: None,
        recursion: None,
        on_breakdown: None,
        noise: None,
        feasibility: None,
        qp: None,
    }
}

fn solver(n: Option<&Node>) -> Read<SolverSpec> {
    let mut s = solver_defaults();
    let Some(n) = n else { return Ok(s) };
    let f = n.fields("solver", SOLVER_KEYS)?;
    if let Some(w) = f.opt("kind", |n, w| n.word(w, SOLVER_KINDS))? {
        let kind = match w.value.as_str() {
            "ddp" => SolverKind::Ddp,
            "box_fddp" => SolverKind::BoxFddp,
            "risk_sensitive" => SolverKind::RiskSensitive,
            "sqp" => SolverKind::Sqp,
            _ => SolverKind::Fddp,
        };
        s.kind = At::new(kind, w.pos);
    }
    if let Some(m) = f.opt("max_iter", |n, w| n.count(w))? {
        s.max_iter = m;
    }
    s.threshold = f.opt("threshold", |n, w| n.positive(w))?;
    s.reg_init = f.opt("reg_init", |n, w| n.non_negative(w))?;
    if let Some(w) = f.opt("init", |n, w| n.word(w, &["cold", "x0", "quasi_static"]))? {
        let i = match w.value.as_str() {
            "cold" => Init::Cold,
            "x0" => Init::X0,
            _ => Init::QuasiStatic,
        };
        s.init = Some(At::new(i, w.pos));
    }
    s.sigma = f.opt("sigma", |n, w| n.f64(w))?;
    if let Some(w) = f.opt("warm_start", |n, w| n.word(w, WARM_STARTS))? {
        let ws = if w.value == "none" {
            WarmStart::None
        } else {
            WarmStart::Fddp
        };
        s.warm_start = Some(At::new(ws, w.pos));
    }
    if let Some(w) = f.opt("recursion", |n, w| n.word(w, RECURSIONS))? {
        let r = match w.value.as_str() {
            "ral2021" => Recursion::Ral2021,
            "whittle" => Recursion::Whittle,
            _ => Recursion::Exact,
        };
        s.recursion = Some(At::new(r, w.pos));
    }
    if let Some(w) = f.opt("on_breakdown", |n, w| n.word(w, ON_BREAKDOWN))? {
        let b = if w.value == "keep_last_gains" {
            OnBreakdown::KeepLastGains
        } else {
            OnBreakdown::Fail
        };
        if b == OnBreakdown::KeepLastGains && s.recursion.as_ref().map(|r| r.value) != Some(Recursion::Ral2021) {
            return error(
                w.pos,
                format!(
                    "{}: `keep_last_gains` is what the `ral2021` recursion can do at its regularisation cap                      (the RA-L code's behaviour); give `recursion: ral2021`, or leave it out (the exact recursion                      fails with a typed error)",
                    f.name("on_breakdown")
                ),
            );
        }
        s.on_breakdown = Some(At::new(b, w.pos));
    }
    s.noise = f.opt("noise", noise)?;
    s.feasibility = f.opt("feasibility", |n, w| n.positive(w))?;
    s.qp = f.opt("qp", qp)?;
    if s.kind.value != SolverKind::Sqp {
        for key in ["feasibility", "qp"] {
            if let Some(v) = f.get(key) {
                return error(
                    v.pos,
                    format!(
                        "{}: `{key}` is a setting of the constrained solver (`kind: sqp`)",
                        f.name(key)
                    ),
                );
            }
        }
    }
    if s.kind.value == SolverKind::RiskSensitive {
        if s.noise.is_none() {
            return error(
                s.kind.pos,
                "solver.kind: the risk-sensitive solver needs a `noise:` section (the process noise, \
                 and the measurement if the state is not measured exactly)",
            );
        }
        if s.sigma.is_none() {
            return error(
                s.kind.pos,
                "solver.kind: the risk-sensitive solver needs `sigma:` (the risk sensitivity σ: > 0 risk-averse, \
                 < 0 risk-seeking, 0 risk-neutral)",
            );
        }
    }
    if s.noise.is_none() {
        // σ, the warm start and the recursion belong to the risk-sensitive solver, which needs the noise.
        for key in ["sigma", "warm_start", "recursion", "on_breakdown"] {
            if let Some(v) = f.get(key) {
                return error(
                    v.pos,
                    format!(
                        "{}: `{key}` is a setting of the risk-sensitive solver, but the solver section has no \
                         `noise:` (the uncertainty it plans against)",
                        f.name(key)
                    ),
                );
            }
        }
    }
    Ok(s)
}

fn qp(n: &Node, what: &str) -> Read<QpSpec> {
    let f = n.fields(what, QP_KEYS)?;
    Ok(QpSpec {
        tolerance: f.opt("tolerance", |n, w| n.positive(w))?,
        max_iter: f.opt("max_iter", |n, w| n.positive_count(w))?,
        verbose: f.opt("verbose", |n, w| n.bool(w))?.is_some_and(|b| b.value),
    })
}

/// Variances: a number ≥ 0, a list of them, or a mapping of state parts.
fn variances(n: &Node, what: &str) -> Read<At<Variances>> {
    let non_negative = |v: &[f64], nodes: &[Node]| -> Read<()> {
        match v.iter().position(|&x| x < 0.0) {
            Some(i) => error(
                nodes[i].pos,
                format!("{what}[{i}]: {} is negative; variances must be ≥ 0", v[i]),
            ),
            None => Ok(()),
        }
    };
    if n.is_seq() && n.seq(what)?.first().is_some_and(|r| r.is_seq()) {
        let m = n.rows(what)?;
        return Ok(At::new(Variances::Matrix(m.value), m.pos));
    }
    if n.is_seq() {
        let v = n.vector(what)?;
        non_negative(&v.value, n.seq(what)?)?;
        return Ok(At::new(Variances::List(v.value), v.pos));
    }
    if n.is_map() {
        let f = n.fields(what, STATE_GROUPS)?;
        let mut groups = Vec::new();
        for g in STATE_GROUPS {
            if let Some(v) = f.get(g) {
                let vals = variance_list(v, &f.name(g), |_| Ok(()))?;
                groups.push((At::new(g.to_string(), v.pos), vals));
            }
        }
        return Ok(At::new(Variances::Groups(groups), n.pos));
    }
    let x = match n.f64(what) {
        Ok(x) => x,
        Err(_) if !matches!(n.value, Value::Int(_) | Value::Float(_)) => {
            return error(
                n.pos,
                format!(
                    "{what}: expected variances (a number ≥ 0, a list of ndx numbers or a mapping of state parts), \
                     found {}",
                    n.kind()
                ),
            )
        }
        Err(e) => return Err(e),
    };
    if x.value < 0.0 {
        return x.error(format!("{what}: {} is negative; variances must be ≥ 0", x.value));
    }
    Ok(At::new(Variances::Scalar(x.value), x.pos))
}

pub(super) fn noise(n: &Node, what: &str) -> Read<NoiseSpec> {
    // The contact models are measurement noise (paper eq. 24): say where they go.
    if let Value::Map(entries) = &n.value {
        if let Some((k, _)) = entries.iter().find(|(k, _)| k.name == "contact") {
            return error(
                k.pos,
                format!(
                    "{what}: unknown key 'contact'; the contact-uncertainty models add to the measurement noise \
                     (paper eq. 24): write it under `measurement:`"
                ),
            );
        }
    }
    let f = n.fields(what, NOISE_KEYS)?;
    Ok(NoiseSpec {
        process: f.with("process", variances)?,
        measurement: f.opt("measurement", measurement)?,
        initial: f.opt("initial", variances)?,
    })
}

fn measurement(n: &Node, what: &str) -> Read<MeasurementSpec> {
    let f = n.fields(what, MEASUREMENT_KEYS)?;
    let form = match f.opt("form", |n, w| n.word(w, MEASUREMENT_FORMS))? {
        Some(w) => At::new(
            if w.value == "filtered" {
                FormSpec::Filtered
            } else {
                FormSpec::Predictor
            },
            w.pos,
        ),
        None => At::new(FormSpec::Predictor, n.pos),
    };
    // The full state with Γ_fs, or `jacobian` with the covariance of y.
    let jacobian = f.opt("jacobian", |n, w| n.rows(w))?;
    let full_state = match &jacobian {
        None => {
            if let Some(c) = f.get("covariance") {
                return error(
                    c.pos,
                    format!(
                        "{}: `covariance` is the noise of `y = F x + …` with a `jacobian`; the full state's is                          `full_state`",
                        f.name("covariance")
                    ),
                );
            }
            f.with("full_state", variances)?
        }
        Some(j) => {
            if let Some(fs) = f.get("full_state") {
                return error(
                    fs.pos,
                    format!(
                        "{}: with a `jacobian` the measurement noise is `covariance` (of the {} measured rows)",
                        f.name("full_state"),
                        j.value.len()
                    ),
                );
            }
            f.with("covariance", variances)?
        }
    };
    let contact = f.opt("contact", contact_noise)?;
    if let (Some(j), Some(_)) = (&jacobian, &contact) {
        return error(
            j.pos,
            format!(
                "{}: the contact-uncertainty models measure the full state; leave out `jacobian`",
                f.name("jacobian")
            ),
        );
    }
    Ok(MeasurementSpec {
        form,
        full_state,
        jacobian,
        contact,
    })
}

fn contact_noise(n: &Node, what: &str) -> Read<ContactNoiseSpec> {
    let f = n.fields(what, CONTACT_NOISE_KEYS)?;
    let w = f.with("model", |n, w| n.word(w, CONTACT_NOISE_MODELS))?;
    let kind = match w.value.as_str() {
        "uniform" => ContactNoiseKind::Uniform,
        "swing_joints" => ContactNoiseKind::SwingJoints,
        "unconstrained" => ContactNoiseKind::Unconstrained,
        _ => ContactNoiseKind::Contact,
    };
    let model = At::new(kind, w.pos);
    // One variance, or (foot models) one per axis.
    let per_axis = matches!(kind, ContactNoiseKind::Unconstrained | ContactNoiseKind::Contact);
    let foot = |key: &str| -> Read<Option<At<Vec<f64>>>> {
        let Some(v) = f.get(key) else { return Ok(None) };
        let w = f.name(key);
        let vals = variance_list(v, &w, |vals| {
            if !per_axis || vals.value.len() != 3 {
                return vals.error(format!(
                    "{w}: {} numbers; give {}",
                    vals.value.len(),
                    if per_axis {
                        "one variance or three (x, y, z)"
                    } else {
                        "one variance (the same on every joint of the swing legs)"
                    }
                ));
            }
            Ok(())
        })?;
        Ok(Some(vals))
    };
    let position = foot("position")?;
    let velocity = foot("velocity")?;
    match kind {
        ContactNoiseKind::Uniform => {
            for key in ["position", "velocity"] {
                if let Some(v) = f.get(key) {
                    return error(
                        v.pos,
                        format!(
                            "{}: the `uniform` model adds nothing to Γ_fs; `{key}` is for the other models",
                            f.name(key)
                        ),
                    );
                }
            }
        }
        ContactNoiseKind::SwingJoints => {
            for key in ["position", "velocity"] {
                if !f.has(key) {
                    return error(
                        n.pos,
                        format!(
                            "{what}: the key '{key}' is missing (the `swing_joints` model's variance on the \
                             swing legs' joint {key}s)"
                        ),
                    );
                }
            }
        }
        _ => {}
    }
    let after_touchdown = f.opt("after_touchdown", |n, w| n.count(w))?.unwrap_or(At::unplaced(4));
    if after_touchdown.value > MAX_KNOTS {
        return after_touchdown.error(format!(
            "{what}.after_touchdown: {} knots; a problem has at most {MAX_KNOTS}",
            after_touchdown.value
        ));
    }
    Ok(ContactNoiseSpec {
        model,
        position,
        velocity,
        after_touchdown,
    })
}

fn output(n: Option<&Node>) -> Read<OutputSpec> {
    let mut o = OutputSpec { dir: None, csv: true };
    let Some(n) = n else { return Ok(o) };
    let f = n.fields("output", OUTPUT_KEYS)?;
    o.dir = f.opt("dir", |n, w| n.string(w))?;
    if let Some(b) = f.opt("csv", |n, w| n.bool(w))? {
        o.csv = b.value;
    }
    Ok(o)
}

/// What phases and costs are read against: the cost library, the
/// templates and the contact defaults.
struct Context<'a> {
    library: &'a [(Key, Node)],
    templates: &'a [(Key, Node)],
    contact: &'a ContactDefaults,
}

/// How deep templates may refer to templates.
const MAX_DEPTH: usize = 16;

/// The longest horizon (and the most phases) a file may ask for: a guard
/// against sizes no one means, such as `knots: 1.0e7` for `1.0e-7`, which
/// would exhaust the memory instead of being reported (a Solo12 knot takes
/// about 0.3 MB).
pub const MAX_KNOTS: usize = 100_000;

/// The most facets of a linearised friction cone (each knot of each contact
/// holds a row per facet; Crocoddyl's examples use 4 to 16).
pub const MAX_FACETS: usize = 100;

/// `base`'s entries overridden by `over`'s (without the key `skip`).
fn merge(base: &Node, over: &[(Key, Node)], skip: &str, pos: Pos) -> Node {
    let mut entries: Vec<(Key, Node)> = match &base.value {
        Value::Map(e) => e.clone(),
        _ => Vec::new(),
    };
    for (k, v) in over {
        if k.name == skip {
            continue;
        }
        match entries.iter_mut().find(|(j, _)| j.name == k.name) {
            Some(slot) => *slot = (k.clone(), v.clone()),
            None => entries.push((k.clone(), v.clone())),
        }
    }
    Node::new(Value::Map(entries), pos)
}

fn lookup<'a>(table: &'a [(Key, Node)], name: &At<String>, what: &str, section: &str) -> Read<&'a Node> {
    match table.iter().find(|(k, _)| k.name == name.value) {
        Some((_, n)) => Ok(n),
        None => {
            let known: Vec<&str> = table.iter().map(|(k, _)| k.name.as_str()).collect();
            let hint = hint_or_list(&name.value, &known).replace("known keys", "known");
            name.error(format!("{what}: no {section} named '{}'{hint}", name.value))
        }
    }
}

impl Context<'_> {
    /// The phase `n` with its `use:` template applied (recursively).
    fn apply_template(&self, n: &Node, what: &str, depth: usize) -> Read<Node> {
        let Value::Map(entries) = &n.value else {
            return Ok(n.clone());
        };
        let Some((_, t)) = entries.iter().find(|(k, _)| k.name == "use") else {
            return Ok(n.clone());
        };
        if depth >= MAX_DEPTH {
            return error(t.pos, format!("{what}: templates refer to each other in a cycle"));
        }
        let name = t.string(&format!("{what}.use"))?;
        let base = lookup(self.templates, &name, &format!("{what}.use"), "template")?;
        if !base.is_map() {
            return error(
                base.pos,
                format!("templates.{}: expected a mapping, found {}", name.value, base.kind()),
            );
        }
        let base = self.apply_template(base, &format!("templates.{}", name.value), depth + 1)?;
        let mut merged = merge(&base, entries, "use", n.pos);
        // A phase made from a template is named after it unless it has a name.
        if let Value::Map(e) = &mut merged.value {
            if !e.iter().any(|(k, _)| k.name == "name") {
                let key = Key {
                    name: "name".into(),
                    pos: t.pos,
                };
                e.insert(0, (key, Node::new(Value::Str(name.value.clone()), t.pos)));
            }
        }
        Ok(merged)
    }

    /// The phase list with repetitions unrolled and templates applied.
    fn expand(&self, items: &[Node], what: &str, depth: usize) -> Read<Vec<Node>> {
        let mut out = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let w = format!("{what}[{i}]");
            if let Value::Map(entries) = &item.value {
                if entries.iter().any(|(k, _)| k.name == "repeat") {
                    if depth >= MAX_DEPTH {
                        return error(item.pos, format!("{w}: repetitions nested too deeply"));
                    }
                    let f = item.fields(&w, REPEAT_KEYS)?;
                    let times = f.with("repeat", |n, w| n.count(w))?;
                    let inner = f.with("phases", |n, w| n.seq(w))?;
                    let body = self.expand(inner, &f.name("phases"), depth + 1)?;
                    if body.is_empty() {
                        return error(item.pos, format!("{w}: a repetition of no phases"));
                    }
                    let total = times.value.saturating_mul(body.len()).saturating_add(out.len());
                    if total > MAX_KNOTS {
                        return times.error(format!(
                            "{}: {} repetitions of {} phases make {total} phases; a problem has at most {MAX_KNOTS} knots",
                            f.name("repeat"),
                            times.value,
                            body.len()
                        ));
                    }
                    for _ in 0..times.value {
                        out.extend(body.iter().cloned());
                    }
                    continue;
                }
            } else {
                return error(
                    item.pos,
                    format!("{w}: expected a phase (a mapping), found {}", item.kind()),
                );
            }
            out.push(self.apply_template(item, &w, 0)?);
        }
        Ok(out)
    }

    fn phase(&self, n: &Node, what: &str, terminal: bool) -> Read<PhaseSpec> {
        let entries = match &n.value {
            Value::Map(e) => e,
            _ => {
                return error(
                    n.pos,
                    format!("{what}: expected a phase (a mapping), found {}", n.kind()),
                )
            }
        };
        let has = |k: &str| entries.iter().any(|(j, _)| j.name == k);
        let (kind, name) = if has("impulse") {
            let f = n.fields(what, IMPULSE_PHASE_KEYS)?;
            let frames = f.with("impulse", frame_list)?;
            if frames.is_empty() {
                return error(
                    f.req("impulse")?.pos,
                    format!("{what}.impulse: an impulse needs at least one frame"),
                );
            }
            let kind = PhaseKind::Impulse(ImpulsePhase {
                frames,
                costs: self.costs(f.get("costs"), &f.name("costs"))?,
                restitution: restitution(&f)?,
                damping: f
                    .opt("damping", |n, w| n.non_negative(w))?
                    .unwrap_or(At::unplaced(1e-12)),
            });
            (kind, f.opt("name", |n, w| n.string(w))?)
        } else if has("schedule") {
            if terminal {
                return error(
                    n.pos,
                    format!("{what}: the terminal knot cannot be a schedule (give its contacts)"),
                );
            }
            let f = n.fields(what, SCHEDULE_PHASE_KEYS)?;
            let sf = f.req("schedule")?.fields(&f.name("schedule"), SCHEDULE_KEYS)?;
            let trajectory = sf.with("trajectory", |n, w| n.string(w))?;
            let d = self.contact;
            let kind = PhaseKind::Schedule(SchedulePhase {
                trajectory,
                contact: ContactSpec {
                    frame: At::unplaced(String::new()),
                    kind: d.kind,
                    gains: d.gains.clone(),
                    force_frame: d.force_frame,
                },
                costs: self.costs(f.get("costs"), &f.name("costs"))?,
                constraints: constraints(f.get("constraints"), &f.name("constraints"))?,
            });
            (kind, f.opt("name", |n, w| n.string(w))?)
        } else if has("model") {
            let f = n.fields(what, &phase_keys(MODEL_PHASE_KEYS, terminal))?;
            let m = f.req("model")?;
            let (model, params) = if m.is_str() {
                (m.string(&f.name("model"))?, Node::new(Value::Map(Vec::new()), m.pos))
            } else {
                let entries = m.entries(&f.name("model"))?;
                let Some((_, t)) = entries.iter().find(|(k, _)| k.name == "type") else {
                    return error(
                        m.pos,
                        format!("{}: the key 'type' (the model's name) is missing", f.name("model")),
                    );
                };
                let rest: Vec<(Key, Node)> = entries.iter().filter(|(k, _)| k.name != "type").cloned().collect();
                (
                    t.string(&format!("{}.type", f.name("model")))?,
                    Node::new(Value::Map(rest), m.pos),
                )
            };
            let knots = if terminal {
                None
            } else {
                Some(f.with("knots", |n, w| n.positive_count(w))?)
            };
            (
                PhaseKind::Model(ModelPhase { knots, model, params }),
                f.opt("name", |n, w| n.string(w))?,
            )
        } else {
            let f = n.fields(what, &phase_keys(CONTACT_PHASE_KEYS, terminal))?;
            let knots = if terminal {
                None
            } else {
                Some(f.with("knots", |n, w| n.positive_count(w))?)
            };
            let contacts = match f.get("contacts") {
                None => Vec::new(),
                Some(c) => {
                    let items = c.seq(&f.name("contacts"))?;
                    let mut v = Vec::with_capacity(items.len());
                    for (i, item) in items.iter().enumerate() {
                        v.push(self.contact_spec(item, &format!("{}[{i}]", f.name("contacts")))?);
                    }
                    v
                }
            };
            let swing = match f.get("swing") {
                None => Vec::new(),
                Some(s) if s.is_seq() => {
                    let mut v = Vec::new();
                    for (i, item) in s.seq("swing")?.iter().enumerate() {
                        v.push(swing(item, &format!("{}[{i}]", f.name("swing")))?);
                    }
                    v
                }
                Some(s) => vec![swing(s, &f.name("swing"))?],
            };
            let kind = PhaseKind::Contact(ContactPhase {
                knots,
                dt: f.opt("dt", |n, w| n.positive(w))?,
                contacts,
                swing,
                com: f.opt("com", com)?,
                costs: self.costs(f.get("costs"), &f.name("costs"))?,
                constraints: constraints(f.get("constraints"), &f.name("constraints"))?,
            });
            (kind, f.opt("name", |n, w| n.string(w))?)
        };
        Ok(PhaseSpec { name, kind, pos: n.pos })
    }

    fn impact(&self, n: &Node, what: &str) -> Read<ImpactSpec> {
        let f = n.fields(what, IMPACT_KEYS)?;
        Ok(ImpactSpec {
            costs: self.costs(f.get("costs"), &f.name("costs"))?,
            restitution: restitution(&f)?,
            damping: f
                .opt("damping", |n, w| n.non_negative(w))?
                .unwrap_or(At::unplaced(1e-12)),
            pos: n.pos,
        })
    }

    fn contact_spec(&self, n: &Node, what: &str) -> Read<ContactSpec> {
        let d = self.contact;
        if !n.is_map() {
            return Ok(ContactSpec {
                frame: n.string(what)?,
                kind: d.kind,
                gains: d.gains.clone(),
                force_frame: d.force_frame,
            });
        }
        let f = n.fields(what, CONTACT_KEYS)?;
        Ok(ContactSpec {
            frame: f.with("frame", |n, w| n.string(w))?,
            kind: f.opt("type", contact_type)?.unwrap_or(d.kind),
            gains: f.opt("gains", gains)?.unwrap_or_else(|| d.gains.clone()),
            force_frame: f.opt("force_frame", force_frame)?.unwrap_or(d.force_frame),
        })
    }

    /// A list of costs: names from the library, `{use: name, …overrides}`, or inline costs.
    fn costs(&self, n: Option<&Node>, what: &str) -> Read<Vec<CostSpec>> {
        let Some(n) = n else { return Ok(Vec::new()) };
        let items = n.seq(what)?;
        let mut out: Vec<CostSpec> = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let w = format!("{what}[{i}]");
            let (node, name) = if item.is_str() {
                let name = item.string(&w)?;
                let base = lookup(self.library, &name, &w, "cost in the `costs:` library")?;
                (base.clone(), Some(name))
            } else if let Value::Map(entries) = &item.value {
                match entries.iter().find(|(k, _)| k.name == "use") {
                    Some((_, u)) => {
                        let name = u.string(&format!("{w}.use"))?;
                        let base = lookup(self.library, &name, &format!("{w}.use"), "cost in the `costs:` library")?;
                        (merge(base, entries, "use", item.pos), Some(name))
                    }
                    None => (item.clone(), None),
                }
            } else {
                return error(
                    item.pos,
                    format!("{w}: expected a cost name or a cost (a mapping), found {}", item.kind()),
                );
            };
            // A cost of the library is read (and its errors are named) where it is written.
            let cw = match &name {
                Some(n) if item.is_str() => format!("costs.{}", n.value),
                _ => w.clone(),
            };
            let c = cost(&node, &cw, name)?;
            if out.iter().any(|p| p.name.value == c.name.value) {
                return error(
                    item.pos,
                    format!(
                        "{w}: a cost named '{}' is already in this list; give it another `name:`",
                        c.name.value
                    ),
                );
            }
            out.push(c);
        }
        Ok(out)
    }
}

fn restitution(f: &Fields<'_>) -> Read<At<f64>> {
    let r = f
        .opt("restitution", |n, w| n.non_negative(w))?
        .unwrap_or(At::unplaced(0.0));
    if r.value > 1.0 {
        return r.error(format!("{}: {} is above 1", f.name("restitution"), r.value));
    }
    Ok(r)
}

fn frame_list(n: &Node, what: &str) -> Read<Vec<At<String>>> {
    let items = n.seq(what)?;
    let mut v: Vec<At<String>> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let s = item.string(&format!("{what}[{i}]"))?;
        if v.iter().any(|p| p.value == s.value) {
            return s.error(format!("{what}[{i}]: the frame '{}' is listed twice", s.value));
        }
        v.push(s);
    }
    Ok(v)
}

fn swing(n: &Node, what: &str) -> Read<SwingSpec> {
    let f = n.fields(what, SWING_KEYS)?;
    let frames = f.with("frames", frame_list)?;
    if frames.is_empty() {
        return error(f.req("frames")?.pos, format!("{what}.frames: no frames"));
    }
    let profile = match f.opt("profile", |n, w| n.word(w, &["triangle", "sine", "cycloid"]))? {
        Some(w) if w.value == "sine" => Profile::Sine,
        Some(w) if w.value == "cycloid" => Profile::Cycloid,
        _ => Profile::Triangle,
    };
    Ok(SwingSpec {
        frames,
        step: f.opt("step", |n, w| n.fixed::<3>(w))?.unwrap_or(At::unplaced([0.0; 3])),
        height: f.opt("height", |n, w| n.non_negative(w))?.unwrap_or(At::unplaced(0.0)),
        profile,
        land_z: f.opt("land_z", |n, w| n.f64(w))?,
    })
}

fn com(n: &Node, what: &str) -> Read<At<ComSpec>> {
    if n.is_seq() {
        let p = n.fixed::<3>(what)?;
        return Ok(At::new(ComSpec::Point(p.value), p.pos));
    }
    if n.is_str() {
        let w = n.word(what, COM_WORDS)?;
        let c = if w.value == "anchor" {
            ComSpec::Anchor
        } else {
            ComSpec::FollowFeet
        };
        return Ok(At::new(c, w.pos));
    }
    let f = n.fields(what, COM_KEYS)?;
    f.exclusive(&["ramp", "offset"])?;
    if let Some(d) = f.opt("ramp", |n, w| n.fixed::<3>(w))? {
        return Ok(At::new(ComSpec::Ramp(d.value), n.pos));
    }
    match f.opt("offset", |n, w| n.fixed::<3>(w))? {
        Some(d) => Ok(At::new(ComSpec::Offset(d.value), n.pos)),
        None => error(
            n.pos,
            format!("{what}: expected 'ramp: [dx, dy, dz]' or 'offset: [dx, dy, dz]'"),
        ),
    }
}

fn frame_sel(f: &Fields<'_>) -> Read<FrameSel> {
    f.exclusive(&["frame", "for_each"])?;
    if let Some(s) = f.opt("frame", |n, w| n.string(w))? {
        return Ok(FrameSel::Named(s));
    }
    match f.opt("for_each", |n, w| n.word(w, &["contact", "swing"]))? {
        Some(w) if w.value == "swing" => Ok(FrameSel::EachSwing),
        Some(_) => Ok(FrameSel::EachContact),
        None => error(
            f.pos(),
            format!(
                "{}: give the frame (`frame: NAME`) or `for_each: contact` / `for_each: swing`",
                f.what()
            ),
        ),
    }
}

/// A kind of tagged mapping: its name and the keys it adds.
type Kinds = [(&'static str, &'static [&'static str])];

/// A tagged mapping as read: its entries, its kind, the keys the kind adds.
type Tagged<'n> = (&'n [(Key, Node)], At<String>, &'static [&'static str]);

/// The entries of a mapping whose `tag` key names its kind among `kinds`
/// (a cost's `residual:`, a constraint's `constraint:`): the entries, the
/// kind, and the keys that kind adds. `noun` names the mapping in messages.
fn tagged<'n>(n: &'n Node, what: &str, noun: &str, tag: &str, kinds: &Kinds) -> Read<Tagged<'n>> {
    let Value::Map(entries) = &n.value else {
        return error(
            n.pos,
            format!("{what}: expected {noun} (a mapping), found {}", n.kind()),
        );
    };
    let names: Vec<&str> = kinds.iter().map(|(k, _)| *k).collect();
    let Some((_, t)) = entries.iter().find(|(k, _)| k.name == tag) else {
        return error(
            n.pos,
            format!("{what}: the key '{tag}' is missing (one of {})", names.join(", ")),
        );
    };
    let kind = t.word(&format!("{what}.{tag}"), &names)?;
    let extra = kinds
        .iter()
        .find(|(k, _)| *k == kind.value)
        .map_or(&[][..], |(_, e)| *e);
    Ok((entries, kind, extra))
}

fn cost(n: &Node, what: &str, library_name: Option<At<String>>) -> Read<CostSpec> {
    let (_, kind, extra) = tagged(n, what, "a cost", "residual", RESIDUALS)?;
    let keys: Vec<&'static str> = COST_KEYS.iter().chain(extra.iter()).copied().collect();
    let f = n.fields(what, &keys)?;
    let residual = match kind.value.as_str() {
        "state" => ResidualSpec::State {
            reference: f.opt("reference", state_ref)?,
        },
        "control" => ResidualSpec::Control {
            reference: f.opt("reference", |n, w| n.vector(w))?,
        },
        "frame_translation" => ResidualSpec::FrameTranslation {
            frame: frame_sel(&f)?,
            reference: f.opt("reference", |n, w| n.fixed::<3>(w))?,
        },
        "frame_placement" => {
            let reference = f.opt("reference", placement)?;
            let rotation = f.opt("rotation", quaternion)?;
            if let (Some(_), Some(r)) = (&reference, &rotation) {
                return r.error(format!(
                    "{what}.rotation: `reference` already gives the rotation; give one or the other"
                ));
            }
            ResidualSpec::FramePlacement {
                frame: frame_sel(&f)?,
                reference,
                rotation,
            }
        }
        "frame_rotation" => ResidualSpec::FrameRotation {
            frame: frame_sel(&f)?,
            reference: f.opt("reference", quaternion)?,
        },
        "frame_velocity" => ResidualSpec::FrameVelocity {
            frame: frame_sel(&f)?,
            reference: f.opt("reference", |n, w| n.fixed::<6>(w))?,
            reference_frame: f.opt("reference_frame", force_frame)?.unwrap_or(ForceFrame::Local),
        },
        "com_position" => ResidualSpec::ComPosition {
            reference: f.opt("reference", |n, w| n.fixed::<3>(w))?,
        },
        "contact_force" => ResidualSpec::ContactForce {
            frame: frame_sel(&f)?,
            reference: f.opt("reference", |n, w| n.vector(w))?,
        },
        "friction_cone" => {
            let (facets, normal_force) = cone_keys(&f)?;
            ResidualSpec::FrictionCone {
                frame: frame_sel(&f)?,
                mu: f.with("mu", |n, w| n.positive(w))?,
                facets,
                inner: f.opt("inner", |n, w| n.bool(w))?.is_some_and(|b| b.value),
                normal_force,
            }
        }
        "wrench_cone" => {
            let (facets, normal_force) = cone_keys(&f)?;
            let sole = f.with("box", |n, w| n.fixed::<2>(w))?;
            if let Some(bad) = sole.value.iter().find(|s| **s <= 0.0) {
                return sole.error(format!(
                    "{}: the sole's [length, width] must be positive, found {bad}",
                    f.name("box")
                ));
            }
            ResidualSpec::WrenchCone {
                frame: frame_sel(&f)?,
                mu: f.with("mu", |n, w| n.positive(w))?,
                sole,
                facets,
                inner: f.opt("inner", |n, w| n.bool(w))?.is_some_and(|b| b.value),
                normal_force,
            }
        }
        "centroidal_momentum" => ResidualSpec::CentroidalMomentum {
            reference: f.opt("reference", |n, w| n.fixed::<6>(w))?,
        },
        _ => ResidualSpec::ImpulseCom,
    };
    let name = match f.opt("name", |n, w| n.string(w))? {
        Some(s) => s,
        None => library_name.unwrap_or_else(|| At::new(kind.value.clone(), kind.pos)),
    };
    Ok(CostSpec {
        name,
        residual: At::new(residual, kind.pos),
        activation: f.opt("activation", activation)?,
        weight: f.opt("weight", |n, w| n.non_negative(w))?.unwrap_or(At::unplaced(1.0)),
    })
}

/// The `facets` (even, 2 ≤ n ≤ [`MAX_FACETS`], default 4) and `normal_force`
/// (`[min, max]`, `0 ≤ min ≤ max`, default `[0, .inf]`) of a linearised cone.
fn cone_keys(f: &Fields<'_>) -> Read<(At<usize>, At<[f64; 2]>)> {
    let facets = f.opt("facets", |n, w| n.count(w))?.unwrap_or(At::unplaced(4));
    if facets.value < 2 || facets.value % 2 != 0 || facets.value > MAX_FACETS {
        return facets.error(format!(
            "{}: {} facets; the cone needs an even number, at least 2 and at most {MAX_FACETS}",
            f.name("facets"),
            facets.value
        ));
    }
    let normal_force = match f.opt("normal_force", |n, w| n.bounds(w))? {
        None => At::unplaced([0.0, f64::INFINITY]),
        Some(b) => {
            let ok = b.value.len() == 2 && b.value[0] >= 0.0 && b.value[0] <= b.value[1];
            if !ok {
                return b.error(format!(
                    "{}: expected [min, max] with 0 ≤ min ≤ max, found {:?}",
                    f.name("normal_force"),
                    b.value
                ));
            }
            At::new([b.value[0], b.value[1]], b.pos)
        }
    };
    Ok((facets, normal_force))
}

/// A phase's `constraints:` list.
fn constraints(n: Option<&Node>, what: &str) -> Read<Vec<ConstraintSpec>> {
    let Some(n) = n else { return Ok(Vec::new()) };
    let items = n.seq(what)?;
    let mut out: Vec<ConstraintSpec> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let c = constraint(item, &format!("{what}[{i}]"))?;
        if out.iter().any(|p| p.name.value == c.name.value) {
            return error(
                item.pos,
                format!(
                    "{what}[{i}]: a constraint named '{}' is already in this list; give it another `name:`",
                    c.name.value
                ),
            );
        }
        out.push(c);
    }
    Ok(out)
}

fn constraint(n: &Node, what: &str) -> Read<ConstraintSpec> {
    let (entries, kind, extra) = tagged(n, what, "a constraint", "constraint", CONSTRAINTS)?;
    // `bounds` and `equality` take a residual, with that residual's keys.
    let residual_keys: &[&str] = match (kind.value.as_str(), entries.iter().any(|(k, _)| k.name == "residual")) {
        ("bounds" | "equality", true) => tagged(n, what, "a constraint", "residual", RESIDUALS)?.2,
        _ => &[],
    };
    let keys: Vec<&'static str> = ["name", "constraint"]
        .iter()
        .chain(extra.iter())
        .chain(residual_keys.iter())
        .copied()
        .collect();
    let f = n.fields(what, &keys)?;
    // The residual of `bounds` / `equality`, read as a cost's (without `lower`/`upper`).
    let residual = || -> Read<At<ResidualSpec>> {
        let rest: Vec<(Key, Node)> = entries
            .iter()
            .filter(|(k, _)| !["constraint", "lower", "upper"].contains(&k.name.as_str()))
            .cloned()
            .collect();
        if !rest.iter().any(|(k, _)| k.name == "residual") {
            return error(n.pos, format!("{what}: the key 'residual' is missing"));
        }
        Ok(cost(&Node::new(Value::Map(rest), n.pos), what, None)?.residual)
    };
    let spec = match kind.value.as_str() {
        "friction_cone" => ConstraintSpecKind::FrictionCone {
            frame: frame_sel(&f)?,
            mu: f.with("mu", |n, w| n.positive(w))?,
            min_normal: f
                .opt("min_normal", |n, w| n.non_negative(w))?
                .unwrap_or(At::unplaced(0.0)),
        },
        "control_bounds" => {
            f.exclusive(&["limit", "lower"])?;
            f.exclusive(&["limit", "upper"])?;
            let bounds = if let Some(l) = f.opt("limit", |n, w| {
                if n.is_seq() {
                    n.vector(w)
                } else {
                    n.positive(w).map(|x| At::new(vec![x.value], x.pos))
                }
            })? {
                if let Some(bad) = l.value.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                    return l.error(format!("{}: {bad} is not a positive limit", f.name("limit")));
                }
                Some((At::new(l.value.iter().map(|v| -v).collect(), l.pos), l))
            } else {
                match (f.opt("lower", |n, w| n.bounds(w))?, f.opt("upper", |n, w| n.bounds(w))?) {
                    (None, None) => None,
                    (Some(l), Some(u)) => Some((l, u)),
                    (Some(l), None) => return l.error(format!("{what}: `lower` without `upper` (or give `limit:`)")),
                    (None, Some(u)) => return u.error(format!("{what}: `upper` without `lower` (or give `limit:`)")),
                }
            };
            ConstraintSpecKind::ControlBounds { bounds }
        }
        "joint_limits" => ConstraintSpecKind::JointLimits {
            velocity: f.opt("velocity", |n, w| n.bool(w))?.is_some_and(|b| b.value),
        },
        "bounds" => {
            let lower = f.with("lower", |n, w| n.bounds(w))?;
            let upper = f.with("upper", |n, w| n.bounds(w))?;
            ConstraintSpecKind::Bounds {
                residual: residual()?,
                lower,
                upper,
            }
        }
        _ => ConstraintSpecKind::Equality { residual: residual()? },
    };
    if let ConstraintSpecKind::Bounds { lower, upper, .. }
    | ConstraintSpecKind::ControlBounds {
        bounds: Some((lower, upper)),
    } = &spec
    {
        if lower.value.len() != upper.value.len() {
            return upper.error(format!(
                "{what}: {} lower bounds but {} upper bounds",
                lower.value.len(),
                upper.value.len()
            ));
        }
        let bad = |i: &usize| {
            let (l, u) = (lower.value[*i], upper.value[*i]);
            l.is_nan() || u.is_nan() || l > u
        };
        if let Some(i) = (0..lower.value.len()).find(bad) {
            return lower.error(format!(
                "{what}: lower bound {} is above upper bound {} (row {i})",
                lower.value[i], upper.value[i]
            ));
        }
    }
    let name = match f.opt("name", |n, w| n.string(w))? {
        Some(s) => s,
        None => At::new(kind.value.clone(), kind.pos),
    };
    Ok(ConstraintSpec {
        name,
        kind: At::new(spec, kind.pos),
    })
}

fn quaternion(n: &Node, what: &str) -> Read<At<[f64; 4]>> {
    let q = n.fixed::<4>(what)?;
    let norm = q.value.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-6 {
        return q.error(format!("{what}: the quaternion (x, y, z, w) has norm {norm}, not 1"));
    }
    Ok(q)
}

fn placement(n: &Node, what: &str) -> Read<At<([f64; 3], [f64; 4])>> {
    let f = n.fields(what, &["translation", "rotation"])?;
    let t = f.with("translation", |n, w| n.fixed::<3>(w))?;
    let r = f
        .opt("rotation", quaternion)?
        .unwrap_or(At::unplaced([0.0, 0.0, 0.0, 1.0]));
    Ok(At::new((t.value, r.value), n.pos))
}

fn weights(n: &Node, what: &str) -> Read<At<Weights>> {
    if n.is_seq() {
        let v = n.vector(what)?;
        if let Some(i) = v.value.iter().position(|&w| w < 0.0) {
            return error(
                n.seq(what)?[i].pos,
                format!("{what}[{i}]: {} is negative; weights must be ≥ 0", v.value[i]),
            );
        }
        return Ok(At::new(Weights::List(v.value), v.pos));
    }
    let f = n.fields(what, STATE_GROUPS)?;
    let mut groups = Vec::new();
    for g in STATE_GROUPS {
        if let Some(v) = f.get(g) {
            let w = f.name(g);
            let vals = if v.is_seq() {
                v.vector(&w)?
            } else {
                let x = v.f64(&w)?;
                At::new(vec![x.value], x.pos)
            };
            if vals.value.iter().any(|&x| x < 0.0) {
                return vals.error(format!("{w}: weights must be ≥ 0, found {:?}", vals.value));
            }
            groups.push((At::new(g.to_string(), v.pos), vals));
        }
    }
    Ok(At::new(Weights::Groups(groups), n.pos))
}

fn bounds(n: &Node, what: &str) -> Read<At<Bounds>> {
    if n.is_str() {
        let w = n.word(what, &["state_limits", "cone"])?;
        let b = if w.value == "cone" {
            Bounds::Cone
        } else {
            Bounds::StateLimits
        };
        return Ok(At::new(b, w.pos));
    }
    let f = n.fields(what, &["lower", "upper"])?;
    let lower = f.with("lower", |n, w| n.bounds(w))?;
    let upper = f.with("upper", |n, w| n.bounds(w))?;
    if lower.value.len() != upper.value.len() {
        return upper.error(format!(
            "{what}: {} lower and {} upper bounds",
            lower.value.len(),
            upper.value.len()
        ));
    }
    if let Some(i) = (0..lower.value.len()).find(|&i| lower.value[i] > upper.value[i]) {
        return upper.error(format!(
            "{what}: lower[{i}] = {} is above upper[{i}] = {}",
            lower.value[i], upper.value[i]
        ));
    }
    Ok(At::new(
        Bounds::Given {
            lower: lower.value,
            upper: upper.value,
        },
        n.pos,
    ))
}

fn activation(n: &Node, what: &str) -> Read<At<ActivationSpec>> {
    if n.is_str() {
        let w = n.word(what, ACTIVATIONS)?;
        if w.value != "quad" {
            return w.error(format!(
                "{what}: '{}' needs parameters: write `{{{}: …}}`",
                w.value, w.value
            ));
        }
        return Ok(At::new(ActivationSpec::Quad, w.pos));
    }
    let entries = n.entries(what)?;
    let [(k, v)] = entries else {
        return error(
            n.pos,
            format!(
                "{what}: expected one activation, e.g. `{{weighted_quad: [...]}}`; found {} keys",
                entries.len()
            ),
        );
    };
    let w = format!("{what}.{}", k.name);
    let a = match k.name.as_str() {
        "quad" => ActivationSpec::Quad,
        "weighted_quad" => ActivationSpec::WeightedQuad(weights(v, &w)?),
        "barrier" => ActivationSpec::Barrier(bounds(v, &w)?),
        "weighted_barrier" => {
            let f = v.fields(&w, &["bounds", "weights"])?;
            ActivationSpec::WeightedBarrier(f.with("bounds", bounds)?, f.with("weights", weights)?)
        }
        "smooth1_norm" | "smooth2_norm" => {
            let f = v.fields(&w, &["eps"])?;
            let eps = f.with("eps", |n, w| n.positive(w))?;
            if k.name == "smooth1_norm" {
                ActivationSpec::Smooth1Norm(eps)
            } else {
                ActivationSpec::Smooth2Norm(eps)
            }
        }
        other => {
            return error(
                k.pos,
                format!(
                    "{what}: unknown activation '{other}'{}",
                    crate::tree::hint(other, ACTIVATIONS)
                ),
            )
        }
    };
    Ok(At::new(a, k.pos))
}

/// One variance or a list of them at `v`, each ≥ 0 (a list is first checked by `on_list`).
fn variance_list(v: &Node, w: &str, on_list: impl Fn(&At<Vec<f64>>) -> Read<()>) -> Read<At<Vec<f64>>> {
    if v.is_seq() {
        let vals = v.vector(w)?;
        on_list(&vals)?;
        if let Some(i) = vals.value.iter().position(|&x| x < 0.0) {
            return error(
                v.seq(w)?[i].pos,
                format!("{w}[{i}]: {} is negative; variances must be ≥ 0", vals.value[i]),
            );
        }
        Ok(vals)
    } else {
        let x = v.f64(w)?;
        if x.value < 0.0 {
            return x.error(format!("{w}: {} is negative; variances must be ≥ 0", x.value));
        }
        Ok(At::new(vec![x.value], x.pos))
    }
}
