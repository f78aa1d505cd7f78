//! Rule-consequent tuning against the closed loop: the objective x ∈ {1..5}^25/50 →
//! rule tables → one closed-loop run per scenario → J summed over the scenarios, the search
//! around it, and the result files of `stewart tune`.
//!
//! The cost is the runtime's one definition, [`MetricsAccumulator::cost`]:
//! J = Σ_k dt·(w_e‖e⊘e_scale‖² + w_ė‖ė⊘ė_scale‖² + w_u‖τ/τ_max‖²) with the weights and
//! scales of the config's `[metrics]` (defaults 1, 0.1, 0.01), so the J of a tuned table is
//! exactly the J that `stewart paper` reports for the same controller. A candidate whose run
//! fails or produces non-finite values costs +∞.
//!
//! Each candidate is built from typed configs, never by editing TOML: every scenario's
//! [`RunConfig`] is parsed and validated once, when the objective is made, and a candidate is
//! the template's [`SlidingModeConfig`] with a [`FuzzySchedulerConfig`] that holds the
//! candidate's tables; [`Run::with_controller`] builds it once and [`run_loop`] runs it into
//! an accumulator (no log, no stored rows).
//!
//! Early abort: J only grows along a run, so a candidate is stopped as soon as its partial J
//! exceeds the cost of the current point (the search's incumbent, fixed during a poll); it
//! then costs +∞. Such a candidate could not have been accepted (acceptance needs a strictly
//! lower cost, and the incumbent only decreases), so the search takes the same path, with the
//! same result, as without the abort — only faster, and still independent of the thread count.
//!
//! Stops: the wall-time budget (`max_time`) and a termination signal (see [`crate::signals`])
//! are checked inside every evaluation, every [`ABORT_CHECK_EVERY`] control steps, so a tuning
//! stops within a fraction of a second of either, however long its runs. The evaluation under
//! way then costs +∞ (it cannot be accepted), later ones are skipped, and the outcome keeps
//! the best point found so far with the reason. Without a budget or a signal nothing is
//! checked that could change the search's path.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde::Serialize;
use stewart_fuzzy::Fis;
use stewart_fuzzy::paper::{self, RuleTable};
use stewart_tuning::{
    IterationRecord, PatternSearch, Polling, RuleConsequentProblem, RuleTables, SearchResult,
    Start, StopReason, System, TuningError, sanitize_cost, write_history_csv,
};

use crate::component::{Component, ControllerConfig};
use crate::component::{from_table, parse_toml};
use crate::config::RunConfig;
use crate::controller::{FuzzySchedulerConfig, SlidingModeConfig, TableSpec};
use crate::experiment::Experiment;
use crate::signals;
use crate::sim::{Run, run_loop};
use crate::{ConfigError, RuntimeError};

/// Default evaluation budget of `stewart tune`: enough for the 25-variable searches (≈ 400
/// evaluations) and the 50-variable αΓ search (≈ 1600) of the paper's rotational scenario
/// to converge, and at most 2 minutes on a 2-core machine (see BENCHMARKS.md).
pub const DEFAULT_MAX_EVALUATIONS: usize = 2000;

/// Opportunistic polling evaluates this many new poll points together (a fixed option, not
/// the thread count, so the result does not depend on the machine).
pub const DEFAULT_BATCH_SIZE: usize = 4;

/// Control steps between two checks of the early-abort threshold, the time budget and
/// termination signals (64 ms of simulated time at the paper's dt = 1 ms).
pub const ABORT_CHECK_EVERY: u64 = 64;

/// `halted` of [`ClosedLoopObjective`]: not halted.
const RUNNING: i32 = 0;
/// `halted` of [`ClosedLoopObjective`]: the time budget is used up (a signal is > 0).
const OUT_OF_TIME: i32 = -1;

/// Errors of tuning: bad input (config, names, options), failed runs of the start point, files.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The config (or a derived candidate config) is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The optimiser or the rule-consequent encoding rejected its input.
    #[error("tuning: {0}")]
    Tuning(#[from] TuningError),
    /// `--scenario` names no scenario of the config.
    #[error("no scenario `{name}`; known: {known}, all")]
    UnknownScenario {
        /// The rejected name.
        name: String,
        /// The scenarios of the config, comma-separated.
        known: String,
    },
    /// An option is out of range.
    #[error("invalid option `{option}`: {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A closed-loop run failed where a finite cost is needed (e.g. the start point).
    #[error("run `{scenario}` failed: {reason}")]
    Run {
        /// Scenario of the run.
        scenario: String,
        /// Why it failed.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl TuneError {
    fn file(path: &Path, message: impl ToString) -> Self {
        Self::File {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// Which scenarios of the config the objective sums over.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScenarioChoice {
    /// The config's first scenario (`rotational` in the paper experiment).
    First,
    /// Every scenario, in config order.
    All,
    /// One scenario by name.
    Named(String),
}

impl std::str::FromStr for ScenarioChoice {
    type Err = std::convert::Infallible;

    /// `all`, `first` (any case) or a scenario name; a name is checked against a config later.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "all" => Self::All,
            "first" => Self::First,
            _ => Self::Named(s.to_owned()),
        })
    }
}

impl std::fmt::Display for ScenarioChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::First => f.write_str("first"),
            Self::All => f.write_str("all"),
            Self::Named(n) => f.write_str(n),
        }
    }
}

/// A named scenario: its `disturbance` list as TOML.
#[derive(Debug, Clone)]
struct Scenario {
    name: String,
    disturbance: toml::Value,
}

/// What tuning reads from a config: the shared run tables, the scenarios and the controller
/// template whose scheduler gets the candidate tables.
#[derive(Debug, Clone)]
pub struct TuneSetup {
    shared: toml::Table,
    scenarios: Vec<Scenario>,
    controller: toml::Table,
    scheduler: FuzzySchedulerConfig,
    base_dir: PathBuf,
}

/// Keys of a fuzzy scheduler that name its systems; a candidate replaces all of them.
const SYSTEM_KEYS: [&str; 4] = ["alpha_fis", "gamma_fis", "alpha_table", "gamma_table"];

impl TuneSetup {
    /// The bundled paper experiment (scenarios `rotational`, `vertical`).
    pub fn paper() -> Result<Self, TuneError> {
        Self::from_experiment(&Experiment::paper(), Path::new("configs"))
    }

    /// Reads a config file: an experiment (with `[[scenario]]`) or a single run config
    /// (one scenario named `run`). Relative paths resolve against the file's folder.
    pub fn load(path: &Path) -> Result<Self, TuneError> {
        let text = crate::input::read_text(path, "config")?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::from_toml_str(&text, &base)
    }

    /// Parses config text (experiment or run config).
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Self, TuneError> {
        let table = parse_toml(text)?;
        if table.contains_key("scenario") || table.contains_key("controllers") {
            Self::from_experiment(&Experiment::from_toml_str(text, base_dir)?, base_dir)
        } else {
            RunConfig::from_table(table.clone(), base_dir)?;
            let mut shared = table;
            let disturbance = shared
                .remove("disturbance")
                .unwrap_or(toml::Value::Array(Vec::new()));
            let controller = take_table(&mut shared, "controller")?;
            Self::new(
                shared,
                vec![Scenario {
                    name: "run".into(),
                    disturbance,
                }],
                controller,
                base_dir,
            )
        }
    }

    /// From a parsed experiment: its scenarios, and as controller template its first
    /// controller with a fuzzy scheduler (else its first controller, made fuzzy).
    pub fn from_experiment(exp: &Experiment, base_dir: &Path) -> Result<Self, TuneError> {
        let first = exp
            .runs
            .first()
            .ok_or_else(|| ConfigError::new("controllers", "the experiment has no runs"))?;
        let mut scenarios = Vec::new();
        for name in &exp.scenarios {
            let run = exp
                .runs
                .iter()
                .find(|r| &r.scenario == name)
                .ok_or_else(|| ConfigError::new("scenario", format!("`{name}` has no runs")))?;
            scenarios.push(Scenario {
                name: name.clone(),
                disturbance: run
                    .table
                    .get("disturbance")
                    .cloned()
                    .unwrap_or(toml::Value::Array(Vec::new())),
            });
        }
        let is_fuzzy = |t: &toml::Table| {
            t.get("scheduler")
                .and_then(|s| s.get("type"))
                .and_then(toml::Value::as_str)
                == Some("fuzzy")
        };
        let controllers: Vec<toml::Table> = exp
            .runs
            .iter()
            .filter(|r| r.scenario == first.scenario)
            .filter_map(|r| r.table.get("controller")?.as_table().cloned())
            .collect();
        let controller = controllers
            .iter()
            .find(|t| is_fuzzy(t))
            .or(controllers.first())
            .cloned()
            .ok_or_else(|| ConfigError::new("controllers", "no controller table"))?;
        let mut shared = first.table.clone();
        shared.remove("disturbance");
        shared.remove("controller");
        Self::new(shared, scenarios, controller, base_dir)
    }

    fn new(
        shared: toml::Table,
        scenarios: Vec<Scenario>,
        mut controller: toml::Table,
        base_dir: &Path,
    ) -> Result<Self, TuneError> {
        let old = take_table(&mut controller, "scheduler").map_err(|e| e.within("controller"))?;
        let mut scheduler = toml::Table::new();
        if old.get("type").and_then(toml::Value::as_str) == Some("fuzzy") {
            scheduler = old;
            for key in SYSTEM_KEYS {
                scheduler.remove(key);
            }
        } else {
            // A fixed scheduler: its gains become the fixed gains of the untuned system.
            for key in ["alpha", "gamma"] {
                if let Some(v) = old.get(key) {
                    scheduler.insert(key.into(), v.clone());
                }
            }
        }
        scheduler.remove("type");
        let parsed: FuzzySchedulerConfig =
            from_table(scheduler.clone()).map_err(|e| e.within("controller.scheduler"))?;
        scheduler.insert("type".into(), toml::Value::String("fuzzy".into()));
        controller.insert("scheduler".into(), toml::Value::Table(scheduler));
        Ok(Self {
            shared,
            scenarios,
            controller,
            scheduler: parsed,
            base_dir: base_dir.to_path_buf(),
        })
    }

    /// Scenario names in config order.
    pub fn scenario_names(&self) -> Vec<&str> {
        self.scenarios.iter().map(|s| s.name.as_str()).collect()
    }

    /// Overrides `[simulation] duration` of every run, s.
    pub fn set_duration(&mut self, duration: f64) -> Result<(), TuneError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(TuneError::InvalidOption {
                option: "duration",
                reason: format!("must be finite and > 0, got {duration}"),
            });
        }
        let sim = self
            .shared
            .get_mut("simulation")
            .and_then(toml::Value::as_table_mut)
            .ok_or_else(|| ConfigError::new("simulation", "missing table [simulation]"))?;
        sim.insert("duration".into(), toml::Value::Float(duration));
        Ok(())
    }

    /// The objective of tuning `system` on the chosen scenarios.
    pub fn objective(
        &self,
        system: System,
        choice: &ScenarioChoice,
    ) -> Result<ClosedLoopObjective, TuneError> {
        let scenarios: Vec<Scenario> = match choice {
            ScenarioChoice::All => self.scenarios.clone(),
            ScenarioChoice::First => self.scenarios.iter().take(1).cloned().collect(),
            ScenarioChoice::Named(name) => {
                let s = self
                    .scenarios
                    .iter()
                    .find(|s| &s.name == name)
                    .ok_or_else(|| TuneError::UnknownScenario {
                        name: name.clone(),
                        known: self.scenario_names().join(", "),
                    })?;
                vec![s.clone()]
            }
        };
        if scenarios.is_empty() {
            return Err(ConfigError::new("scenario", "the config has no scenarios").into());
        }
        let problem = RuleConsequentProblem::new(system);
        // The scenarios' configs are parsed with the all-M candidate, whose controller is
        // then replaced per candidate.
        let all_m = controller_table_of(&self.controller, &problem.start_tables(Start::AllMedium));
        let template = typed_template(&all_m)?;
        let mut configs = Vec::with_capacity(scenarios.len());
        for s in &scenarios {
            let table = run_table_of(&self.shared, s, all_m.clone());
            configs.push(RunConfig::from_table(table, &self.base_dir)?);
        }
        let objective = ClosedLoopObjective {
            problem,
            scenarios,
            shared: self.shared.clone(),
            controller: self.controller.clone(),
            scheduler: self.scheduler.clone(),
            configs,
            template,
            threshold: AtomicU64::new(f64::INFINITY.to_bits()),
            deadline: None,
            halted: AtomicI32::new(RUNNING),
            skipped: AtomicUsize::new(0),
        };
        // Validate the candidates once, with the all-M tables, so bad configs fail up front.
        let tables = objective.problem.start_tables(Start::AllMedium);
        let candidate = objective.candidate(&tables);
        for cfg in &objective.configs {
            cfg.components_with(&candidate)?;
        }
        Ok(objective)
    }
}

/// The typed `[controller]` template of tuning: a `sliding_mode` controller.
fn typed_template(controller: &toml::Table) -> Result<SlidingModeConfig, TuneError> {
    let mut table = controller.clone();
    match table.remove("type").as_ref().and_then(toml::Value::as_str) {
        Some("sliding_mode") => {}
        other => {
            return Err(ConfigError::new(
                "controller.type",
                format!(
                    "tuning needs a `sliding_mode` controller (with a fixed or fuzzy scheduler), got {}",
                    other.map_or("none".to_string(), |t| format!("`{t}`"))
                ),
            )
            .into());
        }
    }
    Ok(from_table::<SlidingModeConfig>(table).map_err(|e| e.within("controller"))?)
}

/// A `[controller]` template table with a candidate's tables in its scheduler.
fn controller_table_of(template: &toml::Table, tables: &RuleTables) -> toml::Table {
    let mut controller = template.clone();
    if let Some(toml::Value::Table(s)) = controller.get_mut("scheduler") {
        if let Some(t) = &tables.alpha {
            s.insert("alpha_table".into(), table_value(t));
        }
        if let Some(t) = &tables.gamma {
            s.insert("gamma_table".into(), table_value(t));
        }
    }
    controller
}

/// The full run table of a scenario with a `[controller]` table.
fn run_table_of(shared: &toml::Table, scenario: &Scenario, controller: toml::Table) -> toml::Table {
    let mut run = shared.clone();
    run.insert("disturbance".into(), scenario.disturbance.clone());
    run.insert("controller".into(), toml::Value::Table(controller));
    run
}

/// Removes `key` from `table` and returns it as a table.
fn take_table(table: &mut toml::Table, key: &str) -> Result<toml::Table, ConfigError> {
    match table.remove(key) {
        Some(toml::Value::Table(t)) => Ok(t),
        Some(_) => Err(ConfigError::new(key, "must be a table")),
        None => Err(ConfigError::new(key, format!("missing table [{key}]"))),
    }
}

/// A rule table as a TOML array of arrays of indices.
fn table_value(table: &RuleTable) -> toml::Value {
    toml::Value::Array(
        table
            .iter()
            .map(|row| {
                toml::Value::Array(
                    row.iter()
                        .map(|&v| toml::Value::Integer(i64::from(v)))
                        .collect(),
                )
            })
            .collect(),
    )
}

/// The closed-loop tuning objective of one system over one or more scenarios.
///
/// [`Self::cost`] is `Fn + Sync`, so the optimisers evaluate poll points in parallel.
#[derive(Debug)]
pub struct ClosedLoopObjective {
    problem: RuleConsequentProblem,
    scenarios: Vec<Scenario>,
    shared: toml::Table,
    controller: toml::Table,
    scheduler: FuzzySchedulerConfig,
    /// The run config of each scenario, parsed and validated once.
    configs: Vec<RunConfig>,
    /// The typed `[controller]` template whose scheduler gets the candidate's tables.
    template: SlidingModeConfig,
    /// f64 bits of the early-abort threshold (+∞ = off).
    threshold: AtomicU64,
    /// End of the wall-time budget, if there is one.
    deadline: Option<Instant>,
    /// Why evaluations stopped: [`RUNNING`], [`OUT_OF_TIME`] or the signal received.
    halted: AtomicI32,
    /// Evaluations asked for after the stop and not run (they cost +∞).
    skipped: AtomicUsize,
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
    /// candidate's tables (and the template's ranges, scales and defuzzification).
    pub fn candidate(&self, tables: &RuleTables) -> Component<SlidingModeConfig> {
        let scheduler = FuzzySchedulerConfig {
            alpha_table: tables.alpha.map(TableSpec::Indices),
            gamma_table: tables.gamma.map(TableSpec::Indices),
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

    /// The rule-consequent problem (bounds, start points, vector ↔ tables).
    pub fn problem(&self) -> RuleConsequentProblem {
        self.problem
    }

    /// The scenarios the cost sums over.
    pub fn scenario_names(&self) -> Vec<&str> {
        self.scenarios.iter().map(|s| s.name.as_str()).collect()
    }

    /// The `[controller]` table of a candidate: the template with the candidate's tables.
    pub fn controller_table(&self, tables: &RuleTables) -> toml::Table {
        controller_table_of(&self.controller, tables)
    }

    /// The full run table of scenario `index` with a `[controller]` table (e.g. from
    /// [`Self::controller_table`]), to write a candidate as an ordinary run config.
    pub fn run_table(&self, index: usize, controller: toml::Table) -> toml::Table {
        run_table_of(&self.shared, &self.scenarios[index], controller)
    }

    /// The fuzzy systems of a candidate as the runtime builds them (the config's output
    /// ranges and defuzzification), e.g. to write them as `.fis` files.
    pub fn systems(&self, tables: &RuleTables) -> Result<(Option<Fis>, Option<Fis>), TuneError> {
        let defuzz = self.scheduler.defuzz_method()?;
        let build = |table: Option<&RuleTable>, alpha: bool| -> Result<Option<Fis>, TuneError> {
            let Some(table) = table else { return Ok(None) };
            let ([lo, hi], name) = if alpha {
                (self.scheduler.alpha_range, "alpha")
            } else {
                (self.scheduler.gamma_range, "gamma")
            };
            let mut fis = paper::gain_system(name, (lo, hi), table)
                .map_err(|e| ConfigError::new(format!("{name}_table"), e.to_string()))?;
            if let Some(d) = defuzz {
                fis.set_defuzz(d)
                    .map_err(|e| ConfigError::new("defuzz", e.to_string()))?;
            }
            Ok(Some(fis))
        };
        Ok((
            build(tables.alpha.as_ref(), true)?,
            build(tables.gamma.as_ref(), false)?,
        ))
    }

    /// J of each scenario for a candidate; a failed run is reported as an error.
    pub fn scenario_costs(&self, tables: &RuleTables) -> Result<Vec<f64>, TuneError> {
        let candidate = self.candidate(tables);
        self.configs
            .iter()
            .zip(&self.scenarios)
            .map(|(cfg, scenario)| {
                run_cost_with(cfg, &candidate, f64::INFINITY)
                    .map(|c| c.unwrap_or(f64::INFINITY))
                    .map_err(|e| TuneError::Run {
                        scenario: scenario.name.clone(),
                        reason: e.to_string(),
                    })
            })
            .collect()
    }

    /// J summed over the scenarios for a candidate's tables; +∞ on any failure, and +∞ as
    /// soon as the partial sum exceeds the early-abort threshold (see the module docs). +∞
    /// too once the objective is halted (see [`Self::halt`]): a run under way stops at its
    /// next check, a new one is not started.
    pub fn cost_of_tables(&self, tables: &RuleTables) -> f64 {
        if self.check_halt().is_some() {
            self.skipped.fetch_add(1, Ordering::Relaxed);
            return f64::INFINITY;
        }
        let threshold = f64::from_bits(self.threshold.load(Ordering::Relaxed));
        let candidate = self.candidate(tables);
        let halted = || self.check_halt().is_some();
        let mut total = 0.0;
        for cfg in &self.configs {
            let run = match Run::with_controller(cfg, &candidate) {
                Ok(run) => run,
                Err(_) => return f64::INFINITY,
            };
            match cost_of_run(run, threshold - total, &halted) {
                Ok(Some(c)) => total += c,
                Ok(None) | Err(_) => return f64::INFINITY,
            }
        }
        sanitize_cost(total)
    }

    /// The objective of the optimisers: J of the tables that `x` encodes, +∞ if `x` does
    /// not encode valid tables or a run fails.
    pub fn cost(&self, x: &[i64]) -> f64 {
        match self.problem.decode(x) {
            Ok(tables) => self.cost_of_tables(&tables),
            Err(_) => f64::INFINITY,
        }
    }

    /// Sets the early-abort threshold: candidates whose partial J exceeds it cost +∞.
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

    /// Looks for a signal and the end of the budget; the first one seen halts the objective.
    fn check_halt(&self) -> Option<Halt> {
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

/// J of one closed-loop run of `cfg` (the runtime's [`MetricsAccumulator::cost`]); +∞ for a
/// run that stops early or produces non-finite rows. `Ok(None)` when the partial J exceeded
/// `abort_above` (the run was stopped there).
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
    let mut aborted = false;
    let mut k = 0u64;
    let outcome = run_loop(&mut plant, &mut controller, |row| {
        acc.push(row);
        k += 1;
        if k % ABORT_CHECK_EVERY == 0 && (acc.cost() > abort_above || halted()) {
            aborted = true;
            return Err(RuntimeError::Other("cost above the abort threshold".into()));
        }
        Ok(())
    });
    if aborted {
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

/// Where a tuning starts: the tuning crate's starts plus the top of the output range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StartPoint {
    /// The paper's tables (Table 2 for α, Table 1 for Γ).
    Paper,
    /// Every consequent M: the fixed SMC (α = 5, Γ = 50).
    AllMedium,
    /// Every consequent VB: a fixed gain near the top of the output range (the centroid of
    /// the VB set cut at the range end: α = 25/3 ≈ 8.33, Γ = 260/3 ≈ 86.7 for the defaults).
    AllVeryBig,
}

impl StartPoint {
    /// The spelling used on the command line: `paper`, `all-m` or `all-vb`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::AllMedium => "all-m",
            Self::AllVeryBig => "all-vb",
        }
    }

    /// The start tables of `problem` (only the systems it tunes).
    pub fn tables(self, problem: &RuleConsequentProblem) -> RuleTables {
        match self {
            Self::Paper => problem.start_tables(Start::Paper),
            Self::AllMedium => problem.start_tables(Start::AllMedium),
            Self::AllVeryBig => {
                let system = problem.system();
                let vb = [[5u8; 5]; 5];
                RuleTables {
                    alpha: system.has_alpha().then_some(vb),
                    gamma: system.has_gamma().then_some(vb),
                }
            }
        }
    }
}

impl std::str::FromStr for StartPoint {
    type Err = TuneError;

    /// Parses `paper`, `all-m` or `all-vb`, case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "paper" => Ok(Self::Paper),
            "all-m" | "all-medium" => Ok(Self::AllMedium),
            "all-vb" | "all-very-big" => Ok(Self::AllVeryBig),
            _ => Err(TuneError::InvalidOption {
                option: "start",
                reason: format!("unknown start `{s}`; known: paper, all-m, all-vb"),
            }),
        }
    }
}

/// Options of one tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// The system whose consequents are tuned.
    pub system: System,
    /// The scenarios J sums over.
    pub scenario: ScenarioChoice,
    /// Where the search starts.
    pub start: StartPoint,
    /// Budget of objective evaluations (the start counts).
    pub max_evaluations: usize,
    /// Optional wall-time budget (makes the result machine-dependent).
    pub max_time: Option<Duration>,
    /// Complete or opportunistic polling.
    pub polling: Polling,
    /// Stop candidates early once they cannot improve (same result, faster).
    pub early_abort: bool,
}

impl TuneOptions {
    /// Defaults: start all-M, the config's first scenario (tune on one, check on the others),
    /// [`DEFAULT_MAX_EVALUATIONS`], opportunistic polling, early abort on.
    pub fn new(system: System) -> Self {
        Self {
            system,
            scenario: ScenarioChoice::First,
            start: StartPoint::AllMedium,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            max_time: None,
            polling: Polling::Opportunistic,
            early_abort: true,
        }
    }

    /// A wall-time budget of `seconds` for [`TuneOptions::max_time`]: finite, > 0 and at
    /// most [`crate::input::MAX_SECONDS`], else an error naming `max_time`.
    pub fn max_time_from_seconds(seconds: f64) -> Result<Duration, TuneError> {
        let invalid = |reason: String| TuneError::InvalidOption {
            option: "max_time",
            reason,
        };
        if seconds.is_nan() || seconds <= 0.0 {
            return Err(invalid(format!("must be finite and > 0, got {seconds:?}")));
        }
        crate::input::seconds(seconds, "max_time").map_err(|e| invalid(e.message))
    }
}

/// J of the start and the tuned tables in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioCost {
    /// Scenario name.
    pub scenario: String,
    /// Whether the tuning cost included this scenario (false = validation).
    pub tuned_on: bool,
    /// J of the start tables.
    pub start_cost: f64,
    /// J of the tuned tables.
    pub tuned_cost: f64,
}

/// The outcome of [`tune`].
#[derive(Debug, Clone)]
pub struct TuneOutcome {
    /// The options used.
    pub options: TuneOptions,
    /// The scenarios the tuning cost summed over.
    pub scenarios: Vec<String>,
    /// The start tables.
    pub start_tables: RuleTables,
    /// The tuned tables.
    pub tuned_tables: RuleTables,
    /// The tuned systems (α, Γ) as the runtime builds them.
    pub tuned_systems: (Option<Fis>, Option<Fis>),
    /// The optimiser's result (best point, cost, history, stop reason, time).
    pub result: SearchResult,
    /// J of the start point (iteration 0).
    pub start_cost: f64,
    /// J of start and tuned tables in every scenario of the config (empty after a halt:
    /// those runs are not made).
    pub per_scenario: Vec<ScenarioCost>,
    /// Why the tuning stopped early, if the budget or a signal stopped it mid-search.
    pub halt: Option<Halt>,
}

impl TuneOutcome {
    /// Why the search stopped: `interrupted by SIGINT` after a signal, else the optimiser's
    /// reason (`time budget reached` also when the budget ran out within an evaluation).
    pub fn stop_description(&self) -> String {
        match self.halt {
            Some(Halt::Signal(sig)) => format!("interrupted by {}", signals::name(sig)),
            _ => self.result.stop_reason.describe().to_string(),
        }
    }

    /// The signal that interrupted the tuning, if one did.
    pub fn interrupted(&self) -> Option<i32> {
        match self.halt {
            Some(Halt::Signal(sig)) => Some(sig),
            _ => None,
        }
    }

    /// Objective evaluations per second of wall time.
    pub fn evaluations_per_second(&self) -> f64 {
        let s = self.result.elapsed.as_secs_f64();
        if s > 0.0 {
            self.result.evaluations as f64 / s
        } else {
            0.0
        }
    }
}

/// Tunes `options.system` by pattern search from `options.start`; `observer` sees every
/// iteration (iteration 0 = the start). Fails if the start point has no finite cost.
///
/// `options.max_time` and termination signals are checked within the evaluations (see the
/// module docs): either one ends the tuning within about [`ABORT_CHECK_EVERY`] steps of a run,
/// with the best point found so far, the history up to the iteration under way, the
/// evaluations actually run and [`TuneOutcome::halt`] set; the start point then may have no
/// finite cost, and the per-scenario check runs are not made.
pub fn tune(
    setup: &TuneSetup,
    options: &TuneOptions,
    observer: &mut dyn FnMut(&IterationRecord),
) -> Result<TuneOutcome, TuneError> {
    if options.max_evaluations == 0 {
        return Err(TuneError::InvalidOption {
            option: "max_evaluations",
            reason: "must be at least 1".into(),
        });
    }
    let mut objective = setup.objective(options.system, &options.scenario)?;
    // A budget too large for the clock is no budget.
    objective.set_deadline(options.max_time.and_then(|t| Instant::now().checked_add(t)));
    let objective = objective;
    let problem = objective.problem();
    let start_tables = options.start.tables(&problem);
    let x0 = problem.encode(&start_tables)?;
    let mut search_options = problem.search_options();
    search_options.max_evaluations = options.max_evaluations;
    search_options.max_time = options.max_time;
    search_options.polling = options.polling;
    search_options.batch_size = DEFAULT_BATCH_SIZE;
    let search = PatternSearch::new(search_options)?;
    let early_abort = options.early_abort;
    // Records seen by the observer; after a halt only the iteration under way is kept (the
    // search goes on for a moment over skipped, +∞ evaluations).
    let mut forwarded = 0;
    let mut halt_recorded = false;
    let mut result = search.minimize(
        |x: &[i64]| objective.cost(x),
        &x0,
        &mut |record: &IterationRecord| {
            if halt_recorded {
                return;
            }
            halt_recorded = objective.halt().is_some();
            // The incumbent only changes between polls: the threshold of the next poll.
            if early_abort {
                objective.set_abort_threshold(record.best_cost);
            }
            observer(record);
            forwarded += 1;
        },
    )?;
    let halt = objective.halt();
    if let Some(h) = halt {
        trim_after_halt(&mut result, h, forwarded, objective.skipped_evaluations());
    }
    let start_cost = result.history.first().map_or(f64::NAN, |r| r.best_cost);
    if !start_cost.is_finite() && halt.is_none() {
        return Err(TuneError::Run {
            scenario: objective.scenario_names().join("+"),
            reason: format!(
                "the start tables ({}) have no finite cost",
                options.start.name()
            ),
        });
    }
    let tuned_tables = problem.decode(&result.best_x)?;
    let tuned_systems = objective.systems(&tuned_tables)?;
    let tuned_on = objective.scenario_names();
    let per_scenario = if halt.is_none() {
        costs_everywhere(
            setup,
            options.system,
            &tuned_on,
            &start_tables,
            &tuned_tables,
        )?
    } else {
        Vec::new()
    };
    Ok(TuneOutcome {
        options: options.clone(),
        scenarios: tuned_on.iter().map(|s| s.to_string()).collect(),
        start_tables,
        tuned_tables,
        tuned_systems,
        result,
        start_cost,
        per_scenario,
        halt,
    })
}

/// A search stopped by a halt went on for a moment over skipped (+∞) evaluations: keep the
/// history up to the iteration under way, count only the evaluations that ran, and name the
/// budget as the stop reason when it was the clock.
fn trim_after_halt(result: &mut SearchResult, halt: Halt, forwarded: usize, skipped: usize) {
    result.history.truncate(forwarded.max(1));
    result.evaluations = result.evaluations.saturating_sub(skipped);
    if let Some(last) = result.history.last_mut() {
        last.evaluations = last.evaluations.min(result.evaluations);
    }
    result.iterations = result.history.last().map_or(0, |r| r.iteration);
    if halt == Halt::OutOfTime {
        result.stop_reason = StopReason::MaxTime;
    }
}

/// J of the start and the tuned tables in every scenario of the setup.
fn costs_everywhere(
    setup: &TuneSetup,
    system: System,
    tuned_on: &[&str],
    start: &RuleTables,
    tuned: &RuleTables,
) -> Result<Vec<ScenarioCost>, TuneError> {
    let everywhere = setup.objective(system, &ScenarioChoice::All)?;
    let start_costs = everywhere.scenario_costs(start)?;
    let tuned_costs = everywhere.scenario_costs(tuned)?;
    Ok(everywhere
        .scenario_names()
        .iter()
        .zip(start_costs.iter().zip(&tuned_costs))
        .map(|(name, (&start_cost, &tuned_cost))| ScenarioCost {
            scenario: (*name).to_string(),
            tuned_on: tuned_on.contains(name),
            start_cost,
            tuned_cost,
        })
        .collect())
}

/// The tuned table(s) next to the start table(s), printed like the paper's Tables 1–2.
pub fn format_tables(outcome: &TuneOutcome) -> String {
    let mut s = String::new();
    for (symbol, start, tuned) in [
        (
            "alpha",
            outcome.start_tables.alpha,
            outcome.tuned_tables.alpha,
        ),
        (
            "Gamma",
            outcome.start_tables.gamma,
            outcome.tuned_tables.gamma,
        ),
    ] {
        let (Some(start), Some(tuned)) = (start, tuned) else {
            continue;
        };
        let left = paper::format_table(&tuned);
        let right = paper::format_table(&start);
        let heading = format!("{symbol} (tuned)");
        let start_name = outcome.options.start.name();
        s.push_str(&format!("{heading:<32}{symbol} (start: {start_name})\n"));
        for (l, r) in left.lines().zip(right.lines()) {
            s.push_str(&format!("{l:<32}{r}\n"));
        }
        s.push('\n');
    }
    s
}

/// `summary.json` of a tuning.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    system: &'static str,
    start: &'static str,
    scenarios: &'a [String],
    optimizer: &'static str,
    polling: &'static str,
    max_evaluations: usize,
    start_cost: f64,
    final_cost: f64,
    improvement_percent: f64,
    evaluations: usize,
    iterations: usize,
    evaluations_per_second: f64,
    elapsed_s: f64,
    stop_reason: String,
    interrupted: bool,
    alpha_table: Option<RuleTable>,
    gamma_table: Option<RuleTable>,
    per_scenario: &'a [ScenarioCost],
}

/// The files [`write_results`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneFiles {
    /// `tuned_alpha.fis` and/or `tuned_gamma.fis`.
    pub fis: Vec<PathBuf>,
    /// `table.txt`.
    pub table: PathBuf,
    /// `history.csv`.
    pub history: PathBuf,
    /// `summary.json`.
    pub summary: PathBuf,
}

/// Writes the results of a tuning into `dir`: `tuned_<alpha|gamma>.fis`, `table.txt`,
/// `history.csv` and `summary.json` (the application draws the figures).
pub fn write_results(outcome: &TuneOutcome, dir: &Path) -> Result<TuneFiles, TuneError> {
    std::fs::create_dir_all(dir).map_err(|e| TuneError::file(dir, e))?;
    let mut fis_files = Vec::new();
    let (alpha, gamma) = &outcome.tuned_systems;
    for (fis, name) in [(alpha, "alpha"), (gamma, "gamma")] {
        let Some(fis) = fis else { continue };
        let path = dir.join(format!("tuned_{name}.fis"));
        fis.write_file(&path)
            .map_err(|e| TuneError::file(&path, e))?;
        fis_files.push(path);
    }
    let table = dir.join("table.txt");
    std::fs::write(&table, format_tables(outcome)).map_err(|e| TuneError::file(&table, e))?;
    let history = dir.join("history.csv");
    let file = std::fs::File::create(&history).map_err(|e| TuneError::file(&history, e))?;
    write_history_csv(&outcome.result.history, std::io::BufWriter::new(file))
        .map_err(|e| TuneError::file(&history, e))?;
    let summary = dir.join("summary.json");
    let final_cost = outcome.result.best_cost;
    let s = Summary {
        system: outcome.options.system.name(),
        start: outcome.options.start.name(),
        scenarios: &outcome.scenarios,
        optimizer: "pattern-search",
        polling: match outcome.options.polling {
            Polling::Complete => "complete",
            Polling::Opportunistic => "opportunistic",
        },
        max_evaluations: outcome.options.max_evaluations,
        start_cost: outcome.start_cost,
        final_cost,
        improvement_percent: 100.0 * (1.0 - final_cost / outcome.start_cost),
        evaluations: outcome.result.evaluations,
        iterations: outcome.result.iterations,
        evaluations_per_second: outcome.evaluations_per_second(),
        elapsed_s: outcome.result.elapsed.as_secs_f64(),
        stop_reason: outcome.stop_description(),
        interrupted: outcome.interrupted().is_some(),
        alpha_table: outcome.tuned_tables.alpha,
        gamma_table: outcome.tuned_tables.gamma,
        per_scenario: &outcome.per_scenario,
    };
    let text = serde_json::to_string_pretty(&s).map_err(|e| TuneError::file(&summary, e))?;
    std::fs::write(&summary, text + "\n").map_err(|e| TuneError::file(&summary, e))?;
    Ok(TuneFiles {
        fis: fis_files,
        table,
        history,
        summary,
    })
}
