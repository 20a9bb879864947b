//! Thermal fluctuations and the overdamped rod (docs/numerics.md §14): equipartition over
//! the first clamped–clamped bending modes, the relaxation time of mode 1, reproducibility
//! of the seeded noise, and scenes without thermal forces running as before.

use hockle_core::rod::{BOLTZMANN, DragModel, Fluid, InertiaModel};
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::{DtMode, EndCondition};

/// β_k L of the first three clamped–clamped beam modes.
const BETA_L: [f64; 3] = [
    4.730_040_744_862_704,
    7.853_204_624_095_838,
    10.995_607_838_001_67,
];

/// A DNA-like rod (A = k_B T × 50 nm at 300 K, C = k_B T × 95 nm, D = 2 nm, water) of
/// length `l` (m) on `n` intervals, clamped at s = 0 and held by a sliding clamp at s = L
/// (lateral position and frame held, axially free: the lateral modes are the
/// clamped–clamped ones at zero tension), straight and untwisted, at `temperature` (K).
fn dna_like(l: f64, n: usize, dt: f64, temperature: f64) -> Scene {
    let kt = BOLTZMANN * 300.0;
    let mut scene = Scene {
        name: "dna-like".into(),
        fluid: Some(Fluid {
            model: DragModel::Stokes,
            viscosity: 1e-3,
            density: 1000.0,
            ..Fluid::default()
        }),
        ..Scene::default()
    };
    let rod = &mut scene.rod;
    rod.length_m = l;
    rod.intervals = n;
    rod.diameter_m = 2e-9;
    rod.bending_stiffness_1 = (kt * 50e-9).into();
    rod.bending_stiffness_2 = (kt * 50e-9).into();
    rod.torsional_stiffness = (kt * 95e-9).into();
    rod.mass_per_length = 3.2e-15.into();
    let i = 3.2e-15 * 4e-18 / 16.0;
    rod.inertia = [i.into(), i.into(), (2.0 * i).into()];
    rod.inertia_model = InertiaModel::None;
    scene.disturbance.kind = hockle_core::rod::DisturbanceKind::None;
    scene.ends.moving = EndCondition::Sliding;
    scene.thermal.temperature_k = temperature;
    scene.thermal.seed = 7;
    scene.loading.d_end = 0.002;
    scene.loading.duration_s = Some(1.0);
    scene.numerics.dt_s = dt;
    scene.numerics.dt_mode = DtMode::Fixed;
    scene.numerics.rho_inf = 1.0;
    scene.numerics.imperfection_m = 0.0;
    scene
}

/// The clamped–clamped mode k (0-based) at s (m) of a beam of length l, normalized so that
/// ∫₀ᴸ φ² ds = L.
fn mode(k: usize, s: f64, l: f64) -> f64 {
    let b = BETA_L[k];
    let sigma = (b.cosh() - b.cos()) / (b.sinh() - b.sin());
    let y = b * s / l;
    y.cosh() - y.cos() - sigma * (y.sinh() - y.sin())
}

/// Projections a_k = (1/L) ∫ w φ_k ds (m) of the lateral displacements w = x and w = y of
/// the centerline onto the first three modes (trapezoidal rule over the nodes), as
/// [x₁, x₂, x₃, y₁, y₂, y₃].
fn amplitudes(sim: &Simulation, weights: &[[f64; 3]]) -> [f64; 6] {
    let mut a = [0.0; 6];
    for (p, w) in sim.centerline().positions.iter().zip(weights) {
        for k in 0..3 {
            a[k] += p.x * w[k];
            a[3 + k] += p.y * w[k];
        }
    }
    a
}

/// Quadrature weights φ_k(s_j) w_j / L of [`amplitudes`].
fn weights(l: f64, n: usize) -> Vec<[f64; 3]> {
    let ds = l / n as f64;
    (0..=n)
        .map(|j| {
            let s = j as f64 * ds;
            let w = if j == 0 || j == n { 0.5 } else { 1.0 } * ds / l;
            std::array::from_fn(|k| mode(k, s, l) * w)
        })
        .collect()
}

/// Runs `steps` steps and returns the mode amplitudes after each.
fn run(scene: &Scene, steps: usize) -> Vec<[f64; 6]> {
    let mut sim = Simulation::new(scene).expect("scene");
    let w = weights(scene.rod.length_m, scene.rod.intervals);
    (0..steps)
        .map(|_| {
            sim.step().expect("step");
            let c = sim.closure_error();
            if c > 3e-1 {
                eprintln!("closure {c:.3e} at t {:.3e}", sim.solver().time());
            }
            amplitudes(&sim, &w)
        })
        .collect()
}

/// Mean of `x` and its statistical error from the integrated autocorrelation time
/// (Sokal's window: the smallest W ≥ 5 τ_int); returns (mean, error, τ_int in samples).
fn mean_and_error(x: &[f64]) -> (f64, f64, f64) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let mut tau = 0.5;
    for lag in 1..n / 4 {
        let c = (0..n - lag)
            .map(|i| (x[i] - mean) * (x[i + lag] - mean))
            .sum::<f64>()
            / ((n - lag) as f64 * var);
        tau += c;
        if lag as f64 >= 5.0 * tau {
            break;
        }
    }
    let tau_int = 2.0 * tau;
    (mean, (var * tau_int / n as f64).sqrt(), tau_int)
}

/// The relaxation time of mode 1 of the overdamped clamped rod, ξ_n L⁴/(A (β₁L)⁴) (s).
fn tau1(scene: &Scene) -> f64 {
    let l = scene.rod.length_m;
    let xi = scene
        .fluid
        .as_ref()
        .expect("fluid")
        .stokes_drag(l, scene.rod.diameter_m)
        .normal;
    xi * l.powi(4) / (scene.rod.reference_bending_stiffness() * BETA_L[0].powi(4))
}

/// τ of an exponential fitted to the normalized autocorrelation ρ(t) = e^{−t/τ} of `x`
/// over the lags 1 ..= `lags` (samples): least squares of ln ρ through the origin.
fn exponential_time(x: &[f64], lags: usize) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for lag in 1..=lags {
        let c = (0..n - lag)
            .map(|i| (x[i] - mean) * (x[i + lag] - mean))
            .sum::<f64>()
            / ((n - lag) as f64 * var);
        num += lag as f64 * c.ln();
        den += (lag * lag) as f64;
    }
    -den / num
}

/// Stationary variance of y for ẏ = λy + η (η white of unit intensity, held over each step
/// at the α level) under first-order generalized-α with spectral radius `rho` at hλ =
/// `h_lambda` < 0, relative to the exact 1/(−2λ): the 2 × 2 map of (y, ẏ) and its discrete
/// Lyapunov equation (docs/numerics.md §14.2), written out here apart from the solver.
fn discrete_variance_ratio(rho: f64, h_lambda: f64) -> f64 {
    let am = 0.5 * (3.0 - rho) / (1.0 + rho);
    let af = 1.0 / (1.0 + rho);
    let g = 0.5 + am - af;
    let (h, lambda) = (1.0, h_lambda);
    // y¹ = y⁰ + h((1 − γ)ẏ⁰ + γẏ¹) and (1 − α_m)ẏ⁰ + α_m ẏ¹ = λ((1 − α_f)y⁰ + α_f y¹) + η.
    let den = am / (g * h) - lambda * af;
    let (cy, cv, cn) = (
        (am / (g * h) + lambda * (1.0 - af)) / den,
        (am * (1.0 - g) / g - (1.0 - am)) / den,
        1.0 / den,
    );
    // ẏ¹ = (y¹ − y⁰ − h(1 − γ)ẏ⁰)/(γh).
    let a = nalgebra::Matrix2::new(cy, cv, (cy - 1.0) / (g * h), (cv - h * (1.0 - g)) / (g * h));
    let b = nalgebra::Vector2::new(cn, cn / (g * h));
    // P = A P Aᵀ + B Bᵀ/h, by iteration (A is a contraction for λ < 0).
    let mut p = nalgebra::Matrix2::zeros();
    for _ in 0..100_000 {
        let next = a * p * a.transpose() + b * b.transpose() / h;
        if (next - p).amax() <= 1e-15 * next.amax() {
            p = next;
            break;
        }
        p = next;
    }
    p[(0, 0)] / (1.0 / (-2.0 * lambda))
}

#[test]
fn the_discrete_variance_ratio_is_that_of_the_table() {
    // docs/numerics.md §14.2's table, computed there by the same map.
    for x in [0.01, 1.0, 100.0] {
        assert!(
            (discrete_variance_ratio(1.0, -x) - 1.0).abs() < 1e-9,
            "ρ∞ = 1, hλ = −{x}"
        );
    }
    for (rho, x, table) in [(0.9, 0.1, 0.9961), (0.9, 3.0, 0.8964), (0.5, 1.0, 0.8077)] {
        let r = discrete_variance_ratio(rho, -x);
        assert!(
            (r - table).abs() < 1e-4,
            "ρ∞ = {rho}, hλ = −{x}: {r} vs {table}"
        );
    }
}

/// Runs the `dna` preset's rod of [`linear_dna_preset`] (300 nm on N = 100, untwisted, at
/// [`LINEAR_TEMPERATURE`], Δt = τ₁/10) for
/// `steps` steps with `inertia` and spectral radius `rho`, prints the mean energy of the
/// first three modes in both planes against `expected(k, Δt/τ_k)` k_B T/2 and the
/// relaxation time of mode 1 against ξ_n/(A β₁⁴), and with `check` asserts them (within 3σ
/// of the run's statistical error, and 5 %).
fn check_equipartition(
    inertia: InertiaModel,
    rho: f64,
    steps: usize,
    check: bool,
    expected: impl Fn(usize, f64) -> f64,
) {
    check_equipartition_of(
        linear_dna_preset(LINEAR_TEMPERATURE),
        inertia,
        rho,
        steps,
        check,
        expected,
    );
}

/// [`check_equipartition`] of `scene` (a straight clamped–sliding rod in a Stokes fluid,
/// at its `thermal.temperature`), with Δt = τ₁/10.
fn check_equipartition_of(
    mut scene: Scene,
    inertia: InertiaModel,
    rho: f64,
    steps: usize,
    check: bool,
    expected: impl Fn(usize, f64) -> f64,
) {
    let kt = BOLTZMANN * scene.thermal.temperature_k;
    let l = scene.rod.length_m;
    let tau = tau1(&scene);
    let dt = tau / 10.0;
    scene.numerics.dt_s = dt;
    scene.rod.inertia_model = inertia;
    scene.numerics.rho_inf = rho;
    let a = scene.rod.reference_bending_stiffness();
    let started = std::time::Instant::now();
    let amps = run(&scene, steps);
    println!(
        "{inertia:?}, ρ∞ = {rho}: {steps} steps of τ₁/10 (τ₁ = {tau:.4e} s, {} τ₁) in {:.2?}",
        steps / 10,
        started.elapsed()
    );
    for k in 0..3 {
        let bk = BETA_L[k] / l;
        // Δt over the mode's own relaxation time τ_k = τ₁ (β₁/β_k)⁴.
        let dt_over_tau = dt / (tau * (BETA_L[0] / BETA_L[k]).powi(4));
        let want = expected(k, dt_over_tau);
        for plane in 0..2 {
            // E_k = ½ A β_k⁴ L a_k² for w = a_k φ_k, ∫φ_k² = L.
            let e: Vec<f64> = amps
                .iter()
                .map(|x| 0.5 * a * l * bk.powi(4) * x[3 * plane + k].powi(2) / (0.5 * kt))
                .collect();
            let (mean, err, tau_int) = mean_and_error(&e);
            println!(
                "mode {} plane {}: <E>/(k_B T/2) = {mean:.4} ± {err:.4} (τ_int {tau_int:.1} \
                 samples) against {want:.4} (Δt/τ_k = {dt_over_tau:.2}), deviation {:+.2} σ",
                k + 1,
                ["x", "y"][plane],
                (mean - want) / err
            );
            assert!(
                !check || (mean - want).abs() < 3.0 * err,
                "mode {} plane {plane}: {mean} ± {err} against {want}",
                k + 1
            );
        }
    }
    // τ₁ from the autocorrelation of a₁ over lags up to τ₁, in each plane and in 8 blocks
    // of the run; its statistical error is the spread of the blocks.
    let blocks = 8;
    let len = steps / blocks;
    let mut taus = Vec::new();
    for plane in 0..2 {
        let a1: Vec<f64> = amps.iter().map(|x| x[3 * plane]).collect();
        for b in 0..blocks {
            taus.push(exponential_time(&a1[b * len..(b + 1) * len], 10) * dt);
        }
    }
    let m = taus.iter().sum::<f64>() / taus.len() as f64;
    let sd = (taus.iter().map(|t| (t - m).powi(2)).sum::<f64>() / (taus.len() - 1) as f64).sqrt();
    let err = sd / (taus.len() as f64).sqrt();
    println!(
        "τ₁ measured {m:.4e} ± {err:.2e} s vs ξ_n/(A β₁⁴) = {tau:.4e} s: {:+.2} % ({:+.2} σ)",
        100.0 * (m / tau - 1.0),
        (m - tau) / err
    );
    assert!(!check || (m / tau - 1.0).abs() < 0.05, "τ₁ {m} vs {tau}");
}

/// Temperature (K) of the equipartition tests: L/ℓ_p = 0.006 for the `dna` preset's rod,
/// where the beam modes are its normal modes (at 3 K, L/ℓ_p = 0.06, the rod's own
/// nonlinearity takes 0.4–1.1 % from the modes: [`dna_preset_rod_at_three_kelvin_report`]).
const LINEAR_TEMPERATURE: f64 = 0.3;

/// The `dna` preset (300 nm of DNA in water, N = 100) in the linear regime the beam modes
/// describe: untwisted, unbowed, at `temperature` (K) with L/ℓ_p = 6 × temperature/300 K,
/// ρ∞ = 1, seed 7; Δt is left to the caller.
fn linear_dna_preset(temperature: f64) -> Scene {
    let mut scene = Scene::preset("dna").expect("dna preset");
    scene.loading.twist_turns = 0.0;
    scene.loading.duration_s = Some(1.0);
    scene.thermal.temperature_k = temperature;
    scene.thermal.seed = 7;
    scene.numerics.rho_inf = 1.0;
    scene.numerics.imperfection_m = 0.0;
    scene
}

/// Steps of the equipartition runs: 40 000 (4 000 τ₁), or K with `HOCKLE_THERMAL_STEPS=K`
/// (a longer run, a smaller statistical error).
fn thermal_steps() -> usize {
    std::env::var("HOCKLE_THERMAL_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40_000)
}

/// Equipartition and the relaxation of mode 1 of the overdamped clamped rod under thermal
/// forces (docs/numerics.md §14.5). The `dna` preset's rod (300 nm = 6 persistence lengths
/// at 300 K, N = 100), untwisted, is run at 0.3 K, where L/ℓ_p = 0.006: small-amplitude
/// fluctuations, so that the linear beam modes are the right coordinates. Δt = τ₁/10 leaves
/// mode 3 unresolved (Δt = 0.77 τ₂ = 2.9 τ₃): the midpoint rule gives them their variance
/// anyway.
#[test]
fn overdamped_rod_has_equipartition_and_mode_one_relaxes_in_its_viscous_time() {
    check_equipartition(
        InertiaModel::None,
        1.0,
        thermal_steps(),
        true,
        |_, dt_over_tau| discrete_variance_ratio(1.0, -dt_over_tau),
    );
}

/// The same rod with its inertia (m/ξ_n = 1.5e-12 s, 10⁷ times shorter than Δt;
/// docs/numerics.md §14.3.1, §14.5): the step damps the velocity modes it cannot resolve, and
/// the bending modes get the midpoint rule's exact variance, as overdamped.
#[test]
fn rod_with_inertia_has_equipartition_and_mode_one_relaxes_in_its_viscous_time() {
    check_equipartition(
        InertiaModel::Full,
        1.0,
        thermal_steps(),
        true,
        |_, dt_over_tau| discrete_variance_ratio(1.0, -dt_over_tau),
    );
}

/// The same rod at 3 K (L/ℓ_p = 0.06), a report (docs/numerics.md §14.5): with the same
/// noise (scaled by √T) as the asserted run at 0.3 K, over 160 000 steps its modes come out
/// 0.4–1.1 % below that run's — the rod's own nonlinearity at ten times the amplitude², not
/// the scheme's (a linear scheme would give the same ratios at every temperature).
#[test]
#[ignore = "a report: at 3 K the preset's rod is past the linear regime by about 1 %"]
fn dna_preset_rod_at_three_kelvin_report() {
    check_equipartition_of(
        linear_dna_preset(3.0),
        InertiaModel::None,
        1.0,
        thermal_steps(),
        false,
        |_, dt_over_tau| discrete_variance_ratio(1.0, -dt_over_tau),
    );
}

/// Where the step cannot resolve the inertial time m/ξ_n, the thermal rod with inertia
/// follows the overdamped trajectory of the same kicks, apart by O(m/(ξ_n Δt)): inertia is
/// in the equations (the difference is not zero and grows with the mass, about in
/// proportion), but it cannot change what the step resolves (docs/numerics.md §14.3.1).
#[test]
fn unresolved_inertia_follows_the_overdamped_rod_apart_by_its_inertial_time() {
    let l = 100e-9;
    let probe = dna_like(l, 40, 1.0, 3.0);
    let dt = tau1(&probe) / 10.0;
    let overdamped = dna_like(l, 40, dt, 3.0);
    let steps = 200;
    let reference = shape_after(&overdamped, steps);
    let apart = |mass_factor: f64| {
        let mut scene = overdamped.clone();
        scene.rod.inertia_model = InertiaModel::Full;
        // Mass and rotary inertia together.
        scene.rod.mass_per_length = (3.2e-15 * mass_factor).into();
        let i = 3.2e-15 * 4e-18 / 16.0 * mass_factor;
        scene.rod.inertia = [i.into(), i.into(), (2.0 * i).into()];
        let shape = shape_after(&scene, steps);
        let worst = shape
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        // Against the fluctuation's own size, the largest lateral excursion.
        let size = reference.iter().map(|x| x.xy().norm()).fold(0.0, f64::max);
        let m = scene.rod.mass_per_length.at(0.5 * l);
        let fluid = scene.fluid.as_ref().expect("a fluid");
        let xi = fluid.stokes_drag(l, scene.rod.diameter_m).normal;
        (worst / size, m / (xi * dt))
    };
    let (one, ratio_one) = apart(1.0);
    let (hundred, ratio_hundred) = apart(100.0);
    println!(
        "m/(ξ_n Δt) = {ratio_one:.2e}: shapes apart by {one:.3e} of the excursion; \
         ×100 the mass ({ratio_hundred:.2e}): {hundred:.3e}"
    );
    assert!(one > 0.0, "inertia is in the equations");
    // Measured: 1.03 m/(ξ_n Δt), and ×99.9 for ×100 the mass.
    assert!(
        one < 3.0 * ratio_one,
        "{one} against m/(ξ_n Δt) = {ratio_one}"
    );
    let growth = hundred / one;
    assert!(
        (80.0..120.0).contains(&growth),
        "the difference grows with the mass: ×{growth} for ×100"
    );
}

/// Positions of the nodes after `steps` steps of `scene`.
fn shape_after(scene: &Scene, steps: usize) -> Vec<nalgebra::Vector3<f64>> {
    let mut sim = Simulation::new(scene).expect("scene");
    for _ in 0..steps {
        sim.step().expect("step");
    }
    sim.solver().state().nodes.iter().map(|n| n.k).collect()
}

#[test]
fn thermal_runs_are_reproducible_from_their_seed() {
    let probe = dna_like(100e-9, 20, 1.0, 30.0);
    let scene = dna_like(100e-9, 20, tau1(&probe) / 10.0, 30.0);
    let first = shape_after(&scene, 100);
    assert_eq!(first, shape_after(&scene, 100), "same seed, same numbers");
    let mut other = scene.clone();
    other.thermal.seed += 1;
    let second = shape_after(&other, 100);
    assert!(
        first.iter().zip(&second).all(|(a, b)| a != b),
        "another seed"
    );
}

/// `[thermal] temperature = 0` is no thermal forcing: the same numbers as no `[thermal]`.
#[test]
fn zero_temperature_runs_as_without_thermal_table() {
    let base = r#"
        [rod]
        intervals = 20
        inertia_model = "none"
        [fluid]
        model = "stokes"
        [ends]
        moving = "sliding"
        [loading]
        duration = 1.0
        [numerics]
        dt = 0.05
        dt_mode = "fixed"
    "#;
    let plain = Scene::from_toml_str(base, "plain").expect("plain");
    let zero = Scene::from_toml_str(
        &format!(
            "{base}
[thermal]
temperature = 0.0
"
        ),
        "zero",
    )
    .expect("zero");
    let mut a = Simulation::new(&plain).expect("plain");
    let mut b = Simulation::new(&zero).expect("zero");
    for _ in 0..20 {
        a.step().expect("plain step");
        b.step().expect("zero step");
        assert_eq!(a.observables(), b.observables());
    }
    assert_eq!(a.solver().state(), b.solver().state());
}

/// DNA in SI units (A ~ 2e-28 N m², L = 100 nm, ξ ~ 3e-3 N s/m²) and the same rod scaled to
/// L = A = ξ_n = 1 follow the same nondimensional trajectory (κL over t/T, T = ξ_n L⁴/A):
/// the scaling of rows and unknowns makes the SI run lose no precision.
#[test]
fn dna_units_give_the_same_nondimensional_trajectory_as_unit_values() {
    let l = 100e-9;
    let probe = dna_like(l, 20, 1.0, 30.0);
    let drag = probe.fluid.as_ref().unwrap().stokes_drag(l, 2e-9);
    let a = probe.rod.reference_bending_stiffness();
    let time = drag.normal * l.powi(4) / a;
    let mut si = dna_like(l, 20, tau1(&probe) / 10.0, 30.0);
    si.numerics.imperfection_m = 1e-3 * l;
    // Newton converged far below its default 1e-10, so that what is left is round-off.
    si.numerics.newton_tol = 1e-13;
    // The clamp holds still (its ramp, CLAMP_RAMP_S = 1 s, is not scaled with the rod).
    si.loading.hold_s = 1.0;
    let mut unit = si.clone();
    unit.loading.hold_s = 1.0 / time;
    unit.loading.duration_s = Some(1.0 / time);
    unit.rod.length_m = 1.0;
    unit.rod.diameter_m = si.rod.diameter_m / l;
    unit.rod.bending_stiffness_1 = 1.0.into();
    unit.rod.bending_stiffness_2 = 1.0.into();
    unit.rod.torsional_stiffness = (si.rod.reference_torsional_stiffness() / a).into();
    let fluid = unit.fluid.as_mut().unwrap();
    fluid.resistance = [
        Some(1.0),
        Some(drag.tangential / drag.normal),
        Some(drag.bending / (drag.normal * l * l)),
        Some(drag.torsional / (drag.normal * l * l)),
    ];
    // k_B T' = k_B T L/A.
    unit.thermal.temperature_k = si.thermal.temperature_k * l / a;
    unit.numerics.dt_s = si.numerics.dt_s / time;
    unit.numerics.imperfection_m = 1e-3;
    let (k_si, k_unit) = (shape_after(&si, 200), shape_after(&unit, 200));
    let worst = k_si
        .iter()
        .zip(&k_unit)
        .map(|(s, u)| (s * l - u).amax())
        .fold(0.0, f64::max);
    let size = k_unit.iter().map(|u| u.amax()).fold(0.0, f64::max);
    println!("κL after 200 steps: SI vs unit values differ by {worst:.2e} (|κL| up to {size:.2e})");
    // Measured: 6.2e-7 of 8.3 (7.4e-8 relative), the same at newton_tol 1e-10 and 1e-13: a
    // small systematic difference not yet traced (docs/numerics.md §14.5), far above
    // round-off but far below anything visible.
    assert!(worst < 1e-6 * size, "{worst} of {size}");
}

/// `rod.inertia_model = "none"` without Stokes drag is refused, naming the key; so are
/// thermal forces without it and thermal forces with adaptive steps.
#[test]
fn thermal_and_overdamped_keys_are_checked() {
    let err = |text: &str| Scene::from_toml_str(text, "t").unwrap_err().to_string();
    let e = err("[rod]\ninertia_model = \"none\"\n");
    assert!(
        e.contains("rod.inertia_model") && e.contains("stokes"),
        "{e}"
    );
    let e = err("[rod]\ninertia_model = \"light\"\n");
    assert!(e.contains("rod.inertia_model"), "{e}");
    let e = err("[thermal]\ntemperature = 300.0\n");
    assert!(e.contains("thermal.temperature"), "{e}");
    let e = err("[thermal]\ntemperature = -1.0\n");
    assert!(e.contains("thermal.temperature"), "{e}");
    let e = err(
        "[fluid]\nmodel = \"stokes\"\n[thermal]\ntemperature = 300.0\n[numerics]\ndt_mode = \"adaptive\"\n",
    );
    assert!(e.contains("numerics.dt_mode"), "{e}");
    let e = err("[thermal]\nseed = -3\n");
    assert!(e.contains("thermal.seed"), "{e}");
    let ok = Scene::from_toml_str(
        "[fluid]\nmodel = \"stokes\"\n[thermal]\ntemperature = 300.0\n",
        "t",
    )
    .expect("thermal scene");
    assert_eq!(ok.numerics.dt_mode, DtMode::Fixed, "fixed steps by default");
    // The midpoint rule by default, with inertia (the default rod) as overdamped.
    assert_eq!(ok.numerics.rho_inf, 1.0, "ρ∞ = 1 with inertia by default");
    let overdamped = Scene::from_toml_str(
        "[rod]\ninertia_model = \"none\"\n[fluid]\nmodel = \"stokes\"\n\
         [thermal]\ntemperature = 300.0\n",
        "t",
    )
    .expect("overdamped thermal scene");
    assert_eq!(
        overdamped.numerics.rho_inf, 1.0,
        "the midpoint rule by default"
    );
    let dna = Scene::preset("dna").expect("dna preset");
    assert_eq!(dna.rod.inertia_model, InertiaModel::None);
    assert!(dna.thermal.is_on());
}

/// The `dna` scene's temperature is a live control: off, the kicks stop (two runs from the
/// same state agree); back on, they differ again.
#[test]
fn the_temperature_of_a_thermal_scene_changes_live() {
    let scene = Scene::preset("dna").expect("dna preset");
    let mut cold = Simulation::new(&scene).expect("scene");
    cold.set_temperature(0.0).expect("off");
    let mut warm = Simulation::new(&scene).expect("scene");
    warm.set_temperature(600.0).expect("hotter");
    for _ in 0..3 {
        cold.step().expect("cold step");
        warm.step().expect("warm step");
    }
    let kappa = |s: &Simulation| {
        s.solver()
            .state()
            .nodes
            .iter()
            .map(|n| n.k.norm())
            .sum::<f64>()
    };
    assert!(kappa(&warm) > kappa(&cold), "kicks bend the warm rod more");
    assert_eq!(warm.scene().thermal.temperature_k, 600.0);
}

/// The `dna` preset (300 K, Δs/ℓ_p = 0.06) with its inertia: 600 steps (36 τ₁), where the
/// scheme that left the velocities to generalized-α failed at step 7 (docs/numerics.md
/// §14.3.1), and with the bending time's scales at step 571.
#[test]
fn the_dna_preset_runs_with_inertia() {
    let mut scene = Scene::preset("dna").expect("dna preset");
    scene.rod.inertia_model = InertiaModel::Full;
    let mut sim = Simulation::new(&scene).expect("scene");
    for _ in 0..600 {
        if let Err(e) = sim.step() {
            panic!("{e}");
        }
    }
    let t = sim.observables().t;
    assert!(t > 5.9e-3, "t = {t}");
}

/// The temperature turned to 0 and back while the `dna` preset runs, overdamped and with
/// inertia: the rod relaxes to its straight shape (the kicks' rates are forgotten, the
/// steps stay projected, docs/numerics.md §14.4) and fluctuates again. Before, the first
/// cold step failed (Newton from the kicks' rates, then the unprojected closure).
#[test]
fn the_dna_preset_goes_cold_and_warm_again_while_it_runs() {
    for inertia in [InertiaModel::None, InertiaModel::Full] {
        let mut scene = Scene::preset("dna").expect("dna preset");
        scene.rod.inertia_model = inertia;
        let mut sim = Simulation::new(&scene).expect("scene");
        let mut bending = Vec::new();
        for (temperature, steps) in [(300.0, 150), (0.0, 400), (300.0, 150)] {
            sim.set_temperature(temperature).expect("live temperature");
            for _ in 0..steps {
                if let Err(e) = sim.step() {
                    panic!("{inertia:?}, {temperature} K: {e}");
                }
            }
            let o = sim.observables();
            assert!(
                o.closure_error < 1e-9,
                "{inertia:?}: closure {}",
                o.closure_error
            );
            bending.push(o.bending_energy);
        }
        println!("{inertia:?}: U_b warm, cold, warm again: {bending:?}");
        // Measured (both models): U_b 2.02 warm, 4.5e-10 after 400 cold steps (24 τ₁),
        // 1.06 warm again.
        assert!(bending[1] < 1e-2 * bending[0], "{inertia:?}: {bending:?}");
        assert!(bending[2] > 1e2 * bending[1], "{inertia:?}: {bending:?}");
    }
}
