//! The command/snapshot layer and the UI logic, without a window: moving the d slider
//! changes the solver's target, pausing stops time, the worker sleeps at rest, a solver
//! failure is shown with the last good state kept and the controls still working.
//!
//! The checks run on the demo model and, where named so, on the solver's `Simulation`.

use crate::render_support;

use crate::demo::DemoModel;
use hockle::model::RodModel;
use hockle::scenario::Scene;
use hockle::sim_thread::{Command, ModelFactory, SimFrame, SimHandle};
use hockle::simulation::{Loading, StepReport};
use hockle::snapshot::RodSnapshot;
use hockle::ui::app::ViewerApp;
use hockle::ui::controls::Controls;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn demo_handle(scene: &Scene) -> SimHandle {
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    SimHandle::spawn(scene.clone(), factory, Box::new(|| {})).expect("worker starts")
}

/// Polls the app until `pred` holds for its newest frame.
fn wait_app(app: &mut ViewerApp, what: &str, pred: impl Fn(&SimFrame) -> bool) -> Arc<SimFrame> {
    let t0 = Instant::now();
    loop {
        app.poll();
        if let Some(f) = &app.frame
            && pred(f)
        {
            return f.clone();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn move_d_slider_changes_target(mut app: ViewerApp) {
    let old = app.controls.clone();
    app.controls.d_target = 0.4;
    let cmds = app.controls.commands_since(&old);
    assert_eq!(cmds, vec![Command::SetDTarget(0.4)]);
    app.send_all(cmds);
    let f = wait_app(&mut app, "d target 0.4", |f| f.loading.d_target == 0.4);
    assert!(f.loading.queue.is_empty());
    // The clamp then moves toward it.
    wait_app(&mut app, "d increasing", |f| f.snapshot.observables.d > 0.0);
}

fn pause_stops_time(mut app: ViewerApp) {
    let old = app.controls.clone();
    app.controls.d_target = 1.5;
    app.controls.rate_m_per_s = 1e-3; // slow: still moving when paused
    let cmds = app.controls.commands_since(&old);
    app.send_all(cmds);
    wait_app(&mut app, "time advancing", |f| {
        f.snapshot.observables.t > 0.0
    });
    let old = app.controls.clone();
    app.controls.paused = true;
    let cmds = app.controls.commands_since(&old);
    assert_eq!(cmds, vec![Command::Pause]);
    app.send_all(cmds);
    let paused = wait_app(&mut app, "paused", |f| f.stats.paused);
    // A step already under way may still land; after that, time stands still.
    std::thread::sleep(Duration::from_millis(100));
    app.poll();
    let t_paused = app.frame.as_ref().map(|f| f.snapshot.observables.t);
    std::thread::sleep(Duration::from_millis(300));
    app.poll();
    let t_later = app.frame.as_ref().map(|f| f.snapshot.observables.t);
    assert_eq!(t_paused, t_later, "time advanced while paused");
    assert!(t_later >= Some(paused.snapshot.observables.t));
    // Single step while paused advances exactly one step.
    let steps = app.frame.as_ref().map_or(0, |f| f.stats.steps);
    app.send_all(vec![Command::Step]);
    wait_app(&mut app, "one step", |f| f.stats.steps == steps + 1);
    std::thread::sleep(Duration::from_millis(200));
    app.poll();
    assert_eq!(app.frame.as_ref().map(|f| f.stats.steps), Some(steps + 1));
}

#[test]
fn d_slider_changes_the_target_demo_model() {
    let scene = Scene::default();
    let app = ViewerApp::new(&scene, demo_handle(&scene), None);
    move_d_slider_changes_target(app);
}

#[test]
fn pausing_stops_time_demo_model() {
    let scene = Scene::default();
    let app = ViewerApp::new(&scene, demo_handle(&scene), None);
    pause_stops_time(app);
}

#[test]
fn d_slider_changes_the_solver_target() {
    let scene = Scene::default();
    let sim = SimHandle::spawn_simulation(scene.clone(), Box::new(|| {})).expect("worker starts");
    move_d_slider_changes_target(ViewerApp::new(&scene, sim, None));
}

#[test]
fn pausing_stops_solver_time() {
    let scene = Scene::default();
    let sim = SimHandle::spawn_simulation(scene.clone(), Box::new(|| {})).expect("worker starts");
    pause_stops_time(ViewerApp::new(&scene, sim, None));
}

#[test]
fn worker_sleeps_when_the_rod_is_at_rest() {
    let scene = Scene::default();
    let mut app = ViewerApp::new(&scene, demo_handle(&scene), None);
    // Start state: d target 0 = current d: at rest, nothing to do.
    let f = wait_app(&mut app, "at rest", |f| f.stats.at_rest);
    std::thread::sleep(Duration::from_millis(300));
    app.poll();
    assert_eq!(
        app.frame.as_ref().map(|f| f.stats.steps),
        Some(f.stats.steps),
        "stepped at rest"
    );
    // A target change wakes it; reaching the target puts it back to sleep.
    app.send_all(vec![Command::SetRate(0.5), Command::SetDTarget(0.2)]);
    let f = wait_app(&mut app, "target reached and resting", |f| {
        f.stats.at_rest && f.snapshot.observables.d == 0.2
    });
    std::thread::sleep(Duration::from_millis(300));
    app.poll();
    assert_eq!(
        app.frame.as_ref().map(|f| f.stats.steps),
        Some(f.stats.steps)
    );
}

/// Demo model that fails at a given step; with `partial`, after advancing (as a step whose
/// first substeps were accepted keeps their end).
struct Failing {
    inner: DemoModel,
    steps: u32,
    fail_at: u32,
    partial: bool,
}

impl RodModel for Failing {
    fn step(&mut self) -> Result<StepReport, String> {
        if self.steps + 1 == self.fail_at {
            if self.partial {
                self.inner.step()?;
            }
            return Err("Newton did not converge after 6 halvings".into());
        }
        self.steps += 1;
        self.inner.step()
    }
    fn loading(&self) -> &Loading {
        self.inner.loading()
    }
    fn loading_mut(&mut self) -> &mut Loading {
        self.inner.loading_mut()
    }
    fn set_coupling(&mut self, k: f64) {
        self.inner.set_coupling(k);
    }
    fn snapshot(&self) -> RodSnapshot {
        self.inner.snapshot()
    }
    fn is_at_rest(&self) -> bool {
        self.inner.is_at_rest()
    }
    fn time_step_s(&self) -> f64 {
        self.inner.time_step_s()
    }
    fn protocol_done(&self) -> bool {
        self.inner.protocol_done()
    }
}

/// The viewer on a [`Failing`] model that fails at step 5 (after advancing, with `partial`),
/// driven until the error frame arrives: the app and that frame.
fn run_to_failure(scene: &Scene, partial: bool) -> (ViewerApp, Arc<SimFrame>) {
    let factory: ModelFactory<Failing> = Box::new(move |s: &Scene| {
        Ok(Failing {
            inner: DemoModel::new(s),
            steps: 0,
            fail_at: 5,
            partial,
        })
    });
    let sim = SimHandle::spawn(scene.clone(), factory, Box::new(|| {})).expect("worker starts");
    let mut app = ViewerApp::new(scene, sim, None);
    app.send_all(vec![Command::SetDTarget(1.0)]);
    let f = wait_app(&mut app, "the error", |f| f.error.is_some());
    (app, f)
}

#[test]
fn solver_failure_keeps_the_last_good_state_and_the_controls() {
    let scene = Scene::default();
    let (mut app, f) = run_to_failure(&scene, false);
    assert!(f.stats.paused, "an error pauses the run");
    assert_eq!(f.stats.steps, 4);
    let dt = scene.numerics.dt_s;
    assert!(
        (f.snapshot.observables.t - 4.0 * dt).abs() < 1e-9,
        "last good state kept"
    );
    // Controls still work.
    app.send_all(vec![Command::SetTwistTarget(2.0)]);
    wait_app(&mut app, "twist target", |f| {
        f.loading.twist_target_turns == 2.0
    });
    // The panel shows the message (run the layout headlessly).
    let ctx = egui::Context::default();
    let mut out = ctx.run_ui(egui::RawInput::default(), |ui| app.ui(ui, None));
    out.textures_delta.clear(); // no painter here
}

#[test]
fn a_failure_after_accepted_substeps_shows_the_state_it_kept() {
    let scene = Scene::default();
    let (_app, f) = run_to_failure(&scene, true);
    assert_eq!(f.stats.steps, 4, "the failed step is not counted");
    // The model kept the end of what it took of step 5; the viewer shows that state, not
    // the end of step 4.
    let dt = scene.numerics.dt_s;
    assert!(
        (f.snapshot.observables.t - 5.0 * dt).abs() < 1e-9,
        "shown t = {}",
        f.snapshot.observables.t
    );
}

#[test]
fn panels_lay_out_headlessly_and_send_nothing_untouched() {
    let scene = Scene::default();
    let mut app = ViewerApp::new(&scene, demo_handle(&scene), None);
    wait_app(&mut app, "first frame", |_| true);
    let ctx = egui::Context::default();
    for _ in 0..3 {
        let mut c = app.controls.clone();
        let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
            let cmds = hockle::ui::panels::controls_ui(ui, &mut c);
            assert!(cmds.is_empty(), "untouched controls sent {cmds:?}");
            hockle::ui::panels::readouts_ui(ui, app.frame.as_deref());
            hockle::ui::plots::plots_ui(
                ui,
                &app.history,
                &hockle::ui::equilibria::BranchStatus::Idle,
                None,
            );
        });
        out.textures_delta.clear(); // no painter here
    }
}

#[test]
fn reset_to_a_preset_restarts_time() {
    let scene = Scene::default();
    let mut app = ViewerApp::new(&scene, demo_handle(&scene), None);
    app.send_all(vec![Command::SetDTarget(1.0)]);
    wait_app(&mut app, "time advancing", |f| {
        f.snapshot.observables.t > 0.5
    });
    let t_before = app.frame.as_ref().map_or(0.0, |f| f.snapshot.observables.t);
    let fig7 = hockle::ui::presets::preset("fig7").expect("preset");
    app.controls = Controls::from_scene(&fig7);
    // Reset plays (as at launch); pause right after to look at the restarted run.
    app.send_all(vec![Command::Reset(Box::new(fig7)), Command::Pause]);
    let sent = app.sim.commands_sent();
    let f = wait_app(&mut app, "reset", |f| {
        f.commands_handled == sent && f.stats.paused
    });
    let dt = scene.numerics.dt_s;
    assert!(f.snapshot.observables.t < t_before, "time restarted");
    assert!(
        (f.snapshot.observables.t - f.stats.steps as f64 * dt).abs() < 1e-9,
        "steps counted from the reset"
    );
    assert!(f.error.is_none());
    // The panel shows what the worker does: paused, twist R = 1 of fig7.
    assert!(app.controls.paused);
    assert_eq!(app.controls.twist_target_turns, 1.0);
}

#[test]
fn recording_writes_every_kth_step_as_png_with_matching_csv_rows() {
    let Some(renderer) = render_support::renderer_or_skip("recording") else {
        return;
    };
    let scene = Scene::default();
    let viewport = hockle::ui::viewport::Viewport3d::new(renderer);
    let mut app = ViewerApp::new(&scene, demo_handle(&scene), Some(viewport));
    let out = render_support::output_dir().join("recording");
    let _ = std::fs::remove_dir_all(&out);
    app.export.folder = out.display().to_string();
    app.export.every = 5;
    app.export.size = (160, 120);
    app.send_all(vec![Command::SetSpeed(20.0), Command::SetDTarget(1.0)]);
    let cmds = app.export_action(hockle::ui::panels::ExportAction::StartRecording);
    assert_eq!(cmds, vec![Command::Record(Some(5))]);
    app.send_all(cmds);
    let t0 = Instant::now();
    while !app.export_status.contains("6 frames") {
        app.poll();
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "status: {}",
            app.export_status
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let cmds = app.export_action(hockle::ui::panels::ExportAction::StopRecording);
    app.send_all(cmds);
    // The worker may record one more frame before the stop command reaches it.
    let frames: usize = app
        .export_status
        .strip_prefix("wrote ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("status: {}", app.export_status));
    assert!(frames >= 6, "{}", app.export_status);
    let csv = std::fs::read_to_string(out.join("observables.csv")).expect("csv");
    let t: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().and_then(|x| x.parse().ok()).expect("t"))
        .collect();
    assert_eq!(t.len(), frames, "one row per frame");
    for w in t.windows(2) {
        assert!(
            (w[1] - w[0] - 5.0 * scene.numerics.dt_s).abs() < 1e-9,
            "{t:?}"
        );
    }
    for i in 0..frames {
        let img = image::open(out.join(format!("frame_{i:06}.png"))).expect("frame");
        assert_eq!((img.width(), img.height()), (160, 120));
    }
}

/// The 3-D view's camera is the user's: after an orbit and a zoom, a rod that grows out of
/// the view (a sweep past d = 1) does not refit it; "follow" tracks the rod; a fit frames
/// the path the moving clamp will travel.
#[test]
fn the_view_never_refits_behind_the_users_back() {
    use hockle::render::synthetic;
    use hockle::ui::panels::ViewChoice;
    use hockle::ui::viewport::{Viewport3d, run_extent};
    let Some(renderer) = render_support::renderer_or_skip("viewport_camera") else {
        return;
    };
    let device = renderer.gpu().device.clone();
    let egui_renderer = egui::mutex::RwLock::new(egui_wgpu::Renderer::new(
        &device,
        wgpu::TextureFormat::Rgba8Unorm,
        egui_wgpu::RendererOptions::default(),
    ));
    let mut v = Viewport3d::new(renderer);
    let ctx = egui::Context::default();
    let show = |v: &mut Viewport3d, snap: &Arc<RodSnapshot>, view: &ViewChoice| {
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(640.0, 400.0),
            )),
            ..Default::default()
        };
        let mut out = ctx.run_ui(raw, |ui| {
            egui::CentralPanel::default().show(ui, |ui| {
                v.show(ui, snap, view, &egui_renderer, 1.9);
            });
        });
        out.textures_delta.clear();
    };
    let view = ViewChoice::default();
    let straight = Arc::new(synthetic::straight(1.0, 50, 0.0));
    show(&mut v, &straight, &view);
    let fitted = v.camera;
    // The first fit frames the moving clamp's path to d = 1.9 (0.9 L past the fixed clamp).
    let bounds = (glam::Vec3::ZERO, glam::Vec3::ZERO);
    let (lo, hi) = run_extent(&straight, bounds, 1.9);
    assert!((hi - lo).max_element() > 1.8, "{lo} {hi}");
    // The user orbits and zooms; a much bigger rod arrives: the camera stays.
    v.camera.orbit(0.4, 0.1);
    v.camera.zoom(0.5);
    let user = v.camera;
    assert_ne!(user, fitted);
    let mut big = synthetic::straight(3.0, 50, 0.0);
    big.observables.t = 1.0;
    let big = Arc::new(big);
    for _ in 0..3 {
        show(&mut v, &big, &view);
    }
    assert_eq!(v.camera, user, "the camera was refitted");
    // "follow" moves toward the rod, keeping the user's direction.
    let follow = ViewChoice {
        follow: true,
        ..view
    };
    for _ in 0..30 {
        show(&mut v, &big, &follow);
    }
    assert_ne!(v.camera.distance_m, user.distance_m);
    assert_eq!(
        (v.camera.yaw_rad, v.camera.pitch_rad),
        (user.yaw_rad, user.pitch_rad)
    );
    // A fit on request moves it again.
    let before = v.camera;
    v.request_fit();
    show(&mut v, &big, &view);
    assert_ne!(v.camera, before, "Fit view did nothing");
}

/// Record PNGs use the view's camera: the same camera when the image is wider than the view,
/// widened (never narrowed) when it is narrower.
#[test]
fn recorded_frames_use_the_views_camera() {
    let Some(renderer) = render_support::renderer_or_skip("export_camera") else {
        return;
    };
    let v = hockle::ui::viewport::Viewport3d::new(renderer);
    // Before any draw the view counts as 16:9.
    assert_eq!(v.export_camera((1280, 720)), v.camera);
    assert_eq!(v.export_camera((1920, 720)), v.camera);
    let narrow = v.export_camera((600, 800));
    assert!(narrow.fov_y_rad > v.camera.fov_y_rad);
    assert_eq!(
        (narrow.target, narrow.distance_m),
        (v.camera.target, v.camera.distance_m)
    );
}

/// Readouts keep their digits at every scale: seconds of a cable, microseconds of DNA.
#[test]
fn readouts_stay_readable_at_the_scale_of_dna() {
    use hockle::ui::panels::readable;
    assert_eq!(readable(73.7, 2), "73.70");
    assert_eq!(readable(0.0, 2), "0.00");
    assert_eq!(readable(3.2e-3, 2), "3.20e-3");
    assert_eq!(readable(-4.567e-6, 1), "-4.57e-6");
    assert_eq!(readable(15.04, 1), "15.0");
}
