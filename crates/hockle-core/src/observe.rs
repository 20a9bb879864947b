//! Observables of the rod, normalized exactly as the paper: end tension P (eq. 13), end
//! torque T (eq. 15), strain energy U (eq. 16) split into bending and torsion, loop angle φ
//! (eq. 22), twist, writhe and link, the closure error of the reconstruction, and the work
//! the tension–torsion coupling of eq. 19 does on the rod (docs/numerics.md §15).

/// CSV header of the observables, in the order the README's `hockle sim` lists.
pub const CSV_HEADER: &str = "t,d,P,T,U,U_b,U_t,phi,Tw,Wr,closure,newton_iters,contacts,contact_force,floor_force,floor_friction,W_c";

/// One row of observables at one time level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observables {
    /// Time t (s).
    pub t: f64,
    /// End shortening d, normalized by L (–).
    pub d: f64,
    /// End tension P = f3(0) L² / (4π² A) (–), tension positive.
    pub end_tension: f64,
    /// End torque T = q3(0) L / (2π A) (–).
    pub end_torque: f64,
    /// Strain energy U = L/(4π²A) ∫ S_e ds (–).
    pub strain_energy: f64,
    /// Bending part U_b of U (–).
    pub bending_energy: f64,
    /// Torsional part U_t of U (–).
    pub torsion_energy: f64,
    /// Loop angle φ = arccos(a3(0)·a3(s_tip)) (rad).
    pub loop_angle: f64,
    /// Twist Tw = (1/2π) ∫ κ3 ds (turns).
    pub twist: f64,
    /// Writhe Wr of the rod closed by the clamp axis (turns).
    pub writhe: f64,
    /// Closure error: |position mismatch|/L + rotation mismatch (rad) at the moving clamp.
    pub closure_error: f64,
    /// Newton iterations used by the last step (all substeps together).
    pub newton_iters: u32,
    /// Pairs of tube pieces within the contact's activation distance (0 with contact off).
    pub contacts: u32,
    /// Sum of the contact pair forces (N; 0 with contact off).
    pub contact_force: f64,
    /// Total normal force of the floor on the rod (N; 0 without a floor).
    pub floor_force: f64,
    /// Total magnitude of the floor's friction forces on the rod (N; 0 without a floor or
    /// friction).
    pub floor_friction: f64,
    /// Work W_c the tension–torsion coupling has done on the rod since the start, normalized
    /// like U (–): energy that eq. 19 on an inextensible rod puts in or takes out by itself
    /// ([`coupling_work`]); 0 without coupling.
    pub coupling_work: f64,
}

impl Observables {
    /// Link Lk = Tw + Wr (turns).
    pub fn link(&self) -> f64 {
        self.twist + self.writhe
    }

    /// The row as CSV, matching [`CSV_HEADER`].
    pub fn csv_row(&self) -> String {
        format!(
            "{:.6},{:.8},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.3e},{},{},{:.6e},{:.8e},{:.8e},{:.8e}",
            self.t,
            self.d,
            self.end_tension,
            self.end_torque,
            self.strain_energy,
            self.bending_energy,
            self.torsion_energy,
            self.loop_angle,
            self.twist,
            self.writhe,
            self.closure_error,
            self.newton_iters,
            self.contacts,
            self.contact_force,
            self.floor_force,
            self.floor_friction,
            self.coupling_work
        )
    }
}

use crate::geometry::{Centerline, cubic_stencil, exp_so3, log_so3};
use crate::rod::{Constitutive, RodState};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Normalizations of the paper: end tension by the Euler load 4π²A/L² (eq. 13), torque by
/// 2πA/L (eq. 15), energy by 4π²A/L (eq. 16).
#[derive(Clone, Copy, Debug)]
pub struct Normalization {
    /// Rod length L (m).
    pub length_m: f64,
    /// Reference bending stiffness A (N m²).
    pub bending_stiffness: f64,
}

impl Normalization {
    /// P from a tension f3 (N).
    pub fn tension(&self, f3: f64) -> f64 {
        f3 * self.length_m * self.length_m / (4.0 * PI * PI * self.bending_stiffness)
    }
    /// T from a torque q3 (N m).
    pub fn torque(&self, q3: f64) -> f64 {
        q3 * self.length_m / (2.0 * PI * self.bending_stiffness)
    }
    /// U from an energy (J).
    pub fn energy(&self, e: f64) -> f64 {
        e * self.length_m / (4.0 * PI * PI * self.bending_stiffness)
    }
}

/// The rule that integrates nodal values along the rod, matched to the space order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quadrature {
    /// The trapezoidal rule: second order, the box scheme's.
    #[default]
    Trapezoid,
    /// Gregory's end-corrected trapezoidal rule (weights 3/8, 7/6, 23/24, 1, …, 1, 23/24,
    /// 7/6, 3/8): fourth order, for `numerics.space_order = 4`; the trapezoidal rule on
    /// grids of fewer than four intervals.
    Gregory,
}

impl Quadrature {
    /// The rule for fourth-order rows (`fourth`) or the box scheme's.
    pub fn for_fourth_order(fourth: bool) -> Self {
        if fourth {
            Quadrature::Gregory
        } else {
            Quadrature::Trapezoid
        }
    }

    /// Weight of node `i` of `nodes` (in units of Δs).
    #[inline]
    pub fn weight(self, i: usize, nodes: usize) -> f64 {
        let from_end = i.min(nodes - 1 - i);
        match self {
            Quadrature::Gregory if nodes >= 5 => match from_end {
                0 => 3.0 / 8.0,
                1 => 7.0 / 6.0,
                2 => 23.0 / 24.0,
                _ => 1.0,
            },
            _ => {
                if from_end == 0 {
                    0.5
                } else {
                    1.0
                }
            }
        }
    }

    /// Integral of nodal values on a uniform grid of spacing `ds`.
    pub fn integrate(self, values: impl ExactSizeIterator<Item = f64>, ds: f64) -> f64 {
        let n = values.len();
        values
            .enumerate()
            .map(|(i, v)| self.weight(i, n) * v)
            .sum::<f64>()
            * ds
    }
}

/// Trapezoidal integral of nodal values on a uniform grid of spacing `ds`.
pub fn trapezoid(values: impl ExactSizeIterator<Item = f64>, ds: f64) -> f64 {
    let n = values.len();
    values
        .enumerate()
        .map(|(i, v)| if i == 0 || i + 1 == n { 0.5 * v } else { v })
        .sum::<f64>()
        * ds
}

/// Strain energies (bending, torsion) of `state` (J), integrated over the nodes by `rule`.
pub fn strain_energies(
    state: &RodState,
    law: &Constitutive,
    ds: f64,
    rule: Quadrature,
) -> (f64, f64) {
    let n = state.nodes.len();
    let mut b = 0.0;
    let mut t = 0.0;
    for (i, node) in state.nodes.iter().enumerate() {
        let w = rule.weight(i, n);
        let (eb, et) = law.energy_density(i, &node.k, &node.f);
        b += w * eb;
        t += w * et;
    }
    (b * ds, t * ds)
}

/// Kinetic energy ∫ ½(m v² + ωᵀIω) ds of `state` (J).
pub fn kinetic_energy(state: &RodState, law: &Constitutive, ds: f64) -> f64 {
    let n = state.nodes.len();
    state
        .nodes
        .iter()
        .enumerate()
        .map(|(i, node)| {
            let w = if i == 0 || i + 1 == n { 0.5 } else { 1.0 };
            let iw = law.inertia[i].component_mul(&node.w);
            w * 0.5 * (law.mass[i] * node.v.norm_squared() + node.w.dot(&iw))
        })
        .sum::<f64>()
        * ds
}

/// Twist Tw = (1/2π) ∫ κ3 ds (turns), integrated by `rule`.
pub fn twist(state: &RodState, ds: f64, rule: Quadrature) -> f64 {
    rule.integrate(state.nodes.iter().map(|n| n.k.z), ds) / (2.0 * PI)
}

/// Loop angle φ (eq. 22): angle between a3(0) and a3 at the node farthest from the axis
/// through the fixed clamp along a3(0) (rad).
pub fn loop_angle(c: &Centerline) -> f64 {
    let axis = c.tangent(0);
    let origin = c.positions[0];
    let mut best = 0.0;
    let mut tip = 0;
    for (i, p) in c.positions.iter().enumerate() {
        let dist = axis.cross(&(p - origin)).norm();
        if dist > best {
            best = dist;
            tip = i;
        }
    }
    axis.dot(&c.tangent(tip)).clamp(-1.0, 1.0).acos()
}

/// Loop angle φ (eq. 22) to fourth order in Δs: the point farthest from the axis is located
/// between nodes, as the root of h(s) = (a × (R − R₀))·(a × a3), the derivative of half the
/// squared distance (exact at the nodes), on the cubic through four neighbouring nodes; the
/// tangent there is the same cubic through the nodes' tangents, normalized (rad). Falls
/// back to [`loop_angle`] on grids of fewer than three intervals.
pub fn loop_angle_fourth_order(c: &Centerline) -> f64 {
    let nodes = c.positions.len();
    if nodes < 4 {
        return loop_angle(c);
    }
    let axis = c.tangent(0);
    let origin = c.positions[0];
    let lateral = |i: usize| axis.cross(&(c.positions[i] - origin));
    let (tip, best) = (0..nodes)
        .map(|i| (i, lateral(i).norm()))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if best == 0.0 {
        return 0.0;
    }
    let h = |i: usize| lateral(i).dot(&axis.cross(&c.tangent(i)));
    // The root lies on the side of the node where h changes sign.
    let interval = if tip + 1 < nodes && h(tip) > 0.0 {
        Some(tip)
    } else if tip > 0 && h(tip) < 0.0 {
        Some(tip - 1)
    } else {
        None
    };
    let Some(e) = interval else {
        return loop_angle(c);
    };
    let (base, _) = cubic_stencil(nodes - 1, e, 0.0);
    let h_nodes = [h(base), h(base + 1), h(base + 2), h(base + 3)];
    let h_at = |t: f64| -> f64 {
        let (_, w) = cubic_stencil(nodes - 1, e, t);
        w.iter().zip(&h_nodes).map(|(w, h)| w * h).sum()
    };
    // Bisection on [0, 1], where h changes sign (h(e) ≥ 0 ≥ h(e + 1)).
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if h_at(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    let (_, w) = cubic_stencil(nodes - 1, e, t);
    let tangent: Vector3<f64> = w
        .iter()
        .enumerate()
        .map(|(k, w)| c.tangent(base + k) * *w)
        .sum();
    (axis.dot(&tangent) / tangent.norm())
        .clamp(-1.0, 1.0)
        .acos()
}

/// Tangent derivative ∂a3/∂s at each node in inertial components: Lᵀ(κ × e3) (1/m).
pub fn tangent_derivative(c: &Centerline, state: &RodState, i: usize) -> Vector3<f64> {
    let k = state.nodes[i].k;
    c.frames[i].transpose() * Vector3::new(k.y, -k.x, 0.0)
}

/// Change of writhe between two shapes of the rod with the same fixed end tangents, by
/// Fuller's formula (turns):
/// `ΔWr = (1/2π) ∫ (t0 × t1)·(t0' + t1') / (1 + t0·t1) ds`,
/// exact for any pair whose tangents are never opposite; used step by step, where the
/// tangents barely move, it follows the writhe of the rod closed by the clamp axis
/// continuously through every deformation (docs/numerics.md).
pub fn writhe_change(
    tangents0: &[Vector3<f64>],
    derivs0: &[Vector3<f64>],
    tangents1: &[Vector3<f64>],
    derivs1: &[Vector3<f64>],
    ds: f64,
    rule: Quadrature,
) -> f64 {
    let it = (0..tangents0.len()).map(|i| {
        let (t0, t1) = (&tangents0[i], &tangents1[i]);
        let denom = 1.0 + t0.dot(t1);
        if denom < 1e-12 {
            0.0
        } else {
            t0.cross(t1).dot(&(derivs0[i] + derivs1[i])) / denom
        }
    });
    rule.integrate(it, ds) / (2.0 * PI)
}

/// The rod's motion split into a rigid turn about a fixed axis and the rest.
///
/// A clamped isotropic rod (A1 = A2) whose end tangents lie along the clamp axis has a
/// neutral mode: its whole shape turned about that axis by θ, with its material turned back
/// by θ about the tangent everywhere (so the clamps' frames stay put), costs no energy and
/// keeps P, T and q3. Nothing in a still fluid damps that turn to first order, so a held
/// rod keeps the turn rate a sweep left it with; what comes to rest is the motion
/// relative to the turning frame ([`turn_about_axis`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxialTurn {
    /// Turn rate Ω about the axis (rad/s, right-handed about `direction`), the least-squares
    /// fit of Ω e × (x − x0) to the nodes' velocities.
    pub rate: f64,
    /// Largest |v − Ω e × (x − x0)| over the nodes (m/s, inertial).
    pub velocity_residual: f64,
    /// Largest |ω − Ω (e − a3)| over the nodes (rad/s, inertial): the angular velocity left
    /// after the turn and the material's counter-turn about the tangent a3.
    pub angular_velocity_residual: f64,
}

/// Fits the rigid turn of [`AxialTurn`] about the axis through `origin` along the unit
/// vector `direction` (inertial, m) to the nodes' velocities, with the frames and positions
/// of `c` (the reconstruction of `state`).
pub fn turn_about_axis(
    c: &Centerline,
    state: &RodState,
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
) -> AxialTurn {
    // Inertial components: the frames are body-from-inertial.
    let lever = |x: &Vector3<f64>| direction.cross(&(x - origin));
    let velocities: Vec<Vector3<f64>> = state
        .nodes
        .iter()
        .zip(&c.frames)
        .map(|(n, f)| f.transpose() * n.v)
        .collect();
    let (along, norm) = c
        .positions
        .iter()
        .zip(&velocities)
        .fold((0.0, 0.0), |(a, b), (x, v)| {
            let e = lever(x);
            (a + e.dot(v), b + e.norm_squared())
        });
    let rate = if norm > 0.0 { along / norm } else { 0.0 };
    let velocity_residual = c
        .positions
        .iter()
        .zip(&velocities)
        .map(|(x, v)| (v - rate * lever(x)).norm())
        .fold(0.0, f64::max);
    let angular_velocity_residual = state
        .nodes
        .iter()
        .zip(&c.frames)
        .map(|(n, f)| {
            let tangent = f.transpose() * Vector3::z();
            (f.transpose() * n.w - rate * (direction - tangent)).norm()
        })
        .fold(0.0, f64::max);
    AxialTurn {
        rate,
        velocity_residual,
        angular_velocity_residual,
    }
}

/// Writhe of the polyline `points` closed by two rays along `axis` (leaving the first point
/// backward and the last point forward), by the Gauss double integral over segment pairs
/// (the exact solid-angle form for straight segments). O(n²); a check for [`writhe_change`].
pub fn writhe_gauss(points: &[Vector3<f64>], axis: &Vector3<f64>) -> f64 {
    // Close with long segments instead of rays: 1e4 rod lengths is far enough for 1e-8.
    let span: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let far = 1e4 * span;
    let mut pts = Vec::with_capacity(points.len() + 2);
    pts.push(points[0] - axis * far);
    pts.extend_from_slice(points);
    pts.push(points[points.len() - 1] + axis * far);
    let segs = pts.len() - 1;
    let mut total = 0.0;
    for i in 0..segs {
        for j in (i + 2)..segs {
            total += segment_pair_writhe(&pts[i], &pts[i + 1], &pts[j], &pts[j + 1]);
        }
    }
    // Each unordered pair counted once: Wr = 2 × Σ_{i<j} / 4π.
    2.0 * total / (4.0 * PI)
}

/// Twist of the polygon ribbon of `c` (turns): the rod's polyline with a material frame on
/// each segment, closed by the rays along `axis` that [`writhe_gauss`] closes it with, each
/// carrying its end's frame. A segment's frame is the node frames' half-way rotation (the
/// second-order reconstruction's frame at the segment's middle, whose a3 is the segment),
/// turned by the least rotation onto the segment's direction where a3 is not along it (a
/// fourth-order reconstruction); each ray carries its end node's frame turned onto `axis`
/// the same way (the clamp's frame itself for a clamped end). The twist is the sum over the
/// vertices, the rays' two included, of the angle about the outgoing direction from the
/// incoming d1, parallel-transported across the vertex, to the outgoing d1, divided by 2π.
/// With it [`polygon_link`] is the link of the ribbon, an integer plus R for a rod whose
/// ends are clamped R turns apart, exactly as long as the polyline does not pass through
/// itself (docs/numerics.md §8). Each vertex must turn by less than π (|κ|Δs < π).
pub fn polygon_twist(c: &Centerline, axis: &Vector3<f64>) -> f64 {
    let nodes = c.positions.len();
    if nodes < 2 {
        return 0.0;
    }
    // (d1, tangent) of the incoming ray, then of each segment, then of the outgoing ray.
    let onto = |frame: &nalgebra::Matrix3<f64>, direction: &Vector3<f64>| {
        let (d1, a3) = (frame.row(0).transpose(), frame.row(2).transpose());
        (parallel_transport(&a3, direction, &d1), *direction)
    };
    let segment = |i: usize| {
        let turn = c.frames[i + 1] * c.frames[i].transpose();
        let middle = exp_so3(&(log_so3(&turn) * 0.5)) * c.frames[i];
        onto(&middle, &(c.positions[i + 1] - c.positions[i]).normalize())
    };
    let rays = [onto(&c.frames[0], axis), onto(&c.frames[nodes - 1], axis)];
    let mut incoming = rays[0];
    let mut total = 0.0;
    for outgoing in (0..nodes - 1).map(segment).chain(std::iter::once(rays[1])) {
        let ((d_in, t_in), (d_out, t_out)) = (incoming, outgoing);
        let carried = parallel_transport(&t_in, &t_out, &d_in);
        total += carried.cross(&d_out).dot(&t_out).atan2(carried.dot(&d_out));
        incoming = outgoing;
    }
    total / (2.0 * PI)
}

/// Link of the polygon ribbon of `c` closed by rays along `axis` (turns): [`polygon_twist`]
/// plus the polyline's [`writhe_gauss`]. For a rod whose clamps hold their angle it keeps
/// the value it started with while the polyline does not pass through itself, and moves by
/// exactly ±2 at each crossing: a topology check with no discretization error, unlike the
/// twist integral plus the writhe, whose O((κΔs)²) differ. That start is R turns to within
/// what the start's construction adds (measured: 1.9e-8 for the equilibrium start of the
/// Table-1 rod, 2.4e-6 for an S-bend start between offset clamps; docs/numerics.md §8).
pub fn polygon_link(c: &Centerline, axis: &Vector3<f64>) -> f64 {
    polygon_twist(c, axis) + writhe_gauss(&c.positions, axis)
}

/// `v` carried by the least rotation that takes the unit vector `from` to the unit vector
/// `to` (the parallel transport between two tangents that are not opposite).
fn parallel_transport(from: &Vector3<f64>, to: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let axis = from.cross(to);
    let cos = from.dot(to);
    v * cos + axis.cross(v) + axis * (axis.dot(v) / (1.0 + cos))
}

/// Signed solid-angle contribution Ω/… of two straight segments (Klenin & Langowski 2000).
fn segment_pair_writhe(
    p1: &Vector3<f64>,
    p2: &Vector3<f64>,
    p3: &Vector3<f64>,
    p4: &Vector3<f64>,
) -> f64 {
    let r13 = p3 - p1;
    let r14 = p4 - p1;
    let r23 = p3 - p2;
    let r24 = p4 - p2;
    let faces = [
        r13.cross(&r14),
        r14.cross(&r24),
        r24.cross(&r23),
        r23.cross(&r13),
    ];
    let mut n = [Vector3::zeros(); 4];
    for (k, f) in faces.iter().enumerate() {
        let len = f.norm();
        if len < 1e-300 {
            return 0.0;
        }
        n[k] = f / len;
    }
    // asin(a·b) of unit vectors as atan2(a·b, |a × b|): the same angle, without asin's
    // loss of half the digits where a·b is near ±1 (nearly coplanar segments).
    let angle = |a: &Vector3<f64>, b: &Vector3<f64>| a.dot(b).atan2(a.cross(b).norm());
    let omega =
        angle(&n[0], &n[1]) + angle(&n[1], &n[2]) + angle(&n[2], &n[3]) + angle(&n[3], &n[0]);
    let sign = (p4 - p3).cross(&(p2 - p1)).dot(&r13);
    omega * sign.signum()
}

/// Total mechanical energy (kinetic + strain, J) in the box scheme's own quadrature: the
/// energy of the interval means, `Σ Δs [½m̄|v̄|² + ½ω̄ᵀĪω̄ + ½ε̄ᵀB̄ε̄]` with the elastic
/// strains ε̄ = κ̄ − κ̄0 − C5 f̄3 e3 (so that the torsion term is ½q̄3²/C̄, eq. 19). Without
/// tension–torsion coupling this is what the scheme conserves at ρ∞ = 1 without drag (the
/// trapezoidal sums of [`strain_energies`] and [`kinetic_energy`] differ from it by O(Δs²));
/// with coupling, what it conserves is this energy minus the coupling's work,
/// [`coupling_work`] (docs/numerics.md §15).
pub fn box_energy(state: &RodState, law: &Constitutive, ds: f64) -> f64 {
    let nodes = &state.nodes;
    let mut e = 0.0;
    for j in 0..nodes.len().saturating_sub(1) {
        let (a, b) = (&nodes[j], &nodes[j + 1]);
        let v = (a.v + b.v) * 0.5;
        let w = (a.w + b.w) * 0.5;
        let mut k = (a.k + b.k - law.kappa0[j] - law.kappa0[j + 1]) * 0.5;
        if law.c5 != 0.0 {
            k.z -= law.c5 * 0.5 * (a.f.z + b.f.z);
        }
        let inertia = (law.inertia[j] + law.inertia[j + 1]) * 0.5;
        let stiffness = (law.stiffness[j] + law.stiffness[j + 1]) * 0.5;
        let m = 0.5 * (law.mass[j] + law.mass[j + 1]);
        e += 0.5 * m * v.norm_squared()
            + 0.5 * w.dot(&inertia.component_mul(&w))
            + 0.5 * k.dot(&stiffness.component_mul(&k));
    }
    e * ds
}

/// Work done on the rod by the tension–torsion coupling of eq. 19 from state `old` to state
/// `new` (J): `−Σ Δs C5 ½(q̄3⁰ + q̄3¹)(f̄3¹ − f̄3⁰)` over the interval means, with
/// q̄3 = C̄(κ̄3 − κ̄03 − C5 f̄3).
///
/// With an inextensible rod, eq. 19 has no strain energy: the stress power q3 ∂κ3/∂t is
/// ∂(½q3²/C)/∂t + C5 q3 ∂f3/∂t, and the second term is not a time derivative of the state
/// (docs/numerics.md §15). Its negative is what this returns: energy the constitutive law
/// itself puts into the rod (positive) or takes out. It is exactly the difference between
/// the change of [`box_energy`]'s torsion term and the stress work ½(q̄3⁰ + q̄3¹)Δκ̄3 of
/// the step. Zero without coupling.
pub fn coupling_work(old: &RodState, new: &RodState, law: &Constitutive, ds: f64) -> f64 {
    if law.c5 == 0.0 {
        return 0.0;
    }
    let torsion = |nodes: &[crate::rod::NodeState], j: usize| {
        let (a, b) = (&nodes[j], &nodes[j + 1]);
        let f3 = 0.5 * (a.f.z + b.f.z);
        let k3 = 0.5 * (a.k.z + b.k.z - law.kappa0[j].z - law.kappa0[j + 1].z);
        let c = 0.5 * (law.stiffness[j].z + law.stiffness[j + 1].z);
        (c * (k3 - law.c5 * f3), f3)
    };
    let mut w = 0.0;
    for j in 0..old.nodes.len().min(new.nodes.len()).saturating_sub(1) {
        let (q_old, f_old) = torsion(&old.nodes, j);
        let (q_new, f_new) = torsion(&new.nodes, j);
        w -= 0.5 * (q_old + q_new) * (f_new - f_old);
    }
    law.c5 * w * ds
}

/// The total energy (kinetic + strain, J) of the fourth-order rows by Simpson's rule on each
/// interval, with the midpoints' own values (`mid`: v, ω, κ per interval midpoint; `mid_law`
/// the material there): the quadrature of Hermite–Simpson collocation (docs/numerics.md
/// §3.1), which the order-4 scheme conserves to its order at ρ∞ = 1 without drag. The
/// tension–torsion coupling is left out (the free vibration has none).
pub fn simpson_energy(
    state: &RodState,
    mid: &[[f64; 9]],
    law: &Constitutive,
    mid_law: &Constitutive,
    ds: f64,
) -> f64 {
    let density =
        |law: &Constitutive, i: usize, v: Vector3<f64>, w: Vector3<f64>, k: Vector3<f64>| {
            let k = k - law.kappa0[i];
            0.5 * law.mass[i] * v.norm_squared()
                + 0.5 * w.dot(&law.inertia[i].component_mul(&w))
                + 0.5 * k.dot(&law.stiffness[i].component_mul(&k))
        };
    let nodes = &state.nodes;
    let node = |j: usize| density(law, j, nodes[j].v, nodes[j].w, nodes[j].k);
    let mut e = 0.0;
    for (j, m) in mid.iter().enumerate() {
        let at_mid = density(
            mid_law,
            j,
            Vector3::new(m[0], m[1], m[2]),
            Vector3::new(m[3], m[4], m[5]),
            Vector3::new(m[6], m[7], m[8]),
        );
        e += (node(j) + 4.0 * at_mid + node(j + 1)) / 6.0;
    }
    e * ds
}

#[cfg(test)]
mod loop_angle_tests {
    use super::*;
    use nalgebra::Matrix3;

    /// A bent, twisted rod whose farthest point from the axis lies between nodes: the
    /// fourth-order φ converges at order 4, the node's at order 1.
    #[test]
    fn fourth_order_loop_angle_converges_at_fourth_order() {
        let curvature = |s: f64| Vector3::new(1.5 * s, 4.0 + s, 2.0);
        let line = |n: usize| {
            let ds = 1.0 / n as f64;
            let mut c = Centerline::with_nodes(n + 1).with_fourth_order(true);
            c.reconstruct(
                (0..=n).map(|i| curvature(i as f64 * ds)),
                ds,
                &Matrix3::identity(),
                &Vector3::zeros(),
            );
            c
        };
        let exact = loop_angle_fourth_order(&line(2560));
        let fourth: Vec<f64> = [40, 80, 160]
            .iter()
            .map(|&n| (loop_angle_fourth_order(&line(n)) - exact).abs())
            .collect();
        let nodal: Vec<f64> = [40, 80, 160]
            .iter()
            .map(|&n| (loop_angle(&line(n)) - exact).abs())
            .collect();
        let order = (fourth[1] / fourth[2]).log2();
        println!("φ = {exact:.9} rad; errors {fourth:?} (order {order:.2}); nodal {nodal:?}");
        assert!((3.5..4.5).contains(&order), "{fourth:?}: order {order}");
        assert!(fourth[2] < 1e-3 * nodal[2], "{fourth:?} against {nodal:?}");
    }
}

#[cfg(test)]
mod turn_tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn a_rigid_turn_about_the_axis_is_found_and_the_rest_is_what_is_left() {
        // A bent, twisted rod turning at Ω about the z axis through its first node, with
        // its material counter-turned about the tangent, plus a known extra velocity.
        let n = 40;
        let ds = 1.0 / n as f64;
        let mut c = Centerline::with_nodes(n + 1);
        c.reconstruct(
            (0..=n).map(|i| Vector3::new(3.0, 1.0 + i as f64 * ds, 2.0)),
            ds,
            &Matrix3::identity(),
            &Vector3::zeros(),
        );
        let (rate, axis, extra) = (2.5e-3, Vector3::z(), Vector3::new(0.0, 3e-7, 0.0));
        let mut state = RodState::straight(n, 0.0);
        for (i, node) in state.nodes.iter_mut().enumerate() {
            let (f, x) = (c.frames[i], c.positions[i]);
            let tangent = f.transpose() * Vector3::z();
            node.v = f * (rate * axis.cross(&x));
            node.w = f * (rate * (axis - tangent));
        }
        let turn = turn_about_axis(&c, &state, &Vector3::zeros(), &axis);
        assert!((turn.rate - rate).abs() < 1e-15, "{turn:?}");
        assert!(turn.velocity_residual < 1e-16, "{turn:?}");
        assert!(turn.angular_velocity_residual < 1e-16, "{turn:?}");
        // A velocity that is not a turn stays in the residual.
        let last = n;
        state.nodes[last].v += c.frames[last] * extra;
        let turn = turn_about_axis(&c, &state, &Vector3::zeros(), &axis);
        assert!(turn.velocity_residual > 0.9 * extra.norm(), "{turn:?}");
    }
}
