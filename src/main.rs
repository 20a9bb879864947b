//! The `hockle` command: viewer, headless simulation and rendering (DESIGN.md §5).

use std::process::ExitCode;

fn main() -> ExitCode {
    hockle::cli::main_entry(
        |_args, _scene| anyhow::bail!("the viewer is not part of this build yet"),
        |_args, _scene| anyhow::bail!("the headless renderer is not part of this build yet"),
    )
}
