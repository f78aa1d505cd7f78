//! PNG figures of closed-loop runs in the paper's figure families: tracking error (paper
//! Figs 18–23, 40–45), Γ and α over time (Figs 24–27, 46–49), actuator forces (Figs 28–33)
//! and leg lengths (Figs 34–39), with the controllers overlaid; plus the pose against its
//! reference, the sliding variable σ and the disturbance wrench.
//!
//! Values are drawn in the units of the metric tables: mm and mrad (and mm/s, mrad/s) for
//! poses, errors and rates, mm for leg lengths, N and N·m for forces and moments.
//!
//! Every series is decimated by min/max bucketing before drawing (spikes survive), so a
//! figure costs the same for 10⁴ or 10⁶ rows. Non-finite values are skipped.

mod draw;
mod legend;
mod series;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use stewart_experiment::execute::RunResult;
use stewart_experiment::experiment::Experiment;
use stewart_sim::trajectory::{LogColumns, Row, Trajectory};

use crate::FigureError;
use crate::style::{SeriesStyle, series_style};
use draw::draw_figure;
pub use series::{AxisTicks, decimate_min_max};
pub(crate) use series::{TickedAxis, draw_ticked_mesh, log_axis};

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
    /// Applied leg force command τ (N): the force itself on a plant without an actuator model.
    Force,
    /// Actuator force f (N, the `force_i` columns of a plant with an actuator model); a run
    /// without them is drawn as its τ, which is f there, and named so in the legend.
    ActuatorForce,
    /// Commanded leg force τ_cmd before clamping (N).
    ForceCommand,
    /// Leg length l (m).
    Leg,
    /// Generalised coordinate q (m, rad).
    Pose,
    /// Reference q_ref (m, rad).
    Reference,
    /// Disturbance wrench at P in frame A, [f_x, f_y, f_z, m_x, m_y, m_z] (N, N·m).
    Disturbance,
}

/// Channel symbols of q = [x, y, z, φ, θ, ψ] for labels.
const SYMBOLS: [&str; 6] = ["x", "y", "z", "φ", "θ", "ψ"];

/// Component symbols of the disturbance wrench for labels.
const WRENCH: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// Drawn values per logged (SI) value: m → mm, rad → mrad.
const MILLI: f64 = 1e3;

impl Quantity {
    /// The value of this quantity in `row` for channel or actuator `i` (0-based).
    #[inline]
    pub fn value(self, row: &Row, i: usize) -> f64 {
        match self {
            Self::Error => row.e[i],
            Self::ErrorRate => row.ed[i],
            Self::Sigma | Self::Alpha | Self::Gamma => {
                row.diagnostics[self.diagnostic_offset() + i]
            }
            Self::Force => row.tau[i],
            Self::ActuatorForce => row.force[i],
            Self::ForceCommand => row.tau_cmd[i],
            Self::Leg => row.legs[i],
            Self::Pose => row.q[i],
            Self::Reference => row.reference[i],
            Self::Disturbance => row.disturbance[i],
        }
    }

    /// The factor from the logged SI value to the drawn one (1000 for m → mm and
    /// rad → mrad; 1 for forces, moments, α and Γ).
    pub fn scale(self) -> f64 {
        match self {
            Self::Error
            | Self::ErrorRate
            | Self::Sigma
            | Self::Leg
            | Self::Pose
            | Self::Reference => MILLI,
            Self::Alpha
            | Self::Gamma
            | Self::Force
            | Self::ActuatorForce
            | Self::ForceCommand
            | Self::Disturbance => 1.0,
        }
    }

    /// The drawn value: [`Self::value`] × [`Self::scale`], in the unit of [`Self::unit`].
    #[inline]
    pub fn drawn_value(self, row: &Row, i: usize) -> f64 {
        self.value(row, i) * self.scale()
    }

    /// The unit of drawn values of channel or actuator `i`, e.g. `mm` or `mrad/s`.
    pub fn unit(self, i: usize) -> &'static str {
        let rot = i >= 3;
        match self {
            Self::Error | Self::Pose | Self::Reference => {
                if rot {
                    "mrad"
                } else {
                    "mm"
                }
            }
            Self::ErrorRate | Self::Sigma => {
                if rot {
                    "mrad/s"
                } else {
                    "mm/s"
                }
            }
            Self::Alpha | Self::Gamma => "1/s",
            Self::Force | Self::ActuatorForce | Self::ForceCommand => "N",
            Self::Leg => "mm",
            Self::Disturbance => {
                if rot {
                    "N·m"
                } else {
                    "N"
                }
            }
        }
    }

    /// Where the sliding mode controller logs σ, α and Γ among its diagnostics (other
    /// quantities: 0). Runs of other controllers have no such figures (see [`Self::logged_by`]).
    fn diagnostic_offset(self) -> usize {
        use stewart_smc::SlidingMode;
        match self {
            Self::Sigma => 6 * SlidingMode::SIGMA,
            Self::Alpha => 6 * SlidingMode::ALPHA,
            Self::Gamma => 6 * SlidingMode::GAMMA,
            _ => 0,
        }
    }

    /// True if a run with these log columns carries this quantity (σ, α and Γ only where
    /// the controller logs `sigma_*`, `alpha_*`, `gamma_*` as the sliding mode controller does).
    pub fn logged_by(self, columns: &LogColumns) -> bool {
        let prefix = match self {
            Self::Sigma => "sigma",
            Self::Alpha => "alpha",
            Self::Gamma => "gamma",
            Self::ActuatorForce => return columns.hardware().force,
            _ => return true,
        };
        columns.group(prefix) == Some(self.diagnostic_offset())
    }

    /// True if the index runs over actuators 1…6 rather than channels x…ψ.
    pub fn per_actuator(self) -> bool {
        matches!(
            self,
            Self::Force | Self::ActuatorForce | Self::ForceCommand | Self::Leg
        )
    }

    /// What is drawn of a run with these log columns: τ for [`Self::ActuatorForce`] where
    /// the log has no `force_i` (no actuator model, so τ is the force), else `self`.
    pub fn drawn_for(self, columns: &LogColumns) -> Quantity {
        match self {
            Self::ActuatorForce if !columns.hardware().force => Self::Force,
            q => q,
        }
    }

    /// The symbol of the drawn value in a legend, e.g. `f_1` (`f` for every actuator).
    fn symbol(self, index: Option<usize>) -> String {
        let n = index.map_or(String::new(), |i| format!("_{}", i.min(5) + 1));
        match self {
            Self::ActuatorForce => format!("f{n}"),
            Self::Force => format!("τ{n}"),
            Self::ForceCommand => format!("τ_cmd{n}"),
            _ => String::new(),
        }
    }

    /// Axis label with the drawn unit, e.g. `e_θ [mrad]` or `τ_3 [N]`.
    pub fn label(self, i: usize) -> String {
        let i = i.min(5);
        let sym = SYMBOLS[i];
        let n = i + 1;
        let unit = self.unit(i);
        match self {
            Self::Error => format!("e_{sym} [{unit}]"),
            Self::ErrorRate => format!("ė_{sym} [{unit}]"),
            Self::Sigma => format!("σ_{sym} [{unit}]"),
            Self::Alpha => format!("α_{sym} [{unit}]"),
            Self::Gamma => format!("Γ_{sym} [{unit}]"),
            Self::Force => format!("τ_{n} [{unit}]"),
            Self::ActuatorForce => format!("f_{n} [{unit}]"),
            Self::ForceCommand => format!("τ_cmd,{n} [{unit}]"),
            Self::Leg => format!("l_{n} [{unit}]"),
            Self::Pose => format!("{sym} [{unit}]"),
            Self::Reference => format!("{sym}_ref [{unit}]"),
            Self::Disturbance => format!("d_{} [{unit}]", WRENCH[i]),
        }
    }

    /// The name of channel or actuator `i` in a title, e.g. `channel θ` or `actuator 3`.
    fn component(self, i: usize) -> String {
        match self {
            Self::Force | Self::ActuatorForce | Self::ForceCommand | Self::Leg => {
                format!("actuator {}", i + 1)
            }
            Self::Disturbance => format!("component d_{}", WRENCH[i.min(5)]),
            _ => format!("channel {}", SYMBOLS[i.min(5)]),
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
            Self::ActuatorForce => "actuator forces f",
            Self::ForceCommand => "commanded actuator forces τ_cmd",
            Self::Leg => "leg lengths l",
            Self::Pose => "pose q and reference q_ref",
            Self::Reference => "reference q_ref",
            Self::Disturbance => "disturbance wrench d",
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
    pub fn validate(&self) -> Result<(), FigureError> {
        let bad = |option, reason: String| Err(FigureError::InvalidOption { option, reason });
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

/// A run to draw: its name in the legends, its rows and, if it stopped early, why (the
/// reason of its `PARTIAL` marker or run result, see [`crate::stop::stop_label`]).
#[derive(Clone, Copy, Debug)]
pub struct DrawnRun<'a> {
    /// The name in the legends.
    pub name: &'a str,
    /// The rows.
    pub trajectory: &'a Trajectory,
    /// Why the run stopped early, if it did: its figures mark where its data ends.
    pub stop: Option<&'a str>,
}

impl<'a> DrawnRun<'a> {
    /// A run that did not stop early.
    pub fn new(name: &'a str, trajectory: &'a Trajectory) -> Self {
        Self {
            name,
            trajectory,
            stop: None,
        }
    }

    /// The run of `result`, named `name`, stopped where its error says it stopped.
    pub fn of_result(name: &'a str, result: &'a RunResult) -> Self {
        Self {
            name,
            trajectory: &result.trajectory,
            stop: result.error.as_deref(),
        }
    }
}

/// One drawn run: name, data, look and the reason it stopped early, if it did.
struct Curve<'a> {
    name: &'a str,
    trajectory: &'a Trajectory,
    style: SeriesStyle,
    stop: Option<&'a str>,
}

/// A vertical line where the data of a stopped run ends, labelled with why.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StopMark {
    /// Time of the run's last row, s.
    pub t: f64,
    /// `stopped: <reason>` (with the run's name first when the figure has several runs).
    pub text: String,
    /// The run's look.
    pub style: SeriesStyle,
}

/// A figure to draw.
struct Figure<'a> {
    path: PathBuf,
    title: String,
    quantity: Quantity,
    /// Channels/actuators, one panel each.
    indices: Vec<usize>,
    curves: Vec<Curve<'a>>,
    /// Draw dashed ±limit lines at this value (always inside the y range).
    limit: Option<f64>,
    /// Also draw this quantity of the first curve, dashed black, as "reference".
    reference: Option<Quantity>,
    /// Only rows with t in this window.
    window: Option<(f64, f64)>,
    size: (u32, u32),
    stroke: u32,
}

impl Figure<'_> {
    /// The stop marks of the stopped curves whose last row is inside the figure's window.
    fn stop_marks(&self) -> Vec<StopMark> {
        let several = self.curves.len() > 1;
        self.curves
            .iter()
            .filter_map(|c| {
                let reason = c.stop?;
                let t = c.trajectory.rows.last()?.t;
                if let Some((a, b)) = self.window
                    && !(a..=b).contains(&t)
                {
                    return None;
                }
                let label = crate::stop::stop_label(reason);
                let text = match several {
                    true => format!("{} stopped: {label}", c.name),
                    false => format!("stopped: {label}"),
                };
                Some(StopMark {
                    t,
                    text,
                    style: c.style,
                })
            })
            .collect()
    }

    /// What is drawn of each curve ([`Quantity::drawn_for`] its log).
    fn drawn(&self) -> Vec<Quantity> {
        self.curves
            .iter()
            .map(|c| self.quantity.drawn_for(&c.trajectory.columns))
            .collect()
    }

    /// The legend names: a curve's name, followed by the symbol of what is drawn of it where
    /// the curves do not all draw the same (`f_1` of one run, `τ_1` of another).
    fn legend_names(&self) -> Vec<String> {
        let drawn = self.drawn();
        let mixed = drawn.iter().any(|&q| q != drawn[0]);
        let index = (self.indices.len() == 1).then(|| self.indices[0]);
        self.curves
            .iter()
            .zip(drawn)
            .map(|(c, q)| match mixed {
                true => format!("{}: {}", c.name, q.symbol(index)),
                false => c.name.to_string(),
            })
            .collect()
    }

    /// The y label of channel or actuator `index`: the quantity's own, or where the curves
    /// draw different ones, their symbols in curve order with the unit, e.g. `f_1, τ_1 [N]`.
    fn y_label(&self, index: usize) -> String {
        let mut seen: Vec<Quantity> = Vec::new();
        for q in self.drawn() {
            if !seen.contains(&q) {
                seen.push(q);
            }
        }
        match seen.as_slice() {
            [] => self.quantity.label(index),
            [one] => one.label(index),
            many => {
                let symbols: Vec<String> = many.iter().map(|q| q.symbol(Some(index))).collect();
                format!("{} [{}]", symbols.join(", "), many[0].unit(index))
            }
        }
    }
}

fn check_runs(runs: &[DrawnRun<'_>]) -> Result<(), FigureError> {
    if runs.is_empty() {
        return Err(FigureError::NoRuns);
    }
    if let Some(run) = runs.iter().find(|r| r.trajectory.rows.is_empty()) {
        return Err(FigureError::EmptyRun {
            run: run.name.to_string(),
        });
    }
    Ok(())
}

/// Runs that did not stop early, from (name, rows) pairs.
fn unstopped<'a>(runs: &[(&'a str, &'a Trajectory)]) -> Vec<DrawnRun<'a>> {
    runs.iter().map(|(n, t)| DrawnRun::new(n, t)).collect()
}

fn curves<'a>(runs: &[DrawnRun<'a>]) -> Vec<Curve<'a>> {
    runs.iter()
        .enumerate()
        .map(|(k, r)| Curve {
            name: r.name,
            trajectory: r.trajectory,
            style: series_style(k),
            stop: r.stop,
        })
        .collect()
}

/// True if α (or Γ) changes anywhere in the run, i.e. the run has a fuzzy scheduler.
fn varies(trajectory: &Trajectory, quantity: Quantity) -> bool {
    let Some(first) = trajectory.rows.first() else {
        return false;
    };
    if !quantity.logged_by(&trajectory.columns) {
        return false;
    }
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
) -> Result<Vec<PathBuf>, FigureError> {
    plot_scenario_with(dir, title_prefix, runs, &PlotOptions::default())
}

/// Writes, in parallel and in this order: `tracking_error.png` (e per channel, whole
/// run), `tracking_error_settled.png` (the same for t ≥ settle_time, so steady-state
/// differences show), `pose.png` (q per channel with the reference q_ref dashed black),
/// `sigma.png` (σ, only runs whose controller logs `sigma_*`; skipped if none does),
/// `gamma.png` and `alpha.png` (only runs whose Γ / α vary; a file is skipped if none does),
/// `forces.png` (applied τ with the dashed ±force_limit always in range), `legs.png` (leg
/// lengths), `disturbance.png` (the wrench d, only if it is non-zero somewhere; drawn once
/// when every run has the same one), `tracking_error_theta.png` and
/// `tracking_error_theta_settled.png` (e_θ alone, larger). `options.window` is ignored here.
/// Returns the files written.
pub fn plot_scenario_with(
    dir: &Path,
    title_prefix: &str,
    runs: &[(&str, &Trajectory)],
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, FigureError> {
    plot_runs(dir, title_prefix, &unstopped(runs), options)
}

/// [`plot_scenario_with`] of runs that may have stopped early: every time-series figure
/// of a stopped run has a vertical dashed line in the run's colour where its data ends,
/// labelled `stopped: <reason>` ([`crate::stop::stop_label`]).
pub fn plot_runs(
    dir: &Path,
    title_prefix: &str,
    runs: &[DrawnRun<'_>],
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, FigureError> {
    check_runs(runs)?;
    options.validate()?;
    std::fs::create_dir_all(dir).map_err(|e| FigureError::io(dir, e))?;
    let figures = scenario_figures(dir, title_prefix, runs, options);
    figures
        .par_iter()
        .map(|f| draw_figure(f, options.max_points).map(|()| f.path.clone()))
        .collect()
}

/// Every file name [`plot_scenario_with`] may write into its folder (some only for some
/// runs), so that a command can remove the figures of its earlier run before it runs again.
pub const SCENARIO_FIGURES: [&str; 11] = [
    "tracking_error.png",
    "tracking_error_settled.png",
    "pose.png",
    "sigma.png",
    "gamma.png",
    "alpha.png",
    "forces.png",
    "legs.png",
    "disturbance.png",
    "tracking_error_theta.png",
    "tracking_error_theta_settled.png",
];
/// The curves of a disturbance figure: none if the wrench is zero everywhere, the first run
/// alone (named "all runs") if several runs all have the same wrench, else every run.
fn disturbance_curves<'a>(runs: &[DrawnRun<'a>]) -> Vec<Curve<'a>> {
    let all = curves(runs);
    let non_zero = all.iter().any(|c| {
        c.trajectory
            .rows
            .iter()
            .any(|r| r.disturbance.iter().any(|d| *d != 0.0))
    });
    if !non_zero {
        return Vec::new();
    }
    let first = all[0].trajectory;
    let same = all.len() > 1
        && all.iter().all(|c| {
            c.trajectory.rows.len() == first.rows.len()
                && c.trajectory
                    .rows
                    .iter()
                    .zip(&first.rows)
                    .all(|(a, b)| a.t == b.t && a.disturbance == b.disturbance)
        });
    if same {
        all.into_iter()
            .take(1)
            .map(|c| Curve {
                name: "all runs",
                ..c
            })
            .collect()
    } else {
        all
    }
}

/// The figures of [`plot_scenario_with`], in its order.
fn scenario_figures<'a>(
    dir: &Path,
    title_prefix: &str,
    runs: &[DrawnRun<'a>],
    options: &PlotOptions,
) -> Vec<Figure<'a>> {
    let end = runs
        .iter()
        .filter_map(|r| r.trajectory.rows.last().map(|r| r.t))
        .fold(f64::NEG_INFINITY, f64::max);
    let settled = (end > options.settle_time).then(|| {
        let title = format!("{title_prefix}, t ≥ {} s", options.settle_time);
        let after = PlotOptions {
            window: Some((options.settle_time, end)),
            ..*options
        };
        (title, after)
    });
    let whole = PlotOptions {
        window: None,
        ..*options
    };
    let error_panels = |file: &str, title: &str, opts: &PlotOptions| {
        panel_figure(dir.join(file), title, curves(runs), Quantity::Error, opts)
    };
    let theta = |file: &str, title: &str, opts: &PlotOptions| {
        channel_figure(
            dir.join(file),
            title,
            curves(runs),
            Quantity::Error,
            4,
            opts,
        )
    };
    let whole_panels = |file: &str, curves: Vec<Curve<'a>>, quantity: Quantity| {
        panel_figure(dir.join(file), title_prefix, curves, quantity, &whole)
    };
    let mut figures = vec![error_panels("tracking_error.png", title_prefix, &whole)];
    if let Some((title, after)) = &settled {
        figures.push(error_panels("tracking_error_settled.png", title, after));
    }
    let mut pose = whole_panels("pose.png", curves(runs), Quantity::Pose);
    pose.reference = Some(Quantity::Reference);
    figures.push(pose);
    let sigma: Vec<Curve<'a>> = curves(runs)
        .into_iter()
        .filter(|c| Quantity::Sigma.logged_by(&c.trajectory.columns))
        .collect();
    if !sigma.is_empty() {
        figures.push(whole_panels("sigma.png", sigma, Quantity::Sigma));
    }
    for (file, quantity) in [
        ("gamma.png", Quantity::Gamma),
        ("alpha.png", Quantity::Alpha),
    ] {
        let varying: Vec<Curve<'a>> = curves(runs)
            .into_iter()
            .filter(|c| varies(c.trajectory, quantity))
            .collect();
        if !varying.is_empty() {
            figures.push(whole_panels(file, varying, quantity));
        }
    }
    for (file, quantity) in [("forces.png", Quantity::Force), ("legs.png", Quantity::Leg)] {
        figures.push(whole_panels(file, curves(runs), quantity));
    }
    let disturbance = disturbance_curves(runs);
    if !disturbance.is_empty() {
        figures.push(whole_panels(
            "disturbance.png",
            disturbance,
            Quantity::Disturbance,
        ));
    }
    figures.push(theta("tracking_error_theta.png", title_prefix, &whole));
    if let Some((title, after)) = &settled {
        figures.push(theta("tracking_error_theta_settled.png", title, after));
    }
    figures
}

fn force_limit(quantity: Quantity, options: &PlotOptions) -> Option<f64> {
    matches!(
        quantity,
        Quantity::Force | Quantity::ActuatorForce | Quantity::ForceCommand
    )
    .then_some(options.force_limit)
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
        reference: None,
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
    Figure {
        path,
        title: format!(
            "{title_prefix} — {}, {}",
            quantity.title(),
            quantity.component(index)
        ),
        quantity,
        indices: vec![index],
        curves,
        limit: force_limit(quantity, options),
        reference: (quantity == Quantity::Pose).then_some(Quantity::Reference),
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
) -> Result<PathBuf, FigureError> {
    let runs = &unstopped(runs);
    check_runs(runs)?;
    options.validate()?;
    if index >= 6 {
        return Err(FigureError::IndexOutOfRange { index });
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
) -> Result<PathBuf, FigureError> {
    let runs = &unstopped(runs);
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

/// Writes the figures of one `stewart simulate` run into `dir`: [`plot_run_named`] with the
/// run named `controller`. A run without rows has no figures.
pub fn plot_run(dir: &Path, result: &RunResult) -> Result<Vec<PathBuf>, FigureError> {
    plot_run_named(dir, "controller", result)
}

/// Writes the figures of one `stewart simulate` run into `dir`: [`plot_runs`] with the
/// title `run`, the run named `name` in the legends and marked where it stopped if it
/// stopped early. A run without rows has no figures.
pub fn plot_run_named(
    dir: &Path,
    name: &str,
    result: &RunResult,
) -> Result<Vec<PathBuf>, FigureError> {
    if result.trajectory.rows.is_empty() {
        return Ok(Vec::new());
    }
    let runs = [DrawnRun::of_result(name, result)];
    plot_runs(dir, "run", &runs, &PlotOptions::default())
}

/// Writes the figures of every scenario of `exp` into `out/<scenario>/`, scenarios in
/// parallel, from `results` (one per run, in experiment order). Runs without rows are left
/// out; a scenario with none has no figures; a run that stopped early is marked where it
/// stopped. Returns the files written, scenario by scenario.
pub fn plot_experiment(
    out: &Path,
    exp: &Experiment,
    results: &[RunResult],
) -> Result<Vec<PathBuf>, FigureError> {
    if results.len() != exp.runs.len() {
        return Err(FigureError::InvalidOption {
            option: "results",
            reason: format!(
                "{} results for an experiment of {} runs",
                results.len(),
                exp.runs.len()
            ),
        });
    }
    let per_scenario: Vec<Result<Vec<PathBuf>, FigureError>> = exp
        .scenarios
        .par_iter()
        .map(|scenario| {
            let runs: Vec<DrawnRun<'_>> = exp
                .runs
                .iter()
                .zip(results)
                .filter(|(r, res)| &r.scenario == scenario && !res.trajectory.rows.is_empty())
                .map(|(r, res)| DrawnRun::of_result(&r.controller, res))
                .collect();
            if runs.is_empty() {
                return Ok(Vec::new());
            }
            plot_runs(
                &out.join(scenario),
                scenario,
                &runs,
                &PlotOptions::default(),
            )
        })
        .collect();
    let mut files = Vec::new();
    for f in per_scenario {
        files.extend(f?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_carry_the_drawn_units() {
        assert_eq!(Quantity::Error.label(4), "e_θ [mrad]");
        assert_eq!(Quantity::Error.label(0), "e_x [mm]");
        assert_eq!(Quantity::Force.label(2), "τ_3 [N]");
        assert_eq!(Quantity::Leg.label(5), "l_6 [mm]");
        assert_eq!(Quantity::Gamma.label(3), "Γ_φ [1/s]");
        assert_eq!(Quantity::Sigma.label(5), "σ_ψ [mrad/s]");
        assert_eq!(Quantity::Disturbance.label(0), "d_fx [N]");
        assert_eq!(Quantity::Disturbance.label(4), "d_my [N·m]");
        assert_eq!(Quantity::Pose.label(1), "y [mm]");
        assert_eq!(Quantity::ActuatorForce.label(0), "f_1 [N]");
    }

    #[test]
    fn stopped_runs_are_marked_where_their_rows_end_inside_the_window() {
        let rows = |n: usize| Trajectory {
            columns: LogColumns::sliding_mode(),
            rows: (0..n)
                .map(|k| Row {
                    t: k as f64 * 1e-3,
                    ..Row::default()
                })
                .collect(),
        };
        let (short, whole) = (rows(2289), rows(10_000));
        let reason = "partial run: 2289 of 10000 steps; stopped by: plant failed at t = 2.289 s: \
                      the state is not finite";
        let runs = [
            DrawnRun {
                stop: Some(reason),
                ..DrawnRun::new("SMC", &short)
            },
            DrawnRun::new("alphaGamma", &whole),
        ];
        let options = PlotOptions::default();
        let figure = panel_figure(
            PathBuf::new(),
            "x",
            curves(&runs),
            Quantity::Error,
            &options,
        );
        let marks = figure.stop_marks();
        assert_eq!(marks.len(), 1, "only the stopped run");
        assert_eq!(marks[0].t, short.rows[2288].t);
        assert_eq!(marks[0].text, "SMC stopped: plant failed at t = 2.289 s");
        assert_eq!(marks[0].style, series_style(0));
        // A window after the stop has no mark; one run alone is not named.
        let after = PlotOptions {
            window: Some((3.0, 9.999)),
            ..options
        };
        let late = panel_figure(PathBuf::new(), "x", curves(&runs), Quantity::Error, &after);
        assert!(late.stop_marks().is_empty());
        let alone = panel_figure(
            PathBuf::new(),
            "x",
            curves(&runs[..1]),
            Quantity::Pose,
            &options,
        );
        assert_eq!(
            alone.stop_marks()[0].text,
            "stopped: plant failed at t = 2.289 s"
        );
    }

    /// A one-row run whose τ and f differ; with `force` its log has the `force_i` columns.
    fn run(force: bool) -> Trajectory {
        let row = Row {
            tau: [1.0; 6],
            force: [2.0; 6],
            ..Row::default()
        };
        let hardware = stewart_sim::trajectory::HardwareColumns {
            force,
            ..Default::default()
        };
        Trajectory {
            columns: LogColumns::sliding_mode().with_hardware(hardware),
            rows: vec![row],
        }
    }

    #[test]
    fn an_actuator_force_figure_draws_f_where_logged_and_names_tau_elsewhere() {
        let (hardware, ideal) = (run(true), run(false));
        let options = PlotOptions::default();
        fn figure<'a>(runs: &[(&'a str, &'a Trajectory)], quantity: Quantity) -> Figure<'a> {
            let options = PlotOptions::default();
            let runs = unstopped(runs);
            channel_figure(PathBuf::new(), "x", curves(&runs), quantity, 2, &options)
        }
        let mixed = figure(
            &[("ideal", &ideal), ("hardware", &hardware)],
            Quantity::ActuatorForce,
        );
        assert_eq!(mixed.drawn(), [Quantity::Force, Quantity::ActuatorForce]);
        let row = &hardware.rows[0];
        assert_eq!(Quantity::ActuatorForce.value(row, 2), row.force[2]);
        assert_eq!(Quantity::Force.value(row, 2), row.tau[2]);
        assert_eq!(mixed.legend_names(), ["ideal: τ_3", "hardware: f_3"]);
        assert_eq!(mixed.y_label(2), "τ_3, f_3 [N]");
        assert_eq!(mixed.limit, Some(options.force_limit));
        let forces = figure(&[("hardware", &hardware)], Quantity::ActuatorForce);
        assert_eq!(forces.legend_names(), ["hardware"]);
        assert_eq!(forces.y_label(2), "f_3 [N]");
        // A figure of the commands stays τ, whatever the plant logs.
        let commands = figure(&[("a", &ideal), ("b", &hardware)], Quantity::Force);
        assert_eq!(commands.legend_names(), ["a", "b"]);
        assert_eq!(commands.y_label(2), "τ_3 [N]");
        assert_eq!(
            figure(&[("a", &ideal)], Quantity::ActuatorForce).y_label(0),
            "τ_1 [N]"
        );
    }
}
