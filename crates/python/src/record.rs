//! `stewart.record`'s Rust half: a run folder read into the arrays of a recording (the same
//! [`stewart_record::Recording`] `stewart record` writes as MCAP), and the MCAP writer itself.
//! The `.rrd` encoder is Python (`stewart/record.py`), on Rerun's SDK.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use stewart_record::scene::{base_ends_in_platform, force_colour, outline, transform};
use stewart_record::{Format, Recording};

fn value_error(e: stewart_record::RecordError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An (n, k) float64 array of row-major `data`.
fn matrix<'py>(py: Python<'py>, data: Vec<f64>, k: usize) -> PyResult<Bound<'py, PyAny>> {
    let n = data.len() / k.max(1);
    Ok(PyArray1::from_vec(py, data).reshape([n, k])?.into_any())
}

/// Checks `out` for the recording of `run` (`flag` names it in messages) and returns its
/// format: `"mcap"` or `"rrd"`.
#[pyfunction]
#[pyo3(signature = (run, out, flag="out"))]
pub fn _record_check(run: PathBuf, out: PathBuf, flag: &str) -> PyResult<&'static str> {
    match stewart_record::check_output(&run, &out, flag).map_err(value_error)? {
        Format::Mcap => Ok("mcap"),
        Format::Rerun => Ok("rrd"),
    }
}

/// Writes the MCAP recording of the run folder `run` to `out`, as `stewart record` does;
/// returns the number of rows recorded.
#[pyfunction]
#[pyo3(signature = (run, out, every=1))]
pub fn _record_mcap(py: Python<'_>, run: PathBuf, out: PathBuf, every: usize) -> PyResult<usize> {
    py.detach(|| {
        let rec = Recording::from_run(&run, every)?;
        stewart_record::mcap::write_mcap(&rec, &out)?;
        Ok(rec.len())
    })
    .map_err(value_error)
}

/// The arrays of the recording of the run folder `run` (every `every`-th row), for the
/// Rerun encoder: times, the platform's and the reference's translations and quaternions
/// ([x, y, z, w]), the legs' base ends in the platform frame, their colours, the anchors and
/// outlines, the signal groups with their units, the config text and the stop.
#[pyfunction]
#[pyo3(signature = (run, every=1))]
pub fn _recording<'py>(
    py: Python<'py>,
    run: PathBuf,
    every: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let rec = py
        .detach(|| Recording::from_run(&run, every))
        .map_err(value_error)?;
    let n = rec.len();
    let (mut translation, mut rotation) = (Vec::with_capacity(3 * n), Vec::with_capacity(4 * n));
    let (mut ref_translation, mut ref_rotation) =
        (Vec::with_capacity(3 * n), Vec::with_capacity(4 * n));
    let mut base_ends = Vec::with_capacity(18 * n);
    let mut colours: Vec<u8> = Vec::with_capacity(24 * n);
    for k in 0..n {
        let (p, q) = transform(&rec.pose[k]);
        translation.extend(p);
        rotation.extend(q);
        let (p, q) = transform(&rec.reference[k]);
        ref_translation.extend(p);
        ref_rotation.extend(q);
        for end in base_ends_in_platform(&rec.pose[k], &rec.base_anchors) {
            base_ends.extend(end);
        }
        for f in rec.leg_force[k] {
            colours.extend(force_colour(f, rec.force_range));
        }
    }
    let d = PyDict::new(py);
    d.set_item("name", &rec.name)?;
    d.set_item("every", rec.every)?;
    d.set_item("t", PyArray1::from_vec(py, rec.t.clone()))?;
    d.set_item("translation", matrix(py, translation, 3)?)?;
    d.set_item("quaternion", matrix(py, rotation, 4)?)?;
    d.set_item("reference_translation", matrix(py, ref_translation, 3)?)?;
    d.set_item("reference_quaternion", matrix(py, ref_rotation, 4)?)?;
    d.set_item(
        "base_ends",
        PyArray1::from_vec(py, base_ends).reshape([n, 6, 3])?,
    )?;
    d.set_item(
        "leg_colours",
        PyArray1::from_vec(py, colours).reshape([n, 6, 4])?,
    )?;
    let flat = |a: &[[f64; 3]]| a.iter().flatten().copied().collect::<Vec<f64>>();
    d.set_item(
        "leg_force",
        matrix(py, rec.leg_force.iter().flatten().copied().collect(), 6)?,
    )?;
    d.set_item("leg_force_column", rec.leg_force_column)?;
    d.set_item("force_range", rec.force_range)?;
    d.set_item("base_anchors", matrix(py, flat(&rec.base_anchors), 3)?)?;
    d.set_item(
        "platform_anchors",
        matrix(py, flat(&rec.platform_anchors), 3)?,
    )?;
    d.set_item(
        "base_outline",
        matrix(py, flat(&outline(&rec.base_anchors)), 3)?,
    )?;
    d.set_item(
        "platform_outline",
        matrix(py, flat(&outline(&rec.platform_anchors)), 3)?,
    )?;
    let groups = PyList::empty(py);
    for g in &rec.groups {
        let gd = PyDict::new(py);
        gd.set_item("name", &g.name)?;
        gd.set_item("description", &g.description)?;
        let names: Vec<&str> = g.channels.iter().map(|c| c.name.as_str()).collect();
        let columns: Vec<&str> = g.channels.iter().map(|c| c.column.as_str()).collect();
        let units: Vec<&str> = g.channels.iter().map(|c| c.unit.as_str()).collect();
        gd.set_item("channels", names)?;
        gd.set_item("columns", columns)?;
        gd.set_item("units", units)?;
        gd.set_item("values", matrix(py, g.values.clone(), g.channels.len())?)?;
        groups.append(gd)?;
    }
    d.set_item("groups", groups)?;
    d.set_item("config", &rec.config)?;
    match &rec.stop {
        Some(s) => d.set_item("stop", (s.t, s.reason.as_str()))?,
        None => d.set_item("stop", py.None())?,
    }
    match &rec.latency {
        Some(l) => {
            let ld = PyDict::new(py);
            for (k, v) in &l.metrics {
                ld.set_item(k, v)?;
            }
            d.set_item("latency", ld)?;
            d.set_item("latency_histogram", l.histogram.clone())?;
        }
        None => {
            d.set_item("latency", py.None())?;
            d.set_item("latency_histogram", py.None())?;
        }
    }
    Ok(d)
}
