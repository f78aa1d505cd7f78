//! The native half of `stewart.distributed` (SPEC §15): a Monte Carlo cut into chunks of
//! (run, draw) items and a tuning whose runs are made elsewhere, for a scheduler in Python
//! (Ray). The chunks and the runs are the crates' own ([`stewart_experiment::execute::montecarlo::chunks`],
//! [`stewart_experiment::tune::TuneWorker`]), so the files are those of `stewart experiment`
//! and `stewart tune`, byte for byte. Each job pickles as its arguments and is rebuilt from
//! them where it is unpickled (a task reads the config files there).

use crate::errors::{SimulationError, config_error, runtime_error};
use crate::experiment::{csv_columns, load_experiment};
use crate::tune::{TuneArgs, claim_output, outcome_dict, tune_error, tune_inputs};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};
use stewart_experiment::execute::montecarlo::MonteCarloPlan;
use stewart_experiment::execute::montecarlo::chunks::{self, ChunkWriter};
use stewart_experiment::experiment::Experiment;
use stewart_experiment::tune::{
    DrawCost, DrawRunner, Evaluation, RunnerError, TuneOptions, TuneSetup, TuneWorker, tune_with,
};
use stewart_figures::convergence::write_tuning_outputs;
use stewart_figures::montecarlo::{plot_montecarlo, remove_figures};
use stewart_sim::outputs::FolderLock;

/// Runs `work` on a rayon pool of `threads` threads (the global pool if None).
fn on_threads<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    match threads {
        Some(0) => Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| SimulationError::new_err(e.to_string()))?;
            Ok(pool.install(work))
        }
        None => Ok(work()),
    }
}

/// The Monte Carlo of an experiment file (with `[montecarlo]`), for a scheduler of chunks.
///
/// `items` (run, draw) pairs in the order of `montecarlo.csv`; `run_chunk(start, stop, out)`
/// runs items `start..stop` anywhere; a `_MonteCarloOutput` (`writer(out)`) takes the chunks'
/// texts in item order and writes the files. Pickles as its arguments.
#[pyclass(module = "stewart._stewart", name = "_MonteCarloJob", frozen)]
pub struct MonteCarloJob {
    config: PathBuf,
    runs: Option<u64>,
    seed: Option<u64>,
    duration: Option<f64>,
    scenarios: Option<Vec<String>>,
    controllers: Option<Vec<String>>,
    exp: Experiment,
    plan: MonteCarloPlan,
}

#[pymethods]
impl MonteCarloJob {
    #[new]
    #[pyo3(signature = (config, runs=None, seed=None, duration=None, scenarios=None, controllers=None))]
    fn new(
        config: &Bound<'_, PyAny>,
        runs: Option<u64>,
        seed: Option<u64>,
        duration: Option<f64>,
        scenarios: Option<Vec<String>>,
        controllers: Option<Vec<String>>,
    ) -> PyResult<MonteCarloJob> {
        let (path, mut exp) = load_experiment(config)?;
        if let Some(names) = &scenarios {
            exp.retain_scenarios(names).map_err(config_error)?;
        }
        if let Some(names) = &controllers {
            exp.retain_controllers(names).map_err(config_error)?;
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
        let plan = chunks::plan(&exp).map_err(runtime_error)?;
        Ok(MonteCarloJob {
            config: path,
            runs,
            seed,
            duration,
            scenarios,
            controllers,
            exp,
            plan,
        })
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        (
            self.config.clone(),
            self.runs,
            self.seed,
            self.duration,
            self.scenarios.clone(),
            self.controllers.clone(),
        )
            .into_pyobject(py)
    }

    /// The (run, draw) items, as many as the rows of `montecarlo.csv`.
    #[getter]
    fn items(&self) -> usize {
        self.plan.run.len() * self.plan.draws as usize
    }

    /// Draws per scenario × controller.
    #[getter]
    fn draws(&self) -> u64 {
        self.plan.draws
    }

    /// The experiment's hash (16 hex digits), as a shard's manifest records it.
    #[getter]
    fn config_hash(&self) -> String {
        format!("{:016x}", self.exp.hash())
    }

    /// Runs items `start..stop` (with `keep_logs`, their logs go under `out`) on `threads`
    /// threads, with the GIL released, and returns their rows as text for the writer.
    #[pyo3(signature = (start, stop, out, threads=None))]
    fn run_chunk<'py>(
        &self,
        py: Python<'py>,
        start: usize,
        stop: usize,
        out: PathBuf,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let text = py
            .detach(|| {
                on_threads(threads, || {
                    chunks::run_chunk(&self.exp, &self.plan, &out, start..stop, &|_| {})
                })
            })?
            .map_err(runtime_error)?;
        Ok(PyBytes::new(py, text.as_bytes()))
    }

    /// The writer of the files into `out`, as `stewart experiment` begins them: it takes the
    /// folder's lock (a second run into it fails at once, naming the holder; released at
    /// `finish`), removes an earlier Monte Carlo's files, kept logs and figures there, and
    /// starts `montecarlo.csv`. Make it before the chunks run: with `keep_logs` they write
    /// into `out`.
    fn writer(&self, py: Python<'_>, out: PathBuf) -> PyResult<MonteCarloOutput> {
        let lock = FolderLock::acquire(&out).map_err(pyo3::exceptions::PyOSError::new_err)?;
        let writer = py
            .detach(|| -> Result<ChunkWriter, String> {
                chunks::prepare_output(&out).map_err(|e| e.to_string())?;
                remove_figures(&out, &self.exp.scenarios).map_err(|e| e.to_string())?;
                ChunkWriter::create(&self.plan, &out).map_err(|e| e.to_string())
            })
            .map_err(SimulationError::new_err)?;
        Ok(MonteCarloOutput {
            plan: self.plan.clone(),
            out,
            writer: Mutex::new(Some((writer, lock))),
        })
    }
}

/// The files of a Monte Carlo run in chunks: `push` the chunks in item order, then `finish`.
#[pyclass(module = "stewart._stewart", name = "_MonteCarloOutput", frozen)]
pub struct MonteCarloOutput {
    plan: MonteCarloPlan,
    out: PathBuf,
    writer: Mutex<Option<(ChunkWriter, FolderLock)>>,
}

impl MonteCarloOutput {
    fn with<T>(
        &self,
        f: impl FnOnce(&mut Option<(ChunkWriter, FolderLock)>) -> PyResult<T>,
    ) -> PyResult<T> {
        let mut guard = self
            .writer
            .lock()
            .map_err(|_| SimulationError::new_err("the writer failed earlier"))?;
        f(&mut guard)
    }
}

#[pymethods]
impl MonteCarloOutput {
    /// The next item the writer takes.
    #[getter]
    fn next_item(&self) -> PyResult<usize> {
        self.with(|w| Ok(w.as_ref().map_or(0, |(w, _)| w.next_item())))
    }

    /// Writes the chunk of `count` items from `start` (its text from `run_chunk`); an error,
    /// and nothing written, if it is not the next chunk or does not hold exactly its items.
    fn push(&self, py: Python<'_>, start: usize, count: usize, text: &[u8]) -> PyResult<()> {
        let text = std::str::from_utf8(text)
            .map_err(|e| PyValueError::new_err(format!("chunk {start}: not UTF-8: {e}")))?;
        self.with(|w| {
            let (writer, _) = w
                .as_mut()
                .ok_or_else(|| SimulationError::new_err("the writer is finished"))?;
            py.detach(|| writer.push(&self.plan, start, count, text))
                .map_err(runtime_error)
        })
    }

    /// Closes the files (`PARTIAL` unless every item was written, saying why: the signal
    /// `interrupted` or `reason`) and, for a whole run, draws the figures as
    /// `stewart experiment` does. Returns (columns of `montecarlo.csv`, text of
    /// `montecarlo.md`, figures written).
    #[pyo3(signature = (interrupted=None, reason=None))]
    fn finish<'py>(
        &self,
        py: Python<'py>,
        interrupted: Option<i32>,
        reason: Option<String>,
    ) -> PyResult<(Bound<'py, PyDict>, String, Vec<PathBuf>)> {
        let (writer, _lock) = self
            .with(|w| Ok(w.take()))?
            .ok_or_else(|| SimulationError::new_err("the writer is finished"))?;
        let whole = interrupted.is_none() && reason.is_none();
        let (csv, md, figures) = py
            .detach(|| -> Result<_, String> {
                let complete = writer.next_item() == self.plan.items().len();
                let report = writer
                    .finish(interrupted, reason)
                    .map_err(|e| e.to_string())?;
                let figures = if whole && complete {
                    plot_montecarlo(&self.out, &report).map_err(|e| format!("figures: {e}"))?
                } else {
                    Vec::new()
                };
                Ok((report.csv, report.markdown, figures))
            })
            .map_err(SimulationError::new_err)?;
        let columns = csv_columns(py, &csv)?;
        let summary = std::fs::read_to_string(&md)
            .map_err(|e| SimulationError::new_err(format!("{}: {e}", md.display())))?;
        Ok((columns, summary, figures))
    }
}

/// A tuning of `stewart tune --montecarlo N` with its runs made by a Python runner.
///
/// `draw_costs(...)` runs draws of one candidate (a task's work, on the worker the job is
/// unpickled on); `run(out, runner, progress)` runs the search here and hands each batch to
/// `runner(which, scenario, jobs)`. Pickles as its config and options.
#[pyclass(module = "stewart._stewart", name = "_TuneJob", frozen)]
pub struct TuneJob {
    args: TuneArgs,
    /// The experiment file's hash (its runs, draws and the bytes of the files it names).
    config_hash: u64,
    setup: TuneSetup,
    options: TuneOptions,
    worker: OnceLock<Result<TuneWorker, String>>,
}

impl TuneJob {
    fn worker(&self) -> PyResult<&TuneWorker> {
        self.worker
            .get_or_init(|| TuneWorker::new(&self.setup, &self.options).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|e| PyValueError::new_err(e.clone()))
    }
}

/// The config path of a distributed tuning's arguments.
fn config_path(args: &TuneArgs) -> PyResult<PathBuf> {
    args.config
        .clone()
        .ok_or_else(|| PyValueError::new_err("a distributed tuning needs the path of its config"))
}

fn evaluation(which: &str) -> PyResult<Evaluation> {
    match which {
        "search" => Ok(Evaluation::Search),
        "check" => Ok(Evaluation::Check),
        other => Err(PyValueError::new_err(format!(
            "which: `{other}`; use \"search\" or \"check\""
        ))),
    }
}

/// A [`DrawRunner`] that calls a Python function with the GIL. Its exception (or one of the
/// progress callable, seen at the next batch) is kept and raised once the tuning has stopped:
/// `KeyboardInterrupt` stops it as SIGINT stops `stewart tune`, with the best point so far
/// written; any other ends it.
struct PyRunner {
    runner: Py<PyAny>,
    error: Mutex<Option<PyErr>>,
}

impl PyRunner {
    fn call(
        &self,
        py: Python<'_>,
        which: Evaluation,
        scenario: usize,
        jobs: &[(Vec<i64>, f64)],
    ) -> PyResult<Vec<Vec<DrawCost>>> {
        let result = self
            .runner
            .call1(py, (which.name(), scenario, jobs.to_vec()))?;
        let result = result.bind(py);
        let lists: Vec<Bound<'_, PyAny>> = result.extract().map_err(|_| {
            PyTypeError::new_err("the runner must return one list of draw costs per job")
        })?;
        lists
            .iter()
            .map(|costs| {
                let costs: Vec<Bound<'_, PyAny>> = costs.extract()?;
                costs.iter().map(draw_cost_of).collect()
            })
            .collect()
    }

    /// Keeps `e` (the first error) and says how the tuning takes it.
    fn keep(&self, py: Python<'_>, e: PyErr) -> RunnerError {
        let interrupted = e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
        let message = e.to_string();
        if let Ok(mut slot) = self.error.lock() {
            slot.get_or_insert(e);
        }
        if interrupted {
            RunnerError::Interrupted(SIGINT)
        } else {
            RunnerError::Failed(message)
        }
    }

    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut s| s.take())
    }

    /// How the tuning takes the error kept from the progress callable, if there is one.
    fn pending(&self, py: Python<'_>) -> Option<RunnerError> {
        let slot = self.error.lock().ok()?;
        let e = slot.as_ref()?;
        Some(
            if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                RunnerError::Interrupted(SIGINT)
            } else {
                RunnerError::Failed(format!("the progress callable raised: {e}"))
            },
        )
    }
}

/// SIGINT's number, the signal a `KeyboardInterrupt` stands for.
const SIGINT: i32 = 2;

/// A draw cost from Python: a float (J), None (aborted) or a str (why the run failed).
fn draw_cost_of(v: &Bound<'_, PyAny>) -> PyResult<DrawCost> {
    if v.is_none() {
        Ok(DrawCost::Aborted)
    } else if let Ok(reason) = v.extract::<String>() {
        Ok(DrawCost::Failed(reason))
    } else {
        let j: f64 = v.extract().map_err(|_| {
            PyTypeError::new_err("a draw cost is a float (J), None (aborted) or a str (failed)")
        })?;
        Ok(DrawCost::Cost(j))
    }
}

fn draw_cost_to_py<'py>(py: Python<'py>, c: &DrawCost) -> PyResult<Bound<'py, PyAny>> {
    Ok(match c {
        DrawCost::Cost(j) => j.into_pyobject(py)?.into_any(),
        DrawCost::Aborted => py.None().into_bound(py),
        DrawCost::Failed(reason) => reason.into_pyobject(py)?.into_any(),
    })
}

impl DrawRunner for PyRunner {
    fn run(
        &self,
        which: Evaluation,
        scenario: usize,
        jobs: &[(Vec<i64>, f64)],
    ) -> Result<Vec<Vec<DrawCost>>, RunnerError> {
        Python::attach(|py| {
            if let Some(e) = self.pending(py) {
                // The progress callable raised: the tuning stops with its error.
                return Err(e);
            }
            self.call(py, which, scenario, jobs)
                .map_err(|e| self.keep(py, e))
        })
    }
}

#[pymethods]
impl TuneJob {
    #[new]
    #[pyo3(signature = (config, options=None))]
    fn new(config: PathBuf, options: Option<&Bound<'_, PyDict>>) -> PyResult<TuneJob> {
        let args = TuneArgs::from_dict(config, options)?;
        if args.montecarlo.is_none() {
            return Err(PyValueError::new_err(
                "a distributed tuning is a robust one: give montecarlo=N (the draws its candidates run on)",
            ));
        }
        let (setup, options) = args.build()?;
        let config_hash = Experiment::load(&config_path(&args)?)
            .map_err(config_error)?
            .hash();
        Ok(TuneJob {
            config_hash,
            args,
            setup,
            options,
            worker: OnceLock::new(),
        })
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let config = self.args.config.clone();
        (config, self.args.to_dict(py)?).into_pyobject(py)
    }

    /// The experiment file's hash (16 hex digits): a worker checks it is tuning the same file.
    #[getter]
    fn config_hash(&self) -> String {
        format!("{:016x}", self.config_hash)
    }

    /// Draws per scenario.
    #[getter]
    fn draws(&self) -> PyResult<usize> {
        Ok(self.worker()?.draws())
    }

    /// The evaluation budget (`max_evaluations`).
    #[getter]
    fn max_evaluations(&self) -> usize {
        self.options.max_evaluations
    }

    /// Scenarios of `which` (`search` or `check`).
    fn scenarios(&self, which: &str) -> PyResult<usize> {
        Ok(self.worker()?.scenarios(evaluation(which)?))
    }

    /// J of draws `start..stop` of scenario `scenario` of `which` for the candidate `x`, each
    /// run stopped once its partial J passes `bound`: a list of float (J), None (aborted) or
    /// str (the run could not be built). Runs on `threads` threads with the GIL released.
    #[pyo3(signature = (which, scenario, x, bound, start, stop, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn draw_costs<'py>(
        &self,
        py: Python<'py>,
        which: &str,
        scenario: usize,
        x: Vec<i64>,
        bound: f64,
        start: usize,
        stop: usize,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyList>> {
        let which = evaluation(which)?;
        let worker = self.worker()?;
        let costs = py
            .detach(|| {
                on_threads(threads, || {
                    worker.run(which, scenario, &x, bound, start..stop)
                })
            })?
            .map_err(tune_error)?;
        let items: Vec<Bound<'py, PyAny>> = costs
            .iter()
            .map(|c| draw_cost_to_py(py, c))
            .collect::<PyResult<_>>()?;
        PyList::new(py, items)
    }

    /// Runs the search here, each batch's runs made by `runner(which, scenario, jobs)` (jobs:
    /// a list of (x, bound); it returns, per job, the list of every draw's cost as
    /// `draw_costs` gives them), `progress(iteration, evaluations, best_cost)` called after
    /// each iteration. Writes what `stewart tune` writes into `out` (results and figures) and
    /// returns the dict of `stewart.tune`.
    #[pyo3(signature = (out, runner, progress=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        runner: Py<PyAny>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let inputs = tune_inputs(&self.args);
        let _lock = claim_output(&out, &inputs)?;
        let runner = PyRunner {
            runner,
            error: Mutex::new(None),
        };
        let result = py.detach(|| -> Result<_, String> {
            let mut observe = |r: &stewart_tuning::IterationRecord| {
                if let Some(p) = &progress {
                    Python::attach(|py| {
                        if let Err(e) = p.call1(py, (r.iteration, r.evaluations, r.best_cost)) {
                            runner.keep(py, e);
                        }
                    });
                }
            };
            let outcome = tune_with(&self.setup, &self.options, &mut observe, Some(&runner))
                .map_err(|e| e.to_string())?;
            let (files, _) = write_tuning_outputs(&outcome, &out, &inputs)?;
            Ok((outcome, files))
        });
        // A KeyboardInterrupt is raised after the best point so far is written, as the
        // command line writes it after SIGINT; any other error instead of the results.
        if let Some(e) = runner.take_error() {
            return Err(e);
        }
        let (outcome, files) = result.map_err(SimulationError::new_err)?;
        outcome_dict(py, &outcome, Some(&files))
    }
}
