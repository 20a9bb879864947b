//! The `livetwist` problem of the study: what a viewer user does with the twist slider. The
//! default scene is driven to d = [`HELD_D`] and held there while the moving clamp turns
//! from R = 0 to [`TWIST_TARGET`] at the scene's `twist_rate`; past R ≈ −2.4 the rod writhes
//! into a loop in a snap of a few seconds (docs/numerics.md §5, "Chord iterations inside
//! damped Newton"). The record times the turn and the settling after it and says how close
//! to real time its slowest simulated second came.

use super::problems::record;
use super::record::{Record, StudyError};
use crate::scenario::Scene;
use crate::simulation::{SimError, Simulation};
use std::time::Instant;

const LIVE_TWIST_KIND: &str = "|Tw + Wr - R| at the end of the run (turns)";
/// End shortening the clamp is held at while it turns (normalized).
pub const HELD_D: f64 = 0.42;
/// Clamp speed of the approach to [`HELD_D`] (m/s): ten times the scene's quasi-static rate,
/// to get there in 8.4 s of simulated time (not timed).
const APPROACH_RATE: f64 = 0.05;
/// Twist the clamp turns to (turns).
pub const TWIST_TARGET: f64 = -5.0;
/// Simulated time after the turn has ended (s), in which the loop settles.
const SETTLE_S: f64 = 20.0;
/// Length of the windows of simulated time whose wall times are compared (s).
const WINDOW_S: f64 = 1.0;

/// Runs the live twist once: the record's wall time is that of the turn and the settling
/// (the approach is not timed); its note gives the real-time factor over the whole and in
/// the slowest window of [`WINDOW_S`] of simulated time, the substeps and the
/// factorizations.
pub fn live_twist() -> Result<Record, StudyError> {
    let mut scene = Scene::preset("default")?;
    scene.loading.d_end = HELD_D;
    let failed = |source: SimError| StudyError::Run {
        problem: "livetwist",
        settings: format!("d = {HELD_D}, R 0 -> {TWIST_TARGET}"),
        source: Box::new(source),
    };
    let mut sim = Simulation::new(&scene).map_err(failed)?;
    sim.loading_mut().rate_m_per_s = APPROACH_RATE;
    while !sim.protocol_done() {
        sim.step().map_err(failed)?;
    }
    let twist_rate = sim.loading().twist_rate_turns_per_s;
    sim.loading_mut().twist_target_turns = TWIST_TARGET;
    let t0 = sim.solver().time();
    let end = t0 + TWIST_TARGET.abs() / twist_rate + SETTLE_S;
    let stats0 = sim.solver().stats();
    let steps0 = sim.steps();
    let mut substeps = 0u64;
    let mut slowest = f64::INFINITY;
    let started = Instant::now();
    let mut window_start = Instant::now();
    let mut next_window = t0 + WINDOW_S;
    while sim.solver().time() < end - 1e-9 {
        substeps += u64::from(sim.step().map_err(failed)?.substeps);
        if sim.solver().time() >= next_window - 1e-9 {
            let wall = window_start.elapsed().as_secs_f64();
            slowest = slowest.min(WINDOW_S / wall);
            window_start = Instant::now();
            next_window += WINDOW_S;
        }
    }
    let wall_s = started.elapsed().as_secs_f64();
    let stats = sim.solver().stats();
    let factorizations = stats.factorizations - stats0.factorizations;
    let obs = sim.observables();
    let mut rec = record(
        "livetwist",
        scene.numerics.dt_mode.name(),
        &scene,
        LIVE_TWIST_KIND,
    );
    rec.steps = sim.steps() - steps0;
    rec.wall_s = wall_s;
    rec.error = (obs.twist + obs.writhe - TWIST_TARGET).abs();
    let simulated = sim.solver().time() - t0;
    rec.note = format!(
        "{simulated:.0} s simulated: x{:.1} real time; slowest {WINDOW_S} s window x{slowest:.1}; \
         {substeps} substeps; {factorizations} factorizations ({:.2} per substep); {} iterations",
        simulated / wall_s,
        factorizations as f64 / substeps.max(1) as f64,
        stats.iterations - stats0.iterations,
    );
    Ok(rec)
}
