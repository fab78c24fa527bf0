//! Gaussian uncertainty of a shooting problem, knot by knot: what the
//! risk-sensitive solver ([`crate::solver::RiskSensitive`]) plans against.
//!
//! In the tangent space of the state, around the nominal trajectory
//! (paper eqs. 10, 13):
//!
//! - process noise, `δx_{t+1} = A_t δx_t + B_t δu_t + C_t ω_t`,
//!   `ω_t ~ N(0, Ω_t)`;
//! - a measurement, in one of two forms ([`MeasurementForm`]):
//!   the one-step *predictor* of eq. (13), `y_{t+1} = F_t δx_t + D_t γ_t`
//!   (the estimate of `x_t` has seen the measurements of `x_0 … x_{t−1}`),
//!   or the *filtered* form `y_{t+1} = H_{t+1} δx_{t+1} + D_t γ_t` (the
//!   estimate of `x_{t+1}` has seen the measurement of `x_{t+1}` itself);
//!   `γ_t ~ N(0, Γ_t)`. Without a measurement the state is known exactly
//!   (the process-noise-only problem of the paper's §II-C);
//! - the uncertainty of the initial state, `δx_0 ~ N(0, P_0)`.
//!
//! Each noise enters through a [`Channel`]: a map and a covariance, stored
//! as the factor `M Σ^{1/2}` that the solver uses, so that singular
//! covariances (noise on some coordinates only) need no special case.
//!
//! The contact-uncertainty models of the paper's §III-C (noise at the swing
//! foot mapped into the state, projected so as not to move the stance feet)
//! are in [`contact`].

use crate::linalg::{gemm, zeros, Mat, Op};

pub mod contact;

pub use contact::{
    airborne, landing_window, swing_window, ContactModel, ContactNoise, ContactNoiseError, FootVariances, KnotContacts,
    WindowStart,
};

/// Why a noise description was refused.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum NoiseError {
    /// A matrix or vector has the wrong shape.
    #[error("{what}: {got}, expected {expected}")]
    Shape {
        /// Which one.
        what: String,
        /// Its shape.
        got: String,
        /// The shape expected.
        expected: String,
    },
    /// An entry is NaN or infinite.
    #[error("{what}: entry ({row}, {col}) is not finite ({value})")]
    NonFinite {
        /// Which matrix.
        what: String,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The value.
        value: f64,
    },
    /// A covariance is not symmetric positive semi-definite.
    #[error("{what}: not a covariance ({why})")]
    NotCovariance {
        /// Which matrix.
        what: String,
        /// What is wrong.
        why: String,
    },
    /// A noise description that the chosen solver variant cannot use.
    #[error("{what}: {why}")]
    Unsupported {
        /// Which part.
        what: String,
        /// Why.
        why: String,
    },
}

/// Which measurement the estimator receives (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementForm {
    /// `y_{t+1} = F_t δx_t + D_t γ_t` (paper eq. 13): `x̂_t` predicts `x_t`.
    Predictor,
    /// `y_{t+1} = H_{t+1} δx_{t+1} + D_t γ_t`: `x̂_{t+1}` filters `x_{t+1}`;
    /// the innovation then also carries the process noise.
    Filtered,
}

/// A Gaussian noise channel `M ξ`, `ξ ~ N(0, Σ)`, held as the factor
/// `L = M Σ^{1/2}` (`rows × rank`), so that `M Σ Mᵀ = L Lᵀ`.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    factor: Mat<f64>,
}

impl Channel {
    /// The channel `map · ξ` with `ξ ~ N(0, cov)`: `map` is `rows × k`,
    /// `cov` a `k × k` symmetric positive semi-definite matrix.
    pub fn new(what: &str, map: &Mat<f64>, cov: &Mat<f64>) -> Result<Self, NoiseError> {
        check_finite(&format!("{what}: map"), map)?;
        let root = sqrt_psd(&format!("{what}: covariance"), cov)?;
        if map.ncols() != root.nrows() {
            return Err(NoiseError::Shape {
                what: format!("{what}: map"),
                got: format!("{} columns", map.ncols()),
                expected: format!("{} (the covariance's size)", root.nrows()),
            });
        }
        let mut factor = zeros(map.nrows(), root.ncols());
        gemm(factor.as_mut(), Op::Set, map.as_ref(), root.as_ref(), 1.0);
        Ok(Self { factor })
    }

    /// Noise of covariance `cov` directly on `cov.nrows()` coordinates (the map is the identity).
    pub fn covariance(what: &str, cov: &Mat<f64>) -> Result<Self, NoiseError> {
        Ok(Self {
            factor: sqrt_psd(&format!("{what}: covariance"), cov)?,
        })
    }

    /// Independent noise on each coordinate, of the given variances (≥ 0).
    pub fn diagonal(what: &str, variances: &[f64]) -> Result<Self, NoiseError> {
        let n = variances.len();
        let mut factor = zeros(n, n);
        for (i, &v) in variances.iter().enumerate() {
            if !v.is_finite() || v < 0.0 {
                return Err(NoiseError::NotCovariance {
                    what: what.to_string(),
                    why: format!("variance {i} is {v}; variances are finite and ≥ 0"),
                });
            }
            factor[(i, i)] = v.sqrt();
        }
        Ok(Self { factor })
    }

    /// The same variance on each of `dim` coordinates.
    pub fn isotropic(what: &str, dim: usize, variance: f64) -> Result<Self, NoiseError> {
        Self::diagonal(what, &vec![variance; dim])
    }

    /// No noise on `dim` coordinates.
    pub fn none(dim: usize) -> Self {
        Self { factor: zeros(dim, 0) }
    }

    /// The factor `L = M Σ^{1/2}` (`rows × rank`).
    pub fn factor(&self) -> &Mat<f64> {
        &self.factor
    }

    /// The number of coordinates it acts on.
    pub fn rows(&self) -> usize {
        self.factor.nrows()
    }

    /// The number of independent unit sources (`rank` of the factor).
    pub fn sources(&self) -> usize {
        self.factor.ncols()
    }

    /// The covariance `L Lᵀ` it adds.
    pub fn covariance_matrix(&self) -> Mat<f64> {
        let n = self.rows();
        let mut c = zeros(n, n);
        gemm(c.as_mut(), Op::Set, self.factor.as_ref(), self.factor.transpose(), 1.0);
        c
    }
}

/// The measurement of one knot.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// `F_t` (predictor) or `H_{t+1}` (filtered), `ny × ndx`.
    pub jacobian: Mat<f64>,
    /// `D_t γ_t`, on the `ny` measured coordinates.
    pub noise: Channel,
}

impl Measurement {
    /// A measurement `jacobian · δx + noise`.
    pub fn new(jacobian: Mat<f64>, noise: Channel) -> Result<Self, NoiseError> {
        check_finite("measurement Jacobian", &jacobian)?;
        if noise.rows() != jacobian.nrows() {
            return Err(NoiseError::Shape {
                what: "measurement noise".into(),
                got: format!("{} rows", noise.rows()),
                expected: format!("{} (the Jacobian's rows)", jacobian.nrows()),
            });
        }
        Ok(Self { jacobian, noise })
    }

    /// The full state measured (`jacobian = I`, `ny = ndx`) with the given noise.
    pub fn full_state(noise: Channel) -> Self {
        let n = noise.rows();
        Self {
            jacobian: crate::linalg::identity(n),
            noise,
        }
    }
}

/// The uncertainty of a whole problem: one process-noise channel and (for
/// output feedback) one measurement per running knot, and the initial-state
/// covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Process noise of each running knot (`ndx` rows).
    pub process: Vec<Channel>,
    /// The estimator's measurements, one per running knot, and their form;
    /// `None`: the state is measured exactly (process noise only).
    pub measurement: Option<(MeasurementForm, Vec<Measurement>)>,
    /// `P_0`, the covariance of `δx_0` (`ndx` rows).
    pub initial: Channel,
}

impl Noise {
    /// The noise of a window of `n` knots that starts at knot `start` (a
    /// receding horizon's, [`crate::mpc`]): knot `i` gets knot
    /// `start + i`'s process noise and measurement, held at the last knot
    /// past the end; the initial covariance is kept.
    pub fn window(&self, start: usize, n: usize) -> Noise {
        let last = self.process.len().saturating_sub(1);
        let at = |i: usize| (start + i).min(last);
        Noise {
            process: (0..n).map(|i| self.process[at(i)].clone()).collect(),
            measurement: self
                .measurement
                .as_ref()
                .map(|(form, ms)| (*form, (0..n).map(|i| ms[at(i)].clone()).collect())),
            initial: self.initial.clone(),
        }
    }

    /// Process noise only, the same channel at each of `horizon` knots, and
    /// an exactly known initial state.
    pub fn process_only(horizon: usize, process: Channel) -> Self {
        let n = process.rows();
        Self {
            process: vec![process; horizon],
            measurement: None,
            initial: Channel::none(n),
        }
    }

    /// Process noise and a measurement of the given form, the same at each
    /// of `horizon` knots; the initial state is known exactly.
    pub fn with_measurement(horizon: usize, process: Channel, form: MeasurementForm, measurement: Measurement) -> Self {
        let n = process.rows();
        Self {
            process: vec![process; horizon],
            measurement: Some((form, vec![measurement; horizon])),
            initial: Channel::none(n),
        }
    }

    /// Sets the initial-state uncertainty.
    pub fn with_initial(mut self, initial: Channel) -> Self {
        self.initial = initial;
        self
    }

    /// The number of running knots it describes.
    pub fn horizon(&self) -> usize {
        self.process.len()
    }

    /// Checks the dimensions against a problem of `horizon` running knots in
    /// a tangent space of dimension `ndx`.
    pub fn check(&self, horizon: usize, ndx: usize) -> Result<(), NoiseError> {
        let shape = |what: String, got: String, expected: String| NoiseError::Shape { what, got, expected };
        if self.process.len() != horizon {
            return Err(shape(
                "process noise".into(),
                format!("{} knots", self.process.len()),
                format!("{horizon} (the horizon)"),
            ));
        }
        for (t, c) in self.process.iter().enumerate() {
            if c.rows() != ndx {
                return Err(shape(
                    format!("process noise at knot {t}"),
                    format!("{} rows", c.rows()),
                    format!("ndx = {ndx}"),
                ));
            }
        }
        if self.initial.rows() != ndx {
            return Err(shape(
                "initial-state covariance".into(),
                format!("{} rows", self.initial.rows()),
                format!("ndx = {ndx}"),
            ));
        }
        if let Some((_, ms)) = &self.measurement {
            if ms.len() != horizon {
                return Err(shape(
                    "measurements".into(),
                    format!("{} knots", ms.len()),
                    format!("{horizon} (the horizon)"),
                ));
            }
            for (t, m) in ms.iter().enumerate() {
                if m.jacobian.ncols() != ndx {
                    return Err(shape(
                        format!("measurement Jacobian at knot {t}"),
                        format!("{} columns", m.jacobian.ncols()),
                        format!("ndx = {ndx}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn check_finite(what: &str, a: &Mat<f64>) -> Result<(), NoiseError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = a[(i, j)];
            if !v.is_finite() {
                return Err(NoiseError::NonFinite {
                    what: what.to_string(),
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// A square root `R` of a symmetric positive semi-definite `cov` (`R Rᵀ =
/// cov`): its Cholesky factor when it is definite, else `V Λ^{1/2}` from its
/// eigen-decomposition, with the null directions dropped.
pub fn sqrt_psd(what: &str, cov: &Mat<f64>) -> Result<Mat<f64>, NoiseError> {
    let n = cov.nrows();
    if cov.ncols() != n {
        return Err(NoiseError::Shape {
            what: what.to_string(),
            got: format!("{}×{}", n, cov.ncols()),
            expected: "a square matrix".into(),
        });
    }
    check_finite(what, cov)?;
    let scale = (0..n).map(|i| cov[(i, i)].abs()).fold(0.0, f64::max);
    for j in 0..n {
        for i in 0..j {
            let (a, b) = (cov[(i, j)], cov[(j, i)]);
            if (a - b).abs() > 1e-12 * scale.max(f64::MIN_POSITIVE) {
                return Err(NoiseError::NotCovariance {
                    what: what.to_string(),
                    why: format!("not symmetric: ({i}, {j}) = {a}, ({j}, {i}) = {b}"),
                });
            }
        }
    }
    if n == 0 {
        return Ok(zeros(0, 0));
    }
    let mut llt = crate::linalg::Cholesky::new(n);
    if llt.factor(cov.as_ref()).is_ok() {
        let l = llt.lower();
        return Ok(Mat::from_fn(n, n, |i, j| if i >= j { l[(i, j)] } else { 0.0 }));
    }
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| 0.5 * (cov[(i, j)] + cov[(j, i)]));
    let eig = m.symmetric_eigen();
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    if let Some((i, &l)) = eig.eigenvalues.iter().enumerate().find(|(_, &l)| l < -tol) {
        return Err(NoiseError::NotCovariance {
            what: what.to_string(),
            why: format!("eigenvalue {i} is {l:e} < 0"),
        });
    }
    let keep: Vec<usize> = (0..n).filter(|&i| eig.eigenvalues[i] > tol).collect();
    Ok(Mat::from_fn(n, keep.len(), |i, c| {
        let k = keep[c];
        eig.eigenvectors[(i, k)] * eig.eigenvalues[k].sqrt()
    }))
}
