//! State and control regularisation residuals.

use std::sync::Arc;

use super::{Collector, Dependence, Residual, ResidualData, Structure};
use crate::state::State;

/// `r = x ⊖ x_ref` (nr = ndx), `Rx = ∂(x ⊖ x_ref)/∂x` (Crocoddyl's `ResidualModelState`).
#[derive(Clone)]
pub struct StateResidual {
    state: Arc<dyn State>,
    xref: Vec<f64>,
    blocks: Vec<(usize, usize)>,
}

impl std::fmt::Debug for StateResidual {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StateResidual").field("xref", &self.xref).finish()
    }
}

impl StateResidual {
    /// Regularisation of the state towards `xref` (length nx of `state`).
    pub fn new(state: Arc<dyn State>, xref: Vec<f64>) -> Result<Self, String> {
        if xref.len() != state.nx() {
            return Err(format!(
                "state residual: xref has {} entries, the state nx = {}",
                xref.len(),
                state.nx()
            ));
        }
        let mut blocks = state.tangent_blocks();
        blocks.sort_unstable();
        Ok(Self { state, xref, blocks })
    }

    /// The reference state.
    pub fn xref(&self) -> &[f64] {
        &self.xref
    }
}

impl Residual for StateResidual {
    fn nr(&self) -> usize {
        self.state.ndx()
    }
    fn dependence(&self) -> Dependence {
        Dependence {
            q: true,
            v: true,
            u: false,
        }
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        self.state.diff(&self.xref, c.x, &mut d.r);
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        // Only the blocks change; the rest of Rx stays at its initial zeros.
        self.state.jdiff_second_blocks(&self.xref, c.x, d.Rx.as_mut());
    }
    fn name(&self) -> &str {
        "ResidualModelState"
    }
    fn structure(&self) -> Structure<'_> {
        Structure::BlockDiagonalX(&self.blocks)
    }
}

/// `r = u − u_ref`, `Ru = I` (Crocoddyl's `ResidualModelControl`).
#[derive(Clone, Debug)]
pub struct Control {
    uref: Vec<f64>,
}

impl Control {
    /// Regularisation of the control towards `uref`.
    pub fn new(uref: Vec<f64>) -> Self {
        Self { uref }
    }
}

impl Residual for Control {
    fn nr(&self) -> usize {
        self.uref.len()
    }
    fn dependence(&self) -> Dependence {
        Dependence {
            q: false,
            v: false,
            u: true,
        }
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        if c.u.len() != self.uref.len() {
            // Terminal and impulse knots have no control: the term is zero.
            d.r.fill(0.0);
            return;
        }
        for k in 0..self.uref.len() {
            d.r[k] = c.u[k] - self.uref[k];
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, _c: &Collector<'_>) {
        d.Ru.fill(0.0);
        for k in 0..d.Ru.nrows().min(d.Ru.ncols()) {
            d.Ru[(k, k)] = 1.0;
        }
    }
    fn name(&self) -> &str {
        "ResidualModelControl"
    }
    fn structure(&self) -> Structure<'_> {
        Structure::IdentityU
    }
}
