//! The result files of `stewart tune`: the tuned `.fis` files, `table.txt`, `history.csv`
//! and `summary.json`.

use std::path::{Path, PathBuf};

use serde::Serialize;
use stewart_fuzzy::Fis;
use stewart_fuzzy::paper::{self, RuleTable};
use stewart_tuning::{Polling, write_history_csv};

use super::{RangeOutcome, ScenarioCost, TuneError, TuneOutcome};

/// The tuned systems next to the start systems: a paper-shaped system as the paper's
/// Tables 1–2, any other two-input grid as its own grid, anything else as a rule list; then
/// each tuned output range.
pub fn format_tables(outcome: &TuneOutcome) -> String {
    let mut s = String::new();
    for (symbol, start, tuned) in [
        ("alpha", &outcome.start_systems.0, &outcome.tuned_systems.0),
        ("Gamma", &outcome.start_systems.1, &outcome.tuned_systems.1),
    ] {
        let (Some(start), Some(tuned)) = (start, tuned) else {
            continue;
        };
        let left = format_system(tuned);
        let right = format_system(start);
        // At least two spaces between the tables, 32 columns as for the paper's.
        let width = left.lines().map(|l| l.chars().count()).max().unwrap_or(0) + 2;
        let width = width.max(32);
        let heading = format!("{symbol} (tuned)");
        let start_name = outcome.options.start.name();
        s.push_str(&format!(
            "{heading:<width$}{symbol} (start: {start_name})\n"
        ));
        let (l, r): (Vec<&str>, Vec<&str>) = (left.lines().collect(), right.lines().collect());
        for k in 0..l.len().max(r.len()) {
            let (a, b) = (l.get(k).unwrap_or(&""), r.get(k).unwrap_or(&""));
            s.push_str(format!("{a:<width$}{b}").trim_end());
            s.push('\n');
        }
        s.push('\n');
    }
    for r in &outcome.ranges {
        s.push_str(&format!(
            "{} output range: [{}, {}] -> [{}, {}]\n",
            r.system, r.start[0], r.start[1], r.tuned[0], r.tuned[1]
        ));
    }
    s
}

/// One system's rules: the paper's table, a two-input grid, or a rule list.
fn format_system(fis: &Fis) -> String {
    if let Some(table) = paper::rule_table(fis) {
        return paper::format_table(&table);
    }
    grid(fis).unwrap_or_else(|| rule_list(fis))
}

/// Rows = first input's sets, columns = second input's, entries = output set names; `None`
/// unless every rule is one AND cell of a two-input grid.
fn grid(fis: &Fis) -> Option<String> {
    let d = fis.definition();
    if d.inputs.len() != 2 || d.outputs.len() != 1 {
        return None;
    }
    let (rows, cols) = (&d.inputs[0].mfs, &d.inputs[1].mfs);
    let mut cells = vec![vec![None; cols.len()]; rows.len()];
    for r in &d.rules {
        let (a, b) = (r.antecedents[0], r.antecedents[1]);
        if a < 1 || b < 1 || r.connection != stewart_fuzzy::Connection::And {
            return None;
        }
        let cell = cells.get_mut(a as usize - 1)?.get_mut(b as usize - 1)?;
        if cell.is_some() {
            return None;
        }
        *cell = Some(r.consequents[0]);
    }
    let out = &d.outputs[0].mfs;
    let name = |c: Option<i32>| {
        c.and_then(|c| out.get((c as usize).wrapping_sub(1)))
            .map_or("-", |m| m.name.as_str())
    };
    let width = out
        .iter()
        .map(|m| m.name.len())
        .chain(cols.iter().map(|m| m.name.len()))
        .max()
        .unwrap_or(1)
        .max(3);
    let corner = format!("{} \\ {}", d.inputs[0].name, d.inputs[1].name);
    let first = rows.iter().map(|m| m.name.len()).max().unwrap_or(0);
    let first = first.max(corner.len());
    let mut s = format!("{corner:<first$}");
    for c in cols {
        s.push_str(&format!(" {:>width$}", c.name));
    }
    s.push('\n');
    for (row, mf) in cells.iter().zip(rows) {
        s.push_str(&format!("{:<first$}", mf.name));
        for &c in row {
            s.push_str(&format!(" {:>width$}", name(c)));
        }
        s.push('\n');
    }
    Some(s)
}

/// Every rule as `IF … THEN …`, in the system's rule order.
fn rule_list(fis: &Fis) -> String {
    let d = fis.definition();
    let mut s = String::new();
    for (k, r) in d.rules.iter().enumerate() {
        let mut parts = Vec::new();
        for (v, &a) in d.inputs.iter().zip(&r.antecedents) {
            if a != 0 {
                let set = v
                    .mfs
                    .get(a.unsigned_abs() as usize - 1)
                    .map_or("?", |m| m.name.as_str());
                let not = if a < 0 { "not " } else { "" };
                parts.push(format!("{} is {not}{set}", v.name));
            }
        }
        let out = &d.outputs[0];
        let c = r.consequents[0];
        let set = out
            .mfs
            .get((c as usize).wrapping_sub(1))
            .map_or("?", |m| m.name.as_str());
        s.push_str(&format!(
            "{:>3}: IF {} THEN {} is {set}\n",
            k + 1,
            parts.join(" and "),
            out.name
        ));
    }
    s
}

/// The Monte Carlo part of `summary.json`.
#[derive(Debug, Serialize)]
struct DrawsSummary {
    n: usize,
    seed: u64,
    statistic: &'static str,
    failure_cost: f64,
}

/// `summary.json` of a tuning.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    config: Option<String>,
    controller: &'a str,
    system: &'static str,
    systems: Vec<SystemSummary>,
    start: &'static str,
    scenarios: &'a [String],
    draws: Option<DrawsSummary>,
    statistic: &'static str,
    metrics: &'a serde_json::Value,
    duration_s: f64,
    optimizer: &'static str,
    polling: &'static str,
    max_evaluations: usize,
    ranges: &'a [RangeOutcome],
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

/// One tuned system in `summary.json`: its shape and tuned consequents, in rule order.
#[derive(Debug, Serialize)]
struct SystemSummary {
    gain: &'static str,
    rules: usize,
    output_sets: usize,
    consequents: Vec<i32>,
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

/// Writes the results of a tuning into `dir`: `tuned_<alpha|gamma>.fis` (the tuned systems,
/// of their own size, with their tuned output ranges), `table.txt`, `history.csv` and
/// `summary.json` (the application draws the figures).
/// The files a tuning writes into `--out` (and removes first): results and figures.
pub const TUNE_OUTPUTS: [&str; 10] = [
    "tuned_alpha.fis",
    "tuned_gamma.fis",
    "table.txt",
    "history.csv",
    "summary.json",
    "convergence.png",
    "surface_alpha.png",
    "surface_alpha.csv",
    "surface_gamma.png",
    "surface_gamma.csv",
];

/// The manifest of a tuning's own files in its folder, one name a line: a later tuning
/// removes only these (a user's own `tuned_alpha.fis` there stays).
pub const TUNE_MANIFEST: &str = ".stewart-tune-files";

/// The `.fis` files a config names (any string value ending in `.fis`, relative to the
/// config's folder); unreadable configs give none (their own error comes later).
pub fn fis_inputs(config: &std::path::Path) -> Vec<PathBuf> {
    fn walk(v: &toml::Value, base: &std::path::Path, out: &mut Vec<PathBuf>) {
        match v {
            toml::Value::String(s) if s.ends_with(".fis") => out.push(base.join(s)),
            toml::Value::Array(a) => a.iter().for_each(|v| walk(v, base, out)),
            toml::Value::Table(t) => t.values().for_each(|v| walk(v, base, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    let Ok(text) = stewart_config::input::read_text(config, "config") else {
        return out;
    };
    if let Ok(value) = text.parse::<toml::Table>() {
        let base = config.parent().unwrap_or(std::path::Path::new("."));
        walk(&toml::Value::Table(value), base, &mut out);
    }
    out
}

/// The names an earlier tuning recorded in `dir`'s manifest (only names of
/// [`TUNE_OUTPUTS`]: the manifest cannot make tuning remove anything else).
pub fn own_outputs(dir: &std::path::Path) -> Vec<&'static str> {
    let text =
        stewart_config::input::read_text(&dir.join(TUNE_MANIFEST), "manifest").unwrap_or_default();
    TUNE_OUTPUTS
        .into_iter()
        .filter(|name| text.lines().any(|l| l.trim() == *name))
        .collect()
}

/// Records the files this tuning wrote in `dir`'s manifest.
pub fn write_manifest(dir: &std::path::Path, files: &[&PathBuf]) -> Result<(), TuneError> {
    let mut text = String::new();
    for f in files {
        if let Some(name) = f.file_name().and_then(|n| n.to_str()) {
            text.push_str(name);
            text.push('\n');
        }
    }
    let path = dir.join(TUNE_MANIFEST);
    std::fs::write(&path, text).map_err(|e| TuneError::file(&path, e))
}

/// Removes the files an earlier tuning wrote into `dir` ([`own_outputs`]), except one of
/// `inputs` (the result of that tuning that this one reads).
pub fn remove_own_outputs(dir: &std::path::Path, inputs: &[PathBuf]) -> Result<(), TuneError> {
    for name in own_outputs(dir) {
        let file = dir.join(name);
        if inputs
            .iter()
            .any(|p| stewart_sim::outputs::same_file(&file, p))
        {
            continue;
        }
        match std::fs::remove_file(&file) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(TuneError::file(&file, e)),
        }
    }
    Ok(())
}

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
    let text = serde_json::to_string_pretty(&summary_of(outcome))
        .map_err(|e| TuneError::file(&summary, e))?;
    std::fs::write(&summary, text + "\n").map_err(|e| TuneError::file(&summary, e))?;
    Ok(TuneFiles {
        fis: fis_files,
        table,
        history,
        summary,
    })
}

/// The contents of `summary.json`.
fn summary_of(outcome: &TuneOutcome) -> Summary<'_> {
    let o = &outcome.options;
    let final_cost = outcome.result.best_cost;
    let (alpha, gamma) = &outcome.tuned_systems;
    let systems = [("alpha", alpha), ("gamma", gamma)]
        .into_iter()
        .filter_map(|(gain, fis)| {
            let d = fis.as_ref()?.definition();
            Some(SystemSummary {
                gain,
                rules: d.rules.len(),
                output_sets: d.outputs[0].mfs.len(),
                consequents: d.rules.iter().map(|r| r.consequents[0]).collect(),
            })
        })
        .collect();
    Summary {
        config: outcome.config.as_ref().map(|p| p.display().to_string()),
        controller: &outcome.controller,
        system: o.system.name(),
        systems,
        start: o.start.name(),
        scenarios: &outcome.scenarios,
        draws: o.montecarlo.map(|m| DrawsSummary {
            n: m.draws,
            seed: outcome.seed.unwrap_or(0),
            statistic: m.statistic.name(),
            failure_cost: o.failure_cost,
        }),
        statistic: o.montecarlo.map_or("single run", |m| m.statistic.name()),
        metrics: &outcome.metrics,
        duration_s: outcome.duration,
        optimizer: "pattern-search",
        polling: match o.polling {
            Polling::Complete => "complete",
            Polling::Opportunistic => "opportunistic",
        },
        max_evaluations: o.max_evaluations,
        ranges: &outcome.ranges,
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
    }
}
