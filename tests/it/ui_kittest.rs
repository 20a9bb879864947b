//! The live-control panel driven like a user, headlessly with egui_kittest (AccessKit): the d
//! slider and the pause button send the right commands, and those commands change the
//! worker's targets and stop time (on the demo model).

use crate::demo::DemoModel;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use hockle::scenario::Scene;
use hockle::sim_thread::{Command, ModelFactory, SimHandle};
use hockle::ui::controls::Controls;
use hockle::ui::panels::controls_ui;
use std::time::{Duration, Instant};

type State = (Controls, Vec<Command>);

fn harness() -> Harness<'static, State> {
    let controls = Controls::from_scene(&Scene::default());
    Harness::new_ui_state(
        |ui, state: &mut State| {
            let cmds = controls_ui(ui, &mut state.0);
            state.1.extend(cmds);
        },
        (controls, Vec::new()),
    )
}

fn set_slider(h: &mut Harness<'static, State>, label: &str, value: f64) {
    let node = h
        .query_all_by_label(label)
        .find(|n| n.accesskit_node().role() == egui::accesskit::Role::Slider)
        .unwrap_or_else(|| panic!("no slider labelled {label:?}"));
    node.set_value_accesskit(value);
    h.run();
}

#[test]
fn dragging_the_d_slider_sends_a_new_target_that_the_worker_takes() {
    let mut h = harness();
    h.run();
    assert!(h.state().1.is_empty(), "nothing sent before input");
    set_slider(&mut h, "d target", 0.4);
    assert_eq!(h.state().0.d_target, 0.4);
    assert_eq!(h.state().1, vec![Command::SetDTarget(0.4)]);

    let scene = Scene::default();
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    let sim = SimHandle::spawn(scene, factory, Box::new(|| {})).expect("worker");
    for c in h.state().1.clone() {
        assert!(sim.send(c));
    }
    let t0 = Instant::now();
    loop {
        if sim.take_latest().is_some_and(|f| f.loading.d_target == 0.4) {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "worker never took the target"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn the_pause_button_sends_pause_then_play() {
    let mut h = harness();
    h.run();
    h.get_by_label("Pause").click();
    h.run();
    assert!(h.state().0.paused);
    assert_eq!(h.state().1, vec![Command::Pause]);
    h.get_by_label("Play").click();
    h.run();
    assert_eq!(h.state().1, vec![Command::Pause, Command::Play]);
}

#[test]
fn the_step_button_pauses_and_steps() {
    let mut h = harness();
    h.run();
    h.get_by_label("Step").click();
    h.run();
    assert_eq!(h.state().1, vec![Command::Pause, Command::Step]);
}
