//! `stewart.Config`: a run config (SPEC §8) as its TOML table, its folder and the parsed,
//! validated `RunConfig`.

use crate::errors::{ConfigError as PyConfigError, config_error};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use stewart_config::ConfigError;
use stewart_config::component::parse_toml;
use stewart_config::config::RunConfig;
use stewart_config::key_path;

/// A validated run config (SPEC §8).
///
/// Build one with `Config.load(path)` or `Config.from_toml(text, base_dir=None)`; derive
/// others with `with_values({...})`. Relative `.fis` paths resolve against `base_dir` (the
/// file's folder for `load`). Pickles as its TOML text and `base_dir`.
#[pyclass(module = "stewart", name = "Config", frozen)]
pub struct Config {
    pub table: toml::Table,
    pub base_dir: PathBuf,
    pub cfg: Arc<RunConfig>,
}

impl Config {
    /// Parses and validates a table.
    pub fn from_table(table: toml::Table, base_dir: &Path) -> Result<Config, ConfigError> {
        let cfg = RunConfig::from_table(table.clone(), base_dir)?;
        Ok(Config {
            table,
            base_dir: base_dir.to_path_buf(),
            cfg: Arc::new(cfg),
        })
    }

    /// The same config with `[simulation] duration` replaced (as `stewart simulate --duration`).
    pub fn with_duration(&self, duration: f64) -> Result<Config, ConfigError> {
        let mut table = self.table.clone();
        match table.get_mut("simulation") {
            Some(toml::Value::Table(sim)) => {
                sim.insert("duration".into(), toml::Value::Float(duration));
            }
            _ => return Err(ConfigError::new("simulation", "missing table [simulation]")),
        }
        Config::from_table(table, &self.base_dir)
    }

    fn text(&self) -> Result<String, ConfigError> {
        toml::to_string(&self.table)
            .map_err(|e| ConfigError::new("file", format!("cannot serialise: {e}")))
    }
}

/// Sets the number at `at` to `x` (an integer key takes only a whole number).
fn set_number(v: &mut toml::Value, at: &str, x: f64, given_int: bool) -> Result<(), String> {
    if !x.is_finite() {
        return Err(format!("`{at}`: {x} is not finite"));
    }
    match v {
        toml::Value::Float(f) => {
            *f = x;
            Ok(())
        }
        toml::Value::Integer(n) if x.fract() == 0.0 && x.abs() < 9e15 => {
            *n = x as i64;
            Ok(())
        }
        toml::Value::Integer(_) => Err(format!(
            "`{at}` is an integer; {x} is not a whole number{}",
            if given_int { "" } else { " (give an int)" }
        )),
        _ => Err(format!("`{at}` is not a number")),
    }
}

#[pymethods]
impl Config {
    /// Reads and validates a run config file (TOML, SPEC §8); relative paths resolve against
    /// its folder. Raises `stewart.ConfigError` (`key.path: message`) or `OSError`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Config> {
        let text = stewart_config::input::read_text(&path, "config").map_err(config_error)?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let table = parse_toml(&text).map_err(config_error)?;
        Config::from_table(table, &base).map_err(config_error)
    }

    /// Parses and validates config text; relative paths resolve against `base_dir`
    /// (default: the current folder).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Config> {
        let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let table = parse_toml(text).map_err(config_error)?;
        Config::from_table(table, &base).map_err(config_error)
    }

    /// A new config with numbers replaced: `{"plant.mass": 1.2, "plant.inertia[2]": 0.0045}`.
    ///
    /// Keys are the key paths of Monte Carlo's `vary` (`[i]` an element, `[*]` every
    /// element); values are absolute, in the key's unit. Raises `stewart.ConfigError` for a
    /// key that does not lead to a number (listing the numeric keys near it) or a value the
    /// config refuses.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Config> {
        let mut table = self.table.clone();
        for (k, v) in values.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyConfigError::new_err(format!("key {k}: a key path is a str")))?;
            let given_int = v.is_instance_of::<pyo3::types::PyInt>();
            let x: f64 = v
                .extract()
                .map_err(|_| PyConfigError::new_err(format!("{key}: {v} is not a number")))?;
            let segments =
                key_path::parse(&key).map_err(|m| PyConfigError::new_err(format!("{key}: {m}")))?;
            let mut set = |value: &mut toml::Value, at: &str| set_number(value, at, x, given_int);
            key_path::for_each_number(&mut table, &segments, &mut set).map_err(|u| {
                PyConfigError::new_err(if u.at.is_empty() {
                    format!("{key}: {}", u.message)
                } else {
                    format!("{key}: {} {}", u.at, u.message)
                })
            })?;
        }
        Config::from_table(table, &self.base_dir).map_err(config_error)
    }

    /// The config as TOML text (the table it was built from, with any values replaced).
    fn to_toml(&self) -> PyResult<String> {
        self.text().map_err(config_error)
    }

    /// The folder relative paths resolve against.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.base_dir.clone()
    }

    /// Run length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.cfg.simulation.duration
    }

    /// Control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.cfg.simulation.dt
    }

    /// Control steps of a run.
    #[getter]
    fn steps(&self) -> u64 {
        self.cfg.simulation.steps()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<Config>().getattr("from_toml")?;
        let args = (self.text().map_err(config_error)?, self.base_dir.clone());
        PyTuple::new(py, [ctor.into_any(), args.into_pyobject(py)?.into_any()])
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Config>() {
            Ok(o) => {
                let o = o.get();
                o.table == self.table && o.base_dir == self.base_dir
            }
            Err(_) => false,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Config(duration={} s, dt={} s, base_dir={:?})",
            self.cfg.simulation.duration,
            self.cfg.simulation.dt,
            self.base_dir.display().to_string()
        )
    }
}
