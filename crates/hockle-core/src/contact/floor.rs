//! Floor contact: a plane the tube rests and slides on, e.g. a sea floor
//! (docs/numerics.md §13.2).
//!
//! Node i of the centerline is at the gap g_i = (r_i − p)·n − D/2 from the plane through p
//! with unit normal n (the tube of diameter D touches the plane at g = 0). The floor's
//! energy is the line integral of the barrier of [`super::barrier`],
//!
//! E = κ_f Σ_i b(g_i) Δs,
//!
//! so the normal force on node i is λ_i n with λ_i = −κ_f Δs b′(g_i) ≥ 0. Friction is
//! Coulomb's law at the contact point r_i − (D/2) n, regularized as in Incremental Potential
//! Contact (Li et al. 2020): with u the slip velocity of that point along the plane,
//!
//! F_t = −μ λ f₁(|u|) u/|u|,  f₁(x) = 2x/ε − x²/ε² for x < ε, 1 beyond,
//!
//! so below the slip velocity ε friction is a stiff viscous stick and above it the Coulomb
//! limit μλ exactly. Friction acts at the surface, so it also puts the moment
//! (−(D/2) n) × F_t on the rod: a cable rolls on the floor as well as sliding.

use super::barrier;
use nalgebra::{Matrix3, Vector3};

/// A plane the tube cannot pass: where it is, its barrier and its friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorModel {
    /// A point of the plane (m, inertial).
    pub point: Vector3<f64>,
    /// Unit normal pointing to the side the rod is on (–, inertial).
    pub normal: Vector3<f64>,
    /// Tube diameter D (m): the centerline stays D/2 above the plane.
    pub diameter_m: f64,
    /// Activation distance ĝ (m): surfaces closer than ĝ to the plane are pushed off.
    pub activation_m: f64,
    /// Barrier stiffness κ_f (N/m²).
    pub stiffness: f64,
    /// Coulomb friction coefficient μ (–); 0: frictionless.
    pub friction: f64,
    /// Slip velocity ε of the regularized friction (m/s).
    pub slip_velocity: f64,
}

/// The floor's force and moment on one node (inertial, N and N m) and their derivatives
/// with respect to the node's body velocity v¹ and angular velocity ω¹.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeLoad {
    /// Surface gap of the node (m).
    pub gap_m: f64,
    /// The plane's unit normal the load was computed with (–, inertial).
    pub normal: Vector3<f64>,
    /// Normal force λ (N, ≥ 0).
    pub normal_force: f64,
    /// Force on the node, inertial components (N).
    pub force: Vector3<f64>,
    /// Moment about the node, inertial components (N m).
    pub moment: Vector3<f64>,
    /// ∂force/∂v¹, ∂force/∂ω¹ (inertial rows, body columns).
    pub dforce: [Matrix3<f64>; 2],
    /// ∂moment/∂v¹, ∂moment/∂ω¹.
    pub dmoment: [Matrix3<f64>; 2],
}

impl FloorModel {
    /// A floor through `point` with normal `normal` (normalized here) for a tube of
    /// diameter `diameter_m`, friction `friction` and slip velocity `slip_velocity` (m/s):
    /// ĝ = D/2 and κ_f such that the floor carries, at gap ĝ/2, the larger of the force
    /// per length A/ℓ³ that bends the rod over its resolved length ℓ = max(D, Δs) (as the
    /// self-contact's [`super::ContactModel::for_rod`]) and four times `weight_per_length`
    /// (N/m): a rod resting under its weight sits in the outer half of the barrier.
    pub fn new(
        point: Vector3<f64>,
        normal: Vector3<f64>,
        diameter_m: f64,
        bending_stiffness: f64,
        ds_m: f64,
        weight_per_length: f64,
    ) -> Self {
        let activation_m = 0.5 * diameter_m;
        let ell = diameter_m.max(ds_m);
        let carried = (bending_stiffness / ell.powi(3)).max(4.0 * weight_per_length.abs());
        let slope = barrier::slope(0.5 * activation_m, activation_m).abs();
        FloorModel {
            point,
            normal: normal.normalize(),
            diameter_m,
            activation_m,
            stiffness: carried / slope,
            friction: 0.0,
            slip_velocity: 1e-4,
        }
    }

    /// Surface gap (m) of a centerline point `r` (m).
    pub fn gap(&self, r: &Vector3<f64>) -> f64 {
        (r - self.point).dot(&self.normal) - 0.5 * self.diameter_m
    }

    /// The load on a node at position `r` (m) with inertial velocity `u` (m/s) and angular
    /// velocity `w` (rad/s), whose surface point slips with P(u + w × c), P the projection
    /// on the plane, c = −(D/2) n; `dr_dv`, `du_dv`, `dw_dw` are ∂r/∂v¹, ∂u/∂v¹ and
    /// ∂w/∂ω¹ for the node's body unknowns; `weight` is its share of the line integral
    /// (m). `None` when the node is out of reach.
    #[allow(clippy::too_many_arguments)]
    pub fn node_load(
        &self,
        r: &Vector3<f64>,
        u: &Vector3<f64>,
        w: &Vector3<f64>,
        dr_dv: &Matrix3<f64>,
        du_dv: &Matrix3<f64>,
        dw_dw: &Matrix3<f64>,
        weight: f64,
    ) -> Option<NodeLoad> {
        let g = self.gap(r);
        if g >= self.activation_m {
            return None;
        }
        let n = self.normal;
        let k = self.stiffness * weight;
        let lambda = -k * barrier::slope(g, self.activation_m);
        // ∂λ/∂v¹ as a row: −κ w b″ nᵀ ∂r/∂v.
        let dlambda =
            (dr_dv.transpose() * n).transpose() * (-k * barrier::curvature(g, self.activation_m));
        let mut load = NodeLoad {
            gap_m: g,
            normal: n,
            normal_force: lambda,
            force: n * lambda,
            moment: Vector3::zeros(),
            dforce: [n * dlambda, Matrix3::zeros()],
            dmoment: [Matrix3::zeros(); 2],
        };
        if self.friction > 0.0 {
            let c = n * (-0.5 * self.diameter_m);
            let p = Matrix3::identity() - n * n.transpose();
            let cx = c.cross_matrix();
            let slip = p * (u + w.cross(&c));
            let (phi, dphi) = regularized_direction(&slip, self.slip_velocity);
            let mu = self.friction;
            let ft = phi * (-mu * lambda);
            let du_dv = p * du_dv;
            let du_dw = -(p * cx * dw_dw);
            let dft_dv = phi * dlambda * (-mu) - dphi * du_dv * (mu * lambda);
            let dft_dw = -(dphi * du_dw) * (mu * lambda);
            load.force += ft;
            load.dforce[0] += dft_dv;
            load.dforce[1] = dft_dw;
            load.moment = c.cross(&ft);
            load.dmoment = [cx * dft_dv, cx * dft_dw];
        }
        Some(load)
    }
}

/// φ(u) = f₁(|u|) u/|u| and its derivative ∂φ/∂u, the regularized slip direction of
/// IPC's friction with slip velocity `eps` (m/s): φ = (2/ε − |u|/ε²) u below ε, u/|u|
/// beyond. ∂φ/∂u is symmetric and positive semidefinite.
pub fn regularized_direction(u: &Vector3<f64>, eps: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let speed = u.norm();
    if speed >= eps {
        let t = u / speed;
        (t, (Matrix3::identity() - t * t.transpose()) / speed)
    } else {
        let a = 2.0 / eps - speed / (eps * eps);
        let mut d = Matrix3::identity() * a;
        if speed > 0.0 {
            d -= u * u.transpose() / (speed * eps * eps);
        }
        (u * a, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor(friction: f64) -> FloorModel {
        let mut f = FloorModel::new(
            Vector3::new(0.0, 0.0, -0.01),
            Vector3::new(0.0, 0.3, 1.0),
            0.01,
            1.0,
            0.01,
            0.0,
        );
        f.friction = friction;
        f.slip_velocity = 1e-3;
        f
    }

    /// The load at body velocities (v, ω) of a node whose position moves as r⁰ + (h/2) L v,
    /// its inertial velocities L v, L ω.
    fn load_at(f: &FloorModel, v: &Vector3<f64>, w: &Vector3<f64>) -> NodeLoad {
        let l = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.5).into_inner();
        let half = 0.005;
        let r = Vector3::new(0.1, 0.0, -0.0022) + l * v * half;
        f.node_load(&r, &(l * v), &(l * w), &(l * half), &l, &l, 0.01)
            .expect("in reach")
    }

    #[test]
    fn the_derivatives_match_differences_sticking_and_sliding() {
        for (v, w) in [
            (
                Vector3::new(1e-4, -2e-4, 3e-5),
                Vector3::new(0.01, 0.02, -0.01),
            ),
            (
                Vector3::new(0.05, -0.02, 0.01),
                Vector3::new(0.3, -0.1, 0.2),
            ),
        ] {
            let f = floor(0.4);
            let load = load_at(&f, &v, &w);
            let h = 1e-8;
            for k in 0..3 {
                let e = Vector3::ith(k, h);
                for (c, (plus, minus)) in [
                    (load_at(&f, &(v + e), &w), load_at(&f, &(v - e), &w)),
                    (load_at(&f, &v, &(w + e)), load_at(&f, &v, &(w - e))),
                ]
                .into_iter()
                .enumerate()
                {
                    let fd_f = (plus.force - minus.force) / (2.0 * h);
                    let fd_m = (plus.moment - minus.moment) / (2.0 * h);
                    let scale = load.dforce[c].abs().max() + 1e-12;
                    assert!(
                        (fd_f - load.dforce[c].column(k)).amax() < 1e-5 * scale,
                        "force column {k} of block {c}: {fd_f} vs {}",
                        load.dforce[c].column(k)
                    );
                    assert!(
                        (fd_m - load.dmoment[c].column(k)).amax() < 1e-5 * scale,
                        "moment column {k} of block {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn sliding_friction_is_the_coulomb_limit_against_the_slip() {
        let f = floor(0.3);
        let v = Vector3::new(0.2, 0.1, 0.0);
        let load = load_at(&f, &v, &Vector3::zeros());
        let n = f.normal;
        let tangential = load.force - n * load.force.dot(&n);
        assert!((tangential.norm() - 0.3 * load.normal_force).abs() < 1e-12 * load.normal_force);
        let l = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.5).into_inner();
        let slip = l * v - n * (l * v).dot(&n);
        assert!(tangential.dot(&slip) < 0.0, "friction opposes the slip");
        // The moment is that of the force at the contact point, D/2 below the centerline.
        let c = n * (-0.5 * f.diameter_m);
        assert!((load.moment - c.cross(&tangential)).amax() < 1e-15);
        assert!(load.normal_force > 0.0 && load.gap_m < f.activation_m);
    }

    #[test]
    fn nodes_out_of_reach_feel_nothing() {
        let f = floor(0.5);
        let high = Vector3::new(0.0, 0.0, 0.05);
        let l = Matrix3::identity();
        let zero = Vector3::zeros();
        assert!(f.node_load(&high, &zero, &zero, &l, &l, &l, 0.01).is_none());
    }
}
