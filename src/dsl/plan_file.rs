//! Plan files: a contact plan and the kino-dynamic planner's settings, in
//! YAML, read into the [`crate::plan`] types with errors that point at the
//! line (see the book's planning chapter for the format).
//!
//! ```yaml
//! name: solo12-trot
//! robot: {urdf: ../robots/solo12.urdf, srdf: ../robots/solo12.srdf, posture: standing}
//! plan:
//!   dt: 0.01
//!   knots: 300
//!   feet: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
//!   swings:                       # feet in the air over knots [a, b)
//!     - {feet: [FR_FOOT, HL_FOOT], knots: [26, 50]}
//!   step: [0.0864, 0.0, 0.0]      # each swing lands this far from the lift-off point
//!                                 # (a swing's own `step:` overrides it)
//!   com_shift: [0.605, 0.0, 0.0]  # the goal CoM, from the initial one
//! ```
//!
//! Optional keys of `plan`: `friction` (0.7), `reach` (none), `final_rest`
//! (true), `swing_height` (0.05 m), `momentum_tol` (1e-3), `max_rounds` (8).
//! The initial footholds are the feet's positions in the initial posture.

use std::path::Path;
use std::sync::Arc;

use super::robot;
use super::source::{Source, SpecError};
use super::spec::{Base, RobotSpec};
use super::tree::{hint_or_list, At, Node, ROOT};
use crate::multibody::algorithms::{forward_kinematics, update_frame_placements};
use crate::multibody::{Data, Model};
use crate::plan::{CentroidalProblem, ContactPlan, KinodynamicSettings, Swing};

/// A plan file, read and checked against its robot.
#[derive(Debug)]
pub struct PlanFile {
    /// The plan's name.
    pub name: String,
    /// The robot.
    pub robot: Arc<Model>,
    /// Its URDF file (resolved from the plan file).
    pub urdf: std::path::PathBuf,
    /// The initial configuration (the posture).
    pub q0: Vec<f64>,
    /// The centroidal problem (contact plan, mass, CoM, friction, reach).
    pub problem: CentroidalProblem,
    /// The kino-dynamic loop's settings.
    pub settings: KinodynamicSettings,
}

const TOP: &[&str] = &["name", "robot", "plan"];
const ROBOT: &[&str] = &["urdf", "srdf", "posture"];
const PLAN: &[&str] = &[
    "dt",
    "knots",
    "feet",
    "swings",
    "step",
    "com_shift",
    "friction",
    "reach",
    "final_rest",
    "swing_height",
    "momentum_tol",
    "max_rounds",
];

/// Reads the plan file at `path`.
///
/// # Errors
/// A [`SpecError`] with the file, line and column of the first problem: a
/// syntax error, an unknown or missing key, a bad number, a foot that is not
/// a frame of the robot, a swing outside the horizon or on an undeclared
/// foot, an unknown posture.
pub fn read_plan(path: impl AsRef<Path>) -> Result<PlanFile, SpecError> {
    let src = Source::read(path)?;
    from_source(&src)
}

/// Reads the plan in `src`.
pub fn from_source(src: &Source) -> Result<PlanFile, SpecError> {
    let tree = src.tree()?;
    let e = |e| src.tree_error(e);
    let top = tree.fields(ROOT, TOP).map_err(e)?;
    let name = top
        .opt("name", |n, w| n.string(w))
        .map_err(e)?
        .map_or_else(|| "plan".to_string(), |s| s.value);
    let rn = top.req("robot").map_err(e)?;
    let rf = rn.fields("robot", ROBOT).map_err(e)?;
    let spec = RobotSpec {
        urdf: rf.with("urdf", |n, w| n.string(w)).map_err(e)?,
        srdf: rf.opt("srdf", |n, w| n.string(w)).map_err(e)?,
        base: Base::FreeFlyer,
        strict: false,
        armature: None,
        remove_subtrees: Vec::new(),
    };
    let posture = rf.with("posture", |n, w| n.string(w)).map_err(e)?;
    let robot = robot::load(&spec, src)?;
    let q0 = match robot.postures.iter().find(|(n, _)| *n == posture.value) {
        Some((_, q)) => q.clone(),
        None => {
            let known: Vec<&str> = robot.postures.iter().map(|(n, _)| n.as_str()).collect();
            return Err(unknown(
                src,
                &posture,
                "robot.posture: no posture named",
                &known,
                "known",
            ));
        }
    };
    let model = robot.model;
    let pn = top.req("plan").map_err(e)?;
    let pf = pn.fields("plan", PLAN).map_err(e)?;
    let dt = pf.with("dt", |n, w| n.positive(w)).map_err(e)?.value;
    let knots = pf.with("knots", |n, w| n.positive_count(w)).map_err(e)?.value;
    let feet_nodes = pf.with("feet", |n, w| n.seq(w)).map_err(e)?;
    let mut feet: Vec<At<String>> = Vec::new();
    for (i, n) in feet_nodes.iter().enumerate() {
        let f = n.string(&format!("plan.feet[{i}]")).map_err(e)?;
        if model.frame_id(&f.value).is_none() {
            let known: Vec<&str> = model.frames.iter().map(|fr| fr.name.as_str()).collect();
            let what = format!("plan.feet[{i}]: the robot has no frame");
            return Err(unknown(src, &f, &what, &known, "known frames"));
        }
        if feet.iter().any(|g| g.value == f.value) {
            return Err(src.error_at(f.pos, format!("plan.feet[{i}]: '{}' is listed twice", f.value)));
        }
        feet.push(f);
    }
    let names: Vec<&str> = feet.iter().map(|f| f.value.as_str()).collect();
    let mut swings = Vec::new();
    for (i, n) in pf.with("swings", |n, w| n.seq(w)).map_err(e)?.iter().enumerate() {
        let what = format!("plan.swings[{i}]");
        let sf = n.fields(&what, &["feet", "knots", "step"]).map_err(e)?;
        let range = swing_knots(&sf, src, &what, knots)?;
        let own_step = sf.opt("step", |n, w| n.fixed::<3>(w)).map_err(e)?.map(|s| s.value);
        for (j, fnode) in sf.with("feet", |n, w| n.seq(w)).map_err(e)?.iter().enumerate() {
            let f = fnode.string(&format!("{what}.feet[{j}]")).map_err(e)?;
            let Some(k) = names.iter().position(|n| *n == f.value) else {
                let what = format!("{what}.feet[{j}]: not one of plan.feet:");
                return Err(unknown(src, &f, &what, &names, "plan.feet"));
            };
            swings.push((k, range.clone(), own_step));
        }
    }
    let step = pf.with("step", |n, w| n.fixed::<3>(w)).map_err(e)?.value;
    let swings: Vec<Swing> = swings
        .into_iter()
        .map(|(foot, knots, s)| Swing {
            foot,
            knots,
            step: s.unwrap_or(step),
        })
        .collect();
    let shift = pf.with("com_shift", |n, w| n.fixed::<3>(w)).map_err(e)?.value;
    // Initial footholds and CoM from the posture.
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q0);
    update_frame_placements(&model, &mut data);
    let feet_start: Vec<[f64; 3]> = feet
        .iter()
        .map(|f| {
            let p = data.oMf[model.frame_id(&f.value).unwrap_or(0)].translation;
            [p.x, p.y, p.z]
        })
        .collect();
    let (mass, com) = crate::multibody::algorithms::mass_and_com_placed(&model, &data);
    let com0 = [com.x, com.y, com.z];
    let goal = [0, 1, 2].map(|k| com0[k] + shift[k]);
    let here = |m: String| src.error_at(pn.pos, format!("plan: {m}"));
    let plan = ContactPlan::from_swings(
        names.iter().map(|s| s.to_string()).collect(),
        &feet_start,
        knots,
        dt,
        &swings,
    )
    .map_err(|x| here(x.to_string()))?;
    let mut problem = CentroidalProblem::new(plan, mass, com0, goal).map_err(|x| here(x.to_string()))?;
    if let Some(mu) = pf.opt("friction", |n, w| n.positive(w)).map_err(e)? {
        problem.friction = mu.value;
    }
    problem.max_reach = pf.opt("reach", |n, w| n.positive(w)).map_err(e)?.map(|r| r.value);
    if let Some(b) = pf.opt("final_rest", |n, w| n.bool(w)).map_err(e)? {
        problem.final_rest = b.value;
    }
    let mut settings = KinodynamicSettings::default();
    if let Some(h) = pf.opt("swing_height", |n, w| n.non_negative(w)).map_err(e)? {
        settings.whole_body.swing_height = h.value;
    }
    if let Some(t) = pf.opt("momentum_tol", |n, w| n.positive(w)).map_err(e)? {
        settings.momentum_tol = t.value;
    }
    if let Some(r) = pf.opt("max_rounds", |n, w| n.positive_count(w)).map_err(e)? {
        settings.max_rounds = r.value;
    }
    Ok(PlanFile {
        name,
        urdf: src.resolve(&spec.urdf.value),
        robot: model,
        q0,
        problem,
        settings,
    })
}

/// "`what` 'name'; did you mean …?" at the name.
fn unknown(src: &Source, name: &At<String>, what: &str, known: &[&str], list: &str) -> SpecError {
    let hint = hint_or_list(&name.value, known).replace("known keys", list);
    src.error_at(name.pos, format!("{what} '{}'{hint}", name.value))
}

/// The `knots: [a, b]` of a swing, inside `0..knots` and non-empty.
fn swing_knots(
    f: &crocus_spec::tree::Fields<'_>,
    src: &Source,
    what: &str,
    knots: usize,
) -> Result<std::ops::Range<usize>, SpecError> {
    let n: &Node = f.req("knots").map_err(|e| src.tree_error(e))?;
    let v = n.vector(&format!("{what}.knots")).map_err(|e| src.tree_error(e))?;
    let ok = v.value.len() == 2 && v.value.iter().all(|x| *x >= 0.0 && x.fract() == 0.0);
    if !ok {
        return Err(src.error_at(
            v.pos,
            format!(
                "{what}.knots: expected [first, end) as two knot indices, not {:?}",
                v.value
            ),
        ));
    }
    let (a, b) = (v.value[0] as usize, v.value[1] as usize);
    if a >= b || b > knots {
        return Err(src.error_at(
            v.pos,
            format!("{what}.knots: [{a}, {b}) is empty or outside the {knots} knots of the plan"),
        ));
    }
    Ok(a..b)
}
