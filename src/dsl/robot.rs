//! The `robot` section of a problem file and the initial state `x0`:
//!
//! ```yaml
//! robot:
//!   urdf: ../robots/solo12.urdf   # relative to this file
//!   srdf: ../robots/solo12.srdf   # optional: named postures
//!   base: free_flyer              # or fixed (default)
//! x0: standing                    # a posture (v = 0), or nq + nv numbers
//! ```
//!
//! [`RobotSpec::load`] reads the model and resolves `x0`, reporting every
//! problem at the offending value (missing files, unknown postures with a
//! "did you mean", wrong lengths, non-finite numbers).

use std::sync::Arc;

use serde::Deserialize;

use super::source::{Source, Spanned, SpecError};
use crate::multibody::{from_urdf_file, srdf, Model, RootJoint};

/// How the robot is attached to the world.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Base {
    /// The root link is fixed.
    #[default]
    Fixed,
    /// A free-flyer joint carries the root link.
    FreeFlyer,
}

/// The `robot` section.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The URDF, relative to the problem file.
    pub urdf: Spanned<String>,
    /// An SRDF with named postures (`group_state`), relative to the problem file.
    #[serde(default)]
    pub srdf: Option<Spanned<String>>,
    /// Fixed or free-flyer base.
    #[serde(default)]
    pub base: Base,
}

/// `x0`: a posture name or the full state (read as `Spanned<StateSpec>`, so
/// that errors point at it).
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum StateSpec {
    /// A named posture of the SRDF, at zero velocity.
    Posture(String),
    /// `nq + nv` numbers.
    Values(Vec<f64>),
}

/// The loaded robot: its model, postures and the resolved `x0`.
#[derive(Debug)]
pub struct Robot {
    /// The rigid-body model.
    pub model: Arc<Model>,
    /// The SRDF's postures (configurations, nq each), in file order.
    pub postures: Vec<(String, Vec<f64>)>,
}

impl RobotSpec {
    /// Loads the URDF (and SRDF) named by this section of `src`.
    pub fn load(&self, src: &Source) -> Result<Robot, SpecError> {
        let urdf = src.resolve(&self.urdf.value);
        if !urdf.is_file() {
            return Err(src.error_at(&self.urdf, format!("no URDF file at {}", urdf.display())));
        }
        let root = match self.base {
            Base::Fixed => RootJoint::Fixed,
            Base::FreeFlyer => RootJoint::FreeFlyer,
        };
        let model = from_urdf_file(&urdf, root).map_err(|e| src.error_at(&self.urdf, e.to_string()))?;
        let postures = match &self.srdf {
            None => Vec::new(),
            Some(s) => {
                let path = src.resolve(&s.value);
                if !path.is_file() {
                    return Err(src.error_at(s, format!("no SRDF file at {}", path.display())));
                }
                srdf::read_postures(&model, &path).map_err(|e| src.error_at(s, e.to_string()))?
            }
        };
        Ok(Robot {
            model: Arc::new(model),
            postures,
        })
    }
}

impl Robot {
    /// `x0` as a state vector (nq + nv).
    pub fn state(&self, spec: &Spanned<StateSpec>, src: &Source) -> Result<Vec<f64>, SpecError> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        match &spec.value {
            StateSpec::Posture(name) => match self.postures.iter().find(|(n, _)| n == name) {
                Some((_, q)) => Ok(q.iter().copied().chain(std::iter::repeat_n(0.0, nv)).collect()),
                None => {
                    let names: Vec<&str> = self.postures.iter().map(|(n, _)| n.as_str()).collect();
                    Err(src.error_at(spec, unknown("posture", name, &names)))
                }
            },
            StateSpec::Values(x) => {
                if x.len() != nq + nv {
                    return Err(src.error_at(
                        spec,
                        format!(
                            "x0 has {} entries; this robot needs nq + nv = {nq} + {nv} = {}",
                            x.len(),
                            nq + nv
                        ),
                    ));
                }
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(src.error_at(spec, format!("x0[{i}] = {} is not a finite number", x[i])));
                }
                Ok(x.clone())
            }
        }
    }
}

/// "no posture named 'x'" with the closest known name, or the list of names.
pub(crate) fn unknown(what: &str, name: &str, known: &[&str]) -> String {
    let best = known
        .iter()
        .map(|k| (crate::bundled::edit_distance(name, k), *k))
        .min()
        .filter(|&(d, k)| d <= 3.max(k.len() / 3));
    match (best, known.is_empty()) {
        (Some((_, k)), _) => format!("no {what} named '{name}'; did you mean '{k}'?"),
        (None, true) => format!("no {what} named '{name}' (none are defined)"),
        (None, false) => format!("no {what} named '{name}'; known: {}", known.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        robot: RobotSpec,
        x0: Spanned<StateSpec>,
    }

    /// A problem file in the crate's `problems/` directory (never read: the text is given).
    fn source(text: &str) -> Source {
        Source::from_text(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/test.yaml"), text)
    }

    fn load(text: &str) -> Result<(Robot, Vec<f64>), SpecError> {
        let src = source(text);
        let d: Doc = src.parse()?;
        let r = d.robot.load(&src)?;
        let x0 = r.state(&d.x0, &src)?;
        Ok((r, x0))
    }

    const SOLO: &str = "robot:\n  urdf: robots/solo12.urdf\n  srdf: robots/solo12.srdf\n  base: free_flyer\n";

    #[test]
    fn loads_solo12_and_its_posture() {
        let (r, x0) = load(&format!("{SOLO}x0: standing\n")).unwrap();
        assert_eq!((r.model.nq, r.model.nv), (19, 18));
        assert_eq!(x0.len(), 37);
        let (_, standing) = crate::bundled::solo12();
        assert_eq!(x0, standing);
        let values: Vec<String> = standing.iter().map(|v| format!("{v:?}")).collect();
        let (_, x1) = load(&format!("{SOLO}x0: [{}]\n", values.join(", "))).unwrap();
        assert_eq!(x1, standing);
    }

    #[test]
    fn errors_point_at_the_value() {
        let at = |text: String| -> (usize, usize, String) {
            let e = load(&text).unwrap_err();
            let p = e.position.unwrap_or_else(|| panic!("no position: {e}"));
            (p.line, p.column, e.message)
        };
        let (l, c, m) = at(format!("{SOLO}x0: standin\n"));
        assert_eq!((l, c), (5, 5));
        assert!(m.contains("did you mean 'standing'"), "{m}");
        let (l, c, m) = at(format!("{SOLO}x0: [0.0, 1.0]\n"));
        assert_eq!((l, c), (5, 5));
        assert!(m.contains("needs nq + nv = 19 + 18 = 37"), "{m}");
        let (l, c, m) = at("robot:\n  urdf: robots/nope.urdf\nx0: [0.0]\n".into());
        assert_eq!((l, c), (2, 9));
        assert!(m.contains("no URDF file at"), "{m}");
        let (l, _, m) = at("robot:\n  urdf: robots/solo12.urdf\n  srdf: robots/x.srdf\nx0: [0.0]\n".into());
        assert_eq!(l, 3);
        assert!(m.contains("no SRDF file"), "{m}");
        let (l, _, m) = at("robot:\n  urdf: robots/solo12.urdf\n  base: floating\nx0: [0.0]\n".into());
        assert_eq!(l, 3);
        assert!(m.contains("floating"), "{m}");
        let (l, _, m) = at("robot:\n  urdf: robots/solo12.urdf\n  colour: red\nx0: [0.0]\n".into());
        assert_eq!(l, 3);
        assert!(m.contains("colour"), "{m}");
        let nan = vec!["0.0"; 36].join(", ");
        let (_, _, m) = at(format!("{SOLO}x0: [.nan, {nan}]\n"));
        // The parser itself refuses non-finite literals (`.nan`, `.inf`).
        assert!(m.contains("non-finite"), "{m}");
        let (_, _, m) = at("robot:\n  urdf: robots/solo12.urdf\nx0: standing\n".into());
        assert!(m.contains("none are defined"), "{m}");
    }
}
