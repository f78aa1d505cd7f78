//! `.fis` parsing: tolerant layout, malformed files with line numbers, and no panics on
//! arbitrary or mutated text.

use proptest::prelude::*;
use stewart_fuzzy::{Fis, FisFileError};

const GAMMA: &str = include_str!("data/paper_gamma.fis");
const MAMDANI: &str = include_str!("data/general_mamdani.fis");
const SUGENO: &str = include_str!("data/general_sugeno.fis");

/// The 1-based line of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn err(text: &str) -> FisFileError {
    Fis::from_fis_str(text).expect_err("the file is malformed")
}

#[test]
fn comments_blank_lines_and_spaces_are_tolerated() {
    let messy = MAMDANI
        .replace("NumInputs=2", "  NumInputs = 2   % two inputs")
        .replace("[Input1]", "# first input\n\n[Input1]   ")
        .replace(
            "MF1='low':'trapmf',[-1 0 2 5]",
            "MF1 = 'low' : 'trapmf' , [-1, 0, 2, 5]  # comment",
        )
        .replace("1 1, 1 3 (1) : 1", "  1 1 ,  1 3  ( 1 )  :  1  % rule one");
    let a = Fis::from_fis_str(&messy).unwrap();
    let b = Fis::from_fis_str(MAMDANI).unwrap();
    assert_eq!(a.definition(), b.definition());
    // A comment character inside a quoted name is part of the name only when quoted.
    assert!(Fis::from_fis_str(&GAMMA.replace("Name='gamma'", "Name='gamma' % the gain")).is_ok());
}

#[test]
fn malformed_files_report_line_and_reason() {
    let cases: Vec<(String, usize, &str)> = vec![
        // truncated in the middle of the rules
        (
            GAMMA
                .lines()
                .take(line_of(GAMMA, "2 3, 2"))
                .collect::<Vec<_>>()
                .join("\n"),
            line_of(GAMMA, "2 3, 2"),
            "NumRules=25",
        ),
        // wrong MF count
        (
            GAMMA.replacen("NumMFs=5", "NumMFs=4", 1),
            line_of(GAMMA, "MF5='PB'"),
            "MF5",
        ),
        // unknown MF type
        (
            GAMMA.replacen("'trimf'", "'trianglemf'", 1),
            line_of(GAMMA, "MF1='NB'"),
            "unknown membership function type",
        ),
        // bad number
        (
            GAMMA.replacen("[-1.5 -1 -0.5]", "[-1.5 -1x -0.5]", 1),
            line_of(GAMMA, "MF1='NB'"),
            "not a number",
        ),
        // wrong parameter count
        (
            GAMMA.replacen("[-1.5 -1 -0.5]", "[-1.5 -1]", 1),
            line_of(GAMMA, "MF1='NB'"),
            "needs 3 parameters",
        ),
        // unordered triangle
        (
            GAMMA.replacen("[-1.5 -1 -0.5]", "[-1 -1.5 -0.5]", 1),
            line_of(GAMMA, "MF1='NB'"),
            "a <= b <= c",
        ),
        // antecedent index out of range
        (
            GAMMA.replacen("1 1, 3 (1) : 1", "6 1, 3 (1) : 1", 1),
            line_of(GAMMA, "1 1, 3 (1)"),
            "antecedent 1 = 6",
        ),
        // consequent index out of range
        (
            GAMMA.replacen("1 2, 1 (1) : 1", "1 2, -7 (1) : 1", 1),
            line_of(GAMMA, "1 2, 1 (1)"),
            "consequent 1 = -7",
        ),
        // too few indices in a rule
        (
            GAMMA.replacen("1 3, 2 (1) : 1", "1, 2 (1) : 1", 1),
            line_of(GAMMA, "1 3, 2 (1)"),
            "1 antecedents for 2 inputs",
        ),
        // bad connection
        (
            GAMMA.replacen("1 4, 1 (1) : 1", "1 4, 1 (1) : 3", 1),
            line_of(GAMMA, "1 4, 1 (1)"),
            "connection",
        ),
        // weight out of range
        (
            GAMMA.replacen("1 5, 3 (1) : 1", "1 5, 3 (1.5) : 1", 1),
            line_of(GAMMA, "1 5, 3 (1)"),
            "weight",
        ),
        // NumInputs larger than the sections present
        (
            GAMMA.replacen("NumInputs=2", "NumInputs=3", 1),
            line_of(GAMMA, "NumInputs"),
            "missing section [Input3]",
        ),
        // unknown method
        (
            GAMMA.replacen("AndMethod='min'", "AndMethod='minimum'", 1),
            line_of(GAMMA, "AndMethod"),
            "unknown AND method",
        ),
        // bad range
        (
            GAMMA.replacen("Range=[10 90]", "Range=[90 10]", 1),
            line_of(GAMMA, "[Output1]"),
            "lo < hi",
        ),
        (
            GAMMA.replacen("Range=[10 90]", "Range=[10]", 1),
            line_of(GAMMA, "Range=[10 90]"),
            "Range needs 2 numbers",
        ),
        // unknown section and key
        (
            GAMMA.replacen("[Rules]", "[Rulez]", 1),
            line_of(GAMMA, "[Rules]"),
            "unknown section",
        ),
        (
            GAMMA.replacen("Version=1.0", "Verzion=1.0", 1),
            line_of(GAMMA, "Version"),
            "unknown key",
        ),
        // duplicate MF
        (
            GAMMA.replacen("MF2='NS'", "MF1='NS'", 1),
            line_of(GAMMA, "MF2='NS'"),
            "defined twice",
        ),
        // Sugeno: linear output with the wrong number of coefficients
        (
            SUGENO.replacen("[1.5 -2 4]", "[1.5 4]", 1),
            line_of(SUGENO, "MF2='l1'"),
            "needs 3 coefficients",
        ),
        // Mamdani output with a Sugeno function
        (
            MAMDANI.replacen("'trimf',[-0.5 0 0.5]", "'constant',[0.5]", 1),
            line_of(MAMDANI, "[Output1]"),
            "not allowed",
        ),
        // text before the first section
        (format!("hello\n{GAMMA}"), 1, "before the first section"),
        // non-finite
        (
            GAMMA.replacen("[-1.5 -1 -0.5]", "[-1.5 inf -0.5]", 1),
            line_of(GAMMA, "MF1='NB'"),
            "not finite",
        ),
    ];
    for (text, line, reason) in cases {
        let e = err(&text);
        assert_eq!(e.line, line, "expected line {line} for '{reason}', got {e}");
        assert!(
            e.reason.contains(reason),
            "expected '{reason}' in '{}'",
            e.reason
        );
    }
}

#[test]
fn missing_file_is_an_io_error_naming_the_file() {
    let e = Fis::read_file(std::path::Path::new("/nonexistent/x.fis")).unwrap_err();
    assert_eq!(e.line, 0);
    assert!(e.to_string().contains("/nonexistent/x.fis"), "{e}");
}

#[test]
fn empty_and_header_only_files_are_errors() {
    assert!(Fis::from_fis_str("").is_err());
    assert!(Fis::from_fis_str("[System]\nName='x'\n").is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        let _ = Fis::from_fis_str(&text);
    }

    #[test]
    fn structured_garbage_never_panics(parts in prop::collection::vec(prop_oneof![
        Just("[System]\n".to_string()), Just("[Input1]\n".to_string()), Just("[Output1]\n".to_string()),
        Just("[Rules]\n".to_string()), Just("NumInputs=1\n".to_string()), Just("NumOutputs=1\n".to_string()),
        Just("NumRules=1\n".to_string()), Just("NumMFs=1\n".to_string()), Just("Range=[0 1]\n".to_string()),
        Just("MF1='a':'trimf',[0 0.5 1]\n".to_string()), Just("1, 1 (1) : 1\n".to_string()),
        Just("Type='sugeno'\n".to_string()), Just("MF1='a':'linear',[1 2]\n".to_string()),
        "[ -~]{0,20}\n",
    ], 0..30)) {
        let _ = Fis::from_fis_str(&parts.concat());
    }

    #[test]
    fn mutated_valid_files_never_panic(
        which in 0..3usize,
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0..3u8), 1..8),
    ) {
        let mut bytes = [GAMMA, MAMDANI, SUGENO][which].as_bytes().to_vec();
        for (at, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => { bytes.remove(i); }
                _ => bytes.insert(i, byte),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(fis) = Fis::from_fis_str(&text) {
            // Whatever parsed is a valid system that evaluates without panicking.
            let x: Vec<f64> = fis.inputs().iter().map(|v| 0.5 * (v.range.0 + v.range.1)).collect();
            let y = fis.evaluate(&x).unwrap();
            prop_assert!(y.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn mutated_counts_never_panic(
        which in 0..3usize,
        edits in prop::collection::vec((0..7usize, 0..COUNTS.len()), 1..4),
        bytes in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..3),
    ) {
        let mut text = [GAMMA, MAMDANI, SUGENO][which].to_string();
        for (key, value) in edits {
            text = set_count(&text, COUNT_KEYS[key], COUNTS[value]);
        }
        let mut raw = text.into_bytes();
        for (at, byte) in bytes {
            let i = at.index(raw.len());
            raw[i] = byte;
        }
        let text = String::from_utf8_lossy(&raw);
        let start = std::time::Instant::now();
        match Fis::from_fis_str(&text) {
            Ok(fis) => {
                let x: Vec<f64> = fis.inputs().iter().map(|v| v.range.0).collect();
                // Ok or a typed error (e.g. an overflowing output), never a panic.
                if let Ok(y) = fis.evaluate(&x) {
                    prop_assert!(y.iter().all(|v| v.is_finite()));
                }
            }
            Err(e) => prop_assert!(e.line > 0, "{e}"),
        }
        prop_assert!(start.elapsed() < std::time::Duration::from_secs(5));
    }
}

/// Keys whose value is a count or a section number.
const COUNT_KEYS: [&str; 7] = [
    "NumInputs=",
    "NumOutputs=",
    "NumRules=",
    "NumMFs=",
    "DefuzzPoints=",
    "[Input",
    "[Output",
];

/// Counts to put there: small, at and past the limits, 10⁹, 2⁶⁴ − 1 and 2⁶⁴.
const COUNTS: [&str; 10] = [
    "0",
    "1",
    "3",
    "64",
    "65",
    "100001",
    "1000000000",
    "18446744073709551615",
    "18446744073709551616",
    "-1",
];

/// `text` with the value after the first `key` set to `value` (a `DefuzzPoints` line is
/// added to `[System]` when the file has none).
fn set_count(text: &str, key: &str, value: &str) -> String {
    let Some(at) = text.find(key) else {
        return text.replacen("[System]\n", &format!("[System]\n{key}{value}\n"), 1);
    };
    let start = at + key.len();
    let end = start
        + text[start..]
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(text.len() - start);
    format!("{}{value}{}", &text[..start], &text[end..])
}
