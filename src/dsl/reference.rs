//! Planned references read back (`reference.json` of `crocus plan`, or a
//! plan file planned on the spot), for state costs that track them knot by
//! knot (`reference: {trajectory: FILE}`).

use std::path::Path;

use serde_json::Value;

/// A planned reference: `(q_k, v_k)` per knot, and its knot duration and
/// feet (see the book's planning chapter for the whole format).
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Knot duration (s).
    pub dt: f64,
    /// The feet, in the order of `contact`.
    pub feet: Vec<String>,
    /// Configurations, `N + 1`.
    pub q: Vec<Vec<f64>>,
    /// Velocities, `N + 1`.
    pub v: Vec<Vec<f64>>,
    /// Which feet are on the ground, per knot (`N + 1`).
    pub contact: Vec<Vec<bool>>,
}

impl Reference {
    /// The reference of a kino-dynamic plan (what `reference.json` holds).
    pub fn from_plan(plan: &crate::plan::ContactPlan, kd: &crate::plan::KinodynamicPlan) -> Self {
        Self {
            dt: plan.dt(),
            feet: plan.feet().to_vec(),
            q: kd.whole_body.q.clone(),
            v: kd.whole_body.v.clone(),
            contact: plan.contact_rows(),
        }
    }

    /// The state `(q_k, v_k)`, the last one past the end.
    pub fn state(&self, k: usize) -> Vec<f64> {
        let k = k.min(self.q.len() - 1);
        self.q[k].iter().chain(&self.v[k]).copied().collect()
    }
}

/// Reads `path`; the message names what is missing or malformed.
pub fn read_reference(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{}: not JSON ({e})", path.display()))?;
    if v["format"] != "crocus-reference" {
        return Err(format!(
            "{}: not a reference of `crocus plan` (no \"format\": \"crocus-reference\")",
            path.display()
        ));
    }
    let rows = |key: &str| -> Result<Vec<Vec<f64>>, String> {
        let a = v[key]
            .as_array()
            .ok_or_else(|| format!("{}: `{key}` is not an array", path.display()))?;
        a.iter()
            .enumerate()
            .map(|(i, r)| {
                r.as_array()
                    .and_then(|r| r.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                    .ok_or_else(|| format!("{}: `{key}[{i}]` is not a list of numbers", path.display()))
            })
            .collect()
    };
    let (q, vel) = (rows("q")?, rows("v")?);
    if q.is_empty() || q.len() != vel.len() {
        return Err(format!(
            "{}: `q` and `v` must have the same, non-zero number of rows",
            path.display()
        ));
    }
    let feet: Vec<String> = v["feet"]
        .as_array()
        .map(|a| a.iter().filter_map(|f| f.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let contact = v["contact"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|r| {
                    r.as_array()
                        .map(|r| r.iter().map(|b| b.as_bool() == Some(true)).collect())
                        .unwrap_or_default()
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(Reference {
        dt: v["dt"].as_f64().unwrap_or(f64::NAN),
        feet,
        q,
        v: vel,
        contact,
    })
}
