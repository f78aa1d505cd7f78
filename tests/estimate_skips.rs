//! A controller that skips states (a realtime controller that fell behind) differences its
//! estimated pose over the periods that really passed: fed every third state, its velocity
//! estimate is the true pose's difference over 3·dt, not three times it.

use stewart_config::config::RunConfig;
use stewart_sim::sim::{ControllerSide, PlantSide};

#[test]
fn a_controller_fed_every_third_state_differences_over_three_periods() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let fis = root.join("configs/fis/");
    let paper = std::fs::read_to_string(root.join("configs/paper.toml"))
        .unwrap()
        .replace("\"fis/", &format!("\"{}", fis.display()));
    // Exact encoders (1e-12 m steps, no noise, no offsets) and the raw difference.
    let text = format!(
        "{paper}\n[sensor]\ntype = \"leg_encoders\"\nresolution = 1e-12\nnoise_std = 0.0\nseed = 1\nvelocity_filter_hz = 0.0\n"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.toml");
    std::fs::write(&path, text).unwrap();
    let cfg = RunConfig::load(&path).unwrap();
    let dt = cfg.simulation.dt;
    let mut plant = PlantSide::new(&cfg).unwrap();
    let mut every = ControllerSide::new(&cfg).unwrap();
    let mut skipping = ControllerSide::new(&cfg).unwrap();
    let mut poses: Vec<[f64; 6]> = Vec::new();
    let mut checked = 0;
    for k in 0..600usize {
        let state = plant.observe().unwrap();
        let cmd = every.compute(&state).unwrap();
        let estimate = (k < 300 || k % 3 == 0).then(|| skipping.compute(&state).unwrap());
        // The row of step k holds the true pose q_k.
        poses.push(plant.advance(&cmd).unwrap().q);
        if let Some(est) = estimate.filter(|_| k > 300) {
            let (now, then) = (poses[k], poses[k - 3]);
            for (c, (a, b)) in now.iter().zip(&then).enumerate() {
                let expected = (a - b) / (3.0 * dt);
                assert!(
                    (est.qdhat[c] - expected).abs() <= 1e-6 + 1e-6 * expected.abs(),
                    "step {k}, q̂̇[{c}] = {} against {expected}",
                    est.qdhat[c]
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 99);
}
