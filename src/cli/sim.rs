//! `hockle sim`: a scene's loading protocol simulated headless, its observables written to
//! CSV by the run loop of [`crate::run`] (its sampling rule: the initial state, every K-th
//! step, the final state).

use super::scene_args::SceneArgs;
use super::values::positive_count;
use crate::run::{Every, RunError, RunOutput, drive};
use crate::scenario::Scene;
use anyhow::Context;
use clap::Args;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// `hockle sim`: headless simulation to CSV.
#[derive(Clone, Debug, Args)]
pub struct SimArgs {
    /// The scene and its overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output CSV file (columns t,d,P,T,U,U_b,U_t,phi,Tw,Wr,closure,newton_iters,contacts,
    /// contact_force,floor_force,floor_friction,W_c).
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Write one row every K time steps (the initial and the final state are always written).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = positive_count())]
    pub every: usize,
    /// Also write the centerline of every sampled state to this CSV (columns t,s,x,y,z: one
    /// row per node per output time, inertial frame, m; the times of --csv).
    #[arg(long, value_name = "OUT.csv")]
    pub shapes: Option<PathBuf>,
}

/// `hockle sim`: resolves the scene, runs the protocol until
/// [`crate::simulation::Simulation::protocol_done`], and writes the CSV header, the initial
/// state (t = 0), one row every `every` steps and the final state. On a solver error the
/// rows computed so far are written and flushed, and the error is returned with the step
/// and time at which it happened.
///
/// # Errors
/// An invalid scene or override, a CSV that cannot be written, or a failed step.
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    let scene = args.scene.resolve()?;
    simulate(
        &scene,
        &args.csv,
        args.shapes.as_deref(),
        args.every,
        args.scene.quiet,
    )
}

/// The body of [`run`] for an already resolved scene: the observables of the states the
/// sampling rule picks to `csv` (columns of [`crate::observe::CSV_HEADER`]).
///
/// # Errors
/// As [`run`]; `every` = 0 is refused before the file is created.
pub fn simulate_to_csv(scene: &Scene, csv: &Path, every: usize, quiet: bool) -> anyhow::Result<()> {
    simulate(scene, csv, None, every, quiet)
}

/// [`simulate_to_csv`], and with `shapes` the centerline of the same samples to that file
/// ([`RunOutput::with_shapes`]: columns `t,s,x,y,z`, inertial, m).
///
/// # Errors
/// As [`simulate_to_csv`], or a shapes file that cannot be written.
pub fn simulate(
    scene: &Scene,
    csv: &Path,
    shapes: Option<&Path>,
    every: usize,
    quiet: bool,
) -> anyhow::Result<()> {
    if Every::new(every).is_none() {
        return Err(RunError::ZeroEvery.into());
    }
    let mut out = RunOutput::csv(csv)?;
    if let Some(path) = shapes {
        out = out.with_shapes(path)?;
    }
    // What the crossing watch had found at the last sample (self-contact off).
    let mut crossings = hockle_core::contact::crossings::SelfCrossings::default();
    let run = drive(
        scene,
        every,
        quiet,
        &format!("sim {}", scene.name),
        |sim, _| {
            crossings = sim.self_crossings();
            let observables = sim.observables();
            out.row(&observables)?;
            if out.has_shapes() {
                let positions = sim.centerline().positions.iter().map(|p| [p.x, p.y, p.z]);
                out.shape(observables.t, sim.solver().ds(), positions)?;
            }
            Ok(ControlFlow::Continue(()))
        },
    );
    let rows = out.rows();
    out.finish()?;
    // A failure says it itself (`StepFailure::passed_through`).
    if let Some(warning) = crossings.warning().filter(|_| !quiet && run.is_ok()) {
        eprintln!("hockle sim: warning: {warning}");
    }
    match run {
        Ok(summary) => {
            if !quiet {
                eprintln!(
                    "hockle sim: {} steps, t = {:.3} s, {rows} rows written to {}",
                    summary.steps,
                    summary.t_end_s,
                    csv.display()
                );
            }
            Ok(())
        }
        Err(e) => Err(anyhow::Error::from(e)).with_context(|| {
            format!(
                "the {rows} rows computed before the failure are in {}",
                csv.display()
            )
        }),
    }
}
