//! Figures are produced for an experiment-like synthetic input and are valid PNGs; bad
//! input gives a typed error.

use std::path::{Path, PathBuf};

use stewart::figures::FigureError;
use stewart::figures::closed_loop::{
    AxisTicks, PlotOptions, Quantity, plot_channel, plot_scenario,
};
use stewart::sim::trajectory::{LogColumns, Row, Trajectory};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// A 10-s, 1-ms run shaped like the paper's: a decaying start transient, a tracking
/// ripple, a disturbance spike at 5 s, saturated forces at the start, and α/Γ that vary
/// only when `fuzzy`.
fn synthetic(seed: f64, fuzzy: bool) -> Trajectory {
    let rows = (0..10_000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut r = Row {
                t,
                ..Row::default()
            };
            for i in 0..6 {
                let amp = if i < 3 { 0.06 } else { 0.5 };
                let phase = seed + i as f64;
                let spike = if (5.0..5.05).contains(&t) {
                    0.2 * amp
                } else {
                    0.0
                };
                r.e[i] = amp * (-(3.0 + seed) * t).exp() * (8.0 * t + phase).cos()
                    + 1e-3 * amp * (40.0 * t + phase).sin()
                    + spike;
                r.ed[i] = -amp * 8.0 * (-(3.0 + seed) * t).exp() * (8.0 * t + phase).sin();
                r.diagnostics[6 + i] = if fuzzy {
                    5.0 + 3.0 * (t + phase).sin()
                } else {
                    5.0
                };
                r.diagnostics[12 + i] = if fuzzy {
                    50.0 + 30.0 * (0.7 * t + phase).cos()
                } else {
                    50.0
                };
                let force = 160.0 * (-4.0 * t).exp() * (12.0 * t + phase).sin()
                    + 5.0 * (2.0 * t + phase).sin()
                    + if (5.0..5.05).contains(&t) { 30.0 } else { 0.0 };
                r.tau_cmd[i] = force;
                r.tau[i] = force.clamp(-100.0, 100.0);
                r.legs[i] = 0.3 + 0.02 * (0.5 * std::f64::consts::PI * t + phase).sin();
            }
            r
        })
        .collect();
    Trajectory {
        columns: stewart_sim::trajectory::LogColumns::sliding_mode(),
        rows,
    }
}

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("figures")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Checks the PNG signature and the IHDR size, and that the file is not trivially small.
fn assert_png(path: &Path, width: u32, height: u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{}", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), (width, height), "{}", path.display());
    assert!(
        bytes.len() > 20_000,
        "{}: only {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND");
}

#[test]
fn scenario_figures_are_written_as_pngs() {
    let smc = synthetic(0.0, false);
    let gamma = synthetic(0.3, true);
    let alpha = synthetic(0.6, true);
    let both = synthetic(0.9, true);
    let runs = [
        ("SMC", &smc),
        ("Gamma", &gamma),
        ("alpha", &alpha),
        ("alphaGamma", &both),
    ];
    let dir = out_dir("scenario");
    let files = plot_scenario(&dir, "rotational", &runs).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "tracking_error.png",
            "tracking_error_settled.png",
            "pose.png",
            "sigma.png",
            "gamma.png",
            "alpha.png",
            "forces.png",
            "legs.png",
            "tracking_error_theta.png",
            "tracking_error_theta_settled.png",
        ]
    );
    for file in &files {
        assert_eq!(file.parent().unwrap(), dir);
        let (w, h) = if file.to_string_lossy().contains("tracking_error_theta") {
            (1600, 900)
        } else {
            (1600, 1000)
        };
        assert_png(file, w, h);
    }
}

#[test]
fn gamma_and_alpha_figures_need_a_varying_run() {
    let smc = synthetic(0.0, false);
    let dir = out_dir("fixed_only");
    let files = plot_scenario(&dir, "vertical", &[("SMC", &smc)]).unwrap();
    assert!(
        files
            .iter()
            .all(|f| !f.ends_with("gamma.png") && !f.ends_with("alpha.png"))
    );
    // tracking_error(_settled), pose, sigma, forces, legs, and the two e_θ figures.
    assert_eq!(files.len(), 8);
    assert!(!dir.join("gamma.png").exists());
    assert!(
        !dir.join("disturbance.png").exists(),
        "no disturbance anywhere"
    );
}

#[test]
fn channel_figure_and_non_finite_values() {
    let mut run = synthetic(0.2, true);
    for k in 3000..3100 {
        run.rows[k].e[2] = f64::NAN;
        run.rows[k].tau[0] = f64::INFINITY;
    }
    let dir = out_dir("channel");
    // Seven long-named runs wrap the legend onto a second line.
    let many: Vec<Trajectory> = (0..7).map(|k| synthetic(0.1 * k as f64, true)).collect();
    let names = [
        "SMC",
        "Gamma",
        "alpha",
        "alphaGamma",
        "Gamma-tuned-with-a-much-longer-name",
        "alpha-tuned-with-a-much-longer-name",
        "alphaGamma-tuned-with-a-much-longer-name",
    ];
    let named: Vec<(&str, &Trajectory)> = names.into_iter().zip(many.iter()).collect();
    let files = plot_scenario(&dir, "many", &named).unwrap();
    assert_eq!(files.len(), 10);
    for file in &files {
        assert_eq!(&std::fs::read(file).unwrap()[..8], PNG_SIGNATURE);
    }
    std::fs::create_dir_all(&dir).unwrap();
    let options = PlotOptions::default();
    let path = dir.join("e_z.png");
    let written = plot_channel(
        &path,
        "test",
        &[("nan", &run)],
        Quantity::Error,
        2,
        &options,
    )
    .unwrap();
    assert_eq!(written, path);
    assert_png(&path, 1600, 900);
    let forces = plot_channel(
        &dir.join("tau_1.png"),
        "test",
        &[("nan", &run)],
        Quantity::Force,
        0,
        &options,
    )
    .unwrap();
    assert_png(&forces, 1600, 900);
    // A time window selects rows; one that holds no rows still draws (empty axes).
    for (name, window) in [("window.png", (2.0, 4.0)), ("outside.png", (20.0, 30.0))] {
        let windowed = PlotOptions {
            window: Some(window),
            ..options
        };
        let path = dir.join(name);
        plot_channel(
            &path,
            "test",
            &[("nan", &run)],
            Quantity::Gamma,
            1,
            &windowed,
        )
        .unwrap();
        assert_png(&path, 1600, 900);
    }
    let bad = PlotOptions {
        window: Some((3.0, 1.0)),
        ..options
    };
    assert!(matches!(
        plot_channel(
            &dir.join("bad.png"),
            "t",
            &[("r", &run)],
            Quantity::Leg,
            0,
            &bad
        ),
        Err(FigureError::InvalidOption {
            option: "window",
            ..
        })
    ));
}

#[test]
fn bad_input_gives_typed_errors() {
    let dir = out_dir("errors");
    assert!(matches!(
        plot_scenario(&dir, "x", &[]),
        Err(FigureError::NoRuns)
    ));
    let empty = Trajectory::default();
    match plot_scenario(&dir, "x", &[("broken", &empty)]) {
        Err(FigureError::EmptyRun { run }) => assert_eq!(run, "broken"),
        other => panic!("expected EmptyRun, got {other:?}"),
    }
    let run = synthetic(0.0, false);
    let options = PlotOptions::default();
    assert!(matches!(
        plot_channel(
            &dir.join("a.png"),
            "x",
            &[("r", &run)],
            Quantity::Error,
            6,
            &options
        ),
        Err(FigureError::IndexOutOfRange { index: 6 })
    ));
    let tiny = PlotOptions {
        width: 10,
        ..options
    };
    assert!(matches!(
        plot_channel(
            &dir.join("a.png"),
            "x",
            &[("r", &run)],
            Quantity::Error,
            0,
            &tiny
        ),
        Err(FigureError::InvalidOption {
            option: "width",
            ..
        })
    ));
    // A file inside a missing directory is a drawing (I/O) error, not a panic.
    let missing = dir.join("no/such/dir/a.png");
    assert!(matches!(
        plot_channel(&missing, "x", &[("r", &run)], Quantity::Error, 0, &options),
        Err(FigureError::Drawing { .. })
    ));
}

#[test]
fn convergence_figure_is_drawn_and_skips_non_finite_costs() {
    use stewart::figures::convergence::plot_convergence;
    use stewart::tuning::IterationRecord;
    let record = |iteration: usize, best_cost: f64| IterationRecord {
        iteration,
        evaluations: 1 + 4 * iteration,
        best_cost,
        mesh_size: 1.0,
        best_x: vec![3; 25],
    };
    let dir = out_dir("convergence");
    std::fs::create_dir_all(&dir).unwrap();
    let history: Vec<IterationRecord> = (0..30)
        .map(|k| record(k, 0.2 + 0.05 / (1.0 + k as f64)))
        .collect();
    let path = dir.join("convergence.png");
    plot_convergence(&history, "test", &path).unwrap();
    assert_png(&path, 1000, 640);
    // J from 200 down to 1.2 is drawn on a log axis (its tail shows; nothing below zero).
    let wide: Vec<IterationRecord> = [200.0, 60.0, 14.0, 5.0, 2.2, 1.5, 1.3, 1.25, 1.21, 1.2]
        .iter()
        .enumerate()
        .map(|(k, &j)| record(k, j))
        .collect();
    let path = dir.join("convergence_wide.png");
    plot_convergence(&wide, "J from 200 to 1.2", &path).unwrap();
    assert_png(&path, 1000, 640);
    // Costs that are all +∞ (every candidate failed) still give a figure, with empty axes.
    let failed = [record(0, f64::INFINITY), record(1, f64::NAN)];
    let path = dir.join("failed.png");
    plot_convergence(&failed, "failed", &path).unwrap();
    assert_eq!(&std::fs::read(&path).unwrap()[..8], PNG_SIGNATURE);
    // A file in a missing folder is an error that names the file.
    let missing = dir.join("no/such/dir/c.png");
    match plot_convergence(&history, "x", &missing) {
        Err(e @ FigureError::Drawing { .. }) => {
            assert!(e.to_string().contains("no/such/dir/c.png"), "{e}")
        }
        other => panic!("expected a drawing error, got {other:?}"),
    }
}

#[test]
fn surface_files_hold_the_sampled_grid_and_bad_systems_are_refused() {
    use stewart::figures::surface::{MAX_GRID_POINTS, surface_grid, write_surface};
    use stewart::fuzzy::{Fis, paper};
    let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
    let dir = out_dir("surface");
    let files = write_surface(&g, 9, &dir).unwrap();
    assert_eq!(files.len(), 1);
    assert_eq!(files[0].csv, dir.join("surface_gamma.csv"));
    assert_png(&files[0].png, 1500, 640);
    // Every CSV row is the system evaluated at its (x, y), independently of the grid code.
    let csv = std::fs::read_to_string(&files[0].csv).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 81);
    for row in &rows {
        let want = g.evaluate(&[row[0], row[1]]).unwrap()[0];
        assert_eq!(row[2], want, "{row:?}");
    }
    assert_eq!(rows[9][..2], [-0.75, -1.0], "x varies slowest");

    let too_big = surface_grid(&g, MAX_GRID_POINTS + 1, 0, 1, 0).unwrap_err();
    assert!(matches!(too_big, FigureError::Surface { .. }), "{too_big}");
    // An output range too wide for f64 arithmetic is refused when the file is read, with its
    // line, so no surface is ever drawn (or spun on) for it.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/fis/paper_gamma.fis");
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.contains("Range=[10 90]"));
    let wide =
        Fis::from_fis_str(&text.replace("Range=[10 90]", "Range=[-1e308 1e308]")).unwrap_err();
    assert!(wide.to_string().contains("exceeds the limit"), "{wide}");
}

#[test]
fn experiment_figures_are_drawn_per_scenario_from_the_runs_results() {
    use stewart::experiment::execute::run_experiment;
    use stewart::experiment::experiment::Experiment;
    use stewart::figures::closed_loop::{plot_experiment, plot_run, plot_run_named};
    let text = r#"
[simulation]
duration = 0.2
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]
[plant]
type = "stewart_platform"
[reference]
type = "paper"
[[scenario]]
name = "calm"
[[scenario]]
name = "windy"
[[controllers]]
name = "good"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed" }
[[controllers]]
name = "bad"
[controllers.controller]
type = "sliding_mode"
nominal = { mass_scale = 1e308 }
scheduler = { type = "fixed" }
"#;
    let exp = Experiment::from_toml_str(text, Path::new(".")).unwrap();
    let out = out_dir("experiment");
    let report = run_experiment(&exp, &out, &|_| {}).unwrap();
    let files = plot_experiment(&out, &exp, &report.runs).unwrap();
    // Fixed gains: no α or Γ figure; runs shorter than the settle time: no settled figure;
    // the failed run (no rows) is left out of the legend.
    // Per scenario: tracking_error, pose, sigma, forces, legs, tracking_error_theta.
    assert_eq!(files.len(), 12);
    for scenario in ["calm", "windy"] {
        for name in [
            "tracking_error.png",
            "pose.png",
            "sigma.png",
            "forces.png",
            "legs.png",
        ] {
            assert!(
                files.contains(&out.join(scenario).join(name)),
                "{scenario}/{name}"
            );
        }
        assert!(!out.join(scenario).join("gamma.png").exists());
    }
    assert!(matches!(
        plot_experiment(&out, &exp, &report.runs[..1]),
        Err(FigureError::InvalidOption {
            option: "results",
            ..
        })
    ));
    let failed = &report.runs[1];
    assert!(failed.trajectory.rows.is_empty());
    assert!(plot_run(&out_dir("failed_run"), failed).unwrap().is_empty());
    let good = plot_run(&out_dir("good_run"), &report.runs[0]).unwrap();
    assert_eq!(good.len(), 6);
    // The name given to a `simulate` run only changes the legends: the same files.
    let dir = out_dir("named_run");
    let named = plot_run_named(&dir, "my-controller", &report.runs[0]).unwrap();
    let names = |files: &[PathBuf]| -> Vec<String> {
        files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    };
    assert_eq!(names(&named), names(&good));
    assert!(plot_run_named(&dir, "x", failed).unwrap().is_empty());
}

#[test]
fn tick_labels_are_round_and_reach_the_axis_ends() {
    // A 10-s run at 1 ms ends at 9.999 s: the time axis still ends on a labelled "10".
    let t = AxisTicks::spanning(0.0, 9.999, 7);
    assert_eq!((t.start, t.end), (0.0, 10.0));
    let labels: Vec<String> = t.values.iter().map(|v| t.label(*v)).collect();
    assert_eq!(labels, ["0", "2", "4", "6", "8", "10"]);
    let t = AxisTicks::spanning(0.0, 9.999, 12);
    assert_eq!(t.label(*t.values.last().unwrap()), "10");
    assert_eq!(t.values.len(), 11);
    // A settled window starts at its own labelled end, 1 s, not at 0.
    let t = AxisTicks::spanning(1.0, 9.999, 7);
    assert_eq!(t.label(t.values[0]), "1");
    assert_eq!(t.label(*t.values.last().unwrap()), "10");
    // Data whose minimum is a rounding residue below 0: every tick is an exact multiple of
    // the step, the zero tick is 0 and no label is written in powers of ten.
    let y = AxisTicks::new(-1.69e-21, 0.0123, 7);
    assert_eq!(y.step, 0.005);
    assert_eq!(y.start, 0.0);
    assert!(y.end >= 0.0123 && y.end < 0.0123 + y.step);
    for (k, v) in y.values.iter().enumerate() {
        assert_eq!(*v, k as f64 * y.step);
        let label = y.label(*v);
        assert!(!label.contains('e'), "{label}");
        assert_eq!(
            label.parse::<f64>().unwrap(),
            (v * 1e3).round() / 1e3,
            "{label}"
        );
    }
    assert_eq!(y.label(-1.69e-21), "0.000");
    assert_eq!(y.label(y.values[1]), "0.005");
    // Both ends of a y axis are ticks: the range is widened to whole steps.
    let y = AxisTicks::new(-37.2, 88.1, 7);
    assert_eq!((y.start, y.end, y.step), (-50.0, 100.0, 50.0));
    assert_eq!(y.values.first(), Some(&y.start));
    assert_eq!(y.values.last(), Some(&y.end));
    assert_eq!(y.label(-50.0), "-50");
}

#[test]
fn values_are_drawn_in_the_units_of_the_tables() {
    let mut row = Row {
        e: [0.0123, -0.002, 0.0, 0.004, -0.0005, 0.1],
        q: [0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
        reference: [0.0, 0.0, 0.0, 0.0, 0.0, -0.3],
        legs: [0.812; 6],
        tau: [0.0, 0.0, 0.0, -42.5, 0.0, 0.0],
        disturbance: [1.5, 0.0, 0.0, 0.0, 0.05, 0.0],
        ..Row::default()
    };
    row.diagnostics[0] = 0.07; // σ_x, m/s
    let cases = [
        (Quantity::Error, 0, 12.3, "e_x [mm]"),
        (Quantity::Error, 1, -2.0, "e_y [mm]"),
        (Quantity::Error, 3, 4.0, "e_φ [mrad]"),
        (Quantity::Error, 4, -0.5, "e_θ [mrad]"),
        (Quantity::Pose, 2, 250.0, "z [mm]"),
        (Quantity::Reference, 5, -300.0, "ψ_ref [mrad]"),
        (Quantity::Leg, 0, 812.0, "l_1 [mm]"),
        (Quantity::Force, 3, -42.5, "τ_4 [N]"),
        (Quantity::Sigma, 0, 70.0, "σ_x [mm/s]"),
        (Quantity::Disturbance, 0, 1.5, "d_fx [N]"),
        (Quantity::Disturbance, 4, 0.05, "d_my [N·m]"),
    ];
    for (quantity, i, want, label) in cases {
        let got = quantity.drawn_value(&row, i);
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{quantity:?}[{i}]: {got} vs {want}"
        );
        assert_eq!(quantity.label(i), label);
    }
}

#[test]
fn eight_runs_and_more_differ_in_colour_or_line_style() {
    use stewart::figures::style::{Dash, series_style};
    let styles: Vec<_> = (0..32).map(series_style).collect();
    let key = |k: usize| (styles[k].colour, styles[k].dash);
    for a in 0..32 {
        for b in 0..a {
            assert_ne!(key(a), key(b), "series {a} and {b} look alike");
        }
    }
    // Among the first eight every colour is different, and neighbours differ in both.
    for a in 0..8 {
        for b in 0..a {
            assert_ne!(styles[a].colour, styles[b].colour, "{a} vs {b}");
        }
    }
    for k in 1..32 {
        assert_ne!(styles[k].colour, styles[k - 1].colour);
        assert_ne!(styles[k].dash, styles[k - 1].dash);
    }
    assert_eq!(styles[0].dash, Dash::Solid);
    assert!(Dash::Solid.pattern(1).is_none());
    assert!(Dash::ALL[1..].iter().all(|d| d.pattern(1).is_some()));
}

#[test]
fn sigma_and_disturbance_figures_are_written_only_when_there_is_something_to_draw() {
    // A run of a controller that logs no σ, and no disturbance anywhere: neither figure.
    let mut other = synthetic(0.4, false);
    other.columns = LogColumns::new(vec!["u_x".to_string()]).unwrap();
    let dir = out_dir("no_sigma");
    let files = plot_scenario(&dir, "plain", &[("PID", &other)]).unwrap();
    assert!(dir.join("pose.png").exists());
    assert!(!files.iter().any(|f| f.ends_with("sigma.png")));
    assert!(!dir.join("sigma.png").exists() && !dir.join("disturbance.png").exists());
    assert!(
        !files
            .iter()
            .any(|f| f.ends_with("gamma.png") || f.ends_with("alpha.png"))
    );
    // A disturbance step in one run, and σ logged by the other: both figures, each a PNG.
    let mut windy = synthetic(0.1, true);
    for r in windy.rows.iter_mut().filter(|r| (2.0..8.0).contains(&r.t)) {
        r.disturbance = [0.0, 0.0, 5.0, 0.05, 0.0, 0.0];
    }
    let dir = out_dir("disturbed");
    let files = plot_scenario(&dir, "windy", &[("PID", &other), ("SMC", &windy)]).unwrap();
    for name in ["sigma.png", "disturbance.png", "pose.png"] {
        let path = dir.join(name);
        assert!(files.contains(&path), "{name}");
        assert_png(&path, 1600, 1000);
    }
    let position = |name: &str| files.iter().position(|f| f.ends_with(name)).unwrap();
    assert!(position("legs.png") < position("disturbance.png"));
    assert!(position("disturbance.png") < position("tracking_error_theta.png"));
}
