//! Reference motions planned before the whole-body problem: a
//! [`ContactPlan`] (which feet touch where and when), the centroidal
//! momentum plan that respects it ([`CentroidalProblem`], on clarabel), the
//! whole-body motion that follows the plan ([`whole_body`], FDDP on
//! kinematic models), and the loop between the two ([`kinodynamic`]).

mod centroidal;
mod contact_plan;
mod kinodynamic;
mod whole_body;

pub use centroidal::{CentroidalPlan, CentroidalProblem, CentroidalWeights, ScpIteration, ScpSettings};
pub use contact_plan::{ContactPlan, Stance, Swing};
pub use kinodynamic::{kinodynamic, KinodynamicPlan, KinodynamicRound, KinodynamicSettings};
pub use whole_body::{foot_targets, whole_body, WholeBodyPlan, WholeBodySettings, WholeBodyWeights};

/// Why a plan could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A bad input value (the message names it).
    #[error("{0}")]
    Input(String),
    /// No motion satisfies the plan's constraints; the knots carry clarabel's
    /// certificate of infeasibility.
    #[error("the plan is infeasible (certificate at knots {})", knot_list(.knots))]
    Infeasible {
        /// Knots of the constraints in the certificate.
        knots: Vec<usize>,
    },
    /// A foothold the CoM cannot reach.
    #[error("knot {knot}: {what} the reach {reach} m")]
    OutOfReach {
        /// The first knot where it happens.
        knot: usize,
        /// What is too far.
        what: String,
        /// The reach.
        reach: f64,
    },
    /// FDDP failed on the whole-body stage.
    #[error("the whole-body stage failed: {0}")]
    WholeBody(crate::solver::SolverError),
    /// clarabel failed for another reason.
    #[error("the convex solver failed: {0}")]
    Solver(String),
    /// The sequential convex programme stopped short of its tolerances.
    #[error("the centroidal plan did not converge in {iterations} subproblems (largest dynamics defect {defect:.3e})")]
    NotConverged {
        /// Subproblems solved.
        iterations: usize,
        /// Largest dynamics defect at the last iterate.
        defect: f64,
    },
}

/// `a, b, c–d` for a sorted list of knots (runs shortened).
fn knot_list(knots: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < knots.len() {
        let mut j = i;
        while j + 1 < knots.len() && knots[j + 1] == knots[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}–{}", knots[i], knots[j])
        } else {
            knots[i].to_string()
        });
        i = j + 1;
    }
    parts.join(", ")
}
