//! Banded LU factorization with partial pivoting (the algorithm of LAPACK's `dgbtf2`), for
//! the block-banded Newton matrix of the box scheme: O(n · kl · (kl + ku)) work, no dense
//! matrix, no allocation after construction.

/// Why a banded solve failed.
#[derive(Clone, Copy, Debug, thiserror::Error, PartialEq)]
pub enum BandedError {
    /// A zero pivot was met: the matrix is singular to working precision.
    #[error("the Newton matrix is singular (zero pivot in column {column})")]
    Singular {
        /// The column of the zero pivot.
        column: usize,
    },
}

/// A square banded matrix with `kl` sub- and `ku` super-diagonals, stored column by column
/// with `kl` extra rows for the fill-in of pivoting, and its LU factors after [`factor`].
///
/// [`factor`]: BandedMatrix::factor
#[derive(Clone, Debug)]
pub struct BandedMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    ld: usize,
    data: Vec<f64>,
    pivots: Vec<usize>,
    /// Reciprocals of U's diagonal, so that the back substitution multiplies: a division
    /// on its critical path (one per row) costs several times a multiplication.
    inv_diag: Vec<f64>,
}

impl BandedMatrix {
    /// A zero n×n matrix with bandwidths `kl` (below) and `ku` (above the diagonal).
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let ld = 2 * kl + ku + 1;
        BandedMatrix {
            n,
            kl,
            ku,
            ld,
            data: vec![0.0; ld * n],
            pivots: vec![0; n],
            inv_diag: vec![0.0; n],
        }
    }

    /// Order n of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Sets every entry to zero (before a new assembly).
    pub fn clear(&mut self) {
        self.data.fill(0.0);
    }

    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        j * self.ld + (self.kl + self.ku + i - j)
    }

    /// True if (i, j) lies inside the band.
    #[inline]
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i <= j + self.kl && j <= i + self.ku
    }

    /// Adds `value` to entry (i, j), which must lie inside the band.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        debug_assert!(self.in_band(i, j), "({i}, {j}) outside the band");
        let k = self.index(i, j);
        self.data[k] += value;
    }

    /// Entry (i, j) before factorization (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }

    /// Factors the matrix in place into P·L·U.
    pub fn factor(&mut self) -> Result<(), BandedError> {
        let (n, kl, ku, ld) = (self.n, self.kl, self.ku, self.ld);
        let kv = kl + ku;
        // Zero the fill-in rows.
        for j in 0..n {
            for r in 0..kl {
                self.data[j * ld + r] = 0.0;
            }
        }
        let mut ju = 0usize;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            // Pivot search in column j, rows j..=j+km.
            let col = j * ld + kv;
            let mut p = 0;
            let mut best = self.data[col].abs();
            for r in 1..=km {
                let a = self.data[col + r].abs();
                if a > best {
                    best = a;
                    p = r;
                }
            }
            self.pivots[j] = j + p;
            if best == 0.0 || !best.is_finite() {
                return Err(BandedError::Singular { column: j });
            }
            ju = ju.max((j + ku + p).min(n - 1));
            if p != 0 {
                // Swap rows j and j+p over columns j..=ju.
                for c in j..=ju {
                    let base = c * ld + kv + j - c;
                    self.data.swap(base, base + p);
                }
            }
            let inv = 1.0 / self.data[col];
            for r in 1..=km {
                self.data[col + r] *= inv;
            }
            // Rank-one update of the trailing block. Column c's entries lie after column
            // j's multipliers in storage, so the two slices never overlap.
            for c in (j + 1)..=ju {
                let base = c * ld + kv + j - c;
                let (head, tail) = self.data.split_at_mut(base);
                let u = tail[0];
                if u != 0.0 {
                    let l = &head[col + 1..=col + km];
                    for (a, lij) in tail[1..=km].iter_mut().zip(l) {
                        *a -= lij * u;
                    }
                }
            }
        }
        for (j, inv) in self.inv_diag.iter_mut().enumerate() {
            *inv = 1.0 / self.data[j * ld + kv];
        }
        Ok(())
    }

    /// Solves A x = b in place with the factors of [`BandedMatrix::factor`].
    pub fn solve(&self, b: &mut [f64]) {
        let (n, kl, ku, ld) = (self.n, self.kl, self.ku, self.ld);
        let kv = kl + ku;
        // Forward: apply P and L.
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let p = self.pivots[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if bj != 0.0 {
                let col = j * ld + kv;
                let l = &self.data[col + 1..=col + km];
                for (bi, lij) in b[j + 1..=j + km].iter_mut().zip(l) {
                    *bi -= lij * bj;
                }
            }
        }
        // Backward: U has kl + ku super-diagonals.
        for j in (0..n).rev() {
            let col = j * ld + kv;
            let x = b[j] * self.inv_diag[j];
            b[j] = x;
            if x != 0.0 {
                // Column j of U above the diagonal, rows top..j, is stored contiguously
                // just before the diagonal entry.
                let top = j.saturating_sub(kv);
                let u = &self.data[col - (j - top)..col];
                for (bi, uij) in b[top..j].iter_mut().zip(u) {
                    *bi -= uij * x;
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::solver::dense_reference::assert_matches_dense;

    #[test]
    fn matches_dense_elimination_with_pivoting() {
        let (n, kl, ku) = (40, 5, 3);
        let mut m = BandedMatrix::new(n, kl, ku);
        let mut dense = vec![vec![0.0; n]; n];
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..n {
            for j in 0..n {
                if m.in_band(i, j) {
                    // Small diagonal forces pivoting.
                    let v = if i == j { 1e-3 * rnd() } else { rnd() };
                    m.add(i, j, v);
                    dense[i][j] = v;
                }
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        m.factor().unwrap();
        m.solve(&mut x);
        assert_matches_dense(&x, dense, &b, "banded");
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut m = BandedMatrix::new(4, 1, 1);
        m.add(0, 0, 1.0);
        m.add(1, 1, 1.0);
        m.add(3, 3, 1.0);
        assert_eq!(m.factor(), Err(BandedError::Singular { column: 2 }));
    }
}
