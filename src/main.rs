//! The `hockle` command: viewer, headless simulation and rendering, figures, studies
//! (README.md, "Commands").

use std::process::ExitCode;

fn main() -> ExitCode {
    hockle::cli::main_entry(hockle::cli::view::run, hockle::cli::render::run)
}
