//! The coverage of an output's range by its membership functions: the bundled `.fis` files
//! are covered, one whose `Range` was widened without moving its sets is not.

use std::path::Path;

use stewart_fuzzy::Fis;
use stewart_fuzzy::coverage::{covered_span, short_outputs};

fn bundled() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/fis");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fis"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_bundled_systems_cover_their_output_ranges() {
    let files = bundled();
    assert!(files.len() >= 10, "{files:?}");
    for path in files {
        let fis = Fis::read_file(&path).unwrap();
        assert_eq!(short_outputs(&fis), [], "{}", path.display());
        let out = &fis.outputs()[0];
        assert_eq!(covered_span(out), Some(out.range), "{}", path.display());
    }
}

/// paper_alpha.fis with its output range widened from [1 9] to [1 20]: its last set VB,
/// trimf [7 9 11], is ≥ 0.5 up to 10, so [1, 10] is covered and [10, 20] is not.
#[test]
fn a_widened_range_is_reported_with_what_its_sets_cover() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/fis/paper_alpha.fis");
    let text = std::fs::read_to_string(path).unwrap();
    let output = text.find("[Output1]").unwrap();
    let (head, tail) = text.split_at(output);
    assert!(tail.contains("Range=[1 9]"));
    let widened = format!("{head}{}", tail.replacen("Range=[1 9]", "Range=[1 20]", 1));
    let fis = Fis::from_fis_str(&widened).unwrap();
    let short = short_outputs(&fis);
    assert_eq!(short.len(), 1);
    assert_eq!(short[0].output, 0);
    assert_eq!(short[0].name, "alpha");
    let (a, b) = short[0].covered.unwrap();
    assert_eq!(a, 1.0);
    // The sampling's resolution: 19 / 2000.
    assert!((b - 10.0).abs() <= 19.0 / 2000.0, "{b}");
    assert_eq!(
        short[0].to_string(),
        "output `alpha` has Range [1, 20], but its membership functions cover only [1.00, 10.00] \
         of it (where one is ≥ 0.5): its defuzzified value stays there; move the sets or narrow \
         the range"
    );
    // Widened by less than the 1 % tolerance at each end: no warning.
    let slight = format!(
        "{head}{}",
        tail.replacen("Range=[1 9]", "Range=[0.95 9.05]", 1)
    );
    assert_eq!(short_outputs(&Fis::from_fis_str(&slight).unwrap()), []);
    // Sets moved out of the range altogether.
    let outside = widened.replace("Range=[1 20]", "Range=[30 40]");
    let none = short_outputs(&Fis::from_fis_str(&outside).unwrap());
    assert_eq!(none[0].covered, None);
    assert!(
        none[0]
            .to_string()
            .contains("none of its membership functions reaches 0.5")
    );
}
