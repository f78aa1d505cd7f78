//! `montecarlo.md` and the terminal table of a Monte Carlo.

use super::{MONTECARLO_CSV, MonteCarloReport};
use crate::montecarlo::{paired, statistics};

/// Rows of the summary table: name, index into the per-draw values, display factor.
const SUMMARY_ROWS: [(&str, usize, f64); 6] = [
    ("J", 0, 1.0),
    ("RMS e xyz [mm]", 1, 1e3),
    ("RMS e φθψ [mrad]", 2, 1e3),
    ("peak τ [N]", 3, 1.0),
    ("chatter [N/s]", 4, 1.0),
    ("J_du (w_du term)", 5, 1.0),
];

fn cell(v: f64) -> String {
    if v.is_finite() {
        stewart_sim::metrics::significant(v)
    } else {
        "n/a".to_string()
    }
}

/// `montecarlo.md`: per scenario × controller the statistics of J, RMS e per channel group,
/// peak τ and chatter, then the paired comparisons of J between controllers.
pub(super) fn markdown(report: &MonteCarloReport) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Monte Carlo: {} draws per scenario × controller, seed {}\n",
        report.runs, report.seed
    );
    if let Some(sig) = report.interrupted {
        let _ = writeln!(
            out,
            "**Incomplete**: interrupted by {}; the statistics cover the draws that ran.\n",
            stewart_sim::signals::name(sig)
        );
    }
    let _ = writeln!(
        out,
        "Statistics over the completed draws (std: sample standard deviation; p50, p95: linear \
         interpolation). RMS e: RMS of the translational / rotational error norm after the \
         settle time; peak τ: max |τᵢ|; chatter: Σᵢ total variation of τᵢ per second; J: the \
         cost with w_du = {}. Failed draws are counted and left out. {}\n",
        report.w_du, RUNAWAY_TEXT
    );
    for scenario in &report.scenarios {
        let runs: Vec<usize> = (0..report.run_names.len())
            .filter(|&i| &report.run_names[i].0 == scenario)
            .collect();
        let _ = writeln!(out, "## Scenario `{scenario}`\n");
        let _ = writeln!(
            out,
            "| controller | metric | runs | failures | runaways | mean | std | p50 | p95 | max |\n|:--|:--|--:|--:|--:|--:|--:|--:|--:|--:|"
        );
        for &i in &runs {
            summary_rows(report, i, &mut out);
        }
        paired_table(report, &runs, &mut out);
    }
    failures_section(report, &mut out);
    out
}

/// What a runaway is, as `montecarlo.md` and the terminal say it.
const RUNAWAY_TEXT: &str = "Runaway: a completed draw whose RMS e xyz after the settle time \
     is above 100 mm or whose J is above 500 (it stays in the statistics; `runaway` in \
     montecarlo.csv).";

/// `## Failures`: the failed draws counted by kind of reason, the first few named, and how
/// many more `montecarlo.csv` holds.
fn failures_section(report: &MonteCarloReport, out: &mut String) {
    use std::fmt::Write as _;
    let f = &report.failed;
    if f.total == 0 {
        return;
    }
    let ran: u64 = report.done.iter().sum();
    let _ = writeln!(
        out,
        "## Failures\n\n{} of {ran} draws failed, by reason:\n\n| reason | draws |\n|:--|--:|",
        f.total
    );
    for (kind, n) in f.ranked() {
        let _ = writeln!(out, "| {kind} | {n} |");
    }
    let _ = writeln!(out, "\nThe first failed draws:\n");
    for (s, c, d, reason) in &f.first {
        let _ = writeln!(out, "- {s} / {c} / draw {d}: {reason}");
    }
    if f.unnamed() > 0 {
        let _ = writeln!(out, "\n{} more in `{MONTECARLO_CSV}`.", f.unnamed());
    }
}

/// The failure summary of a Monte Carlo for the terminal (no lines without failures): the
/// count by kind of reason, the first failed draws and how many more `csv` holds.
pub fn failure_lines(report: &MonteCarloReport) -> Vec<String> {
    let ran: u64 = report.done.iter().sum();
    report.failed.lines(ran, &report.csv.display().to_string())
}

/// A compact plain-text table for the terminal: per scenario × controller the draws that
/// ran, failed and ran away, and the mean, p50 and p95 of J, of RMS e per channel group and
/// of chatter over the completed draws, after a line that says so.
pub fn compact_table(report: &MonteCarloReport) -> String {
    let header = [
        "scenario",
        "controller",
        "runs",
        "failed",
        "runaway",
        "J mean/p50/p95",
        "RMS e xyz [mm] mean/p50/p95",
        "RMS e φθψ [mrad] mean/p50/p95",
        "chatter [N/s] mean/p50/p95",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for (i, (scenario, controller)) in report.run_names.iter().enumerate() {
        let stat = |j: usize, f: f64| {
            let v: Vec<f64> = report.values[i]
                .iter()
                .map(|v| v[j] * f)
                .filter(|x| x.is_finite())
                .collect();
            let s = statistics(&v);
            if s.n == 0 {
                return "n/a".to_string();
            }
            format!("{}/{}/{}", cell(s.mean), cell(s.p50), cell(s.p95))
        };
        rows.push(vec![
            scenario.clone(),
            controller.clone(),
            report.done[i].to_string(),
            report.failures[i].to_string(),
            report.runaways[i].to_string(),
            stat(0, 1.0),
            stat(1, 1e3),
            stat(2, 1e3),
            stat(4, 1.0),
        ]);
    }
    let widths: Vec<usize> = (0..header.len())
        .map(|k| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out =
        format!("Over the completed draws (failed draws left out, runaways in). {RUNAWAY_TEXT}\n");
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let fill = " ".repeat(widths[k] - c.chars().count());
                if k < 2 {
                    format!("{c}{fill}")
                } else {
                    format!("{fill}{c}")
                }
            })
            .collect();
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
    }
    out
}

fn summary_rows(report: &MonteCarloReport, i: usize, out: &mut String) {
    use std::fmt::Write as _;
    for (name, j, factor) in SUMMARY_ROWS {
        if j == 5 && report.w_du == 0.0 {
            continue;
        }
        let v: Vec<f64> = report.values[i]
            .iter()
            .map(|v| v[j] * factor)
            .filter(|x| x.is_finite())
            .collect();
        let s = statistics(&v);
        let _ = writeln!(
            out,
            "| {} | {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
            report.run_names[i].1,
            report.done[i],
            report.failures[i],
            report.runaways[i],
            cell(s.mean),
            cell(s.std),
            cell(s.p50),
            cell(s.p95),
            cell(s.max)
        );
    }
}

fn paired_table(report: &MonteCarloReport, runs: &[usize], out: &mut String) {
    use std::fmt::Write as _;
    if runs.len() < 2 {
        let _ = writeln!(out);
        return;
    }
    let _ = writeln!(
        out,
        "\nPaired comparison of J (the same draws): the share of draws in which A's J is below \
         B's, the median of J_A − J_B, and its mean with the 95 % t interval (the mean is \
         dominated by draws in which a controller runs away; the share and the median are not).\n"
    );
    let _ = writeln!(
        out,
        "| A | B | draws | A better [%] | median J_A − J_B | mean J_A − J_B | 95 % interval |\n|:--|:--|--:|--:|--:|--:|:--|"
    );
    let cost = |i: usize| -> Vec<f64> { report.values[i].iter().map(|v| v[0]).collect() };
    for (k, &a) in runs.iter().enumerate() {
        for &b in &runs[k + 1..] {
            let p = paired(&cost(a), &cost(b));
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | [{}, {}] |",
                report.run_names[a].1,
                report.run_names[b].1,
                p.n,
                if p.n == 0 {
                    "n/a".to_string()
                } else {
                    format!("{:.1}", p.a_better * 100.0)
                },
                cell(p.median_diff),
                cell(p.mean_diff),
                cell(p.ci_low),
                cell(p.ci_high)
            );
        }
    }
    let _ = writeln!(out);
}
