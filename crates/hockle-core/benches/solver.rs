//! Cost of the solver's pieces against the grid size N: one time step, the residual and
//! Jacobian assembly, the factorization and the solve (block LU against the banded
//! reference), and the frame reconstruction.
//! `cargo bench --bench solver` (add `-- --quick` for a fast pass).

// criterion's macros make undocumented public functions; the FMA probes call
// target-feature functions after checking the CPU.
#![allow(missing_docs, unsafe_code)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use hockle_core::geometry::Centerline;
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::ClampMotion;
use hockle_core::solver::abd::AbdMatrix;
use hockle_core::solver::banded::BandedMatrix;
use hockle_core::solver::discretization::BANDWIDTH;
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

const SIZES: [usize; 5] = [50, 100, 200, 400, 800];

/// The Table-1 scene (R = 1, spatial disturbance) with N intervals, advanced to a buckled
/// state at d ≈ 0.1, where quasi-static steps take their typical 3 Newton iterations.
fn buckled(intervals: usize) -> Simulation {
    let mut scene = Scene::default();
    scene.rod.intervals = intervals;
    scene.loading.twist_turns = 1.0;
    let mut sim = Simulation::new(&scene).expect("scene");
    while sim.end_shortening() < 0.1 {
        sim.step().expect("step");
    }
    sim
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    for n in SIZES {
        let mut sim = buckled(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sim.step().expect("step"))
        });
    }
    group.finish();
}

fn assembly_and_linear_solve(c: &mut Criterion) {
    let mut factors = Vec::new();
    let mut asm = c.benchmark_group("residual_jacobian");
    for n in SIZES {
        let sim = buckled(n);
        let mut solver = hockle_core::solver::RodSolver::new(
            &sim.scene().rod,
            sim.scene().fluid.clone(),
            &sim.scene().numerics,
            sim.solver().state().clone(),
        );
        let x = solver.current_unknowns();
        let mut res = vec![0.0; x.len()];
        let mut jac = AbdMatrix::new(n);
        let clamp = ClampMotion::default();
        asm.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| solver.assemble_into(0.1, &clamp, black_box(&x), &mut res, &mut jac))
        });
        asm.throughput(Throughput::Elements(residual_flops(n)));
        asm.bench_with_input(BenchmarkId::new("residual_only", n), &n, |b, _| {
            b.iter(|| solver.step_residual(0.1, &clamp, black_box(&x), &mut res))
        });
        // Assembled here as well: a filtered bench run skips the closures above.
        solver.assemble_into(0.1, &clamp, &x, &mut res, &mut jac);
        let mut banded = BandedMatrix::new(x.len(), BANDWIDTH, BANDWIDTH);
        solver.assemble_into(0.1, &clamp, &x, &mut res, &mut banded);
        factors.push((n, jac, banded, res));
    }
    asm.finish();
    // Factorization and solve apart: a factorization serves many chord solves.
    let mut factor = c.benchmark_group("factor");
    for (n, jac, banded, _) in &factors {
        let mut lu = jac.clone();
        factor.bench_with_input(BenchmarkId::new("block", n), n, |b, _| {
            b.iter(|| {
                lu.clone_from(jac);
                lu.factor().expect("factor");
            })
        });
        let mut lu = banded.clone();
        factor.bench_with_input(BenchmarkId::new("banded", n), n, |b, _| {
            b.iter(|| {
                lu.clone_from(banded);
                lu.factor().expect("factor");
            })
        });
    }
    factor.finish();
    let mut solve = c.benchmark_group("solve");
    for (n, jac, banded, res) in &mut factors {
        jac.factor().expect("factor");
        banded.factor().expect("factor");
        let mut rhs = res.clone();
        solve.throughput(Throughput::Elements(block_solve_flops(*n)));
        solve.bench_with_input(BenchmarkId::new("block", *n), n, |b, _| {
            b.iter(|| {
                rhs.copy_from_slice(res);
                jac.solve(black_box(&mut rhs));
            })
        });
        solve.throughput(Throughput::Elements(banded_solve_flops(*n)));
        solve.bench_with_input(BenchmarkId::new("banded", *n), n, |b, _| {
            b.iter(|| {
                rhs.copy_from_slice(res);
                banded.solve(black_box(&mut rhs));
            })
        });
    }
    solve.finish();
}

/// Floating-point operations of one residual on N intervals, counted in
/// `discretization.rs`: 98 per node (the α levels and rates of nine unknowns, the moment)
/// and 247 per interval (means, the four row blocks with their cross products, drag,
/// scaling).
fn residual_flops(n: usize) -> u64 {
    (98 * (n + 1) + 247 * n) as u64
}

/// Flops of one block-LU solve: per interval an 18×18 and a 12×12 matrix–vector product
/// (two flops per multiply–add) and 24 additions; the closing 12×12 product.
fn block_solve_flops(n: usize) -> u64 {
    (n * (2 * (18 * 18 + 12 * 12) + 24) + 2 * 144) as u64
}

/// Flops of one banded solve: forward 2·kl, backward 2·(kl + ku) per row.
fn banded_solve_flops(n: usize) -> u64 {
    (12 * (n + 1) * 2 * (3 * BANDWIDTH)) as u64
}

/// The floor: this CPU's fused multiply–add rate, from twelve independent chains of
/// four-wide FMAs (AVX2) or eight-wide (AVX-512), enough to cover the FMA latency on two
/// units. Criterion's throughput line reads in flops per second.
fn floor(c: &mut Criterion) {
    const CHAINS: usize = 12;
    const ROUNDS: usize = 10_000;
    let mut group = c.benchmark_group("floor");
    #[cfg(target_arch = "x86_64")]
    {
        // The two kernels are written out: one generic body shared by both lost the AVX2
        // build's vectorization (13.5 instead of 55 GFlop/s).
        #[target_feature(enable = "avx2,fma")]
        fn fma_avx2(seed: f64) -> f64 {
            let mut acc = [[seed; 4]; CHAINS];
            let m = [0.999_999_9; 4];
            let a = [1e-9; 4];
            for _ in 0..ROUNDS {
                for v in acc.iter_mut() {
                    for k in 0..4 {
                        v[k] = v[k].mul_add(m[k], a[k]);
                    }
                }
            }
            acc.iter().flatten().sum()
        }
        #[target_feature(enable = "avx512f")]
        fn fma_avx512(seed: f64) -> f64 {
            let mut acc = [[seed; 8]; CHAINS];
            let m = [0.999_999_9; 8];
            let a = [1e-9; 8];
            for _ in 0..ROUNDS {
                for v in acc.iter_mut() {
                    for k in 0..8 {
                        v[k] = v[k].mul_add(m[k], a[k]);
                    }
                }
            }
            acc.iter().flatten().sum()
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            group.throughput(Throughput::Elements((2 * 4 * CHAINS * ROUNDS) as u64));
            // SAFETY: the CPU has the features the kernel is compiled for.
            group.bench_function("fma_avx2", |b| {
                b.iter(|| unsafe { fma_avx2(black_box(1.0)) })
            });
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            group.throughput(Throughput::Elements((2 * 8 * CHAINS * ROUNDS) as u64));
            // SAFETY: as above.
            group.bench_function("fma_avx512", |b| {
                b.iter(|| unsafe { fma_avx512(black_box(1.0)) })
            });
        }
    }
    group.finish();
}

fn reconstruction(c: &mut Criterion) {
    let mut group = c.benchmark_group("reconstruct");
    for n in SIZES {
        let sim = buckled(n);
        let kappa: Vec<Vector3<f64>> = sim.solver().state().nodes.iter().map(|n| n.k).collect();
        let mut line = Centerline::with_nodes(n + 1);
        let ds = sim.solver().ds();
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                line.reconstruct(
                    kappa.iter().copied(),
                    ds,
                    &Matrix3::identity(),
                    &Vector3::zeros(),
                )
            })
        });
    }
    group.finish();
}

/// A step of the buckled Table-1 rod (N = 100, d ≈ 0.1, no pair in reach) with self-contact
/// off, on, and on with the clamps' bodies as segments (`coarse_clamp_bodies`, 2 × 101 more
/// segments in the broad phase): the cost of contact where a scene has none.
fn contact_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("contact_step");
    for (name, on, bodies) in [
        ("off", false, false),
        ("on", true, false),
        ("on_with_segment_bodies", true, true),
    ] {
        let mut scene = Scene::default();
        scene.loading.twist_turns = 1.0;
        // The clamp stops at d = 0.1: the thousands of measured steps stay there (the rod
        // held near its buckled equilibrium, no pair in reach).
        scene.loading.d_end = 0.1;
        scene.contact.self_contact = on;
        scene.contact.coarse_clamp_bodies = bodies;
        let mut sim = Simulation::new(&scene).expect("scene");
        while sim.end_shortening() < 0.1 - 1e-9 {
            sim.step().expect("step");
        }
        group.bench_function(name, |b| b.iter(|| sim.step().expect("step")));
    }
    group.finish();
}

/// Broad and narrow phase on a helix whose turns nearly touch (pitch 1.2 D), 20 segments per
/// turn and N/20 turns: the tube and the grid keep their ratio as N grows, as a finer grid of
/// a longer rod would.
fn contact_detection(c: &mut Criterion) {
    use hockle_core::contact::{ContactModel, ContactSet};
    let mut group = c.benchmark_group("contact_detection");
    for n in [100, 200, 400, 800] {
        let turns = n as f64 / 20.0;
        let pts: Vec<Vector3<f64>> = (0..=n)
            .map(|i| {
                let th = std::f64::consts::TAU * turns * i as f64 / n as f64;
                Vector3::new(
                    0.05 * th.cos(),
                    0.05 * th.sin(),
                    0.024 * th / std::f64::consts::TAU,
                )
            })
            .collect();
        let ds = (pts[1] - pts[0]).norm();
        let model = ContactModel::for_rod(0.02, 1.0, ds);
        let mut set = ContactSet::new();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                set.broad_phase(&model, black_box(&pts), 0.01);
                set.narrow_phase(&model, &pts);
                set.active().len()
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = floor, step, assembly_and_linear_solve, reconstruction, contact_step, contact_detection
}
criterion_main!(benches);
