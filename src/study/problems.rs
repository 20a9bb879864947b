//! The problems of the study, each run timed and measured against an exact answer or a much
//! finer run (the list in [`super`]): the planar elastica, the R = 1 onset, the released
//! clamped mode (dynamic, energy), the closure of a long sweep and the Fig. 7 protocol.

use super::record::{Record, StudyError};
use crate::analytic;
use crate::rod::DisturbanceKind;
use crate::scenario::Scene;
use crate::simulation::{SimError, Simulation};
use crate::solver::{DtMode, LinearSolver, SpaceOrder};
use nalgebra::Vector3;
use std::time::Instant;

const ELASTICA_KIND: &str = "max |P - P_elastica(d)| on d in [0.05 0.95] (normalized)";
const ONSET_KIND: &str = "|P(0+) - P_eq14| (normalized)";
pub(super) const ONSET_SELF_KIND: &str = "|P(0+; N) - P(0+; 2N)| (normalized)";
const DYNAMIC_KIND: &str = "|x_mid - x_mid_ref| at t = 0.4 s (m)";
const ENERGY_KIND: &str = "max |E - E0|/E0";
const CLOSURE_KIND: &str = "max closure error (|dR|/L + angle rad)";
const POPOUT_KIND: &str = "max |P - P_stable(d)| on d in [0.05 0.30] (normalized)";

/// Twist of the pop-out problem (turns): beyond the clamped rod's Greenhill limit.
pub(super) const POPOUT_TWIST: f64 = 3.0;
/// End shortening the pop-out problem runs to.
const POPOUT_D_END: f64 = 1.5;
/// The d range before the pop-out on which P is compared with the stable branch.
const POPOUT_D_RANGE: (f64, f64) = (0.05, 0.30);

/// Midspan deflection of the released clamped mode (m).
const MODE_AMPLITUDE_M: f64 = 0.02;
/// Time at which the dynamic runs are compared (s).
const DYNAMIC_T_S: f64 = 0.4;

/// The Table-1 scene with `twist` turns and `kind` disturbance swept to `d_end` on N
/// intervals with step `dt` (s), dissipation `rho` and `reuse` factors.
fn sweep_scene(
    twist: f64,
    kind: DisturbanceKind,
    d_end: f64,
    intervals: usize,
    dt: f64,
    rho: f64,
    reuse: bool,
) -> Scene {
    let mut scene = Scene::default();
    scene.numerics.dt_mode = crate::solver::DtMode::Fixed;
    scene.loading.twist_turns = twist;
    scene.loading.d_end = d_end;
    scene.disturbance.kind = kind;
    scene.rod.intervals = intervals;
    scene.numerics.dt_s = dt;
    scene.numerics.rho_inf = rho;
    scene.numerics.reuse_factors = reuse;
    scene
}

/// A record of `problem` for `scene`, its results not yet filled in.
pub(super) fn record(
    problem: &'static str,
    sweep: &str,
    scene: &Scene,
    error_kind: &'static str,
) -> Record {
    Record {
        problem,
        sweep: sweep.to_owned(),
        intervals: scene.rod.intervals,
        ds_m: scene.rod.ds(),
        dt_s: scene.numerics.dt_s,
        rho_inf: scene.numerics.rho_inf,
        reuse_factors: scene.numerics.reuse_factors,
        steps: 0,
        wall_s: 0.0,
        repeats: 1,
        error: f64::NAN,
        order: None,
        error_kind,
        note: String::new(),
        value: None,
    }
}

fn run_error<'a>(problem: &'static str, scene: &'a Scene) -> impl Fn(SimError) -> StudyError + 'a {
    move |source| StudyError::Run {
        problem,
        settings: format!(
            "N={} dt={} rho={} reuse={}",
            scene.rod.intervals,
            scene.numerics.dt_s,
            scene.numerics.rho_inf,
            scene.numerics.reuse_factors
        ),
        source: Box::new(source),
    }
}

/// (d, P) after every step, the steps taken and the wall time (s) of a sweep.
type TimedSweep = (Vec<(f64, f64)>, u64, f64);

/// Runs a scene's protocol to the end; returns (d, P) after every step, the steps taken
/// and the wall time (s).
fn timed_sweep(problem: &'static str, scene: &Scene) -> Result<TimedSweep, StudyError> {
    let started = Instant::now();
    let mut sim = Simulation::new(scene).map_err(run_error(problem, scene))?;
    let mut rows = Vec::with_capacity(scene.expected_steps() as usize + 64);
    while !sim.protocol_done() {
        sim.step().map_err(run_error(problem, scene))?;
        let o = sim.observables();
        rows.push((o.d, o.end_tension));
    }
    let wall = started.elapsed().as_secs_f64();
    Ok((rows, sim.steps(), wall))
}

/// The planar elastica run: max |P − P_elastica(d)| on d ∈ [0.05, 0.95].
pub(super) fn elastica(
    sweep: &str,
    intervals: usize,
    dt: f64,
    rho: f64,
    reuse: bool,
) -> Result<Record, StudyError> {
    let scene = sweep_scene(
        0.0,
        DisturbanceKind::Planar,
        0.96,
        intervals,
        dt,
        rho,
        reuse,
    );
    elastica_of(sweep, &scene)
}

/// Rate (m/s), Δt (s) and ρ∞ of the slow elastica sweep, run in hybrid steps: their
/// projection closes the rod exactly, where fixed steps' Baumgarte lag (6e-7 in the closure
/// at d = 0.05) put 1.9e-7 into P; what is left of the sweep's own start (6e-8 in P at
/// d ≈ 0.05, the same on every grid) leaves the grid's error alone down to N = 200
/// (docs/numerics.md §3.1).
pub const SLOW_SWEEP: (f64, f64, f64) = (2.5e-4, 4.0, 0.0);

/// The planar elastica at space order `order` on N intervals: the Table-1 sweep, or with
/// `slow` the [`SLOW_SWEEP`].
pub(super) fn elastica_at_order(
    sweep: &str,
    intervals: usize,
    order: SpaceOrder,
    slow: bool,
) -> Result<Record, StudyError> {
    let (rate, dt, rho) = if slow { SLOW_SWEEP } else { (5e-3, 0.1, 0.5) };
    let mut scene = sweep_scene(0.0, DisturbanceKind::Planar, 0.96, intervals, dt, rho, true);
    scene.loading.rate_m_per_s = rate;
    scene.numerics.space_order = order;
    if slow {
        scene.numerics.dt_mode = crate::solver::DtMode::Hybrid;
    }
    elastica_of(sweep, &scene)
}

/// Max |P − P_elastica(d)| on d ∈ [0.05, 0.95] of the sweep `scene`.
fn elastica_of(sweep: &str, scene: &Scene) -> Result<Record, StudyError> {
    let mut rec = record("elastica", sweep, scene, ELASTICA_KIND);
    let (rows, steps, wall) = timed_sweep("elastica", scene)?;
    let errors: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| (0.05..=0.95).contains(&r.0))
        .map(|r| (r.0, (r.1 - analytic::elastica_tension_at(r.0)).abs()))
        .collect();
    if errors.is_empty() {
        return Err(StudyError::NoData {
            problem: "elastica",
            settings: rec.settings(),
            reason: "no step reached d ∈ [0.05, 0.95]".into(),
        });
    }
    rec.steps = steps;
    rec.wall_s = wall;
    let (d_worst, worst) = errors
        .iter()
        .fold((f64::NAN, 0.0_f64), |a, &b| if b.1 > a.1 { b } else { a });
    rec.error = worst;
    rec.note = format!("largest at d = {d_worst:.3}");
    Ok(rec)
}

/// P at d → 0+ from a least-squares fit P = a + b d + c d² of the rows with d ∈ [d0, d1].
fn onset_fit(rows: &[(f64, f64)], d0: f64, d1: f64) -> Option<f64> {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = Vector3::<f64>::zeros();
    let mut count = 0;
    for r in rows.iter().filter(|r| (d0..=d1).contains(&r.0)) {
        let phi = Vector3::new(1.0, r.0, r.0 * r.0);
        m += phi * phi.transpose();
        rhs += phi * r.1;
        count += 1;
    }
    if count < 3 {
        return None;
    }
    m.lu().solve(&rhs).map(|c| c[0])
}

/// The R = 1 onset run: |P(0+) − P_eq14((C/A)·R)|.
pub(super) fn onset(
    sweep: &str,
    intervals: usize,
    dt: f64,
    reuse: bool,
) -> Result<Record, StudyError> {
    let twist = 1.0;
    let scene = sweep_scene(
        twist,
        DisturbanceKind::Spatial,
        0.2,
        intervals,
        dt,
        0.5,
        reuse,
    );
    let mut rec = record("onset", sweep, &scene, ONSET_KIND);
    let (rows, steps, wall) = timed_sweep("onset", &scene)?;
    let c_over_a =
        scene.rod.reference_torsional_stiffness() / scene.rod.reference_bending_stiffness();
    let expected = analytic::critical_tension_twisted(c_over_a * twist);
    let p0 = onset_fit(&rows, 0.05, 0.2).ok_or_else(|| StudyError::NoData {
        problem: "onset",
        settings: rec.settings(),
        reason: "too few steps on d ∈ [0.05, 0.2] for the fit".into(),
    })?;
    rec.steps = steps;
    rec.wall_s = wall;
    rec.error = (p0 - expected).abs();
    rec.value = Some(p0);
    rec.note = format!("P0 {p0:.6} vs eq14 {expected:.6}");
    Ok(rec)
}

/// The free-vibration scene ([`Scene::free_vibration`]) of the mode release, at space
/// order `order`.
fn vibration_scene(intervals: usize, dt: f64, rho: f64, order: SpaceOrder) -> Scene {
    let mut scene = Scene::free_vibration(MODE_AMPLITUDE_M, intervals, dt, rho);
    scene.numerics.space_order = order;
    scene
}

/// The rod released from rest in the first clamped–clamped mode.
fn mode_vibration(scene: &Scene) -> Result<Simulation, SimError> {
    Simulation::released_in_first_mode(scene, MODE_AMPLITUDE_M)
}

/// Total energy in the quadrature of the rows (J), [`crate::solver::RodSolver::scheme_energy`].
pub fn box_energy(sim: &Simulation) -> f64 {
    sim.solver().scheme_energy()
}

/// Midspan position (m) of the mode vibration at t = 0.4 s, the steps and the wall time.
pub(super) fn midspan(
    intervals: usize,
    dt: f64,
    rho: f64,
    order: SpaceOrder,
) -> Result<(Vector3<f64>, u64, f64), StudyError> {
    let scene = vibration_scene(intervals, dt, rho, order);
    let steps = (DYNAMIC_T_S / dt).round() as u64;
    let started = Instant::now();
    let mut sim = mode_vibration(&scene).map_err(run_error("dynamic", &scene))?;
    for _ in 0..steps {
        sim.step().map_err(run_error("dynamic", &scene))?;
    }
    let wall = started.elapsed().as_secs_f64();
    Ok((sim.centerline().positions[intervals / 2], steps, wall))
}

/// The midspan error of the mode vibration at space order `order` against `reference`.
pub(super) fn dynamic(
    sweep: &str,
    (intervals, dt, rho): (usize, f64, f64),
    order: SpaceOrder,
    reference: &Vector3<f64>,
    reference_note: &str,
) -> Result<Record, StudyError> {
    let scene = vibration_scene(intervals, dt, rho, order);
    let mut rec = record("dynamic", sweep, &scene, DYNAMIC_KIND);
    let (x, steps, wall) = midspan(intervals, dt, rho, order)?;
    rec.steps = steps;
    rec.wall_s = wall;
    rec.error = (x - reference).norm();
    rec.note = reference_note.to_owned();
    Ok(rec)
}

/// Energy drift of the ρ∞ = 1 mode vibration over `steps` steps of `dt` at space order
/// `order` (the box quadrature's energy in both orders).
pub(super) fn energy(
    sweep: &str,
    intervals: usize,
    dt: f64,
    steps: u64,
    order: SpaceOrder,
) -> Result<Record, StudyError> {
    let scene = vibration_scene(intervals, dt, 1.0, order);
    let mut rec = record("energy", sweep, &scene, ENERGY_KIND);
    let started = Instant::now();
    let mut sim = mode_vibration(&scene).map_err(run_error("energy", &scene))?;
    let e0 = box_energy(&sim);
    let (mut worst, mut early, mut late) = (0.0_f64, 0.0_f64, 0.0_f64);
    for i in 0..steps {
        sim.step().map_err(run_error("energy", &scene))?;
        let drift = (box_energy(&sim) - e0).abs() / e0;
        worst = worst.max(drift);
        if i >= steps / 2 {
            late = late.max(drift);
        } else {
            early = early.max(drift);
        }
    }
    rec.wall_s = started.elapsed().as_secs_f64();
    rec.steps = steps;
    rec.error = worst;
    rec.note = format!(
        "t_end {:.0} s; max in the first half {early:.3e}; in the second half {late:.3e}; E_end/E0 - 1 {:.3e}",
        steps as f64 * dt,
        box_energy(&sim) / e0 - 1.0
    );
    Ok(rec)
}

/// Closure error of the R = 1 sweep to d = 1.2 and back, then held, over `steps` steps,
/// at space order `order`.
pub(super) fn closure(
    sweep: &str,
    intervals: usize,
    steps: u64,
    order: SpaceOrder,
) -> Result<Record, StudyError> {
    let mut scene = sweep_scene(
        1.0,
        DisturbanceKind::Spatial,
        1.2,
        intervals,
        0.1,
        0.5,
        true,
    );
    scene.loading.return_sweep = true;
    scene.numerics.space_order = order;
    let mut rec = record("closure", sweep, &scene, CLOSURE_KIND);
    let started = Instant::now();
    let mut sim = Simulation::new(&scene).map_err(run_error("closure", &scene))?;
    let (mut worst, mut late) = (0.0_f64, 0.0_f64);
    for i in 0..steps {
        sim.step().map_err(run_error("closure", &scene))?;
        let c = sim.closure_error();
        worst = worst.max(c);
        if i >= steps / 2 {
            late = late.max(c);
        }
    }
    rec.wall_s = started.elapsed().as_secs_f64();
    rec.steps = steps;
    rec.error = worst;
    rec.note = format!(
        "sweep ends after {} steps; max in the second half {late:.3e}; final {:.3e}",
        scene.expected_steps(),
        sim.closure_error()
    );
    Ok(rec)
}

/// The solver settings of one Fig. 7 protocol run, cumulative from the solver as it was
/// before the speed work to the default.
#[derive(Clone, Copy, Debug)]
pub(super) struct Fig7Settings {
    /// The sweep name of the row.
    pub(super) sweep: &'static str,
    /// `numerics.reuse_factors`.
    pub(super) reuse: bool,
    /// `numerics.quadratic_predictor`.
    pub(super) quadratic: bool,
    /// `numerics.linear_solver`.
    pub(super) linear_solver: LinearSolver,
    /// `numerics.newton_tol`.
    pub(super) newton_tol: f64,
    /// `numerics.dt_mode`.
    pub(super) dt_mode: DtMode,
}

/// The Fig. 7 rows, each adding one change to the one before: fresh Jacobians and the
/// banded LU; kept factors (chord iterations); the quadratic predictor; the block LU (all
/// at the default Newton tolerance 1e-10); then the block LU at a 100× looser tolerance,
/// the cost of the last digits; then the default block LU with hybrid steps (the same run
/// where no step fails) and with adaptive steps (docs/numerics.md §11).
pub(super) const FIG7_SETTINGS: [Fig7Settings; 7] = [
    Fig7Settings {
        sweep: "fresh",
        reuse: false,
        quadratic: false,
        linear_solver: LinearSolver::Banded,
        newton_tol: 1e-10,
        dt_mode: DtMode::Fixed,
    },
    Fig7Settings {
        sweep: "reuse",
        reuse: true,
        quadratic: false,
        linear_solver: LinearSolver::Banded,
        newton_tol: 1e-10,
        dt_mode: DtMode::Fixed,
    },
    Fig7Settings {
        sweep: "predictor",
        reuse: true,
        quadratic: true,
        linear_solver: LinearSolver::Banded,
        newton_tol: 1e-10,
        dt_mode: DtMode::Fixed,
    },
    Fig7Settings {
        sweep: "block",
        reuse: true,
        quadratic: true,
        linear_solver: LinearSolver::Block,
        newton_tol: 1e-10,
        dt_mode: DtMode::Fixed,
    },
    Fig7Settings {
        sweep: "tol=1e-8",
        reuse: true,
        quadratic: true,
        linear_solver: LinearSolver::Block,
        newton_tol: 1e-8,
        dt_mode: DtMode::Fixed,
    },
    Fig7Settings {
        sweep: "hybrid",
        reuse: true,
        quadratic: true,
        linear_solver: LinearSolver::Block,
        newton_tol: 1e-10,
        dt_mode: DtMode::Hybrid,
    },
    Fig7Settings {
        sweep: "adaptive",
        reuse: true,
        quadratic: true,
        linear_solver: LinearSolver::Block,
        newton_tol: 1e-10,
        dt_mode: DtMode::Adaptive,
    },
];

/// The Fig. 7 protocol (preset `fig7`, d up to 1.9 and back); error = max closure error.
pub(super) fn fig7(settings: Fig7Settings) -> Result<Record, StudyError> {
    let mut scene = Scene::preset("fig7")?;
    scene.numerics.dt_mode = settings.dt_mode;
    scene.loading.d_end = 1.9;
    scene.loading.return_sweep = true;
    scene.numerics.reuse_factors = settings.reuse;
    scene.numerics.quadratic_predictor = settings.quadratic;
    scene.numerics.linear_solver = settings.linear_solver;
    scene.numerics.newton_tol = settings.newton_tol;
    let mut rec = record("fig7", settings.sweep, &scene, CLOSURE_KIND);
    let started = Instant::now();
    let mut sim = Simulation::new(&scene).map_err(run_error("fig7", &scene))?;
    let mut worst = 0.0_f64;
    while !sim.protocol_done() {
        sim.step().map_err(run_error("fig7", &scene))?;
        worst = worst.max(sim.closure_error());
    }
    rec.wall_s = started.elapsed().as_secs_f64();
    rec.steps = sim.steps();
    rec.error = worst;
    let stats = sim.solver().stats();
    rec.note = format!(
        "P_end {:.9}; {} steps; newton_tol {:e}; predictor {}; {} LU; {:.2} iterations/step; {} factorizations; {} rejected, {} rescued",
        sim.observables().end_tension,
        settings.dt_mode.name(),
        settings.newton_tol,
        if settings.quadratic {
            "quadratic"
        } else {
            "linear"
        },
        settings.linear_solver.name(),
        stats.iterations as f64 / rec.steps.max(1) as f64,
        stats.factorizations,
        sim.rejected_steps(),
        sim.rescued_steps()
    );
    Ok(rec)
}

/// The stable equilibrium branches of the Table-1 rod with `twist_turns` turns (the reduced
/// trace), the reference of the pop-out problem.
///
/// # Errors
/// When the continuation cannot start.
pub(super) fn stable_branches(twist_turns: f64) -> Result<Vec<Vec<(f64, f64)>>, StudyError> {
    let rod = crate::rod::RodParams::default();
    let opts = crate::equilibrium::ContinuationOptions::reduced();
    let (set, _) = crate::equilibrium::trace(&rod, twist_turns, &opts).map_err(|source| {
        StudyError::Equilibria {
            twist_turns,
            source,
        }
    })?;
    // Runs of consecutive stable points, each a piece of a branch (d, P).
    let mut pieces = Vec::new();
    for branch in &set.branches {
        let mut piece: Vec<(f64, f64)> = Vec::new();
        for point in &branch.points {
            if point.stable() {
                piece.push((point.d, point.p));
            } else if !piece.is_empty() {
                pieces.push(std::mem::take(&mut piece));
            }
        }
        if piece.len() > 1 {
            pieces.push(piece);
        }
    }
    Ok(pieces)
}

/// Distance in P from (d, p) to the nearest stable piece that spans d (linear between its
/// points); `None` where no stable piece spans d.
fn distance_to_stable(pieces: &[Vec<(f64, f64)>], d: f64, p: f64) -> Option<f64> {
    pieces
        .iter()
        .flat_map(|piece| piece.windows(2))
        .filter(|w| (w[0].0 - d) * (w[1].0 - d) <= 0.0 && w[0].0 != w[1].0)
        .map(|w| {
            let f = (d - w[0].0) / (w[1].0 - w[0].0);
            (p - (w[0].1 + f * (w[1].1 - w[0].1))).abs()
        })
        .min_by(f64::total_cmp)
}

/// The R = 3 pop-out (the Table-1 scene at 5e-3 m/s to d = 1.5) in step mode `mode`: the
/// steps, the wall time, and the largest distance of P from the stable equilibria on
/// d ∈ [0.05, 0.30] before the pop-out. A run that fails is recorded with what it computed
/// up to its failure, and the failure in its note.
pub(super) fn popout(mode: DtMode, pieces: &[Vec<(f64, f64)>]) -> Result<Record, StudyError> {
    let mut scene = Scene::default();
    scene.loading.twist_turns = POPOUT_TWIST;
    scene.loading.d_end = POPOUT_D_END;
    scene.numerics.dt_mode = mode;
    let mut rec = record("popout", mode.name(), &scene, POPOUT_KIND);
    let started = Instant::now();
    let mut sim = Simulation::new(&scene).map_err(run_error("popout", &scene))?;
    let mut rows = Vec::with_capacity(scene.expected_steps() as usize + 8);
    let mut failure = None;
    while !sim.protocol_done() {
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        let o = sim.observables();
        rows.push((o.d, o.end_tension));
    }
    rec.wall_s = started.elapsed().as_secs_f64();
    rec.steps = sim.steps();
    let (lo, hi) = POPOUT_D_RANGE;
    rec.error = rows
        .iter()
        .filter(|(d, _)| (lo..=hi).contains(d))
        .filter_map(|&(d, p)| distance_to_stable(pieces, d, p))
        .fold(f64::NAN, f64::max);
    let d_reached = sim.end_shortening();
    let outcome = match failure {
        None => format!("reached d = {d_reached:.3}"),
        Some(e) => format!("FAILED at d = {d_reached:.3}: {e}"),
    };
    rec.note = format!(
        "{outcome}; P_end {:.6}; Tw {:.3}; {} rescued, {} rejected; max closure {:.1e}",
        sim.observables().end_tension,
        sim.observables().twist,
        sim.rescued_steps(),
        sim.rejected_steps(),
        sim.closure_error()
    );
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pop-out in hybrid steps reaches d = 1.5, and before the pop-out it follows the
    /// stable equilibria; fixed steps fail at the pop-out and say so in the record.
    #[test]
    fn the_popout_rows_measure_against_the_stable_equilibria() {
        let pieces = stable_branches(POPOUT_TWIST).expect("branches");
        assert!(!pieces.is_empty());
        let hybrid = popout(DtMode::Hybrid, &pieces).expect("record");
        let fixed = popout(DtMode::Fixed, &pieces).expect("record");
        for rec in [&hybrid, &fixed] {
            println!(
                "{}: {} steps, {:.2} s, error {:.3e}; {}",
                rec.sweep, rec.steps, rec.wall_s, rec.error, rec.note
            );
        }
        assert!(
            hybrid.note.starts_with("reached d = 1.500"),
            "{}",
            hybrid.note
        );
        assert!(
            fixed.note.starts_with("FAILED at d = 0.3"),
            "{}",
            fixed.note
        );
        // Before the pop-out both follow the stable branch alike: the distance (measured
        // 8.0e-3, growing from 4e-4 at d = 0.1 to 8e-3 at d = 0.3) is the N = 100 grid's,
        // not the steps'.
        assert!(hybrid.error < 1e-2, "{}", hybrid.error);
        assert!((hybrid.error - fixed.error).abs() < 1e-4);
    }
}
