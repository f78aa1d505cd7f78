//! Rule consequents of 5×5 fuzzy rule tables as a bounded integer vector: the variables of
//! the paper's tuning step (25 per system, 50 for αΓ).
//!
//! A [`RuleTable`] holds output-set indices 1..=5 (VS, S, M, B, VB), rows for the first input
//! e = NB…PB and columns for the second input ė = NB…PB, as in the paper's Tables 1–2 and
//! `stewart_fuzzy::paper`. The vector is the table in row-major order; for [`System::Both`]
//! the α table comes first (entries 0..25), then the Γ table (entries 25..50).

use std::str::FromStr;

use stewart_fuzzy::Fis;
pub use stewart_fuzzy::paper::RuleTable;
use stewart_fuzzy::paper::{
    ALL_MEDIUM, ALPHA_TABLE, GAMMA_TABLE, alpha_system, gamma_system, rule_table,
};

use crate::errors::TuningError;
use crate::pattern_search::PatternSearchOptions;

/// Number of rules of one table.
const RULES: usize = 25;
/// Smallest consequent index (VS).
const MIN_CONSEQUENT: i64 = 1;
/// Largest consequent index (VB).
const MAX_CONSEQUENT: i64 = 5;

/// Which fuzzy system's consequents are tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum System {
    /// The 25 consequents of the α (sliding-surface slope) system.
    Alpha,
    /// The 25 consequents of the Γ (reaching gain) system.
    Gamma,
    /// All 50: α first, then Γ.
    Both,
}

impl System {
    /// Number of variables: 25 or 50.
    pub fn dimension(self) -> usize {
        match self {
            Self::Alpha | Self::Gamma => RULES,
            Self::Both => 2 * RULES,
        }
    }

    /// The spelling used on the command line: `alpha`, `gamma` or `both`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Alpha => "alpha",
            Self::Gamma => "gamma",
            Self::Both => "both",
        }
    }

    /// Whether the α table is part of the vector.
    pub fn has_alpha(self) -> bool {
        matches!(self, Self::Alpha | Self::Both)
    }

    /// Whether the Γ table is part of the vector.
    pub fn has_gamma(self) -> bool {
        matches!(self, Self::Gamma | Self::Both)
    }
}

impl FromStr for System {
    type Err = TuningError;

    /// Parses `alpha`, `gamma` or `both` (also `alphaGamma`), case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "alpha" => Ok(Self::Alpha),
            "gamma" => Ok(Self::Gamma),
            "both" | "alphagamma" => Ok(Self::Both),
            _ => Err(TuningError::UnknownName {
                kind: "system",
                name: s.to_owned(),
                expected: "alpha, gamma, both",
            }),
        }
    }
}

/// Where the search starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Start {
    /// The paper's tuned tables (Table 2 for α, Table 1 for Γ).
    Paper,
    /// Every consequent M: the fuzzy controller reproduces the fixed SMC.
    AllMedium,
}

impl Start {
    /// The spelling used on the command line: `paper` or `all-m`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::AllMedium => "all-m",
        }
    }
}

impl FromStr for Start {
    type Err = TuningError;

    /// Parses `paper` or `all-m` (also `all-medium`), case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "paper" => Ok(Self::Paper),
            "all-m" | "all-medium" | "allmedium" => Ok(Self::AllMedium),
            _ => Err(TuningError::UnknownName {
                kind: "start",
                name: s.to_owned(),
                expected: "paper, all-m",
            }),
        }
    }
}

/// The tables a consequent vector stands for; `None` = that system is not tuned (keeps
/// whatever the controller uses without it, e.g. its fixed gain).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RuleTables {
    /// The α table, if tuned.
    pub alpha: Option<RuleTable>,
    /// The Γ table, if tuned.
    pub gamma: Option<RuleTable>,
}

/// The fuzzy systems built from [`RuleTables`]; `None` where no table was given.
#[derive(Debug, Clone)]
pub struct FuzzySystems {
    /// The α system (output `alpha`).
    pub alpha: Option<Fis>,
    /// The Γ system (output `gamma`).
    pub gamma: Option<Fis>,
}

impl RuleTables {
    /// Builds the paper-shaped Mamdani systems (`stewart_fuzzy::paper::{alpha_system,
    /// gamma_system}`) with the given output ranges, e.g. `stewart_fuzzy::paper::ALPHA_RANGE`.
    pub fn to_systems(
        &self,
        alpha_range: (f64, f64),
        gamma_range: (f64, f64),
    ) -> Result<FuzzySystems, TuningError> {
        Ok(FuzzySystems {
            alpha: self
                .alpha
                .as_ref()
                .map(|t| alpha_system(alpha_range, t))
                .transpose()?,
            gamma: self
                .gamma
                .as_ref()
                .map(|t| gamma_system(gamma_range, t))
                .transpose()?,
        })
    }

    /// Reads the tables back from paper-shaped systems (e.g. loaded from `.fis` files).
    pub fn from_systems(alpha: Option<&Fis>, gamma: Option<&Fis>) -> Result<Self, TuningError> {
        let read = |fis: Option<&Fis>, table: &'static str| {
            fis.map(|f| rule_table(f).ok_or(TuningError::NotARuleTable { table }))
                .transpose()
        };
        Ok(Self {
            alpha: read(alpha, "alpha")?,
            gamma: read(gamma, "gamma")?,
        })
    }
}

/// The rule-consequent tuning problem of one system: bounds 1..=5 on 25 or 50 variables,
/// start points, and the vector ↔ table mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RuleConsequentProblem {
    system: System,
}

impl RuleConsequentProblem {
    /// The problem for `system`.
    pub fn new(system: System) -> Self {
        Self { system }
    }

    /// Number of variables (25 or 50).
    pub fn dimension(&self) -> usize {
        self.system.dimension()
    }

    /// Lower bounds: 1 (VS) everywhere.
    pub fn lower_bounds(&self) -> Vec<i64> {
        vec![MIN_CONSEQUENT; self.dimension()]
    }

    /// Upper bounds: 5 (VB) everywhere.
    pub fn upper_bounds(&self) -> Vec<i64> {
        vec![MAX_CONSEQUENT; self.dimension()]
    }

    /// Pattern-search options for this problem: the bounds 1..=5, an initial mesh of 2 (the
    /// first polls from M reach VS and VB, then the mesh contracts to 1 for single-set steps;
    /// MATLAB's default of 1 would stop at the first 1-step local minimum), the rest default.
    pub fn search_options(&self) -> PatternSearchOptions {
        let mut options = PatternSearchOptions::new(self.lower_bounds(), self.upper_bounds());
        options.initial_mesh_size = 2;
        options
    }

    /// The tables a start stands for (for the systems this problem tunes).
    pub fn start_tables(&self, start: Start) -> RuleTables {
        let (alpha, gamma) = match start {
            Start::Paper => (ALPHA_TABLE, GAMMA_TABLE),
            Start::AllMedium => (ALL_MEDIUM, ALL_MEDIUM),
        };
        RuleTables {
            alpha: self.system.has_alpha().then_some(alpha),
            gamma: self.system.has_gamma().then_some(gamma),
        }
    }

    /// The start vector.
    pub fn start(&self, start: Start) -> Vec<i64> {
        let tables = self.start_tables(start);
        tables
            .alpha
            .iter()
            .chain(tables.gamma.iter())
            .flatten()
            .flatten()
            .map(|&v| i64::from(v))
            .collect()
    }

    /// Maps a consequent vector to its table(s); rejects a wrong length or an index outside 1..=5.
    pub fn decode(&self, x: &[i64]) -> Result<RuleTables, TuningError> {
        let expected = self.dimension();
        if x.len() != expected {
            return Err(TuningError::ConsequentLengthMismatch {
                system: self.system.name(),
                expected,
                got: x.len(),
            });
        }
        let table_at = |offset: usize| -> Result<RuleTable, TuningError> {
            let mut table = [[0u8; 5]; 5];
            for (k, &value) in x[offset..offset + RULES].iter().enumerate() {
                if !(MIN_CONSEQUENT..=MAX_CONSEQUENT).contains(&value) {
                    return Err(TuningError::ConsequentOutOfRange {
                        index: offset + k,
                        value,
                    });
                }
                // In 1..=5, so the narrowing is exact.
                table[k / 5][k % 5] = value as u8;
            }
            Ok(table)
        };
        Ok(match self.system {
            System::Alpha => RuleTables {
                alpha: Some(table_at(0)?),
                gamma: None,
            },
            System::Gamma => RuleTables {
                alpha: None,
                gamma: Some(table_at(0)?),
            },
            System::Both => RuleTables {
                alpha: Some(table_at(0)?),
                gamma: Some(table_at(RULES)?),
            },
        })
    }

    /// Maps table(s) to the consequent vector; the tables this system tunes must be present
    /// and hold indices 1..=5 (tables it does not tune are ignored).
    pub fn encode(&self, tables: &RuleTables) -> Result<Vec<i64>, TuningError> {
        let mut x = Vec::with_capacity(self.dimension());
        let mut push = |table: Option<&RuleTable>, name: &'static str| -> Result<(), TuningError> {
            let table = table.ok_or(TuningError::MissingTable {
                system: self.system.name(),
                table: name,
            })?;
            for &value in table.iter().flatten() {
                let value = i64::from(value);
                if !(MIN_CONSEQUENT..=MAX_CONSEQUENT).contains(&value) {
                    return Err(TuningError::ConsequentOutOfRange {
                        index: x.len(),
                        value,
                    });
                }
                x.push(value);
            }
            Ok(())
        };
        if self.system.has_alpha() {
            push(tables.alpha.as_ref(), "alpha")?;
        }
        if self.system.has_gamma() {
            push(tables.gamma.as_ref(), "gamma")?;
        }
        Ok(x)
    }
}
