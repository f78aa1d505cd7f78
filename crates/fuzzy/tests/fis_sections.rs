//! `.fis` refusals placed on their line (survivors of `cargo mutants`, see MUTANTS.md): a
//! section beyond the count its `[System]` key states, and a defuzzification method that does
//! not fit the system's type, reported at the `DefuzzMethod` line rather than at `[System]`.

use stewart_fuzzy::{Fis, FisFileError};

const GAMMA: &str = include_str!("data/paper_gamma.fis");
const MAMDANI: &str = include_str!("data/general_mamdani.fis");
const SUGENO: &str = include_str!("data/general_sugeno.fis");

/// The 1-based line of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn refused(text: &str) -> FisFileError {
    Fis::from_fis_str(text).expect_err("the file is malformed")
}

/// The section of `text` that starts with the header `from`, up to the next header.
fn section<'a>(text: &'a str, from: &str) -> &'a str {
    let start = text.find(from).unwrap();
    let rest = &text[start + from.len()..];
    let end = rest
        .find("\n[")
        .map_or(text.len(), |e| start + from.len() + e + 1);
    &text[start..end]
}

#[test]
fn a_section_beyond_the_stated_count_is_refused_at_its_header() {
    // One output declared, two present: the copy of [Output1] appended as [Output2].
    let extra = section(GAMMA, "[Output1]").replacen("[Output1]", "[Output2]", 1);
    let two_outputs = format!("{GAMMA}\n{extra}");
    assert!(two_outputs.contains("NumOutputs=1"));
    let e = refused(&two_outputs);
    assert_eq!(e.line, line_of(&two_outputs, "[Output2]"), "{e}");
    assert_eq!(e.reason, "section [Output2] but NumOutputs=1", "{e}");

    // Two inputs present, one declared.
    let one_input = GAMMA.replacen("NumInputs=2", "NumInputs=1", 1);
    let e = refused(&one_input);
    assert_eq!(e.line, line_of(&one_input, "[Input2]"), "{e}");
    assert_eq!(e.reason, "section [Input2] but NumInputs=1", "{e}");

    // The unaltered files read.
    assert!(Fis::from_fis_str(GAMMA).is_ok());
}

#[test]
fn a_defuzzification_that_does_not_fit_the_type_is_refused_at_its_line() {
    let cases = [
        (
            MAMDANI.replacen("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'", 1),
            "wtaver and wtsum are for Sugeno systems",
        ),
        (
            SUGENO.replacen("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'", 1),
            "a Sugeno system needs wtaver or wtsum",
        ),
    ];
    for (text, why) in cases {
        let e = refused(&text);
        let line = line_of(&text, "DefuzzMethod");
        assert_ne!(line, line_of(&text, "[System]"));
        assert_eq!(e.line, line, "{e}");
        assert!(e.reason.contains(why), "{e}");
    }
}
