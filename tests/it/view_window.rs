//! The viewer window under Xvfb: runs the viewer for a bounded number of frames, saves the
//! window's last frame, exits cleanly, and the screenshot shows the egui panels and the rod.
//!
//! The parent test starts this same test binary under `xvfb-run -a -s "-screen 0
//! 1280x720x24"` running the ignored `viewer_child` test (winit allows one event loop per
//! process). The child `viewer_child` drives the window with the synthetic demo model
//! ([`crate::demo::DemoModel`]); `viewer_child_with_solver` is the same on the real solver.
//! Skips (printing why) only without xvfb-run/display AND without `HOCKLE_REQUIRE_GPU`.

use crate::demo::DemoModel;
use std::path::PathBuf;
use std::process::Command;

fn run_child(test: &str, shot: &PathBuf) -> bool {
    let exe = std::env::current_exe().expect("test executable path");
    let args = [
        test,
        "--exact",
        "--include-ignored",
        "--nocapture",
        "--test-threads=1",
    ];
    let has_xvfb = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    let mut cmd = if has_xvfb {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x720x24"])
            .arg(&exe)
            .args(args);
        c
    } else if std::env::var_os("DISPLAY").is_some() {
        let mut c = Command::new(&exe);
        c.args(args);
        c
    } else {
        let msg = "no xvfb-run and no DISPLAY (apt-get install xvfb)";
        if std::env::var_os("HOCKLE_REQUIRE_GPU").is_some() {
            panic!("HOCKLE_REQUIRE_GPU is set but {msg}");
        }
        eprintln!("SKIPPED viewer window test: {msg}");
        return false;
    };
    let out = cmd
        .env("HOCKLE_VIEW_SHOT", shot)
        .env("HOCKLE_VIEW_CHILD", "1")
        .output()
        .expect("the child viewer starts");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success()
        && stderr.contains("no GPU adapter")
        && std::env::var_os("HOCKLE_REQUIRE_GPU").is_none()
    {
        eprintln!("SKIPPED viewer window test: {stderr}");
        return false;
    }
    assert!(
        out.status.success(),
        "viewer child failed:\n{stdout}\n{stderr}"
    );
    eprintln!("{stderr}");
    true
}

fn child(demo: bool) {
    if std::env::var_os("HOCKLE_VIEW_CHILD").is_none() {
        return; // run by the parent test only
    }
    let shot = PathBuf::from(std::env::var_os("HOCKLE_VIEW_SHOT").expect("HOCKLE_VIEW_SHOT"));
    // HOCKLE_VIEW_FRAMES=0 keeps the window open (manual checks, e.g. idle CPU).
    let frames = std::env::var("HOCKLE_VIEW_FRAMES")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(30);
    let t0 = std::time::Instant::now();
    let scene = hockle::scenario::Scene::default();
    let opts = hockle::ui::ViewOptions {
        exit_after_frames: (frames > 0).then_some(frames),
        screenshot: Some(shot),
        timings: false,
    };
    if demo {
        let factory: hockle::sim_thread::ModelFactory<DemoModel> =
            Box::new(|s: &hockle::scenario::Scene| Ok(DemoModel::new(s)));
        hockle::ui::run_viewer_with(scene, opts, factory)
    } else {
        hockle::ui::run_viewer(scene, opts)
    }
    .expect("viewer runs and exits cleanly");
    eprintln!("viewer: 30 frames in {:.2} s", t0.elapsed().as_secs_f64());
}

#[test]
#[ignore = "run by viewer_window_shows_panels_and_rod under xvfb-run"]
fn viewer_child() {
    child(true);
}

#[test]
#[ignore = "run by viewer_window_with_solver_shows_panels_and_rod under xvfb-run"]
fn viewer_child_with_solver() {
    child(false);
}

fn assert_screenshot(shot: &PathBuf) {
    let img = image::open(shot).expect("screenshot written").to_rgba8();
    let (w, h) = img.dimensions();
    assert!(w >= 800 && h >= 500, "window size {w}×{h}");
    // The left egui panel: text (bright pixels) on the panel fill, in the top-left corner.
    let mut bright = 0;
    let mut panel = 0;
    for y in 0..h / 2 {
        for x in 0..200 {
            let p = img.get_pixel(x, y);
            if p[0] > 150 && p[1] > 150 && p[2] > 150 {
                bright += 1;
            }
            if (15..60).contains(&p[0]) && p[0].abs_diff(p[2]) < 8 {
                panel += 1;
            }
        }
    }
    assert!(bright > 300, "panel text present ({bright} bright pixels)");
    assert!(panel > 20_000, "panel fill present ({panel} pixels)");
    // The rod: orange tube pixels in the central 3-D view.
    let orange = (w / 4..3 * w / 4)
        .flat_map(|x| (0..h).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y);
            p[0] > 110 && i32::from(p[0]) > i32::from(p[2]) + 70 && p[0] > p[1] + 30
        })
        .count();
    assert!(
        orange > 500,
        "rod present in the 3-D view ({orange} orange pixels)"
    );
}

#[test]
fn viewer_window_shows_panels_and_rod() {
    if std::env::var_os("HOCKLE_VIEW_CHILD").is_some() {
        return;
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("output dir");
    let shot = dir.join("viewer_window.png");
    let _ = std::fs::remove_file(&shot);
    if run_child("view_window::viewer_child", &shot) {
        assert_screenshot(&shot);
    }
}

#[test]
fn viewer_window_with_solver_shows_panels_and_rod() {
    if std::env::var_os("HOCKLE_VIEW_CHILD").is_some() {
        return;
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("output dir");
    let shot = dir.join("viewer_window_solver.png");
    let _ = std::fs::remove_file(&shot);
    if run_child("view_window::viewer_child_with_solver", &shot) {
        assert_screenshot(&shot);
    }
}
