//! Continuous check that a step does not carry the tube through itself.
//!
//! The barrier of [`super`] acts at the Newton iterates and the accepted shape is checked
//! for overlap, but a thin tube (D ≪ Δs) that moves farther than D in one step can pass
//! through itself between two shapes that both keep their gaps: the snap of a pop-out moves
//! a Table-1 rod (D = 1 mm) by centimetres in a millisecond. This module follows every pair
//! of segments along the straight-line motion of their end nodes from the start of the step
//! to its end, r(τ) = (1 − τ) r⁰ + τ r¹, τ ∈ [0, 1], and reports a pair whose tubes pass
//! through each other on the way (docs/numerics.md §13):
//!
//! - Two segments can only cross where their four end points are coplanar, the roots of the
//!   cubic V(τ) = (a₁ − a₀) × (b₀ − a₀) · (b₁ − a₀); between a sign change of V on a grid of
//!   τ the root is found by bisection, and the pair crosses if the segments there are closer
//!   than half the tube's diameter.
//! - A motion that keeps the pair in one plane (a planar rod: V ≡ 0) crosses without a sign
//!   change; the distance is then also sampled on a grid of τ fine enough that a tube
//!   moving through the other spends at least one sample within D/2 of it.
//!
//! A step whose nodes all move by less than 0.24 D is not followed: pieces that start D
//! apart cannot come within D/2. Otherwise candidate pairs are those whose boxes around the
//! swept segments (all four positions of their end nodes) overlap, found by sort and sweep
//! along the axis of the rod's largest extent.

use super::ContactModel;
use super::distance::closest_points;
use nalgebra::Vector3;

/// A step whose nodes all move by less than this many tube diameters cannot carry one piece
/// within D/2 of another that started D apart ([`Sweep::crossing`]).
const SKIP_BELOW: f64 = 0.24;
/// Samples of τ at least, for the sign of V and the planar distances.
pub const MIN_SAMPLES: usize = 8;
/// Samples of τ at most (a motion that needs more is far beyond a resolved step).
const MAX_SAMPLES: usize = 64;

/// A pair of segments whose tubes pass through each other during a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The first segment (nodes a, a + 1).
    pub a: usize,
    /// The second segment (nodes b, b + 1), b > a.
    pub b: usize,
    /// Where in the step, as the fraction τ ∈ [0, 1] of its motion.
    pub fraction: f64,
    /// Distance of the two centerline segments there (m), below D/2.
    pub distance_m: f64,
}

/// Reusable storage of the check: the swept boxes and their order along the sweep axis,
/// kept from one step to the next, where it is nearly sorted already (an insertion sort
/// then costs O(N)), so that a step allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Sweep {
    boxes: Vec<(Vector3<f64>, Vector3<f64>)>,
    order: Vec<usize>,
    axis: usize,
}

impl Sweep {
    /// Empty storage.
    pub fn new() -> Self {
        Sweep::default()
    }

    /// Storage for `segments` segments, allocated now, so that no check of that many
    /// allocates.
    pub fn with_segments(segments: usize) -> Self {
        Sweep {
            boxes: Vec::with_capacity(segments),
            order: Vec::with_capacity(segments),
            axis: 0,
        }
    }

    /// The first pair (in segment order) whose tubes pass through each other on the
    /// straight motion of the nodes from `from` to `to` (m, inertial; same length), or
    /// `None`.
    pub fn crossing(
        &mut self,
        model: &ContactModel,
        from: &[Vector3<f64>],
        to: &[Vector3<f64>],
    ) -> Option<Crossing> {
        self.crossing_sampled(model, from, to, MAX_SAMPLES)
    }

    /// [`Sweep::crossing`] with at most `max_samples` samples of τ per pair (at least
    /// [`MIN_SAMPLES`]): fewer may miss a pair that passes through and back within one
    /// sample, and a tube moving in the other's plane.
    pub fn crossing_sampled(
        &mut self,
        model: &ContactModel,
        from: &[Vector3<f64>],
        to: &[Vector3<f64>],
        max_samples: usize,
    ) -> Option<Crossing> {
        let segments = from.len().min(to.len()).saturating_sub(1);
        if segments <= model.exclusion_segments {
            return None;
        }
        // Points of two segments move by at most δ each, so their distance changes by at
        // most 2δ; pieces that start a diameter apart (less the accepted overlap of 0.5 %)
        // cannot come within D/2 while δ < 0.24 D.
        let largest_motion = from
            .iter()
            .zip(to)
            .map(|(p, q)| (q - p).norm_squared())
            .fold(0.0_f64, f64::max)
            .sqrt();
        if largest_motion < SKIP_BELOW * model.diameter_m {
            return None;
        }
        let layout = model.layout(segments + 1);
        self.boxes.clear();
        self.boxes.extend((0..segments).map(|i| {
            if !layout.is_segment(i) {
                // The gap between two chains: a box that overlaps nothing.
                let inf = Vector3::repeat(f64::INFINITY);
                return (inf, -inf);
            }
            let lo = from[i].inf(&from[i + 1]).inf(&to[i]).inf(&to[i + 1]);
            let hi = from[i].sup(&from[i + 1]).sup(&to[i]).sup(&to[i + 1]);
            (lo, hi)
        }));
        let boxes = &self.boxes;
        // Sweep along the axis of the largest extent, where the boxes overlap least.
        let (lo, hi) = boxes.iter().fold((boxes[0].0, boxes[0].1), |(l, h), b| {
            (l.inf(&b.0), h.sup(&b.1))
        });
        let axis = (hi - lo).imax();
        if self.order.len() != segments || self.axis != axis {
            self.order.clear();
            self.order.extend(0..segments);
            self.axis = axis;
        }
        let key = |i: usize| boxes[i].0[axis];
        for k in 1..segments {
            let mut j = k;
            while j > 0 && key(self.order[j - 1]) > key(self.order[j]) {
                self.order.swap(j - 1, j);
                j -= 1;
            }
        }
        let mut found: Option<Crossing> = None;
        for (k, &i) in self.order.iter().enumerate() {
            for &j in &self.order[k + 1..] {
                if boxes[j].0[axis] > boxes[i].1[axis] {
                    break;
                }
                let (a, b) = if i < j { (i, j) } else { (j, i) };
                if !layout.is_pair(a, b) {
                    continue;
                }
                let (ba, bb) = (&boxes[a], &boxes[b]);
                if !(0..3).all(|c| ba.0[c] <= bb.1[c] && bb.0[c] <= ba.1[c]) {
                    continue;
                }
                if let Some(c) = pair_crossing(model, from, to, a, b, max_samples)
                    && found.is_none_or(|f| (c.a, c.b) < (f.a, f.b))
                {
                    found = Some(c);
                }
            }
        }
        found
    }
}

/// Whether segments `a` and `b` pass through each other on the straight motion.
fn pair_crossing(
    model: &ContactModel,
    from: &[Vector3<f64>],
    to: &[Vector3<f64>],
    a: usize,
    b: usize,
    max_samples: usize,
) -> Option<Crossing> {
    let at = |tau: f64, i: usize| from[i] + (to[i] - from[i]) * tau;
    let points = |tau: f64| [at(tau, a), at(tau, a + 1), at(tau, b), at(tau, b + 1)];
    let distance = |tau: f64| {
        let [p0, p1, q0, q1] = points(tau);
        closest_points(&p0, &p1, &q0, &q1).distance_m
    };
    let volume = |tau: f64| {
        let [p0, p1, q0, q1] = points(tau);
        (p1 - p0).cross(&(q0 - p0)).dot(&(q1 - p0))
    };
    // Half the distance at which the pair's surfaces touch (D, or D/2 + r with an obstacle).
    let limit = 0.5 * model.layout(from.len()).contact_distance(b);
    // Relative motion of the two segments' nodes over the step, which sets the sampling.
    let relative = [a, a + 1]
        .iter()
        .flat_map(|&i| [b, b + 1].map(|j| ((to[i] - from[i]) - (to[j] - from[j])).norm()))
        .fold(0.0_f64, f64::max);
    let samples =
        ((4.0 * relative / limit).ceil() as usize).clamp(MIN_SAMPLES, max_samples.max(MIN_SAMPLES));
    let mut previous = (0.0, volume(0.0));
    for k in 1..=samples {
        let tau = k as f64 / samples as f64;
        let v = volume(tau);
        if previous.1 * v < 0.0 {
            let root = bisect(&volume, previous.0, tau);
            let d = distance(root);
            if d < limit {
                return Some(Crossing {
                    a,
                    b,
                    fraction: root,
                    distance_m: d,
                });
            }
        }
        let d = distance(tau);
        if d < limit && tau < 1.0 {
            return Some(Crossing {
                a,
                b,
                fraction: tau,
                distance_m: d,
            });
        }
        previous = (tau, v);
    }
    None
}

/// The root of `f` in [lo, hi], where f changes sign, by bisection to 1e-12.
fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if f(mid) * f_lo > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(diameter_m: f64) -> ContactModel {
        ContactModel::for_rod(diameter_m, 1.0, 0.1)
    }

    /// A straight piece of ten 0.1 m segments along x at z = 0 and, after a detour up to
    /// z = 1, a second straight piece along y at `x` and height `z`.
    fn two_pieces(x: f64, z: f64) -> Vec<Vector3<f64>> {
        let mut p: Vec<Vector3<f64>> = (0..=10)
            .map(|i| Vector3::new(-0.5 + 0.1 * i as f64, 0.0, 0.0))
            .collect();
        p.push(Vector3::new(0.5, 0.0, 1.0));
        p.push(Vector3::new(x, 1.0, 1.0));
        for i in 0..=10 {
            p.push(Vector3::new(x, 0.45 - 0.1 * i as f64, z));
        }
        p
    }

    #[test]
    fn a_piece_moved_through_the_other_is_found_and_one_moved_past_it_is_not() {
        let m = model(0.01);
        // Through: the y piece drops from z = +0.05 to z = −0.05 across the x piece.
        let c = Sweep::new()
            .crossing(&m, &two_pieces(0.05, 0.05), &two_pieces(0.05, -0.05))
            .expect("a crossing");
        // The pieces meet at τ = 1/2; a sample within D/2 of it may report it first.
        assert!((c.fraction - 0.5).abs() < 0.1, "{c:?}");
        assert!(c.distance_m < 0.005, "{c:?}");
        // Past: the same drop beyond the x piece's end (x = 0.7).
        assert_eq!(
            Sweep::new().crossing(&m, &two_pieces(0.7, 0.05), &two_pieces(0.7, -0.05)),
            None
        );
        // Staying on one side is no crossing either.
        assert_eq!(
            Sweep::new().crossing(&m, &two_pieces(0.05, 0.05), &two_pieces(0.05, 0.02)),
            None
        );
    }

    #[test]
    fn a_crossing_within_one_plane_is_found_by_the_distance() {
        // Everything in the plane z = 0: V ≡ 0, so only the sampled distance sees it.
        let m = model(0.01);
        let planar = |x: f64| -> Vec<Vector3<f64>> {
            let mut p: Vec<Vector3<f64>> = (0..=10)
                .map(|i| Vector3::new(-0.5 + 0.1 * i as f64, 0.0, 0.0))
                .collect();
            p.push(Vector3::new(0.6, 0.8, 0.0));
            for i in 0..=10 {
                p.push(Vector3::new(x, 0.45 - 0.1 * i as f64, 0.0));
            }
            p
        };
        // The y piece sweeps sideways from x = 0.55 (beyond the x piece's end) to x = 0.03:
        // it enters the x piece through its end, which is a pass-through in the plane.
        let c = Sweep::new().crossing(&m, &planar(0.55), &planar(0.03));
        assert!(c.is_some_and(|c| c.distance_m < 0.005), "{c:?}");
    }
}
