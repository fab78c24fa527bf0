//! Rigid-body models: `crocus.Model.from_urdf(path, free_flyer=False)` and
//! Pinocchio's algorithms on numpy vectors (RNEA, ABA, CRBA, their
//! derivatives, frame placements and Jacobians, the centre of mass). Each
//! model owns its work data; results are new arrays.

use std::sync::{Arc, Mutex, MutexGuard};

use crocus::linalg::zeros;
use crocus::multibody::algorithms::{
    aba, center_of_mass, crba, forward_kinematics, nonlinear_effects, rnea, update_frame_placements,
};
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{compute_joint_jacobians, get_frame_jacobian, ReferenceFrame};
use crocus::multibody::{read_urdf_file, Data, Model, RootJoint};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;

use crate::convert;
use crate::errors::UrdfError;

/// A rigid-body model (Pinocchio's `Model` with its `Data`).
#[pyclass(name = "Model", module = "crocus", frozen)]
pub struct PyModel {
    model: Arc<Model>,
    work: Mutex<(Data, DerivativeData)>,
}

impl PyModel {
    fn work(&self) -> MutexGuard<'_, (Data, DerivativeData)> {
        self.work.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        convert::vector("q", q, self.model.nq)
    }

    fn v(&self, what: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        convert::vector(what, v, self.model.nv)
    }

    /// A frame given by name or index.
    fn frame(&self, frame: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(i) = frame.extract::<usize>() {
            return if i < self.model.frames.len() {
                Ok(i)
            } else {
                Err(PyValueError::new_err(format!(
                    "frame {i}: the model has {} frames",
                    self.model.frames.len()
                )))
            };
        }
        let name: String = frame
            .extract()
            .map_err(|_| PyValueError::new_err("frame: give a frame's name or index"))?;
        self.model.frame_id(&name).ok_or_else(|| {
            let names = self.model.frames.iter().map(|f| f.name.as_str());
            PyValueError::new_err(match crocus::dsl::tree::nearest(&name, names, 3) {
                Some(n) => format!("unknown frame `{name}`; did you mean `{n}`?"),
                None => format!(
                    "unknown frame `{name}` ({} frames; see Model.frame_names)",
                    self.model.frames.len()
                ),
            })
        })
    }
}

fn reference(name: &str) -> PyResult<ReferenceFrame> {
    match name {
        "local" | "LOCAL" => Ok(ReferenceFrame::Local),
        "world" | "WORLD" => Ok(ReferenceFrame::World),
        "local_world_aligned" | "LOCAL_WORLD_ALIGNED" => Ok(ReferenceFrame::LocalWorldAligned),
        _ => Err(PyValueError::new_err(format!(
            "reference `{name}`: expected \"local\", \"world\" or \"local_world_aligned\""
        ))),
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file, with a free-flyer root joint if `free_flyer`
    /// (Pinocchio's `buildModel(path, JointModelFreeFlyer())`). What
    /// Pinocchio accepts loads; the file's oddities are issued as Python
    /// `UserWarning`s naming the line; errors raise `crocus.UrdfError`.
    #[staticmethod]
    #[pyo3(signature = (path, free_flyer=false))]
    fn from_urdf(py: Python<'_>, path: &Bound<'_, PyAny>, free_flyer: bool) -> PyResult<Self> {
        let path: String = path.str()?.extract()?;
        if !std::path::Path::new(&path).is_file() {
            return Err(PyFileNotFoundError::new_err(format!("{path}: no such URDF file")));
        }
        let root = if free_flyer {
            RootJoint::FreeFlyer
        } else {
            RootJoint::Fixed
        };
        let urdf = py
            .detach(|| read_urdf_file(&path, root))
            .map_err(|e| UrdfError::new_err(e.to_string()))?;
        let warn = py.import("warnings")?.getattr("warn")?;
        for w in urdf.warning_lines() {
            warn.call1((w,))?;
        }
        Ok(Self::new(urdf.model))
    }

    /// The configuration size.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }

    /// The velocity size.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }

    /// The joints' names, the universe first (Pinocchio's `model.names`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// The frames' names, in index order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The index of the frame `name` (raises `ValueError` if there is none).
    fn frame_id(&self, name: &Bound<'_, PyAny>) -> PyResult<usize> {
        self.frame(name)
    }

    /// The neutral configuration (Pinocchio's `neutral`).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.model.neutral())
    }

    /// Inverse dynamics `τ = M(q) a + b(q, v)` (with the armature).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, a) = (self.q(q)?, self.v("v", v)?, self.v("a", a)?);
        let mut w = self.work();
        Ok(convert::array1(py, rnea(&self.model, &mut w.0, &q, &v, &a)))
    }

    /// The nonlinear effects `b(q, v)` (Coriolis, centrifugal, gravity).
    fn nle<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.q(q)?, self.v("v", v)?);
        let mut w = self.work();
        Ok(convert::array1(py, nonlinear_effects(&self.model, &mut w.0, &q, &v)))
    }

    /// The joint-space inertia matrix `M(q)` (both triangles).
    fn crba<'py>(&self, py: Python<'py>, q: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        let mut w = self.work();
        Ok(convert::array2(py, crba(&self.model, &mut w.0, &q)))
    }

    /// Forward dynamics `q̈ = M⁻¹(τ − b)` by the articulated-body algorithm.
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, tau) = (self.q(q)?, self.v("v", v)?, self.v("tau", tau)?);
        let mut w = self.work();
        Ok(convert::array1(py, aba(&self.model, &mut w.0, &q, &v, &tau)))
    }

    /// `(∂τ/∂q, ∂τ/∂v, ∂τ/∂a = M)` of the RNEA (Pinocchio's `computeRNEADerivatives`).
    #[allow(clippy::type_complexity)]
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let (q, v, a) = (self.q(q)?, self.v("v", v)?, self.v("a", a)?);
        let mut w = self.work();
        let (data, dd) = &mut *w;
        rnea_derivatives(&self.model, data, dd, &q, &v, &a);
        let m = crba(&self.model, data, &q);
        Ok((
            convert::array2(py, &dd.dtau_dq),
            convert::array2(py, &dd.dtau_dv),
            convert::array2(py, m),
        ))
    }

    /// `(∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ = M⁻¹)` of the ABA (Pinocchio's `computeABADerivatives`).
    #[allow(clippy::type_complexity)]
    fn aba_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let (q, v, tau) = (self.q(q)?, self.v("v", v)?, self.v("tau", tau)?);
        let mut w = self.work();
        let (data, dd) = &mut *w;
        aba_derivatives(&self.model, data, dd, &q, &v, &tau)
            .map_err(|e| PyValueError::new_err(format!("aba_derivatives: M(q) is not positive definite ({e:?})")))?;
        Ok((
            convert::array2(py, &dd.ddq_dq),
            convert::array2(py, &dd.ddq_dv),
            convert::array2(py, &dd.ddq_dtau),
        ))
    }

    /// The centre of mass of the moving bodies, in the world frame.
    fn com<'py>(&self, py: Python<'py>, q: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q)?;
        let mut w = self.work();
        let c = center_of_mass(&self.model, &mut w.0, &q);
        Ok(convert::array1(py, c.as_slice()))
    }

    /// The placement `oMf` of `frame` (name or index) at `q`, as a 4 × 4
    /// homogeneous matrix (Pinocchio's `data.oMf[f].homogeneous`).
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, f) = (self.q(q)?, self.frame(frame)?);
        let mut w = self.work();
        forward_kinematics(&self.model, &mut w.0, &q);
        update_frame_placements(&self.model, &mut w.0);
        let m = w.0.oMf[f];
        let mut h = zeros(4, 4);
        for r in 0..3 {
            for c in 0..3 {
                h[(r, c)] = m.rotation[(r, c)];
            }
            h[(r, 3)] = m.translation[r];
        }
        h[(3, 3)] = 1.0;
        Ok(convert::array2(py, &h))
    }

    /// The Jacobian (6 × nv) of `frame` at `q` in `reference` (`"local"`,
    /// `"world"`, `"local_world_aligned"`), Pinocchio's
    /// `computeFrameJacobian`: rows `(v, ω)`.
    #[pyo3(signature = (q, frame, reference="local"))]
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        frame: &Bound<'_, PyAny>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, f, rf) = (self.q(q)?, self.frame(frame)?, self::reference(reference)?);
        let mut w = self.work();
        compute_joint_jacobians(&self.model, &mut w.0, &q);
        let mut j = zeros(6, self.model.nv);
        get_frame_jacobian(&self.model, &w.0, f, rf, j.as_mut());
        Ok(convert::array2(py, &j))
    }

    fn __repr__(&self) -> String {
        format!(
            "<crocus.Model: {} joints, {} frames, nq = {}, nv = {}>",
            self.model.joints.len() - 1,
            self.model.frames.len(),
            self.model.nq,
            self.model.nv
        )
    }
}

impl PyModel {
    fn new(model: Model) -> Self {
        let data = Data::new(&model);
        let dd = DerivativeData::new(&model);
        Self {
            model: Arc::new(model),
            work: Mutex::new((data, dd)),
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    Ok(())
}
