//! The figures of a Monte Carlo (SPEC §10), per scenario: `montecarlo_cost.png` (J per
//! controller as box plots), `montecarlo_envelope_<channel>.png` (median and p5–p95 band
//! of e(t) per controller) and `montecarlo_tradeoff.png` (median J against median chatter,
//! p5–p95 bars on both axes; families such as `SMC-3-30 … SMC-30-300` joined as a curve).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use stewart_experiment::execute::montecarlo::{
    MonteCarloReport, SUMMARY_METRICS, ScenarioEnvelopes,
};
use stewart_experiment::montecarlo::quantile as summary_quantile;
use stewart_sim::trajectory::CHANNELS;

use crate::FigureError;
use crate::closed_loop::{AxisTicks, TickedAxis, draw_ticked_mesh, log_axis};
use crate::cost_scale::{format_cost, log_decades};
use crate::style::{
    BACKGROUND, CONVERGENCE_TEXT, FONT, MESH_BOLD, captioned_chart, draw_mesh, series_colour,
    use_bundled_font,
};

/// A point of a chart, (x, y) in data coordinates.
type Point = (f64, f64);

/// Size of the Monte Carlo figures, px.
const SIZE: (u32, u32) = (1400, 720);
/// A cost axis spanning more than this ratio is drawn on a log scale.
const LOG_RATIO: f64 = 20.0;

/// Tukey's box of a sample: quartiles, whiskers at the extreme values within 1.5 IQR, and
/// the values beyond them.
#[derive(Clone, Debug, PartialEq)]
struct BoxStats {
    q1: f64,
    median: f64,
    q3: f64,
    low: f64,
    high: f64,
    outliers: Vec<f64>,
}

fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = p * (sorted.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

fn box_stats(values: &[f64]) -> Option<BoxStats> {
    if values.is_empty() {
        return None;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let (q1, median, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
    let fence = 1.5 * (q3 - q1);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|v| *v >= q1 - fence && *v <= q3 + fence)
        .collect();
    Some(BoxStats {
        q1,
        median,
        q3,
        low: inside.first().copied().unwrap_or(q1),
        high: inside.last().copied().unwrap_or(q3),
        outliers: s
            .into_iter()
            .filter(|v| *v < q1 - fence || *v > q3 + fence)
            .collect(),
    })
}

/// The file names of the figures [`plot_montecarlo`] draws in each scenario's folder.
pub fn figure_files() -> Vec<String> {
    let mut names = vec!["montecarlo_cost.png".to_string()];
    names.extend(
        stewart_sim::trajectory::CHANNELS
            .iter()
            .map(|c| format!("montecarlo_envelope_{c}.png")),
    );
    names.push("montecarlo_tradeoff.png".to_string());
    names
}

/// Removes the Monte Carlo figures of `scenarios` from `out` (an earlier run's), so that a
/// run that draws none (interrupted) leaves none of an earlier one's; a missing one is fine.
pub fn remove_figures(out: &Path, scenarios: &[String]) -> Result<(), FigureError> {
    for scenario in scenarios {
        for name in figure_files() {
            let file = out.join(scenario).join(name);
            match std::fs::remove_file(&file) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(FigureError::io(&file, e)),
            }
        }
    }
    Ok(())
}

/// Writes every scenario's figures ([`figure_files`]) into `out/<scenario>/`; returns their
/// paths.
pub fn plot_montecarlo(out: &Path, report: &MonteCarloReport) -> Result<Vec<PathBuf>, FigureError> {
    let mut written = Vec::new();
    for env in &report.envelopes {
        let dir = out.join(&env.scenario);
        std::fs::create_dir_all(&dir).map_err(|e| FigureError::io(&dir, e))?;
        let costs: Vec<(String, Vec<f64>, u64)> = (0..report.run_names.len())
            .filter(|&i| report.run_names[i].0 == env.scenario)
            .map(|i| {
                (
                    report.run_names[i].1.clone(),
                    report.costs(i),
                    report.failures[i],
                )
            })
            .collect();
        let path = dir.join("montecarlo_cost.png");
        plot_costs(&env.scenario, report.runs, &costs, &path)?;
        written.push(path);
        for (c, name) in CHANNELS.iter().enumerate() {
            let path = dir.join(format!("montecarlo_envelope_{name}.png"));
            plot_envelope(env, c, &path)?;
            written.push(path);
        }
        let path = dir.join("montecarlo_tradeoff.png");
        plot_tradeoff(
            &env.scenario,
            report.runs,
            &tradeoff_points(report, &env.scenario),
            &path,
        )?;
        written.push(path);
    }
    Ok(written)
}

/// One controller's point of `montecarlo_tradeoff.png`: the p5, p50 and p95 of J and of
/// chatter over its completed draws (quantiles by linear interpolation, as in
/// `montecarlo.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct TradeoffPoint {
    /// The controller's name.
    pub controller: String,
    /// Completed draws (J and chatter finite).
    pub draws: usize,
    /// J: p5, p50, p95.
    pub j: [f64; 3],
    /// Chatter (Σᵢ total variation of τᵢ per second, N/s): p5, p50, p95.
    pub chatter: [f64; 3],
}

/// The trade-off points of `scenario`, one per controller with a completed draw, in
/// experiment order.
pub fn tradeoff_points(report: &MonteCarloReport, scenario: &str) -> Vec<TradeoffPoint> {
    let stats = |mut v: Vec<f64>| -> [f64; 3] {
        v.sort_by(f64::total_cmp);
        [0.05, 0.5, 0.95].map(|p| summary_quantile(&v, p))
    };
    (0..report.run_names.len())
        .filter(|&i| report.run_names[i].0 == scenario)
        .filter_map(|i| {
            let done: Vec<&[f64; SUMMARY_METRICS]> = report.values[i]
                .iter()
                .filter(|v| v[0].is_finite() && v[4].is_finite())
                .collect();
            (!done.is_empty()).then(|| TradeoffPoint {
                controller: report.run_names[i].1.clone(),
                draws: done.len(),
                j: stats(done.iter().map(|v| v[0]).collect()),
                chatter: stats(done.iter().map(|v| v[4]).collect()),
            })
        })
        .collect()
}

/// The families among `names`: the names `<prefix>-<number>[-<number>…]` (such as
/// `SMC-9-90`, a fixed-gain SMC with α = 9, Γ = 90) grouped by prefix, where at least two
/// share one. Each family is (prefix, the indices of its members ordered by their numbers,
/// first number first); families are in the order of their first member.
pub fn tradeoff_families(names: &[String]) -> Vec<(String, Vec<usize>)> {
    let parsed: Vec<Option<(&str, Vec<f64>)>> = names
        .iter()
        .map(|n| {
            let (prefix, rest) = n.split_once('-')?;
            let numbers: Option<Vec<f64>> = rest
                .split('-')
                .map(|s| s.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            Some((prefix, numbers?)).filter(|(p, _)| !p.is_empty())
        })
        .collect();
    let mut families: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, p) in parsed.iter().enumerate() {
        let Some((prefix, _)) = p else { continue };
        match families.iter_mut().find(|f| f.0 == *prefix) {
            Some(f) => f.1.push(i),
            None => families.push((prefix.to_string(), vec![i])),
        }
    }
    families.retain(|f| f.1.len() >= 2);
    for (_, members) in &mut families {
        let key = |i: &usize| &parsed[*i].as_ref().expect("a member parses").1;
        members.sort_by(|a, b| {
            key(a)
                .iter()
                .zip(key(b))
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or_else(|| key(a).len().cmp(&key(b).len()))
                .then(a.cmp(b))
        });
    }
    families
}

/// The ticks of an axis over [lo, hi] (decades if `log`): the linear ticks (for their labels),
/// the number of ticks and the coordinate.
fn ticked(lo: f64, hi: f64, log: bool, max_ticks: usize) -> (AxisTicks, usize, TickedAxis) {
    let linear = AxisTicks::new(lo, hi, max_ticks);
    if log {
        let (ticks, axis) = log_axis(lo, hi);
        (linear, ticks.len(), axis)
    } else {
        (linear.clone(), linear.values.len(), linear.axis())
    }
}

/// An axis over `values` (all positive: log scale when they span more than [`LOG_RATIO`]):
/// (lo, hi, log?) in the mapped coordinate (log10 or linear), padded.
fn value_axis(values: impl Iterator<Item = f64>) -> (f64, f64, bool) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0, false);
    }
    if let Some((a, b)) = log_decades(lo, hi, LOG_RATIO) {
        (a, b, true)
    } else {
        let pad = 0.05 * (hi - lo).max(1e-12 + 1e-3 * hi.abs());
        (lo - pad, hi + pad, false)
    }
}

/// Median J against median chatter per controller, with p5–p95 bars on both axes; each
/// family of [`tradeoff_families`] joined as a curve (its members labelled by their numbers),
/// the other controllers as labelled triangles.
fn plot_tradeoff(
    scenario: &str,
    runs: u64,
    points: &[TradeoffPoint],
    path: &Path,
) -> Result<(), FigureError> {
    use_bundled_font(path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let (xlo, xhi, xlog) = value_axis(points.iter().flat_map(|p| p.chatter));
    let (ylo, yhi, ylog) = value_axis(points.iter().flat_map(|p| p.j));
    let (x, x_ticks, x_axis) = ticked(xlo, xhi, xlog, 11);
    let (y, y_ticks, y_axis) = ticked(ylo, yhi, ylog, 9);
    let xmap = |v: f64| if xlog { v.log10() } else { v };
    let ymap = |v: f64| if ylog { v.log10() } else { v };
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let text = CONVERGENCE_TEXT;
    let title = format!("Median J against median chatter (bars p5–p95), {runs} draws — {scenario}");
    let mut chart = captioned_chart(&root, &title, text, 90)
        .margin_right(48)
        .build_cartesian_2d(x_axis, y_axis)
        .map_err(err)?;
    let fmt = |ticks: &AxisTicks, log: bool, v: f64| {
        if log {
            format_cost(10f64.powf(v))
        } else {
            ticks.label(v)
        }
    };
    let x_fmt = |v: &f64| fmt(&x, xlog, *v);
    let y_fmt = |v: &f64| fmt(&y, ylog, *v);
    let log_note = |log: bool| if log { " (log scale)" } else { "" };
    draw_mesh(
        chart
            .configure_mesh()
            .x_desc(format!("chatter [N/s]{}", log_note(xlog)))
            .x_labels(x_ticks)
            .x_label_formatter(&x_fmt)
            .y_desc(format!("J{}", log_note(ylog)))
            .y_labels(y_ticks)
            .y_label_formatter(&y_fmt),
        text,
    )
    .map_err(err)?;
    let names: Vec<String> = points.iter().map(|p| p.controller.clone()).collect();
    let families = tradeoff_families(&names);
    // A colour per point: family k's is the k-th, then one per point outside the families.
    let family_of = |i: usize| families.iter().position(|f| f.1.contains(&i));
    let mut colours = Vec::with_capacity(points.len());
    let mut next = families.len();
    for i in 0..points.len() {
        colours.push(match family_of(i) {
            Some(k) => series_colour(k),
            None => {
                next += 1;
                series_colour(next - 1)
            }
        });
    }
    let centre = |p: &TradeoffPoint| (xmap(p.chatter[1]), ymap(p.j[1]));
    for (p, colour) in points.iter().zip(&colours) {
        let (cx, cy) = centre(p);
        let line = colour.mix(0.5).stroke_width(2);
        chart
            .draw_series([
                PathElement::new(
                    vec![(xmap(p.chatter[0]), cy), (xmap(p.chatter[2]), cy)],
                    line,
                ),
                PathElement::new(vec![(cx, ymap(p.j[0])), (cx, ymap(p.j[2]))], line),
            ])
            .map_err(err)?;
    }
    let font = (FONT, text.tick).into_font();
    for (k, (prefix, members)) in families.iter().enumerate() {
        let colour = series_colour(k);
        chart
            .draw_series(std::iter::once(PathElement::new(
                members
                    .iter()
                    .map(|&i| centre(&points[i]))
                    .collect::<Vec<_>>(),
                colour.stroke_width(3),
            )))
            .map_err(err)?
            .label(format!("{prefix}-…, in the order of their numbers"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
        for &i in members {
            let suffix = points[i].controller[prefix.len() + 1..].to_string();
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(centre(&points[i]))
                        + Circle::new((0, 0), 5, colour.filled())
                        + Text::new(suffix, (7, 4), font.clone().color(&colour)),
                ))
                .map_err(err)?;
        }
    }
    for (i, p) in points.iter().enumerate() {
        if family_of(i).is_some() {
            continue;
        }
        let colour = colours[i];
        let label = if (p.draws as u64) < runs {
            format!("{} ({} draws)", p.controller, p.draws)
        } else {
            p.controller.clone()
        };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(centre(p))
                    + TriangleMarker::new((0, 0), 8, colour.filled())
                    + Text::new(label, (9, -24), font.clone().color(&colour)),
            ))
            .map_err(err)?;
    }
    if !families.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(BACKGROUND.mix(0.85))
            .border_style(MESH_BOLD)
            .label_font((FONT, text.tick))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// The y axis of the box plot: (lo, hi, log scale?) over every value.
fn cost_axis(costs: &[(String, Vec<f64>, u64)]) -> (f64, f64, bool) {
    value_axis(costs.iter().flat_map(|c| c.1.iter().copied()))
}

/// J per controller as Tukey box plots (log scale when J spans more than [`LOG_RATIO`]).
fn plot_costs(
    scenario: &str,
    runs: u64,
    costs: &[(String, Vec<f64>, u64)],
    path: &Path,
) -> Result<(), FigureError> {
    use_bundled_font(path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let (lo, hi, log) = cost_axis(costs);
    let y = AxisTicks::new(lo, hi, 9);
    let map = |v: f64| if log { v.log10() } else { v };
    let n = costs.len().max(1);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let text = CONVERGENCE_TEXT;
    let title = format!(
        "Cost J over {runs} draws — {scenario}{}",
        if log { " (log scale)" } else { "" }
    );
    let mut chart = captioned_chart(&root, &title, text, 90)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y.axis())
        .map_err(err)?;
    let names: Vec<String> = costs.iter().map(|c| c.0.clone()).collect();
    let x_fmt = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            names.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let y_fmt = |v: &f64| {
        if log {
            format_cost(10f64.powf(*v))
        } else {
            y.label(*v)
        }
    };
    draw_mesh(
        chart
            .configure_mesh()
            .x_labels(n)
            .x_label_formatter(&x_fmt)
            .disable_x_mesh()
            .y_desc(if log { "J (log scale)" } else { "J" })
            .y_labels(y.values.len())
            .y_label_formatter(&y_fmt),
        text,
    )
    .map_err(err)?;
    let note =
        TextStyle::from((FONT, text.tick).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, (_, values, failed)) in costs.iter().enumerate() {
        let x = i as f64;
        if *failed > 0 {
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{failed} failed"),
                    (x, y.end),
                    note.clone(),
                )))
                .map_err(err)?;
        }
        let Some(b) = box_stats(values) else { continue };
        let colour = series_colour(i);
        let (boxes, lines) = box_elements(x, &b, colour, &map);
        chart.draw_series(boxes).map_err(err)?;
        chart.draw_series(lines).map_err(err)?;
        chart
            .draw_series(
                b.outliers
                    .iter()
                    .map(|&v| Circle::new((x, map(v)), 3, colour.stroke_width(1))),
            )
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// The box (filled, then outlined) and the whiskers and median of one box plot at `x`, its
/// values mapped to the axis by `map`.
fn box_elements(
    x: f64,
    b: &BoxStats,
    colour: RGBColor,
    map: &dyn Fn(f64) -> f64,
) -> (Vec<Rectangle<Point>>, Vec<PathElement<Point>>) {
    let w = 0.3;
    let line = colour.stroke_width(2);
    let corners = [(x - w, map(b.q1)), (x + w, map(b.q3))];
    let boxes = vec![
        Rectangle::new(corners, colour.mix(0.35).filled()),
        Rectangle::new(corners, line),
    ];
    let segment = |a: (f64, f64), c: (f64, f64)| PathElement::new(vec![a, c], line);
    let lines = vec![
        segment((x, map(b.low)), (x, map(b.q1))),
        segment((x, map(b.q3)), (x, map(b.high))),
        segment((x - w / 2.0, map(b.low)), (x + w / 2.0, map(b.low))),
        segment((x - w / 2.0, map(b.high)), (x + w / 2.0, map(b.high))),
        PathElement::new(
            vec![(x - w, map(b.median)), (x + w, map(b.median))],
            BLACK.stroke_width(3),
        ),
    ];
    (boxes, lines)
}

/// Median (line) and p5–p95 (band) of e(t) of one channel per controller, in mm or mrad.
fn plot_envelope(env: &ScenarioEnvelopes, c: usize, path: &Path) -> Result<(), FigureError> {
    use_bundled_font(path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let (unit, symbol) = if c < 3 {
        ("mm", CHANNELS[c])
    } else {
        ("mrad", ["φ", "θ", "ψ"][c - 3])
    };
    let scale = 1e3;
    let (lo, hi) = env
        .controllers
        .iter()
        .flat_map(|e| e.p5[c].iter().chain(e.p95[c].iter()))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v * scale), b.max(v * scale))
        });
    let t_end = env.t.last().copied().unwrap_or(1.0);
    let x = AxisTicks::spanning(0.0, t_end, 11);
    let y = AxisTicks::new(lo, hi, 9);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let text = CONVERGENCE_TEXT;
    let draws = env.controllers.iter().map(|e| e.draws).max().unwrap_or(0);
    let title = format!(
        "e_{symbol}(t): median and p5–p95 over {draws} draws — {}",
        env.scenario
    );
    let mut chart = captioned_chart(&root, &title, text, 90)
        .build_cartesian_2d(x.axis(), y.axis())
        .map_err(err)?;
    let label = format!("e_{symbol} [{unit}]");
    draw_ticked_mesh(&mut chart, (&x, &y), ("t [s]", &label), text).map_err(err)?;
    for (k, e) in env.controllers.iter().enumerate() {
        if e.draws == 0 {
            continue;
        }
        let colour = series_colour(k);
        let mut band: Vec<(f64, f64)> = env
            .t
            .iter()
            .zip(&e.p95[c])
            .map(|(&t, &v)| (t, v * scale))
            .collect();
        band.extend(
            env.t
                .iter()
                .zip(&e.p5[c])
                .rev()
                .map(|(&t, &v)| (t, v * scale)),
        );
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.18).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                env.t.iter().zip(&e.p50[c]).map(|(&t, &v)| (t, v * scale)),
                colour.stroke_width(2),
            ))
            .map_err(err)?
            .label(if e.draws < draws {
                format!("{} ({} draws)", e.controller, e.draws)
            } else {
                e.controller.clone()
            })
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(BACKGROUND.mix(0.85))
        .border_style(MESH_BOLD)
        .label_font((FONT, text.tick))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tukey_boxes_fence_outliers() {
        let mut v: Vec<f64> = (1..=9).map(f64::from).collect();
        v.push(100.0);
        let b = box_stats(&v).unwrap();
        assert_eq!(b.median, 5.5);
        assert_eq!(b.q1, 3.25);
        assert_eq!(b.q3, 7.75);
        assert_eq!(b.high, 9.0);
        assert_eq!(b.outliers, vec![100.0]);
        assert!(box_stats(&[]).is_none());
    }

    #[test]
    fn wide_cost_ranges_use_a_log_axis() {
        let costs = vec![
            ("a".to_string(), vec![1.0, 2.0], 0),
            ("b".to_string(), vec![300.0], 1),
        ];
        assert!(cost_axis(&costs).2);
        let narrow = vec![("a".to_string(), vec![1.0, 1.5], 0)];
        assert!(!cost_axis(&narrow).2);
    }

    #[test]
    fn families_are_names_with_numbers_that_share_a_prefix() {
        let names: Vec<String> = [
            "SMC",
            "SMC-9-90",
            "super-twisting",
            "SMC-3-30",
            "alphaGamma-tuned",
            "SMC-12-120",
            "ST-1",
            "-2",
            "SMC-9-80",
            "alphaGamma-robust",
        ]
        .map(String::from)
        .to_vec();
        // SMC-9-80 before SMC-9-90 (the second number decides), 12 after 9 (numbers, not text).
        assert_eq!(
            tradeoff_families(&names),
            [("SMC".to_string(), vec![3, 8, 1, 5])]
        );
        assert!(tradeoff_families(&names[..3]).is_empty());
    }

    #[test]
    fn value_axes_go_logarithmic_over_wide_spans() {
        let (lo, hi, log) = value_axis([1.0, 1000.0, f64::NAN].into_iter());
        assert!(log);
        assert!((lo - (0.0 - 0.12)).abs() < 1e-12 && (hi - 3.12).abs() < 1e-12);
        assert!(!value_axis([400.0, 900.0].into_iter()).2);
        assert_eq!(value_axis(std::iter::empty()), (0.0, 1.0, false));
    }

    #[test]
    fn log_axes_tick_at_one_two_five_or_at_decades() {
        let (ticks, _) = log_axis(300f64.log10(), 5001f64.log10());
        let values: Vec<f64> = ticks.iter().map(|t| 10f64.powf(*t)).collect();
        for (v, w) in values.iter().zip([500.0, 1000.0, 2000.0, 5000.0]) {
            assert!((v - w).abs() < 1e-9 * w, "{values:?}");
        }
        assert_eq!(values.len(), 4);
        let (ticks, _) = log_axis(-1.5, 3.2);
        assert_eq!(ticks, vec![-1.0, 0.0, 1.0, 2.0, 3.0]);
    }
}
