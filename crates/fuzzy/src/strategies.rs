//! proptest strategies for valid inputs and valid systems (feature `proptest-support`), so
//! every downstream test draws them the same way.

use crate::membership::MembershipFunction;
use crate::operators::{AggMethod, AndMethod, Defuzz, FisKind, ImpMethod, OrMethod};
use crate::system::{Connection, Fis, FisDefinition, NamedMf, Rule, Variable};
use proptest::prelude::*;

/// A finite input anywhere: mostly near [−1, 1], sometimes far outside (clamping).
pub fn finite_input() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0..=1.0f64,
        1 => -1.0e6..1.0e6f64,
        1 => prop::num::f64::NORMAL,
    ]
}

/// Inputs of the paper's gain systems (e, ė), in or out of [−1, 1].
pub fn paper_inputs() -> impl Strategy<Value = [f64; 2]> {
    [finite_input(), finite_input()]
}

/// One value inside each input range of `fis`.
pub fn inputs_in_range(fis: &Fis) -> impl Strategy<Value = Vec<f64>> + use<> {
    let ranges: Vec<(f64, f64)> = fis.inputs().iter().map(|v| v.range).collect();
    ranges
        .into_iter()
        .map(|(lo, hi)| lo..=hi)
        .collect::<Vec<_>>()
}

/// A valid fuzzy membership function roughly covering `range`.
pub fn membership_function(range: (f64, f64)) -> impl Strategy<Value = MembershipFunction> {
    let (lo, hi) = range;
    let w = hi - lo;
    let x = move || (lo - 0.25 * w)..=(hi + 0.25 * w);
    let width = move || (0.02 * w)..=w;
    prop_oneof![
        prop::array::uniform3(x()).prop_map(|mut p| {
            p.sort_by(f64::total_cmp);
            MembershipFunction::Trimf(p)
        }),
        prop::array::uniform4(x()).prop_map(|mut p| {
            p.sort_by(f64::total_cmp);
            MembershipFunction::Trapmf(p)
        }),
        (width(), x()).prop_map(|(s, c)| MembershipFunction::Gaussmf([s, c])),
        (width(), x(), width(), x())
            .prop_map(|(s1, c1, s2, c2)| MembershipFunction::Gauss2mf([s1, c1, s2, c2])),
        (width(), 0.5..4.0f64, x()).prop_map(|(a, b, c)| MembershipFunction::Gbellmf([a, b, c])),
        (-20.0 / w..20.0 / w, x()).prop_map(|(a, c)| MembershipFunction::Sigmf([a, c])),
        (1.0 / w..20.0 / w, x(), 1.0 / w..20.0 / w, x())
            .prop_map(|(a1, c1, a2, c2)| MembershipFunction::Dsigmf([a1, c1, a2, c2])),
        (1.0 / w..20.0 / w, x(), -20.0 / w..-1.0 / w, x())
            .prop_map(|(a1, c1, a2, c2)| MembershipFunction::Psigmf([a1, c1, a2, c2])),
        prop::array::uniform2(x()).prop_map(MembershipFunction::Smf),
        prop::array::uniform2(x()).prop_map(MembershipFunction::Zmf),
        prop::array::uniform4(x()).prop_map(|mut p| {
            p.sort_by(f64::total_cmp);
            MembershipFunction::Pimf(p)
        }),
    ]
}

/// A piecewise-linear membership function (trimf or trapmf) roughly covering `range`.
pub fn piecewise_linear_mf(range: (f64, f64)) -> impl Strategy<Value = MembershipFunction> {
    let (lo, hi) = range;
    let w = hi - lo;
    let x = move || (lo - 0.25 * w)..=(hi + 0.25 * w);
    prop_oneof![
        prop::array::uniform3(x()).prop_map(|mut p| {
            p.sort_by(f64::total_cmp);
            MembershipFunction::Trimf(p)
        }),
        prop::array::uniform4(x()).prop_map(|mut p| {
            p.sort_by(f64::total_cmp);
            MembershipFunction::Trapmf(p)
        }),
    ]
}

fn range() -> impl Strategy<Value = (f64, f64)> {
    (-100.0..100.0f64, 0.1..100.0f64).prop_map(|(lo, w)| (lo, lo + w))
}

fn variable(
    name: String,
    mf: fn((f64, f64)) -> BoxedStrategy<MembershipFunction>,
) -> impl Strategy<Value = Variable> {
    range().prop_flat_map(move |r| {
        let name = name.clone();
        prop::collection::vec(mf(r), 1..5).prop_map(move |mfs| {
            let mfs = mfs
                .into_iter()
                .enumerate()
                .map(|(k, m)| NamedMf::new(format!("mf{}", k + 1), m))
                .collect();
            Variable::new(name.clone(), r, mfs)
        })
    })
}

fn any_mf(r: (f64, f64)) -> BoxedStrategy<MembershipFunction> {
    membership_function(r).boxed()
}

fn pl_mf(r: (f64, f64)) -> BoxedStrategy<MembershipFunction> {
    piecewise_linear_mf(r).boxed()
}

fn rules(inputs: &[Variable], outputs: &[Variable], negate: bool) -> BoxedStrategy<Vec<Rule>> {
    let ant: Vec<i32> = inputs.iter().map(|v| v.mfs.len() as i32).collect();
    let con: Vec<i32> = outputs.iter().map(|v| v.mfs.len() as i32).collect();
    let rule = (
        ant.iter().map(|&n| -n..=n).collect::<Vec<_>>(),
        con.iter()
            .map(|&n| if negate { -n..=n } else { 0..=n })
            .collect::<Vec<_>>(),
        prop_oneof![Just(1.0), 0.0..=1.0f64],
        any::<bool>(),
    )
        .prop_map(|(mut a, c, weight, and)| {
            if a.iter().all(|&x| x == 0) {
                a[0] = 1;
            }
            Rule {
                antecedents: a,
                consequents: c,
                weight,
                connection: if and { Connection::And } else { Connection::Or },
            }
        });
    prop::collection::vec(rule, 1..12).boxed()
}

fn methods() -> impl Strategy<Value = (AndMethod, OrMethod, ImpMethod)> {
    (
        prop_oneof![Just(AndMethod::Min), Just(AndMethod::Prod)],
        prop_oneof![Just(OrMethod::Max), Just(OrMethod::Probor)],
        prop_oneof![Just(ImpMethod::Min), Just(ImpMethod::Prod)],
    )
}

/// A valid Mamdani system of 1–3 inputs and 1–2 outputs with any MF types, rules (NOT,
/// don't-care, OR, weights) and operators, and any sampled defuzzification.
pub fn mamdani_system() -> impl Strategy<Value = Fis> {
    mamdani_with(any_mf, true)
}

/// A valid Mamdani system with trimf/trapmf outputs, max or sum aggregation, and the exact
/// centroid.
pub fn piecewise_linear_mamdani_system() -> impl Strategy<Value = Fis> {
    mamdani_with(pl_mf, false)
}

fn mamdani_with(
    out_mf: fn((f64, f64)) -> BoxedStrategy<MembershipFunction>,
    sampled: bool,
) -> impl Strategy<Value = Fis> {
    let ins = (1..=3usize).prop_flat_map(|n| {
        (0..n)
            .map(|i| variable(format!("in{}", i + 1), any_mf))
            .collect::<Vec<_>>()
    });
    let outs = (1..=2usize).prop_flat_map(move |n| {
        (0..n)
            .map(|i| variable(format!("out{}", i + 1), out_mf))
            .collect::<Vec<_>>()
    });
    let defuzz = if sampled {
        prop_oneof![
            (2..300usize).prop_map(|points| Defuzz::Centroid { points }),
            Just(Defuzz::default()),
            Just(Defuzz::Bisector { points: 101 }),
            Just(Defuzz::Mom { points: 101 }),
            Just(Defuzz::Som { points: 51 }),
            Just(Defuzz::Lom { points: 101 }),
        ]
        .boxed()
    } else {
        Just(Defuzz::CentroidExact).boxed()
    };
    let agg = if sampled {
        prop_oneof![
            Just(AggMethod::Max),
            Just(AggMethod::Sum),
            Just(AggMethod::Probor)
        ]
        .boxed()
    } else {
        prop_oneof![Just(AggMethod::Max), Just(AggMethod::Sum)].boxed()
    };
    (ins, outs, methods(), agg, defuzz)
        .prop_flat_map(|(ins, outs, m, agg, defuzz)| {
            let r = rules(&ins, &outs, true);
            (Just((ins, outs, m, agg, defuzz)), r)
        })
        .prop_map(|((inputs, outputs, (and, or, imp), agg, defuzz), rules)| {
            Fis::new(FisDefinition {
                and_method: and,
                or_method: or,
                implication: imp,
                aggregation: agg,
                defuzz,
                inputs,
                outputs,
                rules,
                ..FisDefinition::mamdani("generated")
            })
            .expect("generated systems are valid")
        })
}

/// A valid Sugeno system (constant and linear outputs, wtaver or wtsum).
pub fn sugeno_system() -> impl Strategy<Value = Fis> {
    (1..=3usize)
        .prop_flat_map(|n| {
            let ins = (0..n)
                .map(|i| variable(format!("in{}", i + 1), any_mf))
                .collect::<Vec<_>>();
            let out_mf = prop_oneof![
                (-50.0..50.0f64).prop_map(MembershipFunction::Constant),
                prop::collection::vec(-5.0..5.0f64, n + 1).prop_map(MembershipFunction::Linear),
            ];
            let outs = (range(), prop::collection::vec(out_mf, 1..4)).prop_map(|(r, mfs)| {
                vec![Variable::new(
                    "y",
                    r,
                    mfs.into_iter()
                        .enumerate()
                        .map(|(k, m)| NamedMf::new(format!("z{}", k + 1), m))
                        .collect(),
                )]
            });
            (ins, outs, methods(), any::<bool>())
        })
        .prop_flat_map(|(ins, outs, m, aver)| {
            let r = rules(&ins, &outs, false);
            (Just((ins, outs, m, aver)), r)
        })
        .prop_map(|((inputs, outputs, (and, or, imp), aver), rules)| {
            Fis::new(FisDefinition {
                kind: FisKind::Sugeno,
                and_method: and,
                or_method: or,
                implication: imp,
                defuzz: if aver { Defuzz::WtAver } else { Defuzz::WtSum },
                inputs,
                outputs,
                rules,
                ..FisDefinition::sugeno("generated")
            })
            .expect("generated systems are valid")
        })
}

/// An input variable whose MFs are a triangle partition with uneven peaks (the grid fast path).
fn partition_variable(name: String) -> impl Strategy<Value = Variable> {
    (
        range(),
        prop::collection::vec(0.05..1.0f64, 2..6),
        any::<bool>(),
    )
        .prop_map(move |((lo, hi), gaps, shuffle)| {
            let total: f64 = gaps.iter().sum();
            let mut peaks = vec![lo];
            for g in &gaps[..gaps.len() - 1] {
                let last = *peaks.last().expect("non-empty");
                peaks.push(last + g / total * (hi - lo));
            }
            peaks.push(hi);
            let n = peaks.len();
            let mut mfs: Vec<NamedMf> = (0..n)
                .map(|k| {
                    let a = if k == 0 {
                        lo - (peaks[1] - lo)
                    } else {
                        peaks[k - 1]
                    };
                    let c = if k + 1 == n {
                        hi + (hi - peaks[n - 2])
                    } else {
                        peaks[k + 1]
                    };
                    NamedMf::new(format!("t{k}"), MembershipFunction::Trimf([a, peaks[k], c]))
                })
                .collect();
            if shuffle {
                mfs.reverse();
            }
            Variable::new(name.clone(), (lo, hi), mfs)
        })
}

/// A Mamdani system whose inputs are triangle partitions and whose rules are AND rules with
/// positive antecedents (some cells empty, some with several rules), so it takes the grid fast
/// path; any output MFs, operators and sampled defuzzification.
pub fn partition_mamdani_system() -> impl Strategy<Value = Fis> {
    let ins = (1..=3usize).prop_flat_map(|n| {
        (0..n)
            .map(|i| partition_variable(format!("in{}", i + 1)))
            .collect::<Vec<_>>()
    });
    let outs = variable("out".to_string(), any_mf).prop_map(|v| vec![v]);
    (
        ins,
        outs,
        methods(),
        prop_oneof![
            Just(AggMethod::Max),
            Just(AggMethod::Sum),
            Just(AggMethod::Probor)
        ],
    )
        .prop_flat_map(|(ins, outs, m, agg)| {
            let ant = ins
                .iter()
                .map(|v| 1..=v.mfs.len() as i32)
                .collect::<Vec<_>>();
            let con = outs[0].mfs.len() as i32;
            let rule = (ant, -con..=con, prop_oneof![Just(1.0), 0.0..=1.0f64]).prop_map(
                |(antecedents, c, weight)| Rule {
                    antecedents,
                    consequents: vec![c],
                    weight,
                    connection: Connection::And,
                },
            );
            (
                Just((ins, outs, m, agg)),
                prop::collection::vec(rule, 1..40),
            )
        })
        .prop_map(|((inputs, outputs, (and, or, imp), agg), rules)| {
            Fis::new(FisDefinition {
                and_method: and,
                or_method: or,
                implication: imp,
                aggregation: agg,
                inputs,
                outputs,
                rules,
                ..FisDefinition::mamdani("partition")
            })
            .expect("generated systems are valid")
        })
}
