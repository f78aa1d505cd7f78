//! Drawing one closed-loop figure: title, legend, then one chart per channel or actuator.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use stewart_sim::trajectory::Row;

use super::legend::Legend;
use super::series::{AxisTicks, TickedAxis, data_range, decimate_by, draw_ticked_mesh, windowed};
use super::{Figure, Quantity, StopMark};
use crate::FigureError;
use crate::style::{
    BACKGROUND, Dash, FONT, LIMIT_COLOUR, REFERENCE_COLOUR, SeriesStyle, TEXT, TextSizes,
    closed_loop_text, text_drop, titled, use_bundled_font,
};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>;

/// The look of the dashed ±limit lines.
const LIMIT_STYLE: SeriesStyle = SeriesStyle {
    colour: LIMIT_COLOUR,
    dash: Dash::Dashed,
};

/// The look of the reference in pose figures.
const REFERENCE_STYLE: SeriesStyle = SeriesStyle {
    colour: REFERENCE_COLOUR,
    dash: Dash::Dashed,
};

/// What the panels of one figure share.
struct Panels<'f, 'a> {
    figure: &'f Figure<'a>,
    /// The rows of each curve inside the figure's window.
    slices: Vec<&'a [Row]>,
    /// The time axis.
    time: AxisTicks,
    /// Where stopped curves end.
    stops: Vec<StopMark>,
    text: TextSizes,
    max_points: usize,
}

/// Draws `figure` into its PNG file, each series decimated to `max_points`.
pub(super) fn draw_figure(figure: &Figure<'_>, max_points: usize) -> Result<(), FigureError> {
    use_bundled_font(&figure.path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(&figure.path, e);
    let root = BitMapBackend::new(&figure.path, figure.size).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let single = figure.indices.len() == 1;
    let text = closed_loop_text(figure.size.0, single);
    let area = titled(&root, &figure.title, text.title).map_err(err)?;
    let mut entries: Vec<(String, SeriesStyle)> = figure
        .legend_names()
        .into_iter()
        .zip(figure.curves.iter().map(|c| c.style))
        .collect();
    if figure.reference.is_some() {
        entries.push(("reference".to_string(), REFERENCE_STYLE));
    }
    if let Some(l) = figure.limit {
        entries.push((format!("±{l} N force limit"), LIMIT_STYLE));
    }
    let legend = Legend::new(&area, entries, text.axis).map_err(err)?;
    let (legend_area, body) = area.split_vertically(legend.height());
    legend.draw(&legend_area).map_err(err)?;
    let slices: Vec<&[Row]> = figure
        .curves
        .iter()
        .map(|c| windowed(&c.trajectory.rows, figure.window))
        .collect();
    let (t0, t1) = time_span(figure.window, &slices);
    let shared = Panels {
        figure,
        slices,
        time: AxisTicks::spanning(t0, t1, if single { 12 } else { 7 }),
        stops: figure.stop_marks(),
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

/// The window, or the time span of the rows; [0, 1] when that is empty.
fn time_span(window: Option<(f64, f64)>, slices: &[&[Row]]) -> (f64, f64) {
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

/// `quantity` (drawn units) of channel `index` over `rows`, decimated to `max_points`.
fn points(rows: &[Row], quantity: Quantity, index: usize, max_points: usize) -> Vec<(f64, f64)> {
    decimate_by(
        rows.len(),
        |k| (rows[k].t, quantity.drawn_value(&rows[k], index)),
        max_points,
    )
}

/// One chart: channel or actuator `index` of every curve, with the dashed limit lines and
/// the reference, if the figure has them.
fn draw_panel(panel: &Area<'_>, shared: &Panels<'_, '_>, index: usize) -> Result<(), FigureError> {
    let figure = shared.figure;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(&figure.path, e);
    let mut series: Vec<Vec<(f64, f64)>> = shared
        .slices
        .iter()
        .zip(figure.drawn())
        .map(|(rows, quantity)| points(rows, quantity, index, shared.max_points))
        .collect();
    let reference = figure.reference.and_then(|q| {
        let rows = shared.slices.first()?;
        Some(points(rows, q, index, shared.max_points))
    });
    if let Some(r) = &reference {
        series.push(r.clone());
    }
    let (lo, hi) = data_range(&series, figure.limit);
    let single = figure.indices.len() == 1;
    let y = AxisTicks::new(lo, hi, if single { 9 } else { 7 });
    let x = &shared.time;
    let text = shared.text;
    let mut chart = ChartBuilder::on(panel)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(text.axis * 2 + 14)
        .y_label_area_size(text.axis * 5)
        .build_cartesian_2d(x.axis(), y.axis())
        .map_err(err)?;
    let label = figure.y_label(index);
    draw_ticked_mesh(&mut chart, (x, &y), ("t [s]", &label), text).map_err(err)?;
    let stroke = figure.stroke;
    for l in figure.limit.into_iter().flat_map(|l| [l, -l]) {
        draw_line(
            &mut chart,
            vec![(x.start, l), (x.end, l)],
            LIMIT_STYLE,
            stroke,
        )
        .map_err(err)?;
    }
    let n = figure.curves.len();
    for (curve, points) in figure.curves.iter().zip(series.drain(..n)) {
        draw_line(&mut chart, points, curve.style, stroke).map_err(err)?;
    }
    if let Some(r) = reference {
        draw_line(&mut chart, r, REFERENCE_STYLE, stroke).map_err(err)?;
    }
    draw_stops(&mut chart, panel, shared, &y).map_err(err)
}

/// The stop marks of a panel: a dashed vertical line in the stopped curve's colour over the
/// whole y axis, and its label at the top, on a white ground, on the side of the line with
/// more room (the k-th mark's label in the k-th line).
fn draw_stops(
    chart: &mut Chart<'_, '_>,
    panel: &Area<'_>,
    shared: &Panels<'_, '_>,
    y: &AxisTicks,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
    let x = &shared.time;
    let px = shared.text.tick;
    let stroke = shared.figure.stroke + 1;
    for (k, mark) in shared.stops.iter().enumerate() {
        let style = SeriesStyle {
            colour: mark.style.colour,
            dash: Dash::Dashed,
        };
        draw_line(
            chart,
            vec![(mark.t, y.start), (mark.t, y.end)],
            style,
            stroke,
        )?;
        let left = mark.t > 0.5 * (x.start + x.end);
        let anchor = Pos::new(if left { HPos::Right } else { HPos::Left }, VPos::Top);
        let font = TextStyle::from((FONT, px).into_font())
            .color(&TEXT)
            .pos(anchor);
        let (w, h) = panel.estimate_text_size(&mark.text, &font)?;
        let (w, h) = (w as i32, h as i32);
        let dx = if left { -6 } else { 6 };
        let top = 6 + k as i32 * (h + 8);
        let (x0, x1) = if left {
            (dx - w - 3, dx + 3)
        } else {
            (dx - 3, dx + w + 3)
        };
        chart.plotting_area().draw(
            &(EmptyElement::at((mark.t, y.end))
                + Rectangle::new([(x0, top - 2), (x1, top + h + 4)], BACKGROUND.filled())
                + Text::new(mark.text.clone(), (dx, top + text_drop(px)), font)),
        )?;
    }
    Ok(())
}

/// Draws `points` as one line of `style`, `width` px wide.
fn draw_line(
    chart: &mut Chart<'_, '_>,
    points: Vec<(f64, f64)>,
    style: SeriesStyle,
    width: u32,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
    let stroke = style.colour.stroke_width(width);
    match style.dash.pattern(width) {
        None => chart.draw_series(LineSeries::new(points, stroke))?,
        Some((on, off)) => chart.draw_series(DashedLineSeries::new(points, on, off, stroke))?,
    };
    Ok(())
}
