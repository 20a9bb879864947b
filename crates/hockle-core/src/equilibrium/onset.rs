//! Where branches start: the buckling loads of the straight rod (the numerical counterpart
//! of eq. 14 and eq. 21) and the null vectors that point along the buckled branches.
//!
//! The straight rod carrying R turns under a tension P is an equilibrium at d = 0 for every
//! P. Its end-pose Jacobian splits into an axial block (δM0_3, δF3), singular for every P
//! (an inextensible rod's axial force does not move its end), and a lateral block (δM0_1,2,
//! δF_1,2 → δR_1,2, θ_1,2), singular exactly at the buckling loads. The loads are the zeros
//! of the lateral block's smallest singular value, scanned from P = +4 down and refined by
//! golden-section search.

use super::shooting::{Detail, EndClamp, StaticRod};
use nalgebra::{Matrix4, Vector4};

/// Lateral rows and columns of the 6×6 end-pose Jacobian.
const LATERAL: [usize; 4] = [0, 1, 3, 4];

/// Tension scan for buckling loads: from `P_SCAN.0` down to `P_SCAN.1` in steps of
/// `P_SCAN.2`.
pub const P_SCAN: (f64, f64, f64) = (4.0, -12.0, 0.05);

/// A buckling load of the straight rod and the direction of its buckled branch.
#[derive(Clone, Debug)]
pub struct Onset {
    /// The critical tension P (normalized as eq. 13).
    pub tension: f64,
    /// The clamp unknowns x of the straight equilibrium there (at d = 0).
    pub straight: [f64; 6],
    /// Unit null vector of the lateral block, embedded in the clamp unknowns.
    pub direction: [f64; 6],
}

/// The straight rod's clamp unknowns x at tension `p`.
pub fn straight(rod: &StaticRod, clamp: &EndClamp, p: f64) -> [f64; 6] {
    let q3 = rod.straight_moment(clamp.twist_turns, p * rod.force_scale());
    [0.0, 0.0, q3 / rod.moment_scale(), 0.0, 0.0, p]
}

/// The lateral block at tension `p`, and its smallest over largest singular value.
fn lateral(rod: &StaticRod, clamp: &EndClamp, p: f64) -> (Matrix4<f64>, f64) {
    let shot = rod.shoot(&straight(rod, clamp, p), Detail::Jacobian);
    let j = clamp.jacobian(&shot);
    let m = Matrix4::from_fn(|r, c| j[(LATERAL[r], LATERAL[c])]);
    let sv = m.singular_values();
    (m, sv.min() / sv.max())
}

/// The first `count` buckling loads below P = +4, in decreasing P.
pub fn onsets(rod: &StaticRod, clamp: &EndClamp, count: usize) -> Vec<Onset> {
    let (hi, lo, dp) = P_SCAN;
    let n = ((hi - lo) / dp).round() as usize;
    let ps: Vec<f64> = (0..=n).map(|i| hi - dp * i as f64).collect();
    let sig: Vec<f64> = ps.iter().map(|&p| lateral(rod, clamp, p).1).collect();
    let mut found = Vec::new();
    for i in 1..n {
        if found.len() >= count {
            break;
        }
        if !(sig[i] < sig[i - 1] && sig[i] <= sig[i + 1] && sig[i] < 0.2) {
            continue;
        }
        let p = golden(|p| lateral(rod, clamp, p).1, ps[i + 1], ps[i - 1]);
        let (m, s) = lateral(rod, clamp, p);
        if s > 1e-5 {
            continue;
        }
        let svd = m.svd(false, true);
        let Some(vt) = svd.v_t else { continue };
        let k = svd.singular_values.imin();
        let v: Vector4<f64> = vt.row(k).transpose().normalize();
        let mut direction = [0.0; 6];
        for (r, &c) in LATERAL.iter().enumerate() {
            direction[c] = v[r];
        }
        found.push(Onset {
            tension: p,
            straight: straight(rod, clamp, p),
            direction,
        });
    }
    found
}

/// Minimizer of a unimodal `f` on [a, b] by golden-section search, to 1e-12 in the argument.
fn golden(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while (b - a).abs() > 1e-12 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}
