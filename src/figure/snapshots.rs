//! Rod snapshots for Fig. 5 and 10(a): a camera shared by all the snapshots of a panel row
//! (so that shapes compare), headless renders on one [`Renderer`], rows of renders pasted
//! into a [`Canvas`] with a caption under each, and the centerlines as CSV rows.

use super::plot::Canvas;
use crate::render::headless::{ViewSettings, snapshot_image};
use crate::render::mesh::MeshOptions;
use crate::render::{GpuContext, OrbitCamera, Renderer};
use crate::snapshot::RodSnapshot;
use anyhow::Context;
use glam::Vec3;
use std::fmt::Write as _;

/// A camera direction: azimuth from +x and elevation (rad), as [`OrbitCamera`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction {
    /// Azimuth about +z from +x (rad).
    pub yaw_rad: f32,
    /// Elevation (rad).
    pub pitch_rad: f32,
}

/// Nearly face-on to the x–z plane, where the rod buckles first (slightly from above).
pub const SIDE: Direction = Direction {
    yaw_rad: -1.35,
    pitch_rad: 0.2,
};

/// Oblique: the out-of-plane rotation of the loop shows as a turn of its plane.
pub const OBLIQUE: Direction = Direction {
    yaw_rad: -0.85,
    pitch_rad: 0.45,
};

/// Down the clamp axis (+z, world up): the loop's plane seen edge-on turns by φ's azimuth.
pub const ALONG_AXIS: Direction = Direction {
    yaw_rad: -std::f32::consts::FRAC_PI_2,
    pitch_rad: 1.5,
};

/// Serializes device creation, drawing and teardown across the figures that `all` runs in
/// parallel (Fig. 5 and 10): one software rasterizer is busy enough, and lavapipe does not
/// survive one device being destroyed while another draws (a CI run of `figure all` ended
/// in "double free or corruption" after both figures were done).
static GPU_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn gpu_lock() -> std::sync::MutexGuard<'static, ()> {
    GPU_LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn vec3(p: &[f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

/// One view of all of `snaps` from `dir` in images of `size`: the camera frames the box of
/// every centerline and clamp; the ground grid (if `grid`) lies just under that box.
pub fn shared_view(
    snaps: &[&RodSnapshot],
    size: (u32, u32),
    dir: Direction,
    grid: bool,
) -> ViewSettings {
    let points = snaps.iter().flat_map(|s| {
        s.centerline
            .iter()
            .chain([&s.fixed_clamp.position, &s.moving_clamp.position])
            .map(vec3)
    });
    let (lo, hi) = crate::render::camera::bounds(points).unwrap_or((Vec3::ZERO, Vec3::ONE));
    let l = snaps.first().map_or(1.0, |s| s.length_m as f32);
    let pad = Vec3::splat(0.04 * l);
    let mut camera = OrbitCamera {
        yaw_rad: dir.yaw_rad,
        pitch_rad: dir.pitch_rad,
        ..OrbitCamera::default()
    };
    camera.fit(lo - pad, hi + pad, size.0 as f32 / size.1.max(1) as f32);
    // `fit` frames the box's bounding sphere; a box is smaller than that from any side.
    camera.distance_m *= 0.9;
    ViewSettings {
        camera: Some(camera),
        mesh: MeshOptions {
            grid,
            ground_z_m: Some(lo.z - 0.06 * l),
            ..MeshOptions::default()
        },
        legend: false,
        ..ViewSettings::default()
    }
}

/// An offscreen renderer whose creation, drawing ([`render`]) and drop hold [`GPU_LOCK`].
pub struct SerializedRenderer(Option<Renderer>);

impl Drop for SerializedRenderer {
    fn drop(&mut self) {
        let _guard = gpu_lock();
        drop(self.0.take());
    }
}

/// An offscreen renderer, made before the runs so that a machine without any adapter
/// fails at once.
///
/// # Errors
/// No GPU adapter (the message says how to install lavapipe).
pub fn renderer() -> anyhow::Result<SerializedRenderer> {
    let _guard = gpu_lock();
    let gpu = GpuContext::new_headless()
        .context("this figure renders the rod offscreen and needs a GPU adapter")?;
    Ok(SerializedRenderer(Some(Renderer::new(gpu))))
}

/// Renders each `(snapshot, view)` offscreen at `size` on `renderer`.
///
/// # Errors
/// A failed render (naming the snapshot).
pub fn render(
    renderer: &mut SerializedRenderer,
    jobs: &[(&RodSnapshot, &ViewSettings)],
    size: (u32, u32),
) -> anyhow::Result<Vec<image::RgbaImage>> {
    let _guard = gpu_lock();
    let renderer = renderer
        .0
        .as_mut()
        .context("the renderer is gone (dropped)")?;
    jobs.iter()
        .enumerate()
        .map(|(i, (snap, view))| {
            snapshot_image(renderer, snap, size, view)
                .with_context(|| format!("cannot render snapshot {}", i + 1))
        })
        .collect()
}

/// Pastes `images` left to right starting at `(x, y)`, each `size`, with `captions[i]`
/// centred-left under image i (a `caption_h`-px strip).
///
/// # Errors
/// Drawing a caption fails.
pub fn paste_row(
    canvas: &mut Canvas,
    images: &[image::RgbaImage],
    captions: &[String],
    (x, y): (u32, u32),
    size: (u32, u32),
    caption_h: u32,
) -> anyhow::Result<()> {
    for (i, img) in images.iter().enumerate() {
        let x_i = x + i as u32 * size.0;
        canvas.paste(img, x_i, y);
        if let Some(text) = captions.get(i) {
            canvas
                .label(
                    text,
                    x_i as i32 + 8,
                    (y + size.1) as i32 + 4,
                    (caption_h * 2 / 3).max(10),
                )
                .map_err(|e| anyhow::anyhow!("cannot draw a caption: {e}"))?;
        }
    }
    Ok(())
}

/// CSV rows `{prefix},node,s,x,y,z` of the centerline of `snap` (s and positions in m).
pub fn centerline_rows(text: &mut String, prefix: &str, snap: &RodSnapshot) {
    let n = snap.centerline.len();
    let ds = if n > 1 {
        snap.length_m / (n - 1) as f64
    } else {
        0.0
    };
    for (i, p) in snap.centerline.iter().enumerate() {
        let _ = writeln!(
            text,
            "{prefix},{i},{:.6},{:.8},{:.8},{:.8}",
            i as f64 * ds,
            p[0],
            p[1],
            p[2]
        );
    }
}
