//! The closed-loop objective: a candidate vector → its fuzzy systems → one run per scenario
//! (or per scenario × draw) → the cost J, with the early abort and the halts of the module
//! docs of [`crate::tune`].

use std::sync::Arc;
use std::sync::atomic::{AtomicI32, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use stewart_fuzzy::Fis;
use stewart_fuzzy::paper::{self, RuleTable};
use stewart_tuning::{FisProblem, RuleTables, sanitize_cost};

use super::{Gain, Statistic, TuneError};
use crate::{ConfigError, RuntimeError};
use stewart_config::component::{Component, ControllerConfig};
use stewart_config::config::RunConfig;
use stewart_config::controller::{FuzzySchedulerConfig, PrebuiltSystems, SlidingModeConfig};
use stewart_sim::observer::{Flow, Stop, Watch};
use stewart_sim::signals;
use stewart_sim::sim::{Run, run_observed};
use stewart_sim::trajectory::Row;

/// Control steps between two checks of the early-abort threshold, the time budget and
/// termination signals (64 ms of simulated time at the paper's dt = 1 ms).
pub const ABORT_CHECK_EVERY: u64 = 64;

/// `halted` of [`ClosedLoopObjective`]: not halted.
const RUNNING: i32 = 0;
/// `halted` of [`ClosedLoopObjective`]: the time budget is used up (a signal is > 0).
const OUT_OF_TIME: i32 = -1;

/// One run a candidate is evaluated on: the plant's config and, for a Monte Carlo draw, the
/// unperturbed config the controller's model is built from.
#[derive(Debug)]
pub(super) struct EvalRun {
    /// The run's config (a draw's perturbed plant).
    pub plant: RunConfig,
    /// The unperturbed config of a draw, shared by the draws of a scenario (`None`: the run
    /// is not perturbed).
    pub nominal: Option<Arc<RunConfig>>,
}

/// The closed-loop tuning objective over one or more scenarios (and draws).
///
/// [`Self::cost`] is `Fn + Sync`, so the optimisers evaluate poll points in parallel; the
/// draws of one candidate run in parallel too and are combined in draw order.
#[derive(Debug)]
pub struct ClosedLoopObjective {
    pub(super) problem: FisProblem,
    /// The gain of each system of the problem.
    pub(super) gains: Vec<Gain>,
    /// The template's own systems of the gains not tuned (kept as they are).
    pub(super) fixed: PrebuiltSystems,
    pub(super) scenario_names: Vec<String>,
    pub(super) scheduler: FuzzySchedulerConfig,
    pub(super) template: SlidingModeConfig,
    /// Per scenario, its runs: one, or the first N draws of `[montecarlo]`.
    pub(super) runs: Vec<Vec<EvalRun>>,
    pub(super) statistic: Statistic,
    pub(super) failure_cost: f64,
    /// The template's `[controller]` table without systems.
    pub(super) controller: toml::Table,
    /// The run table of each scenario without `[controller]`.
    pub(super) run_tables: Vec<toml::Table>,
    /// f64 bits of the early-abort threshold (+∞ = off).
    pub(super) threshold: AtomicU64,
    /// End of the wall-time budget, if there is one.
    pub(super) deadline: Option<Instant>,
    /// Why evaluations stopped: [`RUNNING`], [`OUT_OF_TIME`] or the signal received.
    pub(super) halted: AtomicI32,
    /// Evaluations asked for after the stop and not run (they cost +∞).
    pub(super) skipped: AtomicUsize,
}

/// Why a tuning stopped before its search ended on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Halt {
    /// The wall-time budget was used up (within an evaluation or between two).
    OutOfTime,
    /// A termination signal (SIGINT, SIGTERM) was received.
    Signal(i32),
}

impl ClosedLoopObjective {
    /// The typed controller of a candidate: the template with a fuzzy scheduler holding the
    /// candidate's systems (in problem order) and the template's untuned systems.
    pub fn candidate(&self, systems: Vec<Fis>) -> Component<SlidingModeConfig> {
        let mut prebuilt = self.fixed.clone();
        for (gain, fis) in self.gains.iter().zip(systems) {
            match gain {
                Gain::Alpha => prebuilt.alpha = Some(Arc::new(fis)),
                Gain::Gamma => prebuilt.gamma = Some(Arc::new(fis)),
            }
        }
        let scheduler = FuzzySchedulerConfig {
            prebuilt,
            ..self.scheduler.clone()
        };
        Component(SlidingModeConfig {
            reaching_law: self.template.reaching_law,
            scheduler: Box::new(Component(scheduler)),
            nominal: self.template.nominal.clone(),
            force_limit: self.template.force_limit,
            hold_compensation: self.template.hold_compensation,
        })
    }

    /// The tuning problem (bounds, start point, vector ↔ systems).
    pub fn problem(&self) -> &FisProblem {
        &self.problem
    }

    /// The scenarios the cost sums over.
    pub fn scenario_names(&self) -> Vec<&str> {
        self.scenario_names.iter().map(String::as_str).collect()
    }

    /// Runs per scenario: 1, or the number of Monte Carlo draws.
    pub fn draws(&self) -> usize {
        self.runs.first().map_or(0, Vec::len)
    }

    /// The config of scenario `scenario`'s first run (its first draw under Monte Carlo).
    pub fn run_config(&self, scenario: usize) -> &RunConfig {
        &self.runs[scenario][0].plant
    }

    /// The template's `[controller]` table, its scheduler without systems: add
    /// `alpha_fis`/`gamma_fis` (or tables) to write a candidate as an ordinary run config.
    pub fn controller_table(&self) -> toml::Table {
        self.controller.clone()
    }

    /// The full (unperturbed) run table of scenario `index` with a `[controller]` table.
    pub fn run_table(&self, index: usize, controller: toml::Table) -> toml::Table {
        let mut run = self.run_tables[index].clone();
        run.insert("controller".into(), toml::Value::Table(controller));
        run
    }

    /// The gain (`alpha` or `gamma`) of each tuned system, in problem order.
    pub fn gain_names(&self) -> Vec<&'static str> {
        self.gains.iter().map(|g| g.name()).collect()
    }

    /// The vector of paper-shaped 5×5 tables: each tuned system's rules get the consequent
    /// of their cell; the range variables stay at their start. Every tuned system needs its
    /// table and must be of the paper's 5×5 shape.
    pub fn encode_tables(&self, tables: &RuleTables) -> Result<Vec<i64>, TuneError> {
        let start = self.problem.decode(&self.problem.start())?;
        let mut x = Vec::with_capacity(self.problem.dimension());
        for (gain, fis) in self.gains.iter().zip(&start) {
            let table = match gain {
                Gain::Alpha => tables.alpha,
                Gain::Gamma => tables.gamma,
            }
            .ok_or_else(|| TuneError::InvalidOption {
                option: "tables",
                reason: format!("the {} table is missing", gain.name()),
            })?;
            if paper::rule_table(fis).is_none() {
                return Err(super::not_paper_shaped("tables", *gain, fis));
            }
            x.extend(cell_consequents(fis, &table));
        }
        let start = self.problem.start();
        x.extend_from_slice(&start[self.problem.rule_variables()..]);
        Ok(x)
    }

    /// J of each scenario for `x` (the statistic over its draws); a run that cannot be
    /// built is reported as an error, a failed run costs the failure cost.
    pub fn scenario_costs(&self, x: &[i64]) -> Result<Vec<f64>, TuneError> {
        let candidate = self.candidate(self.problem.decode(x)?);
        let never = || false;
        self.runs
            .iter()
            .zip(&self.scenario_names)
            .map(|(runs, name)| {
                let costs: Vec<Result<Option<f64>, RuntimeError>> = runs
                    .par_iter()
                    .map(|r| draw_cost(r, &candidate, f64::INFINITY, &never))
                    .collect();
                let mut js = Vec::with_capacity(costs.len());
                for c in costs {
                    let c = c.map_err(|e| TuneError::Run {
                        scenario: name.clone(),
                        reason: e.to_string(),
                    })?;
                    js.push(self.failed_as(c.unwrap_or(f64::INFINITY)));
                }
                Ok(self.statistic.of(&mut js))
            })
            .collect()
    }

    /// J of the candidate systems: the statistic over each scenario's draws, summed over
    /// the scenarios. +∞ as soon as the candidate provably exceeds the early-abort
    /// threshold, and once the objective is halted (see [`Self::halt`]).
    pub fn cost_of_systems(&self, systems: Vec<Fis>) -> f64 {
        if self.check_halt().is_some() {
            self.skipped.fetch_add(1, Ordering::Relaxed);
            return f64::INFINITY;
        }
        let threshold = f64::from_bits(self.threshold.load(Ordering::Relaxed));
        let candidate = self.candidate(systems);
        let halted = || self.check_halt().is_some();
        let mut total = 0.0;
        for runs in &self.runs {
            let bound = self.statistic.draw_bound(threshold - total, runs.len());
            let eval = |r: &EvalRun| draw_cost(r, &candidate, bound, &halted);
            let costs: Vec<Result<Option<f64>, RuntimeError>> = if runs.len() > 1 {
                runs.par_iter().map(eval).collect()
            } else {
                runs.iter().map(eval).collect()
            };
            let mut js = Vec::with_capacity(costs.len());
            for c in costs {
                match c {
                    Ok(Some(j)) => js.push(self.failed_as(j)),
                    // Aborted (the candidate is above the threshold) or halted.
                    Ok(None) => return f64::INFINITY,
                    Err(_) => js.push(self.failure_cost),
                }
            }
            total += self.statistic.of(&mut js);
        }
        sanitize_cost(total)
    }

    /// The objective of the optimisers: J of the systems that `x` encodes, +∞ if `x` is
    /// outside the problem's bounds.
    pub fn cost(&self, x: &[i64]) -> f64 {
        match self.problem.decode(x) {
            Ok(systems) => self.cost_of_systems(systems),
            Err(_) => f64::INFINITY,
        }
    }

    /// A failed run's J (+∞) as the failure cost.
    pub(super) fn failed_as(&self, j: f64) -> f64 {
        if j.is_finite() { j } else { self.failure_cost }
    }

    /// Sets the early-abort threshold: candidates that provably exceed it cost +∞.
    /// `f64::INFINITY` turns the abort off (the default).
    pub fn set_abort_threshold(&self, threshold: f64) {
        self.threshold.store(threshold.to_bits(), Ordering::Relaxed);
    }

    /// Sets the end of the wall-time budget (`None`: no budget, the default).
    pub fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    /// Why the objective stopped evaluating, if it did: the budget ran out or a signal came.
    pub fn halt(&self) -> Option<Halt> {
        match self.halted.load(Ordering::Relaxed) {
            RUNNING => None,
            OUT_OF_TIME => Some(Halt::OutOfTime),
            sig => Some(Halt::Signal(sig)),
        }
    }

    /// Evaluations asked for after the halt, which were not run.
    pub fn skipped_evaluations(&self) -> usize {
        self.skipped.load(Ordering::Relaxed)
    }

    /// Halts the objective because the runner of its runs failed (the tuning returns that
    /// error): later evaluations are skipped and the search stops after this iteration.
    pub(super) fn halt_for_runner(&self) {
        let _ = self.halted.compare_exchange(
            RUNNING,
            OUT_OF_TIME,
            Ordering::Relaxed,
            Ordering::Relaxed,
        );
    }

    /// Halts the objective as the signal `sig` does (a runner saw the user interrupt it).
    pub(super) fn halt_for_signal(&self, sig: i32) {
        let _ = self
            .halted
            .compare_exchange(RUNNING, sig, Ordering::Relaxed, Ordering::Relaxed);
    }

    /// Looks for a signal and the end of the budget; the first one seen halts the objective.
    pub(super) fn check_halt(&self) -> Option<Halt> {
        if let Some(h) = self.halt() {
            return Some(h);
        }
        let why = match (signals::received(), self.deadline) {
            (Some(sig), _) => sig,
            (None, Some(d)) if Instant::now() >= d => OUT_OF_TIME,
            _ => return None,
        };
        let _ = self
            .halted
            .compare_exchange(RUNNING, why, Ordering::Relaxed, Ordering::Relaxed);
        self.halt()
    }
}

/// The consequents of a paper-shaped system's rules (in its rule order) read from `table`
/// by each rule's antecedent cell.
pub(super) fn cell_consequents<'a>(
    fis: &'a Fis,
    table: &'a RuleTable,
) -> impl Iterator<Item = i64> + 'a {
    fis.rules().iter().map(move |r| {
        let (a, b) = (r.antecedents[0] as usize, r.antecedents[1] as usize);
        i64::from(table[a - 1][b - 1])
    })
}

/// J of one run of a candidate: `Ok(None)` when aborted or halted.
pub(super) fn draw_cost(
    run: &EvalRun,
    candidate: &dyn ControllerConfig,
    abort_above: f64,
    halted: &(dyn Fn() -> bool + Sync),
) -> Result<Option<f64>, RuntimeError> {
    let built = match &run.nominal {
        None => Run::with_controller(&run.plant, candidate)?,
        Some(nominal) => Run::with_nominal(&run.plant, nominal, Some(candidate))?,
    };
    cost_of_run(built, abort_above, halted)
}

/// J of one closed-loop run of `cfg` (the runtime's [`stewart_sim::metrics::MetricsAccumulator::cost`]);
/// +∞ for a run that stops early or produces non-finite rows. `Ok(None)` when the partial J
/// exceeded `abort_above` (the run was stopped there).
pub fn run_cost(cfg: &RunConfig, abort_above: f64) -> Result<Option<f64>, RuntimeError> {
    cost_of_run(Run::build(cfg)?, abort_above, &|| false)
}

/// [`run_cost`] with another controller in place of the config's `[controller]`.
pub fn run_cost_with(
    cfg: &RunConfig,
    controller: &dyn ControllerConfig,
    abort_above: f64,
) -> Result<Option<f64>, RuntimeError> {
    cost_of_run(Run::with_controller(cfg, controller)?, abort_above, &|| {
        false
    })
}

/// J of a run, `Ok(None)` once its partial J exceeds `abort_above` or `halted` says so
/// (both checked every [`ABORT_CHECK_EVERY`] steps).
fn cost_of_run(
    run: Run,
    abort_above: f64,
    halted: &dyn Fn() -> bool,
) -> Result<Option<f64>, RuntimeError> {
    let Run {
        mut plant,
        mut controller,
        metrics: mut acc,
    } = run;
    let mut k = 0u64;
    let abort = |row: &Row| -> Result<Flow, RuntimeError> {
        acc.push(row);
        k += 1;
        if k % ABORT_CHECK_EVERY == 0 {
            let cost = acc.cost();
            if cost > abort_above {
                return Ok(Flow::Stop(Stop::CostAbove {
                    cost,
                    bound: abort_above,
                }));
            }
            if halted() {
                return Ok(Flow::Stop(Stop::Halted));
            }
        }
        Ok(Flow::Continue)
    };
    let outcome = run_observed(&mut plant, &mut controller, Watch(abort));
    if outcome.stopped.is_some() {
        return Ok(None);
    }
    let metrics = acc.finish();
    if !outcome.complete() || !metrics.complete {
        return Ok(Some(f64::INFINITY));
    }
    if metrics.cost > abort_above {
        return Ok(None);
    }
    Ok(Some(sanitize_cost(metrics.cost)))
}

/// Validates a candidate's controller against every run once, so bad configs fail up front.
pub(super) fn validate_candidate(
    runs: &[Vec<EvalRun>],
    candidate: &dyn ControllerConfig,
) -> Result<(), ConfigError> {
    for r in runs.iter().filter_map(|r| r.first()) {
        r.plant.components_with(candidate)?;
    }
    Ok(())
}
