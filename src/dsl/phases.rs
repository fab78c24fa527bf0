//! What a built problem's phases are: the summary that `crocus check`
//! prints, the solution file records and the noise models read.

/// What one built phase is.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseSummary {
    /// Its name (given, or `phase N` / `impact`).
    pub name: String,
    /// `"contact"`, `"impulse"`, `"model"` or `"terminal"`.
    pub kind: &'static str,
    /// Its first knot.
    pub first: usize,
    /// Its knot count.
    pub knots: usize,
    /// The duration of each of its knots (s): the phase's time step, 0 for
    /// an impulse; `None` for an action model given by name (its step is
    /// its own).
    pub dt: Option<f64>,
    /// Active contact (or impact) frames.
    pub contacts: Vec<String>,
    /// Swinging frames.
    pub swing: Vec<String>,
    /// Cost names of its first knot.
    pub costs: Vec<String>,
    /// The cost entries of the phase and how many terms each gave
    /// (`frictionCone` on four contacts: 4).
    pub terms: Vec<(String, usize)>,
    /// Constraint block names of its first knot.
    pub constraints: Vec<String>,
}
