//! The viewer's equilibrium overlay: the pure BranchSet → plot-data conversion (stability
//! runs, clipping, bifurcation markers, labels), the background worker (debounce, cache,
//! superseded requests, errors) with injected tracers, the real reduced trace, and the P–d
//! plot rendered headlessly with branches.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use hockle::equilibrium::{Branch, BranchPoint, BranchSet, SpecialKind, SpecialPoint};
use hockle::rod::{Profile, RodParams};
use hockle::ui::equilibria::{
    BranchPlot, BranchStatus, DEBOUNCE, Equilibria, P_CLIP, TraceFn, branch_plot,
};
use hockle::ui::plots::{PlotHistory, plots_ui};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

fn point(d: f64, p: f64, unstable_modes: u32) -> BranchPoint {
    BranchPoint {
        d,
        p,
        unstable_modes,
        ..BranchPoint::default()
    }
}

fn two_branches() -> BranchSet {
    BranchSet {
        branches: vec![
            Branch {
                label: "1".into(),
                points: vec![
                    point(0.0, -1.0, 0),
                    point(0.1, -1.1, 0),
                    point(0.2, -1.2, 1),
                    point(0.3, -1.3, 1),
                    point(0.4, -1.4, 0),
                    point(0.5, -1.5, 0),
                ],
            },
            Branch {
                label: "O".into(),
                // Leaves the band below −P_CLIP between the 2nd and 3rd point, comes back.
                points: vec![
                    point(1.0, -10.0, 1),
                    point(1.1, -11.0, 1),
                    point(1.2, -14.0, 1),
                    point(1.3, -11.0, 1),
                    point(1.4, -10.0, 1),
                ],
            },
        ],
        special: vec![
            SpecialPoint {
                kind: SpecialKind::Bifurcation,
                branch: 0,
                point: point(0.2, -1.2, 1),
            },
            SpecialPoint {
                kind: SpecialKind::Fold,
                branch: 0,
                point: point(0.3, -1.3, 1),
            },
            SpecialPoint {
                kind: SpecialKind::Bifurcation,
                branch: 1,
                point: point(1.2, -14.0, 1),
            },
        ],
    }
}

#[test]
fn branches_split_into_stability_runs_clipped_with_bifurcations_and_labels() {
    let plot = branch_plot(&two_branches(), P_CLIP);
    let runs: Vec<(usize, bool, usize)> = plot
        .runs
        .iter()
        .map(|r| (r.branch, r.stable, r.points.len()))
        .collect();
    // Branch 1: stable 0–2, unstable 2–4, stable 4–5 (runs share their end point); branch O:
    // two unstable runs either side of the excursion below −12.
    assert_eq!(
        runs,
        vec![
            (0, true, 3),
            (0, false, 3),
            (0, true, 2),
            (1, false, 3),
            (1, false, 3)
        ]
    );
    assert_eq!(plot.runs[0].points[2], [0.2, -1.2]);
    assert_eq!(plot.runs[1].points[0], [0.2, -1.2]);
    // The clipped runs end and start on the band's edge, interpolated in d.
    let out = plot.runs[3].points[2];
    assert!((out[1] + P_CLIP).abs() < 1e-12 && (out[0] - (1.1 + 0.1 / 3.0)).abs() < 1e-12);
    let back = plot.runs[4].points[0];
    assert!((back[1] + P_CLIP).abs() < 1e-12 && (back[0] - (1.3 - 0.1 / 3.0)).abs() < 1e-12);
    for r in &plot.runs {
        assert!(r.points.iter().all(|q| q[1].abs() <= P_CLIP + 1e-12));
    }
    // Bifurcations only (no fold), and only inside the band.
    assert_eq!(plot.bifurcations, vec![[0.2, -1.2]]);
    assert_eq!(
        plot.labels,
        vec![
            ("1".to_string(), [0.5, -1.5]),
            ("O".to_string(), [1.4, -10.0])
        ]
    );
    assert_eq!(
        branch_plot(&BranchSet::default(), P_CLIP),
        BranchPlot::default()
    );
}

/// A fake tracer counting its calls; the branch's first P is the twist, to tell traces apart.
fn counting_tracer() -> (Arc<TraceFn>, Arc<AtomicUsize>) {
    let calls = Arc::new(AtomicUsize::new(0));
    let c = Arc::clone(&calls);
    let f: Arc<TraceFn> = Arc::new(move |rod: &RodParams, twist: f64| {
        c.fetch_add(1, Ordering::SeqCst);
        Ok(BranchSet {
            branches: vec![Branch {
                label: "1".into(),
                points: vec![point(0.0, twist, 0), point(1.0, rod.coupling, 0)],
            }],
            special: Vec::new(),
        })
    });
    (f, calls)
}

/// Updates with the clock `at` (plus the real time waited) until the status is not pending.
fn settle(eq: &mut Equilibria, rod: &RodParams, r: f64, kc: f64, at: Instant) -> BranchStatus {
    let t0 = Instant::now();
    loop {
        let s = eq.update(rod, r, kc, at + t0.elapsed());
        if s != BranchStatus::Pending {
            return s;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no answer");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn first_p(s: &BranchStatus) -> [f64; 2] {
    match s {
        BranchStatus::Ready(p) => [p.runs[0].points[0][1], p.runs[0].points[1][1]],
        other => panic!("not ready: {other:?}"),
    }
}

#[test]
fn worker_debounces_traces_once_per_target_and_answers_repeats_from_the_cache() {
    let (tracer, calls) = counting_tracer();
    let mut eq = Equilibria::with_tracer(tracer);
    let rod = RodParams::default();
    assert_eq!(eq.status(), BranchStatus::Idle);
    let t = Instant::now();
    // A slider dragged: the value changes every 0.1 s, nothing is traced.
    for i in 0..10u32 {
        let s = eq.update(
            &rod,
            0.1 * f64::from(i),
            0.0,
            t + Duration::from_millis(100 * u64::from(i)),
        );
        assert_eq!(s, BranchStatus::Pending);
    }
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(calls.load(Ordering::SeqCst), 0, "traced while dragging");
    // Released at R = 0.9: traced once after the debounce, with the live k_c.
    let t = t + Duration::from_secs(1);
    let s = settle(&mut eq, &rod, 0.9, 0.25, t + DEBOUNCE);
    assert_eq!(first_p(&s), [0.9, 0.25]);
    assert_eq!(calls.load(Ordering::SeqCst), 1);
    // Another target, then back: the repeat is instant and runs no trace.
    let t = t + Duration::from_secs(10);
    eq.update(&rod, 2.0, 0.25, t);
    let s = settle(&mut eq, &rod, 2.0, 0.25, t + DEBOUNCE);
    assert_eq!(first_p(&s), [2.0, 0.25]);
    let s = eq.update(&rod, 0.9 + 1e-9, 0.25, t + Duration::from_secs(20));
    assert_eq!(first_p(&s), [0.9, 0.25], "within the key's quantum");
    assert_eq!(calls.load(Ordering::SeqCst), 2);
    assert_eq!(eq.traces_run(), 2);
    // A different rod empties the cache.
    let stiffer = RodParams {
        torsional_stiffness: Profile::Constant(1e-4),
        ..RodParams::default()
    };
    let t = t + Duration::from_secs(30);
    eq.update(&stiffer, 0.9, 0.25, t);
    settle(&mut eq, &stiffer, 0.9, 0.25, t + DEBOUNCE);
    assert_eq!(calls.load(Ordering::SeqCst), 3);
}

/// The latency shown under the plot is measured from the change of the targets (debounce
/// included) on the clock the caller passes, and is cleared by a cache hit.
#[test]
fn branch_latency_counts_from_the_change_and_is_none_for_cache_hits() {
    let (tracer, _calls) = counting_tracer();
    let mut eq = Equilibria::with_tracer(tracer);
    let rod = RodParams::default();
    let t = Instant::now();
    eq.update(&rod, 1.5, 0.0, t);
    assert_eq!(eq.latency(), None, "nothing traced yet");
    // The caller's clock runs 2 s ahead of the change when the answer is taken.
    let s = settle(&mut eq, &rod, 1.5, 0.0, t + Duration::from_secs(2));
    assert_eq!(first_p(&s), [1.5, 0.0]);
    let l = eq.latency().expect("a latency for a traced target");
    assert_eq!((l.twist_turns, l.coupling), (1.5, 0.0));
    let first = l.first_s.expect("first answer");
    assert!((2.0..2.0 + 60.0).contains(&first), "first_s = {first}");
    assert_eq!(
        l.refined_s,
        Some(first),
        "one stage: the first answer is the last"
    );
    // Another target: its own latency replaces the old one; back to a cached one: none.
    let t = t + Duration::from_secs(10);
    eq.update(&rod, 2.5, 0.0, t);
    assert_eq!(
        eq.latency(),
        None,
        "the old target's latency is not shown for the new one"
    );
    settle(&mut eq, &rod, 2.5, 0.0, t + DEBOUNCE);
    assert!(eq.latency().is_some_and(|l| l.twist_turns == 2.5));
    eq.update(&rod, 1.5, 0.0, t + Duration::from_secs(20));
    assert_eq!(eq.latency(), None, "a cache hit traces nothing");
}

#[test]
fn a_newer_request_supersedes_one_not_yet_started() {
    let (gate_tx, gate_rx) = mpsc::channel::<()>();
    let gate = Mutex::new(gate_rx);
    let traced = Arc::new(Mutex::new(Vec::new()));
    let log = Arc::clone(&traced);
    let tracer: Arc<TraceFn> = Arc::new(move |_: &RodParams, twist: f64| {
        log.lock().expect("log").push(twist);
        // Hold the first trace until the test has queued two more.
        if twist == 1.0 {
            let _ = gate.lock().expect("gate").recv();
        }
        Ok(BranchSet::default())
    });
    let mut eq = Equilibria::with_tracer(tracer);
    let rod = RodParams::default();
    let t = Instant::now();
    for (i, r) in [1.0, 2.0, 3.0].into_iter().enumerate() {
        let at = t + Duration::from_secs(i as u64);
        eq.update(&rod, r, 0.0, at);
        eq.update(&rod, r, 0.0, at + DEBOUNCE);
        if i == 0 {
            // Wait until the worker is inside the first trace.
            while traced.lock().expect("log").is_empty() {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
    gate_tx.send(()).expect("gate");
    settle(&mut eq, &rod, 3.0, 0.0, t + Duration::from_secs(5));
    assert_eq!(*traced.lock().expect("log"), vec![1.0, 3.0]);
}

#[test]
fn a_failing_or_panicking_tracer_gives_its_error_text() {
    let tracer: Arc<TraceFn> = Arc::new(|_: &RodParams, twist: f64| {
        assert!(twist < 5.0, "boom");
        Err("no buckling load".to_string())
    });
    let mut eq = Equilibria::with_tracer(tracer);
    let rod = RodParams::default();
    let t = Instant::now();
    eq.update(&rod, 1.0, 0.0, t);
    let s = settle(&mut eq, &rod, 1.0, 0.0, t + DEBOUNCE);
    assert_eq!(s, BranchStatus::Failed("no buckling load".into()));
    let t = t + Duration::from_secs(1);
    eq.update(&rod, 6.0, 0.0, t);
    let s = settle(&mut eq, &rod, 6.0, 0.0, t + DEBOUNCE);
    assert_eq!(
        s,
        BranchStatus::Failed("the equilibrium trace panicked".into())
    );
}

#[test]
fn the_real_reduced_trace_delivers_branches_and_refuses_intrinsic_bending() {
    let mut eq = Equilibria::new();
    let rod = RodParams::default();
    for (r, kc) in [(0.0, 0.0), (1.0, 0.0)] {
        let t = Instant::now();
        eq.update(&rod, r, kc, t - DEBOUNCE);
        let s = settle(&mut eq, &rod, r, kc, t);
        let BranchStatus::Ready(plot) = s else {
            panic!("R = {r}: {s:?}")
        };
        eprintln!(
            "R = {r}, k_c = {kc}: {} runs, {} bifurcations, labels {:?} after {:.2} s",
            plot.runs.len(),
            plot.bifurcations.len(),
            plot.labels.iter().map(|l| l.0.as_str()).collect::<Vec<_>>(),
            t.elapsed().as_secs_f64()
        );
        assert!(plot.runs.iter().any(|r| r.stable));
        assert!(plot.runs.iter().any(|r| !r.stable));
        assert!(!plot.bifurcations.is_empty());
    }
    let bent = RodParams {
        intrinsic_curvature: [
            Profile::Constant(1.0),
            Profile::Constant(0.0),
            Profile::Constant(0.0),
        ],
        ..RodParams::default()
    };
    let t = Instant::now();
    eq.update(&bent, 0.0, 0.0, t - DEBOUNCE);
    let s = settle(&mut eq, &bent, 0.0, 0.0, t);
    let BranchStatus::Failed(e) = s else {
        panic!("{s:?}")
    };
    assert!(e.contains("intrinsic_curvature"), "{e}");
}

#[test]
fn the_p_d_plot_renders_branches_pending_and_errors_headlessly() {
    let plot = Arc::new(branch_plot(&two_branches(), P_CLIP));
    for status in [
        BranchStatus::Ready(plot),
        BranchStatus::Pending,
        BranchStatus::Failed("rod.intrinsic_curvature: bent".into()),
        BranchStatus::Idle,
    ] {
        let history = PlotHistory::new();
        let shown = status.clone();
        let mut h = Harness::new_ui(move |ui| plots_ui(ui, &history, &shown, None));
        h.run();
        match &status {
            BranchStatus::Pending => {
                h.get_by_label("tracing equilibria…");
            }
            BranchStatus::Failed(_) => {
                h.get_by_label("no equilibrium branches: rod.intrinsic_curvature: bent");
            }
            _ => assert!(h.query_by_label("tracing equilibria…").is_none()),
        }
    }
}

/// The branch plots shipped for the presets (src/ui/preset_branches/) are the reduced trace
/// of the Table-1 rod at their (R, k_c), to plotting precision. `HOCKLE_UPDATE_BRANCHES=1`
/// rewrites them.
#[test]
fn shipped_preset_branches_match_a_fresh_reduced_trace() {
    use hockle::ui::equilibria::{SHIPPED, reduced_trace};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/ui/preset_branches");
    let update = std::env::var("HOCKLE_UPDATE_BRANCHES").is_ok_and(|v| v == "1");
    let names = ["r0_kc0", "r1_kc0", "r0_kc0.1"];
    for (&(twist, coupling, text), name) in SHIPPED.iter().zip(names) {
        let rod = RodParams {
            coupling,
            ..hockle::scenario::Scene::default().rod
        };
        let set = reduced_trace(&rod, twist).expect("trace");
        let fresh = branch_plot(&set, P_CLIP);
        if update {
            std::fs::write(dir.join(format!("{name}.txt")), fresh.to_text()).expect("write");
            continue;
        }
        let shipped = BranchPlot::from_text(text).expect("the shipped file parses");
        assert_eq!(shipped.runs.len(), fresh.runs.len(), "{name}: runs");
        for (a, b) in shipped.runs.iter().zip(&fresh.runs) {
            assert_eq!(
                (a.branch, a.stable, a.points.len()),
                (b.branch, b.stable, b.points.len())
            );
            for (p, q) in a.points.iter().zip(&b.points) {
                assert!(
                    (p[0] - q[0]).abs() < 1e-5 && (p[1] - q[1]).abs() < 1e-5 * (1.0 + q[1].abs()),
                    "{name}: {p:?} vs {q:?}"
                );
            }
        }
        assert_eq!(
            shipped.bifurcations.len(),
            fresh.bifurcations.len(),
            "{name}"
        );
        assert_eq!(
            shipped.labels.iter().map(|l| &l.0).collect::<Vec<_>>(),
            fresh.labels.iter().map(|l| &l.0).collect::<Vec<_>>()
        );
    }
}

/// A preset's branches are there on the first frame: seeded from the shipped plots, no trace.
#[test]
fn preset_branches_are_ready_without_tracing() {
    let tracer: Arc<TraceFn> = Arc::new(|_, _| Err("should not trace".into()));
    let mut eq = Equilibria::with_tracer(tracer);
    let rod = hockle::scenario::Scene::preset("fig7").expect("preset").rod;
    assert_eq!(eq.seed_shipped(&rod), 3);
    let now = Instant::now();
    let status = eq.update(&rod, 1.0, 0.0, now);
    let BranchStatus::Ready(plot) = status else {
        panic!("not ready: {status:?}");
    };
    assert!(
        plot.runs.len() >= 3 && !plot.bifurcations.is_empty(),
        "{plot:?}"
    );
    assert_eq!(eq.traces_run(), 0);
    // Another rod gets none.
    let other = RodParams {
        length_m: 2.0,
        ..rod
    };
    assert_eq!(eq.seed_shipped(&other), 0);
}

/// Two stages: the preview is shown as soon as it is there, then replaced by the refinement;
/// a failing refinement keeps the preview.
#[test]
fn a_preview_is_shown_first_and_replaced_by_the_refinement() {
    let rod = RodParams::default();
    let wait_for = |eq: &mut Equilibria, twist: f64, pred: &dyn Fn(&BranchStatus) -> bool| {
        let t0 = Instant::now();
        loop {
            let s = eq.update(&rod, twist, 0.0, Instant::now() + DEBOUNCE);
            if pred(&s) {
                return s;
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "stuck at {s:?}");
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    let (gate_tx, gate_rx) = mpsc::channel::<()>();
    let gate = Mutex::new(gate_rx);
    let preview: Arc<TraceFn> = Arc::new(|_, _| {
        let mut set = two_branches();
        set.branches.truncate(1);
        Ok(set)
    });
    let refine: Arc<TraceFn> = Arc::new(move |_, twist| {
        let _ = gate.lock().map(|g| g.recv_timeout(Duration::from_secs(5)));
        if twist > 1.5 {
            Err("refinement failed".into())
        } else {
            Ok(two_branches())
        }
    });
    let mut eq = Equilibria::with_stages(vec![preview, refine]);
    let ready_with = |n: usize| move |s: &BranchStatus| matches!(s, BranchStatus::Ready(p) if p.runs.iter().map(|r| r.branch).max() == Some(n - 1));
    eq.update(&rod, 1.0, 0.0, Instant::now());
    wait_for(&mut eq, 1.0, &ready_with(1));
    gate_tx.send(()).expect("gate");
    wait_for(&mut eq, 1.0, &ready_with(2));
    // A failing refinement keeps the preview.
    eq.update(&rod, 2.0, 0.0, Instant::now());
    wait_for(&mut eq, 2.0, &ready_with(1));
    gate_tx.send(()).expect("gate");
    std::thread::sleep(Duration::from_millis(100));
    let s = eq.update(&rod, 2.0, 0.0, Instant::now() + DEBOUNCE);
    assert!(ready_with(1)(&s), "{s:?}");
    assert_eq!(eq.traces_run(), 4);
}

/// The branches are traced for two clamps and end loads alone: the scenes with gravity, a
/// floor, thermal forces or other ends say so instead of drawing branches that do not
/// describe them; the paper's presets are traced.
#[test]
fn scenes_with_loads_the_tracer_leaves_out_are_not_given_branches() {
    use hockle::scenario::Scene;
    use hockle::ui::equilibria::untraced_loads;
    for name in ["default", "fig7", "plectoneme"] {
        let scene = Scene::preset(name).expect("preset");
        assert_eq!(untraced_loads(&scene), None, "{name}");
    }
    let seabed = Scene::preset("seabed").expect("preset");
    let reason = untraced_loads(&seabed).expect("seabed has loads the tracer leaves out");
    assert!(
        reason.contains("gravity") && reason.contains("a floor"),
        "{reason}"
    );
    let dna = Scene::preset("dna").expect("preset");
    let reason = untraced_loads(&dna).expect("dna has thermal forces");
    assert!(reason.contains("thermal"), "{reason}");
}
