//! Scenes a user dials in with the viewer's sliders (twist R ∈ [−5, 5], rate ≤ 0.2 m/s,
//! k_c ∈ [−0.5, 0.5]), each swept to d = 1.5 and back with the default (hybrid) steps and
//! then held for [`HOLD_S`] with the clamp at rest: every one of this grid completes. With
//! fixed Table-1 steps alone, 8 of the first 12 fail (the fast starts at step 1, the R = ±3
//! pop-outs at d ≈ 0.35 – 0.4, |R| = 1 with R k_c < 0 at 5e-3 m/s at d = 0.64).
//!
//! Scenes of the slider ranges that do not complete yet are listed in docs/numerics.md §11.1
//! with what is known of the reason (|R| = 3 and 5 with coupling, |R| = 5 at some rates);
//! `HOCKLE_USER_MATRIX=1` runs the whole slider matrix and reports it.
//!
//! `HOCKLE_USER_SCENES=fixed` runs the same grid with fixed steps and reports instead of
//! asserting (for the comparison above); `HOCKLE_USER_CONTACT=on` runs the grid (and the
//! matrix) with self-contact on and reports. `HOCKLE_USER_SPACE_ORDER=4` runs every scene of
//! these tests with the fourth-order rows (docs/numerics.md §3.1).

use hockle_core::scenario::Scene;
use hockle_core::simulation::{MIN_D_TARGET, Simulation};
use hockle_core::solver::DtMode;

/// (R, rate in m/s, k_c) of the grid.
const GRID: &[(f64, f64, f64)] = &[
    (0.0, 0.2, 0.0),
    (1.0, 0.2, 0.0),
    (-1.0, 0.2, 0.0),
    (-3.0, 0.2, 0.0),
    (3.0, 5e-3, 0.0),
    (-3.0, 0.05, 0.0),
    (1.0, 5e-3, -0.5),
    (-1.0, 5e-3, 0.5),
    (0.0, 0.05, 0.5),
    (0.0, 0.05, -0.5),
    (1.0, 0.05, 0.5),
    (-1.0, 0.05, -0.5),
    (1.0, 0.2, -0.5),
    (-1.0, 0.2, 0.5),
];

/// Simulated time every scene is held after its protocol has ended (s): a scene completes
/// only if the state it ends in can be stepped on, not only reached.
const HOLD_S: f64 = 2.0;

/// Whether `HOCKLE_USER_CONTACT=on` asks for every scene of these tests with self-contact.
fn contact_requested() -> bool {
    std::env::var("HOCKLE_USER_CONTACT").is_ok_and(|v| v == "on")
}

/// Runs one scene of the grid to the end of its protocol; `Err` with the report.
fn run(r: f64, rate: f64, k_c: f64, mode: DtMode) -> Result<(u64, u64, f64), String> {
    run_scene(r, rate, k_c, mode, contact_requested())
}

/// [`run`] with self-contact on or off (on: as the viewer's switch and `--contact on` set it,
/// the moving clamp offset by 1.5 D so that the tube can pass d = 1).
fn run_scene(
    r: f64,
    rate: f64,
    k_c: f64,
    mode: DtMode,
    contact: bool,
) -> Result<(u64, u64, f64), String> {
    let mut scene = Scene::default();
    scene.set_self_contact(contact);
    scene.loading.twist_turns = r;
    scene.loading.rate_m_per_s = rate;
    scene.rod.coupling = k_c;
    scene.loading.d_end = 1.5;
    scene.loading.return_sweep = true;
    scene.numerics.dt_mode = mode;
    if std::env::var("HOCKLE_USER_SPACE_ORDER").is_ok_and(|v| v == "4") {
        scene.numerics.space_order = hockle_core::solver::SpaceOrder::Fourth;
    }
    let mut sim = Simulation::new(&scene).map_err(|e| e.to_string())?;
    let mut d_max: f64 = 0.0;
    let mut worst_closure: f64 = 0.0;
    let hold_steps = (HOLD_S / scene.numerics.dt_s).round() as u64;
    let limit = scene.expected_steps() + 100 + hold_steps;
    let mut touched = false;
    let mut held = 0;
    while held < hold_steps {
        if sim.protocol_done() {
            held += 1;
        }
        sim.step().map_err(|e| {
            if held > 0 {
                format!("in the hold after the protocol: {e}")
            } else {
                e.to_string()
            }
        })?;
        let obs = sim.observables();
        touched |= obs.contacts > 0;
        if !(sim.solver().state().is_finite() && obs.strain_energy.is_finite()) {
            return Err(format!("non-finite state at t = {}", obs.t));
        }
        d_max = d_max.max(obs.d);
        worst_closure = worst_closure.max(obs.closure_error);
        if sim.steps() > limit {
            return Err(format!("the protocol did not end in {limit} steps"));
        }
    }
    // d = 1.5 is reached within a step and left in the same step when the sweep turns, so
    // the sampled maximum is within one step's travel of it.
    let travel = rate * scene.numerics.dt_s / scene.rod.length_m;
    if !(d_max <= 1.5 + 1e-12 && d_max >= 1.5 - travel) {
        return Err(format!("d reached {d_max}, not 1.5"));
    }
    // Back at the lower end of the sweep.
    if sim.end_shortening() > MIN_D_TARGET + 1e-4 {
        return Err(format!(
            "the sweep back ended at d = {}",
            sim.end_shortening()
        ));
    }
    // Hybrid steps are projected onto the clamp (round-off); fixed steps keep the
    // Baumgarte-corrected closure below numerics.max_closure.
    let closure_limit = match mode {
        DtMode::Fixed => scene.numerics.max_closure,
        _ => 1e-9,
    };
    if worst_closure > closure_limit {
        return Err(format!("closure error {worst_closure:e}"));
    }
    // With contact the tube's pieces met where the clamps pass each other (d ≈ 1).
    if contact && !touched {
        return Err("no contact over the whole run".into());
    }
    Ok((sim.steps(), sim.rescued_steps(), worst_closure))
}

#[test]
fn every_scene_of_the_user_grid_completes_with_hybrid_steps() {
    let fixed_only = std::env::var("HOCKLE_USER_SCENES").is_ok_and(|v| v == "fixed");
    let mode = if fixed_only {
        DtMode::Fixed
    } else {
        DtMode::Hybrid
    };
    let mut failures = Vec::new();
    for &(r, rate, k_c) in GRID {
        match run(r, rate, k_c, mode) {
            Ok((steps, rescued, closure)) => println!(
                "R = {r:+}, {rate} m/s, k_c = {k_c:+}: {steps} steps, {rescued} rescued, \
                 closure ≤ {closure:.1e}"
            ),
            Err(e) => {
                println!("R = {r:+}, {rate} m/s, k_c = {k_c:+}: {e}");
                failures.push(format!("R = {r}, rate = {rate}, k_c = {k_c}: {e}"));
            }
        }
    }
    println!(
        "{} of {} complete ({mode:?}, contact {})",
        GRID.len() - failures.len(),
        GRID.len(),
        if contact_requested() { "on" } else { "off" }
    );
    if !fixed_only && !contact_requested() {
        assert!(failures.is_empty(), "{failures:#?}");
    }
}

/// Scenes of the grid that complete with self-contact on too (the tube of the Table-1 rod,
/// D = 1 mm, the moving clamp 1.5 D off the axis so that it passes the fixed one at d = 1):
/// every scene without a pop-out but those with R·k_c < 0, whose loop touches itself near
/// d ≈ 0.64, and the R = −3 pop-out at 0.2 m/s (43 s). With `HOCKLE_USER_CONTACT=on` the
/// grid gives 10 of 14: the R = 3 pop-out at 5e-3 m/s and R = −3 at 0.05 m/s complete too
/// (under 150 s and 138 s, too slow for CI), and R = ±1 with R·k_c < 0 at 5e-3 and 0.2 m/s
/// end on the substep budget (docs/numerics.md §13, "Through the step").
const CONTACT_GRID: &[(f64, f64, f64)] = &[
    (0.0, 0.2, 0.0),
    (-3.0, 0.2, 0.0),
    (1.0, 0.2, 0.0),
    (-1.0, 0.2, 0.0),
    (0.0, 0.05, 0.5),
    (0.0, 0.05, -0.5),
    (1.0, 0.05, 0.5),
    (-1.0, 0.05, -0.5),
];

#[test]
fn scenes_of_the_grid_complete_with_self_contact() {
    let mut failures = Vec::new();
    for &(r, rate, k_c) in CONTACT_GRID {
        if let Err(e) = run_scene(r, rate, k_c, DtMode::Hybrid, true) {
            failures.push(format!("R = {r}, rate = {rate}, k_c = {k_c}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The full slider matrix behind `HOCKLE_USER_MATRIX=1` (R ∈ {−5, −3, −1, 0, 1, 3, 5} ×
/// rate ∈ {1e-3, 5e-3, 5e-2, 0.2} m/s × k_c ∈ {−0.5, 0, 0.5}, each to d = 1.5 and back,
/// hybrid steps): reports the count that completes, the wall time and every failure; it
/// asserts nothing, the scenes that fail are findings (docs/numerics.md §11.1).
#[test]
fn full_slider_matrix_on_request() {
    if std::env::var("HOCKLE_USER_MATRIX").is_err() {
        return;
    }
    let start = std::time::Instant::now();
    let mut done = 0;
    let mut total = 0;
    // Failures whose motion gained energy from the coupling (docs/numerics.md §15).
    let mut fed = 0;
    for r in [-5.0, -3.0, -1.0, 0.0, 1.0, 3.0, 5.0] {
        for rate in [1e-3, 5e-3, 5e-2, 0.2] {
            for k_c in [-0.5, 0.0, 0.5] {
                total += 1;
                let t = std::time::Instant::now();
                match run(r, rate, k_c, DtMode::Hybrid) {
                    Ok((steps, rescued, closure)) => {
                        done += 1;
                        println!(
                            "R = {r:+}, {rate} m/s, k_c = {k_c:+}: {steps} steps, {rescued} \
                             rescued, closure ≤ {closure:.1e}, {:.1} s",
                            t.elapsed().as_secs_f64()
                        );
                    }
                    Err(e) => {
                        fed += usize::from(
                            e.contains("tension–torsion coupling fed")
                                || e.contains("tension–torsion coupling drew"),
                        );
                        println!(
                            "R = {r:+}, {rate} m/s, k_c = {k_c:+}: FAILED {e} ({:.1} s)",
                            t.elapsed().as_secs_f64()
                        )
                    }
                }
            }
        }
    }
    println!(
        "{done} of {total} complete, {:.0} s; of the {} failures, {fed} name the tension–torsion \
         coupling's work (fed or drawn)",
        start.elapsed().as_secs_f64(),
        total - done
    );
}
