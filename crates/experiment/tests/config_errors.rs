//! Config errors name the key path; unknown types list the known ones.

use std::path::Path;
use stewart_config::config::RunConfig;

const GOOD: &str = r#"
[simulation]
duration = 0.01
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"

[reference]
type = "paper"

[controller]
type = "sliding_mode"
reaching_law = { type = "linear" }

[controller.scheduler]
type = "fixed"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
"#;

fn error_of(text: &str) -> stewart_config::ConfigError {
    RunConfig::from_toml_str(
        text,
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .as_path(),
    )
    .expect_err("config should be refused")
}

#[test]
fn the_good_config_loads() {
    RunConfig::from_toml_str(GOOD, Path::new(".")).unwrap();
}

#[test]
fn unknown_type_lists_the_known_ones() {
    let err = error_of(&GOOD.replace("type = \"fixed\"", "type = \"adaptive\""));
    let text = err.to_string();
    assert!(text.contains("controller.scheduler"), "{text}");
    assert!(text.contains("fixed") && text.contains("fuzzy"), "{text}");
    let err = error_of(&GOOD.replace("type = \"stewart_platform\"", "type = \"delta\""));
    assert!(err.to_string().contains("stewart_platform"), "{err}");
}

#[test]
fn missing_key_is_named() {
    let err = error_of(&GOOD.replace("dt = 0.001\n", ""));
    assert!(err.path.starts_with("simulation"), "{err}");
    assert!(err.message.contains("dt"), "{err}");
}

#[test]
fn wrong_type_is_named() {
    let err = error_of(&GOOD.replace("duration = 0.01", "duration = \"long\""));
    assert_eq!(err.path, "simulation.duration", "{err}");
}

#[test]
fn negative_dt_is_refused() {
    let err = error_of(&GOOD.replace("dt = 0.001", "dt = -0.001"));
    assert_eq!(err.path, "simulation.dt", "{err}");
}

#[test]
fn unknown_key_is_named() {
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\nmas = 2.0\n"));
    assert!(err.path.starts_with("plant"), "{err}");
    assert!(err.message.contains("mas"), "{err}");
}

#[test]
fn missing_fis_file_names_the_key_and_the_file() {
    let text = GOOD.replace(
        "type = \"fixed\"\nalpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\ngamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]",
        "type = \"fuzzy\"\ngamma_fis = \"fis/nowhere.fis\"",
    );
    let err = error_of(&text);
    assert_eq!(err.path, "controller.scheduler.gamma_fis", "{err}");
    assert!(
        err.message.contains("file not found") && err.message.contains("nowhere.fis"),
        "{err}"
    );
}

#[test]
fn fis_with_wrong_number_of_inputs_is_refused() {
    let text = GOOD.replace(
        "type = \"fixed\"\nalpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\ngamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]",
        "type = \"fuzzy\"\nalpha_fis = \"one_input.fis\"",
    );
    let err = error_of(&text);
    assert_eq!(err.path, "controller.scheduler.alpha_fis", "{err}");
    assert!(err.message.contains("2 inputs"), "{err}");
}

#[test]
fn bad_plant_parameters_are_named() {
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\nmass = -1.0\n"));
    assert_eq!(err.path, "plant.mass", "{err}");
    let err = error_of(&GOOD.replace(
        "[plant]\n",
        "[plant]\nbase_joint_spacing_deg = 100.0\nplatform_joint_spacing_deg = 100.0\n",
    ));
    assert_eq!(err.path, "plant.platform_joint_spacing_deg", "{err}");
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\nbase_joint_spacing_deg = 200.0\n"));
    assert_eq!(err.path, "plant.base_joint_spacing_deg", "{err}");
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\ninertia = [0.0025, -1.0, 0.005]\n"));
    assert_eq!(err.path, "plant.inertia[1]", "{err}");
}

#[test]
fn bad_disturbance_is_named() {
    let err = error_of(&format!(
        "{GOOD}\n[[disturbance]]\ncomponent = \"mx\"\nstart = 3.0\nend = 1.0\namplitude = 1.0\n"
    ));
    assert!(err.path.starts_with("disturbance"), "{err}");
    let err = error_of(&format!(
        "{GOOD}\n[[disturbance]]\ncomponent = \"torque\"\nstart = 1.0\nend = 3.0\namplitude = 1.0\n"
    ));
    assert!(err.path.starts_with("disturbance"), "{err}");
}

#[test]
fn toml_syntax_error_has_a_line() {
    let err = error_of("[simulation\nduration = 1");
    assert!(err.message.contains("line"), "{err}");
}

#[test]
fn errors_inside_typed_tables_name_the_inner_key() {
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\nmass = \"heavy\"\n"));
    assert_eq!(err.path, "plant.mass", "{err}");
    let err = error_of(&GOOD.replace(
        "reaching_law = { type = \"linear\" }",
        "reaching_law = { type = \"bogus\" }",
    ));
    assert!(err.path.starts_with("controller.reaching_law"), "{err}");
    let err = error_of(&GOOD.replace(
        "gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]",
        "gamma = \"high\"",
    ));
    assert_eq!(err.path, "controller.scheduler.gamma", "{err}");
    let err = error_of(&GOOD.replace("type = \"paper\"", "type = \"paper\"\ncenter_z = \"up\""));
    assert_eq!(err.path, "reference.center_z", "{err}");
}

#[test]
fn a_run_shorter_than_one_period_is_refused() {
    let err = error_of(&GOOD.replace("duration = 0.01", "duration = 0.0004"));
    assert_eq!(err.path, "simulation.duration", "{err}");
    let err = error_of(&GOOD.replace("duration = 0.01", "duration = 0.0"));
    assert_eq!(err.path, "simulation.duration", "{err}");
}

#[test]
fn an_infinite_force_limit_is_refused_at_its_key() {
    let err = error_of(&GOOD.replace("[plant]\n", "[plant]\nforce_limit = inf\n"));
    assert_eq!(err.path, "plant.force_limit", "{err}");
}

/// A fresh folder under the system temp folder for one test.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "stewart-config-errors-{name}-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn input_files_are_read_under_a_size_cap() {
    use stewart_config::input::{MAX_INPUT_BYTES, read_text};
    assert_eq!(MAX_INPUT_BYTES, 64 * 1024 * 1024);
    let dir = scratch("cap");
    // Sparse files: no disk is used for the zeros.
    let over = dir.join("over.toml");
    std::fs::File::create(&over)
        .unwrap()
        .set_len(MAX_INPUT_BYTES + 1)
        .unwrap();
    let e = read_text(&over, "config").unwrap_err();
    assert_eq!(e.path, "file");
    assert!(
        e.message.contains("over.toml") && e.message.contains("64 MiB"),
        "{e}"
    );
    let e = RunConfig::load(&over).unwrap_err();
    assert!(e.message.contains("64 MiB"), "{e}");
    let at = dir.join("at.toml");
    std::fs::File::create(&at)
        .unwrap()
        .set_len(MAX_INPUT_BYTES)
        .unwrap();
    assert_eq!(
        read_text(&at, "config").unwrap().len() as u64,
        MAX_INPUT_BYTES
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_endless_stream_is_refused_quickly() {
    let started = std::time::Instant::now();
    let e = RunConfig::load(Path::new("/dev/zero")).unwrap_err();
    assert!(
        e.message.contains("/dev/zero") && e.message.contains("64 MiB"),
        "{e}"
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
    let e = stewart_config::config::load_geometry(Path::new("/dev/zero")).unwrap_err();
    assert!(e.message.contains("64 MiB"), "{e}");
    let e = stewart_experiment::experiment::Experiment::load(Path::new("/dev/zero")).unwrap_err();
    assert!(e.message.contains("experiment file"), "{e}");
    let e = stewart_experiment::tune::TuneSetup::load(Path::new("/dev/zero")).unwrap_err();
    assert!(e.to_string().contains("64 MiB"), "{e}");
}

#[test]
fn a_byte_order_mark_is_dropped_and_bad_bytes_are_named() {
    let dir = scratch("bom");
    let path = dir.join("bom.toml");
    std::fs::write(&path, format!("\u{feff}{GOOD}")).unwrap();
    let cfg = RunConfig::load(&path).unwrap();
    assert_eq!(cfg.simulation.dt, 0.001);
    assert_eq!(
        cfg.hash(),
        RunConfig::from_toml_str(GOOD, &dir).unwrap().hash(),
        "the mark is not part of the config"
    );
    std::fs::write(&path, b"[simulation]\nduration = 1\xff\n").unwrap();
    let e = RunConfig::load(&path).unwrap_err();
    assert!(
        e.message.contains("bom.toml")
            && e.message.contains("UTF-8")
            && e.message.contains("offset 25"),
        "{e}"
    );
    let e = RunConfig::load(&dir.join("missing.toml")).unwrap_err();
    assert!(e.message.contains("missing.toml"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn seconds_become_a_duration_only_within_the_limit() {
    use std::time::Duration;
    use stewart_config::input::{MAX_SECONDS, seconds};
    assert_eq!(seconds(0.0, "k").unwrap(), Duration::ZERO);
    assert_eq!(seconds(1.5, "k").unwrap(), Duration::from_millis(1500));
    assert_eq!(seconds(0.05, "k").unwrap(), Duration::from_secs_f64(0.05));
    assert_eq!(
        seconds(MAX_SECONDS, "k").unwrap(),
        Duration::from_secs(1_000_000_000)
    );
    for bad in [
        f64::NAN,
        f64::INFINITY,
        -1.0,
        -0.0 - 1e-300,
        MAX_SECONDS * (1.0 + f64::EPSILON),
        1e300,
    ] {
        let e = seconds(bad, "runtime.command_timeout").unwrap_err();
        assert_eq!(e.path, "runtime.command_timeout");
        assert!(e.message.contains("1e9"), "{e}");
    }
    let e = seconds(1e300, "x").unwrap_err();
    assert!(e.message.ends_with("got 1e300"), "{e}");
}

#[test]
fn durations_a_duration_cannot_hold_are_refused() {
    let e = error_of(&GOOD.replace(
        "type = \"stewart_platform\"",
        "type = \"stewart_platform\"\n\n[runtime]\ncommand_timeout = 1e300",
    ));
    assert_eq!(e.path, "runtime.command_timeout", "{e}");
    assert!(e.message.contains("1e300"), "{e}");
    // One control period of 1e300 s would be a single step, but not a Duration.
    let e = error_of(
        &GOOD
            .replace("duration = 0.01", "duration = 1e300")
            .replace("dt = 0.001", "dt = 1e300"),
    );
    assert_eq!(e.path, "simulation.dt", "{e}");
    let e = error_of(&GOOD.replace("duration = 0.01", "duration = 2e9"));
    assert_eq!(e.path, "simulation.duration", "{e}");
}

#[test]
fn long_offending_input_is_cut_in_the_message() {
    let long = "x".repeat(1_000_000);
    // A wrong type quotes the value.
    let e = error_of(&GOOD.replace("duration = 0.01", &format!("duration = \"{long}\"")));
    assert_eq!(e.path, "simulation.duration");
    assert!(e.message.len() < 400, "{} bytes", e.message.len());
    assert!(
        e.message.starts_with("invalid type: string \"xxx")
            && e.message.contains('…')
            && e.message.ends_with("\", expected f64"),
        "{e}"
    );
    // A syntax error quotes the line; a long key is in the path.
    let e = error_of(&GOOD.replace("duration = 0.01", &format!("duration = 0.01 {long}")));
    assert!(e.message.contains("line 3"), "{e}");
    assert!(e.message.lines().all(|l| l.chars().count() <= 300), "{e}");
    assert!(e.to_string().len() < 2000, "{} bytes", e.to_string().len());
    let e = error_of(&GOOD.replace("duration = 0.01", &format!("duration = 0.01\n{long} = 1")));
    assert!(
        e.path.chars().count() <= 300 && e.path.contains('…'),
        "{}",
        e.path
    );
    assert!(e.to_string().len() < 1000, "{} bytes", e.to_string().len());
    // Short messages are untouched.
    let e = stewart_config::ConfigError::new("a.b", "must be > 0, got -1");
    assert_eq!(e.to_string(), "a.b: must be > 0, got -1");
}

#[test]
fn bad_payload_is_named() {
    let with = |keys: &str| GOOD.replace("[plant]\n", &format!("[plant]\n{keys}\n"));
    // Not symmetric.
    let err = error_of(&with(
        "inertia = [[0.003, 0.001, 0.0], [0.0, 0.003, 0.0], [0.0, 0.0, 0.005]]",
    ));
    assert_eq!(err.path, "plant.inertia", "{err}");
    assert!(err.message.contains("symmetric"), "{err}");
    // Symmetric with a positive diagonal, but indefinite (eigenvalue 0.003 − 0.004 < 0).
    let err = error_of(&with(
        "inertia = [[0.003, 0.004, 0.0], [0.004, 0.003, 0.0], [0.0, 0.0, 0.005]]",
    ));
    assert_eq!(err.path, "plant.inertia", "{err}");
    assert!(err.message.contains("positive definite"), "{err}");
    // A negative diagonal element of a full matrix is still about the matrix as a whole.
    let err = error_of(&with(
        "inertia = [[0.003, 0.0, 0.0], [0.0, -0.003, 0.0], [0.0, 0.0, 0.005]]",
    ));
    assert_eq!(err.path, "plant.inertia", "{err}");
    let err = error_of(&with("com_offset = [0.0, nan, 0.0]"));
    assert_eq!(err.path, "plant.com_offset[1]", "{err}");
    let err = error_of(&with("com_offset = [0.0, 0.0, inf]"));
    assert_eq!(err.path, "plant.com_offset[2]", "{err}");
    // A malformed matrix names the key.
    let err = error_of(&with("inertia = [[0.003, 0.0], [0.0, 0.003, 0.0]]"));
    assert!(err.path.starts_with("plant"), "{err}");
    assert!(err.to_string().contains("inertia"), "{err}");
    assert!(err.message.contains("3×3 matrix"), "{err}");
}

#[test]
fn payload_keys_build_the_payload_model() {
    let model = |keys: &str| {
        RunConfig::from_toml_str(
            &GOOD.replace("[plant]\n", &format!("[plant]\n{keys}\n")),
            Path::new("."),
        )
        .unwrap()
        .components()
        .unwrap()
        .plant
        .model
    };
    assert_eq!(model("").payload(), None);
    assert_eq!(model("inertia = [0.003, 0.004, 0.005]").payload(), None);
    let p = *model("com_offset = [0.0, 0.01, -0.02]").payload().unwrap();
    assert_eq!(p.com_offset.as_slice(), &[0.0, 0.01, -0.02]);
    assert_eq!(p.inertia.diagonal().as_slice(), &[0.0025, 0.0025, 0.005]);
    let p = *model("inertia = [[0.003, 0.0001, 0.0], [0.0001, 0.003, 0.0], [0.0, 0.0, 0.005]]")
        .payload()
        .unwrap();
    assert_eq!(p.com_offset.as_slice(), &[0.0, 0.0, 0.0]);
    assert_eq!((p.inertia[(0, 1)], p.inertia[(1, 0)]), (0.0001, 0.0001));
}

#[test]
fn the_controllers_model_keeps_the_payload() {
    let text = GOOD.replace(
        "[plant]\n",
        "[plant]\ncom_offset = [0.01, 0.0, -0.01]\ninertia = [[0.003, 0.0002, 0.0], [0.0002, 0.004, 0.0], [0.0, 0.0, 0.005]]\n",
    );
    let plant = RunConfig::from_toml_str(&text, Path::new("."))
        .unwrap()
        .components()
        .unwrap()
        .plant
        .model;
    let exact = stewart_smc::NominalModel::perturbed(&plant, 1.0, 1.0).unwrap();
    assert_eq!(exact.platform().payload(), plant.payload());
    let scaled = stewart_smc::NominalModel::perturbed(&plant, 1.1, 2.0).unwrap();
    let p = scaled.platform().payload().unwrap();
    assert_eq!(p.com_offset, plant.payload().unwrap().com_offset);
    assert_eq!(p.inertia, plant.payload().unwrap().inertia * 2.0);
    assert_eq!(scaled.platform().params().mass, plant.params().mass * 1.1);
}
