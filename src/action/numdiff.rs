//! Finite-difference derivatives for any action model (for testing).
//!
//! [`NumDiff`] wraps a model and replaces its `calc_diff` by central
//! differences of its `calc` in the tangent space: for a perturbation `δ` of
//! `x` the model is evaluated at `x ⊕ δ`, and next states are compared with
//! `⊖` at the unperturbed `x'`. First derivatives use a step
//! `h₁ = ε^{1/3}`, cost Hessians the four-point formula with `h₂ = ε^{1/4}`,
//! so both are accurate to about 1e-8 on well-scaled models.

use crate::action::{ActionData, ActionModel};
use crate::state::State;

/// A model whose derivatives are computed by finite differences of `calc`.
pub struct NumDiff<M> {
    inner: M,
    h1: f64,
    h2: f64,
    name: String,
}

/// Workspace of [`NumDiff`].
pub struct NumDiffWorkspace<W> {
    inner: W,
    probe: ActionData,
    x0next: Vec<f64>,
    xp: Vec<f64>,
    dx: Vec<f64>,
    up: Vec<f64>,
    dplus: Vec<f64>,
    dminus: Vec<f64>,
}

impl<M: ActionModel> NumDiff<M> {
    /// Wraps `inner` with the default steps.
    pub fn new(inner: M) -> Self {
        let name = format!("numdiff({})", inner.name());
        Self {
            inner,
            h1: f64::EPSILON.cbrt(),
            h2: f64::EPSILON.powf(0.25),
            name,
        }
    }
    /// The wrapped model.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The largest entry-wise difference `max |a − n|` between the wrapped
    /// model's analytical derivatives and their finite differences, over all
    /// of [`Self::errors`]. About 1e-8 or less on a well-scaled model whose
    /// derivatives are right.
    pub fn max_error(&self, x: &[f64], u: &[f64]) -> f64 {
        self.errors(x, u).max()
    }

    /// Each derivative's largest entry-wise difference `max |a − n|` between
    /// the wrapped model's analytical value and its finite difference: `Fx,
    /// Fu, Lx, Lu, Lxx, Lxu, Luu` at the running knot `(x, u)`, and `Lx, Lxx`
    /// (what the solvers read) at the terminal knot `x`; each after `calc`
    /// then `calc_diff` at the same point, as a solver calls them.
    pub fn errors(&self, x: &[f64], u: &[f64]) -> DerivativeErrors {
        let m = &self.inner;
        let (mut da, mut dn) = (m.create_data(), self.create_data());
        let (mut wa, mut wn) = (m.create_workspace(), self.create_workspace());
        m.calc(&mut da, &mut wa, x, u);
        m.calc_diff(&mut da, &mut wa, x, u);
        self.calc(&mut dn, &mut wn, x, u);
        self.calc_diff(&mut dn, &mut wn, x, u);
        let vector = |a: &[f64], b: &[f64]| a.iter().zip(b).fold(0.0, |e, (p, q)| worst(e, (p - q).abs()));
        let running = [
            max_abs_difference(da.Fx.as_ref(), dn.Fx.as_ref()),
            max_abs_difference(da.Fu.as_ref(), dn.Fu.as_ref()),
            vector(&da.Lx, &dn.Lx),
            vector(&da.Lu, &dn.Lu),
            max_abs_difference(da.Lxx.as_ref(), dn.Lxx.as_ref()),
            max_abs_difference(da.Lxu.as_ref(), dn.Lxu.as_ref()),
            max_abs_difference(da.Luu.as_ref(), dn.Luu.as_ref()),
        ];
        m.calc_terminal(&mut da, &mut wa, x);
        m.calc_diff_terminal(&mut da, &mut wa, x);
        self.calc_terminal(&mut dn, &mut wn, x);
        self.calc_diff_terminal(&mut dn, &mut wn, x);
        let terminal = [
            vector(&da.Lx, &dn.Lx),
            max_abs_difference(da.Lxx.as_ref(), dn.Lxx.as_ref()),
        ];
        DerivativeErrors { running, terminal }
    }
}

/// What [`NumDiff::errors`] finds: each derivative's `max |analytical −
/// finite difference|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivativeErrors {
    /// `Fx, Fu, Lx, Lu, Lxx, Lxu, Luu` at the running knot ([`Self::RUNNING`]).
    pub running: [f64; 7],
    /// `Lx, Lxx` at the terminal knot.
    pub terminal: [f64; 2],
}

impl DerivativeErrors {
    /// The names of [`Self::running`]'s entries.
    pub const RUNNING: [&'static str; 7] = ["Fx", "Fu", "Lx", "Lu", "Lxx", "Lxu", "Luu"];
    /// The names of [`Self::terminal`]'s entries.
    pub const TERMINAL: [&'static str; 2] = ["terminal Lx", "terminal Lxx"];

    /// Every entry with its name, running then terminal.
    pub fn named(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        Self::RUNNING
            .into_iter()
            .zip(self.running)
            .chain(Self::TERMINAL.into_iter().zip(self.terminal))
    }

    /// The largest of them (NaN if any is).
    pub fn max(&self) -> f64 {
        self.named().fold(0.0, |m, (_, e)| worst(m, e))
    }
}

impl<M: ActionModel> NumDiff<M> {
    /// Cost and next state at `(x ⊕ zx, u + zu)`, written to `w.probe`.
    fn eval(&self, w: &mut NumDiffWorkspace<M::Workspace>, x: &[f64], u: Option<&[f64]>) {
        let s = self.inner.state();
        s.integrate(x, &w.dx[..s.ndx()], &mut w.xp);
        match u {
            Some(u) => {
                for (p, (a, b)) in w.up.iter_mut().zip(u.iter().zip(w.dx[s.ndx()..].iter())) {
                    *p = a + b;
                }
                self.inner.calc(&mut w.probe, &mut w.inner, &w.xp, &w.up);
            }
            None => self.inner.calc_terminal(&mut w.probe, &mut w.inner, &w.xp),
        }
    }

    fn differentiate(&self, d: &mut ActionData, w: &mut NumDiffWorkspace<M::Workspace>, x: &[f64], u: Option<&[f64]>) {
        let s = self.inner.state();
        let ndx = s.ndx();
        let nu = if u.is_some() { self.inner.nu() } else { 0 };
        let n = ndx + nu;
        // Base point.
        w.dx.fill(0.0);
        self.eval(w, x, u);
        w.x0next.copy_from_slice(&w.probe.xnext);

        let (h1, h2) = (self.h1, self.h2);
        // First derivatives.
        for j in 0..n {
            w.dx.fill(0.0);
            w.dx[j] = h1;
            self.eval(w, x, u);
            let cp = w.probe.cost;
            s.diff(&w.x0next, &w.probe.xnext, &mut w.dplus);
            w.dx[j] = -h1;
            self.eval(w, x, u);
            let cm = w.probe.cost;
            s.diff(&w.x0next, &w.probe.xnext, &mut w.dminus);
            let g = (cp - cm) / (2.0 * h1);
            for i in 0..ndx {
                let v = (w.dplus[i] - w.dminus[i]) / (2.0 * h1);
                if j < ndx {
                    d.Fx[(i, j)] = v;
                } else {
                    d.Fu[(i, j - ndx)] = v;
                }
            }
            if j < ndx {
                d.Lx[j] = g;
            } else {
                d.Lu[j - ndx] = g;
            }
        }
        // Second derivatives of the cost over z = (δx, δu).
        for i in 0..n {
            for j in i..n {
                let mut acc = 0.0;
                for (si, sj, sign) in [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)] {
                    w.dx.fill(0.0);
                    w.dx[i] += si * h2;
                    w.dx[j] += sj * h2;
                    self.eval(w, x, u);
                    acc += sign * w.probe.cost;
                }

                let hij = acc / (4.0 * h2 * h2);
                match (i < ndx, j < ndx) {
                    (true, true) => {
                        d.Lxx[(i, j)] = hij;
                        d.Lxx[(j, i)] = hij;
                    }
                    (true, false) => d.Lxu[(i, j - ndx)] = hij,
                    (false, false) => {
                        d.Luu[(i - ndx, j - ndx)] = hij;
                        d.Luu[(j - ndx, i - ndx)] = hij;
                    }
                    (false, true) => unreachable!("j ≥ i"),
                }
            }
        }
        // Restore the model's own data at the base point.
        w.dx.fill(0.0);
        self.eval(w, x, u);
    }
}

impl<M: ActionModel> ActionModel for NumDiff<M> {
    type Workspace = NumDiffWorkspace<M::Workspace>;

    fn state(&self) -> &dyn State {
        self.inner.state()
    }
    fn nu(&self) -> usize {
        self.inner.nu()
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        self.inner.control_limits()
    }
    fn create_workspace(&self) -> Self::Workspace {
        let s = self.inner.state();
        NumDiffWorkspace {
            inner: self.inner.create_workspace(),
            probe: self.inner.create_data(),
            x0next: vec![0.0; s.nx()],
            xp: vec![0.0; s.nx()],
            dx: vec![0.0; s.ndx() + self.inner.nu()],
            up: vec![0.0; self.inner.nu()],
            dplus: vec![0.0; s.ndx()],
            dminus: vec![0.0; s.ndx()],
        }
    }

    fn calc(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        self.inner.calc(d, &mut w.inner, x, u);
    }
    fn calc_diff(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        self.differentiate(d, w, x, Some(u));
    }
    fn calc_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        self.inner.calc_terminal(d, &mut w.inner, x);
    }
    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        self.differentiate(d, w, x, None);
    }
}

/// `max |a − b|` entry-wise over two matrices of the same shape.
fn max_abs_difference(a: crate::linalg::MatRef<'_, f64>, b: crate::linalg::MatRef<'_, f64>) -> f64 {
    let mut m = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = worst(m, (a[(i, j)] - b[(i, j)]).abs());
        }
    }
    m
}

/// The larger of two errors, NaN if either is (`f64::max` would drop a NaN).
fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}
