//! Rule-consequent tuning against the closed loop: the objective x → fuzzy systems →
//! closed-loop runs per scenario (one, or the first N Monte Carlo draws) → J, the search
//! around it, and the result files of `stewart tune`.
//!
//! What is tuned: the config's own α and/or Γ systems (a `.fis` file or an inline table of
//! the template controller's `[controller.scheduler]`), of any size — one integer variable
//! per rule, its consequent's index into the output sets — starting from the config's own
//! consequents. A gain the template has no system for starts as the paper's 5×5 all-M table
//! over the config's range (the fixed SMC). `--start paper|all-m|all-vb` replaces the start
//! consequents of the paper's 5×5 systems. A system of the template that is not tuned is kept
//! as it is. With ranges, the upper end of each tuned system's output range is one more,
//! continuous, variable (see [`stewart_tuning::FisProblem`]), within [`ALPHA_TOP_BOUNDS`] and
//! [`GAMMA_TOP_BOUNDS`]; the output sets scale with it ([`stewart_tuning::with_output_top`]).
//!
//! The cost is the runtime's one definition, [`stewart_sim::metrics::MetricsAccumulator::cost`],
//! with the weights and scales of the config's `[metrics]`, so the J of a tuned system is
//! exactly the J that `stewart paper` reports for the same controller. Over several scenarios
//! J is summed. With Monte Carlo, a scenario's J is a [`Statistic`] (mean, p95, max) of J over
//! the first N draws of the experiment's `[montecarlo]` — the same draws for every candidate:
//! the perturbed configs are made once, when the objective is made. The draws of a candidate
//! run in parallel and are combined in draw order, so the cost does not depend on the thread
//! count. A run that fails or produces non-finite values costs the failure cost (+∞ unless
//! set); a candidate of infinite cost is never accepted.
//!
//! Each candidate is built from typed configs, never by editing TOML: a candidate is the
//! template's [`SlidingModeConfig`] with a [`FuzzySchedulerConfig`] holding the candidate's
//! systems as objects ([`stewart_config::controller::PrebuiltSystems`]).
//!
//! Early abort: J only grows along a run, so a run is stopped as soon as its partial J proves
//! that the candidate's cost exceeds the cost of the current point (the search's incumbent,
//! fixed during a poll); the candidate then costs +∞. For the mean of N draws that is one
//! draw above N times the remaining threshold, for the max one draw above it; the p95 is not
//! aborted within its draws. Such a candidate could not have been accepted, so the search
//! takes the same path, with the same result, as without the abort — only faster.
//!
//! Stops: the wall-time budget (`max_time`) and a termination signal (see [`stewart_sim::signals`])
//! are checked inside every evaluation, every [`ABORT_CHECK_EVERY`] control steps, so a tuning
//! stops within a fraction of a second of either, however long its runs. The evaluation under
//! way then costs +∞ (it cannot be accepted), later ones of its iteration are skipped, and the
//! search's observer stops the search after that iteration with a typed reason
//! ([`StopReason::MaxTime`] or [`StopReason::Interrupted`]); the outcome keeps the best point
//! found so far.

mod objective;
mod remote;
mod results;

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, AtomicU64, AtomicUsize};
use std::time::{Duration, Instant};

use serde::Serialize;
use stewart_fuzzy::Fis;
use stewart_fuzzy::paper::{self, RuleTable};
use stewart_tuning::{
    Control, Evaluator, Executor, FisProblem, IterationRecord, Observe, Optimizer, PatternSearch,
    Polling, RangeBounds, RuleTables, SearchResult, Solver, StopReason, System, TuningError,
};

pub use objective::{ABORT_CHECK_EVERY, ClosedLoopObjective, Halt, run_cost, run_cost_with};
pub use remote::{DrawCost, DrawRunner, Evaluation, RunnerError, TuneWorker};
pub use results::{
    TUNE_MANIFEST, TUNE_OUTPUTS, TuneFiles, fis_inputs, format_tables, own_outputs,
    remove_own_outputs, write_manifest, write_results,
};

use crate::ConfigError;
use crate::experiment::Experiment;
use crate::montecarlo::MonteCarloSpec;
use objective::{EvalRun, cell_consequents, validate_candidate};
use stewart_config::component::{from_table, parse_toml};
use stewart_config::config::RunConfig;
use stewart_config::controller::{FuzzySchedulerConfig, Gain, PrebuiltSystems, SlidingModeConfig};
use stewart_sim::signals;

/// Default evaluation budget of `stewart tune`: enough for the 25-variable searches (≈ 400
/// evaluations) and the 50-variable αΓ search (≈ 1600) of the paper's rotational scenario
/// to converge, and at most 2 minutes on a 2-core machine (see BENCHMARKS.md).
pub const DEFAULT_MAX_EVALUATIONS: usize = 2000;

/// Opportunistic polling evaluates this many new poll points together (a fixed option, not
/// the thread count, so the result does not depend on the machine).
pub const DEFAULT_BATCH_SIZE: usize = 4;

/// Where a tuned α range top may go: [2, 30] (the paper's is 9), in steps of 1 at mesh 1,
/// refined to 1/8.
pub const ALPHA_TOP_BOUNDS: RangeBounds = RangeBounds {
    lower: 2.0,
    upper: 30.0,
    unit: 1.0,
};

/// Where a tuned Γ range top may go: [20, 300] (the paper's is 90), in steps of 10 at
/// mesh 1, refined to 1.25.
pub const GAMMA_TOP_BOUNDS: RangeBounds = RangeBounds {
    lower: 20.0,
    upper: 300.0,
    unit: 10.0,
};

/// Errors of tuning: bad input (config, names, options), failed runs of the start point, files.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The config (or a derived candidate config) is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The optimiser or the consequent encoding rejected its input.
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
    /// The config has no controller whose systems tuning could tune: tuning tunes the α and
    /// Γ systems of a `sliding_mode` controller's fuzzy scheduler.
    #[error("nothing to tune: {reason}")]
    NothingToTune {
        /// Which controllers the config has, and why none can be tuned.
        reason: String,
    },
    /// The runner of a distributed tuning ([`DrawRunner`]) failed.
    #[error("the runs of the tuning failed: {0}")]
    Runner(String),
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

/// The gains of `system`, α first.
fn gains_of(system: System) -> Vec<Gain> {
    let mut gains = Vec::with_capacity(2);
    if system.has_alpha() {
        gains.push(Gain::Alpha);
    }
    if system.has_gamma() {
        gains.push(Gain::Gamma);
    }
    gains
}

/// The bounds of the top of a tuned system's output range.
fn top_bounds(gain: Gain) -> RangeBounds {
    match gain {
        Gain::Alpha => ALPHA_TOP_BOUNDS,
        Gain::Gamma => GAMMA_TOP_BOUNDS,
    }
}

/// The error of a start (or table) that needs the paper's 5×5 shape on another system.
fn not_paper_shaped(what: &'static str, gain: Gain, fis: &Fis) -> TuneError {
    let d = fis.definition();
    TuneError::InvalidOption {
        option: what,
        reason: format!(
            "`{}` is for the paper's 5×5 systems; the config's {} system has {} rules over {} \
             output sets (inputs of {} sets); tune it from its own table with --start config",
            if what == "start" { "--start" } else { what },
            gain.name(),
            d.rules.len(),
            d.outputs.first().map_or(0, |o| o.mfs.len()),
            d.inputs
                .iter()
                .map(|v| v.mfs.len().to_string())
                .collect::<Vec<_>>()
                .join("×"),
        ),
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

/// What tuning reads from a config: the shared run tables, the scenarios, the controller
/// template whose scheduler gets the candidate systems, its own systems, and the experiment's
/// `[montecarlo]`.
#[derive(Debug, Clone)]
pub struct TuneSetup {
    shared: toml::Table,
    scenarios: Vec<Scenario>,
    controller: toml::Table,
    scheduler: FuzzySchedulerConfig,
    own: (Option<Fis>, Option<Fis>),
    controller_name: String,
    /// Why the template is this controller, when the config had several to choose from.
    choice: Option<String>,
    base_dir: PathBuf,
    source: Option<PathBuf>,
    montecarlo: Option<MonteCarloSpec>,
}

/// Keys of a fuzzy scheduler that name its systems; a candidate replaces all of them.
const SYSTEM_KEYS: [&str; 4] = ["alpha_fis", "gamma_fis", "alpha_table", "gamma_table"];

impl TuneSetup {
    /// The bundled paper experiment (scenarios `rotational`, `vertical`).
    pub fn paper() -> Result<Self, TuneError> {
        Self::paper_with(&Template::Default)
    }

    /// The bundled paper experiment with the template controller chosen by `template`.
    pub fn paper_with(template: &Template) -> Result<Self, TuneError> {
        Self::from_experiment(&Experiment::paper(), Path::new("configs"), template)
    }

    /// Reads a config file: an experiment (with `[[scenario]]`) or a single run config
    /// (one scenario named `run`). Relative paths resolve against the file's folder.
    pub fn load(path: &Path) -> Result<Self, TuneError> {
        Self::load_controller(path, &Template::Default)
    }

    /// [`Self::load`] with the template controller of an experiment chosen by `template`
    /// (see [`Self::from_experiment`]).
    pub fn load_controller(path: &Path, template: &Template) -> Result<Self, TuneError> {
        let text = stewart_config::input::read_text(path, "config")?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut setup = Self::from_toml_str_controller(&text, &base, template)?;
        setup.source = Some(path.to_path_buf());
        Ok(setup)
    }

    /// Parses config text (experiment or run config).
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Self, TuneError> {
        Self::from_toml_str_controller(text, base_dir, &Template::Default)
    }

    fn from_toml_str_controller(
        text: &str,
        base_dir: &Path,
        template: &Template,
    ) -> Result<Self, TuneError> {
        let table = parse_toml(text)?;
        if table.contains_key("scenario") || table.contains_key("controllers") {
            let exp = Experiment::from_toml_str(text, base_dir)?;
            return Self::from_experiment(&exp, &exp.base_dir, template);
        }
        if let Template::Named(name) = template {
            return Err(TuneError::InvalidOption {
                option: "controller",
                reason: format!("`{name}`: a run config has one controller; drop --controller"),
            });
        }
        let base = RunConfig::from_table(table.clone(), base_dir)?.base_dir;
        let base_dir = base.as_path();
        let mut shared = table;
        shared.remove("paths");
        let disturbance = shared
            .remove("disturbance")
            .unwrap_or(toml::Value::Array(Vec::new()));
        let controller = take_table(&mut shared, "controller")?;
        let scenarios = vec![Scenario {
            name: "run".into(),
            disturbance,
        }];
        Self::new(shared, scenarios, controller, "run".into(), base_dir, None)
    }

    /// From a parsed experiment: its scenarios, its `[montecarlo]`, and the template
    /// controller chosen by `template` (see [`Template`]).
    pub fn from_experiment(
        exp: &Experiment,
        base_dir: &Path,
        template: &Template,
    ) -> Result<Self, TuneError> {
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
                    .table()
                    .get("disturbance")
                    .cloned()
                    .unwrap_or(toml::Value::Array(Vec::new())),
            });
        }
        let (name, table, choice) = template_controller(exp, &first.scenario, template)?;
        let mut shared = first.table().clone();
        shared.remove("disturbance");
        shared.remove("controller");
        let montecarlo = exp.montecarlo().cloned();
        let mut setup = Self::new(shared, scenarios, table, name, base_dir, montecarlo)?;
        setup.choice = choice;
        Ok(setup)
    }

    fn new(
        shared: toml::Table,
        scenarios: Vec<Scenario>,
        mut controller: toml::Table,
        controller_name: String,
        base_dir: &Path,
        montecarlo: Option<MonteCarloSpec>,
    ) -> Result<Self, TuneError> {
        match law_of(&controller) {
            Some(SLIDING_MODE) => {}
            law => {
                let law = law.map_or("untyped".to_string(), |t| format!("a `{t}`"));
                let whose = match controller_name.as_str() {
                    "run" => "the config's controller".to_string(),
                    name => format!("controller `{name}`"),
                };
                return Err(TuneError::NothingToTune {
                    reason: format!(
                        "{whose} is {law} controller, which has no fuzzy systems; tuning tunes \
                         the α and Γ systems of a `{SLIDING_MODE}` controller's scheduler"
                    ),
                });
            }
        }
        let old = take_table(&mut controller, "scheduler").map_err(|e| e.within("controller"))?;
        let mut scheduler = toml::Table::new();
        let mut own = (None, None);
        if old.get("type").and_then(toml::Value::as_str) == Some("fuzzy") {
            scheduler = old;
            scheduler.remove("type");
            let full: FuzzySchedulerConfig =
                from_table(scheduler.clone()).map_err(|e| e.within("controller.scheduler"))?;
            own = full
                .systems(base_dir)
                .map_err(|e| e.within("controller.scheduler"))?;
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
        let parsed: FuzzySchedulerConfig =
            from_table(scheduler.clone()).map_err(|e| e.within("controller.scheduler"))?;
        scheduler.insert("type".into(), toml::Value::String("fuzzy".into()));
        controller.insert("scheduler".into(), toml::Value::Table(scheduler));
        Ok(Self {
            shared,
            scenarios,
            controller,
            scheduler: parsed,
            own,
            controller_name,
            choice: None,
            base_dir: base_dir.to_path_buf(),
            source: None,
            montecarlo,
        })
    }

    /// Scenario names in config order.
    pub fn scenario_names(&self) -> Vec<&str> {
        self.scenarios.iter().map(|s| s.name.as_str()).collect()
    }

    /// The name of the template controller (`run` for a run config).
    pub fn controller_name(&self) -> &str {
        &self.controller_name
    }

    /// Which controller of an experiment of several is tuned and why, when no name chose it:
    /// `tuning the systems of `alphaGamma`, the first controller with fuzzy systems of PD,
    /// SMC, alphaGamma (--controller NAME picks another)`. `None` for a run config, an
    /// experiment of one controller, or a controller chosen by name.
    pub fn template_choice(&self) -> Option<&str> {
        self.choice.as_deref()
    }

    /// The systems the template controller has: `both`, `alpha` or `gamma`; `None` for a
    /// controller without fuzzy systems.
    pub fn own_system(&self) -> Option<System> {
        match (&self.own.0, &self.own.1) {
            (Some(_), Some(_)) => Some(System::Both),
            (Some(_), None) => Some(System::Alpha),
            (None, Some(_)) => Some(System::Gamma),
            (None, None) => None,
        }
    }

    /// The template's own α and Γ systems (as its scheduler builds them).
    pub fn own_systems(&self) -> (Option<&Fis>, Option<&Fis>) {
        (self.own.0.as_ref(), self.own.1.as_ref())
    }

    /// The experiment's `[montecarlo]`, if it has one.
    pub fn montecarlo(&self) -> Option<&MonteCarloSpec> {
        self.montecarlo.as_ref()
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

    /// Overrides `[metrics] w_du` (the chattering weight of SPEC §10) of every run; ≥ 0.
    pub fn set_w_du(&mut self, w_du: f64) -> Result<(), TuneError> {
        if !(w_du.is_finite() && w_du >= 0.0) {
            return Err(TuneError::InvalidOption {
                option: "w_du",
                reason: format!("must be finite and ≥ 0, got {w_du}"),
            });
        }
        let metrics = self
            .shared
            .entry("metrics")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let metrics = metrics
            .as_table_mut()
            .ok_or_else(|| ConfigError::new("metrics", "must be a table"))?;
        metrics.insert("w_du".into(), toml::Value::Float(w_du));
        Ok(())
    }

    /// The nominal objective of tuning `system` from the config's own systems on the chosen
    /// scenarios (no ranges, no Monte Carlo).
    pub fn objective(
        &self,
        system: System,
        choice: &ScenarioChoice,
    ) -> Result<ClosedLoopObjective, TuneError> {
        let options = TuneOptions {
            scenario: choice.clone(),
            ..TuneOptions::new(system)
        };
        self.objective_for(&options)
    }

    /// The objective of a tuning with `options` (system, start, scenarios, ranges, draws,
    /// failure cost; the budgets are the search's).
    pub fn objective_for(&self, options: &TuneOptions) -> Result<ClosedLoopObjective, TuneError> {
        let scenarios = self.chosen(&options.scenario)?;
        if options.failure_cost.is_nan() || options.failure_cost < 0.0 {
            return Err(TuneError::InvalidOption {
                option: "failure_cost",
                reason: format!("must be ≥ 0 (or +inf), got {}", options.failure_cost),
            });
        }
        let gains = gains_of(options.system);
        let mut named = Vec::with_capacity(gains.len());
        for &gain in &gains {
            let fis = self.start_system(gain, options.start)?;
            let bounds = options.ranges.then(|| top_bounds(gain));
            named.push((gain.name().to_string(), fis, bounds));
        }
        let problem = FisProblem::new(named)?;
        let template = typed_template(&self.controller)?;
        let mut runs = Vec::with_capacity(scenarios.len());
        let mut run_tables = Vec::with_capacity(scenarios.len());
        // The configs are parsed with an all-M Γ table as a stand-in: every candidate
        // replaces the controller.
        let mut stand_in = self.controller.clone();
        if let Some(toml::Value::Table(s)) = stand_in.get_mut("scheduler") {
            s.insert("gamma_table".into(), toml::Value::String("all-m".into()));
        }
        for s in &scenarios {
            let mut table = run_table_of(&self.shared, s, stand_in.clone());
            runs.push(self.runs_of(&table, options.montecarlo.as_ref())?);
            table.remove("controller");
            run_tables.push(table);
        }
        let fixed = PrebuiltSystems {
            alpha: (!options.system.has_alpha())
                .then(|| self.own.0.clone().map(std::sync::Arc::new))
                .flatten(),
            gamma: (!options.system.has_gamma())
                .then(|| self.own.1.clone().map(std::sync::Arc::new))
                .flatten(),
        };
        let objective = ClosedLoopObjective {
            problem,
            gains,
            fixed,
            scenario_names: scenarios.iter().map(|s| s.name.clone()).collect(),
            scheduler: self.scheduler.clone(),
            template,
            runs,
            statistic: options.montecarlo.map_or(Statistic::Mean, |m| m.statistic),
            failure_cost: options.failure_cost,
            controller: self.controller.clone(),
            run_tables,
            threshold: AtomicU64::new(f64::INFINITY.to_bits()),
            deadline: None,
            halted: AtomicI32::new(0),
            skipped: AtomicUsize::new(0),
        };
        let start = objective.problem.decode(&objective.problem.start())?;
        validate_candidate(&objective.runs, &objective.candidate(start))?;
        Ok(objective)
    }

    /// The scenarios of `choice`.
    fn chosen(&self, choice: &ScenarioChoice) -> Result<Vec<Scenario>, TuneError> {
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
        Ok(scenarios)
    }

    /// The start system of `gain`: the template's own (with the start's table on a
    /// paper-shaped system), or the paper's 5×5 shape over the config's range.
    fn start_system(&self, gain: Gain, start: StartPoint) -> Result<Fis, TuneError> {
        let own = match gain {
            Gain::Alpha => &self.own.0,
            Gain::Gamma => &self.own.1,
        };
        let table = start.table(gain);
        match (own, table) {
            (Some(fis), None) => Ok(fis.clone()),
            (Some(fis), Some(table)) => {
                if paper::rule_table(fis).is_none() {
                    return Err(not_paper_shaped("start", gain, fis));
                }
                let mut def = fis.definition().clone();
                for (rule, c) in def.rules.iter_mut().zip(cell_consequents(fis, &table)) {
                    rule.consequents[0] = c as i32;
                }
                Ok(Fis::new(def).map_err(TuningError::from)?)
            }
            (None, table) => {
                let table = table.unwrap_or(paper::ALL_MEDIUM);
                let [lo, hi] = match gain {
                    Gain::Alpha => self.scheduler.alpha_range,
                    Gain::Gamma => self.scheduler.gamma_range,
                };
                let key = format!("controller.scheduler.{}_range", gain.name());
                let mut fis = paper::gain_system(gain.name(), (lo, hi), &table)
                    .map_err(|e| ConfigError::new(key, e.to_string()))?;
                let defuzz = self
                    .scheduler
                    .defuzz_method()
                    .map_err(|e| e.within("controller.scheduler"))?;
                if let Some(d) = defuzz {
                    fis.set_defuzz(d).map_err(TuningError::from)?;
                }
                Ok(fis)
            }
        }
    }

    /// The runs of one scenario: its config, or its first N Monte Carlo draws.
    fn runs_of(
        &self,
        table: &toml::Table,
        robust: Option<&Robust>,
    ) -> Result<Vec<EvalRun>, TuneError> {
        let nominal = RunConfig::from_table(table.clone(), &self.base_dir)?;
        let Some(robust) = robust else {
            return Ok(vec![EvalRun {
                plant: nominal,
                nominal: None,
            }]);
        };
        let spec = self.checked_montecarlo(robust)?;
        let nominal = std::sync::Arc::new(nominal);
        let mut runs = Vec::with_capacity(robust.draws);
        for draw in 0..robust.draws {
            let (perturbed, _) = spec
                .perturb(table, draw as u64)
                .map_err(|e| e.within("montecarlo"))?;
            let plant = RunConfig::from_table(perturbed, &self.base_dir)?;
            runs.push(EvalRun {
                plant,
                nominal: Some(std::sync::Arc::clone(&nominal)),
            });
        }
        Ok(runs)
    }

    /// The `[montecarlo]` table a robust tuning needs, with N within its runs.
    fn checked_montecarlo(&self, robust: &Robust) -> Result<&MonteCarloSpec, TuneError> {
        let invalid = |reason: String| TuneError::InvalidOption {
            option: "montecarlo",
            reason,
        };
        let spec = self.montecarlo.as_ref().ok_or_else(|| {
            invalid(format!(
                "{} has no [montecarlo] table; robust tuning needs an experiment file with one \
                 (see SPEC §10)",
                self.source
                    .as_ref()
                    .map_or("the config".to_string(), |p| p.display().to_string())
            ))
        })?;
        if robust.draws == 0 || robust.draws as u64 > spec.runs {
            return Err(invalid(format!(
                "the number of draws must be in 1..={} (the [montecarlo] runs), got {}",
                spec.runs, robust.draws
            )));
        }
        Ok(spec)
    }
}

/// Which controller of an experiment is the template whose systems are tuned.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Template {
    /// The first controller with a fuzzy scheduler, else the first controller (made fuzzy).
    #[default]
    Default,
    /// The controller of this name.
    Named(String),
    /// The first fuzzy controller whose own systems are exactly these (the paper's `alpha`
    /// controller for `alpha`, `alphaGamma` for `both`), else [`Template::Default`].
    WithSystems(System),
}

/// The systems a `[controller]` table names (`alpha_fis`/`alpha_table`, `gamma_*`).
fn systems_named(t: &toml::Table) -> Option<System> {
    let s = t.get("scheduler")?.as_table()?;
    if s.get("type").and_then(toml::Value::as_str) != Some("fuzzy") {
        return None;
    }
    let has =
        |g: &str| s.contains_key(&format!("{g}_fis")) || s.contains_key(&format!("{g}_table"));
    match (has("alpha"), has("gamma")) {
        (true, true) => Some(System::Both),
        (true, false) => Some(System::Alpha),
        (false, true) => Some(System::Gamma),
        (false, false) => None,
    }
}

/// The controller type whose scheduler tuning tunes.
const SLIDING_MODE: &str = "sliding_mode";

/// The `type` of a `[controller]` table.
fn law_of(t: &toml::Table) -> Option<&str> {
    t.get("type").and_then(toml::Value::as_str)
}

/// The template controller of an experiment (see [`Template`]): its name, its table and,
/// when it was chosen among several without a name, why it.
fn template_controller(
    exp: &Experiment,
    scenario: &str,
    template: &Template,
) -> Result<(String, toml::Table, Option<String>), TuneError> {
    let is_fuzzy = |t: &toml::Table| {
        t.get("scheduler")
            .and_then(|s| s.get("type"))
            .and_then(toml::Value::as_str)
            == Some("fuzzy")
    };
    let controllers: Vec<(String, toml::Table)> = exp
        .runs
        .iter()
        .filter(|r| r.scenario == scenario)
        .filter_map(|r| {
            Some((
                r.controller.clone(),
                r.table().get("controller")?.as_table()?.clone(),
            ))
        })
        .collect();
    let names: Vec<&str> = controllers.iter().map(|(n, _)| n.as_str()).collect();
    let several = controllers.len() > 1;
    let because = |name: &str, what: &str| {
        several.then(|| {
            format!(
                "tuning the systems of `{name}`, the first controller {what} of {} \
                 (--controller NAME picks another)",
                names.join(", ")
            )
        })
    };
    let default = || {
        if let Some((n, t)) = controllers.iter().find(|(_, t)| is_fuzzy(t)) {
            return Ok((n, t, because(n, "with fuzzy systems")));
        }
        if let Some((n, t)) = controllers
            .iter()
            .find(|(_, t)| law_of(t) == Some(SLIDING_MODE))
        {
            let what = format!("with a `{SLIDING_MODE}` law (none has fuzzy systems)");
            return Ok((n, t, because(n, &what)));
        }
        if controllers.is_empty() {
            return Err(TuneError::from(ConfigError::new(
                "controllers",
                "no controller table",
            )));
        }
        let listed: Vec<String> = controllers
            .iter()
            .map(|(n, t)| format!("{n} (`{}`)", law_of(t).unwrap_or("untyped")))
            .collect();
        Err(TuneError::NothingToTune {
            reason: format!(
                "no controller of the config has fuzzy systems or a `{SLIDING_MODE}` law: {}; \
                 tuning tunes the α and Γ systems of a `{SLIDING_MODE}` controller's scheduler",
                listed.join(", ")
            ),
        })
    };
    let (name, table, choice) = match template {
        Template::Named(name) => {
            let (n, t) = controllers.iter().find(|(n, _)| n == name).ok_or_else(|| {
                TuneError::InvalidOption {
                    option: "controller",
                    reason: format!(
                        "no controller `{name}`; known: {}",
                        exp.controllers.join(", ")
                    ),
                }
            })?;
            (n, t, None)
        }
        Template::WithSystems(system) => match controllers
            .iter()
            .find(|(_, t)| systems_named(t) == Some(*system))
        {
            Some((n, t)) => {
                let what = format!("whose fuzzy systems are {}", system.name());
                (n, t, because(n, &what))
            }
            None => default()?,
        },
        Template::Default => default()?,
    };
    Ok((name.clone(), table.clone(), choice))
}

/// The typed `[controller]` template of tuning: a `sliding_mode` controller.
fn typed_template(controller: &toml::Table) -> Result<SlidingModeConfig, TuneError> {
    let mut table = controller.clone();
    // `[controller.safety]` belongs to no controller type: the run configs keep it.
    table.remove(stewart_config::safety::SAFETY_KEY);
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

/// Where a tuning starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum StartPoint {
    /// The config's own systems (files or tables); a gain without one starts all-M.
    #[default]
    Config,
    /// The paper's tables (Table 2 for α, Table 1 for Γ).
    Paper,
    /// Every consequent M: the fixed SMC (α = 5, Γ = 50).
    AllMedium,
    /// Every consequent VB: a fixed gain near the top of the output range (the centroid of
    /// the VB set cut at the range end: α = 25/3 ≈ 8.33, Γ = 260/3 ≈ 86.7 for the defaults).
    AllVeryBig,
}

impl StartPoint {
    /// The spelling used on the command line: `config`, `paper`, `all-m` or `all-vb`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Config => "config",
            Self::Paper => "paper",
            Self::AllMedium => "all-m",
            Self::AllVeryBig => "all-vb",
        }
    }

    /// The 5×5 table this start puts on `gain`'s system (`None` for the config's own).
    fn table(self, gain: Gain) -> Option<RuleTable> {
        match (self, gain) {
            (Self::Config, _) => None,
            (Self::Paper, Gain::Alpha) => Some(paper::ALPHA_TABLE),
            (Self::Paper, Gain::Gamma) => Some(paper::GAMMA_TABLE),
            (Self::AllMedium, _) => Some(paper::ALL_MEDIUM),
            (Self::AllVeryBig, _) => Some([[5; 5]; 5]),
        }
    }

    /// The 5×5 start tables of the systems `system` tunes (`None` for the config's own).
    pub fn tables(self, system: System) -> RuleTables {
        RuleTables {
            alpha: system
                .has_alpha()
                .then(|| self.table(Gain::Alpha))
                .flatten(),
            gamma: system
                .has_gamma()
                .then(|| self.table(Gain::Gamma))
                .flatten(),
        }
    }
}

impl std::str::FromStr for StartPoint {
    type Err = TuneError;

    /// Parses `config`, `paper`, `all-m` or `all-vb`, case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "config" | "own" => Ok(Self::Config),
            "paper" => Ok(Self::Paper),
            "all-m" | "all-medium" => Ok(Self::AllMedium),
            "all-vb" | "all-very-big" => Ok(Self::AllVeryBig),
            _ => Err(TuneError::InvalidOption {
                option: "start",
                reason: format!("unknown start `{s}`; known: config, paper, all-m, all-vb"),
            }),
        }
    }
}

/// The statistic of J over a scenario's Monte Carlo draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Statistic {
    /// The arithmetic mean.
    #[default]
    Mean,
    /// The 95th percentile by nearest rank: the ⌈0.95·N⌉-th smallest J (of 20 draws the
    /// 19th, so one failed draw does not make it infinite).
    P95,
    /// The largest J.
    Max,
}

impl Statistic {
    /// The spelling used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::P95 => "p95",
            Self::Max => "max",
        }
    }

    /// The statistic of `values` (reordered); NaN-free input expected (+∞ allowed).
    pub fn of(self, values: &mut [f64]) -> f64 {
        let n = values.len();
        if n == 0 {
            return f64::INFINITY;
        }
        match self {
            Self::Mean => values.iter().sum::<f64>() / n as f64,
            Self::Max => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Self::P95 => {
                values.sort_by(f64::total_cmp);
                // ⌈0.95·n⌉ in integers: (95n + 99) / 100.
                let rank = (95 * n).div_ceil(100).max(1);
                values[rank - 1]
            }
        }
    }

    /// A bound on one draw's J above which the statistic of `n` draws (all J ≥ 0) exceeds
    /// `remaining`: n·remaining for the mean, remaining for the max, none for the p95.
    fn draw_bound(self, remaining: f64, n: usize) -> f64 {
        match self {
            Self::Mean => remaining * n as f64,
            Self::Max => remaining,
            Self::P95 if n == 1 => remaining,
            Self::P95 => f64::INFINITY,
        }
    }
}

impl std::str::FromStr for Statistic {
    type Err = TuneError;

    /// Parses `mean`, `p95` or `max`, case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "mean" => Ok(Self::Mean),
            "p95" => Ok(Self::P95),
            "max" => Ok(Self::Max),
            _ => Err(TuneError::InvalidOption {
                option: "statistic",
                reason: format!("unknown statistic `{s}`; known: mean, p95, max"),
            }),
        }
    }
}

/// Robust tuning: the cost over the first `draws` Monte Carlo draws of each scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Robust {
    /// Number of draws (the first ones of `[montecarlo]`), in 1..=runs.
    pub draws: usize,
    /// The statistic of J over them.
    pub statistic: Statistic,
}

/// Options of one tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// The systems whose consequents are tuned.
    pub system: System,
    /// The scenarios J sums over.
    pub scenario: ScenarioChoice,
    /// Where the search starts.
    pub start: StartPoint,
    /// Also tune the upper end of each tuned system's output range.
    pub ranges: bool,
    /// Robust tuning over Monte Carlo draws (`None`: one nominal run per scenario).
    pub montecarlo: Option<Robust>,
    /// J of a failed run, ≥ 0; +∞ (the default) rejects any candidate with a failed run.
    pub failure_cost: f64,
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
    /// Defaults: start from the config's own systems, the config's first scenario (tune on
    /// one, check on the others), no ranges, no Monte Carlo, failure cost +∞,
    /// [`DEFAULT_MAX_EVALUATIONS`], opportunistic polling, early abort on.
    pub fn new(system: System) -> Self {
        Self {
            system,
            scenario: ScenarioChoice::First,
            start: StartPoint::Config,
            ranges: false,
            montecarlo: None,
            failure_cost: f64::INFINITY,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            max_time: None,
            polling: Polling::Opportunistic,
            early_abort: true,
        }
    }

    /// A wall-time budget of `seconds` for [`TuneOptions::max_time`]: finite, > 0 and at
    /// most [`stewart_config::input::MAX_SECONDS`], else an error naming `max_time`.
    pub fn max_time_from_seconds(seconds: f64) -> Result<Duration, TuneError> {
        let invalid = |reason: String| TuneError::InvalidOption {
            option: "max_time",
            reason,
        };
        if seconds.is_nan() || seconds <= 0.0 {
            return Err(invalid(format!("must be finite and > 0, got {seconds:?}")));
        }
        stewart_config::input::seconds(seconds, "max_time").map_err(|e| invalid(e.message))
    }
}

/// J of the start and the tuned systems in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioCost {
    /// Scenario name.
    pub scenario: String,
    /// Whether the tuning cost included this scenario (false = validation).
    pub tuned_on: bool,
    /// J of the start systems (the statistic over the draws under Monte Carlo).
    pub start_cost: f64,
    /// J of the tuned systems.
    pub tuned_cost: f64,
}

/// A tuned output range: start and tuned `[lo, top]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeOutcome {
    /// `alpha` or `gamma`.
    pub system: &'static str,
    /// The start range.
    pub start: [f64; 2],
    /// The tuned range.
    pub tuned: [f64; 2],
    /// The bounds of the top.
    pub top_bounds: [f64; 2],
}

/// The outcome of [`tune`].
#[derive(Debug, Clone)]
pub struct TuneOutcome {
    /// The options used.
    pub options: TuneOptions,
    /// The config file, if one was read.
    pub config: Option<PathBuf>,
    /// The template controller's name.
    pub controller: String,
    /// The scenarios the tuning cost summed over.
    pub scenarios: Vec<String>,
    /// `[simulation] duration` of the runs, s.
    pub duration: f64,
    /// The `[metrics]` of the runs (weights, scales) as JSON.
    pub metrics: serde_json::Value,
    /// The `[montecarlo]` seed of a robust tuning.
    pub seed: Option<u64>,
    /// The start tables of the paper-shaped 5×5 systems (`None` for other shapes).
    pub start_tables: RuleTables,
    /// The tuned tables of the paper-shaped 5×5 systems (`None` for other shapes).
    pub tuned_tables: RuleTables,
    /// The start systems (α, Γ); `None` where not tuned.
    pub start_systems: (Option<Fis>, Option<Fis>),
    /// The tuned systems (α, Γ) as the runtime builds them; `None` where not tuned.
    pub tuned_systems: (Option<Fis>, Option<Fis>),
    /// The tuned output ranges (empty without ranges).
    pub ranges: Vec<RangeOutcome>,
    /// The optimiser's result (best point, cost, history, stop reason, time).
    pub result: SearchResult,
    /// J of the start point (iteration 0).
    pub start_cost: f64,
    /// J of start and tuned systems in every scenario of the config (empty after a halt:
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
    tune_with(setup, options, observer, None)
}

/// [`tune`] with the runs made by `runner` (module `remote`): the same search, point for
/// point, and the same outcome, except that `max_time` is checked between batches only. A
/// runner's error ends the tuning with [`TuneError::Runner`].
pub fn tune_with(
    setup: &TuneSetup,
    options: &TuneOptions,
    observer: &mut dyn FnMut(&IterationRecord),
    runner: Option<&dyn DrawRunner>,
) -> Result<TuneOutcome, TuneError> {
    if options.max_evaluations == 0 {
        return Err(TuneError::InvalidOption {
            option: "max_evaluations",
            reason: "must be at least 1".into(),
        });
    }
    let mut objective = setup.objective_for(options)?;
    // A budget too large for the clock is no budget.
    objective.set_deadline(options.max_time.and_then(|t| Instant::now().checked_add(t)));
    let objective = objective;
    let (result, halt) = search(&objective, options, observer, runner)?;
    let start_cost = result.history.first().map_or(f64::NAN, |r| r.best_cost);
    if !start_cost.is_finite() && halt.is_none() {
        return Err(TuneError::Run {
            scenario: objective.scenario_names().join("+"),
            reason: format!(
                "the start systems ({}) have no finite cost",
                options.start.name()
            ),
        });
    }
    let problem = objective.problem();
    let x0 = problem.start();
    let per_scenario = if halt.is_none() {
        let all = TuneOptions {
            scenario: ScenarioChoice::All,
            ..options.clone()
        };
        let everywhere = setup.objective_for(&all)?;
        let tuned_on = objective.scenario_names();
        let (start, tuned) = match runner {
            None => (
                everywhere.scenario_costs(&x0)?,
                everywhere.scenario_costs(&result.best_x)?,
            ),
            Some(r) => (
                everywhere.scenario_costs_with(&x0, r)?,
                everywhere.scenario_costs_with(&result.best_x, r)?,
            ),
        };
        everywhere
            .scenario_names()
            .iter()
            .zip(start.iter().zip(&tuned))
            .map(|(name, (&start_cost, &tuned_cost))| ScenarioCost {
                scenario: (*name).to_string(),
                tuned_on: tuned_on.contains(name),
                start_cost,
                tuned_cost,
            })
            .collect()
    } else {
        Vec::new()
    };
    let cfg = objective.run_config(0);
    Ok(TuneOutcome {
        config: setup.source.clone(),
        controller: setup.controller_name.clone(),
        scenarios: objective
            .scenario_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        duration: cfg.simulation.duration,
        metrics: serde_json::to_value(&cfg.metrics).unwrap_or(serde_json::Value::Null),
        seed: options
            .montecarlo
            .and(setup.montecarlo.as_ref())
            .map(|m| m.seed),
        start_tables: tables_of(&objective, &problem.decode(&x0)?),
        tuned_tables: tables_of(&objective, &problem.decode(&result.best_x)?),
        start_systems: by_gain(&objective, problem.decode(&x0)?),
        tuned_systems: by_gain(&objective, problem.decode(&result.best_x)?),
        ranges: ranges_of(&objective, &x0, &result.best_x)?,
        options: options.clone(),
        result,
        start_cost,
        per_scenario,
        halt,
    })
}

/// Runs the pattern search on `objective`, with the early abort and the halts.
fn search(
    objective: &ClosedLoopObjective,
    options: &TuneOptions,
    observer: &mut dyn FnMut(&IterationRecord),
    runner: Option<&dyn DrawRunner>,
) -> Result<(SearchResult, Option<Halt>), TuneError> {
    let problem = objective.problem();
    let x0 = problem.start();
    let mut search_options = problem.search_options();
    search_options.max_evaluations = options.max_evaluations;
    search_options.max_time = options.max_time;
    search_options.polling = options.polling;
    search_options.batch_size = DEFAULT_BATCH_SIZE;
    let search = PatternSearch::new(search_options)?;
    let mut watch = SearchWatch {
        objective,
        early_abort: options.early_abort,
        observer,
    };
    let mut result = match runner {
        None => search.optimize(&|x: &[i64]| objective.cost(x), &x0, &mut watch)?,
        Some(runner) => {
            let failure = RefCell::new(None);
            let batch = |points: &[Vec<i64>]| objective.batch_costs(points, runner, &failure);
            let result = Executor::new(search.budget())
                .observe(&mut watch)
                .run_with(&search, Evaluator::Batch(&batch), &x0)?;
            if let Some(e) = failure.into_inner() {
                return Err(TuneError::Runner(e));
            }
            result
        }
    };
    let halt = objective.halt();
    if halt.is_some() {
        uncount_skipped(&mut result, objective.skipped_evaluations());
    }
    Ok((result, halt))
}

/// The observer of the search: it moves the early-abort threshold, shows each record to the
/// caller's observer, and stops the search once the objective has halted (the iteration
/// under way is the last one).
struct SearchWatch<'a> {
    objective: &'a ClosedLoopObjective,
    early_abort: bool,
    observer: &'a mut dyn FnMut(&IterationRecord),
}

impl Observe for SearchWatch<'_> {
    fn observe(&mut self, record: &IterationRecord) -> Control {
        let halt = self.objective.halt();
        // The incumbent only changes between polls: the threshold of the next poll.
        if self.early_abort {
            self.objective.set_abort_threshold(record.best_cost);
        }
        (self.observer)(record);
        match halt {
            None => Control::Continue,
            Some(Halt::OutOfTime) => Control::Stop(StopReason::MaxTime),
            Some(Halt::Signal(_)) => Control::Stop(StopReason::Interrupted),
        }
    }
}

/// The systems of a decoded vector by gain.
fn by_gain(objective: &ClosedLoopObjective, systems: Vec<Fis>) -> (Option<Fis>, Option<Fis>) {
    let mut out = (None, None);
    for (gain, fis) in objective.gain_names().into_iter().zip(systems) {
        match gain {
            "alpha" => out.0 = Some(fis),
            _ => out.1 = Some(fis),
        }
    }
    out
}

/// The 5×5 tables of the paper-shaped systems among `systems`.
fn tables_of(objective: &ClosedLoopObjective, systems: &[Fis]) -> RuleTables {
    let mut t = RuleTables {
        alpha: None,
        gamma: None,
    };
    for (gain, fis) in objective.gain_names().into_iter().zip(systems) {
        match gain {
            "alpha" => t.alpha = paper::rule_table(fis),
            _ => t.gamma = paper::rule_table(fis),
        }
    }
    t
}

/// Start and tuned output ranges, when ranges are tuned.
fn ranges_of(
    objective: &ClosedLoopObjective,
    x0: &[i64],
    best: &[i64],
) -> Result<Vec<RangeOutcome>, TuneError> {
    let problem = objective.problem();
    if problem.dimension() == problem.rule_variables() {
        return Ok(Vec::new());
    }
    let (start, tuned) = (problem.ranges(x0)?, problem.ranges(best)?);
    Ok(objective
        .gain_names()
        .into_iter()
        .zip(start.iter().zip(&tuned))
        .map(|(system, (s, t))| {
            let b = if system == "alpha" {
                ALPHA_TOP_BOUNDS
            } else {
                GAMMA_TOP_BOUNDS
            };
            RangeOutcome {
                system,
                start: [s.0, s.1],
                tuned: [t.0, t.1],
                top_bounds: [b.lower, b.upper],
            }
        })
        .collect())
}

/// After a halt, the evaluations asked for in the last iteration were skipped (they cost +∞
/// and did not run): count only the evaluations that ran.
fn uncount_skipped(result: &mut SearchResult, skipped: usize) {
    result.evaluations = result.evaluations.saturating_sub(skipped);
    if let Some(last) = result.history.last_mut() {
        last.evaluations = last.evaluations.min(result.evaluations);
    }
}

#[cfg(test)]
mod tests {
    use super::Statistic;

    #[test]
    fn statistics_of_the_draws() {
        // 20 draws 1..=20 in a scrambled order; one failed (+∞) in place of 20.
        let mut js: Vec<f64> = (0..20).map(|k| f64::from((k * 7) % 20 + 1)).collect();
        assert_eq!(Statistic::Mean.of(&mut js.clone()), 10.5);
        assert_eq!(Statistic::Max.of(&mut js.clone()), 20.0);
        // Nearest rank: ⌈0.95·20⌉ = 19th smallest.
        assert_eq!(Statistic::P95.of(&mut js.clone()), 19.0);
        let failed = js.iter().position(|&j| j == 20.0).unwrap();
        js[failed] = f64::INFINITY;
        assert_eq!(Statistic::P95.of(&mut js.clone()), 19.0);
        assert_eq!(Statistic::Mean.of(&mut js.clone()), f64::INFINITY);
        assert_eq!(Statistic::P95.of(&mut [4.0]), 4.0);
        // ⌈0.95·21⌉ = 20th of 21.
        let mut more: Vec<f64> = (1..=21).map(f64::from).collect();
        assert_eq!(Statistic::P95.of(&mut more), 20.0);
        assert!("median".parse::<Statistic>().is_err());
        assert_eq!("P95".parse::<Statistic>().unwrap(), Statistic::P95);
    }
}
