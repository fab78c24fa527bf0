//! The whole-body (kinematic) stage: joint trajectories whose CoM, centroidal
//! momentum and feet follow a centroidal plan, found with crocus itself — a
//! [`KinematicModel`] per knot (`x = q`, `u = v`, `q⁺ = q ⊕ v dt`) solved by
//! FDDP.
//!
//! Per knot `t < N`, with weights from [`WholeBodyWeights`]:
//!
//! - the CoM on the plan's `c_t`;
//! - the momentum `A_g(q_t) v_t` on the plan's `(l_{t+1}, k_{t+1})` (the
//!   plan's semi-implicit step `c_{t+1} = c_t + dt l_{t+1}/m` is the
//!   kinematic `c(q_t ⊕ v_t dt) ≈ c(q_t) + dt J_c v_t`);
//! - each foot on its foothold while it stands, and on a swing profile
//!   between two footholds otherwise: at the fraction `s` of the swing, the
//!   minimum-jerk point `10s³ − 15s⁴ + 6s⁵` of the line raised by
//!   `64 s³(1 − s)³ h` (at rest at lift-off and touchdown);
//! - the posture on the initial one (base orientation and joints) and small
//!   velocities.
//!
//! The terminal knot keeps the CoM, the feet and the posture.

use std::sync::Arc;

use nalgebra::{Vector3, Vector6};

use super::{CentroidalPlan, ContactPlan, PlanError};
use crate::action::multibody::KinematicModel;
use crate::multibody::centroidal::{centroidal_momentum_matrix, CentroidalData};
use crate::multibody::{Data, JointKind, Model};
use crate::pieces::activation::Activation;
use crate::pieces::cost::CostSum;
use crate::pieces::residual::{CentroidalMomentum, CoMPosition, FrameTranslation, StateResidual};
use crate::problem::ShootingProblem;
use crate::solver::{Fddp, Solver};
use crate::state::StateMultibody;

/// Weights of the whole-body stage (`½ w ‖r‖²` per term).
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyWeights {
    /// CoM on the plan.
    pub com: f64,
    /// Linear momentum on the plan.
    pub lmom: f64,
    /// Angular momentum on the plan.
    pub amom: f64,
    /// Feet on their footholds or swing profiles.
    pub feet: f64,
    /// Base orientation on the initial one.
    pub base_orientation: f64,
    /// Joint positions on the initial posture.
    pub posture: f64,
    /// Joint velocities (all of `v`) towards zero.
    pub velocity: f64,
}

impl Default for WholeBodyWeights {
    fn default() -> Self {
        Self {
            com: 1e4,
            lmom: 1e4,
            amom: 1e5,
            feet: 1e5,
            base_orientation: 1e-2,
            posture: 1e-1,
            velocity: 1e-3,
        }
    }
}

/// Settings of the whole-body stage.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodySettings {
    /// The cost's weights.
    pub weights: WholeBodyWeights,
    /// Height of the swing profile's apex above the line between footholds (m).
    pub swing_height: f64,
    /// FDDP's iteration limit.
    pub max_iter: usize,
}

impl Default for WholeBodySettings {
    fn default() -> Self {
        Self {
            weights: WholeBodyWeights::default(),
            swing_height: 0.05,
            max_iter: 200,
        }
    }
}

/// A whole-body reference: configurations and velocities per knot, and how
/// well its momentum follows the centroidal plan.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyPlan {
    /// Configurations `q_0 … q_N`.
    pub q: Vec<Vec<f64>>,
    /// Velocities `v_0 … v_{N−1}` (the controls), then zero at `N`.
    pub v: Vec<Vec<f64>>,
    /// The CoM of each `q_t`.
    pub com: Vec<[f64; 3]>,
    /// The centroidal momentum `A_g(q_t) v_t` (linear, angular) per knot.
    pub momentum: Vec<[f64; 6]>,
    /// `max_t |l_t − l_{t+1}^plan|` (kg·m/s).
    pub lmom_error: f64,
    /// `max_t |k_t − k_{t+1}^plan|` (kg·m²/s).
    pub amom_error: f64,
    /// `max_t |c(q_t) − c_t^plan|` (m).
    pub com_error: f64,
    /// The largest distance of a standing foot from its foothold (m).
    pub stance_error: f64,
    /// FDDP's iterations and whether it converged.
    pub iterations: usize,
    /// Whether FDDP met its stopping test.
    pub converged: bool,
}

/// The target of every foot at knot `t`: its foothold while it stands, the
/// swing profile otherwise.
pub fn foot_targets(plan: &ContactPlan, t: usize, height: f64) -> Vec<[f64; 3]> {
    let st = plan.stances();
    (0..plan.feet().len())
        .map(|foot| {
            let own = || st.iter().filter(move |s| s.foot == foot);
            if let Some(s) = own().find(|s| s.start <= t && t < s.end) {
                return s.position;
            }
            let prev = own().filter(|s| s.end <= t).max_by_key(|s| s.end);
            let next = own().filter(|s| s.start > t).min_by_key(|s| s.start);
            match (prev, next) {
                (Some(a), Some(b)) => {
                    let (t0, t1) = (a.end - 1, b.start);
                    let s = (t - t0) as f64 / (t1 - t0) as f64;
                    // Minimum jerk along the line, and a bump 64 s³(1 − s)³:
                    // the foot lifts off and lands at rest.
                    let m = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                    let mut p = [0, 1, 2].map(|k| a.position[k] + m * (b.position[k] - a.position[k]));
                    p[2] += 64.0 * (s * (1.0 - s)).powi(3) * height;
                    p
                }
                (Some(a), None) => a.position,
                (None, Some(b)) => b.position,
                (None, None) => [0.0; 3],
            }
        })
        .collect()
}

/// The whole-body stage for `robot` (a free-flyer or fixed-base model),
/// starting at `q0`, for the contact plan `plan` (its feet are frames of
/// `robot`) and its centroidal plan `cp`.
///
/// # Errors
/// [`PlanError::Input`] for a foot that is not a frame of the robot (with
/// the nearest name), a `q0` of the wrong size or plans of different
/// lengths; [`PlanError::WholeBody`] when FDDP fails.
pub fn whole_body(
    robot: &Arc<Model>,
    q0: &[f64],
    plan: &ContactPlan,
    cp: &CentroidalPlan,
    settings: &WholeBodySettings,
) -> Result<WholeBodyPlan, PlanError> {
    let (nq, nv, n) = (robot.nq, robot.nv, plan.knots());
    if q0.len() != nq {
        return Err(PlanError::Input(format!(
            "the initial configuration has {} entries, the robot nq = {nq}",
            q0.len()
        )));
    }
    if cp.com.len() != n + 1 {
        return Err(PlanError::Input(format!(
            "the centroidal plan has {} knots, the contact plan {n}",
            cp.com.len().saturating_sub(1)
        )));
    }
    let frames = foot_frames(robot, plan)?;
    let w = &settings.weights;
    let full = Arc::new(StateMultibody::new(robot.clone()));
    let mut xref = q0.to_vec();
    xref.extend(std::iter::repeat_n(0.0, nv));
    let mut pw = vec![w.posture; 2 * nv];
    if robot.joints.get(1).is_some_and(|j| j.kind == JointKind::FreeFlyer) {
        pw[..3].fill(0.0);
        pw[3..6].fill(w.base_orientation);
    }
    pw[nv..].fill(w.velocity);
    let posture = Activation::weighted_quad(pw).map_err(|e| PlanError::Input(e.to_string()))?;
    let knot = |t: usize| -> Result<Arc<KinematicModel>, PlanError> {
        let fail = |e: String| PlanError::Input(format!("knot {t}: {e}"));
        let mut c = CostSum::new(nv, 0);
        let com = Vector3::from(cp.com[t]);
        c.add("com", CoMPosition::new(com), Activation::Quad { nr: 3 }, w.com)
            .map_err(|e| fail(e.to_string()))?;
        if t < n {
            let h = Vector6::new(
                cp.lmom[t + 1][0],
                cp.lmom[t + 1][1],
                cp.lmom[t + 1][2],
                cp.amom[t + 1][0],
                cp.amom[t + 1][1],
                cp.amom[t + 1][2],
            );
            let a = Activation::weighted_quad(vec![w.lmom, w.lmom, w.lmom, w.amom, w.amom, w.amom])
                .map_err(|e| fail(e.to_string()))?;
            c.add("momentum", CentroidalMomentum::new(h).map_err(fail)?, a, 1.0)
                .map_err(|e| fail(e.to_string()))?;
        }
        for (k, p) in foot_targets(plan, t.min(n - 1), settings.swing_height)
            .into_iter()
            .enumerate()
        {
            c.add(
                &plan.feet()[k],
                FrameTranslation::new(frames[k], Vector3::from(p)),
                Activation::Quad { nr: 3 },
                w.feet,
            )
            .map_err(|e| fail(e.to_string()))?;
        }
        c.add(
            "posture",
            StateResidual::new(full.clone(), xref.clone()).map_err(fail)?,
            posture.clone(),
            1.0,
        )
        .map_err(|e| fail(e.to_string()))?;
        KinematicModel::new(robot.clone(), c, plan.dt())
            .map(Arc::new)
            .map_err(|e| fail(e.to_string()))
    };
    let running = (0..n).map(knot).collect::<Result<Vec<_>, _>>()?;
    let terminal = knot(n)?;
    let problem = ShootingProblem::new(q0.to_vec(), running, terminal)
        .map_err(|e| PlanError::Input(format!("the whole-body problem: {e}")))?;
    let mut fddp = Fddp::new(problem);
    fddp.options_mut().max_iter = settings.max_iter;
    let xs = vec![q0.to_vec(); n + 1];
    let us = vec![vec![0.0; nv]; n];
    let report = fddp.solve_from(&xs, &us, false).map_err(PlanError::WholeBody)?;
    let q = fddp.xs().to_vec();
    let mut v = fddp.us().to_vec();
    v.push(vec![0.0; nv]);
    // The momentum and CoM of the result, against the plan.
    let mut data = Data::new(robot);
    let mut cd = CentroidalData::new(robot);
    let (mut com, mut momentum) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let (mut le, mut ae, mut ce, mut se) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for t in 0..=n {
        centroidal_momentum_matrix(robot, &mut data, &mut cd, &q[t], &v[t]);
        crate::multibody::algorithms::update_frame_placements(robot, &mut data);
        let c = [cd.com.x, cd.com.y, cd.com.z];
        let h = cd.hg.to_vector();
        let h = [h[0], h[1], h[2], h[3], h[4], h[5]];
        ce = ce.max((0..3).map(|a| (c[a] - cp.com[t][a]).abs()).fold(0.0, f64::max));
        if t < n {
            for a in 0..3 {
                le = le.max((h[a] - cp.lmom[t + 1][a]).abs());
                ae = ae.max((h[3 + a] - cp.amom[t + 1][a]).abs());
            }
            for &s in plan.active(t) {
                let st = &plan.stances()[s];
                let p = data.oMf[frames[st.foot]].translation;
                let d = (0..3).map(|a| (p[a] - st.position[a]).abs()).fold(0.0, f64::max);
                se = se.max(d);
            }
        }
        com.push(c);
        momentum.push(h);
    }
    Ok(WholeBodyPlan {
        q,
        v,
        com,
        momentum,
        lmom_error: le,
        amom_error: ae,
        com_error: ce,
        stance_error: se,
        iterations: report.history.len(),
        converged: report.converged(),
    })
}

/// The frame of every foot of the plan, or an error naming the unknown one.
fn foot_frames(robot: &Model, plan: &ContactPlan) -> Result<Vec<usize>, PlanError> {
    plan.feet()
        .iter()
        .map(|name| {
            robot.frame_id(name).ok_or_else(|| {
                let known: Vec<&str> = robot.frames.iter().map(|f| f.name.as_str()).collect();
                PlanError::Input(format!(
                    "the foot '{name}' is not a frame of the robot{}",
                    crocus_spec::names::hint(name, &known)
                ))
            })
        })
        .collect()
}
