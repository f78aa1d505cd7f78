//! `stewart.Model`: the rigid-body model of a config's `[plant]` (SPEC §2), for controllers
//! written in Python.

use crate::arrays::rows;
use crate::config::Config;
use crate::errors::config_error;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use stewart_dynamics::{DisturbanceSchedule, StewartPlatform};
use stewart_kinematics::Vector6;
use stewart_smc::{NominalModel, PlatformState};

/// The rigid-body model of a config's `[plant]`: M(q), C(q, q̇)q̇, G and J(q) of SPEC §2
/// (the terms of the sliding mode controller's nominal model, SPEC §3).
#[pyclass(module = "stewart", name = "Model", frozen)]
pub struct Model {
    platform: StewartPlatform,
    nominal: NominalModel,
    /// The config it was built from (what it pickles as).
    config: Py<Config>,
}

#[pymethods]
impl Model {
    /// The model of `config`'s `[plant]` (a `stewart.Config`).
    #[new]
    fn new(config: &Bound<'_, Config>) -> PyResult<Model> {
        let cfg = &config.get().cfg;
        let parts = cfg
            .plant
            .build(DisturbanceSchedule::default(), &cfg.base_dir)
            .map_err(|e| config_error(e.within("plant")))?;
        Ok(Model {
            nominal: NominalModel::new(parts.model.clone()),
            platform: parts.model,
            config: config.clone().unbind(),
        })
    }

    /// The terms at (q, q̇): a dict of `mass` (6×6, kg and kg·m²), `coriolis` (C(q, q̇)q̇, 6),
    /// `gravity` (G, 6; N and N·m) and `jacobian` (J, 6×6: leg rates = J q̇).
    fn terms<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = rows(q, "q", Some(6))?;
        let qd = rows(qd, "qd", Some(6))?;
        if !(q.single && qd.single) {
            return Err(PyValueError::new_err(
                "q and qd must be one state each, shape (6,)",
            ));
        }
        let terms = self
            .platform
            .terms(
                &Vector6::from_column_slice(&q.data),
                &Vector6::from_column_slice(&qd.data),
            )
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let matrix = |m: &nalgebra::Matrix6<f64>| -> PyResult<Bound<'py, PyAny>> {
            // nalgebra is column-major: the transpose's storage is the row-major matrix.
            let rows: Vec<f64> = m.transpose().as_slice().to_vec();
            Ok(PyArray1::from_vec(py, rows).reshape([6, 6])?.into_any())
        };
        let out = PyDict::new(py);
        out.set_item("mass", matrix(&terms.mass)?)?;
        out.set_item(
            "coriolis",
            PyArray1::from_slice(py, terms.coriolis.as_slice()),
        )?;
        out.set_item(
            "gravity",
            PyArray1::from_slice(py, terms.gravity.as_slice()),
        )?;
        out.set_item("jacobian", matrix(&terms.jacobian)?)?;
        Ok(out)
    }

    /// The leg forces of the sliding mode controller's inverse dynamics (SPEC §3), N:
    /// τ = J⁻ᵀ(M q̈ + C(q, q̇)q̇ + G), solved as the built-in controller solves it (LU with
    /// partial pivoting; a singular Jacobian raises `ValueError`).
    fn leg_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = |x: &Bound<'py, PyAny>, what: &str| -> PyResult<Vector6<f64>> {
            let r = rows(x, what, Some(6))?;
            if !r.single {
                return Err(PyValueError::new_err(format!(
                    "{what} must have shape (6,)"
                )));
            }
            Ok(Vector6::from_column_slice(&r.data))
        };
        let state = PlatformState {
            q: v(q, "q")?,
            qd: v(qd, "qd")?,
        };
        let tau = self
            .nominal
            .leg_forces(&state, &v(qdd, "qdd")?)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyArray1::from_slice(py, tau.as_slice()))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let args = PyTuple::new(py, [self.config.clone_ref(py)])?;
        PyTuple::new(py, [py.get_type::<Model>().into_any(), args.into_any()])
    }

    /// The force limit of each leg, N.
    #[getter]
    fn force_limit(&self) -> f64 {
        self.platform.force_limit()
    }
}
