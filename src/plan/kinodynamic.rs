//! The kino-dynamic loop: the centroidal and the whole-body stage in turn,
//! as the kino-dynamic planners do (Herzog et al. 2016; Ponton et al. 2018),
//! until the whole-body motion's momentum matches the centroidal plan.
//!
//! Round `i` plans the momentum with the angular-momentum reference of the
//! whole-body motion of round `i − 1` (zero at the first round: the
//! centroidal stage does not know what the legs' motion carries), then
//! solves the whole-body stage on that plan. It stops when
//! `max_t ‖A_g(q_t) v_t − h_{t+1}^plan‖∞ ≤ momentum_tol`.

use std::sync::Arc;

use super::{whole_body, CentroidalPlan, CentroidalProblem, PlanError, WholeBodyPlan, WholeBodySettings};
use crate::multibody::Model;

/// Settings of the kino-dynamic loop.
#[derive(Clone, Debug, PartialEq)]
pub struct KinodynamicSettings {
    /// Most rounds (centroidal plan, then whole body).
    pub max_rounds: usize,
    /// Largest momentum mismatch at convergence (kg·m/s and kg·m²/s).
    pub momentum_tol: f64,
    /// The whole-body stage's settings.
    pub whole_body: WholeBodySettings,
}

impl Default for KinodynamicSettings {
    fn default() -> Self {
        Self {
            max_rounds: 8,
            momentum_tol: 1e-3,
            whole_body: WholeBodySettings::default(),
        }
    }
}

/// One round of the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinodynamicRound {
    /// The centroidal plan's SCP subproblems.
    pub scp_iterations: usize,
    /// The whole-body stage's FDDP iterations.
    pub fddp_iterations: usize,
    /// Linear-momentum mismatch (kg·m/s).
    pub lmom_error: f64,
    /// Angular-momentum mismatch (kg·m²/s).
    pub amom_error: f64,
}

/// A kino-dynamic plan: the last round's centroidal plan and whole-body
/// motion, and the rounds' record.
#[derive(Clone, Debug, PartialEq)]
pub struct KinodynamicPlan {
    /// The momentum plan of the last round.
    pub centroidal: CentroidalPlan,
    /// The whole-body motion of the last round.
    pub whole_body: WholeBodyPlan,
    /// One record per round.
    pub rounds: Vec<KinodynamicRound>,
    /// Whether the mismatch met `momentum_tol`.
    pub converged: bool,
}

/// Runs the loop (see the module documentation) on `problem` for `robot`
/// from `q0`. `problem.amom_ref` is replaced from the second round on.
///
/// # Errors
/// Those of [`CentroidalProblem::solve`] and [`whole_body`].
pub fn kinodynamic(
    problem: &CentroidalProblem,
    robot: &Arc<Model>,
    q0: &[f64],
    settings: &KinodynamicSettings,
) -> Result<KinodynamicPlan, PlanError> {
    if settings.max_rounds == 0 || settings.momentum_tol.is_nan() || settings.momentum_tol <= 0.0 {
        return Err(PlanError::Input(format!(
            "the kino-dynamic loop needs max_rounds ≥ 1 and a positive momentum_tol, not {} and {}",
            settings.max_rounds, settings.momentum_tol
        )));
    }
    let mut p = problem.clone();
    let mut rounds = Vec::new();
    let mut last = None;
    for _ in 0..settings.max_rounds {
        let cp = p.solve()?;
        let wb = whole_body(robot, q0, &p.plan, &cp, &settings.whole_body)?;
        rounds.push(KinodynamicRound {
            scp_iterations: cp.iterations.len(),
            fddp_iterations: wb.iterations,
            lmom_error: wb.lmom_error,
            amom_error: wb.amom_error,
        });
        let done = wb.lmom_error.max(wb.amom_error) <= settings.momentum_tol;
        // The whole-body angular momentum over [t, t+1] is the plan's k_{t+1}.
        let n = p.plan.knots();
        let mut k = vec![p.amom0; n + 1];
        for t in 0..n {
            k[t + 1] = [wb.momentum[t][3], wb.momentum[t][4], wb.momentum[t][5]];
        }
        p.amom_ref = Some(k);
        last = Some((cp, wb));
        if done {
            break;
        }
    }
    let Some((centroidal, whole_body)) = last else {
        return Err(PlanError::Input("the kino-dynamic loop ran no round".into()));
    };
    let converged = whole_body.lmom_error.max(whole_body.amom_error) <= settings.momentum_tol;
    Ok(KinodynamicPlan {
        centroidal,
        whole_body,
        rounds,
        converged,
    })
}
