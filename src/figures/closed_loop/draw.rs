//! Drawing one closed-loop figure: title, legend, then one chart per channel or actuator.

use plotters::coord::Shift;
use plotters::prelude::*;
use stewart_runtime::trajectory::Row;

use super::Figure;
use super::legend::Legend;
use super::series::{decimate_by, tick_label, windowed, y_range};
use crate::figures::FigureError;
use crate::figures::style::{
    BACKGROUND, FONT, LIMIT_COLOUR, MESH_BOLD, MESH_LIGHT, TextSizes, closed_loop_text,
};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What the panels of one figure share.
struct Panels<'f, 'a> {
    figure: &'f Figure<'a>,
    /// The rows of each curve inside the figure's window.
    slices: Vec<&'a [Row]>,
    /// The ±limit drawn, if any.
    limit: Option<f64>,
    /// The time axis [t0, t1], s.
    time: (f64, f64),
    text: TextSizes,
    max_points: usize,
}

/// Draws `figure` into its PNG file, each series decimated to `max_points`.
pub(super) fn draw_figure(figure: &Figure<'_>, max_points: usize) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(&figure.path, e);
    let root = BitMapBackend::new(&figure.path, figure.size).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let single = figure.indices.len() == 1;
    let text = closed_loop_text(figure.size.0, single);
    let area = root
        .titled(&figure.title, (FONT, text.title).into_font())
        .map_err(err)?;
    let limit = shown_limit(figure);
    let legend = Legend::new(&area, figure, limit, text.axis).map_err(err)?;
    let (legend_area, body) = area.split_vertically(legend.height());
    legend.draw(&legend_area).map_err(err)?;
    let slices: Vec<&[Row]> = figure
        .curves
        .iter()
        .map(|c| windowed(&c.trajectory.rows, figure.window))
        .collect();
    let time = time_axis(figure.window, &slices);
    let shared = Panels {
        figure,
        slices,
        limit,
        time,
        text,
        max_points,
    };
    let panels = if single {
        vec![body]
    } else {
        body.split_evenly((2, 3))
    };
    for (panel, &index) in panels.iter().zip(figure.indices.iter()) {
        draw_panel(panel, &shared, index)?;
    }
    root.present().map_err(err)
}

/// The figure's ±limit, kept (lines and legend entry) only when some curve comes within half
/// of it; otherwise the lines would sit outside the axis range.
fn shown_limit(figure: &Figure<'_>) -> Option<f64> {
    figure.limit.filter(|l| {
        figure.curves.iter().any(|c| {
            windowed(&c.trajectory.rows, figure.window).iter().any(|r| {
                figure
                    .indices
                    .iter()
                    .any(|&i| figure.quantity.value(r, i).abs() > 0.5 * l)
            })
        })
    })
}

/// The window, or the time span of the rows; [0, 1] when that is empty.
fn time_axis(window: Option<(f64, f64)>, slices: &[&[Row]]) -> (f64, f64) {
    let (t0, t1) = window.unwrap_or_else(|| {
        slices
            .iter()
            .filter_map(|rows| Some((rows.first()?.t, rows.last()?.t)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (s, e)| {
                (a.min(s), b.max(e))
            })
    });
    if t0.is_finite() && t1.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    }
}

/// One chart: channel or actuator `index` of every curve, with the dashed limit lines.
fn draw_panel(panel: &Area<'_>, shared: &Panels<'_, '_>, index: usize) -> Result<(), FigureError> {
    let figure = shared.figure;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(&figure.path, e);
    let series: Vec<Vec<(f64, f64)>> = shared
        .slices
        .iter()
        .map(|rows| {
            decimate_by(
                rows.len(),
                |k| (rows[k].t, figure.quantity.value(&rows[k], index)),
                shared.max_points,
            )
        })
        .collect();
    let (lo, hi) = y_range(&series, shared.limit);
    let (t0, t1) = shared.time;
    let text = shared.text;
    let mut chart = ChartBuilder::on(panel)
        .margin(12)
        .x_label_area_size(text.axis * 2 + 14)
        .y_label_area_size(text.axis * 5)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(err)?;
    let y_fmt = |v: &f64| tick_label(*v, hi - lo);
    let x_fmt = |v: &f64| tick_label(*v, t1 - t0);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(figure.quantity.label(index))
        .x_labels(if figure.indices.len() == 1 { 12 } else { 8 })
        .y_labels(7)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, text.tick))
        .axis_desc_style((FONT, text.axis))
        .light_line_style(MESH_LIGHT)
        .bold_line_style(MESH_BOLD)
        .draw()
        .map_err(err)?;
    for y in shared.limit.into_iter().flat_map(|l| [l, -l]) {
        if y > lo && y < hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(t0, y), (t1, y)],
                    10,
                    6,
                    LIMIT_COLOUR.stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    for (curve, points) in figure.curves.iter().zip(series) {
        chart
            .draw_series(LineSeries::new(
                points,
                curve.colour.stroke_width(figure.stroke),
            ))
            .map_err(err)?;
    }
    Ok(())
}
