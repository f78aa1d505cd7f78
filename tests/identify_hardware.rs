//! Identification on a plant that behaves like hardware (SPEC §9): leg-encoder noise with the
//! controller's estimates (`--estimated`) over several seeds, leg friction (`--friction`), and
//! the closed loop with the identified model against the unloaded and true models.

mod common;
use common::{array, excite_parameters, ok, stewart};
use std::path::{Path, PathBuf};

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/identify")
        .join(name)
}

fn simulate(config: &Path, out: &Path) -> PathBuf {
    ok(stewart()
        .args(["simulate", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap());
    out.join("trajectory.csv")
}

fn identify(log: &Path, config: &Path, out: &Path, extra: &[&str]) -> String {
    let text = ok(stewart()
        .args(["identify", "--log"])
        .arg(log)
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap());
    assert!(text.contains("wrote"), "{text}");
    std::fs::read_to_string(out).unwrap()
}

/// The excitation config with extra tables appended (and the duration replaced).
fn variant(dir: &Path, name: &str, duration: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(config("excite.toml"))
        .unwrap()
        .replace("duration = 20.0", &format!("duration = {duration}"));
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

/// 1 µm encoders with 1 µm noise, four seeds: the mass within 0.1 %, every parameter within
/// 4 reported standard errors, and the reported standard errors not smaller than the spread
/// of the estimates across seeds (ratio ≥ 0.5 allowing for four samples).
#[test]
fn encoder_noise_accuracy_over_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let mut estimates = Vec::new();
    let mut errors = Vec::new();
    for seed in 1..=4 {
        let sensor = format!(
            "[sensor]\ntype = \"leg_encoders\"\nresolution = 1e-6\nnoise_std = 1e-6\nseed = {seed}\n"
        );
        let cfg = variant(dir.path(), &format!("noisy{seed}.toml"), "20.0", &sensor);
        let log = simulate(&cfg, &dir.path().join(format!("run{seed}")));
        let model = dir.path().join(format!("model{seed}.toml"));
        let text = identify(&log, &cfg, &model, &["--estimated"]);
        let (est, se) = (array(&text, "estimate"), array(&text, "std_error"));
        for (k, t) in excite_parameters().iter().enumerate() {
            assert!(
                (est[k] - t).abs() <= 4.0 * se[k],
                "seed {seed}, parameter {k}: {} vs {t} (se {})",
                est[k],
                se[k]
            );
        }
        assert!((est[0] - 1.8).abs() <= 1e-3 * 1.8, "mass {}", est[0]);
        estimates.push(est);
        errors.push(se);
    }
    for k in 0..10 {
        let mean = estimates.iter().map(|e| e[k]).sum::<f64>() / 4.0;
        let spread = (estimates.iter().map(|e| (e[k] - mean).powi(2)).sum::<f64>() / 3.0).sqrt();
        let se = errors.iter().map(|e| e[k]).sum::<f64>() / 4.0;
        assert!(
            se >= 0.5 * spread,
            "parameter {k}: se {se:.3e}, spread {spread:.3e}"
        );
    }
}

/// On a plant with leg friction and first-order actuators (`force_i` logged), `--friction`
/// recovers b and f_c of every leg, and the body; without it the least squares is no body and
/// the model holds the nearest one, with a warning.
#[test]
fn friction_is_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let extra = "[plant.actuator]\ntype = \"first_order\"\ntime_constant = 0.005\n\n\
                 [plant.friction]\nviscous = 2.0\ncoulomb = 0.3\nvelocity_scale = 0.001\n";
    let cfg = variant(dir.path(), "friction.toml", "10.0", extra);
    let log = simulate(&cfg, &dir.path().join("run"));
    let header = std::fs::read_to_string(&log).unwrap();
    assert!(header.lines().next().unwrap().contains("force_1"));
    let text = identify(&log, &cfg, &dir.path().join("model.toml"), &["--friction"]);
    let est = array(&text, "estimate");
    for k in 0..6 {
        assert!(
            (est[10 + k] - 2.0).abs() < 0.01 * 2.0,
            "b{}: {}",
            k + 1,
            est[10 + k]
        );
        assert!(
            (est[16 + k] - 0.3).abs() < 0.01 * 0.3,
            "fc{}: {}",
            k + 1,
            est[16 + k]
        );
    }
    for (k, t) in excite_parameters().iter().enumerate() {
        assert!(
            (est[k] - t).abs() < 1e-3 * excite_parameters()[9].max(t.abs()),
            "{k}: {} vs {t}",
            est[k]
        );
    }
    let friction = array(&text, "friction");
    assert_eq!(friction.len(), 12);
    let out = stewart()
        .args(["identify", "--log"])
        .arg(&log)
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("no-friction.toml"))
        .output()
        .unwrap();
    // Without friction the least squares is no body; the model holds the nearest body, and
    // the warning names the missing friction.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && err.contains("--friction"), "{err}");
    let text = std::fs::read_to_string(dir.path().join("no-friction.toml")).unwrap();
    assert!(text.contains("projected = true"), "{text}");
    assert!(text.contains("not_a_body = "), "{text}");
}

/// The loop: identify from the excitation, then run the paper's scenario on the payload
/// platform with the unloaded, identified and true models: the identified model's J is within
/// 5 % of the true model's, and clearly better than the unloaded model's.
#[test]
fn identified_model_tracks_like_the_true_model() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "excite.toml",
        "loop-unloaded.toml",
        "loop-identified.toml",
        "loop-true.toml",
    ] {
        std::fs::copy(config(name), dir.path().join(name)).unwrap();
    }
    let log = simulate(&dir.path().join("excite.toml"), &dir.path().join("excite"));
    identify(
        &log,
        &dir.path().join("excite.toml"),
        &dir.path().join("model.toml"),
        &[],
    );
    let cost = |name: &str| -> f64 {
        let out = dir.path().join(name);
        simulate(&dir.path().join(format!("{name}.toml")), &out);
        let text = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        row[header.iter().position(|h| *h == "cost").unwrap()]
            .parse()
            .unwrap()
    };
    let (unloaded, identified, truth) = (
        cost("loop-unloaded"),
        cost("loop-identified"),
        cost("loop-true"),
    );
    assert!(
        (identified - truth).abs() <= 0.05 * truth,
        "{identified} vs {truth}"
    );
    assert!(
        unloaded > 2.0 * identified,
        "unloaded {unloaded}, identified {identified}"
    );
}
