//! Synthetic rod snapshots: test and demo geometry only, not solutions of the rod equations.
//!
//! They let the renderer and the viewer be exercised without the solver: a straight rod
//! carrying R turns of twist, a helix, and the planar clamped buckling shape
//! w = a(1 − cos 2πs/L). The rod lies along +x from the origin, the first material axis a1
//! starts along +y and a2 along +z (a1 × a2 = a3, the tangent); twist turns a1 and a2 about
//! a3. Curvature comes from finite differences of the frames, the energy density from the
//! paper's Table-1 stiffnesses, and the tension is a given constant.

use glam::DVec3;
use hockle_core::snapshot::Observables;
use hockle_core::snapshot::{Pose, RodSnapshot, SweepDirection};
use std::f64::consts::{PI, TAU};

/// Table-1 bending stiffness A (N m²).
const A_NM2: f64 = 1.4 * PI / 64.0 * 1e-3;
/// Table-1 torsional stiffness C (N m²).
const C_NM2: f64 = PI / 64.0 * 1e-3;

/// A straight rod of length `length_m` along +x with `twist_turns` full turns of twist
/// (the frame turns by 2πR s/L about the axis), `intervals` grid intervals.
pub fn straight(length_m: f64, intervals: usize, twist_turns: f64) -> RodSnapshot {
    let n = intervals.max(1);
    let pts = (0..=n)
        .map(|i| DVec3::new(length_m * i as f64 / n as f64, 0.0, 0.0))
        .collect();
    from_centerline(pts, length_m, twist_turns, 0.0, 0.0)
}

/// The planar first clamped buckling mode in the x–z plane: lateral deflection
/// `amplitude_m`·(1 − cos 2πs/L), end-to-end span `length_m`·(1 − d) along +x.
pub fn buckled(
    length_m: f64,
    intervals: usize,
    d: f64,
    amplitude_m: f64,
    twist_turns: f64,
) -> RodSnapshot {
    let n = intervals.max(1);
    let span = length_m * (1.0 - d);
    let pts = (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            DVec3::new(span * t, 0.0, amplitude_m * (1.0 - (TAU * t).cos()))
        })
        .collect();
    from_centerline(pts, length_m, twist_turns, d, -0.5)
}

/// A helix about +x of `coils` coils and radius `radius_m`, advancing `pitch_m` per coil.
pub fn helix(
    intervals: usize,
    coils: f64,
    radius_m: f64,
    pitch_m: f64,
    twist_turns: f64,
) -> RodSnapshot {
    let n = intervals.max(1);
    let pts: Vec<DVec3> = (0..=n)
        .map(|i| {
            let a = TAU * coils * i as f64 / n as f64;
            DVec3::new(
                pitch_m * coils * i as f64 / n as f64,
                radius_m * a.sin(),
                radius_m * (1.0 - a.cos()),
            )
        })
        .collect();
    let length = pts.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    from_centerline(pts, length, twist_turns, 0.0, 0.0)
}

/// A snapshot from centerline points: parallel-transported frame from a1 = +y (projected),
/// turned by `twist_turns`·2π s/L about the tangent; `tension_n` as f3 everywhere. No points
/// give a one-node rod at the origin.
pub fn from_centerline(
    pts: Vec<DVec3>,
    length_m: f64,
    twist_turns: f64,
    d: f64,
    tension_n: f64,
) -> RodSnapshot {
    let pts = if pts.is_empty() {
        vec![DVec3::ZERO]
    } else {
        pts
    };
    let n = pts.len();
    let tangent = |i: usize| {
        let (a, b) = if i == 0 {
            (0, 1.min(n - 1))
        } else if i + 1 >= n {
            (n.saturating_sub(2), n - 1)
        } else {
            (i - 1, i + 1)
        };
        (pts[b] - pts[a]).normalize_or(DVec3::X)
    };
    // Parallel transport of a reference vector, then the twist rotation.
    let mut frames = Vec::with_capacity(n);
    let mut reference = DVec3::Y;
    let mut prev_t = tangent(0);
    let mut s = 0.0;
    for i in 0..n {
        let t = tangent(i);
        if i > 0 {
            s += (pts[i] - pts[i - 1]).length();
            let axis = prev_t.cross(t);
            if axis.length() > 1e-12 {
                let angle = prev_t.dot(t).clamp(-1.0, 1.0).acos();
                reference = glam::DQuat::from_axis_angle(axis.normalize(), angle) * reference;
            }
        }
        reference = (reference - t * reference.dot(t)).normalize_or(t.any_orthonormal_vector());
        let phi = TAU * twist_turns * s / length_m;
        let b = t.cross(reference);
        let a1 = phi.cos() * reference + phi.sin() * b;
        let a2 = t.cross(a1);
        frames.push([a1.to_array(), a2.to_array(), t.to_array()]);
        prev_t = t;
    }
    let ds = length_m / (n.max(2) - 1) as f64;
    let mut curvature = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let h = ds * (b - a).max(1) as f64;
        let f = |k: usize, c: usize| DVec3::from(frames[k][c]);
        let da1 = (f(b, 0) - f(a, 0)) / h;
        let da3 = (f(b, 2) - f(a, 2)) / h;
        let (a1, a2) = (f(i, 0), f(i, 1));
        curvature.push([-a2.dot(da3), a1.dot(da3), a2.dot(da1)]);
    }
    let energy_density = curvature
        .iter()
        .map(|k| 0.5 * (A_NM2 * (k[0] * k[0] + k[1] * k[1]) + C_NM2 * k[2] * k[2]))
        .collect();
    let pose = |i: usize| Pose {
        position: pts[i].to_array(),
        axes: frames[i],
    };
    RodSnapshot {
        observables: Observables {
            d,
            twist: twist_turns,
            ..Observables::default()
        },
        length_m,
        diameter_m: 1e-3,
        centerline: pts.iter().map(|p| p.to_array()).collect(),
        fixed_clamp: pose(0),
        moving_clamp: pose(n - 1),
        frames,
        curvature,
        internal_force: vec![[0.0, 0.0, tension_n]; n],
        energy_density,
        direction: SweepDirection::Up,
        contact_min_gap_m: None,
        contact_points: Vec::new(),
        clamp_bodies_m: None,
        self_crossings: Default::default(),
    }
}
