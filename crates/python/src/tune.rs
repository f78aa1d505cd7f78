//! `stewart.tune`: the rule-consequent tuning of `stewart tune`, with its options.

use crate::errors::config_error;
use crate::fis::Fis;
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use stewart_experiment::tune::{
    Robust, ScenarioChoice, StartPoint, Statistic, TUNE_MANIFEST, TUNE_OUTPUTS, Template,
    TuneError, TuneFiles, TuneOptions, TuneOutcome, TuneSetup, fis_inputs, format_tables,
    remove_own_outputs, tune as run_tune, write_manifest, write_results,
};
use stewart_tuning::{Polling, System};

pub fn tune_error(e: TuneError) -> PyErr {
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

/// The options of `stewart.tune` (and of `stewart.distributed.tune`), as given.
#[derive(Clone, Debug)]
pub struct TuneArgs {
    pub config: Option<PathBuf>,
    pub controller: Option<String>,
    pub system: Option<String>,
    pub scenario: String,
    pub start: String,
    pub ranges: bool,
    pub montecarlo: Option<usize>,
    pub statistic: Option<String>,
    pub failure_cost: Option<f64>,
    pub max_evaluations: Option<usize>,
    pub max_time: Option<f64>,
    pub duration: Option<f64>,
    pub w_du: Option<f64>,
    pub polling: String,
    pub early_abort: bool,
}

/// The keyword options of `stewart.tune` besides `config` and `out`.
pub const TUNE_OPTIONS: [&str; 14] = [
    "controller",
    "system",
    "scenario",
    "start",
    "ranges",
    "montecarlo",
    "statistic",
    "failure_cost",
    "max_evaluations",
    "max_time",
    "duration",
    "w_du",
    "polling",
    "early_abort",
];

impl TuneArgs {
    /// The defaults of `stewart.tune`.
    pub fn new(config: Option<PathBuf>) -> TuneArgs {
        TuneArgs {
            config,
            controller: None,
            system: None,
            scenario: "first".into(),
            start: "config".into(),
            ranges: false,
            montecarlo: None,
            statistic: None,
            failure_cost: None,
            max_evaluations: None,
            max_time: None,
            duration: None,
            w_du: None,
            polling: "opportunistic".into(),
            early_abort: true,
        }
    }

    /// The options of a dict of keyword options ([`TUNE_OPTIONS`]); an unknown key is an
    /// error listing the known ones.
    pub fn from_dict(config: PathBuf, options: Option<&Bound<'_, PyDict>>) -> PyResult<TuneArgs> {
        let mut a = TuneArgs::new(Some(config));
        let Some(options) = options else {
            return Ok(a);
        };
        for (key, value) in options.iter() {
            let key: String = key.extract()?;
            let none = value.is_none();
            let bad = |e: PyErr| PyValueError::new_err(format!("{key}: {e}"));
            match key.as_str() {
                "controller" => a.controller = value.extract().map_err(bad)?,
                "system" => a.system = value.extract().map_err(bad)?,
                "scenario" if !none => a.scenario = value.extract().map_err(bad)?,
                "start" if !none => a.start = value.extract().map_err(bad)?,
                "ranges" if !none => a.ranges = value.extract().map_err(bad)?,
                "montecarlo" => a.montecarlo = value.extract().map_err(bad)?,
                "statistic" => a.statistic = value.extract().map_err(bad)?,
                "failure_cost" => a.failure_cost = value.extract().map_err(bad)?,
                "max_evaluations" => a.max_evaluations = value.extract().map_err(bad)?,
                "max_time" => a.max_time = value.extract().map_err(bad)?,
                "duration" => a.duration = value.extract().map_err(bad)?,
                "w_du" => a.w_du = value.extract().map_err(bad)?,
                "polling" if !none => a.polling = value.extract().map_err(bad)?,
                "early_abort" if !none => a.early_abort = value.extract().map_err(bad)?,
                k if TUNE_OPTIONS.contains(&k) => {}
                other => {
                    return Err(PyTypeError::new_err(format!(
                        "unknown tuning option `{other}`; known: {}",
                        TUNE_OPTIONS.join(", ")
                    )));
                }
            }
        }
        Ok(a)
    }

    /// The options as the dict [`Self::from_dict`] reads (for pickling a job).
    pub fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("controller", &self.controller)?;
        d.set_item("system", &self.system)?;
        d.set_item("scenario", &self.scenario)?;
        d.set_item("start", &self.start)?;
        d.set_item("ranges", self.ranges)?;
        d.set_item("montecarlo", self.montecarlo)?;
        d.set_item("statistic", &self.statistic)?;
        d.set_item("failure_cost", self.failure_cost)?;
        d.set_item("max_evaluations", self.max_evaluations)?;
        d.set_item("max_time", self.max_time)?;
        d.set_item("duration", self.duration)?;
        d.set_item("w_du", self.w_du)?;
        d.set_item("polling", &self.polling)?;
        d.set_item("early_abort", self.early_abort)?;
        Ok(d)
    }

    /// The setup and options `stewart tune` would make of the same flags.
    pub fn build(&self) -> PyResult<(TuneSetup, TuneOptions)> {
        let system: Option<System> = self
            .system
            .as_deref()
            .map(|s| parse(s, "system"))
            .transpose()?;
        let template = match (&self.controller, system) {
            (Some(name), _) => Template::Named(name.clone()),
            (None, Some(s)) => Template::WithSystems(s),
            (None, None) => Template::Default,
        };
        let mut setup = match &self.config {
            Some(path) => TuneSetup::load_controller(path, &template),
            None => TuneSetup::paper_with(&template),
        }
        .map_err(tune_error)?;
        if let Some(d) = self.duration {
            setup.set_duration(d).map_err(tune_error)?;
        }
        if let Some(w) = self.w_du {
            setup.set_w_du(w).map_err(tune_error)?;
        }
        let max_time = self
            .max_time
            .map(TuneOptions::max_time_from_seconds)
            .transpose()
            .map_err(tune_error)?;
        let Some(system) = system.or(setup.own_system()) else {
            return Err(PyValueError::new_err(format!(
                "controller `{}` has no fuzzy systems: pass system=\"alpha\"|\"gamma\"|\"both\"",
                setup.controller_name()
            )));
        };
        if self.statistic.is_some() && self.montecarlo.is_none() {
            return Err(PyValueError::new_err("statistic needs montecarlo=N"));
        }
        let statistic: Statistic = match &self.statistic {
            Some(s) => s.parse::<Statistic>().map_err(tune_error)?,
            None => Statistic::default(),
        };
        let mut options = TuneOptions::new(system);
        options.scenario = parse::<ScenarioChoice>(&self.scenario, "scenario")?;
        options.start = parse::<StartPoint>(&self.start, "start")?;
        options.ranges = self.ranges;
        options.montecarlo = self.montecarlo.map(|draws| Robust { draws, statistic });
        options.failure_cost = self.failure_cost.unwrap_or(f64::INFINITY);
        if let Some(n) = self.max_evaluations {
            if n == 0 {
                return Err(PyValueError::new_err("max_evaluations must be at least 1"));
            }
            options.max_evaluations = n;
        }
        options.max_time = max_time;
        options.polling = match self.polling.as_str() {
            "opportunistic" => Polling::Opportunistic,
            "complete" => Polling::Complete,
            other => {
                return Err(PyValueError::new_err(format!(
                    "polling: `{other}`; use \"opportunistic\" or \"complete\""
                )));
            }
        };
        options.early_abort = self.early_abort;
        Ok((setup, options))
    }
}

/// The files a tuning of `args` reads: its config and the `.fis` files the config names.
pub fn tune_inputs(args: &TuneArgs) -> Vec<PathBuf> {
    match &args.config {
        Some(config) => std::iter::once(config.clone())
            .chain(fis_inputs(config))
            .collect(),
        None => Vec::new(),
    }
}

/// Readies `dir` for a tuning's files, as `stewart tune` does: refuses a folder where one of
/// them would replace an input, and takes the folder's lock (held while the value lives).
pub fn claim_output(
    dir: &std::path::Path,
    inputs: &[PathBuf],
) -> PyResult<stewart_sim::outputs::FolderLock> {
    let named: Vec<(&str, &std::path::Path)> =
        inputs.iter().map(|p| ("input", p.as_path())).collect();
    for name in TUNE_OUTPUTS.into_iter().chain([TUNE_MANIFEST]) {
        stewart_sim::outputs::refuse_same(("out", &dir.join(name)), &named)
            .map_err(PyValueError::new_err)?;
    }
    stewart_sim::outputs::FolderLock::acquire(dir).map_err(PyOSError::new_err)
}

/// The dict `stewart.tune` returns for `outcome` (with `files` written).
pub fn outcome_dict<'py>(
    py: Python<'py>,
    outcome: &TuneOutcome,
    files: Option<&TuneFiles>,
) -> PyResult<Bound<'py, PyDict>> {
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
    d.set_item("tables", format_tables(outcome))?;
    if let Some(f) = files {
        let mut written: Vec<PathBuf> = f.fis.clone();
        written.extend([f.table.clone(), f.history.clone(), f.summary.clone()]);
        d.set_item("files", written)?;
    }
    Ok(d)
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
    system: Option<String>,
    scenario: &str,
    start: &str,
    ranges: bool,
    montecarlo: Option<usize>,
    statistic: Option<String>,
    failure_cost: Option<f64>,
    max_evaluations: Option<usize>,
    max_time: Option<f64>,
    duration: Option<f64>,
    w_du: Option<f64>,
    polling: &str,
    early_abort: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let args = TuneArgs {
        config,
        controller,
        system,
        scenario: scenario.into(),
        start: start.into(),
        ranges,
        montecarlo,
        statistic,
        failure_cost,
        max_evaluations,
        max_time,
        duration,
        w_du,
        polling: polling.into(),
        early_abort,
    };
    let (setup, options) = args.build()?;
    let inputs = tune_inputs(&args);
    let _lock = out
        .as_deref()
        .map(|dir| claim_output(dir, &inputs))
        .transpose()?;
    let (outcome, files) = py
        .detach(|| -> Result<_, TuneError> {
            let outcome = run_tune(&setup, &options, &mut |_| {})?;
            let files = match &out {
                Some(dir) => {
                    remove_own_outputs(dir, &inputs)?;
                    let files = write_results(&outcome, dir)?;
                    let written: Vec<&PathBuf> = files
                        .fis
                        .iter()
                        .chain([&files.table, &files.history, &files.summary])
                        .collect();
                    write_manifest(dir, &written)?;
                    Some(files)
                }
                None => None,
            };
            Ok((outcome, files))
        })
        .map_err(tune_error)?;
    outcome_dict(py, &outcome, files.as_ref())
}
