//! Rotations, frames and positions reconstructed from the curvature (paper eq. 11–12, 31,
//! 36, 43).
//!
//! Conventions: `L` is the paper's transformation `body_from_inertial` (its rows are the
//! body axes a1, a2, a3 in inertial components, eq. 28); `∂L/∂s = −κ̃ L` (eq. 31) and
//! `∂L/∂t = −ω̃ L` (eq. 30); `∂R/∂s = a3` (eq. 36).

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix x̃ with x̃ y = x × y (eq. 42).
#[inline]
pub fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// exp(x̃) by the closed form of eq. 43 (Rodrigues), with series near |x| = 0.
pub fn exp_so3(x: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = x.norm_squared();
    let (a, b) = if theta2 < 1e-12 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        let theta = theta2.sqrt();
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    let k = skew(x);
    Matrix3::identity() + k * a + k * k * b
}

/// The right Jacobian of SO(3), J_r(x) = I − (1 − cos θ)/θ² x̃ + (θ − sin θ)/θ³ x̃²
/// (θ = |x|): exp((x + δx)~) = exp(x̃) exp((J_r(x) δx)~) to first order in δx.
pub fn right_jacobian_so3(x: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = x.norm_squared();
    let (a, b) = if theta2 < 1e-8 {
        (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
    } else {
        let theta = theta2.sqrt();
        (
            (1.0 - theta.cos()) / theta2,
            (theta - theta.sin()) / (theta2 * theta),
        )
    };
    let k = skew(x);
    Matrix3::identity() - k * a + k * k * b
}

/// The rotation vector x with exp(x̃) = `r` (the inverse of [`exp_so3`]), |x| ≤ π.
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = cos.acos();
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    if theta < 1e-6 {
        return w * 0.5 * (1.0 + theta * theta / 6.0);
    }
    if std::f64::consts::PI - theta < 1e-6 {
        // Near a half turn: the axis is the column of r + I with the largest norm.
        let m = r + Matrix3::identity();
        let mut best = 0;
        for c in 1..3 {
            if m.column(c).norm() > m.column(best).norm() {
                best = c;
            }
        }
        let axis = m.column(best).normalize();
        return axis * theta;
    }
    w * (theta / (2.0 * theta.sin()))
}

/// Rotation angle (rad) of `r`, in [0, π]: atan2(sin θ, cos θ) from the skew and the trace
/// parts, accurate to round-off at every angle (the arc cosine of the trace alone cannot
/// tell angles below ~1e-8 from zero).
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let sin2 = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
    .norm();
    (0.5 * sin2).atan2((r.trace() - 1.0) * 0.5)
}

/// The cubic through four neighbouring nodes of a grid of `intervals` intervals, at
/// `s_i + t Δs` (t ∈ [0, 1]) in interval `i`: the first of the four nodes (the stencil is
/// one-sided at the ends) and their Lagrange weights. Needs at least three intervals.
pub fn cubic_stencil(intervals: usize, i: usize, t: f64) -> (usize, [f64; 4]) {
    let base = i.saturating_sub(1).min(intervals - 3);
    let u = (i - base) as f64 + t;
    (
        base,
        [
            -(u - 1.0) * (u - 2.0) * (u - 3.0) / 6.0,
            u * (u - 2.0) * (u - 3.0) / 2.0,
            -u * (u - 1.0) * (u - 3.0) / 2.0,
            u * (u - 1.0) * (u - 2.0) / 6.0,
        ],
    )
}

/// Frames and positions of the rod at its nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Centerline {
    /// `body_from_inertial` L(s_i) at each node.
    pub frames: Vec<Matrix3<f64>>,
    /// Positions R(s_i), inertial (m).
    pub positions: Vec<Vector3<f64>>,
    /// Reconstruct to fourth order in Δs ([`Centerline::reconstruct`]) instead of second.
    fourth_order: bool,
    /// The nodal curvature of the last fourth-order reconstruction (1/m, body).
    kappa: Vec<Vector3<f64>>,
}

impl Centerline {
    /// Storage for `nodes` nodes (identity frames at the origin).
    pub fn with_nodes(nodes: usize) -> Self {
        Centerline {
            frames: vec![Matrix3::identity(); nodes],
            positions: vec![Vector3::zeros(); nodes],
            fourth_order: false,
            kappa: Vec::new(),
        }
    }

    /// This storage, reconstructing to fourth order in Δs when `fourth` (the rows of
    /// `numerics.space_order = 4`; docs/numerics.md §6).
    pub fn with_fourth_order(mut self, fourth: bool) -> Self {
        self.fourth_order = fourth;
        self.kappa = if fourth {
            vec![Vector3::zeros(); self.frames.len()]
        } else {
            Vec::new()
        };
        self
    }

    /// Whether [`Centerline::reconstruct`] is fourth order.
    pub fn is_fourth_order(&self) -> bool {
        self.fourth_order
    }

    /// The tangent a3 at node `i`, inertial components.
    pub fn tangent(&self, i: usize) -> Vector3<f64> {
        self.frames[i].row(2).transpose()
    }

    /// Reconstructs frames and positions from the nodal curvature `kappa` (body, 1/m) on a
    /// grid of spacing `ds` (m), starting from the clamp pose (`frame0`, `position0`).
    ///
    /// Each interval is a second-order Lie midpoint step: `L_{i+1} = exp(−Δs κ̃_{i+½}) L_i`
    /// with `κ_{i+½}` the mean of the two nodes, and `R_{i+1} = R_i + Δs a3(s_{i+½})`.
    /// At fourth order ([`Centerline::with_fourth_order`]) each half interval is a
    /// fourth-order Magnus step with κ at its two Gauss points from the cubic through four
    /// neighbouring nodes, and R advances by Simpson's rule on a3 at the ends and the middle.
    pub fn reconstruct(
        &mut self,
        kappa: impl Iterator<Item = Vector3<f64>>,
        ds: f64,
        frame0: &Matrix3<f64>,
        position0: &Vector3<f64>,
    ) {
        if self.fourth_order {
            for (slot, k) in self.kappa.iter_mut().zip(kappa) {
                *slot = k;
            }
            self.reconstruct_fourth_order(ds, frame0, position0);
            return;
        }
        let mut kappa = kappa;
        let Some(mut k_prev) = kappa.next() else {
            return;
        };
        self.frames[0] = *frame0;
        self.positions[0] = *position0;
        for (i, k) in kappa.enumerate() {
            let mid = (k_prev + k) * 0.5;
            let half = exp_so3(&(-mid * (0.5 * ds)));
            let frame_mid = half * self.frames[i];
            let tangent_mid = frame_mid.row(2).transpose();
            self.positions[i + 1] = self.positions[i] + tangent_mid * ds;
            self.frames[i + 1] = half * frame_mid;
            k_prev = k;
        }
    }

    /// The curvature at `s_i + t Δs`, t ∈ [0, 1], from the cubic through four neighbouring
    /// nodes (the line through the interval's two on grids of fewer than three intervals).
    fn curvature_within(&self, i: usize, t: f64) -> Vector3<f64> {
        let k = &self.kappa;
        let intervals = k.len() - 1;
        if intervals < 3 {
            return k[i] * (1.0 - t) + k[i + 1] * t;
        }
        let (base, l) = cubic_stencil(intervals, i, t);
        k[base] * l[0] + k[base + 1] * l[1] + k[base + 2] * l[2] + k[base + 3] * l[3]
    }

    /// The fourth-order Magnus rotation vector of ∂L/∂s = −κ̃L over `[s_i + t0 Δs,
    /// s_i + t1 Δs]`: −(h/2)(κ₁ + κ₂) − (√3/12) h² κ₁ × κ₂ at the Gauss points.
    fn magnus(&self, i: usize, t0: f64, t1: f64, ds: f64) -> Vector3<f64> {
        const GAUSS: f64 = 0.288_675_134_594_812_9; // √3/6
        let h = (t1 - t0) * ds;
        let k1 = self.curvature_within(i, t0 + (t1 - t0) * (0.5 - GAUSS));
        let k2 = self.curvature_within(i, t0 + (t1 - t0) * (0.5 + GAUSS));
        -(k1 + k2) * (0.5 * h) - k1.cross(&k2) * (h * h * 2.0 * GAUSS / 4.0)
    }

    fn reconstruct_fourth_order(
        &mut self,
        ds: f64,
        frame0: &Matrix3<f64>,
        position0: &Vector3<f64>,
    ) {
        let nodes = self.kappa.len();
        if nodes == 0 {
            return;
        }
        self.frames[0] = *frame0;
        self.positions[0] = *position0;
        for i in 0..nodes - 1 {
            let frame_mid = exp_so3(&self.magnus(i, 0.0, 0.5, ds)) * self.frames[i];
            let frame_end = exp_so3(&self.magnus(i, 0.5, 1.0, ds)) * frame_mid;
            let tangent = |f: &Matrix3<f64>| f.row(2).transpose();
            self.positions[i + 1] = self.positions[i]
                + (tangent(&self.frames[i]) + tangent(&frame_mid) * 4.0 + tangent(&frame_end))
                    * (ds / 6.0);
            self.frames[i + 1] = frame_end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// J_r predicts the change of exp to second order in the perturbation, also for
    /// rotations of more than a radian (a coarse grid's twist per interval).
    #[test]
    fn right_jacobian_predicts_the_change_of_exp() {
        for x in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-5, 2e-5, -1e-5),
            Vector3::new(0.1, 0.2, 1.9),
        ] {
            let dx = Vector3::new(1e-6, -2e-6, 1.5e-6);
            let exact = exp_so3(&(x + dx));
            let predicted = exp_so3(&x) * exp_so3(&(right_jacobian_so3(&x) * dx));
            let first_order_miss = (exp_so3(&x) * exp_so3(&dx) - exact).norm();
            assert!((predicted - exact).norm() < 1e-11, "{x:?}");
            assert!(x.norm() < 1e-3 || first_order_miss > 1e-8, "{x:?}");
        }
    }

    #[test]
    fn exp_and_log_are_inverse() {
        for x in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-9, 2e-9, -1e-9),
            Vector3::new(0.0, 3.0, 0.0),
        ] {
            let r = exp_so3(&x);
            assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-14);
            assert!((log_so3(&r) - x).norm() < 1e-9, "{x:?}");
        }
    }

    #[test]
    fn rotation_angle_is_accurate_at_small_and_large_angles() {
        for angle in [0.0, 1e-14, 3e-10, 1e-6, 0.4, 2.0, 3.1, std::f64::consts::PI] {
            let r = exp_so3(&(Vector3::new(0.3, -0.4, 0.866).normalize() * angle));
            let got = rotation_angle(&r);
            assert!(
                (got - angle).abs() <= 1e-15 + 1e-12 * angle,
                "{angle}: {got}"
            );
        }
    }

    /// The fourth-order reconstruction converges at order 4 on a curvature that varies in
    /// all three components (the second-order one at order 2), against a grid 16× finer.
    #[test]
    fn fourth_order_reconstruction_converges_at_fourth_order() {
        let curvature = |s: f64| Vector3::new(3.0 * s * s, 2.0 + (3.0 * s).sin(), 5.0 * s);
        let end = |n: usize, fourth: bool| {
            let ds = 1.0 / n as f64;
            let mut c = Centerline::with_nodes(n + 1).with_fourth_order(fourth);
            c.reconstruct(
                (0..=n).map(|i| curvature(i as f64 * ds)),
                ds,
                &Matrix3::identity(),
                &Vector3::zeros(),
            );
            (c.positions[n], c.frames[n])
        };
        let (p_ref, f_ref) = end(640, true);
        for (fourth, order) in [(false, 2.0), (true, 4.0)] {
            let errors: Vec<f64> = [20, 40]
                .iter()
                .map(|&n| {
                    let (p, f) = end(n, fourth);
                    (p - p_ref).norm() + (f - f_ref).norm()
                })
                .collect();
            let observed = (errors[0] / errors[1]).log2();
            assert!(
                (observed - order).abs() < 0.3,
                "fourth = {fourth}: errors {errors:?}, order {observed}"
            );
        }
    }

    #[test]
    fn constant_curvature_gives_a_circle() {
        // κ2 = 2π/L bends the rod into one full circle of radius L/2π returning to the start.
        let n = 200;
        let ds = 1.0 / n as f64;
        let mut c = Centerline::with_nodes(n + 1);
        let k = Vector3::new(0.0, 2.0 * std::f64::consts::PI, 0.0);
        c.reconstruct(
            std::iter::repeat_n(k, n + 1),
            ds,
            &Matrix3::identity(),
            &Vector3::zeros(),
        );
        assert!(c.positions[n].norm() < 1e-12);
        assert!((c.frames[n] - Matrix3::identity()).norm() < 1e-12);
        let radius = 1.0 / (2.0 * std::f64::consts::PI);
        // The midpoint chord rule puts nodes on a circle of radius r·(θ/2)/sin(θ/2).
        let mid = c.positions[n / 2];
        assert!((mid.norm() - 2.0 * radius).abs() < 1e-4);
    }
}
