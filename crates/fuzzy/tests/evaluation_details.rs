//! Details of reading and evaluating a system that the property tests do not reach: a
//! second output's consequents, gauss2mf's right half, triangles that nearly form a
//! partition, comment characters inside quotes, and the last membership function allowed.

use stewart_fuzzy::limits::MAX_MFS;
use stewart_fuzzy::{Fis, MembershipFunction};

/// A Sugeno system of one input `x` on `range` with the membership functions `mfs` (one rule
/// per function, rule k choosing output constant k), defuzzified by `defuzz`.
fn one_input(range: &str, mfs: &[&str], constants: &[f64], defuzz: &str) -> Fis {
    let n = mfs.len();
    let mut text = format!(
        "[System]\nName='t'\nType='sugeno'\nVersion=2.0\nNumInputs=1\nNumOutputs=1\n\
         NumRules={n}\nAndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\n\
         DefuzzMethod='{defuzz}'\n\n[Input1]\nName='x'\nRange={range}\nNumMFs={n}\n"
    );
    for (k, mf) in mfs.iter().enumerate() {
        text += &format!("MF{}='m{}':{mf}\n", k + 1, k + 1);
    }
    text += &format!("\n[Output1]\nName='y'\nRange=[0 100]\nNumMFs={n}\n");
    for (k, c) in constants.iter().enumerate() {
        text += &format!("MF{}='c{}':'constant',[{c}]\n", k + 1, k + 1);
    }
    text += "\n[Rules]\n";
    for k in 1..=n {
        text += &format!("{k}, {k} (1) : 1\n");
    }
    Fis::from_fis_str(&text).unwrap()
}

/// Each output reads its own column of the rule table.
#[test]
fn a_second_output_uses_its_own_consequents() {
    let text = "[System]\nName='two'\nType='sugeno'\nVersion=2.0\nNumInputs=1\nNumOutputs=2\n\
        NumRules=2\nAndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\n\
        DefuzzMethod='wtaver'\n\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=2\n\
        MF1='lo':'trimf',[-1 0 1]\nMF2='hi':'trimf',[0 1 2]\n\n\
        [Output1]\nName='a'\nRange=[0 100]\nNumMFs=2\nMF1='a1':'constant',[10]\nMF2='a2':'constant',[30]\n\n\
        [Output2]\nName='b'\nRange=[0 100]\nNumMFs=2\nMF1='b1':'constant',[50]\nMF2='b2':'constant',[90]\n\n\
        [Rules]\n1, 1 2 (1) : 1\n2, 2 1 (1) : 1\n";
    let fis = Fis::from_fis_str(text).unwrap();
    // At x = 0.25: μ = (0.75, 0.25); a = 0.75·10 + 0.25·30, b = 0.75·90 + 0.25·50.
    let y = fis.evaluate(&[0.25]).unwrap();
    assert!(
        (y[0] - 15.0).abs() < 1e-12 && (y[1] - 80.0).abs() < 1e-12,
        "{y:?}"
    );
}

/// gauss2mf is exp(−(x − c₁)²/2σ₁²) left of c₁, 1 between, exp(−(x − c₂)²/2σ₂²) right of c₂.
#[test]
fn gauss2mf_falls_on_each_side_with_its_own_width() {
    let mf = MembershipFunction::Gauss2mf([0.5, 1.0, 2.0, 3.0]);
    for (x, want) in [
        (0.5, (-0.5f64).exp()),
        (0.0, (-2.0f64).exp()),
        (1.0, 1.0),
        (2.0, 1.0),
        (3.0, 1.0),
        (5.0, (-0.5f64).exp()),
        (7.0, (-2.0f64).exp()),
    ] {
        assert!(
            (mf.eval(x) - want).abs() < 1e-15,
            "x = {x}: {} vs {want}",
            mf.eval(x)
        );
    }
}

/// Triangles that chain like a partition but whose last peak is inside the range are no
/// partition: right of that peak only the last triangle's falling edge counts.
#[test]
fn triangles_short_of_the_range_s_end_are_evaluated_as_they_are() {
    let fis = one_input(
        "[-1 1]",
        &[
            "'trimf',[-2 -1 0]",
            "'trimf',[-1 0 0.5]",
            "'trimf',[0 0.5 1]",
        ],
        &[10.0, 20.0, 40.0],
        "wtsum",
    );
    // Σ μ_k c_k by hand.
    for (x, want) in [
        (-0.5, 0.5 * 10.0 + 0.5 * 20.0),
        (0.25, 0.5 * 20.0 + 0.5 * 40.0),
        (0.8, 0.4 * 40.0),
        (0.9, 0.2 * 40.0),
    ] {
        let y = fis.evaluate(&[x]).unwrap()[0];
        assert!((y - want).abs() < 1e-12, "x = {x}: {y} vs {want}");
    }
}

/// Output triangles that chain like a partition but stop short of the range's end are no
/// partition: the sampled centroid is that of the aggregate sampled here at the 101 points
/// of the output range, and the exact one ∫yμ/∫μ integrated here (trapezoids on 4·10⁵
/// intervals, to 1e-9), with the last triangle's falling edge beyond its peak.
#[test]
fn output_triangles_short_of_the_range_s_end_are_taken_as_they_are() {
    let text = |defuzz: &str| {
        format!(
            "[System]\nName='m'\nType='mamdani'\nVersion=2.0\nNumInputs=1\nNumOutputs=1\n\
        NumRules=2\nAndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\n\
        DefuzzMethod='{defuzz}'\n\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=2\n\
        MF1='lo':'trimf',[-1 0 1]\nMF2='hi':'trimf',[0 1 2]\n\n[Output1]\nName='y'\n\
        Range=[-1 1]\nNumMFs=3\nMF1='n':'trimf',[-2 -1 0]\nMF2='z':'trimf',[-1 0 0.5]\n\
        MF3='p':'trimf',[0 0.5 1]\n\n[Rules]\n1, 1 (1) : 1\n2, 3 (1) : 1\n"
        )
    };
    let sampled = Fis::from_fis_str(&text("centroid")).unwrap();
    let exact = Fis::from_fis_str(&text("centroid_exact")).unwrap();
    let tri = |y: f64, a: f64, b: f64, c: f64| {
        if y <= a || y >= c {
            0.0
        } else if y <= b {
            (y - a) / (b - a)
        } else {
            (c - y) / (c - b)
        }
    };
    for x in [0.3, 0.6, 0.9] {
        let (lo, hi) = (1.0 - x, x);
        let mu = |y: f64| {
            f64::max(
                f64::min(lo, tri(y, -2.0, -1.0, 0.0)),
                f64::min(hi, tri(y, 0.0, 0.5, 1.0)),
            )
        };
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..101 {
            let y = -1.0 + 2.0 * k as f64 / 100.0;
            num += y * mu(y);
            den += mu(y);
        }
        let got = sampled.evaluate(&[x]).unwrap()[0];
        assert!(
            (got - num / den).abs() < 1e-12,
            "x = {x}: {got} vs {}",
            num / den
        );
        let n = 400_000;
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..=n {
            let y = -1.0 + 2.0 * k as f64 / n as f64;
            let w = if k == 0 || k == n { 0.5 } else { 1.0 };
            num += w * y * mu(y);
            den += w * mu(y);
        }
        let got = exact.evaluate(&[x]).unwrap()[0];
        assert!(
            (got - num / den).abs() < 1e-9,
            "exact, x = {x}: {got} vs {}",
            num / den
        );
    }
}

/// `#` and `%` start a comment only outside quotes: after a quoted value they are comments,
/// inside one they are the value's (and a name with them is refused for what it is).
#[test]
fn comment_characters_inside_quotes_are_text() {
    let system = |name: &str| {
        format!(
            "[System]\nName={name}\nType='sugeno'\nVersion=2.0\nNumInputs=1\n\
             NumOutputs=1\nNumRules=1\nAndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\n\
             AggMethod='sum'\nDefuzzMethod='wtaver'\n\n[Input1]\nName='x' # the input\n\
             Range=[0 1]\nNumMFs=1\nMF1='a':'trimf',[-1 0 1] % the only one\n\n[Output1]\n\
             Name='y'\nRange=[0 10]\nNumMFs=1\nMF1='c':'constant',[5]\n\n[Rules]\n1, 1 (1) : 1\n"
        )
    };
    let fis = Fis::from_fis_str(&system("'gain' % a comment")).unwrap();
    assert_eq!(fis.name(), "gain");
    assert_eq!(fis.definition().inputs[0].name, "x");
    for bad in ["'gain#1'", "'gain%1'"] {
        let e = Fis::from_fis_str(&system(bad)).unwrap_err();
        let c = &bad[5..6];
        assert_eq!(e.reason, format!("name {bad} contains '{c}'"), "{e}");
    }
}

/// A variable may have exactly MAX_MFS membership functions, the last keyed `MF100`.
#[test]
fn the_last_membership_function_allowed_is_read() {
    let mfs: Vec<String> = (0..MAX_MFS)
        .map(|k| format!("'trimf',[{} {} {}]", k as f64 - 1.0, k, k as f64 + 1.0))
        .collect();
    let refs: Vec<&str> = mfs.iter().map(|s| s.as_str()).collect();
    let constants: Vec<f64> = (0..MAX_MFS).map(|k| k as f64).collect();
    let range = format!("[0 {}]", MAX_MFS - 1);
    let fis = one_input(&range, &refs, &constants, "wtaver");
    assert_eq!(fis.definition().inputs[0].mfs.len(), MAX_MFS);
    let y = fis.evaluate(&[(MAX_MFS - 1) as f64]).unwrap()[0];
    assert_eq!(y, (MAX_MFS - 1) as f64);
}
