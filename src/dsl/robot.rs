//! The `robot` section of a problem file and the states it names:
//!
//! ```yaml
//! robot:
//!   urdf: ../robots/solo12.urdf   # relative to this file
//!   srdf: ../robots/solo12.srdf   # optional: named postures
//!   base: free_flyer              # or fixed (default)
//!   armature: srdf                # optional: from <rotor_params>, or nv numbers
//! x0: standing                    # a posture (v = 0), or nq + nv numbers
//! ```
//!
//! [`load`] reads the model; [`Robot::state`] resolves a posture, `x0`,
//! `neutral` or numbers, reporting every problem at the offending value
//! (missing files, unknown postures with a "did you mean", wrong lengths).

use std::sync::Arc;

use super::source::{Source, SpecError};
use super::spec::{Armature, Base, RobotSpec, StateRef, STATE_GROUPS};
use super::tree::{hint_or_list, At};
use crate::multibody::{read_urdf_file, srdf, JointKind, Model, RootJoint};

/// The loaded robot: its model and postures.
#[derive(Debug)]
pub struct Robot {
    /// The rigid-body model.
    pub model: Arc<Model>,
    /// The SRDF's postures (configurations, nq each), in file order.
    pub postures: Vec<(String, Vec<f64>)>,
    /// The URDF's warnings (`file:line:column: message`).
    pub warnings: Vec<String>,
}

/// Loads the URDF (and SRDF) named by the `robot` section of `src`.
pub fn load(spec: &RobotSpec, src: &Source) -> Result<Robot, SpecError> {
    let urdf = src.resolve(&spec.urdf.value);
    if !urdf.is_file() {
        return Err(src.error_at(spec.urdf.pos, format!("robot.urdf: no URDF file at {}", urdf.display())));
    }
    let root = match spec.base {
        Base::Fixed => RootJoint::Fixed,
        Base::FreeFlyer => RootJoint::FreeFlyer,
    };
    let loaded = read_urdf_file(&urdf, root).map_err(|e| src.error_at(spec.urdf.pos, format!("robot.urdf: {e}")))?;
    let warnings: Vec<String> = loaded.warning_lines().collect();
    let model = if spec.strict {
        loaded
            .strict()
            .map_err(|e| src.error_at(spec.urdf.pos, format!("robot.urdf (strict): {e}")))?
    } else {
        loaded.model
    };
    let mut model = model;
    if !spec.remove_subtrees.is_empty() {
        for r in &spec.remove_subtrees {
            if model.joint_id(&r.value).is_none_or(|id| id == 0) {
                let names: Vec<&str> = model.joints[1..].iter().map(|j| j.name.as_str()).collect();
                return Err(src.error_at(
                    r.pos,
                    format!(
                        "robot.remove_subtrees: no joint `{}`{}",
                        r.value,
                        hint_or_list(&r.value, &names)
                    ),
                ));
            }
        }
        let roots: Vec<&str> = spec.remove_subtrees.iter().map(|r| r.value.as_str()).collect();
        model = model
            .without_subtrees(&roots)
            .map_err(|e| src.error_at(spec.remove_subtrees[0].pos, format!("robot.remove_subtrees: {e}")))?;
    }
    let srdf_path = match &spec.srdf {
        None => None,
        Some(s) => {
            let path = src.resolve(&s.value);
            if !path.is_file() {
                return Err(src.error_at(s.pos, format!("robot.srdf: no SRDF file at {}", path.display())));
            }
            Some((path, s.pos))
        }
    };
    let mut warnings = warnings;
    let postures = match &srdf_path {
        None => Vec::new(),
        Some((path, pos)) => {
            let (postures, w) = srdf::read_postures_with_warnings(&model, path)
                .map_err(|e| src.error_at(*pos, format!("robot.srdf: {e}")))?;
            if spec.strict && !w.is_empty() {
                return Err(src.error_at(*pos, format!("robot.srdf (strict): {}", w.join("; "))));
            }
            warnings.extend(w);
            postures
        }
    };
    if let Some(a) = &spec.armature {
        let values = match (&a.value, &srdf_path) {
            (Armature::Values(v), _) => v.clone(),
            (Armature::Srdf, Some((path, _))) => {
                srdf::read_armature(&model, path).map_err(|e| src.error_at(a.pos, format!("robot.armature: {e}")))?
            }
            (Armature::Srdf, None) => {
                return Err(src.error_at(a.pos, "robot.armature: `srdf` needs `robot.srdf`, which names none"));
            }
        };
        model
            .set_armature(&values)
            .map_err(|e| src.error_at(a.pos, format!("robot.armature: {e}")))?;
    }
    Ok(Robot {
        model: Arc::new(model),
        postures,
        warnings,
    })
}

impl Robot {
    /// A state (nq + nv) named by `spec`; `x0` is the problem's initial state
    /// when `spec` refers to it.
    pub fn state(
        &self,
        spec: &At<StateRef>,
        x0: Option<&[f64]>,
        what: &str,
        src: &Source,
    ) -> Result<Vec<f64>, SpecError> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        match &spec.value {
            StateRef::Posture(name) => match self.postures.iter().find(|(n, _)| n == name) {
                Some((_, q)) => Ok(q.iter().copied().chain(std::iter::repeat_n(0.0, nv)).collect()),
                None => {
                    let names: Vec<&str> = self.postures.iter().map(|(n, _)| n.as_str()).collect();
                    let mut known = names.clone();
                    known.extend(["neutral", "x0"]);
                    let hint = hint_or_list(name, &known).replace("known keys", "known");
                    let srdf = if names.is_empty() {
                        " (postures come from the robot's `srdf:`)"
                    } else {
                        ""
                    };
                    Err(src.error_at(spec.pos, format!("{what}: no posture named '{name}'{hint}{srdf}")))
                }
            },
            StateRef::X0 => Ok(x0.map(<[f64]>::to_vec).unwrap_or_default()),
            StateRef::Trajectory(_) => Err(src.error_at(
                spec.pos,
                format!("{what}: a trajectory is a reference of state costs (knot by knot) and of x0 only"),
            )),
            StateRef::Neutral => Ok(self
                .model
                .neutral()
                .into_iter()
                .chain(std::iter::repeat_n(0.0, nv))
                .collect()),
            StateRef::Values(x) => {
                if x.len() != nq + nv {
                    return Err(src.error_at(
                        spec.pos,
                        format!(
                            "{what} has {} entries; this robot needs nq + nv = {nq} + {nv} = {}",
                            x.len(),
                            nq + nv
                        ),
                    ));
                }
                // Orientations are unit quaternions (and unit circles): the
                // kinematics of anything else are not finite, or meaningless.
                for j in &self.model.joints[1..] {
                    let (part, of) = match j.kind {
                        JointKind::FreeFlyer => (j.idx_q + 3..j.idx_q + 7, "orientation quaternion (qx, qy, qz, qw)"),
                        JointKind::RevoluteUnbounded { .. } => (j.idx_q..j.idx_q + 2, "angle (cos θ, sin θ)"),
                        JointKind::Planar => (j.idx_q + 2..j.idx_q + 4, "planar angle (cos θ, sin θ)"),
                        _ => continue,
                    };
                    let norm = x[part.clone()].iter().map(|v| v * v).sum::<f64>().sqrt();
                    if (norm - 1.0).abs() > 1e-6 {
                        return Err(src.error_at(
                            spec.pos,
                            format!(
                                "{what}[{}..{}]: the {of} of the joint '{}' has norm {norm}; it must be 1",
                                part.start, part.end, j.name
                            ),
                        ));
                    }
                }
                Ok(x.clone())
            }
        }
    }
}

/// The parts of a multibody state's tangent and their sizes, after checking
/// that every part of `groups` is one of them.
pub(crate) fn state_parts(
    src: &Source,
    model: &Model,
    groups: &[(At<String>, At<Vec<f64>>)],
    what: &str,
) -> Result<Vec<(&'static str, usize)>, SpecError> {
    let nv = model.nv;
    let free = model.joints.len() > 1 && model.joints[1].nq() == 7 && model.joints[1].nv() == 6;
    let nj = if free { nv - 6 } else { nv };
    let sizes: Vec<(&str, usize)> = if free {
        vec![
            ("base_position", 3),
            ("base_orientation", 3),
            ("joints", nj),
            ("base_linear_velocity", 3),
            ("base_angular_velocity", 3),
            ("joint_velocities", nj),
        ]
    } else {
        vec![("joints", nj), ("joint_velocities", nj)]
    };
    for (g, _) in groups {
        if !sizes.iter().any(|(n, _)| *n == g.value) {
            let known: Vec<&str> = sizes.iter().map(|(n, _)| *n).collect();
            return Err(src.error_at(
                g.pos,
                format!(
                    "{what}: '{}' is not a part of this robot's state (a {} base); its parts are {}",
                    g.value,
                    if free { "free-flyer" } else { "fixed" },
                    known.join(", ")
                ),
            ));
        }
    }
    debug_assert!(sizes.iter().all(|(n, _)| STATE_GROUPS.contains(n)));
    Ok(sizes)
}
