//! `hockle figure N|all`: Fig. 9 (eq. 21 over the coupling factor) checked against its
//! values, every other figure in reduced mode (one parallel `figure all` run) checked for a
//! drawn PNG and a CSV with the documented header, and Fig. 8's delayed jumps for the legs
//! the paper puts them on.

use std::path::Path;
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
fn unknown_figures_fail_naming_the_available_ones() {
    let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["figure", "3", "--out"])
        .arg(std::env::temp_dir().join("hockle-fig3-unknown"))
        .output()
        .expect("hockle runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown figure '3'") && err.contains("4, 5, 6, 7, 8, 9, 10, 11, or all"),
        "{err}"
    );
}

/// On Linux no dx12 backend is compiled in, so `WGPU_BACKEND=dx12` leaves no adapter: the
/// rendering figures must say so (before running anything) instead of panicking.
#[cfg(target_os = "linux")]
#[test]
fn rendering_figures_fail_clearly_without_an_adapter() {
    for n in ["5", "10"] {
        let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
            .args(["figure", n, "--reduced", "--out"])
            .arg(std::env::temp_dir().join(format!("hockle-fig{n}-no-adapter")))
            .env("WGPU_BACKEND", "dx12")
            .output()
            .expect("hockle runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("figure {n} failed")) && err.contains("no GPU adapter"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// The PNG at `path` decodes, has the given size (if any) and is not one flat colour.
fn assert_drawn(path: &Path, size: Option<(u32, u32)>) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{} is not an image: {e}", path.display()))
        .to_rgb8();
    if let Some(size) = size {
        assert_eq!(img.dimensions(), size, "{}", path.display());
    }
    let first = img.get_pixel(0, 0);
    let differing = img.pixels().filter(|p| *p != first).count();
    assert!(
        differing > (img.width() * img.height() / 100) as usize,
        "{} is (nearly) a single colour",
        path.display()
    );
}

/// The CSV at `path`: its header and data rows split into fields.
fn read_csv(path: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().to_owned();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

const SERIES: &str = "series,t,d,P,U,U_b,U_t,phi,K,stable";

#[test]
fn figure_all_reduced_draws_every_figure_with_its_data() {
    let dir = std::env::temp_dir().join(format!("hockle-figall-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(["figure", "all", "--reduced", "--out"])
        .arg(&dir)
        .output()
        .expect("hockle runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stderr}\n{stdout}");
    // The timing summary names every figure.
    for n in [4, 5, 6, 7, 8, 9, 10, 11] {
        assert!(
            stderr.contains(&format!("fig{n} ")),
            "no time for fig{n}: {stderr}"
        );
        assert_drawn(&dir.join(format!("fig{n}.png")), None);
    }
    for (n, header) in [
        (4, SERIES),
        (5, "snapshot,t,d,P,U,node,s,x,y,z"),
        (6, SERIES),
        (7, SERIES),
        (8, SERIES),
        (9, "k_c,P_mode1,P_mode2,P_mode3"),
        (10, SERIES),
        (
            11,
            "k_c,s_over_L,q3_norm,f3_norm,kappa3_norm,kappa_bend_norm",
        ),
    ] {
        let (h, rows) = read_csv(&dir.join(format!("fig{n}.csv")));
        assert_eq!(h, header, "fig{n}.csv");
        assert!(rows.len() > 10, "fig{n}.csv has {} rows", rows.len());
    }
    let (h, rows) = read_csv(&dir.join("fig10_a.csv"));
    assert_eq!(h, "k_c,t,d,node,s,x,y,z");
    assert!(!rows.is_empty());
    // Fig. 5: five snapshots, in time order.
    let (_, rows) = read_csv(&dir.join("fig5.csv"));
    let mut times: Vec<(String, f64)> = rows
        .iter()
        .map(|r| (r[0].clone(), r[1].parse().expect("t")))
        .collect();
    times.dedup();
    assert_eq!(times.len(), 5, "{times:?}");
    assert!(times.windows(2).all(|w| w[0].1 <= w[1].1), "{times:?}");
    // Fig. 11: the torsional moment is a first integral: constant along s, zero without
    // coupling, non-zero with it (paper §6).
    let (_, rows) = read_csv(&dir.join("fig11.csv"));
    let q3 = |kc: &str| -> Vec<f64> {
        rows.iter()
            .filter(|r| r[0] == kc)
            .map(|r| r[2].parse().expect("q3"))
            .collect()
    };
    let (q0, q1) = (q3("0"), q3("0.1"));
    assert!(q0.iter().all(|q| q.abs() < 0.05), "k_c = 0: {q0:?}");
    let mean = q1.iter().sum::<f64>() / q1.len() as f64;
    assert!(mean.abs() > 0.05, "k_c = 0.1: {q1:?}");
    assert!(
        q1.iter().all(|q| (q - mean).abs() < 0.1 * mean.abs()),
        "{q1:?}"
    );
    fig8_jumps(&dir);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Fig. 8's asterisks, against the hysteresis the paper describes (§5), read from the
/// runs themselves: the rod is planar while its torsion energy U_t stays ~0 (R = 0 and the
/// R = 1 planar loop carry no twist).
///
/// - R = 0: the jump out of plane comes on the way up, "near the equilibrium bifurcation"
///   (which lies just past d = 0.5, §6: d = 0.5 is "slightly before" it) and before the
///   figure eight at d = 1; it is delayed: later than where the way down, passing smoothly
///   through the bifurcation, becomes planar again.
/// - R = 1: the pop-out comes on the way down, delayed: at a smaller d than where the way up
///   became planar (the smooth passage through the bifurcation), and below d = 1 (the
///   circular loop is stable, §4.4).
fn fig8_jumps(dir: &Path) {
    let (_, rows) = read_csv(&dir.join("fig8.csv"));
    let d_of = |r: &Vec<String>| -> f64 { r[2].parse().expect("d") };
    let jump = |series: &str| -> f64 {
        d_of(
            rows.iter()
                .find(|r| r[0] == series)
                .unwrap_or_else(|| panic!("no {series} row")),
        )
    };
    let planar = |series: &str| -> Vec<f64> {
        rows.iter()
            .filter(|r| r[0] == series && r[6].parse::<f64>().expect("U_t") < 0.01)
            .map(d_of)
            .collect()
    };
    let fold = |v: Vec<f64>, f: fn(f64, f64) -> f64, init: f64| v.into_iter().fold(init, f);
    let (d0, d1) = (jump("R=0 asterisk"), jump("R=1 asterisk"));
    let planar_again_down = fold(planar("R=0 down"), f64::max, 0.0);
    let planar_from_up = fold(planar("R=1 up"), f64::min, 2.0);
    assert!(
        d0 > 0.5 && d0 < 1.0 && d0 > planar_again_down,
        "R = 0: jump at d = {d0}, the way down is planar again below d = {planar_again_down}"
    );
    assert!(
        d1 > 0.0 && d1 < 1.0 && d1 < planar_from_up,
        "R = 1: jump at d = {d1}, the way up is planar from d = {planar_from_up}"
    );
}
