//! End-to-end tests of `stewart fis eval|show|surface|export`, run as a user types them.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn vectors(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/fuzzy/tests/data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-cli-fis-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_with_stdin(args: &[&str], stdin: &str) -> Output {
    let mut child = stewart()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A command that refuses its arguments exits without reading its input: a broken pipe
    // here is not an error of the test.
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

/// The input columns of a reference vector CSV, and the expected outputs.
fn split_vectors(name: &str, n_inputs: usize) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(vectors(name)).unwrap();
    let mut input = String::new();
    let mut expected = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let cols: Vec<&str> = line.split(',').collect();
        input.push_str(&cols[..n_inputs].join(","));
        input.push('\n');
        if i > 0 {
            expected.push(
                cols[n_inputs..]
                    .iter()
                    .map(|v| v.parse().unwrap())
                    .collect(),
            );
        }
    }
    (input, expected)
}

#[test]
fn eval_reproduces_every_reference_vector() {
    for (name, n_in) in [
        ("paper_gamma", 2),
        ("paper_alpha", 2),
        ("general_mamdani", 2),
        ("general_sugeno", 2),
    ] {
        let (input, expected) = split_vectors(&format!("{name}.csv"), n_in);
        let fis = vectors(&format!("{name}.fis"));
        let out = run_with_stdin(&["fis", "eval", fis.to_str().unwrap()], &input);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let want_header = std::fs::read_to_string(vectors(&format!("{name}.csv"))).unwrap();
        assert_eq!(header, want_header.lines().next().unwrap());
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), expected.len());
        let in_rows: Vec<&str> = input.lines().skip(1).collect();
        for ((row, want), in_row) in rows.iter().zip(&expected).zip(in_rows) {
            let cols: Vec<&str> = row.split(',').collect();
            assert_eq!(
                cols[..n_in].join(","),
                in_row,
                "inputs are repeated verbatim"
            );
            for (c, w) in cols[n_in..].iter().zip(want) {
                let v: f64 = c.parse().unwrap();
                assert!((v - w).abs() < 1e-9, "{name}: {row} expected {w}");
            }
        }
    }
}

#[test]
fn eval_exact_and_points_options_change_the_defuzzifier() {
    let fis = vectors("paper_gamma.fis");
    let f = fis.to_str().unwrap();
    let input = "e,e_dot\n-1,-0.5\n0,0.125\n";
    let get = |args: &[&str]| -> Vec<f64> {
        let out = run_with_stdin(args, input);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let exact = get(&["fis", "eval", f, "--exact"]);
    // Half of the VS triangle on [10, 30]: centroid 10 + 20/3 exactly.
    assert!((exact[0] - (10.0 + 20.0 / 3.0)).abs() < 1e-12);
    let sampled = get(&["fis", "eval", f]);
    let fine = get(&["fis", "eval", f, "--points", "100000"]);
    assert!(
        (sampled[0] - exact[0]).abs() > 1e-3,
        "101 samples differ from exact"
    );
    assert!((fine[0] - exact[0]).abs() < 1e-3, "fine sampling converges");
    assert!(
        !run_with_stdin(&["fis", "eval", f, "--exact", "--points", "5"], input)
            .status
            .success()
    );
}

#[test]
fn eval_reports_bad_rows_and_missing_columns() {
    let fis = vectors("paper_gamma.fis");
    let f = fis.to_str().unwrap();
    let out = run_with_stdin(&["fis", "eval", f], "e,e_dot\n0,0\n0,abc\n");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3") && err.contains("e_dot"), "{err}");
    let out = run_with_stdin(&["fis", "eval", f], "e,edot\n0,0\n");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no column 'e_dot'"));
    let out = run_with_stdin(&["fis", "eval", f], "e,e_dot\n0,NaN\n");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not finite"));
}

#[test]
fn bad_fis_file_names_file_and_line() {
    let d = tmp("bad");
    let p = d.join("bad.fis");
    let text = std::fs::read_to_string(vectors("paper_gamma.fis"))
        .unwrap()
        .replace("'trimf',[-1.5 -1 -0.5]", "'trimf',[-1.5 -1]");
    std::fs::write(&p, text).unwrap();
    let out = stewart()
        .args(["fis", "show", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.fis:18:") && err.contains("needs 3 parameters"),
        "{err}"
    );
}

#[test]
fn show_prints_rules_like_showrule_and_the_table() {
    let out = stewart()
        .args(["fis", "show", vectors("paper_gamma.fis").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("1. If (e is NB) and (e_dot is NB) then (gamma is M) (1)"));
    assert!(text.contains("25. If (e is PB) and (e_dot is PB) then (gamma is M) (1)"));
    assert!(text.contains("3. Z trimf [-0.5 0 0.5]"));
    let row_z = text.lines().find(|l| l.starts_with("Z ")).unwrap();
    assert_eq!(
        row_z.split_whitespace().collect::<Vec<_>>(),
        ["Z", "VB", "B", "S", "B", "VS"]
    );
    let out = stewart()
        .args([
            "fis",
            "show",
            vectors("general_mamdani.fis").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("4. If (u is low) or (v is not zero) then (w is medium)(z is down) (0.5)"),
        "{text}"
    );
    assert!(text.contains("5. If (v is pos) then (w is large)(z is up) (1)"));
}

#[test]
fn export_writes_the_paper_systems_and_they_evaluate_as_the_vectors() {
    let d = tmp("export");
    for (sys, name) in [("gamma", "paper_gamma"), ("alpha", "paper_alpha")] {
        let p = d.join(format!("{sys}.fis"));
        let out = stewart()
            .args([
                "fis",
                "export",
                "--system",
                sys,
                "--out",
                p.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let written = std::fs::read_to_string(&p).unwrap();
        let reference = std::fs::read_to_string(vectors(&format!("{name}.fis"))).unwrap();
        assert_eq!(
            written, reference,
            "{sys}: byte-identical to the reference file"
        );
        let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/fis/{name}.fis"));
        assert_eq!(std::fs::read_to_string(bundled).unwrap(), reference);
    }
    let p = d.join("allm.fis");
    let out = stewart()
        .args([
            "fis",
            "export",
            "--system",
            "gamma",
            "--table",
            "all-m",
            "--out",
            p.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = run_with_stdin(
        &["fis", "eval", p.to_str().unwrap()],
        "e,e_dot\n0.3,-0.8\n-1,1\n",
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for l in text.lines().skip(1) {
        let v: f64 = l.rsplit(',').next().unwrap().parse().unwrap();
        assert!((v - 50.0).abs() < 1e-12, "all-M gives the fixed gain: {l}");
    }
}

#[test]
fn surface_writes_csv_and_png() {
    let d = tmp("surface");
    let out = stewart()
        .args([
            "fis",
            "surface",
            vectors("paper_gamma.fis").to_str().unwrap(),
            "--grid",
            "21",
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The 21x21 grid is the reference grid: the CSV equals the vectors to 1e-9.
    let got = std::fs::read_to_string(d.join("surface_gamma.csv")).unwrap();
    let want = std::fs::read_to_string(vectors("paper_gamma.csv")).unwrap();
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    assert_eq!(g.len(), w.len());
    assert_eq!(g[0], w[0]);
    for (a, b) in g[1..].iter().zip(&w[1..]) {
        let pa: Vec<f64> = a.split(',').map(|v| v.parse().unwrap()).collect();
        let pb: Vec<f64> = b.split(',').map(|v| v.parse().unwrap()).collect();
        for (x, y) in pa.iter().zip(&pb) {
            assert!((x - y).abs() < 1e-9, "{a} vs {b}");
        }
    }
    let png = std::fs::read(d.join("surface_gamma.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 20_000, "a real picture, not an empty canvas");
}

/// paper_gamma.fis with `from` replaced by `to`, written to a fresh folder as `name`.
fn edited_gamma(dir: &str, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(vectors("paper_gamma.fis")).unwrap();
    assert!(text.contains(from));
    let p = tmp(dir).join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

fn assert_no_panic(out: &Output) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    assert!(
        matches!(out.status.code(), Some(0..=2)),
        "exit {:?}: {err}",
        out.status
    );
}

#[test]
fn huge_counts_in_a_fis_file_exit_1_with_the_line() {
    for n in ["1000000000", "18446744073709551615"] {
        let p = edited_gamma("huge", "huge.fis", "NumMFs=5", &format!("NumMFs={n}"));
        let out = stewart()
            .args(["fis", "show", p.to_str().unwrap()])
            .output()
            .unwrap();
        assert_no_panic(&out);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("huge.fis:17: NumMFs={n} exceeds the limit of 100")),
            "{err}"
        );
        assert_eq!(
            err.matches("huge.fis").count(),
            1,
            "the file is named once: {err}"
        );
    }
}

#[test]
fn points_and_grid_out_of_bounds_are_usage_errors() {
    let f = vectors("paper_gamma.fis");
    let f = f.to_str().unwrap();
    for points in ["1000000000", "1", "100001", "18446744073709551616"] {
        let out = run_with_stdin(
            &["fis", "eval", f, "--points", points],
            "e,e_dot
0,0
",
        );
        assert_no_panic(&out);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--points") && err.contains("2..=100000"),
            "{err}"
        );
    }
    let d = tmp("grid");
    for grid in ["100000", "1", "18446744073709551616"] {
        let out = stewart()
            .args([
                "fis",
                "surface",
                f,
                "--grid",
                grid,
                "--out",
                d.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_no_panic(&out);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--grid") && err.contains("2..=1001"), "{err}");
    }
}

#[test]
fn an_overflowing_range_is_refused_not_printed_as_nan() {
    let p = edited_gamma("nan", "wide.fis", "Range=[10 90]", "Range=[-1e308 1e308]");
    let out = run_with_stdin(
        &["fis", "eval", p.to_str().unwrap()],
        "e,e_dot
0,0
",
    );
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("wide.fis:36:") && err.contains("1e12"),
        "{err}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    let d = tmp("nan-surface");
    let out = stewart()
        .args([
            "fis",
            "surface",
            p.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn endless_input_and_bom_files() {
    let out = stewart()
        .args(["fis", "show", "/dev/zero"])
        .output()
        .unwrap();
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/dev/zero: ") && err.contains("64 MiB"),
        "{err}"
    );
    let text = std::fs::read_to_string(vectors("paper_gamma.fis")).unwrap();
    let p = tmp("bom").join("bom.fis");
    std::fs::write(&p, format!("\u{feff}{text}")).unwrap();
    let with_bom = stewart()
        .args(["fis", "show", p.to_str().unwrap()])
        .output()
        .unwrap();
    let without = stewart()
        .args(["fis", "show", vectors("paper_gamma.fis").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        with_bom.status.success(),
        "{}",
        String::from_utf8_lossy(&with_bom.stderr)
    );
    assert_eq!(with_bom.stdout, without.stdout);
}

#[test]
fn a_closed_pipe_does_not_panic() {
    let gamma = vectors("paper_gamma.fis");
    let f = gamma.to_str().unwrap();
    // Many rows for eval, so that its output outgrows the pipe buffer.
    let mut rows = String::from("e,e_dot\n");
    for k in 0..20_000 {
        rows.push_str(&format!("{},{}\n", (k % 21) as f64 / 10.0 - 1.0, 0.25));
    }
    for (args, stdin) in [
        (vec!["fis", "show", f], None),
        (vec!["fis", "eval", f], Some(rows.as_str())),
    ] {
        let mut child = stewart()
            .args(&args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before reading anything.
        drop(child.stdout.take());
        let mut input = child.stdin.take().unwrap();
        if let Some(text) = stdin {
            let _ = input.write_all(text.as_bytes());
        }
        drop(input);
        let out = child.wait_with_output().unwrap();
        assert_no_panic(&out);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("failed printing"), "{args:?}: {err}");
    }
}

/// A `.fis` whose output `Range` was widened from [1 9] to [1 20] without moving its sets is
/// read with a warning, by `stewart fis show` and by a run config that names it; the paper's
/// own files give none.
#[test]
fn a_widened_output_range_is_a_warning_where_the_file_is_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tmp("widened");
    let paper = root.join("configs/fis/paper_alpha.fis");
    let text = std::fs::read_to_string(&paper).unwrap();
    let at = text.find("[Output1]").unwrap();
    let widened = format!(
        "{}{}",
        &text[..at],
        text[at..].replacen("Range=[1 9]", "Range=[1 20]", 1)
    );
    let file = dir.join("wide_alpha.fis");
    std::fs::write(&file, widened).unwrap();
    let warning = "output `alpha` has Range [1, 20], but its membership functions cover only \
                   [1.00, 10.00] of it";
    let out = stewart().args(["fis", "show"]).arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("warning: {}: {warning}", file.display())),
        "{stderr}"
    );
    for fis in std::fs::read_dir(root.join("configs/fis")).unwrap() {
        let fis = fis.unwrap().path();
        let out = stewart().args(["fis", "show"]).arg(&fis).output().unwrap();
        assert!(out.status.success());
        assert!(
            !String::from_utf8_lossy(&out.stderr).contains("warning"),
            "{}: {}",
            fis.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // A run of the paper config with the widened file as its α system warns once, by key.
    let config = std::fs::read_to_string(root.join("configs/paper.toml"))
        .unwrap()
        .replace("duration = 10.0", "duration = 0.05")
        .replace(
            "\"fis/paper_alpha.fis\"",
            &format!("\"{}\"", file.display()),
        )
        .replace(
            "\"fis/",
            &format!("\"{}/", root.join("configs/fis").display()),
        );
    let run = dir.join("run.toml");
    std::fs::write(&run, config).unwrap();
    let out = stewart()
        .args(["simulate", "--config"])
        .arg(&run)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let line = format!(
        "warning: controller.scheduler.alpha_fis: {}: {warning}",
        file.display()
    );
    assert_eq!(stderr.matches(&line).count(), 1, "{stderr}");
}
