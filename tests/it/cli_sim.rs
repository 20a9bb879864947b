//! `hockle sim` end to end on the solver: the CSV it writes.

use clap::Parser;
use hockle::cli::sim::run as run_sim;
use hockle::cli::{Cli, Command, SimArgs};
use hockle::observe::CSV_HEADER;

fn sim_args(args: &[&str]) -> SimArgs {
    let argv = ["hockle", "sim"].into_iter().chain(args.iter().copied());
    match Cli::try_parse_from(argv).map(Cli::into_command) {
        Ok(Command::Sim(a)) => a,
        other => panic!("expected sim: {other:?}"),
    }
}

fn run(tag: &str, extra: &[&str]) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("hockle-sim-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("out.csv");
    let csv_arg = csv.to_string_lossy().into_owned();
    let mut args = vec!["--quiet", "--csv", &csv_arg];
    args.extend_from_slice(extra);
    run_sim(&sim_args(&args)).expect("sim runs");
    let text = std::fs::read_to_string(&csv).expect("csv written");
    let _ = std::fs::remove_dir_all(&dir);
    text.lines().map(str::to_owned).collect()
}

#[test]
fn writes_header_initial_state_and_one_row_per_step() {
    // d from 0 to 0.02 at 5e-3 m/s on L = 1 m: at least 4 s (the clamp also accelerates
    // from rest in CLAMP_RAMP_S and brakes to stop at the target).
    let lines = run("every1", &["--d-end", "0.02"]);
    assert_eq!(lines[0], CSV_HEADER);
    let t_last: f64 = lines[lines.len() - 1]
        .split(',')
        .next()
        .and_then(|c| c.parse().ok())
        .unwrap_or(f64::NAN);
    let steps = (t_last / 0.1).round() as usize;
    assert!(t_last >= 4.0, "{t_last}");
    assert_eq!(
        lines.len(),
        1 + 1 + steps,
        "header, t = 0, one row per step"
    );
    let columns = CSV_HEADER.split(',').count();
    for line in &lines[1..] {
        let cells: Vec<f64> = line
            .split(',')
            .map(|c| c.parse().expect("numeric cell"))
            .collect();
        assert_eq!(cells.len(), columns);
        assert!(cells.iter().all(|c| c.is_finite()), "{line}");
    }
    let first: Vec<f64> = lines[1]
        .split(',')
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(first[0], 0.0, "initial state at t = 0");
    assert!(
        first[1].abs() < 1e-5,
        "d = 0 up to the imperfection: {}",
        first[1]
    );
    let last: Vec<f64> = lines[lines.len() - 1]
        .split(',')
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect();
    assert!(
        (last[0] - t_last).abs() < 1e-9 && (last[1] - 0.02).abs() < 1e-12,
        "{last:?}"
    );
}

#[test]
fn every_k_steps_keeps_the_final_state() {
    // With --every 7: t = 0, every 7th step, and the final step.
    let all = run("every7-all", &["--d-end", "0.02"]);
    let steps = all.len() - 2;
    let lines = run("every7", &["--d-end", "0.02", "--every", "7"]);
    let expected = 1 + 1 + steps / 7 + usize::from(!steps.is_multiple_of(7));
    assert_eq!(lines.len(), expected);
    assert_eq!(
        lines[lines.len() - 1],
        all[all.len() - 1],
        "the final state is kept"
    );
}

#[test]
fn return_sweep_comes_back_to_zero() {
    let lines = run("return", &["--d-end", "0.02", "--return", "--every", "10"]);
    let d_last: f64 = lines[lines.len() - 1]
        .split(',')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(f64::NAN);
    let floor = hockle::simulation::MIN_D_TARGET;
    assert!(
        (d_last - floor).abs() < 1e-12,
        "d returns to {floor}: {d_last}"
    );
}

#[test]
fn drive_stops_when_the_callback_breaks() {
    use std::ops::ControlFlow;
    let scene = sim_args(&["--d-end", "0.02", "--csv", "unused.csv"])
        .scene
        .resolve()
        .expect("scene");
    let mut steps_seen = Vec::new();
    let summary = hockle::run::drive(&scene, 5, true, "test", |_, step| {
        steps_seen.push(step);
        Ok(if steps_seen.len() == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        })
    })
    .expect("runs");
    assert_eq!(steps_seen, vec![0, 5, 10]);
    assert!(summary.stopped_early);
    assert_eq!((summary.samples, summary.steps), (3, 10));
}

#[test]
fn zero_every_is_refused_before_anything_runs() {
    let scene = hockle::scenario::Scene::default();
    let csv = std::env::temp_dir().join(format!("hockle-every0-{}.csv", std::process::id()));
    let e = hockle::cli::sim::simulate_to_csv(&scene, &csv, 0, true).expect_err("every = 0");
    assert!(e.to_string().contains("--every"), "{e}");
    assert!(!csv.exists());
    let e = hockle::run::drive(&scene, 0, true, "test", |_, _| {
        Ok(std::ops::ControlFlow::Continue(()))
    })
    .expect_err("every = 0");
    assert!(e.to_string().contains("--every"), "{e}");
}

#[test]
fn shapes_csv_has_every_node_of_every_sampled_state() {
    let dir = std::env::temp_dir().join(format!("hockle-sim-shapes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("observables.csv");
    let shapes = dir.join("shapes.csv");
    let (csv_arg, shapes_arg) = (
        csv.to_string_lossy().into_owned(),
        shapes.to_string_lossy().into_owned(),
    );
    let args = sim_args(&[
        "--quiet",
        "--d-end",
        "0.02",
        "--every",
        "7",
        "--ds",
        "0.05",
        "--csv",
        &csv_arg,
        "--shapes",
        &shapes_arg,
    ]);
    run_sim(&args).expect("sim runs");
    let observables = std::fs::read_to_string(&csv).expect("csv written");
    let shape_text = std::fs::read_to_string(&shapes).expect("shapes written");
    let _ = std::fs::remove_dir_all(&dir);

    let times: Vec<&str> = observables
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().expect("t"))
        .collect();
    let mut lines = shape_text.lines();
    assert_eq!(lines.next(), Some(hockle::run::SHAPES_HEADER));
    assert_eq!(hockle::run::SHAPES_HEADER, "t,s,x,y,z");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let nodes = 21; // L = 1 m on Δs = 0.05 m
    assert_eq!(rows.len(), nodes * times.len(), "nodes × sampled times");
    for (k, t) in times.iter().enumerate() {
        let block = &rows[k * nodes..(k + 1) * nodes];
        let num = |r: &[&str], c: usize| r[c].parse::<f64>().expect("numeric cell");
        for (i, row) in block.iter().enumerate() {
            assert_eq!(row.len(), 5);
            assert_eq!(row[0], *t, "the times of observables.csv");
            assert!(
                (num(row, 1) - 0.05 * i as f64).abs() < 1e-12,
                "s of node {i}"
            );
            assert!(
                row.iter()
                    .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite))
            );
        }
        let first = &block[0];
        assert!(
            (1..4).all(|c| num(first, c) == 0.0),
            "first node at the origin"
        );
        let last = &block[nodes - 1];
        assert!((num(last, 1) - 1.0).abs() < 1e-12, "s ends at L");
        // The moving clamp lies on the axis at z = (1 − d) L, up to the closure error of the
        // reconstructed centerline (~1e-4 L here).
        let d: f64 = observables
            .lines()
            .nth(k + 1)
            .expect("row")
            .split(',')
            .nth(1)
            .and_then(|c| c.parse().ok())
            .expect("d");
        assert!(
            (num(last, 4) - (1.0 - d)).abs() < 1e-3,
            "end at z = 1 − d: {last:?}, d = {d}"
        );
    }
}

/// `hockle sim` as a user runs it: its exit status and what it says on stderr.
fn sim_stderr(tag: &str, extra: &[&str]) -> (bool, String) {
    let dir = std::env::temp_dir().join(format!("hockle-sim-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("out.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["sim", "--csv"])
        .arg(&csv)
        .args(extra)
        .output()
        .expect("the hockle binary runs");
    let _ = std::fs::remove_dir_all(&dir);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_run_that_passes_through_itself_says_so_and_one_with_contact_does_not() {
    // The Table-1 rod at R = −3 passes through itself in its pop-out at d ≈ 0.35 without
    // contact (twice, first at t = 69.79 s, d = 0.3464: tests/it/topology.rs in hockle-core).
    let (ok, stderr) = sim_stderr("crossing", &["--twist", "-3", "--d-end", "0.36"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("passed through itself in 2 substeps, first at t = 69.7875 s"),
        "{stderr}"
    );
    let (ok, stderr) = sim_stderr(
        "contact",
        &["--twist", "-3", "--d-end", "0.36", "--contact", "on"],
    );
    assert!(ok, "{stderr}");
    assert!(!stderr.contains("passed through itself"), "{stderr}");
    let (ok, stderr) = sim_stderr("untwisted", &["--d-end", "0.36"]);
    assert!(ok, "{stderr}");
    assert!(!stderr.contains("passed through itself"), "{stderr}");
}
