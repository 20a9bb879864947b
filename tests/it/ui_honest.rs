//! The whole viewer layout ([`ViewerApp::ui`]) driven like a user with egui_kittest, on a live
//! worker (demo model, or one that fails): every slider dragged past both ends and released,
//! Reset after a speed change, Pause/Play after a solver error and after Reset. Each check
//! compares what the panel shows (the AccessKit value or label of the widget) with the
//! worker's published state, once the worker has handled every command sent.

use crate::demo::DemoModel;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use hockle::model::RodModel;
use hockle::scenario::Scene;
use hockle::sim_thread::{ModelFactory, SimFrame, SimHandle};
use hockle::simulation::{Loading, MIN_D_TARGET, StepReport};
use hockle::snapshot::RodSnapshot;
use hockle::ui::app::ViewerApp;
use hockle::ui::controls::{DEFAULT_SPEED, SPEED_RANGE};
use hockle::ui::equilibria::Equilibria;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The viewer on `sim`, with a tracer that finds no branches at once (the real one would
/// load the 2 cores for seconds).
fn harness(sim: SimHandle) -> Harness<'static, ViewerApp> {
    let scene = Scene::default();
    let mut app = ViewerApp::new(&scene, sim, None);
    app.equilibria = Equilibria::with_tracer(Arc::new(|_, _| Err("not traced in tests".into())));
    Harness::builder()
        .with_size(egui::vec2(1280.0, 720.0))
        .build_ui_state(
            |ui, app: &mut ViewerApp| {
                app.poll();
                app.ui(ui, None);
            },
            app,
        )
}

fn demo_sim() -> SimHandle {
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts")
}

/// Runs frames until the worker has handled every command sent and the panel has been laid
/// out from that frame; returns the frame.
fn settle(h: &mut Harness<'static, ViewerApp>) -> Arc<SimFrame> {
    let t0 = Instant::now();
    loop {
        h.step();
        let app = h.state();
        if let Some(f) = app.frame.clone()
            && f.commands_handled == app.sim.commands_sent()
        {
            // One more frame: the panel drawn from the synced controls.
            h.step();
            return h.state().frame.clone().unwrap_or(f);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the worker never caught up"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn slider_rect(h: &Harness<'static, ViewerApp>, label: &str) -> egui::Rect {
    h.query_all_by_label(label)
        .find(|n| n.accesskit_node().role() == egui::accesskit::Role::Slider)
        .unwrap_or_else(|| panic!("no slider labelled {label:?}"))
        .rect()
}

/// The value the slider labelled `label` shows.
fn shown(h: &Harness<'static, ViewerApp>, label: &str) -> f64 {
    h.query_all_by_label(label)
        .find(|n| n.accesskit_node().role() == egui::accesskit::Role::Slider)
        .and_then(|n| n.accesskit_node().numeric_value())
        .unwrap_or_else(|| panic!("no value on the slider labelled {label:?}"))
}

/// Presses on the slider's handle region, drags 300 points past one end (`toward_min`: the
/// left end) in a few moves, and releases there.
fn drag_past_end(h: &mut Harness<'static, ViewerApp>, label: &str, toward_min: bool) {
    let rect = slider_rect(h, label);
    let start = rect.center();
    let end_x = if toward_min {
        rect.left() - 300.0
    } else {
        rect.right() + 300.0
    };
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    for k in 1..=6 {
        let x = start.x + (end_x - start.x) * k as f32 / 6.0;
        h.hover_at(egui::pos2(x, start.y));
        h.step();
    }
    h.event(egui::Event::PointerButton {
        pos: egui::pos2(end_x, start.y),
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.remove_cursor();
    h.step();
}

fn button_label(h: &Harness<'static, ViewerApp>) -> &'static str {
    match (h.query_by_label("Pause"), h.query_by_label("Play")) {
        (Some(_), None) => "Pause",
        (None, Some(_)) => "Play",
        _ => panic!("expected exactly one of Pause/Play"),
    }
}

#[test]
fn every_slider_dragged_past_either_end_keeps_that_end_on_screen_and_in_the_worker() {
    let mut h = harness(demo_sim());
    settle(&mut h);
    // (label, range, the worker's value)
    type Of = fn(&SimFrame) -> f64;
    let sliders: [(&str, (f64, f64), Of); 6] = [
        // The d slider starts at the clamp's floor: a target below it would be shown but
        // not driven.
        ("d target", (MIN_D_TARGET, 1.95), |f| f.loading.d_target),
        ("twist R (turns)", (-5.0, 5.0), |f| {
            f.loading.twist_target_turns
        }),
        ("coupling k_c", (-0.5, 0.5), |f| f.coupling),
        ("rate (m/s)", (1e-4, 0.2), |f| f.loading.rate_m_per_s),
        ("gravity |g| (m/s²)", (0.0, 20.0), |f| {
            f.environment
                .gravity
                .iter()
                .map(|g| g * g)
                .sum::<f64>()
                .sqrt()
        }),
        (
            "speed (× real time)",
            (*SPEED_RANGE.start(), *SPEED_RANGE.end()),
            |f| f.stats.speed,
        ),
    ];
    for (label, (lo, hi), worker) in sliders {
        for (toward_min, want) in [(true, lo), (false, hi), (true, lo)] {
            drag_past_end(&mut h, label, toward_min);
            let f = settle(&mut h);
            let end = if toward_min { "minimum" } else { "maximum" };
            assert_eq!(
                shown(&h, label),
                want,
                "{label}: shown after release at its {end}"
            );
            assert_eq!(
                worker(&f),
                want,
                "{label}: the worker's value after release at its {end}"
            );
            // And it stays there over later frames.
            for _ in 0..5 {
                h.step();
            }
            assert_eq!(shown(&h, label), want, "{label}: shown a few frames later");
        }
    }
}

#[test]
fn reset_after_a_speed_change_shows_and_applies_the_default_speed() {
    let mut h = harness(demo_sim());
    let f = settle(&mut h);
    assert_eq!(
        f.stats.speed, DEFAULT_SPEED,
        "the viewer starts at the default speed"
    );
    assert_eq!(shown(&h, "speed (× real time)"), DEFAULT_SPEED);
    drag_past_end(&mut h, "speed (× real time)", false);
    let f = settle(&mut h);
    assert_eq!(f.stats.speed, *SPEED_RANGE.end());
    // "As fast as possible" is a toggle of its own; the slider keeps its value.
    h.get_by_label("as fast as possible").click();
    let f = settle(&mut h);
    assert_eq!(f.stats.speed, f64::INFINITY);
    h.get_by_label("Reset").click();
    let f = settle(&mut h);
    assert_eq!(
        f.stats.speed, DEFAULT_SPEED,
        "the worker's speed after Reset"
    );
    assert_eq!(
        shown(&h, "speed (× real time)"),
        DEFAULT_SPEED,
        "shown after Reset"
    );
    assert!(
        !h.state().controls.max_speed,
        "the toggle is off after Reset"
    );
    assert!(!f.stats.paused);
    assert_eq!(button_label(&h), "Pause");
}

/// A demo model that fails every step from its `fail_at`-th on.
struct Failing {
    inner: DemoModel,
    steps: u32,
    fail_at: Option<u32>,
}

impl RodModel for Failing {
    fn step(&mut self) -> Result<StepReport, String> {
        if self.fail_at.is_some_and(|k| self.steps + 1 >= k) {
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

#[test]
fn pause_play_follows_the_worker_after_an_error_and_after_reset() {
    // The first model fails at its 5th step; the one built by Reset does not.
    let built = Arc::new(AtomicUsize::new(0));
    let count = Arc::clone(&built);
    let factory: ModelFactory<Failing> = Box::new(move |s: &Scene| {
        let first = count.fetch_add(1, Ordering::SeqCst) == 0;
        Ok(Failing {
            inner: DemoModel::new(s),
            steps: 0,
            fail_at: first.then_some(5),
        })
    });
    let sim = SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts");
    let mut h = harness(sim);
    let t0 = Instant::now();
    let f = loop {
        let f = settle(&mut h);
        if f.error.is_some() {
            break f;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "no error came");
    };
    assert!(f.stats.paused, "an error pauses the worker");
    assert_eq!(
        button_label(&h),
        "Play",
        "paused by the error: the button offers Play"
    );
    assert!(h.query_by_label_contains("Play retries").is_some());
    // Play retries: the step fails again and the worker pauses again.
    h.get_by_label("Play").click();
    let t0 = Instant::now();
    loop {
        let f = settle(&mut h);
        let shown = button_label(&h);
        assert_eq!(
            shown == "Play",
            f.stats.paused,
            "label {shown} while the worker is paused = {}",
            f.stats.paused
        );
        if f.stats.paused && f.error.is_some() {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the retry never failed"
        );
    }
    // Reset: a new model, playing, the error and the step count cleared.
    h.get_by_label("Reset").click();
    let f = settle(&mut h);
    assert!(f.error.is_none(), "the error is gone after Reset");
    assert!(!f.stats.paused, "the worker plays after Reset");
    assert_eq!(button_label(&h), "Pause");
    assert!(h.query_by_label_contains("Play retries").is_none());
    assert!(f.stats.steps < 100, "steps counted from the reset");
}

#[test]
fn every_preset_has_a_teaching_text_shown_in_the_panel() {
    for name in hockle::ui::presets::preset_names() {
        let text = hockle::ui::presets::teaching_text(name).unwrap_or_else(|| panic!("{name}"));
        assert!(text.len() > 80, "{name}: {text}");
    }
    assert!(hockle::ui::presets::teaching_text("my_scene").is_none());
    let mut h = harness(demo_sim());
    settle(&mut h);
    let text = hockle::ui::presets::teaching_text("default").expect("text");
    assert!(
        h.query_by_label(text).is_some(),
        "the default scene's text is shown"
    );
}

#[test]
fn reset_clears_the_step_timing_readouts() {
    // The first model runs; the one built by Reset fails its first step, so the worker stays
    // at 0 steps after the reset: nothing measured, nothing to show.
    let built = Arc::new(AtomicUsize::new(0));
    let count = Arc::clone(&built);
    let factory: ModelFactory<Failing> = Box::new(move |s: &Scene| {
        let first = count.fetch_add(1, Ordering::SeqCst) == 0;
        Ok(Failing {
            inner: DemoModel::new(s),
            steps: 0,
            fail_at: (!first).then_some(1),
        })
    });
    let sim = SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts");
    let mut h = harness(sim);
    let t0 = Instant::now();
    loop {
        let f = settle(&mut h);
        if f.stats.steps > 3 && f.stats.real_time_factor > 0.0 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "never ran");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        h.query_all_by_label("–").count(),
        0,
        "measured: numbers shown"
    );
    h.get_by_label("Reset").click();
    let t0 = Instant::now();
    let f = loop {
        let f = settle(&mut h);
        if f.error.is_some() {
            break f;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the new model never failed"
        );
    };
    assert_eq!(f.stats.steps, 0);
    assert_eq!(
        f.stats.real_time_factor, 0.0,
        "the worker's own figure is cleared"
    );
    assert_eq!(
        h.query_all_by_label("–").count(),
        2,
        "ms/step and × real time shown as not measured"
    );
}

/// The demo model with the contact readouts of a scene with self-contact on: 7 contacts,
/// the smallest gap 1.2 mm.
struct Touching {
    inner: DemoModel,
    contact: bool,
}

impl RodModel for Touching {
    fn step(&mut self) -> Result<StepReport, String> {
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
        let mut s = self.inner.snapshot();
        if self.contact {
            s.observables.contacts = 7;
            s.contact_min_gap_m = Some(1.2e-3);
            s.contact_points = vec![[0.0, 0.0, 0.5]];
        }
        s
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

#[test]
fn self_contact_checkbox_restarts_the_scene_and_shows_the_contact_readouts() {
    let built = Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = Arc::clone(&built);
    let factory: ModelFactory<Touching> = Box::new(move |s: &Scene| {
        if let Ok(mut v) = seen.lock() {
            v.push(s.contact.self_contact);
        }
        Ok(Touching {
            inner: DemoModel::new(s),
            contact: s.contact.self_contact,
        })
    });
    let sim = SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts");
    let mut h = harness(sim);
    settle(&mut h);
    assert!(h.query_by_label_contains("Self-contact is off").is_some());
    assert!(
        h.query_by_label("min gap (mm)").is_none(),
        "no gap readout with contact off"
    );
    h.get_by_label("self-contact").click();
    let t0 = Instant::now();
    loop {
        settle(&mut h);
        if h.query_by_label("1.200").is_some() {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "no contact readouts"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(h.query_by_label_contains("Self-contact is on").is_some());
    assert!(h.query_by_label("min gap (mm)").is_some());
    assert!(h.query_by_label("contacts").is_some() && h.query_by_label("7").is_some());
    assert!(h.state().scene.contact.self_contact);
    // Reset restarts the same scene with the switch as set.
    h.get_by_label("Reset").click();
    settle(&mut h);
    let built = built.lock().map(|v| v.clone()).unwrap_or_default();
    assert_eq!(built, vec![false, true, true], "initial, checkbox, Reset");
}

/// The demo model as a rod without contact that has passed through itself twice.
struct Crossed(DemoModel);

impl RodModel for Crossed {
    fn step(&mut self) -> Result<StepReport, String> {
        self.0.step()
    }
    fn loading(&self) -> &Loading {
        self.0.loading()
    }
    fn loading_mut(&mut self) -> &mut Loading {
        self.0.loading_mut()
    }
    fn set_coupling(&mut self, k: f64) {
        self.0.set_coupling(k);
    }
    fn snapshot(&self) -> RodSnapshot {
        let mut s = self.0.snapshot();
        s.self_crossings = hockle::contact::crossings::SelfCrossings {
            count: 2,
            first: Some((69.7875, 0.3464)),
        };
        s
    }
    fn is_at_rest(&self) -> bool {
        self.0.is_at_rest()
    }
    fn time_step_s(&self) -> f64 {
        self.0.time_step_s()
    }
    fn protocol_done(&self) -> bool {
        self.0.protocol_done()
    }
}

#[test]
fn a_rod_that_passed_through_itself_is_flagged_in_the_readouts() {
    let factory: ModelFactory<Crossed> = Box::new(|s: &Scene| Ok(Crossed(DemoModel::new(s))));
    let sim = SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts");
    let mut h = harness(sim);
    settle(&mut h);
    let warning = "Warning: the rod passed through itself in 2 substeps, first at t = 69.7875 s";
    assert!(h.query_by_label_contains(warning).is_some());
    // The demo model itself has not.
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    let sim = SimHandle::spawn_paced(Scene::default(), factory, Box::new(|| {}), DEFAULT_SPEED)
        .expect("worker starts");
    let mut h = harness(sim);
    settle(&mut h);
    assert!(h.query_by_label_contains("passed through itself").is_none());
}
