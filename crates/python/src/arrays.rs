//! Array arguments: a float64 vector (k,) or matrix (n, k), with clear errors for the rest.

use numpy::{
    PyArrayDescrMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// A (n, k) row-major matrix and whether the argument was one row (k,).
pub struct Rows {
    pub data: Vec<f64>,
    pub n: usize,
    pub k: usize,
    pub single: bool,
}

/// Reads `x` as float64 (k,) or (n, k); lists of numbers are accepted, other dtypes and
/// shapes are a `TypeError` / `ValueError` naming the argument.
pub fn rows(x: &Bound<'_, PyAny>, what: &str, k: Option<usize>) -> PyResult<Rows> {
    let rows = if let Ok(a) = x.cast::<PyUntypedArray>() {
        let dtype = a.dtype();
        if !dtype.is_equiv_to(&numpy::dtype::<f64>(x.py())) {
            return Err(PyTypeError::new_err(format!(
                "{what} must be a float64 array, got dtype {dtype}; convert it with .astype(float)"
            )));
        }
        match a.ndim() {
            1 => {
                let v: PyReadonlyArray1<f64> = x.extract()?;
                let data = v.as_array().to_vec();
                Rows {
                    n: 1,
                    k: data.len(),
                    data,
                    single: true,
                }
            }
            2 => {
                let v: PyReadonlyArray2<f64> = x.extract()?;
                let v = v.as_array();
                let (n, k) = v.dim();
                Rows {
                    data: v.iter().copied().collect(),
                    n,
                    k,
                    single: false,
                }
            }
            d => {
                return Err(PyValueError::new_err(format!(
                    "{what} must be 1-D (k,) or 2-D (n, k), got {d} dimensions"
                )));
            }
        }
    } else if let Ok(v) = x.extract::<Vec<f64>>() {
        Rows {
            n: 1,
            k: v.len(),
            data: v,
            single: true,
        }
    } else if let Ok(v) = x.extract::<Vec<Vec<f64>>>() {
        let k = v.first().map_or(0, Vec::len);
        if v.iter().any(|r| r.len() != k) {
            return Err(PyValueError::new_err(format!(
                "{what}: rows of different lengths"
            )));
        }
        Rows {
            n: v.len(),
            k,
            data: v.concat(),
            single: false,
        }
    } else {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a float64 array (k,) or (n, k), got {}",
            x.get_type().name()?
        )));
    };
    if let Some(k) = k.filter(|&k| k != rows.k) {
        return Err(PyValueError::new_err(format!(
            "{what} must have {k} values per row, got {} (shape {})",
            rows.k,
            if rows.single {
                format!("({},)", rows.k)
            } else {
                format!("({}, {})", rows.n, rows.k)
            }
        )));
    }
    Ok(rows)
}
