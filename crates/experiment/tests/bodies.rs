//! Physical bodies in configs (SPEC §13): every inertia checked at load, a payload combined
//! with the platform's body (against point masses with the same second moments, summed
//! without the parallel-axis theorem), the Monte Carlo keys of a payload, the nominal
//! payload, geometry from a file, and the old realistic study's draws that were no body.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use stewart_config::config::RunConfig;
use stewart_config::controller::BuildContext;
use stewart_config::controller::NominalConfig;
use stewart_experiment::experiment::Experiment;

const RUN: &str = r#"
[simulation]
duration = 0.01
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
PLANT

[reference]
type = "paper"

[controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
scheduler = { type = "fixed" }
CONTROLLER
"#;

fn text(plant: &str, controller: &str) -> String {
    RUN.replace("PLANT", plant)
        .replace("CONTROLLER", controller)
}

fn load_in(
    plant: &str,
    controller: &str,
    dir: &Path,
) -> Result<RunConfig, stewart_config::ConfigError> {
    RunConfig::from_toml_str(&text(plant, controller), dir)
}

fn load(plant: &str) -> Result<RunConfig, stewart_config::ConfigError> {
    load_in(plant, "", Path::new("."))
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// Point masses (mass, position in the platform frame).
type Cloud = Vec<(f64, Vector3<f64>)>;

/// Six point masses about `com` with the principal moments (Ix, Iy, Iz): m/6 at ±s along each
/// axis, s² = 3σ/m with σ_x = (Iy + Iz − Ix)/2 the second moment along x.
fn principal_cloud(mass: f64, moments: [f64; 3], com: Vector3<f64>) -> Cloud {
    let total: f64 = moments.iter().sum();
    let mut cloud = Vec::new();
    for axis in 0..3 {
        let sigma = total / 2.0 - moments[axis];
        let s = (3.0 * sigma / mass).sqrt();
        for sign in [-1.0, 1.0] {
            let mut p = com;
            p[axis] += sign * s;
            cloud.push((mass / 6.0, p));
        }
    }
    cloud
}

/// A uniform box as 8 point masses at the 2-point Gauss nodes ±e/(2√3) of each edge: exact
/// for every second moment.
fn box_cloud(mass: f64, edges: [f64; 3], com: Vector3<f64>) -> Cloud {
    (0..8)
        .map(|i| {
            let node = |k: usize| {
                let sign = if (i >> k) & 1 == 0 { -1.0 } else { 1.0 };
                sign * edges[k] / (2.0 * 3f64.sqrt())
            };
            (mass / 8.0, com + Vector3::new(node(0), node(1), node(2)))
        })
        .collect()
}

/// A uniform cylinder (axis z) as a ring of 5 points at radius r/√2 (the disc's mean x² is
/// r²/4) at the two Gauss nodes ±h/(2√3).
fn cylinder_cloud(mass: f64, radius: f64, height: f64, com: Vector3<f64>) -> Cloud {
    let mut cloud = Vec::new();
    for k in 0..5 {
        let angle = 2.0 * std::f64::consts::PI * k as f64 / 5.0 + 0.7;
        for z in [-1.0, 1.0] {
            let p = Vector3::new(
                radius / 2f64.sqrt() * angle.cos(),
                radius / 2f64.sqrt() * angle.sin(),
                z * height / (2.0 * 3f64.sqrt()),
            );
            cloud.push((mass / 10.0, com + p));
        }
    }
    cloud
}

/// Mass, centre of mass and inertia about it, point by point: Σ m(|r|²1 − r rᵀ).
fn cloud_body(cloud: &Cloud) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = cloud.iter().map(|(m, _)| m).sum();
    let com = cloud.iter().map(|(m, p)| p * *m).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for (m, p) in cloud {
        let r = p - com;
        inertia += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *m;
    }
    (mass, com, inertia)
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The plant's combined body: mass, centre of mass, inertia about it.
fn model_body(cfg: &RunConfig) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let model = cfg.components().unwrap().plant.model;
    let p = model.payload().expect("a payload body");
    (model.params().mass, p.com_offset, p.inertia)
}

fn assert_body_close(a: (f64, Vector3<f64>, Matrix3<f64>), b: (f64, Vector3<f64>, Matrix3<f64>)) {
    let scale = b.2.amax();
    assert!((a.0 - b.0).abs() <= 1e-12 * b.0, "mass {} vs {}", a.0, b.0);
    assert!((a.1 - b.1).amax() <= 1e-12, "com {} vs {}", a.1, b.1);
    assert!(
        (a.2 - b.2).amax() <= 1e-10 * scale,
        "inertia {} vs {}",
        a.2,
        b.2
    );
}

/// Principal moments that make a body: Iz between |Ix − Iy| and Ix + Iy.
fn moments() -> impl Strategy<Value = [f64; 3]> {
    (1e-3..1e-2f64, 1e-3..1e-2f64, 0.05..0.95f64).prop_map(|(x, y, f)| {
        let lo = (x - y).abs();
        [x, y, lo + f * (x + y - lo)]
    })
}

fn com(range: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-range..range)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A box or cylinder payload on a platform body with its own centre of mass: the plant's
    /// body is the point clouds' sum.
    #[test]
    fn the_composed_body_is_the_sum_of_its_parts(
        m1 in 0.5..3.0f64, i1 in moments(), c1 in com(0.02),
        m2 in 0.1..3.0f64, c2 in com(0.05),
        edges in prop::array::uniform3(0.01..0.3f64),
        cylinder in any::<bool>(),
    ) {
        let (shape, cloud) = if cylinder {
            let (r, h) = (edges[0], edges[1]);
            (
                format!("cylinder = {{ radius = {r:?}, height = {h:?} }}"),
                cylinder_cloud(m2, r, h, Vector3::from(c2)),
            )
        } else {
            (format!("box = {}", list(&edges)), box_cloud(m2, edges, Vector3::from(c2)))
        };
        let plant = format!(
            "mass = {m1:?}\ninertia = {}\ncom_offset = {}\n[plant.payload]\nmass = {m2:?}\ncom_offset = {}\n{shape}\n",
            list(&i1), list(&c1), list(&c2)
        );
        let cfg = load(&plant).unwrap();
        let mut all = principal_cloud(m1, i1, Vector3::from(c1));
        all.extend(cloud);
        assert_body_close(model_body(&cfg), cloud_body(&all));
    }
}

#[test]
fn a_payload_given_by_its_inertia_adds_like_a_shape() {
    // A payload of principal moments about its own centre of mass, on the paper's plate.
    let cfg = load(
        "[plant.payload]\nmass = 0.4\ncom_offset = [0.01, 0.0, 0.03]\ninertia = [0.001, 0.0015, 0.002]\n",
    )
    .unwrap();
    let mut all = principal_cloud(1.1324, [0.0025, 0.0025, 0.005], Vector3::zeros());
    all.extend(principal_cloud(
        0.4,
        [0.001, 0.0015, 0.002],
        Vector3::new(0.01, 0.0, 0.03),
    ));
    assert_body_close(model_body(&cfg), cloud_body(&all));
}

#[test]
fn the_paper_plate_passes_and_a_non_body_is_refused_with_its_values() {
    let plate = load("inertia = [0.0025, 0.0025, 0.005]").unwrap();
    let model = plate.components().unwrap().plant.model;
    assert_eq!(
        model.payload(),
        None,
        "the paper's plate keeps the SPEC §2 body"
    );
    // The bundled paper experiment loads too.
    Experiment::paper();
    let e = load("inertia = [0.0025, 0.0025, 0.0058]").unwrap_err();
    assert_eq!(e.path, "plant.inertia");
    assert_eq!(
        e.message,
        "inertia [0.0025, 0.0025, 0.0058] is not a body: I_z = 0.0058 > I_x + I_y = 0.005"
    );
    let e =
        load("inertia = [[0.002, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.005]]").unwrap_err();
    assert_eq!(e.path, "plant.inertia");
    assert!(e.message.contains("is not a body"), "{e}");
    // The payload's own inertia is checked, at its key.
    let e = load("[plant.payload]\nmass = 1.0\ninertia = [0.001, 0.001, 0.003]\n").unwrap_err();
    assert_eq!(e.path, "plant.payload.inertia");
    assert!(e.message.contains("I_z = 0.003 > I_x + I_y = 0.002"), "{e}");
    // So is the controller's nominal one.
    let e = load_in(
        "",
        "[controller.nominal]\ninertia = [0.004, 0.001, 0.002]\n",
        Path::new("."),
    )
    .unwrap_err();
    assert_eq!(e.path, "controller.nominal.inertia");
    assert!(e.message.contains("I_x = 0.004 > I_y + I_z = 0.003"), "{e}");
}

#[test]
fn a_nominal_files_inertia_is_checked_and_located_in_the_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("model.toml"),
        "[nominal]\nmass = 1.2\ninertia = [0.001, 0.001, 0.0025]\n",
    )
    .unwrap();
    let e = load_in(
        "",
        "[controller.nominal]\nfrom = \"model.toml\"\n",
        dir.path(),
    )
    .unwrap_err();
    assert_eq!(e.path, "controller.nominal.from");
    assert_eq!(
        e.message,
        "nominal.inertia in model.toml: inertia [0.001, 0.001, 0.0025] is not a body: I_z = 0.0025 > I_x + I_y = 0.002"
    );
}

#[test]
fn bad_payload_and_stroke_keys_are_named_with_the_valid_choices() {
    let e = load("[plant.payload]\nmass = 1.0\n").unwrap_err();
    assert_eq!(e.path, "plant.payload");
    assert!(
        e.message.contains("`inertia`")
            && e.message.contains("`box = [a, b, c]`")
            && e.message.contains("`cylinder = { radius, height }`"),
        "{e}"
    );
    let e = load("[plant.payload]\nmass = 1.0\nbox = [0.1, 0.1, 0.1]\ninertia = [1.0, 1.0, 1.0]\n")
        .unwrap_err();
    assert_eq!(e.path, "plant.payload.box");
    let e = load("[plant.payload]\nmass = -1.0\nbox = [0.1, 0.1, 0.1]\n").unwrap_err();
    assert_eq!(e.path, "plant.payload.mass");
    let e = load("[plant.payload]\nmass = 1.0\ncylinder = { radius = 0.0, height = 0.1 }\n")
        .unwrap_err();
    assert_eq!(e.path, "plant.payload.cylinder.radius");
    let e = load("[plant.payload]\nmass = 1.0\nsphere = 0.1\n").unwrap_err();
    assert!(e.path.starts_with("plant.payload"), "{e}");
    assert!(
        e.message.contains("sphere") && e.message.contains("cylinder"),
        "{e}"
    );
    let e = load("[plant.stroke]\nmin = 0.15\nmax = 0.45\nstop = \"bounce\"\n").unwrap_err();
    assert_eq!(e.path, "plant.stroke.stop");
    assert!(
        e.message.contains("fail") && e.message.contains("spring"),
        "{e}"
    );
    let e = load("[plant.stroke]\nmin = 0.15\nmax = 0.45\nstop = \"spring\"\n").unwrap_err();
    assert_eq!(e.path, "plant.stroke.stiffness");
    let e = load("[plant.stroke]\nmin = 0.15\nmax = 0.45\nstiffness = 1e4\n").unwrap_err();
    assert_eq!(e.path, "plant.stroke.stiffness");
    assert!(e.message.contains("only to stop = \"spring\""), "{e}");
    let e = load("[plant.stroke]\nmin = 0.45\nmax = 0.15\n").unwrap_err();
    assert_eq!(e.path, "plant.stroke.max");
    let e = load("[plant.stroke]\nmin = 0.15\nmax = 0.45\nstop = \"spring\"\nstiffness = 1e4\ndamping = -1.0\n")
        .unwrap_err();
    assert_eq!(e.path, "plant.stroke.damping");
    // A run that starts with a leg outside its stroke is refused at load.
    let cfg = load("[plant.stroke]\nmin = 0.15\nmax = 0.2\n").unwrap();
    let e = stewart_sim::sim::Run::build(&cfg)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with("simulation.initial_pose: leg 1 is ")
            && e.ends_with("m long there, outside plant.stroke [0.15, 0.2] m"),
        "{e}"
    );
}

#[test]
fn bad_safety_and_sensor_keys_are_named() {
    let safety = |keys: &str| {
        load_in(
            "",
            &format!("[controller.safety]\n{keys}\n"),
            Path::new("."),
        )
    };
    let e = safety("workspace_min = [-0.1, -0.1, 0.15, -0.3, -0.3, -0.5]").unwrap_err();
    assert_eq!(e.path, "controller.safety");
    assert!(e.message.contains("workspace_max"), "{e}");
    let e = safety(
        "workspace_min = [-0.1, -0.1, 0.15, -0.3, -0.3, -0.5]\nworkspace_max = [0.1, 0.1, 0.15, 0.3, 0.3, 0.5]",
    )
    .unwrap_err();
    assert_eq!(e.path, "controller.safety.workspace_max[2]");
    let e = safety(
        "workspace_min = [-0.1, -0.1, 0.3, -0.3, -0.3, -0.5]\nworkspace_max = [0.1, 0.1, 0.4, 0.3, 0.3, 0.5]",
    )
    .unwrap_err();
    assert_eq!(e.path, "controller.safety.workspace_min[2]");
    assert_eq!(
        e.message,
        "the initial pose has z = 0.25 m, outside [0.3, 0.4] m"
    );
    let e = safety("workspace_min = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nworkspace_max = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\ntilt = 0.1")
        .unwrap_err();
    assert!(e.path.starts_with("controller.safety"), "{e}");
    assert!(e.message.contains("workspace_min"), "{e}");
    let encoders = |keys: &str| {
        RunConfig::from_toml_str(
            &format!(
                "{}\n[sensor]\ntype = \"leg_encoders\"\n{keys}\n",
                text("", "")
            ),
            Path::new("."),
        )
    };
    let e = encoders("accept_residual = \"tight\"").unwrap_err();
    assert_eq!(e.path, "sensor.accept_residual");
    assert!(e.message.contains("\"sensor\""), "{e}");
    let e = encoders("accept_residual = -1e-6").unwrap_err();
    assert_eq!(e.path, "sensor.accept_residual");
    let cfg =
        encoders("resolution = 2e-6\nnoise_std = 1e-6\naccept_residual = \"sensor\"").unwrap();
    let bound = 6f64.sqrt() * 2e-6 / 2.0 + 7.1 * 1e-6;
    assert_eq!(cfg.sensor.accept_residual().unwrap(), bound);
    assert_eq!(
        encoders("accept_residual = 3e-6")
            .unwrap()
            .sensor
            .accept_residual()
            .unwrap(),
        3e-6
    );
    assert_eq!(encoders("").unwrap().sensor.accept_residual().unwrap(), 0.0);
}

/// The controller's rigid-body model of a `[controller.nominal]` table over the plant of `cfg`.
fn nominal_platform(
    cfg: &RunConfig,
    nominal: &str,
    dir: &Path,
) -> stewart_dynamics::StewartPlatform {
    let parts = cfg.components().unwrap();
    let ctx = BuildContext {
        base_dir: dir,
        plant: &parts.plant.model,
        body: &parts.plant.body,
        leg_offsets: parts.plant.hardware.leg_offsets,
        dt: 0.001,
    };
    let table: toml::Table = nominal.parse().unwrap();
    let nominal: NominalConfig = toml::Value::Table(table).try_into().unwrap();
    nominal.platform(&ctx).unwrap()
}

#[test]
fn the_nominal_payload_is_the_plants_unless_given_or_identified() {
    let plant =
        "[plant.payload]\nmass = 0.5\ncom_offset = [0.0, 0.0, 0.04]\nbox = [0.1, 0.08, 0.06]\n";
    let cfg = load(plant).unwrap();
    let model = cfg.components().unwrap().plant.model;
    // Absent, the nominal payload is the plant's.
    let same = nominal_platform(&cfg, "", Path::new("."));
    assert_eq!(same.payload(), model.payload());
    assert_eq!(same.params().mass, model.params().mass);
    // A nominal mass of the platform's own body keeps the plant's payload on top.
    let lighter = nominal_platform(&cfg, "mass = 1.0", Path::new("."));
    assert_eq!(lighter.params().mass, 1.0 + 0.5);
    // A nominal payload replaces the plant's.
    let other = nominal_platform(
        &cfg,
        "payload = { mass = 0.25, com_offset = [0.0, 0.0, 0.04], box = [0.1, 0.08, 0.06] }",
        Path::new("."),
    );
    assert_eq!(other.params().mass, 1.1324 + 0.25);
    // An identified model is of the whole body: the plant's payload is not added again.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("model.toml"),
        "[nominal]\nmass = 1.6324\ncom_offset = [0.0, 0.0, 0.012]\ninertia = [0.0035, 0.0035, 0.0055]\n",
    )
    .unwrap();
    let identified = nominal_platform(&cfg, "from = \"model.toml\"", dir.path());
    assert_eq!(identified.params().mass, 1.6324);
    let p = identified.payload().unwrap();
    assert_eq!(p.com_offset, Vector3::new(0.0, 0.0, 0.012));
    assert_eq!(p.inertia.diagonal(), Vector3::new(0.0035, 0.0035, 0.0055));
}

/// The paper's anchors, each moved by a few tenths of a millimetre, as calibrate writes them.
fn geometry_file(dir: &Path) -> ([[f64; 3]; 6], [[f64; 3]; 6], [f64; 6]) {
    let g = stewart_kinematics::Geometry::paper();
    let shift = |v: &Vector3<f64>, i: usize| [v.x + 3e-4 * i as f64, v.y - 2e-4, v.z + 1e-4];
    let base: [[f64; 3]; 6] = std::array::from_fn(|i| shift(&g.base_anchors()[i], i));
    let platform: [[f64; 3]; 6] = std::array::from_fn(|i| shift(&g.platform_anchors()[i], 5 - i));
    let offsets = [1e-4, -2e-4, 0.0, 3e-4, 0.0, -1e-4];
    let rows = |a: &[[f64; 3]; 6]| {
        let r: Vec<String> = a.iter().map(|v| list(v)).collect();
        format!("[{}]", r.join(", "))
    };
    std::fs::write(
        dir.join("geometry.toml"),
        format!(
            "# Calibrated by `stewart calibrate`\n[plant]\nbase_anchors = {}\nplatform_anchors = {}\nleg_offsets = {}\n\n[report]\nrms_after = 1e-7\n",
            rows(&base),
            rows(&platform),
            list(&offsets)
        ),
    )
    .unwrap();
    (base, platform, offsets)
}

fn anchors_of(a: &[Vector3<f64>; 6]) -> [[f64; 3]; 6] {
    a.map(|v| [v.x, v.y, v.z])
}

#[test]
fn geometry_comes_from_calibrates_file_and_the_config_overrides_it() {
    let dir = tempfile::tempdir().unwrap();
    let (base, platform, offsets) = geometry_file(dir.path());
    let cfg = load_in("from = \"geometry.toml\"", "", dir.path()).unwrap();
    let parts = cfg.components().unwrap();
    let g = parts.plant.model.geometry();
    assert_eq!(anchors_of(g.base_anchors()), base);
    assert_eq!(anchors_of(g.platform_anchors()), platform);
    assert_eq!(parts.plant.hardware.leg_offsets, offsets);
    // The controller's model (and its estimator) takes the plant's, so the file's.
    assert_eq!(anchors_of(parts.estimator_geometry.base_anchors()), base);
    // Keys in the config override the file: the layout hides its anchors, offsets replace its.
    let cfg = load_in(
        "from = \"geometry.toml\"\nbase_radius = 0.2\nleg_offsets = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
        "",
        dir.path(),
    )
    .unwrap();
    let parts = cfg.components().unwrap();
    let paper = stewart_kinematics::Geometry::paper();
    assert_eq!(
        parts.plant.model.geometry().base_anchors(),
        paper.base_anchors()
    );
    assert_eq!(parts.plant.hardware.leg_offsets, [0.0; 6]);
    // The same file in [controller.nominal]: the controller believes the calibrated geometry
    // while the plant is the paper's.
    let cfg = load_in(
        "",
        "[controller.nominal]\nfrom = \"geometry.toml\"\n",
        dir.path(),
    )
    .unwrap();
    let parts = cfg.components().unwrap();
    assert_eq!(
        parts.plant.model.geometry().base_anchors(),
        paper.base_anchors()
    );
    assert_eq!(
        anchors_of(parts.estimator_geometry.platform_anchors()),
        platform
    );
    assert_eq!(parts.estimator_offsets, offsets);
    // A bad value in the file is named there.
    std::fs::write(
        dir.path().join("bad.toml"),
        "[plant]\nleg_offsets = [0.0, nan, 0.0, 0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let e = load_in("from = \"bad.toml\"", "", dir.path()).unwrap_err();
    assert_eq!(e.path, "plant.from");
    assert_eq!(
        e.message,
        "plant.leg_offsets[1] in bad.toml: must be finite, got NaN"
    );
    std::fs::write(dir.path().join("extra.toml"), "[plant]\nmass = 2.0\n").unwrap();
    let e = load_in("from = \"extra.toml\"", "", dir.path()).unwrap_err();
    assert_eq!(e.path, "plant.from");
    assert!(
        e.message.contains("plant.mass: unknown key `mass`; a geometry file's [plant] takes: base_anchors, platform_anchors, leg_offsets"),
        "{e}"
    );
    let e = load_in("from = \"missing.toml\"", "", dir.path()).unwrap_err();
    assert_eq!(e.path, "plant.from");
}

const PAYLOAD_EXPERIMENT: &str = r#"
[simulation]
duration = 0.01
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"

[plant.payload]
mass = 0.5
com_offset = [0.0, 0.0, 0.03]
box = [0.12, 0.1, 0.05]

[reference]
type = "paper"

[montecarlo]
runs = 8
seed = 3

[[montecarlo.vary]]
key = "plant.payload.mass"
distribution = "uniform"
low = 0.8
high = 1.2
relative = true

[[montecarlo.vary]]
key = "plant.payload.box[1]"
distribution = "uniform"
low = 0.05
high = 0.2

[[montecarlo.vary]]
key = "plant.payload.com_offset[2]"
distribution = "uniform"
low = 0.0
high = 0.06

[[scenario]]
name = "calm"

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed" }
"#;

#[test]
fn monte_carlo_reaches_the_payloads_mass_size_and_centre_of_mass() {
    let exp = Experiment::from_toml_str(PAYLOAD_EXPERIMENT, Path::new(".")).unwrap();
    let spec = exp.montecarlo().unwrap();
    let run = &exp.runs[0];
    for draw in 0..spec.runs {
        let (table, x) = spec.perturb(run.table(), draw).unwrap();
        let cfg = RunConfig::from_table(table, Path::new(".")).unwrap();
        let (m2, b, cz) = (0.5 * x[0], x[1], x[2]);
        let mut all = principal_cloud(1.1324, [0.0025, 0.0025, 0.005], Vector3::zeros());
        all.extend(box_cloud(m2, [0.12, b, 0.05], Vector3::new(0.0, 0.0, cz)));
        assert_body_close(model_body(&cfg), cloud_body(&all));
        // A draw repeated as a run config keeps the controller's payload the unperturbed one.
        let rerun = spec.rerun_table(run.table(), draw).unwrap();
        let nominal = &rerun["controller"]["nominal"]["payload"];
        assert_eq!(nominal["mass"].as_float(), Some(0.5));
        assert_eq!(nominal["box"][1].as_float(), Some(0.1));
        assert_eq!(rerun["plant"]["payload"]["box"][1].as_float(), Some(b));
        RunConfig::from_table(rerun, Path::new(".")).unwrap();
    }
}

/// The principal moments of a draw's `[plant] inertia`.
fn drawn_inertia(table: &toml::Table) -> [f64; 3] {
    let a = table["plant"]["inertia"].as_array().unwrap();
    std::array::from_fn(|i| a[i].as_float().unwrap())
}

/// The old realistic study drew each principal moment ±15 % on its own around the paper's
/// plate, which lies on the triangle-inequality boundary: the draws that are no body are
/// refused at load, each naming its values; the others load.
#[test]
fn the_old_realistic_draws_that_are_no_body_are_refused_with_their_values() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/realistic-experiment-before-bodies.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let exp = Experiment::from_toml_str(&text, &configs()).unwrap();
    let spec = exp.montecarlo().unwrap();
    let run = &exp.runs[0];
    let (mut refused, mut loaded) = (0, 0);
    for draw in 0..40 {
        let (table, _) = spec.perturb(run.table(), draw).unwrap();
        let i = drawn_inertia(&table);
        // Independently: the largest moment against the sum of the other two.
        let body = (0..3).all(|k| {
            let others = i[(k + 1) % 3] + i[(k + 2) % 3];
            i[k] <= others * (1.0 + 1e-9)
        });
        match RunConfig::from_table(table, &configs()) {
            Ok(_) => {
                assert!(body, "draw {draw}: {i:?} loaded but is no body");
                loaded += 1;
            }
            Err(e) => {
                assert!(!body, "draw {draw}: {i:?} is a body but was refused: {e}");
                assert_eq!(e.path, "plant.inertia", "draw {draw}: {e}");
                let given = format!(
                    "inertia [{}, {}, {}] is not a body: I_z = {} > I_x + I_y = ",
                    i[0], i[1], i[2], i[2]
                );
                assert!(e.message.starts_with(&given), "draw {draw}: {e}");
                refused += 1;
            }
        }
    }
    // About half: the plate sits on the boundary I_z = I_x + I_y.
    assert!(
        (10..=30).contains(&refused),
        "{refused} refused, {loaded} loaded"
    );
}
