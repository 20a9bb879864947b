//! An immutable picture of the rod at one instant, published by the simulation to the
//! renderer and the UI. Plain arrays, inertial frame, SI units; no solver or GPU types.

pub use crate::observe::Observables;

/// Position and orientation of a clamp (or any cross-section).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position in the inertial frame (m).
    pub position: [f64; 3],
    /// The body axes a1, a2, a3 as inertial unit vectors (rows of the paper's L).
    pub axes: [[f64; 3]; 3],
}

/// Whether the end shortening is increasing, decreasing or held.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SweepDirection {
    /// d increasing.
    #[default]
    Up,
    /// d decreasing.
    Down,
    /// d held at its target.
    Hold,
}

/// The rod at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct RodSnapshot {
    /// Observables at this instant.
    pub observables: Observables,
    /// Rod length L (m).
    pub length_m: f64,
    /// Rod diameter D (m).
    pub diameter_m: f64,
    /// Centerline positions R(s_i), inertial (m), N + 1 nodes from the fixed clamp.
    pub centerline: Vec<[f64; 3]>,
    /// Material frame at each node: [a1, a2, a3] as inertial unit vectors.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// Curvature and twist κ at each node, body components (1/m).
    pub curvature: Vec<[f64; 3]>,
    /// Internal force f at each node, body components (N); `f[2]` is the tension f3.
    pub internal_force: Vec<[f64; 3]>,
    /// Strain energy density S_e at each node (J/m).
    pub energy_density: Vec<f64>,
    /// The fixed clamp at s = 0.
    pub fixed_clamp: Pose,
    /// The moving (translating, twisting) clamp at s = L.
    pub moving_clamp: Pose,
    /// Direction of the end-shortening sweep at this instant.
    pub direction: SweepDirection,
    /// Self-contact: the smallest surface gap of the tube among the pairs in reach (m;
    /// infinite when no pair is in reach); `None` with contact off.
    pub contact_min_gap_m: Option<f64>,
    /// Self-contact: one point per active contact pair, the midpoint of the two closest
    /// centerline points, inertial (m); empty with contact off or no contact.
    pub contact_points: Vec<[f64; 3]>,
    /// The clamps' bodies ([`crate::contact::clamp_body`]): their radius and how far beyond
    /// each clamp point they start along its outward axis (−a3 at s = 0, +a3 at s = L), in
    /// m; `None` where the clamps have none.
    pub clamp_bodies_m: Option<[f64; 2]>,
    /// With self-contact off: how often the rod has passed through itself since the start,
    /// and where first ([`crate::contact::crossings`]).
    pub self_crossings: crate::contact::crossings::SelfCrossings,
}

impl RodSnapshot {
    /// The strain energy of the drawn rod (J): `energy_density` integrated over the arc length
    /// by the trapezoidal rule on the uniform grid of `length_m`; `None` with fewer than two
    /// nodes.
    pub fn integrated_energy_j(&self) -> Option<f64> {
        let n = self.energy_density.len();
        if n < 2 {
            return None;
        }
        let ds = self.length_m / (n - 1) as f64;
        Some(crate::observe::trapezoid(
            self.energy_density.iter().copied(),
            ds,
        ))
    }
}
