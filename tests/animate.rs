//! `stewart animate` on a short simulated run, as a user types it: the GIF has the expected
//! frames and size, the same log gives the same bytes, and a log without the needed
//! columns is refused with the file and the column names.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use plotters::prelude::*;

const BIN: &str = env!("CARGO_BIN_EXE_stewart");

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the stewart binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("animate")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 1-s run of `configs/paper.toml`: its folder (log and `config.toml`), simulated once.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = tmp("run");
        let config = std::fs::read_to_string(root.join("configs/paper.toml")).unwrap();
        let fis = root.join("configs/fis");
        let config = config
            .replace("duration = 10.0", "duration = 1.0")
            .replace("\"fis/", &format!("\"{}/", fis.display()));
        assert!(config.contains("duration = 1.0"));
        let path = dir.join("run.toml");
        std::fs::write(&path, &config).unwrap();
        let out = run(&[
            "simulate",
            "--config",
            path.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        std::fs::write(dir.join("config.toml"), &config).unwrap();
        dir
    })
}

/// Rows of a CSV log, not counting the header.
fn rows(log: &Path) -> usize {
    std::fs::read_to_string(log).unwrap().lines().count() - 1
}

/// A decoded GIF: size, and each frame's delay and the full RGBA image it shows.
struct Decoded {
    size: (u32, u32),
    frames: Vec<(u16, Vec<u8>)>,
}

/// Decodes a GIF, composing each (partial, partly transparent) frame over the image before.
fn decode(path: &Path) -> Decoded {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let size = (decoder.width() as u32, decoder.height() as u32);
    let (w, h) = (size.0 as usize, size.1 as usize);
    let mut canvas = vec![0u8; 4 * w * h];
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        let (left, top) = (frame.left as usize, frame.top as usize);
        let fw = frame.width as usize;
        assert!(left + fw <= w && top + frame.height as usize <= h);
        for (k, px) in frame.buffer.chunks_exact(4).enumerate() {
            if px[3] != 0 {
                let at = 4 * ((top + k / fw) * w + left + k % fw);
                canvas[at..at + 4].copy_from_slice(px);
            }
        }
        frames.push((frame.delay, canvas.clone()));
    }
    // The first frame covers the whole image.
    assert!(frames.is_empty() || frames[0].1.chunks_exact(4).all(|p| p[3] == 255));
    Decoded { size, frames }
}

/// Writes one decoded frame as a PNG to look at.
fn save_png(decoded: &Decoded, k: usize, path: &Path) {
    let rgb: Vec<u8> = decoded.frames[k]
        .1
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut backend = BitMapBackend::new(path, decoded.size);
    backend.blit_bitmap((0, 0), decoded.size, &rgb).unwrap();
    backend.present().unwrap();
}

fn animate(extra: &[&str], out: &Path) -> Output {
    let log = run_dir().join("trajectory.csv");
    let mut args = vec![
        "animate",
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn frames_play_the_run_in_real_time() {
    let dir = tmp("real_time");
    let gif = dir.join("anim.gif");
    let out = animate(&["--reference", "--title", "alphaGamma, rotational"], &gif);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // dt = 1 ms and 25 fps: every 40th row, 40 ms per frame.
    let n = rows(&run_dir().join("trajectory.csv"));
    assert_eq!(n, 1000);
    let decoded = decode(&gif);
    assert_eq!(decoded.size, (800, 600));
    assert_eq!(decoded.frames.len(), n.div_ceil(40));
    assert!(decoded.frames.iter().all(|(delay, _)| *delay == 4));
    assert!(text(&out.stdout).contains("25 frames of 800x600 px, every 40 rows"));
    // The platform moves: the first and last frames differ.
    assert_ne!(decoded.frames[0].1, decoded.frames[24].1);
    save_png(&decoded, 0, &dir.join("frame_0.png"));
    save_png(&decoded, 24, &dir.join("frame_24.png"));
}

#[test]
fn every_and_fps_set_the_frames_and_their_delay() {
    let dir = tmp("every");
    let gif = dir.join("anim.gif");
    let out = animate(&["--every", "300", "--fps", "10"], &gif);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let decoded = decode(&gif);
    // Rows 0, 300, 600, 900.
    assert_eq!(decoded.frames.len(), 4);
    assert!(decoded.frames.iter().all(|(delay, _)| *delay == 10));
}

#[test]
fn same_log_same_bytes() {
    let dir = tmp("determinism");
    let (a, b) = (dir.join("a.gif"), dir.join("b.gif"));
    for path in [&a, &b] {
        let out = animate(&["--every", "100", "--reference"], path);
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // The ghost is drawn only when asked for.
    let plain = dir.join("plain.gif");
    assert!(animate(&["--every", "100"], &plain).status.success());
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&plain).unwrap());
}

/// Rewrites a log without the named columns.
fn drop_columns(log: &Path, drop: &[&str], out: &Path) {
    let mut reader = csv::Reader::from_path(log).unwrap();
    let headers = reader.headers().unwrap().clone();
    let keep: Vec<usize> = (0..headers.len())
        .filter(|&i| !drop.contains(&&headers[i]))
        .collect();
    assert_eq!(keep.len(), headers.len() - drop.len());
    let mut writer = csv::Writer::from_path(out).unwrap();
    writer
        .write_record(keep.iter().map(|&i| &headers[i]))
        .unwrap();
    for record in reader.records().take(50) {
        let record = record.unwrap();
        writer
            .write_record(keep.iter().map(|&i| &record[i]))
            .unwrap();
    }
    writer.flush().unwrap();
}

#[test]
fn a_log_without_the_needed_columns_is_refused_by_name() {
    let dir = tmp("missing");
    let log = dir.join("trajectory.csv");
    drop_columns(
        &run_dir().join("trajectory.csv"),
        &["q_psi", "tau_3", "ref_z"],
        &log,
    );
    let config = run_dir().join("config.toml");
    let gif = dir.join("anim.gif");
    let args = |reference: bool| {
        let mut a = vec![
            "animate".to_string(),
            "--log".into(),
            log.display().to_string(),
            "--config".into(),
            config.display().to_string(),
            "--out".into(),
            gif.display().to_string(),
        ];
        if reference {
            a.push("--reference".into());
        }
        a
    };
    let out = Command::new(BIN).args(args(false)).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains(&log.display().to_string()), "{err}");
    assert!(err.contains("missing column(s) q_psi, tau_3"), "{err}");
    assert!(!err.contains("ref_z"), "{err}");
    assert!(!gif.exists());
    // The reference columns are needed only for the ghost.
    let out = Command::new(BIN).args(args(true)).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("q_psi, tau_3, ref_z"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn a_malformed_value_is_refused_with_its_line_and_column() {
    let dir = tmp("malformed");
    let log = dir.join("trajectory.csv");
    let original = std::fs::read_to_string(run_dir().join("trajectory.csv")).unwrap();
    let mut lines: Vec<String> = original.lines().take(10).map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header.iter().position(|h| *h == "tau_2").unwrap();
    let mut cells: Vec<String> = lines[4].split(',').map(String::from).collect();
    cells[col] = "NaN".into();
    lines[4] = cells.join(",");
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let config = run_dir().join("config.toml");
    let out = run(&[
        "animate",
        "--log",
        log.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.join("a.gif").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("line 5: column `tau_2` is NaN, not a finite number"),
        "{err}"
    );
}

#[test]
fn the_geometry_comes_from_the_config_beside_the_log() {
    let dir = tmp("no_config");
    let log = dir.join("trajectory.csv");
    std::fs::copy(run_dir().join("trajectory.csv"), &log).unwrap();
    let out = run(&[
        "animate",
        "--log",
        log.to_str().unwrap(),
        "--out",
        dir.join("a.gif").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains(&dir.join("config.toml").display().to_string()),
        "{err}"
    );
    // Bad options are named.
    let out = animate(&["--fps", "0"], &dir.join("b.gif"));
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("fps"), "{}", text(&out.stderr));
}

#[test]
fn legs_take_the_colour_of_the_sign_of_their_force() {
    let log = run_dir().join("trajectory.csv");
    let mut reader = csv::Reader::from_path(&log).unwrap();
    let headers = reader.headers().unwrap().clone();
    let first = reader.records().next().unwrap().unwrap();
    let tau: Vec<f64> = (1..=6)
        .map(|i| {
            let c = headers
                .iter()
                .position(|h| h == format!("tau_{i}"))
                .unwrap();
            first[c].parse().unwrap()
        })
        .collect();
    assert!(tau.iter().all(|&f| f > 0.01), "{tau:?}");
    // On a ±0.01 N scale every leg of the first frame is saturated red.
    let dir = tmp("colours");
    let gif = dir.join("anim.gif");
    let out = animate(&["--every", "500", "--force-range", "0.01"], &gif);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let decoded = decode(&gif);
    let count = |rgb: [u8; 3]| {
        decoded.frames[0]
            .1
            .chunks_exact(4)
            .filter(|p| p[..3] == rgb)
            .count()
    };
    let (red, blue) = (count([178, 18, 38]), count([44, 72, 180]));
    // The colour bar has one band of each (about 18 × 17 px); the legs add thousands of red.
    assert!(red > 3000, "red {red}");
    assert!((100..1000).contains(&blue), "blue {blue}");
}

/// `configs/hardware.toml` stops at 2.288 s (its `PARTIAL` says why): the animation ends on
/// that last row, held 2 s, framed in red and labelled with the reason; no frame before it
/// has the mark.
#[test]
fn a_stopped_run_ends_on_a_marked_frame() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tmp("stopped");
    let out = run(&[
        "simulate",
        "--config",
        root.join("configs/hardware.toml").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success(), "the hardware run stops early");
    assert!(dir.join("PARTIAL").exists());
    let log = dir.join("trajectory.csv");
    let gif = dir.join("animation.gif");
    let out = run(&[
        "animate",
        "--log",
        log.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("stopped: state estimator failed at t = 2.289 s"),
        "{stdout}"
    );
    let decoded = decode(&gif);
    // 2289 rows, every 40th a frame (25 frames/s at 1 ms), and the last row.
    assert_eq!(rows(&log), 2289);
    assert_eq!(decoded.frames.len(), 2288 / 40 + 1 + 1);
    let red = |image: &[u8]| {
        image
            .chunks_exact(4)
            .filter(|p| p[..3] == [204, 0, 0])
            .count()
    };
    let (w, h) = (decoded.size.0 as usize, decoded.size.1 as usize);
    let (delay, last) = decoded.frames.last().unwrap();
    assert_eq!(*delay, 200);
    // The 4-px frame alone is about 4 × 2 × (w + h) red pixels.
    assert!(red(last) >= 7 * (w + h), "{} red pixels", red(last));
    for (delay, image) in &decoded.frames[..decoded.frames.len() - 1] {
        assert_eq!(*delay, 4);
        assert_eq!(red(image), 0);
    }
    save_png(
        &decoded,
        decoded.frames.len() - 1,
        &dir.join("last_frame.png"),
    );
}
