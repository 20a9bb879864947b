//! The equilibrium continuation (issue 4) against the analytic checks (clamped elastica,
//! eq. 14 and eq. 21 buckling loads, the circular loop at d = 1), its own invariants (q3 a
//! first integral, Tw + Wr = R), the bifurcations the paper describes, and the dynamic
//! solver's quasi-static and fast sweeps.

use hockle::analytic;
use hockle::equilibrium::{
    self, Branch, BranchEnd, BranchSet, ContinuationOptions, ShapeNode, SpecialKind, TraceReport,
};
use hockle::observe::writhe_gauss;
use hockle::rod::RodParams;
use hockle::scenario::Scene;
use hockle::simulation::Simulation;
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::sync::OnceLock;

const C_OVER_A: f64 = 1.0 / 1.4;

/// Per visited equilibrium: branch index, d, unknowns, and the checks computed from its
/// shape (spread of q3 along s, relative to 2πA/L; Gauss writhe where the closure holds).
struct Visited {
    branch: usize,
    d: f64,
    x: [f64; 6],
    q3_spread: f64,
    gauss_writhe: Option<f64>,
}

struct Traced {
    set: BranchSet,
    report: TraceReport,
    visited: Vec<Visited>,
}

fn trace(twist: f64, coupling: f64) -> Traced {
    let rod = RodParams {
        coupling,
        ..RodParams::default()
    };
    let moment_scale = 2.0 * PI * rod.reference_bending_stiffness() / rod.length_m;
    let mut visited = Vec::new();
    let (set, report) = equilibrium::trace_with(
        &rod,
        twist,
        &ContinuationOptions::default(),
        &mut |branch, p, nodes: &[ShapeNode]| {
            let q0 = nodes[0].moment.z;
            let spread = nodes
                .iter()
                .map(|n| (n.moment.z - q0).abs())
                .fold(0.0, f64::max)
                / moment_scale;
            // Every 10th point for the O(n²) Gauss integral, where the closure along the
            // axis is a true closure: the rod stays between the planes of its clamps, so it
            // never crosses the closing rays.
            let between = nodes
                .iter()
                .all(|n| (-1e-9..=(1.0 - p.d) * rod.length_m + 1e-9).contains(&n.position.z));
            let gauss = (between && visited.len().is_multiple_of(10)).then(|| {
                let pts: Vec<_> = nodes.iter().map(|n| n.position).collect();
                writhe_gauss(&pts, &Vector3::z())
            });
            visited.push(Visited {
                branch,
                d: p.d,
                x: equilibrium::unknowns_of(&rod, nodes).expect("nodes"),
                q3_spread: spread,
                gauss_writhe: gauss.map(|g| (g, p.wr)).map(|(g, wr)| g - wr),
            });
        },
    )
    .expect("trace");
    Traced {
        set,
        report,
        visited,
    }
}

fn untwisted() -> &'static Traced {
    static T: OnceLock<Traced> = OnceLock::new();
    T.get_or_init(|| trace(0.0, 0.0))
}

fn one_turn() -> &'static Traced {
    static T: OnceLock<Traced> = OnceLock::new();
    T.get_or_init(|| trace(1.0, 0.0))
}

fn branch<'a>(t: &'a Traced, label: &str) -> (usize, &'a Branch) {
    t.set
        .branches
        .iter()
        .enumerate()
        .find(|(_, b)| b.label == label)
        .unwrap_or_else(|| panic!("no branch {label}: {:?}", labels(t)))
}

fn labels(t: &Traced) -> Vec<&str> {
    t.set.branches.iter().map(|b| b.label.as_str()).collect()
}

/// P (and U) of a branch at `d`, linearly interpolated on the first segment spanning it.
fn at_d(b: &Branch, d: f64) -> Option<(f64, f64, bool)> {
    b.points.windows(2).find_map(|w| {
        let (a, c) = (&w[0], &w[1]);
        ((a.d - d) * (c.d - d) <= 0.0 && a.d != c.d).then(|| {
            let s = (d - a.d) / (c.d - a.d);
            (
                a.p + s * (c.p - a.p),
                a.u + s * (c.u - a.u),
                a.stable() && c.stable(),
            )
        })
    })
}

#[test]
fn planar_mode_one_is_the_clamped_elastica_to_1e_6() {
    let t = untwisted();
    let (_, b) = branch(t, "1");
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for p in b.points.iter().filter(|p| (0.01..=0.95).contains(&p.d)) {
        worst = worst.max((p.p - analytic::elastica_tension_at(p.d)).abs());
        assert!(
            p.u_t.abs() < 1e-12 && p.tw.abs() < 1e-9,
            "planar, untwisted: {p:?}"
        );
        count += 1;
    }
    println!("mode 1 vs elastica: {count} points, max |ΔP| = {worst:.3e}");
    // RK4 in s with 400 steps: measured 4.5e-8.
    assert!(count > 50 && worst < 1e-6, "max |ΔP| {worst:e}");
    assert!(
        (t.report.onsets[0] + 1.0).abs() < 1e-8,
        "{:?}",
        t.report.onsets
    );
    let mode2 = -(4.493_409_457_909_064 / PI).powi(2);
    assert!(
        (t.report.onsets[1] - mode2).abs() < 1e-8,
        "{:?}",
        t.report.onsets
    );
}

#[test]
fn buckling_loads_and_onset_match_eq_14_and_eq_21() {
    let opts = ContinuationOptions {
        modes: 1,
        max_branches: 1,
        d_max: 0.03,
        ..ContinuationOptions::default()
    };
    let cases = [(0.5, 0.0), (1.0, 0.0), (1.5, 0.0), (0.0, 0.1)];
    for (twist, coupling) in cases {
        let rod = RodParams {
            coupling,
            ..RodParams::default()
        };
        let (set, report) = equilibrium::trace(&rod, twist, &opts).expect("trace");
        let exact = if coupling == 0.0 {
            analytic::critical_tension_twisted(C_OVER_A * twist)
        } else {
            analytic::critical_tension_chiral(coupling, C_OVER_A, 1)
        };
        let onset = report.onsets[0];
        // Extrapolate the buckled branch to d → 0+ by a least-squares line through its
        // points with 0 < d ≤ 0.03.
        let pts: Vec<(f64, f64)> = set.branches[0]
            .points
            .iter()
            .filter(|p| p.d > 1e-6 && p.d <= 0.03)
            .map(|p| (p.d, p.p))
            .collect();
        let n = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (sxx, sxy) = pts
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
        let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let intercept = (sy - slope * sx) / n;
        println!(
            "R = {twist}, k_c = {coupling}: eq. {} {exact:.8}, scan {onset:.8}, branch d→0+ \
             {intercept:.6} ({} points)",
            if coupling == 0.0 { 14 } else { 21 },
            pts.len()
        );
        assert!((onset - exact).abs() < 1e-6, "onset {onset} vs {exact}");
        // The line through a slightly curved P(d) misses by O(d_max²·P''): measured ≤ 3.6e-5
        // (R = 1.5).
        assert!(
            pts.len() >= 3 && (intercept - exact).abs() < 1e-4,
            "{intercept} vs {exact}"
        );
        if coupling != 0.0 {
            // The straight chiral rod carries the reaction torque T = −k_c (C/A) P.
            let t0 = set.branches[0].points[0].t;
            assert!((t0 + coupling * C_OVER_A * onset).abs() < 1e-9, "T {t0}");
        }
    }
}

#[test]
fn q3_is_a_first_integral_and_link_is_the_imposed_twist_on_every_branch() {
    let chiral = trace(0.0, 0.1);
    for (t, twist) in [(untwisted(), 0.0), (one_turn(), 1.0), (&chiral, 0.0)] {
        let mut worst_q3: f64 = 0.0;
        let mut worst_gauss: f64 = 0.0;
        // The Gauss integral is compared on the spatial branch "O" only: a planar branch
        // with a loop passes through itself (the R = 1 loop), where the closed curve's
        // writhe is undefined, and Fuller's continuation is blind to such passages.
        let (io, _) = branch(t, "O");
        for v in &t.visited {
            worst_q3 = worst_q3.max(v.q3_spread);
            if let Some(g) = v.gauss_writhe.filter(|_| v.branch == io) {
                worst_gauss = worst_gauss.max(g.abs());
            }
        }
        let worst_link = t
            .set
            .branches
            .iter()
            .flat_map(|b| b.points.iter())
            .map(|p| (p.tw + p.wr - twist).abs())
            .fold(0.0, f64::max);
        println!(
            "R = {twist}, branches {:?}: max q3 spread {worst_q3:.2e}, max |Tw + Wr − R| \
             {worst_link:.2e}, max |Wr_Gauss − Wr| {worst_gauss:.2e}",
            labels(t)
        );
        // q3 = QᵀM·e3 changes along s only by RK4's truncation error in Q: measured 6.2e-7
        // at the far end of branch O (d = 1.82, |P| = 12, the most curved shape traced) and
        // 3.8e-8 there with twice the steps (16×: RK4's h⁴); ≤ 3e-8 below d = 1.7.
        assert!(worst_q3 < 2e-6, "{worst_q3:e}");
        // Fuller's increments with trapezoidal quadrature over 400 nodes, summed over up to
        // ~600 points: measured ≤ 6.5e-5 (the chiral branch).
        assert!(worst_link < 1e-4, "{worst_link:e}");
        // The 400-segment Gauss integral differs from the continued writhe by O(h²).
        assert!(worst_gauss < 1e-3, "{worst_gauss:e}");
    }
    // With coupling the constant q3 is not zero at d = 0.5 (Fig. 11).
    let (_, o) = branch(&chiral, "O");
    let t_half = o
        .points
        .windows(2)
        .find_map(|w| {
            let s = (0.5 - w[0].d) / (w[1].d - w[0].d);
            (w[0].d <= 0.5 && 0.5 < w[1].d).then(|| w[0].t + s * (w[1].t - w[0].t))
        })
        .expect("the branch passes d = 0.5");
    println!("k_c = 0.1, d = 0.5: T = {t_half:.5}");
    assert!(t_half.abs() > 1e-2, "{t_half}");
}

#[test]
fn untwisted_planar_branch_loses_stability_out_of_plane_before_the_figure_eight() {
    let t = untwisted();
    let (i1, one) = branch(t, "1");
    let bifs: Vec<_> = t
        .set
        .special
        .iter()
        .filter(|s| s.branch == i1 && s.kind == SpecialKind::Bifurcation)
        .collect();
    assert_eq!(bifs.len(), 1, "{:?}", t.set.special);
    let b = bifs[0].point;
    println!(
        "R = 0: out-of-plane bifurcation on mode 1 at d = {:.6}, P = {:.6}",
        b.d, b.p
    );
    // Below the figure-eight (d = 1); the paper's Fig. 10 puts d = 0.5 slightly before it.
    assert!((0.5..0.7).contains(&b.d), "{}", b.d);
    for p in &one.points {
        if p.d > 0.0 && p.d < b.d - 1e-6 {
            assert!(p.stable(), "mode 1 stable before the bifurcation: {p:?}");
        }
        if p.d > b.d + 1e-6 && p.d < 0.99 {
            assert_eq!(
                p.unstable_modes, 1,
                "one unstable direction after it: {p:?}"
            );
        }
    }
    // The branch born there is spatial and stable, starts at the bifurcation and carries
    // twist and torsional energy.
    let (_, o) = branch(t, "O");
    assert!((o.points[0].d - b.d).abs() < 1e-9 && (o.points[0].p - b.p).abs() < 1e-9);
    assert!(o.points.iter().all(|p| p.stable()));
    assert!(o.points.iter().any(|p| p.u_t > 0.1));
    // Mode 2 is unstable from the start.
    let (_, two) = branch(t, "2");
    assert!(two.points.iter().skip(1).all(|p| !p.stable()));
}

#[test]
fn twisted_spatial_branch_joins_the_planar_loop_at_a_bifurcation() {
    let t = one_turn();
    let (io, o) = branch(t, "O");
    assert!(
        matches!(t.report.ends[io], BranchEnd::MetParent { .. }),
        "{:?}",
        t.report.ends
    );
    let bif = t
        .set
        .special
        .iter()
        .find(|s| s.branch == io && s.kind == SpecialKind::Bifurcation)
        .expect("bifurcation on O");
    let b = bif.point;
    println!(
        "R = 1: O meets the planar loop at d = {:.6}, P = {:.6}",
        b.d, b.p
    );
    assert!(
        o.points.iter().all(|p| p.stable()),
        "O is stable up to the junction"
    );
    // The spatial branch has become planar there: no twist is left, all is writhe.
    assert!(b.tw.abs() < 1e-3 && (b.wr - 1.0).abs() < 1e-3, "{b:?}");
    // The planar loop passes through the same point, unstable below it, stable above.
    let (_, planar) = branch(t, "1");
    let (p_at, _, _) = at_d(planar, b.d).expect("planar loop spans the junction");
    assert!((p_at - b.p).abs() < 1e-4, "{p_at} vs {}", b.p);
    for p in &planar.points {
        if p.d < b.d - 0.01 {
            assert!(
                !p.stable(),
                "planar loop unstable below the junction: {p:?}"
            );
        }
        if p.d > b.d + 0.01 && p.d < 1.5 {
            assert!(p.stable(), "planar loop stable above the junction: {p:?}");
        }
    }
}

/// The visited equilibrium of `branch` nearest to d = 1, solved again at exactly d = 1.
fn circle_at_d_one(
    t: &Traced,
    twist: f64,
    label: &str,
) -> (equilibrium::BranchPoint, Vec<ShapeNode>) {
    let (i, _) = branch(t, label);
    let near = t
        .visited
        .iter()
        .filter(|v| v.branch == i)
        .min_by(|a, b| (a.d - 1.0).abs().total_cmp(&(b.d - 1.0).abs()))
        .expect("points");
    equilibrium::solve_at(
        &RodParams::default(),
        twist,
        &ContinuationOptions::default(),
        &near.x,
        1.0,
    )
    .expect("equilibrium at d = 1")
}

#[test]
fn the_loop_is_a_circle_at_d_one() {
    let k = 2.0 * PI;
    for (t, twist, label, turns) in [(one_turn(), 1.0, "1", 0.0), (untwisted(), 0.0, "O", -1.0)] {
        let (p, nodes) = circle_at_d_one(t, twist, label);
        let bend: Vec<f64> = nodes.iter().map(|n| n.kappa.x.hypot(n.kappa.y)).collect();
        let spread = bend.iter().map(|b| (b - k).abs()).fold(0.0, f64::max) / k;
        let twist_spread = nodes
            .iter()
            .map(|n| (n.kappa.z - k * turns).abs())
            .fold(0.0, f64::max);
        println!(
            "R = {twist}, branch {label} at d = 1: P = {:.2e}, |κ_b| − 2π/L rel. {spread:.2e}, \
             Tw = {:.6}, U_b = {:.6}",
            p.p, p.tw, p.u_b
        );
        // A circle of length L: bending curvature 2π/L everywhere, no end force, U_b = ½.
        assert!(spread < 1e-6, "{spread:e}");
        assert!(p.p.abs() < 1e-6 && (p.u_b - 0.5).abs() < 1e-6, "{p:?}");
        // R = 1: the loop took all the twist (Tw = 0); R = 0: one turn of twist against one
        // of writhe (Tw = −1), the paper's "circular loop with one complete twist".
        assert!(twist_spread < 1e-6 && (p.tw - turns).abs() < 1e-6, "{p:?}");
    }
}

/// (d, P, U, Tw) after every step of `preset` with its loading changed.
fn run(preset: &str, d_end: f64, back: bool) -> Vec<(f64, f64, f64, f64)> {
    let mut scene = Scene::preset(preset).expect("preset");
    scene.loading.d_end = d_end;
    scene.loading.return_sweep = back;
    let mut sim = Simulation::new(&scene).expect("scene");
    let mut rows = Vec::new();
    while !sim.protocol_done() {
        sim.step().expect("step");
        let o = sim.observables();
        rows.push((o.d, o.end_tension, o.strain_energy, o.twist));
    }
    rows
}

/// P and U of the first row that passes `d` (linear between the two rows around it).
fn passing(rows: &[(f64, f64, f64, f64)], d: f64) -> (f64, f64) {
    rows.windows(2)
        .find_map(|w| {
            let (a, b) = (w[0], w[1]);
            (a.0 <= d && d < b.0).then(|| {
                let s = (d - a.0) / (b.0 - a.0);
                (a.1 + s * (b.1 - a.1), a.2 + s * (b.2 - a.2))
            })
        })
        .expect("the run passes d")
}

/// A preset, its branches, how far to sweep, and (branch, d) pairs to compare at.
type Case = (
    &'static str,
    &'static Traced,
    f64,
    &'static [(&'static str, f64)],
);

#[test]
fn quasi_static_runs_follow_the_stable_branches() {
    // Measured |ΔP| ≤ 3.3e-3 and |ΔU| ≤ 1.8e-3 (the dynamic box scheme's O(Δs²) error at
    // N = 100 is 2.2e-3 on the elastica); points where P varies steeply along d (the
    // O branch just after the bifurcation, |dP/dd| ≈ 6) lag by the rate and are left out.
    let cases: [Case; 3] = [
        (
            "fig4",
            untwisted(),
            0.55,
            &[("1", 0.2), ("1", 0.4), ("1", 0.5)],
        ),
        ("fig6", untwisted(), 1.35, &[("1", 0.3), ("O", 1.3)]),
        (
            "fig7",
            one_turn(),
            1.55,
            &[("O", 0.2), ("O", 0.4), ("1", 0.8), ("1", 1.1), ("1", 1.5)],
        ),
    ];
    for (preset, t, d_end, checks) in cases {
        let rows = run(preset, d_end, false);
        for &(label, d) in checks {
            let (_, b) = branch(t, label);
            let (p_eq, u_eq, stable) = at_d(b, d).expect("branch spans d");
            assert!(stable, "{preset} {label} at {d} is stable");
            let (p, u) = passing(&rows, d);
            println!(
                "{preset} d = {d}: dynamic P {p:.5} U {u:.5}, branch {label} P {p_eq:.5} U \
                 {u_eq:.5}"
            );
            assert!((p - p_eq).abs() < 5e-3, "{preset} P at {d}: {p} vs {p_eq}");
            assert!((u - u_eq).abs() < 5e-3, "{preset} U at {d}: {u} vs {u_eq}");
        }
    }
}

/// The d of the largest change of twist between two steps of a sweep: the delayed jump
/// between the planar (Tw = 0) and spatial forms.
fn jump(rows: &[(f64, f64, f64, f64)]) -> f64 {
    rows.windows(2)
        .max_by(|a, b| (a[1].3 - a[0].3).abs().total_cmp(&(b[1].3 - b[0].3).abs()))
        .map(|w| 0.5 * (w[0].0 + w[1].0))
        .expect("rows")
}

#[test]
fn fast_sweeps_jump_beyond_the_equilibrium_bifurcation() {
    let bif = |t: &Traced| {
        t.set
            .special
            .iter()
            .find(|s| s.kind == SpecialKind::Bifurcation)
            .expect("bifurcation")
            .point
            .d
    };
    // R = 0 at 5e-2 m/s on the way up: the planar form is kept past the bifurcation.
    let up = run("fig8a", 0.9, false);
    let d_up = jump(&up);
    let d_b0 = bif(untwisted());
    // R = 1 on the way down: the planar loop is kept below the junction.
    let rows = run("fig8b", 1.9, true);
    let top = rows
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.0.total_cmp(&b.1.0))
        .map_or(0, |(i, _)| i);
    let d_down = jump(&rows[top..]);
    let d_b1 = bif(one_turn());
    println!(
        "delayed jumps at 5e-2 m/s: R = 0 up at d = {d_up:.4} (bifurcation {d_b0:.4}); R = 1 \
         down at d = {d_down:.4} (bifurcation {d_b1:.4})"
    );
    assert!(d_up > d_b0 + 0.05, "{d_up} vs {d_b0}");
    assert!(d_down < d_b1 - 0.02, "{d_down} vs {d_b1}");
}

#[test]
fn anisotropic_rod_buckles_about_its_weak_axis_as_a_scaled_elastica() {
    // A1 = 1.2 A2: no rotational symmetry, so no phase condition; the first branch is the
    // elastica bending about a1's weak partner, P = (A2/A) P_elastica(d) with A the mean
    // reference stiffness, and the second load is the stiff axis's Euler load.
    let base = RodParams::default();
    let a = base.reference_bending_stiffness();
    let (a1, a2) = (1.2 * a / 1.1, a / 1.1);
    let rod = RodParams {
        bending_stiffness_1: a1.into(),
        bending_stiffness_2: a2.into(),
        ..base
    };
    let opts = ContinuationOptions {
        max_branches: 2,
        d_max: 0.9,
        ..ContinuationOptions::default()
    };
    let (set, report) = equilibrium::trace(&rod, 0.0, &opts).expect("trace");
    let aref = rod.reference_bending_stiffness();
    println!("anisotropic onsets {:?}", report.onsets);
    assert!(
        (report.onsets[0] + a2 / aref).abs() < 1e-8,
        "{:?}",
        report.onsets
    );
    assert!(
        (report.onsets[1] + a1 / aref).abs() < 1e-8,
        "{:?}",
        report.onsets
    );
    let first = &set.branches[0];
    let mut worst: f64 = 0.0;
    for p in first.points.iter().filter(|p| (0.01..=0.85).contains(&p.d)) {
        worst = worst.max((p.p - a2 / aref * analytic::elastica_tension_at(p.d)).abs());
    }
    println!("anisotropic weak-axis branch vs scaled elastica: {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
}
