//! `hockle sim`: a scene's loading protocol simulated headless, its observables written to
//! CSV.

use super::scene_args::SceneArgs;
use super::values::positive_count;
use crate::observe::CSV_HEADER;
use crate::progress::Progress;
use crate::scenario::Scene;
use crate::simulation::Simulation;
use anyhow::{Context, bail};
use clap::Args;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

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
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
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

/// The body of [`run`] for an already resolved scene: the observables every `every`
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
