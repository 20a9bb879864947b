//! `hockle render`: a scene simulated to PNG frames with the matching observables CSV. The run is simulated first, keeping the snapshots of the frames to render (about
//! 15 kB each at N = 100), so that one camera can frame what the whole run sweeps
//! ([`hockle_render::headless::run_cameras`]).

use super::scene_args::SceneArgs;
use super::values::{Size, positive_count};
use crate::observe::CSV_HEADER;
use crate::progress::Progress;
use crate::render::headless::{
    CameraMode, RUN_TUBE_RADIUS_PER_LENGTH, ViewSettings, axis_to_x, rotated, run_cameras,
    snapshot_image,
};
use crate::render::mesh::MeshOptions;
use crate::render::png_writer::PngWriter;
use crate::render::{GpuContext, Renderer};
use crate::scenario::Scene;
use crate::sim_thread::RodModel;
use crate::simulation::Simulation;
use crate::snapshot::RodSnapshot;
use anyhow::Context;
use clap::Args;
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
    let bar = Progress::bar(
        total_frames,
        "frames",
        &format!("render {}", scene.name),
        opts.quiet,
    );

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
                bar.message(format!("simulating, d = {:.3}", snap.observables.d));
                bar.inc();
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
    bar.restart(frames.len() as u64, "frames", "rendering");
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
            bar.inc();
        }
        Ok(frames.len())
    })();
    let encoded = writer.finish();
    bar.finish();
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

/// `hockle render`: offscreen PNG frames and the matching CSV.
#[derive(Clone, Debug, Args)]
pub struct RenderArgs {
    /// The scene and its overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output directory for frame_000000.png … and observables.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Render one frame every K time steps.
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = positive_count())]
    pub every: usize,
    /// Image size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1280x720")]
    pub size: Size,
    /// Stop after this many frames.
    #[arg(long = "max-frames", value_name = "N")]
    pub max_frames: Option<u64>,
    /// Camera: `fixed` (one camera framing the whole run) or `follow` (tracks the rod).
    #[arg(long, value_name = "fixed|follow", default_value = "fixed")]
    pub camera: CameraMode,
}

impl RenderArgs {
    /// The options of [`run_render`] these arguments ask for.
    ///
    /// # Errors
    /// A `--max-frames` beyond this machine's address space.
    pub fn options(&self) -> anyhow::Result<RenderOptions> {
        let max_frames = match self.max_frames {
            Some(n) => Some(usize::try_from(n).context("--max-frames: too large")?),
            None => None,
        };
        Ok(RenderOptions {
            out_dir: self.out.clone(),
            every: self.every,
            size: (self.size.width, self.size.height),
            quiet: self.scene.quiet,
            max_frames,
            camera: self.camera,
        })
    }
}

/// `hockle render`: renders `scene` (already resolved from `args.scene`) as `args` ask.
///
/// # Errors
/// As [`run_render`].
pub fn run(args: &RenderArgs, scene: Scene) -> anyhow::Result<()> {
    run_render(scene, args.options()?)
}
