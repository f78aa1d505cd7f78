//! `stewart.simulate` and `stewart.Run`: one run in memory, its log as arrays, its metrics,
//! and the folder `stewart simulate` writes.

use crate::config::Config;
use crate::controller::{Failure, PyController};
use crate::errors::{SimulationError, config_error, runtime_error};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyImportError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use stewart_experiment::execute::write_tables;
use stewart_experiment::experiment::write_config_table;
use stewart_sim::RuntimeError;
use stewart_sim::metrics::{MetricsTable, RunMetrics};
use stewart_sim::observer::{Flow, Stop, Watch};
use stewart_sim::run_dir::RunDir;
use stewart_sim::sim::{MemoryRun, Run as SimRun, run_in_memory};
use stewart_sim::step_time;
use stewart_sim::trajectory::Row;
use stewart_sim::trajectory::{HardwareColumns, LogColumns, Trajectory};

/// Steps between checks for Python signals (KeyboardInterrupt) during a run.
const SIGNAL_CHECK_EVERY: u64 = 2048;

/// The result of `stewart.simulate`: the log as arrays, the metrics and how the run ended.
///
/// Pickles as its arrays (with its config's TOML text, for `save`).
#[pyclass(module = "stewart", name = "Run", frozen)]
pub struct PyRun {
    run: MemoryRun,
    table: toml::Table,
    base_dir: PathBuf,
    /// False for a run made with `log=False` (no rows kept).
    logged: bool,
}

/// The config a `config` argument names: a `Config` or a path to a config file.
pub fn config_arg(config: &Bound<'_, PyAny>) -> PyResult<Config> {
    if let Ok(c) = config.cast::<Config>() {
        let c = c.get();
        return Ok(Config {
            table: c.table.clone(),
            base_dir: c.base_dir.clone(),
            cfg: c.cfg.clone(),
        });
    }
    let path: PathBuf = config.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err("config must be a stewart.Config or a path")
    })?;
    let text = stewart_config::input::read_text(&path, "config").map_err(config_error)?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let table = stewart_config::component::parse_toml(&text).map_err(config_error)?;
    Config::from_table(table, &base).map_err(config_error)
}

/// Runs a config in process, with the GIL released, and returns its `Run`.
///
/// `config`: a `stewart.Config` or the path of a run config. `duration` (s) overrides
/// `[simulation] duration`, as `stewart simulate --duration` does.
///
/// `controller`: any object with `compute(t, q, qd, q_ref, qd_ref, qdd_ref)`, called every
/// control step with t in s and float64 arrays of 6 (q = [x, y, z (m), φ, θ, ψ (rad)], rates
/// per s; with leg encoders q, q̇ are the estimator's), returning 6 leg forces (N). With a
/// `diagnostics` list (≤ 18 column names) it returns `(forces, values)` and the values are
/// logged between `ed_psi` and `tau_cmd_1`. An optional `reset()` is called once before the
/// run. It replaces `[controller]`; the sensor and estimator of the config still apply and the
/// applied forces are clamped to the force limit. An exception it raises propagates as raised
/// (its traceback kept), with the failed run as the exception's attribute `run`.
///
/// Ctrl-C (a KeyboardInterrupt, checked every 2048 steps) stops the run likewise, with the
/// partial run on the exception. `log=False` keeps no rows (metrics and status only; such a
/// run cannot be saved).
#[pyfunction]
#[pyo3(signature = (config, duration=None, controller=None, *, log=true))]
pub fn simulate(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    duration: Option<f64>,
    controller: Option<&Bound<'_, PyAny>>,
    log: bool,
) -> PyResult<PyRun> {
    let mut config = config_arg(config)?;
    if let Some(d) = duration {
        config = config.with_duration(d).map_err(config_error)?;
    }
    let cfg = config.cfg.clone();
    let failure: Failure = Arc::new(Mutex::new(None));
    let built = match controller {
        None => SimRun::build(&cfg).map_err(runtime_error)?,
        Some(obj) => {
            let c = PyController::new(obj, failure.clone())?;
            PyController::reset_object(obj)?;
            SimRun::with_built_controller(&cfg, move |model| {
                Box::new(c.with_force_limit(model.force_limit()))
            })
            .map_err(runtime_error)?
        }
    };
    let every = log.then_some(cfg.log.every);
    let interrupt = failure.clone();
    // Python's signal handlers (Ctrl-C) run every few thousand steps: an exception they
    // raise stops the run there and propagates like a controller's.
    let dt = cfg.simulation.dt;
    let mut k = 0u64;
    let mut reason = None;
    let watch = Watch(|_: &Row| -> Result<Flow, RuntimeError> {
        let step = k;
        k += 1;
        if step == 0 || step % SIGNAL_CHECK_EVERY != 0 {
            return Ok(Flow::Continue);
        }
        let Some(e) = Python::attach(|py| py.check_signals()).err() else {
            return Ok(Flow::Continue);
        };
        reason = Some(format!(
            "interrupted at t = {} s: {e}",
            step_time(step as f64 * dt)
        ));
        if let Ok(mut slot) = interrupt.lock() {
            slot.get_or_insert(e);
        }
        Ok(Flow::Stop(Stop::Halted))
    });
    let mut run = py.detach(|| run_in_memory(built, every, watch));
    if let Some(r) = reason {
        run.error = Some(r);
    }
    let result = PyRun {
        run,
        table: config.table,
        base_dir: config.base_dir,
        logged: log,
    };
    let raised = failure.lock().ok().and_then(|mut f| f.take());
    if let Some(e) = raised {
        // The exception as it was raised (its traceback kept), with the failed run on it.
        let value = e.value(py);
        let _ = value.setattr("run", Py::new(py, result)?);
        if let Ok(add_note) = value.getattr("add_note") {
            let _ = add_note
                .call1(("stewart: the run failed at this step (see the exception's `run`)",));
        }
        return Err(e);
    }
    Ok(result)
}

fn header(columns: &LogColumns) -> Vec<String> {
    columns.header()
}

impl PyRun {
    fn values(&self) -> (Vec<f64>, usize) {
        let columns = &self.run.trajectory.columns;
        let width = columns.len();
        let mut values = Vec::with_capacity(width * self.run.trajectory.rows.len());
        for row in &self.run.trajectory.rows {
            columns.values_into(row, &mut values);
        }
        (values, width)
    }

    fn metrics_table(&self, name: &str) -> MetricsTable {
        let mut table = MetricsTable::default();
        table.push("run", name, self.run.metrics);
        table
    }
}

/// The cells of a metrics.csv as Python values: bools, ints, floats, `None` for an empty cell.
pub fn cell_value<'py>(py: Python<'py>, column: &str, cell: &str) -> PyResult<Bound<'py, PyAny>> {
    let int_columns = ["samples", "settled_samples", "non_finite_rows", "draw"];
    Ok(match cell {
        "" => py.None().into_bound(py),
        "true" => true.into_pyobject(py)?.to_owned().into_any(),
        "false" => false.into_pyobject(py)?.to_owned().into_any(),
        _ if int_columns.contains(&column) => match cell.parse::<i64>() {
            Ok(n) => n.into_pyobject(py)?.into_any(),
            Err(_) => cell.into_pyobject(py)?.into_any(),
        },
        _ => match cell.parse::<f64>() {
            Ok(x) => x.into_pyobject(py)?.into_any(),
            Err(_) => cell.into_pyobject(py)?.into_any(),
        },
    })
}

#[pymethods]
impl PyRun {
    /// The log: column name (SPEC §5, as in trajectory.csv) → 1-D float64 array, one value
    /// per kept row (every `[log] every`-th step); t in s, q in m and rad, forces in N.
    #[getter]
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (values, width) = self.values();
        let n = self.run.trajectory.rows.len();
        let dict = PyDict::new(py);
        for (j, name) in header(&self.run.trajectory.columns).iter().enumerate() {
            let column: Vec<f64> = (0..n).map(|i| values[i * width + j]).collect();
            dict.set_item(name, PyArray1::from_vec(py, column))?;
        }
        Ok(dict)
    }

    /// The log as one (rows, columns) float64 array, columns in the order of `columns`.
    fn log_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (values, width) = self.values();
        let n = self.run.trajectory.rows.len();
        PyArray1::from_vec(py, values).reshape([n, width])
    }

    /// The log's column names, in trajectory.csv order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        header(&self.run.trajectory.columns)
    }

    /// The metrics: each column of metrics.csv after `scenario` and `controller` → its value
    /// (SI units: m, rad, N, s; `None` where the CSV cell is empty).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut buf = Vec::new();
        self.metrics_table("controller")
            .write_csv(&mut buf)
            .map_err(|e| SimulationError::new_err(e.to_string()))?;
        let mut reader = csv::Reader::from_reader(buf.as_slice());
        let head = reader
            .headers()
            .map_err(|e| SimulationError::new_err(e.to_string()))?
            .clone();
        let dict = PyDict::new(py);
        if let Some(Ok(rec)) = reader.records().next() {
            for (h, cell) in head.iter().zip(rec.iter()).skip(2) {
                dict.set_item(h, cell_value(py, h, cell)?)?;
            }
        }
        Ok(dict)
    }

    /// True when every step ran.
    #[getter]
    fn complete(&self) -> bool {
        self.run.error.is_none() && self.run.rows == self.run.steps
    }

    /// Why the run stopped early (the message of `PARTIAL`), or None.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.run.error.clone()
    }

    /// `"complete"`, or `"failed at t = … s: …"` (the reason).
    #[getter]
    fn status(&self) -> String {
        match &self.run.error {
            None => "complete".to_string(),
            Some(r) => format!("failed: {r}"),
        }
    }

    /// Steps taken (all of them for a complete run).
    #[getter]
    fn steps_taken(&self) -> u64 {
        self.run.rows
    }

    /// Steps the config asked for.
    #[getter]
    fn steps(&self) -> u64 {
        self.run.steps
    }

    /// The run's config.
    #[getter]
    fn config(&self) -> PyResult<Config> {
        Config::from_table(self.table.clone(), &self.base_dir).map_err(config_error)
    }

    /// The log as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            PyImportError::new_err("Run.to_pandas needs pandas: pip install pandas")
        })?;
        let log = self.log(py)?;
        let columns = self.columns();
        pandas.call_method(
            "DataFrame",
            (log,),
            Some(&[("columns", columns)].into_py_dict(py)?),
        )
    }

    /// Writes the folder `stewart simulate --out dir` writes: trajectory.csv and metrics.csv
    /// (the same bytes), metrics.md, config.toml and, for a run that stopped early, PARTIAL.
    /// Figures are not drawn. `name` is the run's name in the metrics tables.
    #[pyo3(signature = (dir, name="controller"))]
    fn save(&self, py: Python<'_>, dir: PathBuf, name: &str) -> PyResult<()> {
        stewart_config::names::check_name(name)
            .map_err(|m| PyValueError::new_err(format!("name: {m}")))?;
        if !self.logged {
            return Err(PyValueError::new_err(
                "this run kept no log (simulate(..., log=False)): simulate it with log=True to save it",
            ));
        }
        py.detach(|| self.write(&dir, name)).map_err(runtime_error)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let module = py.import("stewart._stewart")?;
        let ctor = module.getattr("_run_from_state")?;
        let state = PyDict::new(py);
        state.set_item("columns", self.columns())?;
        state.set_item("values", self.log_array(py)?)?;
        // TOML, whose floats read back exactly.
        let metrics = toml::to_string(&self.run.metrics)
            .map_err(|e| SimulationError::new_err(e.to_string()))?;
        state.set_item("metrics", metrics)?;
        state.set_item("error", self.run.error.clone())?;
        state.set_item("rows", self.run.rows)?;
        state.set_item("steps", self.run.steps)?;
        state.set_item(
            "config",
            toml::to_string(&self.table).map_err(|e| SimulationError::new_err(e.to_string()))?,
        )?;
        state.set_item("base_dir", self.base_dir.clone())?;
        state.set_item("logged", self.logged)?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [state])?.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Run({} of {} steps, {} rows kept, {})",
            self.run.rows,
            self.run.steps,
            self.run.trajectory.rows.len(),
            self.status()
        )
    }
}

use pyo3::types::IntoPyDict;

impl PyRun {
    fn write(&self, dir: &Path, name: &str) -> Result<(), stewart_sim::RuntimeError> {
        let run_dir = RunDir::create(dir)?;
        let mut log = run_dir.open_log(&self.run.trajectory.columns, &[])?;
        for row in &self.run.trajectory.rows {
            log.write_row(row)?;
        }
        log.finish()?;
        write_tables(&self.metrics_table(name), dir)?;
        write_config_table(dir, &self.table, &self.base_dir)?;
        if let Some(reason) = &self.run.error {
            run_dir.mark_partial(&format!(
                "partial run: {} of {} steps; stopped by: {reason}",
                self.run.rows, self.run.steps
            ))?;
        }
        Ok(())
    }
}

/// The log columns a header names (diagnostics between `ed_psi` and `tau_cmd_1`, the
/// SPEC §9 groups by their first column).
fn columns_from_header(names: &[String]) -> Option<LogColumns> {
    let start = names.iter().position(|n| n == "ed_psi")? + 1;
    let end = names.iter().position(|n| n == "tau_cmd_1")?;
    let has = |c: &str| names.iter().any(|n| n == c);
    let hw = HardwareColumns {
        force: has("force_1"),
        estimate: has("qhat_x"),
        encoders: has("lmeas_1"),
        stop: has("stop_1"),
    };
    let columns = LogColumns::new(names.get(start..end)?.to_vec())
        .ok()?
        .with_hardware(hw);
    (columns.header() == names).then_some(columns)
}

/// Rebuilds a pickled `Run` from its state.
#[pyfunction]
pub fn _run_from_state(state: &Bound<'_, PyDict>) -> PyResult<PyRun> {
    let bad = || PyValueError::new_err("not the state of a pickled stewart.Run");
    let get = |k: &str| state.get_item(k).ok().flatten().ok_or_else(bad);
    let names: Vec<String> = get("columns")?.extract()?;
    let columns = columns_from_header(&names).ok_or_else(bad)?;
    let values: PyReadonlyArray2<f64> = get("values")?.extract()?;
    let values = values.as_array();
    let rows = values
        .rows()
        .into_iter()
        .map(|r| columns.row_from_values(&r.to_vec()).ok_or_else(bad))
        .collect::<PyResult<Vec<_>>>()?;
    let metrics: String = get("metrics")?.extract()?;
    let metrics: RunMetrics = toml::from_str(&metrics).map_err(|_| bad())?;
    let text: String = get("config")?.extract()?;
    let table = stewart_config::component::parse_toml(&text).map_err(config_error)?;
    Ok(PyRun {
        run: MemoryRun {
            trajectory: Trajectory { columns, rows },
            metrics,
            error: get("error")?.extract()?,
            rows: get("rows")?.extract()?,
            steps: get("steps")?.extract()?,
        },
        table,
        base_dir: get("base_dir")?.extract()?,
        logged: get("logged")?.extract()?,
    })
}
