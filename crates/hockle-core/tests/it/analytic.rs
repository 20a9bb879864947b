//! The analytic reference functions against values derived independently of them: tabulated
//! elliptic integrals, Legendre's relation, series expansions, classical constants, and an
//! independent determinant form of the linear buckling problem of the twisted clamped rod.

use hockle_core::analytic::*;
use nalgebra::{Complex, Matrix4};
use std::f64::consts::PI;

/// First positive root of tan x = x (classical constant; e.g. Abramowitz & Stegun Table 4.19).
const TAN_ROOT_1: f64 = 4.493_409_457_909_064;

/// C/A of the paper's benchmark rod (A/C = 1.4).
const C_OVER_A: f64 = 1.0 / 1.4;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn elliptic_integrals_at_zero_and_one_half() {
    // K(0) = E(0) = π/2 (the integrands are 1).
    let (k, e) = elliptic_ke(0.0);
    assert!(close(k, PI / 2.0, 1e-15) && close(e, PI / 2.0, 1e-15));
    // Tabulated at m = 1/2 (A&S Table 17.1; DLMF 19.6): K = 1.854074677301372,
    // E = 1.350643881047675.
    assert!(close(elliptic_k(0.5), 1.854_074_677_301_372, 1e-14));
    assert!(close(elliptic_e(0.5), 1.350_643_881_047_675, 1e-14));
}

#[test]
fn legendre_relation_holds() {
    // E(m)K(1−m) + E(1−m)K(m) − K(m)K(1−m) = π/2 for every m in (0, 1) (DLMF 19.7.1).
    for m in [1e-6, 0.1, 0.3, 0.5, 0.77, 0.95, 0.999_999] {
        let (k, e) = elliptic_ke(m);
        let (k1, e1) = elliptic_ke(1.0 - m);
        let lhs = e * k1 + e1 * k - k * k1;
        assert!(close(lhs, PI / 2.0, 1e-12), "m = {m}: {lhs}");
    }
}

#[test]
fn elliptic_k_near_one_follows_its_logarithmic_asymptote() {
    // K(m) = ln(4/√(1−m)) + O((1−m) ln(1−m)) as m → 1 (DLMF 19.12.1); E → 1.
    let m1: f64 = 1e-12;
    let (k, e) = elliptic_ke(1.0 - m1);
    let expected = (4.0 / m1.sqrt()).ln();
    // 1 − m is only represented to ~1e-4 relative at 1 − 1e-12; the asymptote's own error
    // is ~1e-11. K changes by ½·δm1/m1 = 1e-4·½ under that representation error.
    assert!(close(k, expected, 1e-4), "{k} vs {expected}");
    assert!(close(e, 1.0, 1e-9));
    assert!(elliptic_k(1.0).is_nan() && elliptic_k(-0.1).is_nan());
}

#[test]
fn elastica_starts_at_the_euler_load() {
    // k = 0: the straight rod at the clamped Euler load, d = 0, P = −1.
    let (d, p) = elastica_point(0.0);
    assert!(close(d, 0.0, 1e-15) && close(p, -1.0, 1e-15));
    assert_eq!(elastica_tension_at(0.0), -1.0);
    // Small-d expansion, from K = π/2(1 + m/4 + 9m²/64), E = π/2(1 − m/4 − 3m²/64):
    // d = m + m²/8 and P = −(1 + m/2 + 22m²/64), so P = −(1 + d/2 + 9d²/32) + O(d³).
    for d in [1e-6, 1e-4, 1e-3, 1e-2] {
        let expected = -(1.0 + d / 2.0 + 9.0 * d * d / 32.0);
        let p = elastica_tension_at(d);
        assert!(
            close(p, expected, 2.0 * d * d * d + 1e-14),
            "d = {d}: {p} vs {expected}"
        );
    }
}

#[test]
fn elastica_figure_eight_and_far_limit() {
    // The figure-eight elastica (the ends meet, d = 1) has 2E(k) = K(k), modulus
    // k = 0.908909 (Love, Treatise §263: k = sin 65.3°). Check d(k) there.
    let (d, _) = elastica_point(0.908_909);
    assert!(close(d, 1.0, 2e-5), "d = {d}");
    // As d → 2, E → 1 and K → ∞, so K = 1/(1 − d/2) and P = −4/(π²(1 − d/2)²).
    let d = 1.999;
    let expected = -4.0 / (PI * PI * (1.0 - d / 2.0_f64).powi(2));
    let p = elastica_tension_at(d);
    assert!(
        ((p - expected) / expected).abs() < 1e-9,
        "{p} vs {expected}"
    );
    assert!(elastica_tension_at(2.0).is_nan() && elastica_tension_at(-0.1).is_nan());
}

#[test]
fn elastica_tension_inverts_the_parametric_form() {
    for k in [0.05, 0.3, 0.6, 0.9, 0.99, 0.999_999] {
        let (d, p) = elastica_point(k);
        let p2 = elastica_tension_at(d);
        assert!(((p2 - p) / p).abs() < 1e-10, "k = {k}: {p2} vs {p}");
    }
}

#[test]
fn elastica_curve_is_monotone() {
    let curve = elastica_curve(200);
    assert_eq!(curve.len(), 200);
    assert_eq!(curve[0], (0.0, -1.0));
    for w in curve.windows(2) {
        assert!(w[1].0 > w[0].0 && w[1].1 < w[0].1, "{w:?}");
    }
}

#[test]
fn eq14_at_zero_torque_is_the_euler_load() {
    // T = 0: the residual factors as 2 sin(πa)(πa cos πa − sin πa), a = √(−P); its first
    // non-trivial root is a = 1, P = −1.
    assert!(buckling_residual(-1.0, 0.0).abs() < 1e-12);
    assert!(close(critical_tension_twisted(0.0), -1.0, 1e-12));
    // The second factor's first root is the antisymmetric clamped mode πa = x₁ (tan x = x).
    let p2 = -(TAN_ROOT_1 / PI).powi(2);
    assert!(buckling_residual(p2, 0.0).abs() < 1e-12);
}

#[test]
fn eq14_greenhill_torque_buckles_at_zero_tension() {
    // Greenhill's clamped rod under pure torque buckles at M L/A = 2 x₁ (tan x₁ = x₁),
    // i.e. T = M L/(2πA) = x₁/π = 1.4303 (Timoshenko & Gere §2.18: M = 2.861π A/L).
    let t = TAN_ROOT_1 / PI;
    let p = critical_tension_twisted(t);
    // There the genuine root meets the trivial double root (a triple root, R ~ (s − T)³),
    // so rounding (~1e-16) limits the root to ~(1e-16)^(1/3) in s, i.e. ~1e-5 in P.
    assert!(p.abs() < 2e-5, "P = {p}");
    // Slightly off that torque the root is simple again and on the right side of zero.
    assert!(critical_tension_twisted(t - 0.01) < 0.0);
    assert!(critical_tension_twisted(t + 0.01) > 0.0);
    // P = 0 is a trivial root of eq. 14 for every T (e.g. T = 2), but not a buckling load:
    // at T = 2 > 1.4303 the rod is already unstable without compression and needs a
    // tension P > 0 to stay straight.
    assert!(buckling_residual(0.0, 2.0).abs() < 1e-12);
    assert!(critical_tension_twisted(2.0) > 0.0);
}

#[test]
fn eq14_is_even_and_monotone_in_torque() {
    let mut last = f64::NEG_INFINITY;
    for i in 0..=30 {
        let t = 0.1 * i as f64;
        let p = critical_tension_twisted(t);
        assert!(p.is_finite() && p > last, "T = {t}: {p}");
        assert!(buckling_residual(p, t).abs() < 1e-9, "T = {t}");
        assert_eq!(p, critical_tension_twisted(-t));
        last = p;
    }
    assert!(critical_tension_twisted(f64::NAN).is_nan());
}

/// The linear buckling problem solved independently of eq. 14: the lateral deflection
/// w = x + iy of a straight rod under compression F and torque M obeys
/// A w'''' − i M w''' + F w'' = 0, so w = c₁ + c₂ z + c₃ e^{iλ₁z} + c₄ e^{iλ₂z} with
/// λ₁,₂ L = π(T ± √(T² − 4P)) in the paper's normalization; the clamped conditions
/// w = w' = 0 at both ends give a 4×4 determinant (L = 1) that vanishes at buckling.
fn clamped_determinant(p: f64, t: f64) -> f64 {
    let s = (t * t - 4.0 * p).sqrt();
    let (l1, l2) = (PI * (t + s), PI * (t - s));
    let i = Complex::new(0.0, 1.0);
    let one = Complex::new(1.0, 0.0);
    let zero = Complex::new(0.0, 0.0);
    let e1 = (i * l1).exp();
    let e2 = (i * l2).exp();
    #[rustfmt::skip]
    let m = Matrix4::new(
        one,  zero, one,         one,
        zero, one,  i * l1,      i * l2,
        one,  one,  e1,          e2,
        zero, one,  i * l1 * e1, i * l2 * e2,
    );
    m.determinant().norm()
}

#[test]
fn eq14_roots_zero_the_independent_determinant() {
    // R = 0.5 and R = 1 of the benchmark rod: T = (C/A) R, the straight rod's torque
    // C·2πR/L in the units of eq. 15.
    for r in [0.5, 1.0] {
        let t = C_OVER_A * r;
        let p = critical_tension_twisted(t);
        assert!(p > -1.0 && p < 0.0, "twist lowers the buckling load: {p}");
        let at_root = clamped_determinant(p, t);
        let nearby = clamped_determinant(p + 0.05, t).min(clamped_determinant(p - 0.05, t));
        assert!(
            at_root < 1e-9 * nearby,
            "R = {r}: |det| {at_root} vs {nearby}"
        );
    }
    // And at T = 0 the determinant vanishes at the Euler load.
    assert!(clamped_determinant(-1.0, 0.0) < 1e-9 * clamped_determinant(-1.05, 0.0));
}

#[test]
fn eq21_without_coupling_gives_the_clamped_modes() {
    // k_c = 0: T = 0 and eq. 21 is eq. 14 at T = 0, whose roots are a = 1 (P = −1),
    // πa = x₁ (P = −(x₁/π)² = −2.0457485), a = 2 (P = −4).
    let expected = [-1.0, -(TAN_ROOT_1 / PI).powi(2), -4.0];
    for (mode, p) in (1..=3).zip(expected) {
        let got = critical_tension_chiral(0.0, C_OVER_A, mode);
        assert!(close(got, p, 1e-11), "mode {mode}: {got} vs {p}");
    }
    assert!(critical_tension_chiral(0.0, C_OVER_A, 0).is_nan());
}

#[test]
fn eq21_is_eq14_with_the_reaction_torque() {
    // With coupling, the root P of mode 1 must be the eq.-14 buckling load at the torque it
    // induces, T = −k_c (C/A) P, and zero the independent determinant there.
    for k_c in [0.05, 0.1, 0.3, -0.1] {
        let p = critical_tension_chiral(k_c, C_OVER_A, 1);
        let t = -k_c * C_OVER_A * p;
        assert!(close(critical_tension_twisted(t), p, 1e-9), "k_c = {k_c}");
        let nearby = clamped_determinant(p + 0.05, t).min(clamped_determinant(p - 0.05, t));
        assert!(clamped_determinant(p, t) < 1e-9 * nearby, "k_c = {k_c}");
        // The coupling is felt only through T², so the sign of k_c does not matter.
        assert_eq!(p, critical_tension_chiral(-k_c, C_OVER_A, 1));
        // Torque lowers the first buckling load in magnitude.
        assert!(p > -1.0, "k_c = {k_c}: {p}");
    }
}

#[test]
fn fig9_curve_orders_the_modes() {
    let curve = chiral_buckling_curve(0.0, 0.5, 11, C_OVER_A);
    assert_eq!(curve.len(), 11);
    assert_eq!(curve[0].0, 0.0);
    assert!(close(curve[0].1[0], -1.0, 1e-11));
    for (k_c, p) in &curve {
        assert!(p[0] > p[1] && p[1] > p[2], "k_c = {k_c}: {p:?}");
        for (mode, &pm) in p.iter().enumerate() {
            let t = -k_c * C_OVER_A * pm;
            assert!(
                buckling_residual(pm, t).abs() < 1e-8,
                "k_c {k_c} mode {}",
                mode + 1
            );
        }
    }
}

#[test]
fn clamped_beam_first_bending_frequency() {
    // β₁L is the first root of cos βL cosh βL = 1.
    let b = CLAMPED_BETA1_L;
    assert!((b.cos() * b.cosh() - 1.0).abs() < 1e-12);
    // ω₁ = (β₁L)² √(A/m)/L² with (β₁L)² = 22.3733 (Blevins, Table 8-1).
    let w = clamped_beam_frequency(1.0, 1.0, 1.0, None);
    assert!(close(w, 22.3733, 1e-4), "{w}");
    // Scaling: ω ∝ √(A/m)/L².
    let w2 = clamped_beam_frequency(4.0, 1.0, 2.0, None);
    assert!(close(w2, 22.373_285 * 2.0 / 4.0, 1e-5), "{w2}");
}

#[test]
fn rotary_inertia_correction_follows_the_mode_integral() {
    // For the clamped–clamped mode normalized to ∫φ² = L, ∫φ'² = σβ(σβL − 2) with
    // σ = (cosh βL − cos βL)/(sinh βL − sin βL) (Blevins, Table 8-1 integrals), so the
    // Rayleigh quotient gives ω_R = ω / √(1 + (I/m) σβ(σβL − 2)/L).
    let (a, m, l, i) = (2.0, 0.5, 1.0, 1e-3);
    let b = CLAMPED_BETA1_L;
    let sigma = (b.cosh() - b.cos()) / (b.sinh() - b.sin());
    let ratio = sigma * b * (sigma * b - 2.0) / (l * l);
    let expected = clamped_beam_frequency(a, m, l, None) / (1.0 + i / m * ratio).sqrt();
    let w = clamped_beam_frequency(a, m, l, Some(i));
    assert!(
        ((w - expected) / expected).abs() < 1e-10,
        "{w} vs {expected}"
    );
    assert!(w < clamped_beam_frequency(a, m, l, None));
}

#[test]
fn first_torsional_frequency() {
    // ω = (π/L)√(C/I3): C = 4, I3 = 1, L = π gives 2 rad/s.
    assert!(close(torsion_frequency(4.0, 1.0, PI), 2.0, 1e-14));
    // Table 1: C = π/64·1e-3, I3 = π/32·1e-9, L = 1: ω = π √(0.5e6) = 2221.44 rad/s.
    let w = torsion_frequency(PI / 64.0 * 1e-3, PI / 32.0 * 1e-9, 1.0);
    assert!(close(w, PI * 500_000.0_f64.sqrt(), 1e-9));
}
