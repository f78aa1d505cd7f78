//! A tuning whose runs are made elsewhere (Ray, through the Python package; SPEC §15): the
//! search stays in one process, and each of its batches (an iteration's poll points,
//! [`stewart_tuning::Evaluator::Batch`]) is handed to a [`DrawRunner`], which runs every
//! (candidate, draw) of one scenario wherever it likes, for instance in chunks of draws as
//! cluster tasks, each made by a [`TuneWorker`] built from the same config and options.
//!
//! The result is the search of [`super::tune`], point for point: a draw's J depends only on
//! the candidate, the draw and the bound it may stop at; the bound of each scenario is the
//! one [`ClosedLoopObjective::cost_of_systems`] uses (the early-abort threshold less the J of
//! the scenarios before it), so the scenarios go to the runner one after another; and the
//! draws' J are combined here, in draw order, by the same statistic. What cannot be
//! reproduced elsewhere is the wall-time budget within a run: `max_time` is checked before
//! each batch, and a batch under way finishes.

use std::cell::RefCell;
use std::ops::Range;

use rayon::prelude::*;
use stewart_tuning::sanitize_cost;

use super::objective::{ClosedLoopObjective, draw_cost};
use super::{ScenarioChoice, TuneError, TuneOptions, TuneSetup};

/// Which objective a run belongs to: the search's (its scenarios) or the check of the tuned
/// and the start systems after it (every scenario of the config).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Evaluation {
    /// The search's cost.
    Search,
    /// The per-scenario check after the search.
    Check,
}

impl Evaluation {
    /// `search` or `check`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Search => "search",
            Self::Check => "check",
        }
    }
}

/// J of one run of a candidate, as a runner reports it.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawCost {
    /// J of the run (+∞ for a run that stopped early or produced non-finite rows).
    Cost(f64),
    /// The run was stopped once its partial J passed its bound (the candidate costs +∞).
    Aborted,
    /// The run could not be built: the reason.
    Failed(String),
}

/// Why a runner gave no costs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunnerError {
    /// The runs failed: the tuning ends with [`TuneError::Runner`].
    Failed(String),
    /// The user interrupted it (the signal's number): the tuning stops as `stewart tune` does
    /// after that signal, with the best point found so far and its halt set.
    Interrupted(i32),
}

/// Runs the draws of candidates wherever it likes.
pub trait DrawRunner {
    /// For each `(x, bound)` of `jobs`, the [`DrawCost`] of every draw of scenario
    /// `scenario` of objective `which`, in draw order, each run stopped once its partial J
    /// passes `bound` ([`TuneWorker::run`] makes them). A result of another shape than the
    /// jobs' is a failure.
    fn run(
        &self,
        which: Evaluation,
        scenario: usize,
        jobs: &[(Vec<i64>, f64)],
    ) -> Result<Vec<Vec<DrawCost>>, RunnerError>;
}

/// What a runner's task builds once and then runs draws with: the objectives of a tuning.
#[derive(Debug)]
pub struct TuneWorker {
    search: ClosedLoopObjective,
    check: ClosedLoopObjective,
}

impl TuneWorker {
    /// The objectives of tuning `setup` with `options`, as [`super::tune`] builds them.
    pub fn new(setup: &TuneSetup, options: &TuneOptions) -> Result<TuneWorker, TuneError> {
        let all = TuneOptions {
            scenario: ScenarioChoice::All,
            ..options.clone()
        };
        Ok(TuneWorker {
            search: setup.objective_for(options)?,
            check: setup.objective_for(&all)?,
        })
    }

    fn objective(&self, which: Evaluation) -> &ClosedLoopObjective {
        match which {
            Evaluation::Search => &self.search,
            Evaluation::Check => &self.check,
        }
    }

    /// Scenarios of objective `which`.
    pub fn scenarios(&self, which: Evaluation) -> usize {
        self.objective(which).runs.len()
    }

    /// Runs (draws) per scenario.
    pub fn draws(&self) -> usize {
        self.search.draws()
    }

    /// The [`DrawCost`]s of draws `draws` of scenario `scenario` of objective `which` for
    /// the candidate `x`, each run stopped once its partial J passes `bound`; the draws run
    /// in parallel on the rayon pool and are returned in draw order. An error if `x` is not a
    /// point of the problem or the scenario or draws are not the objective's.
    pub fn run(
        &self,
        which: Evaluation,
        scenario: usize,
        x: &[i64],
        bound: f64,
        draws: Range<usize>,
    ) -> Result<Vec<DrawCost>, TuneError> {
        let objective = self.objective(which);
        let invalid = |reason: String| TuneError::InvalidOption {
            option: "draws",
            reason,
        };
        let runs = objective.runs.get(scenario).ok_or_else(|| {
            invalid(format!(
                "scenario {scenario}: the {} objective has scenarios 0..{}",
                which.name(),
                objective.runs.len()
            ))
        })?;
        let runs = runs.get(draws.clone()).ok_or_else(|| {
            invalid(format!(
                "draws {}..{}: the tuning has draws 0..{}",
                draws.start,
                draws.end,
                runs.len()
            ))
        })?;
        let candidate = objective.candidate(objective.problem.decode(x)?);
        let never = || false;
        Ok(runs
            .par_iter()
            .map(|r| match draw_cost(r, &candidate, bound, &never) {
                Ok(Some(j)) => DrawCost::Cost(j),
                Ok(None) => DrawCost::Aborted,
                Err(e) => DrawCost::Failed(e.to_string()),
            })
            .collect())
    }
}

impl ClosedLoopObjective {
    /// The costs of a batch of points, their runs made by `runner` scenario after scenario:
    /// for each point what [`Self::cost`] gives. A runner's error halts the objective (the
    /// search stops after this iteration) and is kept in `failure`.
    pub(super) fn batch_costs(
        &self,
        points: &[Vec<i64>],
        runner: &dyn DrawRunner,
        failure: &RefCell<Option<String>>,
    ) -> Vec<f64> {
        let n = points.len();
        if failure.borrow().is_some() || self.check_halt().is_some() {
            self.skipped
                .fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            return vec![f64::INFINITY; n];
        }
        let threshold = f64::from_bits(self.threshold.load(std::sync::atomic::Ordering::Relaxed));
        let mut alive: Vec<bool> = points
            .iter()
            .map(|x| self.problem.decode(x).is_ok())
            .collect();
        let mut totals = vec![0.0; n];
        for (scenario, runs) in self.runs.iter().enumerate() {
            let index: Vec<usize> = (0..n).filter(|&i| alive[i]).collect();
            if index.is_empty() {
                break;
            }
            let jobs: Vec<(Vec<i64>, f64)> = index
                .iter()
                .map(|&i| {
                    let bound = self.statistic.draw_bound(threshold - totals[i], runs.len());
                    (points[i].clone(), bound)
                })
                .collect();
            let shaped = |costs: &Vec<Vec<DrawCost>>| {
                costs.len() == jobs.len() && costs.iter().all(|c| c.len() == runs.len())
            };
            let costs = match runner.run(Evaluation::Search, scenario, &jobs) {
                Ok(costs) if shaped(&costs) => costs,
                Ok(costs) => {
                    *failure.borrow_mut() = Some(format!(
                        "the runner returned {} lists where {} jobs of {} draws were asked for",
                        costs.len(),
                        jobs.len(),
                        runs.len()
                    ));
                    self.halt_for_runner();
                    return vec![f64::INFINITY; n];
                }
                Err(RunnerError::Failed(e)) => {
                    *failure.borrow_mut() = Some(e);
                    self.halt_for_runner();
                    return vec![f64::INFINITY; n];
                }
                Err(RunnerError::Interrupted(sig)) => {
                    self.halt_for_signal(sig);
                    self.skipped
                        .fetch_add(n, std::sync::atomic::Ordering::Relaxed);
                    return vec![f64::INFINITY; n];
                }
            };
            for (k, &i) in index.iter().enumerate() {
                match self.statistic_of(&costs[k]) {
                    Some(j) => totals[i] += j,
                    None => alive[i] = false,
                }
            }
        }
        (0..n)
            .map(|i| {
                if alive[i] {
                    sanitize_cost(totals[i])
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// The statistic of a scenario's draws as [`Self::cost_of_systems`] combines them; None
    /// if a draw was aborted.
    fn statistic_of(&self, costs: &[DrawCost]) -> Option<f64> {
        let mut js = Vec::with_capacity(costs.len());
        for c in costs {
            match c {
                DrawCost::Cost(j) => js.push(self.failed_as(*j)),
                DrawCost::Aborted => return None,
                DrawCost::Failed(_) => js.push(self.failure_cost),
            }
        }
        Some(self.statistic.of(&mut js))
    }

    /// [`Self::scenario_costs`] with the runs made by `runner` (objective [`Evaluation::Check`]).
    pub(super) fn scenario_costs_with(
        &self,
        x: &[i64],
        runner: &dyn DrawRunner,
    ) -> Result<Vec<f64>, TuneError> {
        self.problem.decode(x)?;
        let job = [(x.to_vec(), f64::INFINITY)];
        self.runs
            .iter()
            .zip(&self.scenario_names)
            .enumerate()
            .map(|(scenario, (runs, name))| {
                let run_error = |reason: String| TuneError::Run {
                    scenario: name.clone(),
                    reason,
                };
                let costs = runner
                    .run(Evaluation::Check, scenario, &job)
                    .map_err(|e| match e {
                        RunnerError::Failed(reason) => run_error(reason),
                        RunnerError::Interrupted(sig) => run_error(format!(
                            "interrupted by {}",
                            stewart_sim::signals::name(sig)
                        )),
                    })?;
                let costs = costs
                    .into_iter()
                    .next()
                    .filter(|c| c.len() == runs.len())
                    .ok_or_else(|| {
                        run_error(format!("the runner did not return {} draws", runs.len()))
                    })?;
                let mut js = Vec::with_capacity(costs.len());
                for c in costs {
                    match c {
                        DrawCost::Cost(j) => js.push(self.failed_as(j)),
                        DrawCost::Aborted => js.push(self.failed_as(f64::INFINITY)),
                        DrawCost::Failed(reason) => return Err(run_error(reason)),
                    }
                }
                Ok(self.statistic.of(&mut js))
            })
            .collect()
    }
}
