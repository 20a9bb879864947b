//! The equilibrium continuation against the analytic checks (clamped elastica,
//! eq. 14 and eq. 21 buckling loads, the circular loop at d = 1), its own invariants (q3 a
//! first integral, Tw + Wr = R), the bifurcations the paper describes, and the dynamic
//! solver's quasi-static and fast sweeps.

use hockle_core::analytic;
use hockle_core::equilibrium::{
    self, Branch, BranchEnd, BranchSet, ContinuationOptions, ShapeNode, SpecialKind, TraceReport,
};
use hockle_core::observe::writhe_gauss;
use hockle_core::rod::RodParams;
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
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

/// Jacobi's elliptic functions (sn, cn, dn)(u | m) by the arithmetic–geometric mean
/// (Abramowitz & Stegun 16.4): descending Landen transformations to the amplitude.
fn jacobi_sn_cn_dn(u: f64, m: f64) -> (f64, f64, f64) {
    let (mut a, mut c) = (vec![1.0_f64], vec![m.sqrt()]);
    let mut b = (1.0 - m).sqrt();
    while c[c.len() - 1].abs() > 1e-16 && a.len() < 40 {
        let an = a[a.len() - 1];
        a.push(0.5 * (an + b));
        c.push(0.5 * (an - b));
        b = (an * b).sqrt();
    }
    let n = a.len() - 1;
    let mut phi = 2f64.powi(n as i32) * a[n] * u;
    for j in (1..=n).rev() {
        phi = 0.5 * (phi + (c[j] / a[j] * phi.sin()).asin());
    }
    let sn = phi.sin();
    (sn, phi.cos(), (1.0 - m * sn * sn).sqrt())
}

/// The out-of-plane Jacobi fields of the clamped elastica (mode 1, R = 0) of modulus `k`,
/// integrated independently of the solver: the base state in closed form (L = A = 1, load
/// λ² with λ = 4K(k); tangent angle ψ with sin(ψ/2) = k sn(λs), ψ' = 2kλ cn(λs),
/// x(s) = (2k/λ)(1 − cn(λs)); z(s) = ∫cos ψ as a quadrature), and the linearization of
/// eq. 6–7 and the constitutive law restricted to out-of-plane variations — the
/// displacement δy normal to the plane, the body rotations θ1 (about a1, in the plane) and
/// θ3 (twist):
///
/// δy' = −θ1, θ1' = δq1 − κθ3, θ3' = δq3/C + κθ1,
/// δq1 = κθ3 + δMx cos ψ − δMz sin ψ, δq3 = −κθ1 + δMx sin ψ + δMz cos ψ,
/// δMx = δM0x + λ²δy + δFy z, δMz = δM0z − δFy x,
///
/// driven by the three out-of-plane clamp unknowns (δM0x, δM0z, δFy) from zero at s = 0.
/// Classical RK4 with `steps` steps. Returns the end values, rows (δy, θ1, θ3) × columns
/// (δM0x, δM0z, δFy), and z(L).
fn out_of_plane_end(k: f64, c_over_a: f64, steps: usize) -> ([[f64; 3]; 3], f64) {
    let m = k * k;
    let lam = 4.0 * analytic::elliptic_k(m);
    let rhs = |s: f64, y: &[f64; 10]| {
        let (sn, cn, dn) = jacobi_sn_cn_dn(lam * s, m);
        let (sp, cp) = (2.0 * k * sn * dn, 1.0 - 2.0 * m * sn * sn);
        let (kap, x, z) = (2.0 * k * lam * cn, 2.0 * k / lam * (1.0 - cn), y[0]);
        let mut dy = [0.0; 10];
        dy[0] = cp;
        for col in 0..3 {
            let o = 1 + 3 * col;
            let (dyy, t1, t3) = (y[o], y[o + 1], y[o + 2]);
            let u = [
                f64::from(col == 0),
                f64::from(col == 1),
                f64::from(col == 2),
            ];
            let dmx = u[0] + lam * lam * dyy + u[2] * z;
            let dmz = u[1] - u[2] * x;
            let dq1 = kap * t3 + dmx * cp - dmz * sp;
            let dq3 = -kap * t1 + dmx * sp + dmz * cp;
            dy[o] = -t1;
            dy[o + 1] = dq1 - kap * t3;
            dy[o + 2] = dq3 / c_over_a + kap * t1;
        }
        dy
    };
    let h = 1.0 / steps as f64;
    let axpy = |y: &[f64; 10], k: &[f64; 10], f: f64| std::array::from_fn(|i| y[i] + f * k[i]);
    let mut y = [0.0; 10];
    for i in 0..steps {
        let s = i as f64 * h;
        let k1 = rhs(s, &y);
        let k2 = rhs(s + 0.5 * h, &axpy(&y, &k1, 0.5 * h));
        let k3 = rhs(s + 0.5 * h, &axpy(&y, &k2, 0.5 * h));
        let k4 = rhs(s + h, &axpy(&y, &k3, h));
        for j in 0..10 {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    (
        std::array::from_fn(|r| std::array::from_fn(|c| y[1 + 3 * c + r])),
        y[0],
    )
}

/// The R = 0 out-of-plane bifurcation of the elastica from its linearized problem: the
/// modulus where a Jacobi field other than the rotation meets the clamp. The rotation is the
/// δM0x column (δM0 = e3 × M0 with M0 along the plane's normal), which vanishes at s = L for
/// every k; so does the θ1 row (D(L) is singular from the left as well, for every k), so
/// the condition is that the (δy, θ3) × (δM0z, δFy) block be singular, found by bisection
/// in k. Returns (k, the end matrix there, z(L)).
fn out_of_plane_bifurcation(c_over_a: f64, steps: usize) -> (f64, [[f64; 3]; 3], f64) {
    let g = |k: f64| {
        let (e, _) = out_of_plane_end(k, c_over_a, steps);
        e[0][1] * e[2][2] - e[0][2] * e[2][1]
    };
    let (mut lo, mut hi) = (0.6, 0.8);
    let g_lo = g(lo);
    assert!(
        g_lo * g(hi) < 0.0,
        "one bifurcation between k = 0.6 and 0.8"
    );
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == g_lo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (e, z) = out_of_plane_end(lo, c_over_a, steps);
    (lo, e, z)
}

#[test]
fn r0_bifurcation_matches_the_linearized_out_of_plane_problem_of_the_elastica() {
    let rod = RodParams::default();
    let c_over_a = rod.reference_torsional_stiffness() / rod.reference_bending_stiffness();
    let (k, end, z_end) = out_of_plane_bifurcation(c_over_a, 2000);
    let (k_fine, _, _) = out_of_plane_bifurcation(c_over_a, 4000);
    let (d_ref, p_ref) = analytic::elastica_point(k);
    // The independent computation checks itself: its base state closes on the clamp
    // (z(L) = 1 − d of the analytic elastica), the rotation is a Jacobi field meeting the
    // clamp, the field found meets all three end conditions (rank 1), and RK4 has converged.
    assert!(
        (z_end - (1.0 - d_ref)).abs() < 1e-12,
        "{z_end} vs {}",
        1.0 - d_ref
    );
    assert!(end.iter().all(|r| r[0].abs() < 1e-10), "rotation: {end:?}");
    assert!(
        end[1][1].abs() < 1e-10 && end[1][2].abs() < 1e-10,
        "θ1 row: {end:?}"
    );
    assert!(end[0][1].abs() > 0.1, "a non-trivial block: {end:?}");
    let d_fine = analytic::elastica_point(k_fine).0;
    assert!((d_fine - d_ref).abs() < 1e-11, "{d_fine} vs {d_ref}");
    // The solver's bifurcation on mode 1: full trace (400 RK4 steps) and one at 200 steps,
    // whose error falls like h⁴ (measured 4.4e-8 → 2.4e-9 in d).
    let t = untwisted();
    let (i1, _) = branch(t, "1");
    let bif = |set: &BranchSet, i: usize| {
        let b: Vec<_> = set
            .special
            .iter()
            .filter(|s| s.branch == i && s.kind == SpecialKind::Bifurcation)
            .collect();
        assert_eq!(b.len(), 1, "{:?}", set.special);
        b[0].point
    };
    let b = bif(&t.set, i1);
    let coarse_opts = ContinuationOptions {
        steps: 200,
        modes: 1,
        max_branches: 1,
        d_max: 0.8,
        ..ContinuationOptions::default()
    };
    let (coarse_set, _) = equilibrium::trace(&rod, 0.0, &coarse_opts).expect("trace");
    let coarse = bif(&coarse_set, 0);
    println!(
        "R = 0 bifurcation: solver d = {:.10}, P = {:.10} (200 steps: d = {:.10}); linearized \
         out-of-plane problem d = {d_ref:.10}, P = {p_ref:.10}; differences {:.1e}, {:.1e}",
        b.d,
        b.p,
        coarse.d,
        b.d - d_ref,
        b.p - p_ref
    );
    assert!((b.d - d_ref).abs() < 1e-6, "{} vs {d_ref}", b.d);
    assert!((b.p - p_ref).abs() < 1e-6, "{} vs {p_ref}", b.p);
    assert!(
        (coarse.d - d_ref).abs() > 8.0 * (b.d - d_ref).abs(),
        "fourth order in the RK4 step: {} → {}",
        coarse.d - d_ref,
        b.d - d_ref
    );
}
