//! The `hockle` command: viewer, headless simulation and rendering (README.md, "Commands").

use hockle::render_run::RenderOptions;
use hockle::ui::ViewOptions;
use std::process::ExitCode;

fn main() -> ExitCode {
    hockle::cli::main_entry(
        |args, scene| {
            hockle::ui::run_viewer(
                scene,
                ViewOptions {
                    exit_after_frames: args.exit_after_frames,
                    screenshot: args.screenshot.clone(),
                },
            )
        },
        |args, scene| {
            let max_frames = match args.max_frames {
                Some(n) => Some(usize::try_from(n)?),
                None => None,
            };
            hockle::render_run::run_render(
                scene,
                RenderOptions {
                    out_dir: args.out.clone(),
                    every: args.every,
                    size: (args.size.width, args.size.height),
                    quiet: args.scene.quiet,
                    max_frames,
                    camera: args.camera,
                },
            )
        },
    )
}
