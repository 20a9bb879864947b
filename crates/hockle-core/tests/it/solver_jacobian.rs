//! The analytic Jacobian of the step residual equals a central finite-difference Jacobian at
//! random states (with drag, coupling, anisotropy and a non-homogeneous rod).

use hockle_core::rod::{Fluid, Profile, RodParams, RodState};
use hockle_core::solver::{ClampMotion, Numerics, RodSolver};
use nalgebra::Vector3;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let mut rod = RodParams {
        intervals: 6,
        coupling: 0.1,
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
    let fluid = Fluid {
        current: Vector3::new(0.05, -0.02, 0.01),
        ..Fluid::default()
    };
    let mut solver = RodSolver::new(&rod, Some(fluid), &Numerics::default(), state);
    let clamp = ClampMotion {
        velocity: Vector3::new(0.0, 0.0, -5e-3),
        angular_velocity: Vector3::new(0.0, 0.0, 0.3),
        axial_free: true,
    };
    let h = 0.05;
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
                "row {row} col {col}: analytic {an:.9e} vs finite difference {fd:.9e}"
            );
            worst = worst.max(err);
        }
    }
    println!("worst relative Jacobian mismatch {worst:.2e}");
}
