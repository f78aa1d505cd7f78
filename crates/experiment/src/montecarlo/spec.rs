//! The `[montecarlo]` table: parsing, validation with key paths, and the draws.

use crate::ConfigError;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_distr::Distribution as _;
use stewart_config::key_path::{self, Segment};

/// Most draws a `[montecarlo]` table may ask for (`runs`, `--runs`).
pub const MAX_RUNS: u64 = 100_000;
/// Most `[[montecarlo.vary]]` entries.
pub const MAX_VARY: usize = 1_000;
/// Most values of a `choice` distribution.
pub const MAX_CHOICES: usize = 10_000;

/// The distributions a vary entry draws from.
const DISTRIBUTIONS: &str = "uniform (low, high), normal (mean, std), choice (values)";

/// The keys of a `[[montecarlo.vary]]` entry.
const VARY_KEYS: [&str; 9] = [
    "key",
    "distribution",
    "low",
    "high",
    "mean",
    "std",
    "values",
    "relative",
    "deliberate",
];

/// The keys of `[montecarlo]`.
const SPEC_KEYS: [&str; 4] = ["runs", "seed", "keep_logs", "vary"];

/// A distribution of one drawn value.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end (≥ low).
        high: f64,
    },
    /// Normal with this mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// One of these values, each equally likely.
    Choice(Vec<f64>),
}

impl Distribution {
    /// One value drawn from `rng`.
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Distribution::Uniform { low, high } => {
                let u: f64 = rng.random();
                low + (high - low) * u
            }
            Distribution::Normal { mean, std } => {
                let z: f64 = rand_distr::StandardNormal.sample(rng);
                mean + std * z
            }
            Distribution::Choice(values) => values[rng.random_range(0..values.len())],
        }
    }

    /// True if every value it can give is an integer (for integer keys).
    fn integral(&self) -> bool {
        matches!(self, Distribution::Choice(v) if v.iter().all(|x| x.fract() == 0.0 && x.abs() < 9e15))
    }
}

/// One `[[montecarlo.vary]]` entry: a key path of the run config and how its value is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The key path as written (`plant.inertia[2]`, `disturbance[*].amplitude`).
    pub key: String,
    segments: Vec<Segment>,
    /// The distribution of the drawn value.
    pub distribution: Distribution,
    /// The drawn value multiplies the config's own value (else it replaces it).
    pub relative: bool,
    /// Set to vary a `controller.*` key: that changes the controller, not the plant.
    pub deliberate: bool,
}

/// The parsed `[montecarlo]` table of an experiment (SPEC §10).
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarloSpec {
    /// Number of draws, 1..=[`MAX_RUNS`].
    pub runs: u64,
    /// Seed of every draw's random stream.
    pub seed: u64,
    /// Write every draw's `trajectory.csv` too.
    pub keep_logs: bool,
    /// What each draw varies, in file order (the order of the drawn values).
    pub vary: Vec<Vary>,
}

fn number(v: &toml::Value, path: &str) -> Result<f64, ConfigError> {
    let x = match v {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(ConfigError::new(
                path,
                format!("must be a number, got a {}", other.type_str()),
            ));
        }
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ConfigError::new(path, format!("must be finite, got {x}")))
    }
}

fn boolean(t: &toml::Table, key: &str, path: &str) -> Result<bool, ConfigError> {
    match t.get(key) {
        None => Ok(false),
        Some(toml::Value::Boolean(b)) => Ok(*b),
        Some(other) => Err(ConfigError::new(
            format!("{path}.{key}"),
            format!("must be true or false, got a {}", other.type_str()),
        )),
    }
}

/// The integer at `key` of `t`, if present, checked to lie in `min..=max` (both at most
/// `i64::MAX`); errors at `path.key` give that range.
fn count(
    t: &toml::Table,
    key: &str,
    path: &str,
    min: u64,
    max: u64,
) -> Result<Option<u64>, ConfigError> {
    let path = format!("{path}.{key}");
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) if (min as i64..=max as i64).contains(i) => {
            Ok(Some(*i as u64))
        }
        Some(toml::Value::Integer(i)) => Err(ConfigError::new(
            path,
            format!("must be in {min}..={max}, got {i}"),
        )),
        Some(other) => Err(ConfigError::new(
            path,
            format!("must be an integer, got a {}", other.type_str()),
        )),
    }
}

fn unknown_key(t: &toml::Table, known: &[&str], path: &str) -> Result<(), ConfigError> {
    match t.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(ConfigError::new(
            format!("{path}.{k}"),
            format!("unknown key; known: {}", known.join(", ")),
        )),
        None => Ok(()),
    }
}

impl Distribution {
    /// Reads the distribution of a vary entry at `path` (`montecarlo.vary[i]`).
    fn from_entry(t: &toml::Table, path: &str) -> Result<Distribution, ConfigError> {
        let name = match t.get("distribution") {
            Some(toml::Value::String(s)) => s.as_str(),
            Some(other) => {
                return Err(ConfigError::new(
                    format!("{path}.distribution"),
                    format!(
                        "must be a string, got a {}; one of {DISTRIBUTIONS}",
                        other.type_str()
                    ),
                ));
            }
            None => {
                return Err(ConfigError::new(
                    format!("{path}.distribution"),
                    format!("missing; one of {DISTRIBUTIONS}"),
                ));
            }
        };
        let params: &[&str] = match name {
            "uniform" => &["low", "high"],
            "normal" => &["mean", "std"],
            "choice" => &["values"],
            other => {
                return Err(ConfigError::new(
                    format!("{path}.distribution"),
                    format!("unknown distribution `{other}`; one of {DISTRIBUTIONS}"),
                ));
            }
        };
        for p in ["low", "high", "mean", "std", "values"] {
            if t.contains_key(p) && !params.contains(&p) {
                return Err(ConfigError::new(
                    format!("{path}.{p}"),
                    format!(
                        "is not a parameter of `{name}`, which takes {}",
                        params.join(", ")
                    ),
                ));
            }
        }
        let get = |key: &str| -> Result<f64, ConfigError> {
            let key_path = format!("{path}.{key}");
            match t.get(key) {
                Some(v) => number(v, &key_path),
                None => Err(ConfigError::new(
                    key_path,
                    format!("missing: `{name}` takes {}", params.join(", ")),
                )),
            }
        };
        match name {
            "uniform" => {
                let (low, high) = (get("low")?, get("high")?);
                if low > high {
                    return Err(ConfigError::new(
                        format!("{path}.low"),
                        format!("low = {low} is above high = {high}"),
                    ));
                }
                if !(high - low).is_finite() {
                    return Err(ConfigError::new(
                        format!("{path}.high"),
                        format!("the range [{low}, {high}] is too wide for a double"),
                    ));
                }
                Ok(Distribution::Uniform { low, high })
            }
            "normal" => {
                let (mean, std) = (get("mean")?, get("std")?);
                if std < 0.0 {
                    return Err(ConfigError::new(
                        format!("{path}.std"),
                        format!("must be >= 0, got {std}"),
                    ));
                }
                Ok(Distribution::Normal { mean, std })
            }
            _ => Self::choice(t, path),
        }
    }

    fn choice(t: &toml::Table, path: &str) -> Result<Distribution, ConfigError> {
        let key_path = format!("{path}.values");
        let items = match t.get("values") {
            Some(toml::Value::Array(items)) => items,
            Some(other) => {
                return Err(ConfigError::new(
                    key_path,
                    format!("must be an array of numbers, got a {}", other.type_str()),
                ));
            }
            None => return Err(ConfigError::new(key_path, "missing: `choice` takes values")),
        };
        if items.is_empty() {
            return Err(ConfigError::new(
                key_path,
                "is empty: give at least one value",
            ));
        }
        if items.len() > MAX_CHOICES {
            return Err(ConfigError::new(
                key_path,
                format!(
                    "{} values, more than the limit of {MAX_CHOICES}",
                    items.len()
                ),
            ));
        }
        let values = items
            .iter()
            .enumerate()
            .map(|(i, v)| number(v, &format!("{key_path}[{i}]")))
            .collect::<Result<Vec<f64>, ConfigError>>()?;
        Ok(Distribution::Choice(values))
    }
}

impl Vary {
    fn from_entry(v: &toml::Value, i: usize) -> Result<Vary, ConfigError> {
        let path = format!("montecarlo.vary[{i}]");
        let toml::Value::Table(t) = v else {
            return Err(ConfigError::new(
                path,
                "must be a table ([[montecarlo.vary]])",
            ));
        };
        unknown_key(t, &VARY_KEYS, &path)?;
        let key = match t.get("key") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(other) => {
                return Err(ConfigError::new(
                    format!("{path}.key"),
                    format!(
                        "must be a string (a key path such as `plant.mass`), got a {}",
                        other.type_str()
                    ),
                ));
            }
            None => {
                return Err(ConfigError::new(
                    format!("{path}.key"),
                    "missing: a key path of the run config such as `plant.mass` or `plant.inertia[2]`",
                ));
            }
        };
        let segments =
            key_path::parse(&key).map_err(|m| ConfigError::new(format!("{path}.key"), m))?;
        let deliberate = boolean(t, "deliberate", &path)?;
        if segments.first() == Some(&Segment::Key("controller".into())) && !deliberate {
            return Err(ConfigError::new(
                format!("{path}.key"),
                format!(
                    "`{key}` varies the controller (its gains or its model), not the plant; \
                     the controller's model is the unperturbed config's. Set deliberate = true \
                     to vary the controller on purpose"
                ),
            ));
        }
        Ok(Vary {
            key,
            segments,
            distribution: Distribution::from_entry(t, &path)?,
            relative: boolean(t, "relative", &path)?,
            deliberate,
        })
    }

    /// Writes `x` (or the config's value × `x`) into every number the key leads to.
    fn apply(&self, table: &mut toml::Table, x: f64, i: usize) -> Result<usize, ConfigError> {
        let relative = self.relative;
        let mut set = |v: &mut toml::Value, at: &str| -> Result<(), String> {
            let finite = |y: f64| {
                if y.is_finite() {
                    Ok(y)
                } else {
                    Err(format!("`{at}`: the draw gives a non-finite value ({y})"))
                }
            };
            match v {
                toml::Value::Float(f) if relative && *f == 0.0 => Err(format!(
                    "`{at}` is 0 in the run config, so a relative factor cannot change it; \
                     use absolute values (relative = false)"
                )),
                toml::Value::Float(f) => {
                    *f = finite(if relative { *f * x } else { x })?;
                    Ok(())
                }
                toml::Value::Integer(n) if !relative && x.fract() == 0.0 && x.abs() < 9e15 => {
                    *n = x as i64;
                    Ok(())
                }
                toml::Value::Integer(_) => Err(format!(
                    "`{at}` is an integer: vary it with distribution = \"choice\" of integer values and relative = false"
                )),
                _ => Err(format!("`{at}` is not a number")),
            }
        };
        key_path::for_each_number(table, &self.segments, &mut set).map_err(|u| {
            ConfigError::new(
                format!("montecarlo.vary[{i}].key"),
                if u.at.is_empty() {
                    u.message
                } else {
                    format!("`{}`: {} {}", self.key, u.at, u.message)
                },
            )
        })
    }
}

impl MonteCarloSpec {
    /// The `[montecarlo]` table of an experiment's top-level table, parsed and validated
    /// (`None` if there is none). Key paths are checked against the run tables by
    /// [`MonteCarloSpec::check`].
    pub fn from_table(experiment: &toml::Table) -> Result<Option<MonteCarloSpec>, ConfigError> {
        let Some(v) = experiment.get("montecarlo") else {
            return Ok(None);
        };
        let toml::Value::Table(t) = v else {
            return Err(ConfigError::new("montecarlo", "must be a table"));
        };
        unknown_key(t, &SPEC_KEYS, "montecarlo")?;
        let runs = count(t, "runs", "montecarlo", 1, MAX_RUNS)?
            .ok_or_else(|| ConfigError::new("montecarlo.runs", "missing: the number of draws"))?;
        Self::check_runs(runs, "montecarlo.runs")?;
        let seed = count(t, "seed", "montecarlo", 0, i64::MAX as u64)?.unwrap_or(0);
        let vary = match t.get("vary") {
            None => Vec::new(),
            Some(toml::Value::Array(items)) if items.len() <= MAX_VARY => items
                .iter()
                .enumerate()
                .map(|(i, v)| Vary::from_entry(v, i))
                .collect::<Result<_, _>>()?,
            Some(toml::Value::Array(items)) => {
                return Err(ConfigError::new(
                    "montecarlo.vary",
                    format!("{} entries, more than the limit of {MAX_VARY}", items.len()),
                ));
            }
            Some(_) => {
                return Err(ConfigError::new(
                    "montecarlo.vary",
                    "must be an array of tables ([[montecarlo.vary]])",
                ));
            }
        };
        let vary: Vec<Vary> = vary;
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.key == v.key) {
                return Err(ConfigError::new(
                    format!("montecarlo.vary[{i}].key"),
                    format!("`{}` is varied twice", v.key),
                ));
            }
        }
        Ok(Some(MonteCarloSpec {
            runs,
            seed,
            keep_logs: boolean(t, "keep_logs", "montecarlo")?,
            vary,
        }))
    }

    /// Checks a number of draws (`runs` or `--runs`, named by `what`): 1..=[`MAX_RUNS`].
    pub fn check_runs(runs: u64, what: &str) -> Result<(), ConfigError> {
        if (1..=MAX_RUNS).contains(&runs) {
            Ok(())
        } else {
            Err(ConfigError::new(
                what,
                format!("must be in 1..={MAX_RUNS} draws, got {runs}"),
            ))
        }
    }

    /// Checks every key path against a run table (each leads to a number, a relative one
    /// to a non-zero number; an integer key takes integer choices) by applying draw 0.
    ///
    /// An integer key's `choice` values are each checked as the run would take them (the
    /// run config built with the value, relative paths against `base_dir`; `None` skips
    /// this for a table that is not a whole run config), so a value such as
    /// `delay_steps = -1` is refused when the file is read, not draw by draw.
    pub fn check(
        &self,
        run: &toml::Table,
        base_dir: Option<&std::path::Path>,
    ) -> Result<(), ConfigError> {
        let mut table = run.clone();
        for (i, v) in self.vary.iter().enumerate() {
            if let toml::Value::Integer(_) = Self::first_number(run, v) {
                if let (Distribution::Choice(values), Some(base_dir)) = (&v.distribution, base_dir)
                {
                    for (j, &x) in values.iter().enumerate() {
                        let mut one = run.clone();
                        v.apply(&mut one, x, i)?;
                        if let Err(e) = stewart_config::config::RunConfig::from_table(one, base_dir)
                        {
                            return Err(ConfigError::new(
                                format!("montecarlo.vary[{i}].values[{j}]"),
                                format!("{x} for `{}`: {}: {}", v.key, e.path, e.message),
                            ));
                        }
                    }
                }
                if !v.distribution.integral() || v.relative {
                    return Err(ConfigError::new(
                        format!("montecarlo.vary[{i}].distribution"),
                        format!(
                            "`{}` is an integer: vary it with distribution = \"choice\" of integer values and relative = false",
                            v.key
                        ),
                    ));
                }
            }
            let x = match &v.distribution {
                Distribution::Uniform { low, .. } => *low,
                Distribution::Normal { mean, .. } => *mean,
                Distribution::Choice(values) => values[0],
            };
            v.apply(&mut table, x, i)?;
        }
        Ok(())
    }

    /// The first number a vary's key leads to (Float(0) if none: then `apply` reports why).
    fn first_number(run: &toml::Table, v: &Vary) -> toml::Value {
        let mut table = run.clone();
        let mut first = None;
        let _ = key_path::for_each_number(&mut table, &v.segments, &mut |x, _| {
            first.get_or_insert_with(|| x.clone());
            Ok(())
        });
        first.unwrap_or(toml::Value::Float(0.0))
    }

    /// The random stream of draw `draw`'s values: ChaCha8 seeded with `seed`, stream 2·draw.
    fn value_stream(&self, draw: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(draw.wrapping_mul(2));
        rng
    }

    /// The sensor seed of draw `draw` (from stream 2·draw + 1; below 2⁶³ so TOML holds it).
    pub fn sensor_seed(&self, draw: u64) -> u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(draw.wrapping_mul(2).wrapping_add(1));
        rng.next_u64() >> 1
    }

    /// The values of draw `draw`, in vary order.
    pub fn draw_values(&self, draw: u64) -> Vec<f64> {
        let mut rng = self.value_stream(draw);
        self.vary
            .iter()
            .map(|v| v.distribution.sample(&mut rng))
            .collect()
    }

    /// The run table with draw `draw` applied, and the drawn values in vary order.
    ///
    /// A non-ideal `[sensor]` gets the seed [`MonteCarloSpec::sensor_seed`] (before the vary
    /// entries apply, so a vary of `sensor.seed` wins).
    pub fn perturb(
        &self,
        run: &toml::Table,
        draw: u64,
    ) -> Result<(toml::Table, Vec<f64>), ConfigError> {
        let values = self.draw_values(draw);
        let mut table = run.clone();
        if let Some(toml::Value::Table(sensor)) = table.get_mut("sensor") {
            let ideal = sensor.get("type").is_none()
                || matches!(sensor.get("type"), Some(toml::Value::String(s)) if s == "ideal");
            if !ideal {
                sensor.insert(
                    "seed".into(),
                    toml::Value::Integer(self.sensor_seed(draw) as i64),
                );
            }
        }
        for (i, (v, x)) in self.vary.iter().zip(&values).enumerate() {
            v.apply(&mut table, *x, i)?;
        }
        Ok((table, values))
    }

    /// The draws as canonical text, for the experiment's hash (`Experiment::hash`): `runs`,
    /// `seed` and every vary entry (its key, distribution with the parameters' bits, `relative`
    /// and `deliberate`), one line each. `keep_logs` is left out: it decides which logs are
    /// kept, not what the draws give.
    pub fn canonical(&self) -> String {
        use std::fmt::Write as _;
        let bits = |xs: &[f64]| -> String {
            xs.iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect::<Vec<_>>()
                .join(",")
        };
        let mut out = format!("runs={}\nseed={}\n", self.runs, self.seed);
        for v in &self.vary {
            let distribution = match &v.distribution {
                Distribution::Uniform { low, high } => format!("uniform({})", bits(&[*low, *high])),
                Distribution::Normal { mean, std } => format!("normal({})", bits(&[*mean, *std])),
                Distribution::Choice(values) => format!("choice({})", bits(values)),
            };
            let _ = writeln!(
                out,
                "vary key={:?} {distribution} relative={} deliberate={}",
                v.key, v.relative, v.deliberate
            );
        }
        out
    }

    /// The CSV column names of the drawn values, in vary order: each key path (the value the
    /// run used), and after a relative entry's `<key>:factor` (the drawn factor).
    pub fn columns(&self) -> Vec<String> {
        let mut out = Vec::new();
        for v in &self.vary {
            out.push(v.key.clone());
            if v.relative {
                out.push(format!("{}:factor", v.key));
            }
        }
        out
    }

    /// The cells of [`Self::columns`] of a draw: the value each key has in `perturbed` (the
    /// draw's run table; the numbers of a `[*]` key, space-separated where they differ), and
    /// after a relative entry the drawn factor of `values`.
    pub fn cells(&self, perturbed: &toml::Table, values: &[f64]) -> Vec<String> {
        let mut table = perturbed.clone();
        let mut out = Vec::new();
        for (v, x) in self.vary.iter().zip(values) {
            let mut used: Vec<f64> = Vec::new();
            let mut read = |value: &mut toml::Value, _: &str| -> Result<(), String> {
                match value {
                    toml::Value::Float(f) => used.push(*f),
                    toml::Value::Integer(n) => used.push(*n as f64),
                    _ => {}
                }
                Ok(())
            };
            // The key led to numbers when the draw was applied; it still does.
            let _ = key_path::for_each_number(&mut table, &v.segments, &mut read);
            used.dedup();
            let cell: Vec<String> = used.iter().map(f64::to_string).collect();
            out.push(cell.join(" "));
            if v.relative {
                out.push(x.to_string());
            }
        }
        out
    }
}

/// The `[plant]` keys that make up the controller's model, pinned into
/// `[controller.nominal]` by [`MonteCarloSpec::rerun_table`] (the model keys both tables take).
const MODEL_KEYS: [&str; stewart_config::controller::NOMINAL_KEYS.len()] =
    stewart_config::controller::NOMINAL_KEYS;

/// Controller types whose table has a `nominal` model and a `force_limit`.
const MODEL_CONTROLLERS: [&str; 2] = ["sliding_mode", "super_twisting"];

impl MonteCarloSpec {
    /// Draw `draw` of `run` as an ordinary run config: [`MonteCarloSpec::perturb`], with the
    /// unperturbed `[plant]`'s model keys written into `[controller.nominal]` (where the
    /// table does not set them) and its `force_limit` as the controller's, so that
    /// `stewart simulate` of it repeats the draw (the controller's model stays the
    /// unperturbed plant's). Controllers of other types are left as they are.
    pub fn rerun_table(&self, run: &toml::Table, draw: u64) -> Result<toml::Table, ConfigError> {
        let (mut table, _) = self.perturb(run, draw)?;
        let Some(toml::Value::Table(plant)) = run.get("plant") else {
            return Ok(table);
        };
        let Some(toml::Value::Table(controller)) = table.get_mut("controller") else {
            return Ok(table);
        };
        let typed = matches!(controller.get("type"), Some(toml::Value::String(t)) if MODEL_CONTROLLERS.contains(&t.as_str()));
        if !typed {
            return Ok(table);
        }
        if let Some(limit) = plant.get("force_limit") {
            controller
                .entry("force_limit")
                .or_insert_with(|| limit.clone());
        }
        let nominal = controller
            .entry("nominal")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(nominal) = nominal {
            if nominal.contains_key("from") {
                return Ok(table);
            }
            let geometry_set = MODEL_KEYS[4..10].iter().any(|k| nominal.contains_key(*k));
            for (i, key) in MODEL_KEYS.iter().enumerate() {
                let geometry = (4..10).contains(&i);
                if geometry && geometry_set {
                    continue;
                }
                if let Some(v) = plant.get(*key) {
                    nominal.entry(*key).or_insert_with(|| v.clone());
                }
            }
        }
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> MonteCarloSpec {
        let t: toml::Table = text.parse().unwrap();
        MonteCarloSpec::from_table(&t).unwrap().unwrap()
    }

    /// Mean and sample variance of draws 0..n of the first vary entry.
    fn moments(s: &MonteCarloSpec, n: u64) -> (f64, f64) {
        let x: Vec<f64> = (0..n).map(|d| s.draw_values(d)[0]).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
        (mean, var)
    }

    const N: u64 = 20_000;

    #[test]
    fn uniform_draws_have_the_uniform_mean_and_variance() {
        let s = spec(
            "[montecarlo]\nruns = 1\nseed = 5\n[[montecarlo.vary]]\nkey = \"a\"\ndistribution = \"uniform\"\nlow = 2.0\nhigh = 5.0\n",
        );
        let (mean, var) = moments(&s, N);
        let (m0, v0) = (3.5, 9.0 / 12.0);
        // 5 standard errors: the mean's is sqrt(v0/N), the variance's about v0·sqrt(0.8/N).
        assert!((mean - m0).abs() < 5.0 * (v0 / N as f64).sqrt(), "{mean}");
        assert!(
            (var - v0).abs() < 5.0 * v0 * (0.8 / N as f64).sqrt(),
            "{var}"
        );
        assert!((0..N).all(|d| (2.0..5.0).contains(&s.draw_values(d)[0])));
    }

    #[test]
    fn normal_draws_have_the_normal_mean_and_variance() {
        let s = spec(
            "[montecarlo]\nruns = 1\nseed = 6\n[[montecarlo.vary]]\nkey = \"a\"\ndistribution = \"normal\"\nmean = -1.0\nstd = 0.3\n",
        );
        let (mean, var) = moments(&s, N);
        let v0 = 0.09;
        assert!((mean + 1.0).abs() < 5.0 * (v0 / N as f64).sqrt(), "{mean}");
        // The variance of a normal sample variance is 2σ⁴/(N − 1).
        assert!(
            (var - v0).abs() < 5.0 * v0 * (2.0 / N as f64).sqrt(),
            "{var}"
        );
    }

    #[test]
    fn choice_draws_each_value_equally_often() {
        let s = spec(
            "[montecarlo]\nruns = 1\nseed = 7\n[[montecarlo.vary]]\nkey = \"a\"\ndistribution = \"choice\"\nvalues = [1, 2.5, 4]\n",
        );
        let mut counts = [0u64; 3];
        for d in 0..N {
            let x = s.draw_values(d)[0];
            let i = [1.0, 2.5, 4.0].iter().position(|v| *v == x).unwrap();
            counts[i] += 1;
        }
        // Binomial: each count within 5 standard deviations of N/3.
        let sd = (N as f64 * (1.0 / 3.0) * (2.0 / 3.0)).sqrt();
        for c in counts {
            assert!((c as f64 - N as f64 / 3.0).abs() < 5.0 * sd, "{counts:?}");
        }
    }

    #[test]
    fn a_draw_depends_only_on_seed_index_and_vary_list() {
        let text = "[montecarlo]\nruns = 1\nseed = 9\n[[montecarlo.vary]]\nkey = \"a\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1.0\n";
        let s = spec(text);
        let forward: Vec<Vec<f64>> = (0..50).map(|d| s.draw_values(d)).collect();
        let backward: Vec<Vec<f64>> = (0..50).rev().map(|d| s.draw_values(d)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        assert_ne!(forward[0], forward[1]);
        // Another seed, another draw; the sensor seed is another stream than the values.
        let other = spec(&text.replace("seed = 9", "seed = 10"));
        assert_ne!(other.draw_values(0), forward[0]);
        assert_ne!(s.sensor_seed(0), s.sensor_seed(1));
        assert_eq!(s.sensor_seed(3), s.sensor_seed(3));
        assert!(s.sensor_seed(0) < 1 << 63);
    }

    #[test]
    fn relative_multiplies_and_absolute_replaces() {
        let run: toml::Table = "[plant]\nmass = 2.0\ninertia = [1.0, 2.0, 3.0]\n[sensor]\ntype = \"leg_encoders\"\nseed = 1\n[[disturbance]]\namplitude = 0.5\n[[disturbance]]\namplitude = 4.0\n"
            .parse()
            .unwrap();
        let rel = spec(
            "[montecarlo]\nruns = 1\n[[montecarlo.vary]]\nkey = \"plant.inertia[1]\"\ndistribution = \"uniform\"\nlow = 0.5\nhigh = 1.5\nrelative = true\n[[montecarlo.vary]]\nkey = \"disturbance[*].amplitude\"\ndistribution = \"uniform\"\nlow = 0.5\nhigh = 1.5\nrelative = true\n",
        );
        rel.check(&run, None).unwrap();
        let (t, x) = rel.perturb(&run, 4).unwrap();
        let inertia = t["plant"]["inertia"].as_array().unwrap();
        assert_eq!(inertia[1].as_float(), Some(2.0 * x[0]));
        assert_eq!(inertia[0].as_float(), Some(1.0));
        let d = t["disturbance"].as_array().unwrap();
        assert_eq!(d[0]["amplitude"].as_float(), Some(0.5 * x[1]));
        assert_eq!(d[1]["amplitude"].as_float(), Some(4.0 * x[1]));
        assert_eq!(
            t["sensor"]["seed"].as_integer(),
            Some(rel.sensor_seed(4) as i64)
        );
        let abs = spec(
            "[montecarlo]\nruns = 1\n[[montecarlo.vary]]\nkey = \"plant.mass\"\ndistribution = \"normal\"\nmean = 3.0\nstd = 0.1\n",
        );
        let (t, x) = abs.perturb(&run, 0).unwrap();
        assert_eq!(t["plant"]["mass"].as_float(), Some(x[0]));
        // The unperturbed table is untouched.
        assert_eq!(run["plant"]["mass"].as_float(), Some(2.0));
    }

    #[test]
    fn integer_keys_take_integer_choices_only() {
        let run: toml::Table = "[plant]\ndelay_steps = 1\n".parse().unwrap();
        let ok = spec(
            "[montecarlo]\nruns = 1\n[[montecarlo.vary]]\nkey = \"plant.delay_steps\"\ndistribution = \"choice\"\nvalues = [0, 2]\n",
        );
        ok.check(&run, None).unwrap();
        let (t, x) = ok.perturb(&run, 1).unwrap();
        assert_eq!(t["plant"]["delay_steps"].as_integer(), Some(x[0] as i64));
        let bad = spec(
            "[montecarlo]\nruns = 1\n[[montecarlo.vary]]\nkey = \"plant.delay_steps\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 2.0\n",
        );
        let e = bad.check(&run, None).unwrap_err();
        assert_eq!(e.path, "montecarlo.vary[0].distribution");
    }
}
