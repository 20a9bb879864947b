//! Coefficients of the first-order generalized-α method (Jansen, Whiting & Hulbert 2000;
//! paper refs 27–29), used for the time discretization of eq. 10.
//!
//! With `y¹ = y⁰ + Δt[(1−γ)ẏ⁰ + γẏ¹]` the residual is evaluated at `y^{α_f} = y⁰ + α_f(y¹−y⁰)`
//! and `ẏ^{α_m} = ẏ⁰ + α_m(ẏ¹−ẏ⁰)`, where `α_m = ½(3−ρ∞)/(1+ρ∞)`, `α_f = 1/(1+ρ∞)` and
//! `γ = ½ + α_m − α_f`: second order for every ρ∞ ∈ [0, 1], unconditionally stable, and
//! ρ∞ is the spectral radius of the amplification at Δt → ∞ (ρ∞ = 1: no dissipation).

/// The three weights of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralizedAlpha {
    /// Weight of the new level in the state, α_f (–).
    pub alpha_f: f64,
    /// Weight of the new level in the rate, α_m (–).
    pub alpha_m: f64,
    /// Newmark-type weight of the new rate, γ (–).
    pub gamma: f64,
}

impl GeneralizedAlpha {
    /// The weights for spectral radius at infinity `rho_inf` ∈ [0, 1].
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf);
        let alpha_f = 1.0 / (1.0 + rho_inf);
        GeneralizedAlpha {
            alpha_f,
            alpha_m,
            gamma: 0.5 + alpha_m - alpha_f,
        }
    }

    /// The new rate ẏ¹ from the new value `y1`, the old value `y0` and rate `ydot0`, step `h` (s).
    #[inline]
    pub fn rate(&self, y1: f64, y0: f64, ydot0: f64, h: f64) -> f64 {
        (y1 - y0) / (self.gamma * h) - (1.0 - self.gamma) / self.gamma * ydot0
    }

    /// The coefficients of [`GeneralizedAlpha::rate`] for a step `h` (s), computed once
    /// per step so that evaluating the rate at every unknown divides nothing.
    pub fn rate_coefficients(&self, h: f64) -> RateCoefficients {
        RateCoefficients {
            new: 1.0 / (self.gamma * h),
            old_rate: (1.0 - self.gamma) / self.gamma,
        }
    }

    /// ∂ẏ^{α_m}/∂y¹ = α_m/(γh) (1/s).
    #[inline]
    pub fn rate_weight(&self, h: f64) -> f64 {
        self.alpha_m / (self.gamma * h)
    }
}

/// `ẏ¹ = new · (y¹ − y⁰) − old_rate · ẏ⁰`: the rate of [`GeneralizedAlpha::rate`] with its
/// divisions done once per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateCoefficients {
    /// 1/(γh) (1/s).
    pub new: f64,
    /// (1 − γ)/γ (–).
    pub old_rate: f64,
}

impl RateCoefficients {
    /// The new-level rate from the new value `y1`, the old value `y0` and the old rate
    /// `ydot0`.
    #[inline]
    pub fn rate(&self, y1: f64, y0: f64, ydot0: f64) -> f64 {
        (y1 - y0) * self.new - self.old_rate * ydot0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of ẏ = z y (h = 1) from (y0, ẏ0): returns (y1, ẏ1).
    fn step(ga: &GeneralizedAlpha, z: f64, y0: f64, ydot0: f64) -> (f64, f64) {
        let f = |y1: f64| {
            let ydot1 = ga.rate(y1, y0, ydot0, 1.0);
            let ydot_am = ydot0 + ga.alpha_m * (ydot1 - ydot0);
            let y_af = y0 + ga.alpha_f * (y1 - y0);
            ydot_am - z * y_af
        };
        let b = f(0.0);
        let a = f(1.0) - b;
        let y1 = -b / a;
        (y1, ga.rate(y1, y0, ydot0, 1.0))
    }

    /// Spectral radius of the 2×2 amplification matrix of (y, ẏ).
    fn spectral_radius(ga: &GeneralizedAlpha, z: f64) -> f64 {
        let (a11, a21) = step(ga, z, 1.0, 0.0);
        let (a12, a22) = step(ga, z, 0.0, 1.0);
        let tr = a11 + a22;
        let det = a11 * a22 - a12 * a21;
        let disc = tr * tr - 4.0 * det;
        if disc >= 0.0 {
            let r = disc.sqrt();
            ((tr + r) * 0.5).abs().max(((tr - r) * 0.5).abs())
        } else {
            det.sqrt()
        }
    }

    #[test]
    fn spectral_radius_at_infinity_is_rho_inf() {
        for rho in [0.0, 0.3, 0.5, 1.0] {
            let ga = GeneralizedAlpha::new(rho);
            let r = spectral_radius(&ga, -1e9);
            assert!((r - rho).abs() < 1e-3, "rho {rho}: {r}");
        }
    }

    #[test]
    fn global_error_is_second_order() {
        // ẏ = −y on [0, 1] from the consistent start (1, −1), with steps 1/n.
        for rho in [0.0, 0.5, 1.0] {
            let ga = GeneralizedAlpha::new(rho);
            let err = |n: usize| {
                let z = -1.0 / n as f64;
                let (mut y, mut yd) = (1.0, -1.0);
                for _ in 0..n {
                    let (y1, yd1) = step(&ga, z, y, yd / n as f64);
                    y = y1;
                    yd = yd1 * n as f64;
                }
                (y - (-1.0f64).exp()).abs()
            };
            let order = (err(40) / err(80)).log2();
            assert!((order - 2.0).abs() < 0.1, "rho {rho}: order {order}");
        }
    }
}
