//! The command line (README.md, "Commands"): `hockle [view|sim|render] [SCENE.toml] [overrides]` and
//! `hockle bench [--quick] [--out DIR]`.
//!
//! This module parses the command line (clap derive), resolves the scene (file or preset,
//! then the overrides, re-validated so that an error names the flag), and runs the headless
//! `sim` command. The viewer and the renderer live elsewhere: [`main_entry`] takes them as
//! closures, so `main.rs` is just
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     hockle::cli::main_entry(
//!         |args, scene| todo!("open the viewer on `scene`"),
//!         |args, scene| todo!("render `scene` to args.out"),
//!     )
//! }
//! ```
//!
//! `render` can reuse the loop of `sim`: [`drive`] runs a scene's protocol with progress and
//! error context and calls back every K steps, and [`CsvOut`] writes `observables.csv`.
//!
//! Errors are reported once, at this edge, with `anyhow` context: `error: …` on stderr and a
//! non-zero exit status, never a panic.

use crate::observe::CSV_HEADER;
use crate::progress::Progress;
use crate::rod::{DisturbanceKind, RodParams};
use crate::scenario::{InvalidField, PRESET_NAMES, Scene, SceneError};
use crate::simulation::Simulation;
use crate::solver::DtMode;
use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;
use std::time::Instant;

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
    Equilibrium(crate::equilibrium_cli::EquilibriumArgs),
}

/// Which scene to use and the overrides every command accepts.
#[derive(Clone, Debug, Default, Args)]
pub struct SceneArgs {
    /// Scene file (TOML); without it and without --preset, the paper's benchmark scene.
    #[arg(value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// A built-in scene from assets/presets/ instead of a file.
    #[arg(long, value_name = "NAME", conflicts_with = "scene",
          value_parser = clap::builder::PossibleValuesParser::new(PRESET_NAMES.iter().copied()))]
    pub preset: Option<String>,
    /// Initial twist R carried by the straight rod (full turns).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub twist: Option<f64>,
    /// Tension–torsion coupling factor k_c (eq. 20; > 0 left-handed).
    #[arg(long, value_name = "KC", allow_negative_numbers = true)]
    pub coupling: Option<f64>,
    /// End-shortening rate |ḋ| (m/s).
    #[arg(long, value_name = "DDOT", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Final end shortening d (normalized by L), in (0, 2).
    #[arg(long = "d-end", value_name = "D", allow_negative_numbers = true)]
    pub d_end: Option<f64>,
    /// Sweep back to d = 0 after reaching d-end.
    #[arg(long = "return")]
    pub return_sweep: bool,
    /// Time step Δt (s).
    #[arg(long, value_name = "DT", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Grid step Δs (m); must divide the rod length.
    #[arg(long, value_name = "DS", allow_negative_numbers = true)]
    pub ds: Option<f64>,
    /// Generalized-α spectral radius ρ∞ in [0, 1] (1: no numerical dissipation).
    #[arg(long = "rho-inf", value_name = "RHO", allow_negative_numbers = true)]
    pub rho_inf: Option<f64>,
    /// How steps are chosen: hybrid (steps of Δt, error-controlled substeps where one
    /// fails), fixed (steps of Δt only, the paper's protocol) or adaptive (every step
    /// error-controlled; Δt is the output interval).
    #[arg(long = "dt-mode", value_name = "MODE", value_parser = parse_dt_mode)]
    pub dt_mode: Option<DtMode>,
    /// Tolerance of the adaptive steps' local error estimate (scaled units).
    #[arg(long = "error-tol", value_name = "TOL", allow_negative_numbers = true)]
    pub error_tol: Option<f64>,
    /// Random disturbance flow: planar, spatial or none (Appendix 5).
    #[arg(long, value_name = "KIND")]
    pub disturbance: Option<DisturbanceKind>,
    /// Seed of the random disturbance.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// No progress bar or summary on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parses `--dt-mode`.
fn parse_dt_mode(s: &str) -> Result<DtMode, String> {
    s.parse()
}

/// The flag that overrides the scene key `key`, if that flag was given.
fn flag_for(args: &SceneArgs, key: &str) -> Option<&'static str> {
    let (flag, given) = match key {
        "loading.twist" => ("--twist", args.twist.is_some()),
        "rod.coupling" => ("--coupling", args.coupling.is_some()),
        "loading.rate" => ("--rate", args.rate.is_some()),
        "loading.d_end" => ("--d-end", args.d_end.is_some()),
        "numerics.dt" => ("--dt", args.dt.is_some()),
        "rod.ds" | "rod.intervals" => ("--ds", args.ds.is_some()),
        "numerics.rho_inf" => ("--rho-inf", args.rho_inf.is_some()),
        "numerics.error_tol" => ("--error-tol", args.error_tol.is_some()),
        _ => return None,
    };
    given.then_some(flag)
}

impl SceneArgs {
    /// Loads the scene (file, preset, or the default scene), applies the overrides and
    /// validates the result. An invalid override is reported by its flag, e.g.
    /// `--dt: -0.1 must be a positive time step in s`.
    pub fn resolve(&self) -> Result<Scene, SceneError> {
        let mut scene = match (&self.scene, &self.preset) {
            (Some(path), _) => Scene::load(path)?,
            (None, Some(name)) => Scene::preset(name)?,
            (None, None) => Scene::preset("default")?,
        };
        self.apply_overrides(&mut scene)?;
        Ok(scene)
    }

    /// Applies the overrides to `scene` and re-validates it.
    pub fn apply_overrides(&self, scene: &mut Scene) -> Result<(), SceneError> {
        let flag_error = |flag: &str, reason: String| SceneError::Override {
            flag: flag.to_owned(),
            reason,
        };
        if let Some(r) = self.twist {
            scene.loading.twist_turns = r;
        }
        if let Some(kc) = self.coupling {
            scene.rod.coupling = kc;
        }
        if let Some(rate) = self.rate {
            scene.loading.rate_m_per_s = rate;
        }
        if let Some(d) = self.d_end {
            scene.loading.d_end = d;
        }
        if self.return_sweep {
            scene.loading.return_sweep = true;
        }
        if let Some(dt) = self.dt {
            scene.numerics.dt_s = dt;
        }
        if let Some(ds) = self.ds {
            scene.rod.intervals = RodParams::intervals_for_ds(scene.rod.length_m, ds).map_err(
                |crate::rod::RodError::Invalid { reason, .. }| flag_error("--ds", reason),
            )?;
        }
        if let Some(rho) = self.rho_inf {
            scene.numerics.rho_inf = rho;
        }
        if let Some(mode) = self.dt_mode {
            scene.numerics.dt_mode = mode;
        }
        if let Some(tol) = self.error_tol {
            scene.numerics.error_tol = tol;
        }
        if let Some(kind) = self.disturbance {
            if kind != DisturbanceKind::None && scene.fluid.is_none() {
                return Err(flag_error(
                    "--disturbance",
                    format!(
                        "the disturbance acts through the fluid, which scene '{}' disables \
                         ([fluid] enabled = false)",
                        scene.name
                    ),
                ));
            }
            scene.disturbance.kind = kind;
        }
        if let Some(seed) = self.seed {
            scene.disturbance.seed = seed;
        }
        scene
            .validate()
            .map_err(|InvalidField { key, reason }| match flag_for(self, &key) {
                Some(flag) => flag_error(flag, reason),
                None => SceneError::Invalid {
                    origin: format!("scene '{}'", scene.name),
                    key,
                    reason,
                },
            })
    }
}

/// Image size `WIDTHxHEIGHT` in pixels, e.g. `1280x720`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
}

/// The largest width or height accepted (px).
pub const MAX_IMAGE_SIDE: u32 = 16_384;

impl FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let usage = || format!("'{s}' is not WIDTHxHEIGHT in pixels (e.g. 1280x720)");
        let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(usage)?;
        let side = |v: &str| -> Result<u32, String> {
            let n: u32 = v.trim().parse().map_err(|_| usage())?;
            if n == 0 || n > MAX_IMAGE_SIDE {
                return Err(format!(
                    "'{s}': each side must be between 1 and {MAX_IMAGE_SIDE} pixels"
                ));
            }
            Ok(n)
        };
        Ok(Size {
            width: side(w)?,
            height: side(h)?,
        })
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// A positive count (≥ 1) parser for `--every`.
fn positive_count() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
}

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
}

/// `hockle sim`: headless simulation to CSV.
#[derive(Clone, Debug, Args)]
pub struct SimArgs {
    /// The scene and its overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output CSV file (columns t,d,P,T,U,U_b,U_t,phi,Tw,Wr,closure,newton_iters).
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Write one row every K time steps (the initial and the final state are always written).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = positive_count())]
    pub every: usize,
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
    pub camera: crate::render::headless::CameraMode,
}

/// `hockle bench`: the work–precision study ([`crate::bench`]).
#[derive(Clone, Debug, Args)]
pub struct BenchArgs {
    /// The short study (under a minute, for CI): fewer refinements, 10⁴-step long runs and
    /// no Fig. 7 protocol.
    #[arg(long)]
    pub quick: bool,
    /// Output directory for `work_precision.csv` and `work_precision_<problem>.png`.
    #[arg(long, value_name = "DIR", default_value = "bench-out")]
    pub out: PathBuf,
    /// No progress bar or summary on stderr (the table still goes to stdout).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `hockle figure N|all`: the paper's figures ([`crate::figure`]).
#[derive(Clone, Debug, Args)]
pub struct FigureArgs {
    /// The figure number (4, 5, 6, 7, 8, 9, 10, 11) or `all`.
    #[arg(value_name = "N|all")]
    pub number: crate::figure::Selection,
    /// Output directory for figN.png and figN.csv.
    #[arg(long, value_name = "DIR", default_value = "figures")]
    pub out: PathBuf,
    /// Samples along Fig. 9's horizontal axis.
    #[arg(long, default_value_t = 201, value_parser = positive_count())]
    pub samples: usize,
    /// Coarse time and grid steps and small renders (CI): seconds per figure.
    #[arg(long)]
    pub reduced: bool,
    /// No progress bar or timing summary on stderr (the file paths still go to stdout).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `hockle figure N|all`: writes the figure(s) and their CSVs, printing the paths (and, for
/// `all`, each figure's wall time); with `all`, every figure is attempted and the command
/// fails at the end if any failed.
pub fn run_figure(args: &FigureArgs) -> anyhow::Result<()> {
    use crate::figure::{FigureOptions, Selection};
    let rod = crate::rod::RodParams::default();
    let opts = FigureOptions {
        out: args.out.clone(),
        reduced: args.reduced,
        samples: args.samples,
        c_over_a: rod.reference_torsional_stiffness() / rod.reference_bending_stiffness(),
    };
    let print = |outcome: &crate::figure::Outcome| {
        for f in &outcome.files {
            println!("{}", f.display());
        }
        for note in &outcome.notes {
            println!("  {note}");
        }
    };
    match args.number {
        Selection::One(n) => {
            let started = Instant::now();
            let outcome = crate::figure::make(n, &opts)?;
            print(&outcome);
            if !args.quiet {
                eprintln!("fig{n}: {:.2} s", started.elapsed().as_secs_f64());
            }
            Ok(())
        }
        Selection::All => {
            let started = Instant::now();
            let reports = crate::figure::make_all(&opts, args.quiet);
            let mut failed = Vec::new();
            for r in &reports {
                match &r.outcome {
                    Ok(outcome) => print(outcome),
                    Err(e) => {
                        eprintln!("error: {e:#}");
                        failed.push(r.figure);
                    }
                }
            }
            if !args.quiet {
                for r in &reports {
                    let state = if r.outcome.is_ok() { "ok" } else { "FAILED" };
                    eprintln!(
                        "fig{:<3} {:>8.2} s  {state}",
                        r.figure,
                        r.wall.as_secs_f64()
                    );
                }
                eprintln!("all figures: {:.2} s wall", started.elapsed().as_secs_f64());
            }
            if failed.is_empty() {
                Ok(())
            } else {
                bail!("figures {failed:?} failed")
            }
        }
    }
}

/// `hockle bench`: runs the study and writes its outputs to `args.out`.
pub fn run_bench(args: &BenchArgs) -> anyhow::Result<()> {
    crate::bench::run(&crate::bench::BenchOptions {
        quick: args.quick,
        out: args.out.clone(),
        quiet: args.quiet,
    })
    .map(|_| ())
    .context("the work-precision study failed")
}

/// Parses the process's command line and runs it: `sim` here, `view` and `render` through
/// the given closures, which receive their arguments and the resolved scene. Prints errors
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
        Command::Sim(args) => run_sim(&args),
        Command::Bench(args) => run_bench(&args),
        Command::Figure(args) => run_figure(&args),
        Command::Equilibrium(args) => crate::equilibrium_cli::run(&args),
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

/// What a run driven by [`drive`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSummary {
    /// Time steps taken.
    pub steps: u64,
    /// Times the sampling callback was called (the initial state included).
    pub samples: u64,
    /// Simulated time reached (s).
    pub t_end_s: f64,
    /// Whether the callback stopped the run before the protocol was done.
    pub stopped_early: bool,
}

/// Runs `scene`'s loading protocol to the end ([`Simulation::protocol_done`]), calling
/// `sample(simulation, step)` on the initial state (step 0), after every `every`-th step and
/// on the final state, with a progress bar labelled `label` on stderr (unless `quiet`, and
/// only for runs longer than a second). The callback may end the run early by returning
/// `ControlFlow::Break(())` (e.g. `render --max-frames`). This is the loop shared by
/// `hockle sim` and `hockle render`.
///
/// A solver error ends the run: the error is returned with the step and time at which it
/// happened; everything sampled before it has been passed to the callback, so the caller
/// only has to flush its outputs.
pub fn drive<F>(
    scene: &Scene,
    every: usize,
    quiet: bool,
    label: &str,
    mut sample: F,
) -> anyhow::Result<RunSummary>
where
    F: FnMut(&Simulation, u64) -> anyhow::Result<ControlFlow<()>>,
{
    if every == 0 {
        bail!("--every: 0 must be a positive number of steps");
    }
    let mut sim = Simulation::new(scene)
        .with_context(|| format!("cannot set up the simulation of scene '{}'", scene.name))?;
    let mut summary = RunSummary {
        steps: 0,
        samples: 1,
        t_end_s: sim.observables().t,
        stopped_early: false,
    };
    if sample(&sim, 0)?.is_break() {
        summary.stopped_early = true;
        return Ok(summary);
    }
    let expected = scene.expected_steps();
    // A guard against a protocol that never ends (it should after `expected` steps).
    let max_steps = expected.saturating_mul(4).saturating_add(10_000);
    let progress = Progress::bar(expected, "steps", label, quiet);
    let mut last_sampled = 0;
    let mut step: u64 = 0;
    let result = loop {
        if sim.protocol_done() {
            break Ok(());
        }
        if step >= max_steps {
            break Err(anyhow::anyhow!(
                "the loading protocol of scene '{}' did not finish after {step} steps \
                 (expected {expected})",
                scene.name
            ));
        }
        let t_before = sim.observables().t;
        step += 1;
        if let Err(e) = sim.step() {
            break Err(anyhow::Error::new(e).context(format!(
                "step {step} (from t = {t_before} s, Δt = {} s) failed",
                scene.numerics.dt_s
            )));
        }
        summary.steps = step;
        summary.t_end_s = sim.observables().t;
        if step.is_multiple_of(every as u64) {
            last_sampled = step;
            summary.samples += 1;
            match sample(&sim, step) {
                Ok(ControlFlow::Continue(())) => {}
                Ok(ControlFlow::Break(())) => {
                    summary.stopped_early = true;
                    break Ok(());
                }
                Err(e) => break Err(e),
            }
        }
        progress.set(step);
    };
    progress.finish();
    result?;
    if !summary.stopped_early && last_sampled != step {
        summary.samples += 1;
        // The run is over either way; a Break here changes nothing.
        let _ = sample(&sim, step)?;
    }
    Ok(summary)
}

/// `hockle sim`: resolves the scene, runs the protocol until [`Simulation::protocol_done`],
/// and writes the CSV header, the initial state (t = 0) and one row every `every` steps
/// (plus the final state). On a solver error the rows computed so far are written and
/// flushed, and the error is returned with the step and time at which it happened.
pub fn run_sim(args: &SimArgs) -> anyhow::Result<()> {
    let scene = args.scene.resolve()?;
    simulate_to_csv(&scene, &args.csv, args.every, args.scene.quiet)
}

/// An observables CSV being written: the header on creation, then one row per call.
pub struct CsvOut {
    out: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    rows: u64,
}

impl CsvOut {
    /// Creates (truncates) `path` and writes [`CSV_HEADER`].
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create the CSV file {}", path.display()))?;
        let mut csv = CsvOut {
            out: std::io::BufWriter::new(file),
            path: path.to_owned(),
            rows: 0,
        };
        writeln!(csv.out, "{CSV_HEADER}").with_context(|| csv.write_error())?;
        Ok(csv)
    }

    fn write_error(&self) -> String {
        format!("cannot write to {}", self.path.display())
    }

    /// Appends the row of `observables`.
    pub fn row(&mut self, observables: &crate::observe::Observables) -> anyhow::Result<()> {
        writeln!(self.out, "{}", observables.csv_row()).with_context(|| self.write_error())?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written so far (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes what is buffered to the file.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.out.flush().with_context(|| self.write_error())
    }
}

/// The body of [`run_sim`] for an already resolved scene: the observables every `every`
/// steps to `csv` (m, s and the paper's normalizations, columns of [`CSV_HEADER`]).
pub fn simulate_to_csv(scene: &Scene, csv: &Path, every: usize, quiet: bool) -> anyhow::Result<()> {
    if every == 0 {
        bail!("--every: 0 must be a positive number of steps");
    }
    let mut out = CsvOut::create(csv)?;
    let run = drive(
        scene,
        every,
        quiet,
        &format!("sim {}", scene.name),
        |sim, _| {
            out.row(&sim.observables())?;
            Ok(ControlFlow::Continue(()))
        },
    );
    out.flush()?;
    match run {
        Ok(summary) => {
            if !quiet {
                eprintln!(
                    "hockle sim: {} steps, t = {:.3} s, {} rows written to {}",
                    summary.steps,
                    summary.t_end_s,
                    out.rows(),
                    csv.display()
                );
            }
            Ok(())
        }
        Err(e) => Err(e.context(format!(
            "the {} rows computed before the failure are in {}",
            out.rows(),
            csv.display()
        ))),
    }
}
