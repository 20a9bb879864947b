//! `run_render` (the `hockle render` path): the requested number of frames and a CSV whose
//! rows match the frames. Needs the real solver: ignored until issue 2 lands.

mod render_support;

use hockle::render::headless::run_render_with;
use hockle::render::{RenderOptions, run_render};
use hockle::scenario::Scene;
use hockle::ui::demo::DemoModel;
use std::path::Path;

fn frames_in(out: &Path) -> Vec<String> {
    let mut frames: Vec<String> = std::fs::read_dir(out)
        .expect("out dir")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("frame_") && n.ends_with(".png"))
        .collect();
    frames.sort();
    frames
}

fn csv_times(out: &Path) -> Vec<f64> {
    let csv = std::fs::read_to_string(out.join("observables.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(hockle::observe::CSV_HEADER));
    lines
        .map(|l| l.split(',').next().and_then(|x| x.parse().ok()).expect("t"))
        .collect()
}

/// The frame/CSV bookkeeping of `hockle render` on the demo model (no solver needed): the
/// protocol's end stops the run, frames are every K steps from the initial state, and the
/// CSV has exactly one row per frame, at the frames' times.
#[test]
fn render_on_the_demo_model_writes_every_kth_frame_and_matching_rows() {
    if render_support::renderer_or_skip("run_render_demo").is_none() {
        return;
    }
    let mut scene = Scene::default();
    scene.loading.d_end = 0.05; // demo: 0.005 per step at 5e-2 m/s, Δt = 0.1 s: 10 steps
    scene.loading.rate_m_per_s = 5e-2;
    let dt = scene.numerics.dt_s;
    for (max_frames, expected) in [(None, 4usize), (Some(2), 2)] {
        let out = render_support::output_dir().join(format!("run_render_demo_{expected}"));
        let _ = std::fs::remove_dir_all(&out);
        let opts = RenderOptions {
            out_dir: out.clone(),
            every: 3,
            size: (333, 217),
            quiet: true,
            max_frames,
        };
        run_render_with(&scene, opts, |s| Ok(DemoModel::new(s))).expect("render runs");
        let frames = frames_in(&out);
        let names: Vec<String> = (0..expected).map(|i| format!("frame_{i:06}.png")).collect();
        assert_eq!(frames, names);
        let img = image::open(out.join(&frames[expected - 1]))
            .expect("png")
            .to_rgba8();
        assert_eq!(img.dimensions(), (333, 217));
        let t = csv_times(&out);
        assert_eq!(t.len(), expected, "one CSV row per frame");
        for (i, t) in t.iter().enumerate() {
            assert!((t - 3.0 * dt * i as f64).abs() < 1e-9, "row {i} at t = {t}");
        }
    }
}

#[test]
fn render_writes_frames_and_matching_csv_rows() {
    if render_support::renderer_or_skip("run_render").is_none() {
        return;
    }
    let out = render_support::output_dir().join("run_render");
    let _ = std::fs::remove_dir_all(&out);
    let mut scene = Scene::default();
    scene.loading.d_end = 0.05;
    scene.loading.rate_m_per_s = 5e-2;
    run_render(
        scene,
        RenderOptions {
            out_dir: out.clone(),
            every: 3,
            size: (333, 217),
            quiet: true,
            max_frames: Some(5),
        },
    )
    .expect("render runs");
    let frames = frames_in(&out);
    assert_eq!(frames.len(), 5, "{frames:?}");
    assert_eq!(frames[0], "frame_000000.png");
    assert_eq!(frames[4], "frame_000004.png");
    let img = image::open(out.join(&frames[4])).expect("png").to_rgba8();
    assert_eq!(img.dimensions(), (333, 217));
    let t = csv_times(&out);
    assert_eq!(t.len(), 5, "one row per frame");
    let dt = Scene::default().numerics.dt_s;
    for w in t.windows(2) {
        assert!((w[1] - w[0] - 3.0 * dt).abs() < 1e-6, "{t:?}");
    }
}

#[test]
fn no_adapter_error_names_the_package() {
    let e = hockle::render::RenderError::NoAdapter("none".into());
    assert!(e.to_string().contains("mesa-vulkan-drivers"));
}
