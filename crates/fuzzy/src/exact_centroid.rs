//! The exact centroid ∫xμ/∫μ of a piecewise-linear aggregated output set (trimf/trapmf outputs,
//! implication min or prod, aggregation max or sum), integrated over the output range.
//!
//! On each interval between the MF vertices every output MF is linear (precomputed at build).
//! Clipping adds a kink where the line meets the clip level, and max-aggregation adds one where
//! two implied sets cross; between those points μ is linear, so trapezoids are exact.

use crate::inference::FisScratch;
use crate::operators::{AggMethod, ImpMethod};
use crate::system::Fis;

/// Breakpoints needed on one interval for `s` implied sets: both ends, one kink per set, and
/// for max-aggregation one crossing per pair on each of the ≤ s + 1 sub-intervals.
pub(crate) fn points_capacity(s: usize, max_agg: bool) -> usize {
    if max_agg {
        2 + s + (s + 1) * s * s.saturating_sub(1) / 2
    } else {
        2 + s
    }
}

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

/// The implied set (line a + b·x, level l) at x.
#[inline(always)]
fn implied(s: &(f64, f64, f64), x: f64, imp_min: bool) -> f64 {
    let v = s.0 + s.1 * x;
    let v = if v > 0.0 { v } else { 0.0 };
    if imp_min {
        if v < s.2 { v } else { s.2 }
    } else {
        v * s.2
    }
}

#[inline(always)]
fn aggregate(sets: &[(f64, f64, f64)], x: f64, imp_min: bool, max_agg: bool) -> f64 {
    let mut acc = 0.0f64;
    for s in sets {
        let v = implied(s, x, imp_min);
        acc = if max_agg {
            if v > acc { v } else { acc }
        } else {
            acc + v
        };
    }
    acc
}

/// Adds the trapezoid of a linear piece from (u, μu) to (v, μv) to 2·∫μ and 6·∫xμ.
#[inline(always)]
fn trapezoid(u: f64, v: f64, mu_u: f64, mu_v: f64, area: &mut f64, moment: &mut f64) {
    let h = v - u;
    *area += h * (mu_u + mu_v);
    *moment += h * (u * (2.0 * mu_u + mu_v) + v * (mu_u + 2.0 * mu_v));
}

/// [`integrate`] for one or two implied sets, without buffers or sorting: at most two kinks,
/// and between consecutive points the two lines cross at most once.
fn integrate_pair(
    p: f64,
    q: f64,
    sets: &[(f64, f64, f64)],
    imp_min: bool,
    max_agg: bool,
) -> (f64, f64) {
    let mut pts = [p, q, q, q];
    let mut n = 1;
    if imp_min {
        for s in sets {
            let (vp, vq) = (s.0 + s.1 * p, s.0 + s.1 * q);
            if (vp - s.2) * (vq - s.2) < 0.0 {
                let x = (s.2 - s.0) / s.1;
                if x > p && x < q {
                    pts[n] = x;
                    n += 1;
                }
            }
        }
    }
    pts[n] = q;
    n += 1;
    if n == 4 && pts[1] > pts[2] {
        pts.swap(1, 2);
    }
    let two = sets.len() == 2;
    let g = |k: usize, x: f64| {
        if k < sets.len() {
            implied(&sets[k], x, imp_min)
        } else {
            0.0
        }
    };
    let agg = |a: f64, b: f64| {
        if max_agg {
            if a > b { a } else { b }
        } else {
            a + b
        }
    };
    let (mut area, mut moment) = (0.0, 0.0);
    let mut u = pts[0];
    let (mut g1u, mut g2u) = (g(0, u), g(1, u));
    for &v in &pts[1..n] {
        let (g1v, g2v) = (g(0, v), g(1, v));
        let (mu_u, mu_v) = (agg(g1u, g2u), agg(g1v, g2v));
        let (du, dv) = (g1u - g2u, g1v - g2v);
        let mut crossed = false;
        if max_agg && two && du * dv < 0.0 {
            let x = u + (v - u) * du / (du - dv);
            if x > u && x < v {
                let mx = agg(g(0, x), g(1, x));
                trapezoid(u, x, mu_u, mx, &mut area, &mut moment);
                trapezoid(x, v, mx, mu_v, &mut area, &mut moment);
                crossed = true;
            }
        }
        if !crossed {
            trapezoid(u, v, mu_u, mu_v, &mut area, &mut moment);
        }
        u = v;
        g1u = g1v;
        g2u = g2v;
    }
    (area / 2.0, moment / 6.0)
}

/// ∫μ and ∫xμ over [p, q] for the implied sets `sets` (all linear on [p, q] before clipping);
/// `pts` must hold `points_capacity(sets.len(), max_agg)` values.
fn integrate(
    p: f64,
    q: f64,
    sets: &[(f64, f64, f64)],
    imp_min: bool,
    max_agg: bool,
    pts: &mut [f64],
) -> (f64, f64) {
    let mut n = 0;
    pts[n] = p;
    n += 1;
    if imp_min {
        for s in sets {
            // A kink only where the line crosses the clip level inside (p, q).
            let (vp, vq) = (s.0 + s.1 * p, s.0 + s.1 * q);
            if (vp - s.2) * (vq - s.2) < 0.0 {
                let x = (s.2 - s.0) / s.1;
                if x > p && x < q {
                    pts[n] = x;
                    n += 1;
                }
            }
        }
    }
    pts[n] = q;
    n += 1;
    sort_small(&mut pts[..n]);
    if max_agg && sets.len() >= 2 {
        let m = n;
        for k in 0..m - 1 {
            let (u, v) = (pts[k], pts[k + 1]);
            for (si, s) in sets.iter().enumerate() {
                let (su, sv) = (implied(s, u, imp_min), implied(s, v, imp_min));
                for t in &sets[si + 1..] {
                    let du = su - implied(t, u, imp_min);
                    let dv = sv - implied(t, v, imp_min);
                    if du * dv < 0.0 {
                        let x = u + (v - u) * du / (du - dv);
                        if x > u && x < v {
                            pts[n] = x;
                            n += 1;
                        }
                    }
                }
            }
        }
        if n > m {
            sort_small(&mut pts[..n]);
        }
    }
    let (mut area, mut moment) = (0.0, 0.0);
    let mut u = pts[0];
    let mut mu_u = aggregate(sets, u, imp_min, max_agg);
    for &v in &pts[1..n] {
        let mu_v = aggregate(sets, v, imp_min, max_agg);
        let h = v - u;
        area += h * (mu_u + mu_v);
        moment += h * (u * (2.0 * mu_u + mu_v) + v * (mu_u + 2.0 * mu_v));
        u = v;
        mu_u = mu_v;
    }
    (area / 2.0, moment / 6.0)
}

/// The exact centroid of output `j` from the fired rules in `scratch`; None if μ ≡ 0.
pub(crate) fn centroid(fis: &Fis, j: usize, scratch: &mut FisScratch) -> Option<f64> {
    let d = &fis.def;
    let ep = fis.plan.outputs[j].exact.as_ref()?;
    let nm = d.outputs[j].mfs.len();
    let max_agg = d.aggregation == AggMethod::Max;
    let imp_min = d.implication == ImpMethod::Min;

    // Implied sets (MF, negated, level); with max-aggregation sets of the same shape combine
    // into the one with the highest level.
    let sets = &mut scratch.sets;
    sets.clear();
    for &(ri, w) in &scratch.fired {
        let c = fis.plan.consequents[ri as usize * d.outputs.len() + j];
        if c == 0 {
            continue;
        }
        let (m, neg) = (c.unsigned_abs() as usize - 1, c < 0);
        if max_agg && let Some(s) = sets.iter_mut().find(|s| s.0 == m && s.1 == neg) {
            if w > s.2 {
                s.2 = w;
            }
            continue;
        }
        sets.push((m, neg, w));
    }
    if sets.is_empty() {
        return None;
    }
    if max_agg && nm <= 8 && !sets.iter().any(|s| s.1) {
        return clip_max_centroid(ep, nm, sets, imp_min, &mut scratch.pts);
    }
    let bit = |m: usize| 1u64 << m.min(63);
    let any_neg = sets.iter().any(|s| s.1);
    let fired = sets.iter().fold(0u64, |acc, s| acc | bit(s.0));
    let (mut area, mut moment) = (0.0, 0.0);
    for (i, win) in ep.bounds.windows(2).enumerate() {
        if !any_neg && ep.masks[i] & fired == 0 {
            continue;
        }
        let lines = &ep.lines[i * nm..(i + 1) * nm];
        let local = &mut scratch.lines;
        local.clear();
        for &(m, neg, l) in scratch.sets.iter() {
            let (a, b) = lines[m];
            if neg {
                local.push((1.0 - a, -b, l));
            } else if a != 0.0 || b != 0.0 {
                local.push((a, b, l));
            }
        }
        if local.is_empty() {
            continue;
        }
        let (da, dm) = if local.len() <= 2 {
            integrate_pair(win[0], win[1], local, imp_min, max_agg)
        } else {
            integrate(win[0], win[1], local, imp_min, max_agg, &mut scratch.pts)
        };
        area += da;
        moment += dm;
    }
    (area > 0.0).then(|| moment / area)
}

/// The max-aggregation case without NOT consequents: one level per MF, and on each interval
/// only the fired MFs that are non-zero there (from the precomputed masks) are visited.
fn clip_max_centroid(
    ep: &crate::system::ExactPlan,
    nm: usize,
    sets: &[(usize, bool, f64)],
    imp_min: bool,
    pts: &mut [f64],
) -> Option<f64> {
    let mut levels = [0.0f64; 8];
    let mut fired = 0u64;
    for &(m, _, l) in sets {
        levels[m] = l;
        fired |= 1u64 << m;
    }
    let (mut area, mut moment) = (0.0, 0.0);
    let mut big: [(f64, f64, f64); 8] = [(0.0, 0.0, 0.0); 8];
    for (i, win) in ep.bounds.windows(2).enumerate() {
        let mut bits = ep.masks[i] & fired;
        if bits == 0 {
            continue;
        }
        let lines = &ep.lines[i * nm..(i + 1) * nm];
        // nm <= 8, so at most 8 bits are set.
        let mut k = 0;
        while bits != 0 {
            let m = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let (a, b) = lines[m];
            big[k] = (a, b, levels[m]);
            k += 1;
        }
        let (da, dm) = if k <= 2 {
            integrate_pair(win[0], win[1], &big[..k], imp_min, true)
        } else {
            integrate(win[0], win[1], &big[..k], imp_min, true, pts)
        };
        area += da;
        moment += dm;
    }
    (area > 0.0).then(|| moment / area)
}
