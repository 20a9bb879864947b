//! Frame-time measurement of the offscreen renderer (not a test of correctness; timing
//! belongs in benchmarks, so it is ignored by default). Run:
//! `cargo test --test render_timing -- --ignored --nocapture`.

mod render_support;

use hockle::render::headless::{ViewSettings, render_snapshot_to_image, snapshot_image};
use hockle::render::synthetic;
use std::time::Instant;

#[test]
#[ignore = "timing report, run on demand"]
fn frame_times_1280x720() {
    let Some(mut renderer) = render_support::renderer_or_skip("frame_times") else {
        return;
    };
    eprintln!("adapter: {}", renderer.gpu().adapter_summary());
    let snap = synthetic::buckled(1.0, 100, 0.3, 0.2, 1.0);
    let view = ViewSettings::default();
    let t0 = Instant::now();
    let first = render_snapshot_to_image(&snap, (1280, 720), &view).expect("render");
    eprintln!(
        "render_snapshot_to_image (fresh device + shader compile + readback) 1280x720: {:.1} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    let _ = snapshot_image(&mut renderer, &snap, (1280, 720), &view).expect("warm-up");
    let n = 30;
    let t0 = Instant::now();
    for _ in 0..n {
        let _ = snapshot_image(&mut renderer, &snap, (1280, 720), &view).expect("render");
    }
    let per = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
    eprintln!("snapshot_image on a kept renderer, 1280x720 with readback: {per:.1} ms/frame");
    let t0 = Instant::now();
    let path = render_support::output_dir().join("timing.png");
    first.save(&path).expect("png");
    eprintln!(
        "PNG encode+write 1280x720: {:.1} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
}

#[test]
#[ignore = "timing report, run on demand"]
fn run_render_fps_1280x720_demo_model() {
    if render_support::renderer_or_skip("run_render_fps").is_none() {
        return;
    }
    let mut scene = hockle::scenario::Scene::default();
    scene.loading.rate_m_per_s = 5e-2;
    let out = render_support::output_dir().join("run_render_fps");
    let _ = std::fs::remove_dir_all(&out);
    let n = 40;
    let t0 = Instant::now();
    hockle::render::headless::run_render_with(
        &scene,
        hockle::render::RenderOptions {
            out_dir: out,
            every: 1,
            size: (1280, 720),
            quiet: true,
            max_frames: Some(n),
        },
        |s| Ok(hockle::ui::demo::DemoModel::new(s)),
    )
    .expect("render");
    let s = t0.elapsed().as_secs_f64();
    eprintln!(
        "run_render (demo model) 1280x720: {n} frames in {s:.2} s = {:.1} fps (incl. device start)",
        n as f64 / s
    );
}
