//! Sizes and magnitudes beyond the documented limits are refused with the line and the limit,
//! before anything is allocated; a BOM is accepted; endless files are refused quickly.

use std::path::Path;
use std::time::{Duration, Instant};
use stewart_fuzzy::limits::{
    MAX_ABS_VALUE, MAX_FIS_FILE_BYTES, MAX_INPUTS, MAX_MF_PARAMS, MAX_MFS, MAX_OUTPUT_SAMPLES,
    MAX_OUTPUTS, MAX_POINTS, MAX_RULES,
};
use stewart_fuzzy::{
    Defuzz, Fis, FisDefinition, FisFileError, FuzzyError, MembershipFunction, NamedMf, Rule,
    Variable, paper,
};

const GAMMA: &str = include_str!("data/paper_gamma.fis");
const SUGENO: &str = include_str!("data/general_sugeno.fis");

/// The 1-based line of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn err(text: &str) -> FisFileError {
    Fis::from_fis_str(text).expect_err("the file breaks a limit")
}

/// `text` with the first `from` replaced by `to` refuses at the line of `from`, naming `limit`.
fn refused_at(text: &str, from: &str, to: &str, reason: &str) {
    let e = err(&text.replacen(from, to, 1));
    assert_eq!(e.line, line_of(text, from), "{to}: {e}");
    assert!(
        e.reason.contains(reason),
        "{to}: expected '{reason}' in '{e}'"
    );
}

#[test]
fn huge_counts_are_refused_on_their_line_with_the_limit() {
    let huge = ["1000000000", "18446744073709551615", "18446744073709551616"];
    for n in huge {
        for (key, limit) in [
            ("NumInputs=2", MAX_INPUTS),
            ("NumOutputs=1", MAX_OUTPUTS),
            ("NumRules=25", MAX_RULES),
            ("NumMFs=5", MAX_MFS),
        ] {
            let name = key.split('=').next().unwrap();
            let to = format!("{name}={n}");
            refused_at(
                GAMMA,
                key,
                &to,
                &format!("{to} exceeds the limit of {limit}"),
            );
        }
    }
    // One past each limit is refused, the limit itself is not a limit error.
    refused_at(
        GAMMA,
        "NumInputs=2",
        &format!("NumInputs={}", MAX_INPUTS + 1),
        "exceeds the limit",
    );
    let at_limit = err(&GAMMA.replacen("NumInputs=2", &format!("NumInputs={MAX_INPUTS}"), 1));
    assert!(
        at_limit.reason.contains("missing section [Input3]"),
        "{at_limit}"
    );
}

#[test]
fn defuzz_points_are_bounded() {
    let with_points = |n: &str| {
        GAMMA.replacen(
            "DefuzzMethod='centroid'",
            &format!("DefuzzMethod='centroid'\nDefuzzPoints={n}"),
            1,
        )
    };
    let line = line_of(GAMMA, "DefuzzMethod") + 1;
    for n in ["1000000000", "18446744073709551615", "100001"] {
        let e = err(&with_points(n));
        assert_eq!(e.line, line, "{e}");
        assert!(
            e.reason
                .contains(&format!("exceeds the limit of {MAX_POINTS}")),
            "{e}"
        );
    }
    let fis = Fis::from_fis_str(&with_points(&MAX_POINTS.to_string())).unwrap();
    assert_eq!(fis.defuzz(), Defuzz::Centroid { points: MAX_POINTS });
    // The NAME:N form and systems built in code are bounded the same way.
    let e = err(&GAMMA.replacen("'centroid'", "'centroid:1000000000'", 1));
    assert_eq!(e.line, line_of(GAMMA, "DefuzzMethod"));
    let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
    let e = g
        .clone()
        .with_defuzz(Defuzz::Centroid {
            points: 1_000_000_000,
        })
        .unwrap_err();
    assert_eq!(
        e,
        FuzzyError::TooLarge {
            what: "defuzzification points",
            value: 1_000_000_000,
            limit: MAX_POINTS
        }
    );
    assert!(g.with_defuzz(Defuzz::Mom { points: MAX_POINTS }).is_ok());
}

#[test]
fn section_numbers_mf_indices_and_lists_are_bounded() {
    let over = MAX_INPUTS + 1;
    refused_at(
        GAMMA,
        "[Input2]",
        &format!("[Input{over}]"),
        &format!("exceeds the limit of {MAX_INPUTS}"),
    );
    refused_at(
        GAMMA,
        "[Input2]",
        "[Input18446744073709551616]",
        "bad section number",
    );
    refused_at(
        GAMMA,
        "MF5='PB'",
        &format!("MF{}='PB'", MAX_MFS + 1),
        &format!("limit of {MAX_MFS}"),
    );
    // A list longer than the limit is refused on its line without reading all of it.
    let long = vec!["1"; MAX_MF_PARAMS + 1].join(" ");
    refused_at(
        SUGENO,
        "[1.5 -2 4]",
        &format!("[{long}]"),
        &format!("limit of {MAX_MF_PARAMS}"),
    );
    let long = vec!["1"; 1_000_000].join(" ");
    refused_at(GAMMA, "[-1.5 -1 -0.5]", &format!("[{long}]"), "limit");
}

#[test]
fn ranges_and_parameters_beyond_the_magnitude_limit_are_refused() {
    for range in ["[-1e308 1e308]", "[0 1e13]", "[-1.7976931348623157e308 0]"] {
        refused_at(
            GAMMA,
            "Range=[10 90]",
            &format!("Range={range}"),
            "exceeds the limit of 1e12",
        );
    }
    refused_at(GAMMA, "Range=[10 90]", "Range=[10 inf]", "not finite");
    refused_at(
        GAMMA,
        "[-1.5 -1 -0.5]",
        "[-1.5 -1 1e13]",
        "exceeds the limit of 1e12",
    );
    // At the limit the system builds and evaluates to finite values.
    let wide = GAMMA
        .replacen("Range=[10 90]", "Range=[-1e12 1e12]", 1)
        .replacen("[-10 10 30]", "[-1e12 -1e12 30]", 1)
        .replacen("[70 90 110]", "[70 1e12 1e12]", 1);
    let fis = Fis::from_fis_str(&wide).unwrap();
    for x in [[-1.0, -1.0], [0.0, 0.3], [1.0, 1.0]] {
        let y = fis.evaluate(&x).unwrap();
        assert!(
            y[0].is_finite() && y[0].abs() <= MAX_ABS_VALUE,
            "{x:?}: {y:?}"
        );
    }
    // Systems built in code: the same bound.
    let mut def = fis.into_definition();
    def.outputs[0].range = (-1e308, 1e308);
    assert!(matches!(
        Fis::new(def.clone()),
        Err(FuzzyError::InvalidRange { .. })
    ));
    def.outputs[0].range = (-1e12, 1e12);
    def.outputs[0].mfs[0].mf = MembershipFunction::Trimf([-2e12, -1e12, 30.0]);
    assert!(matches!(
        Fis::new(def),
        Err(FuzzyError::InvalidMembership { .. })
    ));
}

/// A one-input, one-output system with `n_in` inputs of one MF each and `n_mfs` output sets.
fn wide_system(n_in: usize, n_mfs: usize, n_out: usize) -> FisDefinition {
    let mut def = FisDefinition::mamdani("wide");
    let tri = |k: usize| NamedMf::new(format!("m{k}"), MembershipFunction::Trimf([0.0, 0.5, 1.0]));
    def.inputs = (0..n_in)
        .map(|i| Variable::new(format!("x{i}"), (0.0, 1.0), vec![tri(0)]))
        .collect();
    def.outputs = (0..n_out)
        .map(|i| Variable::new(format!("y{i}"), (0.0, 1.0), (0..n_mfs).map(tri).collect()))
        .collect();
    def.rules = vec![Rule::and(vec![1; n_in], vec![1; n_out])];
    def
}

#[test]
fn systems_built_in_code_respect_the_count_limits() {
    assert!(Fis::new(wide_system(MAX_INPUTS, 1, 1)).is_ok());
    let too_large = |def: FisDefinition| match Fis::new(def) {
        Err(FuzzyError::TooLarge { what, value, limit }) => (what, value, limit),
        other => panic!("expected TooLarge, got {other:?}"),
    };
    assert_eq!(
        too_large(wide_system(MAX_INPUTS + 1, 1, 1)),
        ("inputs", MAX_INPUTS + 1, MAX_INPUTS)
    );
    assert_eq!(
        too_large(wide_system(1, 1, MAX_OUTPUTS + 1)),
        ("outputs", MAX_OUTPUTS + 1, MAX_OUTPUTS)
    );
    assert_eq!(too_large(wide_system(1, MAX_MFS + 1, 1)).1, MAX_MFS + 1);
    let mut def = wide_system(1, 1, 1);
    def.rules = vec![def.rules[0].clone(); MAX_RULES + 1];
    assert_eq!(too_large(def), ("rules", MAX_RULES + 1, MAX_RULES));
    // 20 outputs × 100 MFs × 100000 points is more than the sample budget.
    let mut def = wide_system(1, MAX_MFS, 20);
    def.defuzz = Defuzz::Centroid { points: MAX_POINTS };
    let (_, value, limit) = too_large(def);
    assert_eq!(
        (value, limit),
        (20 * MAX_MFS * MAX_POINTS, MAX_OUTPUT_SAMPLES)
    );
    // Many inputs with one set each still evaluate at once (no 2ⁿ combination loop).
    let fis = Fis::new(wide_system(MAX_INPUTS, 1, 1)).unwrap();
    let start = Instant::now();
    let y = fis.evaluate(&vec![0.5; MAX_INPUTS]).unwrap();
    assert!((y[0] - 0.5).abs() < 1e-12, "{y:?}");
    assert!(start.elapsed() < Duration::from_secs(1));
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let with_bom = format!("\u{feff}{GAMMA}");
    let a = Fis::from_fis_str(&with_bom).unwrap();
    let b = Fis::from_fis_str(GAMMA).unwrap();
    assert_eq!(a.definition(), b.definition());
    let dir = std::env::temp_dir().join(format!("stewart-fuzzy-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bom.fis");
    std::fs::write(&p, with_bom.as_bytes()).unwrap();
    assert_eq!(&std::fs::read(&p).unwrap()[..3], b"\xef\xbb\xbf");
    assert_eq!(Fis::read_file(&p).unwrap().definition(), b.definition());
    // Only at the start: a BOM inside the text is not blank space.
    assert!(Fis::from_fis_str(&GAMMA.replacen("[Rules]", "\u{feff}[Rules]", 1)).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn endless_and_oversized_files_are_refused_quickly() {
    let start = Instant::now();
    let e = Fis::read_file(Path::new("/dev/zero")).unwrap_err();
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(e.line, 0);
    let text = e.to_string();
    assert!(text.starts_with("/dev/zero: "), "{text}");
    assert!(text.contains("limit of 64 MiB"), "{text}");
    assert_eq!(MAX_FIS_FILE_BYTES, 64 << 20);
    // The cause is stated once: no repeated file name, no ":0:".
    assert_eq!(text.matches("/dev/zero").count(), 1, "{text}");
    let e = Fis::read_file(Path::new("/nonexistent/x.fis")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "/nonexistent/x.fis: cannot read: No such file or directory (os error 2)"
    );
}

#[test]
fn quoted_input_in_errors_is_clipped() {
    let token = "x".repeat(1_000_000);
    for text in [
        GAMMA.replacen("Version=1.0", &format!("{token}=1"), 1),
        GAMMA.replacen("[Rules]", &format!("[{token}]"), 1),
        GAMMA.replacen("AndMethod='min'", &format!("AndMethod='{token}'"), 1),
        GAMMA.replacen("[-1.5 -1 -0.5]", &format!("[-1.5 {token} -0.5]"), 1),
        GAMMA.replacen("NumRules=25", &format!("NumRules={token}"), 1),
        GAMMA.replacen("Name='gamma'", &format!("Name='{token}#'"), 1),
        GAMMA.replacen("1 1, 3 (1) : 1", &format!("1 1, 3 (1) : {token}"), 1),
        format!("{token}\n{GAMMA}"),
    ] {
        let e = err(&text);
        let shown = e.to_string();
        assert!(
            shown.len() < 600,
            "{} bytes: {}",
            shown.len(),
            &shown[..300]
        );
        if shown.contains("xxx") {
            // About 200 characters of the token, and a mark that it was cut.
            assert!(shown.contains(&format!("{}…", "x".repeat(190))), "{shown}");
            assert!(!shown.contains(&"x".repeat(201)), "{shown}");
        }
    }
}
