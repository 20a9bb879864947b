//! The analytic Jacobian of the step residual equals a central finite-difference Jacobian at
//! random states (with drag, coupling, anisotropy and a non-homogeneous rod; with gravity,
//! added mass, Stokes drag and every end condition, docs/numerics.md §12; with a floor and
//! its friction, §13.2).

use hockle_core::contact::floor::FloorModel;
use hockle_core::geometry::Centerline;
use hockle_core::rod::{DragModel, Fluid, InertiaModel, Profile, RodParams, RodState};
use hockle_core::solver::{ClampMotion, EndCondition, Ends, Numerics, RodSolver, SpaceOrder};
use nalgebra::{Matrix3, Vector3};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let fluid = Fluid {
        current: Vector3::new(0.05, -0.02, 0.01),
        ..Fluid::default()
    };
    let clamp = ClampMotion {
        velocity: Vector3::new(0.0, 0.0, -5e-3),
        angular_velocity: Vector3::new(0.0, 0.0, 0.3),
        axial_free: true,
    };
    check_jacobian(
        Some(fluid),
        Vector3::zeros(),
        Ends::default(),
        clamp,
        InertiaModel::Full,
        false,
    );
}

/// Gravity with buoyancy, added mass and both drag laws, with each end condition at each
/// end: the loads' derivatives (the weight turning with the frame, the added mass's rates)
/// and the end rows (q = 0, f = 0) are exact.
#[test]
fn jacobian_with_loads_and_end_conditions_matches_finite_differences() {
    let g = Vector3::new(3.0, -9.81, 2.0);
    let clamp = moving_clamp();
    let morison = Fluid {
        density: 500.0,
        added_mass: 1.0,
        current: Vector3::new(0.05, -0.02, 0.01),
        ..Fluid::default()
    };
    let stokes = stokes_fluid();
    use EndCondition::{Clamp, Free, Pinned, Sliding};
    let cases = [
        (Some(morison.clone()), Clamp, Free),
        (Some(stokes.clone()), Free, Free),
        (Some(stokes), Pinned, Sliding),
        (Some(morison), Sliding, Pinned),
        (None, Clamp, Clamp),
    ];
    for (fluid, fixed, moving) in cases {
        check_jacobian(
            fluid,
            g,
            Ends { fixed, moving },
            clamp,
            InertiaModel::Full,
            false,
        );
    }
}

/// The Stokes fluid (with added mass and a current) of the Jacobian checks.
fn stokes_fluid() -> Fluid {
    Fluid {
        density: 500.0,
        model: DragModel::Stokes,
        viscosity: 1e-3,
        added_mass: 0.5,
        current: Vector3::new(0.01, 0.03, -0.02),
        ..Fluid::default()
    }
}

/// A floor under the rod with friction, some nodes sticking and some slipping: the
/// floor's force and moment on each node and their derivatives in the interval blocks.
#[test]
fn jacobian_with_a_floor_and_friction_matches_finite_differences() {
    let clamp = moving_clamp();
    use EndCondition::{Clamp, Free, Pinned};
    for (fixed, moving) in [(Free, Free), (Clamp, Pinned)] {
        check_jacobian(
            None,
            Vector3::new(-9.81, 0.0, 0.0),
            Ends { fixed, moving },
            clamp,
            InertiaModel::Full,
            true,
        );
    }
}

/// The overdamped rod (`rod.inertia_model = "none"`, docs/numerics.md §14.3) with Stokes
/// drag, gravity and thermal forces (known loads, no derivative), at every end condition.
#[test]
fn overdamped_jacobian_matches_finite_differences() {
    let g = Vector3::new(3.0, -9.81, 2.0);
    let clamp = moving_clamp();
    let stokes = stokes_fluid();
    use EndCondition::{Clamp, Free, Pinned, Sliding};
    for (fixed, moving) in [
        (Clamp, Clamp),
        (Clamp, Sliding),
        (Free, Free),
        (Pinned, Free),
    ] {
        check_jacobian(
            Some(stokes.clone()),
            g,
            Ends { fixed, moving },
            clamp,
            InertiaModel::None,
            false,
        );
    }
}

/// A thermal rod with inertia (docs/numerics.md §14.3.1): v, ω at the α level with the
/// backward difference as their rate, mass, rotary and added inertia kept, at every end
/// condition.
#[test]
fn unresolved_inertia_jacobian_matches_finite_differences() {
    let g = Vector3::new(3.0, -9.81, 2.0);
    use EndCondition::{Clamp, Free, Pinned, Sliding};
    for (fixed, moving) in [
        (Clamp, Clamp),
        (Clamp, Sliding),
        (Free, Free),
        (Pinned, Free),
    ] {
        check_jacobian_with(
            &Numerics::default(),
            Some(stokes_fluid()),
            g,
            Ends { fixed, moving },
            moving_clamp(),
            InertiaModel::Full,
            false,
            true,
        );
    }
}

/// The fourth-order rows (docs/numerics.md §3.1): the condensed midpoint's dependence on
/// both nodes, with gravity throughout, with Morison drag and a flow, coupling and a
/// non-homogeneous rod, with Stokes drag and added mass at other ends, and overdamped.
#[test]
fn fourth_order_jacobian_matches_finite_differences() {
    let numerics = Numerics {
        space_order: SpaceOrder::Fourth,
        ..Numerics::default()
    };
    let morison = Fluid {
        density: 500.0,
        added_mass: 1.0,
        ..Fluid::default()
    };
    let axially_free = ClampMotion {
        axial_free: true,
        ..moving_clamp()
    };
    use EndCondition::{Clamp, Free, Pinned};
    let cases = [
        (
            Some(morison),
            Ends::default(),
            axially_free,
            InertiaModel::Full,
        ),
        (
            Some(stokes_fluid()),
            Ends {
                fixed: Pinned,
                moving: Free,
            },
            moving_clamp(),
            InertiaModel::Full,
        ),
        (
            Some(stokes_fluid()),
            Ends {
                fixed: Clamp,
                moving: Clamp,
            },
            moving_clamp(),
            InertiaModel::None,
        ),
    ];
    for (fluid, ends, clamp, inertia) in cases {
        let g = Vector3::new(3.0, -9.81, 2.0);
        check_jacobian_with(&numerics, fluid, g, ends, clamp, inertia, false, false);
    }
}

/// A clamp motion with every component non-zero.
fn moving_clamp() -> ClampMotion {
    ClampMotion {
        velocity: Vector3::new(1e-3, 2e-3, -5e-3),
        angular_velocity: Vector3::new(0.1, -0.2, 0.3),
        axial_free: false,
    }
}

fn check_jacobian(
    fluid: Option<Fluid>,
    g: Vector3<f64>,
    ends: Ends,
    clamp: ClampMotion,
    inertia_model: InertiaModel,
    floor: bool,
) {
    let thermal = inertia_model == InertiaModel::None;
    check_jacobian_with(
        &Numerics::default(),
        fluid,
        g,
        ends,
        clamp,
        inertia_model,
        floor,
        thermal,
    );
}

/// With `thermal` (box scheme and Stokes drag only), thermal forces act, which with
/// inertia also makes the velocities unresolved (docs/numerics.md §14.3.1).
#[allow(clippy::too_many_arguments)]
fn check_jacobian_with(
    numerics: &Numerics,
    fluid: Option<Fluid>,
    g: Vector3<f64>,
    ends: Ends,
    clamp: ClampMotion,
    inertia_model: InertiaModel,
    floor: bool,
    thermal: bool,
) {
    let mut rod = RodParams {
        intervals: 6,
        coupling: 0.1,
        inertia_model,
        ..RodParams::default()
    };
    rod.bending_stiffness_2 = Profile::Table(vec![[0.0, 5e-5], [1.0, 9e-5]]);
    rod.intrinsic_curvature[0] = Profile::Constant(0.3);
    let mut seed = 7u64;
    let mut state = RodState::straight(rod.intervals, 2.0);
    for n in &mut state.nodes {
        n.v = Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.1;
        n.w = Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.3;
        n.k += Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 3.0;
        n.f = Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 1e-3;
    }
    let mut line = Centerline::with_nodes(rod.intervals + 1);
    line.reconstruct(
        state.nodes.iter().map(|n| n.k),
        rod.ds(),
        &Matrix3::identity(),
        &Vector3::zeros(),
    );
    let mut solver = RodSolver::new(&rod, fluid, numerics, state);
    solver.set_ends(ends);
    solver.set_gravity(&g, rod.diameter_m);
    solver.set_frames(&line);
    let flow: Vec<Vector3<f64>> = (0..=rod.intervals)
        .map(|_| Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.05)
        .collect();
    if solver.fluid().is_some() {
        solver.set_flow(&line, &flow, 0.05);
    }
    if thermal {
        use rand_core::SeedableRng;
        solver.set_thermal(1e-6);
        solver.draw_thermal(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3), 0.05);
    }
    let h = 0.05;
    if floor {
        // A plane 0.3 m below the rod (normal +x, tilted) whose barrier reaches 0.5 m, so
        // that every node is loaded; slip velocity 0.05 m/s among node speeds of ~0.1 m/s.
        let mut model = FloorModel::new(
            Vector3::new(-0.3, 0.0, 0.0),
            Vector3::new(1.0, 0.2, -0.1),
            0.02,
            rod.reference_bending_stiffness(),
            rod.ds(),
            0.0,
        );
        model.activation_m = 0.5;
        model.stiffness = 0.1;
        model.friction = 0.4;
        model.slip_velocity = 0.05;
        solver.set_floor(Some(model));
        solver.begin_contact_step(&line, h);
    }
    // Evaluate at a point away from the old level so that every term is exercised.
    let mut x = solver.current_unknowns();
    for (i, xi) in x.iter_mut().enumerate() {
        *xi += 0.2 * lcg(&mut seed) * solver.unknown_scale(i);
    }
    let n = x.len();
    let mut r0 = vec![0.0; n];
    let jac = solver.step_jacobian(h, &clamp, &x, &mut r0);
    let mut rp = vec![0.0; n];
    let mut rm = vec![0.0; n];
    let mut worst: f64 = 0.0;
    for col in 0..n {
        let step = 1e-6 * solver.unknown_scale(col);
        let mut xp = x.clone();
        xp[col] += step;
        let mut xm = x.clone();
        xm[col] -= step;
        solver.step_residual(h, &clamp, &xp, &mut rp);
        solver.step_residual(h, &clamp, &xm, &mut rm);
        for row in 0..n {
            // Scaled Jacobian: derivative with respect to x / scale.
            let fd = (rp[row] - rm[row]) / 2e-6;
            let an = jac.get(row, col);
            let err = (fd - an).abs() / (1.0 + an.abs());
            assert!(
                err < 1e-5,
                "{ends:?}: row {row} col {col}: analytic {an:.9e} vs finite difference {fd:.9e}"
            );
            worst = worst.max(err);
        }
    }
    if floor {
        let touching = solver.floor().map_or(0, |f| f.touching());
        assert_eq!(
            touching,
            rod.intervals + 1,
            "every node on the floor's barrier"
        );
    }
    println!("worst relative Jacobian mismatch {worst:.2e}");
}
