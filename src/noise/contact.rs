//! Contact uncertainty: the measurement-noise models of the paper's §III-C
//! (Hammoud, Khadiv, Righetti, RA-L 2021, eqs. 21–24) and §IV.
//!
//! The uncertainty of a contact is modelled at the tip of the swing foot, as
//! a Gaussian deviation of its position and velocity, and mapped into the
//! tangent space of the state `δx = (δq, δv)` (`ndx = 2·nv`):
//!
//! - eq. (21): a deviation of the state moves the point `s` by
//!   `(δp, δṗ) = A_s δx`, `A_s = [[J_s, 0], [J̇_s, J_s]]` (6 × ndx), with
//!   `J_s` the translational rows of the frame Jacobian and `J̇_s` those of
//!   its time variation, both in `LOCAL_WORLD_ALIGNED` (see
//!   [`state_jacobian`]);
//! - eq. (22): the minimum-norm state deviation producing a given foot
//!   deviation is `δx = A_s† (δp, δṗ)`, `A_s† = A_sᵀ (A_s A_sᵀ)⁻¹`
//!   ([`min_norm_inverse`]);
//! - eq. (23): so as not to move the feet in contact, it is projected on the
//!   null space of their stacked `A_c` (`6k × ndx`):
//!   `P_c = I − A_c† A_c` ([`null_space_projector`]; `P_c = I` without
//!   stance feet);
//! - eq. (24): with `Γ_c = diag(σ²_p (3), σ²_ṗ (3))` the covariance of the
//!   foot's deviation, the measurement covariance is
//!   `Γ = Γ_fs + Σ_swing P_c A_s† Γ_c A_s†ᵀ P_cᵀ`.
//!
//! [`ContactNoise`] builds `Γ` for one of the four models of the paper's §IV
//! ([`ContactModel`]) as a [`Channel`] whose factor is the concatenation
//! `[L_fs, P_c A_s† Γ_c^{1/2}, …]` (no factorisation of `Γ` is needed), and
//! [`ContactNoise::measurements`] the full-state measurements of a horizon.
//! [`landing_window`] turns a contact plan into the knots where the contact
//! term is on (from the swing apex until a few knots after touchdown).
//!
//! As in the original code, the kinematics are those of the nominal state and
//! the noise is not differentiated with respect to it.
//!
//! The velocity rows `δṗ = J̇_s δq + J_s δv` of eq. (21) are the exact
//! derivative of the foot velocity along the joints' coordinates, but not
//! along the free-flyer's (whose `v` is expressed in the base frame, so that
//! `∂ṗ/∂q ≠ J̇` there). Hence the projected deviation of eq. (23) leaves the
//! stance feet's positions fixed to first order exactly, and their velocities
//! up to that difference. This module implements the paper's eq. (21) as
//! written.

use std::collections::BTreeSet;

use super::{check_finite, Channel, Measurement, NoiseError};
use crate::linalg::{gemm, identity, zeros, Cholesky, Mat, Op};
use crate::multibody::jacobians::{
    compute_joint_jacobians_time_variation, frame_jacobian_time_variation, get_frame_jacobian, ReferenceFrame,
};
use crate::multibody::{Data, JointKind, Model};

/// Why a contact-noise model could not be built.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ContactNoiseError {
    /// No frame of the model has this name.
    #[error("unknown frame '{name}'{hint}")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// A "did you mean" or the list of the model's frames.
        hint: String,
    },
    /// A frame index is not one of the model's.
    #[error("frame index {index} is out of range (the model has {count} frames)")]
    FrameIndex {
        /// The index given.
        index: usize,
        /// The number of frames of the model.
        count: usize,
    },
    /// A vector or list has the wrong length.
    #[error("{what}: length {got}, expected {expected}")]
    Length {
        /// Which one.
        what: String,
        /// Its length.
        got: usize,
        /// The length expected.
        expected: usize,
    },
    /// A state entry is NaN or infinite.
    #[error("{what}: entry {index} is not finite ({value})")]
    NonFinite {
        /// Which vector.
        what: String,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `A Aᵀ` is singular: the frames' deviations cannot be produced by the
    /// joints (a frame no joint moves, or the same point twice).
    #[error("{what}: A·Aᵀ is singular at pivot {pivot}; no joint motion produces every deviation of these frames")]
    Singular {
        /// The frames concerned.
        what: String,
        /// The failing pivot of the Cholesky factorisation.
        pivot: usize,
    },
    /// A frame is listed both in stance and in swing at the same knot.
    #[error("frame '{name}' is both a stance and a swing frame")]
    StanceAndSwing {
        /// The frame.
        name: String,
    },
    /// A variance is negative or not finite, or a noise has the wrong shape.
    #[error(transparent)]
    Noise(#[from] NoiseError),
    /// The model failed at one knot of a horizon.
    #[error("knot {knot}: {source}")]
    AtKnot {
        /// The knot.
        knot: usize,
        /// What went wrong there.
        source: Box<ContactNoiseError>,
    },
}

/// The index of the frame `name`, or [`ContactNoiseError::UnknownFrame`] with
/// a suggestion (or the list of frames).
pub fn frame_id(model: &Model, name: &str) -> Result<usize, ContactNoiseError> {
    model.frame_id(name).ok_or_else(|| {
        let known: Vec<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
        ContactNoiseError::UnknownFrame {
            name: name.to_string(),
            hint: match crocus_spec::names::closest(name, &known) {
                Some(k) => format!("; did you mean '{k}'?"),
                None => format!("; the model's frames are {}", known.join(", ")),
            },
        }
    })
}

/// The indices of the frames `names` ([`frame_id`] for each).
pub fn frame_ids(model: &Model, names: &[&str]) -> Result<Vec<usize>, ContactNoiseError> {
    names.iter().map(|n| frame_id(model, n)).collect()
}

fn check_frames(model: &Model, frames: &[usize]) -> Result<(), ContactNoiseError> {
    match frames.iter().find(|&&f| f >= model.frames.len()) {
        Some(&index) => Err(ContactNoiseError::FrameIndex {
            index,
            count: model.frames.len(),
        }),
        None => Ok(()),
    }
}

fn frame_names(model: &Model, frames: &[usize]) -> String {
    let names: Vec<&str> = frames.iter().map(|&f| model.frames[f].name.as_str()).collect();
    format!("frames [{}]", names.join(", "))
}

/// Checks that `x = (q, v)` has length `nq + nv` and finite entries.
fn check_state(model: &Model, x: &[f64]) -> Result<(), ContactNoiseError> {
    if x.len() != model.nq + model.nv {
        return Err(ContactNoiseError::Length {
            what: "state x = (q, v)".into(),
            got: x.len(),
            expected: model.nq + model.nv,
        });
    }
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(ContactNoiseError::NonFinite {
            what: "state x = (q, v)".into(),
            index,
            value,
        }),
        None => Ok(()),
    }
}

/// The stacked eq.-(21) map of the points `frames` at the state `x = (q, v)`
/// (`6k × ndx`, `ndx = 2·nv`): block `i` (rows `6i .. 6i + 6`) is
/// `A_i = [[J_i, 0], [J̇_i, J_i]]`, so that `(δp_i, δṗ_i) = A_i δx`, where
/// `J_i` (3 × nv) is the translational part of the frame's Jacobian and `J̇_i`
/// that of its time variation, in `LOCAL_WORLD_ALIGNED` (Pinocchio's
/// `getFrameJacobian` / `getFrameJacobianTimeVariation` after
/// `computeJointJacobiansTimeVariation`). Stacking per frame rather than
/// `[[J_c, 0], [J̇_c, J_c]]` permutes rows only, which leaves `A†A` unchanged.
pub fn state_jacobian(
    model: &Model,
    data: &mut Data,
    x: &[f64],
    frames: &[usize],
) -> Result<Mat<f64>, ContactNoiseError> {
    check_state(model, x)?;
    check_frames(model, frames)?;
    let nv = model.nv;
    let (q, v) = x.split_at(model.nq);
    compute_joint_jacobians_time_variation(model, data, q, v);
    let mut a = zeros(6 * frames.len(), 2 * nv);
    let mut j = zeros(6, nv);
    let mut dj = zeros(6, nv);
    for (i, &f) in frames.iter().enumerate() {
        get_frame_jacobian(model, data, f, ReferenceFrame::LocalWorldAligned, j.as_mut());
        frame_jacobian_time_variation(model, data, f, ReferenceFrame::LocalWorldAligned, dj.as_mut());
        for c in 0..nv {
            for r in 0..3 {
                a[(6 * i + r, c)] = j[(r, c)];
                a[(6 * i + 3 + r, c)] = dj[(r, c)];
                a[(6 * i + 3 + r, nv + c)] = j[(r, c)];
            }
        }
    }
    Ok(a)
}

/// The minimum-norm right inverse of eq. (22), `A† = Aᵀ (A Aᵀ)⁻¹`
/// (`ncols × nrows`), by a Cholesky factorisation of `A Aᵀ`; `A` must have
/// full row rank, else [`ContactNoiseError::Singular`] (also when a pivot is
/// below `1e-12` of the largest diagonal entry). `what` names `A` in errors.
pub fn min_norm_inverse(what: &str, a: &Mat<f64>) -> Result<Mat<f64>, ContactNoiseError> {
    check_finite(what, a)?;
    let m = a.nrows();
    let mut g = zeros(m, m);
    gemm(g.as_mut(), Op::Set, a.as_ref(), a.transpose(), 1.0);
    let scale = (0..m).map(|i| g[(i, i)]).fold(0.0, f64::max);
    let singular = |pivot| ContactNoiseError::Singular {
        what: what.to_string(),
        pivot,
    };
    let mut llt = Cholesky::new(m);
    llt.factor(g.as_ref()).map_err(|e| singular(e.pivot))?;
    let l = llt.lower();
    if let Some(pivot) = (0..m).find(|&i| l[(i, i)] * l[(i, i)] <= 1e-12 * scale) {
        return Err(singular(pivot));
    }
    // (A Aᵀ) Y = A, so A† = Yᵀ.
    let mut y = a.clone();
    llt.solve_in_place(y.as_mut());
    Ok(Mat::from_view(y.transpose()))
}

/// The null-space projector of eq. (23), `P = I − A†A` (`n × n`, `n =
/// a.ncols()`), with `A† = Aᵀ(A Aᵀ)⁻¹` ([`min_norm_inverse`]); the identity
/// when `A` has no rows (no stance frames).
pub fn null_space_projector(what: &str, a: &Mat<f64>) -> Result<Mat<f64>, ContactNoiseError> {
    let mut p = identity(a.ncols());
    if a.nrows() > 0 {
        let pinv = min_norm_inverse(what, a)?;
        gemm(p.as_mut(), Op::Add, pinv.as_ref(), a.as_ref(), -1.0);
    }
    Ok(p)
}

/// The velocity indices (into `v`, `0 .. nv`) of the joints on the path from
/// the parent joint of `frame` to the root, the free-flyer excluded: the
/// "swing leg" of the Risk-SwingJoints model. In the tangent space, the
/// leg's position coordinates are these indices and its velocity coordinates
/// these plus `nv`.
pub fn leg_dofs(model: &Model, frame: usize) -> Result<Vec<usize>, ContactNoiseError> {
    check_frames(model, &[frame])?;
    let mut dofs = Vec::new();
    let mut k = model.frames[frame].parent_joint;
    while k != 0 {
        let j = &model.joints[k];
        if !matches!(j.kind, JointKind::FreeFlyer) {
            dofs.extend(j.idx_v..j.idx_v + j.nv());
        }
        k = j.parent;
    }
    dofs.sort_unstable();
    Ok(dofs)
}

/// The variances of a swing foot's deviation, `Γ_c = diag(position (3),
/// velocity (3))` in world axes (paper eq. 24).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootVariances {
    /// Variances of `δp` (m²).
    pub position: [f64; 3],
    /// Variances of `δṗ` (m²/s²).
    pub velocity: [f64; 3],
}

impl FootVariances {
    /// The same variance on the three position and on the three velocity components.
    pub fn isotropic(position: f64, velocity: f64) -> Self {
        Self {
            position: [position; 3],
            velocity: [velocity; 3],
        }
    }

    /// The paper's landing values (§IV): `5e-4` on `p`, `1e-4` on `ṗ`.
    pub fn paper() -> Self {
        Self::isotropic(5e-4, 1e-4)
    }

    /// `Γ_c^{1/2}` as the six standard deviations, after checking the variances.
    fn std_devs(&self) -> Result<[f64; 6], NoiseError> {
        let mut s = [0.0; 6];
        for (i, &v) in self.position.iter().chain(&self.velocity).enumerate() {
            s[i] = std_dev("foot variances Γ_c", i, v)?;
        }
        Ok(s)
    }
}

fn std_dev(what: &str, i: usize, v: f64) -> Result<f64, NoiseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v.sqrt())
    } else {
        Err(NoiseError::NotCovariance {
            what: what.to_string(),
            why: format!("variance {i} is {v}; variances are finite and ≥ 0"),
        })
    }
}

/// The four measurement-noise models of the paper's §IV, each added to the
/// full-state noise `Γ_fs` for the swing frames of a knot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactModel {
    /// Risk-Uniform: `Γ = Γ_fs`.
    Uniform,
    /// Risk-SwingJoints: `Γ = Γ_fs + diag(…)`, the given variances added on
    /// the position and velocity coordinates of the swing legs' joints
    /// ([`leg_dofs`]).
    SwingJoints {
        /// Variance added on each joint-position coordinate (rad²).
        position: f64,
        /// Variance added on each joint-velocity coordinate (rad²/s²).
        velocity: f64,
    },
    /// Risk-Unconstrained (eq. 22 without projection):
    /// `Γ = Γ_fs + Σ_swing A_s† Γ_c A_s†ᵀ`.
    Unconstrained(FootVariances),
    /// Risk-Contact (eqs. 23–24):
    /// `Γ = Γ_fs + Σ_swing P_c A_s† Γ_c A_s†ᵀ P_cᵀ`.
    Contact(FootVariances),
}

/// The frames of one knot: those in contact, and those whose contact
/// uncertainty is modelled (see [`landing_window`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KnotContacts {
    /// Frames in contact (the `A_c` of eq. 23).
    pub stance: Vec<usize>,
    /// Swing frames (the `A_s` of eqs. 22–24).
    pub swing: Vec<usize>,
}

impl KnotContacts {
    /// The knot with the frames of these names.
    pub fn named(model: &Model, stance: &[&str], swing: &[&str]) -> Result<Self, ContactNoiseError> {
        Ok(Self {
            stance: frame_ids(model, stance)?,
            swing: frame_ids(model, swing)?,
        })
    }
}

/// Which frames get the contact term at each knot, from a contact plan (the
/// stance and swing frames of each running knot).
///
/// For each swing phase of a frame, knots `a .. b` (maximal), the term is on
/// from the apex `a + (b − a)/2` (the middle knot) until `after` knots past
/// the planned touchdown, i.e. on knots `a + (b − a)/2 .. b + after`, and off
/// during lift-off (`a .. apex`). The window stops early at the end of the
/// horizon or when the frame lifts off again. A phase cut by the start or
/// the end of the horizon is treated as if it began or ended there.
///
/// In the result, `swing` holds the frames whose term is on (in increasing
/// index) and `stance` the planned stance frames without them: after
/// touchdown a frame is in contact in the plan, but its uncertainty is what
/// is modelled, so it does not constrain its own deviation.
pub fn landing_window(plan: &[KnotContacts], after: usize) -> Vec<KnotContacts> {
    swing_window(plan, WindowStart::Apex, after)
}

/// Where the contact term of a swing phase starts ([`swing_window`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowStart {
    /// At the apex, the phase's middle knot (the paper's "landing").
    Apex,
    /// At lift-off, the phase's first knot (the original code's jump and
    /// trot, research note §2.3–2.4).
    LiftOff,
}

/// [`landing_window`] with the start of the term chosen: from the apex or
/// from lift-off, until `after` knots past the planned touchdown.
pub fn swing_window(plan: &[KnotContacts], start: WindowStart, after: usize) -> Vec<KnotContacts> {
    let n = plan.len();
    let mut active: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    let frames: BTreeSet<usize> = plan.iter().flat_map(|k| k.swing.iter().copied()).collect();
    for &f in &frames {
        let swinging = |t: usize| plan[t].swing.contains(&f);
        let mut t = 0;
        while t < n {
            if !swinging(t) {
                t += 1;
                continue;
            }
            let a = t;
            while t < n && swinging(t) {
                t += 1;
            }
            let b = t;
            let end = (b + after).min(n);
            let mut k = match start {
                WindowStart::Apex => a + (b - a) / 2,
                WindowStart::LiftOff => a,
            };
            while k < end && (k < b || !swinging(k)) {
                active[k].insert(f);
                k += 1;
            }
        }
    }
    plan.iter()
        .zip(active)
        .map(|(knot, on)| KnotContacts {
            stance: knot.stance.iter().copied().filter(|f| !on.contains(f)).collect(),
            swing: on.into_iter().collect(),
        })
        .collect()
}

/// The plan with every frame of `feet` that is not in stance counted as
/// swinging: a plan's phases may leave a foot in neither set (a ballistic
/// phase that moves only the CoM), and a foot off the ground is uncertain
/// wherever it goes.
pub fn airborne(plan: &[KnotContacts], feet: &[usize]) -> Vec<KnotContacts> {
    plan.iter()
        .map(|k| {
            let mut swing: Vec<usize> = feet.iter().copied().filter(|f| !k.stance.contains(f)).collect();
            swing.sort_unstable();
            swing.dedup();
            KnotContacts {
                stance: k.stance.clone(),
                swing,
            }
        })
        .collect()
}

/// A contact-noise model: the full-state noise `Γ_fs` and one of the four
/// [`ContactModel`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactNoise {
    full_state: Channel,
    model: ContactModel,
}

impl ContactNoise {
    /// `Γ_fs` (a [`Channel`] on the `ndx` tangent coordinates) and the model.
    pub fn new(full_state: Channel, model: ContactModel) -> Self {
        Self { full_state, model }
    }

    /// The model.
    pub fn model(&self) -> ContactModel {
        self.model
    }

    /// The measurement noise at the state `x = (q, v)` with the frames of
    /// `knot`: a channel of factor `[L_fs, T_1, T_2, …]`, one block `T_s` per
    /// swing frame, so that `factor · factorᵀ = Γ_fs + Σ_s T_s T_sᵀ` (eq. 24):
    /// `T_s = P_c A_s† Γ_c^{1/2}` (Contact), `A_s† Γ_c^{1/2}` (Unconstrained),
    /// the standard deviations on the leg's coordinates ([`leg_dofs`];
    /// SwingJoints), nothing (Uniform). Stance frames matter to Contact only;
    /// a frame may not be both a stance and a swing frame.
    pub fn channel(
        &self,
        model: &Model,
        data: &mut Data,
        x: &[f64],
        knot: &KnotContacts,
    ) -> Result<Channel, ContactNoiseError> {
        let (nv, ndx) = (model.nv, 2 * model.nv);
        check_state(model, x)?;
        check_frames(model, &knot.stance)?;
        check_frames(model, &knot.swing)?;
        if let Some(&f) = knot.swing.iter().find(|f| knot.stance.contains(f)) {
            return Err(ContactNoiseError::StanceAndSwing {
                name: model.frames[f].name.clone(),
            });
        }
        if self.full_state.rows() != ndx {
            return Err(NoiseError::Shape {
                what: "full-state noise Γ_fs".into(),
                got: format!("{} rows", self.full_state.rows()),
                expected: format!("ndx = {ndx}"),
            }
            .into());
        }
        let mut blocks: Vec<Mat<f64>> = vec![self.full_state.factor().clone()];
        match self.model {
            ContactModel::Uniform => {}
            ContactModel::SwingJoints { position, velocity } => {
                let (sp, sv) = (
                    std_dev("swing-joint position variance", 0, position)?,
                    std_dev("swing-joint velocity variance", 0, velocity)?,
                );
                let mut dofs = BTreeSet::new();
                for &s in &knot.swing {
                    dofs.extend(leg_dofs(model, s)?);
                }
                let mut t = zeros(ndx, 2 * dofs.len());
                for (c, &d) in dofs.iter().enumerate() {
                    t[(d, 2 * c)] = sp;
                    t[(nv + d, 2 * c + 1)] = sv;
                }
                blocks.push(t);
            }
            ContactModel::Unconstrained(foot) | ContactModel::Contact(foot) => {
                let sd = foot.std_devs()?;
                let projector = match self.model {
                    ContactModel::Contact(_) if !knot.swing.is_empty() => {
                        let a_c = state_jacobian(model, data, x, &knot.stance)?;
                        Some(null_space_projector(
                            &format!("stance {}", frame_names(model, &knot.stance)),
                            &a_c,
                        )?)
                    }
                    _ => None,
                };
                for &s in &knot.swing {
                    let a_s = state_jacobian(model, data, x, &[s])?;
                    let mut map = min_norm_inverse(&format!("swing {}", frame_names(model, &[s])), &a_s)?;
                    for (c, &sc) in sd.iter().enumerate() {
                        map.col_as_slice_mut(c).iter_mut().for_each(|e| *e *= sc);
                    }
                    if let Some(p) = &projector {
                        let mut t = zeros(ndx, 6);
                        gemm(t.as_mut(), Op::Set, p.as_ref(), map.as_ref(), 1.0);
                        map = t;
                    }
                    blocks.push(map);
                }
            }
        }
        let cols: usize = blocks.iter().map(|b| b.ncols()).sum();
        let mut factor = zeros(ndx, cols);
        let mut c0 = 0;
        for b in &blocks {
            factor
                .as_mut()
                .submatrix_mut(0, c0, ndx, b.ncols())
                .copy_from(b.as_ref());
            c0 += b.ncols();
        }
        check_finite("contact noise factor", &factor)?;
        Ok(Channel { factor })
    }

    /// The full-state measurements (`jacobian = I`, `ny = ndx`) of a horizon:
    /// one per running knot, at the nominal states `xs` (one per running
    /// knot) with the frames of `schedule` (e.g. from [`landing_window`]).
    pub fn measurements(
        &self,
        model: &Model,
        xs: &[Vec<f64>],
        schedule: &[KnotContacts],
    ) -> Result<Vec<Measurement>, ContactNoiseError> {
        if xs.len() != schedule.len() {
            return Err(ContactNoiseError::Length {
                what: "states xs (one per running knot)".into(),
                got: xs.len(),
                expected: schedule.len(),
            });
        }
        let mut data = Data::new(model);
        xs.iter()
            .zip(schedule)
            .enumerate()
            .map(|(t, (x, knot))| {
                self.channel(model, &mut data, x, knot)
                    .map(Measurement::full_state)
                    .map_err(|e| ContactNoiseError::AtKnot {
                        knot: t,
                        source: Box::new(e),
                    })
            })
            .collect()
    }
}
