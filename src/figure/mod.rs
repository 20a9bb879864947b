//! `hockle figure N|all`: the paper's figures regenerated as PNG plus the CSV behind them.
//!
//! | N  | what (paper)                                                   | runs                  |
//! |----|----------------------------------------------------------------|-----------------------|
//! | 4  | (a) P(d), (b) U(d): planar buckling, R = 0, quasi-static       | preset `fig4`         |
//! | 5  | five snapshots of the mode-1 → mode-2 figure-eight transition  | preset `fig4`, render |
//! | 6  | (a) P(d), (b) U, U_b, U_t vs d: spatial buckling, R = 0         | preset `fig6`         |
//! | 7  | as Fig. 6 for R = 1                                            | preset `fig7`         |
//! | 8  | P(d) up (black) and back (red) at 5e-2 m/s: (a) R = 0, (b) R = 1 | `fig8a`, `fig8b`   |
//! | 9  | critical end tension vs k_c, three modes (eq. 21)              | none (analytic)       |
//! | 10 | (a) loops at d = 0.5 for k_c = 0, 0.05, 0.1, (b) φ(d)           | `fig10`, render       |
//! | 11 | q3, f3, κ3, √(κ1²+κ2²) vs s at d = 0.5, k_c = 0 and 0.1          | `fig10` to d = 0.5    |
//!
//! Every figure writes `figN.png` (two-panel figures: panels (a) and (b) side by side) and
//! `figN.csv`:
//!
//! - Fig. 4, 6, 7, 8: the series table [`csv::SERIES_HEADER`]
//!   `series,t,d,P,U,U_b,U_t,phi,K,stable` — one row per time step of each dynamic run
//!   (series `dynamic`; Fig. 8: `R=0 up`, `R=0 down`, `R=1 up`, `R=1 down`), per
//!   equilibrium point (`branch 1`, `branch O` …, `stable` = 1/0), per bifurcation
//!   (`triangle`) and, in Fig. 8, the delayed jump (`R=0 asterisk`, `R=1 asterisk`: the
//!   sample of largest kinetic energy on the way up for R = 0 and on the way down for R = 1).
//!   P, U as eq. 13 and 16, φ in rad, K the kinetic energy normalized as U.
//! - Fig. 5: `snapshot,t,d,P,U,node,s,x,y,z` — the centerlines (m) of the five snapshots,
//!   ordered as the panels left to right; the transition is found from the kinetic energy of
//!   the `fig4` run ([`dynamic::transition`]): snapshot 1 before it, 2–4 at a quarter, half
//!   and three quarters of it, 5 after it.
//! - Fig. 10: `fig10.csv` is the φ(d) series table (series `k_c=0` …), and `fig10_a.csv`
//!   (`k_c,t,d,node,s,x,y,z`) the centerlines drawn in panel (a) (top row: oblique view,
//!   bottom row: view along the clamp axis).
//! - Fig. 11: `k_c,s_over_L,q3_norm,f3_norm,kappa3_norm,kappa_bend_norm` with q3 L/(2πA)
//!   (as T, eq. 15), f3 L²/(4π²A) (as P, eq. 13), κ3 L/(2π) and √(κ1²+κ2²) L/(2π).
//! - Fig. 9: `k_c,P_mode1,P_mode2,P_mode3`.
//!
//! The equilibrium branches come from [`equilibria::branches`]; with none the figures show
//! the dynamic curves alone. `--reduced` (CI) runs the same protocols on the coarser grid
//! [`dynamic::REDUCED_DS_M`] (same Δt) with smaller renders. Fig. 10(b) draws φ(d) as far as
//! each run gets: a run whose solver gives up after d = 0.5 (strong coupling as d → 2) ends
//! its curve there, with a note. Figures 5
//! and 10 render the rod offscreen with wgpu (lavapipe is enough) and fail with the
//! renderer's explanation where no adapter exists. [`make_all`] runs the figures on
//! `available_parallelism` threads.

mod coupling;
pub mod csv;
pub mod dynamic;
pub mod equilibria;
mod fig9;
mod hysteresis;
pub mod job;
pub mod plot;
mod quasi_static;
pub mod snapshots;
mod transition;

pub use job::{FigureOptions, Outcome, parallel};

use crate::progress::Progress;
use anyhow::Context;
use std::str::FromStr;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The figures this build can make, in the paper's order.
pub const FIGURES: &[u32] = &[4, 5, 6, 7, 8, 9, 10, 11];

/// Which figures to make: one, or all of [`FIGURES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// One figure, by its number in the paper.
    One(u32),
    /// Every figure.
    All,
}

impl FromStr for Selection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let list = FIGURES
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        if s.trim().eq_ignore_ascii_case("all") {
            return Ok(Selection::All);
        }
        match s.trim().parse::<u32>() {
            Ok(n) if FIGURES.contains(&n) => Ok(Selection::One(n)),
            _ => Err(format!(
                "unknown figure '{s}': the figures are {list}, or all"
            )),
        }
    }
}

/// Makes figure `n` into `opts.out`.
///
/// # Errors
/// An unknown figure, a failed run or render, or a file that cannot be written; the error
/// names the figure.
pub fn make(n: u32, opts: &FigureOptions) -> anyhow::Result<Outcome> {
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create {}", opts.out.display()))?;
    let outcome = match n {
        4 => quasi_static::fig4(opts),
        5 => transition::fig5(opts),
        6 => quasi_static::fig6(opts),
        7 => quasi_static::fig7(opts),
        8 => hysteresis::fig8(opts),
        9 => fig9::fig9(opts),
        10 => coupling::fig10(opts),
        11 => coupling::fig11(opts),
        other => anyhow::bail!("unknown figure {other}: the figures are {FIGURES:?}"),
    };
    outcome.with_context(|| format!("figure {n} failed"))
}

/// One figure made by [`make_all`].
#[derive(Debug)]
pub struct Report {
    /// The figure number.
    pub figure: u32,
    /// Wall time it took.
    pub wall: Duration,
    /// Its files and notes, or why it failed.
    pub outcome: anyhow::Result<Outcome>,
}

/// Rough cost order of the figures, longest first, so that the threads finish together.
const LONGEST_FIRST: [u32; 8] = [10, 5, 4, 6, 7, 8, 11, 9];

/// Makes every figure of [`FIGURES`] on up to `available_parallelism` threads (each figure
/// is a job; a figure with several runs also runs them in parallel), with a progress bar on
/// stderr unless `quiet`. Returns the reports in the paper's order; one figure failing
/// does not stop the others.
pub fn make_all(opts: &FigureOptions, quiet: bool) -> Vec<Report> {
    let jobs: Vec<u32> = LONGEST_FIRST
        .iter()
        .copied()
        .filter(|n| FIGURES.contains(n))
        .collect();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len());
    let bar = Progress::bar(jobs.len() as u64, "figures", "figures", quiet);
    let next = AtomicUsize::new(0);
    let reports = Mutex::new(Vec::new());
    let running = Mutex::new(Vec::<u32>::new());
    let show = |running: &[u32]| {
        let names: Vec<String> = running.iter().map(|n| format!("fig{n}")).collect();
        bar.message(format!("running {}", names.join(" ")));
    };
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&n) = jobs.get(i) else { break };
                    if let Ok(mut r) = running.lock() {
                        r.push(n);
                        show(&r);
                    }
                    let started = Instant::now();
                    let outcome = make(n, opts);
                    let wall = started.elapsed();
                    if let Ok(mut r) = running.lock() {
                        r.retain(|&m| m != n);
                        show(&r);
                    }
                    bar.inc();
                    if let Ok(mut all) = reports.lock() {
                        all.push(Report {
                            figure: n,
                            wall,
                            outcome,
                        });
                    }
                }
            });
        }
    });
    bar.finish();
    let mut reports = reports.into_inner().unwrap_or_else(|e| e.into_inner());
    reports.sort_by_key(|r| FIGURES.iter().position(|&n| n == r.figure));
    reports
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selections_parse_and_unknown_figures_name_the_available_ones() {
        assert_eq!("8".parse(), Ok(Selection::One(8)));
        assert_eq!("all".parse(), Ok(Selection::All));
        assert_eq!(" ALL ".parse(), Ok(Selection::All));
        let err = "3".parse::<Selection>().expect_err("3 is not a figure");
        assert!(err.contains("4, 5, 6, 7, 8, 9, 10, 11"), "{err}");
        assert!("x".parse::<Selection>().is_err());
    }

    #[test]
    fn every_figure_is_scheduled_once() {
        let mut sorted = LONGEST_FIRST.to_vec();
        sorted.sort_unstable();
        assert_eq!(sorted, FIGURES);
    }
}
