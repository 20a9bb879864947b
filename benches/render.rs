//! Cost of drawing: building the tube mesh from a snapshot, and one offscreen 1280×720 frame
//! with readback on a kept renderer (lavapipe where there is no GPU).
//! `cargo bench --profile test --bench render` (needs a wgpu adapter; skips without one).

// criterion's macros make undocumented public functions.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hockle::render::headless::{ViewSettings, snapshot_image};
use hockle::render::mesh::{self, MeshOptions};
use hockle::render::{GpuContext, Renderer, synthetic};
use std::hint::black_box;

fn mesh_building(c: &mut Criterion) {
    let mut group = c.benchmark_group("tube_mesh");
    for n in [100, 400, 800] {
        let snap = synthetic::buckled(1.0, n, 0.3, 0.2, 1.0);
        let opts = MeshOptions::default();
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| mesh::build(black_box(&snap), &opts))
        });
    }
    group.finish();
}

fn offscreen_frame(c: &mut Criterion) {
    let gpu = match GpuContext::new_headless() {
        Ok(gpu) => gpu,
        Err(e) => {
            eprintln!("offscreen_frame skipped: {e}");
            return;
        }
    };
    let mut renderer = Renderer::new(gpu);
    let snap = synthetic::buckled(1.0, 100, 0.3, 0.2, 1.0);
    let view = ViewSettings::default();
    c.bench_function("offscreen_frame_1280x720", |b| {
        b.iter(|| snapshot_image(&mut renderer, &snap, (1280, 720), &view).expect("frame"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3));
    targets = mesh_building, offscreen_frame
}
criterion_main!(benches);
