//! Headless rendering: single snapshots to images, and whole simulations to PNG sequences
//! with the matching observables CSV (`hockle render`).
//!
//! Framing of a run: the scene is turned so that the clamp axis (fixed → moving clamp) lies
//! along +x, the image's long side, and looked at from −y, slightly from above, with the
//! ground grid under the rod. By default ([`CameraMode::Fixed`]) the run is simulated first,
//! keeping the snapshots of the frames to render (about 15 kB each at N = 100), and one
//! camera frames the box the rod and clamps swept over the whole run; with
//! [`CameraMode::Follow`] the camera tracks each frame's box, smoothed.

use super::RenderError;
use super::camera::OrbitCamera;
use super::gpu::GpuContext;
use super::legend;
use super::mesh::{self, MeshOptions};
use super::png_writer::PngWriter;
use super::renderer::Renderer;
use crate::observe::CSV_HEADER;
use crate::scenario::Scene;
use crate::sim_thread::RodModel;
use crate::simulation::Simulation;
use crate::snapshot::RodSnapshot;
use anyhow::Context;
use glam::{Quat, Vec3};
use std::io::Write;
use std::path::PathBuf;

/// Options of [`run_render`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Folder the frames and `observables.csv` are written to (created if missing).
    pub out_dir: PathBuf,
    /// Render one frame every `every` time steps (0 is treated as 1).
    pub every: usize,
    /// Frame size (width, height) in pixels.
    pub size: (u32, u32),
    /// No progress bar.
    pub quiet: bool,
    /// Stop after this many frames even if the protocol is not done.
    pub max_frames: Option<usize>,
    /// How the camera is pointed.
    pub camera: CameraMode,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            out_dir: PathBuf::from("frames"),
            every: 1,
            size: (1280, 720),
            quiet: false,
            max_frames: None,
            camera: CameraMode::Fixed,
        }
    }
}

/// How `hockle render` points its camera.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CameraMode {
    /// One camera for the whole run, framing the box the rod swept over the run.
    #[default]
    Fixed,
    /// A camera that tracks each frame's rod, smoothed from frame to frame.
    Follow,
}

impl std::str::FromStr for CameraMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fixed" => Ok(CameraMode::Fixed),
            "follow" => Ok(CameraMode::Follow),
            _ => Err(format!("invalid camera {s:?}: expected fixed or follow")),
        }
    }
}

/// Direction of the run cameras: azimuth and elevation (rad). From −y turned 44° toward +x
/// and 34° up: the clamp axis (+x) runs across the frame, foreshortened a little, so that the
/// loops rising from it and the hairpins lying flat (d > 1) both fill more of the frame (at
/// 640×360 the fig6 rod's larger side spans a median 35 % of the frame, 22–26 % seen
/// square-on from −y).
const RUN_YAW_RAD: f32 = -std::f32::consts::FRAC_PI_2 + 0.77;
const RUN_PITCH_RAD: f32 = 0.60;
/// Drawn tube radius of run frames per rod length: a little thicker than the viewer's, so
/// the stripes stay readable in small frames.
const RUN_TUBE_RADIUS_PER_LENGTH: f32 = 0.02;
/// Free border of a run frame, as a fraction of each side.
const RUN_MARGIN: f32 = 0.025;
/// Weight of the new frame's camera in [`CameraMode::Follow`] (the rest is the previous).
const FOLLOW_WEIGHT: f32 = 0.25;

/// The rotation that lays the clamp axis of `snap` (fixed → moving clamp) along +x: the
/// shortest arc (a vertical axis is turned about y, so the x–z buckling plane stays the x–z
/// plane), then half a turn about x, so that the loops of the presets rise from the ground
/// instead of hanging toward it.
pub fn axis_to_x(snap: &RodSnapshot) -> Quat {
    let p0 = Vec3::from(snap.fixed_clamp.position.map(|x| x as f32));
    let p1 = Vec3::from(snap.moving_clamp.position.map(|x| x as f32));
    let axis = (p1 - p0).normalize_or(Vec3::Z);
    let arc = if axis.dot(Vec3::X) < -0.9999 {
        Quat::from_rotation_z(std::f32::consts::PI)
    } else {
        Quat::from_rotation_arc(axis, Vec3::X)
    };
    Quat::from_rotation_x(std::f32::consts::PI) * arc
}

/// `snap` with every position and frame turned by `rot` (body components such as κ and f
/// are unchanged).
pub fn rotated(snap: &RodSnapshot, rot: Quat) -> RodSnapshot {
    let q = glam::DQuat::from_xyzw(
        f64::from(rot.x),
        f64::from(rot.y),
        f64::from(rot.z),
        f64::from(rot.w),
    )
    .normalize();
    let v = |a: [f64; 3]| (q * glam::DVec3::from(a)).to_array();
    let pose = |p: &crate::snapshot::Pose| crate::snapshot::Pose {
        position: v(p.position),
        axes: p.axes.map(v),
    };
    RodSnapshot {
        centerline: snap.centerline.iter().map(|&p| v(p)).collect(),
        frames: snap.frames.iter().map(|f| f.map(v)).collect(),
        fixed_clamp: pose(&snap.fixed_clamp),
        moving_clamp: pose(&snap.moving_clamp),
        ..snap.clone()
    }
}

/// Points that outline the tube and the clamps of `snap` (m): every other centerline node
/// and the clamp positions, each with its six neighbours at the clamp blocks' half size.
fn outline(snap: &RodSnapshot) -> Vec<Vec3> {
    let r = 2.6
        * mesh::tube_radius_m(
            snap,
            &MeshOptions {
                tube_radius_per_length: RUN_TUBE_RADIUS_PER_LENGTH,
                ..MeshOptions::default()
            },
        );
    let n = snap.centerline.len();
    snap.centerline
        .iter()
        .enumerate()
        .filter(|&(i, _)| i % 2 == 0 || i + 1 == n)
        .map(|(_, p)| p)
        .chain([&snap.fixed_clamp.position, &snap.moving_clamp.position])
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .map(|p| Vec3::from(p.map(|x| x as f32)))
        .flat_map(|p| [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z].map(|d| p + r * d))
        .collect()
}

/// The run camera showing every point of `points` in an image of `size`.
fn run_camera(points: &[Vec3], size: (u32, u32)) -> OrbitCamera {
    let mut cam = OrbitCamera {
        yaw_rad: RUN_YAW_RAD,
        pitch_rad: RUN_PITCH_RAD,
        ..OrbitCamera::default()
    };
    cam.fit_points(points, size.0 as f32 / size.1.max(1) as f32, RUN_MARGIN);
    cam
}

/// The cameras of a run's frames (already turned by [`axis_to_x`]) in images of `size` and
/// the ground under all of them: one camera for all under [`CameraMode::Fixed`], framing
/// every frame's rod and clamps; one per frame under [`CameraMode::Follow`].
pub fn run_cameras(frames: &[RodSnapshot], size: (u32, u32), mode: CameraMode) -> RunView {
    let outlines: Vec<Vec<Vec3>> = frames.iter().map(outline).collect();
    let all: Vec<Vec3> = outlines.iter().flatten().copied().collect();
    let Some((lo, hi)) = super::camera::bounds(all.iter().copied()) else {
        return RunView {
            cameras: vec![OrbitCamera::default(); frames.len()],
            ground_z_m: 0.0,
            grid_box: (Vec3::ZERO, Vec3::ZERO),
        };
    };
    let l = frames.first().map_or(1.0, |f| f.length_m as f32);
    let ground_z_m = lo.z - 0.05 * l;
    let cameras = match mode {
        CameraMode::Fixed => vec![run_camera(&all, size); frames.len()],
        CameraMode::Follow => {
            let mut out: Vec<OrbitCamera> = Vec::with_capacity(frames.len());
            for pts in &outlines {
                let want = if pts.is_empty() {
                    out.last().copied().unwrap_or_default()
                } else {
                    run_camera(pts, size)
                };
                let cam = match out.last() {
                    None => want,
                    Some(prev) => OrbitCamera {
                        target: prev.target.lerp(want.target, FOLLOW_WEIGHT),
                        // Smoothed, but never closer than this frame needs.
                        distance_m: (prev.distance_m
                            + FOLLOW_WEIGHT * (want.distance_m - prev.distance_m))
                            .max(want.distance_m),
                        ..want
                    },
                };
                out.push(cam);
            }
            out
        }
    };
    RunView {
        cameras,
        ground_z_m,
        grid_box: (lo, hi),
    }
}

/// The cameras and the ground of a run's frames ([`run_cameras`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RunView {
    /// One camera per frame (all equal under [`CameraMode::Fixed`]).
    pub cameras: Vec<OrbitCamera>,
    /// Height of the ground grid under the whole run (m).
    pub ground_z_m: f32,
    /// The box the grid is laid under: what the run swept (m).
    pub grid_box: (Vec3, Vec3),
}

/// Parses a frame size `WxH` (also `W×H`), e.g. for `--size 1280x720`.
///
/// # Errors
/// A message naming the expected form when `s` is not two positive integers.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("invalid size {s:?}: expected WIDTHxHEIGHT in pixels, e.g. 1280x720");
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok((w, h))
}

/// How a snapshot is looked at and coloured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewSettings {
    /// The camera; `None` fits the view to the snapshot's bounding box from the default
    /// direction.
    pub camera: Option<OrbitCamera>,
    /// What is built and how it is coloured.
    pub mesh: MeshOptions,
    /// Draw the colour bar and its range into the image (not for [`ColorBy::Plain`](super::ColorBy::Plain)).
    pub legend: bool,
    /// Paint the material-frame stripes.
    pub stripes: bool,
}

impl Default for ViewSettings {
    fn default() -> Self {
        ViewSettings {
            camera: None,
            mesh: MeshOptions::default(),
            legend: true,
            stripes: true,
        }
    }
}

/// The camera that `settings` resolves to for `snap` in an image of `size`.
pub fn resolve_camera(
    snap: &RodSnapshot,
    size: (u32, u32),
    settings: &ViewSettings,
) -> OrbitCamera {
    if let Some(cam) = settings.camera {
        return cam;
    }
    let mut cam = OrbitCamera::default();
    let m = mesh::build(
        snap,
        &MeshOptions {
            grid: false,
            ..settings.mesh
        },
    );
    cam.fit(m.bounds.0, m.bounds.1, size.0 as f32 / size.1.max(1) as f32);
    cam
}

/// Renders one snapshot on an existing renderer.
///
/// # Errors
/// As [`Renderer::draw_to_image`].
pub fn snapshot_image(
    renderer: &mut Renderer,
    snap: &RodSnapshot,
    size: (u32, u32),
    settings: &ViewSettings,
) -> Result<image::RgbaImage, RenderError> {
    let camera = resolve_camera(snap, size, settings);
    let m = mesh::build(snap, &settings.mesh);
    renderer.stripes = settings.stripes;
    let mut img = renderer.draw_to_image(&m, &camera, size)?;
    if settings.legend
        && let Some(scale) = m.scale
    {
        legend::draw_color_bar(&mut img, &scale);
    }
    Ok(img)
}

/// Renders one snapshot offscreen on a fresh device (the first frame compiles the shaders;
/// keep a [`Renderer`] and call [`snapshot_image`] for many frames).
///
/// # Errors
/// [`RenderError::NoAdapter`] without any adapter, and as [`snapshot_image`].
pub fn render_snapshot_to_image(
    snap: &RodSnapshot,
    size: (u32, u32),
    settings: &ViewSettings,
) -> Result<image::RgbaImage, RenderError> {
    let mut renderer = Renderer::new(GpuContext::new_headless()?);
    snapshot_image(&mut renderer, snap, size, settings)
}

/// Estimated number of time steps of the scene's protocol (for the progress bar).
fn estimated_steps(scene: &Scene) -> u64 {
    let l = &scene.loading;
    let travel = l.d_end.abs() * scene.rod.length_m * if l.return_sweep { 2.0 } else { 1.0 };
    let secs = l.hold_s + travel / l.rate_m_per_s.max(1e-12);
    (secs / scene.numerics.dt_s.max(1e-12))
        .ceil()
        .clamp(1.0, 1e12) as u64
}

/// Runs `scene` until its protocol is done (or `opts.max_frames` frames are written),
/// rendering a frame every `opts.every` steps (the initial state is frame 0) to
/// `out_dir/frame_000000.png …` and one CSV row per frame to `out_dir/observables.csv`.
/// PNGs are encoded on a separate thread; a progress bar goes to stderr unless `quiet`.
///
/// # Errors
/// No GPU adapter, an invalid scene, a solver failure (frames so far are kept), or an I/O
/// failure writing the output.
pub fn run_render(scene: Scene, opts: RenderOptions) -> anyhow::Result<()> {
    // Build the simulation only once the output folder and the GPU are known to work.
    run_render_with(&scene, opts, |s| {
        Simulation::new(s).context("cannot build the simulation")
    })
}

/// [`run_render`] on any [`RodModel`] (tests and demos use synthetic models); `make` builds
/// it from the scene after the output folder and the GPU are set up.
///
/// # Errors
/// As [`run_render`].
pub fn run_render_with<M: RodModel>(
    scene: &Scene,
    opts: RenderOptions,
    make: impl FnOnce(&Scene) -> anyhow::Result<M>,
) -> anyhow::Result<()> {
    let every = opts.every.max(1);
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create {}", opts.out_dir.display()))?;
    let gpu = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(gpu);
    let mut sim = make(scene)?;
    let csv_path = opts.out_dir.join("observables.csv");
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(&csv_path)
            .with_context(|| format!("cannot create {}", csv_path.display()))?,
    );
    writeln!(csv, "{CSV_HEADER}")?;

    let total_frames = opts
        .max_frames
        .map_or(estimated_steps(scene) / every as u64 + 1, |m| m as u64);
    let bar = if opts.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(total_frames);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len} frames ({per_sec}, eta {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    };

    // Simulate first, keeping the frames' snapshots turned to the run view: the fixed camera
    // frames what the whole run sweeps.
    let first = sim.snapshot();
    let rot = axis_to_x(&first);
    let mut frames: Vec<RodSnapshot> = Vec::new();
    let simulated = (|| -> anyhow::Result<()> {
        let mut step = 0usize;
        let mut snap = first;
        loop {
            if step.is_multiple_of(every) {
                writeln!(csv, "{}", snap.observables.csv_row())?;
                frames.push(rotated(&snap, rot));
                bar.set_message(format!("simulating, d = {:.3}", snap.observables.d));
                bar.inc(1);
                if opts.max_frames.is_some_and(|m| frames.len() >= m) {
                    return Ok(());
                }
            }
            if sim.protocol_done() {
                return Ok(());
            }
            sim.step().map_err(|e| {
                anyhow::anyhow!("the solver failed at t = {:.4} s: {e}", snap.observables.t)
            })?;
            step += 1;
            snap = sim.snapshot();
        }
    })();
    csv.flush().context("cannot write observables.csv")?;

    // Render what was simulated (also the frames before a solver failure).
    let run = run_cameras(&frames, opts.size, opts.camera);
    bar.set_length(frames.len() as u64);
    bar.set_position(0);
    bar.set_message("rendering");
    let writer = PngWriter::new(4)?;
    let rendered = (|| -> anyhow::Result<usize> {
        for (i, (snap, camera)) in frames.iter().zip(&run.cameras).enumerate() {
            let view = ViewSettings {
                camera: Some(*camera),
                mesh: MeshOptions {
                    ground_z_m: Some(run.ground_z_m),
                    grid_box: Some(run.grid_box),
                    tube_radius_per_length: RUN_TUBE_RADIUS_PER_LENGTH,
                    ..MeshOptions::default()
                },
                ..ViewSettings::default()
            };
            let img = snapshot_image(&mut renderer, snap, opts.size, &view)?;
            let path = opts.out_dir.join(format!("frame_{i:06}.png"));
            if !writer.send(path, img) {
                // The writer stopped on an error; it is reported by finish().
                anyhow::bail!("the PNG writer stopped");
            }
            bar.inc(1);
        }
        Ok(frames.len())
    })();
    let encoded = writer.finish();
    bar.finish_and_clear();
    let frames = match (simulated, rendered, encoded) {
        (_, _, Err(e)) => return Err(e.into()),
        (_, Err(e), Ok(_)) | (Err(e), Ok(_), Ok(_)) => return Err(e),
        (Ok(()), Ok(frames), Ok(_)) => frames,
    };
    if !opts.quiet {
        eprintln!(
            "wrote {frames} frames and observables.csv to {}",
            opts.out_dir.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert_eq!(parse_size("333×217"), Ok((333, 217)));
        assert!(parse_size("0x5").is_err());
        assert!(parse_size("1280").is_err());
        assert!(parse_size("axb").is_err());
    }
}
