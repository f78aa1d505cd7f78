//! `stewart.Fis`: a fuzzy inference system (MATLAB `.fis`) evaluated on arrays.

use crate::arrays::rows;
use crate::errors::fis_error;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use stewart_fuzzy::{Fis as RustFis, FuzzyInferenceSystem, paper};

/// Rows per parallel chunk; fewer rows run on the calling thread.
const CHUNK: usize = 4096;

/// A fuzzy inference system (Mamdani or Sugeno, MATLAB `.fis` semantics).
///
/// `Fis.read(path)`, `Fis.paper("alpha" | "gamma")`, `Fis.from_fis(text)`; pickles as its
/// `.fis` text.
#[pyclass(module = "stewart", name = "Fis", frozen)]
pub struct Fis {
    fis: Arc<RustFis>,
}

impl Fis {
    /// A `Fis` of a system built in Rust.
    pub fn from_rust(fis: RustFis) -> Fis {
        Fis { fis: Arc::new(fis) }
    }
}

#[pymethods]
impl Fis {
    /// Reads a MATLAB `.fis` file; raises `stewart.FisError` naming the line that is wrong.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Fis> {
        let fis = RustFis::read_file(&path).map_err(fis_error)?;
        Ok(Fis { fis: Arc::new(fis) })
    }

    /// Parses `.fis` text.
    #[staticmethod]
    fn from_fis(text: &str) -> PyResult<Fis> {
        let fis = RustFis::from_fis_str(text).map_err(fis_error)?;
        Ok(Fis { fis: Arc::new(fis) })
    }

    /// The paper's gain system with its tuned table: `"alpha"` (α ∈ [1, 9], Table 2) or
    /// `"gamma"` (Γ ∈ [10, 90], Table 1); inputs e, e_dot on [−1, 1]. The system of
    /// `stewart fis export --system alpha|gamma`.
    #[staticmethod]
    fn paper(name: &str) -> PyResult<Fis> {
        let fis = match name.to_ascii_lowercase().as_str() {
            "alpha" => paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE),
            "gamma" => paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "Fis.paper: no system `{name}`; the paper has \"alpha\" and \"gamma\""
                )));
            }
        }
        .map_err(fis_error)?;
        Ok(Fis { fis: Arc::new(fis) })
    }

    /// Writes the system as a MATLAB `.fis` file.
    fn write(&self, path: PathBuf) -> PyResult<()> {
        self.fis.write_file(&path).map_err(fis_error)
    }

    /// The system as `.fis` text.
    fn to_fis(&self) -> String {
        self.fis.to_fis_string()
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> String {
        self.fis.name().to_string()
    }

    /// Input variable names, in order.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.fis
            .input_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Output variable names, in order.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.fis
            .output_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Evaluates the system: `x` float64 (n, k) → (n, m), or (k,) → (m,), k inputs, m outputs.
    ///
    /// Inputs outside their ranges are clamped (MATLAB semantics). The GIL is released, and
    /// more than 4096 rows are evaluated in parallel; the values equal `stewart fis eval`'s.
    fn evaluate<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let k = self.fis.num_inputs();
        let m = self.fis.num_outputs();
        let input = rows(x, "x", Some(k))?;
        let fis = self.fis.clone();
        let n = input.n;
        let out = py
            .detach(move || evaluate_rows(&fis, &input.data, n, k, m))
            .map_err(fis_error)?;
        let array = PyArray1::from_vec(py, out);
        if input.single {
            Ok(array.into_any())
        } else {
            Ok(array.reshape([n, m])?.into_any())
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<Fis>().getattr("from_fis")?;
        let args = PyTuple::new(py, [self.fis.to_fis_string()])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Fis({:?}, inputs={:?}, outputs={:?})",
            self.fis.name(),
            self.fis.input_names(),
            self.fis.output_names()
        )
    }
}

/// Evaluates n rows of k inputs into n rows of m outputs (in parallel chunks when large).
fn evaluate_rows(
    fis: &RustFis,
    x: &[f64],
    n: usize,
    k: usize,
    m: usize,
) -> Result<Vec<f64>, String> {
    let mut out = vec![0.0; n * m];
    let chunk = |(c, (xs, ys)): (usize, (&[f64], &mut [f64]))| -> Result<(), String> {
        let mut scratch = fis.new_scratch();
        for (i, (xi, yi)) in xs.chunks(k.max(1)).zip(ys.chunks_mut(m.max(1))).enumerate() {
            fis.evaluate_into(xi, yi, &mut scratch)
                .map_err(|e| format!("row {}: {e}", c * CHUNK + i))?;
        }
        Ok(())
    };
    if n <= CHUNK || k == 0 || m == 0 {
        chunk((0, (x, &mut out)))?;
    } else {
        x.par_chunks(CHUNK * k)
            .zip(out.par_chunks_mut(CHUNK * m))
            .enumerate()
            .try_for_each(chunk)?;
    }
    Ok(out)
}
