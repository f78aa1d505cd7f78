//! Working memory of an evaluation, sized once per system so that evaluation does not
//! allocate. It sits below both the inference and the exact-centroid modules, which fill it.

use crate::operators::AggMethod;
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

/// Working memory of one evaluation; make it once with [`Fis::new_scratch`] and reuse it.
#[derive(Debug, Clone, Default)]
pub struct FisScratch {
    /// Clamped inputs.
    pub(crate) x: Vec<f64>,
    /// μ of each input MF (general path), input-major with stride `max_mfs_in`.
    pub(crate) mu: Vec<f64>,
    /// Fired rules (index, firing strength × weight), strength > 0.
    pub(crate) fired: Vec<(u32, f64)>,
    /// Aggregated output samples.
    pub(crate) agg: Vec<f64>,
    /// Clip level per output MF.
    pub(crate) levels: Vec<f64>,
    /// Active (MF index, μ) per input on the grid path.
    pub(crate) active: Vec<[(usize, f64); 2]>,
    /// Number of active MFs per input on the grid path.
    pub(crate) n_active: Vec<u8>,
    /// Implied sets (MF index, negated, level) for the exact centroid.
    pub(crate) sets: Vec<(usize, bool, f64)>,
    /// Implied sets on one interval as (a, b, level) for the exact centroid.
    pub(crate) lines: Vec<(f64, f64, f64)>,
    /// Breakpoint buffer for the exact centroid.
    pub(crate) pts: Vec<f64>,
}

impl FisScratch {
    /// A scratch sized for `fis`.
    pub fn for_system(fis: &Fis) -> Self {
        let mut s = Self::default();
        s.fit(fis);
        s
    }

    /// Grows the buffers for `fis` if needed (allocates only when too small).
    pub(crate) fn fit(&mut self, fis: &Fis) {
        let d = &fis.def;
        let p = &fis.plan;
        let n = d.inputs.len();
        let nr = d.rules.len();
        let grow = |v: &mut Vec<f64>, len: usize| {
            if v.len() < len {
                v.resize(len, 0.0);
            }
        };
        grow(&mut self.x, n);
        grow(&mut self.mu, n * p.max_mfs_in);
        grow(&mut self.agg, p.max_points);
        grow(&mut self.levels, p.max_mfs_out);
        if self.active.len() < n {
            self.active.resize(n, [(0, 0.0); 2]);
            self.n_active.resize(n, 0);
        }
        if self.fired.capacity() < nr {
            self.fired.reserve(nr);
        }
        if p.exact_sets > 0 {
            let sets = p.exact_sets;
            if self.sets.capacity() < sets {
                self.sets.reserve(sets);
            }
            if self.lines.capacity() < sets {
                self.lines.reserve(sets);
            }
            let pts = points_capacity(sets, d.aggregation == AggMethod::Max);
            grow(&mut self.pts, pts);
        }
    }
}
