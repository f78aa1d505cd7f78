//! Metrics on analytic signals: every expected value is derived by hand in the comment.

use std::f64::consts::PI;

use stewart_sim::metrics::{
    CostWeights, MetricScales, MetricsAccumulator, MetricsError, MetricsTable, RunMetrics,
};
use stewart_sim::trajectory::{Row, Trajectory};

const DT: f64 = 1e-3;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

fn assert_close(what: &str, a: f64, b: f64, rel: f64) {
    assert!(
        close(a, b, rel),
        "{what}: got {a}, expected {b} (rel {rel})"
    );
}

/// Rows t_k = k·dt for k in 0..n, filled by `f`.
fn trajectory(n: usize, mut f: impl FnMut(f64, &mut Row)) -> Trajectory {
    Trajectory {
        columns: Default::default(),
        rows: (0..n)
            .map(|k| {
                let mut row = Row {
                    t: k as f64 * DT,
                    ..Row::default()
                };
                f(row.t, &mut row);
                row
            })
            .collect(),
    }
}

fn metrics(traj: &Trajectory) -> RunMetrics {
    RunMetrics::from_trajectory(
        traj,
        DT,
        1.0,
        MetricScales::default(),
        CostWeights::default(),
    )
    .unwrap()
}

#[test]
fn constant_error_gives_its_magnitude() {
    // e_i = c_i on 3000 rows (3 s): RMS = max = |c_i|, ISE = c²·3 s, IAE = |c|·3 s;
    // rows with t ≥ 1 s: k = 1000…2999, i.e. 2000 of them.
    let c = [0.01, -0.02, 0.003, -0.1, 0.2, 0.05];
    let m = metrics(&trajectory(3000, |_, r| r.e = c));
    assert_eq!(m.samples, 3000);
    assert_eq!(m.settled_samples, 2000);
    assert!(m.complete);
    assert_close("duration", m.duration, 3.0, 1e-12);
    for (i, ci) in c.iter().enumerate() {
        let a = ci.abs();
        assert_close("rms", m.rms_e[i], a, 1e-12);
        assert_eq!(m.max_e[i], a);
        assert_close("rms settled", m.rms_e_settled[i], a, 1e-12);
        assert_eq!(m.max_e_settled[i], a);
        assert_close("ise", m.ise[i], ci * ci * 3.0, 1e-12);
        assert_close("iae", m.iae[i], a * 3.0, 1e-12);
    }
    let trans = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let rot = (c[3] * c[3] + c[4] * c[4] + c[5] * c[5]).sqrt();
    assert_close("rms trans", m.rms_e_translation, trans, 1e-12);
    assert_close("rms rot", m.rms_e_rotation, rot, 1e-12);
    assert_close(
        "rms trans settled",
        m.rms_e_translation_settled,
        trans,
        1e-12,
    );
    assert_close("rms rot settled", m.rms_e_rotation_settled, rot, 1e-12);
}

#[test]
fn sinusoid_rms_ise_iae() {
    // e = A sin(2π f t) over exactly 10 periods sampled 1000 times per period:
    // Σ sin² over whole periods is exactly N/2, so RMS = A/√2 and ISE = A²T/2 up to
    // rounding; IAE → (2A/π)·T with O(dt²) rectangle-rule error.
    let (a, f) = (0.05, 1.0);
    let n = 10_000;
    let m = metrics(&trajectory(n, |t, r| r.e[4] = a * (2.0 * PI * f * t).sin()));
    let duration = n as f64 * DT;
    assert_close("rms", m.rms_e[4], a / 2f64.sqrt(), 1e-12);
    assert_close("rms settled", m.rms_e_settled[4], a / 2f64.sqrt(), 1e-12);
    assert_close("ise", m.ise[4], a * a * duration / 2.0, 1e-12);
    assert_close("iae", m.iae[4], 2.0 * a / PI * duration, 1e-5);
    assert_close("max", m.max_e[4], a, 1e-12);
    assert_eq!(m.rms_e[0], 0.0);
}

#[test]
fn settled_window_excludes_transient() {
    // e_z = 1 m for t < 1 s, 0.01 m after: whole-run max 1, settled RMS = max = 0.01;
    // whole-run RMS² = (1000·1 + 1000·1e-4)/2000.
    let m = metrics(&trajectory(2000, |t, r| {
        r.e[2] = if t < 1.0 { 1.0 } else { 0.01 }
    }));
    assert_eq!(m.settled_samples, 1000);
    assert_eq!(m.max_e[2], 1.0);
    assert_close("rms settled", m.rms_e_settled[2], 0.01, 1e-12);
    assert_eq!(m.max_e_settled[2], 0.01);
    assert_close(
        "rms",
        m.rms_e[2],
        ((1000.0 + 0.1) / 2000.0f64).sqrt(),
        1e-12,
    );
}

#[test]
fn settle_time_tolerates_accumulated_time_rounding() {
    // A clock accumulated by += dt can land a hair below 1.0 s at k = 1000; it still
    // counts as settled (tolerance 1e-6·dt), while t = 1 s − 1e-3·dt does not.
    let mut traj = trajectory(2000, |_, _| {});
    traj.rows[1000].t = 1.0 - 1e-13;
    assert_eq!(metrics(&traj).settled_samples, 1000);
    traj.rows[1000].t = 1.0 - 1e-6;
    assert_eq!(metrics(&traj).settled_samples, 999);
}

#[test]
fn saturation_fraction_counts_clamped_steps() {
    // 1000 rows. Actuator 2: |τ_cmd| = 150 on rows 0..250 (25 %); actuator 5: −150 on
    // rows 500..600 (10 %); actuator 1 sits exactly at the limit (not clamped).
    let m = metrics(&trajectory(1000, |t, r| {
        let k = (t / DT).round() as usize;
        r.tau_cmd[0] = 100.0;
        if k < 250 {
            r.tau_cmd[1] = 150.0;
        }
        if (500..600).contains(&k) {
            r.tau_cmd[4] = -150.0;
        }
        r.tau = r.tau_cmd.map(|v: f64| v.clamp(-100.0, 100.0));
    }));
    assert_eq!(m.saturated_fraction, [0.0, 0.25, 0.0, 0.0, 0.1, 0.0]);
    assert_close("any", m.saturated_fraction_any, 0.35, 1e-12);
    assert_eq!(m.peak_tau, [100.0, 100.0, 0.0, 0.0, 100.0, 0.0]);
    assert_eq!(m.peak_tau_max, 100.0);
}

#[test]
fn chattering_is_total_variation_per_second() {
    // τ_1 alternates ±5 N every step: 999 jumps of 10 N over 999·dt → 10/dt N/s.
    // τ_2 = 3t N (ramp): total variation 3·999·dt over 999·dt → 3 N/s.
    // τ_3 = 2 N constant → 0.
    let m = metrics(&trajectory(1000, |t, r| {
        let k = (t / DT).round() as usize;
        r.tau[0] = if k % 2 == 0 { 5.0 } else { -5.0 };
        r.tau[1] = 3.0 * t;
        r.tau[2] = 2.0;
    }));
    assert_close("square", m.chattering[0], 10.0 / DT, 1e-12);
    assert_close("ramp", m.chattering[1], 3.0, 1e-9);
    assert_eq!(m.chattering[2], 0.0);
    assert_close("total", m.chattering_total, 10.0 / DT + 3.0, 1e-12);
    // ISU of the constant actuator: 2²·1000·dt = 4 N²·s; of the square wave 25·1 s.
    assert_close("isu const", m.isu[2], 4.0, 1e-12);
    assert_close("isu square", m.isu[0], 25.0, 1e-12);
    let ramp_isu: f64 = (0..1000).map(|k| (3.0 * k as f64 * DT).powi(2) * DT).sum();
    assert_close("isu ramp", m.isu[1], ramp_isu, 1e-12);
    assert_close("isu total", m.isu_total, 29.0 + ramp_isu, 1e-12);
}

#[test]
fn cost_matches_hand_computation() {
    // Two rows, dt = 1 ms, default weights (1, 0.1, 0.01) and scales.
    // Row 0: e_x = 0.06 (→1), ė_phi = 0.4 (→1), τ_1 = 50 (→0.25):
    //        1·1 + 0.1·1 + 0.01·0.25 = 1.1025
    // Row 1: e_theta = 0.2 (→4), ė_y = 0.05 (→0.25), τ_3 = τ_4 = 100 (→2):
    //        1·4 + 0.1·0.25 + 0.01·2 = 4.045
    // J = 1e-3·(1.1025 + 4.045) = 5.1475e-3.
    let mut r0 = Row::default();
    r0.e[0] = 0.06;
    r0.ed[3] = 0.4;
    r0.tau[0] = 50.0;
    let mut r1 = Row {
        t: DT,
        ..Row::default()
    };
    r1.e[4] = 0.2;
    r1.ed[1] = 0.05;
    r1.tau[2] = 100.0;
    r1.tau[3] = -100.0;
    let m = metrics(&Trajectory {
        rows: vec![r0, r1],
        ..Trajectory::default()
    });
    assert_close("J", m.cost, 5.1475e-3, 1e-12);

    // Custom weights and scales: w = (2, 0, 1), e_scale_x = 0.03 (→4), τ_max = 50 (→1):
    // row 0 gives 2·4 + 1·1 = 9, row 1 gives 2·(0.2/0.1)² + 1·(4 + 4) = 16 → J = 25 dt.
    let scales = MetricScales {
        e_scale: [0.03, 0.06, 0.06, 0.1, 0.1, 0.1],
        force_limit: 50.0,
        ..MetricScales::default()
    };
    let weights = CostWeights {
        w_e: 2.0,
        w_edot: 0.0,
        w_u: 1.0,
    };
    let mut acc = MetricsAccumulator::new(DT, 1.0, scales, weights).unwrap();
    acc.push(&r0);
    assert_close("partial J", acc.cost(), 9.0 * DT, 1e-12);
    acc.push(&r1);
    assert_close("J custom", acc.finish().cost, 25.0 * DT, 1e-12);
}

/// A deterministic pseudo-random signal in [−1, 1) (64-bit LCG).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[test]
fn online_equals_from_trajectory_and_batch_reference() {
    let mut rng = Lcg(42);
    let traj = trajectory(2500, |_, r| {
        for i in 0..6 {
            r.e[i] = 0.05 * rng.next();
            r.ed[i] = 0.3 * rng.next();
            r.tau_cmd[i] = 140.0 * rng.next();
            r.tau[i] = r.tau_cmd[i].clamp(-100.0, 100.0);
        }
    });
    let scales = MetricScales::default();
    let weights = CostWeights::default();
    let mut acc = MetricsAccumulator::new(DT, 1.0, scales, weights).unwrap();
    for row in &traj.rows {
        acc.push(row);
    }
    let online = acc.finish();
    let offline = RunMetrics::from_trajectory(&traj, DT, 1.0, scales, weights).unwrap();
    assert_eq!(online, offline);

    // Independent batch formulas over the stored rows.
    let rows = &traj.rows;
    let n = rows.len() as f64;
    let settled: Vec<&Row> = rows.iter().filter(|r| r.t >= 1.0 - 1e-12).collect();
    for i in 0..6 {
        let ise: f64 = rows.iter().map(|r| r.e[i] * r.e[i]).sum::<f64>() * DT;
        assert_close("ise", online.ise[i], ise, 1e-12);
        assert_close("rms", online.rms_e[i], (ise / (n * DT)).sqrt(), 1e-12);
        let rms_s =
            (settled.iter().map(|r| r.e[i] * r.e[i]).sum::<f64>() / settled.len() as f64).sqrt();
        assert_close("rms settled", online.rms_e_settled[i], rms_s, 1e-12);
        let max_s = settled.iter().map(|r| r.e[i].abs()).fold(0.0, f64::max);
        assert_eq!(online.max_e_settled[i], max_s);
        let iae: f64 = rows.iter().map(|r| r.e[i].abs() * DT).sum();
        assert_close("iae", online.iae[i], iae, 1e-12);
        let tv: f64 = rows
            .windows(2)
            .map(|w| (w[1].tau[i] - w[0].tau[i]).abs())
            .sum();
        assert_close(
            "chattering",
            online.chattering[i],
            tv / ((n - 1.0) * DT),
            1e-12,
        );
        let sat = rows.iter().filter(|r| r.tau_cmd[i].abs() > 100.0).count() as f64 / n;
        assert_close("sat", online.saturated_fraction[i], sat, 1e-12);
    }
    let j: f64 = rows
        .iter()
        .map(|r| {
            (0..6)
                .map(|i| {
                    (r.e[i] / scales.e_scale[i]).powi(2)
                        + 0.1 * (r.ed[i] / scales.edot_scale[i]).powi(2)
                        + 0.01 * (r.tau[i] / 100.0).powi(2)
                })
                .sum::<f64>()
                * DT
        })
        .sum();
    assert_close("cost", online.cost, j, 1e-12);
}

#[test]
fn non_finite_rows_are_skipped_and_mark_incomplete() {
    let clean = trajectory(100, |_, r| r.e[0] = 0.5);
    let mut dirty = clean.clone();
    let mut bad = Row::default();
    bad.tau[3] = f64::NAN;
    dirty.rows.insert(50, bad);
    let a = metrics(&clean);
    let b = metrics(&dirty);
    assert!(a.complete && !b.complete);
    assert_eq!(b.non_finite_rows, 1);
    assert_eq!(b.samples, 100);
    assert_eq!(a.rms_e, b.rms_e);
    assert_eq!(a.cost, b.cost);
    assert_eq!(a.chattering, b.chattering);
}

#[test]
fn empty_run_is_all_zero_not_nan() {
    let acc =
        MetricsAccumulator::new(DT, 1.0, MetricScales::default(), CostWeights::default()).unwrap();
    let m = acc.finish();
    assert_eq!(m.samples, 0);
    assert_eq!(m.rms_e, [0.0; 6]);
    assert_eq!(m.chattering, [0.0; 6]);
    assert_eq!(m.saturated_fraction_any, 0.0);
    assert_eq!(m.cost, 0.0);
}

#[test]
fn mark_incomplete_is_carried() {
    let mut acc =
        MetricsAccumulator::new(DT, 1.0, MetricScales::default(), CostWeights::default()).unwrap();
    acc.push(&Row::default());
    assert!(acc.finish().complete);
    acc.mark_incomplete();
    assert!(!acc.finish().complete);
}

#[test]
fn bad_parameters_give_typed_errors() {
    let s = MetricScales::default();
    let w = CostWeights::default();
    assert!(matches!(
        MetricsAccumulator::new(0.0, 1.0, s, w),
        Err(MetricsError::InvalidDt { .. })
    ));
    assert!(matches!(
        MetricsAccumulator::new(f64::NAN, 1.0, s, w),
        Err(MetricsError::InvalidDt { .. })
    ));
    assert!(matches!(
        MetricsAccumulator::new(DT, -1.0, s, w),
        Err(MetricsError::InvalidSettleTime { .. })
    ));
    let mut bad = s;
    bad.edot_scale[4] = 0.0;
    match MetricsAccumulator::new(DT, 1.0, bad, w) {
        Err(MetricsError::InvalidScale { name, .. }) => assert_eq!(name, "edot_scale[4]"),
        other => panic!("expected InvalidScale, got {other:?}"),
    }
    let bad_w = CostWeights { w_u: -1.0, ..w };
    match MetricsAccumulator::new(DT, 1.0, s, bad_w) {
        Err(MetricsError::InvalidWeight { name, .. }) => assert_eq!(name, "w_u"),
        other => panic!("expected InvalidWeight, got {other:?}"),
    }
}

#[test]
fn weights_and_scales_deserialise_with_defaults_and_reject_unknown_keys() {
    let w: CostWeights = toml::from_str("w_u = 0.5").unwrap();
    assert_eq!(
        w,
        CostWeights {
            w_e: 1.0,
            w_edot: 0.1,
            w_u: 0.5
        }
    );
    let err = toml::from_str::<CostWeights>("w_x = 1.0").unwrap_err();
    assert!(err.to_string().contains("w_x"), "{err}");
    let s: MetricScales = toml::from_str("force_limit = 80.0").unwrap();
    assert_eq!(s.force_limit, 80.0);
    assert_eq!(s.e_scale, MetricScales::default().e_scale);
    assert!(toml::from_str::<MetricScales>("limit = 1").is_err());
}

fn sample_table() -> MetricsTable {
    let mut table = MetricsTable::default();
    let a = metrics(&trajectory(2000, |t, r| {
        r.e = [0.001, 0.002, 0.003, 0.004, 0.005, 0.006].map(|v| v * (1.0 + t));
        r.tau = [10.0, -20.0, 30.0, -40.0, 50.0, -60.0];
        r.tau_cmd = r.tau;
    }));
    let mut b = metrics(&trajectory(1500, |t, r| r.e[4] = 0.1 * (3.0 * t).sin()));
    b.complete = false;
    table.push("rotational", "SMC", a);
    table.push("vertical", "alphaGamma", b);
    table
}

#[test]
fn markdown_table_has_one_line_per_run_in_mm() {
    let table = sample_table();
    let md = table.to_markdown();
    let lines: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(lines.len(), 4, "{md}");
    assert!(lines[0].contains("RMS e_x [mm]") && lines[0].contains("cost J"));
    let cols = lines[0].matches('|').count();
    assert!(lines.iter().all(|l| l.matches('|').count() == cols));
    // e_x after 1 s is 0.001·(1 + t_k) for t_k = 1.000 … 1.999: RMS ≈ 1e-3·sqrt(19/3) m,
    // shown in mm with four significant digits; e_ψ = 6× that, in mrad.
    let cells: Vec<&str> = lines[2].split('|').map(str::trim).collect();
    assert_eq!(cells[1], "rotational");
    assert_eq!(cells[2], "SMC");
    let rms_x = ((1000..2000)
        .map(|k| (1.0 + k as f64 * DT).powi(2))
        .sum::<f64>()
        / 1000.0)
        .sqrt();
    assert!((rms_x - (19.0f64 / 3.0).sqrt()).abs() < 1e-3);
    assert_eq!(cells[3], format!("{rms_x:.3}"));
    assert_eq!(cells[8], format!("{:.2}", 6.0 * rms_x));
    assert_eq!(cells[12], "60.00", "peak |τ|");
    assert_eq!(cells[13], "0.00", "sat %");
    // Second run: tiny ISU and zero chattering use scientific / plain zero.
    let cells: Vec<&str> = lines[3].split('|').map(str::trim).collect();
    assert_eq!(cells[11], "0", "ISU of a run without force");
    assert!(lines[3].contains("alphaGamma (incomplete)"));
}

#[test]
fn terminal_table_is_aligned() {
    let text = sample_table().to_terminal();
    let lines: Vec<&str> = text.lines().take(4).collect();
    let width = lines[0].chars().count();
    assert!(lines.iter().all(|l| l.chars().count() == width), "{text}");
    assert!(lines[1].chars().all(|c| c == '-' || c == ' '));
}

#[test]
fn csv_round_trips_every_field_at_full_precision() {
    let table = sample_table();
    let mut buf = Vec::new();
    table.write_csv(&mut buf).unwrap();
    let mut reader = csv::Reader::from_reader(buf.as_slice());
    let header = reader.headers().unwrap().clone();
    assert_eq!(header.len(), MetricsTable::csv_header().len());
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (rec, (_, controller, m)) in records.iter().zip(&table.rows) {
        assert_eq!(rec.len(), header.len());
        assert_eq!(&rec[col("controller")], controller);
        assert_eq!(rec[col("complete")].parse::<bool>().unwrap(), m.complete);
        let get = |name: &str| rec[col(name)].parse::<f64>().unwrap();
        assert_eq!(get("rms_e_settled_theta"), m.rms_e_settled[4]);
        assert_eq!(get("iae_psi"), m.iae[5]);
        assert_eq!(get("chattering_6"), m.chattering[5]);
        assert_eq!(get("isu_total"), m.isu_total);
        assert_eq!(get("cost"), m.cost);
        assert_eq!(get("rms_e_rotation_settled"), m.rms_e_rotation_settled);
    }
}

#[test]
fn run_metrics_serialise_round_trip() {
    let m = sample_table().rows[0].2;
    let text = toml::to_string(&m).unwrap();
    let back: RunMetrics = toml::from_str(&text).unwrap();
    assert_eq!(back, m);
}

/// A table of one run that ends before the settle time (0.5 s of 1 ms rows, settle at 1 s)
/// and one that reaches it.
fn short_run_table() -> MetricsTable {
    let mut table = MetricsTable::default();
    let short = metrics(&trajectory(500, |_, r| r.e[0] = 0.002));
    let long = metrics(&trajectory(1500, |_, r| r.e[0] = 0.002));
    assert_eq!(short.settled_samples, 0);
    assert!(!short.has_settled() && long.has_settled());
    table.push("short", "SMC", short);
    table.push("long", "SMC", long);
    table
}

#[test]
fn settled_metrics_without_settled_rows_read_not_available() {
    let table = short_run_table();
    for text in [table.to_markdown(), table.to_terminal()] {
        let short = text.lines().find(|l| l.contains("short")).unwrap();
        // The eight error cells after settling are n/a; the others are numbers.
        assert_eq!(short.matches("n/a").count(), 8, "{text}");
        assert!(!text.contains("NaN") && !text.contains("nan"), "{text}");
        let long = text.lines().find(|l| l.contains("long")).unwrap();
        assert!(!long.contains("n/a"), "{text}");
        // e_x = 2 mm after settling, in the RMS and max cells.
        assert!(long.contains("2.000"), "{text}");
        assert!(
            text.contains("n/a: no sample at t ≥ settle time")
                && text.contains("short/SMC (0.5 s run, settle time 1 s)"),
            "{text}"
        );
    }
}

#[test]
fn note_has_no_not_available_clause_when_every_run_settles() {
    let md = sample_table().to_markdown();
    assert!(!md.contains("n/a"), "{md}");
}

#[test]
fn settled_csv_cells_are_empty_without_settled_rows() {
    let table = short_run_table();
    let mut buf = Vec::new();
    table.write_csv(&mut buf).unwrap();
    let mut reader = csv::Reader::from_reader(buf.as_slice());
    let header = reader.headers().unwrap().clone();
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let settled: Vec<usize> = (0..header.len())
        .filter(|&j| header[j].contains("_settled"))
        .collect();
    // rms/max per channel and the two norms.
    assert_eq!(settled.len(), 6 + 6 + 2);
    for &j in &settled {
        assert_eq!(&records[0][j], "", "{}", &header[j]);
        assert!(records[1][j].parse::<f64>().is_ok(), "{}", &header[j]);
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(&records[0][col("settled_samples")], "0");
    let rms = |rec: &csv::StringRecord, name: &str| rec[col(name)].parse::<f64>().unwrap();
    assert_close(
        "rms settled",
        rms(&records[1], "rms_e_settled_x"),
        0.002,
        1e-12,
    );
    // Every other cell of the short run is a number.
    for j in (0..header.len()).filter(|j| !settled.contains(j)).skip(3) {
        assert!(records[0][j].parse::<f64>().is_ok(), "{}", &header[j]);
    }
    assert_close("rms", rms(&records[0], "rms_e_x"), 0.002, 1e-12);
}
