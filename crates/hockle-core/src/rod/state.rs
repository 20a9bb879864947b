//! The discrete rod state: Y = {v, ω, κ, f} at every node, body-frame components (eq. 10).

use nalgebra::Vector3;

/// The unknowns at one node, body-frame components.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeState {
    /// Centerline velocity v (m/s).
    pub v: Vector3<f64>,
    /// Angular velocity ω (rad/s).
    pub w: Vector3<f64>,
    /// Curvature and twist κ (1/m).
    pub k: Vector3<f64>,
    /// Internal force f (N).
    pub f: Vector3<f64>,
}

impl NodeState {
    /// The 12 unknowns in the order (v, ω, κ, f).
    pub fn to_array(&self) -> [f64; 12] {
        let mut a = [0.0; 12];
        a[0..3].copy_from_slice(self.v.as_slice());
        a[3..6].copy_from_slice(self.w.as_slice());
        a[6..9].copy_from_slice(self.k.as_slice());
        a[9..12].copy_from_slice(self.f.as_slice());
        a
    }

    /// Builds a node from 12 unknowns in the order (v, ω, κ, f).
    pub fn from_slice(a: &[f64]) -> Self {
        NodeState {
            v: Vector3::new(a[0], a[1], a[2]),
            w: Vector3::new(a[3], a[4], a[5]),
            k: Vector3::new(a[6], a[7], a[8]),
            f: Vector3::new(a[9], a[10], a[11]),
        }
    }
}

/// The whole rod at one time level: N + 1 nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct RodState {
    /// Node values at the time level.
    pub nodes: Vec<NodeState>,
}

impl RodState {
    /// A straight rod at rest carrying `twist_per_length` (rad/m) of uniform twist.
    pub fn straight(intervals: usize, twist_per_length: f64) -> Self {
        let node = NodeState {
            k: Vector3::new(0.0, 0.0, twist_per_length),
            ..NodeState::default()
        };
        RodState {
            nodes: vec![node; intervals + 1],
        }
    }

    /// True if every number in the state is finite.
    pub fn is_finite(&self) -> bool {
        self.nodes
            .iter()
            .all(|n| n.to_array().iter().all(|x| x.is_finite()))
    }
}
