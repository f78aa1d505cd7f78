//! Kinematic calibration on data made here: encoder lengths of a known, perturbed geometry
//! from the kinematics crate's inverse kinematics (not the calibration's own residual), the
//! truth recovered; the statistics it reports against the errors seen; the refusals.

use nalgebra::{Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stewart_identify::calibration::{LEG_PARAMETERS, MAX_ITERATIONS, MIN_POSES, OUTLIER_SIGMAS};
use stewart_identify::data::MAX_POSE_ROW_BYTES;
use stewart_identify::model_file::geometry_toml;
use stewart_identify::synthetic::poses_csv;
use stewart_identify::{Calibration, CalibrationError, PoseMeasurement, calibrate, parse_poses};
use stewart_kinematics::Geometry;

/// The paper's anchors moved by a few millimetres, each coordinate its own amount, and the
/// encoder offsets δᵢ.
fn truth() -> (Geometry, [f64; 6]) {
    let paper = Geometry::paper();
    let mv = |i: usize, s: f64| {
        let k = i as f64;
        Vector3::new(
            s * (1.0 + k).sin(),
            s * (2.0 * k + 0.5).cos(),
            0.5 * s * (3.0 * k + 1.0).sin(),
        )
    };
    let mut base = *paper.base_anchors();
    let mut platform = *paper.platform_anchors();
    for i in 0..6 {
        base[i] += mv(i, 3e-3);
        platform[i] += mv(i + 6, 2e-3);
    }
    let offsets = [1e-3, -2e-3, 1.5e-3, 0.0, -0.5e-3, 2.5e-3];
    (Geometry::from_anchors(base, platform).unwrap(), offsets)
}

/// `n` poses about q = [0, 0, 0.25, 0, 0, 0] varying every coordinate (±30 mm, ±0.2 rad).
fn poses(n: usize) -> Vec<Vector6<f64>> {
    (0..n)
        .map(|k| {
            let k = k as f64;
            Vector6::new(
                0.03 * (1.3 * k).sin(),
                0.03 * (0.7 * k).cos(),
                0.25 + 0.03 * (0.9 * k + 1.0).sin(),
                0.2 * (1.1 * k).sin(),
                0.2 * (1.7 * k).cos(),
                0.2 * (0.5 * k + 2.0).sin(),
            )
        })
        .collect()
}

/// Measurements l = IK(truth, q) + δ + noise, the rows numbered from line 2 (after a header).
fn measure(
    geometry: &Geometry,
    offsets: &[f64; 6],
    qs: &[Vector6<f64>],
    noise: f64,
    seed: u64,
) -> Vec<PoseMeasurement> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0, noise).unwrap();
    qs.iter()
        .enumerate()
        .map(|(k, q)| {
            let l = geometry.leg_lengths(q).unwrap();
            PoseMeasurement {
                line: k + 2,
                pose: *q,
                lengths: Vector6::from_fn(|i, _| l[i] + offsets[i] + normal.sample(&mut rng)),
            }
        })
        .collect()
}

/// RMS over every leg and pose of IK(geometry, q) + δ − l_meas, computed from the IK.
fn rms(geometry: &Geometry, offsets: &[f64; 6], data: &[PoseMeasurement]) -> f64 {
    let sum: f64 = data
        .iter()
        .map(|m| {
            let l = geometry.leg_lengths(&m.pose).unwrap();
            (0..6)
                .map(|i| (l[i] + offsets[i] - m.lengths[i]).powi(2))
                .sum::<f64>()
        })
        .sum();
    (sum / (6 * data.len()) as f64).sqrt()
}

fn parameters(c: &Calibration, leg: usize) -> [f64; LEG_PARAMETERS] {
    let (a, b) = (c.base_anchors[leg], c.platform_anchors[leg]);
    [a.x, a.y, a.z, b.x, b.y, b.z, c.leg_offsets[leg]]
}

fn true_parameters(g: &Geometry, offsets: &[f64; 6], leg: usize) -> [f64; LEG_PARAMETERS] {
    let (a, b) = (g.base_anchors()[leg], g.platform_anchors()[leg]);
    [a.x, a.y, a.z, b.x, b.y, b.z, offsets[leg]]
}

/// Exact lengths: from the paper's nominal geometry and zero offsets the calibration finds
/// the perturbed anchors and the offsets, with residual zero; its RMS before is that of the
/// nominal IK against the data.
#[test]
fn exact_lengths_give_back_the_perturbed_geometry() {
    let (g, offsets) = truth();
    let data = measure(&g, &offsets, &poses(40), 0.0, 1);
    let nominal = Geometry::paper();
    let c = calibrate(&data, &nominal, &[0.0; 6]).unwrap();
    assert_eq!(c.poses, 40);
    let before = rms(&nominal, &[0.0; 6], &data);
    assert!(before > 1e-3, "{before}");
    assert!(
        (c.rms_before - before).abs() < 1e-12 * before,
        "{} vs {before}",
        c.rms_before
    );
    assert!(c.rms_after < 1e-10, "{}", c.rms_after);
    let calibrated = Geometry::from_anchors(c.base_anchors, c.platform_anchors).unwrap();
    assert!(rms(&calibrated, &c.leg_offsets, &data) < 1e-10);
    for leg in 0..6 {
        let (got, want) = (parameters(&c, leg), true_parameters(&g, &offsets, leg));
        for j in 0..LEG_PARAMETERS {
            assert!(
                (got[j] - want[j]).abs() < 1e-8,
                "leg {leg} parameter {j}: {} vs {}",
                got[j],
                want[j]
            );
        }
        assert_eq!(c.rank[leg], LEG_PARAMETERS);
        assert!(
            c.iterations[leg] >= 1 && c.iterations[leg] < MAX_ITERATIONS,
            "{:?}",
            c.iterations
        );
        assert!(c.condition_number[leg].is_finite() && c.condition_number[leg] > 1.0);
    }
    assert!(c.outliers.is_empty(), "{:?}", c.outliers);
    // Started at the truth, nothing is left to do.
    let again = calibrate(&data, &g, &offsets).unwrap();
    assert!(again.rms_before < 1e-12 && again.rms_after < 1e-12);
}

/// Noisy lengths: the parameters' errors against the truth, in units of their reported
/// standard errors, have an RMS within [0.4, 2.5] over 8 seeds × 42 parameters (1 if the
/// errors are right; 10 if they were reported ten times too small, 0.1 ten times too large),
/// and the RMS residual after is the noise's standard deviation (within 10 %).
#[test]
fn standard_errors_match_the_errors_over_seeds() {
    let (g, offsets) = truth();
    let noise = 1e-5;
    let qs = poses(60);
    let mut sum = 0.0;
    let mut count = 0;
    for seed in 0..8 {
        let data = measure(&g, &offsets, &qs, noise, seed);
        let c = calibrate(&data, &Geometry::paper(), &[0.0; 6]).unwrap();
        // The fit takes 7 of each leg's 60 degrees of freedom: E[ρ²] = (60 − 7) σ² per leg.
        let expected = noise * ((60.0 - 7.0) / 60.0f64).sqrt();
        assert!(
            (c.rms_after / expected - 1.0).abs() < 0.1,
            "{} vs {expected}",
            c.rms_after
        );
        for leg in 0..6 {
            let (got, want) = (parameters(&c, leg), true_parameters(&g, &offsets, leg));
            for j in 0..LEG_PARAMETERS {
                let se = c.std_error[leg][j];
                assert!(se > 0.0 && se.is_finite());
                sum += ((got[j] - want[j]) / se).powi(2);
                count += 1;
            }
        }
    }
    let ratio = (sum / count as f64).sqrt();
    assert!(
        (0.4..=2.5).contains(&ratio),
        "RMS error / standard error = {ratio}"
    );
}

/// Levenberg–Marquardt's budget: from the paper's geometry to the perturbed one (3 mm of
/// anchor error, 10 µm of noise), over 16 seeds × 6 legs, it takes at most 16.5 iterations a
/// leg on average and never more than 25 (seen on 2026-12-18: 14.8 and 22). Each leg is a
/// small-residual least-squares problem, where the Gauss–Newton steps converge fast; the
/// stop rules (a step below 1e-13 m, or a gain below 1e-15 of the cost) end the iterations
/// once the steps are at the level of rounding. Without the step rule the same minimum is
/// reached, in about 18 (a rejected step that does not stop) to 24 (no step ever small
/// enough) iterations a leg.
#[test]
fn levenberg_marquardt_stops_once_its_steps_reach_rounding() {
    let (g, offsets) = truth();
    let qs = poses(40);
    let (mut total, mut most, mut solves) = (0, 0, 0);
    for seed in 0..16 {
        let data = measure(&g, &offsets, &qs, 1e-5, seed);
        let c = calibrate(&data, &Geometry::paper(), &[0.0; 6]).unwrap();
        total += c.iterations.iter().sum::<usize>();
        most = most.max(*c.iterations.iter().max().unwrap());
        solves += 6;
    }
    let mean = total as f64 / solves as f64;
    assert!(
        mean <= 16.5 && most <= 25,
        "{mean} iterations a leg on average, at most {most}"
    );
}

/// A start far off: the base anchors, or the platform anchors, guessed 20 cm wrong (twice
/// the platform's radius) and the offsets 2 cm wrong still converge to the truth on exact
/// lengths. Some first steps from there overshoot and are rejected; Levenberg–Marquardt then
/// raises λ and goes on rather than stopping (seen on 2026-12-18: stopping at the first
/// rejected step leaves 2–4 mm RMS).
#[test]
fn a_start_far_from_the_truth_still_converges() {
    let (g, offsets) = truth();
    let data = measure(&g, &offsets, &poses(40), 0.0, 1);
    let paper = Geometry::paper();
    for moved in ["base", "platform"] {
        let (mut base, mut platform) = (*paper.base_anchors(), *paper.platform_anchors());
        let anchors = if moved == "base" {
            &mut base
        } else {
            &mut platform
        };
        for (i, b) in anchors.iter_mut().enumerate() {
            let k = i as f64;
            *b += nalgebra::Vector3::new(0.2 * (1.0 + k).cos(), 0.2 * (2.0 + k).sin(), 0.06);
        }
        let start = Geometry::from_anchors(base, platform).unwrap();
        let c = calibrate(&data, &start, &[0.02; 6]).unwrap();
        assert!(c.rms_before > 2e-2, "{moved}: {}", c.rms_before);
        assert!(
            c.rms_after < 1e-10,
            "{moved}: {} after {:?}",
            c.rms_after,
            c.iterations
        );
        for leg in 0..6 {
            let (got, want) = (parameters(&c, leg), true_parameters(&g, &offsets, leg));
            for j in 0..LEG_PARAMETERS {
                assert!(
                    (got[j] - want[j]).abs() < 1e-8,
                    "{moved}, leg {leg} parameter {j}: {} vs {}",
                    got[j],
                    want[j]
                );
            }
        }
    }
}

/// A length off by 2 mm among 10 µm of noise is reported as an outlier with its line, leg,
/// residual and the leg's σ; no other is.
#[test]
fn a_corrupted_length_is_an_outlier_on_its_line() {
    let (g, offsets) = truth();
    let mut data = measure(&g, &offsets, &poses(60), 1e-5, 3);
    data[17].lengths[2] += 2e-3;
    let c = calibrate(&data, &Geometry::paper(), &[0.0; 6]).unwrap();
    assert_eq!(c.outliers.len(), 1, "{:?}", c.outliers);
    let (line, leg, residual, sigma) = c.outliers[0];
    assert_eq!((line, leg), (data[17].line, 3));
    assert!(residual.abs() > OUTLIER_SIGMAS * sigma);
    // r = l(model) − l_meas: the measured length is too long. The fit spreads part of the
    // error over the leg's parameters: most of it stays.
    assert!(residual < -1e-3 && residual > -2e-3, "{residual}");
    assert!(sigma > 1e-5 && sigma < 1e-3, "{sigma}");
}

#[test]
fn too_few_or_unvarying_poses_are_refused() {
    let (g, offsets) = truth();
    let few = measure(&g, &offsets, &poses(MIN_POSES - 1), 0.0, 1);
    assert!(matches!(
        calibrate(&few, &Geometry::paper(), &[0.0; 6]),
        Err(CalibrationError::TooFewPoses { poses, needed }) if poses == MIN_POSES - 1 && needed == MIN_POSES
    ));
    assert!(
        calibrate(
            &measure(&g, &offsets, &poses(MIN_POSES), 0.0, 1),
            &Geometry::paper(),
            &[0.0; 6]
        )
        .is_ok()
    );
    // Translations only: a and b are only seen through a − b (rank 4 of 7).
    let level: Vec<_> = poses(30)
        .into_iter()
        .map(|q| Vector6::new(q[0], q[1], q[2], 0.0, 0.0, 0.0))
        .collect();
    let data = measure(&g, &offsets, &level, 0.0, 1);
    match calibrate(&data, &Geometry::paper(), &[0.0; 6]) {
        Err(CalibrationError::Unobservable { leg, rank, hint }) => {
            assert_eq!((leg, rank), (1, 4));
            assert!(hint.contains("do not vary the orientation"), "{hint}");
        }
        other => panic!("{other:?}"),
    }
}

/// The numbers of a TOML line `key = [...]` (nested brackets flattened).
fn numbers(text: &str, key: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key} = ")))
        .unwrap_or_else(|| panic!("no {key} in\n{text}"));
    line[key.len() + 3..]
        .split(['[', ']', ','])
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect()
}

/// geometry.toml carries the calibration: anchors, offsets and, per leg, the standard errors
/// of a (3), b (3) and δ, each in its own key.
#[test]
fn the_geometry_file_carries_each_standard_error() {
    let (g, offsets) = truth();
    let data = measure(&g, &offsets, &poses(40), 1e-5, 5);
    let c = calibrate(&data, &Geometry::paper(), &[0.0; 6]).unwrap();
    let text = geometry_toml(&c, "poses.csv");
    let a: Vec<f64> = c
        .base_anchors
        .iter()
        .flat_map(|v| [v.x, v.y, v.z])
        .collect();
    assert_eq!(numbers(&text, "base_anchors"), a);
    let se = |range: std::ops::Range<usize>| -> Vec<f64> {
        c.std_error
            .iter()
            .flat_map(|s| s[range.clone()].to_vec())
            .collect()
    };
    assert_eq!(numbers(&text, "base_anchors_std_error"), se(0..3));
    assert_eq!(numbers(&text, "platform_anchors_std_error"), se(3..6));
    assert_eq!(numbers(&text, "leg_offsets"), c.leg_offsets.to_vec());
}

/// The pose table round-trips through its CSV, and its longest row, twelve numbers of the
/// longest `{:?}` form (24 characters, e.g. −2.2250738585072014e-308), eleven commas and a
/// newline, is exactly [`MAX_POSE_ROW_BYTES`] = 300 bytes.
#[test]
fn the_pose_table_round_trips_and_its_longest_row_is_the_stated_bound() {
    let (g, offsets) = truth();
    let data = measure(&g, &offsets, &poses(12), 1e-5, 9);
    let csv = poses_csv(&data);
    let back = parse_poses(&csv, "poses.csv").unwrap();
    assert_eq!(back.len(), data.len());
    for (a, b) in back.iter().zip(&data) {
        assert_eq!((a.pose, a.lengths), (b.pose, b.lengths));
    }
    let worst = -2.2250738585072014e-308;
    assert_eq!(format!("{worst:?}").len(), 24);
    let row = PoseMeasurement {
        line: 2,
        pose: Vector6::repeat(worst),
        lengths: Vector6::repeat(worst),
    };
    let csv = poses_csv(&[row]);
    let last = csv.lines().nth(1).unwrap();
    assert_eq!(last.len() as u64 + 1, MAX_POSE_ROW_BYTES);
    assert_eq!(MAX_POSE_ROW_BYTES, 12 * 24 + 11 + 1);
}

/// A pose at which a leg has zero length (its platform anchor on its base anchor) is refused,
/// naming the leg and the pose (1-based, in the order given).
#[test]
fn a_pose_with_a_zero_length_leg_is_refused_by_number() {
    let g = Geometry::paper();
    let mut data = measure(&g, &[0.0; 6], &poses(20), 0.0, 1);
    // Level platform with p = a₁ − b₁: leg 1 has zero length.
    let p = g.base_anchors()[0] - g.platform_anchors()[0];
    data[3].pose = Vector6::new(p.x, p.y, p.z, 0.0, 0.0, 0.0);
    match calibrate(&data, &g, &[0.0; 6]) {
        Err(CalibrationError::Degenerate { leg, pose }) => assert_eq!((leg, pose), (1, 4)),
        other => panic!("{other:?}"),
    }
}
