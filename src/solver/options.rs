//! Solver settings, with Crocoddyl's defaults.

/// Settings of the DDP-family solvers. The defaults are Crocoddyl's
/// (`SolverDDP`/`SolverFDDP` 3.x): regularisation from 1e-9 to 1e9 by factors
/// of 10, step lengths 2⁻ⁿ for n = 0…9, Armijo-like acceptance 0.1,
/// FDDP's ascent acceptance 2, stop when `|d₀ + ½d₁| < 1e-9`.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverOptions {
    /// Maximum number of iterations.
    pub max_iter: usize,
    /// Stopping threshold on the expected improvement `|d₀ + ½d₁|`.
    pub th_stop: f64,
    /// Initial regularisation (`None`: `reg_min`).
    pub reg_init: Option<f64>,
    /// Smallest regularisation (0 allowed: no regularisation once converging).
    pub reg_min: f64,
    /// Largest regularisation; reaching it ends the solve with an error.
    pub reg_max: f64,
    /// Factor by which the regularisation grows.
    pub reg_inc_factor: f64,
    /// Factor by which the regularisation shrinks.
    pub reg_dec_factor: f64,
    /// Decrease the regularisation after a step longer than this.
    pub th_stepdec: f64,
    /// Increase the regularisation after a step not longer than this.
    pub th_stepinc: f64,
    /// Accept any descent step when `|d₀|` is below this.
    pub th_grad: f64,
    /// Armijo-like acceptance ratio `dV > th_acceptstep · dV_exp`.
    pub th_acceptstep: f64,
    /// FDDP: accept an ascent step of an infeasible iterate when `dV > th_acceptnegstep · dV_exp`.
    pub th_acceptnegstep: f64,
    /// Step lengths tried by the line search, strictly decreasing from 1.
    pub alphas: Vec<f64>,
    /// A wall-time budget (`None`: none): the engine's solvers (DDP, FDDP,
    /// Box-FDDP, the risk-sensitive recursions) end with
    /// [`SolveStatus::TimeLimit`](super::SolveStatus::TimeLimit) after the
    /// first iteration that ends past it. The SQP ignores it.
    pub time_limit: Option<std::time::Duration>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            max_iter: 100,
            th_stop: 1e-9,
            reg_init: None,
            reg_min: 1e-9,
            reg_max: 1e9,
            reg_inc_factor: 10.0,
            reg_dec_factor: 10.0,
            th_stepdec: 0.5,
            th_stepinc: 0.01,
            th_grad: 1e-12,
            th_acceptstep: 0.1,
            th_acceptnegstep: 2.0,
            alphas: (0..10).map(|n| 0.5f64.powi(n)).collect(),
            time_limit: None,
        }
    }
}

impl SolverOptions {
    /// The defaults of Crocoddyl's `SolverBoxFDDP`: those of FDDP, but
    /// `th_stop = 5e-5` (the gradient of the Lagrangian is not available to
    /// the stopping test).
    pub fn box_fddp() -> Self {
        Self {
            th_stop: 5e-5,
            ..Self::default()
        }
    }

    /// Checks that every setting is meaningful; the message names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be positive and finite, got {v}"))
            }
        };
        pos("th_stop", self.th_stop)?;
        if !(self.reg_min.is_finite() && self.reg_min >= 0.0) {
            return Err(format!("reg_min must be non-negative and finite, got {}", self.reg_min));
        }
        pos("reg_max", self.reg_max)?;
        if self.reg_max < self.reg_min {
            return Err(format!(
                "reg_max ({}) is below reg_min ({})",
                self.reg_max, self.reg_min
            ));
        }
        if let Some(r) = self.reg_init {
            if !(r.is_finite() && r >= 0.0) {
                return Err(format!("reg_init must be non-negative and finite, got {r}"));
            }
        }
        for (name, v) in [
            ("reg_inc_factor", self.reg_inc_factor),
            ("reg_dec_factor", self.reg_dec_factor),
        ] {
            if !(v.is_finite() && v > 1.0) {
                return Err(format!("{name} must be greater than 1, got {v}"));
            }
        }
        if self.time_limit.is_some_and(|l| l.is_zero()) {
            return Err("time_limit must be positive (None: no limit)".into());
        }
        pos("th_grad", self.th_grad)?;
        pos("th_acceptstep", self.th_acceptstep)?;
        pos("th_acceptnegstep", self.th_acceptnegstep)?;
        if !(0.0..=1.0).contains(&self.th_stepdec) || !(0.0..=1.0).contains(&self.th_stepinc) {
            return Err("th_stepdec and th_stepinc must lie in [0, 1]".into());
        }
        if self.alphas.first() != Some(&1.0) {
            return Err("alphas must start with 1".into());
        }
        if self.alphas.windows(2).any(|w| !(w[1] < w[0] && w[1] > 0.0)) {
            return Err("alphas must be strictly decreasing and positive".into());
        }
        if self.max_iter == 0 {
            return Err("max_iter must be at least 1".into());
        }
        Ok(())
    }
}
