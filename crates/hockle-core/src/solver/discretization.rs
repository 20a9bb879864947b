//! The discrete equations of one time step: eq. 6–9 (in the order 8, 9, 7, 6 of eq. 10)
//! on each grid interval by the centred box scheme, generalized-α in time, plus six clamp
//! rows at each end; their residual and analytic Jacobian in banded form.
//!
//! Unknowns per node `j` (12, in this order): `v¹, ω¹, κ¹` at the new time level and the
//! internal force `f^{α}` at the generalized-α level. The force carries no time derivative
//! (it is the Lagrange multiplier of inextensibility) and is solved directly where it acts.
//! Rows per interval `[j, j+1]`:
//! - inextensibility (eq. 8), an algebraic constraint, enforced at the new level:
//!   `(v¹_{j+1} − v¹_j)/Δs + κ̄¹ × v̄¹ − ω̄¹ × a3 = 0`;
//! - compatibility (eq. 9), angular (eq. 7) and linear (eq. 6) momentum at the α levels,
//!   with bars the interval means, `q_j = q(κ^α_j, f^α_j)` the nodal moments and
//!   `∂(·)/∂s` the difference of the two nodes over Δs.
//!
//! The six end rows at each end prescribe `v¹, ω¹` (clamp), `v¹` and `q = 0` (pinned),
//! `f = 0` and `q = 0` (free), or a clamp's rows with `f3 = 0` for the axial velocity
//! (sliding) (docs/numerics.md §4, §12.4). The distributed loads of Appendix 1 — Morison
//! drag (eq. 23), added mass (eq. 24), buoyant weight (eq. 25), Stokes and rotational drag
//! (eq. 26–27) — enter the momentum rows at the α level with their exact derivatives
//! (docs/numerics.md §12). All rows and unknowns are scaled by characteristic magnitudes so
//! that pivots and norms are comparable.

use super::abd::AbdMatrix;
use super::banded::BandedMatrix;
use super::ends::{EndCondition, Ends};
use super::generalized_alpha::{GeneralizedAlpha, RateCoefficients};
use super::hermite_simpson::PointRows;
use crate::geometry::{exp_so3, skew};
use crate::rod::{Constitutive, Fluid, StokesDrag};
use nalgebra::{Matrix3, Vector3};

/// Unknowns per node.
pub const NODE_DOF: usize = 12;
/// Sub- and super-diagonals of the Newton matrix in the row order used here.
pub const BANDWIDTH: usize = 17;

/// Storage the Jacobian is assembled into, entries addressed by global row and column.
pub trait JacobianSink {
    /// Sets every entry to zero.
    fn clear(&mut self);
    /// Adds `value` to entry (i, j).
    fn add(&mut self, i: usize, j: usize, value: f64);
}

impl JacobianSink for BandedMatrix {
    fn clear(&mut self) {
        BandedMatrix::clear(self);
    }
    #[inline]
    fn add(&mut self, i: usize, j: usize, value: f64) {
        BandedMatrix::add(self, i, j, value);
    }
}

impl JacobianSink for AbdMatrix {
    fn clear(&mut self) {
        AbdMatrix::clear(self);
    }
    #[inline]
    fn add(&mut self, i: usize, j: usize, value: f64) {
        AbdMatrix::add(self, i, j, value);
    }
}

/// Characteristic magnitudes used to scale unknowns and rows (SI).
#[derive(Clone, Copy, Debug)]
pub struct Scales {
    /// Unknown scales: v, ω, κ, f.
    pub unknown: [f64; 4],
    /// Row scales: inextensibility, compatibility, angular, linear momentum.
    pub row: [f64; 4],
}

impl Scales {
    /// Scales from the rod length `l` (m), bending stiffness `a` (N m²) and mass per length
    /// `m` (kg/m): the bending time T = L²√(m/A).
    pub fn new(l: f64, a: f64, m: f64) -> Self {
        Self::with_time(l, a, l * l * (m / a).sqrt())
    }

    /// Scales from the rod length `l` (m), bending stiffness `a` (N m²) and a characteristic
    /// time `t` (s): the bending time of [`Scales::new`], or for an overdamped rod
    /// (`rod.inertia_model = "none"`) the viscous time ξ_n L⁴/A (docs/numerics.md §14).
    pub fn with_time(l: f64, a: f64, t: f64) -> Self {
        let v = l / t;
        let w = 1.0 / t;
        let k = 1.0 / l;
        let f = a / (l * l);
        Scales {
            unknown: [v, w, k, f],
            row: [v / l, k / t, a / (l * l), a / (l * l * l)],
        }
    }

    /// The same with the velocity and angular-velocity scales raised to at least `v` (m/s)
    /// and `w` (rad/s): the size of their response to the thermal forces over a step, which
    /// grows as 1/√Δt and would otherwise exceed Newton's largest update in scaled units
    /// (docs/numerics.md §14.4).
    pub fn with_velocities(mut self, v: f64, w: f64) -> Self {
        self.unknown[0] = self.unknown[0].max(v);
        self.unknown[1] = self.unknown[1].max(w);
        self.row[0] = self.unknown[0] * self.unknown[2];
        self
    }

    /// Scales of the twelve unknowns of a node, in order.
    pub fn node_columns(&self) -> [f64; NODE_DOF] {
        std::array::from_fn(|c| self.column(c))
    }

    /// Scale of unknown component `c` (0..12) of a node.
    #[inline]
    pub fn column(&self, c: usize) -> f64 {
        self.unknown[c / 3]
    }
}

/// The distributed loads of a step besides Morison drag (docs/numerics.md §12).
#[derive(Clone, Debug, Default)]
pub struct StepLoads {
    /// Net (buoyant) weight per length (m − ρ_f πD²/4) g at each node in the body frame of
    /// the old level (N/m, eq. 25); empty: no gravity.
    pub weight_body: Vec<Vector3<f64>>,
    /// Added mass per length m_a (kg/m), acting on the normal acceleration (eq. 24).
    pub added_mass: f64,
    /// Stokes drag and rotational drag coefficients (eq. 26–27); `None`: no Stokes drag.
    pub stokes: Option<StokesDrag>,
    /// Thermal (Langevin) force per length on each interval, body components, held over the
    /// step (N/m, Appendix 1 A.2; docs/numerics.md §14); empty: no thermal forces.
    pub thermal_force: Vec<Vector3<f64>>,
    /// Thermal moment per length on each interval, body components (N); empty with
    /// `thermal_force`.
    pub thermal_moment: Vec<Vector3<f64>>,
    /// No inertia (`rod.inertia_model = "none"`): mass, rotary inertia and added mass are
    /// left out of the momentum rows, and v, ω are solved at the α level where those rows
    /// use them (docs/numerics.md §14.3).
    pub overdamped: bool,
    /// Inertia kept but far from resolved by the step (a thermal scene with inertia, whose
    /// velocity modes have h ξ/m ~ 1e5–1e7): v, ω are solved at the α level as for an
    /// overdamped rod, and their rates are the backward difference (v − v⁰)/h, so that the
    /// white noise's kicks to those modes are damped within the step instead of flipping
    /// sign every step (docs/numerics.md §14.3.1).
    pub unresolved_inertia: bool,
}

impl StepLoads {
    /// Whether the velocity unknowns v, ω are their α-level values (an overdamped rod, or
    /// inertia the step does not resolve) rather than the new level's.
    #[inline]
    pub fn velocities_at_alpha(&self) -> bool {
        self.overdamped || self.unresolved_inertia
    }

    /// ∂(v̇^α, ω̇^α)/∂(v¹, ω¹) (1/s): generalized-α's α_m/(γh), or 1/h for the backward
    /// difference of [`StepLoads::unresolved_inertia`].
    #[inline]
    pub fn velocity_rate_weight(&self, alpha: &GeneralizedAlpha, h: f64) -> f64 {
        if self.unresolved_inertia {
            1.0 / h
        } else {
            alpha.rate_weight(h)
        }
    }
}

/// The body-frame vector exp(−θ̃) b and its derivative with respect to θ,
/// exp(−θ̃) b̃ J_r(−θ) (J_r the right Jacobian of SO(3); docs/numerics.md §12.2).
pub fn rotated_and_derivative(
    theta: &Vector3<f64>,
    b: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let rot = exp_so3(&(-theta));
    let phi = -theta;
    let t2 = phi.norm_squared();
    let (c1, c2) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let k = skew(&phi);
    let jr = Matrix3::identity() - k * c1 + k * k * c2;
    (rot * b, rot * skew(b) * jr)
}

/// Everything one step's residual needs besides the unknowns.
pub struct StepProblem<'a> {
    /// Sampled constitutive law and inertia.
    pub constitutive: &'a Constitutive,
    /// Grid spacing Δs (m).
    pub ds: f64,
    /// Rod diameter (m), for drag.
    pub diameter_m: f64,
    /// Fluid for Morison drag; `None`: no drag work.
    pub fluid: Option<&'a Fluid>,
    /// Far-field flow in body components at each interval midpoint (m/s), used with a fluid.
    pub flow_body: &'a [Vector3<f64>],
    /// Far-field flow in body components at each node (m/s), for the fourth-order rows.
    pub flow_body_nodes: &'a [Vector3<f64>],
    /// Old values `v, ω, κ` per node (9 numbers each).
    pub y0: &'a [[f64; 9]],
    /// Old rates per node (9 numbers each).
    pub ydot0: &'a [[f64; 9]],
    /// Time weights.
    pub alpha: GeneralizedAlpha,
    /// Step (s).
    pub h: f64,
    /// Prescribed body-frame velocity and angular velocity of the moving clamp at the new level.
    pub clamp_velocity: Vector3<f64>,
    /// Prescribed body-frame angular velocity of the moving clamp at the new level.
    pub clamp_angular_velocity: Vector3<f64>,
    /// The moving clamp slides freely along a3: row `f3 = 0` replaces the axial velocity.
    pub clamp_axial_free: bool,
    /// Scaling.
    pub scales: Scales,
    /// Gravity, added mass and Stokes drag.
    pub loads: &'a StepLoads,
    /// The end conditions (the moving end already `Sliding` where the clamp motion says
    /// `axial_free`).
    pub ends: Ends,
    /// Self-contact of the step (docs/numerics.md §13); `None`: contact off.
    pub contact: Option<&'a std::cell::RefCell<super::contact_step::ContactStep>>,
    /// Floor contact of the step (docs/numerics.md §13.2); `None`: no floor.
    pub floor: Option<&'a std::cell::RefCell<super::floor_step::FloorStep>>,
    /// The clamps' bodies as obstacles (docs/numerics.md §13.4); `None`: none.
    pub clamp_bodies: Option<&'a std::cell::RefCell<super::floor_step::FloorStep>>,
    /// The interval midpoints' history for the fourth-order rows
    /// ([`super::hermite_simpson`]); `None`: the box scheme.
    pub midpoints: Option<super::hermite_simpson::Midpoints<'a>>,
}

/// The two 12×12 Jacobian blocks of one interval (nodes j and j+1).
pub(super) type IntervalJacobian<'b> = (&'b mut [[f64; 12]; 12], &'b mut [[f64; 12]; 12]);

/// Node values derived from the unknowns, computed once per node and shared by the two
/// intervals the node bounds.
#[derive(Default)]
struct NodeLevels {
    v1: Vector3<f64>,
    w1: Vector3<f64>,
    k1: Vector3<f64>,
    va: Vector3<f64>,
    wa: Vector3<f64>,
    ka: Vector3<f64>,
    vd: Vector3<f64>,
    wd: Vector3<f64>,
    kd: Vector3<f64>,
    f: Vector3<f64>,
    /// Moment q(κ^α, f^α) (N m).
    q: Vector3<f64>,
    /// Net weight per length at the α-level frame (N/m, body), with gravity.
    g: Vector3<f64>,
    /// Its derivative with respect to ω¹ (N s/m).
    dg: Matrix3<f64>,
}

#[inline]
fn v3(a: &[f64]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl StepProblem<'_> {
    /// Number of nodes N + 1.
    pub fn nodes(&self) -> usize {
        self.y0.len()
    }

    /// Order of the Newton system.
    pub fn unknowns(&self) -> usize {
        NODE_DOF * self.nodes()
    }

    /// ∂(v^α, ω^α)/∂(v¹, ω¹) (–): α_f, or 1 where the velocity unknowns are the α-level
    /// values (an overdamped rod, unresolved inertia).
    #[inline]
    pub(super) fn velocity_weight(&self) -> f64 {
        if self.loads.velocities_at_alpha() {
            1.0
        } else {
            self.alpha.alpha_f
        }
    }

    /// The levels of node `j` at unknowns `x`, written into `out` (no copy of the struct).
    fn levels(&self, j: usize, x: &[f64], rates: &RateCoefficients, out: &mut NodeLevels) {
        let xs = &x[NODE_DOF * j..NODE_DOF * (j + 1)];
        let y0 = &self.y0[j];
        let yd0 = &self.ydot0[j];
        let ga = &self.alpha;
        let mut ya = [0.0; 9];
        let mut yd = [0.0; 9];
        for c in 0..9 {
            ya[c] = y0[c] + ga.alpha_f * (xs[c] - y0[c]);
            let rate1 = rates.rate(xs[c], y0[c], yd0[c]);
            yd[c] = yd0[c] + ga.alpha_m * (rate1 - yd0[c]);
        }
        if self.loads.velocities_at_alpha() {
            // The unknowns are the α-level values of v and ω: overdamped they carry no rate,
            // with unresolved inertia their rate is the backward difference.
            ya[0..6].copy_from_slice(&xs[0..6]);
            if self.loads.unresolved_inertia {
                let inv_h = 1.0 / self.h;
                for c in 0..6 {
                    yd[c] = (xs[c] - y0[c]) * inv_h;
                }
            }
        }
        out.v1 = v3(&xs[0..3]);
        out.w1 = v3(&xs[3..6]);
        out.k1 = v3(&xs[6..9]);
        out.va = v3(&ya[0..3]);
        out.wa = v3(&ya[3..6]);
        out.ka = v3(&ya[6..9]);
        out.vd = v3(&yd[0..3]);
        out.wd = v3(&yd[3..6]);
        out.kd = v3(&yd[6..9]);
        out.f = v3(&xs[9..12]);
        out.q = self.constitutive.moment(j, &out.ka, &out.f);
        if let Some(b) = self.loads.weight_body.get(j) {
            // The frame turns over [t_n, t_n + α_f h] by θ = α_f h (ω⁰ + ω^α)/2.
            let lead = 0.5 * ga.alpha_f * self.h;
            let theta = (v3(&y0[3..6]) + out.wa) * lead;
            let (g, dg) = rotated_and_derivative(&theta, b);
            out.g = g;
            out.dg = dg * (lead * self.velocity_weight());
        }
    }

    /// Residual of interval `e` (12 rows, unscaled) and, if asked, its Jacobian with
    /// respect to the 24 unknowns of nodes e and e+1 (as two 12×12 blocks, unscaled).
    #[inline(always)]
    fn interval(
        &self,
        e: usize,
        na: &NodeLevels,
        nb: &NodeLevels,
        jac: Option<IntervalJacobian<'_>>,
    ) -> [f64; 12] {
        let c = self.constitutive;
        let (a, b) = (e, e + 1);
        let inv = 1.0 / self.ds;
        let e3 = Vector3::z();

        let kb1 = (na.k1 + nb.k1) * 0.5;
        let vb1 = (na.v1 + nb.v1) * 0.5;
        let wb1 = (na.w1 + nb.w1) * 0.5;
        let vb = (na.va + nb.va) * 0.5;
        let wb = (na.wa + nb.wa) * 0.5;
        let kb = (na.ka + nb.ka) * 0.5;
        let fb = (na.f + nb.f) * 0.5;
        let vdb = (na.vd + nb.vd) * 0.5;
        let wdb = (na.wd + nb.wd) * 0.5;
        let kdb = (na.kd + nb.kd) * 0.5;
        let (qa, qb) = (na.q, nb.q);
        let qbar = (qa + qb) * 0.5;
        let overdamped = self.loads.overdamped;
        let (ibar, mbar) = if overdamped {
            (Vector3::zeros(), 0.0)
        } else {
            (
                (c.inertia[a] + c.inertia[b]) * 0.5,
                0.5 * (c.mass[a] + c.mass[b]),
            )
        };
        let iw = ibar.component_mul(&wb);
        // Where the velocities are α-level values, inextensibility pairs them with the
        // α-level curvature.
        let at_alpha = self.loads.velocities_at_alpha();
        let kb1 = if at_alpha { kb } else { kb1 };

        let r1 = (nb.v1 - na.v1) * inv + kb1.cross(&vb1) - wb1.cross(&e3);
        let r2 = kdb - (nb.wa - na.wa) * inv - kb.cross(&wb);
        let r3 = ibar.component_mul(&wdb) + wb.cross(&iw) - (qb - qa) * inv - kb.cross(&qbar)
            + fb.cross(&e3);
        let mut r4 = (vdb + wb.cross(&vb)) * mbar - (nb.f - na.f) * inv - kb.cross(&fb);
        let mut r3 = r3;
        let mut drag_jac = Matrix3::zeros();
        if let Some(fluid) = self.fluid {
            let relative = self.flow_body[e] - vb;
            r4 -= fluid.drag(self.diameter_m, &relative);
            if jac.is_some() {
                drag_jac = fluid.drag_jacobian(self.diameter_m, &relative);
            }
        }
        let loads = self.loads;
        let mut rot_drag = Matrix3::zeros();
        if let Some(stokes) = &loads.stokes {
            // Eq. 26–27: linear in the relative velocities (the fluid does not rotate).
            drag_jac = stokes.force_matrix();
            rot_drag = stokes.moment_matrix();
            r4 -= drag_jac * (self.flow_body[e] - vb);
            r3 += rot_drag * wb;
        }
        let normal = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
        let ma = if overdamped { 0.0 } else { loads.added_mass };
        if ma > 0.0 {
            // Eq. 24 on the normal acceleration of the centerline.
            r4 += normal * (vdb + wb.cross(&vb)) * ma;
        }
        let gravity = !loads.weight_body.is_empty();
        if gravity {
            r4 -= (na.g + nb.g) * 0.5;
        }
        if let (Some(force), Some(moment)) =
            (loads.thermal_force.get(e), loads.thermal_moment.get(e))
        {
            // Langevin force and moment, known over the step (no Jacobian).
            r4 -= force;
            r3 -= moment;
        }

        if let Some((ja, jb)) = jac {
            let af = self.alpha.alpha_f;
            // ∂(v^α, ω^α)/∂(v¹, ω¹): α_f, or 1 where the unknowns are the α-level values.
            let vf = self.velocity_weight();
            let cm = self.alpha.rate_weight(self.h);
            let cv = loads.velocity_rate_weight(&self.alpha, self.h);
            let id = Matrix3::identity();
            let put = |j: &mut [[f64; 12]; 12], rb: usize, cb: usize, m: &Matrix3<f64>| {
                for r in 0..3 {
                    for col in 0..3 {
                        j[3 * rb + r][3 * cb + col] = m[(r, col)];
                    }
                }
            };
            for blk in ja.iter_mut().chain(jb.iter_mut()) {
                blk.fill(0.0);
            }
            // Row block 0: inextensibility at the new level.
            let s_kb1 = skew(&kb1) * 0.5;
            put(ja, 0, 0, &(-id * inv + s_kb1));
            put(jb, 0, 0, &(id * inv + s_kb1));
            let s_vb1 = if at_alpha {
                -skew(&vb1) * (0.5 * af)
            } else {
                -skew(&vb1) * 0.5
            };
            put(ja, 0, 2, &s_vb1);
            put(jb, 0, 2, &s_vb1);
            let s_e3 = skew(&e3) * 0.5;
            put(ja, 0, 1, &s_e3);
            put(jb, 0, 1, &s_e3);
            // Row block 1: compatibility.
            let s_kb = skew(&kb);
            let dk = id * (0.5 * cm) + skew(&wb) * (0.5 * af);
            put(ja, 1, 2, &dk);
            put(jb, 1, 2, &dk);
            put(ja, 1, 1, &((id * inv - s_kb * 0.5) * vf));
            put(jb, 1, 1, &((-id * inv - s_kb * 0.5) * vf));
            // Row block 2: angular momentum.
            let di = Matrix3::from_diagonal(&ibar);
            let mut dw = di * (0.5 * cv) + (skew(&wb) * di - skew(&iw)) * (0.5 * vf);
            if loads.stokes.is_some() {
                dw += rot_drag * (0.5 * vf);
            }
            put(ja, 2, 1, &dw);
            put(jb, 2, 1, &dw);
            let s_q = skew(&qbar) * 0.5;
            let ba = Matrix3::from_diagonal(&c.stiffness[a]);
            let bbm = Matrix3::from_diagonal(&c.stiffness[b]);
            put(ja, 2, 2, &((ba * inv + s_q - s_kb * ba * 0.5) * af));
            put(jb, 2, 2, &((-bbm * inv + s_q - s_kb * bbm * 0.5) * af));
            let mut ga = Matrix3::zeros();
            ga[(2, 2)] = -c.stiffness[a].z * c.c5;
            let mut gb = Matrix3::zeros();
            gb[(2, 2)] = -c.stiffness[b].z * c.c5;
            let s_e3f = skew(&e3) * 0.5;
            put(ja, 2, 3, &(ga * inv - s_kb * ga * 0.5 - s_e3f));
            put(jb, 2, 3, &(-gb * inv - s_kb * gb * 0.5 - s_e3f));
            // Row block 3: linear momentum.
            let mut dv = if overdamped {
                drag_jac * (0.5 * vf)
            } else {
                id * (0.5 * mbar * cv) + (skew(&wb) * mbar + drag_jac) * (0.5 * vf)
            };
            let mut dwl = -skew(&vb) * (0.5 * vf * mbar);
            if ma > 0.0 {
                dv += normal * (id * (0.5 * cv) + skew(&wb) * (0.5 * vf)) * ma;
                dwl -= normal * skew(&vb) * (0.5 * vf * ma);
            }
            put(ja, 3, 0, &dv);
            put(jb, 3, 0, &dv);
            if gravity {
                put(ja, 3, 1, &(dwl - na.dg * 0.5));
                put(jb, 3, 1, &(dwl - nb.dg * 0.5));
            } else {
                put(ja, 3, 1, &dwl);
                put(jb, 3, 1, &dwl);
            }
            let dkl = skew(&fb) * (0.5 * af);
            put(ja, 3, 2, &dkl);
            put(jb, 3, 2, &dkl);
            put(ja, 3, 3, &(id * inv - s_kb * 0.5));
            put(jb, 3, 3, &(-id * inv - s_kb * 0.5));
        }

        let mut r = [0.0; 12];
        r[0..3].copy_from_slice(r1.as_slice());
        r[3..6].copy_from_slice(r2.as_slice());
        r[6..9].copy_from_slice(r3.as_slice());
        r[9..12].copy_from_slice(r4.as_slice());
        r
    }

    /// The inertial part of the Newton matrix applied to `e` (SI, 12 per node; the force
    /// entries are not read), in the scaled rows of [`StepProblem::residual`]: the rows
    /// with a time derivative get `α_m/(γh)` times their rate's coefficient — κ̇ in the
    /// compatibility rows, Ī ω̇ and m v̇ in the momentum rows, each as the interval mean —
    /// and the algebraic rows (inextensibility, clamps) get zero. Solving the Newton matrix
    /// with this right-hand side filters a local error estimate (docs/numerics.md §11).
    pub fn inertial_times(&self, e: &[f64], out: &mut [f64]) {
        let nodes = self.nodes();
        let last = nodes - 1;
        let c = self.constitutive;
        let cm = self.alpha.rate_weight(self.h);
        let cv = self.loads.velocity_rate_weight(&self.alpha, self.h);
        let inv_row = self.scales.row.map(|r| 1.0 / r);
        out[0..6].fill(0.0);
        let tail = 6 + NODE_DOF * last;
        out[tail..tail + 6].fill(0.0);
        for iv in 0..last {
            let (a, b) = (iv, iv + 1);
            let ea = &e[NODE_DOF * a..NODE_DOF * (a + 1)];
            let eb = &e[NODE_DOF * b..NODE_DOF * (b + 1)];
            let (ibar, mbar) = if self.loads.overdamped {
                (Vector3::zeros(), 0.0)
            } else {
                (
                    (c.inertia[a] + c.inertia[b]) * 0.5,
                    0.5 * (c.mass[a] + c.mass[b]),
                )
            };
            let row = 6 + NODE_DOF * iv;
            for k in 0..3 {
                let v = 0.5 * (ea[k] + eb[k]);
                let w = 0.5 * (ea[3 + k] + eb[3 + k]);
                let kap = 0.5 * (ea[6 + k] + eb[6 + k]);
                out[row + k] = 0.0;
                out[row + 3 + k] = cm * kap * inv_row[1];
                out[row + 6 + k] = cv * ibar[k] * w * inv_row[2];
                out[row + 9 + k] = cv * mbar * v * inv_row[3];
                if k < 2 && self.loads.added_mass > 0.0 && !self.loads.overdamped {
                    out[row + 9 + k] += cv * self.loads.added_mass * v * inv_row[3];
                }
            }
        }
    }

    /// Scaled residual of the whole step at unknowns `x` (unscaled, SI) into `out`.
    pub fn residual(&self, x: &[f64], out: &mut [f64]) {
        // No Jacobian: the matrix type only fills in the generic parameter.
        self.assemble::<AbdMatrix>(x, out, None);
    }

    /// Scaled residual and scaled Jacobian (`∂r̃/∂x̃`, x̃ = x / scale) at `x`.
    pub fn residual_and_jacobian<M: JacobianSink>(&self, x: &[f64], out: &mut [f64], jac: &mut M) {
        self.assemble(x, out, Some(jac));
    }

    /// The six rows of end `end` at node `node` (0 or N; rows 0..6 or the last six) for an
    /// end other than the fixed clamp: `velocity`, `angular_velocity` are what a held end
    /// prescribes (body components, m/s and rad/s). Translational rows: v¹ = V (clamp,
    /// pinned; sliding with f3 = 0 for the axial one) or f^α = 0 (free); rotational rows:
    /// ω¹ = Ω (clamp, sliding) or q(κ^α, f^α) = 0 (pinned, free), docs/numerics.md §12.4.
    #[allow(clippy::too_many_arguments)]
    fn end_rows<M: JacobianSink>(
        &self,
        node: usize,
        end: EndCondition,
        velocity: &Vector3<f64>,
        angular_velocity: &Vector3<f64>,
        x: &[f64],
        out: &mut [f64],
        jac: &mut Option<&mut M>,
    ) {
        let sc = &self.scales;
        let row0 = if node == 0 {
            0
        } else {
            6 + NODE_DOF * (node - 1) + NODE_DOF
        };
        let col0 = NODE_DOF * node;
        let f_scale = sc.unknown[3];
        let q_scale = sc.unknown[3] / sc.unknown[2];
        let xs = &x[col0..col0 + NODE_DOF];
        for r in 0..3 {
            let force_row = match end {
                EndCondition::Free => true,
                EndCondition::Sliding => r == 2,
                EndCondition::Clamp | EndCondition::Pinned => false,
            };
            if force_row {
                out[row0 + r] = xs[9 + r] / f_scale;
                if let Some(j) = jac.as_deref_mut() {
                    j.add(row0 + r, col0 + 9 + r, 1.0);
                }
            } else {
                out[row0 + r] = (xs[r] - velocity[r]) / sc.unknown[0];
                if let Some(j) = jac.as_deref_mut() {
                    j.add(row0 + r, col0 + r, 1.0);
                }
            }
        }
        if end.holds_frame() {
            for r in 0..3 {
                out[row0 + 3 + r] = (xs[3 + r] - angular_velocity[r]) / sc.unknown[1];
                if let Some(j) = jac.as_deref_mut() {
                    j.add(row0 + 3 + r, col0 + 3 + r, 1.0);
                }
            }
        } else {
            let c = self.constitutive;
            let af = self.alpha.alpha_f;
            let y0 = &self.y0[node];
            let ka = Vector3::from_fn(|r, _| y0[6 + r] + af * (xs[6 + r] - y0[6 + r]));
            let f = v3(&xs[9..12]);
            let q = c.moment(node, &ka, &f);
            let b = c.stiffness[node];
            for r in 0..3 {
                out[row0 + 3 + r] = q[r] / q_scale;
                if let Some(j) = jac.as_deref_mut() {
                    j.add(
                        row0 + 3 + r,
                        col0 + 6 + r,
                        b[r] * af * sc.unknown[2] / q_scale,
                    );
                }
            }
            if let Some(j) = jac.as_deref_mut() {
                j.add(row0 + 5, col0 + 11, -b.z * c.c5 * f_scale / q_scale);
            }
        }
    }

    /// Writes interval `e`'s residual `r` (unscaled) into `out` and, when assembling the
    /// Jacobian, its blocks `(ja, jb)` on nodes e and e + 1, both scaled.
    fn put_interval<M: JacobianSink>(
        &self,
        e: usize,
        r: &[f64; 12],
        (ja, jb): (&[[f64; 12]; 12], &[[f64; 12]; 12]),
        out: &mut [f64],
        jac: &mut Option<&mut M>,
    ) {
        let sc = &self.scales;
        let inv_row = sc.row.map(|r| 1.0 / r);
        let row = 6 + NODE_DOF * e;
        for k in 0..12 {
            out[row + k] = r[k] * inv_row[k / 3];
        }
        if let Some(j) = jac.as_deref_mut() {
            for k in 0..12 {
                let rs = inv_row[k / 3];
                for c in 0..12 {
                    let cs = sc.column(c) * rs;
                    let va = ja[k][c];
                    if va != 0.0 {
                        j.add(row + k, NODE_DOF * e + c, va * cs);
                    }
                    let vb = jb[k][c];
                    if vb != 0.0 {
                        j.add(row + k, NODE_DOF * (e + 1) + c, vb * cs);
                    }
                }
            }
        }
    }

    /// The fourth-order rows of every interval ([`super::hermite_simpson`]): each node's
    /// rows are computed once, in alternating slots, and serve both its intervals.
    fn hermite_simpson_rows<M: JacobianSink>(
        &self,
        x: &[f64],
        rates: &RateCoefficients,
        out: &mut [f64],
        jac: &mut Option<&mut M>,
    ) {
        let want = jac.is_some();
        let mut ja = [[0.0; 12]; 12];
        let mut jb = [[0.0; 12]; 12];
        let mut slots = [PointRows::new(), PointRows::new()];
        let mut mid = PointRows::new();
        self.node_rows(0, x, rates, want, &mut slots[0]);
        for e in 0..self.nodes() - 1 {
            let (first, second) = slots.split_at_mut(1);
            let (left, right) = if e % 2 == 0 {
                (&first[0], &mut second[0])
            } else {
                (&second[0], &mut first[0])
            };
            self.node_rows(e + 1, x, rates, want, right);
            let ends = (left, &*right);
            let r = if want {
                self.hermite_simpson_interval(e, ends, rates, &mut mid, Some((&mut ja, &mut jb)))
            } else {
                self.hermite_simpson_interval(e, ends, rates, &mut mid, None)
            };
            self.put_interval(e, &r, (&ja, &jb), out, jac);
        }
    }

    fn assemble<M: JacobianSink>(&self, x: &[f64], out: &mut [f64], mut jac: Option<&mut M>) {
        let nodes = self.nodes();
        let last = nodes - 1;
        let sc = &self.scales;
        let bc_scale = [sc.unknown[0], sc.unknown[1]];
        if let Some(j) = jac.as_deref_mut() {
            j.clear();
        }
        if self.ends.fixed == EndCondition::Clamp {
            // Fixed clamp: v¹ = ω¹ = 0 at node 0.
            for r in 0..6 {
                out[r] = x[r] / bc_scale[r / 3];
                if let Some(j) = jac.as_deref_mut() {
                    j.add(r, r, 1.0);
                }
            }
        } else {
            let zero = Vector3::zeros();
            self.end_rows(0, self.ends.fixed, &zero, &zero, x, out, &mut jac);
        }
        // Moving end at node N.
        let row0 = 6 + NODE_DOF * last;
        let col0 = NODE_DOF * last;
        match self.ends.moving {
            EndCondition::Clamp | EndCondition::Sliding => {
                for r in 0..3 {
                    out[row0 + r] = (x[col0 + r] - self.clamp_velocity[r]) / bc_scale[0];
                    out[row0 + 3 + r] =
                        (x[col0 + 3 + r] - self.clamp_angular_velocity[r]) / bc_scale[1];
                    if let Some(j) = jac.as_deref_mut() {
                        j.add(row0 + r, col0 + r, 1.0);
                        j.add(row0 + 3 + r, col0 + 3 + r, 1.0);
                    }
                }
                if self.clamp_axial_free || self.ends.moving == EndCondition::Sliding {
                    // f3 at the moving end: column 11 of the last node, within the band.
                    out[row0 + 2] = x[col0 + 11] / sc.unknown[3];
                    if let Some(j) = jac.as_deref_mut() {
                        j.add(row0 + 2, col0 + 2, -1.0);
                        j.add(row0 + 2, col0 + 11, 1.0);
                    }
                }
            }
            end => self.end_rows(
                last,
                end,
                &self.clamp_velocity,
                &self.clamp_angular_velocity,
                x,
                out,
                &mut jac,
            ),
        }
        let rates = self.alpha.rate_coefficients(self.h);
        if self.midpoints.is_some() {
            self.hermite_simpson_rows(x, &rates, out, &mut jac);
        } else {
            let mut ja = [[0.0; 12]; 12];
            let mut jb = [[0.0; 12]; 12];
            // The two nodes of the current interval, alternating slots so that no node's
            // values are moved.
            let mut ends = [NodeLevels::default(), NodeLevels::default()];
            self.levels(0, x, &rates, &mut ends[0]);
            for e in 0..last {
                self.levels(e + 1, x, &rates, &mut ends[(e + 1) % 2]);
                let (left, right) = (&ends[e % 2], &ends[(e + 1) % 2]);
                let r = if jac.is_some() {
                    self.interval(e, left, right, Some((&mut ja, &mut jb)))
                } else {
                    self.interval(e, left, right, None)
                };
                self.put_interval(e, &r, (&ja, &jb), out, &mut jac);
            }
        }
        if let Some(contact) = self.contact {
            // The Jacobian's contact part is a low-rank update applied at the solve
            // (`ContactStep::correct_solution`), not an entry of the banded matrix.
            contact.borrow_mut().add_to_residual(
                x,
                out,
                self.ds,
                &self.scales,
                self.h,
                self.alpha.gamma,
            );
        }
        for obstacle in [self.floor, self.clamp_bodies].into_iter().flatten() {
            // Local to each node: its Jacobian goes into the interval blocks.
            let mut obstacle = obstacle.borrow_mut();
            obstacle.add_to_residual(x, out, self.ds, &self.scales, self.h, self.alpha.gamma);
            if let Some(j) = jac.as_deref_mut() {
                obstacle.add_to_jacobian(j, self.ds, &self.scales);
            }
        }
    }
}
