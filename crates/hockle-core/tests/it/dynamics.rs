//! Dynamics of the freely vibrating clamped rod: energy conservation at ρ∞ = 1 and decay
//! below, linear natural frequencies, and measured convergence orders in Δs and Δt.

use hockle_core::analytic;
use hockle_core::observe;
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::SpaceOrder;

/// A rod released from rest in the in-plane shape w = a(1 − cos 2πs/L)/2 of amplitude
/// `amplitude_m`, no fluid, the moving clamp held in rotation and laterally but free to
/// slide along the axis (otherwise that shape is the Euler-load equilibrium): a free
/// vibration of the clamped–sliding beam, whose bending modes are the clamped–clamped ones.
fn free_vibration(amplitude_m: f64, intervals: usize, dt_s: f64, rho_inf: f64) -> Simulation {
    let scene = Scene::free_vibration(amplitude_m, intervals, dt_s, rho_inf);
    let mut sim = Simulation::new(&scene).expect("scene");
    sim.release().expect("release");
    sim
}

/// The same free vibration released from the first clamped–clamped mode shape of midspan
/// deflection `amplitude_m` (in the x–z plane). The Euler shape above is not compatible
/// with the clamps: its initial acceleration −(A/m) w'''' is (A/m)(a/2)(2π/L)⁴ ≠ 0 at
/// s = 0 and s = L, where the clamps hold the velocity at zero, so its solution has a
/// corner singularity at t = 0 that radiates dispersive waves of all wavelengths (at a fixed
/// Δt, boundary layers of width (A Δt²/m)^¼ ≈ 2 cm at Δt = 1 ms); convergence orders
/// measured on it are pre-asymptotic (≈ 1 in Δs on 20/40/80 intervals, 1.8 then 1.1 in Δt).
/// The mode shape has w'''' = 0 at the ends, and the motion is smooth. The rows are those
/// of space order `order`.
fn mode_vibration_at(
    amplitude_m: f64,
    intervals: usize,
    dt_s: f64,
    rho_inf: f64,
    order: SpaceOrder,
) -> Simulation {
    let mut scene = Scene::free_vibration(amplitude_m, intervals, dt_s, rho_inf);
    scene.numerics.space_order = order;
    Simulation::released_in_first_mode(&scene, amplitude_m).expect("scene")
}

/// Total energy in the quadrature of the rows (what the box scheme conserves).
fn total_energy(sim: &Simulation) -> f64 {
    sim.solver().scheme_energy()
}

/// Largest relative deviation of the total energy from its initial value over `t_end`.
fn energy_drift(dt: f64, rho_inf: f64, t_end: f64) -> (f64, f64) {
    energy_drift_at(dt, rho_inf, t_end, SpaceOrder::Second)
}

/// [`energy_drift`] with the rows of space order `order`.
fn energy_drift_at(dt: f64, rho_inf: f64, t_end: f64, order: SpaceOrder) -> (f64, f64) {
    let mut scene = Scene::free_vibration(0.02, 40, dt, rho_inf);
    scene.numerics.space_order = order;
    let mut sim = Simulation::new(&scene).expect("scene");
    sim.release().expect("release");
    let e0 = total_energy(&sim);
    let steps = (t_end / dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        sim.step().expect("step");
        worst = worst.max((total_energy(&sim) - e0).abs() / e0);
    }
    (worst, total_energy(&sim) / e0)
}

#[test]
fn energy_is_conserved_to_second_order_without_dissipation() {
    // Two periods of the first bending mode (≈ 0.95 s each).
    let (drift_coarse, _) = energy_drift(0.02, 1.0, 2.0);
    let (drift_mid, _) = energy_drift(0.01, 1.0, 2.0);
    let (drift_fine, _) = energy_drift(0.005, 1.0, 2.0);
    let r1 = drift_coarse / drift_mid;
    let r2 = drift_mid / drift_fine;
    println!(
        "energy drift ρ∞=1: Δt=0.02 {drift_coarse:.3e}, 0.01 {drift_mid:.3e}, 0.005 {drift_fine:.3e}; ratios {r1:.2}, {r2:.2}"
    );
    assert!(drift_coarse < 1e-3, "drift {drift_coarse}");
    let order = r2.log2();
    assert!(
        (1.8..2.6).contains(&order),
        "O(Δt²) drift expected, order {order}"
    );
}

/// The same at fourth order in space, in Simpson's energy with the midpoints: the drift
/// is the time integrator's, O(Δt²) as with the box scheme.
#[test]
fn energy_is_conserved_to_second_order_without_dissipation_at_fourth_order() {
    let drifts: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| energy_drift_at(dt, 1.0, 2.0, SpaceOrder::Fourth).0)
        .collect();
    let order = (drifts[1] / drifts[2]).log2();
    println!("energy drift ρ∞=1, order 4: {drifts:?}, order {order:.2}");
    assert!(drifts[0] < 1e-3, "drift {drifts:?}");
    assert!(
        (1.8..2.6).contains(&order),
        "O(Δt²) drift expected, order {order}"
    );
}

#[test]
fn numerical_dissipation_below_rho_one_makes_energy_decay() {
    let (_, kept_half) = energy_drift(0.02, 0.5, 2.0);
    let (_, kept_zero) = energy_drift(0.02, 0.0, 2.0);
    println!("energy kept after 2 s: ρ∞=0.5 {kept_half:.4}, ρ∞=0 {kept_zero:.4}");
    assert!(
        kept_half < 0.999 && kept_zero < kept_half,
        "{kept_half} {kept_zero}"
    );
}

/// Mean period (s) of `signal` sampled every `dt` from its upward mean crossings.
fn period(signal: &[f64], dt: f64) -> f64 {
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let mut crossings = Vec::new();
    for i in 1..signal.len() {
        let (a, b) = (signal[i - 1] - mean, signal[i] - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push((i - 1) as f64 * dt + dt * a / (a - b));
        }
    }
    assert!(crossings.len() >= 3, "too few crossings");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn first_bending_frequency_matches_the_clamped_beam() {
    let dt = 0.005;
    let mut sim = free_vibration(1e-3, 100, dt, 1.0);
    let mut mid = Vec::new();
    let n = sim.solver().state().nodes.len();
    for _ in 0..800 {
        sim.step().expect("step");
        mid.push(sim.centerline().positions[n / 2].x);
    }
    let rod = &sim.scene().rod;
    let omega = analytic::clamped_beam_frequency(
        rod.reference_bending_stiffness(),
        rod.mass_per_length.at(0.5),
        rod.length_m,
        Some(rod.inertia[0].at(0.5)),
    );
    let measured = 2.0 * std::f64::consts::PI / period(&mid, dt);
    let rel = (measured - omega).abs() / omega;
    println!("bending: measured {measured:.5} rad/s, beam theory {omega:.5}, rel {rel:.2e}");
    assert!(rel < 2e-3, "relative error {rel}");
}

#[test]
fn first_torsional_frequency_matches_theory() {
    let dt = 2e-5;
    let mut sim = free_vibration(1e-3, 100, dt, 1.0);
    // Turn the moving clamp by 0.01 turn in 1.4 ms (half the torsional period), then hold
    // it: the rod rings mostly in its first torsional mode about the new twist. The signal
    // is the rotation of the mid cross-section, ∫₀^{L/2} κ3 ds, where mode 2 has a node.
    sim.loading_mut().twist_rate_turns_per_s = 0.01 / 1.4e-3;
    sim.loading_mut().twist_target_turns = 0.01;
    let mut rotation = Vec::new();
    let half = sim.solver().state().nodes.len() / 2;
    let ds = sim.solver().ds();
    for i in 0..1500 {
        sim.step().expect("step");
        if i >= 100 {
            let k3 = sim.solver().state().nodes[..=half].iter().map(|n| n.k.z);
            rotation.push(observe::trapezoid(k3, ds));
        }
    }
    let rod = &sim.scene().rod;
    let omega = analytic::torsion_frequency(
        rod.reference_torsional_stiffness(),
        rod.inertia[2].at(0.5),
        rod.length_m,
    );
    let measured = 2.0 * std::f64::consts::PI / period(&rotation, dt);
    let rel = (measured - omega).abs() / omega;
    println!("torsion: measured {measured:.3} rad/s, theory {omega:.3}, rel {rel:.2e}");
    assert!(rel < 2e-3, "relative error {rel}");
}

/// Positions at the nodes of the 20-interval grid (every `intervals/20`-th node) of the
/// free vibration from the clamped–clamped mode (midspan deflection 2 cm) at t = 0.4 s,
/// ≈ 0.4 of the first period.
fn positions_at(intervals: usize, dt: f64) -> Vec<nalgebra::Vector3<f64>> {
    positions_at_order(intervals, dt, SpaceOrder::Second)
}

/// [`positions_at`] with the rows of space order `order`.
fn positions_at_order(intervals: usize, dt: f64, order: SpaceOrder) -> Vec<nalgebra::Vector3<f64>> {
    let mut sim = mode_vibration_at(0.02, intervals, dt, 0.5, order);
    let steps = (0.4 / dt).round() as usize;
    for _ in 0..steps {
        sim.step().expect("step");
    }
    let stride = intervals / 20;
    (0..=20)
        .map(|i| sim.centerline().positions[i * stride])
        .collect()
}

type Positions = Vec<nalgebra::Vector3<f64>>;

/// Observed orders from three runs (coarse to fine): at the midspan node and in the
/// max-norm over the common nodes; with the four differences.
fn orders(x: &[Positions]) -> (f64, f64, [f64; 4]) {
    let mid = |a: &Positions, b: &Positions| (a[10] - b[10]).norm();
    let max = |a: &Positions, b: &Positions| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max)
    };
    let e = [
        mid(&x[0], &x[1]),
        mid(&x[1], &x[2]),
        max(&x[0], &x[1]),
        max(&x[1], &x[2]),
    ];
    ((e[0] / e[1]).log2(), (e[2] / e[3]).log2(), e)
}

#[test]
fn convergence_is_second_order_in_space() {
    // Self-convergence against finer grids at one fixed Δt (its error is common to all).
    let dt = 0.001;
    let x: Vec<_> = [20, 40, 80].iter().map(|&n| positions_at(n, dt)).collect();
    let (mid, max, e) = orders(&x);
    println!(
        "Δs: midspan differences {:.3e}, {:.3e}, order {mid:.3}; max-norm {:.3e}, {:.3e}, order {max:.3}",
        e[0], e[1], e[2], e[3]
    );
    assert!((1.8..2.2).contains(&mid), "order in Δs at midspan {mid}");
    assert!((1.8..2.2).contains(&max), "order in Δs, max-norm {max}");
}

#[test]
fn convergence_is_second_order_in_time() {
    let x: Vec<_> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| positions_at(40, dt))
        .collect();
    let (mid, max, e) = orders(&x);
    println!(
        "Δt: midspan differences {:.3e}, {:.3e}, order {mid:.3}; max-norm {:.3e}, {:.3e}, order {max:.3}",
        e[0], e[1], e[2], e[3]
    );
    assert!((1.8..2.2).contains(&mid), "order in Δt at midspan {mid}");
    assert!((1.8..2.2).contains(&max), "order in Δt, max-norm {max}");
}

/// The fourth-order rows (docs/numerics.md §3.1) on the same release (midpoints started
/// from the mode shape itself): at least fourth order in Δs at a fixed Δt whose own error is
/// common to all grids. Measured: max-norm differences 2.18e-6, 9.42e-8 (order 4.53),
/// midspan 5.09e-7, 9.01e-9 (5.82); one grid further, 4.67 and 3.94. The finer grids
/// converge faster than Δs⁴ in the max-norm (4.5–4.9 in the linear regime, midspan
/// deflection 2 mm); at 2 cm a wave packet the nonlinear axial motion sends out from the
/// ends at t = 0 makes single-point differences erratic, so no upper bound is asserted.
#[test]
fn convergence_is_fourth_order_in_space_with_fourth_order_rows() {
    let dt = 0.001;
    let x: Vec<_> = [20, 40, 80]
        .iter()
        .map(|&n| positions_at_order(n, dt, SpaceOrder::Fourth))
        .collect();
    let (mid, max, e) = orders(&x);
    println!(
        "Δs, order 4: midspan differences {:.3e}, {:.3e}, order {mid:.3}; max-norm {:.3e}, {:.3e}, order {max:.3}",
        e[0], e[1], e[2], e[3]
    );
    assert!(mid > 3.7, "order in Δs at midspan {mid}");
    assert!(max > 3.7, "order in Δs, max-norm {max}");
    // N = 40 at order 4 differs from N = 80 by less than the box scheme's N = 80 from 160.
    let box_fine = orders(&[
        positions_at(40, dt),
        positions_at(80, dt),
        positions_at(160, dt),
    ])
    .2[3];
    assert!(e[3] < box_fine / 10.0, "{} against {box_fine}", e[3]);
}
