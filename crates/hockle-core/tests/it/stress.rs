//! Numerical stress test: random scenes from a seeded generator over the whole range of
//! scenes a user can reach — twist R ∈ [−3, 3], coupling k_c ∈ [−0.3, 0.3], clamp rates up
//! to 0.5 m/s, Δt up to 1 s, Δs down to L/800, d_end up to 1.98, disturbance up to 1e-2 m/s,
//! sweeps up and back, ρ∞ ∈ [0, 1], with and without fluid.
//!
//! Every run takes a bounded number of steps (fewer on fine grids) and must either
//! - complete them with a finite state, a closure error below [`MAX_CLOSURE`] and a finite,
//!   bounded strain energy, or
//! - stop at the solver's reported failure, `SimError::Solver`, whose message names the step,
//!   with the state after the failure finite and exactly the last good state: unchanged by
//!   the failed step when no substep of it succeeded, else the end of the last successful
//!   substep at the time the message names.
//!
//! A panic, a NaN or any other outcome fails the test. Reported failures are allowed (they
//! are the solver's honest "cannot"), counted and listed: they are findings, not hidden.
//!
//! What the sweep has found (failure counts per step mode, the spurious root of case #443
//! and why an energy check does not catch it, the bound `FRESH_CHORD_REACH` that case #592
//! led to) is written down in docs/numerics.md §11, "The stress sweep".
//!
//! `cargo test --profile test -p hockle-core --test it stress -- --nocapture` prints the summary table and
//! every failing configuration. `HOCKLE_STRESS_CASES=N` runs N cases instead of the CI
//! count; `HOCKLE_STRESS_SEED=S` changes the seed; `HOCKLE_STRESS_BUDGET=B` the work budget
//! per case in node-steps; `HOCKLE_STRESS_ONLY=K` runs case K alone and prints it as a
//! scene file, to reproduce a finding with `hockle sim`; `HOCKLE_STRESS_CONTACT=on` runs the
//! same cases with self-contact on (the moving clamp offset by 1.5 D, as `--contact on`);
//! `HOCKLE_STRESS_UNCOUPLED=1` the same cases with k_c = 0 (CI runs them so too, in
//! `without_coupling_no_case_accepts_a_state_above_the_energy_of_its_loops`).

use hockle_core::contact::crossings::SelfCrossings;
use hockle_core::rod::{DisturbanceKind, Fluid};
use hockle_core::scenario::Scene;
use hockle_core::simulation::{CouplingFeed, SimError, Simulation, StepFailure};
use hockle_core::snapshot::RodSnapshot;
use hockle_core::solver::DtMode;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

/// Cases run in CI.
const CI_CASES: usize = 128;
/// Seed of the CI sweep.
const CI_SEED: u64 = 0x05ee_d0f4_0c1e;
/// Work per case, in node-steps: N = 100 gets ~80 steps, N = 800 gets 10.
const BUDGET_NODE_STEPS: usize = 8_000;
/// Steps per case at most (coarse grids).
const MAX_STEPS: usize = 200;
/// Steps per case at least (fine grids).
const MIN_STEPS: usize = 4;
/// Grids up to this size get one more `step()` after a reported failure.
const RETRY_MAX_INTERVALS: usize = 100;
/// Largest closure error a completed run may have (|Δx|/L + rotation angle, rad).
const MAX_CLOSURE: f64 = 5e-2;
/// Largest normalized strain energy U a completed run may have (a blow-up guard; loops of a
/// rod with three turns of twist stay at U ≈ 10).
const MAX_ENERGY: f64 = 1e4;

/// SplitMix64: a small, well-mixed, reproducible generator.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
}

/// Grid sizes drawn (L = 1 m, so Δs = 1/N): mostly coarse to moderate, a few fine ones up
/// to Δs = 1/800, which get few steps.
const GRIDS: &[usize] = &[
    10, 16, 20, 25, 32, 40, 50, 50, 64, 80, 100, 100, 100, 128, 160, 200, 250, 400, 800,
];

/// One random scene of the stress ranges.
fn random_scene(rng: &mut SplitMix, case: usize) -> Scene {
    let mut scene = Scene {
        name: format!("stress-{case}"),
        ..Scene::default()
    };
    // The ends of every range are drawn on purpose now and then.
    let edge = |rng: &mut SplitMix, lo: f64, hi: f64, draw: f64| -> f64 {
        match rng.next_u64() % 10 {
            0 => lo,
            1 => hi,
            _ => draw,
        }
    };
    scene.rod.intervals = rng.pick(GRIDS);
    let r = rng.uniform(-3.0, 3.0);
    scene.loading.twist_turns = edge(rng, -3.0, 3.0, r);
    let kc = rng.uniform(-0.3, 0.3);
    scene.rod.coupling = edge(rng, -0.3, 0.3, kc);
    let rate = rng.log_uniform(1e-3, 0.5);
    scene.loading.rate_m_per_s = edge(rng, 1e-3, 0.5, rate);
    let dt = rng.log_uniform(1e-2, 1.0);
    scene.numerics.dt_s = edge(rng, 1e-2, 1.0, dt);
    let d_end = rng.uniform(0.01, 1.98);
    scene.loading.d_end = edge(rng, 0.01, 1.98, d_end);
    scene.loading.return_sweep = rng.chance(0.5);
    let rho = rng.uniform(0.0, 1.0);
    scene.numerics.rho_inf = edge(rng, 0.0, 1.0, rho);
    if rng.chance(0.2) {
        scene.loading.hold_s = rng.uniform(0.0, 2.0 * scene.numerics.dt_s);
    }
    scene.fluid = if rng.chance(0.8) {
        Some(Fluid::default())
    } else {
        None
    };
    scene.disturbance.kind = rng.pick(&[
        DisturbanceKind::None,
        DisturbanceKind::Planar,
        DisturbanceKind::Spatial,
        DisturbanceKind::Spatial,
    ]);
    let amp = rng.log_uniform(1e-6, 1e-2);
    scene.disturbance.amplitude = edge(rng, 0.0, 1e-2, amp);
    scene.disturbance.seed = rng.next_u64();
    scene.numerics.dt_mode = dt_mode();
    // After every draw, so that the cases are the same with contact on or off.
    if std::env::var("HOCKLE_STRESS_CONTACT").is_ok_and(|v| v == "on") {
        scene.set_self_contact(true);
    }
    // Without the coupling, whose work of its own (docs/numerics.md §15) is behind every
    // spurious root the sweep has found.
    if std::env::var("HOCKLE_STRESS_UNCOUPLED").is_ok_and(|v| v == "1") {
        scene.rod.coupling = 0.0;
    }
    scene
}

/// The step mode of the sweep: `HOCKLE_STRESS_DT_MODE` (hybrid, adaptive or fixed); fixed
/// in CI, where the other modes' error-controlled substeps would take minutes on the cases
/// that fixed steps cannot run.
fn dt_mode() -> DtMode {
    std::env::var("HOCKLE_STRESS_DT_MODE")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(DtMode::Fixed)
}

/// Steps a case is given: its whole protocol (and a few steps of rest after) if that fits the
/// work budget, else as many as the budget allows on its grid.
fn step_limit(scene: &Scene, budget: usize) -> usize {
    let by_work = budget / (scene.rod.intervals + 1);
    let protocol = scene.expected_steps().saturating_add(3);
    (protocol.min(by_work as u64) as usize).clamp(MIN_STEPS, MAX_STEPS)
}

/// A one-line description of a scene.
fn describe(s: &Scene) -> String {
    format!(
        "N={:<3} dt={:<7.4} rate={:<7.4} R={:+.2} kc={:+.3} rho={:.2} d_end={:.3}{} hold={:.2} \
         fluid={} dist={:?}/{:.1e}",
        s.rod.intervals,
        s.numerics.dt_s,
        s.loading.rate_m_per_s,
        s.loading.twist_turns,
        s.rod.coupling,
        s.numerics.rho_inf,
        s.loading.d_end,
        if s.loading.return_sweep { "+back" } else { "" },
        s.loading.hold_s,
        if s.fluid.is_some() { "yes" } else { "no" },
        s.disturbance.kind,
        s.disturbance.amplitude,
    )
}

/// How one case ended.
enum Outcome {
    /// All steps taken.
    Completed,
    /// The solver reported that it could not take step `step` (1-based), with this message.
    Reported { step: u64, message: String },
    /// Anything else: a panic, a NaN, an unbounded result, a malformed report.
    Violation(String),
}

struct CaseResult {
    /// The case's number in the sweep.
    case: usize,
    scene: Scene,
    outcome: Outcome,
    steps_done: u64,
    step_limit: usize,
    worst_closure: f64,
    max_energy: f64,
    max_substeps: u32,
    d_reached: f64,
    wall_s: f64,
    /// First step whose closure error or energy broke the bound, and what it was (the run
    /// goes on, so that a later NaN, panic or report is still seen).
    out_of_bounds: Option<(u64, String)>,
    /// After a reported failure, what one more `step()` did: `Some(true)` it succeeded,
    /// `Some(false)` it was reported again (cleanly), `None` not tried.
    retry_ok: Option<bool>,
    /// Accepted substeps in which the rod (self-contact off) passed through itself.
    crossings: u32,
}

/// The snapshot with the one diagnostic a failed step may legitimately change (the Newton
/// iterations of "the last step") normalized away.
fn state_picture(sim: &Simulation) -> RodSnapshot {
    let mut s = sim.snapshot();
    s.observables.newton_iters = 0;
    s
}

/// The time of the last good state that a failure message names ("… (t = 1.234 s) is kept").
fn run_case(scene: &Scene, limit: usize) -> CaseResult {
    let start = Instant::now();
    let mut result = CaseResult {
        case: 0,
        scene: scene.clone(),
        outcome: Outcome::Completed,
        steps_done: 0,
        step_limit: limit,
        worst_closure: 0.0,
        max_energy: 0.0,
        max_substeps: 0,
        d_reached: 0.0,
        wall_s: 0.0,
        out_of_bounds: None,
        retry_ok: None,
        crossings: 0,
    };
    if let Err(e) = scene.validate() {
        result.outcome = Outcome::Violation(format!("the generator made an invalid scene: {e:?}"));
        return result;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| run_steps(scene, limit, &mut result)));
    result.outcome = match outcome {
        Ok(o) => o,
        Err(payload) => {
            let what = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "non-string panic".into());
            Outcome::Violation(format!("panic: {what}"))
        }
    };
    result.wall_s = start.elapsed().as_secs_f64();
    result
}

fn run_steps(scene: &Scene, limit: usize, r: &mut CaseResult) -> Outcome {
    let mut sim = match Simulation::new(scene) {
        Ok(s) => s,
        Err(e) => return Outcome::Violation(format!("Simulation::new refused a valid scene: {e}")),
    };
    for _ in 0..limit {
        let before = state_picture(&sim);
        let t_before = sim.solver().time();
        let steps_before = sim.steps();
        match sim.step() {
            Ok(report) => {
                r.steps_done = sim.steps();
                r.max_substeps = r.max_substeps.max(report.substeps);
                if !(report.t.is_finite() && sim.solver().state().is_finite()) {
                    return Outcome::Violation(format!(
                        "step {} succeeded with a non-finite state (t = {})",
                        sim.steps(),
                        report.t
                    ));
                }
                let obs = sim.observables();
                r.crossings = sim.self_crossings().count;
                r.worst_closure = r.worst_closure.max(obs.closure_error);
                r.max_energy = r.max_energy.max(obs.strain_energy);
                r.d_reached = r.d_reached.max(obs.d);
                if !obs.closure_error.is_finite() {
                    return Outcome::Violation(format!(
                        "step {}: closure error {}",
                        sim.steps(),
                        obs.closure_error
                    ));
                }
                let energies = [obs.strain_energy, obs.bending_energy, obs.torsion_energy];
                if !energies.iter().all(|e| e.is_finite()) {
                    return Outcome::Violation(format!(
                        "step {}: a non-finite strain energy: {obs:?}",
                        sim.steps()
                    ));
                }
                if r.out_of_bounds.is_none() {
                    if obs.closure_error >= MAX_CLOSURE {
                        r.out_of_bounds = Some((
                            sim.steps(),
                            format!(
                                "closure error {:.3e} (bound {MAX_CLOSURE:.0e}) at d = {:.3}",
                                obs.closure_error, obs.d
                            ),
                        ));
                    } else if !energies.iter().all(|e| *e >= 0.0) || obs.strain_energy > MAX_ENERGY
                    {
                        r.out_of_bounds = Some((
                            sim.steps(),
                            format!(
                                "strain energy U = {:.3e} (U_b {:.3e}, U_t {:.3e}) negative or \
                                 above {MAX_ENERGY:.0e}",
                                obs.strain_energy, obs.bending_energy, obs.torsion_energy
                            ),
                        ));
                    }
                }
                let end = [
                    obs.end_tension,
                    obs.end_torque,
                    obs.twist,
                    obs.writhe,
                    obs.loop_angle,
                ];
                if !end.iter().all(|x| x.is_finite()) {
                    return Outcome::Violation(format!(
                        "step {}: a non-finite observable: {obs:?}",
                        sim.steps()
                    ));
                }
            }
            Err(SimError::Solver(failure)) => {
                let step = steps_before + 1;
                let outcome = check_failure(&sim, step, &failure, &before, t_before);
                if matches!(outcome, Outcome::Reported { .. })
                    && scene.rod.intervals <= RETRY_MAX_INTERVALS
                {
                    // The viewer keeps calling step() after a report: once more must either
                    // succeed or be reported again, cleanly.
                    let before = state_picture(&sim);
                    let t_before = sim.solver().time();
                    match sim.step() {
                        Ok(_) if sim.solver().state().is_finite() => r.retry_ok = Some(true),
                        Ok(_) => {
                            return Outcome::Violation(
                                "the step after a reported failure gave a non-finite state".into(),
                            );
                        }
                        Err(SimError::Solver(m)) => {
                            if let Outcome::Violation(v) =
                                check_failure(&sim, step, &m, &before, t_before)
                            {
                                return Outcome::Violation(format!("retry after the report: {v}"));
                            }
                            r.retry_ok = Some(false);
                        }
                        Err(e) => {
                            return Outcome::Violation(format!("retry after the report: {e}"));
                        }
                    }
                }
                return outcome;
            }
            Err(e) => {
                return Outcome::Violation(format!(
                    "step {}: an error other than the solver's report: {e}",
                    steps_before + 1
                ));
            }
        }
    }
    Outcome::Completed
}

/// Checks a reported failure of step `step`: it names the step, the state is finite and it
/// is the last good state.
fn check_failure(
    sim: &Simulation,
    step: u64,
    failure: &StepFailure,
    before: &RodSnapshot,
    t_before: f64,
) -> Outcome {
    let message = failure.to_string();
    if failure.step != step || !message.contains(&format!("step {step} ")) {
        return Outcome::Violation(format!(
            "the failure report does not name step {step}: {message}"
        ));
    }
    if sim.steps() != step - 1 {
        return Outcome::Violation(format!(
            "the failed step {step} was counted (steps() = {}): {message}",
            sim.steps()
        ));
    }
    if !sim.solver().state().is_finite() {
        return Outcome::Violation(format!(
            "the state after the failure is not finite: {message}"
        ));
    }
    let after = state_picture(sim);
    let t_after = sim.solver().time();
    let t_kept = failure.kept_time_s;
    if t_kept != t_after || failure.start_time_s != t_before {
        return Outcome::Violation(format!(
            "the report says t = {t_kept} is kept but the solver is at t = {t_after}: {message}"
        ));
    }
    if t_after == t_before {
        if after != *before {
            return Outcome::Violation(format!(
                "no substep succeeded but the state changed: {message}"
            ));
        }
    } else if !(t_after > t_before && after.observables.closure_error.is_finite()) {
        return Outcome::Violation(format!(
            "after partial substeps the time went from {t_before} to {t_after}: {message}"
        ));
    }
    Outcome::Reported { step, message }
}

fn env_usize(name: &str) -> Option<usize> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

/// What a failure message says when the coupling fed the motion that failed, or drew its
/// energy ([`hockle_core::simulation::CouplingFeed`]).
const COUPLING_FED: [&str; 2] = [
    "tension–torsion coupling fed",
    "tension–torsion coupling drew",
];

/// Whether a failure message names the coupling's work.
fn names_coupling(message: &str) -> bool {
    COUPLING_FED.iter().any(|c| message.contains(c))
}
/// What a failure message says when the rod had passed through itself before it
/// ([`hockle_core::simulation::StepFailure::passed_through`]).
const PASSED_THROUGH: &str = "the rod passed through itself";

/// The short reason of a failure message (what Newton said).
fn reason(message: &str) -> &str {
    let body = message.split("): ").nth(1).unwrap_or(message);
    let body = body.split("; the last good").next().unwrap_or(body);
    // Drop the residual value, keep the kind.
    body.split(" (scaled").next().unwrap_or(body)
}

/// Runs the sweep the environment asks for, prints its summary and returns the results.
fn sweep() -> Vec<CaseResult> {
    sweep_adjusted(|_| {})
}

/// [`sweep`] with every drawn scene changed by `adjust` before it runs (after all its draws,
/// so that the cases are the same ones).
fn sweep_adjusted(adjust: impl Fn(&mut Scene)) -> Vec<CaseResult> {
    let cases = env_usize("HOCKLE_STRESS_CASES").unwrap_or(CI_CASES);
    let seed = std::env::var("HOCKLE_STRESS_SEED")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(CI_SEED);
    let budget = env_usize("HOCKLE_STRESS_BUDGET").unwrap_or(BUDGET_NODE_STEPS);
    let mut rng = SplitMix(seed);
    let started = Instant::now();
    let only = env_usize("HOCKLE_STRESS_ONLY");
    let mut results = Vec::with_capacity(cases);
    for case in 0..cases.max(only.map_or(0, |k| k + 1)) {
        // Every scene is drawn, so that case numbers do not depend on which ones run.
        let mut scene = random_scene(&mut rng, case);
        adjust(&mut scene);
        if only.is_some_and(|k| k != case) {
            continue;
        }
        if only.is_some() {
            println!(
                "case #{case}: {}\nas a scene file (`hockle sim FILE --csv OUT.csv`):\n{}",
                describe(&scene),
                scene.to_toml_string().unwrap_or_else(|e| e.to_string())
            );
        }
        let limit = step_limit(&scene, budget);
        let mut result = run_case(&scene, limit);
        result.case = case;
        results.push(result);
    }
    let wall = started.elapsed().as_secs_f64();
    println!("{}", summary(&results, seed, budget, wall));
    results
}

fn is_violation(r: &CaseResult) -> bool {
    matches!(r.outcome, Outcome::Violation(_))
}

fn summary(results: &[CaseResult], seed: u64, budget: usize, wall: f64) -> String {
    let cases = results.len();
    let in_bounds_done = results
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Completed) && r.out_of_bounds.is_none())
        .count();
    let reported: Vec<_> = results
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Reported { step, message } => Some((r.case, r, *step, message)),
            _ => None,
        })
        .collect();
    let oob: Vec<_> = results
        .iter()
        .map(|r| (r.case, r))
        .filter(|(_, r)| r.out_of_bounds.is_some())
        .collect();
    let violations: Vec<_> = results
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Violation(v) => Some((r.case, r, v)),
            _ => None,
        })
        .collect();
    let fold_max = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, f64::max);
    let worst_closure = fold_max(
        &mut results
            .iter()
            .filter(|r| !is_violation(r))
            .map(|r| r.worst_closure),
    );
    let worst_in_bounds = fold_max(
        &mut results
            .iter()
            .filter(|r| !is_violation(r) && r.out_of_bounds.is_none())
            .map(|r| r.worst_closure),
    );
    let (max_energy, max_energy_case) =
        results
            .iter()
            .filter(|r| !is_violation(r))
            .fold((0.0, None), |(u, case), r| {
                if r.max_energy > u {
                    (r.max_energy, Some(r.case))
                } else {
                    (u, case)
                }
            });
    let max_energy_case = max_energy_case.map_or_else(String::new, |c| format!(" (#{c})"));
    let max_steps = results.iter().map(|r| r.steps_done).max().unwrap_or(0);
    let total_steps: u64 = results.iter().map(|r| r.steps_done).sum();
    let max_substeps = results.iter().map(|r| r.max_substeps).max().unwrap_or(0);
    let max_d = fold_max(&mut results.iter().map(|r| r.d_reached));
    let slowest = fold_max(&mut results.iter().map(|r| r.wall_s));

    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nstress sweep: seed {seed:#x}, budget {budget} node-steps per case"
    );
    let _ = writeln!(
        out,
        "| cases | completed in bounds | reported failures | out of bounds, unreported | violations | worst closure (in bounds / all) | max U | max steps | total steps | max substeps | max d | wall (s) | slowest case (s) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let _ = writeln!(
        out,
        "| {cases} | {in_bounds_done} | {} | {} | {} | {worst_in_bounds:.2e} / {worst_closure:.2e} | {max_energy:.3}{max_energy_case} | {max_steps} | {total_steps} | {max_substeps} | {max_d:.3} | {wall:.1} | {slowest:.2} |",
        reported.len(),
        oob.len(),
        violations.len()
    );

    // Failures by where they happen and why.
    let first_step = reported.iter().filter(|(_, _, s, _)| *s == 1).count();
    let mut reasons: Vec<(String, usize)> = Vec::new();
    for (_, _, _, m) in &reported {
        let key = reason(m).to_string();
        match reasons.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => reasons.push((key, 1)),
        }
    }
    let retried = results.iter().filter(|r| r.retry_ok.is_some()).count();
    let retry_ok = results.iter().filter(|r| r.retry_ok == Some(true)).count();
    let _ = writeln!(
        out,
        "\nreported failures: {} at step 1, {} later; one more step() after the report: {retry_ok} of {retried} tried succeeded, the rest were reported again cleanly",
        first_step,
        reported.len() - first_step
    );
    for (k, n) in &reasons {
        let _ = writeln!(out, "  {n:>4} × {k}");
    }
    let fed = reported
        .iter()
        .filter(|(_, _, _, m)| names_coupling(m))
        .count();
    let passed = reported
        .iter()
        .filter(|(_, _, _, m)| m.contains(PASSED_THROUGH))
        .count();
    let unnamed: Vec<String> = reported
        .iter()
        .filter(|(_, _, _, m)| !names_coupling(m) && !m.contains(PASSED_THROUGH))
        .map(|(case, _, _, _)| format!("#{case}"))
        .collect();
    let _ = writeln!(
        out,
        "  of all reported: {fed} name the tension–torsion coupling's feed (the motion that \
         failed gained energy from eq. 19 itself, docs/numerics.md §15), {passed} that the rod \
         had passed through itself before (self-contact off, §13); neither: {}",
        if unnamed.is_empty() {
            "none".to_string()
        } else {
            unnamed.join(", ")
        }
    );
    // Cases without contact that passed through themselves: their later shapes are not a
    // real rod's (docs/numerics.md §13), whether they complete or not.
    let crossed: Vec<_> = results.iter().filter(|r| r.crossings > 0).collect();
    let crossed_done = crossed
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Completed) && r.out_of_bounds.is_none())
        .count();
    let cases_of = |rs: &mut dyn Iterator<Item = &&CaseResult>| {
        let names: Vec<String> = rs.map(|r| format!("#{}", r.case)).collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    };
    let crossed_reported = cases_of(
        &mut crossed
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Reported { .. })),
    );
    let _ = writeln!(
        out,
        "\npassed through themselves (self-contact off): {} of {cases} cases ({crossed_done} of \
         them completed in bounds): {}; reported after it: {}",
        crossed.len(),
        cases_of(&mut crossed.iter()),
        crossed_reported
    );
    // Outcomes by clamp rate: where the solver stops coping.
    let _ = writeln!(
        out,
        "\nby clamp rate (m/s): cases / completed in bounds / reported / out of bounds"
    );
    let bands = [
        (0.0, 0.01),
        (0.01, 0.03),
        (0.03, 0.1),
        (0.1, 0.3),
        (0.3, 0.51),
    ];
    for (lo, hi) in bands {
        let band: Vec<_> = results
            .iter()
            .filter(|r| (lo..hi).contains(&r.scene.loading.rate_m_per_s))
            .collect();
        let done = band
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Completed) && r.out_of_bounds.is_none())
            .count();
        let rep = band
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Reported { .. }))
            .count();
        let o = band.iter().filter(|r| r.out_of_bounds.is_some()).count();
        let _ = writeln!(
            out,
            "  [{lo:<4}, {hi:<4}): {:>4} / {done:>4} / {rep:>4} / {o:>4}",
            band.len()
        );
    }
    if !reported.is_empty() {
        let _ = writeln!(out, "\nfailing configurations (the solver's report):");
        for (i, r, step, m) in &reported {
            let _ = writeln!(
                out,
                "  #{i:<4} {}  -> step {step}/{} (d reached {:.3}): {m}",
                describe(&r.scene),
                r.step_limit,
                r.d_reached
            );
        }
    }
    if !oob.is_empty() {
        let _ = writeln!(
            out,
            "\nout of bounds without a report (steps accepted, result wrong):"
        );
        for (i, r) in &oob {
            let (step, what) = r.out_of_bounds.as_ref().expect("filtered");
            let end = match &r.outcome {
                Outcome::Completed => format!("went on to complete {} steps", r.steps_done),
                Outcome::Reported { step, .. } => format!("later reported at step {step}"),
                Outcome::Violation(v) => format!("later: {v}"),
            };
            let _ = writeln!(
                out,
                "  #{i:<4} {}  -> from step {step}: {what}; worst {:.3e}; {end}",
                describe(&r.scene),
                r.worst_closure
            );
        }
    }
    if !violations.is_empty() {
        let _ = writeln!(out, "\nVIOLATIONS:");
        for (i, r, v) in &violations {
            let _ = writeln!(out, "  #{i:<4} {}  -> {v}", describe(&r.scene));
        }
    }
    out
}

fn list(results: &[CaseResult], pick: impl Fn(&CaseResult) -> Option<String>) -> Vec<String> {
    results
        .iter()
        .filter_map(|r| pick(r).map(|w| format!("  #{} {}: {w}", r.case, describe(&r.scene))))
        .collect()
}

/// The whole requirement of the sweep: no panic, no NaN, and every run completes with
/// bounded closure error and energy or ends in the solver's report with the step named and
/// the last good state kept.
#[test]
fn random_scenes_complete_in_bounds_or_fail_cleanly() {
    let results = sweep();
    assert_clean(&results);
}

/// Cases #46 and #101 of the CI seed with self-contact on and hybrid steps fail (at steps 3
/// and 25), and each retry fails again at its first substep: both leave the state the report
/// names, observables included. The contact set used to keep the last failed iterate's pairs,
/// so that #46's retry moved `contact_force` in its 13th digit; and the smallest gap it
/// reports was that of the last failed trial's candidates, whose reach depends on the trial's
/// length (#101: no pair in reach after the first failure, 3.8 cm after the retry). Found by
/// the sweep with `HOCKLE_STRESS_CONTACT=on` (docs/numerics.md §13).
#[test]
fn a_failed_step_with_contact_leaves_the_observables_of_the_state_it_keeps() {
    for (case, failing_step) in [(46, 3), (101, 25)] {
        let mut rng = SplitMix(CI_SEED);
        let mut scene = (0..=case)
            .map(|k| random_scene(&mut rng, k))
            .last()
            .expect("the case");
        scene.numerics.dt_mode = DtMode::Hybrid;
        scene.set_self_contact(true);
        let limit = step_limit(&scene, BUDGET_NODE_STEPS);
        let result = run_case(&scene, limit);
        match &result.outcome {
            Outcome::Reported { step, .. } => assert_eq!(*step, failing_step, "#{case}"),
            Outcome::Violation(v) => panic!("#{case}: a violation: {v}"),
            Outcome::Completed => panic!("case {case} completed"),
        }
        assert_eq!(
            result.retry_ok,
            Some(false),
            "#{case}: the retry fails again, cleanly"
        );
    }
}

/// Every case completed in bounds or failed cleanly.
fn assert_clean(results: &[CaseResult]) {
    let bad = list(results, |r| match (&r.outcome, &r.out_of_bounds) {
        (Outcome::Violation(v), _) => Some(v.clone()),
        (_, Some((step, what))) => Some(format!("step {step}: {what}")),
        _ => None,
    });
    assert!(
        bad.is_empty(),
        "{} of {} stress cases neither completed in bounds nor failed cleanly:\n{}",
        bad.len(),
        results.len(),
        bad.join("\n")
    );
}

/// Largest strain energy U a case without coupling may reach: the loops of rods with three
/// turns of twist stay at U ≈ 10 (–). With coupling, spurious roots of the step reach
/// U = 10²–10⁵ (docs/numerics.md §15); without it, 600 fixed-step cases of the CI seed stay
/// at U ≤ 10.6.
const UNCOUPLED_MAX_ENERGY: f64 = 20.0;

/// The CI cases with k_c = 0, where the rod has a strain energy and no spurious root has been
/// found (docs/numerics.md §5, §15): the chord iterations inside damped Newton run there, and
/// no case may accept a state far above the energy of its loops.
#[test]
fn without_coupling_no_case_accepts_a_state_above_the_energy_of_its_loops() {
    let results = sweep_adjusted(|s| s.rod.coupling = 0.0);
    assert_clean(&results);
    let high: Vec<String> = list(&results, |r| {
        (r.max_energy > UNCOUPLED_MAX_ENERGY).then(|| format!("U = {:.3e}", r.max_energy))
    });
    assert!(high.is_empty(), "{}", high.join("\n"));
}

/// The generator covers the ranges it promises (checked on many draws, no simulation).
#[test]
fn generator_covers_the_stress_ranges() {
    let mut rng = SplitMix(CI_SEED);
    let scenes: Vec<Scene> = (0..2000).map(|i| random_scene(&mut rng, i)).collect();
    for s in &scenes {
        s.validate().expect("the generator makes only valid scenes");
    }
    let range = |f: &dyn Fn(&Scene) -> f64| {
        scenes
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    };
    assert_eq!(range(&|s| s.loading.twist_turns), (-3.0, 3.0));
    assert_eq!(range(&|s| s.rod.coupling), (-0.3, 0.3));
    assert_eq!(range(&|s| s.loading.rate_m_per_s).1, 0.5);
    assert_eq!(range(&|s| s.numerics.dt_s).1, 1.0);
    assert_eq!(range(&|s| s.rod.intervals as f64).1, 800.0);
    assert_eq!(range(&|s| s.loading.d_end).1, 1.98);
    assert_eq!(range(&|s| s.disturbance.amplitude).1, 1e-2);
    assert_eq!(range(&|s| s.numerics.rho_inf), (0.0, 1.0));
    assert!(scenes.iter().any(|s| s.loading.return_sweep));
    assert!(scenes.iter().any(|s| !s.loading.return_sweep));
    assert!(scenes.iter().any(|s| s.fluid.is_none()));
}

#[test]
fn failure_messages_parse() {
    let failure = StepFailure {
        step: 3,
        start_time_s: 0.2,
        kept_time_s: 0.2125,
        substep_s: 1.5625e-3,
        halvings: Some(6),
        cause: hockle_core::solver::FailureCause::NotConverged {
            iterations: 25,
            residual: 0.7199,
        },
        coupling_feed: None,
        passed_through: None,
    };
    let m = failure.to_string();
    assert_eq!(
        m,
        "step 3 from t = 0.200000 s failed after 6 halvings (substep 1.563e-3 s): Newton did \
         not converge in 25 iterations (scaled residual 7.199e-1); the last good state \
         (t = 0.212500 s) is kept"
    );
    assert_eq!(reason(&m), "Newton did not converge in 25 iterations");
    // The coupling's feed follows the kept state; the reason stays what Newton said.
    let fed = StepFailure {
        coupling_feed: Some(Box::new(CouplingFeed {
            work_j: 4.05e-3,
            energy_j: 4.3e-3,
            over_s: 0.2,
        })),
        ..failure.clone()
    };
    let m = fed.to_string();
    assert!(
        m.ends_with(
            "(t = 0.212500 s) is kept; in the 0.20 s before it, the tension–torsion coupling \
             fed 4.050e-3 J into the rod, 94 % of its energy then: on an inextensible rod eq. \
             19 does work of its own, and this motion gained energy from it \
             (docs/numerics.md §15)"
        ),
        "{m}"
    );
    assert!(names_coupling(&m));
    assert_eq!(reason(&m), "Newton did not converge in 25 iterations");
    // A rod that had passed through itself says so after the kept state.
    let crossed = StepFailure {
        passed_through: Some(Box::new(SelfCrossings {
            count: 1,
            first: Some((1.25, 0.42)),
        })),
        ..failure.clone()
    };
    let m = crossed.to_string();
    assert!(
        m.ends_with(
            "(t = 0.212500 s) is kept; the rod passed through itself once, first at \
             t = 1.2500 s (d = 0.4200): with self-contact off its shapes from there on are not \
             a real rod's (contact on prevents it)"
        ),
        "{m}"
    );
    assert!(m.contains(PASSED_THROUGH));
    assert_eq!(reason(&m), "Newton did not converge in 25 iterations");
    let many = StepFailure {
        coupling_feed: Some(Box::new(CouplingFeed {
            work_j: 317.3,
            energy_j: 0.0189,
            over_s: 0.06,
        })),
        ..failure
    };
    assert!(
        many.to_string()
            .contains("fed 3.173e2 J into the rod, 1.68e4 times its energy then"),
        "{many}"
    );
    // A DNA scene's window is microseconds long.
    let short = StepFailure {
        coupling_feed: Some(Box::new(CouplingFeed {
            over_s: 2.5e-6,
            work_j: 1.0,
            energy_j: 1.0,
        })),
        ..many
    };
    assert!(
        short.to_string().contains("in the 2.50e-6 s before it"),
        "{short}"
    );
    // Energy the coupling drew out of the rod is named as such.
    let drawn = StepFailure {
        coupling_feed: Some(Box::new(CouplingFeed {
            over_s: 1.2,
            work_j: -8.321e-3,
            energy_j: 1.2144e-2,
        })),
        ..short
    };
    let m = drawn.to_string();
    assert!(
        m.ends_with(
            "in the 1.20 s before it, the tension–torsion coupling drew 8.321e-3 J out of the \
             rod, 69 % of its energy then: on an inextensible rod eq. 19 does work of its own, \
             and this motion lost energy to it (docs/numerics.md §15)"
        ),
        "{m}"
    );
    assert!(names_coupling(&m));
}
