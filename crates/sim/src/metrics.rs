//! Performance metrics of closed-loop runs: tracking error, control effort,
//! saturation, chattering and the quadratic cost of the paper's pseudo-code.
//!
//! All integrals use the rectangle rule with the control period: row k stands for the
//! interval [t_k, t_k + dt), over which its `tau` is held (SPEC §4–§5), so
//! ∫f dt ≈ Σ_k f(t_k)·dt and a run of N rows lasts N·dt.

use std::fmt::Write as _;
use std::io::Write;

use serde::{Deserialize, Serialize};

use crate::trajectory::{CHANNELS, Row, Trajectory};

/// Errors of metric computation and metric-table output.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// The control period is not a positive finite number.
    #[error("metrics: dt must be positive and finite, got {dt}")]
    InvalidDt {
        /// The rejected control period, s.
        dt: f64,
    },
    /// The settle time is negative or not finite.
    #[error("metrics: settle_time must be finite and >= 0, got {settle_time}")]
    InvalidSettleTime {
        /// The rejected settle time, s.
        settle_time: f64,
    },
    /// A normalisation scale is not a positive finite number.
    #[error("metrics: scale `{name}` must be positive and finite, got {value}")]
    InvalidScale {
        /// Name of the scale entry, e.g. `e_scale[3]` or `force_limit`.
        name: String,
        /// The rejected value.
        value: f64,
    },
    /// A cost weight is negative or not finite.
    #[error("metrics: cost weight `{name}` must be finite and >= 0, got {value}")]
    InvalidWeight {
        /// Name of the weight, `w_e`, `w_edot` or `w_u`.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// Writing the CSV table failed.
    #[error("metrics: writing CSV failed: {source}")]
    Csv {
        /// The underlying CSV/I-O error.
        #[from]
        source: csv::Error,
    },
}

pub use stewart_config::config::{CostWeights, MetricScales};

/// Checks that every scale is finite and positive.
fn validate_scales(s: &MetricScales) -> Result<(), MetricsError> {
    let check = |name: String, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(MetricsError::InvalidScale { name, value })
        }
    };
    for i in 0..6 {
        check(format!("e_scale[{i}]"), s.e_scale[i])?;
        check(format!("edot_scale[{i}]"), s.edot_scale[i])?;
    }
    check("force_limit".to_string(), s.force_limit)
}

/// Metrics of one run. Arrays are per channel (x y z φ θ ψ; m or rad) or per actuator
/// (1…6; N). Integrals use the rectangle rule with the control period dt.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// False if the run stopped early or contained non-finite rows (which are skipped).
    pub complete: bool,
    /// Number of rows accumulated (finite rows only).
    pub samples: usize,
    /// Number of rows with t ≥ settle_time.
    pub settled_samples: usize,
    /// Number of rows skipped because a used field was not finite.
    pub non_finite_rows: usize,
    /// Control period, s.
    pub dt: f64,
    /// Start of the "settled" window, s.
    pub settle_time: f64,
    /// Duration covered, samples·dt, s.
    pub duration: f64,
    /// RMS |e| over the whole run, sqrt(Σe²/N).
    pub rms_e: [f64; 6],
    /// Max |e| over the whole run.
    pub max_e: [f64; 6],
    /// RMS |e| over rows with t ≥ settle_time (0 if there are none: see
    /// [`RunMetrics::has_settled`]; the tables then print "n/a" and the CSV an empty cell).
    pub rms_e_settled: [f64; 6],
    /// Max |e| over rows with t ≥ settle_time (0 if there are none, as for `rms_e_settled`).
    pub max_e_settled: [f64; 6],
    /// ISE = ∫e² dt ≈ Σ e_k² dt (m²·s or rad²·s).
    pub ise: [f64; 6],
    /// IAE = ∫|e| dt ≈ Σ |e_k| dt (m·s or rad·s).
    pub iae: [f64; 6],
    /// RMS of the translational error norm ‖(e_x, e_y, e_z)‖ over the whole run, m.
    pub rms_e_translation: f64,
    /// RMS of the rotational error norm ‖(e_φ, e_θ, e_ψ)‖ over the whole run, rad.
    pub rms_e_rotation: f64,
    /// RMS of the translational error norm after settle_time, m (0 if there are no settled
    /// rows, as for `rms_e_settled`).
    pub rms_e_translation_settled: f64,
    /// RMS of the rotational error norm after settle_time, rad (0 if there are no settled
    /// rows, as for `rms_e_settled`).
    pub rms_e_rotation_settled: f64,
    /// ISU per actuator, ∫τ_i² dt of the applied force, N²·s.
    pub isu: [f64; 6],
    /// ISU = ∫τᵀτ dt, sum over actuators, N²·s.
    pub isu_total: f64,
    /// Peak |τ_i| of the applied force, N.
    pub peak_tau: [f64; 6],
    /// Peak |τ_i| over all actuators, N.
    pub peak_tau_max: f64,
    /// Fraction of rows with |τ_cmd,i| > force_limit (actuator i clamped), in [0, 1].
    pub saturated_fraction: [f64; 6],
    /// Fraction of rows with at least one actuator clamped, in [0, 1].
    pub saturated_fraction_any: f64,
    /// Chattering index per actuator: Σ|τ_k − τ_{k−1}| / ((N−1)·dt), N/s (0 if N < 2).
    pub chattering: [f64; 6],
    /// Sum of the per-actuator chattering indices (ℓ¹ total variation of τ per second), N/s.
    pub chattering_total: f64,
    /// Quadratic cost J = Σ_k dt·(w_e‖e⊘e_scale‖² + w_ė‖ė⊘ė_scale‖² + w_u‖τ/τ_max‖²)
    /// + w_du·Σ_{k≥1}‖(τ_k − τ_{k−1})/τ_max‖² (the last term only with `w_du` > 0).
    pub cost: f64,
    /// Weight of the chattering term of J, `[metrics] w_du` (SPEC §10; default 0).
    #[serde(default)]
    pub w_du: f64,
    /// Σ_{k≥1}‖(τ_k − τ_{k−1})/τ_max‖² of the applied force (dimensionless).
    #[serde(default)]
    pub du_squared: f64,
    /// The chattering term of J, w_du·[`RunMetrics::du_squared`] (0 when w_du = 0).
    #[serde(default)]
    pub cost_du: f64,
}

/// Online, allocation-free accumulator of [`RunMetrics`]: push rows as they are produced.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    dt: f64,
    settle_time: f64,
    scales: MetricScales,
    weights: CostWeights,
    inv_e_scale2: [f64; 6],
    inv_edot_scale2: [f64; 6],
    inv_force2: f64,
    complete: bool,
    n: usize,
    n_settled: usize,
    non_finite: usize,
    sum_e2: [f64; 6],
    sum_abs_e: [f64; 6],
    max_abs_e: [f64; 6],
    sum_e2_settled: [f64; 6],
    max_abs_e_settled: [f64; 6],
    sum_tau2: [f64; 6],
    peak_tau: [f64; 6],
    sat_count: [usize; 6],
    sat_any_count: usize,
    total_variation: [f64; 6],
    variation_steps: usize,
    prev_tau: Option<[f64; 6]>,
    cost_sum: f64,
    w_du: f64,
    du_sum: f64,
}

fn all_finite(v: &[f64; 6]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl MetricsAccumulator {
    /// An empty accumulator for a run of `cfg` (its `[metrics]`, `w_du` included), with the
    /// plant's force limit as τ_max.
    pub fn for_run(
        cfg: &stewart_config::config::RunConfig,
        force_limit: f64,
    ) -> Result<Self, crate::RuntimeError> {
        Self::for_rows(cfg, force_limit, 1)
    }

    /// As [`Self::for_run`] for rows of every `every`-th control step (a `[log] every` log),
    /// each standing for `every` control periods.
    pub fn for_rows(
        cfg: &stewart_config::config::RunConfig,
        force_limit: f64,
        every: u64,
    ) -> Result<Self, crate::RuntimeError> {
        let m = &cfg.metrics;
        Self::new(
            cfg.simulation.dt * every as f64,
            m.settle_time,
            m.scales(force_limit),
            m.weights(),
        )
        .and_then(|acc| acc.with_w_du(m.w_du))
        .map_err(|e| crate::RuntimeError::Other(format!("metrics: {e}")))
    }

    /// Creates an empty accumulator for control period `dt` and settle time `settle_time`
    /// (the paper's comparisons use 1.0 s); validates all parameters.
    pub fn new(
        dt: f64,
        settle_time: f64,
        scales: MetricScales,
        weights: CostWeights,
    ) -> Result<Self, MetricsError> {
        if !dt.is_finite() || dt <= 0.0 {
            return Err(MetricsError::InvalidDt { dt });
        }
        if !settle_time.is_finite() || settle_time < 0.0 {
            return Err(MetricsError::InvalidSettleTime { settle_time });
        }
        validate_scales(&scales)?;
        weights.validate().map_err(|e| match e {
            stewart_tuning::TuningError::InvalidWeight { name, value } => {
                MetricsError::InvalidWeight { name, value }
            }
            // CostWeights::validate reports nothing else.
            _ => MetricsError::InvalidWeight {
                name: "weights",
                value: f64::NAN,
            },
        })?;
        Ok(Self {
            dt,
            settle_time,
            scales,
            weights,
            inv_e_scale2: scales.e_scale.map(|s| 1.0 / (s * s)),
            inv_edot_scale2: scales.edot_scale.map(|s| 1.0 / (s * s)),
            inv_force2: 1.0 / (scales.force_limit * scales.force_limit),
            complete: true,
            n: 0,
            n_settled: 0,
            non_finite: 0,
            sum_e2: [0.0; 6],
            sum_abs_e: [0.0; 6],
            max_abs_e: [0.0; 6],
            sum_e2_settled: [0.0; 6],
            max_abs_e_settled: [0.0; 6],
            sum_tau2: [0.0; 6],
            peak_tau: [0.0; 6],
            sat_count: [0; 6],
            sat_any_count: 0,
            total_variation: [0.0; 6],
            variation_steps: 0,
            prev_tau: None,
            cost_sum: 0.0,
            w_du: 0.0,
            du_sum: 0.0,
        })
    }

    /// The same accumulator with the chattering weight `w_du` (finite, ≥ 0) of SPEC §10:
    /// J += w_du·Σ_{k≥1}‖(τ_k − τ_{k−1})/τ_max‖².
    pub fn with_w_du(mut self, w_du: f64) -> Result<Self, MetricsError> {
        if !(w_du.is_finite() && w_du >= 0.0) {
            return Err(MetricsError::InvalidWeight {
                name: "w_du",
                value: w_du,
            });
        }
        self.w_du = w_du;
        Ok(self)
    }

    /// Marks the run as stopped early; [`RunMetrics::complete`] will be false.
    pub fn mark_incomplete(&mut self) {
        self.complete = false;
    }

    /// Number of rows accumulated so far.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// The quadratic cost J accumulated so far (cheap; for tuners that stop early).
    pub fn cost(&self) -> f64 {
        if self.w_du == 0.0 {
            // Exactly the cost without the chattering term.
            self.cost_sum * self.dt
        } else {
            self.cost_sum * self.dt + self.w_du * self.du_sum
        }
    }

    /// Adds one row. Rows whose e, ė, τ or τ_cmd are not all finite are counted and
    /// skipped, and mark the run incomplete. Rows with t ≥ settle_time (to within
    /// 1e-6·dt) count as settled.
    #[inline]
    pub fn push(&mut self, row: &Row) {
        if !(row.t.is_finite()
            && all_finite(&row.e)
            && all_finite(&row.ed)
            && all_finite(&row.tau)
            && all_finite(&row.tau_cmd))
        {
            self.non_finite += 1;
            self.complete = false;
            return;
        }
        self.n += 1;
        let settled = row.t >= self.settle_time - 1e-6 * self.dt;
        if settled {
            self.n_settled += 1;
        }
        let mut e_term = 0.0;
        let mut ed_term = 0.0;
        let mut u_term = 0.0;
        let mut any_sat = false;
        for i in 0..6 {
            let e = row.e[i];
            let e2 = e * e;
            let abs_e = e.abs();
            self.sum_e2[i] += e2;
            self.sum_abs_e[i] += abs_e;
            self.max_abs_e[i] = self.max_abs_e[i].max(abs_e);
            if settled {
                self.sum_e2_settled[i] += e2;
                self.max_abs_e_settled[i] = self.max_abs_e_settled[i].max(abs_e);
            }
            e_term += e2 * self.inv_e_scale2[i];
            ed_term += row.ed[i] * row.ed[i] * self.inv_edot_scale2[i];

            let tau = row.tau[i];
            let tau2 = tau * tau;
            self.sum_tau2[i] += tau2;
            u_term += tau2;
            self.peak_tau[i] = self.peak_tau[i].max(tau.abs());
            if row.tau_cmd[i].abs() > self.scales.force_limit {
                self.sat_count[i] += 1;
                any_sat = true;
            }
        }
        if any_sat {
            self.sat_any_count += 1;
        }
        if let Some(prev) = self.prev_tau {
            let mut du2 = 0.0;
            for (tv, (now, before)) in self
                .total_variation
                .iter_mut()
                .zip(row.tau.iter().zip(prev.iter()))
            {
                *tv += (now - before).abs();
                du2 += (now - before) * (now - before);
            }
            self.du_sum += du2 * self.inv_force2;
            self.variation_steps += 1;
        }
        self.prev_tau = Some(row.tau);
        self.cost_sum += self.weights.w_e * e_term
            + self.weights.w_edot * ed_term
            + self.weights.w_u * u_term * self.inv_force2;
    }

    /// The metrics of the rows pushed so far (all zeros for an empty run).
    pub fn finish(&self) -> RunMetrics {
        let dt = self.dt;
        let mean_sqrt = |sum: f64, n: usize| {
            if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
        };
        let fraction = |count: usize| {
            if self.n == 0 {
                0.0
            } else {
                count as f64 / self.n as f64
            }
        };
        let chattering = if self.variation_steps == 0 {
            [0.0; 6]
        } else {
            let span = self.variation_steps as f64 * dt;
            self.total_variation.map(|tv| tv / span)
        };
        let sum3 = |a: &[f64; 6], from: usize| a[from] + a[from + 1] + a[from + 2];
        let isu = self.sum_tau2.map(|s| s * dt);
        RunMetrics {
            complete: self.complete,
            samples: self.n,
            settled_samples: self.n_settled,
            non_finite_rows: self.non_finite,
            dt,
            settle_time: self.settle_time,
            duration: self.n as f64 * dt,
            rms_e: self.sum_e2.map(|s| mean_sqrt(s, self.n)),
            max_e: self.max_abs_e,
            rms_e_settled: self.sum_e2_settled.map(|s| mean_sqrt(s, self.n_settled)),
            max_e_settled: self.max_abs_e_settled,
            ise: self.sum_e2.map(|s| s * dt),
            iae: self.sum_abs_e.map(|s| s * dt),
            rms_e_translation: mean_sqrt(sum3(&self.sum_e2, 0), self.n),
            rms_e_rotation: mean_sqrt(sum3(&self.sum_e2, 3), self.n),
            rms_e_translation_settled: mean_sqrt(sum3(&self.sum_e2_settled, 0), self.n_settled),
            rms_e_rotation_settled: mean_sqrt(sum3(&self.sum_e2_settled, 3), self.n_settled),
            isu,
            isu_total: isu.iter().sum(),
            peak_tau: self.peak_tau,
            peak_tau_max: self.peak_tau.iter().fold(0.0, |a: f64, &b| a.max(b)),
            saturated_fraction: self.sat_count.map(fraction),
            saturated_fraction_any: fraction(self.sat_any_count),
            chattering,
            chattering_total: chattering.iter().sum(),
            cost: self.cost(),
            w_du: self.w_du,
            du_squared: self.du_sum,
            cost_du: self.w_du * self.du_sum,
        }
    }
}

impl RunMetrics {
    /// Metrics of a stored trajectory (the same computation as [`MetricsAccumulator`]).
    pub fn from_trajectory(
        trajectory: &Trajectory,
        dt: f64,
        settle_time: f64,
        scales: MetricScales,
        weights: CostWeights,
    ) -> Result<Self, MetricsError> {
        let mut acc = MetricsAccumulator::new(dt, settle_time, scales, weights)?;
        for row in &trajectory.rows {
            acc.push(row);
        }
        Ok(acc.finish())
    }
}

/// Metrics of many runs: one entry per (scenario, controller).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsTable {
    /// Entries (scenario, controller, metrics), in display order.
    pub rows: Vec<(String, String, RunMetrics)>,
}

/// Column headers of the compact tables (markdown and terminal).
const COMPACT_HEADER: [&str; 15] = [
    "scenario",
    "controller",
    "RMS e_x [mm]",
    "RMS e_y [mm]",
    "RMS e_z [mm]",
    "RMS e_φ [mrad]",
    "RMS e_θ [mrad]",
    "RMS e_ψ [mrad]",
    "max e xyz [mm]",
    "max e φθψ [mrad]",
    "ISU [N²·s]",
    "peak τ [N]",
    "sat [%]",
    "chatter [N/s]",
    "cost J",
];

/// Accessor of one per-channel or per-actuator metric array.
type Group = (&'static str, fn(&RunMetrics) -> &[f64; 6]);

/// Per-channel metric groups of the CSV, in column order.
const CSV_CHANNEL_GROUPS: [Group; 6] = [
    ("rms_e", |m| &m.rms_e),
    ("max_e", |m| &m.max_e),
    ("rms_e_settled", |m| &m.rms_e_settled),
    ("max_e_settled", |m| &m.max_e_settled),
    ("ise", |m| &m.ise),
    ("iae", |m| &m.iae),
];

/// Per-actuator metric groups of the CSV, in column order.
const CSV_ACTUATOR_GROUPS: [Group; 4] = [
    ("isu", |m| &m.isu),
    ("peak_tau", |m| &m.peak_tau),
    ("saturated_fraction", |m| &m.saturated_fraction),
    ("chattering", |m| &m.chattering),
];

impl RunMetrics {
    /// The CSV cells of [`MetricsTable::write_csv`] after scenario and controller (without
    /// the `w_du` columns), in the order of [`MetricsTable::csv_header`].
    pub fn csv_cells(&self) -> Vec<String> {
        let m = self;
        let mut rec: Vec<String> = vec![
            m.complete.to_string(),
            m.samples.to_string(),
            m.settled_samples.to_string(),
            m.non_finite_rows.to_string(),
            m.dt.to_string(),
            m.settle_time.to_string(),
            m.duration.to_string(),
        ];
        // Settled metrics without settled rows are left empty.
        let settled = |v: f64| {
            if m.has_settled() {
                v.to_string()
            } else {
                String::new()
            }
        };
        for (group, field) in CSV_CHANNEL_GROUPS {
            if group.ends_with("_settled") {
                rec.extend(field(m).iter().map(|&v| settled(v)));
            } else {
                rec.extend(field(m).iter().map(f64::to_string));
            }
        }
        rec.extend([m.rms_e_translation, m.rms_e_rotation].map(|v| v.to_string()));
        rec.extend([m.rms_e_translation_settled, m.rms_e_rotation_settled].map(settled));
        for (_, field) in CSV_ACTUATOR_GROUPS {
            rec.extend(field(m).iter().map(f64::to_string));
        }
        rec.extend(
            [
                m.isu_total,
                m.peak_tau_max,
                m.saturated_fraction_any,
                m.chattering_total,
                m.cost,
            ]
            .map(|v| v.to_string()),
        );
        rec
    }

    /// True if at least one row had t ≥ settle_time, so the `*_settled` metrics are
    /// defined; without one they hold 0, which the tables show as "n/a" and the CSV as an
    /// empty cell.
    pub fn has_settled(&self) -> bool {
        self.settled_samples > 0
    }

    /// The compact table cells after scenario and controller (see the table headers).
    fn compact_cells(&self) -> [String; 13] {
        let settled = self.has_settled();
        let mm = |v: f64| {
            if settled {
                significant(v * 1e3)
            } else {
                NOT_AVAILABLE.to_string()
            }
        };
        let r = &self.rms_e_settled;
        let m = &self.max_e_settled;
        [
            mm(r[0]),
            mm(r[1]),
            mm(r[2]),
            mm(r[3]),
            mm(r[4]),
            mm(r[5]),
            mm(m[0].max(m[1]).max(m[2])),
            mm(m[3].max(m[4]).max(m[5])),
            significant(self.isu_total),
            significant(self.peak_tau_max),
            format!("{:.2}", self.saturated_fraction_any * 100.0),
            significant(self.chattering_total),
            significant(self.cost),
        ]
    }
}

/// The table cell of a settled metric without settled rows.
const NOT_AVAILABLE: &str = "n/a";

/// A table cell with four significant digits: fixed notation for magnitudes in
/// [1e-3, 1e6), scientific otherwise (`0` stays `0`).
pub fn significant(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

impl MetricsTable {
    /// Appends the metrics of one run.
    pub fn push(
        &mut self,
        scenario: impl Into<String>,
        controller: impl Into<String>,
        m: RunMetrics,
    ) {
        self.rows.push((scenario.into(), controller.into(), m));
    }

    fn compact_rows(&self) -> Vec<[String; 15]> {
        self.rows
            .iter()
            .map(|(scenario, controller, m)| {
                let cells = m.compact_cells();
                let name = if m.complete {
                    controller.clone()
                } else {
                    format!("{controller} (incomplete)")
                };
                std::array::from_fn(|j| match j {
                    0 => scenario.clone(),
                    1 => name.clone(),
                    _ => cells[j - 2].clone(),
                })
            })
            .collect()
    }

    fn settle_note(&self) -> String {
        let settle = self.rows.first().map_or(1.0, |r| r.2.settle_time);
        format!(
            "RMS e and max e: RMS and maximum of |e| over t ≥ {settle} s (max over the three \
             channels); ISU = ∫τᵀτ dt; peak τ = max |τᵢ| and sat = share of steps with any \
             |τ_cmd,i| > force limit, over all actuators; chatter = Σᵢ total variation of τᵢ \
             per second; cost J of the paper's pseudo-code (dimensionless).{}",
            self.not_available_note()
        )
    }

    /// Why some settled metrics read "n/a", if any do.
    fn not_available_note(&self) -> String {
        let short: Vec<String> = self
            .rows
            .iter()
            .filter(|r| !r.2.has_settled())
            .map(|r| {
                format!(
                    "{}/{} ({} s run, settle time {} s)",
                    r.0, r.1, r.2.duration, r.2.settle_time
                )
            })
            .collect();
        if short.is_empty() {
            String::new()
        } else {
            format!(
                " n/a: no sample at t ≥ settle time, the run ended before it: {}.",
                short.join(", ")
            )
        }
    }

    /// A compact markdown table: one line per run, errors after settle time in mm / mrad,
    /// four significant digits.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "| {} |", COMPACT_HEADER.join(" | "));
        let align: Vec<&str> = COMPACT_HEADER
            .iter()
            .enumerate()
            .map(|(j, _)| if j < 2 { ":--" } else { "--:" })
            .collect();
        let _ = writeln!(out, "|{}|", align.join("|"));
        for row in self.compact_rows() {
            let _ = writeln!(out, "| {} |", row.join(" | "));
        }
        let _ = writeln!(out, "\n{}", self.settle_note());
        out
    }

    /// The compact table as aligned plain text for a terminal.
    pub fn to_terminal(&self) -> String {
        let rows = self.compact_rows();
        let mut width: [usize; 15] = COMPACT_HEADER.map(|h| h.chars().count());
        for row in &rows {
            for (w, cell) in width.iter_mut().zip(row.iter()) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let pad = |cell: &str, j: usize| {
            let fill = " ".repeat(width[j] - cell.chars().count());
            if j < 2 {
                format!("{cell}{fill}")
            } else {
                format!("{fill}{cell}")
            }
        };
        let mut out = String::new();
        let header: Vec<String> = COMPACT_HEADER
            .iter()
            .enumerate()
            .map(|(j, h)| pad(h, j))
            .collect();
        let _ = writeln!(out, "{}", header.join("  ").trim_end());
        let rule: Vec<String> = width.iter().map(|&w| "-".repeat(w)).collect();
        let _ = writeln!(out, "{}", rule.join("  "));
        for row in &rows {
            let cells: Vec<String> = row.iter().enumerate().map(|(j, c)| pad(c, j)).collect();
            let _ = writeln!(out, "{}", cells.join("  ").trim_end());
        }
        let _ = writeln!(out, "{}", self.settle_note());
        out
    }

    /// True if a run of the table weighs chattering (`w_du` > 0): then the CSV has the
    /// columns `du_squared` and `cost_du` after `cost`.
    fn has_du(&self) -> bool {
        self.rows.iter().any(|r| r.2.w_du > 0.0)
    }

    /// The CSV column names of [`MetricsTable::write_csv`] (without the `w_du` columns).
    pub fn csv_header() -> Vec<String> {
        let mut cols: Vec<String> = [
            "scenario",
            "controller",
            "complete",
            "samples",
            "settled_samples",
            "non_finite_rows",
            "dt",
            "settle_time",
            "duration",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for (group, _) in CSV_CHANNEL_GROUPS {
            cols.extend(CHANNELS.iter().map(|c| format!("{group}_{c}")));
        }
        cols.extend(
            [
                "rms_e_translation",
                "rms_e_rotation",
                "rms_e_translation_settled",
                "rms_e_rotation_settled",
            ]
            .map(String::from),
        );
        for (group, _) in CSV_ACTUATOR_GROUPS {
            cols.extend((1..=6).map(|i| format!("{group}_{i}")));
        }
        cols.extend(
            [
                "isu_total",
                "peak_tau_max",
                "saturated_fraction_any",
                "chattering_total",
                "cost",
            ]
            .map(String::from),
        );
        cols
    }

    /// Writes the table as wide CSV: one line per run, every field of [`RunMetrics`] in SI
    /// units (m, rad, N, s; fractions in [0, 1]), per-channel columns `<metric>_<channel>`
    /// and per-actuator columns `<metric>_<i>`, numbers in round-trip f64 precision.
    pub fn write_csv(&self, out: impl Write) -> Result<(), MetricsError> {
        let mut w = csv::Writer::from_writer(out);
        let du = self.has_du();
        let mut header = Self::csv_header();
        if du {
            header.extend(["du_squared", "cost_du"].map(String::from));
        }
        w.write_record(header)?;
        for (scenario, controller, m) in &self.rows {
            let mut rec: Vec<String> = vec![scenario.clone(), controller.clone()];
            rec.extend(m.csv_cells());
            if du {
                rec.extend([m.du_squared, m.cost_du].map(|v| v.to_string()));
            }
            w.write_record(&rec)?;
        }
        w.flush().map_err(csv::Error::from)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn table_cells_keep_four_significant_digits() {
        assert_eq!(significant(0.0), "0");
        assert_eq!(significant(1.234567), "1.235");
        assert_eq!(significant(-0.01234), "-0.01234");
        assert_eq!(significant(12345.6), "12346");
        assert_eq!(significant(2e-5), "2.000e-5");
        assert_eq!(significant(1e6), "1.000e6");
    }
}

#[cfg(test)]
mod du_tests {
    use super::*;

    fn row(k: usize) -> Row {
        let mut r = Row {
            t: k as f64 * 1e-3,
            ..Row::default()
        };
        for i in 0..6 {
            r.tau[i] = ((k * (i + 1)) as f64 * 0.37).sin() * 40.0 + i as f64;
            r.tau_cmd[i] = r.tau[i];
            r.e[i] = 1e-3 * (k as f64 * 0.1 + i as f64).cos();
        }
        r
    }

    #[test]
    fn the_w_du_term_adds_the_squared_normalised_force_steps() {
        let rows: Vec<Row> = (0..300).map(row).collect();
        let base =
            MetricsAccumulator::new(1e-3, 0.1, MetricScales::default(), CostWeights::default())
                .unwrap();
        let mut plain = base.clone();
        let mut weighted = base.with_w_du(0.25).unwrap();
        for r in &rows {
            plain.push(r);
            weighted.push(r);
        }
        // Σ_{k≥1} ‖(τ_k − τ_{k−1})/τ_max‖², summed here over actuators first, then steps.
        let mut du2 = 0.0;
        for w in rows.windows(2) {
            let mut s = 0.0;
            for i in 0..6 {
                let d = (w[1].tau[i] - w[0].tau[i]) / 100.0;
                s += d * d;
            }
            du2 += s;
        }
        let (p, m) = (plain.finish(), weighted.finish());
        assert_eq!(p.cost_du, 0.0);
        assert!((m.du_squared - du2).abs() <= 1e-12 * du2);
        assert!((m.cost_du - 0.25 * du2).abs() <= 1e-12 * du2);
        assert!((m.cost - p.cost - 0.25 * du2).abs() <= 1e-12 * m.cost);
        assert!((weighted.cost() - m.cost).abs() == 0.0);
        assert!(
            MetricsAccumulator::new(1e-3, 0.1, MetricScales::default(), CostWeights::default())
                .unwrap()
                .with_w_du(-1.0)
                .is_err()
        );
    }
}
