//! Step modes (docs/numerics.md §11): the typed failure report of fixed steps, the hybrid
//! mode's error-controlled substeps where fixed steps fail, adaptive steps' exact closure,
//! the substep budget, and the scene and command-line keys.

use hockle_core::scenario::Scene;
use hockle_core::simulation::{SimError, Simulation};
use hockle_core::solver::{DtMode, FailureCause};

/// The Table-1 scene compressed at 0.2 m/s (the largest rate of the viewer's slider) to
/// d = 0.3: fixed Table-1 steps cannot start it.
fn fast_start(mode: DtMode) -> Scene {
    let mut scene = Scene::default();
    scene.loading.rate_m_per_s = 0.2;
    scene.loading.d_end = 0.3;
    scene.numerics.dt_mode = mode;
    scene
}

#[test]
fn fixed_steps_report_a_fast_start_as_a_typed_failure() {
    let mut sim = Simulation::new(&fast_start(DtMode::Fixed)).expect("scene");
    let before = sim.solver().state().clone();
    match sim.step() {
        Err(SimError::Solver(failure)) => {
            assert_eq!(failure.step, 1);
            assert_eq!(failure.start_time_s, 0.0);
            assert_eq!(failure.halvings, Some(6));
            assert!(
                (failure.substep_s - 0.1 / 64.0).abs() < 1e-15,
                "{failure:?}"
            );
            // The kept state is the end of the last accepted substep, or the start.
            assert_eq!(failure.kept_time_s, sim.solver().time());
            if failure.kept_time_s == 0.0 {
                assert_eq!(sim.solver().state(), &before);
            }
            assert!(sim.solver().state().is_finite());
            assert!(
                matches!(
                    failure.cause,
                    FailureCause::NotConverged { .. }
                        | FailureCause::ClosureGrowth { .. }
                        | FailureCause::Stalled { .. }
                ),
                "{failure:?}"
            );
            assert_eq!(sim.steps(), 0, "the failed step is not counted");
        }
        other => panic!("expected a reported failure, got {other:?}"),
    }
}

#[test]
fn hybrid_steps_run_the_fast_start_that_fixed_steps_cannot() {
    let scene = fast_start(DtMode::Hybrid);
    let mut sim = Simulation::new(&scene).expect("scene");
    let mut worst_after_rescue = 0.0f64;
    while !sim.protocol_done() {
        let rescued = sim.rescued_steps();
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert!(sim.solver().state().is_finite());
        if sim.rescued_steps() > rescued {
            // A rescued step ends on the clamp: its substeps project the far end.
            worst_after_rescue = worst_after_rescue.max(sim.closure_error());
        }
        assert!(sim.steps() < 200, "the protocol should end in ~20 steps");
    }
    assert!(
        sim.rescued_steps() >= 1,
        "the start needs error-controlled substeps"
    );
    assert!((sim.end_shortening() - 0.3).abs() < 1e-12);
    let obs = sim.observables();
    assert!(obs.end_tension.is_finite() && obs.strain_energy.is_finite());
    assert!(
        worst_after_rescue < 1e-9,
        "closure after a rescued step {worst_after_rescue:e}"
    );
}

#[test]
fn adaptive_steps_keep_the_far_end_on_its_clamp_to_round_off() {
    let mut scene = Scene::default();
    scene.numerics.dt_mode = DtMode::Adaptive;
    scene.loading.rate_m_per_s = 0.05;
    let mut sim = Simulation::new(&scene).expect("scene");
    let mut worst = 0.0f64;
    let mut substeps = 0;
    for _ in 0..10 {
        let report = sim.step().unwrap_or_else(|e| panic!("{e}"));
        substeps += report.substeps;
        worst = worst.max(sim.closure_error());
        // Outputs land on the multiples of Δt.
        assert!(
            (report.t - sim.steps() as f64 * 0.1).abs() < 1e-12,
            "{}",
            report.t
        );
    }
    assert!(worst < 1e-9, "closure error {worst:e}");
    assert!(
        substeps > 10,
        "the start is resolved by substeps ({substeps})"
    );
    assert!(sim.end_shortening() > 0.0);
}

#[test]
fn a_spent_substep_budget_is_reported_and_the_run_goes_on_from_the_last_good_state() {
    let mut scene = fast_start(DtMode::Hybrid);
    // The start's first window of error-controlled substeps takes five.
    scene.numerics.max_substeps = 3;
    let mut sim = Simulation::new(&scene).expect("scene");
    match sim.step() {
        Err(SimError::Solver(failure)) => {
            assert_eq!(failure.step, 1);
            assert_eq!(failure.halvings, None);
            assert_eq!(
                failure.cause,
                FailureCause::SubstepBudget { substeps: 3 },
                "{failure}"
            );
            assert_eq!(failure.kept_time_s, sim.solver().time());
            assert!(failure.kept_time_s > 0.0 && failure.kept_time_s < 0.1);
            assert!(failure.to_string().contains("numerics.max_substeps"));
        }
        other => panic!("expected the budget to run out, got {other:?}"),
    }
    assert!(sim.solver().state().is_finite());
    // As the viewer does after a failure: a larger budget and Play go on from there.
    let t_kept = sim.solver().time();
    let mut bigger = Simulation::new(&fast_start(DtMode::Hybrid)).expect("scene");
    bigger.step().expect("the full budget starts it");
    assert!(bigger.solver().time() > t_kept);
}

#[test]
fn step_mode_keys_and_flags_are_read_and_bad_values_named() {
    let scene = Scene::from_toml_str(
        "[numerics]\ndt_mode = \"adaptive\"\nerror_tol = 1e-5\ndt_min = 1e-8\ndt_max = 0.5\nmax_substeps = 7\n",
        "test",
    )
    .expect("valid");
    let n = &scene.numerics;
    assert_eq!(n.dt_mode, DtMode::Adaptive);
    assert_eq!(
        (n.error_tol, n.dt_min_s, n.dt_max_s, n.max_substeps),
        (1e-5, 1e-8, 0.5, 7)
    );
    let back = Scene::from_toml_str(&scene.to_toml_string().expect("toml"), "round trip")
        .expect("round trip");
    assert_eq!(back.numerics, scene.numerics);
    for (text, key) in [
        ("dt_mode = \"fast\"", "numerics.dt_mode"),
        ("error_tol = 0.0", "numerics.error_tol"),
        ("dt_min = -1.0", "numerics.dt_min"),
        ("dt_min = 1.0\ndt_max = 0.1", "numerics.dt_max"),
        ("max_substeps = 0", "numerics.max_substeps"),
    ] {
        let e = Scene::from_toml_str(&format!("[numerics]\n{text}\n"), "test")
            .expect_err(text)
            .to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
    assert_eq!(Scene::default().numerics.dt_mode, DtMode::Hybrid);
    assert_eq!(
        Scene::preset("fig7").expect("preset").numerics.dt_mode,
        DtMode::Hybrid
    );
}

/// Midspan deflection (m, x) of the first-mode release of `scene` after `intervals` output
/// intervals.
fn released_midspan(scene: &Scene, intervals: u64) -> (f64, u32) {
    let mut sim = Simulation::released_in_first_mode(scene, 0.02).expect("scene");
    let mut substeps = 0;
    for _ in 0..intervals {
        substeps += sim.step().unwrap_or_else(|e| panic!("{e}")).substeps;
    }
    let mid = sim.centerline().positions.len() / 2;
    (sim.centerline().positions[mid].x, substeps)
}

#[test]
fn the_error_of_adaptive_steps_falls_with_the_tolerance() {
    // A smooth motion (the first clamped mode released, no fluid), to t = 1 s.
    let fixed = |dt: f64| {
        let scene = Scene::free_vibration(0.02, 40, dt, 0.5);
        released_midspan(&scene, (1.0 / dt).round() as u64).0
    };
    let reference = fixed(2.5e-4);
    let mut errors = Vec::new();
    for tol in [1e-2, 1e-3, 1e-4] {
        let mut scene = Scene::free_vibration(0.02, 40, 0.1, 0.5);
        scene.numerics.dt_mode = DtMode::Adaptive;
        scene.numerics.error_tol = tol;
        let (x, substeps) = released_midspan(&scene, 10);
        let error = (x - reference).abs() / 0.02;
        println!("tol {tol:.0e}: {substeps} steps, midspan error {error:.3e} of the amplitude");
        errors.push((tol, error, substeps));
    }
    // A local error of C h³ per step held at the tolerance gives steps h ∝ tol^(1/3) and a
    // global error ∝ tol^(2/3) for this second-order scheme. Measured: 8.8e-3, 2.1e-3,
    // 3.2e-4 of the amplitude in 32, 71, 193 steps (slopes 0.63 and 0.80).
    for pair in errors.windows(2) {
        let ((tol0, e0, n0), (tol1, e1, n1)) = (pair[0], pair[1]);
        let slope = (e0 / e1).log10() / (tol0 / tol1).log10();
        let steps_ratio = f64::from(n1) / f64::from(n0);
        assert!((0.5..0.95).contains(&slope), "error ∝ tol^{slope:.2}");
        assert!(
            (1.7..3.5).contains(&steps_ratio),
            "steps × {steps_ratio:.2} per decade"
        );
    }
    // At the default tolerance the error is that of fixed steps of similar number.
    let fixed_error = (fixed(1e-2) - reference).abs() / 0.02;
    println!("fixed Δt = 1e-2 (100 steps): error {fixed_error:.3e}");
    assert!(errors[1].1 < 4.0 * fixed_error && errors[1].2 < 100);
}

#[test]
fn adaptive_runs_start_from_the_equilibrium_between_the_clamps() {
    let mut scene = Scene::default();
    scene.numerics.dt_mode = DtMode::Adaptive;
    scene.disturbance.kind = hockle_core::rod::DisturbanceKind::None;
    let mut sim = Simulation::new(&scene).expect("scene");
    // The imperfection relaxed to the Euler-buckled rod: P at the Euler load (−1 in units of
    // 4π²A/L²; the box scheme's own load is 6.6e-4 below it at N = 100), at rest, closed.
    let p0 = sim.observables().end_tension;
    assert!((p0 + 1.0).abs() < 1e-3, "P = {p0}");
    assert!(sim.solver().state().nodes.iter().all(|n| n.v.norm() == 0.0));
    assert!(sim.closure_error() < 1e-12, "{:e}", sim.closure_error());
    // The clamp then starts: a near-straight inextensible rod shortened from rest needs a
    // lateral acceleration ~ d̈L/ε, which the axial force supplies (P = −2.5 after 0.1 s
    // here, −3.1 with fixed steps from the unrelaxed shape), the same physics either way.
    let report = sim.step().expect("step");
    println!(
        "first Δt: {} substeps, P = {}",
        report.substeps,
        sim.observables().end_tension
    );
    assert!(sim.closure_error() < 1e-9);
    // Fixed steps start from the unrelaxed shape, whose force is not yet solved for.
    let mut fixed = Scene::default();
    fixed.numerics.dt_mode = DtMode::Fixed;
    let f = Simulation::new(&fixed).expect("scene");
    assert_eq!(f.observables().end_tension, 0.0);
}

#[test]
fn several_output_intervals_at_once_land_only_on_the_last() {
    let mut scene = Scene::default();
    scene.numerics.dt_mode = DtMode::Adaptive;
    scene.disturbance.kind = hockle_core::rod::DisturbanceKind::None;
    scene.loading.rate_m_per_s = 0.05;
    let mut one_by_one = Simulation::new(&scene).expect("scene");
    let mut substeps_each = 0;
    for _ in 0..8 {
        substeps_each += one_by_one.step().expect("step").substeps;
    }
    let mut at_once = Simulation::new(&scene).expect("scene");
    let report = at_once.step_intervals(8).expect("intervals");
    assert_eq!(at_once.steps(), 8);
    assert!((report.t - 0.8).abs() < 1e-12, "{}", report.t);
    // Here the steps are far shorter than Δt (~3e-4 s while the clamp starts), so landing
    // on the seven times in between costs little: the counts agree to a few per cent
    // (measured 2 338 at once, 2 332 one by one).
    let ratio = f64::from(report.substeps) / f64::from(substeps_each);
    assert!(
        (0.95..1.05).contains(&ratio),
        "{} vs {substeps_each}",
        report.substeps
    );
    assert!(at_once.closure_error() < 1e-9);
    // The same clamp travel either way, up to the trapezoidal travel across the end of the
    // clamp's speed ramp inside a step (≤ a h²/8 ≈ 1e-6 L here).
    let (a, b) = (at_once.end_shortening(), one_by_one.end_shortening());
    assert!((a - b).abs() < 1e-5, "{a} vs {b}");
}

/// A straight rod twisted beyond its Greenhill limit (R = −3: M L/A = 13.5 > 8.99 for the
/// clamped rod), coarse grid, tension–torsion coupling, barely shortened (stress case #115):
/// from the imperfect shape at rest its tension must jump to the buckling value, and fixed
/// steps rattle with tension spikes until Newton fails. Hybrid runs start from the buckled
/// equilibrium between the clamps and take it in whole steps, on the clamp to round-off.
#[test]
fn hybrid_runs_start_a_rod_twisted_beyond_greenhill_from_its_equilibrium() {
    let scene = |mode: DtMode| {
        let mut scene = Scene::default();
        scene.rod.intervals = 10;
        scene.loading.twist_turns = -3.0;
        scene.rod.coupling = 0.3;
        scene.loading.rate_m_per_s = 1.4e-3;
        scene.loading.d_end = 1.2;
        scene.numerics.dt_s = 0.0121;
        scene.numerics.rho_inf = 0.61;
        scene.numerics.dt_mode = mode;
        scene
    };
    let mut fixed = Simulation::new(&scene(DtMode::Fixed)).expect("scene");
    let fixed_failed = (0..100).any(|_| fixed.step().is_err());
    assert!(
        fixed_failed,
        "fixed steps were expected to fail on this start"
    );

    let mut sim = Simulation::new(&scene(DtMode::Hybrid)).expect("scene");
    for _ in 0..100 {
        let report = sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(report.substeps, 1, "a whole step at t = {}", report.t);
        assert!(
            sim.closure_error() < 1e-9,
            "closure {:e}",
            sim.closure_error()
        );
    }
    assert_eq!(sim.rescued_steps(), 0);
    // Beyond the Greenhill limit the buckled rod is held in tension (measured P = +0.92
    // at t = 1.2 s, after a start near P = 0).
    let p = sim.observables().end_tension;
    assert!(p > 0.5, "P = {p}");
}

/// Hybrid steps are projected onto the clamp after every accepted step: over the Fig. 7
/// protocol (d to 1.9 and back, with its snaps) the closure error stays at round-off, where
/// fixed steps carry the Baumgarte lag.
#[test]
fn hybrid_steps_keep_the_far_end_on_its_clamp_over_the_fig7_protocol() {
    let run = |mode: DtMode| {
        let mut scene = Scene::preset("fig7").expect("preset");
        scene.numerics.dt_mode = mode;
        let mut sim = Simulation::new(&scene).expect("scene");
        let mut worst = 0.0f64;
        while !sim.protocol_done() {
            sim.step().unwrap_or_else(|e| panic!("{mode:?}: {e}"));
            worst = worst.max(sim.closure_error());
        }
        (worst, sim.observables().end_tension)
    };
    let (hybrid, p_hybrid) = run(DtMode::Hybrid);
    let (fixed, p_fixed) = run(DtMode::Fixed);
    println!(
        "Fig. 7 closure: hybrid {hybrid:.2e}, fixed {fixed:.2e}; P_end {p_hybrid} / {p_fixed}"
    );
    assert!(hybrid < 1e-9, "hybrid closure {hybrid:e}");
    assert!(fixed > 1e-4, "fixed steps' Baumgarte lag {fixed:e}");
}

/// The smooth clamp start of hybrid runs (zero initial acceleration): the fastest rate of
/// the stress ranges, 0.5 m/s, with tension–torsion coupling, starts and runs on the
/// Table-1 grid (with the constant-acceleration start of fixed steps it fails at step 1).
#[test]
fn hybrid_runs_start_the_clamp_at_half_a_metre_per_second() {
    let scene = |mode: DtMode| {
        let mut scene = Scene::default();
        scene.loading.rate_m_per_s = 0.5;
        scene.rod.coupling = -0.3;
        scene.loading.d_end = 1.0;
        scene.numerics.dt_mode = mode;
        scene
    };
    let mut fixed = Simulation::new(&scene(DtMode::Fixed)).expect("scene");
    assert!(
        fixed.step().is_err(),
        "fixed steps were expected to fail at the start"
    );
    let mut sim = Simulation::new(&scene(DtMode::Hybrid)).expect("scene");
    while !sim.protocol_done() {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert!(sim.closure_error() < 1e-9);
    }
    assert!((sim.end_shortening() - 1.0).abs() < 1e-12);
}

/// Hybrid runs brake the clamp so that it lands on its targets at rest, without a jump in
/// speed (docs/numerics.md §9). The 0.2 m/s sweep to d = 1.5 and back with tension–torsion
/// coupling used to fail at its stop: the clamp's braking lagged a step behind, it still moved
/// at 0.098 m/s when its last step landed on d = 0.002 and stopped dead there, and the
/// impulse on the inextensible rod, through κ3 = q3/C + C5 f3, kicked the twist so hard that
/// no substep down to 1e-9 s was accepted.
#[test]
fn hybrid_runs_stop_the_clamp_without_a_jump() {
    for k_c in [0.5, -0.5] {
        let mut scene = Scene::default();
        scene.loading.rate_m_per_s = 0.2;
        scene.rod.coupling = k_c;
        scene.loading.d_end = 1.5;
        scene.loading.return_sweep = true;
        let l = scene.rod.length_m;
        let dt = scene.numerics.dt_s;
        let accel = scene.loading.rate_m_per_s / hockle_core::simulation::CLAMP_RAMP_S;
        let mut sim = Simulation::new(&scene).expect("scene");
        let mut d = vec![sim.end_shortening()];
        while !sim.protocol_done() {
            sim.step().unwrap_or_else(|e| panic!("k_c = {k_c}: {e}"));
            d.push(sim.end_shortening());
        }
        // Mean clamp speeds over each step (m/s) and their changes from step to step.
        let speeds: Vec<f64> = d.windows(2).map(|w| (w[1] - w[0]) * l / dt).collect();
        // The last step ends at rest: its mean speed is at most that of a stop at the
        // braking's peak deceleration within it, ½·a_peak·Δt (the abrupt stop left
        // 0.098 m/s; the smooth one lands from 0.024 m/s at the last step's start, mean
        // 0.0067 m/s, with the limit 0.0133).
        let peak = hockle_core::scenario::travel::TravelLimits::for_rate(
            scene.loading.rate_m_per_s,
            hockle_core::simulation::CLAMP_RAMP_S,
        )
        .peak_deceleration();
        let last = speeds.last().expect("steps").abs();
        assert!(
            last <= 0.5 * peak * dt,
            "k_c = {k_c}: the last step still travels at {last} m/s on average"
        );
        // The mean speeds of neighbouring steps differ by at most the largest acceleration
        // times Δt: 1.5 accel in the smooth start, 1.33 accel in braking (at the reversal at
        // d = 1.5 and at the stop).
        let worst = speeds
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= 1.5 * accel * dt * (1.0 + 1e-9),
            "k_c = {k_c}: the mean speed jumps by {worst} m/s between steps"
        );
        assert!((sim.end_shortening() - hockle_core::simulation::MIN_D_TARGET).abs() < 1e-12);
    }
}

/// A hybrid step of Δt = 1 s that starts the clamp at 0.36 m/s with tension–torsion coupling
/// (stress case #68 of the CI seed, rounded): its error-controlled substeps used to take the
/// whole second and spent the 5 000-substep budget by t = 0.49 s, resolving the torsional
/// waves of the grid that the coupling drives (docs/numerics.md §11, "The rescue hands
/// back"). Handed back to halved substeps after a window, the run starts and reaches
/// d = 1.5, and once held there it settles where a gentle sweep of the same rod settles.
#[test]
fn hybrid_runs_start_fast_on_steps_of_one_second_and_settle_as_a_gentle_sweep() {
    let scene = |rate: f64, dt: f64| {
        let mut scene = Scene::default();
        scene.loading.rate_m_per_s = rate;
        scene.loading.twist_turns = -0.75;
        scene.rod.coupling = -0.15;
        scene.loading.d_end = 1.5;
        scene.numerics.dt_s = dt;
        scene.numerics.dt_max_s = dt;
        scene
    };
    let settle = |scene: &Scene, hold_s: f64| {
        let mut sim = Simulation::new(scene).expect("scene");
        while !sim.protocol_done() {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
            assert!(sim.closure_error() < 1e-9);
        }
        assert!((sim.end_shortening() - 1.5).abs() < 1e-12);
        let steps = (hold_s / scene.numerics.dt_s).round() as usize;
        for _ in 0..steps {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
        }
        sim.observables()
    };
    let fast = settle(&scene(0.36, 1.0), 30.0);
    let gentle = settle(&scene(0.01, 0.1), 30.0);
    // Measured: P −1.5648916 and −1.5648910, Tw 0.1868788 and 0.1868787, Wr −0.937270 and
    // −0.937280 after 30 s held (the remaining ringing of the fast start).
    let close = [
        ("P", fast.end_tension, gentle.end_tension, 1e-5),
        ("Tw", fast.twist, gentle.twist, 1e-6),
        ("Wr", fast.writhe, gentle.writhe, 1e-4),
    ];
    for (what, a, b, tol) in close {
        assert!((a - b).abs() < tol, "{what}: fast start {a}, gentle {b}");
    }
}
