//! Named postures from an SRDF file (`<group_state>` elements), and the
//! armature from its `<rotor_params>`.
//!
//! Each `<group_state name="…">` lists `<joint name="…" value="…"/>` entries;
//! the value has the joint's nq numbers (7 for the free-flyer `root_joint`,
//! `x y z qx qy qz qw`; one angle θ, or `cos θ sin θ`, for a continuous
//! joint, whose q is `(cos θ, sin θ)`, as Pinocchio reads it). Joints a state
//! does not mention keep their neutral value.

use std::path::Path;

use super::{JointKind, Model};

/// An SRDF that cannot be read; messages name the file, line and element.
#[derive(Debug, thiserror::Error)]
pub enum SrdfError {
    /// The file cannot be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not XML.
    #[error("{file}: not valid XML: {message}")]
    Xml {
        /// The file.
        file: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A semantic error.
    #[error("{file}:{line}: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// The line of the offending element.
        line: u32,
        /// What is wrong.
        message: String,
    },
}

/// Named postures: `(name, q)` in file order.
pub type Postures = Vec<(String, Vec<f64>)>;

/// Reads the named postures of `path` for `model`, in file order (without
/// the warnings of [`postures_with_warnings`]).
pub fn read_postures(model: &Model, path: impl AsRef<Path>) -> Result<Postures, SrdfError> {
    let (text, file) = read_text(path.as_ref())?;
    postures_from_str(model, &text, &file)
}

/// The text of the file at `path`, and its name for messages.
fn read_text(path: &Path) -> Result<(String, String), SrdfError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SrdfError::Io {
        file: file.clone(),
        source,
    })?;
    Ok((text, file))
}

/// The XML document of `text` (`file` names it in errors).
fn parse<'a>(text: &'a str, file: &str) -> Result<roxmltree::Document<'a>, SrdfError> {
    roxmltree::Document::parse(text).map_err(|e| SrdfError::Xml {
        file: file.to_string(),
        message: e.to_string(),
    })
}

/// Reads the named postures of `path` for `model` and their warnings (as
/// [`postures_with_warnings`]).
pub fn read_postures_with_warnings(
    model: &Model,
    path: impl AsRef<Path>,
) -> Result<(Postures, Vec<String>), SrdfError> {
    let (text, file) = read_text(path.as_ref())?;
    postures_with_warnings(model, &text, &file)
}

/// Reads the named postures of an SRDF text (`file` names it in errors),
/// without the warnings of [`postures_with_warnings`].
pub fn postures_from_str(model: &Model, text: &str, file: &str) -> Result<Postures, SrdfError> {
    postures_with_warnings(model, text, file).map(|(p, _)| p)
}

/// Reads the named postures of an SRDF text, and warnings
/// (`file:line: message`): a posture that names joints the model does not
/// have (an SRDF written for the whole robot, read with a part of it, as
/// Talos's for its arm) skips them, as Pinocchio does, with one warning
/// that names them.
pub fn postures_with_warnings(model: &Model, text: &str, file: &str) -> Result<(Postures, Vec<String>), SrdfError> {
    let doc = parse(text, file)?;
    let invalid = |node: roxmltree::Node, message: String| SrdfError::Invalid {
        file: file.to_string(),
        line: doc.text_pos_at(node.range().start).row,
        message,
    };
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    for state in doc.descendants().filter(|n| n.has_tag_name("group_state")) {
        let name = state
            .attribute("name")
            .ok_or_else(|| invalid(state, "<group_state> without a name".into()))?;
        let mut q = model.neutral();
        let mut unknown = Vec::new();
        for j in state.children().filter(|n| n.has_tag_name("joint")) {
            let jname = j
                .attribute("name")
                .ok_or_else(|| invalid(j, "<joint> without a name".into()))?;
            let Some(id) = model.joint_id(jname) else {
                unknown.push(jname);
                continue;
            };
            let joint = &model.joints[id];
            let value = j.attribute("value").unwrap_or("");
            let nums: Result<Vec<f64>, _> = value.split_whitespace().map(str::parse::<f64>).collect();
            let nums =
                nums.map_err(|_| invalid(j, format!("joint `{jname}`: value `{value}` is not a list of numbers")))?;
            // A continuous joint's angle θ is stored as (cos θ, sin θ), as Pinocchio does.
            let unbounded = matches!(joint.kind, JointKind::RevoluteUnbounded { .. });
            let nums = match nums[..] {
                [theta] if unbounded => vec![theta.cos(), theta.sin()],
                _ => nums,
            };
            if nums.len() != joint.nq() || nums.iter().any(|x| !x.is_finite()) {
                let expected = if unbounded {
                    "1 finite value (the angle) or 2 (its cosine and sine)".to_string()
                } else {
                    format!("{} finite value(s)", joint.nq())
                };
                return Err(invalid(j, format!("joint `{jname}` needs {expected}, got `{value}`")));
            }
            q[joint.idx_q..joint.idx_q + joint.nq()].copy_from_slice(&nums);
        }
        if !unknown.is_empty() {
            let line = doc.text_pos_at(state.range().start).row;
            let s = if unknown.len() == 1 { "" } else { "s" };
            warnings.push(format!(
                "{file}:{line}: posture `{name}` names {} joint{s} the model does not have ({}): skipped, as Pinocchio does",
                unknown.len(),
                unknown.join(", ")
            ));
        }
        out.push((name.to_string(), q));
    }
    Ok((out, warnings))
}

/// The armature of every dof (length nv) from the `<rotor_params>` of the
/// SRDF at `path`: each `<joint name="…" mass="I" gear_ratio="r"/>` gives
/// its joint the armature `I r²` (`mass` is the rotor's inertia, as
/// Pinocchio's `loadRotorParameters` reads it; example-robot-data then sets
/// `armature = rotorInertia · rotorGearRatio²`). Joints the model does not
/// have are skipped, as Pinocchio does; dofs not listed get zero.
pub fn read_armature(model: &Model, path: impl AsRef<Path>) -> Result<Vec<f64>, SrdfError> {
    let (text, file) = read_text(path.as_ref())?;
    armature_from_str(model, &text, &file)
}

/// [`read_armature`] of an SRDF text (`file` names it in errors).
pub fn armature_from_str(model: &Model, text: &str, file: &str) -> Result<Vec<f64>, SrdfError> {
    let doc = parse(text, file)?;
    let invalid = |node: roxmltree::Node, message: String| SrdfError::Invalid {
        file: file.to_string(),
        line: doc.text_pos_at(node.range().start).row,
        message,
    };
    let mut sections = doc.descendants().filter(|n| n.has_tag_name("rotor_params")).peekable();
    if sections.peek().is_none() {
        return Err(invalid(
            doc.root_element(),
            "no <rotor_params> to read the armature from".into(),
        ));
    }
    let mut armature = vec![0.0; model.nv];
    for j in sections.flat_map(|s| s.children().filter(|n| n.has_tag_name("joint"))) {
        let jname = j
            .attribute("name")
            .ok_or_else(|| invalid(j, "<joint> without a name".into()))?;
        let Some(id) = model.joint_id(jname) else {
            continue;
        };
        let number = |key: &str| -> Result<f64, SrdfError> {
            let v = j
                .attribute(key)
                .ok_or_else(|| invalid(j, format!("rotor of joint `{jname}`: no `{key}`")))?;
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| {
                    invalid(
                        j,
                        format!("rotor of joint `{jname}`: `{key}` must be a finite number ≥ 0, got `{v}`"),
                    )
                })
        };
        let (inertia, ratio) = (number("mass")?, number("gear_ratio")?);
        let joint = &model.joints[id];
        if joint.nv() != 1 {
            return Err(invalid(
                j,
                format!(
                    "rotor of joint `{jname}`: a rotor drives a joint with one dof, this one has {}",
                    joint.nv()
                ),
            ));
        }
        armature[joint.idx_v] = inertia * ratio * ratio;
    }
    Ok(armature)
}
