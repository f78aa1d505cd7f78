//! Figures are produced for an experiment-like synthetic input and are valid PNGs; bad
//! input gives a typed error.

use std::path::{Path, PathBuf};

use stewart::figures::FigureError;
use stewart::figures::closed_loop::{PlotOptions, Quantity, plot_channel, plot_scenario};
use stewart::runtime::trajectory::{Row, Trajectory};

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
        columns: stewart_runtime::trajectory::LogColumns::sliding_mode(),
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
    assert_eq!(files.len(), 6);
    assert!(!dir.join("gamma.png").exists());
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
    assert_eq!(files.len(), 8);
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
    use stewart::figures::closed_loop::{plot_experiment, plot_run};
    use stewart::runtime::execute::run_experiment;
    use stewart::runtime::experiment::Experiment;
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
    assert_eq!(files.len(), 8);
    for scenario in ["calm", "windy"] {
        for name in ["tracking_error.png", "forces.png", "legs.png"] {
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
    assert_eq!(good.len(), 4);
}
