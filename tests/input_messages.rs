//! The messages of bad config input, end to end: `stewart simulate` on a config with one
//! defect must exit 1 with one `error:` line that names the key path (and the file, for a
//! value read through `[controller.nominal] from`), what is wrong and what is valid.

use std::path::Path;
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_stewart");

/// The paper's platform under the paper's reference with fixed gains; `plant` lines go into
/// `[plant]`, `reference` replaces the `[reference]` table's body, `tables` follow.
fn config(plant: &str, reference: &str, tables: &str) -> String {
    let plant = if plant.contains("_anchors") {
        plant.to_string()
    } else {
        format!(
            "base_radius = 0.20\nplatform_radius = 0.10\nbase_joint_spacing_deg = 20.0\n\
             platform_joint_spacing_deg = 100.0\n{plant}"
        )
    };
    format!(
        r#"
[simulation]
duration = 0.01
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
mass = 1.1324
gravity = 9.81
force_limit = 100.0
{plant}

[reference]
{reference}

[controller]
type = "sliding_mode"

[controller.scheduler]
type = "fixed"

{tables}
"#
    )
}

const PAPER_INERTIA: &str = "inertia = [0.0025, 0.0025, 0.005]";
const PAPER_REFERENCE: &str = "type = \"paper\"";

/// Runs `stewart simulate` on `text` written to `dir/run.toml` (with `files` beside it).
fn simulate(dir: &Path, text: &str, files: &[(&str, &str)]) -> Output {
    for (name, body) in files {
        std::fs::write(dir.join(name), body).unwrap();
    }
    let cfg = dir.join("run.toml");
    std::fs::write(&cfg, text).unwrap();
    Command::new(BIN)
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("out"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .expect("the stewart binary runs")
}

/// The one `error:` line of a run that must fail with exit code 1.
fn error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    lines[0].to_string()
}

/// Fails `text` and returns its message after "error: config …run.toml: ".
fn refused(text: &str, files: &[(&str, &str)]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let line = error_line(&simulate(dir.path(), text, files));
    let (_, message) = line
        .split_once("run.toml: ")
        .unwrap_or_else(|| panic!("no config file named in {line}"));
    message.to_string()
}

fn accepted(text: &str, files: &[(&str, &str)]) {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), text, files);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn assert_has(message: &str, needles: &[&str]) {
    for n in needles {
        assert!(message.contains(n), "`{n}` missing in: {message}");
    }
}

#[test]
fn an_unknown_nominal_key_lists_every_accepted_key() {
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            "[controller.nominal]\nmass_scale = 1.1\nbogus = 1\n",
        ),
        &[],
    );
    assert!(m.starts_with("controller.nominal.bogus: "), "{m}");
    assert_has(
        &m,
        &[
            "from",
            "mass_scale",
            "inertia_scale",
            "mass",
            "inertia",
            "com_offset",
            "gravity",
            "base_radius",
            "platform_radius",
            "base_joint_spacing_deg",
            "platform_joint_spacing_deg",
            "base_anchors",
            "platform_anchors",
            "leg_offsets",
        ],
    );
    // Inside a nominal file, `friction` is valid and the config's own keys are not.
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            "[controller.nominal]\nfrom = \"model.toml\"\n",
        ),
        &[("model.toml", "[nominal]\nmass = 1.2\nmass_scale = 2.0\n")],
    );
    assert!(m.starts_with("controller.nominal.from: "), "{m}");
    assert_has(&m, &["mass_scale", "friction", "leg_offsets", "inertia"]);
}

#[test]
fn a_sensor_without_type_says_the_type_is_missing() {
    let m = refused(
        &config(PAPER_INERTIA, PAPER_REFERENCE, "[sensor]\nseed = 1\n"),
        &[],
    );
    assert!(m.starts_with("sensor.type: missing"), "{m}");
    assert_has(&m, &["ideal | noisy_state | leg_encoders", "seed"]);
    // A key of another type than the one given names that type's keys and the key's types.
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            "[sensor]\ntype = \"noisy_state\"\nresolution = 1e-6\n",
        ),
        &[],
    );
    assert!(m.starts_with("sensor.resolution: "), "{m}");
    assert_has(&m, &["q_noise_std", "leg_encoders"]);
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            "[sensor]\ntype = \"ideal\"\nseed = 3\n",
        ),
        &[],
    );
    assert!(m.starts_with("sensor.seed: "), "{m}");
    assert_has(&m, &["none besides type", "noisy_state | leg_encoders"]);
}

/// Rows `[[x, y, z], …]` of six points.
fn rows(points: &[[f64; 3]; 6]) -> String {
    let r: Vec<String> = points
        .iter()
        .map(|p| format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2]))
        .collect();
    format!("[{}]", r.join(", "))
}

/// A semi-regular hexagon of SPEC §2: radius, spacing between the joints of a pair, degrees.
fn hexagon(radius: f64, spacing_deg: f64) -> [[f64; 3]; 6] {
    std::array::from_fn(|i| {
        let pair = (i / 2) as f64 * 120f64.to_radians();
        let side = if i % 2 == 0 { -0.5 } else { 0.5 };
        let a = pair + side * spacing_deg.to_radians();
        [radius * a.cos(), radius * a.sin(), 0.0]
    })
}

#[test]
fn a_singular_architecture_names_the_anchor_set_that_makes_it() {
    let platform = hexagon(0.1, 100.0);
    let anchors = |base: &[[f64; 3]; 6], platform: &[[f64; 3]; 6]| {
        format!(
            "{PAPER_INERTIA}\nbase_anchors = {}\nplatform_anchors = {}",
            rows(base),
            rows(platform)
        )
    };
    // Every base anchor at one point: the base alone is singular.
    let m = refused(
        &config(
            &anchors(&[[0.0, 0.0, 0.0]; 6], &platform),
            PAPER_REFERENCE,
            "",
        ),
        &[],
    );
    assert!(m.starts_with("plant.base_anchors: "), "{m}");
    assert_has(&m, &["base anchors lie on one line"]);
    // Base anchors on a line off the origin.
    let line: [[f64; 3]; 6] = std::array::from_fn(|i| [0.2 - 0.08 * i as f64, 0.05, 0.0]);
    let m = refused(
        &config(&anchors(&line, &platform), PAPER_REFERENCE, ""),
        &[],
    );
    assert!(m.starts_with("plant.base_anchors: "), "{m}");
    // Two similar hexagons (θA = θB): neither set alone, so both are named.
    let m = refused(
        &config(
            &anchors(&hexagon(0.2, 40.0), &hexagon(0.1, 40.0)),
            PAPER_REFERENCE,
            "",
        ),
        &[],
    );
    assert!(
        m.starts_with(
            "plant: base_anchors and platform_anchors together: architecture singularity"
        ),
        "{m}"
    );
    // The controller's model with one set over the plant's: the set given is named.
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            &format!(
                "[controller.nominal]\nplatform_anchors = {}\n",
                rows(&hexagon(0.1, 20.0))
            ),
        ),
        &[],
    );
    assert!(
        m.starts_with("controller.nominal.platform_anchors: with the plant's base_anchors: "),
        "{m}"
    );
    // The paper's layout as anchors still loads.
    accepted(
        &config(
            &anchors(&hexagon(0.2, 20.0), &hexagon(0.1, 100.0)),
            PAPER_REFERENCE,
            "",
        ),
        &[],
    );
}

#[test]
fn a_bad_value_in_a_nominal_file_names_the_file_and_its_key() {
    let from = "[controller.nominal]\nfrom = \"model.toml\"\n";
    let m = refused(
        &config(PAPER_INERTIA, PAPER_REFERENCE, from),
        &[("model.toml", "[nominal]\nmass = -1.0\n")],
    );
    assert!(
        m.starts_with("controller.nominal.from: nominal.mass in model.toml: "),
        "{m}"
    );
    assert_has(&m, &["-1"]);
    let m = refused(
        &config(PAPER_INERTIA, PAPER_REFERENCE, from),
        &[(
            "model.toml",
            "[nominal]\ncom_offset = [0.0, 0.0, 0.0]\nleg_offsets = [0.0, 0.0, inf, 0.0, 0.0, 0.0]\n",
        )],
    );
    assert!(
        m.starts_with("controller.nominal.from: nominal.leg_offsets[2] in model.toml: "),
        "{m}"
    );
    // The same value given directly is reported at its own key, and a direct key over the
    // file's bad value hides it.
    let m = refused(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            &format!("{from}mass = -2.0\n"),
        ),
        &[("model.toml", "[nominal]\ninertia = [0.003, 0.003, 0.005]\n")],
    );
    assert!(m.starts_with("controller.nominal.mass: "), "{m}");
    accepted(
        &config(
            PAPER_INERTIA,
            PAPER_REFERENCE,
            &format!("{from}mass = 1.2\n"),
        ),
        &[("model.toml", "[nominal]\nmass = -1.0\n")],
    );
}

fn multisine(frequencies: &str) -> String {
    format!(
        "type = \"multisine\"\ncenter = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]\n\
         amplitude = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001]\nfrequencies = {frequencies}"
    )
}

#[test]
fn a_multisine_frequency_at_or_above_nyquist_is_refused() {
    for (frequencies, index, value) in [("[0.5, 600.0]", 1, "600"), ("[500.0]", 0, "500")] {
        let m = refused(&config(PAPER_INERTIA, &multisine(frequencies), ""), &[]);
        assert!(
            m.starts_with(&format!("reference.frequencies[{index}]: {value} Hz")),
            "{m}"
        );
        assert_has(&m, &["Nyquist", "500 Hz", "dt = 0.001"]);
    }
    accepted(&config(PAPER_INERTIA, &multisine("[0.5, 499.0]"), ""), &[]);
}

/// Every shipped run config, experiment and nominal file still loads.
#[test]
fn the_shipped_configs_still_load() {
    use stewart_config::config::RunConfig;
    use stewart_config::controller::NominalFile;
    use stewart_experiment::experiment::Experiment;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for dir in ["configs", "configs/identify", "examples/python-controller"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let loaded = if text.contains("\n[nominal]") || text.starts_with("[nominal]") {
                NominalFile::read(&path).map(drop)
            } else {
                RunConfig::load(&path)
                    .map(drop)
                    .or_else(|run| Experiment::load(&path).map(drop).map_err(|e| (run, e)))
                    .map_err(|(run, e)| {
                        stewart_config::ConfigError::new("file", format!("{run} / {e}"))
                    })
            };
            assert!(loaded.is_ok(), "{}: {loaded:?}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 12, "{checked} files");
}
