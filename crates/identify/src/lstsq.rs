//! Linear least squares of a tall system streamed in blocks of rows, with faer.
//!
//! The augmented matrix [A | b] is reduced block by block: each block of rows is stacked
//! under the current triangular factor and factored again (Householder QR), so memory stays
//! bounded by one block however long the data. The final factor R = [[R₁₁, z], [0, ρ]] gives
//! the solution R₁₁ x = z, the residual norm ρ = ‖A x − b‖, and, through the singular value
//! decomposition of R₁₁ D⁻¹ (D the column norms of A, which are those of R₁₁), the singular
//! values of the column-scaled regressor: its condition number and its null space. Every
//! factorisation runs sequentially (`Par::Seq`), so results do not depend on the thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::factor as qr;
use faer::linalg::svd;
use faer::{Mat, MatRef, Par};

/// Rows of data taken per block.
pub const BLOCK_ROWS: usize = 8192;

/// Most columns of [A | b] (unknowns + 1).
pub const MAX_COLUMNS: usize = 64;

/// Where a column's largest entry is put before the QR: [2^(E−1), 2^E) with E = 128.
///
/// faer's QR is slow on entries of ordinary magnitude: its overflow-safe norm also sums every
/// entry scaled by √(smallest normal) ≈ 1.5e-154, which is subnormal for |x| < 1, and other
/// steps meet subnormals for entries up to about 1e10; each subnormal operation is a microcode
/// assist. With the largest entry near 2^128 every entry above 2^-128 of it is at least 1,
/// and squares and products stay far from overflow. (600 000 × 23, one thread: 38–46 ms for
/// entries of magnitude 1e-6…1e10, 12 ms at 1e30…1e100.)
const COLUMN_EXPONENT: i32 = 128;

/// e with 2^e·x in [2^(E−1), 2^E), E = [`COLUMN_EXPONENT`], for a positive x, clamped to
/// |e| ≤ 1000 so that 2^±e is a normal number (0 for 0 and non-finite x: such columns are left
/// alone).
fn column_exponent(x: f64) -> i32 {
    if !(x.is_finite() && x > 0.0) {
        return 0;
    }
    // x = f·2^k with f in [0.5, 1): k from the biased exponent of a normal number. A
    // subnormal's biased exponent is 0, so k = −1022 (its true k is lower): 128 + 1022 is
    // clamped to 1000 as its own exponent would be.
    let k = ((x.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    (COLUMN_EXPONENT - k).clamp(-1000, 1000)
}

/// Streams blocks of rows of [A | b] into a triangular factor.
///
/// Every buffer (the block, the Householder coefficients, the QR's scratch) is allocated
/// once, when the accumulator is made; pushing rows and reducing blocks does not allocate.
#[derive(Debug)]
pub struct LstsqAccumulator {
    columns: usize,
    /// The current factor on top ((columns + 1) rows once any data came), then the block.
    work: Mat<f64>,
    filled: usize,
    has_factor: bool,
    rows: usize,
    scratch: QrScratch,
    /// A copy of the block being factored, for the aligned refactorisation.
    copy: Mat<f64>,
}

/// The triangular factor of a problem: R with RᵀR = [A | b]ᵀ[A | b], and the rows it stands
/// for. What a [`LstsqAccumulator`] of some rows hands to another by [`LstsqAccumulator::merge_factor`].
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// (columns + 1)² entries of R, column-major, upper triangular.
    r: Vec<f64>,
    /// Rows of data R stands for.
    rows: usize,
}

/// The QR's buffers: the Householder coefficients and faer's scratch memory.
struct QrScratch {
    coeff: Mat<f64>,
    req: faer::dyn_stack::StackReq,
    buf: MemBuffer,
}

impl std::fmt::Debug for QrScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QrScratch")
            .field("coeff", &self.coeff.shape())
            .finish_non_exhaustive()
    }
}

impl QrScratch {
    fn new(rows: usize, columns: usize) -> Self {
        let block = qr::recommended_block_size::<f64>(rows, columns);
        let req =
            qr::qr_in_place_scratch::<f64>(rows, columns, block, Par::Seq, Default::default());
        Self {
            coeff: Mat::zeros(block, rows.min(columns)),
            req,
            buf: MemBuffer::new(req),
        }
    }

    /// Householder QR of `a` in place (faer, sequential); returns faer's rank estimate.
    fn factor(&mut self, a: faer::MatMut<'_, f64>) -> usize {
        let (m, n) = a.shape();
        let size = m.min(n);
        let block = self.coeff.nrows().min(size).max(1);
        let need = qr::qr_in_place_scratch::<f64>(m, n, block, Par::Seq, Default::default());
        if need.unaligned_bytes_required() > self.req.unaligned_bytes_required() {
            // Not reached with the sizes the accumulator uses (the scratch is sized for its
            // largest block); kept so that a change of faer's needs cannot break the QR.
            self.req = need.or(self.req);
            self.buf = MemBuffer::new(self.req);
        }
        let coeff = self.coeff.as_mut().submatrix_mut(0, 0, block, size);
        qr::qr_in_place(
            a,
            coeff,
            Par::Seq,
            MemStack::new(&mut self.buf),
            Default::default(),
        )
        .rank
    }
}

/// The solution of a least-squares problem and its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct LstsqSolution {
    /// x minimising ‖A x − b‖ (with the null space of the scaled regressor removed).
    pub x: Vec<f64>,
    /// Standard errors √diag(σ̂² (AᵀA)⁻¹), σ̂² = ρ²/(rows − columns); ∞ along a null direction.
    pub std_error: Vec<f64>,
    /// Singular values of the column-scaled regressor, largest first.
    pub singular_values: Vec<f64>,
    /// Right singular vectors of the scaled regressor (same order as the singular values), in
    /// the scaled coordinates.
    pub directions: Vec<Vec<f64>>,
    /// ρ = ‖A x − b‖.
    pub residual_norm: f64,
    /// ‖b‖.
    pub rhs_norm: f64,
    /// Number of rows of A.
    pub rows: usize,
    /// R₁₁, the p×p upper-triangular factor with R₁₁ᵀR₁₁ = AᵀA, column-major: for any x,
    /// ‖A x − b‖² = ‖R₁₁ (x − x̂)‖² + ρ² when A has full rank (x̂ = `x`).
    pub factor: Vec<f64>,
}

impl LstsqSolution {
    /// Condition number of the column-scaled regressor, σ_max/σ_min (∞ if rank deficient).
    pub fn condition_number(&self) -> f64 {
        let max = self.singular_values.first().copied().unwrap_or(0.0);
        let min = self.singular_values.last().copied().unwrap_or(0.0);
        if min > 0.0 { max / min } else { f64::INFINITY }
    }
}

impl LstsqAccumulator {
    /// An empty problem with `columns` unknowns (fewer than [`MAX_COLUMNS`]).
    pub fn new(columns: usize) -> Self {
        assert!(columns < MAX_COLUMNS, "{columns} unknowns");
        let rows = BLOCK_ROWS + columns + 1;
        Self {
            columns,
            work: Mat::zeros(rows, columns + 1),
            filled: 0,
            has_factor: false,
            rows: 0,
            scratch: QrScratch::new(rows, columns + 1),
            copy: Mat::zeros(rows, columns + 1),
        }
    }

    /// Number of unknowns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Rows taken so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    fn top(&self) -> usize {
        if self.has_factor { self.columns + 1 } else { 0 }
    }

    /// Appends one row a (length `columns`) with right-hand side b.
    pub fn push(&mut self, a: &[f64], b: f64) {
        debug_assert_eq!(a.len(), self.columns);
        if self.filled == BLOCK_ROWS {
            self.reduce();
        }
        let row = self.top() + self.filled;
        for (j, v) in a.iter().enumerate() {
            self.work.col_as_slice_mut(j)[row] = *v;
        }
        self.work.col_as_slice_mut(self.columns)[row] = b;
        self.filled += 1;
        self.rows += 1;
    }

    /// Appends `b.len()` rows at once: `a` holds them column-major, `a[j·stride + r]` the entry
    /// of row r in column j (`stride` ≥ `b.len()`, `columns` columns).
    pub fn push_rows(&mut self, a: &[f64], stride: usize, b: &[f64]) {
        let n = b.len();
        assert!(n <= stride && n <= BLOCK_ROWS, "a block of {n} rows");
        assert!(self.columns == 0 || a.len() >= stride * (self.columns - 1) + n);
        if self.filled + n > BLOCK_ROWS {
            self.reduce();
        }
        let row = self.top() + self.filled;
        for j in 0..self.columns {
            self.work.col_as_slice_mut(j)[row..row + n]
                .copy_from_slice(&a[j * stride..j * stride + n]);
        }
        self.work.col_as_slice_mut(self.columns)[row..row + n].copy_from_slice(b);
        self.filled += n;
        self.rows += n;
    }

    /// Forgets every row taken (the buffers are kept).
    pub fn clear(&mut self) {
        self.filled = 0;
        self.has_factor = false;
        self.rows = 0;
    }

    /// The factor of everything taken so far, leaving this accumulator empty (its buffers are
    /// kept for the next problem).
    pub fn take_factor(&mut self) -> Factor {
        let n = self.columns + 1;
        let mut r = vec![0.0; n * n];
        if self.rows > 0 {
            self.reduce();
            let kept = n.min(self.rows);
            for j in 0..n {
                r[j * n..j * n + kept].copy_from_slice(&self.work.col_as_slice(j)[..kept]);
            }
        }
        let factor = Factor { r, rows: self.rows };
        self.clear();
        factor
    }

    /// Takes in a factor of other rows with the same unknowns, as if those rows had been
    /// pushed here: its rows are pushed, which keeps AᵀA, Aᵀb and ‖b‖ of the union, and its
    /// row count is added. Reducing independent blocks of rows in parallel and merging them in
    /// a fixed order is a tall-skinny QR whose result does not depend on the thread count.
    pub fn merge_factor(&mut self, factor: &Factor) {
        let n = self.columns + 1;
        assert_eq!(
            factor.r.len(),
            n * n,
            "merging problems of different widths"
        );
        if factor.rows == 0 {
            return;
        }
        let before = self.rows;
        let kept = n.min(factor.rows);
        self.push_rows(
            &factor.r[..n * (n - 1)],
            n,
            &factor.r[n * (n - 1)..n * (n - 1) + kept],
        );
        // push_rows took `kept` rows from the first `n - 1` columns; the rows' count is the
        // factor's.
        self.rows = before + factor.rows;
    }

    /// Takes in everything `other` holds (a problem over other rows with the same unknowns),
    /// see [`Self::merge_factor`].
    pub fn merge(&mut self, mut other: LstsqAccumulator) {
        assert_eq!(
            other.columns, self.columns,
            "merging problems of different widths"
        );
        let factor = other.take_factor();
        self.merge_factor(&factor);
    }

    /// Factors the stacked [R; block] and keeps R on top, with the pivot of column j in row j
    /// even where a column depends on the ones before it (what `solve` reads: z in the last
    /// column, ρ at (p, p)).
    ///
    /// Each column is first scaled by a power of two that brings its largest entry near 2^128
    /// ([`COLUMN_EXPONENT`]), and R is scaled back after: exact (powers of two), and it keeps
    /// faer's QR out of subnormal arithmetic.
    fn reduce(&mut self) {
        let n = self.columns + 1;
        let m = self.top() + self.filled;
        if m == 0 {
            return;
        }
        let mut scale = [0i32; MAX_COLUMNS];
        for (j, e) in scale.iter_mut().enumerate().take(n) {
            let col = &mut self.work.col_as_slice_mut(j)[..m];
            *e = column_exponent(col.iter().fold(0.0f64, |a, v| a.max(v.abs())));
            if *e != 0 {
                let f = 2f64.powi(*e);
                col.iter_mut().for_each(|v| *v *= f);
            }
        }
        let mut a = self.work.as_mut().subrows_mut(0, m);
        let size = m.min(n);
        // faer drops a (numerically) dependent column and returns an echelon factor; an
        // exactly dependent column is legitimate here (it is reported as a null direction),
        // so such a block is factored again from its copy keeping one row per column.
        let mut copy = self.copy.as_mut().subrows_mut(0, m);
        copy.copy_from(&a);
        if self.scratch.factor(a.as_mut()) < size {
            a.copy_from(&copy);
            householder_aligned(a.as_mut());
        }
        // Keep the upper triangle (zero what the Householder vectors left below it), scaled
        // back.
        for (j, e) in scale.iter().enumerate().take(n) {
            let col = self.work.col_as_slice_mut(j);
            col[(j + 1).min(m)..m].fill(0.0);
            if m < n {
                col[m..n].fill(0.0);
            }
            if *e != 0 {
                let f = 2f64.powi(-e);
                col[..(j + 1).min(m)].iter_mut().for_each(|v| *v *= f);
            }
        }
        self.has_factor = true;
        self.filled = 0;
    }

    /// Solves the problem; `None` if it has fewer rows than unknowns or the SVD fails.
    ///
    /// Directions whose scaled singular value is below `rank_tolerance`·σ_max are left out
    /// of the solution (minimum-norm in scaled coordinates) and get an infinite standard error.
    ///
    /// The regressor is scaled by columns before its singular values are taken: by
    /// `parameter_scale` (A D with D = diag of typical parameter magnitudes, so that a singular
    /// value says how much a direction moves the data at typical magnitudes) or, with `None`,
    /// by the inverse column norms.
    pub fn solve(
        mut self,
        rank_tolerance: f64,
        parameter_scale: Option<&[f64]>,
    ) -> Option<LstsqSolution> {
        let p = self.columns;
        if self.rows <= p {
            return None;
        }
        self.reduce();
        let r = self.work.as_ref().submatrix(0, 0, p + 1, p + 1);
        // x = D y with y the solution of the scaled problem; stored as 1/d to share the code.
        let scale: Vec<f64> = match parameter_scale {
            Some(d) => d.iter().map(|d| 1.0 / d).collect(),
            None => (0..p)
                .map(|j| (0..p).map(|i| r[(i, j)].powi(2)).sum::<f64>().sqrt())
                .map(|n| if n > 0.0 { n } else { 1.0 })
                .collect(),
        };
        let scaled = Mat::from_fn(p, p, |i, j| r[(i, j)] / scale[j]);
        let (s, u, v) = svd_of(scaled.as_ref())?;
        let z: Vec<f64> = (0..p).map(|i| r[(i, p)]).collect();
        let rho = r[(p, p)].abs();
        let rhs_norm = (z.iter().map(|v| v * v).sum::<f64>() + rho * rho).sqrt();
        let smax = s.first().copied().unwrap_or(0.0);
        let keep: Vec<bool> = s.iter().map(|v| *v > rank_tolerance * smax).collect();
        let dof = (self.rows - p) as f64;
        let sigma2 = rho * rho / dof;
        let mut x = vec![0.0; p];
        let mut var = vec![0.0; p];
        for k in 0..p {
            if !keep[k] {
                for (j, vr) in var.iter_mut().enumerate() {
                    if v[(j, k)].abs() > 1e-8 {
                        *vr = f64::INFINITY;
                    }
                }
                continue;
            }
            let coef = (0..p).map(|i| u[(i, k)] * z[i]).sum::<f64>() / s[k];
            for j in 0..p {
                x[j] += v[(j, k)] * coef;
                var[j] += (v[(j, k)] / s[k]).powi(2);
            }
        }
        let x = x.iter().zip(&scale).map(|(x, d)| x / d).collect();
        let std_error = var
            .iter()
            .zip(&scale)
            .map(|(v, d)| (sigma2 * v).sqrt() / d)
            .collect();
        let directions = (0..p)
            .map(|k| (0..p).map(|j| v[(j, k)]).collect())
            .collect();
        let factor = (0..p * p)
            .map(|k| {
                let (i, j) = (k % p, k / p);
                if i <= j { r[(i, j)] } else { 0.0 }
            })
            .collect();
        Some(LstsqSolution {
            x,
            std_error,
            singular_values: s,
            directions,
            residual_norm: rho,
            rhs_norm,
            rows: self.rows,
            factor,
        })
    }
}

/// Householder QR in place that keeps row j as the pivot row of column j even where the
/// column has nothing left below the diagonal (then no reflection is applied).
fn householder_aligned(mut a: faer::MatMut<'_, f64>) {
    let (m, n) = (a.nrows(), a.ncols());
    for j in 0..n.min(m) {
        let norm = (j..m).map(|i| a[(i, j)].powi(2)).sum::<f64>().sqrt();
        let below = (j + 1..m).map(|i| a[(i, j)].powi(2)).sum::<f64>();
        if norm == 0.0 || below == 0.0 {
            continue;
        }
        let alpha = if a[(j, j)] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = (j..m).map(|i| a[(i, j)]).collect();
        v[0] -= alpha;
        let vnorm2: f64 = v.iter().map(|x| x * x).sum();
        for c in j..n {
            let dot: f64 = v.iter().enumerate().map(|(k, vk)| vk * a[(j + k, c)]).sum();
            let f = 2.0 * dot / vnorm2;
            for (k, vk) in v.iter().enumerate() {
                a[(j + k, c)] -= f * vk;
            }
        }
    }
}

/// Singular values (nonincreasing), U and V of a small square matrix, sequentially.
fn svd_of(a: MatRef<'_, f64>) -> Option<(Vec<f64>, Mat<f64>, Mat<f64>)> {
    let n = a.nrows();
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let mut v = Mat::<f64>::zeros(n, n);
    let mut buf = MemBuffer::new(svd::svd_scratch::<f64>(
        n,
        n,
        svd::ComputeSvdVectors::Full,
        svd::ComputeSvdVectors::Full,
        Par::Seq,
        Default::default(),
    ));
    svd::svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    let values = (0..n).map(|i| s[i]).collect();
    Some((values, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Halves reduced apart and merged give the solution of the whole (a tall-skinny QR).
    #[test]
    fn merged_halves_solve_the_whole_problem() {
        let p = 5;
        let rows = BLOCK_ROWS + 777;
        let row = |i: usize| -> (Vec<f64>, f64) {
            let a: Vec<f64> = (0..p)
                .map(|j| ((i * (j + 3)) as f64 * 0.37 + j as f64).sin())
                .collect();
            let b = a
                .iter()
                .enumerate()
                .map(|(j, v)| v * (j as f64 - 1.5))
                .sum::<f64>()
                + 1e-3 * (i as f64 * 1.7).cos();
            (a, b)
        };
        let mut whole = LstsqAccumulator::new(p);
        let mut first = LstsqAccumulator::new(p);
        let mut second = LstsqAccumulator::new(p);
        for i in 0..rows {
            let (a, b) = row(i);
            whole.push(&a, b);
            if i < rows / 3 {
                first.push(&a, b);
            } else {
                second.push(&a, b);
            }
        }
        let mut merged = LstsqAccumulator::new(p);
        merged.merge(first);
        merged.merge(second);
        assert_eq!(merged.rows(), rows);
        let w = whole.solve(1e-12, None).unwrap();
        let m = merged.solve(1e-12, None).unwrap();
        for j in 0..p {
            assert!(
                (w.x[j] - m.x[j]).abs() <= 1e-12 * w.x[j].abs().max(1.0),
                "x[{j}]"
            );
            assert!((w.std_error[j] - m.std_error[j]).abs() <= 1e-9 * w.std_error[j]);
        }
        assert!((w.residual_norm - m.residual_norm).abs() <= 1e-9 * w.residual_norm);
        assert!((w.rhs_norm - m.rhs_norm).abs() <= 1e-12 * w.rhs_norm);
    }

    /// Rows pushed as column-major blocks (a block never straddles a reduction, so the blocks
    /// end elsewhere), and factors taken and merged, give the factor and solution of rows
    /// pushed one at a time; a cleared accumulator starts over.
    #[test]
    fn blocks_of_rows_and_factors_equal_single_rows() {
        let p = 7;
        let rows = 2 * BLOCK_ROWS + 5 * 6 + 3;
        let entry = |i: usize, j: usize| ((i * (j + 5)) as f64 * 0.113 + j as f64).cos();
        let rhs = |i: usize| (i as f64 * 0.07).sin();
        let mut single = LstsqAccumulator::new(p);
        for i in 0..rows {
            let a: Vec<f64> = (0..p).map(|j| entry(i, j)).collect();
            single.push(&a, rhs(i));
        }
        let mut blocks = LstsqAccumulator::new(p);
        blocks.push(&[9.0; 7], 1.0); // forgotten by clear
        blocks.clear();
        let mut i = 0;
        while i < rows {
            let n = 6.min(rows - i);
            let stride = 8;
            let mut a = vec![f64::NAN; stride * p];
            for j in 0..p {
                for r in 0..n {
                    a[j * stride + r] = entry(i + r, j);
                }
            }
            let b: Vec<f64> = (0..n).map(|r| rhs(i + r)).collect();
            blocks.push_rows(&a, stride, &b);
            i += n;
        }
        assert_eq!(blocks.rows(), rows);
        let (x1, x2) = (single.take_factor(), blocks.take_factor());
        assert_eq!(x1.rows, x2.rows);
        // R is unique up to the signs of its rows: compare RᵀR.
        let n = p + 1;
        let gram = |r: &[f64]| {
            let mut g = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    g[i * n + j] = (0..n).map(|k| r[i * n + k] * r[j * n + k]).sum::<f64>();
                }
            }
            g
        };
        let (g1, g2) = (gram(&x1.r), gram(&x2.r));
        let big = g1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (u, v) in g1.iter().zip(&g2) {
            assert!((u - v).abs() <= 1e-12 * big, "{u} against {v}");
        }
        assert_eq!((single.rows(), blocks.rows()), (0, 0));
        let mut merged = LstsqAccumulator::new(p);
        merged.merge_factor(&x1);
        merged.merge_factor(&Factor {
            r: vec![0.0; (p + 1) * (p + 1)],
            rows: 0,
        });
        assert_eq!(merged.rows(), rows);
        let solution = merged.solve(1e-12, None).unwrap();
        let mut again = LstsqAccumulator::new(p);
        for i in 0..rows {
            let a: Vec<f64> = (0..p).map(|j| entry(i, j)).collect();
            again.push(&a, rhs(i));
        }
        let direct = again.solve(1e-12, None).unwrap();
        for j in 0..p {
            assert!((solution.x[j] - direct.x[j]).abs() <= 1e-12 * direct.x[j].abs().max(1.0));
        }
    }

    /// The exponent that brings a column's largest entry into [2^127, 2^128).
    #[test]
    fn column_exponents_bring_the_largest_entry_near_two_to_the_128() {
        let (lo, hi) = (2f64.powi(COLUMN_EXPONENT - 1), 2f64.powi(COLUMN_EXPONENT));
        for x in [
            1.0,
            0.5,
            0.75,
            1e-250,
            1e200,
            123.456,
            0.999_999_999_999_9,
            2f64.powi(128),
            // The smallest without the clamp: 2^1000 · 2^-873 = 2^127.
            2f64.powi(-873),
            2f64.powi(-872),
        ] {
            let e = column_exponent(x);
            let y = x * 2f64.powi(e);
            assert!(lo <= y && y < hi, "{x:e}: 2^{e} x = {y:e}");
        }
        // Beyond 2^±1000 the exponent is clamped, so the factor stays a normal number.
        assert_eq!(column_exponent(2f64.powi(-874)), 1000);
        for tiny in [f64::MIN_POSITIVE, 3e-310, 5e-324] {
            assert_eq!(column_exponent(tiny), 1000, "{tiny:e}");
        }
        assert_eq!(column_exponent(f64::MAX), -896);
        assert_eq!((column_exponent(0.0), column_exponent(f64::NAN)), (0, 0));
        assert_eq!(column_exponent(f64::INFINITY), 0);
    }

    /// The columns' power-of-two scaling is exact: a system scaled by 2⁻⁴⁸⁰ (or one column by
    /// 2⁴⁰⁰) solves to the same digits as at unit scale.
    #[test]
    fn systems_of_any_scale_solve_alike() {
        let p = 3;
        let solve_at = |scale: f64, column: f64| {
            let mut acc = LstsqAccumulator::new(p);
            for k in 0..BLOCK_ROWS + 500 {
                let t = k as f64 * 0.01;
                let a = [scale, scale * t.sin() * column, scale * (2.0 * t).cos()];
                let b =
                    scale * (1.0 + 2.0 * t.sin() - 0.5 * (2.0 * t).cos() + 1e-3 * (7.0 * t).sin());
                acc.push(&a, b);
            }
            acc.solve(1e-12, None).unwrap()
        };
        let unit = solve_at(1.0, 1.0);
        let tiny = solve_at(2f64.powi(-480), 1.0);
        let wide = solve_at(1.0, 2f64.powi(400));
        for j in 0..p {
            assert_eq!(unit.x[j], tiny.x[j], "{j}");
            let back = if j == 1 { 2f64.powi(400) } else { 1.0 };
            assert_eq!(unit.x[j], wide.x[j] * back, "{j}");
        }
        assert!((unit.x[1] - 2.0).abs() < 1e-2);
    }

    /// A problem spread over several blocks matches the normal equations solved directly.
    #[test]
    fn streamed_solution_matches_the_normal_equations() {
        let p = 4;
        let mut acc = LstsqAccumulator::new(p);
        let mut ata = nalgebra::DMatrix::<f64>::zeros(p, p);
        let mut atb = nalgebra::DVector::<f64>::zeros(p);
        let truth = [1.5, -2.0, 0.25, 3.0];
        let rows = 2 * BLOCK_ROWS + 123;
        let mut rss = 0.0;
        let mut predicted = Vec::new();
        for k in 0..rows {
            let t = k as f64 * 1e-3;
            let a = [1.0, t.sin(), (3.0 * t).cos(), t * t];
            let noise = ((k * 7919) % 1000) as f64 / 1000.0 - 0.5;
            let b = a.iter().zip(&truth).map(|(a, x)| a * x).sum::<f64>() + 1e-3 * noise;
            acc.push(&a, b);
            let av = nalgebra::DVector::from_row_slice(&a);
            ata += &av * av.transpose();
            atb += &av * b;
            predicted.push((a, b));
        }
        let sol = acc.solve(1e-12, None).unwrap();
        let x = ata.clone().lu().solve(&atb).unwrap();
        for j in 0..p {
            assert!((sol.x[j] - x[j]).abs() < 1e-9 * x[j].abs().max(1.0), "{j}");
        }
        for (a, b) in predicted {
            let r = a.iter().zip(&sol.x).map(|(a, x)| a * x).sum::<f64>() - b;
            rss += r * r;
        }
        assert!((sol.residual_norm - rss.sqrt()).abs() < 1e-9 * rss.sqrt());
        let cov = ata.try_inverse().unwrap() * (rss / (rows - p) as f64);
        for j in 0..p {
            let se = cov[(j, j)].sqrt();
            assert!((sol.std_error[j] - se).abs() < 1e-6 * se, "{j}");
        }
    }

    /// A column that is a combination of others shows as a null direction.
    #[test]
    fn dependent_columns_have_a_null_direction() {
        let mut acc = LstsqAccumulator::new(3);
        for k in 0..100 {
            let t = k as f64 * 0.1;
            acc.push(&[t.sin(), t.cos(), 2.0 * t.sin()], t);
        }
        let sol = acc.solve(1e-9, None).unwrap();
        assert!(sol.condition_number() > 1e12);
        let null = &sol.directions[2];
        assert!(null[1].abs() < 1e-8);
        assert!((null[0].abs() - null[2].abs()).abs() < 1e-8);
        assert!(sol.std_error[0].is_infinite() && sol.std_error[2].is_infinite());
        assert!(sol.std_error[1].is_finite());
    }
}
