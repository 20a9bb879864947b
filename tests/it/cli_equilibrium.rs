//! `hockle equilibrium`: the CSV columns (`branch,d,P,T,U,U_b,U_t,phi,stable`), the printed
//! special points, and clear errors on input the continuation cannot take.

use std::process::Command;

fn hockle(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(args)
        .output()
        .expect("the hockle binary runs")
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hockle-eq-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

#[test]
fn equilibrium_writes_branches_with_stability_and_prints_the_bifurcation() {
    let csv = temp("r1.csv");
    let out = hockle(&[
        "equilibrium",
        "--twist",
        "1",
        "--reduced",
        "--quiet",
        "--csv",
        csv.to_str().expect("path"),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("csv written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("branch,d,P,T,U,U_b,U_t,phi,stable"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 50, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(r.len(), 9, "{r:?}");
        for v in &r[1..8] {
            let x: f64 = v.parse().expect("number");
            assert!(x.is_finite());
        }
        assert!(r[8] == "0" || r[8] == "1", "{r:?}");
    }
    // The spatial branch from the straight rod and the planar loop, both partly stable.
    for label in ["O", "1"] {
        assert!(rows.iter().any(|r| r[0] == label && r[8] == "1"), "{label}");
    }
    assert!(rows.iter().any(|r| r[0] == "1" && r[8] == "0"));
    // Eq. 14's load for R = 1 and the junction, to the printed digits.
    assert!(stdout.contains("P = -0.678179"), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("bifurcation on branch O"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let d: f64 = line
        .split("d = ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.parse().ok())
        .expect("d in the summary");
    // The fine trace finds d = 0.676724; the reduced one locates the same point.
    assert!((d - 0.676724).abs() < 1e-4, "{line}");
}

#[test]
fn equilibrium_rejects_what_it_cannot_trace_with_a_named_reason() {
    let csv = temp("bad.csv");
    let scene = temp("bent.toml");
    std::fs::write(&scene, "[rod]\nintrinsic_curvature = [1.0, 0.0, 0.0]\n").expect("scene");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--modes", "0"], "modes"),
        (
            vec![scene.to_str().expect("path")],
            "rod.intrinsic_curvature",
        ),
        (vec!["--twist", "nan"], "twist"),
    ];
    for (extra, expected) in cases {
        let mut args = vec![
            "equilibrium",
            "--quiet",
            "--csv",
            csv.to_str().expect("path"),
        ];
        args.extend(extra.iter().copied());
        let out = hockle(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
