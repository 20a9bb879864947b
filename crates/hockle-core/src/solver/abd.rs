//! LU of the box scheme's Newton matrix in its own block structure: an "almost block
//! diagonal" (ABD) matrix — six clamp rows on node 0, twelve rows per grid interval on the
//! two nodes it joins, six clamp rows on node N (docs/numerics.md §5; the row order of
//! [`discretization`](super::discretization)).
//!
//! The factorization is Gaussian elimination with partial pivoting, one interval at a time:
//! the six rows carried from the left and the interval's twelve rows form an 18 × 24 stack,
//! whose first twelve columns (the unknowns of the left node) are eliminated with row
//! pivoting among all eighteen rows — the rows a banded LU with partial pivoting chooses
//! among, so the same pivots up to ties — leaving six rows on the right node to carry on.
//! Because a solve follows each factorization many times over (chord iterations), each
//! interval's elimination is stored as explicit small matrices: the solve is then one
//! 18 × 18 and one 12 × 12 matrix–vector product per interval, independent multiply–adds
//! that the CPU overlaps, instead of the long chains of dependent updates of a banded
//! substitution.
//!
//! Per interval, with z = [carried right-hand side (6); interval right-hand side (12)]:
//! - forward: `[w_e; c_{e+1}] = G_e z` (G_e = stage inverse: pivoting, multipliers and
//!   U_ee⁻¹ folded together), where `w_e = U_ee⁻¹ (L⁻¹Pz)[0..12]`;
//! - backward: `y_e = w_e − V_e y_{e+1}` with `V_e = U_ee⁻¹ U_e,e+1`;
//! - at the right end the carried six rows and the six clamp rows form a 12 × 12 system,
//!   solved by its explicit inverse.

use super::banded::BandedError;

/// Unknowns per node.
const NODE: usize = 12;
/// Clamp rows at each end (and rows carried from one interval to the next).
const HALF: usize = 6;
/// Rows of one elimination stage: the carried rows and the interval's rows.
const STACK: usize = HALF + NODE;

/// One interval's stored elimination (column-major small matrices).
#[derive(Clone, Debug)]
struct Stage {
    /// G_e: maps [carried rhs; interval rhs] to [w_e; next carried rhs]; `forward[c][r]`.
    forward: [[f64; STACK]; STACK],
    /// V_e = U_ee⁻¹ U_e,e+1; `coupling[c][r]`.
    coupling: [[f64; NODE]; NODE],
}

impl Default for Stage {
    fn default() -> Self {
        Stage {
            forward: [[0.0; STACK]; STACK],
            coupling: [[0.0; NODE]; NODE],
        }
    }
}

/// The Newton matrix of a grid of `intervals` intervals (order 12 (N + 1)) in ABD form, and
/// its factors after [`AbdMatrix::factor`]. Entries are addressed with global (row, column)
/// indices as in a dense matrix; only the blocks named in the module doc exist.
#[derive(Clone, Debug)]
pub struct AbdMatrix {
    intervals: usize,
    /// Clamp rows at node 0 (6 × 12, row-major).
    first: [[f64; NODE]; HALF],
    /// Rows of each interval e on nodes e (columns 0..12) and e+1 (12..24), row-major.
    rows: Vec<[[f64; 2 * NODE]; NODE]>,
    /// Clamp rows at node N (6 × 12, row-major).
    last: [[f64; NODE]; HALF],
    stages: Vec<Stage>,
    /// Inverse of the closing 12 × 12 system (column-major).
    closing_inverse: [[f64; NODE]; NODE],
}

impl AbdMatrix {
    /// A zero matrix for a grid of `intervals` intervals.
    pub fn new(intervals: usize) -> Self {
        AbdMatrix {
            intervals,
            first: [[0.0; NODE]; HALF],
            rows: vec![[[0.0; 2 * NODE]; NODE]; intervals],
            last: [[0.0; NODE]; HALF],
            stages: vec![Stage::default(); intervals],
            closing_inverse: [[0.0; NODE]; NODE],
        }
    }

    /// Order 12 (N + 1) of the matrix.
    pub fn order(&self) -> usize {
        NODE * (self.intervals + 1)
    }

    /// Sets every entry to zero (before a new assembly).
    pub fn clear(&mut self) {
        self.first = [[0.0; NODE]; HALF];
        self.last = [[0.0; NODE]; HALF];
        self.rows.fill([[0.0; 2 * NODE]; NODE]);
    }

    /// The storage slot of entry (i, j), if it lies in one of the blocks.
    #[inline]
    fn slot(&mut self, i: usize, j: usize) -> Option<&mut f64> {
        let n = self.intervals;
        if i < HALF {
            return self.first[i].get_mut(j);
        }
        let r = i - HALF;
        if r < NODE * n {
            let (e, k) = (r / NODE, r % NODE);
            let c = j.checked_sub(NODE * e)?;
            return self.rows[e][k].get_mut(c);
        }
        let k = r - NODE * n;
        let c = j.checked_sub(NODE * n)?;
        self.last.get_mut(k)?.get_mut(c)
    }

    /// True if (i, j) lies in one of the blocks.
    pub fn in_blocks(&self, i: usize, j: usize) -> bool {
        let n = self.intervals;
        if i < HALF {
            return j < NODE;
        }
        let r = i - HALF;
        if r < NODE * n {
            let e = r / NODE;
            return j >= NODE * e && j < NODE * (e + 2);
        }
        r - NODE * n < HALF && j >= NODE * n && j < NODE * (n + 1)
    }

    /// Adds `value` to entry (i, j), which must lie in one of the blocks.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        match self.slot(i, j) {
            Some(a) => *a += value,
            None => debug_assert!(false, "({i}, {j}) outside the blocks"),
        }
    }

    /// Entry (i, j) before factorization (zero outside the blocks).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if !self.in_blocks(i, j) {
            return 0.0;
        }
        let n = self.intervals;
        if i < HALF {
            return self.first[i][j];
        }
        let r = i - HALF;
        if r < NODE * n {
            let (e, k) = (r / NODE, r % NODE);
            return self.rows[e][k][j - NODE * e];
        }
        self.last[r - NODE * n][j - NODE * n]
    }

    /// Factors the matrix: after this, [`AbdMatrix::solve`] solves with it. The entries
    /// are kept (a new assembly starts with [`AbdMatrix::clear`]).
    pub fn factor(&mut self) -> Result<(), BandedError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features `factor_avx2_fma` is compiled for.
            #[allow(unsafe_code)]
            return unsafe { self.factor_avx2_fma() };
        }
        self.factor_with::<false>()
    }

    /// The factorization compiled for AVX2 with fused multiply–adds.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn factor_avx2_fma(&mut self) -> Result<(), BandedError> {
        self.factor_with::<true>()
    }

    /// The factorization; `FUSED` as in [`AbdMatrix::solve_with`].
    #[inline(always)]
    fn factor_with<const FUSED: bool>(&mut self) -> Result<(), BandedError> {
        // The carried rows on the current left node, and a stage's working stack:
        // 24 matrix columns, then the 18 columns of the identity the row operations act on.
        let mut carried = self.first;
        for (e, (rows, stage)) in self.rows.iter().zip(self.stages.iter_mut()).enumerate() {
            let mut s = [[0.0; 2 * NODE + STACK]; STACK];
            for (r, row) in s.iter_mut().enumerate() {
                if r < HALF {
                    row[..NODE].copy_from_slice(&carried[r]);
                } else {
                    row[..2 * NODE].copy_from_slice(&rows[r - HALF]);
                }
                row[2 * NODE + r] = 1.0;
            }
            eliminate::<FUSED, _, _>(&mut s, NODE).map_err(|k| BandedError::Singular {
                column: NODE * e + k,
            })?;
            // X = U_ee⁻¹ [U_e,e+1 | T_top] by back substitution (30 columns).
            back_substitute::<FUSED, _, _>(&mut s);
            for (c, col) in stage.coupling.iter_mut().enumerate() {
                for (entry, row) in col.iter_mut().zip(&s) {
                    *entry = row[NODE + c];
                }
            }
            for (c, col) in stage.forward.iter_mut().enumerate() {
                for (entry, row) in col.iter_mut().zip(&s) {
                    *entry = row[2 * NODE + c];
                }
            }
            for (r, row) in carried.iter_mut().enumerate() {
                row.copy_from_slice(&s[NODE + r][NODE..2 * NODE]);
            }
        }
        // The closing system [carried; last clamp rows], inverted explicitly.
        let mut s = [[0.0; 2 * NODE]; NODE];
        for (r, row) in s.iter_mut().enumerate() {
            let source = if r < HALF {
                &carried[r]
            } else {
                &self.last[r - HALF]
            };
            row[..NODE].copy_from_slice(source);
            row[NODE + r] = 1.0;
        }
        eliminate::<FUSED, _, _>(&mut s, NODE).map_err(|k| BandedError::Singular {
            column: NODE * self.intervals + k,
        })?;
        back_substitute::<FUSED, _, _>(&mut s);
        for (c, col) in self.closing_inverse.iter_mut().enumerate() {
            for (entry, row) in col.iter_mut().zip(&s) {
                *entry = row[NODE + c];
            }
        }
        Ok(())
    }

    /// Solves A x = b in place with the factors of [`AbdMatrix::factor`]; `b` has the
    /// matrix's order.
    pub fn solve(&self, b: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features `solve_avx2_fma` is compiled for.
            #[allow(unsafe_code)]
            unsafe {
                self.solve_avx2_fma(b)
            };
            return;
        }
        self.solve_with::<false>(b);
    }

    /// The solve compiled for AVX2 with fused multiply–adds (four products per
    /// instruction instead of two): the solve is throughput-bound, so this halves it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn solve_avx2_fma(&self, b: &mut [f64]) {
        self.solve_with::<true>(b);
    }

    /// The solve; `FUSED` rounds each multiply–add once (`mul_add`, for CPUs with FMA).
    #[inline(always)]
    fn solve_with<const FUSED: bool>(&self, b: &mut [f64]) {
        let n = self.intervals;
        let mut carried = [0.0; HALF];
        carried.copy_from_slice(&b[..HALF]);
        for (e, stage) in self.stages.iter().enumerate() {
            let rhs = &b[HALF + NODE * e..HALF + NODE * (e + 1)];
            // The interval's own right-hand side first: those products do not wait for the
            // carried values of the interval before.
            let mut out = [0.0; STACK];
            for (col, &z) in stage.forward[HALF..].iter().zip(rhs) {
                axpy::<FUSED, STACK>(&mut out, col, z);
            }
            for (col, &z) in stage.forward[..HALF].iter().zip(&carried) {
                axpy::<FUSED, STACK>(&mut out, col, z);
            }
            b[NODE * e..NODE * (e + 1)].copy_from_slice(&out[..NODE]);
            carried.copy_from_slice(&out[NODE..]);
        }
        let mut z = [0.0; NODE];
        z[..HALF].copy_from_slice(&carried);
        z[HALF..].copy_from_slice(&b[HALF + NODE * n..]);
        let mut next = [0.0; NODE];
        for (col, &zc) in self.closing_inverse.iter().zip(&z) {
            axpy::<FUSED, NODE>(&mut next, col, zc);
        }
        b[NODE * n..].copy_from_slice(&next);
        for (e, stage) in self.stages.iter().enumerate().rev() {
            // Two partial sums halve the chain of dependent additions.
            let mut even = [0.0; NODE];
            let mut odd = [0.0; NODE];
            for (pair, y) in stage.coupling.chunks_exact(2).zip(next.chunks_exact(2)) {
                axpy::<FUSED, NODE>(&mut even, &pair[0], y[0]);
                axpy::<FUSED, NODE>(&mut odd, &pair[1], y[1]);
            }
            let ye = &mut b[NODE * e..NODE * (e + 1)];
            for r in 0..NODE {
                ye[r] -= even[r] + odd[r];
            }
            next.copy_from_slice(ye);
        }
    }
}

/// `a · b + c`, rounded once (`mul_add`, for CPUs with FMA) or twice.
#[inline(always)]
fn multiply_add<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED { a.mul_add(b, c) } else { c + a * b }
}

/// `acc += a · z` entry by entry.
#[inline(always)]
fn axpy<const FUSED: bool, const K: usize>(acc: &mut [f64; K], a: &[f64; K], z: f64) {
    for (o, x) in acc.iter_mut().zip(a) {
        *o = multiply_add::<FUSED>(*x, z, *o);
    }
}

/// Gaussian elimination with partial pivoting of the first `pivots` columns of the row-major
/// stack `s` (all later columns are carried along). Returns the failing column on a zero or
/// non-finite pivot.
#[inline(always)]
fn eliminate<const FUSED: bool, const C: usize, const R: usize>(
    s: &mut [[f64; C]; R],
    pivots: usize,
) -> Result<(), usize> {
    for k in 0..pivots {
        let mut p = k;
        let mut best = s[k][k].abs();
        for (r, row) in s.iter().enumerate().skip(k + 1) {
            let a = row[k].abs();
            if a > best {
                best = a;
                p = r;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return Err(k);
        }
        if p != k {
            s.swap(k, p);
        }
        let (top, below) = s.split_at_mut(k + 1);
        let pivot_row = &top[k];
        let inv = 1.0 / pivot_row[k];
        for row in below.iter_mut() {
            let l = row[k] * inv;
            if l != 0.0 {
                row[k] = 0.0;
                for (a, u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *a = multiply_add::<FUSED>(-l, *u, *a);
                }
            }
        }
    }
    Ok(())
}

/// Replaces columns 12.. of the top 12 rows of an eliminated stack by U⁻¹ times them, U the
/// upper triangle of its first 12 columns.
#[inline(always)]
fn back_substitute<const FUSED: bool, const C: usize, const R: usize>(s: &mut [[f64; C]; R]) {
    for i in (0..NODE).rev() {
        let inv = 1.0 / s[i][i];
        let (top, rest) = s.split_at_mut(i + 1);
        let row = &mut top[i];
        for (k, solved) in rest[..NODE - 1 - i].iter().enumerate() {
            let u = row[i + 1 + k];
            if u != 0.0 {
                for (a, x) in row[NODE..].iter_mut().zip(&solved[NODE..]) {
                    *a = multiply_add::<FUSED>(-u, *x, *a);
                }
            }
        }
        for a in row[NODE..].iter_mut() {
            *a *= inv;
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::solver::dense_reference::assert_matches_dense;

    fn random() -> impl FnMut() -> f64 {
        let mut seed = 987654321u64;
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    /// A random ABD matrix whose diagonal is small, so that every stage must pivot, and
    /// the same matrix densely.
    fn random_matrix(intervals: usize) -> (AbdMatrix, Vec<Vec<f64>>) {
        let mut m = AbdMatrix::new(intervals);
        let n = m.order();
        let mut dense = vec![vec![0.0; n]; n];
        let mut rnd = random();
        for i in 0..n {
            for j in 0..n {
                if m.in_blocks(i, j) {
                    let v = if i == j { 1e-3 * rnd() } else { rnd() };
                    m.add(i, j, v);
                    dense[i][j] = v;
                }
            }
        }
        (m, dense)
    }

    #[test]
    fn matches_dense_elimination_with_pivoting() {
        for intervals in [1, 2, 7] {
            let (mut m, dense) = random_matrix(intervals);
            let n = m.order();
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(m.get(i, j), dense[i][j], "entry ({i}, {j})");
                }
            }
            let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin()).collect();
            let mut x = b.clone();
            m.factor().unwrap();
            m.solve(&mut x);
            assert_matches_dense(&x, dense, &b, &format!("N = {intervals}"));
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        // Identity except for an empty column in the second node.
        let mut m = AbdMatrix::new(2);
        for i in 0..m.order() {
            if i != 15 {
                m.add(i, i, 1.0);
            }
        }
        assert_eq!(m.factor(), Err(BandedError::Singular { column: 15 }));
    }
}
