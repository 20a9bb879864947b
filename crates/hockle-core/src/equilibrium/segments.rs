//! Multiple shooting: the rod cut into K segments, each integrated from its own start pose,
//! so that no integration runs over more than L/K. Single shooting loses digits like
//! e^{2π√|P|} as the ends' curvature and the load grow toward d = 2; per segment the
//! amplification is its K-th root.
//!
//! Unknowns X = (x, d, R_1/L, ψ_1, …, R_{K−1}/L, ψ_{K−1}): the scaled clamp moment and
//! force and the end shortening (as in single shooting), then the start pose of every
//! segment but the first, its frame as Q_k = C_k exp(ψ̃_k) about a chart C_k that is moved
//! onto the solution after every converged point (so ψ stays small and never meets the
//! rotation vector's singularity at π). Equations: continuity of position and frame at the
//! K − 1 joints and the moving clamp's pose at the end, 6K in all.

use super::shooting::{Conjugate, Detail, EndClamp, ShapeNode, StaticRod, right_jacobian_inverse};
use crate::geometry::{exp_so3, log_so3, skew};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};

/// Segments the rod is cut into.
pub const SEGMENTS: usize = 8;

/// The multiple-shooting system of one rod and end clamp.
pub(crate) struct System<'a> {
    pub rod: &'a StaticRod,
    pub clamp: EndClamp,
    /// RK4 step index of each segment's start, and the total at the end.
    bounds: Vec<usize>,
}

/// The measured shape of a converged X.
pub(crate) struct Shape {
    pub nodes: Vec<ShapeNode>,
    pub bending_energy: f64,
    pub torsion_energy: f64,
    pub twist_turns: f64,
    pub conjugate_points: u32,
}

/// Right Jacobian of SO(3): θ = J_r(ψ) δψ for Q = C exp(ψ̃).
fn right_jacobian(psi: &Vector3<f64>) -> Matrix3<f64> {
    let a = psi.norm();
    let k = skew(psi);
    let (b, c) = if a < 1e-4 {
        (0.5 - a * a / 24.0, 1.0 / 6.0 - a * a / 120.0)
    } else {
        ((1.0 - a.cos()) / (a * a), (a - a.sin()) / (a * a * a))
    };
    Matrix3::identity() - k * b + k * k * c
}

fn x6(x: &DVector<f64>) -> [f64; 6] {
    [x[0], x[1], x[2], x[3], x[4], x[5]]
}

impl<'a> System<'a> {
    /// The system of `rod` (cut into [`SEGMENTS`] pieces, fewer if it has few steps).
    pub fn new(rod: &'a StaticRod, clamp: EndClamp) -> Self {
        let k = SEGMENTS.min(rod.steps).max(1);
        let bounds = (0..=k).map(|i| i * rod.steps / k).collect();
        System { rod, clamp, bounds }
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.bounds.len() - 1
    }

    /// Number of unknowns, 7 + 6(K − 1).
    pub fn dim(&self) -> usize {
        7 + 6 * (self.segments() - 1)
    }

    /// Start pose of segment `k` (position in m, frame).
    fn start(
        &self,
        x: &DVector<f64>,
        chart: &[Matrix3<f64>],
        k: usize,
    ) -> (Vector3<f64>, Matrix3<f64>) {
        if k == 0 {
            return (Vector3::zeros(), Matrix3::identity());
        }
        let o = 7 + 6 * (k - 1);
        let r = Vector3::new(x[o], x[o + 1], x[o + 2]) * self.rod.length_m;
        let psi = Vector3::new(x[o + 3], x[o + 4], x[o + 5]);
        (r, chart[k - 1] * exp_so3(&psi))
    }

    /// Residual G(X) (6K) and, with `jacobian`, ∂G/∂X (6K × dim).
    pub fn evaluate(
        &self,
        x: &DVector<f64>,
        chart: &[Matrix3<f64>],
        jacobian: bool,
    ) -> (DVector<f64>, Option<DMatrix<f64>>) {
        let k_count = self.segments();
        let n = self.dim();
        let mut g = DVector::zeros(6 * k_count);
        let mut j = jacobian.then(|| DMatrix::zeros(6 * k_count, n));
        let detail = if jacobian {
            Detail::Jacobian
        } else {
            Detail::Residual
        };
        let xs = x6(x);
        let l = self.rod.length_m;
        for k in 0..k_count {
            let (r0, q0) = self.start(x, chart, k);
            let seg = self.rod.shoot_segment(
                (self.bounds[k], self.bounds[k + 1]),
                (&r0, &q0),
                &xs,
                detail,
                &mut Conjugate::default(),
            );
            let rows = 6 * k;
            let (target_r, target_q) = if k + 1 < k_count {
                self.start(x, chart, k + 1)
            } else {
                (Vector3::new(0.0, 0.0, l * (1.0 - x[6])), self.clamp.frame())
            };
            let e = log_so3(&(target_q.transpose() * super::shooting::orthonormal(&seg.end_frame)));
            let p = (seg.end_position - target_r) / l;
            for i in 0..3 {
                g[rows + i] = p[i];
                g[rows + 3 + i] = e[i];
            }
            let Some(jm) = j.as_mut() else { continue };
            let jinv = right_jacobian_inverse(&e);
            // ∂/∂(end pose) of [p; e]: identity on δR/L, J_r⁻¹(e) on θ.
            let map = |m: &Matrix6<f64>| {
                let mut out = *m;
                let rot = jinv * m.fixed_rows::<3>(3);
                out.fixed_rows_mut::<3>(3).copy_from(&rot);
                out
            };
            // x columns.
            jm.view_mut((rows, 0), (6, 6)).copy_from(&map(&seg.by_x));
            // This segment's start pose (an unknown unless k = 0).
            if k > 0 {
                let o = 7 + 6 * (k - 1);
                let psi = Vector3::new(x[o + 3], x[o + 4], x[o + 5]);
                let mut a = map(&seg.by_start);
                // θ(start) = J_r(ψ) δψ.
                let jr = right_jacobian(&psi);
                let rot_cols = a.fixed_columns::<3>(3) * jr;
                a.fixed_columns_mut::<3>(3).copy_from(&rot_cols);
                jm.view_mut((rows, o), (6, 6)).copy_from(&a);
            }
            // The target: the next segment's start pose, or the clamp (moving with d).
            if k + 1 < k_count {
                let o = 7 + 6 * k;
                let psi = Vector3::new(x[o + 3], x[o + 4], x[o + 5]);
                for i in 0..3 {
                    jm[(rows + i, o + i)] = -1.0;
                }
                // log((C exp(ψ̃))ᵀ Q_end): −J_r⁻¹(e)ᵀ J_r(ψ) per unit δψ.
                let block = -(jinv.transpose() * right_jacobian(&psi));
                jm.view_mut((rows + 3, o + 3), (3, 3)).copy_from(&block);
            } else {
                jm[(rows + 2, 6)] = 1.0;
            }
        }
        (g, j)
    }

    /// Moves the charts onto the frames of `x` and zeroes its ψ.
    pub fn anchor(&self, x: &mut DVector<f64>, chart: &mut [Matrix3<f64>]) {
        for k in 1..self.segments() {
            let o = 7 + 6 * (k - 1);
            let psi = Vector3::new(x[o + 3], x[o + 4], x[o + 5]);
            chart[k - 1] = super::shooting::orthonormal(&(chart[k - 1] * exp_so3(&psi)));
            for i in 3..6 {
                x[o + i] = 0.0;
            }
        }
    }

    /// The X (and charts) of the consistent rod shot in one piece from `x6` at `d`: every
    /// segment starts where the single shot passes.
    pub fn joints_of_single_shot(&self, x: &[f64; 6], d: f64) -> (DVector<f64>, Vec<Matrix3<f64>>) {
        let shot = self.rod.shoot(x, Detail::Full);
        let mut out = DVector::zeros(self.dim());
        for i in 0..6 {
            out[i] = x[i];
        }
        out[6] = d;
        let mut chart = Vec::with_capacity(self.segments() - 1);
        for k in 1..self.segments() {
            let node = &shot.nodes[self.bounds[k]];
            let o = 7 + 6 * (k - 1);
            for i in 0..3 {
                out[o + i] = node.position[i] / self.rod.length_m;
            }
            chart.push(node.frame);
        }
        (out, chart)
    }

    /// A direction δx (d fixed) of the clamp unknowns carried to the joints of the
    /// consistent rod at `x`: δ(pose_k) = ∂pose_k/∂x δx.
    pub fn carry(&self, x: &DVector<f64>, chart: &[Matrix3<f64>], dx: &[f64; 6]) -> DVector<f64> {
        let mut out = DVector::zeros(self.dim());
        for i in 0..6 {
            out[i] = dx[i];
        }
        let v = nalgebra::Vector6::from_column_slice(dx);
        let mut chain = Matrix6::zeros();
        let xs = x6(x);
        for k in 0..self.segments() - 1 {
            let (r0, q0) = self.start(x, chart, k);
            let seg = self.rod.shoot_segment(
                (self.bounds[k], self.bounds[k + 1]),
                (&r0, &q0),
                &xs,
                Detail::Jacobian,
                &mut Conjugate::default(),
            );
            chain = seg.by_start * chain + seg.by_x;
            let d = chain * v;
            let o = 7 + 6 * k;
            for i in 0..6 {
                out[o + i] = d[i];
            }
        }
        out
    }

    /// Generator of the rotation about the clamp axis at `x` (normalized), or `None` when the
    /// rod is not axisymmetric or `x` is a state that rotation leaves fixed.
    pub fn phase(&self, x: &DVector<f64>, chart: &[Matrix3<f64>]) -> Option<DVector<f64>> {
        if !self.rod.axisymmetric {
            return None;
        }
        let z = Vector3::z();
        let mut g = DVector::zeros(self.dim());
        let m = Vector3::new(x[0], x[1], x[2]);
        let f = Vector3::new(x[3], x[4], x[5]);
        let (gm, gf) = (z.cross(&m), z.cross(&f));
        for i in 0..3 {
            g[i] = gm[i];
            g[3 + i] = gf[i];
        }
        for k in 1..self.segments() {
            let (r, q) = self.start(x, chart, k);
            let o = 7 + 6 * (k - 1);
            let gr = z.cross(&r) / self.rod.length_m;
            // Q ↦ Rz Q Rz⁻¹ moves the body frame by θ = Qᵀe3 − e3.
            let gq = q.transpose() * z - z;
            for i in 0..3 {
                g[o + i] = gr[i];
                g[o + 3 + i] = gq[i];
            }
        }
        let n = g.norm();
        (n > 1e-9).then(|| g / n)
    }

    /// The whole shape of a converged X: nodes, energies, twist and conjugate points.
    pub fn shape(&self, x: &DVector<f64>, chart: &[Matrix3<f64>]) -> Shape {
        let xs = x6(x);
        let mut conjugate = Conjugate::default();
        let mut shape = Shape {
            nodes: Vec::with_capacity(self.rod.steps + 1),
            bending_energy: 0.0,
            torsion_energy: 0.0,
            twist_turns: 0.0,
            conjugate_points: 0,
        };
        for k in 0..self.segments() {
            // Each segment from its own joint (integrating on from the previous segment's end
            // would be single shooting again); at a converged X the joints agree to the
            // Newton tolerance.
            let (r0, q0) = self.start(x, chart, k);
            let seg = self.rod.shoot_segment(
                (self.bounds[k], self.bounds[k + 1]),
                (&r0, &q0),
                &xs,
                Detail::Full,
                &mut conjugate,
            );
            conjugate.chain = seg.by_start * conjugate.chain + seg.by_x;
            shape.bending_energy += seg.bending_energy;
            shape.torsion_energy += seg.torsion_energy;
            shape.twist_turns += seg.twist_turns;
            let skip = usize::from(k > 0);
            shape.nodes.extend(seg.nodes.into_iter().skip(skip));
        }
        shape.conjugate_points = conjugate.count;
        shape
    }
}
