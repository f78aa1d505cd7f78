//! Config errors name the key path; unknown types list the known ones.

use std::path::Path;
use stewart_runtime::config::RunConfig;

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

fn error_of(text: &str) -> stewart_runtime::ConfigError {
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
