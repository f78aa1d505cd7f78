//! A controller written in Python, run as a `stewart_smc::Controller` inside the Rust loop.

use nalgebra::Vector6;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Arc, Mutex};
use stewart_smc::{
    ControlCommand, Controller, MAX_DIAGNOSTICS, PlatformState, Reference, SmcError,
};

/// The Python exception that stopped a run, kept for the caller to raise.
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// Calls `compute(t, q, qd, q_ref, qd_ref, qdd_ref)` of a Python object every control step
/// (taking the GIL for the call); its forces are clamped to the force limit.
pub struct PyController {
    object: Py<PyAny>,
    force_limit: f64,
    diagnostics: Vec<String>,
    failure: Failure,
}

impl PyController {
    /// Reads the object's optional `diagnostics` (a list of at most 18 names) and checks
    /// that it has a callable `compute`.
    pub fn new(object: &Bound<'_, PyAny>, failure: Failure) -> PyResult<PyController> {
        let compute = object.getattr("compute").map_err(|_| {
            PyTypeError::new_err(
                "controller= needs an object with a method compute(t, q, qd, q_ref, qd_ref, qdd_ref)",
            )
        })?;
        if !compute.is_callable() {
            return Err(PyTypeError::new_err("controller.compute is not callable"));
        }
        let diagnostics: Vec<String> = match object.getattr_opt("diagnostics")? {
            None => Vec::new(),
            Some(d) if d.is_none() => Vec::new(),
            Some(d) => d.extract().map_err(|_| {
                PyTypeError::new_err("controller.diagnostics must be a list of str (column names)")
            })?,
        };
        if diagnostics.len() > MAX_DIAGNOSTICS {
            return Err(PyValueError::new_err(format!(
                "controller.diagnostics has {} names; at most {MAX_DIAGNOSTICS} fit the log",
                diagnostics.len()
            )));
        }
        Ok(PyController {
            object: object.clone().unbind(),
            force_limit: f64::INFINITY,
            diagnostics,
            failure,
        })
    }

    /// The same controller clamping to ±`force_limit` (N).
    pub fn with_force_limit(mut self, force_limit: f64) -> Self {
        self.force_limit = force_limit;
        self
    }

    fn call(
        &self,
        py: Python<'_>,
        t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> PyResult<()> {
        let v = |x: &Vector6<f64>| PyArray1::from_slice(py, x.as_slice());
        let args = (
            t,
            v(&state.q),
            v(&state.qd),
            v(&reference.q),
            v(&reference.qd),
            v(&reference.qdd),
        );
        let result = self.object.bind(py).call_method1("compute", args)?;
        let (forces, diagnostics) = if self.diagnostics.is_empty() {
            (result, None)
        } else {
            let pair = result.cast::<PyTuple>().ok().filter(|p| p.len() == 2).ok_or_else(|| {
                PyTypeError::new_err(
                    "controller.compute must return (forces, diagnostic_values) when the controller declares diagnostics",
                )
            })?;
            (pair.get_item(0)?, Some(pair.get_item(1)?))
        };
        let forces = values(&forces, "forces")?;
        if forces.len() != 6 {
            return Err(PyValueError::new_err(format!(
                "controller.compute returned {} forces; it must return 6 (N)",
                forces.len()
            )));
        }
        if let Some(i) = forces.iter().position(|f| !f.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "controller.compute returned a non-finite force for leg {}: {}",
                i + 1,
                forces[i]
            )));
        }
        if let Some(d) = diagnostics {
            let d = values(&d, "diagnostic values")?;
            if d.len() != self.diagnostics.len() {
                return Err(PyValueError::new_err(format!(
                    "controller.compute returned {} diagnostic values for {} diagnostics",
                    d.len(),
                    self.diagnostics.len()
                )));
            }
            out.diagnostics[..d.len()].copy_from_slice(&d);
        }
        out.tau_cmd = Vector6::from_column_slice(&forces);
        out.tau = out
            .tau_cmd
            .map(|f| f.clamp(-self.force_limit, self.force_limit));
        Ok(())
    }

    /// Calls the object's `reset()` if it has one.
    pub fn reset_object(object: &Bound<'_, PyAny>) -> PyResult<()> {
        if let Some(reset) = object.getattr_opt("reset")? {
            reset.call0()?;
        }
        Ok(())
    }
}

/// A float64 vector from a 1-D float64 array or any sequence of numbers.
fn values(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<f64>>() {
        return Ok(a.as_array().to_vec());
    }
    obj.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "controller.compute: the {what} must be a 1-D float array or a sequence of numbers, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })
}

impl Controller for PyController {
    fn step(
        &mut self,
        t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> Result<(), SmcError> {
        Python::attach(|py| {
            self.call(py, t, state, reference, out).map_err(|e| {
                let reason = format!("the Python controller raised {e}");
                if let Ok(mut slot) = self.failure.lock() {
                    slot.get_or_insert(e);
                }
                SmcError::InvalidParameter {
                    name: "controller",
                    reason,
                }
            })
        })
    }

    fn diagnostics(&self) -> Vec<String> {
        self.diagnostics.clone()
    }
}
