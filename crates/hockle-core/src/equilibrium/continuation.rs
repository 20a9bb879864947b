//! Pseudo-arclength continuation (Keller) of the multiple-shooting equations G(X) = 0 of
//! [`System`], X = (x, d, joint poses): G plus τᵀ(X − X_pred) = 0 along the tangent τ, so
//! folds in d pass without special care. For an axisymmetric rod every non-straight
//! equilibrium comes in a circle of copies turned about the clamp axis; a phase condition
//! ξᵀ(X − X_pred) = 0, with ξ the generator of that rotation, picks one, and the (then
//! consistent, overdetermined) system is solved by least squares.
//!
//! After each step the number of unstable directions (conjugate points) and the direction of
//! d are compared with the previous point: a change of the index with a turn in d is a fold,
//! a change without one, or a turn in d without a change of index (a pitchfork met along
//! its bifurcating branch), is a bifurcation. Either is located by bisection on the step,
//! and at a bifurcation the second null vector of the Jacobian gives the direction of the
//! other branch.

use super::segments::{Shape, System};
use super::shooting::ShapeNode;
use super::{BranchPoint, SpecialKind};
use crate::observe::{Quadrature, writhe_change};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Largest condition number of the corrector's linear system a branch is followed to.
const MAX_CONDITION: f64 = 1e10;

/// A point in the continuation space: x (scaled M0, F), d, then the joints' poses
/// ([`System`]).
pub type Unknowns = DVector<f64>;

/// Settings of the continuation.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuationOptions {
    /// RK4 steps along the rod (the static discretization; error O(h⁴)).
    pub steps: usize,
    /// First arclength step in the scaled unknowns (T, P and d are all of order one).
    pub initial_step: f64,
    /// Largest arclength step.
    pub max_step: f64,
    /// Largest change of d between neighbouring points (sets how finely branches are
    /// sampled in d).
    pub d_resolution: f64,
    /// Largest change of P between neighbouring points.
    pub p_resolution: f64,
    /// Smallest arclength step before a branch is given up.
    pub min_step: f64,
    /// Branches end when d leaves [0, d_max].
    pub d_max: f64,
    /// Branches end when |P| exceeds this.
    pub max_abs_tension: f64,
    /// Most points per branch.
    pub max_points: usize,
    /// Number of buckling modes of the straight rod to start branches from.
    pub modes: usize,
    /// Most branches in all (the primary ones plus those switched to at bifurcations).
    pub max_branches: usize,
    /// Newton tolerance on the end-pose mismatch (fraction of L and radians).
    pub newton_tol: f64,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            steps: 400,
            initial_step: 0.01,
            max_step: 0.06,
            d_resolution: 0.01,
            p_resolution: 0.05,
            min_step: 1e-4,
            d_max: 1.98,
            max_abs_tension: 12.0,
            max_points: 1500,
            modes: 2,
            max_branches: 5,
            newton_tol: 1e-9,
        }
    }
}

impl ContinuationOptions {
    /// Coarser settings for quick previews and CI (≈ 4× fewer points, half the RK4 steps).
    pub fn reduced() -> Self {
        ContinuationOptions {
            steps: 200,
            initial_step: 0.02,
            d_resolution: 0.04,
            p_resolution: 0.2,
            ..ContinuationOptions::default()
        }
    }
}

/// Why a corrector failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum CorrectorFailure {
    Diverged,
    NotConverged,
}

/// A converged point with what the next steps need.
#[derive(Clone, Debug)]
pub(crate) struct Solved {
    pub x: Unknowns,
    /// The charts of the joints' frames `x` is expressed in.
    pub chart: Vec<Matrix3<f64>>,
    pub tangent: Unknowns,
    pub point: BranchPoint,
    pub nodes: Vec<ShapeNode>,
    pub planar: bool,
}

/// A special point with the data to start the other branch there.
#[derive(Clone, Debug)]
pub(crate) struct Located {
    pub kind: SpecialKind,
    pub at: Solved,
    /// Null direction of the other branch (bifurcations only).
    pub other: Option<Unknowns>,
}

/// How a traced branch ended.
#[derive(Clone, Debug, PartialEq)]
pub enum BranchEnd {
    /// d left [0, d_max].
    DOutOfRange,
    /// |P| exceeded the limit.
    TensionLimit,
    /// The point limit was reached.
    PointLimit,
    /// The branch closed on itself.
    Closed,
    /// The corrector's linear system became too ill-conditioned to solve reliably (condition
    /// number above `MAX_CONDITION` (1e10); it grows with the ends' curvature toward d = 2).
    IllConditioned {
        /// End shortening there.
        d: f64,
    },
    /// The branch ran into the branch it bifurcated from (a pitchfork met along its
    /// bifurcating branch: beyond it lies the mirror image of the same branch).
    MetParent {
        /// End shortening there.
        d: f64,
    },
    /// The step fell below the minimum (the corrector kept failing here).
    StepTooSmall {
        /// End shortening where it stopped.
        d: f64,
    },
}

/// One traced piece: its points, the special points on it and how it ended.
#[derive(Clone, Debug)]
pub(crate) struct Traced {
    pub points: Vec<Solved>,
    pub special: Vec<Located>,
    pub end: BranchEnd,
}

/// The continuation machinery for one rod and one end clamp.
pub(crate) struct Tracer<'a> {
    pub system: System<'a>,
    pub opts: &'a ContinuationOptions,
}

/// The unit vector along d.
pub(crate) fn along_d(n: usize) -> Unknowns {
    let mut e = Unknowns::zeros(n);
    e[6] = 1.0;
    e
}

impl Tracer<'_> {
    /// The Jacobian ∂G/∂X and the residual G at `x`.
    fn linearize(&self, x: &Unknowns, chart: &[Matrix3<f64>]) -> (DMatrix<f64>, DVector<f64>) {
        let (g, j) = self.system.evaluate(x, chart, true);
        (j.unwrap_or_else(|| DMatrix::zeros(g.len(), x.len())), g)
    }

    /// Newton (Gauss–Newton where the phase row makes it overdetermined) from `pred` on
    /// G = 0, τᵀ(X − pred) = 0 (and the phase condition); returns the point, the Jacobian
    /// ∂G/∂X last formed (at the point, or one update of below 1e-10 before it), the
    /// iterations it took and the condition number of the last linear system.
    pub fn correct(
        &self,
        pred: &Unknowns,
        chart: &[Matrix3<f64>],
        tangent: &Unknowns,
    ) -> Result<Corrected, CorrectorFailure> {
        let phase = self.system.phase(pred, chart);
        let mut x = pred.clone();
        let mut cond = 1.0;
        for it in 0..12 {
            let (j, g) = self.linearize(&x, chart);
            let m = g.len();
            let a = bordered(&j, &[Some(tangent), phase.as_ref()]);
            let mut b = DVector::zeros(a.nrows());
            b.rows_mut(0, m).copy_from(&g);
            b[m] = tangent.dot(&(&x - pred));
            if let Some(p) = &phase {
                b[m + 1] = p.dot(&(&x - pred));
            }
            if b.amax() < self.opts.newton_tol {
                return Ok(Corrected {
                    x,
                    jacobian: j,
                    iterations: it,
                    condition: cond,
                });
            }
            let svd = a.svd(true, true);
            let eps = 1e-13 * svd.singular_values.max();
            cond = svd.singular_values.max() / svd.singular_values.min().max(1e-300);
            let Ok(dx) = svd.solve(&b, eps) else {
                return Err(CorrectorFailure::Diverged);
            };
            if !dx.iter().all(|v| v.is_finite()) || dx.norm() > 0.5 {
                return Err(CorrectorFailure::Diverged);
            }
            x -= &dx;
            // Least squares stalls at the rounding floor of the overdetermined system.
            if dx.norm() < 1e-10 && b.amax() < 1e2 * self.opts.newton_tol {
                return Ok(Corrected {
                    x,
                    jacobian: j,
                    iterations: it + 1,
                    condition: cond,
                });
            }
        }
        Err(CorrectorFailure::NotConverged)
    }

    /// Unit tangent at a converged `x` with Jacobian `j`, oriented along `prev`.
    pub fn tangent(
        &self,
        x: &Unknowns,
        chart: &[Matrix3<f64>],
        j: &DMatrix<f64>,
        prev: &Unknowns,
    ) -> Unknowns {
        let phase = self.system.phase(x, chart);
        let a = bordered(j, &[Some(prev), phase.as_ref()]);
        let mut b = DVector::zeros(a.nrows());
        b[j.nrows()] = 1.0;
        let svd = a.svd(true, true);
        let eps = 1e-13 * svd.singular_values.max();
        let t = svd.solve(&b, eps).unwrap_or_else(|_| prev.clone());
        let norm = t.norm();
        if norm > 0.0 && norm.is_finite() {
            let t = t / norm;
            if t.dot(prev) < 0.0 { -t } else { t }
        } else {
            prev.clone()
        }
    }

    /// The branch tangent and the other branch's direction at a bifurcation `x`: the two
    /// smallest right singular vectors of the Jacobian with the phase row span its null
    /// space; `reference` (the tangent at a regular point before it) projected onto that
    /// plane is the branch tangent, and the unit vector of the plane orthogonal to it is
    /// the other branch's direction (oriented toward growing d). `None` when `reference`
    /// lies mostly outside the plane.
    ///
    /// The tangent computed at the bifurcation itself cannot serve: there the bordered
    /// system of [`Tracer::tangent`] is singular, and a point located to 1e-9 in arclength
    /// gets a tangent that is any mix of the two null directions (at the R = 0
    /// bifurcation it was mostly the out-of-plane one, so both directions of the "other"
    /// branch led back onto the planar branch).
    pub fn null_pair(
        &self,
        x: &Unknowns,
        chart: &[Matrix3<f64>],
        reference: &Unknowns,
    ) -> Option<(Unknowns, Unknowns)> {
        let (j, _) = self.linearize(x, chart);
        let phase = self.system.phase(x, chart);
        let mut a = bordered(&j, &[phase.as_ref()]);
        // Square it up with zero rows, so that V holds the whole null space.
        let n = a.ncols();
        if a.nrows() < n {
            a = a.resize_vertically(n, 0.0);
        }
        let svd = a.svd(false, true);
        let vt = svd.v_t?;
        let sv = &svd.singular_values;
        let mut order: Vec<usize> = (0..sv.len()).collect();
        order.sort_by(|&i, &k| sv[i].total_cmp(&sv[k]));
        let (v1, v2) = (vt.row(order[0]).transpose(), vt.row(order[1]).transpose());
        let (c1, c2) = (v1.dot(reference), v2.dot(reference));
        let c = c1.hypot(c2);
        if c < 0.3 * reference.norm() {
            return None;
        }
        let tangent = (&v1 * c1 + &v2 * c2) / c;
        let other = (&v2 * c1 - &v1 * c2) / c;
        // Oriented toward growing d, so that a branch switched to runs the same way every
        // time (at a pitchfork d is stationary along it and either sign will do).
        let other = if other[6] < 0.0 { -other } else { other };
        Some((tangent, other))
    }

    /// Full measurement of a converged point.
    /// Moves the charts onto `x` first.
    pub fn measure(
        &self,
        x: &Unknowns,
        chart: &[Matrix3<f64>],
        tangent: Unknowns,
        wr: f64,
    ) -> Solved {
        let mut x = x.clone();
        let mut chart = chart.to_vec();
        self.system.anchor(&mut x, &mut chart);
        let shape = self.system.shape(&x, &chart);
        let length = self.system.rod.length_m;
        let point = point_of(&shape, &x, wr, length);
        let planar = is_planar(&shape.nodes, length);
        Solved {
            x,
            chart,
            tangent,
            point,
            nodes: shape.nodes,
            planar,
        }
    }

    /// Writhe of `b` continued from `a` by Fuller's formula.
    pub fn writhe_from(&self, a: &Solved, b_nodes: &[ShapeNode]) -> f64 {
        let t0: Vec<_> = a.nodes.iter().map(ShapeNode::tangent).collect();
        let d0: Vec<_> = a.nodes.iter().map(ShapeNode::tangent_derivative).collect();
        let t1: Vec<_> = b_nodes.iter().map(ShapeNode::tangent).collect();
        let d1: Vec<_> = b_nodes.iter().map(ShapeNode::tangent_derivative).collect();
        let h = self.system.rod.length_m / self.system.rod.steps as f64;
        a.point.wr + writhe_change(&t0, &d0, &t1, &d1, h, Quadrature::Trapezoid)
    }

    /// Solves from `a` a step `h` along `dir` (the arclength row), measures the point and
    /// continues the writhe; returns it with the corrector's iterations and condition.
    pub fn step_along(
        &self,
        a: &Solved,
        dir: &Unknowns,
        h: f64,
    ) -> Result<(Solved, usize, f64), CorrectorFailure> {
        let pred = &a.x + dir * h;
        let c = self.correct(&pred, &a.chart, dir)?;
        let tangent = self.tangent(&c.x, &a.chart, &c.jacobian, dir);
        let mut s = self.measure(&c.x, &a.chart, tangent, 0.0);
        s.point.wr = self.writhe_from(a, &s.nodes);
        Ok((s, c.iterations, c.condition))
    }

    /// [`Tracer::step_along`] `a`'s own tangent.
    fn step_from(&self, a: &Solved, h: f64) -> Result<(Solved, usize, f64), CorrectorFailure> {
        self.step_along(a, &a.tangent, h)
    }

    /// Traces a branch from `start` (converged, with its tangent) until an end condition.
    /// `on_point` sees every point (with its shape) as it is accepted; only the last
    /// point's shape is kept afterwards.
    pub fn trace(&self, start: Solved, on_point: &mut dyn FnMut(&Solved)) -> Traced {
        let o = self.opts;
        on_point(&start);
        let mut points = vec![start];
        let mut special = Vec::new();
        let mut h = o.initial_step;
        let end = loop {
            let a = points.last().expect("a branch has its start");
            if points.len() >= o.max_points {
                break BranchEnd::PointLimit;
            }
            // Sample the branch finely enough in d and P.
            let resolution = (o.d_resolution / a.tangent[6].abs().max(1e-12))
                .min(o.p_resolution / a.tangent[5].abs().max(1e-12));
            let mut step = h.min(resolution);
            // Step over d = 1, where the static problem is singular unless the loop is a
            // circle: land 0.012 beyond it.
            let (d_a, td) = (a.x[6], a.tangent[6]);
            let d_pred = d_a + td * step;
            if td.abs() > 0.05 && (d_a - 1.0).abs() > 0.012 && (d_pred - 1.0).abs() < 0.012 {
                step = (1.0 + 0.012 * td.signum() - d_a) / td;
            }
            match self.step_from(a, step) {
                Ok((b, iters, cond)) => {
                    if iters <= 3 {
                        h = (h * 1.4).min(o.max_step);
                    } else if iters >= 6 {
                        h *= 0.6;
                    }
                    let mut met = None;
                    if let Some(found) = self.detect(a, &b, step) {
                        let duplicate = special.iter().any(|l: &Located| {
                            (l.at.point.d - found.at.point.d).abs() < 1e-6
                                && (l.at.point.p - found.at.point.p).abs() < 1e-6
                        });
                        if found.kind == SpecialKind::Bifurcation
                            && found.at.point.unstable_modes == a.point.unstable_modes
                            && b.point.unstable_modes == a.point.unstable_modes
                        {
                            met = Some(found.at.point.d);
                        }
                        if !duplicate {
                            special.push(found);
                        }
                    }
                    if let Some(d) = met {
                        on_point(&b);
                        points.push(b);
                        break BranchEnd::MetParent { d };
                    }
                    let (d, p) = (b.point.d, b.point.p);
                    if cond > MAX_CONDITION {
                        on_point(&b);
                        points.push(b);
                        break BranchEnd::IllConditioned { d };
                    }
                    let closed = points.len() > 10
                        && (b.x.rows(0, 7) - points[0].x.rows(0, 7)).norm() < 0.5 * step;
                    on_point(&b);
                    if let Some(last) = points.last_mut() {
                        last.nodes = Vec::new();
                    }
                    points.push(b);
                    if !(0.0..=o.d_max).contains(&d) {
                        break BranchEnd::DOutOfRange;
                    }
                    if p.abs() > o.max_abs_tension {
                        break BranchEnd::TensionLimit;
                    }
                    if closed {
                        break BranchEnd::Closed;
                    }
                }
                Err(_) => {
                    h = step * 0.5;
                    if h < o.min_step {
                        break BranchEnd::StepTooSmall { d: a.x[6] };
                    }
                }
            }
        };
        Traced {
            points,
            special,
            end,
        }
    }

    /// Compares consecutive points `a` → `b` (a step `h` apart) and locates a fold or a
    /// bifurcation between them.
    fn detect(&self, a: &Solved, b: &Solved, h: f64) -> Option<Located> {
        // Near d = 1 the index changes through the singular figure-eight, not a bifurcation.
        if (a.x[6] - 1.0).abs() < 0.03 || (b.x[6] - 1.0).abs() < 0.03 {
            return None;
        }
        let key = |s: &Solved| (s.point.unstable_modes, s.tangent[6] > 0.0);
        let (ka, kb) = (key(a), key(b));
        if ka == kb {
            return None;
        }
        let kind = if ka.0 != kb.0 && ka.1 != kb.1 {
            SpecialKind::Fold
        } else {
            SpecialKind::Bifurcation
        };
        // Which side of the special point a point is on, judged by what changes there:
        // next to a bifurcation the computed tangent (and so its sign in d) is unreliable,
        // so an index change is bisected on the index alone.
        let side = |s: &Solved| {
            let k = key(s);
            match (ka.0 != kb.0, ka.1 != kb.1) {
                (true, false) => k.0 == ka.0,
                (false, true) => k.1 == ka.1,
                _ => k == ka,
            }
        };
        // Bisection on the arclength from a: the last point on a's side.
        let (mut lo, mut hi) = (0.0, h);
        let mut at = a.clone();
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            match self.step_from(a, mid) {
                Ok((m, _, _)) => {
                    if side(&m) {
                        lo = mid;
                        at = m;
                    } else {
                        hi = mid;
                    }
                }
                Err(_) => break,
            }
            if hi - lo < 1e-9 {
                break;
            }
        }
        // A turn bisected on the tangent alone ends within 1e-9 of a singular point, where
        // the count's last conjugate point sits on s = L and rounding puts it on either
        // side: the point takes the index of the branch leading to it (as the straight rod
        // at its buckling load does).
        at.point.unstable_modes = a.point.unstable_modes;
        let other = match kind {
            SpecialKind::Bifurcation => {
                self.null_pair(&at.x, &at.chart, &a.tangent)
                    .map(|(tangent, other)| {
                        // The branch's own tangent there, oriented as a's.
                        at.tangent = if tangent.dot(&a.tangent) < 0.0 {
                            -tangent
                        } else {
                            tangent
                        };
                        other
                    })
            }
            SpecialKind::Fold => None,
        };
        Some(Located { kind, at, other })
    }
}

/// A converged corrector: the point, the Jacobian there, iterations, condition number.
pub(crate) struct Corrected {
    pub x: Unknowns,
    pub jacobian: DMatrix<f64>,
    pub iterations: usize,
    pub condition: f64,
}

/// `j` with the given rows appended below it (`None` entries skipped).
fn bordered(j: &DMatrix<f64>, rows: &[Option<&Unknowns>]) -> DMatrix<f64> {
    let (m, n) = j.shape();
    let extra: Vec<&Unknowns> = rows.iter().flatten().copied().collect();
    let mut a = DMatrix::zeros(m + extra.len(), n);
    a.view_mut((0, 0), (m, n)).copy_from(j);
    for (k, r) in extra.iter().enumerate() {
        a.row_mut(m + k).copy_from(&r.transpose());
    }
    a
}

/// The normalized observables of a shape at unknowns `x`.
pub(crate) fn point_of(shot: &Shape, x: &Unknowns, wr: f64, length_m: f64) -> BranchPoint {
    BranchPoint {
        d: x[6],
        p: x[5],
        t: x[2],
        u: shot.bending_energy + shot.torsion_energy,
        u_b: shot.bending_energy,
        u_t: shot.torsion_energy,
        phi: loop_angle(&shot.nodes, length_m),
        tw: shot.twist_turns,
        wr,
        unstable_modes: shot.conjugate_points,
    }
}

/// Loop angle φ (eq. 22) of a shape: the angle between the clamp axis e3 and the tangent at
/// the point farthest from it, located between nodes by a parabola through the distances.
pub fn loop_angle(nodes: &[ShapeNode], length_m: f64) -> f64 {
    if nodes.len() < 3 {
        return 0.0;
    }
    let z = Vector3::z();
    let dist: Vec<f64> = nodes.iter().map(|n| z.cross(&n.position).norm()).collect();
    let k = (1..nodes.len() - 1)
        .max_by(|&i, &j| dist[i].total_cmp(&dist[j]))
        .unwrap_or(1);
    if dist[k] < 1e-9 * length_m {
        return 0.0;
    }
    let (dm, d0, dp) = (dist[k - 1], dist[k], dist[k + 1]);
    let curv = dm - 2.0 * d0 + dp;
    let u = if curv < 0.0 {
        (0.5 * (dm - dp) / curv).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (t0, t1) = if u >= 0.0 {
        (nodes[k].tangent(), nodes[k + 1].tangent())
    } else {
        (nodes[k].tangent(), nodes[k - 1].tangent())
    };
    let t = t0 + (t1 - t0) * u.abs();
    (z.dot(&t) / t.norm()).clamp(-1.0, 1.0).acos()
}

/// True when the centerline lies in one plane through the clamp axis (to 1e-6 L).
pub(crate) fn is_planar(nodes: &[ShapeNode], length_m: f64) -> bool {
    let lateral = |n: &ShapeNode| (n.position.x, n.position.y);
    let Some(far) = nodes
        .iter()
        .map(lateral)
        .max_by(|a, b| (a.0.hypot(a.1)).total_cmp(&b.0.hypot(b.1)))
    else {
        return true;
    };
    let norm = far.0.hypot(far.1);
    if norm < 1e-9 * length_m {
        return true;
    }
    let (ux, uy) = (far.0 / norm, far.1 / norm);
    nodes.iter().all(|n| {
        let (x, y) = lateral(n);
        (ux * y - uy * x).abs() < 1e-6 * length_m
    })
}
