//! `hockle bench`: a work–precision study of the solver.
//!
//! Every run is timed with [`std::time::Instant`] (set-up and stepping; the error is
//! evaluated after the clock stops; in full mode the least of 3 identical runs, 2 for the
//! Fig. 7 protocols, 1 for the 10⁵-step runs) and compared with an exact answer or a much finer run:
//!
//! - **elastica** — the planar elastica (R = 0, planar disturbance, quasi-static 5e-3 m/s):
//!   max |P − P_elastica(d)| over d ∈ [0.05, 0.95] against
//!   [`crate::analytic::elastica_tension_at`]; swept in Δs (N = 25…200), Δt and
//!   ρ∞ ∈ {0, 0.5, 1}.
//! - **onset** — the R = 1 buckling load: P at d → 0+ from a quadratic fit of the settled
//!   branch on d ∈ [0.05, 0.2] against eq. 14,
//!   [`crate::analytic::critical_tension_twisted`] with T = (C/A)·R; swept in Δs. The rows `ds-self` give |P(0+; N) − P(0+; 2N)|, the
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
//!   (the quadratic predictor), `block` (the block LU: the default), once more
//!   with a 100× looser Newton tolerance (`tol=1e-8`), and with the default block LU in the
//!   other step modes: `hybrid` (the same run as `block` where no step fails) and
//!   `adaptive` (error-controlled steps, exact closure; docs/numerics.md §11).
//! - **fourth order** (`numerics.space_order = 4`, docs/numerics.md §3.1) — the elastica
//!   rows `ds-slow-o2` and `ds-slow-o4`: both orders on the slow sweep (2.5e-4 m/s, Δt = 4 s,
//!   ρ∞ = 0, hybrid steps with their exact closure, which leave the grid's error alone) over N = 12…200 (12…100 with
//!   `--quick`); `ds-o4`: order 4 on the Table-1 sweep, whose own lag sets its floor; the
//!   dynamic Δs rows `ds-o4 dt=0.001` and Δt rows `dt-o4 rho=0.5` against order-4
//!   references; the energy (`-o4`, in
//!   Simpson's rule with the midpoints) and closure (`long-o4`) rows of the same runs at
//!   order 4.
//! - **popout** (full mode only) — the R = 3 pop-out: the Table-1 scene at 5e-3 m/s to
//!   d = 1.5 in each step mode (`fixed`, `hybrid`, `adaptive`): steps, wall time and
//!   max |P − P_stable(d)| on d ∈ [0.05, 0.30] against the stable equilibria of the reduced
//!   trace; a mode that fails there is recorded with its failure in the note.
//!
//! - **livetwist** — the viewer's twist slider: the default scene held at d = 0.42 while
//!   the clamp turns R 0 → −5 at 0.1 turns/s, through the writhing snap, and 20 s of
//!   settling ([`live_twist`]): the wall time of those 70 s, the real-time factor overall and
//!   in the slowest second of simulated time, substeps and factorizations, and
//!   |Tw + Wr − R| at the end.
//! - **dna** — the speed of the `dna` preset (thermal forces at 300 K), overdamped and with
//!   inertia, over 1 000 steps of the same seed ([`thermal`]): relaxation times of mode 1
//!   per wall second and Newton iterations per step.
//!
//! The observed order between successive refinements of one sweep is
//! ln(e₁/e₂)/ln(h₁/h₂), h the refined step (Δs or Δt). The results go to a table on
//! stdout, `DIR/work_precision.csv` and one log–log PNG of error vs wall time per problem,
//! `DIR/work_precision_<problem>.png`.
//!
//! [`problems`] runs the problems into [`Record`]s; [`report`] turns them into the orders,
//! the table, the CSV and the plots; [`run`] does the whole study in order with a progress
//! bar.

pub mod live_twist;
pub mod problems;
pub mod record;
pub mod report;
pub mod thermal;

pub use record::{Record, StudyError};
pub use report::CSV_HEADER;

use crate::progress::Progress;
use crate::solver::{DtMode, SpaceOrder};
use problems::{
    FIG7_SETTINGS, ONSET_SELF_KIND, closure, dynamic, elastica, elastica_at_order, energy, fig7,
    midspan, onset,
};
use report::{
    fig7_summary, fill_orders, plot, reuse_ratios, space_order_summary, table, write_csv,
};
use std::path::PathBuf;

/// Options of a study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// The short study for CI (under a minute): fewer refinements, 10⁴-step long runs, no
    /// Fig. 7 protocol.
    pub quick: bool,
    /// Output directory (created if missing).
    pub out: PathBuf,
    /// No progress bar on stderr.
    pub quiet: bool,
}

/// Runs `run` `repeats` times (≥ 1) and keeps the fastest: the runs are deterministic, so
/// only the wall time differs, and its minimum is the least disturbed by other load.
fn best_of(
    repeats: u32,
    mut run: impl FnMut() -> Result<Record, StudyError>,
) -> Result<Record, StudyError> {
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
pub const PROBLEMS: &[&str] = &[
    "elastica", "onset", "dynamic", "energy", "closure", "fig7", "popout",
];

/// Runs the study: prints the table to stdout, writes `out/work_precision.csv` and the
/// PNGs, and returns the records.
pub fn run(options: &StudyOptions) -> Result<Vec<Record>, StudyError> {
    std::fs::create_dir_all(&options.out).map_err(|source| StudyError::Folder {
        path: options.out.clone(),
        source,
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
    let order_grids: &[usize] = if quick {
        &[12, 25, 50, 100]
    } else {
        &[12, 25, 50, 100, 200]
    };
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
        + (rhos.len() + 1) * (1 + dyn_dts.len()) + 2 * (1 + dyn_grids.len()) // dynamic, references
        + 2 * (2 + 1) // energy, closure, in both orders
        + 3 * order_grids.len() // the elastica in both orders
        + 1 // the live twist
        + 2 // the dna preset, overdamped and with inertia
        + if quick { 0 } else { FIG7_SETTINGS.len() + 3 }; // Fig. 7 and the pop-out rows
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
        let (reference, _, ref_wall) = midspan(dyn_n, dt_ref, rho, SpaceOrder::Second)?;
        runs.skip();
        let note = format!("reference N={dyn_n} dt={dt_ref} rho={rho} ({ref_wall:.2} s)");
        for &dt in dyn_dts {
            runs.start(&format!("dynamic dt={dt} rho={rho}"));
            let sweep = format!("dt rho={rho}");
            runs.push(best_of(repeats, || {
                dynamic(
                    &sweep,
                    (dyn_n, dt, rho),
                    SpaceOrder::Second,
                    &reference,
                    &note,
                )
            })?);
        }
    }
    // The order in Δt at fourth order in space (ρ∞ = 0.5), against its own reference.
    {
        let (rho, order) = (0.5, SpaceOrder::Fourth);
        let dt_ref = dyn_dts[0] / 64.0;
        runs.start(&format!("dynamic reference dt={dt_ref} order 4"));
        let (reference, _, ref_wall) = midspan(dyn_n, dt_ref, rho, order)?;
        runs.skip();
        let note = format!("reference N={dyn_n} dt={dt_ref} rho={rho} order 4 ({ref_wall:.2} s)");
        for &dt in dyn_dts {
            runs.start(&format!("dynamic dt={dt} order 4"));
            runs.push(best_of(repeats, || {
                dynamic("dt-o4 rho=0.5", (dyn_n, dt, rho), order, &reference, &note)
            })?);
        }
    }
    let n_ref = dyn_grids[dyn_grids.len() - 1] * 4;
    for (order, sweep) in [
        (SpaceOrder::Second, "ds dt=0.001"),
        (SpaceOrder::Fourth, "ds-o4 dt=0.001"),
    ] {
        runs.start(&format!(
            "dynamic reference N={n_ref} order {}",
            order.order()
        ));
        let (reference, _, ref_wall) = midspan(n_ref, dyn_dt_space, 0.5, order)?;
        runs.skip();
        let note = format!(
            "reference N={n_ref} dt={dyn_dt_space} rho=0.5 order {} ({ref_wall:.2} s)",
            order.order()
        );
        for &n in dyn_grids {
            runs.start(&format!("dynamic N={n} order {}", order.order()));
            runs.push(best_of(repeats, || {
                dynamic(sweep, (n, dyn_dt_space, 0.5), order, &reference, &note)
            })?);
        }
    }

    // (d) long-run invariants; the energy also at 2 Δt over the same time, for the order.
    for (order, suffix) in [(SpaceOrder::Second, ""), (SpaceOrder::Fourth, "-o4")] {
        let sweep = format!("dt rho=1{suffix}");
        runs.start(&format!("energy dt=0.04 {} steps{suffix}", long_steps / 2));
        runs.push(energy(&sweep, dyn_n, 0.04, long_steps / 2, order)?);
        runs.start(&format!("energy dt=0.02 {long_steps} steps{suffix}"));
        runs.push(energy(&sweep, dyn_n, 0.02, long_steps, order)?);
        runs.start(&format!("closure {long_steps} steps{suffix}"));
        runs.push(closure(&format!("long{suffix}"), 100, long_steps, order)?);
    }

    // (e) fourth against second order in space: the elastica on the slow sweep (the
    // grid's error alone) and on the Table-1 sweep (with the sweep's own lag).
    for &n in order_grids {
        for (order, slow, sweep) in [
            (SpaceOrder::Second, true, "ds-slow-o2"),
            (SpaceOrder::Fourth, true, "ds-slow-o4"),
            (SpaceOrder::Fourth, false, "ds-o4"),
        ] {
            runs.start(&format!("elastica {sweep} N={n}"));
            runs.push(best_of(repeats, || {
                elastica_at_order(sweep, n, order, slow)
            })?);
        }
    }

    // The viewer's twist slider through a writhing snap.
    runs.start("livetwist");
    runs.push(live_twist::live_twist()?);

    // The dna preset's speed, overdamped and with its inertia.
    for inertia in [
        crate::rod::InertiaModel::None,
        crate::rod::InertiaModel::Full,
    ] {
        runs.start(&format!("dna {inertia:?}"));
        runs.push(thermal::dna_speed(inertia)?);
    }

    // The full Fig. 7 protocol, once per step of the speed work.
    if !quick {
        for settings in FIG7_SETTINGS {
            runs.start(&format!("fig7 {}", settings.sweep));
            runs.push(best_of(long_repeats, || fig7(settings))?);
        }
    }
    // The R = 3 pop-out to d = 1.5 in the three step modes, against the stable equilibria.
    if !quick {
        let pieces = problems::stable_branches(problems::POPOUT_TWIST)?;
        for mode in [DtMode::Fixed, DtMode::Hybrid, DtMode::Adaptive] {
            runs.start(&format!("popout {}", mode.name()));
            runs.push(problems::popout(mode, &pieces)?);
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
    for line in space_order_summary(&records) {
        println!("{line}");
    }
    for r in records.iter().filter(|r| r.problem == "livetwist") {
        println!("livetwist: {}", r.note);
    }
    for r in records.iter().filter(|r| r.problem == "dna") {
        println!("dna {}: {} ({:.2} s)", r.sweep, r.note, r.wall_s);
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
