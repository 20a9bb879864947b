//! The window: winit 0.30 `ApplicationHandler`, egui-winit for input, egui-wgpu's `Painter`
//! for the surface and egui's drawing. Frames are drawn only on input, on a new snapshot
//! (the worker wakes the loop through an `EventLoopProxy`), or when egui asks for one.

use super::app::ViewerApp;
use super::controls::DEFAULT_SPEED;
use super::viewport::Viewport3d;
use crate::model::RodModel;
use crate::render::{GpuContext, Renderer};
use crate::scenario::Scene;
use crate::sim_thread::{ModelFactory, SimHandle, SimThreadError};
use anyhow::Context as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::{StartCause, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

/// Options of [`super::run_viewer`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ViewOptions {
    /// Close the window after this many frames (for scripts and CI).
    pub exit_after_frames: Option<u64>,
    /// Save the window's last frame to this PNG at exit (with `exit_after_frames`).
    pub screenshot: Option<PathBuf>,
    /// Print timings to stderr: the first frame, each branch trace's latency, and once a
    /// second the wall time, simulated time, steps and twist (for measuring the viewer).
    pub timings: bool,
}

/// What [`ViewOptions::timings`] prints, and what it printed last.
#[derive(Default)]
struct TimingLog {
    last_latency: Option<super::equilibria::BranchLatency>,
    next_tick_s: f64,
}

impl TimingLog {
    /// Prints what changed since the last call, `wall_s` after launch.
    fn log(&mut self, wall_s: f64, app: &ViewerApp) {
        let latency = app.equilibria.latency();
        if latency != self.last_latency
            && let Some(l) = latency
        {
            let s = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
            eprintln!(
                "timings: branches R={} k_c={} first_s={} refined_s={}",
                l.twist_turns,
                l.coupling,
                s(l.first_s),
                s(l.refined_s)
            );
        }
        self.last_latency = latency;
        if wall_s >= self.next_tick_s {
            self.next_tick_s = wall_s.floor() + 1.0;
            if let Some(f) = app.frame.as_ref() {
                let o = &f.snapshot.observables;
                eprintln!(
                    "timings: wall_s={wall_s:.3} t_s={:.4} steps={} d={:.4} twist_target={:.4} \
                     lk={:.4} ms_per_step={:.2} real_time_factor={:.2}",
                    o.t,
                    f.stats.steps,
                    o.d,
                    f.loading.twist_target_turns,
                    o.link(),
                    f.stats.ms_per_step,
                    f.stats.real_time_factor
                );
            }
        }
    }
}

/// Wake-up sent by the simulation worker.
#[derive(Clone, Copy, Debug)]
pub struct Wake;

struct Running {
    window: Arc<Window>,
    state: egui_winit::State,
    painter: egui_wgpu::winit::Painter,
    app: ViewerApp,
    render_state: egui_wgpu::RenderState,
}

/// Starts the simulation thread of the viewer on a scene, with the wake-up callback and the
/// playback speed (simulated s per wall s).
type Spawner =
    Box<dyn FnMut(Scene, Box<dyn Fn() + Send>, f64) -> Result<SimHandle, SimThreadError>>;

/// The event-loop side of the viewer.
pub struct WindowApp {
    scene: Scene,
    opts: ViewOptions,
    spawn: Spawner,
    proxy: EventLoopProxy<Wake>,
    ctx: egui::Context,
    running: Option<Running>,
    frames: u64,
    started: Instant,
    /// Screenshot results: (path, outcome).
    shot_tx: Sender<(PathBuf, Result<(), String>)>,
    shot_rx: Receiver<(PathBuf, Result<(), String>)>,
    /// The first error that ends the viewer.
    pub error: Option<anyhow::Error>,
    /// Seconds from launch to the first frame presented.
    pub first_frame_s: Option<f64>,
    timing_log: TimingLog,
}

impl WindowApp {
    fn new(scene: Scene, opts: ViewOptions, spawn: Spawner, proxy: EventLoopProxy<Wake>) -> Self {
        let (shot_tx, shot_rx) = channel();
        WindowApp {
            scene,
            opts,
            spawn,
            proxy,
            ctx: egui::Context::default(),
            running: None,
            frames: 0,
            started: Instant::now(),
            shot_tx,
            shot_rx,
            error: None,
            first_frame_s: None,
            timing_log: TimingLog::default(),
        }
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let attrs = Window::default_attributes()
            .with_title(format!("hockle — {}", self.scene.name))
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 720.0));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("cannot open a window")?,
        );
        // The simulation thread starts first, at the process's priority; the window thread
        // then lowers its own, which the graphics driver's threads started from it inherit.
        let proxy = self.proxy.clone();
        let wake = Box::new(move || {
            // The loop may be gone at shutdown; nothing to do then.
            let _ = proxy.send_event(Wake);
        });
        let speed = DEFAULT_SPEED;
        let sim = (self.spawn)(self.scene.clone(), wake, speed)?;
        yield_to_simulation(self.opts.timings);
        let config = egui_wgpu::WgpuConfiguration {
            wgpu_setup: egui_wgpu::WgpuSetup::from_display_handle(
                event_loop.owned_display_handle(),
            ),
            ..Default::default()
        };
        let mut painter = pollster::block_on(egui_wgpu::winit::Painter::new(
            self.ctx.clone(),
            config,
            false,
            egui_wgpu::RendererOptions::default(),
        ));
        pollster::block_on(painter.set_window(egui::ViewportId::ROOT, Some(window.clone())))
            .map_err(|e| anyhow::anyhow!("cannot draw into the window: {e}"))?;
        let render_state = painter
            .render_state()
            .context("no GPU adapter for the window (install mesa-vulkan-drivers)")?;
        let state = egui_winit::State::new(
            self.ctx.clone(),
            egui::ViewportId::ROOT,
            event_loop,
            Some(window.scale_factor() as f32),
            None,
            painter.max_texture_side(),
        );
        let gpu = GpuContext {
            adapter: render_state.adapter.clone(),
            device: render_state.device.clone(),
            queue: render_state.queue.clone(),
        };
        let viewport = Viewport3d::new(Renderer::new(gpu));
        let app = ViewerApp::new(&self.scene, sim, Some(viewport));
        self.running = Some(Running {
            window,
            state,
            painter,
            app,
            render_state,
        });
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        r.app.poll();
        let raw = r.state.take_egui_input(&r.window);
        let egui_renderer = r.render_state.renderer.clone();
        let app = &mut r.app;
        let full = self.ctx.run_ui(raw, |ui| app.ui(ui, Some(&*egui_renderer)));
        r.state
            .handle_platform_output(&r.window, full.platform_output.clone());
        let mut textures_delta = full.textures_delta;
        let prims = self.ctx.tessellate(full.shapes, full.pixels_per_point);
        self.frames += 1;
        let last = self
            .opts
            .exit_after_frames
            .is_some_and(|n| self.frames >= n);
        let mut captures = Vec::new();
        let mut shot_path = None;
        if last {
            shot_path = self.opts.screenshot.clone();
        } else if r.app.take_screenshot_request() {
            shot_path = Some(r.app.next_screenshot_path());
        }
        if let Some(path) = shot_path.clone() {
            let tx = self.shot_tx.clone();
            captures.push(egui::ScreenshotCallback::new(move |img| {
                let _ = tx.send((path.clone(), save_color_image(&img, &path)));
            }));
        }
        r.painter.paint_and_update_textures(
            egui::ViewportId::ROOT,
            full.pixels_per_point,
            [0.0, 0.0, 0.0, 1.0],
            &prims,
            &mut textures_delta,
            captures,
            &r.window,
        );
        if self.first_frame_s.is_none() {
            let s = self.started.elapsed().as_secs_f64();
            self.first_frame_s = Some(s);
            if self.opts.exit_after_frames.is_some() || self.opts.timings {
                eprintln!("first frame after {:.0} ms", s * 1e3);
            }
        }
        if self.opts.timings {
            let wall_s = self.started.elapsed().as_secs_f64();
            self.timing_log.log(wall_s, &r.app);
        }
        if shot_path.is_some() {
            // The capture's buffer maps once the device is polled.
            let _ = r
                .render_state
                .device
                .poll(wgpu::PollType::wait_indefinitely());
            match self.shot_rx.recv_timeout(Duration::from_secs(20)) {
                Ok((p, Ok(()))) => r.app.export_status = format!("wrote {}", p.display()),
                Ok((p, Err(e))) => {
                    r.app.export_status = format!("cannot write {}: {e}", p.display());
                    if last {
                        self.error = Some(anyhow::anyhow!("cannot write {}: {e}", p.display()));
                    }
                }
                Err(_) => {
                    r.app.export_status = "the screenshot did not arrive".into();
                    if last {
                        self.error = Some(anyhow::anyhow!("the screenshot did not arrive"));
                    }
                }
            }
        }
        if last {
            event_loop.exit();
            return;
        }
        let delay = full
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map_or(Duration::MAX, |v| v.repaint_delay);
        if self.opts.exit_after_frames.is_some() || delay.is_zero() {
            r.window.request_redraw();
            event_loop.set_control_flow(ControlFlow::Wait);
        } else if let Some(at) = Instant::now().checked_add(delay) {
            event_loop.set_control_flow(ControlFlow::WaitUntil(at));
        } else {
            event_loop.set_control_flow(ControlFlow::Wait);
        }
    }
}

/// How much the window thread lowers its scheduling priority below the simulation thread's
/// (nice steps, Linux).
const WINDOW_NICE_STEPS: i32 = 10;

/// Lowers the calling (window) thread's priority by [`WINDOW_NICE_STEPS`], so that it and
/// the threads started from it afterwards (a software rasterizer's, e.g. lavapipe's) give the
/// cores to the simulation thread when there are too few for both. Measured on two cores
/// with lavapipe, the clamp turning from the start (docs/numerics.md §11.1): the simulation
/// thread got 44–83 % of a core beside the rasterizer's two threads in the snap, and the
/// slowest wall second advanced 3.7–13.4 s of simulated time (median 5.9); with the window
/// thread lowered, 11.7–13.4 s. On Linux a thread's nice value is its own; elsewhere nothing
/// is changed. A refusal is only reported with `--timings`: the viewer works either way.
fn yield_to_simulation(report: bool) {
    #[cfg(target_os = "linux")]
    {
        use rustix::process::{getpriority_process, setpriority_process};
        let lowered = getpriority_process(None)
            .and_then(|nice| setpriority_process(None, (nice + WINDOW_NICE_STEPS).min(19)));
        if let Err(e) = lowered
            && report
        {
            eprintln!("the window thread keeps its priority: {e}");
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = report;
}

fn save_color_image(img: &egui::ColorImage, path: &PathBuf) -> Result<(), String> {
    let [w, h] = img.size;
    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let rgba = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
        .ok_or_else(|| "screenshot has the wrong size".to_string())?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    }
    rgba.save(path).map_err(|e| e.to_string())
}

impl ApplicationHandler<Wake> for WindowApp {
    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: StartCause) {
        // egui asked for a frame after a delay (`request_repaint_after`: the equilibrium
        // debounce, animations, tooltips): draw it when the delay is up, without waiting for
        // the next input event.
        if let StartCause::ResumeTimeReached { .. } = cause
            && let Some(r) = &self.running
        {
            r.window.request_redraw();
        }
    }

    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_none()
            && let Err(e) = self.start(event_loop)
        {
            self.fail(event_loop, e);
        }
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let response = r.state.on_window_event(&r.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let (Some(w), Some(h)) = (
                    std::num::NonZeroU32::new(size.width),
                    std::num::NonZeroU32::new(size.height),
                ) {
                    r.painter.on_window_resized(egui::ViewportId::ROOT, w, h);
                }
                r.window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ => {
                if response.repaint {
                    r.window.request_redraw();
                }
            }
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, _event: Wake) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(mut r) = self.running.take() {
            r.app.sim.shutdown();
            r.painter.destroy();
        }
    }
}

/// Runs the event loop on the solver until the window closes (or `exit_after_frames`).
pub fn run(scene: Scene, opts: ViewOptions) -> anyhow::Result<()> {
    run_spawned(scene, opts, Box::new(SimHandle::spawn_simulation_paced))
}

/// [`run`] on the rod model that `factory` builds (tests drive the window with synthetic
/// models).
pub fn run_with<M: RodModel>(
    scene: Scene,
    opts: ViewOptions,
    factory: ModelFactory<M>,
) -> anyhow::Result<()> {
    let mut factory = Some(factory);
    let spawn: Spawner = Box::new(move |scene, wake, speed| {
        let f = factory
            .take()
            .ok_or_else(|| SimThreadError::Model("the viewer started its model twice".into()))?;
        SimHandle::spawn_paced(scene, f, wake, speed)
    });
    run_spawned(scene, opts, spawn)
}

fn run_spawned(scene: Scene, opts: ViewOptions, spawn: Spawner) -> anyhow::Result<()> {
    let mut builder = EventLoop::<Wake>::with_user_event();
    #[cfg(target_os = "linux")]
    {
        // Tests drive the viewer from a test thread, not the process's main thread.
        use winit::platform::x11::EventLoopBuilderExtX11;
        builder.with_any_thread(true);
    }
    let event_loop = builder
        .build()
        .context("cannot start the window system (no display? try xvfb-run)")?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = WindowApp::new(scene, opts, spawn, event_loop.create_proxy());
    event_loop
        .run_app(&mut app)
        .context("the event loop failed")?;
    match app.error.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
