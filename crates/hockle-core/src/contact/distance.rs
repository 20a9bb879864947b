//! The closest points of two segments: the distance between two straight pieces of the
//! centerline and the derivatives the contact forces need.
//!
//! For segments P(s) = P0 + s (P1 − P0) and Q(t) = Q0 + t (Q1 − Q0), s, t ∈ [0, 1], the
//! distance d = min |P(s) − Q(t)| is found by minimizing over s with t clamped to its best
//! value, and back (the closed form of the constrained least-squares problem). Its gradient
//! with respect to the four end points follows from the envelope theorem (the minimizing s,
//! t need not be differentiated): with n = (P(s) − Q(t))/d,
//! ∂d/∂P0 = (1 − s) n, ∂d/∂P1 = s n, ∂d/∂Q0 = −(1 − t) n, ∂d/∂Q1 = −t n.

use nalgebra::{SMatrix, Vector3};

/// The closest points of two segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Parameter of the closest point on the first segment, in [0, 1] (P0 → P1).
    pub s: f64,
    /// Parameter of the closest point on the second segment, in [0, 1] (Q0 → Q1).
    pub t: f64,
    /// Distance between the closest points (m).
    pub distance_m: f64,
    /// Unit vector from the closest point on the second segment to the one on the first;
    /// for touching segments (distance 0) a unit vector normal to both, or any unit vector.
    pub normal: Vector3<f64>,
}

/// Below this squared length (relative to the segments' squared lengths) a segment or a pair
/// of directions counts as degenerate.
const DEGENERATE: f64 = 1e-14;

/// The closest points of segments [p0, p1] and [q0, q1] (any lengths, also zero).
pub fn closest_points(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> Closest {
    let u = p1 - p0;
    let v = q1 - q0;
    let w = p0 - q0;
    let a = u.dot(&u);
    let e = v.dot(&v);
    let f = v.dot(&w);
    let scale = a.max(e).max(f64::MIN_POSITIVE);
    let (s, t) = if a <= DEGENERATE * scale && e <= DEGENERATE * scale {
        (0.0, 0.0)
    } else if a <= DEGENERATE * scale {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = u.dot(&w);
        if e <= DEGENERATE * scale {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = u.dot(&v);
            let denom = a * e - b * b;
            // Best s on the infinite lines, or s = 0 for parallel segments.
            let mut s = if denom > DEGENERATE * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            // The t closest to P(s), clamped; then s again for that t.
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let d = (p0 + u * s) - (q0 + v * t);
    let distance_m = d.norm();
    let normal = if distance_m > 0.0 {
        d / distance_m
    } else {
        // Touching: normal to both directions where they span a plane.
        let c = u.cross(&v);
        if c.norm_squared() > 0.0 {
            c.normalize()
        } else {
            any_normal(&u)
        }
    };
    Closest {
        s,
        t,
        distance_m,
        normal,
    }
}

/// A unit vector normal to `u` (or x for a zero `u`).
fn any_normal(u: &Vector3<f64>) -> Vector3<f64> {
    let axis = if u.x.abs() <= u.y.abs() && u.x.abs() <= u.z.abs() {
        Vector3::x()
    } else if u.y.abs() <= u.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let c = u.cross(&axis);
    if c.norm_squared() > 0.0 {
        c.normalize()
    } else {
        Vector3::x()
    }
}

/// The gradient of the distance with respect to the four end points, stacked
/// (P0, P1, Q0, Q1; dimensionless).
fn distance_gradient(points: &[Vector3<f64>; 4]) -> [f64; 12] {
    let c = closest_points(&points[0], &points[1], &points[2], &points[3]);
    let shares = [1.0 - c.s, c.s, -(1.0 - c.t), -c.t];
    let mut g = [0.0; 12];
    for (k, share) in shares.iter().enumerate() {
        for r in 0..3 {
            g[3 * k + r] = share * c.normal[r];
        }
    }
    g
}

/// The Hessian of the distance of segments [p0, p1] and [q0, q1] with respect to their
/// four end points (P0, P1, Q0, Q1 stacked; 1/m), by central differences of the analytic
/// gradient with a step of 1e-6 of the distance (the turn of the normal and the slide of
/// the closest points as the end points move), symmetrized.
pub fn distance_hessian(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> SMatrix<f64, 12, 12> {
    let points = [*p0, *p1, *q0, *q1];
    let d = closest_points(p0, p1, q0, q1).distance_m;
    let step = 1e-6 * d.max(f64::MIN_POSITIVE.sqrt());
    let mut hessian = SMatrix::<f64, 12, 12>::zeros();
    for col in 0..12 {
        let mut plus = points;
        let mut minus = points;
        plus[col / 3][col % 3] += step;
        minus[col / 3][col % 3] -= step;
        let (gp, gm) = (distance_gradient(&plus), distance_gradient(&minus));
        for row in 0..12 {
            hessian[(row, col)] = (gp[row] - gm[row]) / (2.0 * step);
        }
    }
    (hessian + hessian.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    /// Independent reference: the distance of P(s) from segment Q is convex in s, so a
    /// ternary search over s of the point–segment distance (projection clamped) finds it.
    fn brute(p0: &Vector3<f64>, p1: &Vector3<f64>, q0: &Vector3<f64>, q1: &Vector3<f64>) -> f64 {
        let to_q = |x: Vector3<f64>| {
            let v = q1 - q0;
            let t = ((x - q0).dot(&v) / v.dot(&v)).clamp(0.0, 1.0);
            (x - (q0 + v * t)).norm()
        };
        let g = |s: f64| to_q(p0 + (p1 - p0) * s);
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        for _ in 0..200 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if g(m1) <= g(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        g(0.5 * (lo + hi)).min(g(0.0)).min(g(1.0))
    }

    #[test]
    fn crossing_skew_and_parallel_segments() {
        // Crossing at right angles 0.3 apart.
        let c = closest_points(
            &v(-1., 0., 0.),
            &v(1., 0., 0.),
            &v(0., -1., 0.3),
            &v(0., 1., 0.3),
        );
        assert!((c.distance_m - 0.3).abs() < 1e-15);
        assert!((c.s - 0.5).abs() < 1e-15 && (c.t - 0.5).abs() < 1e-15);
        assert!((c.normal - v(0., 0., -1.)).norm() < 1e-15);
        // Parallel, overlapping: distance 0.2, any matching pair of points.
        let c = closest_points(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(0.5, 0.2, 0.),
            &v(1.5, 0.2, 0.),
        );
        assert!((c.distance_m - 0.2).abs() < 1e-15);
        // End to end, in line.
        let c = closest_points(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(1.5, 0., 0.),
            &v(2., 0., 0.),
        );
        assert!((c.distance_m - 0.5).abs() < 1e-15);
        assert_eq!((c.s, c.t), (1.0, 0.0));
        // A point against a segment.
        let c = closest_points(
            &v(0.3, 1., 0.),
            &v(0.3, 1., 0.),
            &v(0., 0., 0.),
            &v(1., 0., 0.),
        );
        assert!((c.distance_m - 1.0).abs() < 1e-15 && (c.t - 0.3).abs() < 1e-15);
    }

    #[test]
    fn random_segments_match_brute_force_and_the_gradient_matches_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut r = || {
            v(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        for _ in 0..200 {
            let (p0, p1, q0, q1) = (r(), r(), r(), r());
            let c = closest_points(&p0, &p1, &q0, &q1);
            let b = brute(&p0, &p1, &q0, &q1);
            assert!(c.distance_m <= b + 1e-12, "{} > brute {b}", c.distance_m);
            assert!(c.distance_m >= b - 1e-12, "{} < brute {b}", c.distance_m);
            // The closest points lie where s, t say and are `distance` apart along the normal.
            let d = (p0 + (p1 - p0) * c.s) - (q0 + (q1 - q0) * c.t);
            assert!((d - c.normal * c.distance_m).norm() < 1e-12);
            // Gradient by the envelope theorem against central differences.
            if c.distance_m < 1e-3 {
                continue;
            }
            let h = 1e-7;
            let grads = [
                (0, c.normal * (1.0 - c.s)),
                (1, c.normal * c.s),
                (2, -c.normal * (1.0 - c.t)),
                (3, -c.normal * c.t),
            ];
            for (which, g) in grads {
                for k in 0..3 {
                    let mut pts = [p0, p1, q0, q1];
                    pts[which][k] += h;
                    let up = closest_points(&pts[0], &pts[1], &pts[2], &pts[3]).distance_m;
                    pts[which][k] -= 2.0 * h;
                    let dn = closest_points(&pts[0], &pts[1], &pts[2], &pts[3]).distance_m;
                    let fd = (up - dn) / (2.0 * h);
                    assert!(
                        (fd - g[k]).abs() < 1e-6,
                        "end {which} axis {k}: {fd} vs {}",
                        g[k]
                    );
                }
            }
        }
    }
}
