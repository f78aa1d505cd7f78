//! Membership functions at their edges (survivors of `cargo mutants`, see MUTANTS.md): the
//! degenerate `zmf`/`smf` (a ≥ b) are steps at (a + b)/2, as MATLAB defines them, and a
//! Gaussian whose 2σ² is zero (σ = 0, or so small that 2σ² underflows) is refused.

use stewart_fuzzy::{FuzzyError, MembershipFunction};

/// zmf with a ≥ b is 1 up to and at (a + b)/2, 0 after; smf is its mirror, 0 before and 1 from
/// (a + b)/2; pimf's falling half is the same step.
#[test]
fn degenerate_s_and_z_curves_are_steps_at_the_midpoint() {
    for (a, b) in [(2.0, 1.0), (3.0, 3.0), (0.5, -1.5)] {
        let mid = (a + b) / 2.0;
        let z = MembershipFunction::Zmf([a, b]);
        let s = MembershipFunction::Smf([a, b]);
        for (x, below) in [
            (mid - 1.0, true),
            (mid - 1e-9, true),
            (mid, true),
            (mid + 1e-9, false),
            (mid + 1.0, false),
        ] {
            let want_z = if below { 1.0 } else { 0.0 };
            assert_eq!(z.eval(x), want_z, "zmf [{a} {b}] at {x}");
            // smf is 1 from the midpoint on (at it included).
            let want_s = if x >= mid { 1.0 } else { 0.0 };
            assert_eq!(s.eval(x), want_s, "smf [{a} {b}] at {x}");
        }
        // pimf [c, c, a, b]: the rising half a step at c, the falling half zmf's step.
        let pi = MembershipFunction::Pimf([mid - 10.0, mid - 10.0, a, b]);
        assert_eq!(pi.eval(mid), 1.0);
        assert_eq!(pi.eval(mid + 0.5), 0.0);
    }
}

/// σ = 0 and σ = 1e-200 (2σ² = 0 in floating point) are refused for gaussmf and both halves
/// of gauss2mf; σ = 1e-150 (2σ² = 2e-300) and negative σ are accepted, as MATLAB's σ² allows.
#[test]
fn a_gaussian_of_zero_width_is_refused() {
    let refused = |mf: MembershipFunction| match mf.validate("g") {
        Err(FuzzyError::InvalidMembership { mf, reason, .. }) => {
            assert_eq!(mf, "g");
            reason
        }
        other => panic!("{other:?}"),
    };
    for s in [0.0, 1e-200, -1e-200] {
        assert!(refused(MembershipFunction::Gaussmf([s, 0.0])).contains("sigma must be non-zero"));
        assert!(refused(MembershipFunction::Gauss2mf([s, 0.0, 1.0, 1.0])).contains("sigmas"));
        assert!(refused(MembershipFunction::Gauss2mf([1.0, 0.0, s, 1.0])).contains("sigmas"));
    }
    for s in [1e-150, -0.5, 2.0] {
        assert!(MembershipFunction::Gaussmf([s, 0.0]).validate("g").is_ok());
        assert!(
            MembershipFunction::Gauss2mf([s, 0.0, s, 1.0])
                .validate("g")
                .is_ok()
        );
        // The centre is the peak: exp(0) = 1.
        assert_eq!(MembershipFunction::Gaussmf([s, 0.3]).eval(0.3), 1.0);
    }
}
