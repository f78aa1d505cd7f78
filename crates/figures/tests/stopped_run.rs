//! A run that stopped early is marked in its figures: a vertical line in its colour where
//! its data ends, found here in the pixels of the written PNG.

use std::path::Path;

use stewart_figures::closed_loop::{DrawnRun, PlotOptions, plot_runs};
use stewart_figures::style::series_colour;
use stewart_sim::trajectory::{LogColumns, Row, Trajectory};

/// The reason `configs/hardware.toml`'s run gives in its `PARTIAL`.
const REASON: &str = "partial run: 2289 of 10000 steps; stopped by: state estimator failed at \
                      t = 2.289 s: state estimate failed at step 2289: forward kinematics of the \
                      measured legs [0.25, 0.38, 0.23, 0.23, 0.34, 0.30] m: forward kinematics \
                      did not converge";

/// 2289 rows at 1 ms (the last at 2.288 s) of a smooth error.
fn run() -> Trajectory {
    let rows = (0..2289)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut r = Row {
                t,
                ..Row::default()
            };
            for i in 0..6 {
                r.e[i] = 0.01 * (3.0 * t + i as f64).sin();
                r.tau[i] = 20.0 * (2.0 * t).cos();
                r.legs[i] = 0.3;
            }
            r
        })
        .collect();
    Trajectory {
        columns: LogColumns::sliding_mode(),
        rows,
    }
}

/// The RGB pixels and width of a PNG.
fn pixels(path: &Path) -> (Vec<u8>, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (buf, info.width as usize)
}

/// The columns in which at least `share` of the pixels have the first series' colour.
fn series_columns(path: &Path, share: f64) -> Vec<usize> {
    let (rgb, w) = pixels(path);
    let h = rgb.len() / 3 / w;
    let c = series_colour(0);
    (0..w)
        .filter(|&x| {
            let n = (0..h)
                .filter(|&y| {
                    let p = 3 * (y * w + x);
                    rgb[p..p + 3] == [c.0, c.1, c.2]
                })
                .count();
            n as f64 >= share * h as f64
        })
        .collect()
}

#[test]
fn a_stopped_run_has_a_line_where_it_stopped_and_an_unstopped_one_has_none() {
    let dir = tempfile::tempdir().unwrap();
    let trajectory = run();
    let stopped = [DrawnRun {
        stop: Some(REASON),
        ..DrawnRun::new("controller", &trajectory)
    }];
    let options = PlotOptions::default();
    plot_runs(&dir.path().join("stopped"), "run", &stopped, &options).unwrap();
    let unstopped = [DrawnRun::new("controller", &trajectory)];
    plot_runs(&dir.path().join("whole"), "run", &unstopped, &options).unwrap();
    let file = "tracking_error_theta.png";
    // The dashed line covers about half of its column over the plot (~80 % of the height).
    let columns = series_columns(&dir.path().join("stopped").join(file), 0.3);
    assert!(!columns.is_empty(), "no stop line");
    // The time axis runs to 2.5 s: the line at 2.288 s is at about 0.915 of the plot width,
    // which starts ~110 px in and ends ~24 px before the 1600-px edge.
    let want = 110.0 + (2.288 / 2.5) * (1600.0 - 110.0 - 24.0);
    for &x in &columns {
        assert!(
            (x as f64 - want).abs() < 25.0,
            "line at x = {x}, want ≈ {want}"
        );
    }
    assert!(series_columns(&dir.path().join("whole").join(file), 0.3).is_empty());
}
