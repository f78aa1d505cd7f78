//! End-to-end runs of `stewart ik` and `stewart fk` as a user types them.

use std::process::{Command, Output};

fn stewart(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(args)
        .output()
        .expect("the stewart binary runs")
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn floats(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn ik_at_the_neutral_pose_prints_six_equal_legs() {
    let out = stewart(&["ik", "--pose", "0,0,0.25,0,0,0"]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    let lengths: Vec<String> = text
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
        .collect();
    assert_eq!(lengths.len(), 6, "{text}");
    assert!(lengths.iter().all(|l| l == &lengths[0]), "{text}");
    let l: f64 = lengths[0].parse().unwrap();
    // |p + b − a| for leg 1 of the SPEC §2 geometry at z = 0.25.
    let (la, lb) = (50f64.to_radians(), 10f64.to_radians());
    let expected = ((0.1 * lb.cos() - 0.2 * la.cos()).powi(2)
        + (0.1 * lb.sin() - 0.2 * la.sin()).powi(2)
        + 0.25f64.powi(2))
    .sqrt();
    assert!((l - expected).abs() < 1e-14, "{l} vs {expected}");
    assert!(text.contains("stroke check: ok"), "{text}");
    // cond(J) at the neutral pose: the printed value against the SVD of a Jacobian built here
    // by central differences of the printed leg lengths (IK only, none of the crate's J).
    let printed: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("condition number: "))
        .unwrap()
        .parse()
        .unwrap();
    let expected = finite_difference_condition([0.0, 0.0, 0.25, 0.0, 0.0, 0.0]);
    assert!(
        (printed - expected).abs() <= 5e-7,
        "{printed} vs {expected}"
    );
}

/// Leg lengths of `stewart ik --json` at `pose`.
fn ik_legs(pose: [f64; 6]) -> Vec<f64> {
    let arg = pose.map(|v| format!("{v:?}")).join(",");
    let out = stewart(&["ik", "--pose", &arg, "--json"]);
    assert!(out.status.success(), "{out:?}");
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    floats(&json["legs"])
}

/// cond(∂l/∂q) at `pose` from central differences (h = 1e-6) of `stewart ik`'s legs, by SVD.
fn finite_difference_condition(pose: [f64; 6]) -> f64 {
    let h = 1e-6;
    let mut j = nalgebra::Matrix6::<f64>::zeros();
    for c in 0..6 {
        let (mut up, mut down) = (pose, pose);
        up[c] += h;
        down[c] -= h;
        let (lu, ld) = (ik_legs(up), ik_legs(down));
        for i in 0..6 {
            j[(i, c)] = (lu[i] - ld[i]) / (2.0 * h);
        }
    }
    let sv = j.singular_values();
    sv.max() / sv.min()
}

/// The JSON condition number at the paper's neutral pose and at a tilted pose equals the
/// finite-difference one to 1e-7 relative (differences of order h² ≈ 1e-12 and rounding).
#[test]
fn ik_condition_number_equals_an_independent_jacobian() {
    for pose in [
        [0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
        [0.02, -0.03, 0.27, 0.2, -0.1, 0.3],
    ] {
        let arg = pose.map(|v| v.to_string()).join(",");
        let out = stewart(&["ik", "--pose", &arg, "--json"]);
        let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        let printed = json["condition"].as_f64().unwrap();
        let expected = finite_difference_condition(pose);
        assert!(
            (printed - expected).abs() <= 1e-7 * expected,
            "{pose:?}: {printed} vs {expected}"
        );
    }
}

#[test]
fn ik_json_and_fk_json_round_trip() {
    let pose = [0.02, -0.03, 0.27, 0.2, -0.1, 0.3];
    let pose_arg = pose.map(|v| v.to_string()).join(",");
    let out = stewart(&["ik", "--pose", &pose_arg, "--json"]);
    assert!(out.status.success(), "{out:?}");
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let legs = floats(&json["legs"]);
    assert_eq!(legs.len(), 6);
    let condition = json["condition"].as_f64().unwrap();
    assert!(condition >= 1.0 && condition.is_finite());
    // Feed the printed legs (full precision) back to fk.
    let legs_arg = legs
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let out = stewart(&["fk", "--legs", &legs_arg, "--json"]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    assert!(text.starts_with("{\"pose\":["), "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let back = floats(&json["pose"]);
    for (a, b) in back.iter().zip(pose) {
        assert!((a - b).abs() < 1e-10, "{back:?} vs {pose:?}");
    }
    assert!(json["iterations"].as_u64().unwrap() >= 1);
    assert!(json["residual"].as_f64().unwrap() <= 1e-13);
    // The text form prints the six named channels.
    let out = stewart(&["fk", "--legs", &legs_arg, "--guess", "0,0,0.25,0,0,0"]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    for name in ["x ", "y ", "z ", "phi ", "theta ", "psi "] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{text}");
    }
    assert!(text.contains("converged"), "{text}");
}

#[test]
fn bad_input_fails_with_a_message() {
    let cases: [&[&str]; 5] = [
        &["ik", "--pose", "0,0,0.25"],
        &["ik", "--pose", "0,0,abc,0,0,0"],
        &["fk", "--legs", "0.3,0.3,0.3,0.3,0.3,-0.3"],
        // Legs 1 and 2 too short to span their anchors: no pose exists.
        &["fk", "--legs", "0.01,0.01,0.3,0.3,0.3,0.3"],
        &[
            "ik",
            "--pose",
            "0,0,0.25,0,0,0",
            "--config",
            "/nonexistent/stewart.toml",
        ],
    ];
    for args in cases {
        let out = stewart(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.trim().is_empty(), "{args:?}: no message");
        assert!(out.stdout.is_empty(), "{args:?}: printed {}", stdout(&out));
    }
    let err = String::from_utf8_lossy(&stewart(cases[3]).stderr).to_string();
    assert!(
        err.contains("did not converge") || err.contains("singular"),
        "{err}"
    );
}

#[test]
fn ik_reports_legs_outside_the_stroke() {
    let out = stewart(&["ik", "--pose", "0,0,0.6,0,0,0"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = stdout(&out);
    assert!(text.contains("stroke check: FAILED"), "{text}");
    assert_eq!(text.matches("OUT").count(), 6, "{text}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("stroke check failed") && err.contains("leg 1"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// The stroke result of `ik --json`, checked against leg lengths computed here.
fn stroke_of(pose: [f64; 6], window: Option<(f64, f64)>) -> (Output, serde_json::Value) {
    let pose_arg = pose.map(|v| v.to_string()).join(",");
    let mut args = vec!["ik".to_string(), "--pose".into(), pose_arg, "--json".into()];
    if let Some((min, max)) = window {
        args.extend([
            "--stroke-min".into(),
            min.to_string(),
            "--stroke-max".into(),
            max.to_string(),
        ]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = stewart(&args);
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON on stdout");
    (out, json)
}

#[test]
fn ik_json_carries_the_stroke_result_and_the_exit_code_follows_it() {
    let geometry = stewart_kinematics::Geometry::paper();
    // Inside the default window [0.15, 0.45] m; far above it; and a window that splits the
    // legs of a tilted pose.
    let tilted = [0.0, 0.0, 0.25, 0.15, 0.0, 0.0];
    let legs = geometry
        .leg_lengths(&stewart_kinematics::Vector6::from(tilted))
        .unwrap();
    let mut sorted: Vec<f64> = legs.iter().copied().collect();
    sorted.sort_by(f64::total_cmp);
    assert!(
        sorted[2] < sorted[3],
        "the tilt splits the legs: {sorted:?}"
    );
    let split = (sorted[0] - 0.01, 0.5 * (sorted[2] + sorted[3]));
    let cases = [
        ([0.0, 0.0, 0.25, 0.0, 0.0, 0.0], None, (0.15, 0.45)),
        ([0.0, 0.0, 0.6, 0.0, 0.0, 0.0], None, (0.15, 0.45)),
        (tilted, Some(split), split),
    ];
    for (pose, window, (min, max)) in cases {
        let (out, json) = stroke_of(pose, window);
        let legs = geometry
            .leg_lengths(&stewart_kinematics::Vector6::from(pose))
            .unwrap();
        let expected: Vec<bool> = legs.iter().map(|&l| (min..=max).contains(&l)).collect();
        let ok = expected.iter().all(|&b| b);
        let stroke = &json["stroke"];
        assert_eq!(stroke["ok"].as_bool(), Some(ok), "{json}");
        assert_eq!(stroke["min"].as_f64(), Some(min), "{json}");
        assert_eq!(stroke["max"].as_f64(), Some(max), "{json}");
        let within: Vec<bool> = stroke["within"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_bool().unwrap())
            .collect();
        assert_eq!(within, expected, "{json}");
        assert_eq!(out.status.code(), Some(if ok { 0 } else { 1 }), "{out:?}");
        for (a, b) in floats(&json["legs"]).iter().zip(legs.iter()) {
            assert_eq!(a, b);
        }
    }
}

#[test]
fn config_plant_table_sets_the_geometry() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-kinematics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plant.toml");
    std::fs::write(
        &path,
        "[plant]\ntype = \"stewart_platform\"\nbase_radius = 0.25\nplatform_radius = 0.12\n\
         base_joint_spacing_deg = 30.0\nplatform_joint_spacing_deg = 90.0\n",
    )
    .unwrap();
    let pose = [0.01, 0.02, 0.26, -0.1, 0.05, 0.2];
    let pose_arg = pose.map(|v| v.to_string()).join(",");
    let out = stewart(&[
        "ik",
        "--pose",
        &pose_arg,
        "--json",
        "--config",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    assert!(text.starts_with("{\"legs\":["), "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let geometry = stewart_kinematics::Geometry::from_radii(
        0.25,
        0.12,
        30f64.to_radians(),
        90f64.to_radians(),
    )
    .unwrap();
    let expected = geometry
        .leg_lengths(&stewart_kinematics::Vector6::from(pose))
        .unwrap();
    for (a, b) in floats(&json["legs"]).iter().zip(expected.iter()) {
        assert_eq!(a, b);
    }
    // A singular architecture in the file is reported, naming the key.
    std::fs::write(
        &path,
        "[plant]\ntype = \"stewart_platform\"\nbase_joint_spacing_deg = 100.0\n",
    )
    .unwrap();
    let out = stewart(&[
        "fk",
        "--legs",
        "0.3,0.3,0.3,0.3,0.3,0.3",
        "--config",
        path.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("architecture singularity"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
