//! The `hockle` binary on bad input: a readable message on stderr naming the field or flag,
//! a non-zero exit, never a panic.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hockle"))
        .args(args)
        .output()
        .expect("the hockle binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().unwrap_or(-1), stderr)
}

#[test]
fn bad_values_and_files_exit_non_zero_with_a_named_reason() {
    let dir = std::env::temp_dir().join(format!("hockle-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[rod]\nlenght = 2\n").expect("write scene");
    let negative = dir.join("negative.toml");
    std::fs::write(&negative, "[rod]\ntorsional_stiffness = -1.0\n").expect("write scene");
    let csv = dir.join("out.csv");
    let csv = csv.to_string_lossy();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["sim", "--dt", "-1", "--csv", &csv], "--dt"),
        (vec!["sim", "--rho-inf", "2", "--csv", &csv], "--rho-inf"),
        (vec!["sim", "--ds", "0.3", "--csv", &csv], "--ds"),
        (
            vec!["sim", "--disturbance", "sideways", "--csv", &csv],
            "sideways",
        ),
        (vec!["sim", "--preset", "fig99", "--csv", &csv], "fig99"),
        (
            vec!["sim", bad.to_str().unwrap_or_default(), "--csv", &csv],
            "rod.lenght",
        ),
        (
            vec!["sim", negative.to_str().unwrap_or_default(), "--csv", &csv],
            "torsional_stiffness",
        ),
        (
            vec!["sim", "/nonexistent/scene.toml", "--csv", &csv],
            "scene.toml",
        ),
        (
            vec![
                "sim",
                "--d-end",
                "0.01",
                "--csv",
                "/nonexistent/dir/out.csv",
            ],
            "out.csv",
        ),
        (vec!["render", "--size", "12x", "--out", &csv], "12x"),
    ];
    for (args, named) in cases {
        let (code, stderr) = run(&args);
        assert_ne!(code, 0, "{args:?} must fail");
        assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
        assert!(
            stderr.contains(named),
            "{args:?}: message should name {named:?}: {stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
