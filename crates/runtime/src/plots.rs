//! PNG figures of closed-loop runs in the paper's figure families (issue 4): tracking
//! error (paper Figs 18–23, 40–45), Γ and α over time (Figs 24–27, 46–49), actuator
//! forces (Figs 28–33) and leg lengths (Figs 34–39), with the controllers overlaid.
//!
//! Every series is decimated by min/max bucketing before drawing (spikes survive), so a
//! figure costs the same for 10⁴ or 10⁶ rows. Non-finite values are skipped.

use std::fmt::Display;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;

use crate::trajectory::{Row, Trajectory};

/// Errors of figure generation.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created.
    #[error("plots: cannot create directory {path}: {source}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// No runs were given.
    #[error("plots: no runs to plot")]
    NoRuns,
    /// A run has no rows.
    #[error("plots: run `{run}` has no rows")]
    EmptyRun {
        /// Name of the run.
        run: String,
    },
    /// A channel or actuator index is not in 0..6.
    #[error("plots: index {index} out of range 0..6")]
    IndexOutOfRange {
        /// The rejected index.
        index: usize,
    },
    /// An option is out of its valid range.
    #[error("plots: invalid option `{option}`: {reason}")]
    InvalidOption {
        /// Name of the option.
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Drawing or encoding the figure failed.
    #[error("plots: drawing {path} failed: {message}")]
    Drawing {
        /// The figure file.
        path: PathBuf,
        /// The backend's error message.
        message: String,
    },
}

/// The quantity of a row drawn in a figure; `index` selects the channel or actuator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Tracking error e = q_ref − q (m, rad).
    Error,
    /// Error rate ė (m/s, rad/s).
    ErrorRate,
    /// Sliding variable σ = α∘e + ė (m/s, rad/s).
    Sigma,
    /// Surface slope α (1/s).
    Alpha,
    /// Reaching gain Γ (1/s).
    Gamma,
    /// Applied leg force τ (N).
    Force,
    /// Commanded leg force τ_cmd before clamping (N).
    ForceCommand,
    /// Leg length l (m).
    Leg,
    /// Generalised coordinate q (m, rad).
    Pose,
    /// Reference q_ref (m, rad).
    Reference,
}

/// Channel symbols of q = [x, y, z, φ, θ, ψ] for labels.
const SYMBOLS: [&str; 6] = ["x", "y", "z", "φ", "θ", "ψ"];

impl Quantity {
    /// The value of this quantity in `row` for channel or actuator `i` (0-based).
    #[inline]
    pub fn value(self, row: &Row, i: usize) -> f64 {
        match self {
            Self::Error => row.e[i],
            Self::ErrorRate => row.ed[i],
            Self::Sigma => row.diagnostics[6 * stewart_smc::SlidingMode::SIGMA + i],
            Self::Alpha => row.diagnostics[6 * stewart_smc::SlidingMode::ALPHA + i],
            Self::Gamma => row.diagnostics[6 * stewart_smc::SlidingMode::GAMMA + i],
            Self::Force => row.tau[i],
            Self::ForceCommand => row.tau_cmd[i],
            Self::Leg => row.legs[i],
            Self::Pose => row.q[i],
            Self::Reference => row.reference[i],
        }
    }

    /// True if the index runs over actuators 1…6 rather than channels x…ψ.
    pub fn per_actuator(self) -> bool {
        matches!(self, Self::Force | Self::ForceCommand | Self::Leg)
    }

    /// Axis label with SI unit, e.g. `e_θ [rad]` or `τ_3 [N]`.
    pub fn label(self, i: usize) -> String {
        let rot = i >= 3;
        let sym = SYMBOLS[i.min(5)];
        let n = i + 1;
        match self {
            Self::Error => format!("e_{sym} [{}]", if rot { "rad" } else { "m" }),
            Self::ErrorRate => format!("ė_{sym} [{}]", if rot { "rad/s" } else { "m/s" }),
            Self::Sigma => format!("σ_{sym} [{}]", if rot { "rad/s" } else { "m/s" }),
            Self::Alpha => format!("α_{sym} [1/s]"),
            Self::Gamma => format!("Γ_{sym} [1/s]"),
            Self::Force => format!("τ_{n} [N]"),
            Self::ForceCommand => format!("τ_cmd,{n} [N]"),
            Self::Leg => format!("l_{n} [m]"),
            Self::Pose => format!("{sym} [{}]", if rot { "rad" } else { "m" }),
            Self::Reference => format!("{sym}_ref [{}]", if rot { "rad" } else { "m" }),
        }
    }

    /// Name of the figure family for titles.
    pub fn title(self) -> &'static str {
        match self {
            Self::Error => "tracking error e = q_ref − q",
            Self::ErrorRate => "error rate ė",
            Self::Sigma => "sliding variable σ = α∘e + ė",
            Self::Alpha => "sliding-surface slope α",
            Self::Gamma => "reaching gain Γ",
            Self::Force => "applied actuator forces τ",
            Self::ForceCommand => "commanded actuator forces τ_cmd",
            Self::Leg => "leg lengths l",
            Self::Pose => "pose q",
            Self::Reference => "reference q_ref",
        }
    }
}

/// Figure options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotOptions {
    /// Width of multi-panel figures, px.
    pub width: u32,
    /// Height of multi-panel figures, px.
    pub height: u32,
    /// Width of single-channel figures, px.
    pub channel_width: u32,
    /// Height of single-channel figures, px.
    pub channel_height: u32,
    /// Maximum points per drawn series after min/max decimation.
    pub max_points: usize,
    /// Actuator force limit drawn as dashed ± lines in force figures, N.
    pub force_limit: f64,
    /// Start of the "settled" window of the `*_settled.png` figures, s.
    pub settle_time: f64,
    /// Time window [start, end] of [`plot_channel`] and [`plot_panels`]; `None` = whole run.
    pub window: Option<(f64, f64)>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            width: 1600,
            height: 1000,
            channel_width: 1600,
            channel_height: 900,
            max_points: 2000,
            force_limit: 100.0,
            settle_time: 1.0,
            window: None,
        }
    }
}

impl PlotOptions {
    /// Checks sizes, the point budget and the force limit.
    pub fn validate(&self) -> Result<(), PlotError> {
        let bad = |option, reason: String| Err(PlotError::InvalidOption { option, reason });
        for (option, v) in [
            ("width", self.width),
            ("height", self.height),
            ("channel_width", self.channel_width),
            ("channel_height", self.channel_height),
        ] {
            if !(200..=10_000).contains(&v) {
                return bad(option, format!("{v} px is outside 200..=10000"));
            }
        }
        if self.max_points < 4 {
            return bad("max_points", format!("{} is below 4", self.max_points));
        }
        if !self.force_limit.is_finite() || self.force_limit <= 0.0 {
            return bad(
                "force_limit",
                format!("{} is not positive", self.force_limit),
            );
        }
        if !self.settle_time.is_finite() || self.settle_time < 0.0 {
            return bad("settle_time", format!("{} is not >= 0", self.settle_time));
        }
        if let Some((a, b)) = self.window {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return bad("window", format!("[{a}, {b}] is not a finite interval"));
            }
        }
        Ok(())
    }
}

/// Series colours (Tableau 10), assigned by a run's position in the input.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour of the force-limit lines.
const LIMIT_COLOUR: RGBColor = RGBColor(60, 60, 60);

/// Font family; plotters' ttf backend resolves it through fontconfig (DejaVu Sans).
const FONT: &str = "sans-serif";

/// Min/max bucket decimation of `points` to at most `max_points` (≥ 2) finite points.
///
/// The index range is cut into `max_points / 2` equal buckets; each contributes its
/// minimum and maximum in time order, so every spike survives. Non-finite points are
/// dropped. Inputs already within the budget are returned unchanged (minus non-finite).
pub fn decimate_min_max(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    decimate_by(points.len(), |k| points[k], max_points)
}

fn decimate_by(n: usize, get: impl Fn(usize) -> (f64, f64), max_points: usize) -> Vec<(f64, f64)> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let max_points = max_points.max(2);
    if n <= max_points {
        return (0..n).map(&get).filter(finite).collect();
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let start = b * n / buckets;
        let end = (b + 1) * n / buckets;
        let mut lo: Option<(usize, (f64, f64))> = None;
        let mut hi: Option<(usize, (f64, f64))> = None;
        for k in start..end {
            let p = get(k);
            if !finite(&p) {
                continue;
            }
            if lo.is_none_or(|(_, q)| p.1 < q.1) {
                lo = Some((k, p));
            }
            if hi.is_none_or(|(_, q)| p.1 > q.1) {
                hi = Some((k, p));
            }
        }
        match (lo, hi) {
            (Some((kl, pl)), Some((kh, ph))) if kl != kh => {
                if kl < kh {
                    out.extend([pl, ph]);
                } else {
                    out.extend([ph, pl]);
                }
            }
            (Some((_, p)), _) => out.push(p),
            _ => {}
        }
    }
    out
}

/// One drawn run: name, data and colour.
struct Curve<'a> {
    name: &'a str,
    trajectory: &'a Trajectory,
    colour: RGBColor,
}

/// A figure to draw.
struct Figure<'a> {
    path: PathBuf,
    title: String,
    quantity: Quantity,
    /// Channels/actuators, one panel each.
    indices: Vec<usize>,
    curves: Vec<Curve<'a>>,
    /// Draw dashed ±limit lines at this value.
    limit: Option<f64>,
    /// Only rows with t in this window.
    window: Option<(f64, f64)>,
    size: (u32, u32),
    stroke: u32,
}

fn check_runs(runs: &[(&str, &Trajectory)]) -> Result<(), PlotError> {
    if runs.is_empty() {
        return Err(PlotError::NoRuns);
    }
    if let Some((name, _)) = runs.iter().find(|(_, t)| t.rows.is_empty()) {
        return Err(PlotError::EmptyRun {
            run: (*name).to_string(),
        });
    }
    Ok(())
}

fn curves<'a>(runs: &[(&'a str, &'a Trajectory)]) -> Vec<Curve<'a>> {
    runs.iter()
        .enumerate()
        .map(|(k, (name, trajectory))| Curve {
            name,
            trajectory,
            colour: PALETTE[k % PALETTE.len()],
        })
        .collect()
}

/// True if α (or Γ) changes anywhere in the run, i.e. the run has a fuzzy scheduler.
fn varies(trajectory: &Trajectory, quantity: Quantity) -> bool {
    let Some(first) = trajectory.rows.first() else {
        return false;
    };
    trajectory
        .rows
        .iter()
        .any(|r| (0..6).any(|i| quantity.value(r, i) != quantity.value(first, i)))
}

/// Writes the paper's figure families for one scenario into `dir` (created if needed)
/// with default [`PlotOptions`]; returns the files written. See [`plot_scenario_with`].
pub fn plot_scenario(
    dir: &Path,
    title_prefix: &str,
    runs: &[(&str, &Trajectory)],
) -> Result<Vec<PathBuf>, PlotError> {
    plot_scenario_with(dir, title_prefix, runs, &PlotOptions::default())
}

/// Writes, in parallel and in this order: `tracking_error.png` (e per channel, whole
/// run), `tracking_error_settled.png` (the same for t ≥ settle_time, so steady-state
/// differences show), `gamma.png` and `alpha.png` (only runs whose Γ / α vary; a file is
/// skipped if none does), `forces.png` (applied τ with dashed ±force_limit), `legs.png`
/// (leg lengths), `tracking_error_theta.png` and `tracking_error_theta_settled.png`
/// (e_θ alone, larger). `options.window` is ignored here. Returns the files written.
pub fn plot_scenario_with(
    dir: &Path,
    title_prefix: &str,
    runs: &[(&str, &Trajectory)],
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    check_runs(runs)?;
    options.validate()?;
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let end = runs
        .iter()
        .filter_map(|(_, t)| t.rows.last().map(|r| r.t))
        .fold(f64::NEG_INFINITY, f64::max);
    let settled = (end > options.settle_time).then_some((options.settle_time, end));
    let whole = PlotOptions {
        window: None,
        ..*options
    };
    let after = PlotOptions {
        window: settled,
        ..*options
    };
    let settled_title = format!("{title_prefix}, t ≥ {} s", options.settle_time);
    let all = curves(runs);
    let varying = |quantity| -> Vec<Curve<'_>> {
        curves(runs)
            .into_iter()
            .filter(|c| varies(c.trajectory, quantity))
            .collect()
    };
    let mut figures = vec![panel_figure(
        dir.join("tracking_error.png"),
        title_prefix,
        all,
        Quantity::Error,
        &whole,
    )];
    if settled.is_some() {
        figures.push(panel_figure(
            dir.join("tracking_error_settled.png"),
            &settled_title,
            curves(runs),
            Quantity::Error,
            &after,
        ));
    }
    for (file, quantity) in [
        ("gamma.png", Quantity::Gamma),
        ("alpha.png", Quantity::Alpha),
    ] {
        let subset = varying(quantity);
        if !subset.is_empty() {
            figures.push(panel_figure(
                dir.join(file),
                title_prefix,
                subset,
                quantity,
                &whole,
            ));
        }
    }
    for (file, quantity) in [("forces.png", Quantity::Force), ("legs.png", Quantity::Leg)] {
        figures.push(panel_figure(
            dir.join(file),
            title_prefix,
            curves(runs),
            quantity,
            &whole,
        ));
    }
    figures.push(channel_figure(
        dir.join("tracking_error_theta.png"),
        title_prefix,
        curves(runs),
        Quantity::Error,
        4,
        &whole,
    ));
    if settled.is_some() {
        figures.push(channel_figure(
            dir.join("tracking_error_theta_settled.png"),
            &settled_title,
            curves(runs),
            Quantity::Error,
            4,
            &after,
        ));
    }
    figures
        .par_iter()
        .map(|f| draw_figure(f, options.max_points).map(|()| f.path.clone()))
        .collect()
}

fn force_limit(quantity: Quantity, options: &PlotOptions) -> Option<f64> {
    matches!(quantity, Quantity::Force | Quantity::ForceCommand).then_some(options.force_limit)
}

fn panel_figure<'a>(
    path: PathBuf,
    title_prefix: &str,
    curves: Vec<Curve<'a>>,
    quantity: Quantity,
    options: &PlotOptions,
) -> Figure<'a> {
    Figure {
        path,
        title: format!("{title_prefix} — {}", quantity.title()),
        quantity,
        indices: (0..6).collect(),
        curves,
        limit: force_limit(quantity, options),
        window: options.window,
        size: (options.width, options.height),
        stroke: 1,
    }
}

fn channel_figure<'a>(
    path: PathBuf,
    title_prefix: &str,
    curves: Vec<Curve<'a>>,
    quantity: Quantity,
    index: usize,
    options: &PlotOptions,
) -> Figure<'a> {
    let what = if quantity.per_actuator() {
        format!("{}, actuator {}", quantity.title(), index + 1)
    } else {
        format!("{}, channel {}", quantity.title(), SYMBOLS[index])
    };
    Figure {
        path,
        title: format!("{title_prefix} — {what}"),
        quantity,
        indices: vec![index],
        curves,
        limit: force_limit(quantity, options),
        window: options.window,
        size: (options.channel_width, options.channel_height),
        stroke: 2,
    }
}

/// Writes one larger single-panel figure of `quantity` for channel/actuator `index`
/// (0-based) with all runs overlaid, e.g. `e_θ` for the README; returns `path`.
pub fn plot_channel(
    path: &Path,
    title_prefix: &str,
    runs: &[(&str, &Trajectory)],
    quantity: Quantity,
    index: usize,
    options: &PlotOptions,
) -> Result<PathBuf, PlotError> {
    check_runs(runs)?;
    options.validate()?;
    if index >= 6 {
        return Err(PlotError::IndexOutOfRange { index });
    }
    let figure = channel_figure(
        path.to_path_buf(),
        title_prefix,
        curves(runs),
        quantity,
        index,
        options,
    );
    draw_figure(&figure, options.max_points)?;
    Ok(figure.path)
}

/// Writes a 2×3 figure of `quantity` (one panel per channel or actuator) with all runs
/// overlaid; returns `path`.
pub fn plot_panels(
    path: &Path,
    title_prefix: &str,
    runs: &[(&str, &Trajectory)],
    quantity: Quantity,
    options: &PlotOptions,
) -> Result<PathBuf, PlotError> {
    check_runs(runs)?;
    options.validate()?;
    let figure = panel_figure(
        path.to_path_buf(),
        title_prefix,
        curves(runs),
        quantity,
        options,
    );
    draw_figure(&figure, options.max_points)?;
    Ok(figure.path)
}

/// Tick label with as many decimals as the axis span needs.
fn tick_label(v: f64, span: f64) -> String {
    let magnitude = span.abs().max(f64::MIN_POSITIVE);
    if !(1e-3..1e5).contains(&magnitude) {
        return format!("{v:.2e}");
    }
    let decimals = (-(magnitude / 8.0).log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        format!("{:.decimals$}", 0.0)
    } else {
        s
    }
}

/// Padded finite (min, max) over the series and the ±limit lines when the data come
/// within half of the limit.
fn y_range(series: &[Vec<(f64, f64)>], limit: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in series.iter().flatten() {
        lo = lo.min(p.1);
        hi = hi.max(p.1);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if let Some(l) = limit {
        if lo.abs().max(hi.abs()) > 0.5 * l {
            lo = lo.min(-l);
            hi = hi.max(l);
        }
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        (0.05 * lo.abs()).max(1e-9_f64)
    };
    (lo - pad, hi + pad)
}

fn draw_error(path: &Path) -> impl Fn(&dyn Display) -> PlotError + '_ {
    move |e| PlotError::Drawing {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The rows with t in `window` (rows are in time order), or all rows.
fn windowed(rows: &[Row], window: Option<(f64, f64)>) -> &[Row] {
    match window {
        Some((a, b)) => {
            let start = rows.partition_point(|r| r.t < a);
            let end = rows.partition_point(|r| r.t <= b).max(start);
            &rows[start..end]
        }
        None => rows,
    }
}

fn draw_figure(figure: &Figure<'_>, max_points: usize) -> Result<(), PlotError> {
    let err = draw_error(&figure.path);
    let root = BitMapBackend::new(&figure.path, figure.size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let single = figure.indices.len() == 1;
    let (title_px, text_px) = match (figure.size.0 >= 1200, single) {
        (true, true) => (34, 22),
        (true, false) => (30, 18),
        (false, _) => (20, 13),
    };
    let area = root
        .titled(&figure.title, (FONT, title_px).into_font())
        .map_err(|e| err(&e))?;
    // The ±limit lines (and their legend entry) only when some curve comes within half of
    // the limit; otherwise they would sit outside the axis range.
    let limit = figure.limit.filter(|l| {
        figure.curves.iter().any(|c| {
            windowed(&c.trajectory.rows, figure.window).iter().any(|r| {
                figure
                    .indices
                    .iter()
                    .any(|&i| figure.quantity.value(r, i).abs() > 0.5 * l)
            })
        })
    });
    let legend = Legend::new(&area, figure, limit, text_px).map_err(|e| err(&e))?;
    let (legend_area, body) = area.split_vertically(legend.height());
    legend.draw(&legend_area).map_err(|e| err(&e))?;

    let slices: Vec<&[Row]> = figure
        .curves
        .iter()
        .map(|c| windowed(&c.trajectory.rows, figure.window))
        .collect();
    let (t0, t1) = figure.window.unwrap_or_else(|| {
        slices
            .iter()
            .filter_map(|rows| Some((rows.first()?.t, rows.last()?.t)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (s, e)| {
                (a.min(s), b.max(e))
            })
    });
    let (t0, t1) = if t0.is_finite() && t1.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    };
    let panels = if single {
        vec![body]
    } else {
        body.split_evenly((2, 3))
    };
    for (panel, &index) in panels.iter().zip(figure.indices.iter()) {
        let series: Vec<Vec<(f64, f64)>> = slices
            .iter()
            .map(|rows| {
                decimate_by(
                    rows.len(),
                    |k| (rows[k].t, figure.quantity.value(&rows[k], index)),
                    max_points,
                )
            })
            .collect();
        let (lo, hi) = y_range(&series, limit);
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(text_px * 2 + 14)
            .y_label_area_size(text_px * 5)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| err(&e))?;
        let y_fmt = |v: &f64| tick_label(*v, hi - lo);
        let x_fmt = |v: &f64| tick_label(*v, t1 - t0);
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(figure.quantity.label(index))
            .x_labels(if single { 12 } else { 8 })
            .y_labels(7)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, text_px - 2))
            .axis_desc_style((FONT, text_px))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(205, 205, 205))
            .draw()
            .map_err(|e| err(&e))?;
        if let Some(l) = limit {
            for y in [l, -l].into_iter().filter(|y| *y > lo && *y < hi) {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(t0, y), (t1, y)],
                        10,
                        6,
                        LIMIT_COLOUR.stroke_width(1),
                    ))
                    .map_err(|e| err(&e))?;
            }
        }
        for (curve, points) in figure.curves.iter().zip(series) {
            chart
                .draw_series(LineSeries::new(
                    points,
                    curve.colour.stroke_width(figure.stroke),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))
}

/// Legend geometry, px: line sample length, sample-to-text gap, entry spacing.
const LEGEND_SAMPLE: i32 = 34;
const LEGEND_GAP: i32 = 8;
const LEGEND_SPACING: i32 = 32;

/// A figure's legend: one entry per curve plus the dashed force-limit entry, laid out in
/// centred lines that wrap at the figure width.
struct Legend<'a> {
    /// (label, colour; `None` = the dashed limit line, width of the label in px).
    entries: Vec<(String, Option<RGBColor>, i32)>,
    /// Entry indices per line.
    lines: Vec<Vec<usize>>,
    style: TextStyle<'a>,
    line_height: u32,
}

impl<'a> Legend<'a> {
    fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        figure: &Figure<'_>,
        limit: Option<f64>,
        text_px: u32,
    ) -> Result<Self, DrawingAreaErrorKind<DB::ErrorType>> {
        let style =
            TextStyle::from((FONT, text_px).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        let mut labels: Vec<(String, Option<RGBColor>)> = figure
            .curves
            .iter()
            .map(|c| (c.name.to_string(), Some(c.colour)))
            .collect();
        if let Some(l) = limit {
            labels.push((format!("±{l} N force limit"), None));
        }
        let mut entries = Vec::with_capacity(labels.len());
        for (label, colour) in labels {
            let (w, _) = area.estimate_text_size(&label, &style)?;
            entries.push((label, colour, w as i32));
        }
        let available = area.dim_in_pixel().0 as i32 - 40;
        let mut lines: Vec<Vec<usize>> = Vec::new();
        let mut used = 0;
        for (k, (_, _, w)) in entries.iter().enumerate() {
            let width = LEGEND_SAMPLE + LEGEND_GAP + w;
            match lines.last_mut() {
                Some(line) if used + LEGEND_SPACING + width <= available => {
                    line.push(k);
                    used += LEGEND_SPACING + width;
                }
                _ => {
                    lines.push(vec![k]);
                    used = width;
                }
            }
        }
        Ok(Self {
            entries,
            lines,
            style,
            line_height: text_px * 3 / 2 + 4,
        })
    }

    /// Height the legend needs, px.
    fn height(&self) -> u32 {
        self.line_height * self.lines.len().max(1) as u32 + 8
    }

    /// Draws the legend centred in `area`.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let width = area.dim_in_pixel().0 as i32;
        for (row, line) in self.lines.iter().enumerate() {
            let total: i32 = line
                .iter()
                .map(|&k| LEGEND_SAMPLE + LEGEND_GAP + self.entries[k].2)
                .sum::<i32>()
                + LEGEND_SPACING * (line.len() as i32 - 1);
            let mut x = ((width - total) / 2).max(4);
            let y = 4 + (self.line_height * row as u32 + self.line_height / 2) as i32;
            for &k in line {
                let (label, colour, w) = &self.entries[k];
                let end = x + LEGEND_SAMPLE;
                match colour {
                    Some(c) => {
                        area.draw(&PathElement::new(vec![(x, y), (end, y)], c.stroke_width(3)))?
                    }
                    None => {
                        for dash in (x..end).step_by(13) {
                            area.draw(&PathElement::new(
                                vec![(dash, y), ((dash + 8).min(end), y)],
                                LIMIT_COLOUR.stroke_width(1),
                            ))?;
                        }
                    }
                }
                area.draw(&Text::new(
                    label.clone(),
                    (end + LEGEND_GAP, y),
                    self.style.clone(),
                ))?;
                x = end + LEGEND_GAP + w + LEGEND_SPACING;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_spikes_order_and_budget() {
        let n = 10_000;
        let mut pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (2.0 * t).sin())
            })
            .collect();
        pts[4321].1 = 50.0;
        pts[7777].1 = -30.0;
        pts[100].1 = f64::NAN;
        let d = decimate_min_max(&pts, 2000);
        assert!(d.len() <= 2000 && d.len() >= 1900, "len {}", d.len());
        assert!(d.contains(&pts[4321]) && d.contains(&pts[7777]));
        assert!(d.iter().all(|p| p.1.is_finite()));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        // Every bucket keeps its extremes, so global extremes of the input survive.
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        assert_eq!((lo, hi), (-30.0, 50.0));
    }

    #[test]
    fn decimation_within_budget_is_identity_minus_non_finite() {
        let pts = vec![(0.0, 1.0), (1.0, f64::INFINITY), (2.0, 3.0)];
        assert_eq!(decimate_min_max(&pts, 10), vec![(0.0, 1.0), (2.0, 3.0)]);
    }

    #[test]
    fn tick_labels_follow_span() {
        assert_eq!(tick_label(0.25, 0.05), "0.250");
        assert_eq!(tick_label(-100.0, 200.0), "-100");
        assert_eq!(tick_label(-0.0001, 0.1), "0.00");
        assert_eq!(tick_label(2e-5, 1e-4), "2.00e-5");
    }

    #[test]
    fn y_range_includes_limits_only_near_saturation() {
        let far = vec![vec![(0.0, -10.0), (1.0, 20.0)]];
        let (lo, hi) = y_range(&far, Some(100.0));
        assert!((lo - -11.5).abs() < 1e-12 && (hi - 21.5).abs() < 1e-12);
        let near = vec![vec![(0.0, -60.0), (1.0, 20.0)]];
        let (lo, hi) = y_range(&near, Some(100.0));
        assert!((lo - -110.0).abs() < 1e-12 && (hi - 110.0).abs() < 1e-12);
    }

    #[test]
    fn labels_carry_si_units() {
        assert_eq!(Quantity::Error.label(4), "e_θ [rad]");
        assert_eq!(Quantity::Error.label(0), "e_x [m]");
        assert_eq!(Quantity::Force.label(2), "τ_3 [N]");
        assert_eq!(Quantity::Leg.label(5), "l_6 [m]");
        assert_eq!(Quantity::Gamma.label(3), "Γ_φ [1/s]");
    }
}
