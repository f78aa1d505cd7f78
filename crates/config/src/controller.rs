//! The `[controller]` table: controllers and gain schedulers built from config (SPEC §3, §8).

use crate::ConfigError;
use crate::component::Component;
pub use crate::component::{BuildContext, ControllerConfig, SchedulerConfig, SensingModel};
use nalgebra::Vector6;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use stewart_dynamics::StewartPlatform;
mod nominal;
pub use nominal::{NOMINAL_KEYS, NominalConfig, NominalFile, NominalFriction, NominalKeys};
use stewart_fuzzy::paper::{self, RuleTable};
use stewart_fuzzy::{Defuzz, Fis};
use stewart_smc::{
    Controller, FixedGains, FuzzyGains, FuzzyScaling, GainScheduler, ReachingLaw, SlidingMode,
    SmcError, SuperTwisting,
};

/// `type = "sliding_mode"`: SPEC §3's sliding mode controller.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlidingModeConfig {
    /// The reaching law.
    #[serde(default)]
    pub reaching_law: ReachingLaw,
    /// Where α and Γ come from.
    pub scheduler: Box<dyn SchedulerConfig>,
    /// Model error of the nominal model.
    #[serde(default)]
    pub nominal: NominalConfig,
    /// Clamp on each commanded force, N; defaults to the plant's `force_limit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_limit: Option<f64>,
    /// Evaluate the model at the mid-hold predicted state (see `SlidingMode::with_hold_compensation`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub hold_compensation: bool,
}

/// A controller error as a config error at the key it names (relative to `controller`).
pub fn smc_config_error(e: SmcError) -> ConfigError {
    match &e {
        SmcError::InvalidParameter { name, reason } => ConfigError::new(*name, reason.clone()),
        SmcError::FisShape { name, .. } => ConfigError::new(*name, e.to_string()),
        _ => ConfigError::new("", e.to_string()),
    }
}

#[typetag::serde(name = "sliding_mode")]
impl ControllerConfig for Component<SlidingModeConfig> {
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ConfigError> {
        let model = self.nominal.model(ctx)?;
        let scheduler = self
            .scheduler
            .build(ctx)
            .map_err(|e| e.within("scheduler"))?;
        let limit = self.force_limit.unwrap_or(ctx.plant.force_limit());
        let smc = SlidingMode::new(model, self.reaching_law, scheduler, limit)
            .map_err(smc_config_error)?;
        let smc = if self.hold_compensation {
            smc.with_hold_compensation(ctx.dt)
                .map_err(smc_config_error)?
        } else {
            smc
        };
        Ok(Box::new(smc))
    }

    fn sensing(&self, ctx: &BuildContext<'_>) -> Result<SensingModel, ConfigError> {
        self.nominal.sensing(ctx)
    }

    fn model(&self, ctx: &BuildContext<'_>) -> Result<Option<StewartPlatform>, ConfigError> {
        Ok(Some(self.nominal.model(ctx)?.platform().clone()))
    }
}

/// `type = "super_twisting"`: the super-twisting sliding mode controller on σ = α∘e + ė,
/// r = k₁∘|σ|^½∘sign(σ) − w, ẇ = −k₂∘sign(σ) (see [`SuperTwisting`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperTwistingConfig {
    /// Surface slopes per channel, 1/s.
    #[serde(default = "paper_alpha")]
    pub alpha: [f64; 6],
    /// Gain of the |σ|^½ term per channel (m^½/s^{3/2} for x y z, rad^½/s^{3/2} for φ θ ψ).
    pub k1: [f64; 6],
    /// Gain of the integral term per channel (m/s³, rad/s³); above the perturbation's rate bound.
    pub k2: [f64; 6],
    /// Model error of the nominal model.
    #[serde(default)]
    pub nominal: NominalConfig,
    /// Clamp on each commanded force, N; defaults to the plant's `force_limit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_limit: Option<f64>,
}

#[typetag::serde(name = "super_twisting")]
impl ControllerConfig for Component<SuperTwistingConfig> {
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ConfigError> {
        let controller = SuperTwisting::new(
            self.nominal.model(ctx)?,
            Vector6::from(self.alpha),
            Vector6::from(self.k1),
            Vector6::from(self.k2),
            self.force_limit.unwrap_or(ctx.plant.force_limit()),
            ctx.dt,
        )
        .map_err(smc_config_error)?;
        Ok(Box::new(controller))
    }

    fn sensing(&self, ctx: &BuildContext<'_>) -> Result<SensingModel, ConfigError> {
        self.nominal.sensing(ctx)
    }

    fn model(&self, ctx: &BuildContext<'_>) -> Result<Option<StewartPlatform>, ConfigError> {
        Ok(Some(self.nominal.model(ctx)?.platform().clone()))
    }
}

/// `type = "fixed"`: constant α and Γ (the conventional SMC).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedSchedulerConfig {
    /// Surface slopes per channel.
    #[serde(default = "paper_alpha")]
    pub alpha: [f64; 6],
    /// Reaching gains per channel.
    #[serde(default = "paper_gamma")]
    pub gamma: [f64; 6],
}

fn paper_alpha() -> [f64; 6] {
    [5.0; 6]
}

fn paper_gamma() -> [f64; 6] {
    [50.0; 6]
}

fn fixed_gains(alpha: &[f64; 6], gamma: &[f64; 6]) -> Result<FixedGains, ConfigError> {
    for (key, v) in [("alpha", alpha), ("gamma", gamma)] {
        if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(ConfigError::new(
                format!("{key}[{i}]"),
                format!("must be finite and > 0, got {}", v[i]),
            ));
        }
    }
    FixedGains::new(Vector6::from(*alpha), Vector6::from(*gamma)).map_err(smc_config_error)
}

#[typetag::serde(name = "fixed")]
impl SchedulerConfig for Component<FixedSchedulerConfig> {
    fn build(&self, _ctx: &BuildContext<'_>) -> Result<Box<dyn GainScheduler>, ConfigError> {
        Ok(Box::new(fixed_gains(&self.alpha, &self.gamma)?))
    }
}

/// A rule table in config: `"paper"`, `"all-m"`, or 5×5 consequent labels / indices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TableSpec {
    /// `"paper"` (Table 1 for Γ, Table 2 for α) or `"all-m"` (every rule M: the fixed SMC).
    Named(String),
    /// Indices 1..=5 (VS S M B VB), rows e = NB..PB, columns ė = NB..PB.
    Indices([[u8; 5]; 5]),
    /// Labels "VS" "S" "M" "B" "VB", same layout.
    Labels(Box<[[String; 5]; 5]>),
}

impl TableSpec {
    /// The 5×5 consequent table; `paper_table` is the paper's table for this system.
    pub fn resolve(&self, paper_table: &RuleTable) -> Result<RuleTable, String> {
        match self {
            TableSpec::Named(n) => match n.to_ascii_lowercase().replace('_', "-").as_str() {
                "paper" => Ok(*paper_table),
                "all-m" | "all-medium" => Ok(paper::ALL_MEDIUM),
                other => Err(format!(
                    "unknown table `{other}`; known: \"paper\", \"all-m\", or a 5x5 array"
                )),
            },
            TableSpec::Indices(t) => {
                for (r, row) in t.iter().enumerate() {
                    for (c, v) in row.iter().enumerate() {
                        if !(1..=5).contains(v) {
                            return Err(format!("[{r}][{c}] = {v}: indices must be 1..=5"));
                        }
                    }
                }
                Ok(*t)
            }
            TableSpec::Labels(t) => {
                let mut out = [[0u8; 5]; 5];
                for (r, row) in t.iter().enumerate() {
                    for (c, v) in row.iter().enumerate() {
                        out[r][c] = match v.to_ascii_uppercase().as_str() {
                            "VS" => 1,
                            "S" => 2,
                            "M" => 3,
                            "B" => 4,
                            "VB" => 5,
                            other => {
                                return Err(format!(
                                    "[{r}][{c}] = `{other}`: labels are VS S M B VB"
                                ));
                            }
                        };
                    }
                }
                Ok(out)
            }
        }
    }
}

/// `type = "fuzzy"`: α and/or Γ from 5×5 Mamdani systems of (e/e_scale, ė/ė_scale) (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzySchedulerConfig {
    /// α system from a `.fis` file (relative to the config file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_fis: Option<PathBuf>,
    /// Γ system from a `.fis` file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_fis: Option<PathBuf>,
    /// α system built from a rule table over `alpha_range`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_table: Option<TableSpec>,
    /// Γ system built from a rule table over `gamma_range`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_table: Option<TableSpec>,
    /// Output range of a table-built α system.
    #[serde(default = "alpha_range")]
    pub alpha_range: [f64; 2],
    /// Output range of a table-built Γ system.
    #[serde(default = "gamma_range")]
    pub gamma_range: [f64; 2],
    /// α of channels (or of the gain) without a system.
    #[serde(default = "paper_alpha")]
    pub alpha: [f64; 6],
    /// Γ of channels (or of the gain) without a system.
    #[serde(default = "paper_gamma")]
    pub gamma: [f64; 6],
    /// Error normalisation per channel.
    #[serde(default = "e_scale")]
    pub e_scale: [f64; 6],
    /// Error-rate normalisation per channel.
    #[serde(default = "edot_scale")]
    pub edot_scale: [f64; 6],
    /// Defuzzification: `"centroid"` (MATLAB's sampled, default) or `"centroid_exact"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defuzz: Option<String>,
    /// Sample points of the sampled centroid (MATLAB: 101).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
    /// Channels that are fuzzy-scheduled (default all): names from x y z phi theta psi.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<String>>,
    /// Systems given as objects, used as they are in place of files and tables (set by
    /// tuning for its candidates; never read from a config).
    #[serde(skip)]
    pub prebuilt: PrebuiltSystems,
}

/// α and Γ systems handed to a [`FuzzySchedulerConfig`] as objects (see its `prebuilt`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrebuiltSystems {
    /// The α system, if given.
    pub alpha: Option<std::sync::Arc<Fis>>,
    /// The Γ system, if given.
    pub gamma: Option<std::sync::Arc<Fis>>,
}

fn alpha_range() -> [f64; 2] {
    [paper::ALPHA_RANGE.0, paper::ALPHA_RANGE.1]
}

fn gamma_range() -> [f64; 2] {
    [paper::GAMMA_RANGE.0, paper::GAMMA_RANGE.1]
}

fn e_scale() -> [f64; 6] {
    FuzzyScaling::default().e_scale.into()
}

fn edot_scale() -> [f64; 6] {
    FuzzyScaling::default().edot_scale.into()
}

impl Default for FuzzySchedulerConfig {
    fn default() -> Self {
        Self {
            alpha_fis: None,
            gamma_fis: None,
            alpha_table: None,
            gamma_table: None,
            alpha_range: alpha_range(),
            gamma_range: gamma_range(),
            alpha: paper_alpha(),
            gamma: paper_gamma(),
            e_scale: e_scale(),
            edot_scale: edot_scale(),
            defuzz: None,
            points: None,
            channels: None,
            prebuilt: PrebuiltSystems::default(),
        }
    }
}

/// Which gain a fuzzy system schedules: α of the sliding surface or Γ of the reaching law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gain {
    /// α, the slope of σ = α∘e + ė.
    Alpha,
    /// Γ, the reaching law's gain.
    Gamma,
}

impl Gain {
    /// `alpha` or `gamma`, as in the config's keys (`alpha_fis`, `gamma_range`, …).
    pub fn name(self) -> &'static str {
        match self {
            Gain::Alpha => "alpha",
            Gain::Gamma => "gamma",
        }
    }
}

impl FuzzySchedulerConfig {
    /// The scheduler with both systems given as FIS objects (used by tuning to skip files).
    pub fn with_systems(
        &self,
        alpha: Option<Fis>,
        gamma: Option<Fis>,
    ) -> Result<FuzzyGains, ConfigError> {
        let fixed = fixed_gains(&self.alpha, &self.gamma)?;
        for (key, v) in [("e_scale", &self.e_scale), ("edot_scale", &self.edot_scale)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(ConfigError::new(
                    format!("{key}[{i}]"),
                    format!("must be finite and > 0, got {}", v[i]),
                ));
            }
        }
        let scaling = FuzzyScaling {
            e_scale: Vector6::from(self.e_scale),
            edot_scale: Vector6::from(self.edot_scale),
        };
        let mut channels = [true; 6];
        if let Some(names) = &self.channels {
            channels = [false; 6];
            for (k, n) in names.iter().enumerate() {
                let i = stewart_smc::CHANNELS
                    .iter()
                    .position(|c| c == n)
                    .ok_or_else(|| {
                        ConfigError::new(
                            format!("channels[{k}]"),
                            format!("unknown channel `{n}`; known: x y z phi theta psi"),
                        )
                    })?;
                channels[i] = true;
            }
        }
        let gains = FuzzyGains::new(fixed, alpha, gamma, scaling).map_err(smc_config_error)?;
        Ok(gains.with_channels(channels))
    }

    /// The defuzzification method the config asks for.
    pub fn defuzz_method(&self) -> Result<Option<Defuzz>, ConfigError> {
        let points = self.points.unwrap_or(101);
        if !(2..=100_000).contains(&points) {
            return Err(ConfigError::new(
                "points",
                format!("must be in 2..=100000, got {points}"),
            ));
        }
        match self.defuzz.as_deref() {
            None if self.points.is_none() => Ok(None),
            None | Some("centroid") => Ok(Some(Defuzz::Centroid { points })),
            Some("centroid_exact") => {
                if self.points.is_some() {
                    return Err(ConfigError::new(
                        "points",
                        "only applies to defuzz = \"centroid\"",
                    ));
                }
                Ok(Some(Defuzz::CentroidExact))
            }
            Some(other) => Err(ConfigError::new(
                "defuzz",
                format!("unknown method `{other}`; known: \"centroid\", \"centroid_exact\""),
            )),
        }
    }

    /// The α and Γ systems as the scheduler builds them (files relative to `base_dir`).
    pub fn systems(&self, base_dir: &Path) -> Result<(Option<Fis>, Option<Fis>), ConfigError> {
        Ok((
            self.system(Gain::Alpha, base_dir)?,
            self.system(Gain::Gamma, base_dir)?,
        ))
    }

    /// Loads or builds one gain system, or None when the config has none for this gain.
    fn system(&self, gain: Gain, base_dir: &Path) -> Result<Option<Fis>, ConfigError> {
        let prebuilt = match gain {
            Gain::Alpha => &self.prebuilt.alpha,
            Gain::Gamma => &self.prebuilt.gamma,
        };
        if let Some(fis) = prebuilt {
            return Ok(Some(Fis::clone(fis)));
        }
        let (file, table, range, paper_table) = match gain {
            Gain::Alpha => (
                &self.alpha_fis,
                &self.alpha_table,
                self.alpha_range,
                &paper::ALPHA_TABLE,
            ),
            Gain::Gamma => (
                &self.gamma_fis,
                &self.gamma_table,
                self.gamma_range,
                &paper::GAMMA_TABLE,
            ),
        };
        let name = gain.name();
        let mut fis = match (file, table) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::new(
                    format!("{name}_table"),
                    format!("give either {name}_fis or {name}_table, not both"),
                ));
            }
            (None, None) => return Ok(None),
            (Some(path), None) => {
                let full = base_dir.join(path);
                if !full.exists() {
                    return Err(ConfigError::new(
                        format!("{name}_fis"),
                        format!(
                            "file not found: {} (relative paths resolve against {}, the \
                             config file's folder or its `[paths] base`; in a copied config set \
                             `[paths] base` to the folder they are relative to; `stewart \
                             experiment` also takes `--base DIR`)",
                            full.display(),
                            crate::config::folder_text(base_dir)
                        ),
                    ));
                }
                // The file error names the file and the line itself.
                let fis = Fis::read_file(&full)
                    .map_err(|e| ConfigError::new(format!("{name}_fis"), e.to_string()))?;
                // A system of another shape is refused by the scheduler with its shape.
                if fis.input_names().len() == 2 {
                    stewart_smc::gain_input_order(&fis).map_err(|reason| {
                        ConfigError::new(
                            format!("{name}_fis"),
                            format!("{}: {reason}", full.display()),
                        )
                    })?;
                }
                for w in stewart_smc::gain_input_warnings(&fis) {
                    warn_once(&format!("{name}_fis: {}: {w}", full.display()));
                }
                for short in stewart_fuzzy::coverage::short_outputs(&fis) {
                    warn_once(&format!("{name}_fis: {}: {short}", full.display()));
                }
                fis
            }
            (None, Some(spec)) => {
                let table = spec
                    .resolve(paper_table)
                    .map_err(|m| ConfigError::new(format!("{name}_table"), m))?;
                let [lo, hi] = range;
                if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi) {
                    return Err(ConfigError::new(
                        format!("{name}_range"),
                        format!("must satisfy 0 < lo < hi, got [{lo}, {hi}]"),
                    ));
                }
                let built = match gain {
                    Gain::Alpha => paper::alpha_system((lo, hi), &table),
                    Gain::Gamma => paper::gamma_system((lo, hi), &table),
                };
                built.map_err(|e| ConfigError::new(format!("{name}_table"), e.to_string()))?
            }
        };
        if let Some(d) = self.defuzz_method()? {
            fis.set_defuzz(d)
                .map_err(|e| ConfigError::new("defuzz", e.to_string()))?;
        }
        Ok(Some(fis))
    }
}

/// Prints a warning to stderr once per process (a config is built more than once: when it
/// is validated and when it runs).
fn warn_once(message: &str) {
    use std::collections::BTreeSet;
    use std::sync::Mutex;
    static SEEN: Mutex<BTreeSet<String>> = Mutex::new(BTreeSet::new());
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    if seen.insert(message.to_string()) {
        eprintln!("warning: controller.scheduler.{message}");
    }
}

#[typetag::serde(name = "fuzzy")]
impl SchedulerConfig for Component<FuzzySchedulerConfig> {
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn GainScheduler>, ConfigError> {
        let alpha = self.system(Gain::Alpha, ctx.base_dir)?;
        let gamma = self.system(Gain::Gamma, ctx.base_dir)?;
        if alpha.is_none() && gamma.is_none() {
            return Err(ConfigError::new(
                "",
                "a fuzzy scheduler needs alpha_fis/alpha_table and/or gamma_fis/gamma_table",
            ));
        }
        Ok(Box::new(self.with_systems(alpha, gamma)?))
    }
}
