//! `[controller.nominal]`: the controller's model of the plant (SPEC §9).
//!
//! Absolute keys (`mass`, `inertia`, `com_offset`, `gravity`, the layout or the anchors,
//! `leg_offsets`) replace the plant's values; an absent key takes the plant's value from
//! [`BuildContext::plant`]. `from = "FILE.toml"` reads the same keys from the file's
//! `[nominal]` table (what identification writes); keys given directly take precedence over
//! the file's. The relative `mass_scale` and `inertia_scale` apply on top.
//!
//! `payload` is the same table as `[plant.payload]` (SPEC §13); absent, the nominal payload is
//! the plant's, except where the nominal body comes from a file's `[nominal]` (an identified
//! model is of the whole moving body, the payload in it). A `from` file may also be
//! `stewart calibrate`'s geometry (`[plant]` with `base_anchors`, `platform_anchors`,
//! `leg_offsets`).

use crate::ConfigError;
use crate::component::{BuildContext, SensingModel, from_table, marked_error, parse_toml};
use crate::plant::{
    Anchors, BodyKeys, GeometryKeys, InertiaConfig, LAYOUT_KEYS, PayloadConfig, check_leg_offsets,
    geometry_from_anchors, geometry_from_radii,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use stewart_dynamics::{DisturbanceSchedule, StewartPlatform};
use stewart_kinematics::Geometry;
use stewart_smc::NominalModel;

/// The absolute model keys of `[controller.nominal]` and of a nominal file's `[nominal]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NominalKeys {
    /// m, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Principal moments or a full symmetric positive-definite 3×3 about the centre of mass, kg·m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<InertiaConfig>,
    /// c, m, platform frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_offset: Option<[f64; 3]>,
    /// g, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// ra, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_radius: Option<f64>,
    /// rb, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_radius: Option<f64>,
    /// θA, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_joint_spacing_deg: Option<f64>,
    /// θB, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_joint_spacing_deg: Option<f64>,
    /// aᵢ in frame A, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_anchors: Option<Anchors>,
    /// bᵢᴮ in the platform frame, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_anchors: Option<Anchors>,
    /// Encoder offsets δᵢ the controller believes in, m (its estimator reads lᵢ = l̃ᵢ − δᵢ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_offsets: Option<[f64; 6]>,
    /// The payload the controller believes in (the `[plant.payload]` table's keys).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadConfig>,
}

/// The keys of [`NominalKeys`], in the order of its fields.
pub const NOMINAL_KEYS: [&str; 12] = [
    "mass",
    "inertia",
    "com_offset",
    "gravity",
    "base_radius",
    "platform_radius",
    "base_joint_spacing_deg",
    "platform_joint_spacing_deg",
    "base_anchors",
    "platform_anchors",
    "leg_offsets",
    "payload",
];

/// The keys `[controller.nominal]` takes besides [`NOMINAL_KEYS`].
pub const NOMINAL_CONFIG_KEYS: [&str; 3] = ["from", "mass_scale", "inertia_scale"];

/// Refuses the first key of `table` that is not in `valid`, listing every valid key.
fn refuse_unknown(
    table: &toml::Table,
    valid: &[&str],
    table_name: &str,
) -> Result<(), ConfigError> {
    match table.keys().find(|k| !valid.contains(&k.as_str())) {
        Some(key) => Err(ConfigError::new(
            key.as_str(),
            format!(
                "unknown key `{key}`; {table_name} takes: {}",
                valid.join(", ")
            ),
        )),
        None => Ok(()),
    }
}

impl NominalKeys {
    fn layout(&self) -> [Option<f64>; 4] {
        [
            self.base_radius,
            self.platform_radius,
            self.base_joint_spacing_deg,
            self.platform_joint_spacing_deg,
        ]
    }

    /// Whether any geometry key (layout or anchors) is given.
    fn has_geometry(&self) -> bool {
        self.layout().iter().any(Option::is_some)
            || self.base_anchors.is_some()
            || self.platform_anchors.is_some()
    }

    /// These keys with the absent ones taken from `other`; the geometry keys go as a group
    /// (any geometry key here hides all of `other`'s).
    fn or(&self, other: &NominalKeys) -> NominalKeys {
        let geometry = if self.has_geometry() { self } else { other };
        NominalKeys {
            mass: self.mass.or(other.mass),
            inertia: self.inertia.clone().or_else(|| other.inertia.clone()),
            com_offset: self.com_offset.or(other.com_offset),
            gravity: self.gravity.or(other.gravity),
            base_radius: geometry.base_radius,
            platform_radius: geometry.platform_radius,
            base_joint_spacing_deg: geometry.base_joint_spacing_deg,
            platform_joint_spacing_deg: geometry.platform_joint_spacing_deg,
            base_anchors: geometry.base_anchors,
            platform_anchors: geometry.platform_anchors,
            leg_offsets: self.leg_offsets.or(other.leg_offsets),
            payload: self.payload.clone().or_else(|| other.payload.clone()),
        }
    }

    /// Whether any of the body's own mass keys (`mass`, `inertia`, `com_offset`) is given.
    fn has_mass_properties(&self) -> bool {
        self.mass.is_some() || self.inertia.is_some() || self.com_offset.is_some()
    }

    /// The geometry: the plant's, with the given layout keys or anchors in place of its own.
    pub fn geometry(&self, plant: &Geometry) -> Result<Geometry, ConfigError> {
        let layout = self.layout();
        let anchors = self.base_anchors.is_some() || self.platform_anchors.is_some();
        if let Some(i) = layout.iter().position(Option::is_some) {
            if anchors {
                return Err(ConfigError::new(
                    LAYOUT_KEYS[i],
                    "give either base_anchors/platform_anchors or the radii and joint spacings, not both",
                ));
            }
            let Some(own) = plant.layout() else {
                return Err(ConfigError::new(
                    LAYOUT_KEYS[i],
                    "the plant's geometry is given by anchors: give base_anchors/platform_anchors instead",
                ));
            };
            let own = [
                own.base_radius,
                own.platform_radius,
                own.base_spacing.to_degrees(),
                own.platform_spacing.to_degrees(),
            ];
            return geometry_from_radii([0, 1, 2, 3].map(|k| layout[k].unwrap_or(own[k])));
        }
        if !anchors {
            return Ok(plant.clone());
        }
        let rows = |a: &[stewart_kinematics::Vector3<f64>; 6]| a.map(|v| [v.x, v.y, v.z]);
        let base = self
            .base_anchors
            .unwrap_or_else(|| rows(plant.base_anchors()));
        let platform = self
            .platform_anchors
            .unwrap_or_else(|| rows(plant.platform_anchors()));
        geometry_from_anchors(&base, &platform).map_err(|e| {
            // With one set taken from the plant (a valid architecture), the given set is it.
            let given = match (self.base_anchors.is_some(), self.platform_anchors.is_some()) {
                (true, false) => Some(("base_anchors", "platform_anchors")),
                (false, true) => Some(("platform_anchors", "base_anchors")),
                _ => None,
            };
            match given {
                Some((key, other)) if e.path.is_empty() => {
                    let message = e
                        .message
                        .strip_prefix("base_anchors and platform_anchors together: ")
                        .unwrap_or(&e.message);
                    ConfigError::new(key, format!("with the plant's {other}: {message}"))
                }
                _ => e,
            }
        })
    }

    /// Whether `key` (a key path relative to the table, e.g. `inertia` or `com_offset[1]`,
    /// empty for the anchors as a pair) is about a value these keys give.
    fn gives(&self, key: &str) -> bool {
        let top = key.split(['[', '.']).next().unwrap_or_default();
        let geometry = top.is_empty()
            || LAYOUT_KEYS.contains(&top)
            || top == "base_anchors"
            || top == "platform_anchors";
        if geometry {
            return self.has_geometry();
        }
        match top {
            "mass" => self.mass.is_some(),
            "inertia" => self.inertia.is_some(),
            "com_offset" => self.com_offset.is_some(),
            "gravity" => self.gravity.is_some(),
            "leg_offsets" => self.leg_offsets.is_some(),
            "payload" => self.payload.is_some(),
            _ => false,
        }
    }

    /// The rigid-body model: these keys over the plant's values (`body`, its mass
    /// properties as its config gives them).
    pub fn model(
        &self,
        plant: &StewartPlatform,
        body: &BodyKeys,
    ) -> Result<StewartPlatform, ConfigError> {
        // A com_offset or inertia given alone keeps the plant's other payload term.
        let keys = BodyKeys {
            mass: self.mass.unwrap_or(body.mass),
            inertia: self.inertia.clone().unwrap_or_else(|| body.inertia.clone()),
            com_offset: self.com_offset.or(body.com_offset),
            gravity: self.gravity.unwrap_or(body.gravity),
            payload: self.payload.clone().or_else(|| body.payload.clone()),
        };
        if let Some(offsets) = &self.leg_offsets {
            check_leg_offsets(offsets)?;
        }
        let geometry = self.geometry(plant.geometry())?;
        keys.model(
            geometry,
            plant.force_limit(),
            DisturbanceSchedule::default(),
        )
    }
}

/// Leg friction coefficients in a nominal file: one value for all legs or six.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number or six numbers")]
pub enum FrictionValues {
    /// The same value for every leg.
    All(f64),
    /// One value per leg.
    PerLeg([f64; 6]),
}

impl FrictionValues {
    /// The six values.
    pub fn per_leg(&self) -> [f64; 6] {
        match self {
            Self::All(v) => [*v; 6],
            Self::PerLeg(v) => *v,
        }
    }
}

/// `friction = { viscous, coulomb }` of a nominal file: identified leg friction (stored; the
/// controllers do not compensate friction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NominalFriction {
    /// b, N·s/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous: Option<FrictionValues>,
    /// f_c, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<FrictionValues>,
}

impl NominalFriction {
    fn validate(&self) -> Result<(), ConfigError> {
        for (key, v) in [("viscous", &self.viscous), ("coulomb", &self.coulomb)] {
            let Some(v) = v else { continue };
            let values = v.per_leg();
            if let Some(i) = values.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                let at = match v {
                    FrictionValues::All(_) => format!("friction.{key}"),
                    FrictionValues::PerLeg(_) => format!("friction.{key}[{i}]"),
                };
                return Err(ConfigError::new(
                    at,
                    format!("must be finite and >= 0, got {}", values[i]),
                ));
            }
        }
        Ok(())
    }
}

/// A nominal-model file (`from = "FILE.toml"`): a `[nominal]` table of [`NominalKeys`] and
/// an optional `friction`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct NominalFile {
    /// The model keys.
    pub keys: NominalKeys,
    /// Identified leg friction, if the file gives it.
    pub friction: Option<NominalFriction>,
}

impl NominalFile {
    /// Most bytes a nominal file may have.
    pub const MAX_BYTES: u64 = 1024 * 1024;

    /// Parses the text of a nominal file; errors name the key below `nominal` (or below
    /// `plant` for a geometry file).
    pub fn parse(text: &str) -> Result<NominalFile, ConfigError> {
        Self::parse_table(text).map(|(file, _)| file)
    }

    /// [`Self::parse`], and the table the keys came from: `nominal` (identification's model)
    /// or `plant` (calibration's geometry).
    fn parse_table(text: &str) -> Result<(NominalFile, &'static str), ConfigError> {
        let mut table = parse_toml(text)?;
        // Identification and calibration write their statistics beside the model; they are
        // for the reader.
        table.remove("report");
        let nominal = table.remove("nominal");
        let plant = table.remove("plant");
        if let Some(key) = table.keys().next() {
            return Err(ConfigError::new(
                key.as_str(),
                "unknown table; a nominal file holds [nominal] or a geometry's [plant] (and [report])",
            ));
        }
        match (nominal, plant) {
            (Some(toml::Value::Table(t)), None) => Self::from_nominal_table(t)
                .map(|f| (f, "nominal"))
                .map_err(|e| e.within("nominal")),
            (None, Some(toml::Value::Table(t))) => {
                let g = GeometryKeys::from_plant_table(t).map_err(|e| e.within("plant"))?;
                let keys = NominalKeys {
                    base_anchors: g.base_anchors,
                    platform_anchors: g.platform_anchors,
                    leg_offsets: g.leg_offsets,
                    ..NominalKeys::default()
                };
                Ok((
                    NominalFile {
                        keys,
                        friction: None,
                    },
                    "plant",
                ))
            }
            (Some(_), Some(_)) => Err(ConfigError::new(
                "plant",
                "a nominal file holds [nominal] (identification's model) or [plant] (calibration's geometry), not both",
            )),
            (Some(_), None) => Err(ConfigError::new("nominal", "must be a table")),
            (None, Some(_)) => Err(ConfigError::new("plant", "must be a table")),
            (None, None) => Err(ConfigError::new(
                "nominal",
                "missing table [nominal] (or a geometry file's [plant])",
            )),
        }
    }

    fn from_nominal_table(mut nominal: toml::Table) -> Result<NominalFile, ConfigError> {
        let friction = match nominal.remove("friction") {
            Some(toml::Value::Table(t)) => {
                let f: NominalFriction = from_table(t).map_err(|e| e.within("friction"))?;
                f.validate()?;
                Some(f)
            }
            Some(_) => {
                return Err(ConfigError::new(
                    "friction",
                    "must be a table { viscous, coulomb }",
                ));
            }
            None => None,
        };
        let valid: Vec<&str> = NOMINAL_KEYS.iter().copied().chain(["friction"]).collect();
        refuse_unknown(&nominal, &valid, "a nominal file's [nominal]")?;
        let keys: NominalKeys = from_table(nominal)?;
        Ok(NominalFile { keys, friction })
    }

    /// Reads a nominal file (bounded); errors name the file and the key.
    pub fn read(path: &Path) -> Result<NominalFile, ConfigError> {
        Self::read_table(path).map(|(file, _)| file)
    }

    /// [`Self::read`], and the table the keys came from (`nominal` or `plant`).
    fn read_table(path: &Path) -> Result<(NominalFile, &'static str), ConfigError> {
        let text = crate::input::read_text(path, "nominal")?;
        if text.len() as u64 > Self::MAX_BYTES {
            return Err(ConfigError::new(
                "file",
                format!("{}: larger than {} bytes", path.display(), Self::MAX_BYTES),
            ));
        }
        Self::parse_table(&text).map_err(|e| {
            ConfigError::new(
                "file",
                format!("{}: {}: {}", path.display(), e.path, e.message),
            )
        })
    }

    /// The file as TOML text (a `[nominal]` table), the form [`NominalFile::parse`] reads.
    pub fn to_toml(&self) -> Result<String, String> {
        #[derive(Serialize)]
        struct Table<'a> {
            #[serde(flatten)]
            keys: &'a NominalKeys,
            #[serde(skip_serializing_if = "Option::is_none")]
            friction: &'a Option<NominalFriction>,
        }
        #[derive(Serialize)]
        struct File<'a> {
            nominal: Table<'a>,
        }
        toml::to_string(&File {
            nominal: Table {
                keys: &self.keys,
                friction: &self.friction,
            },
        })
        .map_err(|e| e.to_string())
    }
}

/// A `from` file's keys and the table they came from (`nominal` or `plant`).
type FileKeys = (NominalKeys, &'static str);

/// `[controller.nominal]`: the controller's model (SPEC §9).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NominalConfig {
    /// Absolute keys given directly.
    #[serde(flatten)]
    pub keys: NominalKeys,
    /// A nominal file, relative to the config file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from: Option<PathBuf>,
    /// M̂ uses mass × mass_scale.
    pub mass_scale: f64,
    /// M̂ uses inertia × inertia_scale.
    pub inertia_scale: f64,
}

impl Default for NominalConfig {
    fn default() -> Self {
        Self {
            keys: NominalKeys::default(),
            from: None,
            mass_scale: 1.0,
            inertia_scale: 1.0,
        }
    }
}

impl<'de> Deserialize<'de> for NominalConfig {
    /// One table: `from`, the scales and the absolute keys.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let table = toml::Table::deserialize(d)?;
        Self::from_toml(table).map_err(|e| D::Error::custom(marked_error(&e)))
    }
}

fn number(value: &toml::Value, key: &str) -> Result<f64, ConfigError> {
    value
        .as_float()
        .or_else(|| value.as_integer().map(|i| i as f64))
        .ok_or_else(|| ConfigError::new(key, "must be a number"))
}

impl NominalConfig {
    fn from_toml(mut table: toml::Table) -> Result<Self, ConfigError> {
        let mut out = Self::default();
        if let Some(v) = table.remove("mass_scale") {
            out.mass_scale = number(&v, "mass_scale")?;
        }
        if let Some(v) = table.remove("inertia_scale") {
            out.inertia_scale = number(&v, "inertia_scale")?;
        }
        match table.remove("from") {
            Some(toml::Value::String(s)) => out.from = Some(PathBuf::from(s)),
            Some(_) => return Err(ConfigError::new("from", "must be a file name (string)")),
            None => {}
        }
        let valid: Vec<&str> = NOMINAL_CONFIG_KEYS
            .iter()
            .chain(NOMINAL_KEYS.iter())
            .copied()
            .collect();
        refuse_unknown(&table, &valid, "[controller.nominal]")?;
        out.keys = from_table(table)?;
        Ok(out)
    }

    /// The absolute keys in effect: the direct ones over the `from` file's.
    pub fn resolved_keys(&self, base_dir: &Path) -> Result<NominalKeys, ConfigError> {
        Ok(self.resolve(base_dir)?.0)
    }

    /// The keys in effect and the `from` file's own keys with the table they came from
    /// (`nominal` or `plant`), if there is a file.
    fn resolve(&self, base_dir: &Path) -> Result<(NominalKeys, Option<FileKeys>), ConfigError> {
        match &self.from {
            None => Ok((self.keys.clone(), None)),
            Some(path) => {
                let (file, table) = NominalFile::read_table(&base_dir.join(path))
                    .map_err(|e| ConfigError::new("nominal.from", e.message))?;
                Ok((self.keys.or(&file.keys), Some((file.keys, table))))
            }
        }
    }

    /// An error of the resolved keys (path relative to `nominal`), below `nominal`: at
    /// `nominal.from`, naming the key in the file and the file as given, if the value came
    /// from the file.
    fn locate(&self, file: Option<&FileKeys>, e: ConfigError) -> ConfigError {
        if e.path.starts_with("nominal") {
            return e;
        }
        let in_file = file.filter(|(f, _)| !self.keys.gives(&e.path) && f.gives(&e.path));
        match (&self.from, in_file) {
            (Some(path), Some((_, table))) => {
                let key = if e.path.is_empty() {
                    table.to_string()
                } else {
                    format!("{table}.{}", e.path)
                };
                ConfigError::new(
                    "nominal.from",
                    format!("{key} in {}: {}", path.display(), e.message),
                )
            }
            _ => e.within("nominal"),
        }
    }

    /// The controller's rigid-body model (before the scales), with its key-path errors.
    ///
    /// Absent keys take the plant's as its config gives them; the payload too, unless the
    /// body comes from a file's `[nominal]` (an identified body includes the payload).
    pub fn platform(&self, ctx: &BuildContext<'_>) -> Result<StewartPlatform, ConfigError> {
        let (keys, file) = self.resolve(ctx.base_dir)?;
        let identified = file
            .as_ref()
            .is_some_and(|(f, table)| *table == "nominal" && f.has_mass_properties());
        let body = if identified && keys.payload.is_none() {
            BodyKeys {
                payload: None,
                ..ctx.body.clone()
            }
        } else {
            ctx.body.clone()
        };
        keys.model(ctx.plant, &body)
            .map_err(|e| self.locate(file.as_ref(), e))
    }

    /// The controller's model: the absolute keys over the plant's, then the scales.
    pub fn model(&self, ctx: &BuildContext<'_>) -> Result<NominalModel, ConfigError> {
        let platform = self.platform(ctx)?;
        NominalModel::perturbed(&platform, self.mass_scale, self.inertia_scale)
            .map_err(|e| super::smc_config_error(e).within("nominal"))
    }

    /// The geometry and encoder offsets the controller's estimator uses (its own model's;
    /// `None` offsets take the plant's).
    pub fn sensing(&self, ctx: &BuildContext<'_>) -> Result<SensingModel, ConfigError> {
        let (keys, file) = self.resolve(ctx.base_dir)?;
        let geometry = keys
            .geometry(ctx.plant.geometry())
            .map_err(|e| self.locate(file.as_ref(), e))?;
        Ok(SensingModel {
            geometry: Some(geometry),
            leg_offsets: keys.leg_offsets,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names serde's own unknown-field message lists for `NominalKeys`.
    fn serde_fields() -> Vec<String> {
        let mut table = toml::Table::new();
        table.insert("zzz".into(), toml::Value::Integer(1));
        let err = from_table::<NominalKeys>(table).unwrap_err();
        let list = err.message.split("expected one of").nth(1).unwrap();
        list.split(',')
            .map(|f| f.trim().trim_matches('`').to_string())
            .collect()
    }

    #[test]
    fn the_key_lists_name_every_field_serde_accepts() {
        let fields = serde_fields();
        assert_eq!(fields, NOMINAL_KEYS.map(String::from).to_vec());
        // Every listed key is accepted: a table of each with a bad type fails at that key,
        // not as unknown.
        for key in NOMINAL_CONFIG_KEYS.iter().chain(NOMINAL_KEYS.iter()) {
            let mut table = toml::Table::new();
            table.insert((*key).into(), toml::Value::Boolean(true));
            let err = NominalConfig::from_toml(table).unwrap_err();
            assert!(err.path.starts_with(key), "{key}: {err}");
            assert!(!err.message.contains("unknown key"), "{key}: {err}");
        }
    }

    #[test]
    fn an_unknown_key_lists_every_valid_one() {
        let mut table = toml::Table::new();
        table.insert("bogus".into(), toml::Value::Integer(1));
        let err = NominalConfig::from_toml(table.clone()).unwrap_err();
        assert_eq!(err.path, "bogus");
        for key in NOMINAL_CONFIG_KEYS.iter().chain(NOMINAL_KEYS.iter()) {
            assert!(err.message.contains(&format!(" {key}")), "{key}: {err}");
        }
        let err = NominalFile::from_nominal_table(table).unwrap_err();
        assert_eq!(err.path, "bogus");
        for key in NOMINAL_KEYS.iter().chain(["friction"].iter()) {
            assert!(err.message.contains(&format!(" {key}")), "{key}: {err}");
        }
        assert!(!err.message.contains("mass_scale"), "{err}");
    }
}
