//! DDP, FDDP and Box-FDDP: Crocoddyl's directions on the shared engine.

use super::boxqp::BoxQpOptions;
use super::callback::Callback;
use super::engine::{Direction, DirectionFailure, Engine};
use super::options::SolverOptions;
use super::report::{SolveReport, SolverError};
use super::workspace::{BoxGains, Workspace};
use super::Solver;
use crate::linalg::Mat;
use crate::problem::ShootingProblem;

/// DDP's and FDDP's direction: the Riccati sweep (with the gaps, for
/// FDDP), and DDP's single-shooting or FDDP's gap-closing iteration.
pub(crate) struct RiccatiDirection {
    fddp: bool,
}

impl Direction for RiccatiDirection {
    fn name(&self) -> &'static str {
        if self.fddp {
            "FDDP"
        } else {
            "DDP"
        }
    }
    fn feasibility_driven(&self) -> bool {
        self.fddp
    }
    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure> {
        ws.backward_pass(problem, None).map_err(DirectionFailure::Backward)
    }
}

/// Box-FDDP's direction: FDDP's, with box-QP gains at knots with control
/// bounds and trial controls clamped to them.
pub(crate) struct BoxDirection(BoxGains);

impl Direction for BoxDirection {
    fn name(&self) -> &'static str {
        "BoxFDDP"
    }
    fn feasibility_driven(&self) -> bool {
        true
    }
    fn clamps_controls(&self) -> bool {
        true
    }
    fn validate(&self) -> Result<(), SolverError> {
        self.0.qp.options().validate().map_err(SolverError::InvalidOptions)
    }
    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure> {
        ws.backward_pass(problem, Some(&mut self.0))
            .map_err(DirectionFailure::Backward)
    }
}

macro_rules! ddp_family {
    ($(#[$doc:meta])* $name:ident, $dir:ty, $make:expr, $options:expr) => {
        $(#[$doc])*
        pub struct $name(Engine<$dir>);

        impl $name {
            /// A solver for `problem`, with Crocoddyl's default settings.
            pub fn new(problem: ShootingProblem) -> Self {
                let ws = Workspace::new(&problem);
                let make: fn(&ShootingProblem, &Workspace) -> $dir = $make;
                let dir = make(&problem, &ws);
                Self(Engine::new(dir, problem, ws, $options))
            }
            /// A solver with the given settings.
            pub fn with_options(problem: ShootingProblem, options: SolverOptions) -> Self {
                let mut s = Self::new(problem);
                s.0.options = std::sync::Arc::new(options);
                s
            }
            /// One Riccati sweep (Crocoddyl's `backwardPass`) at the current
            /// derivatives; the regularisation is the solver's current one.
            pub fn backward_pass(&mut self) -> Result<(), SolverError> {
                self.0.backward_pass()
            }
        }

        engine_solver!($name);
    };
}

ddp_family!(
    /// Differential dynamic programming (Crocoddyl's `SolverDDP`): every trial
    /// is a nonlinear rollout from `x0`, so the iterate is feasible after the first accepted step.
    Ddp,
    RiccatiDirection,
    |_, _| RiccatiDirection { fddp: false },
    SolverOptions::default()
);

ddp_family!(
    /// Feasibility-driven DDP (Mastalli et al., ICRA 2020; Crocoddyl's
    /// `SolverFDDP`): a step of length α closes the gaps by the factor `1 − α`,
    /// so infeasible warm starts (multiple shooting) are handled gracefully.
    Fddp,
    RiccatiDirection,
    |_, _| RiccatiDirection { fddp: true },
    SolverOptions::default()
);

ddp_family!(
    /// Box-constrained FDDP (Mastalli et al., "A feasibility-driven approach
    /// to control-limited DDP", Autonomous Robots 2022; Crocoddyl's
    /// `SolverBoxFDDP`). At a knot whose model has control bounds
    /// ([`crate::action::ActionModel::control_limits`], under Crocoddyl's
    /// [`crate::action::has_control_limits`] rule) and while the iterate is
    /// feasible, the feed-forward step solves the box QP
    /// `min ½δuᵀQuuδu + Quᵀδu` s.t. `u_lb − u ≤ δu ≤ u_ub − u` (`k = −δu`),
    /// the feedback gain acts on the free controls only (`K = Quu_ff⁻¹Qxuᵀ`,
    /// zero rows on the clamped ones), and `Qu` is zeroed on the clamped
    /// controls for the expected improvement; every trial control is clamped
    /// to the bounds. Elsewhere it is FDDP. Its default `th_stop` is 5e-5
    /// ([`SolverOptions::box_fddp`]); the QP uses [`BoxQpOptions::box_fddp`].
    BoxFddp,
    BoxDirection,
    |problem, ws| BoxDirection(BoxGains::new(problem, ws)),
    SolverOptions::box_fddp()
);

impl BoxFddp {
    /// `Quu⁻¹` on the free controls of each knot's last box QP (zero on the
    /// clamped ones; knots solved without the QP keep their previous value,
    /// zero at first), Crocoddyl's `Quu_inv`.
    pub fn quu_inv(&self) -> &[Mat<f64>] {
        &self.0.dir.0.quu_inv
    }

    /// The settings of the box QP.
    pub fn box_qp_options(&self) -> &BoxQpOptions {
        self.0.dir.0.qp.options()
    }

    /// The settings of the box QP, mutably.
    pub fn box_qp_options_mut(&mut self) -> &mut BoxQpOptions {
        self.0.dir.0.qp.options_mut()
    }
}
