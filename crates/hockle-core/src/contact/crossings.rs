//! Watching a rod without self-contact for the substeps in which its centerline passes
//! through itself (docs/numerics.md §13, "A rod without contact that passes through
//! itself").
//!
//! Without self-contact nothing stops one piece of the rod from moving through another:
//! a twisted rod does so in its pop-out, and its shapes from then on are not those of a
//! real rod (the polygon ribbon's link of §8 moves by ±2 each time, while the writhe that
//! Fuller's increments follow does not see it). The continuous check of [`super::sweep`],
//! given a tube of a thousandth of the grid spacing, follows each accepted substep along the
//! straight motion of the nodes and reports the centerlines meeting: the coplanarity root of
//! a pair of segments at which they are closer than that thin tube's radius, sampled at the
//! fewest τ ([`MIN_SAMPLES`]). It costs the sweep's sort and sweep over the segments' boxes
//! per substep, O(N) (about 2 µs a step at N = 100 in the quasi-static sweep).

use super::ContactModel;
use super::sweep::{MIN_SAMPLES, Sweep};
use nalgebra::Vector3;

/// Diameter of the thin tube the watch follows, as a fraction of the grid spacing (–): the
/// centerlines count as meeting where they come within half of it.
const WATCHED_DIAMETER: f64 = 1e-3;

/// Where a rod first passed through itself, and how often it has.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SelfCrossings {
    /// Accepted substeps in which the centerline passed through itself.
    pub count: u32,
    /// The first of them: its end time (s) and the end shortening there (normalized).
    pub first: Option<(f64, f64)>,
}

impl SelfCrossings {
    /// What a user should be told, or `None` if the rod has not passed through itself: how
    /// often, where first, and that contact prevents it.
    pub fn warning(&self) -> Option<String> {
        let (t, d) = self.first?;
        let times = match self.count {
            1 => "once".to_string(),
            n => format!("in {n} substeps"),
        };
        Some(format!(
            "the rod passed through itself {times}, first at t = {t:.4} s (d = {d:.4}): with \
             self-contact off its shapes from there on are not a real rod's (contact on \
             prevents it)"
        ))
    }
}

/// The check of a rod on a grid of spacing Δs, and what it has found.
#[derive(Clone, Debug)]
pub struct CrossingWatch {
    model: ContactModel,
    sweep: Sweep,
    found: SelfCrossings,
}

impl CrossingWatch {
    /// A watch for a rod of `segments` segments, each `ds_m` long (m); it allocates nothing
    /// after this.
    pub fn new(segments: usize, ds_m: f64) -> Self {
        // Only the diameter and the segments' length matter to the sweep: the barrier's
        // stiffness is never used.
        let model = ContactModel::for_rod(WATCHED_DIAMETER * ds_m, 1.0, ds_m);
        CrossingWatch {
            model,
            sweep: Sweep::with_segments(segments),
            found: SelfCrossings::default(),
        }
    }

    /// Follows a substep that moved the nodes from `from` to `to` (m, inertial) and ended at
    /// time `t_s` (s) and end shortening `d`; returns whether the centerline passed through
    /// itself in it.
    pub fn watch(&mut self, from: &[Vector3<f64>], to: &[Vector3<f64>], t_s: f64, d: f64) -> bool {
        // The fewest samples of the coplanarity volume, a cubic in τ: a pair that passes
        // through and back within an eighth of the substep leaves the topology as it was.
        let crossed = self
            .sweep
            .crossing_sampled(&self.model, from, to, MIN_SAMPLES)
            .is_some();
        if crossed {
            self.found.count += 1;
            self.found.first.get_or_insert((t_s, d));
        }
        crossed
    }

    /// What the watch has found so far.
    pub fn found(&self) -> SelfCrossings {
        self.found
    }

    /// Sets what the watch has found (a step taken back restores it).
    pub fn set_found(&mut self, found: SelfCrossings) {
        self.found = found;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two straight strands of 11 nodes, 10 cm apart across z at the start, one moved by
    /// `dz` along z: the upper strand crosses the lower where `dz` exceeds their distance.
    fn strands(dz: f64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let ds = 0.01;
        let mut from: Vec<Vector3<f64>> = (0..=10)
            .map(|i| Vector3::new(ds * i as f64 - 0.05, 0.0, 0.0))
            .collect();
        // A long joining leg so that the two strands are one rod, far apart along it.
        from.extend((1..=10).map(|i| Vector3::new(0.05, 0.0, 0.01 * i as f64)));
        from.extend((0..=10).map(|i| Vector3::new(0.003, 0.05 - ds * i as f64, 0.1)));
        let mut to = from.clone();
        for p in to.iter_mut().skip(21) {
            p.z -= dz;
        }
        (from, to)
    }

    #[test]
    fn a_strand_moved_through_another_is_counted_and_one_stopped_short_is_not() {
        let mut watch = CrossingWatch::new(31, 0.01);
        let (from, short) = strands(0.099);
        assert!(!watch.watch(&from, &short, 1.0, 0.1));
        let (from, through) = strands(0.101);
        assert!(watch.watch(&from, &through, 2.0, 0.2));
        assert_eq!(
            watch.found(),
            SelfCrossings {
                count: 1,
                first: Some((2.0, 0.2))
            }
        );
        let warning = watch.found().warning().expect("a warning");
        assert!(
            warning.contains("once") && warning.contains("t = 2.0000 s"),
            "{warning}"
        );
        assert_eq!(SelfCrossings::default().warning(), None);
    }
}
