//! The figures of a tuning: best cost over the iterations (the paper's Figs 9–10) and the
//! control surfaces of the tuned systems.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use stewart_experiment::tune::{
    TuneFiles, TuneOutcome, remove_own_outputs, write_manifest, write_results,
};
use stewart_tuning::{IterationRecord, System};

use crate::FigureError;
use crate::closed_loop::{AxisTicks, draw_ticked_mesh};
use crate::style::{
    BACKGROUND, CONVERGENCE_SIZE, CONVERGENCE_TEXT, captioned_chart, series_colour,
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

/// The cost axis: the finite best costs, padded by 5 % of their span (by half their size
/// when they are all equal); [0, 1] when there is none.
fn cost_axis(points: &[(f64, f64)]) -> (f64, f64) {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if lo.is_finite() && hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else if lo.is_finite() {
        (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    } else {
        (0.0, 1.0)
    }
}

/// Draws the best cost over the iterations as a PNG at `path`; iterations whose best cost
/// is not finite are left out.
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
    let (lo, hi) = cost_axis(&points);
    // Whole iterations (at most one tick per iteration, so no two labels are the same) and
    // round costs with as many decimals as their step needs.
    let x = AxisTicks::spanning(0.0, last, (last as usize + 1).min(11));
    let y = AxisTicks::new(lo, hi, 9);
    let root = BitMapBackend::new(path, CONVERGENCE_SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let text = CONVERGENCE_TEXT;
    let mut chart = captioned_chart(&root, title, text, 80)
        .build_cartesian_2d(x.axis(), y.axis())
        .map_err(err)?;
    draw_ticked_mesh(&mut chart, (&x, &y), ("iteration", "best cost J"), text).map_err(err)?;
    let colour = series_colour(0);
    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            colour.stroke_width(3),
        ))
        .map_err(err)?;
    chart
        .draw_series(
            points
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
        let (lo, hi) = cost_axis(&[(0.0, 2.0), (1.0, 1.0)]);
        assert!((lo - 0.95).abs() < 1e-15 && (hi - 2.05).abs() < 1e-15);
        assert_eq!(cost_axis(&[(0.0, 4.0)]), (2.0, 6.0));
        assert_eq!(cost_axis(&[]), (0.0, 1.0));
    }

    #[test]
    fn systems_are_labelled_by_their_symbols() {
        assert_eq!(system_label(System::Alpha), "α");
        assert_eq!(system_label(System::Gamma), "Γ");
        assert_eq!(system_label(System::Both), "αΓ");
    }
}
