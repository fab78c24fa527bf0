//! Which solver to build: chosen once, for the command line, the problem
//! files and the experiments alike.

use super::{
    BoxFddp, Ddp, Fddp, OnBreakdown, RiskSensitive, RiskSensitiveRal2021, RiskSensitiveWhittle, Solver, SolverOptions,
    Sqp, SqpSettings,
};
use crate::noise::{Noise, NoiseError};
use crate::problem::ShootingProblem;

/// The recursion of the risk-sensitive solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RiskRecursion {
    /// The exact LEQG recursion ([`RiskSensitive`]).
    Exact,
    /// The original RA-L 2021 code's first-order recursion ([`RiskSensitiveRal2021`]).
    Ral2021,
    /// The optimal output-feedback controller ([`RiskSensitiveWhittle`]).
    Whittle,
}

impl RiskRecursion {
    /// Its word in problem files and on the command line.
    pub fn word(self) -> &'static str {
        match self {
            RiskRecursion::Exact => "exact",
            RiskRecursion::Ral2021 => "ral2021",
            RiskRecursion::Whittle => "whittle",
        }
    }
}

/// A solver and what it needs beyond the problem.
pub enum SolverChoice {
    /// [`Ddp`].
    Ddp,
    /// [`Fddp`].
    Fddp,
    /// [`BoxFddp`].
    BoxFddp,
    /// [`Sqp`] with its settings.
    Sqp(SqpSettings),
    /// The risk-sensitive solver: its noise, sensitivity σ, recursion and
    /// what `ral2021` does at its regularisation cap (the exact recursion
    /// only fails: it refuses [`OnBreakdown::KeepLastGains`]).
    RiskSensitive {
        noise: Noise,
        sigma: f64,
        recursion: RiskRecursion,
        on_breakdown: OnBreakdown,
    },
}

impl SolverChoice {
    /// The solver's default settings (Crocoddyl's; Box-FDDP's `th_stop`
    /// 5e-5, [`SolverOptions::box_fddp`]; the SQP's [`Sqp::default_options`]).
    pub fn default_options(&self) -> SolverOptions {
        match self {
            SolverChoice::BoxFddp => SolverOptions::box_fddp(),
            SolverChoice::Sqp(_) => Sqp::default_options(),
            SolverChoice::Ddp | SolverChoice::Fddp | SolverChoice::RiskSensitive { .. } => SolverOptions::default(),
        }
    }

    /// The solver on `problem` with the settings `options`. Only the
    /// risk-sensitive solver can refuse: a noise that does not fit the
    /// problem, a non-finite σ, (`ral2021`) a measurement that is not the
    /// full state, or (`exact`) `keep_last_gains`.
    pub fn build(self, problem: ShootingProblem, options: SolverOptions) -> Result<Box<dyn Solver>, NoiseError> {
        Ok(match self {
            SolverChoice::Ddp => Box::new(Ddp::with_options(problem, options)),
            SolverChoice::Fddp => Box::new(Fddp::with_options(problem, options)),
            SolverChoice::BoxFddp => Box::new(BoxFddp::with_options(problem, options)),
            SolverChoice::Sqp(settings) => Box::new(Sqp::with_settings(problem, options, settings)),
            SolverChoice::RiskSensitive {
                recursion: recursion @ (RiskRecursion::Exact | RiskRecursion::Whittle),
                on_breakdown: OnBreakdown::KeepLastGains,
                ..
            } => {
                return Err(NoiseError::Unsupported {
                    what: "on_breakdown: keep_last_gains".into(),
                    why: format!(
                        "only the ral2021 recursion keeps its last gains; the {} one fails with a typed error",
                        recursion.word()
                    ),
                })
            }
            SolverChoice::RiskSensitive {
                noise,
                sigma,
                recursion: RiskRecursion::Whittle,
                on_breakdown: OnBreakdown::Fail,
            } => Box::new(RiskSensitiveWhittle::with_options(problem, noise, sigma, options)?),
            SolverChoice::RiskSensitive {
                noise,
                sigma,
                recursion: RiskRecursion::Exact,
                on_breakdown: OnBreakdown::Fail,
            } => Box::new(RiskSensitive::with_options(problem, noise, sigma, options)?),
            SolverChoice::RiskSensitive {
                noise,
                sigma,
                recursion: RiskRecursion::Ral2021,
                on_breakdown,
            } => {
                let mut s = RiskSensitiveRal2021::with_options(problem, noise, sigma, options)?;
                s.set_on_breakdown(on_breakdown);
                Box::new(s)
            }
        })
    }
}
