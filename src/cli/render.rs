//! `hockle render`: a scene simulated to PNG frames with the matching observables CSV, by the
//! run loop and the output writer of [`crate::run`]. The run is simulated first, keeping the
//! snapshots of the frames to render (about 15 kB each at N = 100), so that one camera can
//! frame what the whole run sweeps ([`crate::render::headless::run_cameras`]).

use super::scene_args::SceneArgs;
use super::values::{Size, positive_count};
use crate::model::RodModel;
use crate::progress::Progress;
use crate::render::headless::{
    CameraMode, RUN_TUBE_RADIUS_PER_LENGTH, ViewSettings, axis_to_x, gravity_up, rotated,
    run_cameras, snapshot_image,
};
use crate::render::mesh::MeshOptions;
use crate::render::{GpuContext, Renderer};
use crate::run::{Every, OBSERVABLES_CSV, RunOutput, drive_model};
use crate::scenario::Scene;
use crate::simulation::Simulation;
use crate::snapshot::RodSnapshot;
use anyhow::Context;
use clap::Args;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// Options of [`run_render`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Folder the frames and `observables.csv` are written to (created if missing).
    pub out_dir: PathBuf,
    /// Render one frame every `every` time steps, plus the final state (0 is treated as 1).
    pub every: usize,
    /// Frame size (width, height) in pixels.
    pub size: (u32, u32),
    /// No progress bar.
    pub quiet: bool,
    /// Stop after this many frames even if the protocol is not done (then without the
    /// final state).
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

/// Runs `scene` until its protocol is done (or `opts.max_frames` frames are sampled), with
/// the run loop and the sampling rule of [`crate::run`]: frame 0 is the initial state, then
/// one frame every `opts.every` steps and the final state, to `out_dir/frame_000000.png …`,
/// with one CSV row per frame in `out_dir/observables.csv` (the file `hockle sim` writes for
/// the same scene and `--every`). The run is simulated first and rendered after; PNGs are
/// encoded on a separate thread; a progress bar goes to stderr unless `quiet`.
///
/// # Errors
/// No GPU adapter, an invalid scene, a solver failure (the frames before it are rendered and
/// kept), or an I/O failure writing the output.
pub fn run_render(scene: Scene, opts: RenderOptions) -> anyhow::Result<()> {
    run_render_with(&scene, opts, |s| {
        Simulation::new(s).context("cannot build the simulation")
    })
}

/// [`run_render`] on any [`RodModel`] (tests and demos use synthetic models); `make` builds
/// it from the scene once the output folder and the GPU are known to work.
///
/// # Errors
/// As [`run_render`].
pub fn run_render_with<M: RodModel>(
    scene: &Scene,
    opts: RenderOptions,
    make: impl FnOnce(&Scene) -> anyhow::Result<M>,
) -> anyhow::Result<()> {
    let every = Every::new(opts.every).unwrap_or(Every::STEP);
    // The folder first (a bad --out fails at once), the files once the GPU works.
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create {}", opts.out_dir.display()))?;
    let gpu = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(gpu);
    let mut model = make(scene)?;
    let mut out = RunOutput::with_frames(&opts.out_dir)?;
    let label = format!("render {}", scene.name);
    let progress = Progress::bar(scene.expected_steps(), "steps", &label, opts.quiet);

    // Simulate first, keeping the frames' snapshots turned to the run view: the fixed camera
    // frames what the whole run sweeps.
    let first = model.snapshot();
    let rot = gravity_up(&first, scene.gravity.into()).unwrap_or_else(|| axis_to_x(&first));
    let mut frames: Vec<RodSnapshot> = Vec::new();
    let simulated = drive_model(&mut model, scene, every, &progress, |m, _| {
        let snap = m.snapshot();
        out.row(&snap.observables)?;
        frames.push(rotated(&snap, rot));
        Ok(if opts.max_frames.is_some_and(|max| frames.len() >= max) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        })
    });
    out.flush()?;
    if let Some(warning) = frames
        .last()
        .and_then(|f| f.self_crossings.warning())
        .filter(|_| !opts.quiet)
    {
        eprintln!("hockle render: warning: {warning}");
    }

    // Render what was simulated (also the frames before a solver failure).
    let run = run_cameras(&frames, opts.size, opts.camera);
    progress.restart(frames.len() as u64, "frames", &label);
    let rendered = (|| -> anyhow::Result<()> {
        for (snap, camera) in frames.iter().zip(&run.cameras) {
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
            out.frame(snapshot_image(&mut renderer, snap, opts.size, &view)?)?;
            progress.inc();
        }
        Ok(())
    })();
    progress.finish();
    // A stopped encoder is reported by finish() with its own error, so that comes first.
    let written = out.finish();
    let written = match (simulated, rendered, written) {
        (_, _, Err(e)) => return Err(e.into()),
        (_, Err(e), Ok(_)) => return Err(e),
        (Err(e), Ok(()), Ok(w)) => {
            return Err(anyhow::Error::from(e).context(format!(
                "the {} frames before the failure are in {}",
                w.frames,
                opts.out_dir.display()
            )));
        }
        (Ok(_), Ok(()), Ok(w)) => w,
    };
    if !opts.quiet {
        eprintln!(
            "wrote {} frames and {OBSERVABLES_CSV} to {}",
            written.frames,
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
