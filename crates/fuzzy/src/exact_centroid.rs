//! The exact centroid ∫xμ/∫μ of a piecewise-linear aggregated output set (trimf/trapmf outputs,
//! implication min or prod, aggregation max or sum), integrated over the output range.
//!
//! On each interval between the MF vertices every output MF is linear (precomputed at build).
//! Clipping adds a kink where the line meets the clip level, and max-aggregation adds one where
//! two implied sets cross; between those points μ is linear, so trapezoids are exact.

use crate::inference::FisScratch;
use crate::operators::{AggMethod, ImpMethod};
use crate::system::Fis;

/// Sorts a short slice in place (insertion sort; the slices here hold a handful of points).
#[inline]
fn sort_small(v: &mut [f64]) {
    for i in 1..v.len() {
        let x = v[i];
        let mut k = i;
        while k > 0 && v[k - 1] > x {
            v[k] = v[k - 1];
            k -= 1;
        }
        v[k] = x;
    }
}

/// The exact centroid of output `j` from the fired rules in `scratch`; None if μ ≡ 0.
pub(crate) fn centroid(fis: &Fis, j: usize, scratch: &mut FisScratch) -> Option<f64> {
    let d = &fis.def;
    let ep = fis.plan.outputs[j].exact.as_ref()?;
    let nm = d.outputs[j].mfs.len();
    let max_agg = d.aggregation == AggMethod::Max;
    let imp_min = d.implication == ImpMethod::Min;

    let sets = &mut scratch.sets;
    sets.clear();
    for &(ri, w) in &scratch.fired {
        let c = d.rules[ri as usize].consequents[j];
        if c == 0 {
            continue;
        }
        let (m, neg) = (c.unsigned_abs() as usize - 1, c < 0);
        if max_agg && let Some(s) = sets.iter_mut().find(|s| s.0 == m && s.1 == neg) {
            // max of sets clipped/scaled from the same shape = the one with the highest level.
            s.2 = s.2.max(w);
            continue;
        }
        sets.push((m, neg, w));
    }
    if sets.is_empty() {
        return None;
    }
    let sets = &scratch.sets;
    let pts = &mut scratch.pts;
    let (mut area, mut moment) = (0.0, 0.0);
    for (i, win) in ep.bounds.windows(2).enumerate() {
        let (p, q) = (win[0], win[1]);
        let lines = &ep.lines[i * nm..(i + 1) * nm];
        // The implied set s as a line a + b·x on this interval (before clipping/scaling).
        let line = |s: &(usize, bool, f64)| {
            let (a, b) = lines[s.0];
            if s.1 { (1.0 - a, -b) } else { (a, b) }
        };
        let active = |s: &&(usize, bool, f64)| {
            let (a, b) = line(s);
            !(a == 0.0 && b == 0.0)
        };
        let g = |s: &(usize, bool, f64), x: f64| {
            let (a, b) = line(s);
            let v = (a + b * x).clamp(0.0, 1.0);
            if imp_min { v.min(s.2) } else { v * s.2 }
        };
        let mu = |x: f64| {
            let mut acc = 0.0f64;
            for s in sets.iter().filter(active) {
                let v = g(s, x);
                acc = if max_agg { acc.max(v) } else { acc + v };
            }
            acc
        };
        let n_active = sets.iter().filter(active).count();
        if n_active == 0 {
            continue;
        }
        pts.clear();
        pts.push(p);
        pts.push(q);
        for s in sets.iter().filter(active) {
            let (a, b) = line(s);
            if b != 0.0 {
                // Where the line meets the clip level (min) or leaves [0, 1].
                for level in [if imp_min { s.2 } else { 1.0 }, 0.0, 1.0] {
                    let x = (level - a) / b;
                    if x > p && x < q {
                        pts.push(x);
                    }
                }
            }
        }
        sort_small(pts);
        if max_agg && n_active >= 2 {
            let m = pts.len();
            for k in 0..m - 1 {
                let (u, v) = (pts[k], pts[k + 1]);
                for (si, s) in sets.iter().enumerate().filter(|(_, s)| active(s)) {
                    for t in sets[si + 1..].iter().filter(active) {
                        let du = g(s, u) - g(t, u);
                        let dv = g(s, v) - g(t, v);
                        if du * dv < 0.0 {
                            let x = u + (v - u) * du / (du - dv);
                            if x > u && x < v {
                                pts.push(x);
                            }
                        }
                    }
                }
            }
            if pts.len() > m {
                sort_small(pts);
            }
        }
        let mut u = pts[0];
        let mut mu_u = mu(u);
        for &v in &pts[1..] {
            let mu_v = mu(v);
            let h = v - u;
            area += h * (mu_u + mu_v) / 2.0;
            moment += h * (u * (2.0 * mu_u + mu_v) + v * (mu_u + 2.0 * mu_v)) / 6.0;
            u = v;
            mu_u = mu_v;
        }
    }
    (area > 0.0).then(|| moment / area)
}
