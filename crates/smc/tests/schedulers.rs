//! Gain schedulers: positivity of α and Γ, and all-M rules reproducing the fixed gains.

use nalgebra::Vector6;
use proptest::prelude::*;
use stewart_fuzzy::paper;
use stewart_smc::{FixedGains, FuzzyGains, FuzzyScaling, GainScheduler};

fn paper_fuzzy(alpha: bool, gamma: bool) -> FuzzyGains {
    let a = alpha.then(|| paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE).unwrap());
    let g = gamma.then(|| paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap());
    FuzzyGains::new(FixedGains::paper(), a, g, FuzzyScaling::default()).unwrap()
}

fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1.0..=1.0f64,
        -1e6..=1e6f64,
        proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
    ]
}

proptest! {
    /// The scheduled α and Γ are strictly positive for any finite e and ė.
    #[test]
    fn scheduled_gains_are_positive(
        e in proptest::array::uniform6(any_finite()),
        ed in proptest::array::uniform6(any_finite()),
    ) {
        let mut s = paper_fuzzy(true, true);
        let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
        s.gains(&Vector6::from(e), &Vector6::from(ed), &mut a, &mut g).unwrap();
        prop_assert!(a.iter().all(|v| *v > 0.0 && v.is_finite()), "alpha {a:?}");
        prop_assert!(g.iter().all(|v| *v > 0.0 && v.is_finite()), "gamma {g:?}");
        prop_assert!(a.iter().all(|v| (1.0..=9.0).contains(v)));
        prop_assert!(g.iter().all(|v| (10.0..=90.0).contains(v)));
    }

    /// All-M rule bases give α = 5 and Γ = 50 (the fixed SMC) to 1e-12.
    #[test]
    fn all_medium_rules_reproduce_fixed_gains(
        e in proptest::array::uniform6(-0.2..=0.2f64),
        ed in proptest::array::uniform6(-1.0..=1.0f64),
    ) {
        let a = paper::alpha_system(paper::ALPHA_RANGE, &paper::ALL_MEDIUM).unwrap();
        let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::ALL_MEDIUM).unwrap();
        let mut s = FuzzyGains::new(FixedGains::paper(), Some(a), Some(g), FuzzyScaling::default()).unwrap();
        let (mut al, mut ga) = (Vector6::zeros(), Vector6::zeros());
        s.gains(&Vector6::from(e), &Vector6::from(ed), &mut al, &mut ga).unwrap();
        prop_assert!((al - Vector6::repeat(5.0)).amax() <= 1e-12, "{al:?}");
        prop_assert!((ga - Vector6::repeat(50.0)).amax() <= 1e-12, "{ga:?}");
    }
}

/// A gain without a system keeps its fixed value; masked channels keep both.
#[test]
fn missing_systems_and_masked_channels_keep_fixed_gains() {
    let mut s = paper_fuzzy(false, true).with_channels([false, false, false, true, true, true]);
    let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
    let e = Vector6::repeat(0.03);
    let ed = Vector6::repeat(-0.05);
    s.gains(&e, &ed, &mut a, &mut g).unwrap();
    assert_eq!(a, Vector6::repeat(5.0));
    assert_eq!(
        g.fixed_rows::<3>(0).into_owned(),
        nalgebra::Vector3::repeat(50.0)
    );
    assert!(g.fixed_rows::<3>(3).iter().all(|v| *v != 50.0));
}

/// Non-finite errors are refused, not turned into NaN gains.
#[test]
fn non_finite_error_is_refused() {
    let mut s = paper_fuzzy(true, true);
    let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
    let mut e = Vector6::zeros();
    e[4] = f64::INFINITY;
    assert!(s.gains(&e, &Vector6::zeros(), &mut a, &mut g).is_err());
}

/// A system with the wrong number of inputs is refused with a clear error.
#[test]
fn wrong_shape_system_is_refused() {
    let one_input = stewart_fuzzy::Fis::from_fis_str(&one_input_fis()).unwrap();
    let err = FuzzyGains::new(
        FixedGains::paper(),
        None,
        Some(one_input),
        FuzzyScaling::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("2 inputs"), "{err}");
}

fn one_input_fis() -> String {
    "[System]\nName='g1'\nType='mamdani'\nVersion=1.0\nNumInputs=1\nNumOutputs=1\nNumRules=2\n\
     AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\n\
     [Input1]\nName='e'\nRange=[-1 1]\nNumMFs=2\nMF1='N':'trimf',[-2 -1 1]\nMF2='P':'trimf',[-1 1 2]\n\n\
     [Output1]\nName='gamma'\nRange=[10 90]\nNumMFs=2\nMF1='L':'trimf',[-10 10 50]\nMF2='H':'trimf',[50 90 130]\n\n\
     [Rules]\n1, 1 (1) : 1\n2, 2 (1) : 1\n"
        .to_string()
}

/// A Sugeno system whose constant lies outside its declared range is caught at run time.
#[test]
fn a_negative_scheduled_gain_is_an_error() {
    let text = "[System]\nName='neg'\nType='sugeno'\nVersion=1.0\nNumInputs=2\nNumOutputs=1\n\
        NumRules=1\nAndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\n\
        DefuzzMethod='wtaver'\n\n[Input1]\nName='e'\nRange=[-1 1]\nNumMFs=1\n\
        MF1='any':'trimf',[-3 0 3]\n\n[Input2]\nName='e_dot'\nRange=[-1 1]\nNumMFs=1\n\
        MF1='any':'trimf',[-3 0 3]\n\n[Output1]\nName='gamma'\nRange=[10 90]\nNumMFs=1\n\
        MF1='c':'constant',[-50]\n\n[Rules]\n1 1, 1 (1) : 1\n";
    let fis = stewart_fuzzy::Fis::from_fis_str(text).unwrap();
    let mut s = FuzzyGains::new(
        FixedGains::paper(),
        None,
        Some(fis),
        FuzzyScaling::default(),
    )
    .unwrap();
    let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
    let err = s
        .gains(&Vector6::zeros(), &Vector6::zeros(), &mut a, &mut g)
        .unwrap_err();
    assert!(
        matches!(
            err,
            stewart_smc::SmcError::NonPositiveGain {
                which: "gamma",
                channel: 0,
                ..
            }
        ),
        "{err}"
    );
}
