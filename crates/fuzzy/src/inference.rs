//! Evaluation: fuzzification, rule firing, implication, aggregation and defuzzification with
//! MATLAB semantics — a general path over all rules and the grid fast path.

use crate::errors::FuzzyError;
use crate::exact_centroid;
use crate::membership::trimf;
use crate::operators::{AndMethod, Defuzz, FisKind, OrMethod};
use crate::scratch::FisScratch;
use crate::system::{Connection, Fis, PartitionInput};

/// n inputs → m outputs; the hot path writes into caller-owned outputs and does not allocate.
pub trait FuzzyInferenceSystem: Send + Sync {
    /// Number of inputs.
    fn num_inputs(&self) -> usize;
    /// Number of outputs.
    fn num_outputs(&self) -> usize;
    /// Evaluates the system at `inputs` into `outputs` using `scratch` (no allocation once the
    /// scratch has been sized for this system). Errors on slices of the wrong length, a NaN or
    /// infinite input, and an output that is not finite ([`FuzzyError::NonFiniteOutput`]).
    fn evaluate_into(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        scratch: &mut FisScratch,
    ) -> Result<(), FuzzyError>;
}

impl Fis {
    /// A scratch sized for this system.
    pub fn new_scratch(&self) -> FisScratch {
        FisScratch::for_system(self)
    }

    /// Convenience evaluation that allocates its scratch and outputs.
    pub fn evaluate(&self, inputs: &[f64]) -> Result<Vec<f64>, FuzzyError> {
        let mut out = vec![0.0; self.def.outputs.len()];
        let mut scratch = self.new_scratch();
        self.evaluate_into(inputs, &mut out, &mut scratch)?;
        Ok(out)
    }

    fn prepare(
        &self,
        inputs: &[f64],
        outputs: &[f64],
        scratch: &mut FisScratch,
    ) -> Result<(), FuzzyError> {
        let n = self.def.inputs.len();
        if inputs.len() != n {
            return Err(FuzzyError::InputCount {
                expected: n,
                got: inputs.len(),
            });
        }
        if outputs.len() != self.def.outputs.len() {
            return Err(FuzzyError::OutputCount {
                expected: self.def.outputs.len(),
                got: outputs.len(),
            });
        }
        scratch.fit(self);
        for (i, (&v, var)) in inputs.iter().zip(&self.def.inputs).enumerate() {
            if !v.is_finite() {
                return Err(FuzzyError::NonFiniteInput { index: i, value: v });
            }
            scratch.x[i] = v.clamp(var.range.0, var.range.1);
        }
        Ok(())
    }

    /// Fires every rule in order (MATLAB's straightforward computation); keeps strengths > 0.
    fn fire_all(&self, scratch: &mut FisScratch) {
        let d = &self.def;
        let stride = self.plan.max_mfs_in;
        for (i, var) in d.inputs.iter().enumerate() {
            let x = scratch.x[i];
            for (j, m) in var.mfs.iter().enumerate() {
                scratch.mu[i * stride + j] = m.mf.eval(x);
            }
        }
        scratch.fired.clear();
        for (ri, r) in d.rules.iter().enumerate() {
            let and = r.connection == Connection::And;
            // Identity elements: a don't-care antecedent is 1 under AND and 0 under OR.
            let mut acc = if and { 1.0 } else { 0.0 };
            for (i, &a) in r.antecedents.iter().enumerate() {
                if a == 0 {
                    continue;
                }
                let mu = scratch.mu[i * stride + (a.unsigned_abs() as usize - 1)];
                let v = if a < 0 { 1.0 - mu } else { mu };
                acc = if and {
                    d.and_method.apply(acc, v)
                } else {
                    match d.or_method {
                        OrMethod::Max => acc.max(v),
                        OrMethod::Probor => acc + v - acc * v,
                    }
                };
            }
            let w = acc * r.weight;
            if w > 0.0 {
                scratch.fired.push((ri as u32, w));
            }
        }
    }

    /// Fires only the rules of the cells of active input sets (grid fast path).
    fn fire_grid(&self, scratch: &mut FisScratch) {
        let d = &self.def;
        let Some(g) = &self.plan.grid else {
            return self.fire_all(scratch);
        };
        let n = d.inputs.len();
        scratch.fired.clear();
        if n == 2 {
            // The common two-input case without the combination counter; the active sets stay
            // in registers (a round trip through the scratch stalls on store forwarding).
            let prod = d.and_method == AndMethod::Prod;
            let (a0, n0) = active_sets(&g.inputs[0], scratch.x[0]);
            let (a1, n1) = active_sets(&g.inputs[1], scratch.x[1]);
            let (n0, n1) = (n0 as usize, n1 as usize);
            let (s0, s1) = (g.strides[0], g.strides[1]);
            for &(m0, mu0) in &a0[..n0] {
                if mu0 == 0.0 {
                    continue;
                }
                for &(m1, mu1) in &a1[..n1] {
                    if mu1 == 0.0 {
                        continue;
                    }
                    let cell = m0 * s0 + m1 * s1;
                    let (start, end) =
                        (g.cell_start[cell] as usize, g.cell_start[cell + 1] as usize);
                    // Same value as the general fold from 1.0: min(mu0, mu1) or (1·mu0)·mu1.
                    let acc = if prod { mu0 * mu1 } else { mu0.min(mu1) };
                    for &(ri, weight) in &g.cell_rules[start..end] {
                        let w = acc * weight;
                        if w > 0.0 {
                            scratch.fired.push((ri, w));
                        }
                    }
                }
            }
            return;
        }
        for i in 0..n {
            let (a, k) = active_sets(&g.inputs[i], scratch.x[i]);
            scratch.active[i] = a;
            scratch.n_active[i] = k;
        }
        'combo: for combo in 0..(1usize << n) {
            let mut cell = 0;
            for i in 0..n {
                let bit = (combo >> i) & 1;
                if bit as u8 >= scratch.n_active[i] {
                    continue 'combo;
                }
                cell += scratch.active[i][bit].0 * g.strides[i];
            }
            let (start, end) = (g.cell_start[cell] as usize, g.cell_start[cell + 1] as usize);
            if start == end {
                continue;
            }
            let mut acc = 1.0;
            for i in 0..n {
                let bit = (combo >> i) & 1;
                acc = d.and_method.apply(acc, scratch.active[i][bit].1);
            }
            if acc > 0.0 {
                for &(ri, weight) in &g.cell_rules[start..end] {
                    let w = acc * weight;
                    if w > 0.0 {
                        scratch.fired.push((ri, w));
                    }
                }
            }
        }
    }

    /// Evaluates by firing every rule and aggregating over all samples: the straightforward
    /// MATLAB computation, kept as the reference the fast path is tested against.
    pub fn evaluate_general_into(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        scratch: &mut FisScratch,
    ) -> Result<(), FuzzyError> {
        self.prepare(inputs, outputs, scratch)?;
        self.fire_all(scratch);
        for (j, out) in outputs.iter_mut().enumerate() {
            *out = self.defuzzify_output(j, scratch, false);
        }
        check_finite(outputs)
    }

    /// The aggregated output set of output `j` at `inputs`, sampled as the defuzzifier sees it:
    /// `(x, μ)` (for inspection and plots; allocates). Sugeno and exact-centroid systems are
    /// sampled at 101 points.
    pub fn aggregated_set(
        &self,
        inputs: &[f64],
        j: usize,
    ) -> Result<(Vec<f64>, Vec<f64>), FuzzyError> {
        if j >= self.def.outputs.len() || self.def.kind != FisKind::Mamdani {
            return Err(FuzzyError::NoSuchOutput {
                index: j,
                count: if self.def.kind == FisKind::Mamdani {
                    self.def.outputs.len()
                } else {
                    0
                },
            });
        }
        let sys = if self.plan.max_points == 0 {
            self.clone().with_defuzz(Defuzz::default())?
        } else {
            self.clone()
        };
        let mut scratch = sys.new_scratch();
        let outs = vec![0.0; sys.def.outputs.len()];
        sys.prepare(inputs, &outs, &mut scratch)?;
        sys.fire_all(&mut scratch);
        sys.aggregate_full(j, &mut scratch);
        let op = &sys.plan.outputs[j];
        Ok((op.xs.clone(), scratch.agg[..op.xs.len()].to_vec()))
    }

    /// General aggregation of output `j` over all samples into `scratch.agg`.
    fn aggregate_full(&self, j: usize, scratch: &mut FisScratch) {
        let d = &self.def;
        let nout = d.outputs.len();
        let op = &self.plan.outputs[j];
        let n = op.xs.len();
        let agg = &mut scratch.agg[..n];
        agg.fill(0.0);
        for &(ri, w) in &scratch.fired {
            let c = self.plan.consequents[ri as usize * nout + j];
            if c == 0 {
                continue;
            }
            let m = c.unsigned_abs() as usize - 1;
            let s = &op.samples[m * n..(m + 1) * n];
            let neg = c < 0;
            for (a, &mu) in agg.iter_mut().zip(s) {
                let v = if neg { 1.0 - mu } else { mu };
                *a = d.aggregation.apply(*a, d.implication.apply(w, v));
            }
        }
    }

    /// Combines the fired rules of output `j` into one clip level per MF in the zeroed
    /// `levels` (clip_max systems: no NOT consequents).
    #[inline(always)]
    fn clip_levels(&self, j: usize, fired: &[(u32, f64)], levels: &mut [f64]) {
        let nout = self.def.outputs.len();
        for &(ri, w) in fired {
            let c = self.plan.consequents[ri as usize * nout + j];
            if c > 0 {
                // A select and an unconditional store: a branch on w > level mispredicts.
                let l = &mut levels[c as usize - 1];
                let cur = *l;
                *l = if w > cur { w } else { cur };
            }
        }
    }

    /// Weighted average (`wtaver`) or sum (`wtsum`) of Sugeno output `j` over the fired rules;
    /// None when nothing fired.
    fn sugeno_output(&self, j: usize, scratch: &FisScratch) -> Option<f64> {
        let d = &self.def;
        let nout = d.outputs.len();
        let var = &d.outputs[j];
        let (mut num, mut den) = (0.0, 0.0);
        for &(ri, w) in &scratch.fired {
            let c = self.plan.consequents[ri as usize * nout + j];
            if c <= 0 {
                continue;
            }
            let z = var.mfs[c as usize - 1]
                .mf
                .sugeno_value(&scratch.x[..d.inputs.len()])
                .unwrap_or(0.0);
            num += w * z;
            den += w;
        }
        if den == 0.0 {
            None
        } else if d.defuzz == Defuzz::WtSum {
            Some(num)
        } else {
            Some(num / den)
        }
    }

    /// Aggregates output `j` of a clip_max system into `scratch.agg` over the support of the
    /// fired sets only: one clip level per MF, then max of the clipped samples. Returns the
    /// half-open sample range written, None when no set with a non-empty support fired.
    fn aggregate_clipped(&self, j: usize, scratch: &mut FisScratch) -> Option<(usize, usize)> {
        let nout = self.def.outputs.len();
        let op = &self.plan.outputs[j];
        let n = op.xs.len();
        let nm = self.def.outputs[j].mfs.len();
        let levels = &mut scratch.levels[..nm];
        levels.fill(0.0);
        for &(ri, w) in &scratch.fired {
            let c = self.plan.consequents[ri as usize * nout + j];
            if c > 0 {
                let l = &mut levels[c as usize - 1];
                if w > *l {
                    *l = w;
                }
            }
        }
        let (mut lo, mut hi) = (n, 0);
        for (m, &l) in levels.iter().enumerate() {
            let (a, b) = op.support[m];
            if l > 0.0 && a < b {
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        if lo >= hi {
            return None;
        }
        let agg = &mut scratch.agg[..n];
        agg[lo..hi].fill(0.0);
        for (m, &l) in levels.iter().enumerate() {
            let (a, b) = op.support[m];
            if l > 0.0 && a < b {
                let s = &op.samples[m * n + a..m * n + b];
                // Written as selects so that they compile to (vector) minpd/maxpd.
                for (g, &mu) in agg[a..b].iter_mut().zip(s) {
                    let v = if mu < l { mu } else { l };
                    *g = if v > *g { v } else { *g };
                }
            }
        }
        Some((lo, hi))
    }

    /// Defuzzified value of output `j` from the fired rules in `scratch`; `fast` combines clip
    /// levels and visits only the support of fired sets (same result up to rounding).
    fn defuzzify_output(&self, j: usize, scratch: &mut FisScratch, fast: bool) -> f64 {
        let d = &self.def;
        let var = &d.outputs[j];
        let mid = 0.5 * (var.range.0 + var.range.1);
        if d.kind == FisKind::Sugeno {
            return self.sugeno_output(j, scratch).unwrap_or(mid);
        }
        if d.defuzz == Defuzz::CentroidExact {
            return exact_centroid::centroid(self, j, scratch).unwrap_or(mid);
        }
        let op = &self.plan.outputs[j];
        if fast
            && self.plan.clip_max
            && matches!(d.defuzz, Defuzz::Centroid { .. })
            && let Some(pairs) = &op.sample_pairs
        {
            let nm = var.mfs.len();
            // Levels on the stack for the usual few output sets (a fresh array is zeroed
            // inline; `fill` on the scratch is a memset call whose stores stall the loads).
            let c = if nm <= 8 {
                let mut levels = [0.0f64; 8];
                self.clip_levels(j, &scratch.fired, &mut levels[..nm]);
                pair_centroid(op, pairs, &levels[..nm])
            } else {
                let levels = &mut scratch.levels[..nm];
                levels.fill(0.0);
                self.clip_levels(j, &scratch.fired, levels);
                pair_centroid(op, pairs, levels)
            };
            return c.unwrap_or(mid);
        }
        let n = op.xs.len();
        let (lo, hi) = if fast && self.plan.clip_max {
            match self.aggregate_clipped(j, scratch) {
                Some(span) => span,
                None => return mid,
            }
        } else {
            self.aggregate_full(j, scratch);
            (0, n)
        };
        let xs = &op.xs[lo..hi];
        let mu = &scratch.agg[lo..hi];
        defuzz_samples(d.defuzz, xs, mu).unwrap_or(mid)
    }
}

/// MATLAB's 101-point (N-point) centroid Σμx/Σμ over a triangle-partition output with one clip
/// level per MF: on each interval's samples μ = max(min(μ_fall, a), min(μ_rise, b)), the same
/// values as max-aggregating the clipped sets (the other MFs sample to 0 there), summed in one
/// pass without an aggregate buffer. None when Σμ = 0.
#[inline]
fn pair_centroid(
    op: &crate::system::OutputPlan,
    pairs: &[(usize, usize, u32, u32)],
    levels: &[f64],
) -> Option<f64> {
    let n = op.xs.len();
    let (mut s0, mut s1) = ([0.0f64; 4], [0.0f64; 4]);
    for &(start, end, fall, rise) in pairs {
        let (fall, rise) = (fall as usize, rise as usize);
        let (a, b) = (levels[fall], levels[rise]);
        if a == 0.0 && b == 0.0 {
            continue;
        }
        let f = &op.samples[fall * n + start..fall * n + end];
        let r = &op.samples[rise * n + start..rise * n + end];
        let xs = &op.xs[start..end];
        let mu = |fv: f64, rv: f64| {
            let u = if fv < a { fv } else { a };
            let w = if rv < b { rv } else { b };
            if u > w { u } else { w }
        };
        for ((f4, r4), x4) in f
            .chunks_exact(4)
            .zip(r.chunks_exact(4))
            .zip(xs.chunks_exact(4))
        {
            for k in 0..4 {
                let m = mu(f4[k], r4[k]);
                s0[k] += m;
                s1[k] += m * x4[k];
            }
        }
        let tail = xs.len() - xs.len() % 4;
        for ((&fv, &rv), &x) in f[tail..].iter().zip(&r[tail..]).zip(&xs[tail..]) {
            let m = mu(fv, rv);
            s0[0] += m;
            s1[0] += m * x;
        }
    }
    let den = (s0[0] + s0[1]) + (s0[2] + s0[3]);
    let num = (s1[0] + s1[1]) + (s1[2] + s1[3]);
    if den > 0.0 { Some(num / den) } else { None }
}

/// The (MF index, μ) of the ≤ 2 non-zero MFs of a trimf partition at `x`, and their count.
#[inline(always)]
fn active_sets(part: &PartitionInput, x: f64) -> ([(usize, f64); 2], u8) {
    let peaks = &part.peaks;
    let last = peaks.len() - 1;
    let mu = |k: usize| {
        let [a, b, c] = part.tri[k];
        trimf(x, a, b, c)
    };
    if x < peaks[0] || last == 0 {
        ([(part.order[0], mu(0)), (0, 0.0)], 1)
    } else if x >= peaks[last] {
        ([(part.order[last], mu(last)), (0, 0.0)], 1)
    } else {
        // peaks[s] <= x < peaks[s + 1]
        // The number of peaks <= x (what partition_point finds): for a few peaks as a sum of
        // independent comparisons rather than a dependent binary search.
        let below = if peaks.len() <= 8 {
            peaks.iter().map(|&p| usize::from(p <= x)).sum()
        } else {
            peaks.partition_point(|&p| p <= x)
        };
        let s = below - 1;
        ([(part.order[s], mu(s)), (part.order[s + 1], mu(s + 1))], 2)
    }
}

/// `Err(NonFiniteOutput)` for the first output that is NaN or infinite. Within the limits of
/// [`crate::limits`] this does not happen; it keeps an overflow from passing as a value.
#[inline]
fn check_finite(outputs: &[f64]) -> Result<(), FuzzyError> {
    match outputs.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(FuzzyError::NonFiniteOutput {
            index,
            value: outputs[index],
        }),
    }
}

/// MATLAB's discrete defuzzification of samples `mu` at `xs`; None when Σμ = 0 (nothing fired).
pub(crate) fn defuzz_samples(method: Defuzz, xs: &[f64], mu: &[f64]) -> Option<f64> {
    match method {
        Defuzz::Centroid { .. } => centroid_samples(xs, mu),
        Defuzz::Bisector { .. } => {
            let total: f64 = mu.iter().sum();
            if total <= 0.0 {
                return None;
            }
            let mut acc = 0.0;
            for (&x, &m) in xs.iter().zip(mu) {
                acc += m;
                if acc >= total / 2.0 {
                    return Some(x);
                }
            }
            xs.last().copied()
        }
        Defuzz::Mom { .. } | Defuzz::Som { .. } | Defuzz::Lom { .. } => {
            let max = mu.iter().copied().fold(0.0, f64::max);
            if max <= 0.0 {
                return None;
            }
            let at_max = xs
                .iter()
                .zip(mu)
                .filter(|(_, m)| **m == max)
                .map(|(x, _)| *x);
            match method {
                Defuzz::Mom { .. } => {
                    let (s, c) = at_max.fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
                    Some(s / c as f64)
                }
                // MATLAB: the maximiser of smallest / largest absolute value (first on ties).
                Defuzz::Som { .. } => at_max.reduce(|b, x| if x.abs() < b.abs() { x } else { b }),
                _ => at_max.reduce(|b, x| if x.abs() > b.abs() { x } else { b }),
            }
        }
        Defuzz::CentroidExact | Defuzz::WtAver | Defuzz::WtSum => None,
    }
}

/// Σμx/Σμ, each sum with four interleaved accumulators in its own pass (vectorises and breaks
/// the add latency chain; differs from a sequential sum only by rounding).
#[inline]
pub(crate) fn centroid_samples(xs: &[f64], mu: &[f64]) -> Option<f64> {
    let n = xs.len().min(mu.len());
    let (xs, mu) = (&xs[..n], &mu[..n]);
    let mut s0 = [0.0f64; 4];
    for m in mu.chunks_exact(4) {
        for k in 0..4 {
            s0[k] += m[k];
        }
    }
    let mut s1 = [0.0f64; 4];
    for (x, m) in xs.chunks_exact(4).zip(mu.chunks_exact(4)) {
        for k in 0..4 {
            s1[k] += m[k] * x[k];
        }
    }
    let tail = n - n % 4;
    for (x, m) in xs[tail..].iter().zip(&mu[tail..]) {
        s0[0] += m;
        s1[0] += m * x;
    }
    let den = (s0[0] + s0[1]) + (s0[2] + s0[3]);
    let num = (s1[0] + s1[1]) + (s1[2] + s1[3]);
    if den > 0.0 { Some(num / den) } else { None }
}

impl FuzzyInferenceSystem for Fis {
    fn num_inputs(&self) -> usize {
        self.def.inputs.len()
    }

    fn num_outputs(&self) -> usize {
        self.def.outputs.len()
    }

    #[inline]
    fn evaluate_into(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        scratch: &mut FisScratch,
    ) -> Result<(), FuzzyError> {
        self.prepare(inputs, outputs, scratch)?;
        if self.plan.grid.is_some() {
            self.fire_grid(scratch);
        } else {
            self.fire_all(scratch);
        }
        for (j, out) in outputs.iter_mut().enumerate() {
            *out = self.defuzzify_output(j, scratch, true);
        }
        check_finite(outputs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_defuzzifiers_follow_matlab() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let mu = [0.0, 0.5, 1.0, 1.0, 0.0];
        let p = 5;
        let c = defuzz_samples(Defuzz::Centroid { points: p }, &xs, &mu).unwrap();
        assert!((c - (0.5 + 2.0 + 3.0) / 2.5).abs() < 1e-15);
        // Bisector: first sample where the cumulative sum reaches half of 2.5.
        assert_eq!(
            defuzz_samples(Defuzz::Bisector { points: p }, &xs, &mu),
            Some(2.0)
        );
        assert_eq!(
            defuzz_samples(Defuzz::Mom { points: p }, &xs, &mu),
            Some(2.5)
        );
        assert_eq!(
            defuzz_samples(Defuzz::Som { points: p }, &xs, &mu),
            Some(2.0)
        );
        assert_eq!(
            defuzz_samples(Defuzz::Lom { points: p }, &xs, &mu),
            Some(3.0)
        );
        // MATLAB's som/lom pick the maximiser of smallest/largest absolute value.
        let xs = [-3.0, -2.0, -1.0, 0.0, 1.0];
        let mu = [0.0, 1.0, 1.0, 0.5, 0.0];
        assert_eq!(
            defuzz_samples(Defuzz::Som { points: p }, &xs, &mu),
            Some(-1.0)
        );
        assert_eq!(
            defuzz_samples(Defuzz::Lom { points: p }, &xs, &mu),
            Some(-2.0)
        );
        assert_eq!(
            defuzz_samples(Defuzz::Centroid { points: p }, &xs, &[0.0; 5]),
            None
        );
        assert_eq!(
            defuzz_samples(Defuzz::Mom { points: p }, &xs, &[0.0; 5]),
            None
        );
    }

    #[test]
    fn pair_centroid_equals_the_aggregate_buffer_centroid_on_the_paper_systems() {
        use crate::paper;
        for (range, table) in [
            (paper::GAMMA_RANGE, paper::GAMMA_TABLE),
            (paper::ALPHA_RANGE, paper::ALPHA_TABLE),
            ((-3.0, 5.0), paper::ALL_MEDIUM),
        ] {
            for points in [101, 7, 2, 1001] {
                let fis = paper::gamma_system(range, &table)
                    .unwrap()
                    .with_defuzz(Defuzz::Centroid { points })
                    .unwrap();
                let pairs = fis.plan.outputs[0].sample_pairs.as_ref();
                let pairs = pairs.expect("the paper's outputs are triangle partitions");
                assert_eq!(pairs.len(), 4);
                assert_eq!(pairs[3].1, points);
                let mut scratch = fis.new_scratch();
                let (mut fast, mut general) = ([0.0], [0.0]);
                let n = 61;
                for i in 0..=n {
                    for k in 0..=n {
                        let x = [
                            -1.1 + 2.2 * i as f64 / n as f64,
                            -1.1 + 2.2 * k as f64 / n as f64,
                        ];
                        fis.evaluate_into(&x, &mut fast, &mut scratch).unwrap();
                        fis.evaluate_general_into(&x, &mut general, &mut scratch)
                            .unwrap();
                        let scale = range.0.abs().max(range.1.abs());
                        assert!(
                            (fast[0] - general[0]).abs() <= 1e-13 * scale,
                            "N={points} {x:?}: {} vs {}",
                            fast[0],
                            general[0]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_non_finite_output_is_an_error_not_a_value() {
        // Validation refuses a range this wide; bypass it to reach the check in evaluation.
        let fis = crate::paper::gamma_system(crate::paper::GAMMA_RANGE, &crate::paper::GAMMA_TABLE)
            .unwrap();
        let mut def = fis.into_definition();
        def.outputs[0].range = (-1e308, 1e308);
        let plan = crate::system::build_plan(&def);
        let fis = Fis { def, plan };
        let mut scratch = fis.new_scratch();
        let mut out = [0.0];
        for x in [[0.2, -0.4], [1.0, 1.0]] {
            let e = fis.evaluate_into(&x, &mut out, &mut scratch).unwrap_err();
            assert!(
                matches!(e, FuzzyError::NonFiniteOutput { index: 0, .. }),
                "{e}"
            );
            let e = fis
                .evaluate_general_into(&x, &mut out, &mut scratch)
                .unwrap_err();
            assert!(
                matches!(e, FuzzyError::NonFiniteOutput { index: 0, .. }),
                "{e}"
            );
        }
        assert!(check_finite(&[1.0, f64::INFINITY]).is_err());
        assert!(check_finite(&[1.0, -1e300]).is_ok());
    }

    #[test]
    fn centroid_sum_equals_sequential_sum_to_rounding() {
        let xs: Vec<f64> = (0..101).map(|k| 10.0 + 0.8 * k as f64).collect();
        let mu: Vec<f64> = (0..101)
            .map(|k| ((k * 37 % 101) as f64 / 101.0).powi(2))
            .collect();
        let (mut n, mut d) = (0.0, 0.0);
        for (x, m) in xs.iter().zip(&mu) {
            n += m * x;
            d += m;
        }
        let c = centroid_samples(&xs, &mu).unwrap();
        assert!((c - n / d).abs() < 1e-12 * (n / d).abs());
    }
}
