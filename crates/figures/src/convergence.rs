//! The figures of a tuning: best cost over the iterations (the paper's Figs 9–10) and the
//! control surfaces of the tuned systems.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use stewart_experiment::tune::{
    TuneFiles, TuneOutcome, remove_own_outputs, write_manifest, write_results,
};
use stewart_tuning::{IterationRecord, System};

use crate::FigureError;
use crate::closed_loop::{AxisTicks, log_axis};
use crate::cost_scale::{format_cost, log_decades};
use crate::style::{
    BACKGROUND, CONVERGENCE_SIZE, CONVERGENCE_TEXT, captioned_chart, draw_mesh, series_colour,
    use_bundled_font,
};
use crate::surface::{TUNED_SURFACE_POINTS, write_surface};

/// The figures [`write_tuning_figures`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct TuningFigures {
    /// `convergence.png`.
    pub convergence: PathBuf,
    /// `surface_alpha.png/.csv` and/or `surface_gamma.png/.csv`.
    pub surfaces: Vec<PathBuf>,
}

/// Writes the figures of a tuning into `dir` (created if needed): `convergence.png` and,
/// for each tuned system, `surface_<alpha|gamma>.png` and `.csv` on a
/// [`TUNED_SURFACE_POINTS`]² grid.
pub fn write_tuning_figures(
    outcome: &TuneOutcome,
    dir: &Path,
) -> Result<TuningFigures, FigureError> {
    std::fs::create_dir_all(dir).map_err(|e| FigureError::io(dir, e))?;
    let mut surfaces = Vec::new();
    let (alpha, gamma) = &outcome.tuned_systems;
    for fis in [alpha, gamma].into_iter().flatten() {
        for f in write_surface(fis, TUNED_SURFACE_POINTS, dir)? {
            surfaces.push(f.png);
            surfaces.push(f.csv);
        }
    }
    let convergence = dir.join("convergence.png");
    plot_convergence(
        &outcome.result.history,
        &convergence_title(outcome),
        &convergence,
    )?;
    Ok(TuningFigures {
        convergence,
        surfaces,
    })
}

/// Writes everything a tuning writes into `dir`, as `stewart tune` does: first removes the
/// files an earlier tuning recorded in its manifest (except one of `inputs`, which this tuning
/// reads), then writes the results ([`write_results`]) and the figures
/// ([`write_tuning_figures`]), and records them in the manifest
/// ([`stewart_experiment::tune::TUNE_MANIFEST`]).
pub fn write_tuning_outputs(
    outcome: &TuneOutcome,
    dir: &Path,
    inputs: &[PathBuf],
) -> Result<(TuneFiles, TuningFigures), String> {
    remove_own_outputs(dir, inputs).map_err(|e| e.to_string())?;
    let files = write_results(outcome, dir).map_err(|e| e.to_string())?;
    let figures = write_tuning_figures(outcome, dir).map_err(|e| format!("figures: {e}"))?;
    let written: Vec<&PathBuf> = files
        .fis
        .iter()
        .chain([
            &files.table,
            &files.history,
            &files.summary,
            &figures.convergence,
        ])
        .chain(&figures.surfaces)
        .collect();
    write_manifest(dir, &written).map_err(|e| e.to_string())?;
    Ok((files, figures))
}

/// The title of a tuning's convergence figure: system, scenarios, start and evaluations.
pub fn convergence_title(outcome: &TuneOutcome) -> String {
    format!(
        "Convergence: {} on {} (start {}, {} evaluations)",
        system_label(outcome.options.system),
        outcome.scenarios.join(" + "),
        outcome.options.start.name(),
        outcome.result.evaluations
    )
}

/// `α`, `Γ` or `αΓ`.
fn system_label(system: System) -> &'static str {
    match system {
        System::Alpha => "α",
        System::Gamma => "Γ",
        System::Both => "αΓ",
    }
}

/// A convergence figure's cost axis is logarithmic when the best costs span more than this
/// ratio (J from 200 down to 1.2 shows its tail), and linear below it.
const LOG_RATIO: f64 = 5.0;

/// The cost axis of a convergence figure, from the finite best costs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CostAxis {
    /// Start and end in the drawn coordinate: log10 J on a log axis, J on a linear one.
    lo: f64,
    hi: f64,
    /// True for a log axis.
    log: bool,
}

impl CostAxis {
    /// Log scale over the costs' decades padded by 4 % when they are all positive and span
    /// more than [`LOG_RATIO`]. Otherwise linear: the costs padded by 5 % of their span (by
    /// half their size when they are all equal), never below 0 when no cost is (a cost of 0
    /// or below has no logarithm, so it gives a linear axis); [0, 1] when there is none.
    fn of(points: &[(f64, f64)]) -> Self {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        if let Some((lo, hi)) = log_decades(lo, hi, LOG_RATIO) {
            return Self { lo, hi, log: true };
        }
        let (a, b) = if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
        } else {
            (0.0, 1.0)
        };
        let a = if lo >= 0.0 { a.max(0.0) } else { a };
        Self {
            lo: a,
            hi: b,
            log: false,
        }
    }

    /// The drawn coordinate of cost `j`.
    fn map(&self, j: f64) -> f64 {
        if self.log { j.log10() } else { j }
    }
}

/// Draws the best cost over the iterations as a PNG at `path`; iterations whose best cost
/// is not finite are left out. The cost axis is logarithmic over a wide span of costs
/// ([`LOG_RATIO`]) and starts at the data.
pub fn plot_convergence(
    history: &[IterationRecord],
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    use_bundled_font(path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let points: Vec<(f64, f64)> = history
        .iter()
        .filter(|r| r.best_cost.is_finite())
        .map(|r| (r.iteration as f64, r.best_cost))
        .collect();
    let last = points.last().map_or(1.0, |p| p.0).max(1.0);
    let cost = CostAxis::of(&points);
    // Whole iterations (at most one tick per iteration, so no two labels are the same) and
    // round costs with as many decimals as their step needs (three digits on a log axis).
    let x = AxisTicks::spanning(0.0, last, (last as usize + 1).min(11));
    let linear = AxisTicks::new(cost.lo, cost.hi, 9);
    let (y_ticks, y_axis) = if cost.log {
        log_axis(cost.lo, cost.hi)
    } else {
        (linear.values.clone(), linear.axis())
    };
    let root = BitMapBackend::new(path, CONVERGENCE_SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let text = CONVERGENCE_TEXT;
    let mut chart = captioned_chart(&root, title, text, 80)
        .build_cartesian_2d(x.axis(), y_axis)
        .map_err(err)?;
    let x_fmt = |v: &f64| x.label(*v);
    let y_fmt = |v: &f64| match cost.log {
        true => format_cost(10f64.powf(*v)),
        false => linear.label(*v),
    };
    draw_mesh(
        chart
            .configure_mesh()
            .x_desc("iteration")
            .x_labels(x.values.len())
            .x_label_formatter(&x_fmt)
            .y_desc(if cost.log {
                "best cost J (log scale)"
            } else {
                "best cost J"
            })
            .y_labels(y_ticks.len())
            .y_label_formatter(&y_fmt),
        text,
    )
    .map_err(err)?;
    let drawn: Vec<(f64, f64)> = points.iter().map(|&(k, j)| (k, cost.map(j))).collect();
    let colour = series_colour(0);
    chart
        .draw_series(LineSeries::new(
            drawn.iter().copied(),
            colour.stroke_width(3),
        ))
        .map_err(err)?;
    chart
        .draw_series(
            drawn
                .iter()
                .map(|&p| Circle::new(p, 4, ShapeStyle::from(colour).filled())),
        )
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_axis_pads_the_span_or_the_value() {
        let axis = CostAxis::of(&[(0.0, 2.0), (1.0, 1.0)]);
        assert!(!axis.log);
        assert!((axis.lo - 0.95).abs() < 1e-15 && (axis.hi - 2.05).abs() < 1e-15);
        let one = CostAxis::of(&[(0.0, 4.0)]);
        assert_eq!((one.lo, one.hi, one.log), (2.0, 6.0, false));
        let none = CostAxis::of(&[]);
        assert_eq!((none.lo, none.hi, none.log), (0.0, 1.0, false));
    }

    /// J from 200 down to 1.2: a log axis from just below 1.2 to just above 200, with its
    /// tail as tall as its head; never below zero.
    #[test]
    fn a_wide_cost_span_is_logarithmic_and_starts_at_the_data() {
        let points: Vec<(f64, f64)> = [200.0, 40.0, 9.0, 2.5, 1.4, 1.25, 1.2]
            .iter()
            .enumerate()
            .map(|(k, &j)| (k as f64, j))
            .collect();
        let axis = CostAxis::of(&points);
        assert!(axis.log);
        let (lo, hi) = (10f64.powf(axis.lo), 10f64.powf(axis.hi));
        assert!(lo < 1.2 && lo > 0.95, "starts at {lo}");
        assert!(hi > 200.0 && hi < 250.0, "ends at {hi}");
        // The last step (1.25 → 1.2) takes a visible share of the height: 0.8 % of it,
        // where the linear axis it replaces gave it 0.02 %.
        let share = (axis.map(1.25) - axis.map(1.2)) / (axis.hi - axis.lo);
        assert!(share > 0.007, "{share}");
        let (ticks, _) = log_axis(axis.lo, axis.hi);
        let labels: Vec<String> = ticks.iter().map(|t| format_cost(10f64.powf(*t))).collect();
        assert_eq!(
            labels,
            ["1.00", "2.00", "5.00", "10.0", "20.0", "50.0", "100", "200"]
        );
    }

    /// J ≤ 0 has no logarithm, and a narrow span needs none: both stay linear, and costs
    /// that are all ≥ 0 never get an axis below zero.
    #[test]
    fn costs_at_or_below_zero_or_in_a_narrow_span_stay_linear() {
        let with_zero = CostAxis::of(&[(0.0, 200.0), (1.0, 0.0)]);
        assert!(!with_zero.log);
        assert_eq!(with_zero.lo, 0.0);
        let negative = CostAxis::of(&[(0.0, 3.0), (1.0, -1.0)]);
        assert!(!negative.log);
        assert!((negative.lo - -1.2).abs() < 1e-12);
        let narrow = CostAxis::of(&[(0.0, 5.3), (1.0, 4.9)]);
        assert!(!narrow.log);
        assert!(narrow.lo > 4.8 && narrow.hi < 5.4);
        let falling = CostAxis::of(&[(0.0, 4.0), (1.0, 0.9)]);
        assert!(!falling.log && falling.lo >= 0.0);
    }

    #[test]
    fn systems_are_labelled_by_their_symbols() {
        assert_eq!(system_label(System::Alpha), "α");
        assert_eq!(system_label(System::Gamma), "Γ");
        assert_eq!(system_label(System::Both), "αΓ");
    }
}
