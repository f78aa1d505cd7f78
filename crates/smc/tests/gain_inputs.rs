//! How a gain system's inputs are found and fed: by name in either order, refused when the
//! names are wrong, warned of when their range is not the normalised [−1, 1], and a gain of
//! exactly zero refused at run time.

use nalgebra::Vector6;
use stewart_fuzzy::Fis;
use stewart_smc::{
    E_SCALE, EDOT_SCALE, FixedGains, FuzzyGains, FuzzyScaling, GainScheduler, SmcError,
    gain_input_order, gain_input_warnings,
};

/// A one-rule Sugeno gain system: inputs `first` and `second` on `range`, output the linear
/// function `linear` (coefficients of the inputs in their order, then the constant).
fn sugeno(first: &str, second: &str, range: &str, linear: [f64; 3]) -> Fis {
    let [a, b, c] = linear;
    let text = format!(
        "[System]\nName='lin'\nType='sugeno'\nVersion=1.0\nNumInputs=2\nNumOutputs=1\n\
         NumRules=1\nAndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\n\
         DefuzzMethod='wtaver'\n\n[Input1]\nName='{first}'\nRange={range}\nNumMFs=1\n\
         MF1='any':'trimf',[-3 0 3]\n\n[Input2]\nName='{second}'\nRange={range}\nNumMFs=1\n\
         MF1='any':'trimf',[-3 0 3]\n\n[Output1]\nName='gain'\nRange=[1 90]\nNumMFs=1\n\
         MF1='c':'linear',[{a} {b} {c}]\n\n[Rules]\n1 1, 1 (1) : 1\n"
    );
    Fis::from_fis_str(&text).unwrap()
}

fn gamma_of(fis: Fis, e: &Vector6<f64>, ed: &Vector6<f64>) -> Result<Vector6<f64>, SmcError> {
    let mut s = FuzzyGains::new(
        FixedGains::paper(),
        None,
        Some(fis),
        FuzzyScaling::default(),
    )?;
    let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
    s.gains(e, ed, &mut a, &mut g)?;
    Ok(g)
}

#[test]
fn inputs_are_found_by_name_in_either_order() {
    let range = "[-1 1]";
    assert_eq!(
        gain_input_order(&sugeno("e", "e_dot", range, [0.0, 0.0, 5.0])),
        Ok([0, 1])
    );
    assert_eq!(
        gain_input_order(&sugeno("E_dot", "E", range, [0.0, 0.0, 5.0])),
        Ok([1, 0])
    );
    let both = gain_input_order(&sugeno("e", "E", range, [0.0, 0.0, 5.0])).unwrap_err();
    assert_eq!(both, "its inputs are both named `e`, `E`");
    let other = gain_input_order(&sugeno("x", "e", range, [0.0, 0.0, 5.0])).unwrap_err();
    assert!(
        other.starts_with("its inputs are named `x`, `e`; a gain system needs"),
        "{other}"
    );
    assert!(
        gamma_of(
            sugeno("x", "e", range, [0.0, 0.0, 5.0]),
            &Vector6::zeros(),
            &Vector6::zeros()
        )
        .is_err()
    );
}

/// A third input is refused, even beside `e` and `e_dot`.
#[test]
fn a_system_with_a_third_input_is_refused() {
    let text = "[System]\nName='three'\nType='sugeno'\nVersion=1.0\nNumInputs=3\n\
        NumOutputs=1\nNumRules=1\nAndMethod='min'\nOrMethod='max'\nImpMethod='prod'\n\
        AggMethod='sum'\nDefuzzMethod='wtaver'\n\n[Input1]\nName='e'\nRange=[-1 1]\nNumMFs=1\n\
        MF1='any':'trimf',[-3 0 3]\n\n[Input2]\nName='e_dot'\nRange=[-1 1]\nNumMFs=1\n\
        MF1='any':'trimf',[-3 0 3]\n\n[Input3]\nName='x'\nRange=[-1 1]\nNumMFs=1\n\
        MF1='any':'trimf',[-3 0 3]\n\n[Output1]\nName='gain'\nRange=[1 90]\nNumMFs=1\n\
        MF1='c':'constant',[5]\n\n[Rules]\n1 1 1, 1 (1) : 1\n";
    let fis = Fis::from_fis_str(text).unwrap();
    let err = gain_input_order(&fis).unwrap_err();
    assert!(
        err.starts_with("its inputs are named `e`, `e_dot`, `x`;"),
        "{err}"
    );
}

/// The gain 10 + 5 ê + 2 ê̇ of the normalised inputs ê = e/e_scale, ê̇ = ė/ė_scale (clamped to
/// [−1, 1]) is the same whichever order the system lists its inputs in.
#[test]
fn a_system_that_lists_e_dot_first_is_fed_in_its_order() {
    let e = Vector6::from_fn(|i, _| E_SCALE[i] * (0.1 + 0.1 * i as f64));
    let ed = Vector6::from_fn(|i, _| EDOT_SCALE[i] * (-0.5 + 0.3 * i as f64));
    let direct = gamma_of(sugeno("e", "e_dot", "[-1 1]", [5.0, 2.0, 10.0]), &e, &ed).unwrap();
    let swapped = gamma_of(sugeno("e_dot", "e", "[-1 1]", [2.0, 5.0, 10.0]), &e, &ed).unwrap();
    for i in 0..6 {
        let (en, edn) = (e[i] / E_SCALE[i], (ed[i] / EDOT_SCALE[i]).clamp(-1.0, 1.0));
        let want = 10.0 + 5.0 * en + 2.0 * edn;
        assert!(
            (direct[i] - want).abs() < 1e-12,
            "channel {i}: {} vs {want}",
            direct[i]
        );
        assert!(
            (swapped[i] - want).abs() < 1e-12,
            "channel {i}: {} vs {want}",
            swapped[i]
        );
    }
}

#[test]
fn inputs_not_on_the_normalised_range_are_warned_of() {
    assert!(gain_input_warnings(&sugeno("e", "e_dot", "[-1 1]", [0.0, 0.0, 5.0])).is_empty());
    let w = gain_input_warnings(&sugeno("e", "e_dot", "[-2 2]", [0.0, 0.0, 5.0]));
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].starts_with("input `e` has range [-2, 2], but the scheduler feeds"),
        "{w:?}"
    );
    assert!(w[1].starts_with("input `e_dot` has range [-2, 2]"), "{w:?}");
}

/// A Sugeno system may return a value outside its declared range: exactly zero is no gain.
#[test]
fn a_gain_of_exactly_zero_is_refused() {
    let err = gamma_of(
        sugeno("e", "e_dot", "[-1 1]", [0.0, 0.0, 0.0]),
        &Vector6::zeros(),
        &Vector6::zeros(),
    )
    .unwrap_err();
    match err {
        SmcError::NonPositiveGain {
            which: "gamma",
            channel: 0,
            value,
        } => assert_eq!(value, 0.0),
        other => panic!("{other}"),
    }
}

/// Fixed gains are strictly positive: a zero, negative or non-finite entry is refused with its
/// name and index.
#[test]
fn a_fixed_gain_that_is_not_positive_is_refused() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut v = Vector6::repeat(5.0);
        v[4] = bad;
        for (alpha, gamma, name) in [
            (v, Vector6::repeat(50.0), "alpha"),
            (Vector6::repeat(5.0), v, "gamma"),
        ] {
            match FixedGains::new(alpha, gamma) {
                Err(SmcError::InvalidParameter { name: got, reason }) => {
                    assert_eq!(got, name);
                    assert!(
                        reason.starts_with(&format!("entry 4 is {bad};")),
                        "{reason}"
                    );
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}
