//! Exact closure at the position level (docs/numerics.md §11): after an adaptive step, the
//! nodal curvature is corrected by the smallest change (least squares over the nodes) that
//! puts the far end, reconstructed from the fixed clamp by eq. 31 and 36 (§6), exactly on the
//! moving clamp's pose. The step enforces the clamp only at the velocity level (eq. 8–9 with
//! velocity boundary rows), so without this projection the pose drifts by the step's local
//! error and is pulled back only by the Baumgarte term of §4.
//!
//! The six closure conditions are solved by Gauss–Newton with the exact sensitivity of the
//! reconstruction (eq. 31, 36): interval i turns the frame by exp(x̃), x = −Δs κ_{i+½}, so a
//! change δκ_{i+½} turns everything beyond node i+1 by the inertial rotation vector
//! φ = Δs L_iᵀ J_r(x) δκ_{i+½} (J_r the right Jacobian of SO(3)) and the interval's own
//! chord, built on the half rotation, by φ½ = ½Δs L_iᵀ J_r(x/2) δκ_{i+½}. The far end moves
//! by φ½ × (R_{i+1} − R_i) + φ × (R_N − R_{i+1}) and its frame turns by φ. (The midpoint
//! approximation used before, exact to O(Δs²|κ|²), converged only linearly on coarse grids
//! with strong twist: 2 rad per interval at N = 10, R = 3.) A nodal κ_j enters the two
//! intervals beside it with weight ½. The minimum-norm correction is δκ_j = J_jᵀ λ with
//! (Σ_j J_j J_jᵀ) λ = e, e the six-component pose error.
//!
//! Per end condition (docs/numerics.md §12.5): a clamp closes position and frame, a sliding
//! clamp the position across its axis and the frame, a pinned end the position only (three
//! conditions), a free end nothing. The rod is reconstructed from the pose of its s = 0 end,
//! which moves when that end is not clamped.

use crate::geometry::{Centerline, log_so3, right_jacobian_so3, rotation_angle, skew};
use crate::rod::NodeState;
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};

/// Gauss–Newton iterations allowed per projection.
const MAX_ITERATIONS: u32 = 10;
/// Gauss–Newton iterations allowed with a fourth-order reconstruction, whose sensitivity is
/// approximated by the second-order one's for the first [`MAX_ITERATIONS`] and taken by
/// differences of the reconstruction after them.
const MAX_ITERATIONS_FOURTH_ORDER: u32 = 20;
/// Curvature step of those differences, times Δs (rad).
const FD_CURVATURE_STEP: f64 = 1e-6;

/// Work storage of the closure projection (allocated once per grid).
#[derive(Clone, Debug)]
pub struct ClosureProjection {
    /// Sensitivity of the far end's pose (position, rotation) to each node's curvature.
    node_jacobians: Vec<SMatrix<f64, 6, 3>>,
    /// The same per interval (work).
    interval_jacobians: Vec<SMatrix<f64, 6, 3>>,
}

/// Closure error of the far end of `line` against the pose (`position`, `frame`):
/// |Δx|/`length_m` plus the rotation angle (rad) between the two frames (–).
pub fn closure_error(
    line: &Centerline,
    position: &Vector3<f64>,
    frame: &Matrix3<f64>,
    length_m: f64,
) -> f64 {
    let last = line.positions.len() - 1;
    (position - line.positions[last]).norm() / length_m
        + rotation_angle(&(frame * line.frames[last].transpose()))
}

impl ClosureProjection {
    /// Storage for a grid of `nodes` nodes.
    pub fn new(nodes: usize) -> Self {
        ClosureProjection {
            node_jacobians: vec![SMatrix::zeros(); nodes],
            interval_jacobians: vec![SMatrix::zeros(); nodes.saturating_sub(1)],
        }
    }

    /// The sensitivity of the far end's pose to each node's curvature for the second-order
    /// reconstruction (exact there, with the SO(3) right Jacobian), into `node_jacobians`:
    /// each interval's, shared half by half between its two nodes.
    fn fill_node_jacobians(
        &mut self,
        nodes: &[NodeState],
        line: &Centerline,
        ds: f64,
        end: Vector3<f64>,
        hold_frame: bool,
    ) {
        for (i, jac) in self.interval_jacobians.iter_mut().enumerate() {
            let rotation = -(nodes[i].k + nodes[i + 1].k) * (0.5 * ds);
            let back = line.frames[i].transpose();
            let turn = back * right_jacobian_so3(&rotation) * ds;
            let half_turn = back * right_jacobian_so3(&(rotation * 0.5)) * (0.5 * ds);
            let (start, next) = (line.positions[i], line.positions[i + 1]);
            jac.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-skew(&(end - next)) * turn - skew(&(next - start)) * half_turn));
            if hold_frame {
                jac.fixed_view_mut::<3, 3>(3, 0).copy_from(&turn);
            } else {
                jac.fixed_view_mut::<3, 3>(3, 0).fill(0.0);
            }
        }
        for (j, jac) in self.node_jacobians.iter_mut().enumerate() {
            let left = j.checked_sub(1).map(|i| self.interval_jacobians[i]);
            let right = self.interval_jacobians.get(j).copied();
            *jac =
                (left.unwrap_or_else(SMatrix::zeros) + right.unwrap_or_else(SMatrix::zeros)) * 0.5;
        }
    }

    /// Corrects the curvature of `nodes` (grid spacing `ds`, m) so that the far end of the
    /// rod reconstructed from the fixed clamp at the origin meets the pose (`position`,
    /// `frame`: `body_from_inertial`) to a closure error below `tol` (–). `line` must hold
    /// the reconstruction of `nodes` on entry and holds that of the corrected curvature on
    /// return. With `free_axis` (a unit vector, inertial) the end may slide along it: the
    /// position is then matched across that axis only (an axially free clamp). Returns the
    /// closure error left, or `Err` with it if the iterations did not bring it below `tol`.
    #[allow(clippy::too_many_arguments)]
    pub fn project(
        &mut self,
        nodes: &mut [NodeState],
        line: &mut Centerline,
        ds: f64,
        length_m: f64,
        position: &Vector3<f64>,
        frame: &Matrix3<f64>,
        free_axis: Option<&Vector3<f64>>,
        tol: f64,
    ) -> Result<f64, f64> {
        let base = (Matrix3::identity(), Vector3::zeros());
        self.project_from(
            nodes, line, ds, length_m, position, frame, free_axis, true, [false; 2], &base, tol,
        )
    }

    /// [`ClosureProjection::project`] for a rod reconstructed from the pose `base`
    /// (`body_from_inertial` frame and position, m) of its s = 0 end, matching the far
    /// end's frame only if `hold_frame` (a pinned end closes its position only: three
    /// conditions, the others' rows replaced by identity ones with a zero right-hand side).
    /// `keep_ends` leaves the curvature of the end nodes (0, N) unchanged: an end that
    /// carries no moment (pinned, free) keeps the κ = κ0 of its row q = 0.
    #[allow(clippy::too_many_arguments)]
    pub fn project_from(
        &mut self,
        nodes: &mut [NodeState],
        line: &mut Centerline,
        ds: f64,
        length_m: f64,
        position: &Vector3<f64>,
        frame: &Matrix3<f64>,
        free_axis: Option<&Vector3<f64>>,
        hold_frame: bool,
        keep_ends: [bool; 2],
        base: &(Matrix3<f64>, Vector3<f64>),
        tol: f64,
    ) -> Result<f64, f64> {
        let last = nodes.len() - 1;
        // Across a free axis only: its component is taken out of the error and the rows.
        let across = match free_axis {
            Some(a) => Matrix3::identity() - a * a.transpose(),
            None => Matrix3::identity(),
        };
        let measure = |line: &Centerline| match (free_axis, hold_frame) {
            (_, false) => (position - line.positions[last]).norm() / length_m,
            (Some(_), true) => {
                let end = line.positions[last];
                let target = end + across * (position - end);
                closure_error(line, &target, frame, length_m)
            }
            (None, true) => closure_error(line, position, frame, length_m),
        };
        let mut error = measure(line);
        // The sensitivity of `fill_node_jacobians` is the exact one of the second-order
        // reconstruction; for the fourth-order one it is an approximation.
        let iterations = if line.is_fourth_order() {
            MAX_ITERATIONS_FOURTH_ORDER
        } else {
            MAX_ITERATIONS
        };
        let mismatch = |line: &Centerline| {
            let mut e = Vector6::zeros();
            e.fixed_rows_mut::<3>(0)
                .copy_from(&(across * (position - line.positions[last])));
            if hold_frame {
                e.fixed_rows_mut::<3>(3)
                    .copy_from(&log_so3(&(frame.transpose() * line.frames[last])));
            }
            e
        };
        let mut scratch: Option<Centerline> = None;
        for iteration in 0..iterations {
            if error < tol {
                return Ok(error);
            }
            let end = line.positions[last];
            let e = mismatch(line);
            if iteration >= MAX_ITERATIONS {
                // Still not closed with the approximate sensitivity (a coarse, strongly
                // twisted fourth-order rod): the sensitivity of the reconstruction itself, by
                // central differences of each nodal curvature (O(N²), so only here).
                let probe = scratch.get_or_insert_with(|| line.clone());
                let step = FD_CURVATURE_STEP / ds;
                for (j, jac) in self.node_jacobians.iter_mut().enumerate() {
                    for c in 0..3 {
                        let mut column = Vector6::zeros();
                        for sign in [1.0, -1.0] {
                            nodes[j].k[c] += sign * step;
                            probe.reconstruct(nodes.iter().map(|n| n.k), ds, &base.0, &base.1);
                            nodes[j].k[c] -= sign * step;
                            column -= mismatch(probe) * (sign / (2.0 * step));
                        }
                        jac.set_column(c, &column);
                    }
                }
            } else {
                self.fill_node_jacobians(nodes, line, ds, end, hold_frame);
            }
            let mut normal = Matrix6::zeros();
            if let Some(a) = free_axis {
                // The removed row's place on the diagonal, so that the system stays regular;
                // its right-hand side is zero, so it changes nothing.
                normal
                    .fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(a * a.transpose()));
            }
            if !hold_frame {
                normal
                    .fixed_view_mut::<3, 3>(3, 3)
                    .copy_from(&Matrix3::identity());
            }
            for (j, jac) in self.node_jacobians.iter_mut().enumerate() {
                if (j == 0 && keep_ends[0]) || (j == last && keep_ends[1]) {
                    *jac = SMatrix::zeros();
                }
                normal += *jac * jac.transpose();
            }
            let Some(chol) = normal.cholesky() else {
                return Err(error);
            };
            let lambda = chol.solve(&e);
            for (node, jac) in nodes.iter_mut().zip(&self.node_jacobians) {
                node.k += jac.transpose() * lambda;
            }
            line.reconstruct(nodes.iter().map(|n| n.k), ds, &base.0, &base.1);
            let next = measure(line);
            if !(next.is_finite()) {
                return Err(next);
            }
            error = next;
        }
        if error < tol { Ok(error) } else { Err(error) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::exp_so3;
    use std::f64::consts::PI;

    /// The rod of unit length with nodal curvature `kappa(s)` on `n` intervals, its far end's
    /// target moved off the reconstruction by `offset` (m) and turned by `turn` (rad); the
    /// projection to `tol`. Returns the nodes before and after, the target pose and the
    /// projection's result.
    #[allow(clippy::type_complexity)]
    fn project_moved_end(
        n: usize,
        kappa: impl Fn(f64) -> Vector3<f64>,
        offset: Vector3<f64>,
        turn: Vector3<f64>,
        tol: f64,
    ) -> (
        Vec<NodeState>,
        Vec<NodeState>,
        (Vector3<f64>, Matrix3<f64>),
        Result<f64, f64>,
    ) {
        project_moved_end_at(n, kappa, offset, turn, tol, false)
    }

    /// [`project_moved_end`] with the fourth-order reconstruction where `fourth`.
    #[allow(clippy::type_complexity)]
    fn project_moved_end_at(
        n: usize,
        kappa: impl Fn(f64) -> Vector3<f64>,
        offset: Vector3<f64>,
        turn: Vector3<f64>,
        tol: f64,
        fourth: bool,
    ) -> (
        Vec<NodeState>,
        Vec<NodeState>,
        (Vector3<f64>, Matrix3<f64>),
        Result<f64, f64>,
    ) {
        let ds = 1.0 / n as f64;
        let before: Vec<NodeState> = (0..=n)
            .map(|i| NodeState {
                k: kappa(i as f64 * ds),
                ..NodeState::default()
            })
            .collect();
        let mut nodes = before.clone();
        let mut line = Centerline::with_nodes(n + 1).with_fourth_order(fourth);
        let (frame0, position0) = (Matrix3::identity(), Vector3::zeros());
        line.reconstruct(nodes.iter().map(|n| n.k), ds, &frame0, &position0);
        let target = (line.positions[n] + offset, exp_so3(&turn) * line.frames[n]);
        let result = ClosureProjection::new(n + 1).project(
            &mut nodes, &mut line, ds, 1.0, &target.0, &target.1, None, tol,
        );
        (before, nodes, target, result)
    }

    /// On a coarse grid with three turns of twist (1.9 rad per interval) the exact
    /// sensitivity still converges to round-off within the iterations allowed.
    #[test]
    fn projection_closes_a_coarse_strongly_twisted_rod() {
        let (_, _, _, result) = project_moved_end(
            10,
            |s| Vector3::new(0.4, s, -6.0 * PI),
            Vector3::new(1e-3, 2e-3, -1e-3),
            Vector3::new(-2e-3, 1e-3, 2e-3),
            1e-14,
        );
        let left = result.expect("converges");
        assert!(left < 1e-14, "{left}");
    }

    /// The same coarse, strongly twisted rod with the fourth-order reconstruction, whose
    /// sensitivity the second-order formulas only approximate: the differences taken after
    /// them close it (on the hybrid start of the same rod, N = 10 with R = −3, forty
    /// iterations of the approximate sensitivity alone left 3.7e-7).
    #[test]
    fn projection_closes_a_coarse_strongly_twisted_rod_at_fourth_order() {
        let (_, _, _, result) = project_moved_end_at(
            10,
            |s| Vector3::new(0.4, s, -6.0 * PI),
            Vector3::new(1e-3, 2e-3, -1e-3),
            Vector3::new(-2e-3, 1e-3, 2e-3),
            1e-13,
            true,
        );
        let left = result.expect("converges");
        assert!(left < 1e-13, "{left}");
    }

    /// A bent, twisted rod whose far end is moved off its reconstruction: the projection
    /// puts it back to round-off with a small change of curvature.
    #[test]
    fn projection_closes_a_spatial_rod_to_round_off() {
        let n = 100;
        let (before, nodes, (position, frame), result) = project_moved_end(
            n,
            |s| Vector3::new(3.0 * (PI * s).sin(), 5.0 * s, 2.0 * PI),
            Vector3::new(2e-3, -1e-3, 1.5e-3),
            Vector3::new(1e-3, -2e-3, 3e-3),
            1e-13,
        );
        let left = result.expect("converges");
        assert!(left < 1e-13, "{left}");
        // The check is independent of the projection's own bookkeeping.
        let mut fresh = Centerline::with_nodes(n + 1);
        fresh.reconstruct(
            nodes.iter().map(|n| n.k),
            1.0 / n as f64,
            &Matrix3::identity(),
            &Vector3::zeros(),
        );
        assert!(closure_error(&fresh, &position, &frame, 1.0) < 1e-13);
        let change = nodes
            .iter()
            .zip(&before)
            .map(|(n, b)| (n.k - b.k).norm())
            .fold(0.0, f64::max);
        assert!(change < 0.1, "largest curvature change {change} 1/m");
    }
}
