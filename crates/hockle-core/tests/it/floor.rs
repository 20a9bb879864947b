//! Floor contact (docs/numerics.md §13.2): a rod resting on the floor carries its buoyant
//! weight, and on an inclined floor it rolls, slides or sticks as rigid-body mechanics with
//! Coulomb friction says.

use hockle_core::contact::barrier;
use hockle_core::rod::{DisturbanceKind, DragModel, Fluid};
use hockle_core::scenario::{FloorSpec, Scene};
use hockle_core::simulation::Simulation;
use hockle_core::solver::{EndCondition, Ends};
use nalgebra::Vector3;

/// The Table-1 rod (N = 20) along z, free at both ends, no imperfection, under gravity
/// `g` (m/s², inertial) on a floor with normal +x and friction `mu`, its centerline at the
/// gap where the barrier carries the normal component of the weight (no bounce at the
/// start), steps of `dt` (s) for `t_end` s.
fn on_floor(g: Vector3<f64>, mu: f64, fluid: Option<Fluid>, dt: f64, t_end: f64) -> Scene {
    let mut scene = Scene::free_vibration(0.0, 20, dt, 0.5);
    scene.ends = Ends {
        fixed: EndCondition::Free,
        moving: EndCondition::Free,
    };
    scene.fluid = fluid;
    scene.disturbance.kind = DisturbanceKind::None;
    scene.gravity = g;
    scene.loading.duration_s = Some(t_end);
    let normal = Vector3::x();
    let spec = FloorSpec {
        normal,
        friction: mu,
        slip_velocity: 1e-4,
        ..FloorSpec::default()
    };
    let rod = &scene.rod;
    let model = spec.model(rod, rod.diameter_m, &scene.gravity, scene.fluid.as_ref());
    let displaced = scene
        .fluid
        .as_ref()
        .map_or(0.0, |f| f.displaced_mass_per_length(rod.diameter_m));
    let pressing = (rod.mass_per_length.at(0.5) - displaced) * (-g.dot(&normal));
    let gap = resting_gap(model.stiffness, model.activation_m, pressing);
    scene.floor = Some(FloorSpec {
        point: -normal * (0.5 * rod.diameter_m + gap),
        ..spec
    });
    scene
}

/// The gap (m) at which the barrier of stiffness `kappa` (N/m²) and reach `g_hat` (m)
/// carries `load` (N/m): κ|b′(g)| = load, by bisection (|b′| falls monotonically).
fn resting_gap(kappa: f64, g_hat: f64, load: f64) -> f64 {
    let (mut lo, mut hi) = (1e-6 * g_hat, g_hat);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if kappa * barrier::slope(mid, g_hat).abs() > load {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Runs `scene` to its end, calling `each` after every step.
fn run(scene: &Scene, mut each: impl FnMut(&Simulation)) -> Simulation {
    let mut sim = Simulation::new(scene).expect("scene");
    while !sim.protocol_done() {
        sim.step().expect("step");
        each(&sim);
    }
    sim
}

/// Mean inertial velocity (m/s) and mean spin about the rod's axis (rad/s) of the nodes.
fn mean_motion(sim: &Simulation) -> (Vector3<f64>, f64) {
    let nodes = &sim.solver().state().nodes;
    let frames = &sim.centerline().frames;
    let mut u = Vector3::zeros();
    let mut spin = 0.0;
    for (n, f) in nodes.iter().zip(frames) {
        u += f.transpose() * n.v;
        spin += n.w.z;
    }
    let k = nodes.len() as f64;
    (u / k, spin / k)
}

#[test]
fn a_rod_resting_on_the_floor_carries_its_buoyant_weight() {
    let fluid = Fluid {
        density: 500.0,
        model: DragModel::Stokes,
        viscosity: 1e-3,
        ..Fluid::default()
    };
    let g = Vector3::new(-9.81, 0.0, 0.0);
    let mut scene = on_floor(g, 0.3, Some(fluid.clone()), 0.1, 5.0);
    // Dropped from half its resting gap higher: it has to settle.
    if let Some(floor) = scene.floor.as_mut() {
        floor.point.x -= 1e-4;
    }
    let sim = run(&scene, |_| {});
    let rod = &sim.scene().rod;
    let w = (rod.mass_per_length.at(0.5) - fluid.displaced_mass_per_length(rod.diameter_m)) * 9.81;
    let o = sim.observables();
    let per_length = o.floor_force / rod.length_m;
    let error = (per_length - w).abs() / w;
    println!(
        "floor force per length {per_length:.12e} N/m, buoyant weight {w:.12e} N/m, relative {error:.2e}"
    );
    let (u, _) = mean_motion(&sim);
    println!(
        "mean velocity {:.3e} m/s, friction {:.3e} N",
        u.norm(),
        o.floor_friction
    );
    assert!(error < 1e-6, "relative error {error}");
    assert!(u.norm() < 1e-9, "at rest: {u}");
    assert!(
        o.floor_friction < 1e-9 * o.floor_force,
        "nothing slides: no friction"
    );
}

/// θ = 30° incline, the rod lying across the slope (broadside): it rolls without slipping
/// when μ ≥ tan θ / 3 (a solid cylinder, I₃ = mD²/8), a = (2/3) g sin θ; below, it slides
/// with a = g (sin θ − μ cos θ) and spins up at α = 4 μ g cos θ / D. The rod spins at
/// u/(D/2) ~ 10³–10⁴ rad/s, and the body-frame unknowns turn with it: the error is second
/// order in Δt with a large constant (ωΔt), so it is checked at two steps.
#[test]
fn across_an_inclined_floor_the_rod_rolls_or_slides_and_spins() {
    let theta = 30f64.to_radians();
    let g = 9.81;
    let gravity = Vector3::new(-theta.cos(), theta.sin(), 0.0) * g;
    for mu in [0.1, 0.5] {
        let errors: Vec<f64> = [1e-4, 1e-5]
            .into_iter()
            .map(|dt| broadside_error(gravity, g, theta, mu, dt))
            .collect();
        let order = (errors[0] / errors[1]).log10();
        println!("mu {mu}: observed order in dt {order:.2}");
        assert!(
            errors[1] < 1e-4,
            "mu {mu}: relative error {:.2e} at dt = 1e-5",
            errors[1]
        );
        assert!(
            (1.7..2.3).contains(&order),
            "mu {mu}: order {order:.2}, not 2"
        );
    }
}

/// The largest relative error of the acceleration and the spin-up of the broadside run
/// with friction `mu` at step `dt` (s), over 100 steps.
fn broadside_error(gravity: Vector3<f64>, g: f64, theta: f64, mu: f64, dt: f64) -> f64 {
    {
        let scene = on_floor(gravity, mu, None, dt, 100.0 * dt);
        let mut samples = Vec::new();
        let sim = run(&scene, |s| {
            samples.push((s.solver().time(), mean_motion(s)))
        });
        let d = sim.scene().rod.diameter_m;
        // Acceleration and spin-up over the second half (after the friction's transient).
        let (t1, (u1, w1)) = samples[samples.len() / 2];
        let (t2, (u2, w2)) = *samples.last().expect("samples");
        let a = (u2.y - u1.y) / (t2 - t1);
        let alpha = (w2 - w1) / (t2 - t1);
        let rolls = mu >= theta.tan() / 3.0;
        let (a_expected, alpha_expected) = if rolls {
            // Rolling down +y with the contact point at −(D/2) x: u + ω ẑ × (−(D/2) x̂) = 0
            // makes the spin about the axis (+z) u/(D/2).
            let a = 2.0 / 3.0 * g * theta.sin();
            (a, a / (0.5 * d))
        } else {
            // Friction −f ŷ at −(D/2) x̂: the moment (D/2) f ẑ spins the rod the same way.
            let a = g * (theta.sin() - mu * theta.cos());
            (a, 4.0 * mu * g * theta.cos() / d)
        };
        let slip = u2.y - w2 * 0.5 * d;
        println!(
            "mu {mu}, dt {dt:e}: a {a:.9} (expected {a_expected:.9}), alpha {alpha:.6e} (expected {alpha_expected:.6e}), slip {slip:.3e} m/s"
        );
        if rolls {
            assert!(
                slip.abs() < 1e-4,
                "rolling: the contact point creeps at most ε ({slip})"
            );
        } else {
            assert!(slip > 1e-4, "sliding: the contact point slips ({slip})");
        }
        ((a - a_expected).abs() / a_expected).max((alpha - alpha_expected).abs() / alpha_expected)
    }
}

/// θ = 30° incline, the rod lying along the slope (end-on): tan θ > μ = 0.3 slides at
/// a = g (sin θ − μ cos θ); tan θ < μ = 0.8 sticks (creeps below the slip velocity).
#[test]
fn along_an_inclined_floor_the_rod_slides_at_the_coulomb_limit_or_sticks() {
    let theta = 30f64.to_radians();
    let g = 9.81;
    let gravity = Vector3::new(-theta.cos(), 0.0, theta.sin()) * g;
    for mu in [0.3, 0.8] {
        let scene = on_floor(gravity, mu, None, 1e-3, 0.1);
        let mut samples = Vec::new();
        run(&scene, |s| {
            samples.push((s.solver().time(), mean_motion(s).0))
        });
        let (t1, u1) = samples[samples.len() / 2];
        let (t2, u2) = *samples.last().expect("samples");
        let a = (u2.z - u1.z) / (t2 - t1);
        println!("mu {mu}: a {a:.9}, speed {:.3e} m/s", u2.norm());
        if mu < theta.tan() {
            let expected = g * (theta.sin() - mu * theta.cos());
            assert!(
                (a - expected).abs() < 1e-4 * expected,
                "a = {a}, expected {expected}"
            );
        } else {
            assert!(u2.norm() < 1e-4, "sticks: creeps below ε, {}", u2.norm());
            assert!(a.abs() < 1e-3, "no acceleration: {a}");
        }
    }
}

/// The `seabed` preset to d = 0.45: the cable rests on the floor while it winds, then
/// hockles — a loop stands up off the floor and touches itself (Wr passes 1 with contact
/// pairs) — and the link stays R = 3 throughout, so the rod never passed through itself.
#[test]
fn the_seabed_cable_hockles_without_losing_its_link() {
    let mut scene = Scene::preset("seabed").expect("preset");
    scene.loading.d_end = 0.45;
    let r = scene.loading.twist_turns;
    let mut worst_link = 0.0_f64;
    let mut resting = 0.0_f64;
    let mut first_contact = None;
    let sim = run(&scene, |s| {
        let o = s.observables();
        worst_link = worst_link.max((o.link() - r).abs());
        if o.d < 0.3 {
            resting = resting.max(o.floor_force);
        }
        if o.contacts > 0 && first_contact.is_none() {
            first_contact = Some((o.d, o.writhe));
        }
    });
    let o = sim.observables();
    println!(
        "link error {worst_link:.2e}, floor force before the hockle up to {resting:.3e} N, first contact at (d, Wr) = {first_contact:?}, end Wr {:.3}, floor force {:.3e} N",
        o.writhe, o.floor_force
    );
    // A pass through itself changes the link by ±2; the writhe's Fuller increments over the
    // snap leave 1.7e-3 (measured at Δt = 0.1 s).
    assert!(worst_link < 5e-3, "Tw + Wr drifted from R by {worst_link}");
    assert!(
        resting > 0.0,
        "the cable rests on the floor before it hockles"
    );
    let (d, _) = first_contact.expect("the loop touches itself");
    assert!((0.3..0.45).contains(&d), "hockle at d = {d}");
    assert!(o.writhe > 1.0, "a loop: Wr = {}", o.writhe);
}

/// Gravity and temperature change live: the seabed cable without its weight leaves the
/// floor's barrier, with it back it is pressed again; a scene without Stokes drag refuses a
/// temperature, naming the key, and keeps its state.
#[test]
fn gravity_and_temperature_change_live_or_are_refused_with_the_key() {
    let mut scene = Scene::preset("seabed").expect("preset");
    scene.loading.d_end = 0.05;
    // Untwisted, so that it lies straight on the floor: with its three turns the cable is
    // beyond its Greenhill twist, and the equilibrium a hybrid run starts from is already a
    // shallow helix that presses on the floor without any weight (docs/numerics.md §11.1).
    scene.loading.twist_turns = 0.0;
    let mut sim = Simulation::new(&scene).expect("scene");
    for _ in 0..20 {
        sim.step().expect("step");
    }
    let pressed = sim.observables().floor_force;
    sim.set_gravity(Vector3::zeros()).expect("no weight");
    for _ in 0..20 {
        sim.step().expect("step");
    }
    let weightless = sim.observables().floor_force;
    println!("floor force {pressed:.3e} N with weight, {weightless:.3e} N without");
    assert!(
        pressed > 0.0 && weightless < 0.5 * pressed,
        "{pressed} -> {weightless}"
    );
    let e = sim
        .set_temperature(300.0)
        .expect_err("Morison drag: no thermal forces");
    assert!(e.to_string().contains("thermal.temperature"), "{e}");
    assert_eq!(sim.scene().thermal.temperature_k, 0.0, "nothing changed");
    let e = sim
        .set_gravity(Vector3::new(f64::NAN, 0.0, 0.0))
        .expect_err("NaN");
    assert!(e.to_string().contains("gravity.g"), "{e}");
    assert_eq!(sim.scene().gravity, Vector3::zeros(), "nothing changed");
}
