//! The paper's two 5×5 Mamdani gain systems (SPEC §3): inputs `e`, `e_dot` on [−1, 1] with
//! NB NS Z PS PB triangles, output VS S M B VB triangles, min/max/min/max/centroid.

use crate::errors::FuzzyError;
use crate::membership::MembershipFunction;
use crate::operators::{AggMethod, AndMethod, Defuzz, ImpMethod, OrMethod};
use crate::system::{Connection, Fis, FisDefinition, NamedMf, Rule, Variable};

/// A 5×5 table of consequent indices 1..=5 (VS, S, M, B, VB); rows e = NB…PB, columns ė = NB…PB.
pub type RuleTable = [[u8; 5]; 5];

/// Input term names, NB…PB.
pub const INPUT_TERMS: [&str; 5] = ["NB", "NS", "Z", "PS", "PB"];
/// Output term names, VS…VB.
pub const OUTPUT_TERMS: [&str; 5] = ["VS", "S", "M", "B", "VB"];

const VS: u8 = 1;
const S: u8 = 2;
const M: u8 = 3;
const B: u8 = 4;
const VB: u8 = 5;

/// The paper's tuned Γ rules (Table 1).
pub const GAMMA_TABLE: RuleTable = [
    [M, VS, S, VS, M],
    [VB, M, S, M, VB],
    [VB, B, S, B, VS],
    [VS, M, S, M, M],
    [M, M, VS, VS, M],
];

/// The paper's tuned α rules (Table 2).
pub const ALPHA_TABLE: RuleTable = [
    [M, VS, S, VS, M],
    [VB, M, S, M, VS],
    [VS, B, M, B, VS],
    [VB, M, B, M, M],
    [M, VS, VS, VS, M],
];

/// All rules M: the fuzzy system then reproduces the fixed gain (the range midpoint).
pub const ALL_MEDIUM: RuleTable = [[M; 5]; 5];

/// Output range of the α system, SPEC §3 (a decision of the SPEC).
pub const ALPHA_RANGE: (f64, f64) = (1.0, 9.0);
/// Output range of the Γ system, SPEC §3 (a decision of the SPEC).
pub const GAMMA_RANGE: (f64, f64) = (10.0, 90.0);

/// Five triangles with peaks spread evenly over `range`, half-width a quarter of it (50 % overlap).
fn five_triangles(range: (f64, f64), names: [&str; 5]) -> Vec<NamedMf> {
    let (lo, hi) = range;
    let step = (hi - lo) / 4.0;
    names
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let c = lo + k as f64 * step;
            NamedMf::new(*n, MembershipFunction::Trimf([c - step, c, c + step]))
        })
        .collect()
}

/// The 5×5 system with output `name` over `range` and consequents `table`.
pub fn gain_system(name: &str, range: (f64, f64), table: &RuleTable) -> Result<Fis, FuzzyError> {
    for (row, r) in table.iter().enumerate() {
        for (col, &value) in r.iter().enumerate() {
            if !(1..=5).contains(&value) {
                return Err(FuzzyError::InvalidTableEntry { row, col, value });
            }
        }
    }
    let input = |n: &str| Variable::new(n, (-1.0, 1.0), five_triangles((-1.0, 1.0), INPUT_TERMS));
    let mut rules = Vec::with_capacity(25);
    for (i, r) in table.iter().enumerate() {
        for (j, &c) in r.iter().enumerate() {
            rules.push(Rule {
                antecedents: vec![i as i32 + 1, j as i32 + 1],
                consequents: vec![c as i32],
                weight: 1.0,
                connection: Connection::And,
            });
        }
    }
    Fis::new(FisDefinition {
        name: name.to_string(),
        and_method: AndMethod::Min,
        or_method: OrMethod::Max,
        implication: ImpMethod::Min,
        aggregation: AggMethod::Max,
        defuzz: Defuzz::default(),
        inputs: vec![input("e"), input("e_dot")],
        outputs: vec![Variable::new(
            name,
            range,
            five_triangles(range, OUTPUT_TERMS),
        )],
        rules,
        ..FisDefinition::mamdani(name)
    })
}

/// The α system (sliding-surface slopes), output `alpha` over `range`.
pub fn alpha_system(range: (f64, f64), table: &RuleTable) -> Result<Fis, FuzzyError> {
    gain_system("alpha", range, table)
}

/// The Γ system (reaching gains), output `gamma` over `range`.
pub fn gamma_system(range: (f64, f64), table: &RuleTable) -> Result<Fis, FuzzyError> {
    gain_system("gamma", range, table)
}

/// Reads the 5×5 table back from a system of the paper's shape (2 inputs with 5 MFs, 1 output
/// with 5 MFs, exactly one AND rule of weight 1 per cell with a consequent in 1..=5).
pub fn rule_table(fis: &Fis) -> Option<RuleTable> {
    let d = fis.definition();
    if d.inputs.len() != 2
        || d.outputs.len() != 1
        || d.inputs.iter().any(|v| v.mfs.len() != 5)
        || d.outputs[0].mfs.len() != 5
        || d.rules.len() != 25
    {
        return None;
    }
    let mut table = [[0u8; 5]; 5];
    for r in &d.rules {
        let (a, b, c) = (r.antecedents[0], r.antecedents[1], r.consequents[0]);
        if r.connection != Connection::And
            || r.weight != 1.0
            || !(1..=5).contains(&a)
            || !(1..=5).contains(&b)
            || !(1..=5).contains(&c)
        {
            return None;
        }
        let cell = &mut table[a as usize - 1][b as usize - 1];
        if *cell != 0 {
            return None;
        }
        *cell = c as u8;
    }
    Some(table)
}

/// The table as in the paper's Tables 1–2: rows e = NB…PB, columns ė = NB…PB, terms VS…VB.
pub fn format_table(table: &RuleTable) -> String {
    let mut s = String::from("e \\ e_dot");
    for t in INPUT_TERMS {
        s.push_str(&format!(" {t:>3}"));
    }
    s.push('\n');
    for (i, row) in table.iter().enumerate() {
        s.push_str(&format!("{:<9}", INPUT_TERMS[i]));
        for &c in row {
            let name = OUTPUT_TERMS
                .get((c as usize).wrapping_sub(1))
                .copied()
                .unwrap_or("?");
            s.push_str(&format!(" {name:>3}"));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_match_the_spec() {
        // SPEC §3, Γ row Z: VB B S B VS; α row PS: VB M B M M.
        assert_eq!(GAMMA_TABLE[2], [5, 4, 2, 4, 1]);
        assert_eq!(ALPHA_TABLE[3], [5, 3, 4, 3, 3]);
    }

    #[test]
    fn rule_table_round_trips() {
        let g = gamma_system(GAMMA_RANGE, &GAMMA_TABLE).unwrap();
        assert_eq!(rule_table(&g), Some(GAMMA_TABLE));
        assert!(gamma_system(GAMMA_RANGE, &[[0; 5]; 5]).is_err());
    }

    #[test]
    fn all_medium_gives_the_fixed_gain() {
        let g = gamma_system(GAMMA_RANGE, &ALL_MEDIUM).unwrap();
        for &(e, ed) in &[(0.0, 0.0), (0.3, -0.7), (1.0, 1.0), (-0.25, 0.9)] {
            let out = g.evaluate(&[e, ed]).unwrap();
            assert!((out[0] - 50.0).abs() < 1e-12, "{e} {ed}: {}", out[0]);
        }
    }

    #[test]
    fn format_table_prints_terms() {
        let t = format_table(&GAMMA_TABLE);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 6);
        assert!(lines[0].contains("NB") && lines[0].contains("PB"));
        assert_eq!(
            lines[3].split_whitespace().collect::<Vec<_>>(),
            ["Z", "VB", "B", "S", "B", "VS"]
        );
    }
}
