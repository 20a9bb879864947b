//! `hockle bench`: a work–precision study of the solver (issue 5, item 1).
//!
//! Every run is timed with [`std::time::Instant`] (set-up and stepping; the error is
//! evaluated after the clock stops; in full mode the least of 3 identical runs, 2 for the
//! Fig. 7 protocols, 1 for the 10⁵-step runs) and compared with an exact answer or a much finer run:
//!
//! - **elastica** — the planar elastica (R = 0, planar disturbance, quasi-static 5e-3 m/s):
//!   max |P − P_elastica(d)| over d ∈ [0.05, 0.95] against [`analytic::elastica_tension_at`];
//!   swept in Δs (N = 25…200), Δt and ρ∞ ∈ {0, 0.5, 1}.
//! - **onset** — the R = 1 buckling load: P at d → 0+ from a quadratic fit of the settled
//!   branch on d ∈ [0.05, 0.2] against eq. 14, [`analytic::critical_tension_twisted`] with
//!   T = (C/A)·R; swept in Δs. The rows `ds-self` give |P(0+; N) − P(0+; 2N)|, the
//!   discretization error alone (the distance from eq. 14 levels off at the bias of the
//!   extrapolation from a dynamic sweep).
//! - **dynamic** — the free vibration released from the first clamped–clamped mode
//!   (midspan deflection 2 cm, no fluid, axially free clamp): the midspan position at
//!   t = 0.4 s against a much finer run (Δt/64 at the same N for the Δt sweeps, at each
//!   ρ∞ ∈ {0, 0.5, 1}; 4 × the finest N at the same Δt for the Δs sweep), in m.
//! - **energy** — long-run invariant: max |E − E₀|/E₀ of the same free vibration at ρ∞ = 1
//!   (box-quadrature energy, the one the scheme conserves) over 10⁵ steps (10⁴ with
//!   `--quick`), and over the same simulated time at 2 Δt, for the order.
//! - **closure** — long-run invariant: the max closure error (|ΔR|/L + rotation angle, rad)
//!   of an R = 1 sweep to d = 1.2 and back, then held, over 10⁵ steps (10⁴ with `--quick`).
//! - **reuse** — the Table-1 configurations (Δt = 0.1 s, Δs = 0.01 m) of the elastica and
//!   the onset, and (full mode only) the whole Fig. 7 protocol (preset `fig7`, d up to 1.9
//!   and back, ≈ 7 600 steps), each with `numerics.reuse_factors = false` and `true`: the
//!   speed of the kept LU factors as a ratio of wall times measured in the same run. The
//!   Fig. 7 protocol is run four times, each adding one step of the speed work: `fresh`
//!   (fresh Jacobians, banded LU, linear predictor), `reuse` (kept factors), `predictor`
//!   (the quadratic predictor), `block` (the block LU: today's default), once more
//!   with a 100× looser Newton tolerance (`tol=1e-8`), and with the default block LU in the
//!   other step modes: `hybrid` (the same run as `block` where no step fails) and
//!   `adaptive` (error-controlled steps, exact closure; docs/numerics.md §11).
//!
//! The observed order between successive refinements of one sweep is
//! ln(e₁/e₂)/ln(h₁/h₂), h the refined step (Δs or Δt). The results go to a table on
//! stdout, `DIR/work_precision.csv` and one log–log PNG of error vs wall time per problem,
//! `DIR/work_precision_<problem>.png`.

use crate::analytic;
use crate::figure::plot::{SERIES_COLORS, register_font};
use crate::observe;
use crate::progress::Progress;
use crate::rod::DisturbanceKind;
use crate::scenario::{Scene, SceneError};
use crate::simulation::{SimError, Simulation};
use crate::solver::{DtMode, LinearSolver, Numerics};
use anyhow::Context;
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What went wrong in the study.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A run could not be set up or failed to step.
    #[error("{problem} run ({settings}): {source}")]
    Run {
        /// Problem name.
        problem: &'static str,
        /// Human-readable settings of the run.
        settings: String,
        /// The simulation's error.
        #[source]
        source: SimError,
    },
    /// A preset could not be loaded.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A run produced no samples to measure its error on.
    #[error("{problem} run ({settings}): {reason}")]
    NoData {
        /// Problem name.
        problem: &'static str,
        /// Human-readable settings of the run.
        settings: String,
        /// What was missing.
        reason: String,
    },
    /// A plot could not be drawn.
    #[error("cannot draw {path}: {reason}")]
    Plot {
        /// The PNG file.
        path: String,
        /// The plotting backend's message.
        reason: String,
    },
}

/// Options of a study.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// The short study for CI (under a minute): fewer refinements, 10⁴-step long runs, no
    /// Fig. 7 protocol.
    pub quick: bool,
    /// Output directory (created if missing).
    pub out: PathBuf,
    /// No progress bar on stderr.
    pub quiet: bool,
}

/// One timed run of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Problem: `elastica`, `onset`, `dynamic`, `energy`, `closure` or `fig7`.
    pub problem: &'static str,
    /// What is varied in the group of runs this belongs to (orders are taken within it),
    /// e.g. `ds`, `dt rho=0.5`, `rho`, `reuse`.
    pub sweep: String,
    /// Grid intervals N (Δs = L/N).
    pub intervals: usize,
    /// Grid step Δs (m).
    pub ds_m: f64,
    /// Time step Δt (s).
    pub dt_s: f64,
    /// Generalized-α spectral radius ρ∞.
    pub rho_inf: f64,
    /// Whether the LU factors were kept (`numerics.reuse_factors`).
    pub reuse_factors: bool,
    /// Time steps taken.
    pub steps: u64,
    /// Wall time of set-up and stepping (s): the least over `repeats` identical runs.
    pub wall_s: f64,
    /// How many times the run was repeated for its wall time.
    pub repeats: u32,
    /// The error measure of the problem (see [`Record::error_kind`]).
    pub error: f64,
    /// Observed order against the previous run of the same sweep, if it is a refinement.
    pub order: Option<f64>,
    /// What `error` measures, with its unit.
    pub error_kind: &'static str,
    /// Extra information (no commas), e.g. the late-run maximum of a long run.
    pub note: String,
    /// The measured quantity, where the error is its distance from an exact value (the
    /// onset load P(0+)), for self-convergence.
    pub value: Option<f64>,
}

impl Record {
    /// The settings in words, for the table and error messages.
    pub fn settings(&self) -> String {
        format!(
            "N={} dt={} rho={} reuse={}",
            self.intervals, self.dt_s, self.rho_inf, self.reuse_factors
        )
    }
}

/// The header of `work_precision.csv`.
pub const CSV_HEADER: &str = "problem,sweep,intervals,ds_m,dt_s,rho_inf,reuse_factors,steps,wall_s,repeats,us_per_step,error,order,error_kind,note";

const ELASTICA_KIND: &str = "max |P - P_elastica(d)| on d in [0.05 0.95] (normalized)";
const ONSET_KIND: &str = "|P(0+) - P_eq14| (normalized)";
const ONSET_SELF_KIND: &str = "|P(0+; N) - P(0+; 2N)| (normalized)";
const DYNAMIC_KIND: &str = "|x_mid - x_mid_ref| at t = 0.4 s (m)";
const ENERGY_KIND: &str = "max |E - E0|/E0";
const CLOSURE_KIND: &str = "max closure error (|dR|/L + angle rad)";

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

fn record(problem: &'static str, sweep: &str, scene: &Scene, error_kind: &'static str) -> Record {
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

fn run_error<'a>(problem: &'static str, scene: &'a Scene) -> impl Fn(SimError) -> BenchError + 'a {
    move |source| BenchError::Run {
        problem,
        settings: format!(
            "N={} dt={} rho={} reuse={}",
            scene.rod.intervals,
            scene.numerics.dt_s,
            scene.numerics.rho_inf,
            scene.numerics.reuse_factors
        ),
        source,
    }
}

/// (d, P) after every step, the steps taken and the wall time (s) of a sweep.
type TimedSweep = (Vec<(f64, f64)>, u64, f64);

/// Runs a scene's protocol to the end; returns (d, P) after every step, the steps taken
/// and the wall time (s).
fn timed_sweep(problem: &'static str, scene: &Scene) -> Result<TimedSweep, BenchError> {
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
fn elastica(
    sweep: &str,
    intervals: usize,
    dt: f64,
    rho: f64,
    reuse: bool,
) -> Result<Record, BenchError> {
    let scene = sweep_scene(
        0.0,
        DisturbanceKind::Planar,
        0.96,
        intervals,
        dt,
        rho,
        reuse,
    );
    let mut rec = record("elastica", sweep, &scene, ELASTICA_KIND);
    let (rows, steps, wall) = timed_sweep("elastica", &scene)?;
    let errors: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| (0.05..=0.95).contains(&r.0))
        .map(|r| (r.0, (r.1 - analytic::elastica_tension_at(r.0)).abs()))
        .collect();
    if errors.is_empty() {
        return Err(BenchError::NoData {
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
fn onset(sweep: &str, intervals: usize, dt: f64, reuse: bool) -> Result<Record, BenchError> {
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
    let p0 = onset_fit(&rows, 0.05, 0.2).ok_or_else(|| BenchError::NoData {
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

/// The free-vibration scene ([`Scene::free_vibration`]) of the mode release.
fn vibration_scene(intervals: usize, dt: f64, rho: f64) -> Scene {
    Scene::free_vibration(MODE_AMPLITUDE_M, intervals, dt, rho)
}

/// The rod released from rest in the first clamped–clamped mode.
fn mode_vibration(scene: &Scene) -> Result<Simulation, SimError> {
    Simulation::released_in_first_mode(scene, MODE_AMPLITUDE_M)
}

/// Total energy in the box scheme's own quadrature (J), [`observe::box_energy`].
pub fn box_energy(sim: &Simulation) -> f64 {
    let s = sim.solver();
    observe::box_energy(s.state(), s.constitutive(), s.ds())
}

/// Midspan position (m) of the mode vibration at t = 0.4 s, the steps and the wall time.
fn midspan(intervals: usize, dt: f64, rho: f64) -> Result<(Vector3<f64>, u64, f64), BenchError> {
    let scene = vibration_scene(intervals, dt, rho);
    let steps = (DYNAMIC_T_S / dt).round() as u64;
    let started = Instant::now();
    let mut sim = mode_vibration(&scene).map_err(run_error("dynamic", &scene))?;
    for _ in 0..steps {
        sim.step().map_err(run_error("dynamic", &scene))?;
    }
    let wall = started.elapsed().as_secs_f64();
    Ok((sim.centerline().positions[intervals / 2], steps, wall))
}

fn dynamic(
    sweep: &str,
    intervals: usize,
    dt: f64,
    rho: f64,
    reference: &Vector3<f64>,
    reference_note: &str,
) -> Result<Record, BenchError> {
    let scene = vibration_scene(intervals, dt, rho);
    let mut rec = record("dynamic", sweep, &scene, DYNAMIC_KIND);
    let (x, steps, wall) = midspan(intervals, dt, rho)?;
    rec.steps = steps;
    rec.wall_s = wall;
    rec.error = (x - reference).norm();
    rec.note = reference_note.to_owned();
    Ok(rec)
}

/// Energy drift of the ρ∞ = 1 mode vibration over `steps` steps of `dt`.
fn energy(sweep: &str, intervals: usize, dt: f64, steps: u64) -> Result<Record, BenchError> {
    let scene = vibration_scene(intervals, dt, 1.0);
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

/// Closure error of the R = 1 sweep to d = 1.2 and back, then held, over `steps` steps.
fn closure(sweep: &str, intervals: usize, steps: u64) -> Result<Record, BenchError> {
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
/// before the speed work to today's default.
#[derive(Clone, Copy, Debug)]
struct Fig7Settings {
    /// The sweep name of the row.
    sweep: &'static str,
    /// `numerics.reuse_factors`.
    reuse: bool,
    /// `numerics.quadratic_predictor`.
    quadratic: bool,
    /// `numerics.linear_solver`.
    linear_solver: LinearSolver,
    /// `numerics.newton_tol`.
    newton_tol: f64,
    /// `numerics.dt_mode`.
    dt_mode: DtMode,
}

/// The Fig. 7 rows, each adding one change to the one before: fresh Jacobians and the
/// banded LU; kept factors (chord iterations); the quadratic predictor; the block LU (all
/// at the default Newton tolerance 1e-10); then the block LU at a 100× looser tolerance,
/// the cost of the last digits; then the default block LU with hybrid steps (the same run
/// where no step fails) and with adaptive steps (docs/numerics.md §11).
const FIG7_SETTINGS: [Fig7Settings; 7] = [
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
fn fig7(settings: Fig7Settings) -> Result<Record, BenchError> {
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

/// One line with the Fig. 7 protocol's wall time after each step of the speed work and the
/// ratio of the first to the last, if those rows were run.
pub fn fig7_summary(records: &[Record]) -> Option<String> {
    let rows: Vec<&Record> = FIG7_SETTINGS
        .iter()
        .filter(|s| s.newton_tol == Numerics::default().newton_tol && s.dt_mode == DtMode::Fixed)
        .filter_map(|s| {
            records
                .iter()
                .find(|r| r.problem == "fig7" && r.sweep == s.sweep)
        })
        .collect();
    let (first, last) = (rows.first()?, rows.last()?);
    let steps: Vec<String> = rows
        .iter()
        .map(|r| format!("{} {:.3} s", r.sweep, r.wall_s))
        .collect();
    Some(format!(
        "fig7 protocol: {}; {:.1} us/step -> {:.1} us/step, ratio {:.2}",
        steps.join(" -> "),
        per_step_us(first),
        per_step_us(last),
        first.wall_s / last.wall_s
    ))
}

/// Fills in the observed orders: within each (problem, sweep) group, against the previous
/// run whose step (Δs for `ds` sweeps, Δt for `dt` sweeps) was larger.
pub fn fill_orders(records: &mut [Record]) {
    for i in 0..records.len() {
        let step = |r: &Record| {
            if r.sweep.contains("check") {
                None
            } else if r.sweep.starts_with("ds") {
                Some(r.ds_m)
            } else if r.sweep.starts_with("dt") {
                Some(r.dt_s)
            } else {
                None
            }
        };
        let Some(h) = step(&records[i]) else { continue };
        let previous = records[..i]
            .iter()
            .rev()
            .find(|r| r.problem == records[i].problem && r.sweep == records[i].sweep);
        if let Some(p) = previous
            && let Some(hp) = step(p)
            && hp > h
            && p.error > 0.0
            && records[i].error > 0.0
        {
            records[i].order = Some((p.error / records[i].error).ln() / (hp / h).ln());
        }
    }
}

/// The table printed to stdout.
pub fn table(records: &[Record]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<9} {:<14} {:>4} {:>8} {:>5} {:>6} {:>7} {:>9} {:>9} {:>10} {:>6}",
        "problem",
        "sweep",
        "N",
        "dt (s)",
        "rho",
        "reuse",
        "steps",
        "wall (s)",
        "us/step",
        "error",
        "order"
    );
    for r in records {
        let order = r
            .order
            .map_or_else(|| "-".to_owned(), |o| format!("{o:.2}"));
        let _ = writeln!(
            out,
            "{:<9} {:<14} {:>4} {:>8} {:>5} {:>6} {:>7} {:>9.3} {:>9.1} {:>10.3e} {:>6}",
            r.problem,
            r.sweep,
            r.intervals,
            r.dt_s,
            r.rho_inf,
            r.reuse_factors,
            r.steps,
            r.wall_s,
            per_step_us(r),
            r.error,
            order
        );
    }
    out
}

fn per_step_us(r: &Record) -> f64 {
    if r.steps == 0 {
        f64::NAN
    } else {
        r.wall_s / r.steps as f64 * 1e6
    }
}

/// The speed of the kept factors: for each problem timed both ways, wall(false)/wall(true).
pub fn reuse_ratios(records: &[Record]) -> Vec<(&'static str, f64, f64, f64)> {
    let mut out = Vec::new();
    for slow in records.iter().filter(|r| !r.reuse_factors) {
        let fast = records.iter().find(|r| {
            r.reuse_factors
                && r.problem == slow.problem
                && r.intervals == slow.intervals
                && r.dt_s == slow.dt_s
                && r.rho_inf == slow.rho_inf
                && (r.sweep == "reuse" || r.sweep.starts_with("ds"))
        });
        if let Some(fast) = fast {
            out.push((
                slow.problem,
                slow.wall_s,
                fast.wall_s,
                slow.wall_s / fast.wall_s,
            ));
        }
    }
    out
}

fn write_csv(path: &Path, records: &[Record]) -> anyhow::Result<()> {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in records {
        let order = r.order.map_or_else(String::new, |o| format!("{o}"));
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.problem,
            r.sweep,
            r.intervals,
            r.ds_m,
            r.dt_s,
            r.rho_inf,
            r.reuse_factors,
            r.steps,
            r.wall_s,
            r.repeats,
            per_step_us(r),
            r.error,
            order,
            r.error_kind,
            r.note.replace(',', ";")
        );
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// A log-axis tick label: only at 1, 2 and 5 times a power of ten (the others crowd).
fn log_label(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6) {
        format!("{v:.0e}")
    } else {
        String::new()
    }
}

/// Draws the log–log plot of error vs wall time of `problem`'s records, one series per
/// sweep, into `path` (PNG, 900×620 px).
pub fn plot(path: &Path, problem: &str, records: &[Record]) -> Result<(), BenchError> {
    use plotters::prelude::*;
    register_font();
    let plot_error = |e: String| BenchError::Plot {
        path: path.display().to_string(),
        reason: e,
    };
    let rows: Vec<&Record> = records
        .iter()
        .filter(|r| r.problem == problem && r.error > 0.0 && r.error.is_finite() && r.wall_s > 0.0)
        .collect();
    let mut sweeps: Vec<String> = Vec::new();
    for r in &rows {
        if !sweeps.contains(&r.sweep) {
            sweeps.push(r.sweep.clone());
        }
    }
    let (w, h) = (900_u32, 620_u32);
    let mut buffer = vec![0_u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(e.to_string()))?;
        let span = |values: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            if lo > hi {
                (1e-3, 1.0)
            } else {
                // Whole decades, so that the axis has its labelled powers of ten.
                (
                    10f64.powf((lo / 1.2).log10().floor()),
                    10f64.powf((hi * 1.2).log10().ceil()),
                )
            }
        };
        let (x0, x1) = span(&mut rows.iter().map(|r| r.wall_s));
        let (y0, y1) = span(&mut rows.iter().map(|r| r.error));
        let mut kinds: Vec<&str> = Vec::new();
        for r in &rows {
            if !kinds.contains(&r.error_kind) {
                kinds.push(r.error_kind);
            }
        }
        let kind = if kinds.is_empty() {
            "error".to_owned()
        } else {
            kinds.join(" ; ")
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("hockle work-precision: {problem}"),
                ("sans-serif", 24),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| plot_error(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc(kind.as_str())
            .label_style(("sans-serif", 15))
            .x_label_formatter(&log_label)
            .y_label_formatter(&log_label)
            .draw()
            .map_err(|e| plot_error(e.to_string()))?;
        for (i, sweep) in sweeps.iter().enumerate() {
            let color = SERIES_COLORS[i % SERIES_COLORS.len()];
            let mut pts: Vec<(f64, f64, &Record)> = rows
                .iter()
                .filter(|r| &r.sweep == sweep)
                .map(|r| (r.wall_s, r.error, *r))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
                .map_err(|e| plot_error(e.to_string()))?
                .label(sweep.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|e| plot_error(e.to_string()))?;
            chart
                .draw_series(pts.iter().map(|p| {
                    let label = if p.2.problem == "fig7" {
                        format!("{:.0} us/step", per_step_us(p.2))
                    } else if p.2.sweep.starts_with("dt") {
                        format!("dt={}", p.2.dt_s)
                    } else if p.2.sweep.starts_with("ds") {
                        format!("N={}", p.2.intervals)
                    } else if p.2.sweep == "reuse" {
                        format!("reuse={}", p.2.reuse_factors)
                    } else if p.2.sweep == "rho" {
                        format!("rho={}", p.2.rho_inf)
                    } else {
                        format!("{} steps", p.2.steps)
                    };
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            label,
                            // Single-point sweeps of one error sit side by side: labels
                            // alternate above and below.
                            (7, if i % 2 == 0 { -16 } else { 6 }),
                            ("sans-serif", 13).into_font().color(&color),
                        )
                }))
                .map_err(|e| plot_error(e.to_string()))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_error(e.to_string()))?;
        root.present().map_err(|e| plot_error(e.to_string()))?;
    }
    image::save_buffer(path, &buffer, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| plot_error(e.to_string()))
}

/// Runs `run` `repeats` times (≥ 1) and keeps the fastest: the runs are deterministic, so
/// only the wall time differs, and its minimum is the least disturbed by other load.
fn best_of(
    repeats: u32,
    mut run: impl FnMut() -> Result<Record, BenchError>,
) -> Result<Record, BenchError> {
    let mut best = run()?;
    for _ in 1..repeats {
        let r = run()?;
        if r.wall_s < best.wall_s {
            best = r;
        }
    }
    best.repeats = repeats.max(1);
    Ok(best)
}

/// The runs done so far and the progress bar over them.
struct Runs {
    bar: Progress,
    records: Vec<Record>,
}

impl Runs {
    fn new(total: u64, quiet: bool) -> Self {
        Runs {
            bar: Progress::bar(total, "runs", "bench", quiet),
            records: Vec::new(),
        }
    }

    /// Names the run that starts now.
    fn start(&self, label: &str) {
        self.bar.message(label);
    }

    /// A run that is not a record (a reference) is done.
    fn skip(&self) {
        self.bar.inc();
    }

    fn push(&mut self, r: Record) {
        self.bar.inc();
        self.records.push(r);
    }
}

/// The problems that get a plot, in table order.
pub const PROBLEMS: &[&str] = &["elastica", "onset", "dynamic", "energy", "closure", "fig7"];

/// Runs the study: prints the table to stdout, writes `out/work_precision.csv` and the
/// PNGs, and returns the records.
pub fn run(options: &BenchOptions) -> anyhow::Result<Vec<Record>> {
    std::fs::create_dir_all(&options.out).with_context(|| {
        format!(
            "cannot create the output directory {}",
            options.out.display()
        )
    })?;
    let quick = options.quick;
    let grids: &[usize] = if quick {
        &[25, 50, 100]
    } else {
        &[25, 50, 100, 200]
    };
    let table1_dt = 0.1;
    let rhos = [0.0, 0.5, 1.0];
    let dyn_dts: &[f64] = if quick {
        &[0.02, 0.01, 0.005]
    } else {
        &[0.02, 0.01, 0.005, 0.0025]
    };
    let dyn_grids: &[usize] = if quick {
        &[20, 40, 80]
    } else {
        &[20, 40, 80, 160]
    };
    let dyn_n = 40;
    let dyn_dt_space = 0.001;
    let long_steps: u64 = if quick { 10_000 } else { 100_000 };
    // Wall times are the least of a few identical runs (the machine may be shared); the
    // 10⁵-step runs once, the Fig. 7 protocols twice.
    let repeats = if quick { 1 } else { 3 };
    let long_repeats = if quick { 1 } else { 2 };

    // Runs in order, for the progress bar.
    let total = grids.len() + 2 + 2 // elastica: Δs, Δt 0.2 and 0.05, ρ∞ 0 and 1
        + 1 // elastica reuse = false
        + grids.len() + 1 // onset Δs, reuse = false
        + rhos.len() * (1 + dyn_dts.len()) + 1 + dyn_grids.len() // dynamic and references
        + 2 + 1 // energy, closure
        + if quick { 0 } else { 2 };
    let mut runs = Runs::new(total as u64, options.quiet);

    // (a) the planar elastica.
    for &n in grids {
        runs.start(&format!("elastica N={n}"));
        runs.push(best_of(repeats, || {
            elastica("ds", n, table1_dt, 0.5, true)
        })?);
        if n == 100 {
            runs.start("elastica N=100 reuse_factors=false");
            runs.push(best_of(repeats, || {
                elastica("reuse", n, table1_dt, 0.5, false)
            })?);
        }
    }
    for dt in [0.2, table1_dt, 0.05] {
        if dt == table1_dt {
            // The Table-1 run of the Δs sweep is the middle point of this one.
            let base = runs
                .records
                .iter()
                .find(|r| r.problem == "elastica" && r.intervals == 100 && r.reuse_factors)
                .cloned();
            if let Some(mut r) = base {
                r.sweep = "dt-check".into();
                r.note = "same run as the ds row".into();
                runs.records.push(r);
            }
            continue;
        }
        runs.start(&format!("elastica dt={dt}"));
        runs.push(best_of(repeats, || {
            elastica("dt-check", 100, dt, 0.5, true)
        })?);
    }
    for rho in [0.0, 1.0] {
        runs.start(&format!("elastica rho={rho}"));
        runs.push(best_of(repeats, || {
            elastica("rho", 100, table1_dt, rho, true)
        })?);
    }

    // (b) the R = 1 onset.
    for &n in grids {
        runs.start(&format!("onset N={n}"));
        runs.push(best_of(repeats, || onset("ds", n, table1_dt, true))?);
        if n == 100 {
            runs.start("onset N=100 reuse_factors=false");
            runs.push(best_of(repeats, || onset("reuse", n, table1_dt, false))?);
        }
    }

    // The discretization error of the onset alone: |P0(N) − P0(2N)| (the distance from
    // eq. 14 also holds the bias of the d → 0+ extrapolation of a dynamic sweep).
    let onsets: Vec<Record> = runs
        .records
        .iter()
        .filter(|r| r.problem == "onset" && r.sweep == "ds")
        .cloned()
        .collect();
    for pair in onsets.windows(2) {
        if let (Some(a), Some(b)) = (pair[0].value, pair[1].value) {
            let mut r = pair[0].clone();
            r.sweep = "ds-self".into();
            r.error = (a - b).abs();
            r.error_kind = ONSET_SELF_KIND;
            r.note = format!("against N={}", pair[1].intervals);
            runs.records.push(r);
        }
    }

    // (c) the clamped-mode free vibration against much finer runs.
    for rho in rhos {
        let dt_ref = dyn_dts[0] / 64.0;
        runs.start(&format!("dynamic reference dt={dt_ref} rho={rho}"));
        let (reference, _, ref_wall) = midspan(dyn_n, dt_ref, rho)?;
        runs.skip();
        let note = format!("reference N={dyn_n} dt={dt_ref} rho={rho} ({ref_wall:.2} s)");
        for &dt in dyn_dts {
            runs.start(&format!("dynamic dt={dt} rho={rho}"));
            let sweep = format!("dt rho={rho}");
            runs.push(best_of(repeats, || {
                dynamic(&sweep, dyn_n, dt, rho, &reference, &note)
            })?);
        }
    }
    let n_ref = dyn_grids[dyn_grids.len() - 1] * 4;
    runs.start(&format!("dynamic reference N={n_ref}"));
    let (reference, _, ref_wall) = midspan(n_ref, dyn_dt_space, 0.5)?;
    runs.skip();
    let note = format!("reference N={n_ref} dt={dyn_dt_space} rho=0.5 ({ref_wall:.2} s)");
    for &n in dyn_grids {
        runs.start(&format!("dynamic N={n}"));
        runs.push(best_of(repeats, || {
            dynamic("ds dt=0.001", n, dyn_dt_space, 0.5, &reference, &note)
        })?);
    }

    // (d) long-run invariants; the energy also at 2 Δt over the same time, for the order.
    runs.start(&format!("energy dt=0.04 {} steps", long_steps / 2));
    runs.push(energy("dt rho=1", dyn_n, 0.04, long_steps / 2)?);
    runs.start(&format!("energy dt=0.02 {long_steps} steps"));
    runs.push(energy("dt rho=1", dyn_n, 0.02, long_steps)?);
    runs.start(&format!("closure {long_steps} steps"));
    runs.push(closure("long", 100, long_steps)?);

    // The full Fig. 7 protocol, once per step of the speed work.
    if !quick {
        for settings in FIG7_SETTINGS {
            runs.start(&format!("fig7 {}", settings.sweep));
            runs.push(best_of(long_repeats, || fig7(settings))?);
        }
    }
    runs.bar.finish();
    let mut records = runs.records;

    fill_orders(&mut records);
    print!("{}", table(&records));
    for (problem, slow, fast, ratio) in reuse_ratios(&records) {
        println!("reuse_factors {problem}: false {slow:.3} s, true {fast:.3} s, ratio {ratio:.2}");
    }
    if let Some(line) = fig7_summary(&records) {
        println!("{line}");
    }
    let csv = options.out.join("work_precision.csv");
    write_csv(&csv, &records)?;
    for problem in PROBLEMS {
        if records.iter().any(|r| r.problem == *problem) {
            plot(
                &options.out.join(format!("work_precision_{problem}.png")),
                problem,
                &records,
            )?;
        }
    }
    if !options.quiet {
        eprintln!(
            "hockle bench: {} runs; {} and the plots written to {}",
            records.len(),
            csv.display(),
            options.out.display()
        );
    }
    Ok(records)
}
