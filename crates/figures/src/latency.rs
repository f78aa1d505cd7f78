//! The latency histogram of a realtime deploy: how long the controller took to answer each
//! state (state published → command received), over log-spaced bins, with the deadline
//! budget and the percentiles marked.

use std::path::Path;

use plotters::prelude::*;

use crate::FigureError;
use crate::style::{
    BACKGROUND, CONVERGENCE_SIZE, CONVERGENCE_TEXT, FONT, LIMIT_COLOUR, MESH_BOLD, MESH_LIGHT,
    series_colour,
};

/// One bin: lower and upper edge (µs) and its count.
pub type Bin = (f64, f64, u64);

/// Draws the histogram of `bins` to `path`; `budget_us` (half the control period: the
/// latest a command is applied) is drawn as a dashed line, and the title carries `note`
/// (e.g. the percentiles).
pub fn plot_latency_histogram(
    bins: &[Bin],
    budget_us: f64,
    note: &str,
    path: &Path,
) -> Result<(), FigureError> {
    let err = |e: &dyn std::fmt::Display| FigureError::drawing(path, e);
    let used: Vec<&Bin> = bins.iter().filter(|b| b.2 > 0).collect();
    let lo = used.first().map_or(1.0, |b| b.0).min(budget_us) / 2.0;
    let hi = used.last().map_or(1e3, |b| b.1).max(budget_us) * 2.0;
    let top = used.iter().map(|b| b.2).max().unwrap_or(1) as f64;
    crate::style::use_bundled_font(path)?;
    let root = BitMapBackend::new(path, CONVERGENCE_SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(|e| err(&e))?;
    let t = CONVERGENCE_TEXT;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Latency state → command: {note}"), (FONT, t.title))
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(80)
        .build_cartesian_2d((lo.max(0.5)..hi).log_scale(), (0.5..top * 2.0).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("latency [µs] (log scale)")
        .y_desc("commands (log scale)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, t.tick))
        .axis_desc_style((FONT, t.axis))
        .light_line_style(MESH_LIGHT)
        .bold_line_style(MESH_BOLD)
        .draw()
        .map_err(|e| err(&e))?;
    let fill = series_colour(0);
    chart
        .draw_series(
            used.iter().map(|&&(a, b, n)| {
                Rectangle::new([(a, 0.5), (b, n as f64)], fill.mix(0.8).filled())
            }),
        )
        .map_err(|e| err(&e))?
        .label("commands per bin")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], fill.filled()));
    chart
        .draw_series(DashedLineSeries::new(
            [(budget_us, 0.5), (budget_us, top * 2.0)],
            8,
            6,
            LIMIT_COLOUR.stroke_width(2),
        ))
        .map_err(|e| err(&e))?
        .label(format!("apply budget {budget_us:.0} µs (half a period)"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], LIMIT_COLOUR.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(BACKGROUND.mix(0.9))
        .border_style(MESH_BOLD)
        .label_font((FONT, t.axis))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
