//! `run_render` (the `hockle render` path): the requested number of frames and a CSV whose
//! rows match the frames; the frames of a run share one camera (the background does not
//! move) and the rod fills the frame (the `fig6` sweep at 640×360).

use crate::render_support;

use crate::demo::DemoModel;
use hockle::cli::render::{RenderOptions, run_render, run_render_with};
use hockle::render::headless::CameraMode;
use hockle::scenario::Scene;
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
/// protocol's end stops the run, frames are every K steps from the initial state plus the
/// final state (the sampling rule of `hockle::run`; with `--max-frames` the run stops at the
/// limit, without a final frame), and the CSV has exactly one row per frame, at the frames'
/// times.
#[test]
fn render_on_the_demo_model_writes_every_kth_frame_and_matching_rows() {
    if render_support::renderer_or_skip("run_render_demo").is_none() {
        return;
    }
    let mut scene = Scene::default();
    scene.loading.d_end = 0.05; // demo: 0.005 per step at 5e-2 m/s, Δt = 0.1 s: 10 steps
    scene.loading.rate_m_per_s = 5e-2;
    let dt = scene.numerics.dt_s;
    // 10 steps with K = 3: steps 0, 3, 6, 9 and the final step 10.
    let all: &[u32] = &[0, 3, 6, 9, 10];
    for (max_frames, steps) in [(None, all), (Some(2), &all[..2])] {
        let expected = steps.len();
        let out = render_support::output_dir().join(format!("run_render_demo_{expected}"));
        let _ = std::fs::remove_dir_all(&out);
        let opts = RenderOptions {
            out_dir: out.clone(),
            every: 3,
            size: (333, 217),
            quiet: true,
            max_frames,
            ..RenderOptions::default()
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
        for (i, (t, &step)) in t.iter().zip(steps).enumerate() {
            assert!(
                (t - f64::from(step) * dt).abs() < 1e-9,
                "row {i} at t = {t}"
            );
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
            ..RenderOptions::default()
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

/// True for pixels of the rod or a clamp: the orange tube, its light stripe, the grey/blue
/// clamps — anything brighter or more saturated than the dark background and its grid.
fn is_object(p: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0.map(i32::from);
    let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
    hi > 120 || hi - lo > 60
}

/// The orange tube (not the clamps, not the grid triad).
fn is_tube(p: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0.map(i32::from);
    r > 90 && r > g + 20 && g > b && r - b > 60
}

/// Object pixels of `img`, dilated by `radius` px (covers the dark stripe and the edges).
fn object_mask(img: &image::RgbaImage, radius: i32) -> Vec<bool> {
    let (w, h) = (img.width() as i32, img.height() as i32);
    let mut mask = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            if is_object(img.get_pixel(x as u32, y as u32)) {
                for dy in -radius..=radius {
                    for dx in -radius..=radius {
                        let (u, v) = (x + dx, y + dy);
                        if (0..w).contains(&u) && (0..h).contains(&v) {
                            mask[(v * w + u) as usize] = true;
                        }
                    }
                }
            }
        }
    }
    mask
}

/// Fraction of the pixels away from the rod and clamps of either frame that differ between
/// two frames: 0 when the camera and the background stay put.
fn background_change(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let (ma, mb) = (object_mask(a, 6), object_mask(b, 6));
    let mut background = 0usize;
    let mut changed = 0usize;
    for (i, (pa, pb)) in a.pixels().zip(b.pixels()).enumerate() {
        if ma[i] || mb[i] {
            continue;
        }
        background += 1;
        if pa.0.iter().zip(pb.0).any(|(x, y)| x.abs_diff(y) > 6) {
            changed += 1;
        }
    }
    changed as f64 / background.max(1) as f64
}

/// The tube's larger side as a fraction of the frame's side along it (the larger of width
/// and height fractions).
fn tube_span(img: &image::RgbaImage) -> f64 {
    let (mut x0, mut x1, mut y0, mut y1) = (u32::MAX, 0, u32::MAX, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if is_tube(p) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if x0 > x1 {
        return 0.0;
    }
    let fw = f64::from(x1 - x0 + 1) / f64::from(img.width());
    let fh = f64::from(y1 - y0 + 1) / f64::from(img.height());
    fw.max(fh)
}

fn render_fig6(mode: CameraMode, name: &str) -> Vec<image::RgbaImage> {
    let out = render_support::output_dir().join(name);
    let _ = std::fs::remove_dir_all(&out);
    let scene = hockle::scenario::Scene::preset("fig6").expect("preset");
    run_render(
        scene,
        RenderOptions {
            out_dir: out.clone(),
            every: 100,
            size: (640, 360),
            quiet: true,
            camera: mode,
            ..RenderOptions::default()
        },
    )
    .expect("render runs");
    frames_in(&out)
        .iter()
        .map(|f| image::open(out.join(f)).expect("png").to_rgba8())
        .collect()
}

/// `hockle render --preset fig6 --size 640x360`: one camera for the whole sweep (the
/// background away from the rod is the same in every frame, while `--camera follow` moves
/// it), and the rod's larger side spans at least a third of the frame on most frames.
#[test]
fn fig6_frames_share_one_camera_and_the_rod_fills_the_frame() {
    if render_support::renderer_or_skip("render_fig6").is_none() {
        return;
    }
    let frames = render_fig6(CameraMode::Fixed, "render_fig6_fixed");
    assert!(frames.len() >= 30, "{} frames", frames.len());
    for (i, f) in frames.iter().enumerate().skip(1) {
        let moved = background_change(&frames[0], f);
        assert!(
            moved < 0.005,
            "frame {i}: {:.2} % of the background changed",
            100.0 * moved
        );
    }
    let spans: Vec<f64> = frames.iter().map(tube_span).collect();
    let filled = spans.iter().filter(|&&s| s >= 1.0 / 3.0).count();
    let mut sorted = spans.clone();
    sorted.sort_by(f64::total_cmp);
    eprintln!(
        "fig6 640x360: {} frames, rod span median {:.2}, min {:.2}; {filled} of them >= 1/3",
        frames.len(),
        sorted[sorted.len() / 2],
        sorted[0]
    );
    assert!(
        filled * 2 > frames.len() && sorted[sorted.len() / 2] >= 1.0 / 3.0,
        "the rod spans >= 1/3 of the frame on only {filled} of {} frames: {spans:.2?}",
        frames.len()
    );
    // The check can fail: a tracking camera moves the background.
    let follow = render_fig6(CameraMode::Follow, "render_fig6_follow");
    let moved = follow
        .iter()
        .skip(1)
        .map(|f| background_change(&follow[0], f))
        .fold(0.0, f64::max);
    eprintln!(
        "follow: up to {:.1} % of the background changed",
        100.0 * moved
    );
    assert!(
        moved > 0.02,
        "the follow camera should move the background ({moved})"
    );
}

/// `hockle render --camera fixed|follow`: fixed by default, anything else refused.
#[test]
fn the_camera_option_parses() {
    use clap::Parser;
    use hockle::cli::{Cli, Command};
    let camera = |extra: &[&str]| {
        let argv = ["hockle", "render", "--out", "f"]
            .iter()
            .chain(extra)
            .copied();
        match Cli::try_parse_from(argv).map(Cli::into_command) {
            Ok(Command::Render(a)) => Ok(a.camera),
            Ok(_) => panic!("expected render"),
            Err(e) => Err(e.to_string()),
        }
    };
    assert_eq!(camera(&[]), Ok(CameraMode::Fixed));
    assert_eq!(camera(&["--camera", "follow"]), Ok(CameraMode::Follow));
    assert_eq!(camera(&["--camera", "fixed"]), Ok(CameraMode::Fixed));
    let e = camera(&["--camera", "orbit"]).expect_err("refused");
    assert!(e.contains("fixed or follow"), "{e}");
}

/// A scene under gravity is shown with its weight down: the seabed's clamp axis along +x,
/// gravity along −z, and its floor (normal −g) horizontal; without gravity, no turn.
#[test]
fn scenes_under_gravity_are_turned_weight_down() {
    use hockle::render::headless::{gravity_up, rotated};
    use hockle::scenario::Scene;
    use hockle::simulation::Simulation;
    let scene = Scene::preset("seabed").expect("preset");
    let snap = Simulation::new(&scene).expect("scene").snapshot();
    let q = gravity_up(&snap, scene.gravity.into()).expect("a turn under gravity");
    let g = q * glam::Vec3::new(
        scene.gravity.x as f32,
        scene.gravity.y as f32,
        scene.gravity.z as f32,
    );
    assert!(
        (g.normalize() - glam::Vec3::NEG_Z).length() < 1e-6,
        "gravity turned to {g}"
    );
    let turned = rotated(&snap, q);
    let axis = glam::DVec3::from(turned.moving_clamp.position)
        - glam::DVec3::from(turned.fixed_clamp.position);
    assert!(
        (axis.normalize() - glam::DVec3::X).length() < 1e-6,
        "axis turned to {axis}"
    );
    // The straight rod at rest on the floor: every node at the same height.
    let heights: Vec<f64> = turned.centerline.iter().map(|p| p[2]).collect();
    let lowest = heights.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest > -1e-9, "no node below the clamps' height: {lowest}");
    assert!(
        gravity_up(
            &Simulation::new(&Scene::default())
                .expect("default")
                .snapshot(),
            [0.0; 3]
        )
        .is_none()
    );
}
