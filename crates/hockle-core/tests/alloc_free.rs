//! The step loop allocates nothing: a counting global allocator proves that
//! `Simulation::step()` and `Simulation::observables()` make no heap allocation in steady
//! state, for the default scene (fluid and spatial disturbance), a rod without fluid, a
//! twisted rod with tension–torsion coupling, and a step the solver has to split into
//! substeps.
//!
//! Allocations are counted only on the thread that switched counting on, so the other tests
//! of this binary, running in parallel, do not disturb the count.

// A counting global allocator is an `unsafe impl GlobalAlloc`.
#![allow(unsafe_code)]

use hockle_core::rod::DisturbanceKind;
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn note(bytes: usize) {
    // `try_with`: the thread-locals may already be gone while a thread shuts down.
    let on = COUNTING.try_with(|c| c.get()).unwrap_or(false);
    if on {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
        let _ = BYTES.try_with(|b| b.set(b.get() + bytes as u64));
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; the bookkeeping only
// touches `const`-initialized thread-locals, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with counting on; returns its result and the (allocations, bytes) it made.
fn counted<T>(f: impl FnOnce() -> T) -> (T, u64, u64) {
    ALLOCATIONS.with(|a| a.set(0));
    BYTES.with(|b| b.set(0));
    COUNTING.with(|c| c.set(true));
    let out = f();
    COUNTING.with(|c| c.set(false));
    (out, ALLOCATIONS.with(|a| a.get()), BYTES.with(|b| b.get()))
}

#[test]
fn the_counter_sees_an_allocation() {
    let (v, n, bytes) = counted(|| std::hint::black_box(vec![1u8; 64]));
    assert_eq!(v.len(), 64);
    assert!(n >= 1 && bytes >= 64, "{n} allocations, {bytes} bytes");
    let ((), n, _) = counted(|| {
        std::hint::black_box(1 + 1);
    });
    assert_eq!(n, 0);
}

/// Warms `sim` up, then takes `steps` counted steps, each followed by `observables()`;
/// asserts none of them allocated. Returns the largest substep count seen.
fn assert_steps_allocate_nothing(
    name: &str,
    sim: &mut Simulation,
    warmup: usize,
    steps: usize,
) -> u32 {
    for _ in 0..warmup {
        sim.step()
            .unwrap_or_else(|e| panic!("{name}: warm-up step failed: {e}"));
    }
    let mut max_substeps = 0;
    for k in 0..steps {
        let (report, n, bytes) = counted(|| sim.step());
        let report = report.unwrap_or_else(|e| panic!("{name}: step failed: {e}"));
        assert_eq!(
            n,
            0,
            "{name}: step {} (after {warmup} warm-up steps, {} substeps) made {n} heap \
             allocations ({bytes} bytes)",
            warmup + k + 1,
            report.substeps
        );
        max_substeps = max_substeps.max(report.substeps);
        let (obs, n, bytes) = counted(|| sim.observables());
        assert!(obs.closure_error.is_finite());
        assert_eq!(
            n, 0,
            "{name}: observables() made {n} allocations ({bytes} bytes)"
        );
    }
    assert!(sim.solver().state().is_finite(), "{name}: state not finite");
    max_substeps
}

#[test]
fn default_scene_steps_allocate_nothing() {
    let scene = Scene::default();
    assert!(scene.fluid.is_some());
    assert_eq!(scene.disturbance.kind, DisturbanceKind::Spatial);
    let mut sim = Simulation::new(&scene).expect("scene");
    assert_steps_allocate_nothing("default scene", &mut sim, 5, 20);
}

#[test]
fn steps_without_fluid_allocate_nothing() {
    let scene = Scene {
        fluid: None,
        ..Scene::default()
    };
    let mut sim = Simulation::new(&scene).expect("scene");
    assert_steps_allocate_nothing("no fluid", &mut sim, 5, 20);
}

#[test]
fn twisted_coupled_rod_steps_allocate_nothing() {
    let mut scene = Scene::default();
    scene.loading.twist_turns = 1.5;
    scene.rod.coupling = 0.2;
    scene.loading.rate_m_per_s = 5e-2;
    let mut sim = Simulation::new(&scene).expect("scene");
    assert_steps_allocate_nothing("twisted, coupled", &mut sim, 5, 20);
    // A live twist and coupling change, and a planar disturbance, do not allocate either.
    sim.loading_mut().twist_target_turns = 2.0;
    sim.set_coupling(-0.1);
    assert_steps_allocate_nothing("twisted, coupled, live changes", &mut sim, 2, 10);
}

#[test]
fn planar_disturbance_and_return_sweep_allocate_nothing() {
    let mut scene = Scene::default();
    scene.disturbance.kind = DisturbanceKind::Planar;
    scene.disturbance.amplitude = 1e-3;
    scene.loading.return_sweep = true;
    scene.loading.d_end = 0.01;
    scene.loading.rate_m_per_s = 0.01;
    let mut sim = Simulation::new(&scene).expect("scene");
    assert_steps_allocate_nothing("planar, return sweep", &mut sim, 3, 5);
    // Count every step through the turn at d_end (the queue of targets is popped) and the
    // sweep back down to the smallest d.
    let mut steps = 0;
    while !sim.protocol_done() {
        assert!(steps < 400, "the sweep did not finish in 400 steps");
        assert_steps_allocate_nothing("planar, return sweep", &mut sim, 0, 1);
        steps += 1;
    }
    assert!(sim.loading().queue.is_empty());
}

#[test]
fn substepped_steps_allocate_nothing() {
    // The first step of a sweep from the straight rod with a long Δt fails Newton at full
    // length and is split (8 substeps here); later steps take one. So the split step is
    // counted without warm-up: nothing is allocated even on the very first step.
    let mut scene = Scene::default();
    scene.loading.rate_m_per_s = 0.01;
    scene.numerics.dt_s = 0.3;
    let mut sim = Simulation::new(&scene).expect("scene");
    let max_substeps = assert_steps_allocate_nothing("substepping", &mut sim, 0, 3);
    assert!(
        max_substeps > 1,
        "the scene was meant to provoke substeps but every step took one"
    );
}
