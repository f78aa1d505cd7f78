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

mod any_system {
    //! Positivity for any valid gain system (SPEC §3): random `.fis` systems with any MF
    //! shapes, any rule tables (NOT, don't-care, OR, weights), any operators and
    //! defuzzification, and an output range above 0, written to `.fis` text and read back.

    use super::*;
    use stewart_fuzzy::strategies::membership_function;
    use stewart_fuzzy::{
        AggMethod, AndMethod, Connection, Defuzz, Fis, FisDefinition, FisKind, ImpMethod,
        MembershipFunction, NamedMf, OrMethod, Rule, Variable,
    };
    use stewart_smc::SmcError;

    fn variable(name: &'static str, range: (f64, f64)) -> impl Strategy<Value = Variable> {
        prop::collection::vec(membership_function(range), 1..5).prop_map(move |mfs| {
            let mfs = mfs
                .into_iter()
                .enumerate()
                .map(|(k, m)| NamedMf::new(format!("mf{}", k + 1), m))
                .collect();
            Variable::new(name, range, mfs)
        })
    }

    /// An output range [lo, hi] with 0 < lo < hi (lo down to 1e-6).
    fn positive_range() -> impl Strategy<Value = (f64, f64)> {
        (-6.0..2.0f64, 0.01..100.0f64).prop_map(|(l, w)| {
            let lo = 10f64.powf(l);
            (lo, lo + w)
        })
    }

    fn rules(n_e: usize, n_ed: usize, n_out: usize, negate: bool) -> BoxedStrategy<Vec<Rule>> {
        let (n_e, n_ed, n_out) = (n_e as i32, n_ed as i32, n_out as i32);
        let out = if negate { -n_out..=n_out } else { 1..=n_out };
        prop::collection::vec(
            (
                -n_e..=n_e,
                -n_ed..=n_ed,
                out,
                prop_oneof![Just(1.0), 0.0..=1.0f64],
                any::<bool>(),
            )
                .prop_map(|(a, b, c, weight, and)| Rule {
                    antecedents: vec![if a == 0 && b == 0 { 1 } else { a }, b],
                    consequents: vec![c],
                    weight,
                    connection: if and { Connection::And } else { Connection::Or },
                }),
            1..26,
        )
        .boxed()
    }

    fn operators() -> impl Strategy<Value = (AndMethod, OrMethod, ImpMethod)> {
        (
            prop_oneof![Just(AndMethod::Min), Just(AndMethod::Prod)],
            prop_oneof![Just(OrMethod::Max), Just(OrMethod::Probor)],
            prop_oneof![Just(ImpMethod::Min), Just(ImpMethod::Prod)],
        )
    }

    /// A Mamdani gain system: inputs `e`, `e_dot` on [−1, 1], one output on a positive range.
    fn mamdani() -> impl Strategy<Value = Fis> {
        (
            variable("e", (-1.0, 1.0)),
            variable("e_dot", (-1.0, 1.0)),
            positive_range().prop_flat_map(|r| variable("gain", r)),
            operators(),
            prop_oneof![
                Just(AggMethod::Max),
                Just(AggMethod::Sum),
                Just(AggMethod::Probor)
            ],
            prop_oneof![
                (2..300usize).prop_map(|points| Defuzz::Centroid { points }),
                Just(Defuzz::default()),
                Just(Defuzz::CentroidExact),
                Just(Defuzz::Bisector { points: 101 }),
                Just(Defuzz::Mom { points: 101 }),
                Just(Defuzz::Som { points: 51 }),
                Just(Defuzz::Lom { points: 101 }),
            ],
        )
            .prop_flat_map(|(e, ed, out, ops, agg, defuzz)| {
                let r = rules(e.mfs.len(), ed.mfs.len(), out.mfs.len(), true);
                (Just((e, ed, out, ops, agg, defuzz)), r)
            })
            .prop_filter_map(
                "the exact centroid needs piecewise-linear outputs",
                |((e, ed, out, (and, or, imp), agg, defuzz), rules)| {
                    Fis::new(FisDefinition {
                        and_method: and,
                        or_method: or,
                        implication: imp,
                        aggregation: agg,
                        defuzz,
                        inputs: vec![e, ed],
                        outputs: vec![out],
                        rules,
                        ..FisDefinition::mamdani("generated")
                    })
                    .ok()
                },
            )
    }

    /// A Sugeno gain system whose constants lie in its positive output range (weighted average).
    fn sugeno() -> impl Strategy<Value = Fis> {
        (
            variable("e", (-1.0, 1.0)),
            variable("e_dot", (-1.0, 1.0)),
            positive_range(),
            operators(),
        )
            .prop_flat_map(|(e, ed, range, ops)| {
                let consts = prop::collection::vec(0.0..=1.0f64, 1..6).prop_map(move |u| {
                    Variable::new(
                        "gain",
                        range,
                        u.into_iter()
                            .enumerate()
                            .map(|(k, u)| {
                                let c = range.0 + u * (range.1 - range.0);
                                NamedMf::new(format!("c{k}"), MembershipFunction::Constant(c))
                            })
                            .collect(),
                    )
                });
                (Just((e, ed, ops)), consts)
            })
            .prop_flat_map(|((e, ed, ops), out)| {
                let r = rules(e.mfs.len(), ed.mfs.len(), out.mfs.len(), false);
                (Just((e, ed, out, ops)), r)
            })
            .prop_map(|((e, ed, out, (and, or, imp)), rules)| {
                Fis::new(FisDefinition {
                    kind: FisKind::Sugeno,
                    and_method: and,
                    or_method: or,
                    implication: imp,
                    defuzz: Defuzz::WtAver,
                    inputs: vec![e, ed],
                    outputs: vec![out],
                    rules,
                    ..FisDefinition::sugeno("generated")
                })
                .expect("generated Sugeno systems are valid")
            })
    }

    /// Finite inputs of every kind: in range, far outside (clamped), huge (±f64::MAX, the
    /// largest values clamped), subnormal, zero of both signs.
    fn input() -> impl Strategy<Value = f64> {
        prop_oneof![
            -0.2..=0.2f64,
            -1e6..=1e6f64,
            Just(f64::MAX),
            Just(-f64::MAX),
            Just(f64::MIN_POSITIVE / 2.0),
            Just(-f64::MIN_POSITIVE / 3.0),
            Just(0.0),
            Just(-0.0),
            proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL,
        ]
    }

    /// Round-trips through `.fis` text, so the system is one a user could write.
    fn via_text(fis: &Fis) -> Fis {
        Fis::from_fis_str(&fis.to_fis_string()).expect("a written system reads back")
    }

    fn check(
        s: &mut FuzzyGains,
        range: (f64, f64),
        e: [f64; 6],
        ed: [f64; 6],
    ) -> Result<(), TestCaseError> {
        let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
        match s.gains(&Vector6::from(e), &Vector6::from(ed), &mut a, &mut g) {
            Ok(()) => {
                for v in a.iter().chain(g.iter()) {
                    prop_assert!(v.is_finite() && *v > 0.0, "gain {v} for e {e:?}, ė {ed:?}");
                }
                for v in a.iter() {
                    // Mamdani and a weighted average of in-range constants stay in range
                    // (1e-9 relative for the sampled defuzzifiers' rounding).
                    prop_assert!(
                        *v >= range.0 * (1.0 - 1e-9) && *v <= range.1 * (1.0 + 1e-9),
                        "α = {v} outside {range:?}"
                    );
                }
            }
            Err(err) => prop_assert!(false, "{err}"),
        }
        Ok(())
    }

    fn scheduler(fis: &Fis) -> FuzzyGains {
        let fis = via_text(fis);
        FuzzyGains::new(
            FixedGains::paper(),
            Some(fis.clone()),
            Some(fis),
            FuzzyScaling::default(),
        )
        .unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// Any valid Mamdani gain system gives α, Γ > 0 (inside the output range) for every
        /// finite input; ±∞ and NaN are refused as a typed error, not turned into gains.
        #[test]
        fn any_mamdani_gain_system_is_positive(
            fis in mamdani(),
            e in proptest::array::uniform6(input()),
            ed in proptest::array::uniform6(input()),
            bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
            at in 0..12usize,
        ) {
            let range = fis.output_range(0);
            let mut s = scheduler(&fis);
            check(&mut s, range, e, ed)?;
            let (mut e, mut ed) = (e, ed);
            if at < 6 { e[at] = bad } else { ed[at - 6] = bad }
            let (mut a, mut g) = (Vector6::zeros(), Vector6::zeros());
            let err = s.gains(&Vector6::from(e), &Vector6::from(ed), &mut a, &mut g).unwrap_err();
            prop_assert!(matches!(err, SmcError::NonFinite { .. }), "{err}");
        }

        /// Any Sugeno gain system with its constants in a positive range gives α, Γ > 0.
        #[test]
        fn any_sugeno_gain_system_is_positive(
            fis in sugeno(),
            e in proptest::array::uniform6(input()),
            ed in proptest::array::uniform6(input()),
        ) {
            let range = fis.output_range(0);
            check(&mut scheduler(&fis), range, e, ed)?;
        }

        /// A system whose output range reaches 0 or below is refused when
        /// the scheduler is built, for α and for Γ, whatever its rules.
        #[test]
        fn a_range_reaching_zero_is_refused(
            fis in mamdani(),
            lo in prop_oneof![Just(0.0), Just(-0.0), Just(-f64::MIN_POSITIVE), -100.0..0.0f64],
            as_alpha in any::<bool>(),
        ) {
            let mut def = via_text(&fis).into_definition();
            let hi = def.outputs[0].range.1;
            def.outputs[0].range = (lo, hi);
            let fis = Fis::new(def).unwrap();
            let (a, g) = if as_alpha { (Some(fis), None) } else { (None, Some(fis)) };
            let err = FuzzyGains::new(FixedGains::paper(), a, g, FuzzyScaling::default())
                .unwrap_err();
            prop_assert!(
                matches!(&err, SmcError::InvalidParameter { name, .. }
                    if *name == if as_alpha { "alpha_fis" } else { "gamma_fis" }),
                "{err}"
            );
            prop_assert!(err.to_string().contains("above zero"), "{err}");
        }
    }

    /// The paper's gain system with its range moved to [0, 90]: refused, and the message says why.
    #[test]
    fn the_paper_system_with_a_zero_floor_is_refused() {
        let g = stewart_fuzzy::paper::gamma_system((0.0, 90.0), &stewart_fuzzy::paper::GAMMA_TABLE)
            .unwrap();
        let err = FuzzyGains::new(FixedGains::paper(), None, Some(g), FuzzyScaling::default())
            .unwrap_err();
        assert!(err.to_string().contains("[0, 90]"), "{err}");
        assert!(err.to_string().contains("above zero"), "{err}");
    }
}
