//! Type erasure at the knot boundary: a model, its data and its workspace.

use std::sync::Arc;

use crate::action::{ActionData, ActionModel};
use crate::pieces::constraint::ConstraintLayout;
use crate::state::State;

/// One knot of a shooting problem: a shared model with the data it owns.
///
/// This is the only place where model types are erased; inside a knot every
/// call is statically typed.
pub trait Node: Send {
    /// The knot's state space.
    fn state(&self) -> &dyn State;
    /// The knot's control dimension.
    fn nu(&self) -> usize;
    /// The model's name.
    fn name(&self) -> &str;
    /// The outputs of the last evaluation.
    fn data(&self) -> &ActionData;
    /// `calc` at `(x, u)`.
    fn calc(&mut self, x: &[f64], u: &[f64]);
    /// `calc_diff` at `(x, u)`.
    fn calc_diff(&mut self, x: &[f64], u: &[f64]);
    /// Terminal `calc` at `x`.
    fn calc_terminal(&mut self, x: &[f64]);
    /// Terminal `calc_diff` at `x`.
    fn calc_diff_terminal(&mut self, x: &[f64]);
    /// The model's control bounds ([`ActionModel::control_limits`]).
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    /// The model's constraint rows ([`ActionModel::constraints`]).
    fn constraints(&self) -> Option<&ConstraintLayout> {
        None
    }
    /// A knot of the same (shared) model with data of its own.
    fn fresh(&self) -> Box<dyn Node>;
}

/// A [`Node`] for a concrete model type.
pub(crate) struct TypedNode<M: ActionModel> {
    model: Arc<M>,
    data: ActionData,
    workspace: M::Workspace,
}

impl<M: ActionModel> TypedNode<M> {
    pub(crate) fn new(model: Arc<M>) -> Self {
        let data = model.create_data();
        let workspace = model.create_workspace();
        Self { model, data, workspace }
    }
}

impl<M: ActionModel + 'static> Node for TypedNode<M> {
    fn state(&self) -> &dyn State {
        self.model.state()
    }
    fn nu(&self) -> usize {
        self.model.nu()
    }
    fn name(&self) -> &str {
        self.model.name()
    }
    fn data(&self) -> &ActionData {
        &self.data
    }
    fn calc(&mut self, x: &[f64], u: &[f64]) {
        self.model.calc(&mut self.data, &mut self.workspace, x, u);
    }
    fn calc_diff(&mut self, x: &[f64], u: &[f64]) {
        self.model.calc_diff(&mut self.data, &mut self.workspace, x, u);
    }
    fn calc_terminal(&mut self, x: &[f64]) {
        self.model.calc_terminal(&mut self.data, &mut self.workspace, x);
    }
    fn calc_diff_terminal(&mut self, x: &[f64]) {
        self.model.calc_diff_terminal(&mut self.data, &mut self.workspace, x);
    }
    fn fresh(&self) -> Box<dyn Node> {
        Box::new(Self::new(self.model.clone()))
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        self.model.control_limits()
    }
    fn constraints(&self) -> Option<&ConstraintLayout> {
        self.model.constraints()
    }
}
