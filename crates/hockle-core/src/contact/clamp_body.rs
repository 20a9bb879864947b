//! The clamps' bodies as obstacles to the tube (docs/numerics.md §13.4).
//!
//! A point clamp holds the rod's end but leaves the space beyond it open, so a strand can
//! pass across the line on which the clamp's holder (a bead, a wall, a jaw) sits. That
//! changes the link of the rod with its clamps without any crossing of the rod itself: the
//! writhe closes the centerline by rays along the clamp axis from each end (§8), and a
//! strand that passes across such a ray changes Tw + Wr by ±2. Each clamp is therefore given
//! a body: a half-infinite cylinder of radius r_b about the ray that leaves the clamp outward,
//! along the rod's end tangent away from the rod, starting a distance s₀ beyond the clamp
//! point and capped there by a half sphere. Every node then keeps the surface gap
//!
//! g_i = |r_i − c_i| − r_b − D/2,  c_i the point of the ray nearest r_i,
//!
//! open, through the floor's barrier ([`super::floor`]) on the plane tangent to the body at
//! c_i (frictionless). r_b = D/2: the body is as thick as the tube, so that clamps offset by
//! 1.5 D (as switching contact on sets them) pass each other with the barrier's reach between
//! a body and the other end. This barrier acts on nodes, so it holds a segment only where
//! Δs ≲ D, as on the resolved tubes of the contact presets: on a coarser grid a segment can
//! straddle the body with both nodes outside it. There the bodies join the self-contact
//! instead, on request (`[contact] coarse_clamp_bodies`): each body's axis is a fixed chain
//! of segments of the grid's spacing, a piece of tube of radius r_b = D/4
//! ([`ClampBodies::with_radius`]) that the rod's segments meet by their segment–segment
//! distance as they meet each other (`solver::contact_step::ContactStep::with_clamp_bodies`),
//! with its continuous check along each step's motion. s₀ = r_b + 1.5 D: the rod's own end node sits half
//! a tube diameter out of the barrier's reach, and a strand that crosses the axis between
//! the clamp point and the body comes within D of the rod's end, where the self-contact
//! stops it.

use super::distance::closest_points;
use super::floor::FloorModel;
use nalgebra::Vector3;

/// A ray (half-line) in the inertial frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts (m).
    pub origin: Vector3<f64>,
    /// Its unit direction (–).
    pub direction: Vector3<f64>,
}

impl Ray {
    /// The point of the ray nearest `r` (m).
    pub fn nearest(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let t = (r - self.origin).dot(&self.direction).max(0.0);
        self.origin + self.direction * t
    }
}

/// The bodies of the two clamps: their rays, radius and the barrier that keeps the tube off
/// them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClampBodies {
    /// The body's axis at the s = 0 clamp and at the s = L clamp.
    pub rays: [Ray; 2],
    /// Body radius r_b (m).
    pub radius_m: f64,
    /// Distance s₀ (m) from a clamp point to where its body starts along the ray.
    pub standoff_m: f64,
    /// The barrier, friction and tube diameter (its plane is set per node).
    pub barrier: FloorModel,
}

impl ClampBodies {
    /// Bodies of radius D/2 for a tube of diameter `diameter_m` (D, m) on a grid of spacing
    /// `ds_m` (m), with the barrier stiffness of a floor for a rod of bending stiffness
    /// `bending_stiffness` (N m²) ([`FloorModel::new`] without weight). The rays are set by
    /// [`ClampBodies::place`].
    pub fn new(diameter_m: f64, bending_stiffness: f64, ds_m: f64) -> Self {
        let radius_m = 0.5 * diameter_m;
        let barrier = FloorModel::new(
            Vector3::zeros(),
            Vector3::z(),
            diameter_m,
            bending_stiffness,
            ds_m,
            0.0,
        );
        let ray = Ray {
            origin: Vector3::zeros(),
            direction: Vector3::z(),
        };
        ClampBodies {
            rays: [ray; 2],
            radius_m,
            standoff_m: radius_m + 1.5 * diameter_m,
            barrier,
        }
    }

    /// Whether on a grid of spacing `ds_m` (m) each node can keep off the bodies through its
    /// own barrier (Δs ≤ D); on a coarser grid a segment can straddle a body with both nodes
    /// outside it, and the bodies must be segments of the self-contact instead.
    pub fn held_on_nodes(&self, ds_m: f64) -> bool {
        ds_m <= self.barrier.diameter_m * (1.0 + 1e-9)
    }

    /// The same bodies with radius `radius_m` (m), starting `radius_m` + 1.5 D beyond their
    /// clamps.
    pub fn with_radius(self, radius_m: f64) -> Self {
        ClampBodies {
            radius_m,
            standoff_m: radius_m + 1.5 * self.barrier.diameter_m,
            ..self
        }
    }

    /// Puts the body of the clamp at `end` (0: s = 0, 1: s = L) at the clamp `point` (m),
    /// pointing `outward` (away from the rod, normalized here).
    pub fn place(&mut self, end: usize, point: &Vector3<f64>, outward: &Vector3<f64>) {
        let direction = outward.normalize();
        self.rays[end] = Ray {
            origin: point + direction * self.standoff_m,
            direction,
        };
    }

    /// The surface gap (m) of a centerline point `r` to the nearer body, and that body's
    /// nearest axis point.
    fn nearest(&self, r: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let reach = self.radius_m + 0.5 * self.barrier.diameter_m;
        self.rays
            .iter()
            .map(|ray| {
                let c = ray.nearest(r);
                ((r - c).norm() - reach, c)
            })
            .fold((f64::INFINITY, Vector3::zeros()), |a, b| {
                if b.0 < a.0 { b } else { a }
            })
    }

    /// The surface gap (m) of a centerline point `r` to the nearer body.
    pub fn gap(&self, r: &Vector3<f64>) -> f64 {
        self.nearest(r).0
    }

    /// Whether the straight path of a centerline point from `from` to `to` (m) passes
    /// through a body: within r_b = D/2 of its axis, where the tube would already be half
    /// inside it, as [`super::sweep`] counts a crossing of two pieces of the tube. The ray is
    /// followed for `reach_m` (m) from its origin: take more than any node can be from the
    /// clamps.
    pub fn path_crosses(&self, from: &Vector3<f64>, to: &Vector3<f64>, reach_m: f64) -> bool {
        self.rays.iter().any(|ray| {
            let far = ray.origin + ray.direction * reach_m;
            closest_points(from, to, &ray.origin, &far).distance_m < self.radius_m
        })
    }

    /// The barrier on the plane tangent to the nearer body where the tube at `r` faces it,
    /// its normal toward `r`; `None` when `r` lies on a body's axis (no direction to push).
    pub fn tangent_plane(&self, r: &Vector3<f64>) -> Option<FloorModel> {
        let (_, c) = self.nearest(r);
        let away = r - c;
        let distance = away.norm();
        if distance == 0.0 {
            return None;
        }
        let normal = away / distance;
        Some(FloorModel {
            point: c + normal * self.radius_m,
            normal,
            ..self.barrier
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bodies() -> ClampBodies {
        let mut b = ClampBodies::new(0.02, 1.0, 0.005);
        assert_eq!(b.radius_m, 0.01);
        b.place(0, &Vector3::zeros(), &Vector3::new(0.0, 0.0, -2.0));
        b.place(1, &Vector3::new(0.03, 0.0, 0.0), &Vector3::z());
        b
    }

    /// The gap is measured from the body's surface, on the side of the nearer body, and the
    /// tangent plane's gap is the same.
    #[test]
    fn the_gap_is_the_distance_to_the_nearer_body_surface() {
        let b = bodies();
        assert!((b.standoff_m - 0.04).abs() < 1e-15);
        // Beside the moving clamp's body, 0.05 m from its axis at 0.2 m out.
        let r = Vector3::new(0.08, 0.0, 0.2);
        assert!((b.gap(&r) - (0.05 - 0.01 - 0.01)).abs() < 1e-15);
        let plane = b.tangent_plane(&r).expect("off the axis");
        assert!((plane.gap(&r) - b.gap(&r)).abs() < 1e-15);
        assert!((plane.normal - Vector3::x()).norm() < 1e-15);
        assert_eq!(plane.friction, 0.0);
        // Before the cap of the fixed clamp's body, on its axis: the distance to its origin.
        let r = Vector3::new(0.0, 0.0, -0.01);
        assert!((b.gap(&r) - (0.03 - 0.02)).abs() < 1e-15);
    }

    /// A point that jumps across a body in one step crosses it; one that passes beside it,
    /// or only grazes its barrier, does not.
    #[test]
    fn a_path_across_a_body_crosses_it() {
        let b = bodies();
        // Across the moving clamp's body, 0.2 m out, from one side to the other.
        let (from, to) = (Vector3::new(0.06, 0.0, 0.2), Vector3::new(0.0, 0.0, 0.2));
        assert!(b.path_crosses(&from, &to, 10.0));
        // Beside it, 0.015 m from its axis at the closest: in the barrier, not through.
        let (from, to) = (
            Vector3::new(0.045, -0.05, 0.2),
            Vector3::new(0.045, 0.05, 0.2),
        );
        assert!(!b.path_crosses(&from, &to, 10.0));
        // Before the start of the fixed clamp's body (its origin 0.04 m below the clamp).
        let (from, to) = (
            Vector3::new(-0.05, 0.0, -0.005),
            Vector3::new(0.05, 0.0, -0.005),
        );
        assert!(!b.path_crosses(&from, &to, 10.0));
    }

    /// The rod's own end at its clamp is half a tube diameter out of the barrier's reach.
    #[test]
    fn a_clamped_end_is_out_of_reach_of_its_body() {
        let b = bodies();
        let end = Vector3::new(0.03, 0.0, 0.0);
        assert!(b.gap(&end) >= b.barrier.activation_m + 0.5 * b.barrier.diameter_m - 1e-15);
        // A point on the rod's side of the clamp, a little into the rod.
        let inside = Vector3::new(0.03, 0.0, -0.004);
        assert!(b.gap(&inside) > b.barrier.activation_m);
    }
}
