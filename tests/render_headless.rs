//! `run_render` (the `hockle render` path): the requested number of frames and a CSV whose
//! rows match the frames. Needs the real solver: ignored until issue 2 lands.

mod render_support;

use hockle::render::{RenderOptions, run_render};
use hockle::scenario::Scene;

#[test]
#[ignore = "needs the core solver (issue 2)"]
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
    let mut frames: Vec<String> = std::fs::read_dir(&out)
        .expect("out dir")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("frame_") && n.ends_with(".png"))
        .collect();
    frames.sort();
    assert_eq!(frames.len(), 5, "{frames:?}");
    assert_eq!(frames[0], "frame_000000.png");
    assert_eq!(frames[4], "frame_000004.png");
    let img = image::open(out.join(&frames[4])).expect("png").to_rgba8();
    assert_eq!(img.dimensions(), (333, 217));
    let csv = std::fs::read_to_string(out.join("observables.csv")).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], hockle::observe::CSV_HEADER);
    assert_eq!(lines.len(), 1 + 5, "one row per frame");
    // Rows are 3 steps apart in time.
    let t: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().and_then(|x| x.parse().ok()).expect("t"))
        .collect();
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
