//! The sampling rule of `hockle::run` (the initial state, every K-th step of Δt, the final
//! state of a finished protocol) and its one output writer, everywhere a run is written:
//! the run loop itself, `hockle sim` and `hockle render` of the same scene (the same
//! `observables.csv`, byte for byte), adaptive steps (rows on multiples of K·Δt), the
//! viewer's Record (the worker keeps the K-th steps since the reset) and Save CSV (the
//! format of `hockle sim`).

use crate::demo::DemoModel;
use crate::render_support;
use clap::Parser;
use hockle::cli::{Cli, Command};
use hockle::model::RodModel;
use hockle::observe::CSV_HEADER;
use hockle::progress::Progress;
use hockle::run::{Every, drive_model};
use hockle::scenario::Scene;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn parse(args: &[&str]) -> Command {
    let argv = std::iter::once("hockle").chain(args.iter().copied());
    match Cli::try_parse_from(argv) {
        Ok(cli) => cli.into_command(),
        Err(e) => panic!("{args:?} should parse: {e}"),
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hockle-sampling-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The time column of an observables CSV (its header checked).
fn times(csv: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    lines
        .map(|l| l.split(',').next().and_then(|t| t.parse().ok()).expect("t"))
        .collect()
}

/// The demo scene: 10 steps of Δt = 0.1 s (d to 0.05 at 0.005 per step).
fn demo_scene() -> Scene {
    let mut scene = Scene::default();
    scene.loading.d_end = 0.05;
    scene.loading.rate_m_per_s = 5e-2;
    scene
}

#[test]
fn the_loop_samples_step_zero_every_kth_step_and_the_final_step() {
    assert!(Every::new(0).is_none());
    let every = |k| Every::new(k).expect("k > 0");
    assert!(every(3).includes(0) && every(3).includes(9) && !every(3).includes(10));
    let scene = demo_scene();
    let quiet = Progress::bar(0, "steps", "test", true);
    let sampled = |k: usize, stop_after: Option<usize>| {
        let mut model = DemoModel::new(&scene);
        let mut steps = Vec::new();
        let summary = drive_model(&mut model, &scene, every(k), &quiet, |m, step| {
            assert!((m.snapshot().observables.t - step as f64 * 0.1).abs() < 1e-9);
            steps.push(step);
            Ok(match stop_after {
                Some(n) if steps.len() >= n => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            })
        })
        .expect("runs");
        assert_eq!(summary.samples, steps.len() as u64);
        (steps, summary.steps)
    };
    assert_eq!(sampled(3, None), (vec![0, 3, 6, 9, 10], 10));
    assert_eq!(
        sampled(5, None),
        (vec![0, 5, 10], 10),
        "no duplicate final row"
    );
    assert_eq!(sampled(1, None).0, (0..=10).collect::<Vec<u64>>());
    assert_eq!(sampled(20, None), (vec![0, 10], 10));
    assert_eq!(
        sampled(3, Some(2)),
        (vec![0, 3], 3),
        "stopped early: no final row"
    );
}

/// `hockle sim` and `hockle render` of one scene with one `--every` write the same
/// `observables.csv`, and `render` one frame per row.
#[test]
fn sim_and_render_write_the_same_observables_csv() {
    if render_support::renderer_or_skip("sampling_sim_render").is_none() {
        return;
    }
    let dir = temp_dir("sim-render");
    let csv = dir.join("sim.csv");
    let frames = dir.join("frames");
    let scene = ["--d-end", "0.02", "--every", "7", "--quiet"];
    let sim: Vec<&str> = ["sim", "--csv", csv.to_str().expect("utf-8 path")]
        .into_iter()
        .chain(scene)
        .collect();
    let render: Vec<&str> = [
        "render",
        "--out",
        frames.to_str().expect("utf-8 path"),
        "--size",
        "96x64",
    ]
    .into_iter()
    .chain(scene)
    .collect();
    let no_view = |_: &hockle::cli::ViewArgs, _| panic!("not the viewer");
    hockle::cli::dispatch(parse(&sim), no_view, hockle::cli::render::run).expect("sim runs");
    hockle::cli::dispatch(parse(&render), no_view, hockle::cli::render::run).expect("render runs");
    let from_sim = std::fs::read_to_string(&csv).expect("sim csv");
    let from_render = std::fs::read_to_string(frames.join("observables.csv")).expect("csv");
    assert_eq!(from_sim, from_render, "sim and render write the same rows");
    let t = times(&from_sim);
    let dt = Scene::default().numerics.dt_s;
    let n = (t[t.len() - 1] / dt).round() as usize;
    assert!(
        n > 14 && !n.is_multiple_of(7),
        "{n} steps: the final row is extra"
    );
    assert_eq!(t.len(), 1 + n / 7 + 1);
    for (i, t) in t[..t.len() - 1].iter().enumerate() {
        assert!((t - 7.0 * dt * i as f64).abs() < 1e-9, "row {i} at t = {t}");
    }
    let pngs = std::fs::read_dir(&frames)
        .expect("frames")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".png"))
        })
        .count();
    assert_eq!(pngs, t.len(), "one frame per row");
    assert!(
        frames
            .join(format!("frame_{:06}.png", t.len() - 1))
            .exists()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// With adaptive steps Δt is the output interval: the rows land on multiples of K·Δt, the
/// last one on a multiple of Δt.
#[test]
fn adaptive_rows_land_on_multiples_of_the_output_interval() {
    let dir = temp_dir("adaptive");
    let csv = dir.join("adaptive.csv");
    let args = [
        "sim",
        "--csv",
        csv.to_str().expect("utf-8 path"),
        "--d-end",
        "0.02",
        "--dt-mode",
        "adaptive",
        "--every",
        "4",
        "--quiet",
    ];
    let Command::Sim(sim) = parse(&args) else {
        panic!("expected sim");
    };
    hockle::cli::sim::run(&sim).expect("sim runs");
    let t = times(&std::fs::read_to_string(&csv).expect("csv"));
    let dt = Scene::default().numerics.dt_s;
    let (last, regular) = t.split_last().expect("rows");
    for (i, t) in regular.iter().enumerate() {
        assert!((t - 4.0 * dt * i as f64).abs() < 1e-9, "row {i} at t = {t}");
    }
    let n = (last / dt).round();
    assert!((last - n * dt).abs() < 1e-9, "the final row at {last} s");
    assert!(*last > regular[regular.len() - 1]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The viewer's worker, recording every K-th step, keeps the snapshots of steps K, 2K, …
/// since the reset (the rule of `hockle::run`), at t = multiples of K·Δt.
#[test]
fn the_viewers_recording_keeps_the_kth_steps_since_the_reset() {
    use hockle::sim_thread::{Command as SimCommand, ModelFactory, SimHandle};
    let scene = Scene::default();
    let dt = scene.numerics.dt_s;
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    let sim = SimHandle::spawn(scene.clone(), factory, Box::new(|| {})).expect("worker");
    for cmd in [
        SimCommand::Pause,
        SimCommand::Record(Some(4)),
        SimCommand::Reset(Box::new(scene)),
        SimCommand::SetSpeed(f64::INFINITY),
        SimCommand::SetDTarget(0.3),
    ] {
        assert!(sim.send(cmd));
    }
    let mut kept = Vec::new();
    let started = Instant::now();
    while kept.len() < 6 {
        for e in sim.drain_history() {
            if e.reset {
                kept.clear();
            }
            if let Some(s) = e.snapshot {
                kept.push(s.observables.t);
            }
        }
        assert!(started.elapsed() < Duration::from_secs(30), "{kept:?}");
        std::thread::sleep(Duration::from_millis(2));
    }
    for (i, t) in kept.iter().enumerate() {
        assert!(
            (t - 4.0 * dt * i as f64).abs() < 1e-9,
            "kept {i} at t = {t}"
        );
    }
}

/// The viewer's Save CSV writes the format of `hockle sim`: the header, then one
/// `Observables::csv_row` per step.
#[test]
fn the_viewers_save_csv_writes_the_sim_format() {
    use hockle::sim_thread::{Command as SimCommand, ModelFactory, SimHandle};
    use hockle::ui::app::ViewerApp;
    use hockle::ui::panels::ExportAction;
    let scene = Scene::default();
    let factory: ModelFactory<DemoModel> = Box::new(|s: &Scene| Ok(DemoModel::new(s)));
    let sim = SimHandle::spawn(scene.clone(), factory, Box::new(|| {})).expect("worker");
    let mut app = ViewerApp::new(&scene, sim, None);
    let dir = temp_dir("viewer-csv");
    app.export.folder = dir.display().to_string();
    app.send_all(vec![
        SimCommand::SetSpeed(f64::INFINITY),
        SimCommand::SetDTarget(0.1),
    ]);
    let started = Instant::now();
    while app.rows.len() < 12 {
        app.poll();
        assert!(started.elapsed() < Duration::from_secs(30));
        std::thread::sleep(Duration::from_millis(2));
    }
    app.send_all(vec![SimCommand::Pause]);
    let cmds = app.export_action(ExportAction::SaveCsv);
    assert!(cmds.is_empty());
    let path = dir.join("observables_all_steps.csv");
    assert_eq!(app.export_status, format!("wrote {}", path.display()));
    let text = std::fs::read_to_string(&path).expect("csv");
    let mut expected = vec![CSV_HEADER.to_owned()];
    expected.extend(app.rows.iter().map(|o| o.csv_row()));
    assert_eq!(text.lines().collect::<Vec<_>>(), expected);
    assert_eq!(times(&text).len(), app.rows.len());
    assert!(Path::new(&path).exists());
    let _ = std::fs::remove_dir_all(&dir);
}
