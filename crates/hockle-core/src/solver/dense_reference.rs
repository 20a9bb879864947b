//! Dense Gaussian elimination with partial pivoting: the reference the banded and block
//! LU tests compare with.

/// Solves the dense system `a x = b` in place (`b` becomes x), destroying `a`.
#[allow(clippy::needless_range_loop)]
pub fn dense_solve(a: &mut [Vec<f64>], b: &mut [f64]) {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&x, &y| a[x][k].abs().total_cmp(&a[y][k].abs()))
            .unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let l = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= l * a[k][j];
            }
            b[i] -= l * b[k];
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * b[j]).sum();
        b[k] = (b[k] - s) / a[k][k];
    }
}

/// Asserts that `x` equals the dense elimination's solution of `a y = b` to 1e-9 relative
/// (the LU tests' common check); `what` names the case in the message.
pub fn assert_matches_dense(x: &[f64], mut a: Vec<Vec<f64>>, b: &[f64], what: &str) {
    let mut y = b.to_vec();
    dense_solve(&mut a, &mut y);
    for (i, (xi, yi)) in x.iter().zip(&y).enumerate() {
        assert!(
            (xi - yi).abs() < 1e-9 * (1.0 + yi.abs()),
            "{what}, unknown {i}: {xi} vs {yi}"
        );
    }
}
