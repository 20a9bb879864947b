//! Node positions at the new level of a step as a linear function of its unknowns, for the
//! contact loads (docs/numerics.md §13): with each node's frame frozen at its prediction
//! L¹ ≈ exp(−ω̃⁰h) L⁰, r¹_i = r⁰_i + h(u⁰_i + γ(L¹ᵢᵀ v¹_i − u⁰_i)), u⁰ the inertial velocity
//! at the step start and γ the generalized-α weight of the new rate. With γ = ½ (the
//! trapezoid) a stiff contact is an undamped spring whose Nyquist mode the step cannot
//! damp; with the scheme's own γ = ½ + α_m − α_f the contact's fast modes are damped to ρ∞
//! like the rod's. Linear and local in the unknowns v¹.

use super::discretization::NODE_DOF;
use crate::geometry::exp_so3;
use nalgebra::{Matrix3, Vector3};

/// Rows before the first interval's (the fixed end's six boundary rows).
const FIRST_INTERVAL_ROW: usize = 6;
/// Offset of the angular-momentum rows (eq. 5) within an interval's 12 rows.
pub const ANGULAR_MOMENTUM_ROW: usize = 6;
/// Offset of the linear-momentum rows (eq. 6) within an interval's 12 rows.
pub const LINEAR_MOMENTUM_ROW: usize = 9;

/// The first row of each interval node `i` bounds, on a grid whose last node is `last`:
/// interval i − 1 (if i > 0) and interval i (if i < last). A contact load on the node is
/// shared by their momentum rows.
pub fn interval_rows(i: usize, last: usize) -> impl Iterator<Item = usize> {
    [i.wrapping_sub(1), i]
        .into_iter()
        .filter(move |&e| e < last)
        .map(|e| FIRST_INTERVAL_ROW + NODE_DOF * e)
}

/// Where each node starts a step, how fast, its predicted frame, and where the last
/// unknowns put it.
#[derive(Clone, Debug)]
pub struct NodePrediction {
    /// Node positions at the step start r⁰ (m), then any obstacles' nodes
    /// ([`NodePrediction::set_obstacles`]).
    pub start: Vec<Vector3<f64>>,
    /// Inertial node velocities at the step start u⁰ (m/s).
    pub start_velocity: Vec<Vector3<f64>>,
    /// Predicted `inertial_from_body` frames at the new level, L¹ᵀ.
    pub frames_t: Vec<Matrix3<f64>>,
    /// Node positions at the new level for the last unknowns (m), then any obstacles'.
    pub positions: Vec<Vector3<f64>>,
    /// Step length (s) of the last update.
    pub h: f64,
    /// The weight γ of the new velocity in the last update (–).
    pub gamma: f64,
}

impl NodePrediction {
    /// A prediction for `nodes` nodes at rest at the origin.
    pub fn new(nodes: usize) -> Self {
        NodePrediction {
            start: vec![Vector3::zeros(); nodes],
            start_velocity: vec![Vector3::zeros(); nodes],
            frames_t: vec![Matrix3::identity(); nodes],
            positions: vec![Vector3::zeros(); nodes],
            h: 0.0,
            gamma: 0.5,
        }
    }

    /// Takes the step start: `positions` (m), `body_from_inertial` `frames` and the body
    /// velocity of each node from `node` (m/s, with its angular velocity), for a step `h`
    /// (s). Returns the largest speed (m/s). The frames are not predicted yet.
    pub fn begin(
        &mut self,
        positions: &[Vector3<f64>],
        frames: &[Matrix3<f64>],
        node: &impl Fn(usize) -> (Vector3<f64>, Vector3<f64>),
        h: f64,
    ) -> f64 {
        self.h = h;
        let mut fastest = 0.0_f64;
        for i in 0..positions.len() {
            self.start[i] = positions[i];
            self.start_velocity[i] = frames[i].transpose() * node(i).0;
            fastest = fastest.max(self.start_velocity[i].norm_squared());
        }
        self.positions[..positions.len()].copy_from_slice(positions);
        fastest.sqrt()
    }

    /// Puts fixed `points` (m, the nodes of [`crate::contact::Obstacles`]) after the rod's
    /// nodes in [`NodePrediction::start`] and [`NodePrediction::positions`]: they do not
    /// move with the unknowns, and the step starts and ends with them there.
    pub fn set_obstacles(&mut self, points: &[Vector3<f64>]) {
        let rod = self.frames_t.len();
        for list in [&mut self.start, &mut self.positions] {
            list.truncate(rod);
            list.extend_from_slice(points);
        }
    }

    /// Predicts the frames at the new level from the step start's `frames` and angular
    /// velocities (through `node`, rad/s).
    pub fn predict_frames(
        &mut self,
        frames: &[Matrix3<f64>],
        node: &impl Fn(usize) -> (Vector3<f64>, Vector3<f64>),
    ) {
        for (i, (predicted, frame)) in self.frames_t.iter_mut().zip(frames).enumerate() {
            *predicted = (exp_so3(&(-node(i).1 * self.h)) * frame).transpose();
        }
    }

    /// ∂r¹/∂(L¹ᵀv¹) = γh (s) at the last update.
    pub fn position_rate(&self) -> f64 {
        self.gamma * self.h
    }

    /// Node positions at the new level of a step `h` (s) with weight `gamma` for the
    /// unknowns `x` (SI, 12 per node).
    pub fn update(&mut self, x: &[f64], h: f64, gamma: f64) {
        self.h = h;
        self.gamma = gamma;
        for (i, node) in x.chunks_exact(NODE_DOF).enumerate() {
            let v1 = self.frames_t[i] * Vector3::new(node[0], node[1], node[2]);
            let u0 = self.start_velocity[i];
            self.positions[i] = self.start[i] + (u0 + (v1 - u0) * gamma) * h;
        }
    }

    /// The motion of node `i` (m) for the Newton update `dx` (SI, 12 per node).
    pub fn moved(&self, dx: &[f64], i: usize) -> Vector3<f64> {
        if i >= self.frames_t.len() {
            // An obstacle's node.
            return Vector3::zeros();
        }
        let d = &dx[NODE_DOF * i..NODE_DOF * i + 3];
        self.frames_t[i] * Vector3::new(d[0], d[1], d[2]) * self.position_rate()
    }
}
