//! `stewart.tune`: the rule-consequent tuning of `stewart tune`, with its options.

use crate::errors::config_error;
use crate::fis::Fis;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use stewart_experiment::tune::{
    Robust, ScenarioChoice, StartPoint, Statistic, Template, TuneError, TuneOptions, TuneSetup,
    format_tables, tune as run_tune, write_results,
};
use stewart_tuning::{Polling, System};

/// The files `stewart tune` writes besides its figures (removed first, as it does).
const RESULT_FILES: [&str; 5] = [
    "tuned_alpha.fis",
    "tuned_gamma.fis",
    "table.txt",
    "history.csv",
    "summary.json",
];

fn tune_error(e: TuneError) -> PyErr {
    match e {
        TuneError::Config(c) => config_error(c),
        TuneError::File { .. } => PyOSError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn parse<T: std::str::FromStr>(text: &str, what: &str) -> PyResult<T>
where
    T::Err: std::fmt::Display,
{
    text.parse()
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// Tunes the rule consequents of a controller's fuzzy systems by pattern search, as
/// `stewart tune` does with the same options (see the stub); the GIL is released.
///
/// Returns a dict: `start_cost`, `best_cost` (J), `evaluations`, `iterations`, `seconds`,
/// `stop`, `scenarios`, `per_scenario` (list of dicts), `alpha` / `gamma` (the tuned
/// `Fis`, or None), `tables` (the text `stewart tune` prints), and with `out` the files
/// written there (`tuned_*.fis`, table.txt, history.csv, summary.json; no figures).
#[pyfunction]
#[pyo3(signature = (config=None, out=None, *, controller=None, system=None, scenario="first", start="config", ranges=false, montecarlo=None, statistic=None, failure_cost=None, max_evaluations=None, max_time=None, duration=None, w_du=None, polling="opportunistic", early_abort=true))]
#[allow(clippy::too_many_arguments)]
pub fn tune<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    out: Option<PathBuf>,
    controller: Option<String>,
    system: Option<&str>,
    scenario: &str,
    start: &str,
    ranges: bool,
    montecarlo: Option<usize>,
    statistic: Option<&str>,
    failure_cost: Option<f64>,
    max_evaluations: Option<usize>,
    max_time: Option<f64>,
    duration: Option<f64>,
    w_du: Option<f64>,
    polling: &str,
    early_abort: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let system: Option<System> = system.map(|s| parse(s, "system")).transpose()?;
    let template = match (&controller, system) {
        (Some(name), _) => Template::Named(name.clone()),
        (None, Some(s)) => Template::WithSystems(s),
        (None, None) => Template::Default,
    };
    let mut setup = match &config {
        Some(path) => TuneSetup::load_controller(path, &template),
        None => TuneSetup::paper_with(&template),
    }
    .map_err(tune_error)?;
    if let Some(d) = duration {
        setup.set_duration(d).map_err(tune_error)?;
    }
    if let Some(w) = w_du {
        setup.set_w_du(w).map_err(tune_error)?;
    }
    let max_time = max_time
        .map(TuneOptions::max_time_from_seconds)
        .transpose()
        .map_err(tune_error)?;
    let Some(system) = system.or(setup.own_system()) else {
        return Err(PyValueError::new_err(format!(
            "controller `{}` has no fuzzy systems: pass system=\"alpha\"|\"gamma\"|\"both\"",
            setup.controller_name()
        )));
    };
    if statistic.is_some() && montecarlo.is_none() {
        return Err(PyValueError::new_err("statistic needs montecarlo=N"));
    }
    let statistic: Statistic = match statistic {
        Some(s) => parse(s, "statistic")?,
        None => Statistic::default(),
    };
    let mut options = TuneOptions::new(system);
    options.scenario = parse::<ScenarioChoice>(scenario, "scenario")?;
    options.start = parse::<StartPoint>(start, "start")?;
    options.ranges = ranges;
    options.montecarlo = montecarlo.map(|draws| Robust { draws, statistic });
    options.failure_cost = failure_cost.unwrap_or(f64::INFINITY);
    if let Some(n) = max_evaluations {
        if n == 0 {
            return Err(PyValueError::new_err("max_evaluations must be at least 1"));
        }
        options.max_evaluations = n;
    }
    options.max_time = max_time;
    options.polling = match polling {
        "opportunistic" => Polling::Opportunistic,
        "complete" => Polling::Complete,
        other => {
            return Err(PyValueError::new_err(format!(
                "polling: `{other}`; use \"opportunistic\" or \"complete\""
            )));
        }
    };
    options.early_abort = early_abort;
    let (outcome, files) = py
        .detach(|| -> Result<_, TuneError> {
            let outcome = run_tune(&setup, &options, &mut |_| {})?;
            let files = match &out {
                Some(dir) => {
                    for name in RESULT_FILES {
                        let _ = std::fs::remove_file(dir.join(name));
                    }
                    Some(write_results(&outcome, dir)?)
                }
                None => None,
            };
            Ok((outcome, files))
        })
        .map_err(tune_error)?;
    let d = PyDict::new(py);
    let r = &outcome.result;
    d.set_item("start_cost", outcome.start_cost)?;
    d.set_item("best_cost", r.best_cost)?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("seconds", r.elapsed.as_secs_f64())?;
    d.set_item("stop", outcome.stop_description())?;
    d.set_item("scenarios", outcome.scenarios.clone())?;
    let per = PyList::empty(py);
    for s in &outcome.per_scenario {
        let e = PyDict::new(py);
        e.set_item("scenario", &s.scenario)?;
        e.set_item("tuned_on", s.tuned_on)?;
        e.set_item("start_cost", s.start_cost)?;
        e.set_item("tuned_cost", s.tuned_cost)?;
        per.append(e)?;
    }
    d.set_item("per_scenario", per)?;
    let (alpha, gamma) = &outcome.tuned_systems;
    d.set_item("alpha", alpha.clone().map(Fis::from_rust))?;
    d.set_item("gamma", gamma.clone().map(Fis::from_rust))?;
    d.set_item("tables", format_tables(&outcome))?;
    if let Some(f) = files {
        let mut written: Vec<PathBuf> = f.fis.clone();
        written.extend([f.table, f.history, f.summary]);
        d.set_item("files", written)?;
    }
    Ok(d)
}
