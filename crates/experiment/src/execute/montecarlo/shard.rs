//! Shards of a Monte Carlo (SPEC §15): [`run_shard`] runs shard K of N, the draws i with
//! i mod N = K − 1 of every scenario × controller, into a shard folder; [`merge_shards`]
//! joins the N folders into the files of the whole run, byte for byte.
//!
//! Draw i of every scenario × controller goes to shard (i mod N) + 1, so the draws are dealt
//! round-robin: every shard gets ⌊draws / N⌋ or one more, the same draws meet every
//! controller in one shard, and draw i's row does not depend on N (it depends only on the
//! seed, i and the vary list, [`crate::montecarlo`]).
//!
//! A shard folder holds
//! - [`SHARD_DRAWS`], one JSON line per row of the shard in the order of `montecarlo.csv`
//!   (runs in experiment order, draws ascending): the run and draw, the status, the cells of
//!   its `montecarlo.csv` row, its summary values and its e(t) samples, numbers as Rust's
//!   round-trip text. This is all the merge reads of the draws.
//! - `montecarlo.csv`, the shard's own rows with the whole run's header (for a look at one
//!   shard; the merge does not read it);
//! - [`SHARD_MANIFEST`], written last, once the draws are done: the format, the
//!   experiment's hash ([`Experiment::hash`]), K, N, whether it completed, its number of rows
//!   and the [`MonteCarloPlan`] (draws, seed, scenarios, controllers, CSV header, time grids);
//! - with `keep_logs`, the logs of its draws (`<scenario>/<controller>/draw-<i>/`), which
//!   stay there.

use super::output::{CsvOut, remove_files};
use super::{
    DrawRow, MONTECARLO_CSV, MONTECARLO_OUTPUTS, MonteCarloPlan, MonteCarloReport,
    MonteCarloWriter, SUMMARY_METRICS, montecarlo_spec, remove_kept_logs, run_draws,
};
use crate::RuntimeError;
use crate::experiment::Experiment;
use crate::montecarlo::MAX_RUNS;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use stewart_sim::run_dir::PARTIAL;
use stewart_sim::signals;

/// The manifest of a shard folder, TOML.
pub const SHARD_MANIFEST: &str = "shard.toml";
/// The rows of a shard, JSON lines.
pub const SHARD_DRAWS: &str = "shard-draws.jsonl";
/// The files a shard writes at the root of its folder besides `montecarlo.csv`, removed first.
pub const SHARD_OUTPUTS: [&str; 2] = [SHARD_MANIFEST, SHARD_DRAWS];
/// The version of the shard folder's files.
const FORMAT: u32 = 1;

/// Shard K of N (1 ≤ K ≤ N ≤ [`MAX_RUNS`]), written `K/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Shard {
    k: u64,
    n: u64,
}

impl Shard {
    /// Shard `k` of `n`; an error unless 1 ≤ k ≤ n ≤ [`MAX_RUNS`].
    pub fn new(k: u64, n: u64) -> Result<Shard, ShardSpecError> {
        let given = format!("{k}/{n}");
        let reason = if n == 0 {
            "N is 0".to_string()
        } else if n > MAX_RUNS {
            format!("N = {n} is more than the most draws, {MAX_RUNS}")
        } else if k == 0 {
            "K is 0; shards count from 1".to_string()
        } else if k > n {
            format!("K = {k} is more than N = {n}")
        } else {
            return Ok(Shard { k, n });
        };
        Err(ShardSpecError { given, reason })
    }

    /// K, from 1.
    pub fn index(&self) -> u64 {
        self.k
    }

    /// N.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The draws of this shard among `0..draws`: i with i mod N = K − 1, ascending.
    pub fn draws(&self, draws: u64) -> impl Iterator<Item = u64> + use<> {
        let step = usize::try_from(self.n).unwrap_or(usize::MAX);
        (self.k - 1..draws).step_by(step)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = ShardSpecError;

    /// `K/N`, e.g. `2/10`.
    fn from_str(s: &str) -> Result<Shard, ShardSpecError> {
        let spec = |reason: &str| ShardSpecError {
            given: s.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| spec("not of the form K/N"))?;
        let number = |x: &str, name: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| spec(&format!("{name} `{x}` is not a whole number")))
        };
        let (k, n) = (number(k, "K")?, number(n, "N")?);
        Shard::new(k, n).map_err(|e| spec(&e.reason))
    }
}

/// A `K/N` that is not one.
#[derive(Debug, thiserror::Error)]
#[error("{reason} (a shard is K/N with 1 ≤ K ≤ N, e.g. 2/10; got `{given}`)")]
pub struct ShardSpecError {
    /// What was given.
    pub given: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A shard folder and its shard, as errors name it: `DIR (shard K/N)`.
#[derive(Clone, Debug)]
pub struct ShardAt {
    /// The folder.
    pub dir: PathBuf,
    /// Its shard.
    pub shard: Shard,
}

impl fmt::Display for ShardAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (shard {})", self.dir.display(), self.shard)
    }
}

/// Why a set of shard folders could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// `merge` was given no folder.
    #[error("no shard folders to merge")]
    NoShards,
    /// A folder without a manifest.
    #[error(
        "{}: not a finished shard folder ({reason}); `stewart experiment --shard K/N` writes {SHARD_MANIFEST} once its draws are done",
        dir.display()
    )]
    NotAShard {
        /// The folder.
        dir: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// A manifest that cannot be read or is not a valid one.
    #[error("{}: {SHARD_MANIFEST}: {message}", dir.display())]
    Manifest {
        /// The folder.
        dir: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A shard that was interrupted.
    #[error("{at} is incomplete: {reason}; run that shard again")]
    Incomplete {
        /// The shard.
        at: ShardAt,
        /// Why it stopped.
        reason: String,
    },
    /// Shards of different experiments.
    #[error(
        "shards of different configs: {first} has config hash {first_hash:016x} but {other} has {hash:016x}"
    )]
    ConfigMismatch {
        /// The first shard.
        first: ShardAt,
        /// Its config hash.
        first_hash: u64,
        /// The other shard.
        other: ShardAt,
        /// Its config hash.
        hash: u64,
    },
    /// Shards of different N.
    #[error("shards of different counts: {first} and {other}")]
    CountMismatch {
        /// The first shard.
        first: ShardAt,
        /// The other shard.
        other: ShardAt,
    },
    /// The same K twice.
    #[error("shard {shard} is given twice: {} and {}", first.display(), second.display())]
    Repeated {
        /// The shard.
        shard: Shard,
        /// Its first folder.
        first: PathBuf,
        /// Its second folder.
        second: PathBuf,
    },
    /// Some K of 1..=N missing.
    #[error("missing shard(s) {missing} of {n}; given: {given}")]
    Missing {
        /// The missing K, as `K/N`.
        missing: String,
        /// N.
        n: u64,
        /// The shards given, `K/N (folder)`.
        given: String,
    },
    /// `--out` is a shard folder.
    #[error(
        "--out {} is one of the shard folders (shard {}); merge into another folder",
        at.dir.display(),
        at.shard
    )]
    OutIsShard {
        /// The shard.
        at: ShardAt,
    },
    /// A data file that does not hold what its manifest says.
    #[error("{at}: {SHARD_DRAWS}: {message}")]
    Data {
        /// The shard.
        at: ShardAt,
        /// What is wrong.
        message: String,
    },
    /// Writing the files failed.
    #[error(transparent)]
    Run(#[from] RuntimeError),
}

/// `shard.toml`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    /// The version of the folder's files.
    format: u32,
    /// [`Experiment::hash`], 16 hex digits.
    config_hash: String,
    /// K.
    shard: u64,
    /// N.
    shards: u64,
    /// Whether every draw of the shard ran.
    complete: bool,
    /// The signal that stopped it, if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    interrupted: Option<String>,
    /// Lines of [`SHARD_DRAWS`].
    rows: u64,
    /// What the merge's files need of the experiment.
    plan: MonteCarloPlan,
}

/// One line of [`SHARD_DRAWS`]: a [`DrawRow`] with its numbers as round-trip text.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StoredRow {
    run: usize,
    draw: u64,
    status: String,
    cells: Vec<String>,
    /// The summary values (`NaN`, `inf` as Rust writes them), absent for a failed draw.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    summary: Option<Vec<String>>,
    /// e at each time point: six numbers, space-separated.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    e: Vec<String>,
}

impl StoredRow {
    pub(super) fn new(row: &DrawRow) -> StoredRow {
        StoredRow {
            run: row.run,
            draw: row.draw,
            status: row.status.clone(),
            cells: row.cells.clone(),
            summary: row.summary.map(|v| v.iter().map(f64::to_string).collect()),
            e: row
                .e
                .iter()
                .map(|p| p.map(|x| x.to_string()).join(" "))
                .collect(),
        }
    }

    /// The row, checked against the plan; errors say what is wrong.
    pub(super) fn into_row(self, plan: &MonteCarloPlan) -> Result<DrawRow, String> {
        if self.cells.len() != plan.columns.len() {
            return Err(format!(
                "{} cells where montecarlo.csv has {} columns",
                self.cells.len(),
                plan.columns.len()
            ));
        }
        let summary =
            match self.summary {
                None => None,
                Some(v) => {
                    let values: Vec<f64> = v
                        .iter()
                        .map(|x| x.parse::<f64>().map_err(|_| format!("summary value `{x}`")))
                        .collect::<Result<_, _>>()?;
                    Some(<[f64; SUMMARY_METRICS]>::try_from(values).map_err(|v| {
                        format!("{} summary values, not {SUMMARY_METRICS}", v.len())
                    })?)
                }
            };
        let e = self
            .e
            .iter()
            .map(|point| {
                let x: Vec<f32> = point
                    .split(' ')
                    .map(|x| x.parse::<f32>().map_err(|_| format!("e sample `{x}`")))
                    .collect::<Result<_, _>>()?;
                <[f32; 6]>::try_from(x).map_err(|_| format!("e sample `{point}` is not 6 numbers"))
            })
            .collect::<Result<_, _>>()?;
        Ok(DrawRow {
            run: self.run,
            draw: self.draw,
            cells: self.cells,
            status: self.status,
            summary,
            e,
        })
    }
}

/// What a shard produced.
#[derive(Clone, Debug)]
pub struct ShardReport {
    /// The shard.
    pub shard: Shard,
    /// [`Experiment::hash`] of its experiment.
    pub config_hash: u64,
    /// Rows it holds (scenario × controller × its draws that ran or were skipped).
    pub rows: u64,
    /// Its draws that failed, counted by kind of reason, the first few named.
    pub failed: crate::montecarlo::Failures,
    /// The signal that interrupted it, if one did.
    pub interrupted: Option<i32>,
    /// Its `shard.toml`.
    pub manifest: PathBuf,
    /// Its `shard-draws.jsonl`.
    pub data: PathBuf,
}

/// Runs shard `shard` of the experiment's `[montecarlo]` into the shard folder `out`
/// (module docs): the draws i with i mod N = K − 1 of every scenario × controller, through
/// the same [`run_draws`] as the whole run. An earlier Monte Carlo's or shard's files in
/// `out` and its kept logs are removed first; the manifest comes last, so a folder whose
/// shard did not finish has none. After SIGINT or SIGTERM the manifest says the shard is
/// incomplete (the merge refuses it) and `out/PARTIAL` says so.
pub fn run_shard(
    exp: &Experiment,
    out: &Path,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ShardReport, RuntimeError> {
    let spec = montecarlo_spec(exp)?;
    std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
    remove_files(out, &SHARD_OUTPUTS)?;
    remove_files(out, &MONTECARLO_OUTPUTS)?;
    remove_kept_logs(out)?;
    let plan = MonteCarloPlan::new(exp, spec);
    let items: Vec<(usize, u64)> = (0..plan.run.len())
        .flat_map(|r| shard.draws(plan.draws).map(move |d| (r, d)))
        .collect();
    let mut csv = CsvOut::create(out.join(MONTECARLO_CSV), &plan.columns)?;
    let data_path = out.join(SHARD_DRAWS);
    let file = std::fs::File::create(&data_path).map_err(|e| RuntimeError::io(&data_path, e))?;
    let mut data = BufWriter::new(file);
    let io = |e: std::io::Error| RuntimeError::io(&data_path, e);
    let (mut rows, mut failures) = (0u64, crate::montecarlo::Failures::default());
    let interrupted = run_draws(exp, out, &items, progress, |chunk| {
        for row in chunk {
            csv.row(&row.cells)?;
            serde_json::to_writer(&mut data, &StoredRow::new(&row)).map_err(|e| io(e.into()))?;
            data.write_all(b"\n").map_err(io)?;
            rows += 1;
            if row.summary.is_none() && !row.status.starts_with("not started") {
                let run = &plan.run[row.run];
                failures.push(&run.scenario, &run.controller, row.draw, &row.status);
            }
        }
        csv.flush()?;
        data.flush().map_err(io)
    })?;
    drop(csv);
    data.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)?;
    let config_hash = exp.hash();
    let manifest = Manifest {
        format: FORMAT,
        config_hash: format!("{config_hash:016x}"),
        shard: shard.k,
        shards: shard.n,
        complete: interrupted.is_none(),
        interrupted: interrupted.map(|s| signals::name(s).to_string()),
        rows,
        plan,
    };
    let text = toml::to_string(&manifest)
        .map_err(|e| RuntimeError::Other(format!("cannot write {SHARD_MANIFEST}: {e}")))?;
    let manifest_path = out.join(SHARD_MANIFEST);
    std::fs::write(
        &manifest_path,
        format!(
            "# Shard {shard} of a Monte Carlo (stewart experiment --shard); `stewart merge` joins all {} into the whole run's files.\n{text}",
            shard.n
        ),
    )
    .map_err(|e| RuntimeError::io(&manifest_path, e))?;
    if let Some(sig) = interrupted {
        let partial = out.join(PARTIAL);
        std::fs::write(
            &partial,
            format!(
                "interrupted by {}: shard {shard} is incomplete ({rows} of {} rows); `stewart merge` refuses it, run it again\n",
                signals::name(sig),
                items.len()
            ),
        )
        .map_err(|e| RuntimeError::io(&partial, e))?;
    }
    Ok(ShardReport {
        shard,
        config_hash,
        rows,
        failed: failures,
        interrupted,
        manifest: manifest_path,
        data: data_path,
    })
}

/// A shard folder with its manifest read and checked on its own.
struct ShardDir {
    dir: PathBuf,
    shard: Shard,
    hash: u64,
    manifest: Manifest,
}

impl ShardDir {
    fn read(dir: &Path) -> Result<ShardDir, ShardError> {
        let not_a_shard = |reason: &str| ShardError::NotAShard {
            dir: dir.to_path_buf(),
            reason: reason.to_string(),
        };
        if !dir.is_dir() {
            return Err(not_a_shard("no such folder"));
        }
        let path = dir.join(SHARD_MANIFEST);
        if !path.is_file() {
            return Err(not_a_shard(&format!("no {SHARD_MANIFEST}")));
        }
        let bad = |message: String| ShardError::Manifest {
            dir: dir.to_path_buf(),
            message,
        };
        let text = stewart_config::input::read_text(&path, "shard manifest")
            .map_err(|e| bad(e.message))?;
        let manifest: Manifest = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if manifest.format != FORMAT {
            return Err(bad(format!(
                "format {}, but this stewart reads format {FORMAT}",
                manifest.format
            )));
        }
        let shard = Shard::new(manifest.shard, manifest.shards).map_err(|e| bad(e.to_string()))?;
        let hash = Some(&manifest.config_hash)
            .filter(|h| h.len() == 16)
            .and_then(|h| u64::from_str_radix(h, 16).ok())
            .ok_or_else(|| {
                bad(format!(
                    "config_hash `{}` is not 16 hex digits",
                    manifest.config_hash
                ))
            })?;
        check_plan(&manifest.plan).map_err(bad)?;
        let expected =
            manifest.plan.run.len() as u64 * shard.draws(manifest.plan.draws).count() as u64;
        if manifest.complete && manifest.rows != expected {
            return Err(bad(format!(
                "{} rows, but shard {shard} of {} draws × {} runs has {expected}",
                manifest.rows,
                manifest.plan.draws,
                manifest.plan.run.len()
            )));
        }
        if !manifest.complete {
            return Err(ShardError::Incomplete {
                at: ShardAt {
                    dir: dir.to_path_buf(),
                    shard,
                },
                reason: match &manifest.interrupted {
                    Some(sig) => format!(
                        "interrupted by {sig} after {} of {expected} rows",
                        manifest.rows
                    ),
                    None => format!("{} of {expected} rows", manifest.rows),
                },
            });
        }
        Ok(ShardDir {
            dir: dir.to_path_buf(),
            shard,
            hash,
            manifest,
        })
    }

    fn at(&self) -> ShardAt {
        ShardAt {
            dir: self.dir.clone(),
            shard: self.shard,
        }
    }

    fn data_error(&self, message: String) -> ShardError {
        ShardError::Data {
            at: self.at(),
            message,
        }
    }
}

/// Checks what the merge's writer relies on of a plan read from a file: 1..=[`MAX_RUNS`]
/// draws, runs of the named scenarios and controllers, positive steps and a positive finite dt.
fn check_plan(plan: &MonteCarloPlan) -> Result<(), String> {
    if !(1..=MAX_RUNS).contains(&plan.draws) {
        return Err(format!(
            "plan.draws = {} is not in 1..={MAX_RUNS}",
            plan.draws
        ));
    }
    for (i, r) in plan.run.iter().enumerate() {
        if !plan.scenarios.contains(&r.scenario) || !plan.controllers.contains(&r.controller) {
            return Err(format!(
                "plan.run[{i}] names a scenario or controller the plan does not list"
            ));
        }
        if r.steps == 0 || !(r.dt.is_finite() && r.dt > 0.0) {
            return Err(format!(
                "plan.run[{i}]: steps = {} and dt = {} are not a run",
                r.steps, r.dt
            ));
        }
    }
    Ok(())
}

/// Checks that `shards` are the N shards 1..=N of one experiment, each once; returns them
/// ordered by K.
fn check_set(mut shards: Vec<ShardDir>) -> Result<Vec<ShardDir>, ShardError> {
    let Some(first) = shards.first() else {
        return Err(ShardError::NoShards);
    };
    for s in &shards[1..] {
        if s.hash != first.hash {
            return Err(ShardError::ConfigMismatch {
                first: first.at(),
                first_hash: first.hash,
                other: s.at(),
                hash: s.hash,
            });
        }
        if s.shard.n != first.shard.n {
            return Err(ShardError::CountMismatch {
                first: first.at(),
                other: s.at(),
            });
        }
        if s.manifest.plan != first.manifest.plan {
            return Err(ShardError::Manifest {
                dir: s.dir.clone(),
                message: format!(
                    "its plan differs from that of {} (shard {}), though their config hashes agree",
                    first.dir.display(),
                    first.shard
                ),
            });
        }
    }
    shards.sort_by_key(|s| s.shard.k);
    for pair in shards.windows(2) {
        if pair[0].shard == pair[1].shard {
            return Err(ShardError::Repeated {
                shard: pair[0].shard,
                first: pair[0].dir.clone(),
                second: pair[1].dir.clone(),
            });
        }
    }
    let n = shards[0].shard.n;
    if shards.len() as u64 != n {
        let have: std::collections::BTreeSet<u64> = shards.iter().map(|s| s.shard.k).collect();
        let missing: Vec<String> = (1..=n)
            .filter(|k| !have.contains(k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        let shown = if missing.len() > 10 {
            format!("{}, … ({} in all)", missing[..10].join(", "), missing.len())
        } else {
            missing.join(", ")
        };
        let given: Vec<String> = shards
            .iter()
            .map(|s| format!("{} ({})", s.shard, s.dir.display()))
            .collect();
        return Err(ShardError::Missing {
            missing: shown,
            n,
            given: given.join(", "),
        });
    }
    Ok(shards)
}

/// The reader of one shard's rows, in order.
struct RowReader<'a> {
    shard: &'a ShardDir,
    lines: std::io::Lines<BufReader<std::fs::File>>,
    line: u64,
}

impl<'a> RowReader<'a> {
    fn open(shard: &'a ShardDir) -> Result<RowReader<'a>, ShardError> {
        let path = shard.dir.join(SHARD_DRAWS);
        let file = stewart_config::input::open_input(&path)
            .map_err(|e| shard.data_error(format!("cannot open: {e}")))?;
        Ok(RowReader {
            shard,
            lines: BufReader::new(file).lines(),
            line: 0,
        })
    }

    /// The next row, which must be draw `draw` of run `run`.
    fn next(
        &mut self,
        plan: &MonteCarloPlan,
        run: usize,
        draw: u64,
    ) -> Result<DrawRow, ShardError> {
        let names = &plan.run[run];
        let what = format!("draw {draw} of {}/{}", names.scenario, names.controller);
        let text = match self.lines.next() {
            None => {
                return Err(self
                    .shard
                    .data_error(format!("ends after {} rows, before {what}", self.line)));
            }
            Some(Err(e)) => {
                return Err(self
                    .shard
                    .data_error(format!("line {}: {e}", self.line + 1)));
            }
            Some(Ok(text)) => text,
        };
        self.line += 1;
        let at = |m: String| self.shard.data_error(format!("line {}: {m}", self.line));
        let stored: StoredRow = serde_json::from_str(&text).map_err(|e| at(e.to_string()))?;
        if (stored.run, stored.draw) != (run, draw) {
            return Err(at(format!(
                "holds draw {} of run {}, expected {what}",
                stored.draw, stored.run
            )));
        }
        stored.into_row(plan).map_err(at)
    }

    /// Checks that every row has been read.
    fn finish(mut self) -> Result<(), ShardError> {
        match self.lines.next() {
            None => Ok(()),
            Some(_) => Err(self.shard.data_error(format!(
                "holds more than the {} rows its manifest says",
                self.line
            ))),
        }
    }
}

/// True if `a` and `b` are the same existing folder.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Merges the shard folders `dirs` (all N shards of one Monte Carlo, in any order) into
/// `out`: `montecarlo.csv` and `montecarlo.md` written by [`MonteCarloWriter`] from the rows
/// in draw order, as the whole run writes them; the report is what the figures are drawn
/// from.
///
/// Refused, before `out` is touched, with an error naming the shards: a folder that is not a
/// finished shard, shards of different configs (hash) or counts N, a repeated or missing K,
/// an `out` that is one of the shards. A data file that does not hold what its manifest says
/// is an error naming it, and the merge's files are removed from `out`. An earlier Monte
/// Carlo's files and kept logs in `out` are removed first.
pub fn merge_shards(dirs: &[PathBuf], out: &Path) -> Result<MonteCarloReport, ShardError> {
    let shards = dirs
        .iter()
        .map(|d| ShardDir::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let shards = check_set(shards)?;
    if let Some(s) = shards.iter().find(|s| same_folder(&s.dir, out)) {
        return Err(ShardError::OutIsShard {
            at: ShardAt {
                dir: out.to_path_buf(),
                shard: s.shard,
            },
        });
    }
    let plan = &shards[0].manifest.plan;
    let n = shards[0].shard.n;
    let mut readers = shards
        .iter()
        .map(RowReader::open)
        .collect::<Result<Vec<_>, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
    remove_kept_logs(out)?;
    let mut writer = MonteCarloWriter::create(plan, out)?;
    let mut copy = || -> Result<(), ShardError> {
        for (run, draw) in plan.items() {
            let row = readers[(draw % n) as usize].next(plan, run, draw)?;
            writer.push(row)?;
        }
        for r in readers.drain(..) {
            r.finish()?;
        }
        Ok(())
    };
    if let Err(e) = copy() {
        drop(writer);
        remove_files(out, &MONTECARLO_OUTPUTS)?;
        return Err(e);
    }
    Ok(writer.finish(None)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_of_n_parses_and_bad_ones_say_why() {
        let s: Shard = "2/10".parse().unwrap();
        assert_eq!((s.index(), s.count()), (2, 10));
        assert_eq!(s.to_string(), "2/10");
        for (given, says) in [
            ("0/3", "K is 0"),
            ("4/3", "K = 4 is more than N = 3"),
            ("1/0", "N is 0"),
            ("3", "not of the form K/N"),
            ("a/3", "K `a` is not a whole number"),
            ("1/-3", "N `-3` is not a whole number"),
            ("1/200000", "more than the most draws"),
        ] {
            let e = given.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(says) && e.contains(given), "{given}: {e}");
        }
    }

    #[test]
    fn the_shards_of_n_deal_every_draw_once() {
        for n in 1..=7 {
            let mut seen = vec![0; 20];
            for k in 1..=n {
                for d in Shard::new(k, n).unwrap().draws(20) {
                    assert_eq!(d % n, k - 1);
                    seen[d as usize] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "N = {n}: {seen:?}");
        }
    }

    #[test]
    fn a_stored_row_reads_back_bit_for_bit() {
        let row = DrawRow {
            run: 1,
            draw: 7,
            cells: vec!["a".into(), "b,c".into(), "\"d\"".into()],
            status: "ok".into(),
            summary: Some([0.1 + 0.2, 1e-300, f64::INFINITY, f64::NAN, -0.0, 123456.789]),
            e: vec![[1.0e-7, -3.4028235e38, f32::MIN_POSITIVE, 0.1, -0.0, 1.5]],
        };
        let plan = MonteCarloPlan {
            draws: 8,
            seed: 0,
            w_du: 0.0,
            scenarios: vec![],
            controllers: vec![],
            columns: vec!["x".into(); 3],
            run: vec![],
        };
        let text = serde_json::to_string(&StoredRow::new(&row)).unwrap();
        let back = serde_json::from_str::<StoredRow>(&text)
            .unwrap()
            .into_row(&plan)
            .unwrap();
        let bits = |r: &DrawRow| {
            (
                r.summary.unwrap().map(f64::to_bits),
                r.e.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>(),
            )
        };
        assert_eq!(bits(&back), bits(&row));
        assert_eq!(
            (back.run, back.draw, &back.cells, &back.status),
            (1, 7, &row.cells, &row.status)
        );
    }
}
