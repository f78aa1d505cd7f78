//! The fuzzy scheduler maps a system's inputs by name: a `.fis` that lists `e_dot` before `e`
//! gives the same run as the original, and names it cannot map are refused with the file.

use std::path::{Path, PathBuf};
use stewart_config::config::RunConfig;
use stewart_sim::sim::{Run, run_loop};
use stewart_sim::trajectory::Row;

fn fis_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/fis")
}

/// The paper's α system with its two inputs listed the other way round: the [Input1] and
/// [Input2] sections swapped, and the first two antecedents of every rule with them.
fn swapped_alpha() -> String {
    let text = std::fs::read_to_string(fis_dir().join("paper_alpha.fis")).unwrap();
    let i1 = text.find("[Input1]").unwrap();
    let i2 = text.find("[Input2]").unwrap();
    let o1 = text.find("[Output1]").unwrap();
    let rules = text.find("[Rules]").unwrap();
    let first = text[i1 + "[Input1]".len()..i2].to_string();
    let second = text[i2 + "[Input2]".len()..o1].to_string();
    let mut out = String::new();
    out.push_str(&text[..i1]);
    out.push_str("[Input1]");
    out.push_str(&second);
    out.push_str("[Input2]");
    out.push_str(&first);
    out.push_str(&text[o1..rules]);
    out.push_str("[Rules]\n");
    for line in text[rules + "[Rules]".len()..]
        .lines()
        .filter(|l| !l.trim().is_empty())
    {
        let (ante, rest) = line.split_once(',').unwrap();
        let parts: Vec<&str> = ante.split_whitespace().collect();
        assert_eq!(parts.len(), 2, "{line}");
        out.push_str(&format!("{} {},{rest}\n", parts[1], parts[0]));
    }
    assert!(out.find("Name='e_dot'").unwrap() < out.find("Name='e'").unwrap());
    out
}

fn config(alpha_fis: &Path) -> String {
    format!(
        r#"
[simulation]
duration = 1.5
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"

[reference]
type = "paper"

[[disturbance]]
component = "mx"
start = 0.5
end = 1.2
amplitude = 0.05

[controller]
type = "sliding_mode"

[controller.scheduler]
type = "fuzzy"
alpha_fis = "{}"
"#,
        alpha_fis.display()
    )
}

fn rows(alpha_fis: &Path) -> Vec<Row> {
    let cfg = RunConfig::from_toml_str(&config(alpha_fis), Path::new(".")).unwrap();
    let Run {
        mut plant,
        mut controller,
        ..
    } = Run::build(&cfg).unwrap();
    let mut rows = Vec::new();
    let outcome = run_loop(&mut plant, &mut controller, |r| {
        rows.push(*r);
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    rows
}

#[test]
fn swapped_inputs_give_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let swapped = dir.path().join("swapped_alpha.fis");
    std::fs::write(&swapped, swapped_alpha()).unwrap();
    let a = rows(&fis_dir().join("paper_alpha.fis"));
    let b = rows(&swapped);
    assert_eq!(a.len(), 1500);
    assert!(a == b, "the swapped system gives another run");
    // And α really varies, so a mix-up of e and ė would have shown.
    let alpha_x: Vec<f64> = a.iter().map(|r| r.diagnostics[6]).collect();
    assert!(alpha_x.iter().any(|&v| v != alpha_x[0]));
}

#[test]
fn the_swap_without_the_names_changes_the_run() {
    // The same swapped file with its input names swapped back: now the names say e, e_dot in
    // file order, so the inputs really are exchanged and the run differs.
    let dir = tempfile::tempdir().unwrap();
    let text = swapped_alpha()
        .replace("Name='e_dot'", "Name='TMP'")
        .replace("Name='e'", "Name='e_dot'")
        .replace("Name='TMP'", "Name='e'");
    let path = dir.path().join("mixed.fis");
    std::fs::write(&path, text).unwrap();
    assert!(rows(&fis_dir().join("paper_alpha.fis")) != rows(&path));
}

#[test]
fn inputs_it_cannot_map_are_refused_with_the_file_and_the_names() {
    let dir = tempfile::tempdir().unwrap();
    let original = std::fs::read_to_string(fis_dir().join("paper_alpha.fis")).unwrap();
    for (file, text, names) in [
        (
            "duplicate.fis",
            original.replace("Name='e_dot'", "Name='e'"),
            "both named `e`, `e`",
        ),
        (
            "unknown.fis",
            original.replace("Name='e_dot'", "Name='velocity'"),
            "`e`, `velocity`",
        ),
    ] {
        let path = dir.path().join(file);
        std::fs::write(&path, text).unwrap();
        let err = RunConfig::from_toml_str(&config(&path), Path::new(".")).unwrap_err();
        assert_eq!(err.path, "controller.scheduler.alpha_fis", "{err}");
        assert!(err.message.contains(file), "{err}");
        assert!(err.message.contains(names), "{err}");
    }
}

#[test]
fn a_range_other_than_the_normalised_one_is_warned_about() {
    let fis = stewart_fuzzy::Fis::from_fis_str(
        &std::fs::read_to_string(fis_dir().join("paper_alpha.fis"))
            .unwrap()
            .replacen("Range=[-1 1]", "Range=[-3 3]", 1),
    )
    .unwrap();
    let warnings = stewart_smc::gain_input_warnings(&fis);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("`e`") && warnings[0].contains("[-3, 3]"));
    let paper = stewart_fuzzy::paper::alpha_system(
        stewart_fuzzy::paper::ALPHA_RANGE,
        &stewart_fuzzy::paper::ALPHA_TABLE,
    )
    .unwrap();
    assert!(stewart_smc::gain_input_warnings(&paper).is_empty());
}
