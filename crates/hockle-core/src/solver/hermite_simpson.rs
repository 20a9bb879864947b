//! Fourth-order rows in space (`numerics.space_order = 4`): Hermite–Simpson collocation,
//! the three-point Lobatto IIIA rule, on each interval (docs/numerics.md §3.1).
//!
//! The twelve field equations of eq. 6–9 have the form `∂z/∂s = G(x, ẋ)` with
//! `z = (v¹, ω^α, q(κ^α, f^α), f^α)` — affine in a point's twelve unknowns `x` — and `G`
//! the remaining terms of each row at the levels the box scheme uses (new level for
//! inextensibility, α level for the rest). On the interval `[s_j, s_{j+1}]` with midpoint
//! `m` the rule is
//!
//! ```text
//! z_{j+1} − z_j = Δs (G_j + 4 G_m + G_{j+1}) / 6,
//! z_m = (z_j + z_{j+1}) / 2 + Δs (G_j − G_{j+1}) / 8.
//! ```
//!
//! The second line gives the midpoint's unknowns explicitly (z is affine and invertible),
//! so they are condensed out: each interval keeps twelve rows on its two nodes, and the
//! Newton matrix keeps the almost-block-diagonal structure that the block LU, the kept
//! factors and the chord iterations rely on. The midpoint still carries its own time
//! history (its old values and rates), stored by the solver beside the nodes'.
//!
//! The rows keep the box scheme's signs (`+` for inextensibility, `−` for the other
//! three), so both orders scale and pivot alike.

use super::discretization::{IntervalJacobian, NODE_DOF, StepProblem, rotated_and_derivative};
use super::generalized_alpha::RateCoefficients;
use crate::geometry::skew;
use crate::rod::Constitutive;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A 12 × 12 block (rows or unknowns of one point).
pub(crate) type Block = SMatrix<f64, 12, 12>;
/// Twelve values of one point.
pub(crate) type Values = SVector<f64, 12>;

/// Sign of each row block in the residual (the box scheme's convention).
const ROW_SIGN: [f64; 4] = [1.0, -1.0, -1.0, -1.0];

/// One collocation point: its material data (sample `i` of `constitutive`), its history
/// and the far-field flow there.
pub(crate) struct Point<'p> {
    /// Material samples (the nodes' or the midpoints').
    pub constitutive: &'p Constitutive,
    /// Index of the sample.
    pub i: usize,
    /// Old values of `v, ω, κ` (SI).
    pub y0: &'p [f64; 9],
    /// Old rates of `v, ω, κ` (SI per s).
    pub ydot0: &'p [f64; 9],
    /// Far-field flow in body components (m/s).
    pub flow: Vector3<f64>,
    /// Net weight per length in the old level's body frame (N/m); `None`: no gravity.
    pub weight: Option<Vector3<f64>>,
}

/// `z`, `G` and (when asked) `∂G/∂x` of one point.
pub(crate) struct PointRows {
    /// The differentiated fields `(v¹, ω^α, q, f^α)`.
    pub z: Values,
    /// The right-hand sides `G` of `∂z/∂s = G`.
    pub g: Values,
    /// `∂G/∂x`, written only when the Jacobian is asked for.
    pub dg: Block,
}

impl PointRows {
    /// Storage for one point's rows (written in place, so that no 12 × 12 block is moved).
    pub(crate) fn new() -> Self {
        PointRows {
            z: Values::zeros(),
            g: Values::zeros(),
            dg: Block::zeros(),
        }
    }
}

#[inline]
fn put(m: &mut Block, rb: usize, cb: usize, b: &Matrix3<f64>) {
    m.fixed_view_mut::<3, 3>(3 * rb, 3 * cb).copy_from(b);
}

#[inline]
fn part(v: &Values, b: usize) -> Vector3<f64> {
    Vector3::new(v[3 * b], v[3 * b + 1], v[3 * b + 2])
}

impl StepProblem<'_> {
    /// `∂z/∂x` at a point (constant over a step).
    pub(crate) fn z_jacobian(&self, c: &Constitutive, i: usize) -> Block {
        let af = self.alpha.alpha_f;
        let mut zj = Block::zeros();
        put(&mut zj, 0, 0, &Matrix3::identity());
        put(
            &mut zj,
            1,
            1,
            &(Matrix3::identity() * self.velocity_weight()),
        );
        put(
            &mut zj,
            2,
            2,
            &(Matrix3::from_diagonal(&c.stiffness[i]) * af),
        );
        zj[(8, 11)] = -c.stiffness[i].z * c.c5;
        put(&mut zj, 3, 3, &Matrix3::identity());
        zj
    }

    /// `(∂z/∂x)⁻¹` at a point.
    fn z_inverse(&self, c: &Constitutive, i: usize) -> Block {
        let af = self.alpha.alpha_f;
        let b = c.stiffness[i];
        let mut zi = Block::zeros();
        put(&mut zi, 0, 0, &Matrix3::identity());
        put(
            &mut zi,
            1,
            1,
            &(Matrix3::identity() / self.velocity_weight()),
        );
        put(
            &mut zi,
            2,
            2,
            &Matrix3::from_diagonal(&(Vector3::new(1.0 / b.x, 1.0 / b.y, 1.0 / b.z) / af)),
        );
        zi[(8, 11)] = c.c5 / af;
        put(&mut zi, 3, 3, &Matrix3::identity());
        zi
    }

    /// The unknowns of a point whose differentiated fields are `z` (inverse of
    /// [`StepProblem::point_rows`]'s `z`).
    fn unknowns_from_z(&self, p: &Point<'_>, z: &Values) -> Values {
        let af = self.alpha.alpha_f;
        let c = p.constitutive;
        let (b, k0) = (c.stiffness[p.i], c.kappa0[p.i]);
        let mut x = Values::zeros();
        let f = part(z, 3);
        let q = part(z, 2);
        let ka = Vector3::new(
            k0.x + q.x / b.x,
            k0.y + q.y / b.y,
            k0.z + q.z / b.z + c.c5 * f.z,
        );
        for r in 0..3 {
            x[r] = z[r];
            x[3 + r] = if self.loads.velocities_at_alpha() {
                z[3 + r]
            } else {
                p.y0[3 + r] + (z[3 + r] - p.y0[3 + r]) / af
            };
            x[6 + r] = p.y0[6 + r] + (ka[r] - p.y0[6 + r]) / af;
            x[9 + r] = f[r];
        }
        x
    }

    /// `z`, `G` and optionally `∂G/∂x` of the point `p` at unknowns `x` (SI), into `out`.
    pub(crate) fn point_rows(
        &self,
        p: &Point<'_>,
        x: &Values,
        rates: &RateCoefficients,
        jacobian: bool,
        out: &mut PointRows,
    ) {
        let ga = &self.alpha;
        let c = p.constitutive;
        let i = p.i;
        let overdamped = self.loads.overdamped;
        let mut ya = [0.0; 9];
        let mut yd = [0.0; 9];
        for k in 0..9 {
            ya[k] = p.y0[k] + ga.alpha_f * (x[k] - p.y0[k]);
            yd[k] = p.ydot0[k] + ga.alpha_m * (rates.rate(x[k], p.y0[k], p.ydot0[k]) - p.ydot0[k]);
        }
        let at_alpha = self.loads.velocities_at_alpha();
        if at_alpha {
            ya[0..6].copy_from_slice(&x.as_slice()[0..6]);
            if self.loads.unresolved_inertia {
                // The backward difference (docs/numerics.md §14.3.1).
                for k in 0..6 {
                    yd[k] = (x[k] - p.y0[k]) / self.h;
                }
            }
        }
        let v1 = part(x, 0);
        let w1 = part(x, 1);
        let k1 = part(x, 2);
        let f = part(x, 3);
        let va = Vector3::new(ya[0], ya[1], ya[2]);
        let wa = Vector3::new(ya[3], ya[4], ya[5]);
        let ka = Vector3::new(ya[6], ya[7], ya[8]);
        let vd = Vector3::new(yd[0], yd[1], yd[2]);
        let wd = Vector3::new(yd[3], yd[4], yd[5]);
        let kd = Vector3::new(yd[6], yd[7], yd[8]);
        let q = c.moment(i, &ka, &f);
        let e3 = Vector3::z();
        let (inertia, mass) = if overdamped {
            (Vector3::zeros(), 0.0)
        } else {
            (c.inertia[i], c.mass[i])
        };
        let iw = inertia.component_mul(&wa);
        // With α-level velocities, inextensibility pairs them with the α-level curvature.
        let kin = if at_alpha { ka } else { k1 };

        let g0 = -kin.cross(&v1) + w1.cross(&e3);
        let g1 = kd - ka.cross(&wa);
        let mut g2 = inertia.component_mul(&wd) + wa.cross(&iw) - ka.cross(&q) + f.cross(&e3);
        let mut g3 = (vd + wa.cross(&va)) * mass - ka.cross(&f);
        let mut drag_jac = Matrix3::zeros();
        if let Some(fluid) = self.fluid {
            let relative = p.flow - va;
            g3 -= fluid.drag(self.diameter_m, &relative);
            if jacobian {
                drag_jac = fluid.drag_jacobian(self.diameter_m, &relative);
            }
        }
        let mut rot_drag = Matrix3::zeros();
        if let Some(stokes) = &self.loads.stokes {
            drag_jac = stokes.force_matrix();
            rot_drag = stokes.moment_matrix();
            g3 -= drag_jac * (p.flow - va);
            g2 += rot_drag * wa;
        }
        let normal = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
        let ma = if overdamped {
            0.0
        } else {
            self.loads.added_mass
        };
        if ma > 0.0 {
            g3 += normal * (vd + wa.cross(&va)) * ma;
        }
        // Eq. 25: the weight turns with the frame over [t_n, t_n + α_f h] by
        // θ = α_f h (ω⁰ + ω^α)/2, as in the box rows.
        let lead = 0.5 * ga.alpha_f * self.h;
        let mut weight_jac = Matrix3::zeros();
        if let Some(b) = &p.weight {
            let theta = (Vector3::new(p.y0[3], p.y0[4], p.y0[5]) + wa) * lead;
            let (weight, d_weight) = rotated_and_derivative(&theta, b);
            g3 -= weight;
            weight_jac = d_weight * (lead * self.velocity_weight());
        }

        let (z, g) = (&mut out.z, &mut out.g);
        for r in 0..3 {
            z[r] = v1[r];
            z[3 + r] = wa[r];
            z[6 + r] = q[r];
            z[9 + r] = f[r];
            g[r] = g0[r];
            g[3 + r] = g1[r];
            g[6 + r] = g2[r];
            g[9 + r] = g3[r];
        }
        if jacobian {
            let dg = &mut out.dg;
            dg.fill(0.0);
            let af = ga.alpha_f;
            let vf = self.velocity_weight();
            let cm = ga.rate_weight(self.h);
            let cv = self.loads.velocity_rate_weight(ga, self.h);
            let id = Matrix3::identity();
            // Inextensibility.
            put(dg, 0, 0, &(-skew(&kin)));
            put(dg, 0, 1, &(-skew(&e3)));
            let kin_weight = if at_alpha { af } else { 1.0 };
            put(dg, 0, 2, &(skew(&v1) * kin_weight));
            // Compatibility.
            put(dg, 1, 1, &(-skew(&ka) * vf));
            put(dg, 1, 2, &(id * cm + skew(&wa) * af));
            // Angular momentum.
            let di = Matrix3::from_diagonal(&inertia);
            let bm = Matrix3::from_diagonal(&c.stiffness[i]);
            let mut dw = di * cv + (skew(&wa) * di - skew(&iw)) * vf;
            if self.loads.stokes.is_some() {
                dw += rot_drag * vf;
            }
            put(dg, 2, 1, &dw);
            put(dg, 2, 2, &((skew(&q) - skew(&ka) * bm) * af));
            let mut gc = Matrix3::zeros();
            gc[(2, 2)] = -c.stiffness[i].z * c.c5;
            put(dg, 2, 3, &(-skew(&ka) * gc - skew(&e3)));
            // Linear momentum.
            let mut dv = if overdamped {
                drag_jac * vf
            } else {
                id * (mass * cv) + (skew(&wa) * mass + drag_jac) * vf
            };
            let mut dwl = -skew(&va) * (vf * mass);
            if ma > 0.0 {
                dv += normal * (id * cv + skew(&wa) * vf) * ma;
                dwl -= normal * skew(&va) * (vf * ma);
            }
            put(dg, 3, 0, &dv);
            put(dg, 3, 1, &(dwl - weight_jac));
            put(dg, 3, 2, &(skew(&f) * af));
            put(dg, 3, 3, &(-skew(&ka)));
        }
    }

    /// The point of node `j`.
    fn node_point(&self, j: usize) -> Point<'_> {
        Point {
            constitutive: self.constitutive,
            i: j,
            y0: &self.y0[j],
            ydot0: &self.ydot0[j],
            flow: self.flow_body_nodes.get(j).copied().unwrap_or_default(),
            weight: self.loads.weight_body.get(j).copied(),
        }
    }

    /// The rows of node `j` at the global unknowns `x`, into `out`.
    pub(crate) fn node_rows(
        &self,
        j: usize,
        x: &[f64],
        rates: &RateCoefficients,
        jacobian: bool,
        out: &mut PointRows,
    ) {
        self.point_rows(
            &self.node_point(j),
            &Self::node_values(x, j),
            rates,
            jacobian,
            out,
        );
    }

    /// The midpoint of interval `e`.
    fn mid_point(&self, e: usize) -> Point<'_> {
        let mid = self
            .midpoints
            .as_ref()
            .expect("fourth-order rows need midpoints");
        Point {
            constitutive: mid.constitutive,
            i: e,
            y0: &mid.y0[e],
            ydot0: &mid.ydot0[e],
            flow: mid.flow.get(e).copied().unwrap_or_default(),
            weight: mid.weight.get(e).copied(),
        }
    }

    /// The unknowns of node `j` from the global vector.
    #[inline]
    fn node_values(x: &[f64], j: usize) -> Values {
        Values::from_column_slice(&x[NODE_DOF * j..NODE_DOF * (j + 1)])
    }

    /// The unknowns of every interval's midpoint at the global unknowns `x` (SI), by the
    /// second line of the rule, into `out` (one per interval); each node's rows are
    /// computed once.
    pub(crate) fn midpoint_unknowns(&self, x: &[f64], out: &mut [[f64; NODE_DOF]]) {
        let rates = self.alpha.rate_coefficients(self.h);
        let mut slots = [PointRows::new(), PointRows::new()];
        self.node_rows(0, x, &rates, false, &mut slots[0]);
        for (e, m) in out.iter_mut().enumerate() {
            let (first, second) = slots.split_at_mut(1);
            let (a, b) = if e % 2 == 0 {
                (&first[0], &mut second[0])
            } else {
                (&second[0], &mut first[0])
            };
            self.node_rows(e + 1, x, &rates, false, b);
            let zm = (a.z + b.z) * 0.5 + (a.g - b.g) * (self.ds / 8.0);
            m.copy_from_slice(self.unknowns_from_z(&self.mid_point(e), &zm).as_slice());
        }
    }

    /// Residual (12 rows, unscaled) of interval `e` and, if asked, its two 12 × 12 blocks
    /// with respect to the unknowns of nodes `e` and `e + 1` (unscaled), from the rows `a`
    /// and `b` of its two nodes ([`StepProblem::node_rows`], each shared by two intervals,
    /// with their Jacobians when this one is asked for); `m` is storage for the midpoint's.
    pub(crate) fn hermite_simpson_interval(
        &self,
        e: usize,
        (a, b): (&PointRows, &PointRows),
        rates: &RateCoefficients,
        m: &mut PointRows,
        jac: Option<IntervalJacobian<'_>>,
    ) -> [f64; 12] {
        debug_assert!(
            self.loads.thermal_force.is_empty(),
            "the scene's validation keeps thermal forces from fourth-order rows"
        );
        let want = jac.is_some();
        let ds = self.ds;
        let mid = self.mid_point(e);
        let zm = (a.z + b.z) * 0.5 + (a.g - b.g) * (ds / 8.0);
        let xm = self.unknowns_from_z(&mid, &zm);
        self.point_rows(&mid, &xm, rates, want, m);
        let res = (b.z - a.z) / ds - (a.g + m.g * 4.0 + b.g) / 6.0;
        let mut r = [0.0; 12];
        for k in 0..12 {
            r[k] = ROW_SIGN[k / 3] * res[k];
        }
        if let Some((ja, jb)) = jac {
            let mid_c = self
                .midpoints
                .as_ref()
                .expect("fourth-order rows need midpoints")
                .constitutive;
            let za = self.z_jacobian(self.constitutive, e);
            let zb = self.z_jacobian(self.constitutive, e + 1);
            let zm_inv = self.z_inverse(mid_c, e);
            let (dga, dgb, dgm) = (&a.dg, &b.dg, &m.dg);
            let gm = dgm * zm_inv;
            let dxa = za * 0.5 + dga * (ds / 8.0);
            let dxb = zb * 0.5 - dgb * (ds / 8.0);
            let blk_a = -za / ds - (dga + gm * dxa * 4.0) / 6.0;
            let blk_b = zb / ds - (dgb + gm * dxb * 4.0) / 6.0;
            for row in 0..12 {
                let s = ROW_SIGN[row / 3];
                for col in 0..12 {
                    ja[row][col] = s * blk_a[(row, col)];
                    jb[row][col] = s * blk_b[(row, col)];
                }
            }
        }
        r
    }
}

/// Old values and rates at the interval midpoints, with their material samples: what the
/// fourth-order rows need besides the nodes'.
pub struct Midpoints<'a> {
    /// Material samples at the midpoints `s_{j+½}`.
    pub constitutive: &'a Constitutive,
    /// Old values of `v, ω, κ` per midpoint (SI).
    pub y0: &'a [[f64; 9]],
    /// Old rates per midpoint (SI per s).
    pub ydot0: &'a [[f64; 9]],
    /// Far-field flow in body components per midpoint, from the nodes' by the cubic
    /// through four of them ([`midpoint_stencil`]; both are smooth in s) (m/s).
    pub flow: &'a [Vector3<f64>],
    /// Net weight per length in the old level's body frame per midpoint, interpolated the
    /// same way (N/m); empty without gravity.
    pub weight: &'a [Vector3<f64>],
}

/// The nodes and weights of the cubic through four neighbouring nodes evaluated at the
/// midpoint of interval `e` of `intervals` (one-sided at the ends; the mean, with two
/// zero weights, on grids of fewer than three intervals).
pub(crate) fn midpoint_stencil(intervals: usize, e: usize) -> [(usize, f64); 4] {
    if intervals < 3 {
        return [(e, 0.5), (e + 1, 0.5), (e, 0.0), (e + 1, 0.0)];
    }
    let w = |j: usize, v: f64| (j, v / 16.0);
    if e == 0 {
        [w(0, 5.0), w(1, 15.0), w(2, -5.0), w(3, 1.0)]
    } else if e + 1 == intervals {
        [w(e + 1, 5.0), w(e, 15.0), w(e - 1, -5.0), w(e - 2, 1.0)]
    } else {
        [w(e - 1, -1.0), w(e, 9.0), w(e + 1, 9.0), w(e + 2, -1.0)]
    }
}
