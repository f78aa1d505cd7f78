//! Helpers shared by the tests that run the built binary (identification, calibration) and by
//! the robust-tuning tests (their experiment file).
// Each test file uses its own subset.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The built `stewart` binary.
pub fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// Runs `stewart args…` to completion.
pub fn run(args: &[&str]) -> Output {
    stewart().args(args).output().unwrap()
}

/// The stdout of a run that must succeed.
pub fn ok(out: Output) -> String {
    assert!(
        out.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The stderr of a run that must fail cleanly (no panic).
pub fn fails(out: Output) -> String {
    assert!(
        !out.status.success(),
        "expected a failure, got: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// The numbers of the TOML line `key = [a, b, …]` (or `key = a`, or an inline table
/// `key = { viscous = […], coulomb = […] }`, its values in order) in `text`.
pub fn array(text: &str, key: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key} = ")))
        .unwrap_or_else(|| panic!("no `{key}` in\n{text}"));
    line.split_once('=')
        .unwrap()
        .1
        .replace(['[', ']', '{', '}'], " ")
        .replace("viscous =", "")
        .replace("coulomb =", "")
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect()
}

/// π of `configs/identify/excite.toml`'s body: m, m c, I_P = I_c + m(|c|² I − c cᵀ) (the
/// parallel-axis theorem, computed here independently of the library).
pub fn excite_parameters() -> [f64; 10] {
    let m = 1.8;
    let c = [0.008, -0.005, 0.025];
    let ic = [
        [0.0062, 0.0003, -0.0002],
        [0.0003, 0.0071, 0.0004],
        [-0.0002, 0.0004, 0.0093],
    ];
    let c2: f64 = c.iter().map(|x| x * x).sum();
    let ip = |i: usize, j: usize| ic[i][j] + m * (if i == j { c2 } else { 0.0 } - c[i] * c[j]);
    [
        m,
        m * c[0],
        m * c[1],
        m * c[2],
        ip(0, 0),
        ip(0, 1),
        ip(0, 2),
        ip(1, 1),
        ip(1, 2),
        ip(2, 2),
    ]
}

/// The paper experiment, 0.5 s long, with a chattering weight, SMC and the paper's αΓ, and a
/// `[montecarlo]` of 6 draws over the mass and one inertia element (I_z only below I_x + I_y:
/// the paper's plate is on the triangle-inequality boundary, and every draw must be a body).
pub fn robust_experiment(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper-experiment.toml")).unwrap();
    let cut = text.find("[[controllers]]").unwrap();
    let mut text = text[..cut].replace("duration = 10.0", "duration = 0.5");
    text.push_str(
        r#"
[metrics]
w_du = 0.001

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
scheduler = { type = "fixed" }

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
scheduler = { type = "fuzzy", alpha_table = "paper", gamma_table = "paper" }

[montecarlo]
runs = 6
seed = 11

[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.85
high = 1.15
relative = true

[[montecarlo.vary]]
key = "plant.inertia[2]"
distribution = "uniform"
low = 0.8
high = 1.0
relative = true
"#,
    );
    let path = dir.join("robust.toml");
    std::fs::write(&path, text).unwrap();
    path
}
