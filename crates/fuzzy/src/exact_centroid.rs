//! The exact centroid ∫xμ/∫μ of a piecewise-linear aggregated output set (trimf/trapmf outputs,
//! implication min or prod, aggregation max or sum), integrated over the output range.
//!
//! On each interval between the MF vertices every output MF is linear (precomputed at build).
//! Clipping adds a kink where the line meets the clip level, and max-aggregation adds one where
//! two implied sets cross; between those points μ is linear, so trapezoids are exact.

use crate::operators::{AggMethod, ImpMethod};
use crate::scratch::FisScratch;
use crate::system::{Fis, TrianglePartition};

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
/// `pts` must hold `crate::scratch::points_capacity(sets.len(), max_agg)` values.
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
    if d.aggregation == AggMethod::Max
        && d.implication == ImpMethod::Min
        && let Some(tp) = &ep.partition
        && let Some(c) = partition_centroid(fis, j, tp, scratch)
    {
        return c;
    }
    general_centroid(fis, j, scratch)
}

/// The triangle-partition case (min implication, max aggregation, no NOT consequent among the
/// fired rules): one clip level per MF, and on each interval μ = max(min(1 − t, a), min(t, b))
/// in closed form. `None` when the case does not apply (a fired NOT consequent).
#[inline]
fn partition_centroid(
    fis: &Fis,
    j: usize,
    tp: &TrianglePartition,
    scratch: &mut FisScratch,
) -> Option<Option<f64>> {
    let nm = fis.def.outputs[j].mfs.len();
    // Levels on the stack for the usual few output sets: a fresh array is zeroed with inline
    // stores, while `fill` on the scratch becomes a memset call whose stores stall the loads.
    if nm <= 8 {
        let mut levels = [0.0f64; 8];
        partition_levels_centroid(fis, j, tp, &scratch.fired, &mut levels[..nm])
    } else {
        let levels = &mut scratch.levels[..nm];
        levels.fill(0.0);
        partition_levels_centroid(fis, j, tp, &scratch.fired, levels)
    }
}

/// [`partition_centroid`] with zeroed `levels` (one per output MF).
#[inline(always)]
fn partition_levels_centroid(
    fis: &Fis,
    j: usize,
    tp: &TrianglePartition,
    fired: &[(u32, f64)],
    levels: &mut [f64],
) -> Option<Option<f64>> {
    let nout = fis.def.outputs.len();
    for &(ri, w) in fired {
        let c = fis.plan.consequents[ri as usize * nout + j];
        if c < 0 {
            return None;
        }
        if c > 0 {
            // An unconditional store of a select: the comparison is data-dependent, and a
            // branch on it mispredicts.
            let l = &mut levels[c as usize - 1];
            let cur = *l;
            *l = if w > cur { w } else { cur };
        }
    }
    // 2·∫μ and 6·∫xμ.
    let (mut area2, mut moment6) = (0.0, 0.0);
    for &(p, h, fall, rise) in &tp.intervals {
        // No skip of unfired intervals: clipped_pair(0, 0) is (0, 0), and the straight-line
        // code is cheaper than a mispredicted branch.
        let (a, b) = (levels[fall as usize], levels[rise as usize]);
        let (a2, m6) = clipped_pair(a, b);
        area2 += h * a2;
        moment6 += h * (3.0 * p * a2 + h * m6);
    }
    Some((area2 > 0.0).then(|| moment6 / (3.0 * area2)))
}

/// 2·∫₀¹μ and 6·∫₀¹tμ for μ(t) = max(min(1 − t, a), min(t, b)), a, b ∈ [0, 1].
///
/// The falling clipped set is a until t = 1 − a, the rising one reaches b at t = b, and they
/// cross once, at t* with level v = min(a, b, ½) (t* = v if a ≤ b, else 1 − v). So μ is linear
/// between (0, a), (min(1 − a, t*), a), (t*, v), (max(b, t*), b), (1, b); a piece of zero
/// width adds nothing.
#[inline(always)]
fn clipped_pair(a: f64, b: f64) -> (f64, f64) {
    // Selects rather than f64::min/max: no NaN handling needed (levels are finite).
    let m = if a < b { a } else { b };
    let v = if m < 0.5 { m } else { 0.5 };
    let ts = if a <= b { v } else { 1.0 - v };
    let fa = 1.0 - a;
    let t1 = if ts < fa { ts } else { fa };
    let t3 = if ts > b { ts } else { b };
    // Flat pieces [0, t1] at a and [t3, 1] at b, then the two sloped pieces.
    let mut area2 = 2.0 * (a * t1 + b * (1.0 - t3));
    let mut moment6 = 3.0 * (a * t1 * t1 + b * (1.0 - t3 * t3));
    trapezoid(t1, ts, a, v, &mut area2, &mut moment6);
    trapezoid(ts, t3, v, b, &mut area2, &mut moment6);
    (area2, moment6)
}

/// The exact centroid by interval-wise integration of the implied sets (any piecewise-linear
/// output MFs); None if μ ≡ 0.
fn general_centroid(fis: &Fis, j: usize, scratch: &mut FisScratch) -> Option<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operators::Defuzz;
    use crate::paper;

    #[test]
    fn clipped_pair_matches_breakpoint_integration() {
        // Levels on a grid including 0, ½ and 1, and the a = b and a = 1 − b ties.
        let ls: Vec<f64> = (0..=40)
            .map(|k| k as f64 / 40.0)
            .chain([0.3, 0.7])
            .collect();
        for &a in &ls {
            for &b in &ls {
                let (a2, m6) = clipped_pair(a, b);
                let sets = [(1.0, -1.0, a), (0.0, 1.0, b)];
                let (area, moment) = integrate_pair(0.0, 1.0, &sets, true, true);
                assert!((a2 / 2.0 - area).abs() < 1e-15, "area at a={a} b={b}");
                assert!((m6 / 6.0 - moment).abs() < 1e-15, "moment at a={a} b={b}");
            }
        }
        // By hand: a = 1, b = 0 is the falling triangle (area ½, moment 1/6).
        assert_eq!(clipped_pair(1.0, 0.0), (1.0, 1.0));
        // a = b = ½: μ = ½ everywhere (area ½, moment ¼).
        assert_eq!(clipped_pair(0.5, 0.5), (1.0, 1.5));
    }

    /// The paper's Γ system with its output sets moved to unequal widths and listed out of
    /// peak order (still a triangle partition).
    fn uneven_gamma() -> Fis {
        use crate::membership::MembershipFunction;
        let mut def = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE)
            .unwrap()
            .into_definition();
        let peaks = [10.0, 25.0, 55.0, 62.0, 90.0];
        let order = [3, 0, 4, 1, 2];
        for (k, &m) in order.iter().enumerate() {
            let lo = if k == 0 { -5.0 } else { peaks[k - 1] };
            let hi = if k == 4 { 91.0 } else { peaks[k + 1] };
            def.outputs[0].mfs[m].mf = MembershipFunction::Trimf([lo, peaks[k], hi]);
        }
        def.defuzz = Defuzz::CentroidExact;
        Fis::new(def).unwrap()
    }

    #[test]
    fn partitions_are_recognised_only_when_feet_sit_on_the_neighbouring_peaks() {
        let tp = uneven_gamma().plan.outputs[0]
            .exact
            .clone()
            .unwrap()
            .partition;
        let tp = tp.expect("uneven partition");
        let ends: Vec<(f64, f64)> = tp
            .intervals
            .iter()
            .map(|&(p, h, _, _)| (p, p + h))
            .collect();
        assert_eq!(
            ends,
            [(10.0, 25.0), (25.0, 55.0), (55.0, 62.0), (62.0, 90.0)]
        );
        assert_eq!(tp.intervals[0].2, 3);
        assert_eq!(tp.intervals[3].3, 2);
        let mut def = uneven_gamma().into_definition();
        if let crate::membership::MembershipFunction::Trimf(p) = &mut def.outputs[0].mfs[4].mf {
            p[2] += 1.0;
        }
        let fis = Fis::new(def).unwrap();
        assert!(
            fis.plan.outputs[0]
                .exact
                .as_ref()
                .unwrap()
                .partition
                .is_none()
        );
    }

    #[test]
    fn partition_path_equals_general_path_on_an_uneven_partition() {
        let fis = uneven_gamma();
        let tp = fis.plan.outputs[0]
            .exact
            .clone()
            .unwrap()
            .partition
            .unwrap();
        let mut scratch = fis.new_scratch();
        let mut general_out = [0.0];
        for i in 0..=60 {
            for k in 0..=60 {
                let x = [-1.0 + i as f64 / 30.0, -1.0 + k as f64 / 30.0];
                // The fast path's output, and a scratch holding the rules fired by the general
                // path (the same firing strengths, so the same clip levels).
                let out = fis.evaluate(&x).unwrap();
                fis.evaluate_general_into(&x, &mut general_out, &mut scratch)
                    .unwrap();
                let fast = partition_centroid(&fis, 0, &tp, &mut scratch)
                    .unwrap()
                    .unwrap();
                let general = general_centroid(&fis, 0, &mut scratch).unwrap();
                assert_eq!(out[0], fast);
                assert!(
                    (fast - general).abs() <= 1e-13 * 90.0,
                    "{x:?}: {fast} vs {general}"
                );
            }
        }
    }

    #[test]
    fn partition_path_equals_general_path_on_the_paper_systems() {
        let tables = [paper::GAMMA_TABLE, paper::ALPHA_TABLE, paper::ALL_MEDIUM];
        for (range, table) in [paper::GAMMA_RANGE, paper::ALPHA_RANGE, (-3.0, 5.0)]
            .into_iter()
            .flat_map(|r| tables.iter().map(move |t| (r, t)))
        {
            let fis = paper::gamma_system(range, table)
                .unwrap()
                .with_defuzz(Defuzz::CentroidExact)
                .unwrap();
            let tp = fis.plan.outputs[0]
                .exact
                .as_ref()
                .unwrap()
                .partition
                .as_ref();
            let tp = tp.expect("the paper's output sets form a triangle partition");
            assert_eq!(tp.intervals.len(), 4);
            let mut scratch = fis.new_scratch();
            let mut general_out = [0.0];
            let n = 97;
            for i in 0..=n {
                for k in 0..=n {
                    let x = [
                        -1.1 + 2.2 * i as f64 / n as f64,
                        -1.1 + 2.2 * k as f64 / n as f64,
                    ];
                    let out = fis.evaluate(&x).unwrap();
                    fis.evaluate_general_into(&x, &mut general_out, &mut scratch)
                        .unwrap();
                    let fast = partition_centroid(&fis, 0, tp, &mut scratch).unwrap();
                    let general = general_centroid(&fis, 0, &mut scratch);
                    let (f, g) = (fast.unwrap(), general.unwrap());
                    assert_eq!(out[0], f);
                    let scale = range.0.abs().max(range.1.abs());
                    assert!((f - g).abs() <= 1e-13 * scale, "{x:?}: {f} vs {g}");
                }
            }
        }
    }
}
