//! Named postures from an SRDF file (`<group_state>` elements).
//!
//! Each `<group_state name="…">` lists `<joint name="…" value="…"/>` entries;
//! the value has the joint's nq numbers (7 for the free-flyer `root_joint`,
//! `x y z qx qy qz qw`). Joints a state does not mention keep their neutral value.

use std::path::Path;

use super::Model;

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

/// Reads the named postures of `path` for `model`, in file order.
pub fn read_postures(model: &Model, path: impl AsRef<Path>) -> Result<Vec<(String, Vec<f64>)>, SrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SrdfError::Io {
        file: file.clone(),
        source,
    })?;
    postures_from_str(model, &text, &file)
}

/// Reads the named postures of an SRDF text (`file` names it in errors).
pub fn postures_from_str(model: &Model, text: &str, file: &str) -> Result<Vec<(String, Vec<f64>)>, SrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| SrdfError::Xml {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let invalid = |node: roxmltree::Node, message: String| SrdfError::Invalid {
        file: file.to_string(),
        line: doc.text_pos_at(node.range().start).row,
        message,
    };
    let mut out = Vec::new();
    for state in doc.descendants().filter(|n| n.has_tag_name("group_state")) {
        let name = state
            .attribute("name")
            .ok_or_else(|| invalid(state, "<group_state> without a name".into()))?;
        let mut q = model.neutral();
        for j in state.children().filter(|n| n.has_tag_name("joint")) {
            let jname = j
                .attribute("name")
                .ok_or_else(|| invalid(j, "<joint> without a name".into()))?;
            let id = model.joint_id(jname).ok_or_else(|| {
                invalid(
                    j,
                    format!("posture `{name}` names joint `{jname}`, which the model does not have"),
                )
            })?;
            let joint = &model.joints[id];
            let value = j.attribute("value").unwrap_or("");
            let nums: Result<Vec<f64>, _> = value.split_whitespace().map(str::parse::<f64>).collect();
            let nums =
                nums.map_err(|_| invalid(j, format!("joint `{jname}`: value `{value}` is not a list of numbers")))?;
            if nums.len() != joint.nq() || nums.iter().any(|x| !x.is_finite()) {
                return Err(invalid(
                    j,
                    format!("joint `{jname}` needs {} finite value(s), got `{value}`", joint.nq()),
                ));
            }
            q[joint.idx_q..joint.idx_q + joint.nq()].copy_from_slice(&nums);
        }
        out.push((name.to_string(), q));
    }
    Ok(out)
}
