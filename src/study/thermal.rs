//! The `dna` problem of the study: the speed of the `dna` preset (300 nm of DNA at 300 K,
//! thermal forces, Stokes drag; docs/numerics.md §14.6), overdamped and with its inertia,
//! over the same steps and seed. A speed row: its figure is the number of relaxation times
//! of mode 1, τ₁ = ξ_n L⁴/(A (β₁L)⁴), simulated per second of wall time (issue goal: 100 at
//! N = 100); its error column is the worst closure error over the run (the thermal steps
//! are projected onto the clamps, docs/numerics.md §14.4), since one realization of noise
//! has no exact answer to be measured against.

use super::problems::record;
use super::record::{Record, StudyError};
use crate::analytic::CLAMPED_BETA1_L;
use crate::rod::InertiaModel;
use crate::scenario::Scene;
use crate::simulation::Simulation;
use std::time::Instant;

/// Steps of each run: 0.01 s of the preset's Δt = 1e-5 s, about 60 τ₁.
pub const DNA_STEPS: u64 = 1_000;

/// Runs [`DNA_STEPS`] steps of the `dna` preset with `inertia` and records the wall time,
/// and in the note τ₁ per wall second and the Newton iterations per step.
pub fn dna_speed(inertia: InertiaModel) -> Result<Record, StudyError> {
    let mut scene = Scene::preset("dna")?;
    scene.rod.inertia_model = inertia;
    let sweep = match inertia {
        InertiaModel::None => "overdamped",
        InertiaModel::Full => "inertia",
    };
    let failed = |source| StudyError::Run {
        problem: "dna",
        settings: format!("rod.inertia_model = \"{}\"", inertia.name()),
        source: Box::new(source),
    };
    let started = Instant::now();
    let mut sim = Simulation::new(&scene).map_err(failed)?;
    let mut iterations = 0u64;
    let mut closure = 0.0f64;
    for _ in 0..DNA_STEPS {
        iterations += u64::from(sim.step().map_err(failed)?.newton_iters);
        closure = closure.max(sim.closure_error());
    }
    let wall_s = started.elapsed().as_secs_f64();
    let rod = &scene.rod;
    let xi_n = scene.fluid.as_ref().map_or(f64::NAN, |f| {
        f.stokes_drag(rod.length_m, rod.diameter_m).normal
    });
    let tau1 =
        xi_n * rod.length_m.powi(4) / (rod.reference_bending_stiffness() * CLAMPED_BETA1_L.powi(4));
    let simulated = sim.solver().time();
    let mut rec = record(
        "dna",
        sweep,
        &scene,
        "max closure error over the run (|dx|/L + angle)",
    );
    rec.steps = DNA_STEPS;
    rec.wall_s = wall_s;
    rec.error = closure;
    rec.note = format!(
        "{:.0} tau1 simulated: {:.1} tau1 per wall second; {:.1} Newton iterations per step",
        simulated / tau1,
        simulated / tau1 / wall_s,
        iterations as f64 / DNA_STEPS as f64,
    );
    Ok(rec)
}
