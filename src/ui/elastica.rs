//! The analytic reference curve of the P–d plot.

/// (d, P) samples of the clamped elastica, first symmetric mode (R = 0), from
/// [`crate::analytic::elastica_curve`].
pub fn reference_curve(n: usize) -> Vec<(f64, f64)> {
    crate::analytic::elastica_curve(n)
}
