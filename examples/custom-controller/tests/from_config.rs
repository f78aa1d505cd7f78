//! The custom controller is selected by `type = "pd_gravity"` in a config and runs closed loop.

use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_sim::sim::{ControllerSide, PlantSide, run_loop};

const CONFIG: &str = r#"
[simulation]
duration = 4.0
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"

[reference]
type = "paper"

[controller]
type = "pd_gravity"
kp = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
kd = [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
"#;

#[test]
fn pd_gravity_is_built_from_config_and_tracks() {
    // Make sure the crate is linked so its typetag registration is seen.
    let _ = std::any::type_name::<custom_controller::PdGravityConfig>();
    let cfg = RunConfig::from_toml_str(CONFIG, Path::new(".")).expect("config with pd_gravity");
    let mut plant = PlantSide::new(&cfg).unwrap();
    let mut ctrl = ControllerSide::new(&cfg).unwrap();
    let mut last_error = [0.0f64; 6];
    let outcome = run_loop(&mut plant, &mut ctrl, |row| {
        last_error = row.e;
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    assert_eq!(outcome.rows, 4000);
    let worst = last_error.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-3, "PD tracking error after 4 s: {worst}");
}

#[test]
fn bad_gain_names_the_key() {
    let bad = CONFIG.replace("kp = [400.0,", "kp = [-1.0,");
    let err = RunConfig::from_toml_str(&bad, Path::new(".")).unwrap_err();
    assert_eq!(err.path, "controller.kp[0]", "{err}");
}

#[test]
fn unknown_type_lists_the_known_ones() {
    let bad = CONFIG.replace("type = \"pd_gravity\"", "type = \"pid\"");
    let err = RunConfig::from_toml_str(&bad, Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("pd_gravity") && err.contains("sliding_mode"),
        "{err}"
    );
}
