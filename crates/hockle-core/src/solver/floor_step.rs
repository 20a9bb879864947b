//! Floor contact inside the implicit step (docs/numerics.md §13.2): the floor's force and,
//! with friction, its moment on each node near the plane ([`crate::contact::floor`]) as
//! loads on the linear- and angular-momentum rows (eq. 5–6) of the two intervals the node
//! bounds, at positions predicted from the step's own velocities
//! ([`super::prediction::NodePrediction`]). Each node's load depends on its own v¹ and ω¹
//! only, so its Jacobian lies inside the box scheme's interval blocks and is added to them:
//! the block LU, the kept factors and the chord iterations see it as they see the drag.
//!
//! The clamps' bodies ([`crate::contact::clamp_body`]) are obstacles of the same kind: each
//! node meets the plane tangent to the nearer body, so they take the same step.

use super::discretization::{JacobianSink, NODE_DOF, Scales};
use super::prediction::{ANGULAR_MOMENTUM_ROW, LINEAR_MOMENTUM_ROW, NodePrediction, interval_rows};
use crate::contact::clamp_body::ClampBodies;
use crate::contact::floor::{FloorModel, NodeLoad};
use nalgebra::{Matrix3, Vector3};

/// The floor contact of one step: the model, the nodes' predicted motion and the loads at
/// the last residual.
#[derive(Clone, Debug)]
pub struct FloorStep {
    /// The floor (for clamp bodies: their barrier, whose plane each node sets).
    pub model: FloorModel,
    /// The clamps' bodies, if this step keeps the tube off them instead of a floor.
    bodies: Option<ClampBodies>,
    pred: NodePrediction,
    /// Each node's load at the last residual; `None` out of reach.
    loads: Vec<Option<NodeLoad>>,
    /// Whether any node may reach the floor during this step.
    in_reach: bool,
}

impl FloorStep {
    /// The floor `model` for a rod of `nodes` nodes.
    pub fn new(model: FloorModel, nodes: usize) -> Self {
        FloorStep {
            model,
            bodies: None,
            pred: NodePrediction::new(nodes),
            loads: vec![None; nodes],
            in_reach: false,
        }
    }

    /// The clamp `bodies` as the obstacles of a rod of `nodes` nodes.
    pub fn for_clamp_bodies(bodies: ClampBodies, nodes: usize) -> Self {
        FloorStep {
            bodies: Some(bodies),
            ..FloorStep::new(bodies.barrier, nodes)
        }
    }

    /// The clamp bodies, if these are the obstacles.
    pub fn clamp_bodies(&self) -> Option<&ClampBodies> {
        self.bodies.as_ref()
    }

    /// Puts the body of the clamp at `end` (0: s = 0, 1: s = L) at `point` (m), pointing
    /// `outward` (inertial); nothing without clamp bodies.
    pub fn place_clamp_body(&mut self, end: usize, point: &Vector3<f64>, outward: &Vector3<f64>) {
        if let Some(bodies) = self.bodies.as_mut() {
            bodies.place(end, point, outward);
        }
    }

    /// The barrier's plane for a node at `r` (m): the floor, or the plane tangent to the
    /// nearer clamp body.
    fn plane(&self, r: &Vector3<f64>) -> Option<FloorModel> {
        match &self.bodies {
            None => Some(self.model),
            Some(bodies) => bodies.tangent_plane(r),
        }
    }

    /// The surface gap (m) of a centerline point `r` (m) to the floor or the nearer body.
    fn gap(&self, r: &Vector3<f64>) -> f64 {
        match &self.bodies {
            None => self.model.gap(r),
            Some(bodies) => bodies.gap(r),
        }
    }

    /// Prepares a step of length `h` (s) from the rod's positions (m), `body_from_inertial`
    /// frames and the body velocities and angular velocities from `node` (m/s, rad/s): the
    /// step is a floor step only if a node is within ĝ + max(D, 8h max|u|) of the plane
    /// (two steps of motion); only then are the frames predicted. Allocates nothing.
    pub fn begin_step(
        &mut self,
        positions: &[Vector3<f64>],
        frames: &[Matrix3<f64>],
        node: impl Fn(usize) -> (Vector3<f64>, Vector3<f64>),
        h: f64,
    ) {
        let fastest = self.pred.begin(positions, frames, &node, h);
        let margin = (8.0 * h * fastest).max(self.model.diameter_m);
        let nearest = self.min_gap_at(positions);
        self.in_reach = nearest < self.model.activation_m + margin;
        self.loads.fill(None);
        if self.in_reach {
            self.pred.predict_frames(frames, &node);
        }
    }

    /// The smallest surface gap to the floor (m) of the node `positions` (m).
    pub fn min_gap_at(&self, positions: &[Vector3<f64>]) -> f64 {
        positions
            .iter()
            .map(|r| self.gap(r))
            .fold(f64::INFINITY, f64::min)
    }

    /// The floor's total normal force and total friction force magnitude on the rod at the
    /// last residual (N): each node's share of the line integral (half at the ends).
    pub fn totals(&self) -> (f64, f64) {
        let last = self.loads.len().saturating_sub(1);
        let mut normal = 0.0;
        let mut friction = 0.0;
        for (i, load) in self.loads.iter().enumerate() {
            if let Some(l) = load {
                let share = if i == 0 || i == last { 0.5 } else { 1.0 };
                let n = l.normal;
                normal += share * l.normal_force;
                friction += share * (l.force - n * l.force.dot(&n)).norm();
            }
        }
        (normal, friction)
    }

    /// Number of nodes within the floor's activation distance at the last residual.
    pub fn touching(&self) -> usize {
        self.loads.iter().filter(|l| l.is_some()).count()
    }

    /// Adds the floor loads at the unknowns `x` (SI) of a step `h` (s) with the scheme's
    /// weight `gamma` (the positions' update, [`NodePrediction::update`]) at the new level to
    /// the scaled residual `out` of a grid of spacing `ds` (m): −(F_a + F_b)/(2Δs) on the
    /// linear-momentum rows of every interval [a, b] and −(M_a + M_b)/(2Δs) on its
    /// angular-momentum rows, body components. Does nothing when no node is in reach.
    #[allow(clippy::too_many_arguments)]
    pub fn add_to_residual(
        &mut self,
        x: &[f64],
        out: &mut [f64],
        ds: f64,
        scales: &Scales,
        h: f64,
        gamma: f64,
    ) {
        if !self.in_reach {
            return;
        }
        self.pred.update(x, h, gamma);
        let rate = self.pred.position_rate();
        let weight = [
            1.0 / (2.0 * ds * scales.row[2]),
            1.0 / (2.0 * ds * scales.row[3]),
        ];
        let last = self.loads.len() - 1;
        for (i, node) in x.chunks_exact(NODE_DOF).enumerate() {
            let l_t = self.pred.frames_t[i];
            let v = Vector3::new(node[0], node[1], node[2]);
            let w = Vector3::new(node[3], node[4], node[5]);
            let r = &self.pred.positions[i];
            let load = self.plane(r).and_then(|plane| {
                plane.node_load(r, &(l_t * v), &(l_t * w), &(l_t * rate), &l_t, &l_t, ds)
            });
            self.loads[i] = load;
            let Some(load) = load else { continue };
            let moment = l_t.transpose() * load.moment * weight[0];
            let force = l_t.transpose() * load.force * weight[1];
            for row in interval_rows(i, last) {
                for k in 0..3 {
                    out[row + ANGULAR_MOMENTUM_ROW + k] -= moment[k];
                    out[row + LINEAR_MOMENTUM_ROW + k] -= force[k];
                }
            }
        }
    }

    /// Adds the derivatives of the floor loads of the last residual to the scaled Jacobian
    /// `jac` (entries in the interval blocks of the loaded nodes' v¹ and ω¹ columns).
    pub fn add_to_jacobian<M: JacobianSink>(&self, jac: &mut M, ds: f64, scales: &Scales) {
        if !self.in_reach {
            return;
        }
        let last = self.loads.len() - 1;
        for (i, load) in self.loads.iter().enumerate() {
            let Some(load) = load else { continue };
            let l = self.pred.frames_t[i].transpose();
            for (b, column_scale) in [scales.unknown[0], scales.unknown[1]]
                .into_iter()
                .enumerate()
            {
                let blocks = [
                    (
                        ANGULAR_MOMENTUM_ROW,
                        l * load.dmoment[b] / (2.0 * ds * scales.row[2]),
                    ),
                    (
                        LINEAR_MOMENTUM_ROW,
                        l * load.dforce[b] / (2.0 * ds * scales.row[3]),
                    ),
                ];
                for row in interval_rows(i, last) {
                    for (offset, d) in &blocks {
                        for r in 0..3 {
                            for c in 0..3 {
                                let value = d[(r, c)];
                                if value != 0.0 {
                                    jac.add(
                                        row + offset + r,
                                        NODE_DOF * i + 3 * b + c,
                                        -value * column_scale,
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// The largest fraction (≤ 1) of the Newton update `dx` (SI) that closes no node's
    /// gap to the floor, linearized, by more than 80 % of what is left of it: a line search
    /// started there never steps through the floor (as the self-contact's).
    pub fn max_step_fraction(&self, dx: &[f64]) -> f64 {
        if !self.in_reach {
            return 1.0;
        }
        let mut fraction = 1.0_f64;
        for (i, r) in self.pred.positions.iter().enumerate() {
            let Some(plane) = self.plane(r) else { continue };
            let gap = plane.gap(r);
            if gap <= 0.0 {
                continue;
            }
            let closing = -plane.normal.dot(&self.pred.moved(dx, i));
            if closing > 0.8 * gap {
                fraction = fraction.min(0.8 * gap / closing);
            }
        }
        fraction
    }
}
