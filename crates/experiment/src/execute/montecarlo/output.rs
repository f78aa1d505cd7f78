//! The output half of a Monte Carlo: the draws' rows, in draw order, to `montecarlo.csv`,
//! `montecarlo.md` and the [`MonteCarloReport`] the figures are drawn from.
//!
//! Both the run of `stewart experiment` and the merge of its shards end here, so their files
//! are written by the same code from the same rows.

use super::{
    ControllerEnvelope, DrawRow, ENVELOPE_POINTS, MONTECARLO_CSV, MONTECARLO_MD,
    MONTECARLO_OUTPUTS, MonteCarloReport, SUMMARY_METRICS, ScenarioEnvelopes, report,
};
use crate::RuntimeError;
use crate::experiment::Experiment;
use crate::montecarlo::{Failures, MonteCarloSpec, is_runaway, quantile};
use serde::{Deserialize, Serialize};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use stewart_sim::run_dir::PARTIAL;
use stewart_sim::signals;

/// One scenario × controller of a Monte Carlo as its outputs see it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRun {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Control steps of a draw (the envelopes' time points are every n-th of them).
    pub steps: u64,
    /// The step, s.
    pub dt: f64,
}

/// What the files of a Monte Carlo need of its experiment: the names, the draws, the CSV
/// header and the time grid of the envelopes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloPlan {
    /// Draws per scenario × controller.
    pub draws: u64,
    /// The seed.
    pub seed: u64,
    /// The weight w_du of the runs' cost (of the first run).
    pub w_du: f64,
    /// Scenario names, in experiment order.
    pub scenarios: Vec<String>,
    /// Controller names, in experiment order.
    pub controllers: Vec<String>,
    /// The header of `montecarlo.csv`.
    pub columns: Vec<String>,
    /// Every scenario × controller, in experiment order.
    pub run: Vec<PlanRun>,
}

impl MonteCarloPlan {
    /// The plan of an experiment with its `[montecarlo]` table.
    pub fn new(exp: &Experiment, spec: &MonteCarloSpec) -> MonteCarloPlan {
        MonteCarloPlan {
            draws: spec.runs,
            seed: spec.seed,
            w_du: exp.runs.first().map_or(0.0, |r| r.config.metrics.w_du),
            scenarios: exp.scenarios.clone(),
            controllers: exp.controllers.clone(),
            columns: super::csv_header(spec),
            run: exp
                .runs
                .iter()
                .map(|r| PlanRun {
                    scenario: r.scenario.clone(),
                    controller: r.controller.clone(),
                    steps: r.config.simulation.steps(),
                    dt: r.config.simulation.dt,
                })
                .collect(),
        }
    }

    /// Every (run, draw) of the Monte Carlo in the order of `montecarlo.csv`: runs in
    /// experiment order, draws ascending within each.
    pub fn items(&self) -> Vec<(usize, u64)> {
        (0..self.run.len())
            .flat_map(|r| (0..self.draws).map(move |d| (r, d)))
            .collect()
    }
}

/// Steps between envelope samples of a run of `steps` steps.
pub(super) fn envelope_stride(steps: u64) -> u64 {
    steps.div_ceil(ENVELOPE_POINTS as u64).max(1)
}

/// A CSV file of draw rows: a header, then rows as they come.
pub(super) struct CsvOut {
    path: PathBuf,
    csv: csv::Writer<BufWriter<std::fs::File>>,
}

impl CsvOut {
    /// Creates `path` (replacing it) and writes `header`.
    pub(super) fn create(path: PathBuf, header: &[String]) -> Result<CsvOut, RuntimeError> {
        let file = std::fs::File::create(&path).map_err(|e| RuntimeError::io(&path, e))?;
        let mut out = CsvOut {
            csv: csv::Writer::from_writer(BufWriter::new(file)),
            path,
        };
        out.row(header)?;
        Ok(out)
    }

    pub(super) fn row(&mut self, cells: &[String]) -> Result<(), RuntimeError> {
        self.csv
            .write_record(cells)
            .map_err(|e| RuntimeError::Other(format!("{}: {e}", self.path.display())))
    }

    pub(super) fn flush(&mut self) -> Result<(), RuntimeError> {
        self.csv
            .flush()
            .map_err(|e| RuntimeError::io(&self.path, e))
    }
}

/// Removes the files `names` from `dir` (a missing one is fine).
pub(super) fn remove_files(dir: &Path, names: &[&str]) -> Result<(), RuntimeError> {
    for name in names {
        let file = dir.join(name);
        match std::fs::remove_file(&file) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(RuntimeError::io(&file, e)),
        }
    }
    Ok(())
}

/// Writes the files of a Monte Carlo from its rows: `montecarlo.csv` as they come (they must
/// come in [`MonteCarloPlan::items`] order), then `montecarlo.md` (and `PARTIAL` if it was
/// interrupted) at [`MonteCarloWriter::finish`].
pub struct MonteCarloWriter {
    plan: MonteCarloPlan,
    out: PathBuf,
    csv: CsvOut,
    collector: Collector,
}

impl MonteCarloWriter {
    /// Creates `out` if needed, removes an earlier Monte Carlo's files there
    /// ([`MONTECARLO_OUTPUTS`]) and starts `montecarlo.csv` with its header.
    pub fn create(plan: &MonteCarloPlan, out: &Path) -> Result<Self, RuntimeError> {
        std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
        remove_files(out, &MONTECARLO_OUTPUTS)?;
        Ok(MonteCarloWriter {
            plan: plan.clone(),
            out: out.to_path_buf(),
            csv: CsvOut::create(out.join(MONTECARLO_CSV), &plan.columns)?,
            collector: Collector::new(plan),
        })
    }

    /// Writes one row to `montecarlo.csv` and keeps what the summary and the figures need.
    pub fn push(&mut self, row: DrawRow) -> Result<(), RuntimeError> {
        self.csv.row(&row.cells)?;
        self.collector.push(&self.plan, row);
        Ok(())
    }

    /// Flushes `montecarlo.csv` (whole rows).
    pub fn flush(&mut self) -> Result<(), RuntimeError> {
        self.csv.flush()
    }

    /// Closes `montecarlo.csv` and writes `montecarlo.md`; after the signal `interrupted`
    /// also `PARTIAL`, saying how many draws ran.
    pub fn finish(self, interrupted: Option<i32>) -> Result<MonteCarloReport, RuntimeError> {
        let reason = interrupted.map(|sig| format!("interrupted by {}", signals::name(sig)));
        self.finish_stopped(interrupted, reason)
    }

    /// [`Self::finish`] of a run that `reason` stopped before its end (a signal, or a chunk
    /// that could not be run): `PARTIAL` starts with the reason.
    pub fn finish_stopped(
        mut self,
        interrupted: Option<i32>,
        reason: Option<String>,
    ) -> Result<MonteCarloReport, RuntimeError> {
        self.csv.flush()?;
        drop(self.csv);
        let report = self.collector.finish(&self.plan, &self.out, interrupted);
        let md = report::markdown(&report);
        std::fs::write(&report.markdown, md).map_err(|e| RuntimeError::io(&report.markdown, e))?;
        if let Some(reason) = reason {
            let ran: u64 = report.done.iter().sum();
            let total = self.plan.run.len() as u64 * self.plan.draws;
            let partial = self.out.join(PARTIAL);
            let mut f =
                std::fs::File::create(&partial).map_err(|e| RuntimeError::io(&partial, e))?;
            writeln!(
                f,
                "{reason}: {ran} of {total} draws ran; montecarlo.csv holds them and montecarlo.md summarises them",
            )
            .map_err(|e| RuntimeError::io(&partial, e))?;
        }
        Ok(report)
    }
}

/// The e samples of one scenario × controller: draw-major, [`ENVELOPE_POINTS`] or fewer each.
struct EnvelopeBuffer {
    points: usize,
    samples: Vec<[f32; 6]>,
    draws: usize,
}

impl EnvelopeBuffer {
    fn push(&mut self, e: &[[f32; 6]]) {
        if e.len() == self.points {
            self.samples.extend_from_slice(e);
            self.draws += 1;
        }
    }

    /// The p-quantile over the draws of channel `c` at every time point.
    fn quantile_series(&self, c: usize, p: f64) -> Vec<f64> {
        let mut column = Vec::with_capacity(self.draws);
        (0..self.points)
            .map(|j| {
                column.clear();
                column.extend(
                    (0..self.draws).map(|d| f64::from(self.samples[d * self.points + j][c])),
                );
                column.sort_by(f64::total_cmp);
                quantile(&column, p)
            })
            .collect()
    }

    fn quantiles(&self, controller: &str) -> ControllerEnvelope {
        ControllerEnvelope {
            controller: controller.to_string(),
            draws: self.draws,
            p5: std::array::from_fn(|c| self.quantile_series(c, 0.05)),
            p50: std::array::from_fn(|c| self.quantile_series(c, 0.5)),
            p95: std::array::from_fn(|c| self.quantile_series(c, 0.95)),
        }
    }
}

/// Gathers the rows in draw order.
struct Collector {
    values: Vec<Vec<[f64; SUMMARY_METRICS]>>,
    failures: Vec<u64>,
    done: Vec<u64>,
    failed: Failures,
    runaways: Vec<u64>,
    envelopes: Vec<EnvelopeBuffer>,
    times: Vec<Vec<f64>>,
}

impl Collector {
    fn new(plan: &MonteCarloPlan) -> Collector {
        let n = plan.run.len();
        let draws = plan.draws as usize;
        let envelopes = plan
            .run
            .iter()
            .map(|r| EnvelopeBuffer {
                points: r.steps.div_ceil(envelope_stride(r.steps)) as usize,
                samples: Vec::new(),
                draws: 0,
            })
            .collect();
        let times = plan
            .run
            .iter()
            .map(|r| {
                (0..r.steps)
                    .step_by(envelope_stride(r.steps) as usize)
                    .map(|k| k as f64 * r.dt)
                    .collect()
            })
            .collect();
        Collector {
            values: vec![vec![[f64::NAN; SUMMARY_METRICS]; draws]; n],
            failures: vec![0; n],
            done: vec![0; n],
            failed: Failures::default(),
            runaways: vec![0; n],
            envelopes,
            times,
        }
    }

    fn push(&mut self, plan: &MonteCarloPlan, r: DrawRow) {
        if r.status.starts_with("not started") {
            return;
        }
        self.done[r.run] += 1;
        match &r.summary {
            Some(values) => {
                self.values[r.run][r.draw as usize] = *values;
                self.envelopes[r.run].push(&r.e);
                if is_runaway(values[0], values[1]) {
                    self.runaways[r.run] += 1;
                }
            }
            None => {
                self.failures[r.run] += 1;
                let run = &plan.run[r.run];
                self.failed
                    .push(&run.scenario, &run.controller, r.draw, &r.status);
            }
        }
    }

    fn finish(
        self,
        plan: &MonteCarloPlan,
        out: &Path,
        interrupted: Option<i32>,
    ) -> MonteCarloReport {
        let envelopes = plan
            .scenarios
            .iter()
            .map(|s| {
                let idx: Vec<usize> = (0..plan.run.len())
                    .filter(|&i| &plan.run[i].scenario == s)
                    .collect();
                ScenarioEnvelopes {
                    scenario: s.clone(),
                    t: idx
                        .first()
                        .map(|&i| self.times[i].clone())
                        .unwrap_or_default(),
                    controllers: idx
                        .iter()
                        .map(|&i| self.envelopes[i].quantiles(&plan.run[i].controller))
                        .collect(),
                }
            })
            .collect();
        MonteCarloReport {
            scenarios: plan.scenarios.clone(),
            controllers: plan.controllers.clone(),
            run_names: plan
                .run
                .iter()
                .map(|r| (r.scenario.clone(), r.controller.clone()))
                .collect(),
            runs: plan.draws,
            seed: plan.seed,
            values: self.values,
            failures: self.failures,
            done: self.done,
            failed: self.failed,
            runaways: self.runaways,
            envelopes,
            w_du: plan.w_du,
            interrupted,
            csv: out.join(MONTECARLO_CSV),
            markdown: out.join(MONTECARLO_MD),
        }
    }
}
