//! Experiments: a matrix of scenarios × controllers derived from one file, run in parallel.
//!
//! An experiment file holds the shared tables of a run config (`[simulation]`, `[plant]`,
//! `[reference]`, `[runtime]`, `[metrics]`), a list of `[[scenario]]` (a name and its
//! `disturbance` list) and a list of `[[controllers]]` (a name and a `controller` table).
//! Each pair becomes an ordinary run config, written next to its log, so any single run can
//! be repeated with `stewart simulate`.
//!
//! A `[montecarlo]` table (SPEC §10, [`crate::montecarlo`]) turns every run into a series of
//! draws; its key paths are checked against every run table when the file is read.

use crate::montecarlo::MonteCarloSpec;
use crate::{ConfigError, RuntimeError};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use stewart_config::component::{from_table, parse_toml};
use stewart_config::config::RunConfig;
use stewart_sim::run_dir::CONFIG;

/// The bundled paper experiment of SPEC §4 (also at `configs/paper-experiment.toml`).
pub const PAPER_EXPERIMENT: &str = include_str!("../../../configs/paper-experiment.toml");

/// Tables of a run config that an experiment shares between all its runs.
const SHARED: [&str; 7] = [
    "simulation",
    "plant",
    "reference",
    "runtime",
    "metrics",
    "log",
    "sensor",
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    disturbance: Vec<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerEntry {
    name: String,
    controller: toml::Table,
}

/// One run of an experiment: its names and its complete config.
#[derive(Debug)]
pub struct RunSpec {
    /// Scenario name (folder).
    pub scenario: String,
    /// Controller name (folder).
    pub controller: String,
    /// The parsed, validated config.
    pub config: RunConfig,
}

impl RunSpec {
    /// The run's config as a TOML table (written to `config.toml` beside the log).
    pub fn table(&self) -> &toml::Table {
        self.config.table()
    }
}

/// A parsed experiment: its runs in file order, scenarios outer, controllers inner.
#[derive(Debug)]
pub struct Experiment {
    /// Scenario names in file order.
    pub scenarios: Vec<String>,
    /// Controller names in file order.
    pub controllers: Vec<String>,
    /// All runs.
    pub runs: Vec<RunSpec>,
    /// The `[montecarlo]` table, if the file has one.
    montecarlo: Option<MonteCarloSpec>,
    /// The folder relative paths resolve against (the file's, its `[paths] base`, or
    /// `--base`).
    pub base_dir: PathBuf,
}

impl Experiment {
    /// Reads an experiment file; relative paths resolve against its folder, or against its
    /// `[paths] base` ([`stewart_config::config::take_paths_base`]).
    pub fn load(path: &Path) -> Result<Experiment, ConfigError> {
        Self::load_with_base(path, None)
    }

    /// [`Self::load`], with relative paths resolved against `base` if one is given
    /// (`stewart experiment --base DIR`: the file's folder and its `[paths] base` are then
    /// not used).
    pub fn load_with_base(path: &Path, base: Option<&Path>) -> Result<Experiment, ConfigError> {
        let text = stewart_config::input::read_text(path, "experiment")?;
        let Some(base) = base else {
            return Self::from_toml_str(&text, path.parent().unwrap_or(Path::new(".")));
        };
        if !base.is_dir() {
            return Err(ConfigError::new(
                "--base",
                format!("folder not found: {}", base.display()),
            ));
        }
        let mut table = parse_toml(&text)?;
        table.remove("paths");
        Self::from_table(table, base)
    }

    /// The bundled paper experiment.
    pub fn paper() -> Experiment {
        Self::from_toml_str(PAPER_EXPERIMENT, Path::new("configs"))
            .expect("the bundled paper experiment is valid (tested)")
    }

    /// Parses experiment text.
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Experiment, ConfigError> {
        let mut table = parse_toml(text)?;
        let base = stewart_config::config::take_paths_base(&mut table, base_dir)?;
        Self::from_table(table, &base)
    }

    /// From a parsed experiment without `[paths]`, its relative paths against `base_dir`.
    fn from_table(mut table: toml::Table, base_dir: &Path) -> Result<Experiment, ConfigError> {
        let montecarlo = MonteCarloSpec::from_table(&table)?;
        table.remove("montecarlo");
        let scenarios = match table.remove("scenario") {
            Some(v) => from_array::<ScenarioFile>(v, "scenario")?,
            None => {
                return Err(ConfigError::new(
                    "scenario",
                    "missing: add [[scenario]] tables",
                ));
            }
        };
        let controllers = match table.remove("controllers") {
            Some(v) => from_array::<ControllerEntry>(v, "controllers")?,
            None => {
                return Err(ConfigError::new(
                    "controllers",
                    "missing: add [[controllers]] tables",
                ));
            }
        };
        if let Some(key) = table.keys().find(|k| !SHARED.contains(&k.as_str())) {
            return Err(ConfigError::new(
                key.clone(),
                format!(
                    "unknown key; an experiment has {}, [[scenario]], [[controllers]], [montecarlo] and [paths]",
                    SHARED.join(", ")
                ),
            ));
        }
        check_names(scenarios.iter().map(|s| s.name.as_str()), "scenario")?;
        check_names(controllers.iter().map(|c| c.name.as_str()), "controllers")?;
        let mut runs = Vec::new();
        for (si, s) in scenarios.iter().enumerate() {
            for (ci, c) in controllers.iter().enumerate() {
                let mut run = table.clone();
                run.insert(
                    "disturbance".into(),
                    toml::Value::Array(
                        s.disturbance
                            .iter()
                            .cloned()
                            .map(toml::Value::Table)
                            .collect(),
                    ),
                );
                run.insert(
                    "controller".into(),
                    toml::Value::Table(c.controller.clone()),
                );
                let config = RunConfig::from_table(run.clone(), base_dir).map_err(|e| {
                    let path = match e.path.split_once('.') {
                        Some(("controller", rest)) => {
                            format!("controllers[{ci}].controller.{rest}")
                        }
                        None if e.path == "controller" => format!("controllers[{ci}].controller"),
                        _ if e.path.starts_with("disturbance") => {
                            format!("scenario[{si}].{}", e.path)
                        }
                        _ => e.path.clone(),
                    };
                    ConfigError::new(path, e.message)
                })?;
                if let Some(mc) = &montecarlo {
                    mc.check(&run, Some(base_dir)).map_err(|e| {
                        ConfigError::new(
                            e.path,
                            format!(
                                "(scenario `{}`, controller `{}`) {}",
                                s.name, c.name, e.message
                            ),
                        )
                    })?;
                }
                runs.push(RunSpec {
                    scenario: s.name.clone(),
                    controller: c.name.clone(),
                    config,
                });
            }
        }
        Ok(Experiment {
            base_dir: base_dir.to_path_buf(),
            scenarios: scenarios.into_iter().map(|s| s.name).collect(),
            controllers: controllers.into_iter().map(|c| c.name).collect(),
            runs,
            montecarlo,
        })
    }

    /// The `[montecarlo]` table, if the file has one.
    pub fn montecarlo(&self) -> Option<&MonteCarloSpec> {
        self.montecarlo.as_ref()
    }

    /// A stable hash of everything the experiment's results depend on (FNV-1a, the hash of
    /// [`RunConfig::hash`]): every run's scenario and controller names and its config's hash
    /// (the canonical config and the bytes of the `.fis` and model files it names), in run
    /// order, and the draws of `[montecarlo]` ([`MonteCarloSpec::canonical`]). Overrides
    /// (`--runs`, `--seed`, `--duration`, `--scenario`) are in it; the file's own path and
    /// the output folder are not.
    pub fn hash(&self) -> u64 {
        let mut text = String::new();
        for run in &self.runs {
            text.push_str(&format!(
                "run {:?} {:?} {:016x}\n",
                run.scenario,
                run.controller,
                run.config.hash()
            ));
        }
        if let Some(mc) = &self.montecarlo {
            text.push_str("montecarlo\n");
            text.push_str(&mc.canonical());
        }
        stewart_config::config::fnv1a(text.as_bytes())
    }

    /// The runs of one scenario, in controller order (each with its unperturbed run table
    /// and config, the input of [`MonteCarloSpec::perturb`] and the nominal model of
    /// [`stewart_sim::sim::Run::with_nominal`]).
    pub fn scenario_runs<'a>(&'a self, scenario: &'a str) -> impl Iterator<Item = &'a RunSpec> {
        self.runs.iter().filter(move |r| r.scenario == scenario)
    }

    /// Overrides `[montecarlo] runs` (`--runs`); an error without `[montecarlo]` or out of range.
    pub fn set_montecarlo_runs(&mut self, runs: u64) -> Result<(), ConfigError> {
        MonteCarloSpec::check_runs(runs, "--runs")?;
        self.montecarlo_mut("--runs")?.runs = runs;
        Ok(())
    }

    /// Overrides `[montecarlo] seed` (`--seed`); an error without `[montecarlo]`.
    pub fn set_montecarlo_seed(&mut self, seed: u64) -> Result<(), ConfigError> {
        // As in the file (SPEC §10): a TOML integer, so at most i64::MAX.
        if seed > i64::MAX as u64 {
            return Err(ConfigError::new(
                "--seed",
                format!(
                    "must be in 0..={} (the range of `[montecarlo] seed`, a TOML integer), got {seed}",
                    i64::MAX
                ),
            ));
        }
        self.montecarlo_mut("--seed")?.seed = seed;
        Ok(())
    }

    fn montecarlo_mut(&mut self, flag: &str) -> Result<&mut MonteCarloSpec, ConfigError> {
        self.montecarlo.as_mut().ok_or_else(|| {
            ConfigError::new(
                flag,
                "the experiment has no [montecarlo] table (add one with runs, seed and [[montecarlo.vary]])",
            )
        })
    }

    /// Keeps only the named scenarios (all if `names` is empty).
    pub fn retain_scenarios(&mut self, names: &[String]) -> Result<(), ConfigError> {
        if names.is_empty() {
            return Ok(());
        }
        for n in names {
            if !self.scenarios.contains(n) {
                return Err(ConfigError::new(
                    "scenario",
                    format!("no scenario `{n}`; known: {}", self.scenarios.join(", ")),
                ));
            }
        }
        self.scenarios.retain(|s| names.contains(s));
        self.runs.retain(|r| names.contains(&r.scenario));
        Ok(())
    }

    /// Keeps only the controllers `names` (all if empty), in file order; an unknown name is an
    /// error that lists the known ones (`--controller`).
    pub fn retain_controllers(&mut self, names: &[String]) -> Result<(), ConfigError> {
        if names.is_empty() {
            return Ok(());
        }
        for n in names {
            if !self.controllers.contains(n) {
                return Err(ConfigError::new(
                    "controllers",
                    format!(
                        "no controller `{n}`; known: {}",
                        self.controllers.join(", ")
                    ),
                ));
            }
        }
        self.controllers.retain(|c| names.contains(c));
        self.runs.retain(|r| names.contains(&r.controller));
        Ok(())
    }

    /// Overrides `[simulation] duration` of every run (e.g. a short smoke run).
    pub fn set_duration(&mut self, duration: f64) -> Result<(), ConfigError> {
        for run in &mut self.runs {
            let mut table = run.table().clone();
            if let Some(toml::Value::Table(sim)) = table.get_mut("simulation") {
                sim.insert("duration".into(), toml::Value::Float(duration));
            }
            run.config = RunConfig::from_table(table, &run.config.base_dir)?;
        }
        Ok(())
    }

    /// The folder of one run below an output folder: `DIR/<scenario>/<controller>`.
    pub fn run_dir(out: &Path, run: &RunSpec) -> PathBuf {
        out.join(&run.scenario).join(&run.controller)
    }
}

fn from_array<T: serde::de::DeserializeOwned>(
    v: toml::Value,
    key: &str,
) -> Result<Vec<T>, ConfigError> {
    let toml::Value::Array(items) = v else {
        return Err(ConfigError::new(key, "must be an array of tables"));
    };
    items
        .into_iter()
        .enumerate()
        .map(|(i, item)| match item {
            toml::Value::Table(t) => from_table::<T>(t).map_err(|e| {
                if e.path == "config" {
                    ConfigError::new(format!("{key}[{i}]"), e.message)
                } else {
                    e.within(&format!("{key}[{i}]"))
                }
            }),
            _ => Err(ConfigError::new(format!("{key}[{i}]"), "must be a table")),
        })
        .collect()
}

fn check_names<'a>(names: impl Iterator<Item = &'a str>, key: &str) -> Result<(), ConfigError> {
    let mut seen = std::collections::BTreeSet::new();
    for (i, n) in names.enumerate() {
        if let Err(m) = stewart_config::names::check_name(n) {
            return Err(ConfigError::new(
                format!("{key}[{i}].name"),
                format!("{m} (it names a folder)"),
            ));
        }
        if !seen.insert(n.to_string()) {
            return Err(ConfigError::new(
                format!("{key}[{i}].name"),
                format!("`{n}` appears twice"),
            ));
        }
    }
    Ok(())
}

/// Rewrites relative `*_fis` paths to absolute ones, so the table works from any folder.
fn absolute_fis_paths(value: &mut toml::Value, base_dir: &Path) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t.iter_mut() {
                match v {
                    // `*_fis` and `from` (a nominal-model or geometry file) name files.
                    toml::Value::String(s)
                        if (k.ends_with("_fis") || k == "from") && Path::new(s).is_relative() =>
                    {
                        if let Ok(abs) = std::path::absolute(base_dir.join(&*s)) {
                            *s = abs.display().to_string();
                        }
                    }
                    _ => absolute_fis_paths(v, base_dir),
                }
            }
        }
        toml::Value::Array(items) => items
            .iter_mut()
            .for_each(|v| absolute_fis_paths(v, base_dir)),
        _ => {}
    }
}

/// Writes a run's config beside its log, so `stewart simulate --config` repeats it
/// (relative `.fis` paths are made absolute).
pub fn write_run_config(dir: &Path, run: &RunSpec) -> Result<(), RuntimeError> {
    write_config_table(dir, run.table(), &run.config.base_dir)
}

/// Writes a config table as `dir/config.toml`, with relative file paths (`*_fis`, `from`)
/// made absolute (against `base_dir`), so the run repeats from anywhere.
pub fn write_config_table(
    dir: &Path,
    table: &toml::Table,
    base_dir: &Path,
) -> Result<(), RuntimeError> {
    let path = dir.join(CONFIG);
    let mut table = toml::Value::Table(table.clone());
    absolute_fis_paths(&mut table, base_dir);
    let text = toml::to_string(&table)
        .map_err(|e| RuntimeError::Other(format!("cannot serialise the run config: {e}")))?;
    std::fs::write(&path, text).map_err(|e| RuntimeError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An experiment of one scenario and a fuzzy controller whose `.fis` files are
    /// `fis/alpha.fis` and `fis/gamma.fis` beside it, with a `[montecarlo]` table.
    fn text(mass: &str, low: &str, seed: u64, keep_logs: bool) -> String {
        format!(
            r#"
[simulation]
duration = 0.2
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = {mass}
inertia = [0.0025, 0.0025, 0.005]
com_offset = [0.0, 0.0, 0.0]
gravity = 9.81
force_limit = 100.0

[reference]
type = "paper"

[[scenario]]
name = "vertical"
disturbance = [{{ component = "fz", start = 0.05, end = 0.15, amplitude = 5.0 }}]

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fuzzy", alpha_fis = "fis/alpha.fis", gamma_fis = "fis/gamma.fis" }}

[montecarlo]
runs = 4
seed = {seed}
keep_logs = {keep_logs}
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = {low}
high = 1.15
relative = true
"#
        )
    }

    /// A folder with the paper's `.fis` files as `fis/alpha.fis` and `fis/gamma.fis`.
    fn folder() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let fis = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/fis");
        std::fs::create_dir(dir.path().join("fis")).unwrap();
        for (from, to) in [
            ("paper_alpha.fis", "alpha.fis"),
            ("paper_gamma.fis", "gamma.fis"),
        ] {
            std::fs::copy(fis.join(from), dir.path().join("fis").join(to)).unwrap();
        }
        dir
    }

    fn hash(text: &str, dir: &Path) -> u64 {
        Experiment::from_toml_str(text, dir).unwrap().hash()
    }

    #[test]
    fn the_hash_is_the_experiments_not_its_folders() {
        let (a, b) = (folder(), folder());
        let t = text("1.1324", "0.85", 1, false);
        assert_eq!(hash(&t, a.path()), hash(&t, b.path()));
        // keep_logs decides which logs are kept, not what the draws give.
        assert_eq!(
            hash(&t, a.path()),
            hash(&text("1.1324", "0.85", 1, true), a.path())
        );
    }

    #[test]
    fn the_hash_changes_with_every_key_that_changes_a_draw() {
        let dir = folder();
        let base = hash(&text("1.1324", "0.85", 1, false), dir.path());
        let changed = [
            ("plant.mass", text("1.1325", "0.85", 1, false)),
            ("a vary bound", text("1.1324", "0.86", 1, false)),
            ("the seed", text("1.1324", "0.85", 2, false)),
            (
                "runs",
                text("1.1324", "0.85", 1, false).replace("runs = 4", "runs = 5"),
            ),
            (
                "a scenario name",
                text("1.1324", "0.85", 1, false).replace("\"vertical\"", "\"up\""),
            ),
            (
                "a disturbance",
                text("1.1324", "0.85", 1, false).replace("amplitude = 5.0", "amplitude = 5.5"),
            ),
        ];
        for (what, t) in changed {
            assert_ne!(hash(&t, dir.path()), base, "{what}");
        }
        // The bytes of a .fis file the config names.
        let fis = dir.path().join("fis/alpha.fis");
        let original = std::fs::read_to_string(&fis).unwrap();
        std::fs::write(&fis, format!("{original}\n")).unwrap();
        assert_ne!(
            hash(&text("1.1324", "0.85", 1, false), dir.path()),
            base,
            "the .fis bytes"
        );
        std::fs::write(&fis, original).unwrap();
        // And the overrides of the command line.
        let t = text("1.1324", "0.85", 1, false);
        let mut exp = Experiment::from_toml_str(&t, dir.path()).unwrap();
        assert_eq!(exp.hash(), base);
        exp.set_duration(0.3).unwrap();
        assert_ne!(exp.hash(), base, "--duration");
        let mut exp = Experiment::from_toml_str(&t, dir.path()).unwrap();
        exp.set_montecarlo_seed(9).unwrap();
        assert_ne!(exp.hash(), base, "--seed");
        let mut exp = Experiment::from_toml_str(&t, dir.path()).unwrap();
        exp.set_montecarlo_runs(9).unwrap();
        assert_ne!(exp.hash(), base, "--runs");
    }
}
