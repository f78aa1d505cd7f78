//! Moving the upper end of a fuzzy system's output range: every output membership function
//! is mapped by the affine map y ↦ lo + f·(y − lo), f = (top′ − lo)/(top − lo), that keeps the
//! lower end lo and takes the old top to the new one.
//!
//! Positions (feet, peaks, shoulders, centres) follow the map, widths (σ of `gaussmf`, a of
//! `gbellmf`) are multiplied by f and slopes (a of `sigmf`, `dsigmf`, `psigmf`) divided by
//! it, so every membership function satisfies μ′(lo + f·(y − lo)) = μ(y). A Mamdani system's
//! aggregated output set is then the mapped set, and its centroid the mapped centroid: the
//! scaled system's output is lo + f·(output − lo) for every input. For the paper's five
//! evenly spread triangles on [lo, top] this is the same five triangles on [lo, top′].

use stewart_fuzzy::{FisDefinition, MembershipFunction};

use crate::errors::TuningError;

/// The definition with output `output`'s range `[lo, top]` moved to `[lo, new_top]` and
/// its membership functions mapped with it (see the module docs). `new_top` must be finite
/// and above `lo`.
pub fn with_output_top(
    def: &FisDefinition,
    output: usize,
    new_top: f64,
) -> Result<FisDefinition, TuningError> {
    let variable = def.outputs.get(output).ok_or(TuningError::InvalidOption {
        option: "output",
        value: output as f64,
        requirement: "must name an output of the system",
    })?;
    let (lo, top) = variable.range;
    if !(new_top.is_finite() && new_top > lo && top > lo) {
        return Err(TuningError::InvalidOption {
            option: "output range top",
            value: new_top,
            requirement: "must be finite and above the range's lower end",
        });
    }
    let f = (new_top - lo) / (top - lo);
    let mut out = def.clone();
    let variable = &mut out.outputs[output];
    variable.range = (lo, new_top);
    for named in &mut variable.mfs {
        named.mf = scaled(&named.mf, lo, f);
    }
    Ok(out)
}

/// One membership function under y ↦ lo + f·(y − lo).
fn scaled(mf: &MembershipFunction, lo: f64, f: f64) -> MembershipFunction {
    use MembershipFunction as M;
    let at = |y: f64| lo + f * (y - lo);
    match mf {
        M::Trimf(p) => M::Trimf(p.map(at)),
        M::Trapmf(p) => M::Trapmf(p.map(at)),
        M::Smf(p) => M::Smf(p.map(at)),
        M::Zmf(p) => M::Zmf(p.map(at)),
        M::Pimf(p) => M::Pimf(p.map(at)),
        M::Gaussmf([sigma, c]) => M::Gaussmf([sigma * f, at(*c)]),
        M::Gauss2mf([s1, c1, s2, c2]) => M::Gauss2mf([s1 * f, at(*c1), s2 * f, at(*c2)]),
        M::Gbellmf([a, b, c]) => M::Gbellmf([a * f, *b, at(*c)]),
        M::Sigmf([a, c]) => M::Sigmf([a / f, at(*c)]),
        M::Dsigmf([a1, c1, a2, c2]) => M::Dsigmf([a1 / f, at(*c1), a2 / f, at(*c2)]),
        M::Psigmf([a1, c1, a2, c2]) => M::Psigmf([a1 / f, at(*c1), a2 / f, at(*c2)]),
        M::Constant(z) => M::Constant(at(*z)),
        // z = Σ pᵢxᵢ + r  ↦  lo + f·(z − lo) = Σ (f·pᵢ)xᵢ + (f·r + (1 − f)·lo).
        M::Linear(p) => {
            let mut q: Vec<f64> = p.iter().map(|v| v * f).collect();
            if let (Some(last), Some(&r)) = (q.last_mut(), p.last()) {
                *last = f * r + (1.0 - f) * lo;
            }
            M::Linear(q)
        }
    }
}
