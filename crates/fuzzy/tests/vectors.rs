//! Every system of the reference vectors (GNU Octave fuzzy-logic-toolkit, MATLAB's discrete
//! centroid) reproduced row by row to 1e-9 absolute, by both the fast and the general path.

use std::path::PathBuf;
use stewart_fuzzy::{Fis, FuzzyInferenceSystem, paper};

const NAMES: [&str; 4] = [
    "paper_gamma",
    "paper_alpha",
    "general_mamdani",
    "general_sugeno",
];

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// (header, rows) of a vector CSV.
fn read_csv(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(data(name)).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn check(fis: &Fis, name: &str) {
    let (header, rows) = read_csv(&format!("{name}.csv"));
    let n = fis.num_inputs();
    let names: Vec<&str> = fis
        .input_names()
        .into_iter()
        .chain(fis.output_names())
        .collect();
    assert_eq!(header, names, "{name}: CSV header");
    assert_eq!(rows.len(), 441, "{name}: a 21x21 grid");
    let mut scratch = fis.new_scratch();
    let mut fast = vec![0.0; fis.num_outputs()];
    let mut general = vec![0.0; fis.num_outputs()];
    let mut worst = 0.0f64;
    for row in &rows {
        fis.evaluate_into(&row[..n], &mut fast, &mut scratch)
            .unwrap();
        fis.evaluate_general_into(&row[..n], &mut general, &mut scratch)
            .unwrap();
        for (k, expect) in row[n..].iter().enumerate() {
            let e = (fast[k] - expect).abs().max((general[k] - expect).abs());
            worst = worst.max(e);
            assert!(
                e < 1e-9,
                "{name} at {:?}: output {k} fast {} general {} expected {expect}",
                &row[..n],
                fast[k],
                general[k]
            );
        }
    }
    eprintln!("{name}: worst abs error {worst:e}");
}

#[test]
fn every_vector_file_is_reproduced() {
    for name in NAMES {
        let fis = Fis::read_file(&data(&format!("{name}.fis"))).unwrap();
        check(&fis, name);
    }
}

#[test]
fn paper_constructors_reproduce_the_vector_files() {
    let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
    let a = paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE).unwrap();
    assert!(g.uses_grid_fast_path() && a.uses_grid_fast_path());
    check(&g, "paper_gamma");
    check(&a, "paper_alpha");
    let from_file = Fis::read_file(&data("paper_gamma.fis")).unwrap();
    assert_eq!(from_file.definition(), g.definition());
    assert_eq!(paper::rule_table(&from_file), Some(paper::GAMMA_TABLE));
    let from_file = Fis::read_file(&data("paper_alpha.fis")).unwrap();
    assert_eq!(from_file.definition(), a.definition());
}

#[test]
fn written_files_reproduce_the_vectors() {
    for name in NAMES {
        let fis = Fis::read_file(&data(&format!("{name}.fis"))).unwrap();
        let again = Fis::from_fis_str(&fis.to_fis_string()).unwrap();
        assert_eq!(again.definition(), fis.definition(), "{name}");
        check(&again, name);
    }
}
