//! The quadratic tracking cost accumulator.

use stewart_tuning::{CostWeights, QuadraticCost, TuningError, sanitize_cost};

const E_SCALE: [f64; 6] = [0.06, 0.06, 0.06, 0.1, 0.1, 0.1];
const ED_SCALE: [f64; 6] = [0.1, 0.1, 0.1, 0.4, 0.4, 0.4];

fn rel_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn default_weights_are_the_documented_ones() {
    assert_eq!(
        CostWeights::default(),
        CostWeights {
            w_e: 1.0,
            w_edot: 0.1,
            w_u: 0.01
        }
    );
}

#[test]
fn accumulates_the_normalised_quadratic_form() {
    let w = CostWeights {
        w_e: 2.0,
        w_edot: 0.5,
        w_u: 0.25,
    };
    let mut j = QuadraticCost::new(w, E_SCALE, ED_SCALE, [100.0; 6]).unwrap();
    let e = [0.06, -0.03, 0.0, 0.1, 0.0, -0.2];
    let ed = [0.0, 0.1, -0.2, 0.0, 0.8, 0.0];
    let tau = [100.0, -50.0, 0.0, 10.0, 0.0, 0.0];
    // ‖e⊘s‖² = 1 + 0.25 + 0 + 1 + 0 + 4 = 6.25; ‖ė⊘s‖² = 0 + 1 + 4 + 0 + 4 + 0 = 9;
    // ‖τ/τmax‖² = 1 + 0.25 + 0.01 = 1.26. Integrand = 2·6.25 + 0.5·9 + 0.25·1.26 = 17.315.
    assert!(rel_eq(j.integrand(&e, &ed, &tau), 17.315));
    j.accumulate(0.001, &e, &ed, &tau);
    j.accumulate(0.002, &e, &ed, &tau);
    assert!(rel_eq(j.total(), 0.003 * 17.315));
    assert_eq!(j.steps(), 2);
    assert_eq!(j.weights(), w);
    j.reset();
    assert_eq!((j.total(), j.steps()), (0.0, 0));
    // Zero error, rate and force cost nothing; each term scales with its weight alone.
    j.accumulate(0.01, &[0.0; 6], &[0.0; 6], &[0.0; 6]);
    assert_eq!(j.total(), 0.0);
    let only_u = QuadraticCost::new(
        CostWeights {
            w_e: 0.0,
            w_edot: 0.0,
            w_u: 1.0,
        },
        E_SCALE,
        ED_SCALE,
        [50.0; 6],
    )
    .unwrap();
    assert!(rel_eq(only_u.integrand(&e, &ed, &tau), 4.0 + 1.0 + 0.04));
}

#[test]
fn other_dimensions_work_too() {
    let mut j: QuadraticCost<2, 3> = QuadraticCost::new(
        CostWeights::default(),
        [1.0, 2.0],
        [1.0, 1.0],
        [10.0, 10.0, 5.0],
    )
    .unwrap();
    j.accumulate(0.5, &[1.0, 2.0], &[1.0, 0.0], &[10.0, 10.0, 2.5]);
    // 0.5·(1·(1 + 1) + 0.1·1 + 0.01·(1 + 1 + 0.25)) = 1.06125
    assert!(rel_eq(j.total(), 1.06125));
}

#[test]
fn a_nan_run_becomes_an_infinite_cost() {
    let mut j = QuadraticCost::new(CostWeights::default(), E_SCALE, ED_SCALE, [100.0; 6]).unwrap();
    j.accumulate(
        0.001,
        &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.0; 6],
        &[0.0; 6],
    );
    assert!(j.total().is_nan());
    assert_eq!(sanitize_cost(j.total()), f64::INFINITY);
    assert_eq!(sanitize_cost(f64::NEG_INFINITY), f64::INFINITY);
    assert_eq!(sanitize_cost(-2.5), -2.5);
}

#[test]
fn bad_weights_and_scales_are_rejected() {
    let bad_w = CostWeights {
        w_edot: -0.1,
        ..CostWeights::default()
    };
    assert_eq!(
        QuadraticCost::new(bad_w, E_SCALE, ED_SCALE, [100.0; 6]).unwrap_err(),
        TuningError::InvalidWeight {
            name: "w_edot",
            value: -0.1
        }
    );
    let mut s = E_SCALE;
    s[4] = 0.0;
    assert_eq!(
        QuadraticCost::new(CostWeights::default(), s, ED_SCALE, [100.0; 6]).unwrap_err(),
        TuningError::InvalidScale {
            name: "e_scale",
            index: 4,
            value: 0.0
        }
    );
    let mut s = ED_SCALE;
    s[0] = f64::INFINITY;
    assert!(matches!(
        QuadraticCost::new(CostWeights::default(), E_SCALE, s, [100.0; 6]).unwrap_err(),
        TuningError::InvalidScale {
            name: "edot_scale",
            index: 0,
            ..
        }
    ));
    assert!(matches!(
        QuadraticCost::new(
            CostWeights::default(),
            E_SCALE,
            ED_SCALE,
            [100.0, 100.0, -1.0, 100.0, 100.0, 100.0]
        )
        .unwrap_err(),
        TuningError::InvalidScale {
            name: "tau_max",
            index: 2,
            ..
        }
    ));
}
