//! `[controller.nominal]` with absolute keys and `from` files, and `[plant]` anchors and
//! encoder offsets (SPEC §9): equal models give equal logs, a file round-trips, direct keys
//! win over the file's, and bad keys name their path.

use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_config::controller::{NominalFile, NominalKeys};
use stewart_config::plant::InertiaConfig;
use stewart_sim::sim::{Run, run_loop};

/// A short fixed-gain run of the paper's platform with `plant` and `nominal` lines added.
fn config(plant: &str, nominal: &str) -> String {
    format!(
        r#"
[simulation]
duration = 0.3
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
mass = 1.1324
{plant}

[reference]
type = "paper"

[[disturbance]]
component = "mx"
start = 0.1
end = 0.2
amplitude = 0.05

[controller]
type = "sliding_mode"

[controller.scheduler]
type = "fixed"

[controller.nominal]
{nominal}
"#
    )
}

fn load(text: &str, dir: &Path) -> Result<RunConfig, stewart_config::ConfigError> {
    RunConfig::from_toml_str(text, dir)
}

/// The whole log of a run as CSV bytes.
fn log(cfg: &RunConfig) -> Vec<u8> {
    let mut run = Run::build(cfg).unwrap();
    let columns = run.plant.columns().clone();
    let mut out = Vec::new();
    out.extend(columns.header().join(",").bytes());
    out.push(b'\n');
    let outcome = run_loop(&mut run.plant, &mut run.controller, |row| {
        columns.write_row(row, &mut out).unwrap();
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    out
}

fn err(text: &str, dir: &Path) -> stewart_config::ConfigError {
    load(text, dir).expect_err("the config must be refused")
}

const PLANT_VALUES: &str = "mass = 1.1324\ninertia = [0.0025, 0.0025, 0.005]\ngravity = 9.81\n\
base_radius = 0.2\nplatform_radius = 0.1\nbase_joint_spacing_deg = 20.0\n\
platform_joint_spacing_deg = 100.0\nleg_offsets = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]";

#[test]
fn absolute_keys_equal_to_the_plant_give_the_same_log_as_no_nominal() {
    let dir = tempfile::tempdir().unwrap();
    let plain = log(&load(&config("", ""), dir.path()).unwrap());
    let absolute = log(&load(&config("", PLANT_VALUES), dir.path()).unwrap());
    assert_eq!(plain, absolute);
    // And a different absolute mass changes the log (the keys are used).
    let heavier = log(&load(&config("", "mass = 1.3"), dir.path()).unwrap());
    assert_ne!(plain, heavier);
    // The absolute mass equals the relative scale that gives the same value.
    let scaled = log(&load(&config("", "mass_scale = 2.0"), dir.path()).unwrap());
    let doubled = log(&load(&config("", "mass = 2.2648"), dir.path()).unwrap());
    assert_eq!(scaled, doubled);
}

#[test]
fn explicit_anchors_of_the_paper_layout_match_the_radii() {
    let dir = tempfile::tempdir().unwrap();
    let plant = stewart_kinematics::Geometry::paper();
    let rows = |a: &[stewart_kinematics::Vector3<f64>; 6]| {
        let r: Vec<String> = a
            .iter()
            .map(|v| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z))
            .collect();
        format!("[{}]", r.join(", "))
    };
    let anchors = format!(
        "base_anchors = {}\nplatform_anchors = {}",
        rows(plant.base_anchors()),
        rows(plant.platform_anchors())
    );
    let plain = log(&load(&config("", ""), dir.path()).unwrap());
    assert_eq!(
        plain,
        log(&load(&config(&anchors, ""), dir.path()).unwrap()),
        "[plant] anchors"
    );
    assert_eq!(
        plain,
        log(&load(&config("", &anchors), dir.path()).unwrap()),
        "nominal anchors"
    );
    // A radius next to anchors is refused in both tables.
    let e = err(
        &config(&format!("{anchors}\nbase_radius = 0.2"), ""),
        dir.path(),
    );
    assert_eq!(e.path, "plant.base_radius", "{e}");
    let e = err(
        &config("", &format!("{anchors}\nplatform_radius = 0.1")),
        dir.path(),
    );
    assert_eq!(e.path, "controller.nominal.platform_radius", "{e}");
    // One anchor set alone in [plant] names the missing one.
    let base_only = anchors.lines().next().unwrap();
    let e = err(&config(base_only, ""), dir.path());
    assert_eq!(e.path, "plant.platform_anchors", "{e}");
    // A nominal layout key over a plant built from anchors cannot be completed.
    let e = err(&config(&anchors, "base_radius = 0.21"), dir.path());
    assert_eq!(e.path, "controller.nominal.base_radius", "{e}");
}

#[test]
fn a_nominal_file_round_trips_and_direct_keys_take_precedence() {
    let dir = tempfile::tempdir().unwrap();
    let file = NominalFile {
        keys: NominalKeys {
            mass: Some(1.25),
            com_offset: Some([0.0, 0.0, 0.01]),
            inertia: Some(InertiaConfig::Matrix([
                [0.003, 0.0001, 0.0],
                [0.0001, 0.0028, 0.0],
                [0.0, 0.0, 0.0052],
            ])),
            ..NominalKeys::default()
        },
        friction: None,
    };
    let text = file.to_toml().unwrap();
    assert_eq!(NominalFile::parse(&text).unwrap(), file, "{text}");
    std::fs::write(dir.path().join("id.toml"), &text).unwrap();
    // `from` the file equals the same keys given directly.
    let direct = "mass = 1.25\ncom_offset = [0.0, 0.0, 0.01]\n\
        inertia = [[0.003, 0.0001, 0.0], [0.0001, 0.0028, 0.0], [0.0, 0.0, 0.0052]]";
    let from = log(&load(&config("", "from = \"id.toml\""), dir.path()).unwrap());
    assert_eq!(from, log(&load(&config("", direct), dir.path()).unwrap()));
    // A direct key wins over the file's.
    let over = log(&load(&config("", "from = \"id.toml\"\nmass = 1.4"), dir.path()).unwrap());
    let direct_over = direct.replace("mass = 1.25", "mass = 1.4");
    assert_eq!(
        over,
        log(&load(&config("", &direct_over), dir.path()).unwrap())
    );
    assert_ne!(over, from);
    // Identification's friction (scalars or six values) is accepted.
    let with_friction = format!(
        "{text}\n[nominal.friction]\nviscous = [2.0, 2.0, 2.0, 2.0, 2.0, 2.1]\ncoulomb = 0.3\n"
    );
    let parsed = NominalFile::parse(&with_friction).unwrap();
    assert_eq!(parsed.keys, file.keys);
    assert_eq!(
        parsed.friction.unwrap().coulomb.unwrap().per_leg(),
        [0.3; 6]
    );
}

#[test]
fn bad_nominal_and_plant_keys_name_their_path() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("", "mas = 1.0", "controller.nominal.mas"),
        ("", "mass = -1.0", "controller.nominal.mass"),
        (
            "",
            "com_offset = [0.0, nan, 0.0]",
            "controller.nominal.com_offset[1]",
        ),
        (
            "",
            "inertia = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "controller.nominal.inertia",
        ),
        (
            "",
            "leg_offsets = [0.0, 0.0, inf, 0.0, 0.0, 0.0]",
            "controller.nominal.leg_offsets[2]",
        ),
        ("", "from = \"missing.toml\"", "controller.nominal.from"),
        ("", "from = 3", "controller.nominal.from"),
        ("", "mass_scale = \"x\"", "controller.nominal.mass_scale"),
        (
            "leg_offsets = [0.0, 0.0, 0.0, 0.0, 0.0, nan]",
            "",
            "plant.leg_offsets[5]",
        ),
    ];
    for (plant, nominal, path) in cases {
        let e = err(&config(plant, nominal), dir.path());
        assert_eq!(&e.path, path, "{plant} / {nominal}: {e}");
    }
    // A file with an unknown key names the file and the key.
    std::fs::write(
        dir.path().join("bad.toml"),
        "[nominal]\nmass = 1.0\nmasss = 2.0\n",
    )
    .unwrap();
    let e = err(&config("", "from = \"bad.toml\""), dir.path());
    assert_eq!(e.path, "controller.nominal.from");
    assert!(
        e.message.contains("bad.toml") && e.message.contains("nominal.masss"),
        "{e}"
    );
    std::fs::write(
        dir.path().join("fric.toml"),
        "[nominal]\nfriction = { viscous = -1.0 }\n",
    )
    .unwrap();
    let e = err(&config("", "from = \"fric.toml\""), dir.path());
    assert!(e.message.contains("nominal.friction.viscous"), "{e}");
}
