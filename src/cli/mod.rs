//! The command line (README.md, "Commands"): `hockle [view|sim|render|equilibrium]
//! [SCENE.toml] [overrides]`, `hockle figure N|all` and `hockle bench [--quick]`.
//!
//! [`Cli`] parses the command line (clap derive); each subcommand has its module with its
//! arguments and its `run`: [`view`], [`sim`], [`render`], [`equilibrium`], [`figure`] and
//! [`bench`](mod@bench). [`scene_args`] resolves the scene (file or preset, then the overrides,
//! re-validated so that an error names the flag) and [`values`] parses the shared option
//! values. [`main_entry`] takes the viewer and the renderer as closures, so that tests can
//! dispatch `view` and `render` without a window or a GPU; `main.rs` is just
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     hockle::cli::main_entry(hockle::cli::view::run, hockle::cli::render::run)
//! }
//! ```
//!
//! Errors are reported once, at this edge, with `anyhow` context: `error: …` on stderr and a
//! non-zero exit status, never a panic.

pub mod bench;
pub mod equilibrium;
pub mod figure;
pub mod render;
pub mod scene_args;
pub mod sim;
pub mod values;
pub mod view;

pub use bench::BenchArgs;
pub use equilibrium::EquilibriumArgs;
pub use figure::FigureArgs;
pub use render::RenderArgs;
pub use scene_args::SceneArgs;
pub use sim::SimArgs;
pub use values::{MAX_IMAGE_SIDE, Size};
pub use view::ViewArgs;

use crate::scenario::Scene;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// `hockle`: nonlinear dynamics of Kirchhoff rods (Goyal, Perkins & Lee 2005).
///
/// Without a subcommand it opens the viewer (the scene options of `view` work here too).
#[derive(Debug, Parser)]
#[command(
    name = "hockle",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    /// What to do; none opens the viewer.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Viewer options when no subcommand is given.
    #[command(flatten)]
    pub view: ViewArgs,
}

impl Cli {
    /// The command to run: the subcommand, or `view` with the top-level options.
    pub fn into_command(self) -> Command {
        self.command.unwrap_or(Command::View(self.view))
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the interactive viewer on a scene.
    View(ViewArgs),
    /// Headless simulation writing the observables to CSV (no GPU needed).
    Sim(SimArgs),
    /// Offscreen PNG frames DIR/frame_000000.png … plus DIR/observables.csv.
    Render(RenderArgs),
    /// Work–precision study: error vs run time of the solver, to a table, CSV and PNGs.
    Bench(BenchArgs),
    /// Regenerate one of the paper's figures as PNG plus the CSV behind it.
    Figure(FigureArgs),
    /// Equilibrium branches of the scene's rod over the end shortening, to CSV.
    Equilibrium(EquilibriumArgs),
}

/// Parses the process's command line and runs it: `view` and `render` through the given
/// closures (which receive their arguments and the resolved scene), the others through their
/// modules' `run`. Prints errors
/// (with their context chain) to stderr and returns a failing exit status; clap's own
/// messages (usage errors, `--help`, `--version`) keep clap's exit status.
pub fn main_entry<V, R>(view: V, render: R) -> ExitCode
where
    V: FnOnce(&ViewArgs, Scene) -> anyhow::Result<()>,
    R: FnOnce(&RenderArgs, Scene) -> anyhow::Result<()>,
{
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match dispatch(cli.into_command(), view, render) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one parsed command (see [`main_entry`]).
pub fn dispatch<V, R>(command: Command, view: V, render: R) -> anyhow::Result<()>
where
    V: FnOnce(&ViewArgs, Scene) -> anyhow::Result<()>,
    R: FnOnce(&RenderArgs, Scene) -> anyhow::Result<()>,
{
    match command {
        Command::Sim(args) => sim::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Figure(args) => figure::run(&args),
        Command::Equilibrium(args) => equilibrium::run(&args),
        Command::View(args) => {
            let scene = args.scene.resolve()?;
            view(&args, scene)
        }
        Command::Render(args) => {
            let scene = args.scene.resolve()?;
            render(&args, scene)
        }
    }
}
