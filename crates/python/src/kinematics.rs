//! `stewart.ik` and `stewart.fk`: the kinematics of `stewart ik` / `stewart fk`, on one pose
//! or a batch.

use crate::arrays::rows;
use crate::config::Config;
use crate::errors::config_error;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use stewart_dynamics::DisturbanceSchedule;
use stewart_kinematics::{FkOptions, Geometry, StrokeWindow, Vector6, condition_number};

/// The geometry of `config`: SPEC §2's without one, else the `[plant]` of a `Config` or of
/// a config file.
fn geometry(config: Option<&Bound<'_, PyAny>>) -> PyResult<Geometry> {
    let Some(config) = config.filter(|c| !c.is_none()) else {
        return Ok(Geometry::paper());
    };
    if let Ok(c) = config.cast::<Config>() {
        let cfg = &c.get().cfg;
        let parts = cfg
            .plant
            .build(DisturbanceSchedule::default(), &cfg.base_dir)
            .map_err(|e| config_error(e.within("plant")))?;
        return Ok(parts.model.geometry().clone());
    }
    let path: PathBuf = config
        .extract()
        .map_err(|_| PyTypeError::new_err("config must be a stewart.Config, a path or None"))?;
    stewart_config::config::load_geometry(&path).map_err(config_error)
}

fn shaped<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    n: usize,
    single: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let width = v.len() / n.max(1);
    let a = PyArray1::from_vec(py, v);
    if single {
        Ok(a.into_any())
    } else {
        Ok(a.reshape([n, width])?.into_any())
    }
}

/// Inverse kinematics of `stewart ik --json`: leg lengths (m), Jacobian condition number
/// and the stroke check; a pose (6,) [x, y, z (m), φ, θ, ψ (rad)] or a batch (n, 6).
#[pyfunction]
#[pyo3(signature = (pose, config=None, stroke_min=StrokeWindow::PAPER.min, stroke_max=StrokeWindow::PAPER.max))]
pub fn ik<'py>(
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
    config: Option<&Bound<'py, PyAny>>,
    stroke_min: f64,
    stroke_max: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let geometry = geometry(config)?;
    let stroke = StrokeWindow::new(stroke_min, stroke_max)
        .map_err(|e| PyValueError::new_err(format!("stroke: {e}")))?;
    let poses = rows(pose, "pose", Some(6))?;
    let n = poses.n;
    let single = poses.single;
    let (legs, condition, ok, within) = py
        .detach(|| {
            let mut legs = Vec::with_capacity(6 * n);
            let mut condition = Vec::with_capacity(n);
            let mut ok = Vec::with_capacity(n);
            let mut within = Vec::with_capacity(6 * n);
            for (i, p) in poses.data.chunks(6).enumerate() {
                let q = Vector6::from_column_slice(p);
                let (l, j) = geometry
                    .legs_and_jacobian(&q)
                    .map_err(|e| format!("pose {i}: {e}"))?;
                legs.extend_from_slice(l.lengths.as_slice());
                condition.push(condition_number(&j));
                ok.push(stroke.check(&l.lengths).is_ok());
                within.extend(stroke.within(&l.lengths));
            }
            Ok::<_, String>((legs, condition, ok, within))
        })
        .map_err(PyValueError::new_err)?;
    let out = PyDict::new(py);
    out.set_item("legs", shaped(py, legs, n, single)?)?;
    let stroke_dict = PyDict::new(py);
    if single {
        out.set_item("condition", condition[0])?;
        stroke_dict.set_item("ok", ok[0])?;
        stroke_dict.set_item("within", within)?;
    } else {
        out.set_item("condition", PyArray1::from_vec(py, condition))?;
        stroke_dict.set_item("ok", PyArray1::from_vec(py, ok))?;
        stroke_dict.set_item("within", PyArray1::from_vec(py, within).reshape([n, 6])?)?;
    }
    stroke_dict.set_item("min", stroke.min)?;
    stroke_dict.set_item("max", stroke.max)?;
    out.set_item("stroke", stroke_dict)?;
    Ok(out)
}

/// Forward kinematics of `stewart fk` (Newton–Raphson): the pose with leg lengths `legs`
/// (m; (6,) or (n, 6)) from `guess` (default the neutral pose [0, 0, 0.25, 0, 0, 0]).
///
/// Returns the pose, or with `info=True` a dict as `stewart fk --json` prints: `pose`,
/// `iterations`, `residual` (m).
#[pyfunction]
#[pyo3(signature = (legs, guess=None, config=None, tolerance=None, max_iterations=None, info=false))]
#[allow(clippy::too_many_arguments)]
pub fn fk<'py>(
    py: Python<'py>,
    legs: &Bound<'py, PyAny>,
    guess: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    info: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let geometry = geometry(config)?;
    let lengths = rows(legs, "legs", Some(6))?;
    let n = lengths.n;
    let guesses = match guess.filter(|g| !g.is_none()) {
        Some(g) => {
            let g = rows(g, "guess", Some(6))?;
            if g.n != 1 && g.n != n {
                return Err(PyValueError::new_err(format!(
                    "guess must be one pose (6,) or one per row of legs ({n}, 6), got {} rows",
                    g.n
                )));
            }
            g.data
        }
        None => vec![0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
    };
    let defaults = FkOptions::default();
    let opts = FkOptions {
        tolerance: tolerance.unwrap_or(defaults.tolerance),
        max_iterations: max_iterations.unwrap_or(defaults.max_iterations),
    };
    let single = lengths.single;
    let (poses, iterations, residuals) = py
        .detach(|| {
            let mut poses = Vec::with_capacity(6 * n);
            let mut iterations = Vec::with_capacity(n);
            let mut residuals = Vec::with_capacity(n);
            for (i, l) in lengths.data.chunks(6).enumerate() {
                let g = if guesses.len() == 6 {
                    &guesses[..]
                } else {
                    &guesses[6 * i..6 * i + 6]
                };
                let s = geometry
                    .forward(
                        &Vector6::from_column_slice(l),
                        &Vector6::from_column_slice(g),
                        &opts,
                    )
                    .map_err(|e| format!("legs {i}: {e}"))?;
                poses.extend_from_slice(s.q.as_slice());
                iterations.push(s.iterations as u64);
                residuals.push(s.residual);
            }
            Ok::<_, String>((poses, iterations, residuals))
        })
        .map_err(PyValueError::new_err)?;
    let pose = shaped(py, poses, n, single)?;
    if !info {
        return Ok(pose);
    }
    let out = PyDict::new(py);
    out.set_item("pose", pose)?;
    if single {
        out.set_item("iterations", iterations[0])?;
        out.set_item("residual", residuals[0])?;
    } else {
        out.set_item("iterations", PyArray1::from_vec(py, iterations))?;
        out.set_item("residual", PyArray1::from_vec(py, residuals))?;
    }
    Ok(out.into_any())
}
