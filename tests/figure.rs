//! `hockle figure N`: Fig. 9 (eq. 21 over the coupling factor) as PNG and CSV.

use std::process::Command;

#[test]
fn figure_9_writes_the_chiral_buckling_loads_of_three_modes() {
    let dir = std::env::temp_dir().join(format!("hockle-fig9-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["figure", "9", "--samples", "21", "--out"])
        .arg(&dir)
        .output()
        .expect("hockle runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("fig9.csv")).expect("fig9.csv");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
        .collect();
    assert_eq!(csv.lines().next(), Some("k_c,P_mode1,P_mode2,P_mode3"));
    assert_eq!(rows.len(), 21);
    // At k_c = 0 the clamped rod's loads: the symmetric mode kL = 2π (P = −1), the
    // antisymmetric mode tan(kL/2) = kL/2, kL/2 = 4.493409 (P = −(kL/2π)² = −2.045749), and
    // the second symmetric mode kL = 4π (P = −4).
    let first = &rows[0];
    assert_eq!(first[0], 0.0);
    assert!((first[1] + 1.0).abs() < 1e-8, "{first:?}");
    assert!(
        (first[2] + (2.0 * 4.493_409_457_909 / (2.0 * std::f64::consts::PI)).powi(2)).abs() < 1e-6
    );
    assert!((first[3] + 4.0).abs() < 1e-8, "{first:?}");
    // Coupling lowers every load's magnitude (the reaction torque helps buckling).
    let last = &rows[20];
    for m in 1..4 {
        assert!(last[m] > first[m], "mode {m}: {} vs {}", last[m], first[m]);
    }
    let png = image::open(dir.join("fig9.png")).expect("fig9.png is an image");
    assert_eq!((png.width(), png.height()), (900, 620));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn figures_not_yet_available_fail_with_a_reason() {
    let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["figure", "4", "--out"])
        .arg(std::env::temp_dir().join("hockle-fig4-unavailable"))
        .output()
        .expect("hockle runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("figure 4 is not available"));
}
