//! Headless rendering: single snapshots to images, and whole simulations to PNG sequences
//! with the matching observables CSV (`hockle render`).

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
use glam::Vec3;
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
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            out_dir: PathBuf::from("frames"),
            every: 1,
            size: (1280, 720),
            quiet: false,
            max_frames: None,
        }
    }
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

/// A fixed camera and ground for a whole run, so the view does not jump from frame to frame:
/// frames a sphere about the axis between the fixed clamp and the farthest the moving
/// clamp travels (end shortening up to `d_max`): centred midway, with radius half that span
/// plus 0.15 L for the loops to the side (at least 0.55 L, where the straight rod just fits).
pub fn run_view(first: &RodSnapshot, size: (u32, u32), d_max: f64) -> ViewSettings {
    let p0 = Vec3::from(first.fixed_clamp.position.map(|x| x as f32));
    let p1 = Vec3::from(first.moving_clamp.position.map(|x| x as f32));
    let l = first.length_m as f32;
    let axis = (p1 - p0).normalize_or(Vec3::Z);
    let start = first.observables.d as f32;
    // The moving clamp travels along the axis by (d − d0)·L toward (and past) the fixed one.
    let far = p1 - axis * ((d_max as f32).max(start) - start) * l;
    let (lo, hi) = (p0.min(p1).min(far), p0.max(p1).max(far));
    let center = 0.5 * (lo + hi);
    let r = (0.5 * (hi - lo).length() + 0.15 * l).max(0.55 * l);
    let mut cam = OrbitCamera::default();
    // `fit` frames the bounding sphere of the box: a cube of half-side r/√3 has radius r.
    let half = Vec3::splat(r / 3f32.sqrt());
    let aspect = size.0 as f32 / size.1.max(1) as f32;
    cam.fit(center - half, center + half, aspect);
    ViewSettings {
        camera: Some(cam),
        mesh: MeshOptions {
            ground_z_m: Some(lo.z.min(center.z - 0.3 * l) - 0.05 * l),
            ..MeshOptions::default()
        },
        ..ViewSettings::default()
    }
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

    let writer = PngWriter::new(4)?;

    let first = sim.snapshot();
    let view = run_view(&first, opts.size, scene.loading.d_end);
    let result = (|| -> anyhow::Result<usize> {
        let mut frames = 0usize;
        let mut step = 0usize;
        let mut snap = first;
        loop {
            if step.is_multiple_of(every) {
                let img = snapshot_image(&mut renderer, &snap, opts.size, &view)?;
                let path = opts.out_dir.join(format!("frame_{frames:06}.png"));
                if !writer.send(path, img) {
                    // The writer stopped on an error; it is reported by finish().
                    anyhow::bail!("the PNG writer stopped");
                }
                writeln!(csv, "{}", snap.observables.csv_row())?;
                frames += 1;
                bar.set_message(format!("d = {:.3}", snap.observables.d));
                bar.inc(1);
                if opts.max_frames.is_some_and(|m| frames >= m) {
                    return Ok(frames);
                }
            }
            if sim.protocol_done() {
                return Ok(frames);
            }
            sim.step().map_err(|e| {
                anyhow::anyhow!("the solver failed at t = {:.4} s: {e}", snap.observables.t)
            })?;
            step += 1;
            snap = sim.snapshot();
        }
    })();
    let encoded = writer.finish();
    csv.flush().context("cannot write observables.csv")?;
    bar.finish_and_clear();
    let frames = match (result, encoded) {
        (_, Err(e)) => return Err(e.into()),
        (Err(e), Ok(_)) => return Err(e),
        (Ok(frames), Ok(_)) => frames,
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
