//! The analytic reference curve of the P–d plot.
//!
//! PLACEHOLDER, TO BE REPLACED by `hockle::analytic::elastica_curve(n)` (analytic branch):
//! switch [`reference_curve`] to call it and delete `placeholder_elastica_curve`. The
//! placeholder evaluates the same parametric clamped elastica (DESIGN.md §2): P = −4K(k)²/π²,
//! d = 2(1 − E(k)/K(k)), with K and E by the arithmetic–geometric mean.

use std::f64::consts::PI;

/// (d, P) samples of the clamped elastica, first symmetric mode (R = 0).
pub fn reference_curve(n: usize) -> Vec<(f64, f64)> {
    placeholder_elastica_curve(n)
}

/// Complete elliptic integrals K(k), E(k) of modulus k ∈ [0, 1) by the AGM, given k and
/// the complementary modulus k' = √(1 − k²) (passed to avoid cancellation near k = 1).
fn elliptic_ke(k: f64, k_prime: f64) -> (f64, f64) {
    let mut a = 1.0;
    let mut b = k_prime;
    let mut c = k;
    let mut sum = 0.5 * c * c;
    let mut pow2 = 0.5;
    for _ in 0..40 {
        if c.abs() < 1e-16 {
            break;
        }
        let an = 0.5 * (a + b);
        c = 0.5 * (a - b);
        b = (a * b).sqrt();
        a = an;
        pow2 *= 2.0;
        sum += pow2 * c * c;
    }
    let kk = PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// Placeholder for `analytic::elastica_curve`: n samples with k' = √(1 − k²) from 1 down to
/// 10⁻⁸ logarithmically (d from 0 up to ≈ 1.9).
fn placeholder_elastica_curve(n: usize) -> Vec<(f64, f64)> {
    let n = n.max(2);
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1) as f64;
            let k_prime = 10f64.powf(-8.0 * u);
            let k = (1.0 - k_prime * k_prime).max(0.0).sqrt();
            let (kk, ee) = elliptic_ke(k, k_prime);
            (2.0 * (1.0 - ee / kk), -4.0 * kk * kk / (PI * PI))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_the_euler_load() {
        let c = reference_curve(50);
        assert!(c[0].0.abs() < 1e-12);
        assert!((c[0].1 + 1.0).abs() < 1e-12);
        assert!(c.last().is_some_and(|p| p.0 > 1.8));
    }
}
