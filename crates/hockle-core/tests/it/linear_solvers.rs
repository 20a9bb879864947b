//! The block LU (the default) and the banded LU are the same elimination with the same
//! pivots, so a run gives the same trajectory with either to round-off: the Table-1 scene
//! (R = 1, fluid, spatial disturbance) through buckling, and the Fig. 10 rod with
//! tension–torsion coupling (k_c = 0.1) on a coarser grid.

use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::LinearSolver;

/// End tension P and the nodal unknowns after `steps` steps of `scene` with `solver`.
fn run(mut scene: Scene, solver: LinearSolver, steps: usize) -> (Vec<f64>, Vec<f64>) {
    scene.numerics.linear_solver = solver;
    let mut sim = Simulation::new(&scene).expect("scene");
    let mut tension = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step().expect("step");
        tension.push(sim.observables().end_tension);
    }
    (tension, sim.solver().current_unknowns())
}

fn assert_same(scene: &Scene, steps: usize, what: &str) {
    let (p_block, x_block) = run(scene.clone(), LinearSolver::Block, steps);
    let (p_banded, x_banded) = run(scene.clone(), LinearSolver::Banded, steps);
    let dp = p_block
        .iter()
        .zip(&p_banded)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    let scale = p_banded.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    println!("{what}: max |ΔP| = {dp:.2e} (max |P| = {scale:.3})");
    // The Newton tolerance (1e-10 on the scaled update) bounds how far two iterations with
    // differently rounded solves may end apart.
    assert!(dp <= 1e-7 * scale.max(1.0), "{what}: |ΔP| = {dp:e}");
    for (i, (a, b)) in x_block.iter().zip(&x_banded).enumerate() {
        let tol = 1e-7 * (1.0 + b.abs()) * solver_scale(&x_banded, i);
        assert!((a - b).abs() <= tol, "{what}: unknown {i}: {a} vs {b}");
    }
}

/// The largest magnitude of the same component (v, ω, κ or f) over the grid, so that the
/// comparison is relative to that component's size.
fn solver_scale(x: &[f64], i: usize) -> f64 {
    let c = i % 12 / 3;
    x.chunks_exact(12)
        .flat_map(|n| &n[3 * c..3 * c + 3])
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-12)
}

#[test]
fn block_and_banded_lu_give_the_same_run() {
    let mut scene = Scene::default();
    scene.loading.twist_turns = 1.0;
    // 60 s at Table 1's 5e-3 m/s: through the onset into the buckled branch, d = 0.3.
    assert_same(&scene, 600, "Table-1 scene, R = 1");

    let mut coupled = Scene::preset("fig10").expect("preset");
    coupled.rod.intervals = 40;
    coupled.loading.rate_m_per_s = 0.05;
    assert_same(&coupled, 150, "fig10 preset, k_c = 0.1, N = 40");
}
