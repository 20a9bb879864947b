//! `hockle bench --quick` end to end (the CI run of the work–precision study): the
//! CSV has a row for every problem and sweep with a finite error, and the PNGs exist.

use std::process::Command;

#[test]
fn quick_bench_writes_the_csv_and_the_plots() {
    let dir = std::env::temp_dir().join(format!("hockle-bench-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let output = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["bench", "--quick", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run hockle bench");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "hockle bench --quick failed: {}\n{stdout}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(stdout.contains("problem"), "no table on stdout: {stdout}");
    assert!(stdout.contains("reuse_factors elastica"), "{stdout}");

    let csv = std::fs::read_to_string(dir.join("work_precision.csv")).expect("csv written");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(hockle::study::CSV_HEADER));
    let header: Vec<&str> = hockle::study::CSV_HEADER.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for row in &rows {
        assert_eq!(row.len(), header.len(), "{row:?}");
        let error: f64 = row[col("error")].parse().expect("error is a number");
        let wall: f64 = row[col("wall_s")].parse().expect("wall time is a number");
        assert!(error.is_finite() && error >= 0.0, "{row:?}");
        assert!(wall.is_finite() && wall > 0.0, "{row:?}");
    }
    let count = |problem: &str, sweep: &str| {
        rows.iter()
            .filter(|r| r[col("problem")] == problem && r[col("sweep")] == sweep)
            .count()
    };
    // Quick mode: N = 25, 50, 100; three Δt per ρ∞ ∈ {0, 0.5, 1}; three grids of the
    // dynamic Δs sweep; two energy runs and one closure run; both reuse settings.
    assert_eq!(count("elastica", "ds"), 3);
    assert_eq!(count("elastica", "reuse"), 1);
    assert_eq!(count("elastica", "rho"), 2);
    assert_eq!(count("onset", "ds"), 3);
    assert_eq!(count("onset", "reuse"), 1);
    for rho in ["0", "0.5", "1"] {
        assert_eq!(count("dynamic", &format!("dt rho={rho}")), 3, "rho {rho}");
    }
    assert_eq!(count("dynamic", "ds dt=0.001"), 3);
    assert_eq!(count("energy", "dt rho=1"), 2);
    assert_eq!(count("closure", "long"), 1);
    // Fourth order: both orders on the slow sweep and order 4 on the Table-1 sweep over
    // N = 12…100; the dynamic, energy and closure rows at order 4.
    for sweep in ["ds-slow-o2", "ds-slow-o4", "ds-o4"] {
        assert_eq!(count("elastica", sweep), 4, "{sweep}");
    }
    assert_eq!(count("dynamic", "ds-o4 dt=0.001"), 3);
    // The live twist: one run, through its snap.
    assert_eq!(count("livetwist", "hybrid"), 1);
    // The dna preset's speed both ways, each with its closure exact at every step.
    for sweep in ["overdamped", "inertia"] {
        assert_eq!(count("dna", sweep), 1, "{sweep}");
    }
    assert!(
        stdout.contains("dna inertia: 60 tau1 simulated"),
        "{stdout}"
    );
    assert_eq!(count("dynamic", "dt-o4 rho=0.5"), 3);
    assert_eq!(count("energy", "dt rho=1-o4"), 2);
    assert_eq!(count("closure", "long-o4"), 1);
    // The slow sweep's observed order from N = 25 to 50 (measured 3.99; 2.02 at order 2).
    let order_at = |sweep: &str, n: &str| -> f64 {
        let row = rows
            .iter()
            .find(|r| {
                r[col("problem")] == "elastica"
                    && r[col("sweep")] == sweep
                    && r[col("intervals")] == n
            })
            .unwrap_or_else(|| panic!("{sweep} N={n}"));
        row[col("order")].parse().expect("an order")
    };
    let fourth = order_at("ds-slow-o4", "50");
    assert!((3.7..4.3).contains(&fourth), "order {fourth}");
    let second = order_at("ds-slow-o2", "50");
    assert!((1.8..2.2).contains(&second), "order {second}");
    assert!(stdout.contains("space order (ds / ds-o4)"), "{stdout}");
    assert!(stdout.contains("livetwist: 70 s simulated"), "{stdout}");
    let reused: Vec<&str> = rows.iter().map(|r| r[col("reuse_factors")]).collect();
    assert!(reused.contains(&"true") && reused.contains(&"false"));

    for problem in ["elastica", "onset", "dynamic", "energy", "closure"] {
        let png = dir.join(format!("work_precision_{problem}.png"));
        let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(bytes.len() > 1000, "{} is nearly empty", png.display());
        assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", png.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
