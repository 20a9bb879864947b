//! The static rod as an initial-value problem in s, solved by shooting from the fixed clamp.
//!
//! With v = ω = 0 and no distributed load, eq. 6 says the internal force is constant in the
//! inertial frame, F, and eq. 7 (q' + κ × q = f × a3) integrates to the inertial moment
//! M(s) = M0 + F × R(s) (R(0) = 0). In body components (Q = Lᵀ, the body-to-inertial rotation of geometry.rs)
//! q = QᵀM and f = QᵀF, and the constitutive law (eq. 1, 5, 19) gives the curvature
//! κ = κ0 + (q1/A1, q2/A2, q3/C + C5 f3). The rod is then R' = Q e3, Q' = Q κ̃ (eq. 31, 36).
//! Six unknowns — M0 and F at the fixed clamp — must bring the far end onto the moving
//! clamp's pose: six equations. Classical RK4 integrates the pose together with its
//! variational (Jacobi) equations, which give the exact Jacobian of the end pose and, by the
//! zeros of its determinant along s (conjugate points), the number of unstable directions of
//! the equilibrium (Morse index of the constrained energy, Hoffman, Manning & Paffenroth
//! 2002 for this strut).
//!
//! Variations δQ = Q θ̃ (θ in body components) and δR obey
//! θ' = δκ + θ × κ, δR' = Q(θ × e3), with δq = q × θ + QᵀδM, δf = f × θ + QᵀδF and
//! δM = δM0 + F × δR + δF × R.
//!
//! Units: the unknowns are scaled like the paper's observables: `x[0..3] = M0 L/(2πA)`
//! (the end torque T is x\[2\]) and `x[3..6] = F L²/(4π²A)` (the end tension P is x\[5\]).

use crate::geometry::{log_so3, skew};
use crate::rod::RodParams;
use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};
use std::f64::consts::PI;

/// Length of the integrated state: R (3), Q (9), three energy/twist quadratures, and twelve
/// variational columns (δR, θ) of 6 each: six for the segment's start pose, six for x.
const STATE: usize = 87;
/// Offset of the variational columns of x in the state.
const X_COLUMNS: usize = 15 + 6 * 6;
type State = SVector<f64, STATE>;

/// Arc length below which conjugate points are not looked for (fraction of L): det D(s)
/// vanishes at s = 0 to high order, and loads that put a conjugate point there are far
/// beyond the paper's range (|P| ≳ 600).
const CONJUGATE_SKIP: f64 = 0.02;

/// The rod's stiffness and intrinsic curvature sampled on the shooting grid.
#[derive(Clone, Debug)]
pub struct StaticRod {
    /// Rod length L (m).
    pub length_m: f64,
    /// Number of RK4 steps along the rod.
    pub steps: usize,
    /// Reference bending stiffness A of the normalizations (N m²).
    pub a_ref: f64,
    /// Coupling C5 (1/N), eq. 20.
    pub c5: f64,
    /// (A1, A2, C) at s = j h/2, j = 0..=2·steps (N m²).
    stiffness: Vec<Vector3<f64>>,
    /// κ0 at the same points (1/m).
    kappa0: Vec<Vector3<f64>>,
    /// True when rotating the whole solution about the clamp axis maps equilibria to
    /// equilibria (A1 ≡ A2 and κ0 has no bending part): then every non-straight equilibrium
    /// comes in a circle of copies and the solver fixes the phase.
    pub axisymmetric: bool,
}

impl StaticRod {
    /// Samples `rod` for `steps` RK4 steps.
    pub fn new(rod: &RodParams, steps: usize) -> Self {
        let h = rod.length_m / steps as f64;
        let mut stiffness = Vec::with_capacity(2 * steps + 1);
        let mut kappa0 = Vec::with_capacity(2 * steps + 1);
        let mut axisymmetric = true;
        for j in 0..=2 * steps {
            let s = 0.5 * h * j as f64;
            let b = Vector3::new(
                rod.bending_stiffness_1.at(s),
                rod.bending_stiffness_2.at(s),
                rod.torsional_stiffness.at(s),
            );
            let k0 = Vector3::new(
                rod.intrinsic_curvature[0].at(s),
                rod.intrinsic_curvature[1].at(s),
                rod.intrinsic_curvature[2].at(s),
            );
            axisymmetric &= b.x == b.y && k0.x == 0.0 && k0.y == 0.0;
            stiffness.push(b);
            kappa0.push(k0);
        }
        StaticRod {
            length_m: rod.length_m,
            steps,
            a_ref: rod.reference_bending_stiffness(),
            c5: rod.coupling_c5(),
            stiffness,
            kappa0,
            axisymmetric,
        }
    }

    /// The torsional moment q3 (N m) of the straight rod carrying `twist_turns` under the
    /// axial force `f3` (N): κ3 = κ03 + q3/C + C5 f3 with ∫κ3 ds = 2πR, so
    /// q3 = (2πR − ∫κ03 ds − C5 f3 L) / ∫ds/C.
    pub fn straight_moment(&self, twist_turns: f64, f3: f64) -> f64 {
        let h = 0.5 * self.length_m / self.steps as f64;
        let n = self.stiffness.len();
        let trap = |g: &dyn Fn(usize) -> f64| {
            (0..n)
                .map(|j| {
                    if j == 0 || j + 1 == n {
                        0.5 * g(j)
                    } else {
                        g(j)
                    }
                })
                .sum::<f64>()
                * h
        };
        let k03 = trap(&|j| self.kappa0[j].z);
        let compliance = trap(&|j| 1.0 / self.stiffness[j].z);
        (2.0 * PI * twist_turns - k03 - self.c5 * f3 * self.length_m) / compliance
    }

    /// True when κ0 bends the rod somewhere (then the straight rod is no equilibrium).
    pub fn has_intrinsic_bending(&self) -> bool {
        self.kappa0.iter().any(|k| k.x != 0.0 || k.y != 0.0)
    }

    /// Moment scale: M0 = x\[0..3\] · 2πA/L (N m).
    pub fn moment_scale(&self) -> f64 {
        2.0 * PI * self.a_ref / self.length_m
    }

    /// Force scale: F = x\[3..6\] · 4π²A/L² (N).
    pub fn force_scale(&self) -> f64 {
        4.0 * PI * PI * self.a_ref / (self.length_m * self.length_m)
    }

    /// Energy scale of eq. 16: U = energy · L/(4π²A).
    pub fn energy_scale(&self) -> f64 {
        self.length_m / (4.0 * PI * PI * self.a_ref)
    }

    /// Body curvature, moment and force at sample `j` for inertial R, Q, M0, F.
    fn local(
        &self,
        j: usize,
        r: &Vector3<f64>,
        q: &Matrix3<f64>,
        m0: &Vector3<f64>,
        f: &Vector3<f64>,
    ) -> Local {
        let b = self.stiffness[j];
        let moment = q.transpose() * (m0 + f.cross(r));
        let force = q.transpose() * f;
        let kappa = self.kappa0[j]
            + Vector3::new(
                moment.x / b.x,
                moment.y / b.y,
                moment.z / b.z + self.c5 * force.z,
            );
        Local {
            kappa,
            moment,
            force,
            stiffness: b,
        }
    }

    /// Right-hand side of the state equations at sample `j`.
    fn rhs(
        &self,
        j: usize,
        y: &State,
        m0: &Vector3<f64>,
        f: &Vector3<f64>,
        columns: std::ops::Range<usize>,
    ) -> State {
        let r = Vector3::new(y[0], y[1], y[2]);
        let q = Matrix3::from_column_slice(&y.as_slice()[3..12]);
        let loc = self.local(j, &r, &q, m0, f);
        let mut dy = State::zeros();
        let t = q.column(2);
        dy[0] = t[0];
        dy[1] = t[1];
        dy[2] = t[2];
        let dq = q * skew(&loc.kappa);
        dy.as_mut_slice()[3..12].copy_from_slice(dq.as_slice());
        let b = loc.stiffness;
        dy[12] = 0.5 * (loc.moment.x.powi(2) / b.x + loc.moment.y.powi(2) / b.y);
        dy[13] = 0.5 * loc.moment.z.powi(2) / b.z;
        dy[14] = loc.kappa.z;
        if !columns.is_empty() {
            let (ms, fs) = (self.moment_scale(), self.force_scale());
            for c in columns {
                let o = 15 + 6 * c;
                let dr = Vector3::new(y[o], y[o + 1], y[o + 2]);
                let th = Vector3::new(y[o + 3], y[o + 4], y[o + 5]);
                let (dm0, df) = match c {
                    0..6 => (Vector3::zeros(), Vector3::zeros()),
                    6..9 => (Vector3::ith(c - 6, ms), Vector3::zeros()),
                    _ => (Vector3::zeros(), Vector3::ith(c - 9, fs)),
                };
                let d_inertial = dm0 + f.cross(&dr) + df.cross(&r);
                let dmom = loc.moment.cross(&th) + q.transpose() * d_inertial;
                let dforce = loc.force.cross(&th) + q.transpose() * df;
                let dkappa = Vector3::new(
                    dmom.x / b.x,
                    dmom.y / b.y,
                    dmom.z / b.z + self.c5 * dforce.z,
                );
                let dth = dkappa + th.cross(&loc.kappa);
                let ddr = q * th.cross(&Vector3::z());
                dy.as_mut_slice()[o..o + 3].copy_from_slice(ddr.as_slice());
                dy.as_mut_slice()[o + 3..o + 6].copy_from_slice(dth.as_slice());
            }
        }
        dy
    }

    /// Integrates from the fixed clamp over the whole rod with unknowns `x` (scaled as the
    /// module doc says). `detail` chooses what is kept.
    pub fn shoot(&self, x: &[f64; 6], detail: Detail) -> Shot {
        let mut conjugate = Conjugate::default();
        let seg = self.shoot_segment(
            (0, self.steps),
            (&Vector3::zeros(), &Matrix3::identity()),
            x,
            detail,
            &mut conjugate,
        );
        Shot {
            end_position: seg.end_position,
            end_frame: seg.end_frame,
            end_variation: seg.by_x,
            bending_energy: seg.bending_energy,
            torsion_energy: seg.torsion_energy,
            twist_turns: seg.twist_turns,
            nodes: seg.nodes,
            conjugate_points: conjugate.count,
        }
    }

    /// Integrates RK4 steps `steps.0..steps.1` from the pose `start` (position, frame) with
    /// unknowns `x`. With [`Detail::Full`] the nodes are kept (the start node included) and
    /// the conjugate points of the segment are counted into `conjugate`, whose `chain` must
    /// hold ∂\[R/L; θ\](start)/∂x of the whole consistent rod; at s = L the last sample is
    /// the sign of det D(s) as s → L from below (see `end_determinant`).
    pub fn shoot_segment(
        &self,
        steps: (usize, usize),
        start: (&Vector3<f64>, &Matrix3<f64>),
        x: &[f64; 6],
        detail: Detail,
        conjugate: &mut Conjugate,
    ) -> Segment {
        let m0 = Vector3::new(x[0], x[1], x[2]) * self.moment_scale();
        let f = Vector3::new(x[3], x[4], x[5]) * self.force_scale();
        let h = self.length_m / self.steps as f64;
        // The variational columns to integrate: none for a residual; from the fixed clamp
        // only those of x (its start pose is not an unknown, so `by_start` stays zero).
        let columns = match (detail, steps.0) {
            (Detail::Residual, _) => 0..0,
            (_, 0) => 6..12,
            _ => 0..12,
        };
        let variations = !columns.is_empty();
        let mut y = State::zeros();
        y.as_mut_slice()[0..3].copy_from_slice(start.0.as_slice());
        y.as_mut_slice()[3..12].copy_from_slice(start.1.as_slice());
        // Unit start-pose perturbations, in the units of the rows: δR = L e_i, θ = e_i.
        for c in columns.start.min(6)..6 {
            let o = 15 + 6 * c;
            y[o + c] = if c < 3 { self.length_m } else { 1.0 };
        }
        let mut seg = Segment::default();
        let full = detail == Detail::Full;
        if full {
            seg.nodes.reserve(steps.1 - steps.0 + 1);
            self.record(&mut seg.nodes, 2 * steps.0, &y, &m0, &f);
        }
        for k in steps.0..steps.1 {
            let j = 2 * k;
            let k1 = self.rhs(j, &y, &m0, &f, columns.clone());
            let k2 = self.rhs(j + 1, &(y + k1 * (0.5 * h)), &m0, &f, columns.clone());
            let k3 = self.rhs(j + 1, &(y + k2 * (0.5 * h)), &m0, &f, columns.clone());
            let k4 = self.rhs(j + 2, &(y + k3 * h), &m0, &f, columns.clone());
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            if full {
                self.record(&mut seg.nodes, j + 2, &y, &m0, &f);
                let s = (k + 1) as f64 * h;
                if s >= CONJUGATE_SKIP * self.length_m {
                    let (a, b) = self.pose_variation(&y);
                    let d = a * conjugate.chain + b;
                    if k + 1 < self.steps {
                        conjugate.observe(d.determinant());
                    } else {
                        // s = L: D' from the variational equations' right-hand side.
                        let dy = self.rhs(j + 2, &y, &m0, &f, columns.clone());
                        let (da, db) = self.pose_variation(&dy);
                        let d_prime = da * conjugate.chain + db;
                        conjugate.observe(self.end_determinant(x, &d, &d_prime));
                    }
                }
            }
        }
        seg.end_position = Vector3::new(y[0], y[1], y[2]);
        seg.end_frame = Matrix3::from_column_slice(&y.as_slice()[3..12]);
        let e = self.energy_scale();
        seg.bending_energy = y[12] * e;
        seg.torsion_energy = y[13] * e;
        seg.twist_turns = y[14] / (2.0 * PI);
        if variations {
            (seg.by_start, seg.by_x) = self.pose_variation(&y);
        }
        seg
    }

    /// A value with the sign of det D(s) as s → L from below, the last sample of the
    /// conjugate-point count, from D = D(L) and D' = dD/ds at L.
    ///
    /// For an axisymmetric rod off the straight state, D(L) ξ = 0 at every equilibrium, ξ
    /// the rotation about the clamp axis in x, (e3 × x\[0..3\], e3 × x\[3..6\]): turning the
    /// whole rod and its body frames about e3 leaves the end pose on the axis. So
    /// det D(s) = (L − s) g(s) with a smooth g, and a conjugate point crosses s = L exactly
    /// where g(L) changes sign — the bifurcation. In a basis B = [b1, …, b6] with D(L) b1 = 0
    /// and det B = −1 (a Householder reflection), D(s) b1 = −(L − s) D' b1 + O((L − s)²), so
    /// g(L) = det[D' b1, D b2, …, D b6]. Sampling det D only at the nodes before L, as the
    /// count once did, missed a conjugate point in (L − h, L) and so put every change of
    /// index late by h over the conjugate point's speed in s (6.2e-4 in d for the R = 0
    /// bifurcation at 400 steps, halving with h).
    ///
    /// b1 is the right singular vector of the computed D(L) (of its two smallest) nearest ξ,
    /// not ξ itself: the two differ by ~1e-8, but along the stiff directions, where D'
    /// magnifies the difference past g (at |P| ≈ 10 on branch O it flipped g's sign at 400
    /// steps and not at 800). Without the symmetry, or on the straight rod (which the
    /// rotation leaves fixed), D(L) is generically regular and its determinant is used.
    fn end_determinant(&self, x: &[f64; 6], d: &Matrix6<f64>, d_prime: &Matrix6<f64>) -> f64 {
        let z = Vector3::z();
        let gm = z.cross(&Vector3::new(x[0], x[1], x[2]));
        let gf = z.cross(&Vector3::new(x[3], x[4], x[5]));
        let xi = Vector6::new(gm.x, gm.y, gm.z, gf.x, gf.y, gf.z);
        if !self.axisymmetric || xi.norm() <= 1e-9 {
            return d.determinant();
        }
        let xi = xi.normalize();
        let svd = d.svd(false, true);
        let Some(vt) = svd.v_t else {
            return d.determinant();
        };
        let sv = svd.singular_values;
        let mut order = [0, 1, 2, 3, 4, 5];
        order.sort_by(|&i, &k| sv[i].total_cmp(&sv[k]));
        let closest = order[..2]
            .iter()
            .map(|&i| vt.row(i).transpose())
            .max_by(|a, b| a.dot(&xi).abs().total_cmp(&b.dot(&xi).abs()))
            .unwrap_or(xi);
        let b1 = if closest.dot(&xi) < 0.0 {
            -closest
        } else {
            closest
        };
        // H = I − 2vvᵀ/vᵀv maps e1 to ∓b1; the sign choice keeps |v|² ≥ 2.
        let v = b1 + Vector6::x() * b1[0].signum();
        let house = Matrix6::identity() - v * v.transpose() * (2.0 / v.norm_squared());
        let mut m = d * house;
        m.set_column(0, &(d_prime * house.column(0)));
        m.determinant()
    }

    /// The 6×6 matrices [δR/L; θ] of the start-pose and of the x columns in state `y`.
    fn pose_variation(&self, y: &State) -> (Matrix6<f64>, Matrix6<f64>) {
        let mut a = Matrix6::zeros();
        let mut b = Matrix6::zeros();
        for c in 0..6 {
            let (oa, ob) = (15 + 6 * c, X_COLUMNS + 6 * c);
            for i in 0..3 {
                a[(i, c)] = y[oa + i] / self.length_m;
                a[(i + 3, c)] = y[oa + 3 + i];
                b[(i, c)] = y[ob + i] / self.length_m;
                b[(i + 3, c)] = y[ob + 3 + i];
            }
        }
        (a, b)
    }

    fn record(
        &self,
        nodes: &mut Vec<ShapeNode>,
        j: usize,
        y: &State,
        m0: &Vector3<f64>,
        f: &Vector3<f64>,
    ) {
        let r = Vector3::new(y[0], y[1], y[2]);
        let q = Matrix3::from_column_slice(&y.as_slice()[3..12]);
        let loc = self.local(j, &r, &q, m0, f);
        nodes.push(ShapeNode {
            position: r,
            frame: q,
            kappa: loc.kappa,
            moment: loc.moment,
            force: loc.force,
        });
    }
}

struct Local {
    kappa: Vector3<f64>,
    moment: Vector3<f64>,
    force: Vector3<f64>,
    stiffness: Vector3<f64>,
}

/// Sign changes of det D(s), D = ∂[R(s)/L; θ(s)]/∂x with the fixed clamp held, counted
/// across segments: within a segment D = A(s)·chain + B(s) with A, B its start-pose and x
/// variations.
#[derive(Clone, Copy, Debug)]
pub struct Conjugate {
    /// ∂[R/L; θ](segment start)/∂x of the consistent rod (zero at the fixed clamp).
    pub chain: Matrix6<f64>,
    last_sign: f64,
    /// Sign changes so far.
    pub count: u32,
}

impl Default for Conjugate {
    fn default() -> Self {
        Conjugate {
            chain: Matrix6::zeros(),
            last_sign: 0.0,
            count: 0,
        }
    }
}

impl Conjugate {
    fn observe(&mut self, det: f64) {
        if det != 0.0 && det.is_finite() {
            let sign = det.signum();
            if self.last_sign != 0.0 && sign != self.last_sign {
                self.count += 1;
            }
            self.last_sign = sign;
        }
    }
}

/// One integrated segment.
#[derive(Clone, Debug, Default)]
pub struct Segment {
    /// R at the segment's end (m).
    pub end_position: Vector3<f64>,
    /// Q at the segment's end.
    pub end_frame: Matrix3<f64>,
    /// ∂[R/L; θ](end)/∂[R/L; θ](start).
    pub by_start: Matrix6<f64>,
    /// ∂[R/L; θ](end)/∂x.
    pub by_x: Matrix6<f64>,
    /// U_b of the segment, normalized as eq. 16.
    pub bending_energy: f64,
    /// U_t of the segment, normalized as eq. 16.
    pub torsion_energy: f64,
    /// (1/2π)∫κ3 ds over the segment (turns).
    pub twist_turns: f64,
    /// Its nodes, start included ([`Detail::Full`] only).
    pub nodes: Vec<ShapeNode>,
}

/// How much of a shot to keep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detail {
    /// The end pose and the energy quadratures only.
    Residual,
    /// Also the variational end pose (the Jacobian).
    Jacobian,
    /// Also every node's shape and the conjugate-point count.
    Full,
}

/// One node of an integrated shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeNode {
    /// Centerline position R (m, inertial, fixed clamp at the origin).
    pub position: Vector3<f64>,
    /// Body-to-inertial rotation Q = Lᵀ (its columns are a1, a2, a3).
    pub frame: Matrix3<f64>,
    /// Curvature and twist κ (1/m, body).
    pub kappa: Vector3<f64>,
    /// Internal moment q (N m, body).
    pub moment: Vector3<f64>,
    /// Internal force f (N, body).
    pub force: Vector3<f64>,
}

impl ShapeNode {
    /// Tangent a3 (inertial).
    pub fn tangent(&self) -> Vector3<f64> {
        self.frame.column(2).into_owned()
    }

    /// Tangent derivative a3' = Q(κ × e3) (1/m, inertial).
    pub fn tangent_derivative(&self) -> Vector3<f64> {
        self.frame * Vector3::new(self.kappa.y, -self.kappa.x, 0.0)
    }
}

/// The result of one integration from the fixed clamp.
#[derive(Clone, Debug, Default)]
pub struct Shot {
    /// R(L) (m).
    pub end_position: Vector3<f64>,
    /// Q(L).
    pub end_frame: Matrix3<f64>,
    /// ∂[R(L)/L; θ(L)]/∂x, the variational end pose.
    pub end_variation: Matrix6<f64>,
    /// U_b, normalized as eq. 16.
    pub bending_energy: f64,
    /// U_t, normalized as eq. 16.
    pub torsion_energy: f64,
    /// Tw = (1/2π)∫κ3 ds (turns).
    pub twist_turns: f64,
    /// The nodes s_k = k L/steps ([`Detail::Full`] only).
    pub nodes: Vec<ShapeNode>,
    /// Sign changes of det D(s) on (0.02 L, L), the last sample at s → L from below
    /// ([`StaticRod::shoot_segment`]; [`Detail::Full`] only).
    pub conjugate_points: u32,
}

/// The clamp the far end must meet: at (0, 0, L(1 − d)) with its frame turned by 2πR
/// about the axis.
#[derive(Clone, Copy, Debug)]
pub struct EndClamp {
    /// Twist R (turns).
    pub twist_turns: f64,
}

impl EndClamp {
    /// The clamp's rotation Rz(2πR).
    pub fn frame(&self) -> Matrix3<f64> {
        let a = 2.0 * PI * self.twist_turns;
        let (s, c) = a.sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    /// Pose mismatch [R(L)/L − (0,0,1−d); log(Q_clampᵀ Q(L))] of a shot at end shortening d.
    pub fn residual(&self, shot: &Shot, length_m: f64, d: f64) -> [f64; 6] {
        let p = shot.end_position / length_m - Vector3::new(0.0, 0.0, 1.0 - d);
        let e = log_so3(&(self.frame().transpose() * orthonormal(&shot.end_frame)));
        [p.x, p.y, p.z, e.x, e.y, e.z]
    }

    /// ∂residual/∂x (6×6) of a shot taken with [`Detail::Jacobian`].
    pub fn jacobian(&self, shot: &Shot) -> Matrix6<f64> {
        let e = log_so3(&(self.frame().transpose() * orthonormal(&shot.end_frame)));
        let jinv = right_jacobian_inverse(&e);
        let mut j = shot.end_variation;
        let rot = jinv * shot.end_variation.fixed_rows::<3>(3);
        j.fixed_rows_mut::<3>(3).copy_from(&rot);
        j
    }
}

/// The rotation nearest `q` (its polar factor): RK4 keeps Q orthogonal only to its order of
/// accuracy, and the end-pose residual must see an exact rotation for the rotational
/// symmetry of the equations to hold exactly.
pub(crate) fn orthonormal(q: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = q.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => u * v_t,
        _ => *q,
    }
}

/// Inverse right Jacobian of SO(3): d log(exp(ẽ) exp(θ̃))/dθ at θ = 0.
pub fn right_jacobian_inverse(e: &Vector3<f64>) -> Matrix3<f64> {
    let a = e.norm();
    let k = skew(e);
    let c = if a < 1e-4 {
        1.0 / 12.0 + a * a / 720.0
    } else {
        1.0 / (a * a) - (1.0 + a.cos()) / (2.0 * a * a.sin())
    };
    Matrix3::identity() + k * 0.5 + k * k * c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rod() -> StaticRod {
        StaticRod::new(&RodParams::default(), 200)
    }

    #[test]
    fn straight_twisted_rod_meets_its_clamp_to_fourth_order() {
        // q3 = C κ3 with κ3 = 2π/L: T = (C/A) R. The end frame's error is RK4's: it falls
        // 16-fold when the step halves.
        let c_over_a = 1.0 / 1.4;
        let x = [0.0, 0.0, c_over_a, 0.0, 0.0, -0.3];
        let clamp = EndClamp { twist_turns: 1.0 };
        let error = |steps: usize| {
            let shot = StaticRod::new(&RodParams::default(), steps).shoot(&x, Detail::Full);
            assert!((shot.twist_turns - 1.0).abs() < 1e-12);
            assert_eq!(shot.conjugate_points, 0);
            let r = clamp.residual(&shot, 1.0, 0.0);
            assert!(r[..3].iter().all(|v| v.abs() < 1e-12), "{r:?}");
            r[3..].iter().fold(0.0_f64, |m, v| m.max(v.abs()))
        };
        let (coarse, fine) = (error(100), error(200));
        let order = (coarse / fine).log2();
        assert!(
            (3.8..4.2).contains(&order),
            "order {order}: {coarse:e} → {fine:e}"
        );
        assert!(fine < 1e-7, "{fine:e}");
    }

    #[test]
    fn variational_columns_match_finite_differences() {
        let rod = rod();
        let clamp = EndClamp { twist_turns: 0.3 };
        let x = [0.2, -0.4, 0.3, 0.1, 0.05, -0.8];
        let j = clamp.jacobian(&rod.shoot(&x, Detail::Jacobian));
        for c in 0..6 {
            let h = 1e-6;
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let rp = clamp.residual(&rod.shoot(&xp, Detail::Residual), 1.0, 0.1);
            let rm = clamp.residual(&rod.shoot(&xm, Detail::Residual), 1.0, 0.1);
            for i in 0..6 {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                assert!(
                    (fd - j[(i, c)]).abs() < 1e-7 * (1.0 + fd.abs()),
                    "({i},{c}): fd {fd} vs {}",
                    j[(i, c)]
                );
            }
        }
    }
}
