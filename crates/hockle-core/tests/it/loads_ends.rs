//! The loads of Appendix 1 inside the implicit step and the end conditions beyond clamps
//! (docs/numerics.md §12): a cantilever under its weight against beam theory and an
//! independent heavy-elastica shooting solve, the added mass's frequency shift, Stokes
//! settling at the terminal velocity broadside and end-on, a cantilever in a sheared
//! current against beam theory, a propped cantilever's
//! reactions, and the closure per end condition under adaptive steps.

use hockle_core::rod::{DisturbanceKind, DragModel, Fluid};
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::{DtMode, EndCondition, Ends, SpaceOrder};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The Table-1 rod as a cantilever along z (clamp at s = 0, free at s = L), no fluid, no
/// imperfection, under gravity `g` (m/s²) along +x.
fn cantilever(intervals: usize, g: f64) -> Scene {
    let mut scene = Scene::free_vibration(0.0, intervals, 0.1, 0.5);
    scene.ends = Ends {
        fixed: EndCondition::Clamp,
        moving: EndCondition::Free,
    };
    scene.gravity = Vector3::new(g, 0.0, 0.0);
    scene.loading.duration_s = Some(1.0);
    scene
}

/// Static tip position of `scene` (m), by rounds of relaxation to rest.
fn static_tip(scene: &Scene) -> Vector3<f64> {
    let mut sim = Simulation::new(scene).expect("scene");
    let rounds = sim.relax_to_rest(60, 1e-13).expect("relaxes");
    assert!(rounds < 60);
    let line = sim.centerline();
    line.positions[line.positions.len() - 1]
}

/// The heavy elastica by shooting (independent of the box scheme): A θ'' = −q (L − s) cos θ,
/// θ(0) = 0, θ'(L) = 0, with x' = sin θ, z' = cos θ; RK4 with `steps` steps, secant on
/// θ'(0). Returns the tip (x, z) (m).
fn heavy_elastica_tip(q: f64, a: f64, l: f64, steps: usize) -> (f64, f64) {
    let rhs = |s: f64, y: [f64; 4]| -> [f64; 4] {
        // y = (θ, θ', x, z)
        [y[1], -q * (l - s) * y[0].cos() / a, y[0].sin(), y[0].cos()]
    };
    let shoot = |k0: f64| -> [f64; 4] {
        let h = l / steps as f64;
        let mut y = [0.0, k0, 0.0, 0.0];
        for i in 0..steps {
            let s = i as f64 * h;
            let add = |y: [f64; 4], k: [f64; 4], c: f64| std::array::from_fn(|j| y[j] + c * k[j]);
            let k1 = rhs(s, y);
            let k2 = rhs(s + 0.5 * h, add(y, k1, 0.5 * h));
            let k3 = rhs(s + 0.5 * h, add(y, k2, 0.5 * h));
            let k4 = rhs(s + h, add(y, k3, h));
            y = std::array::from_fn(|j| {
                y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            });
        }
        y
    };
    let (mut k_a, mut k_b) = (q * l * l / (2.0 * a), 0.9 * q * l * l / (2.0 * a));
    let (mut r_a, mut r_b) = (shoot(k_a)[1], shoot(k_b)[1]);
    for _ in 0..60 {
        if r_b.abs() < 1e-15 {
            break;
        }
        let k_c = k_b - r_b * (k_b - k_a) / (r_b - r_a);
        (k_a, r_a) = (k_b, r_b);
        k_b = k_c;
        r_b = shoot(k_b)[1];
    }
    assert!(r_b.abs() < 1e-12, "shooting residual {r_b}");
    let y = shoot(k_b);
    (y[2], y[3])
}

#[test]
fn cantilever_under_a_small_weight_deflects_by_ql4_over_8a() {
    // qL³/A = 1e-3: the heavy elastica's first correction to qL⁴/(8A) is of relative order
    // (qL³/A)² ~ 1e-6.
    let base = Scene::free_vibration(0.0, 10, 0.1, 0.5);
    let rod = &base.rod;
    let (a, m, l) = (
        rod.reference_bending_stiffness(),
        rod.mass_per_length.at(0.5),
        rod.length_m,
    );
    let g = 1e-3 * a / (m * l.powi(3));
    let linear = m * g * l.powi(4) / (8.0 * a);
    // The heavy elastica at this load: the small-deflection correction, −1.25e-8.
    let (x_ref, _) = heavy_elastica_tip(m * g, a, l, 4000);
    let correction = (x_ref - linear) / linear;
    println!("heavy elastica: tip {x_ref:.12e} m, correction to qL⁴/8A {correction:.3e}");
    assert!(correction < 0.0 && correction.abs() < 1e-7);
    for n in [25, 50, 100, 200] {
        let tip = static_tip(&cantilever(n, g));
        let rel = (tip.x - linear) / linear;
        let vs_elastica = (tip.x - x_ref) / linear;
        println!(
            "N = {n}: tip deflection {:.12e} m, qL⁴/8A {linear:.12e}, rel {rel:.3e}, vs heavy elastica {vs_elastica:.2e}",
            tip.x
        );
        assert!(rel.abs() < 1e-3, "N = {n}: {rel}");
        // The box scheme is exact for the linear cantilever (its moment is the quadratic
        // q(L − s)²/2, which the interval means and the Lie midpoint reconstruction
        // integrate exactly): what is left is the nonlinear correction itself, at every N.
        assert!(vs_elastica.abs() < 1e-9, "N = {n}: {vs_elastica}");
    }
}

/// The large-load case of the Table-1 cantilever: qL³/A = 3, so the tip drops by ~0.3 L
/// and rises by ~0.06 L. Returns g (m/s²), the rod's length (m) and the shooting solution's
/// tip (m) with `steps` RK4 steps.
fn heavy_case(steps: usize) -> (f64, f64, (f64, f64)) {
    let base = Scene::free_vibration(0.0, 10, 0.1, 0.5);
    let rod = &base.rod;
    let (a, m, l) = (
        rod.reference_bending_stiffness(),
        rod.mass_per_length.at(0.5),
        rod.length_m,
    );
    let g = 3.0 * a / (m * l.powi(3));
    (g, l, heavy_elastica_tip(m * g, a, l, steps))
}

#[test]
fn cantilever_under_a_large_weight_matches_the_heavy_elastica() {
    let (g, l, (x_ref, z_ref)) = heavy_case(4000);
    let (_, _, (x_ref2, z_ref2)) = heavy_case(2000);
    assert!((x_ref - x_ref2).abs() < 1e-12 && (z_ref - z_ref2).abs() < 1e-12);
    let mut errors = Vec::new();
    for n in [50, 100, 200] {
        let tip = static_tip(&cantilever(n, g));
        let err = ((tip.x - x_ref).powi(2) + (tip.z - z_ref).powi(2)).sqrt() / l;
        println!(
            "N = {n}: tip ({:.9}, {:.9}) m, shooting ({x_ref:.9}, {z_ref:.9}), error {err:.3e} L",
            tip.x, tip.z
        );
        errors.push(err);
    }
    println!(
        "orders {:.3} {:.3}",
        (errors[0] / errors[1]).log2(),
        (errors[1] / errors[2]).log2()
    );
    // Measured: 2.38e-6, 5.96e-7, 1.49e-7 L at N = 50, 100, 200 (order 2.00).
    assert!(errors[1] < 1e-6, "N = 100: {}", errors[1]);
    assert!(errors[1] / errors[2] > 3.5, "not second order");
}

/// Midspan deflection history of the first clamped mode released with fluid `fluid`.
fn mode_history(fluid: Option<Fluid>, dt: f64, steps: usize) -> Vec<f64> {
    let mut scene = Scene::free_vibration(1e-3, 100, dt, 1.0);
    scene.fluid = fluid;
    let mut sim = Simulation::released_in_first_mode(&scene, 1e-3).expect("scene");
    let n = sim.solver().state().nodes.len();
    (0..steps)
        .map(|_| {
            sim.step().expect("step");
            sim.centerline().positions[n / 2].x
        })
        .collect()
}

/// Mean period (s) from the upward mean crossings, each located by the cubic through the
/// four samples around it.
fn period(signal: &[f64], dt: f64) -> f64 {
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let y: Vec<f64> = signal.iter().map(|v| v - mean).collect();
    let mut crossings = Vec::new();
    for i in 2..y.len() - 1 {
        if y[i - 1] < 0.0 && y[i] >= 0.0 {
            // Newton on the Lagrange cubic through i−2..i+1, from the linear guess.
            let p = |t: f64| -> (f64, f64) {
                let nodes = [-1.0, 0.0, 1.0, 2.0];
                let vals = [y[i - 2], y[i - 1], y[i], y[i + 1]];
                let (mut f, mut df) = (0.0, 0.0);
                for k in 0..4 {
                    let mut l = 1.0;
                    let mut dl = 0.0;
                    for j in 0..4 {
                        if j != k {
                            let c = 1.0 / (nodes[k] - nodes[j]);
                            dl = dl * (t - nodes[j]) * c + l * c;
                            l *= (t - nodes[j]) * c;
                        }
                    }
                    f += vals[k] * l;
                    df += vals[k] * dl;
                }
                (f, df)
            };
            let mut t = y[i - 1] / (y[i - 1] - y[i]);
            for _ in 0..20 {
                let (f, df) = p(t);
                t -= f / df;
            }
            crossings.push((i - 1) as f64 * dt + t * dt);
        }
    }
    assert!(crossings.len() >= 3, "too few crossings");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn added_mass_scales_the_first_bending_frequency() {
    let rod = Scene::default().rod;
    let m = rod.mass_per_length.at(0.5);
    // Water and C_a = 1 on the Table-1 rod: m_a = ρ_f πD²/4 = m (density 1000 kg/m³).
    let water = Fluid {
        density: 1000.0,
        normal_drag: 0.0,
        tangential_drag: 0.0,
        added_mass: 1.0,
        ..Fluid::default()
    };
    let ma = water.added_mass_per_length(rod.diameter_m);
    let expected = (m / (m + ma)).sqrt();
    let mut errors = Vec::new();
    for dt in [5e-3, 2.5e-3] {
        let steps = (4.0 / dt) as usize;
        let dry = period(&mode_history(None, dt, steps), dt);
        let wet = period(
            &mode_history(Some(water.clone()), dt, (6.0 / dt) as usize),
            dt,
        );
        let ratio = dry / wet;
        let rel = (ratio - expected) / expected;
        println!(
            "dt = {dt}: periods {dry:.7} s dry, {wet:.7} s wet; ratio {ratio:.7}, √(m/(m+m_a)) {expected:.7}, rel {rel:.2e}"
        );
        errors.push(rel);
    }
    assert!(errors[1].abs() < 1e-3, "relative error {}", errors[1]);
}

/// A straight rod free at both ends settling in a Stokes fluid under gravity `g` (m/s²,
/// inertial), for `t_end` s; returns the simulation.
fn settle(g: Vector3<f64>, t_end: f64) -> Simulation {
    let mut scene = Scene::free_vibration(0.0, 20, 0.1, 0.5);
    scene.rod.mass_per_length = 1.5e-3.into();
    scene.ends = Ends {
        fixed: EndCondition::Free,
        moving: EndCondition::Free,
    };
    scene.fluid = Some(Fluid {
        density: 1000.0,
        model: DragModel::Stokes,
        viscosity: 1e-3,
        ..Fluid::default()
    });
    scene.disturbance.kind = DisturbanceKind::None;
    scene.gravity = g;
    scene.loading.duration_s = Some(t_end);
    let mut sim = Simulation::new(&scene).expect("scene");
    while !sim.protocol_done() {
        sim.step().expect("step");
    }
    sim
}

#[test]
fn stokes_settling_reaches_the_terminal_velocity_broadside_and_end_on() {
    let g = 9.81;
    for (broadside, direction) in [(true, Vector3::x()), (false, Vector3::z())] {
        let t_end = 25.0;
        let sim = settle(direction * g, t_end);
        let scene = sim.scene();
        let fluid = scene.fluid.as_ref().expect("fluid");
        let rod = &scene.rod;
        let drag = fluid.stokes_drag(rod.length_m, rod.diameter_m);
        let xi = if broadside {
            drag.normal
        } else {
            drag.tangential
        };
        let w = rod.mass_per_length.at(0.5) - fluid.displaced_mass_per_length(rod.diameter_m);
        let terminal = w * g / xi;
        let mut worst = 0.0f64;
        for node in &sim.solver().state().nodes {
            let v = node.v;
            let along = v.dot(&direction);
            worst = worst.max((along - terminal).abs() / terminal);
            worst = worst.max((v - direction * along).norm() / terminal);
        }
        // The rod fell as a rigid body: the base pose integrates its velocity.
        let fall = sim.centerline().positions[0].dot(&direction);
        println!(
            "broadside {broadside}: terminal {terminal:.9e} m/s, worst node error {worst:.2e}, fell {fall:.4} m"
        );
        assert!(worst < 1e-6, "relative error {worst}");
        let tau = rod.mass_per_length.at(0.5) / xi;
        let expected_fall = terminal * (t_end - tau * (1.0 - (-t_end / tau).exp()));
        assert!(
            (fall - expected_fall).abs() < 1e-2 * expected_fall,
            "fell {fall}, expected {expected_fall}"
        );
    }
}

/// Tip deflection (m) of the Table-1 cantilever along z in an overdamped Stokes fluid whose
/// current is sheared, u = (g z, 0, 0) (`current_gradient` [[0, 0, g], 0, 0]), run to rest.
fn sheared_cantilever_tip(intervals: usize, g: f64) -> (f64, f64) {
    sheared_cantilever_tip_at(intervals, g, SpaceOrder::Second)
}

/// [`sheared_cantilever_tip`] with the rows of space order `order`.
fn sheared_cantilever_tip_at(intervals: usize, g: f64, order: SpaceOrder) -> (f64, f64) {
    let mut scene = cantilever(intervals, 0.0);
    scene.numerics.space_order = order;
    scene.rod.inertia_model = hockle_core::rod::InertiaModel::None;
    let mut fluid = Fluid {
        density: 1000.0,
        model: DragModel::Stokes,
        viscosity: 1e-3,
        ..Fluid::default()
    };
    fluid.current_gradient[(0, 2)] = g;
    scene.fluid = Some(fluid);
    scene.disturbance.kind = DisturbanceKind::None;
    scene.numerics.dt_mode = DtMode::Fixed;
    // The slowest overdamped time ξ_n L⁴/(1.875⁴ A) is 1.9 s here: 40 s is 21 of them.
    scene.numerics.dt_s = 0.05;
    scene.loading.duration_s = Some(40.0);
    let mut sim = Simulation::new(&scene).expect("scene");
    while !sim.protocol_done() {
        sim.step().expect("step");
    }
    let rod = &sim.scene().rod;
    let xi = sim
        .scene()
        .fluid
        .as_ref()
        .expect("fluid")
        .stokes_drag(rod.length_m, rod.diameter_m)
        .normal;
    let tip = sim.centerline().positions[intervals].x;
    (tip, xi)
}

/// A cantilever held at rest in a sheared current: the drag ξ_n g s grows linearly along it,
/// and its tip deflects by 11 q_L L⁴/(120 A), q_L = ξ_n g L (beam theory for a linearly
/// growing load).
#[test]
fn cantilever_in_a_sheared_current_deflects_as_beam_theory() {
    // A small shear: the tip deflects by ~1e-4 L, so the load stays normal to the rod.
    let g = 5e-5;
    let a = hockle_core::rod::RodParams::default().reference_bending_stiffness();
    let mut errors = Vec::new();
    for n in [10, 20, 40] {
        let (tip, xi) = sheared_cantilever_tip(n, g);
        let expected = 11.0 * xi * g / (120.0 * a);
        let error = (tip - expected).abs() / expected;
        println!("N = {n}: tip {tip:.9e} m, beam theory {expected:.9e} m, relative {error:.2e}");
        errors.push(error);
    }
    // Measured 4.53e-3, 1.14e-3, 2.84e-4: second order in Δs (the drag of each interval is
    // taken at its nodes' positions).
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!((order - 2.0).abs() < 0.1, "order {order}: {errors:?}");
    }
    assert!(errors[2] < 3.5e-4, "{errors:?}");
}

#[test]
fn pinned_pinned_rod_buckles_as_the_elastica() {
    // Both ends pinned, the rod released from a bow w ≈ ε sin(πs/L) of ε = 0.1 m and moved
    // to rest between its pins where they are: the pinned–pinned elastica of the same chord,
    // |f| = 4K(k)²A/L² at d = 2(1 − E/K) (the middle half of the clamped elastica of
    // length 2L; analytic::elastica_tension_at normalizes by 4π²A/(2L)²).
    let mut scene = Scene::free_vibration(0.1, 100, 0.1, 0.5);
    scene.ends = Ends {
        fixed: EndCondition::Pinned,
        moving: EndCondition::Pinned,
    };
    let mut sim = Simulation::new(&scene).expect("scene");
    sim.relax_to_rest(80, 1e-12).expect("relaxes");
    let line = sim.centerline();
    let last = line.positions.len() - 1;
    let l = scene.rod.length_m;
    let a = scene.rod.reference_bending_stiffness();
    let d = 1.0 - (line.positions[last] - line.positions[0]).norm() / l;
    let expected =
        -hockle_core::analytic::elastica_tension_at(d) * 4.0 * PI * PI * a / (4.0 * l * l);
    let nodes = &sim.solver().state().nodes;
    let force = nodes[0].f.norm();
    let law = sim.solver().constitutive();
    let end_moments = law.moment(0, &nodes[0].k, &nodes[0].f).norm()
        + law.moment(last, &nodes[last].k, &nodes[last].f).norm();
    let rel = (force - expected) / expected;
    println!(
        "d = {d:.6}: end force {force:.9e} N, elastica {expected:.9e} N, rel {rel:.2e}, end moments {end_moments:.1e} N m, closure {:.1e}",
        sim.closure_error()
    );
    assert!(rel.abs() < 1e-3, "relative error {rel}");
    assert!(end_moments < 1e-15);
    assert!(
        sim.closure_error() < 1e-12,
        "closure {}",
        sim.closure_error()
    );
}

#[test]
fn adaptive_steps_close_what_each_end_condition_holds() {
    // A cantilever, a propped cantilever, pinned–sliding and sliding–clamp rods, each
    // released from a bent shape under a small spatial gravity, compressed where a clamp
    // moves: each adaptive step leaves the closure
    // of what the moving end holds at round-off; a free end has none.
    // (A rod pinned at both ends has a zero mode in statics, the turn of the whole rod
    // about its chord, which leaves the adaptive start's relaxation stalling at round-off;
    // the pinned moving end is tested against a fixed clamp here, the pinned–pinned rod in
    // statics above.) Both space orders: at order 4 the midpoints follow each projection
    // (docs/numerics.md §3.1).
    let cases = [
        (EndCondition::Clamp, EndCondition::Free),
        (EndCondition::Clamp, EndCondition::Pinned),
        (EndCondition::Pinned, EndCondition::Sliding),
        (EndCondition::Sliding, EndCondition::Clamp),
    ];
    for (order, (fixed, moving)) in [SpaceOrder::Second, SpaceOrder::Fourth]
        .into_iter()
        .flat_map(|o| cases.map(|c| (o, c)))
    {
        let mut scene = Scene::free_vibration(0.05, 40, 0.05, 0.5);
        scene.numerics.space_order = order;
        scene.ends = Ends { fixed, moving };
        scene.gravity = Vector3::new(0.05, 0.02, 0.0);
        scene.numerics.dt_mode = DtMode::Adaptive;
        scene.numerics.closure_gain = 0.2;
        scene.loading.duration_s = Some(0.5);
        scene.loading.rate_m_per_s = 0.02;
        let mut sim = Simulation::new(&scene).expect("scene");
        let mut worst = 0.0f64;
        while !sim.protocol_done() {
            sim.step().expect("step");
            worst = worst.max(sim.closure_error());
            let nodes = &sim.solver().state().nodes;
            let law = sim.solver().constitutive();
            let last = nodes.len() - 1;
            if !moving.holds_frame() {
                let q = law.moment(last, &nodes[last].k, &nodes[last].f);
                assert!(q.norm() < 1e-9, "{moving:?}: end moment {q}");
            }
            if moving == EndCondition::Free {
                assert!(nodes[last].f.norm() < 1e-9, "end force {}", nodes[last].f);
            }
        }
        println!(
            "{order:?}, {fixed:?}–{moving:?}: d = {:.5}, worst closure {worst:.2e}",
            sim.end_shortening()
        );
        assert!(worst < 1e-11, "{order:?}, {moving:?}: closure {worst}");
    }
}

#[test]
fn scene_keys_of_loads_and_ends_parse_and_bad_values_name_the_key() {
    let text = r#"
[fluid]
model = "stokes"
viscosity = 2.0e-3
added_mass = 0.5
normal_resistance = 1.0e-3
current = [0.1, 0.0, 0.0]
current_gradient = [[0.0, 0.0, 0.2], [0.0, 0.0, 0.0], [0.0, -0.1, 0.0]]
[gravity]
g = [0.0, -9.81, 0.0]
[ends]
fixed = "pinned"
moving = "free"
[loading]
duration = 3.5
"#;
    let scene = Scene::from_toml_str(text, "test").expect("parses");
    let fluid = scene.fluid.clone().expect("fluid");
    assert_eq!(fluid.model, DragModel::Stokes);
    assert_eq!(fluid.viscosity, 2e-3);
    assert_eq!(fluid.added_mass, 0.5);
    assert_eq!(fluid.resistance, [Some(1e-3), None, None, None]);
    assert_eq!(fluid.current_gradient[(0, 2)], 0.2);
    assert_eq!(fluid.current_gradient[(2, 1)], -0.1);
    assert!((fluid.current_gradient.abs().sum() - 0.3).abs() < 1e-15);
    assert_eq!(scene.gravity, Vector3::new(0.0, -9.81, 0.0));
    assert_eq!(scene.ends.fixed, EndCondition::Pinned);
    assert_eq!(scene.ends.moving, EndCondition::Free);
    assert_eq!(scene.loading.duration_s, Some(3.5));
    assert_eq!(scene.expected_steps(), 35);
    // Written and read back unchanged.
    let again = Scene::from_toml_str(&scene.to_toml_string().expect("writes"), "again")
        .expect("reads back");
    assert_eq!(again, scene);
    // The default preset documents every key and is the Table-1 scene.
    assert_eq!(
        Scene::preset("default").expect("preset").ends,
        Ends::default()
    );
    let bad = [
        ("[fluid]\nmodel = \"oseen\"", "fluid.model"),
        ("[fluid]\nviscosity = -1.0", "fluid.viscosity"),
        ("[fluid]\nadded_mass = -0.1", "fluid.added_mass"),
        (
            "[fluid]\ntangential_resistance = -1.0",
            "fluid.tangential_resistance",
        ),
        (
            "[fluid]\nbending_resistance = nan",
            "fluid.bending_resistance",
        ),
        (
            "[fluid]\ncurrent_gradient = [[0.0, 0.0, nan], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
            "fluid.current_gradient",
        ),
        (
            "[fluid]\ncurrent_gradient = [[0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
            "fluid.current_gradient",
        ),
        ("[gravity]\ng = [0.0, inf, 0.0]", "gravity.g"),
        ("[gravity]\ng = [0.0, 1.0]", "gravity.g"),
        ("[gravity]\nh = 1.0", "gravity.h"),
        ("[ends]\nfixed = \"glued\"", "ends.fixed"),
        ("[ends]\nmoving = 3", "ends.moving"),
        ("[ends]\nmoving = \"free\"", "loading.duration"),
        ("[loading]\nduration = 0.0", "loading.duration"),
    ];
    for (text, key) in bad {
        let err = Scene::from_toml_str(text, "bad")
            .expect_err(text)
            .to_string();
        assert!(err.contains(key), "{text}: {err}");
    }
}

/// The `cable` preset: the cable sags below its clamps and bows downstream in the sheared
/// current before its pop-out; the twist then pops a loop that touches itself (a hockle);
/// Tw + Wr (Fuller's writhe) stays at R throughout.
#[test]
fn the_cable_preset_sags_bows_and_hockles_without_passing_through_itself() {
    let mut scene = Scene::preset("cable").expect("preset");
    scene.loading.d_end = 0.46;
    let mut sim = Simulation::new(&scene).expect("scene");
    let mut before_popout = None;
    let mut worst_link = 0.0f64;
    let mut contacts = 0;
    while !sim.protocol_done() {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        let o = sim.observables();
        worst_link = worst_link.max((o.link() - scene.loading.twist_turns).abs());
        contacts = contacts.max(o.contacts);
        if before_popout.is_none() && o.d >= 0.3 {
            let line = sim.centerline();
            before_popout = Some((line.positions[line.positions.len() / 2], o.writhe));
        }
    }
    let (mid, wr) = before_popout.expect("d = 0.3 reached");
    let o = sim.observables();
    println!(
        "at d = 0.3: midpoint {mid:?}, Wr {wr:.3}; at d = {:.2}: Wr {:.3}, {contacts} contacts, \
         |Tw + Wr − R| ≤ {worst_link:.1e}",
        o.d, o.writhe
    );
    assert!(mid.x < -0.1, "the cable sags below its clamps: {mid:?}");
    assert!(mid.y > 0.01, "and bows downstream (+y): {mid:?}");
    assert!(wr < 0.5, "no loop yet at d = 0.3: Wr = {wr}");
    assert!(
        o.writhe > 0.9,
        "a loop after the pop-out: Wr = {}",
        o.writhe
    );
    assert!(contacts >= 1, "the loop touches itself");
    assert!(worst_link < 1e-2, "the link drifted by {worst_link}");
}

/// The heavy elastica at fourth order in space (docs/numerics.md §3.1): the weight enters
/// at the nodes and, interpolated in body components, at the midpoints. Measured 2.74e-8,
/// 2.22e-9, 1.57e-10, 1.04e-11 L at N = 40, 80, 160, 320 (orders 3.62, 3.83, 3.92).
#[test]
fn cantilever_under_a_large_weight_matches_the_heavy_elastica_at_fourth_order() {
    let (g, l, (x_ref, z_ref)) = heavy_case(4000);
    let errors: Vec<f64> = [40, 80, 160]
        .iter()
        .map(|&n| {
            let mut scene = cantilever(n, g);
            scene.numerics.space_order = SpaceOrder::Fourth;
            let tip = static_tip(&scene);
            ((tip.x - x_ref).powi(2) + (tip.z - z_ref).powi(2)).sqrt() / l
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|p| (p[0] / p[1]).log2()).collect();
    println!("order 4: errors {errors:?} L, orders {orders:?}");
    assert!(orders[1] > 3.6, "fourth order expected: {orders:?}");
    // N = 40 at order 4 beats N = 200 of the box scheme (1.49e-7 L).
    assert!(errors[0] < 1.49e-7, "{errors:?}");
}

/// The sheared current at fourth order in space: the flow in body components is taken at
/// the nodes and interpolated to the midpoints. Measured 3.61e-7 at N = 10 against the box
/// scheme's 4.53e-3; from N = 20 on (5.8e-9, 1.6e-8) the error is beam theory's own, the
/// tip's geometric nonlinearity (deflection 1e-4 L, relative (1e-4)²).
#[test]
fn cantilever_in_a_sheared_current_at_fourth_order() {
    let g = 5e-5;
    let a = hockle_core::rod::RodParams::default().reference_bending_stiffness();
    let (tip, xi) = sheared_cantilever_tip_at(10, g, SpaceOrder::Fourth);
    let expected = 11.0 * xi * g / (120.0 * a);
    let error = (tip - expected).abs() / expected;
    println!(
        "order 4, N = 10: tip {tip:.9e} m, beam theory {expected:.9e} m, relative {error:.2e}"
    );
    assert!(error < 1e-6, "{error}");
}
