//! Tension–torsion coupling on an inextensible rod does work of its own (eq. 19,
//! docs/numerics.md §15): with it the rod's mechanical energy is not conserved, the energy
//! minus the coupling's work is, and a step that fails while the coupling feeds the rod
//! says so.

use hockle_core::analytic;
use hockle_core::scenario::Scene;
use hockle_core::simulation::{SimError, Simulation};
use nalgebra::Vector3;

/// A clamped–clamped rod carrying `turns` of uniform twist, released from rest in the first
/// clamped–clamped mode shape of midspan deflection 2 cm, both clamps held, no fluid, fixed
/// steps `dt_s` at ρ∞ = 1: no external work and no dissipation.
fn twisted_mode_vibration(coupling: f64, turns: f64, dt_s: f64) -> Simulation {
    let amplitude = 0.02;
    let mut scene = Scene::free_vibration(amplitude, 40, dt_s, 1.0);
    scene.rod.coupling = coupling;
    scene.loading.twist_turns = turns;
    let rod = &scene.rod;
    let twist = 2.0 * std::f64::consts::PI * turns / rod.length_m;
    let kappa: Vec<Vector3<f64>> = (0..=rod.intervals)
        .map(|i| {
            let s = rod.s_node(i);
            let bend = amplitude * analytic::clamped_beam_mode_curvature(s, rod.length_m);
            Vector3::new(0.0, bend, twist)
        })
        .collect();
    let mut sim = Simulation::with_initial_curvature(&scene, &kappa).expect("scene");
    sim.hold_clamp();
    sim
}

/// The energy budget of 2 s of [`twisted_mode_vibration`], counted from the end of its first
/// step (the start's internal force is only solved for there, which changes q3 = C(κ3 − C5
/// f3) at once): the largest |E − E1| and |E − E1 − (W_c − W_c1)|, relative to E1.
fn energy_budget(coupling: f64, dt_s: f64) -> (f64, f64) {
    let mut sim = twisted_mode_vibration(coupling, 1.0, dt_s);
    sim.step().expect("first step");
    let (e1, w1) = (sim.mechanical_energy(), sim.coupling_work());
    let (mut plain, mut balanced) = (0.0f64, 0.0f64);
    for _ in 0..(2.0 / dt_s).round() as usize {
        sim.step().expect("step");
        let (e, w) = (sim.mechanical_energy(), sim.coupling_work() - w1);
        plain = plain.max((e - e1).abs() / e1);
        balanced = balanced.max((e - e1 - w).abs() / e1);
    }
    (plain, balanced)
}

#[test]
fn with_coupling_the_energy_minus_the_coupling_work_is_what_the_scheme_conserves() {
    let mut report = String::new();
    let mut balanced_by_dt = Vec::new();
    for dt in [0.01, 0.005] {
        // The integrator's own drift: the same vibration without coupling, where W_c ≡ 0.
        let (drift, drift_balanced) = energy_budget(0.0, dt);
        assert_eq!(drift, drift_balanced, "W_c is not zero without coupling");
        let (plain, balanced) = energy_budget(0.1, dt);
        report += &format!(
            "Δt = {dt}: without coupling |ΔE|/E {drift:.3e}; k_c = 0.1: |ΔE|/E {plain:.3e}, \
             |ΔE − W_c|/E {balanced:.3e}\n"
        );
        // No external work and no dissipation, yet the energy swings: the coupling's work.
        assert!(plain > 0.1, "{report}");
        // What is left is the time integrator's O(Δt²) drift, as without coupling (measured:
        // 1.32e-5 against 2.96e-5 at Δt = 0.01 s, 3.90e-6 against 2.49e-6 at 0.005 s).
        assert!(
            balanced < 3.0 * drift && balanced < 1e-3 * plain,
            "{report}"
        );
        balanced_by_dt.push(balanced);
    }
    println!("{report}");
    let order = (balanced_by_dt[0] / balanced_by_dt[1]).log2();
    assert!(
        order > 1.0,
        "the balance's residual does not fall with Δt: {report}"
    );
}

#[test]
fn a_failure_that_the_coupling_fed_says_so() {
    // The Table-1 rod with five turns and k_c = −0.5 (R·k_c < 0), inside the viewer's
    // slider ranges: its motion gains energy from the coupling within half a second, until
    // no substep can follow it.
    let mut scene = Scene::default();
    scene.loading.twist_turns = 5.0;
    scene.rod.coupling = -0.5;
    scene.loading.d_end = 1.5;
    let mut sim = Simulation::new(&scene).expect("scene");
    let failure = loop {
        match sim.step() {
            Ok(_) => assert!(
                sim.steps() < 50,
                "expected the known failure in the first steps"
            ),
            Err(SimError::Solver(failure)) => break failure,
            Err(e) => panic!("{e}"),
        }
    };
    let message = failure.to_string();
    println!("{message}");
    let feed = failure.coupling_feed.expect("the coupling's feed is named");
    assert!(
        message.contains("tension–torsion coupling fed"),
        "{message}"
    );
    // The energy did go into the rod: its energy at the kept state, measured apart from the
    // coupling's work, holds most of what the coupling fed (the rest went to the drag).
    let energy = sim.mechanical_energy();
    assert!(feed.work_j > 10.0 * feed.energy_j, "{feed:?}");
    assert!(
        energy > 0.5 * feed.work_j && energy < 1.1 * feed.work_j + feed.energy_j,
        "E = {energy:.3e} J at the kept state, {feed:?}"
    );
}
