//! Scene files: defaults, every preset, overrides of each section, and the error messages
//! for unknown keys and invalid values (they must name the key path and the file).

use hockle_core::rod::{DisturbanceKind, Profile};
use hockle_core::scenario::{PRESET_NAMES, Scene, SceneError};

fn err(text: &str) -> String {
    match Scene::from_toml_str(text, "test.toml") {
        Ok(_) => panic!("scene should have been refused:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn empty_file_is_the_default_scene() {
    let scene = Scene::from_toml_str("", "empty.toml").expect("empty scene");
    assert_eq!(scene, Scene::default());
}

#[test]
fn default_preset_equals_table_1_defaults() {
    // default.toml spells out every Table-1 value; it must parse to exactly the Default impls.
    let scene = Scene::preset("default").expect("default preset");
    assert_eq!(scene, Scene::default());
}

#[test]
fn every_preset_parses_and_validates() {
    for name in PRESET_NAMES {
        let scene = Scene::preset(name).unwrap_or_else(|e| panic!("preset {name}: {e}"));
        assert_eq!(scene.name, *name, "preset {name} names itself");
        scene.validate().expect("valid");
    }
}

#[test]
fn presets_match_the_paper_cases() {
    let p = |n: &str| Scene::preset(n).expect("preset");
    let fig4 = p("fig4");
    assert_eq!(fig4.disturbance.kind, DisturbanceKind::Planar);
    assert_eq!(fig4.loading.twist_turns, 0.0);
    assert_eq!(fig4.loading.d_end, 1.9);
    assert_eq!(p("fig6").disturbance.kind, DisturbanceKind::Spatial);
    assert_eq!(p("fig7").loading.twist_turns, 1.0);
    for (name, r) in [("fig8a", 0.0), ("fig8b", 1.0)] {
        let s = p(name);
        assert_eq!(s.loading.twist_turns, r, "{name}");
        assert_eq!(s.loading.rate_m_per_s, 5e-2, "{name}");
        assert!(s.loading.return_sweep, "{name}");
    }
    let fig10 = p("fig10");
    assert_eq!(fig10.rod.coupling, 0.1);
    assert_eq!(fig10.loading.twist_turns, 0.0);
    // Table 1 everywhere else: quasi-static rate and steps.
    for name in ["default", "fig4", "fig6", "fig7", "fig10"] {
        let s = p(name);
        assert_eq!(s.loading.rate_m_per_s, 5e-3, "{name}");
        assert_eq!(s.numerics.dt_s, 0.1, "{name}");
        assert_eq!(s.rod.ds(), 0.01, "{name}");
    }
}

#[test]
fn unknown_preset_lists_the_presets() {
    let e = Scene::preset("fig99")
        .expect_err("no such preset")
        .to_string();
    assert!(
        e.contains("fig99") && e.contains("fig4") && e.contains("fig10"),
        "{e}"
    );
}

#[test]
fn every_section_overrides_its_defaults() {
    let text = r#"
name = "custom"
[rod]
length = 2.0
ds = 0.02
diameter = 2e-3
bending_stiffness_1 = 1.0
bending_stiffness_2 = [[0.0, 2.0], [2.0, 3.0]]
torsional_stiffness = 0.5
mass_per_length = 1
inertia = [1e-9, 2e-9, 3e-9]
intrinsic_curvature = [0.0, 0.5, 0.0]
coupling = -0.2
[fluid]
density = 1000
normal_drag = 1.2
tangential_drag = 0.02
current = [0.1, 0, 0]
[disturbance]
kind = "planar"
amplitude = 2e-5
seed = 42
[loading]
twist = 1.5
rate = 0.05
d_end = 0.9
return = true
hold = 2.5
twist_rate = 0.2
[numerics]
dt = 0.01
rho_inf = 1.0
newton_tol = 1e-12
max_newton_iters = 40
max_halvings = 3
closure_gain = 0.5
imperfection = 0.0
"#;
    let s = Scene::from_toml_str(text, "custom.toml").expect("valid scene");
    assert_eq!(s.name, "custom");
    assert_eq!(s.rod.length_m, 2.0);
    assert_eq!(s.rod.intervals, 100);
    assert_eq!(s.rod.diameter_m, 2e-3);
    assert_eq!(s.rod.bending_stiffness_1, Profile::Constant(1.0));
    assert_eq!(s.rod.bending_stiffness_2.at(1.0), 2.5);
    assert_eq!(s.rod.torsional_stiffness, Profile::Constant(0.5));
    assert_eq!(s.rod.mass_per_length, Profile::Constant(1.0));
    assert_eq!(s.rod.inertia[2], Profile::Constant(3e-9));
    assert_eq!(s.rod.intrinsic_curvature[1], Profile::Constant(0.5));
    assert_eq!(s.rod.coupling, -0.2);
    let f = s.fluid.expect("fluid enabled");
    assert_eq!(
        (f.density, f.normal_drag, f.tangential_drag),
        (1000.0, 1.2, 0.02)
    );
    assert_eq!(f.current.x, 0.1);
    assert_eq!(s.disturbance.kind, DisturbanceKind::Planar);
    assert_eq!((s.disturbance.amplitude, s.disturbance.seed), (2e-5, 42));
    let l = &s.loading;
    assert_eq!((l.twist_turns, l.rate_m_per_s, l.d_end), (1.5, 0.05, 0.9));
    assert!(l.return_sweep);
    assert_eq!((l.hold_s, l.twist_rate_turns_per_s), (2.5, 0.2));
    let n = &s.numerics;
    assert_eq!((n.dt_s, n.rho_inf, n.newton_tol), (0.01, 1.0, 1e-12));
    assert_eq!((n.max_newton_iters, n.max_halvings), (40, 3));
    assert_eq!((n.closure_gain, n.imperfection_m), (0.5, 0.0));
}

#[test]
fn length_alone_keeps_the_table_1_grid_step() {
    let s = Scene::from_toml_str("[rod]\nlength = 2.0", "t").expect("valid");
    assert_eq!(s.rod.intervals, 200);
    let s = Scene::from_toml_str("[rod]\nlength = 2.0\nintervals = 50", "t").expect("valid");
    assert_eq!(s.rod.intervals, 50);
}

#[test]
fn isotropic_bending_stiffness_sets_both() {
    let s = Scene::from_toml_str("[rod]\nbending_stiffness = 2.0", "t").expect("valid");
    assert_eq!(s.rod.bending_stiffness_1, Profile::Constant(2.0));
    assert_eq!(s.rod.bending_stiffness_2, Profile::Constant(2.0));
}

#[test]
fn fluid_can_be_disabled() {
    let s = Scene::from_toml_str("[fluid]\nenabled = false", "t").expect("valid");
    assert!(s.fluid.is_none());
}

#[test]
fn unknown_keys_name_the_key_path_and_file() {
    let e = err("[rod]\nlenght = 1.0\n");
    assert!(
        e.contains("unknown key 'rod.lenght'") && e.starts_with("test.toml"),
        "{e}"
    );
    assert!(
        e.contains("length"),
        "the message suggests the allowed keys: {e}"
    );
    let e = err("[loading]\nreturn_sweep = true\n");
    assert!(e.contains("unknown key 'loading.return_sweep'"), "{e}");
    let e = err("[rodd]\nlength = 1.0\n");
    assert!(e.contains("unknown key 'rodd'"), "{e}");
    let e = err("lenght = 1.0\n");
    assert!(e.contains("unknown key 'lenght'"), "{e}");
}

#[test]
fn invalid_values_name_the_key_and_the_reason() {
    let cases = [
        (
            "[loading]\nrate = -1",
            "loading.rate: -1 must be a positive speed in m/s",
        ),
        (
            "[loading]\nd_end = 2.0",
            "loading.d_end: 2 must lie in (0, 2)",
        ),
        ("[loading]\nd_end = 0", "loading.d_end"),
        ("[loading]\ntwist_rate = 0", "loading.twist_rate"),
        ("[loading]\nhold = -1", "loading.hold"),
        (
            "[numerics]\ndt = 0",
            "numerics.dt: 0 must be a positive time step in s",
        ),
        (
            "[numerics]\nrho_inf = 1.5",
            "numerics.rho_inf: 1.5 must lie in [0, 1]",
        ),
        ("[numerics]\nnewton_tol = 0", "numerics.newton_tol"),
        ("[numerics]\nclosure_gain = -0.1", "numerics.closure_gain"),
        ("[numerics]\nimperfection = -1e-4", "numerics.imperfection"),
        (
            "[numerics]\nmax_newton_iters = 0",
            "numerics.max_newton_iters",
        ),
        (
            "[numerics]\nlinear_solver = \"dense\"",
            "numerics.linear_solver: 'dense' is not one of block, banded",
        ),
        (
            "[numerics]\nspace_order = 3",
            "numerics.space_order: 3 is not one of 2, 4",
        ),
        (
            "[numerics]\nspace_order = 4\n[contact]\nself = true",
            "numerics.space_order: 4 does not take self-contact yet",
        ),
        (
            "[loading]\nclamp_offset = [0.01, nan]",
            "loading.clamp_offset: every component must be a finite distance",
        ),
        (
            "[contact]\nself = true\n[loading]\nd_end = 1.5",
            "loading.d_end: 1.5 is past d = 0.9985: with self-contact on",
        ),
        (
            "[contact]\nself = true\n[loading]\nd_end = 1.5\nclamp_offset = [5e-4, 0.0]",
            "offset the moving clamp by at least D",
        ),
        (
            "[ends]\nmoving = \"free\"\n[loading]\nduration = 1.0\nclamp_offset = [0.01, 0.0]",
            "loading.clamp_offset: a free moving end has no clamp to offset",
        ),
        ("[rod]\nlength = -1", "rod.length"),
        ("[rod]\nds = 0.03", "rod.ds"),
        ("[rod]\nintervals = -5", "rod.intervals"),
        ("[rod]\nintervals = 2", "rod.intervals"),
        ("[rod]\ntorsional_stiffness = 0", "rod.torsional_stiffness"),
        ("[rod]\nbending_stiffness_1 = -1", "rod.bending_stiffness_1"),
        (
            "[rod]\nmass_per_length = [[0.5, 1.0], [0.2, 1.0]]",
            "rod.mass_per_length",
        ),
        ("[rod]\ninertia = [1e-9, -1e-9, 1e-9]", "rod.inertia[1]"),
        ("[rod]\ninertia = [1e-9, 1e-9]", "rod.inertia"),
        ("[rod]\nintervals = 100\nds = 0.01", "rod.ds"),
        (
            "[rod]\nbending_stiffness = 1\nbending_stiffness_2 = 1",
            "rod.bending_stiffness",
        ),
        (
            "[rod]\nlength = \"long\"",
            "rod.length: invalid type: string",
        ),
        (
            "[rod]\ntorsional_stiffness = \"x\"",
            "rod.torsional_stiffness: expected a number or a table",
        ),
        ("[fluid]\ndensity = -1", "fluid.density"),
        ("[fluid]\nenabled = 1", "fluid.enabled"),
        (
            "[disturbance]\nkind = \"wobbly\"",
            "disturbance.kind: 'wobbly' is not one of planar, spatial, none",
        ),
        ("[disturbance]\nseed = -3", "disturbance.seed"),
        (
            "[disturbance]\nseed = \"0xfg\"",
            "disturbance.seed: '0xfg' must be a non-negative integer below 2^64",
        ),
        (
            "[thermal]\nseed = \"18446744073709551616\"",
            "thermal.seed: '18446744073709551616' must be a non-negative integer below 2^64",
        ),
        (
            "[thermal]\nseed = 1.5",
            "thermal.seed: 1.5 must be a non-negative integer below 2^64",
        ),
        ("[disturbance]\namplitude = -1", "disturbance.amplitude"),
        ("name = 3", "name: must be a string"),
        ("rod = 3", "rod: must be a table"),
    ];
    for (text, expected) in cases {
        let e = err(text);
        assert!(
            e.contains(expected),
            "for\n{text}\nexpected '{expected}' in '{e}'"
        );
        assert!(e.starts_with("test.toml: "), "names the file: {e}");
    }
}

#[test]
fn syntax_errors_give_the_line() {
    let e = err("[rod]\nlength = = 1\n");
    assert!(e.contains("test.toml") && e.contains("line 2"), "{e}");
}

#[test]
fn load_reads_a_file_and_names_missing_files() {
    let dir = std::env::temp_dir().join(format!("hockle-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("my_rod.toml");
    std::fs::write(&path, "[loading]\ntwist = 0.5\n").expect("write");
    let s = Scene::load(&path).expect("load");
    assert_eq!(s.name, "my_rod", "named after the file stem");
    assert_eq!(s.loading.twist_turns, 0.5);

    std::fs::write(&path, "[loading]\nrate = 0\n").expect("write");
    let e = Scene::load(&path).expect_err("invalid").to_string();
    assert!(
        e.contains("my_rod.toml") && e.contains("loading.rate"),
        "{e}"
    );

    let missing = dir.join("nope.toml");
    let e = Scene::load(&missing).expect_err("missing");
    assert!(matches!(e, SceneError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("nope.toml"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn expected_steps_counts_the_protocol() {
    // d from 0 to 1.9 at 5e-3 m/s on L = 1 m: 380 s, i.e. 3800 steps of 0.1 s; and back: 7600.
    let mut s = Scene::default();
    assert_eq!(s.expected_steps(), 3800);
    s.loading.return_sweep = true;
    assert_eq!(s.expected_steps(), 7600);
}

#[test]
fn scenes_round_trip_through_toml() {
    let mut scenes: Vec<Scene> = PRESET_NAMES
        .iter()
        .map(|n| Scene::preset(n).expect("preset"))
        .collect();
    let mut custom = Scene {
        name: "anisotropic".into(),
        fluid: None,
        ..Scene::default()
    };
    custom.rod.bending_stiffness_2 = Profile::Table(vec![[0.0, 1e-4], [1.0, 2e-4]]);
    custom.rod.intrinsic_curvature[2] = Profile::Constant(0.3);
    custom.disturbance.kind = DisturbanceKind::None;
    custom.disturbance.seed = 123_456_789;
    custom.loading.return_sweep = true;
    custom.loading.clamp_offset_m = [2e-3, -1e-3];
    custom.numerics.dt_s = 0.037;
    custom.numerics.linear_solver = hockle_core::solver::LinearSolver::Banded;
    custom.floor = Some(hockle_core::scenario::FloorSpec {
        point: nalgebra::Vector3::new(-2e-3, 0.0, 0.1),
        normal: nalgebra::Vector3::new(1.0, 0.5, 0.0),
        friction: 0.4,
        slip_velocity: 2e-4,
        stiffness: Some(12.5),
    });
    scenes.push(custom);
    let mut fourth = Scene::default();
    fourth.numerics.space_order = hockle_core::solver::SpaceOrder::Fourth;
    scenes.push(fourth);
    for scene in scenes {
        let text = scene.to_toml_string().expect("serializable");
        let back = Scene::from_toml_str(&text, "round trip").expect("reparses");
        assert_eq!(back, scene, "{text}");
    }
    // Seeds beyond TOML's integers (2⁶³ − 1) go as hex strings and come back whole: the
    // stress sweep draws its seeds from the full u64 range.
    let mut huge = Scene::default();
    huge.disturbance.seed = u64::MAX;
    huge.thermal.seed = 1 << 63;
    let text = huge.to_toml_string().expect("serializable");
    assert!(text.contains("seed = \"0xffffffffffffffff\""), "{text}");
    assert!(text.contains("seed = \"0x8000000000000000\""), "{text}");
    assert_eq!(
        Scene::from_toml_str(&text, "round trip").expect("reparses"),
        huge
    );
    let big = "[disturbance]\nseed = \"14976315246269683650\"\n[thermal]\nseed = \"0x2a\"\n";
    let back = Scene::from_toml_str(big, "test").expect("decimal and hex strings");
    assert_eq!(
        (back.disturbance.seed, back.thermal.seed),
        (14_976_315_246_269_683_650, 42)
    );
}

#[test]
fn floor_keys_parse_and_bad_values_name_the_key() {
    let text = "[floor]\npoint = [-0.002, 0.0, 0.0]\nnormal = [0.0, 0.0, 2.0]\nfriction = 0.3\n";
    let scene = Scene::from_toml_str(text, "test").expect("floor scene");
    let floor = scene.floor.expect("a floor");
    assert_eq!(floor.friction, 0.3);
    assert_eq!(floor.normal, nalgebra::Vector3::new(0.0, 0.0, 2.0));
    assert_eq!(floor.slip_velocity, 1e-4, "default slip velocity");
    assert!(Scene::default().floor.is_none(), "no floor unless asked");
    let strands = Scene::from_toml_str(
        "[contact]\nself = true\nfriction = 0.3\n[loading]\nd_end = 0.9\n",
        "test",
    )
    .expect("strand friction");
    let model = strands.contact.model(&strands.rod).expect("contact on");
    assert_eq!((model.friction, model.slip_velocity), (0.3, 1e-4));
    for (bad, key) in [
        ("[floor]\nnormal = [0.0, 0.0, 0.0]\n", "floor.normal"),
        ("[floor]\nfriction = -0.1\n", "floor.friction"),
        ("[floor]\nslip_velocity = 0.0\n", "floor.slip_velocity"),
        ("[floor]\nstiffness = -1.0\n", "floor.stiffness"),
        ("[floor]\nheight = 1.0\n", "floor.height"),
        ("[contact]\nfriction = -0.2\n", "contact.friction"),
        ("[contact]\nslip_velocity = -1.0\n", "contact.slip_velocity"),
    ] {
        let e = Scene::from_toml_str(bad, "test").expect_err(bad);
        assert!(e.to_string().contains(key), "{bad}: {e}");
    }
}

/// `loading.twist_target` turns the clamp from the initial twist at `twist_rate`: the run
/// lasts as long as the turning where that is longer than the travel, and the clamp gets
/// there (Lk follows it).
#[test]
fn twist_target_turns_the_clamp_steadily_from_the_start() {
    let text = "[loading]\ntwist = 0.0\ntwist_target = 1.5\ntwist_rate = 0.25\nd_end = 0.02\nrate = 0.005\n";
    let scene = Scene::from_toml_str(text, "test").expect("scene");
    assert_eq!(scene.loading.twist_target_turns, Some(1.5));
    let l = scene.rod.length_m;
    // Turning takes 6 s, the travel 4 s.
    assert_eq!(scene.loading.duration_s(l), 6.0);
    let mut sim = hockle_core::simulation::Simulation::new(&scene).expect("sim");
    while !sim.protocol_done() {
        sim.step().expect("step");
    }
    let lk = sim.observables().link();
    assert!((lk - 1.5).abs() < 1e-3, "Lk = {lk}");
    let e = Scene::from_toml_str("[loading]\ntwist_target = nan\n", "test").expect_err("nan");
    assert!(e.to_string().contains("loading.twist_target"), "{e}");
}
