//! Quadruped gait problems: support, swing and impulse knots assembled into
//! trotting, jumping and single-leg swing problems, with the semantics of
//! Crocoddyl 3.2.1's `SimpleQuadrupedalGaitProblem` (so that the Solo12
//! problems of the shared reference are rebuilt exactly; the tests compare
//! them knot by knot and solve by solve).
//!
//! Every knot of a gait is one of
//!
//! - a **contact knot** ([`QuadrupedGait::contact_knot`]): contact forward
//!   dynamics on the supporting feet (3D point contacts, force in
//!   `LOCAL_WORLD_ALIGNED`, Baumgarte gains `[0, 50]`), integrated by Euler,
//!   with a friction cone (μ = 0.7, 4 facets, weight 10) per supporting foot,
//!   optional CoM (10⁶) and swing-foot (10⁶) tracking, state regularisation
//!   (10, weights² = `[0³, 500³, 0.01ⁿ, 10⁶, 1ⁿ]`), control regularisation
//!   (0.1) and a barrier on the joint and velocity limits (10³);
//! - an **impulse knot** ([`QuadrupedGait::impulse_knot`]): the impact map of
//!   the landing feet (restitution 0, damping 10⁻¹²), with foot tracking
//!   (10⁷) and state regularisation (10, weights² = `[1⁶, 10ⁿ, 10^nv]`).
//!
//! Crocoddyl's builder has a few quirks that are reproduced on purpose (see
//! the shared reference's README): the swing height profile lands
//! `stepHeight / (numKnots / 2)` above the lift-off height, the jump's foot
//! and CoM targets take the feet at `z = 0`, and the state weights are squared.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::action::integrator::Euler;
use crate::action::multibody::{ContactFwdDynamics, ContactItem, ImpulseFwdDynamics, MultibodyModelError};
use crate::multibody::algorithms::{forward_kinematics, rnea, update_frame_placements};
use crate::multibody::contact::{Contact, ContactKind};
use crate::multibody::jacobians::{compute_joint_jacobians, get_frame_jacobian, ReferenceFrame};
use crate::multibody::{Data, Model};
use crate::pieces::activation::Activation;
use crate::pieces::actuation::{Actuation, ActuationError};
use crate::pieces::cost::{CostError, CostSum};
use crate::pieces::residual::{
    CoMPosition, Control, FrameTranslation, FrictionCone, FrictionConeResidual, StateResidual,
};
use crate::problem::{ProblemBuilder, ProblemError, ShootingProblem};
use crate::spatial::Se3;
use crate::state::{State, StateMultibody};

/// A knot of a gait: a contact phase or an impact.
#[derive(Clone)]
pub enum GaitKnot {
    /// Contact forward dynamics, Euler-integrated.
    Contact(Arc<Euler<ContactFwdDynamics>>),
    /// An impact.
    Impulse(Arc<ImpulseFwdDynamics>),
}

/// Errors building a gait.
#[derive(Debug, thiserror::Error)]
pub enum GaitError {
    /// A foot frame is not in the model.
    #[error("no frame named '{0}' in the robot model")]
    UnknownFrame(String),
    /// The model has no free-flyer.
    #[error(transparent)]
    Actuation(#[from] ActuationError),
    /// A model could not be built.
    #[error(transparent)]
    Model(#[from] MultibodyModelError),
    /// A cost could not be added.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// The problem could not be assembled.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A bad parameter.
    #[error("{0}")]
    Parameter(String),
}

/// A foot tracking target: frame and world position.
pub type FootTarget = (usize, Vector3<f64>);

/// Builds gait knots and problems for a quadruped with a free-flyer base.
pub struct QuadrupedGait {
    state: Arc<StateMultibody>,
    actuation: Actuation,
    /// Feet frames: left-front, right-front, left-hind, right-hind.
    feet: [usize; 4],
    default_state: Vec<f64>,
    mu: f64,
    surface: Matrix3<f64>,
}

impl QuadrupedGait {
    /// A gait builder for `state`'s robot with feet frames `feet` (lf, rf, lh,
    /// rh) and the default (regularisation) state `default_state`.
    pub fn new(state: Arc<StateMultibody>, feet: [&str; 4], default_state: Vec<f64>) -> Result<Self, GaitError> {
        let model = state.model();
        let mut ids = [0; 4];
        for (k, n) in feet.iter().enumerate() {
            ids[k] = model
                .frame_id(n)
                .ok_or_else(|| GaitError::UnknownFrame(n.to_string()))?;
        }
        if default_state.len() != state.nx() {
            return Err(GaitError::Parameter(format!(
                "the default state has {} entries, the state nx = {}",
                default_state.len(),
                state.nx()
            )));
        }
        Ok(Self {
            actuation: Actuation::floating_base(model)?,
            state,
            feet: ids,
            default_state,
            mu: 0.7,
            surface: Matrix3::identity(),
        })
    }

    /// The feet frames (lf, rf, lh, rh).
    pub fn feet(&self) -> [usize; 4] {
        self.feet
    }

    /// The state space.
    pub fn state(&self) -> &Arc<StateMultibody> {
        &self.state
    }

    fn model(&self) -> &Model {
        self.state.model()
    }

    fn frame_name(&self, f: usize) -> &str {
        &self.model().frames[f].name
    }

    fn items(&self, feet: &[usize], suffix: &str, gains: Option<[f64; 2]>) -> Vec<ContactItem> {
        feet.iter()
            .map(|&f| {
                let mut contact = Contact::new(f, ContactKind::Point3D);
                if let Some(g) = gains {
                    contact = contact.with_baumgarte(g, Se3::identity());
                }
                ContactItem {
                    name: format!("{}_{suffix}", self.frame_name(f)),
                    contact,
                    frame: ReferenceFrame::LocalWorldAligned,
                }
            })
            .collect()
    }

    fn squared(w: Vec<f64>) -> Vec<f64> {
        w.into_iter().map(|x| x * x).collect()
    }

    /// A contact knot (Crocoddyl's `createSwingFootModel`): the `support`
    /// feet in contact, optional CoM target, swing-foot targets.
    pub fn contact_knot(
        &self,
        dt: f64,
        support: &[usize],
        com: Option<Vector3<f64>>,
        swing: &[FootTarget],
    ) -> Result<Arc<Euler<ContactFwdDynamics>>, GaitError> {
        let (nv, nu) = (self.model().nv, self.actuation.nu());
        let mut costs = CostSum::new(nv, nu);
        if let Some(c) = com {
            costs.add("comTrack", CoMPosition::new(c), Activation::Quad { nr: 3 }, 1e6)?;
        }
        let cone =
            FrictionCone::new(&self.surface, self.mu, 4, false, 0.0, f64::INFINITY).map_err(GaitError::Parameter)?;
        for &f in support {
            costs.add(
                &format!("{}_frictionCone", self.frame_name(f)),
                FrictionConeResidual::new(f, &cone),
                Activation::quadratic_barrier(&cone.lb, &cone.ub).map_err(|e| GaitError::Parameter(e.to_string()))?,
                1e1,
            )?;
        }
        for &(f, p) in swing {
            costs.add(
                &format!("{}_footTrack", self.frame_name(f)),
                FrameTranslation::new(f, p),
                Activation::Quad { nr: 3 },
                1e6,
            )?;
        }
        let n = nv - 6;
        let w: Vec<f64> = [vec![0.0; 3], vec![500.0; 3], vec![0.01; n], vec![10.0; 6], vec![1.0; n]].concat();
        let state: Arc<dyn State> = self.state.clone();
        costs.add(
            "stateReg",
            StateResidual::new(state.clone(), self.default_state.clone()).map_err(GaitError::Parameter)?,
            Activation::weighted_quad(Self::squared(w)).map_err(|e| GaitError::Parameter(e.to_string()))?,
            1e1,
        )?;
        costs.add(
            "ctrlReg",
            Control::new(vec![0.0; nu]),
            Activation::Quad { nr: nu },
            1e-1,
        )?;
        let (lb, ub) = state_limits(self.model());
        costs.add(
            "stateBounds",
            StateResidual::new(state, self.state.zero()).map_err(GaitError::Parameter)?,
            Activation::quadratic_barrier(&lb, &ub).map_err(|e| GaitError::Parameter(e.to_string()))?,
            1e3,
        )?;
        let dynamics = ContactFwdDynamics::new(
            self.state.clone(),
            self.actuation.clone(),
            self.items(support, "contact", Some([0.0, 50.0])),
            costs,
            0.0,
        )?;
        Ok(Arc::new(
            Euler::new(dynamics, dt).map_err(|e| GaitError::Parameter(e.to_string()))?,
        ))
    }

    /// An impulse knot (Crocoddyl's `createImpulseModel`): the impact of the
    /// `landing` feet, tracking the swing targets.
    pub fn impulse_knot(&self, landing: &[usize], swing: &[FootTarget]) -> Result<Arc<ImpulseFwdDynamics>, GaitError> {
        let nv = self.model().nv;
        let mut costs = CostSum::new(nv, 0);
        for &(f, p) in swing {
            costs.add(
                &format!("{}_footTrack", self.frame_name(f)),
                FrameTranslation::new(f, p),
                Activation::Quad { nr: 3 },
                1e7,
            )?;
        }
        let w: Vec<f64> = [vec![1.0; 6], vec![10.0; nv - 6], vec![10.0; nv]].concat();
        costs.add(
            "stateReg",
            StateResidual::new(self.state.clone(), self.default_state.clone()).map_err(GaitError::Parameter)?,
            Activation::weighted_quad(Self::squared(w)).map_err(|e| GaitError::Parameter(e.to_string()))?,
            1e1,
        )?;
        Ok(Arc::new(ImpulseFwdDynamics::new(
            self.state.clone(),
            self.items(landing, "impulse", None),
            costs,
            0.0,
            1e-12,
        )?))
    }

    /// The knots of one footstep (Crocoddyl's `createFootstepModels`): `n`
    /// swing knots of the `swing` feet (starting at `feet0`, moving by
    /// `step_length` in x with a triangular height profile of apex
    /// `step_height`) on the `support` feet, the CoM target moving by the
    /// swing feet's share of the step, then the impact of the swing feet.
    /// `com0` and `feet0` advance by the step.
    #[allow(clippy::too_many_arguments)]
    pub fn footstep_knots(
        &self,
        com0: &mut Vector3<f64>,
        feet0: &mut [Vector3<f64>],
        step_length: f64,
        step_height: f64,
        dt: f64,
        n: usize,
        support: &[usize],
        swing: &[usize],
    ) -> Result<Vec<GaitKnot>, GaitError> {
        if n == 0 || feet0.len() != swing.len() {
            return Err(GaitError::Parameter(format!(
                "a footstep needs knots (got {n}) and one start position per swing foot ({} for {})",
                feet0.len(),
                swing.len()
            )));
        }
        let share = swing.len() as f64 / (support.len() + swing.len()) as f64;
        let half = n as f64 / 2.0;
        let mut knots = Vec::with_capacity(n + 1);
        let mut targets: Vec<FootTarget> = Vec::new();
        for k in 0..n {
            let kf = k as f64;
            let x = step_length * (kf + 1.0) / n as f64;
            let z = if kf < half {
                step_height * kf / half
            } else if kf == half {
                step_height
            } else {
                step_height * (1.0 - (kf - half) / half)
            };
            targets = swing
                .iter()
                .zip(feet0.iter())
                .map(|(&f, p)| (f, p + Vector3::new(x, 0.0, z)))
                .collect();
            let com = *com0 + Vector3::new(x * share, 0.0, 0.0);
            knots.push(GaitKnot::Contact(self.contact_knot(
                dt,
                support,
                Some(com),
                &targets,
            )?));
        }
        knots.push(GaitKnot::Impulse(self.impulse_knot(swing, &targets)?));
        *com0 += Vector3::new(step_length * share, 0.0, 0.0);
        for p in feet0.iter_mut() {
            *p += Vector3::new(step_length, 0.0, 0.0);
        }
        Ok(knots)
    }

    /// Feet positions (lf, rf, lh, rh) at `x0` and the reference CoM: the
    /// feet's mean in x, y and the whole-body CoM height.
    pub fn feet_and_com(&self, x0: &[f64]) -> ([Vector3<f64>; 4], Vector3<f64>) {
        let model = self.model();
        let mut d = Data::new(model);
        let q = &x0[..model.nq];
        forward_kinematics(model, &mut d, q);
        update_frame_placements(model, &mut d);
        let feet = self.feet.map(|f| d.oMf[f].translation);
        let mut com = (feet[0] + feet[1] + feet[2] + feet[3]) / 4.0;
        com.z = crate::multibody::algorithms::center_of_mass(model, &mut d, q).z;
        (feet, com)
    }

    /// A trotting problem: `cycles` × [support, step of rf + lh, support,
    /// step of lf + rh] with `support_knots` support knots before each step
    /// and `step_knots` swing knots per step (the first step is a half step),
    /// ending on a support knot (Crocoddyl's `createTrottingProblem` for one
    /// cycle).
    #[allow(clippy::too_many_arguments)]
    pub fn trotting(
        &self,
        x0: &[f64],
        step_length: f64,
        step_height: f64,
        dt: f64,
        step_knots: usize,
        support_knots: usize,
        cycles: usize,
    ) -> Result<GaitProblem, GaitError> {
        let [lf, rf, lh, rh] = self.feet;
        let (feet, mut com) = self.feet_and_com(x0);
        let (mut pair_a, mut pair_b) = ([feet[1], feet[2]], [feet[0], feet[3]]);
        let all = [lf, rf, lh, rh];
        let support = self.contact_knot(dt, &all, None, &[])?;
        let mut knots = Vec::new();
        for cycle in 0..cycles {
            knots.extend(std::iter::repeat_n(GaitKnot::Contact(support.clone()), support_knots));
            let length = if cycle == 0 { 0.5 * step_length } else { step_length };
            knots.extend(self.footstep_knots(
                &mut com,
                &mut pair_a,
                length,
                step_height,
                dt,
                step_knots,
                &[lf, rh],
                &[rf, lh],
            )?);
            knots.extend(std::iter::repeat_n(GaitKnot::Contact(support.clone()), support_knots));
            knots.extend(self.footstep_knots(
                &mut com,
                &mut pair_b,
                step_length,
                step_height,
                dt,
                step_knots,
                &[rf, lh],
                &[lf, rh],
            )?);
        }
        Ok(GaitProblem::new(x0, knots, GaitKnot::Contact(support)))
    }

    /// A jump (Crocoddyl's `createJumpingProblem`): `ground_knots` on four
    /// feet, `flying_knots` rising with CoM targets moving linearly to
    /// `jump_length / 2 + (0, 0, jump_height)`, `flying_knots` falling, the four-foot impact at
    /// the feet moved by `jump_length` (at z = 0), and `ground_knots` landed
    /// with the CoM target moved by `jump_length` (z by the feet's initial
    /// height below `jump_length.z`), the last of them terminal.
    #[allow(clippy::too_many_arguments)]
    pub fn jumping(
        &self,
        x0: &[f64],
        jump_height: f64,
        jump_length: Vector3<f64>,
        dt: f64,
        ground_knots: usize,
        flying_knots: usize,
    ) -> Result<GaitProblem, GaitError> {
        if ground_knots == 0 || flying_knots == 0 {
            return Err(GaitError::Parameter("a jump needs ground and flying knots".into()));
        }
        let [lf, rf, lh, rh] = self.feet;
        let all = [lf, rf, lh, rh];
        let (mut feet, mut com) = self.feet_and_com(x0);
        let df = jump_length.z - feet[1].z;
        for p in feet.iter_mut() {
            p.z = 0.0;
        }
        let mean = (feet[0] + feet[1] + feet[2] + feet[3]) / 4.0;
        com = Vector3::new(mean.x, mean.y, com.z);
        let ground = self.contact_knot(dt, &all, None, &[])?;
        let mut knots: Vec<GaitKnot> = std::iter::repeat_n(GaitKnot::Contact(ground), ground_knots).collect();
        // Rising knots aim at half the jump's length and the full height.
        let apex = jump_length / 2.0 + Vector3::new(0.0, 0.0, jump_height);
        for k in 0..flying_knots {
            let target = apex * ((k + 1) as f64 / flying_knots as f64) + com;
            knots.push(GaitKnot::Contact(self.contact_knot(dt, &[], Some(target), &[])?));
        }
        let fall = self.contact_knot(dt, &[], None, &[])?;
        knots.extend(std::iter::repeat_n(GaitKnot::Contact(fall), flying_knots));
        let targets: Vec<FootTarget> = all
            .iter()
            .zip(feet.iter())
            .map(|(&f, p)| (f, p + jump_length))
            .collect();
        knots.push(GaitKnot::Impulse(self.impulse_knot(&all, &targets)?));
        let landed_com = com + Vector3::new(jump_length.x, jump_length.y, df);
        let landed = self.contact_knot(dt, &all, Some(landed_com), &[])?;
        knots.extend(std::iter::repeat_n(GaitKnot::Contact(landed.clone()), ground_knots - 1));
        Ok(GaitProblem::new(x0, knots, GaitKnot::Contact(landed)))
    }

    /// One leg's swing: `support_knots` on four feet, a footstep of `foot`
    /// (index 0..4 in lf, rf, lh, rh) of `swing_knots` knots on the other
    /// three, its impact, `support_knots` on four feet and a terminal support knot.
    #[allow(clippy::too_many_arguments)]
    pub fn single_leg_swing(
        &self,
        x0: &[f64],
        foot: usize,
        step_length: f64,
        step_height: f64,
        dt: f64,
        swing_knots: usize,
        support_knots: usize,
    ) -> Result<GaitProblem, GaitError> {
        if foot > 3 {
            return Err(GaitError::Parameter(format!(
                "foot index {foot}: expected 0..4 (lf, rf, lh, rh)"
            )));
        }
        let (feet, mut com) = self.feet_and_com(x0);
        let others: Vec<usize> = (0..4).filter(|&k| k != foot).map(|k| self.feet[k]).collect();
        let support = self.contact_knot(dt, &self.feet, None, &[])?;
        let mut knots: Vec<GaitKnot> = std::iter::repeat_n(GaitKnot::Contact(support.clone()), support_knots).collect();
        let mut start = [feet[foot]];
        knots.extend(self.footstep_knots(
            &mut com,
            &mut start,
            step_length,
            step_height,
            dt,
            swing_knots,
            &others,
            &[self.feet[foot]],
        )?);
        knots.extend(std::iter::repeat_n(GaitKnot::Contact(support.clone()), support_knots));
        Ok(GaitProblem::new(x0, knots, GaitKnot::Contact(support)))
    }

    /// Quasi-static controls for the knots of `problem` at `x` (see [`quasi_static`]).
    pub fn quasi_static(&self, knots: &[GaitKnot], x: &[f64]) -> Vec<Vec<f64>> {
        let contacts: Vec<Option<&[ContactItem]>> = knots
            .iter()
            .map(|k| match k {
                GaitKnot::Impulse(_) => None,
                GaitKnot::Contact(m) => Some(m.differential().contacts()),
            })
            .collect();
        quasi_static(self.model(), self.actuation.nu(), &contacts, x)
    }
}

/// Tangent-space bounds of a multibody state `(dq, dv)`: the position and
/// velocity limits of the 1-dof joints, none elsewhere (the base).
pub fn state_limits(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let nv = model.nv;
    let mut lb = vec![f64::NEG_INFINITY; 2 * nv];
    let mut ub = vec![f64::INFINITY; 2 * nv];
    for j in &model.joints[1..] {
        if j.nq() == 1 && j.nv() == 1 {
            lb[j.idx_v] = j.lower[0];
            ub[j.idx_v] = j.upper[0];
            lb[nv + j.idx_v] = -j.velocity[0];
            ub[nv + j.idx_v] = j.velocity[0];
        }
    }
    (lb, ub)
}

/// Quasi-static controls at `x` (Crocoddyl's `quasiStatic`): per contact
/// knot (its active contacts given, `None` for impulse knots), the
/// minimum-norm `(u, λ)` of `[S, J_cᵀ] (u, λ) = g(q)` at `v = 0`
/// (pseudo-inverse; `S` selects the `nu` actuated, last coordinates of
/// `v`); empty controls at impulse knots.
pub fn quasi_static(model: &Model, nu: usize, knots: &[Option<&[ContactItem]>], x: &[f64]) -> Vec<Vec<f64>> {
    let (nq, nv) = (model.nq, model.nv);
    let q = &x[..nq];
    let mut d = Data::new(model);
    let zero = vec![0.0; nv];
    let g = DVector::from_column_slice(rnea(model, &mut d, q, &zero, &zero));
    compute_joint_jacobians(model, &mut d, q);
    let mut jf = crate::linalg::zeros(6, nv);
    knots
        .iter()
        .map(|k| match k {
            None => Vec::new(),
            Some(contacts) => {
                let nc: usize = contacts.iter().map(|c| c.contact.dim()).sum();
                let mut a = DMatrix::zeros(nv, nu + nc);
                for i in 0..nu {
                    a[(nv - nu + i, i)] = 1.0;
                }
                let mut col = nu;
                for c in contacts.iter() {
                    get_frame_jacobian(model, &d, c.contact.frame, ReferenceFrame::Local, jf.as_mut());
                    for r in 0..c.contact.dim() {
                        for i in 0..nv {
                            a[(i, col + r)] = jf[(r, i)];
                        }
                    }
                    col += c.contact.dim();
                }
                // Non-finite input has no pseudo-inverse (and nalgebra's SVD
                // iterates forever on NaN); the bounded SVD (with `svd`'s
                // tolerance, 5ε) stops on any other non-convergence. Both
                // give NaN controls, which the solver reports as an error.
                if !a.iter().chain(g.iter()).all(|v| v.is_finite()) {
                    return vec![f64::NAN; nu];
                }
                let z = a
                    .try_svd(true, true, 5.0 * f64::EPSILON, 10_000)
                    .and_then(|svd| svd.pseudo_inverse(1e-12).ok())
                    .map(|p| p * &g);
                match z {
                    Some(z) => z.as_slice()[..nu].to_vec(),
                    None => vec![f64::NAN; nu],
                }
            }
        })
        .collect()
}

/// The knots of a gait problem, before they become a [`ShootingProblem`].
#[derive(Clone)]
pub struct GaitProblem {
    /// The initial state.
    pub x0: Vec<f64>,
    /// The running knots.
    pub knots: Vec<GaitKnot>,
    /// The terminal knot.
    pub terminal: GaitKnot,
}

impl GaitProblem {
    fn new(x0: &[f64], knots: Vec<GaitKnot>, terminal: GaitKnot) -> Self {
        Self {
            x0: x0.to_vec(),
            knots,
            terminal,
        }
    }

    /// The shooting problem of these knots.
    pub fn build(&self) -> Result<ShootingProblem, GaitError> {
        let mut b: ProblemBuilder = ShootingProblem::builder(self.x0.clone());
        for k in &self.knots {
            b = match k {
                GaitKnot::Contact(m) => b.running(m.clone()),
                GaitKnot::Impulse(m) => b.running(m.clone()),
            };
        }
        Ok(match &self.terminal {
            GaitKnot::Contact(m) => b.terminal(m.clone()),
            GaitKnot::Impulse(m) => b.terminal(m.clone()),
        }?)
    }

    /// Crocoddyl's initial guess: `xs = [x0; T + 1]` and the quasi-static controls at `x0`.
    pub fn initial_guess(&self, gait: &QuadrupedGait) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let xs = vec![self.x0.clone(); self.knots.len() + 1];
        let us = gait.quasi_static(&self.knots, &self.x0);
        (xs, us)
    }
}
