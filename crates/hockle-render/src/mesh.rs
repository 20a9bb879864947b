//! CPU geometry of one frame: the striped tube swept along the centerline with the material
//! frame, its end caps, the two clamp blocks, the self-contact markers, the ground grid and
//! the axis triad.

use super::color::{ColorBy, ColorRange, ColorScale};
use glam::Vec3;
use hockle_core::snapshot::{Pose, RodSnapshot};

/// Number of sides of the tube's cross-section.
pub const TUBE_SIDES: usize = 24;

/// A vertex of the lit surfaces (tube, caps, clamps).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SurfaceVertex {
    /// Position (m, inertial).
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Linear RGB base colour.
    pub color: [f32; 3],
    /// Angle around the tube from a1 toward a2, as a fraction of a turn (0..1).
    pub around: f32,
    /// 1 where stripes are painted (the tube's side), 0 elsewhere.
    pub striped: f32,
}

/// A vertex of the unlit lines (grid, triad).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// Position (m, inertial).
    pub position: [f32; 3],
    /// Linear RGB colour.
    pub color: [f32; 3],
}

/// What to build besides the tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    /// Drawn tube radius as a fraction of the rod length (the real 1 mm rod would be a
    /// hairline); the drawn radius is never below the real D/2.
    pub tube_radius_per_length: f32,
    /// Colour-by mode.
    pub color_by: ColorBy,
    /// Colour range.
    pub color_range: ColorRange,
    /// Draw the clamp blocks.
    pub clamps: bool,
    /// Draw the ground grid and the axis triad.
    pub grid: bool,
    /// Height of the ground grid (m); `None`: just below the rod's bounding box.
    pub ground_z_m: Option<f32>,
    /// The box (m) the ground grid is laid under; `None`: this frame's bounds. A fixed box
    /// keeps the grid in place while the rod moves (the frames of a run).
    pub grid_box: Option<(Vec3, Vec3)>,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            tube_radius_per_length: 0.015,
            color_by: ColorBy::Plain,
            color_range: ColorRange::Auto,
            clamps: true,
            grid: true,
            ground_z_m: None,
            grid_box: None,
        }
    }
}

/// The geometry of one frame.
#[derive(Clone, Debug, Default)]
pub struct SceneMesh {
    /// Lit surface vertices.
    pub surface_vertices: Vec<SurfaceVertex>,
    /// Triangle list indices into `surface_vertices`.
    pub surface_indices: Vec<u32>,
    /// Line list vertices (pairs).
    pub line_vertices: Vec<LineVertex>,
    /// The colour scale used for the tube.
    pub scale: Option<ColorScale>,
    /// Bounding box of the tube and clamps (m).
    pub bounds: (Vec3, Vec3),
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

/// The drawn tube radius (m) for `snap` under `opts`.
pub fn tube_radius_m(snap: &RodSnapshot, opts: &MeshOptions) -> f32 {
    let drawn = opts.tube_radius_per_length * snap.length_m as f32;
    drawn.max(0.5 * snap.diameter_m as f32)
}

/// Builds the frame's geometry. Nodes whose position or frame is not finite end the tube
/// early; a snapshot with fewer than two nodes yields no tube.
pub fn build(snap: &RodSnapshot, opts: &MeshOptions) -> SceneMesh {
    let mut mesh = SceneMesh::default();
    let scale = ColorScale::resolve(opts.color_by, opts.color_range, snap);
    mesh.scale = Some(scale);
    let radius = tube_radius_m(snap, opts);
    let n = snap
        .centerline
        .iter()
        .zip(&snap.frames)
        .take_while(|(p, f)| {
            p.iter().all(|x| x.is_finite()) && f.iter().flatten().all(|x| x.is_finite())
        })
        .count();
    if n >= 2 {
        tube(snap, n, radius, &scale, &mut mesh);
    }
    if opts.clamps {
        clamp_block(&snap.fixed_clamp, -1.0, radius, &mut mesh);
        clamp_block(&snap.moving_clamp, 1.0, radius, &mut mesh);
        if let Some([body_radius, start]) = snap.clamp_bodies_m {
            // At least as thick as the drawn tube (which is drawn thicker than a thin rod).
            let body = ClampBody {
                radius: (body_radius as f32).max(radius),
                start: start as f32,
                length: CLAMP_BODY_LENGTH * snap.length_m as f32,
            };
            clamp_body(&snap.fixed_clamp, -1.0, &body, &mut mesh);
            clamp_body(&snap.moving_clamp, 1.0, &body, &mut mesh);
        }
    }
    for &p in &snap.contact_points {
        contact_marker(v3(p), CONTACT_MARKER_SIZE * radius, &mut mesh);
    }
    let pts = mesh.surface_vertices.iter().map(|v| Vec3::from(v.position));
    mesh.bounds = super::camera::bounds(pts).unwrap_or((Vec3::ZERO, Vec3::ZERO));
    if opts.grid {
        grid(
            snap.length_m as f32,
            opts.grid_box.unwrap_or(mesh.bounds),
            opts.ground_z_m,
            &mut mesh,
        );
    }
    mesh
}

fn tube(snap: &RodSnapshot, n: usize, radius: f32, scale: &ColorScale, mesh: &mut SceneMesh) {
    let ring = TUBE_SIDES + 1; // the seam is duplicated so `around` runs 0..1 without wrapping
    let base = mesh.surface_vertices.len() as u32;
    for i in 0..n {
        let p = v3(snap.centerline[i]);
        let [a1, a2, _] = snap.frames[i].map(v3);
        let color = scale.color(scale.mode.value(snap, i));
        for j in 0..ring {
            let around = j as f32 / TUBE_SIDES as f32;
            let (s, c) = (around * std::f32::consts::TAU).sin_cos();
            let normal = (c * a1 + s * a2).normalize_or_zero();
            mesh.surface_vertices.push(SurfaceVertex {
                position: (p + radius * normal).into(),
                normal: normal.into(),
                color,
                around,
                striped: 1.0,
            });
        }
    }
    for i in 0..n as u32 - 1 {
        for j in 0..TUBE_SIDES as u32 {
            let a = base + i * ring as u32 + j;
            let b = a + ring as u32;
            mesh.surface_indices
                .extend_from_slice(&[a, a + 1, b, b, a + 1, b + 1]);
        }
    }
    // End caps, facing −a3 at the start and +a3 at the end.
    for (i, sign) in [(0, -1.0f32), (n - 1, 1.0)] {
        let [a1, a2, a3] = snap.frames[i].map(v3);
        let color = scale.color(scale.mode.value(snap, i));
        let plane = (a1, a2, a3);
        disk(v3(snap.centerline[i]), plane, radius, sign, color, mesh);
    }
}

/// Grey clamp body and the colour of its +a1 face (so that turning is visible).
const CLAMP_GREY: [f32; 3] = [0.30, 0.32, 0.36];
const CLAMP_MARK: [f32; 3] = [0.05, 0.45, 0.80];

/// Half size of a contact marker, as a multiple of the drawn tube radius: it pokes out of the
/// two drawn tubes that touch there (their centerlines about D apart, the midpoint between).
const CONTACT_MARKER_SIZE: f32 = 1.1;

/// Colour of the contact markers (linear RGB).
const CONTACT_COLOR: [f32; 3] = [1.0, 0.25, 0.02];

/// A contact marker: an octahedron of half diagonal `size` (m) at `p`, flat shaded.
fn contact_marker(p: Vec3, size: f32, mesh: &mut SceneMesh) {
    if !p.is_finite() {
        return;
    }
    for (sx, sy, sz) in [
        (1.0f32, 1.0f32, 1.0f32),
        (-1.0, 1.0, 1.0),
        (-1.0, -1.0, 1.0),
        (1.0, -1.0, 1.0),
        (1.0, 1.0, -1.0),
        (-1.0, 1.0, -1.0),
        (-1.0, -1.0, -1.0),
        (1.0, -1.0, -1.0),
    ] {
        let corners = [
            p + Vec3::X * (sx * size),
            p + Vec3::Y * (sy * size),
            p + Vec3::Z * (sz * size),
        ];
        let normal = Vec3::new(sx, sy, sz).normalize();
        let base = mesh.surface_vertices.len() as u32;
        for c in corners {
            mesh.surface_vertices.push(SurfaceVertex {
                position: c.into(),
                normal: normal.into(),
                color: CONTACT_COLOR,
                around: 0.0,
                striped: 0.0,
            });
        }
        // X, Y, Z corners are counter-clockwise seen from outside when sx·sy·sz > 0.
        if sx * sy * sz > 0.0 {
            mesh.surface_indices
                .extend_from_slice(&[base, base + 1, base + 2]);
        } else {
            mesh.surface_indices
                .extend_from_slice(&[base, base + 2, base + 1]);
        }
    }
}

/// Drawn length of a clamp body, as a fraction of the rod length.
const CLAMP_BODY_LENGTH: f32 = 0.15;

/// How a clamp body is drawn (m): its radius, where it starts beyond the clamp point along
/// the outward axis, and its drawn length from there.
struct ClampBody {
    radius: f32,
    start: f32,
    length: f32,
}

/// A clamp's body ([`hockle_core::contact::clamp_body`]): a grey cylinder on the clamp's
/// outward axis (`outward` = −1 at s = 0, +1 at s = L along a3), closed at both ends.
fn clamp_body(pose: &Pose, outward: f32, body: &ClampBody, mesh: &mut SceneMesh) {
    let p = v3(pose.position);
    let [a1, a2, a3] = pose.axes.map(v3);
    if !(p.is_finite() && a1.is_finite() && a2.is_finite() && a3.is_finite()) {
        return;
    }
    // e1 × e2 = dir, as a1 × a2 = a3 for the tube, so that the tube's winding applies.
    let dir = a3 * outward;
    let (e1, e2) = (a1, a2 * outward);
    let start = p + dir * body.start;
    let ring = TUBE_SIDES + 1;
    let base = mesh.surface_vertices.len() as u32;
    for end in [start, start + dir * body.length] {
        for j in 0..ring {
            let (s, c) = (j as f32 / TUBE_SIDES as f32 * std::f32::consts::TAU).sin_cos();
            let normal = (c * e1 + s * e2).normalize_or_zero();
            mesh.surface_vertices.push(SurfaceVertex {
                position: (end + body.radius * normal).into(),
                normal: normal.into(),
                color: CLAMP_GREY,
                around: 0.0,
                striped: 0.0,
            });
        }
    }
    for j in 0..TUBE_SIDES as u32 {
        let a = base + j;
        let b = a + ring as u32;
        mesh.surface_indices
            .extend_from_slice(&[a, a + 1, b, b, a + 1, b + 1]);
    }
    // The end faces: toward the clamp facing −dir, and the far one facing +dir.
    for (at, sign) in [(start, -1.0f32), (start + dir * body.length, 1.0)] {
        disk(at, (e1, e2, dir), body.radius, sign, CLAMP_GREY, mesh);
    }
}

/// A flat disk of `radius` (m) about `center` in the plane of `(e1, e2)`, facing `sign` × e3
/// (with e1 × e2 = e3), wound counter-clockwise seen from that side: the end caps of the
/// tube and of the clamp bodies.
fn disk(
    center: Vec3,
    (e1, e2, e3): (Vec3, Vec3, Vec3),
    radius: f32,
    sign: f32,
    color: [f32; 3],
    mesh: &mut SceneMesh,
) {
    let normal = (sign * e3).normalize_or_zero();
    let first = mesh.surface_vertices.len() as u32;
    let vert = |pos: Vec3| SurfaceVertex {
        position: pos.into(),
        normal: normal.into(),
        color,
        around: 0.0,
        striped: 0.0,
    };
    mesh.surface_vertices.push(vert(center));
    for j in 0..TUBE_SIDES {
        let (s, c) = (j as f32 / TUBE_SIDES as f32 * std::f32::consts::TAU).sin_cos();
        mesh.surface_vertices
            .push(vert(center + radius * (c * e1 + s * e2)));
    }
    for j in 0..TUBE_SIDES as u32 {
        let a = first + 1 + j;
        let b = first + 1 + (j + 1) % TUBE_SIDES as u32;
        if sign > 0.0 {
            mesh.surface_indices.extend_from_slice(&[first, a, b]);
        } else {
            mesh.surface_indices.extend_from_slice(&[first, b, a]);
        }
    }
}

/// A clamp jaw: a flat box (half extents 2.6 r × 2.6 r × 0.7 r along a1, a2, a3 for the tube
/// radius r) around the rod's last 1.2 r, ending 0.2 r past the rod's end face so the end cap
/// is hidden. It sits on the rod's own side of the clamp (`outward` = −1 at s = 0, +1 at
/// s = L points away from the rod): when the clamps pass each other (d ≥ 1) the other leg of
/// the rod, which leaves the clamp position on the outer side, does not run through it.
fn clamp_block(pose: &Pose, outward: f32, radius: f32, mesh: &mut SceneMesh) {
    let p = v3(pose.position);
    let [a1, a2, a3] = pose.axes.map(v3);
    if !(p.is_finite() && a1.is_finite() && a2.is_finite() && a3.is_finite()) {
        return;
    }
    let half = Vec3::new(2.6 * radius, 2.6 * radius, 0.7 * radius);
    // Spans from 1.2 r inside the rod to 0.2 r outside its end face.
    let center = p - outward * 0.5 * radius * a3;
    let axes = [a1 * half.x, a2 * half.y, a3 * half.z];
    // Faces: (normal axis, sign).
    for (k, sign) in [
        (0, 1.0f32),
        (0, -1.0),
        (1, 1.0),
        (1, -1.0),
        (2, 1.0),
        (2, -1.0),
    ] {
        let nrm = axes[k].normalize_or_zero() * sign;
        let u = axes[(k + 1) % 3];
        let w = axes[(k + 2) % 3];
        let c = center + axes[k] * sign;
        let color = if k == 0 && sign > 0.0 {
            CLAMP_MARK
        } else {
            CLAMP_GREY
        };
        let base = mesh.surface_vertices.len() as u32;
        for (du, dw) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            mesh.surface_vertices.push(SurfaceVertex {
                position: (c + du * u + dw * w).into(),
                normal: nrm.into(),
                color,
                around: 0.0,
                striped: 0.0,
            });
        }
        // u × w = ±normal: order the triangles counter-clockwise seen from outside.
        if u.cross(w).dot(nrm) > 0.0 {
            mesh.surface_indices.extend_from_slice(&[
                base,
                base + 1,
                base + 2,
                base,
                base + 2,
                base + 3,
            ]);
        } else {
            mesh.surface_indices.extend_from_slice(&[
                base,
                base + 2,
                base + 1,
                base,
                base + 3,
                base + 2,
            ]);
        }
    }
}

/// Ground grid (z = const) under the bounds, spaced at a round fraction of the rod length,
/// and an axis triad (x red, y green, z blue) at its corner.
fn grid(length_m: f32, bounds: (Vec3, Vec3), ground_z: Option<f32>, mesh: &mut SceneMesh) {
    let (lo, hi) = bounds;
    let spacing = (0.1 * length_m).max(1e-6);
    let z = ground_z.unwrap_or(lo.z - 0.1 * length_m);
    let half = 0.5 * (hi - lo).truncate().max_element().max(length_m) + 2.0 * spacing;
    let cells = (half / spacing).ceil() as i32;
    let cx = (0.5 * (lo.x + hi.x) / spacing).round() * spacing;
    let cy = (0.5 * (lo.y + hi.y) / spacing).round() * spacing;
    let extent = cells as f32 * spacing;
    let grey = [0.045, 0.048, 0.055];
    let grey_major = [0.10, 0.105, 0.12];
    for k in -cells..=cells {
        let o = k as f32 * spacing;
        let color = if k % 5 == 0 { grey_major } else { grey };
        let mut line = |a: Vec3, b: Vec3| {
            mesh.line_vertices.push(LineVertex {
                position: a.into(),
                color,
            });
            mesh.line_vertices.push(LineVertex {
                position: b.into(),
                color,
            });
        };
        line(
            Vec3::new(cx + o, cy - extent, z),
            Vec3::new(cx + o, cy + extent, z),
        );
        line(
            Vec3::new(cx - extent, cy + o, z),
            Vec3::new(cx + extent, cy + o, z),
        );
    }
    let origin = Vec3::new(cx - extent, cy - extent, z);
    let len = 2.0 * spacing;
    for (dir, color) in [
        (Vec3::X, [0.9, 0.1, 0.1]),
        (Vec3::Y, [0.1, 0.8, 0.1]),
        (Vec3::Z, [0.15, 0.3, 1.0]),
    ] {
        mesh.line_vertices.push(LineVertex {
            position: origin.into(),
            color,
        });
        mesh.line_vertices.push(LineVertex {
            position: (origin + len * dir).into(),
            color,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic;

    #[test]
    fn tube_has_rings_caps_and_unit_normals() {
        let snap = synthetic::straight(1.0, 10, 1.0);
        let opts = MeshOptions {
            clamps: false,
            grid: false,
            ..MeshOptions::default()
        };
        let m = build(&snap, &opts);
        let ring = TUBE_SIDES + 1;
        assert_eq!(m.surface_vertices.len(), 11 * ring + 2 * (TUBE_SIDES + 1));
        assert_eq!(
            m.surface_indices.len(),
            10 * TUBE_SIDES * 6 + 2 * TUBE_SIDES * 3
        );
        for v in &m.surface_vertices {
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-5);
            assert!((0.0..=1.0).contains(&v.around));
        }
        // The first ring vertex of each node lies along a1 (stripe reference).
        let r = tube_radius_m(&snap, &opts);
        for i in 0..=10 {
            let p = Vec3::from(m.surface_vertices[i * ring].position);
            let a1 = v3(snap.frames[i][0]);
            let c = v3(snap.centerline[i]);
            assert!((p - (c + r * a1)).length() < 1e-5);
        }
    }

    #[test]
    fn clamps_and_grid_are_built() {
        let snap = synthetic::straight(1.0, 10, 0.0);
        let m = build(&snap, &MeshOptions::default());
        assert!(!m.line_vertices.is_empty());
        assert_eq!(m.line_vertices.len() % 2, 0);
        // Two boxes of 6 faces × 4 vertices besides the tube.
        let tube = 11 * (TUBE_SIDES + 1) + 2 * (TUBE_SIDES + 1);
        assert_eq!(m.surface_vertices.len(), tube + 2 * 24);
    }

    /// Clamp bodies are cylinders on each clamp's outward axis, beyond the clamp, their
    /// faces wound counter-clockwise seen from outside.
    #[test]
    fn clamp_bodies_are_drawn_beyond_the_clamps() {
        let mut snap = synthetic::straight(1.0, 10, 0.0);
        let plain = build(&snap, &MeshOptions::default());
        snap.clamp_bodies_m = Some([0.5e-3, 2e-3]);
        let m = build(&snap, &MeshOptions::default());
        let first = plain.surface_vertices.len();
        let added = &m.surface_vertices[first..];
        // Per body: two rings of the side and a fan for each end face.
        assert_eq!(
            added.len(),
            2 * (2 * (TUBE_SIDES + 1) + 2 * (TUBE_SIDES + 1))
        );
        let fixed = v3(snap.fixed_clamp.position);
        let moving = v3(snap.moving_clamp.position);
        let axis = (moving - fixed).normalize();
        let along: Vec<f32> = added
            .iter()
            .map(|v| (Vec3::from(v.position) - fixed).dot(axis))
            .collect();
        let length = (moving - fixed).length();
        // Each vertex is beyond one clamp by at least the start, and at most start + 0.15 L.
        for t in along {
            let beyond = if t < 0.5 * length { -t } else { t - length };
            assert!(
                (2e-3 - 1e-6..=2e-3 + 0.15 + 1e-6).contains(&beyond),
                "{beyond}"
            );
        }
        for tri in m.surface_indices[plain.surface_indices.len()..].chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| {
                assert!(i as usize >= first);
                Vec3::from(m.surface_vertices[i as usize].position)
            });
            let n = Vec3::from(m.surface_vertices[tri[0] as usize].normal);
            let cross = (b - a).cross(c - a);
            if cross.length() > 1e-12 {
                assert!(cross.dot(n) > 0.0, "a face wound inward");
            }
        }
    }

    #[test]
    fn contact_points_get_outward_facing_markers() {
        let mut snap = synthetic::straight(1.0, 10, 0.0);
        let plain = build(&snap, &MeshOptions::default());
        snap.contact_points = vec![[0.1, 0.0, 0.5], [0.0, 0.2, 0.3]];
        let m = build(&snap, &MeshOptions::default());
        let added = m.surface_vertices.len() - plain.surface_vertices.len();
        assert_eq!(added, 2 * 8 * 3, "two octahedra of 8 flat faces");
        let first = plain.surface_vertices.len();
        let extra = &m.surface_indices[plain.surface_indices.len()..];
        assert_eq!(extra.len(), 2 * 8 * 3);
        for tri in extra.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| {
                assert!(i as usize >= first);
                Vec3::from(m.surface_vertices[i as usize].position)
            });
            let n = Vec3::from(m.surface_vertices[tri[0] as usize].normal);
            // Counter-clockwise seen from outside: the winding agrees with the normal.
            assert!((b - a).cross(c - a).dot(n) > 0.0);
        }
    }
}
