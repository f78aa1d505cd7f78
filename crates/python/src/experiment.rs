//! `stewart.experiment` and `stewart.draw`: experiments and Monte Carlo draws, run by the
//! same code as `stewart experiment`, with the GIL released.

use crate::config::Config;
use crate::errors::{SimulationError, config_error, runtime_error};
use crate::run::cell_value;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use stewart_experiment::execute::montecarlo::run_montecarlo;
use stewart_experiment::execute::run_experiment;
use stewart_experiment::experiment::Experiment;

/// An experiment file from its path (a `str` or `os.PathLike`), with the path.
pub(crate) fn load_experiment(config: &Bound<'_, PyAny>) -> PyResult<(PathBuf, Experiment)> {
    if config.cast::<Config>().is_ok() {
        return Err(PyTypeError::new_err(
            "an experiment is a file with [[scenario]] and [[controllers]]; give its path (a single run config is for stewart.simulate)",
        ));
    }
    let path: PathBuf = config
        .extract()
        .map_err(|_| PyTypeError::new_err("config must be the path of an experiment file"))?;
    let exp = Experiment::load(&path).map_err(config_error)?;
    Ok((path, exp))
}

/// An experiment file from its path.
fn load(config: &Bound<'_, PyAny>) -> PyResult<Experiment> {
    load_experiment(config).map(|(_, exp)| exp)
}

/// The columns of a CSV file: numeric columns as float64 arrays (an empty cell is NaN),
/// the others as lists of str.
pub(crate) fn csv_columns<'py>(py: Python<'py>, path: &Path) -> PyResult<Bound<'py, PyDict>> {
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| SimulationError::new_err(format!("{}: {e}", path.display())))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| SimulationError::new_err(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cells: Vec<Vec<String>> = vec![Vec::new(); header.len()];
    for rec in reader.records() {
        let rec = rec.map_err(|e| SimulationError::new_err(e.to_string()))?;
        for (j, c) in rec.iter().enumerate().take(header.len()) {
            cells[j].push(c.to_string());
        }
    }
    let dict = PyDict::new(py);
    for (name, column) in header.iter().zip(cells) {
        let numeric: Option<Vec<f64>> = column
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Some(f64::NAN)
                } else {
                    c.parse().ok()
                }
            })
            .collect();
        // `complete` and `runaway` are true/false (empty: not known, a failed draw's runaway).
        let flag = name == "complete" || name == "runaway";
        let textual = flag || ["scenario", "controller", "status"].contains(&name.as_str());
        match numeric.filter(|_| !textual) {
            Some(v) => dict.set_item(name, PyArray1::from_vec(py, v))?,
            None if flag => {
                let values: Vec<Bound<'_, PyAny>> = column
                    .iter()
                    .map(|c| cell_value(py, name, c))
                    .collect::<PyResult<_>>()?;
                dict.set_item(name, PyList::new(py, values)?)?
            }
            None => dict.set_item(name, column)?,
        }
    }
    Ok(dict)
}

/// Runs an experiment file as `stewart experiment --config F --out DIR [--runs N] [--seed S]`
/// does and returns (columns, summary): the columns of `montecarlo.csv` (or, without
/// `[montecarlo]`, of the per-run `metrics.csv`) and the text of `montecarlo.md` (or
/// `metrics.md`). `out`: the folder to write (default: a temporary one, removed);
/// `duration`, `scenarios` and `controllers` as `--duration`, `--scenario` and `--controller`.
#[pyfunction]
#[pyo3(signature = (config, runs=None, seed=None, threads=None, out=None, duration=None, scenarios=None, controllers=None))]
#[allow(clippy::too_many_arguments)]
pub fn _experiment<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    runs: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    duration: Option<f64>,
    scenarios: Option<Vec<String>>,
    controllers: Option<Vec<String>>,
) -> PyResult<(Bound<'py, PyDict>, String)> {
    let mut exp = load(config)?;
    if let Some(names) = scenarios {
        exp.retain_scenarios(&names).map_err(config_error)?;
    }
    if let Some(names) = controllers {
        exp.retain_controllers(&names).map_err(config_error)?;
    }
    if let Some(d) = duration {
        exp.set_duration(d).map_err(config_error)?;
    }
    if let Some(n) = runs {
        exp.set_montecarlo_runs(n).map_err(config_error)?;
    }
    if let Some(s) = seed {
        exp.set_montecarlo_seed(s).map_err(config_error)?;
    }
    let temp = match &out {
        Some(_) => None,
        None => Some(tempfile::tempdir().map_err(|e| SimulationError::new_err(e.to_string()))?),
    };
    let dir: PathBuf = match (&out, &temp) {
        (Some(o), _) => o.clone(),
        (None, Some(t)) => t.path().to_path_buf(),
        (None, None) => unreachable!("a temporary folder when no out is given"),
    };
    let pool = match threads {
        Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| SimulationError::new_err(e.to_string()))?,
        ),
        None => None,
    };
    let montecarlo = exp.montecarlo().is_some();
    let work = || -> Result<(PathBuf, PathBuf), stewart_sim::RuntimeError> {
        if montecarlo {
            let report = run_montecarlo(&exp, &dir, &|_| {})?;
            Ok((report.csv, report.markdown))
        } else {
            run_experiment(&exp, &dir, &|_| {})?;
            Ok((dir.join("metrics.csv"), dir.join("metrics.md")))
        }
    };
    let (csv, md) = py
        .detach(|| match &pool {
            Some(p) => p.install(work),
            None => work(),
        })
        .map_err(runtime_error)?;
    let columns = csv_columns(py, &csv)?;
    let summary = std::fs::read_to_string(&md)
        .map_err(|e| SimulationError::new_err(format!("{}: {e}", md.display())))?;
    drop(temp);
    Ok((columns, summary))
}

/// The run config of draw `i` of an experiment's `[montecarlo]` (the config
/// `stewart simulate` repeats the draw with), for one scenario × controller.
#[pyfunction]
#[pyo3(signature = (config, i, scenario=None, controller=None))]
pub fn draw(
    config: &Bound<'_, PyAny>,
    i: u64,
    scenario: Option<&str>,
    controller: Option<&str>,
) -> PyResult<Config> {
    let exp = load(config)?;
    let spec = exp.montecarlo().ok_or_else(|| {
        crate::errors::ConfigError::new_err("montecarlo: the experiment has no [montecarlo] table")
    })?;
    if i >= spec.runs {
        return Err(PyValueError::new_err(format!(
            "draw {i}: the experiment has draws 0..{}",
            spec.runs
        )));
    }
    let pick = |given: Option<&str>, names: &[String], what: &str| -> PyResult<String> {
        match given {
            Some(n) if names.iter().any(|m| m == n) => Ok(n.to_string()),
            Some(n) => Err(PyValueError::new_err(format!(
                "{what}: no `{n}`; known: {}",
                names.join(", ")
            ))),
            None if names.len() == 1 => Ok(names[0].clone()),
            None => Err(PyValueError::new_err(format!(
                "the experiment has several {what}s ({}); name one with {what}=",
                names.join(", ")
            ))),
        }
    };
    let s = pick(scenario, &exp.scenarios, "scenario")?;
    let c = pick(controller, &exp.controllers, "controller")?;
    let run = exp
        .runs
        .iter()
        .find(|r| r.scenario == s && r.controller == c)
        .ok_or_else(|| PyValueError::new_err("no such run"))?;
    let table = spec.rerun_table(run.table(), i).map_err(config_error)?;
    Config::from_table(table, &run.config.base_dir).map_err(config_error)
}
