//! Closed-form and semi-analytic results the tests and the figures compare against
//! (the checks of crates/hockle-core/tests/it/analytic.rs): complete elliptic integrals, the clamped elastica, the
//! buckling conditions of the twisted rod (paper eq. 14) and of the chiral rod (eq. 21), and
//! the linear natural frequencies of the straight clamped rod.
//!
//! Normalizations are the paper's: end tension P = f3 L²/(4π²A) (tension positive, eq. 13),
//! end torque T = q3 L/(2πA) (eq. 15), end shortening d normalized by L.
//!
//! All functions are pure and allocation-free except the curve builders.

use std::f64::consts::PI;

/// Complete elliptic integrals of the first and second kind, (K(m), E(m)), of **parameter**
/// m = k² (k the modulus), for m ∈ [0, 1); computed by the arithmetic–geometric mean:
/// K = π / (2 AGM(1, √(1−m))), E = K (1 − Σₙ 2ⁿ⁻¹ cₙ²) with c₀² = m. Returns NaN outside
/// [0, 1) (K diverges at m = 1).
pub fn elliptic_ke(m: f64) -> (f64, f64) {
    if !(0.0..1.0).contains(&m) {
        return (f64::NAN, f64::NAN);
    }
    ke_from_parts(m, 1.0 - m)
}

/// Complete elliptic integral of the first kind K(m) of parameter m = k² ∈ [0, 1).
pub fn elliptic_k(m: f64) -> f64 {
    elliptic_ke(m).0
}

/// Complete elliptic integral of the second kind E(m) of parameter m = k² ∈ [0, 1).
pub fn elliptic_e(m: f64) -> f64 {
    elliptic_ke(m).1
}

/// (K, E) from the parameter m and the complementary parameter m1 = 1 − m, each given
/// accurately (so that m → 1 keeps its precision through m1).
fn ke_from_parts(m: f64, m1: f64) -> (f64, f64) {
    let mut a = 1.0_f64;
    let mut b = m1.sqrt();
    let mut c = m.sqrt();
    // Σ 2^(n−1) c_n², starting with n = 0: c_0² = m.
    let mut sum = 0.5 * m;
    let mut weight = 0.5;
    for _ in 0..64 {
        let a_next = 0.5 * (a + b);
        // c_{n+1} = (a_n − b_n)/2 = c_n²/(4 a_{n+1}), without the cancellation of the
        // difference.
        c = c * c / (4.0 * a_next);
        b = (a * b).sqrt();
        a = a_next;
        weight *= 2.0;
        sum += weight * c * c;
        if c <= 1e-17 * a {
            break;
        }
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// (K, E) as functions of λ = −ln(1 − m) ∈ [0, ∞), the variable in which the elastica is
/// solved: it keeps full precision both as m → 0 (λ ≈ m) and as m → 1 (d → 2). Beyond
/// λ = 80 (1 − m < 2e-35) the asymptotic forms K = ln 4 + λ/2, E = 1 are exact in double
/// precision (their corrections are O((1−m) ln(1−m))).
fn ke_from_lambda(lambda: f64) -> (f64, f64) {
    if lambda > 80.0 {
        return (4.0_f64.ln() + 0.5 * lambda, 1.0);
    }
    let m1 = (-lambda).exp();
    let m = -(-lambda).exp_m1();
    ke_from_parts(m, m1)
}

/// End shortening and tension (d, P) of the clamped elastica in its first symmetric mode
/// (planar, untwisted, the paper's curve 1 of Fig. 4), parametric in the **modulus**
/// k ∈ [0, 1): P = −4K(k)²/π², d = 2(1 − E(k)/K(k)), with K, E of parameter m = k².
/// k = 0 is the straight rod at the Euler load (d = 0, P = −1); k → 1 gives d → 2.
pub fn elastica_point(k: f64) -> (f64, f64) {
    let (kk, ee) = elliptic_ke(k * k);
    elastica_from_ke(kk, ee)
}

fn elastica_from_ke(kk: f64, ee: f64) -> (f64, f64) {
    (2.0 * (1.0 - ee / kk), -4.0 * kk * kk / (PI * PI))
}

/// End tension P of the clamped elastica (first symmetric mode) at end shortening
/// d ∈ [0, 2): solves d = 2(1 − E/K) for the modulus by bisection (in λ = −ln(1 − k²),
/// to the last bits of precision; |P| is then accurate to ~1e-14 relative) and returns
/// P = −4K²/π². d = 0 gives the Euler load −1. Returns NaN for d outside [0, 2).
pub fn elastica_tension_at(d: f64) -> f64 {
    if !(0.0..2.0).contains(&d) {
        return f64::NAN;
    }
    if d == 0.0 {
        return -1.0;
    }
    let shortening = |lambda: f64| {
        let (kk, ee) = ke_from_lambda(lambda);
        elastica_from_ke(kk, ee).0
    };
    // d(λ) increases monotonically from 0 to 2; bracket the root.
    let mut lo = 0.0_f64;
    let mut hi = 1.0_f64;
    while shortening(hi) < d {
        lo = hi;
        hi *= 2.0;
        if hi > 1e300 {
            return f64::NAN;
        }
    }
    for _ in 0..400 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if shortening(mid) < d {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (kk, ee) = ke_from_lambda(0.5 * (lo + hi));
    elastica_from_ke(kk, ee).1
}

/// `n` points (d, P) of the clamped elastica's first mode at d_i = 2i/n, i = 0..n
/// (from the Euler load at d = 0 toward d → 2), for plotting the equilibrium curve.
pub fn elastica_curve(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let d = 2.0 * i as f64 / n as f64;
            (d, elastica_tension_at(d))
        })
        .collect()
}

/// cos(π√q) and sin(π√q)/√q as analytic functions of q (real for q < 0 too: cosh and
/// sinh, so that a tension P > T²/4 is allowed).
fn cos_sinc(q: f64) -> (f64, f64) {
    if q.abs() < 1e-10 {
        // Series: cos(π√q) = 1 − π²q/2 + …, sin(π√q)/√q = π(1 − π²q/6 + …).
        let p2 = PI * PI * q;
        return (1.0 - 0.5 * p2, PI * (1.0 - p2 / 6.0));
    }
    if q > 0.0 {
        let s = q.sqrt();
        ((PI * s).cos(), (PI * s).sin() / s)
    } else {
        let s = (-q).sqrt();
        ((PI * s).cosh(), (PI * s).sinh() / s)
    }
}

/// Residual of the paper's eq. 14, the buckling condition of the straight clamped rod
/// carrying tension P and torque T (both normalized):
/// cos(π√(T²−4P)) − cos(πT) − 2πP sin(π√(T²−4P))/√(T²−4P).
/// Zero on the buckling curve. Note that P = 0 is a trivial (double) root for every T, so a
/// root finder must look for a sign change, as [`critical_tension_twisted`] does.
pub fn buckling_residual(p: f64, t: f64) -> f64 {
    let (c, sn) = cos_sinc(t * t - 4.0 * p);
    c - (PI * t).cos() - 2.0 * PI * p * sn
}

/// Scan step in P of the root searches (the modes are ~1 apart in P; the smallest gap of
/// two nearby roots resolved is about this).
const SCAN_STEP: f64 = 2e-3;

/// The first `modes` buckling loads of eq. 14 along the curve P ↦ T(P), ordered from the
/// least compressive: sign changes of the residual found scanning P downward from `p_start`
/// in steps of [`SCAN_STEP`] down to `p_start − span`, each refined by bisection to the last
/// bit. Missing roots (none in the range) are NaN.
fn buckling_roots(torque: impl Fn(f64) -> f64, p_start: f64, span: f64, modes: usize) -> Vec<f64> {
    let f = |p: f64| buckling_residual(p, torque(p));
    let mut roots = Vec::with_capacity(modes);
    let steps = (span / SCAN_STEP).ceil() as usize;
    let mut p_hi = p_start;
    let mut f_hi = f(p_hi);
    for i in 1..=steps {
        if roots.len() == modes {
            break;
        }
        let p_lo = p_start - i as f64 * SCAN_STEP;
        let f_lo = f(p_lo);
        if f_lo == 0.0 {
            roots.push(p_lo);
        } else if f_hi != 0.0 && f_lo.signum() != f_hi.signum() {
            let (mut lo, mut hi, mut flo) = (p_lo, p_hi, f_lo);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let fm = f(mid);
                if fm == 0.0 {
                    lo = mid;
                    hi = mid;
                    break;
                }
                if fm.signum() == flo.signum() {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        p_hi = p_lo;
        f_hi = f_lo;
    }
    roots.resize(modes, f64::NAN);
    roots
}

/// The first buckling load P of the straight clamped rod under end torque T (eq. 14):
/// the largest root of the residual, excluding the trivial double root at P = 0. Buckling
/// happens when the end tension drops to this value.
///
/// Checks: T = 0 gives the Euler load P = −1; the critical torque of Greenhill's clamped
/// rod, T = x₁/π = 1.4303 (x₁ = 4.4934 the first positive root of tan x = x), gives P = 0;
/// larger |T| buckle the rod under tension (P > 0). Even in T.
///
/// Method: in s = √(T² − 4P) the residual is R(s) = cos πs − cos πT − (π/2)(T² − s²) sin(πs)/s;
/// it is negative for small s > 0, touches zero without a sign change at the trivial root
/// s = |T|, and changes sign at the genuine roots (for large s it oscillates like
/// (π/2)s sin πs, so a root always exists). The scan runs over s ∈ (0, |T| + 8] and the
/// root is refined by bisection to the last bit. NaN for non-finite T.
pub fn critical_tension_twisted(t: f64) -> f64 {
    if !t.is_finite() {
        return f64::NAN;
    }
    let t = t.abs();
    let r_exact = |s: f64| {
        let sn = if s < 1e-8 { PI } else { (PI * s).sin() / s };
        (PI * s).cos() - (PI * t).cos() - 0.5 * PI * (t * t - s * s) * sn
    };
    // Near the trivial double root s = |T| the residual is O((s − |T|)²) and rounding noise
    // could fake a sign change: evaluate no closer to it than 1e-6 (the sign of R is that of
    // R/(s − |T|)², which has no root there unless a genuine one sits at s = |T|).
    let r = |s: f64| {
        let gap = s - t;
        if gap.abs() < 1e-6 {
            r_exact(t + 1e-6_f64.copysign(gap))
        } else {
            r_exact(s)
        }
    };
    let s_max = t + 8.0;
    let step = 1e-3;
    let mut s_lo = 1e-6;
    let mut r_lo = r(s_lo);
    while s_lo < s_max {
        let s_hi = s_lo + step;
        let r_hi = r(s_hi);
        if r_hi == 0.0 || r_hi.signum() != r_lo.signum() {
            let (mut lo, mut hi, mut flo) = (s_lo, s_hi, r_lo);
            if r_hi == 0.0 {
                lo = s_hi;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let fm = r(mid);
                if fm.signum() == flo.signum() && fm != 0.0 {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            let s = 0.5 * (lo + hi);
            return 0.25 * (t * t - s * s);
        }
        s_lo = s_hi;
        r_lo = r_hi;
    }
    f64::NAN
}

/// The critical end tension P of mode `mode` (1, 2, 3, …) of the clamped chiral rod with
/// tension–torsion coupling k_c and stiffness ratio C/A = `c_over_a`, untwisted (R = 0):
/// the paper's eq. 21, i.e. eq. 14 with the reaction torque T = −k_c (C/A) P. Modes are
/// numbered from the least compressive. At k_c = 0 these are the clamped Euler modes
/// P = −1 (symmetric), −(x₁/π)² = −2.0457 (antisymmetric, tan x₁ = x₁), −4, … (Fig. 9).
/// NaN if `mode` is 0 or not found in P ∈ [−400, 0).
pub fn critical_tension_chiral(k_c: f64, c_over_a: f64, mode: usize) -> f64 {
    if mode == 0 {
        return f64::NAN;
    }
    critical_tensions_chiral(k_c, c_over_a, mode)[mode - 1]
}

/// The first `modes` critical end tensions of eq. 21 (see [`critical_tension_chiral`]), in
/// one scan; the values behind Fig. 9.
pub fn critical_tensions_chiral(k_c: f64, c_over_a: f64, modes: usize) -> Vec<f64> {
    if !(k_c.is_finite() && c_over_a.is_finite()) {
        return vec![f64::NAN; modes];
    }
    let kappa = k_c * c_over_a;
    // Start just below the trivial double root at P = 0.
    buckling_roots(|p| -kappa * p, -SCAN_STEP / 2.0, 400.0, modes)
}

/// Fig. 9: the first three critical tensions of eq. 21 at `n` couplings k_c evenly spaced
/// in [k_min, k_max] (n ≥ 2), as (k_c, [P₁, P₂, P₃]).
pub fn chiral_buckling_curve(
    k_min: f64,
    k_max: f64,
    n: usize,
    c_over_a: f64,
) -> Vec<(f64, [f64; 3])> {
    let n = n.max(2);
    (0..n)
        .map(|i| {
            let k_c = k_min + (k_max - k_min) * i as f64 / (n - 1) as f64;
            let p = critical_tensions_chiral(k_c, c_over_a, 3);
            (k_c, [p[0], p[1], p[2]])
        })
        .collect()
}

/// β₁L of the first bending mode of a clamped–clamped beam: the first positive root of
/// cos(βL) cosh(βL) = 1.
pub const CLAMPED_BETA1_L: f64 = 4.730_040_744_862_704;

/// First bending natural frequency ω₁ (rad/s) of a straight clamped–clamped rod of bending
/// stiffness `a` (N m²), mass per length `m` (kg/m) and length `l` (m):
/// ω₁ = (β₁L)²/L² · √(A/m) (Euler–Bernoulli). With `rotary_inertia` = Some(I) (the bending
/// mass moment of inertia per length I1 = I2, kg m) the Rayleigh-beam correction is applied
/// to first order in I/(m L²) through the Rayleigh quotient with the Euler–Bernoulli mode
/// shape φ: ω² = A∫φ''² / (m∫φ² + I∫φ'²) = ω₁² / (1 + (I/m) ∫φ'²/∫φ²), the integrals
/// evaluated by Simpson's rule on 4000 intervals.
pub fn clamped_beam_frequency(a: f64, m: f64, l: f64, rotary_inertia: Option<f64>) -> f64 {
    let bl = CLAMPED_BETA1_L;
    let omega_eb = bl * bl / (l * l) * (a / m).sqrt();
    match rotary_inertia {
        None => omega_eb,
        Some(i) => {
            let ratio = mode_slope_ratio() / (l * l);
            omega_eb / (1.0 + i / m * ratio).sqrt()
        }
    }
}

/// Curvature w''(s) (1/m) of the first clamped–clamped bending mode of a rod of length `l`
/// (m), scaled to unit midspan deflection: w = φ(s/L)/φ(½) with φ as in
/// [`clamped_beam_frequency`]. Unlike the Euler mode 1 − cos 2πs/L its fourth derivative
/// vanishes at the ends, so a rod released from rest in this shape accelerates from zero
/// at the clamps (initial data compatible with the clamped ends).
pub fn clamped_beam_mode_curvature(s: f64, l: f64) -> f64 {
    let b = CLAMPED_BETA1_L;
    let sigma = (b.cosh() - b.cos()) / (b.sinh() - b.sin());
    let phi = |y: f64| y.cosh() - y.cos() - sigma * (y.sinh() - y.sin());
    let y = b * s / l;
    (b / l).powi(2) * (y.cosh() + y.cos() - sigma * (y.sinh() + y.sin())) / phi(0.5 * b)
}

/// ∫₀¹ φ'² dx / ∫₀¹ φ² dx for the first clamped–clamped mode on the unit interval,
/// φ(x) = cosh βx − cos βx − σ (sinh βx − sin βx), σ = (cosh β − cos β)/(sinh β − sin β),
/// β = β₁L. Simpson's rule.
fn mode_slope_ratio() -> f64 {
    let b = CLAMPED_BETA1_L;
    let sigma = (b.cosh() - b.cos()) / (b.sinh() - b.sin());
    let phi = |x: f64| {
        let y = b * x;
        y.cosh() - y.cos() - sigma * (y.sinh() - y.sin())
    };
    let dphi = |x: f64| {
        let y = b * x;
        b * (y.sinh() + y.sin() - sigma * (y.cosh() - y.cos()))
    };
    let n = 4000;
    let h = 1.0 / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..=n {
        let x = j as f64 * h;
        let w = if j == 0 || j == n {
            1.0
        } else if j % 2 == 1 {
            4.0
        } else {
            2.0
        };
        num += w * dphi(x).powi(2);
        den += w * phi(x).powi(2);
    }
    num / den
}

/// First torsional natural frequency ω (rad/s) of a straight rod clamped at both ends, of
/// torsional stiffness `c` (N m²), polar mass moment of inertia per length `i3` (kg m) and
/// length `l` (m): ω = (π/L) √(C/I3).
pub fn torsion_frequency(c: f64, i3: f64, l: f64) -> f64 {
    PI / l * (c / i3).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_mode_curvature_integrates_to_a_clamped_shape() {
        // w = ∬ w'' by the trapezoidal rule: w(0) = w'(0) = 0 by construction; the mode
        // gives w'(L) = w(L) = 0, unit midspan deflection and a symmetric curvature.
        let (l, n) = (2.0, 20000);
        let h = l / n as f64;
        let k = |s: f64| clamped_beam_mode_curvature(s, l);
        let (mut slope, mut w, mut w_mid) = (0.0, 0.0, 0.0);
        for j in 0..n {
            let s = j as f64 * h;
            let slope_next = slope + 0.5 * h * (k(s) + k(s + h));
            w += 0.5 * h * (slope + slope_next);
            slope = slope_next;
            if j + 1 == n / 2 {
                w_mid = w;
            }
        }
        assert!(slope.abs() < 1e-6, "w'(L) = {slope}");
        assert!(w.abs() < 1e-6, "w(L) = {w}");
        assert!((w_mid - 1.0).abs() < 1e-6, "w(L/2) = {w_mid}");
        assert!((k(0.3) - k(l - 0.3)).abs() < 1e-9);
    }

    #[test]
    fn series_and_closed_forms_agree_near_zero() {
        // K(m) = π/2 (1 + m/4 + 9m²/64 + …), E(m) = π/2 (1 − m/4 − 3m²/64 − …).
        let m = 1e-3;
        let (k, e) = elliptic_ke(m);
        let k_series = PI / 2.0 * (1.0 + m / 4.0 + 9.0 * m * m / 64.0);
        let e_series = PI / 2.0 * (1.0 - m / 4.0 - 3.0 * m * m / 64.0);
        assert!((k - k_series).abs() < 1e-9);
        assert!((e - e_series).abs() < 1e-9);
    }

    #[test]
    fn lambda_form_matches_parameter_form() {
        for m in [0.1, 0.5, 0.9, 0.999] {
            let (k1, e1) = elliptic_ke(m);
            let (k2, e2) = ke_from_lambda(-(1.0_f64 - m).ln());
            assert!((k1 - k2).abs() < 1e-12 * k1 && (e1 - e2).abs() < 1e-12);
        }
        // Continuity at the switch to the asymptotic form.
        let (k_a, e_a) = ke_from_lambda(80.0);
        let (k_b, e_b) = ke_from_lambda(80.0 + 1e-9);
        assert!((k_a - k_b).abs() < 1e-8 && (e_a - e_b).abs() < 1e-12);
    }
}
