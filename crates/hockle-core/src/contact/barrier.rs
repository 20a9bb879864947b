//! The contact barrier: an energy of the gap g between two pieces of the tube that is zero
//! for g ≥ ĝ, grows without bound as g → 0, and is twice continuously differentiable
//! everywhere it is finite (the log barrier of Incremental Potential Contact, Li et al. 2020):
//!
//! b(g) = −(g − ĝ)² ln(g/ĝ) for 0 < g < ĝ, 0 for g ≥ ĝ.
//!
//! b(ĝ) = b′(ĝ) = b″(ĝ) = 0, so a pair entering the activation distance ĝ adds no jump to
//! the residual or the Jacobian; b′ < 0 and b″ > 0 on (0, ĝ), so the force pushes the pieces
//! apart and the Gauss–Newton stiffness b″ ∇g ∇gᵀ is positive semidefinite.

/// The barrier b(g) (m², per unit stiffness) for gap `g` and activation distance `g_hat`
/// (both m); `f64::INFINITY` for g ≤ 0.
pub fn energy(g: f64, g_hat: f64) -> f64 {
    if g >= g_hat {
        0.0
    } else if g <= 0.0 {
        f64::INFINITY
    } else {
        let x = g - g_hat;
        -x * x * (g / g_hat).ln()
    }
}

/// b′(g) (m): ≤ 0, zero for g ≥ ĝ; `f64::NEG_INFINITY` for g ≤ 0.
pub fn slope(g: f64, g_hat: f64) -> f64 {
    if g >= g_hat {
        0.0
    } else if g <= 0.0 {
        f64::NEG_INFINITY
    } else {
        let x = g - g_hat;
        -2.0 * x * (g / g_hat).ln() - x * x / g
    }
}

/// b″(g) (–): ≥ 0, zero for g ≥ ĝ; `f64::INFINITY` for g ≤ 0.
pub fn curvature(g: f64, g_hat: f64) -> f64 {
    if g >= g_hat {
        0.0
    } else if g <= 0.0 {
        f64::INFINITY
    } else {
        let x = g - g_hat;
        -2.0 * (g / g_hat).ln() - 4.0 * x / g + x * x / (g * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_differences_and_vanish_at_the_activation_distance() {
        let g_hat = 2e-4;
        for i in 1..200 {
            let g = g_hat * i as f64 / 190.0;
            let h = 1e-6 * g_hat;
            if (g - g_hat).abs() < 10.0 * h {
                continue; // the differences would straddle the end of the barrier
            }
            let fd1 = (energy(g + h, g_hat) - energy(g - h, g_hat)) / (2.0 * h);
            let fd2 = (slope(g + h, g_hat) - slope(g - h, g_hat)) / (2.0 * h);
            let s1 = slope(g, g_hat).abs().max(1e-12);
            let s2 = curvature(g, g_hat).abs().max(1e-6);
            assert!(
                (fd1 - slope(g, g_hat)).abs() <= 1e-5 * s1 + 1e-12,
                "b' at {g}"
            );
            assert!(
                (fd2 - curvature(g, g_hat)).abs() <= 1e-5 * s2 + 1e-6,
                "b'' at {g}"
            );
            if g < g_hat {
                assert!(
                    slope(g, g_hat) < 0.0 && curvature(g, g_hat) > 0.0,
                    "signs at {g}"
                );
            }
        }
        let just = g_hat * (1.0 - 1e-6);
        assert!(energy(just, g_hat) < 1e-18 && slope(just, g_hat).abs() < 1e-14);
        assert!(curvature(just, g_hat) < 1e-5);
        assert_eq!(energy(0.0, g_hat), f64::INFINITY);
        assert!(energy(1e-12, g_hat) > energy(1e-9, g_hat));
    }
}
