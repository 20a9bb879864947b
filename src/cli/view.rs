//! `hockle view` (and `hockle` without a subcommand): the interactive viewer ([`crate::ui`]).

use super::scene_args::SceneArgs;
use crate::scenario::Scene;
use crate::ui::ViewOptions;
use clap::Args;
use std::path::PathBuf;

/// `hockle view`: the interactive viewer.
#[derive(Clone, Debug, Default, Args)]
pub struct ViewArgs {
    /// The scene and its overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Close the window after this many frames (for scripts and CI).
    #[arg(long = "exit-after-frames", value_name = "N")]
    pub exit_after_frames: Option<u64>,
    /// Save the window's last frame to this PNG file on exit.
    #[arg(long, value_name = "FILE")]
    pub screenshot: Option<PathBuf>,
    /// Print timings to stderr: launch to first frame, each branch trace's latency after the
    /// change, and once a second the simulated time, steps and real-time factor.
    #[arg(long)]
    pub timings: bool,
}

/// Opens the viewer on `scene` (already resolved from `args.scene`).
///
/// # Errors
/// As [`crate::ui::run_viewer`]: no display, no GPU adapter, or a screenshot that cannot be
/// written.
pub fn run(args: &ViewArgs, scene: Scene) -> anyhow::Result<()> {
    crate::ui::run_viewer(
        scene,
        ViewOptions {
            exit_after_frames: args.exit_after_frames,
            screenshot: args.screenshot.clone(),
            timings: args.timings,
        },
    )
}
