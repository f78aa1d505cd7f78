//! Geometry files: the `[plant]` keys `stewart calibrate` writes (`base_anchors`,
//! `platform_anchors`, `leg_offsets`), which `[plant] from` and `[controller.nominal] from`
//! read (SPEC §13).

use super::Anchors;
use crate::ConfigError;
use crate::component::{from_table, parse_toml};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The keys a geometry file's `[plant]` holds.
pub const GEOMETRY_FILE_KEYS: [&str; 3] = ["base_anchors", "platform_anchors", "leg_offsets"];

/// Most bytes a geometry file may have.
pub const MAX_GEOMETRY_FILE_BYTES: u64 = 1024 * 1024;

/// The `[plant]` table of a geometry file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryKeys {
    /// aᵢ in frame A, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_anchors: Option<Anchors>,
    /// bᵢᴮ in the platform frame, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_anchors: Option<Anchors>,
    /// Encoder offsets δᵢ, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_offsets: Option<[f64; 6]>,
}

impl GeometryKeys {
    /// The keys of a geometry file's `[plant]` table; an unknown key lists the valid ones
    /// (errors relative to the table).
    pub fn from_plant_table(table: toml::Table) -> Result<GeometryKeys, ConfigError> {
        if let Some(key) = table
            .keys()
            .find(|k| !GEOMETRY_FILE_KEYS.contains(&k.as_str()))
        {
            return Err(ConfigError::new(
                key.as_str(),
                format!(
                    "unknown key `{key}`; a geometry file's [plant] takes: {}",
                    GEOMETRY_FILE_KEYS.join(", ")
                ),
            ));
        }
        from_table(table)
    }

    /// Parses a geometry file: `[plant]` and an optional `[report]` (errors name the key
    /// below the file's top level, `plant.base_anchors`, ...).
    pub fn parse(text: &str) -> Result<GeometryKeys, ConfigError> {
        let mut table = parse_toml(text)?;
        table.remove("report");
        let plant = match table.remove("plant") {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(ConfigError::new("plant", "must be a table")),
            None => return Err(ConfigError::new("plant", "missing table [plant]")),
        };
        if let Some(key) = table.keys().next() {
            return Err(ConfigError::new(
                key.as_str(),
                "unknown table; a geometry file holds only [plant] (and [report])",
            ));
        }
        Self::from_plant_table(plant).map_err(|e| e.within("plant"))
    }

    /// Reads a geometry file (bounded); errors are at `file`, naming the file and the key.
    pub fn read(path: &Path) -> Result<GeometryKeys, ConfigError> {
        let text = crate::input::read_text(path, "geometry")?;
        if text.len() as u64 > MAX_GEOMETRY_FILE_BYTES {
            return Err(ConfigError::new(
                "file",
                format!(
                    "{}: larger than {MAX_GEOMETRY_FILE_BYTES} bytes",
                    path.display()
                ),
            ));
        }
        Self::parse(&text).map_err(|e| {
            ConfigError::new(
                "file",
                format!("{}: {}: {}", path.display(), e.path, e.message),
            )
        })
    }

    /// Whether the file gives anchors.
    pub fn has_anchors(&self) -> bool {
        self.base_anchors.is_some() || self.platform_anchors.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_geometry_file_holds_the_calibrated_keys_only() {
        let keys = GeometryKeys::parse(
            "[plant]\nleg_offsets = [0.0, 1e-3, 0.0, 0.0, 0.0, 0.0]\n[report]\nrms_after = 1e-7\n",
        )
        .unwrap();
        assert_eq!(keys.leg_offsets, Some([0.0, 1e-3, 0.0, 0.0, 0.0, 0.0]));
        let e = GeometryKeys::parse("[plant]\nmass = 1.0\n").unwrap_err();
        assert_eq!(e.path, "plant.mass");
        assert!(
            e.message
                .contains("takes: base_anchors, platform_anchors, leg_offsets"),
            "{e}"
        );
        let e = GeometryKeys::parse("[nominal]\nmass = 1.0\n").unwrap_err();
        assert_eq!(e.path, "plant");
        let e = GeometryKeys::parse("[plant]\nleg_offsets = [0.0]\n").unwrap_err();
        assert!(e.path.starts_with("plant.leg_offsets"), "{e}");
    }
}
