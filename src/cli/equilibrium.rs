//! `hockle equilibrium [SCENE] [overrides] --csv OUT.csv`: the equilibrium branches of a
//! scene's rod and twist ([`crate::equilibrium`]) as CSV, with the bifurcations and folds
//! found printed to stdout.

use super::scene_args::SceneArgs;
use crate::equilibrium::{self, BranchSet, ContinuationOptions, SpecialKind, TraceReport};
use crate::progress::Progress;
use anyhow::Context;
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The CSV header of `hockle equilibrium`.
pub const EQUILIBRIUM_CSV_HEADER: &str = "branch,d,P,T,U,U_b,U_t,phi,stable";

/// `hockle equilibrium`: trace the equilibrium branches of the scene's rod.
#[derive(Clone, Debug, Args)]
pub struct EquilibriumArgs {
    /// The scene and its overrides (rod, twist, coupling; the loading rate and numerics are
    /// not used).
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output CSV: one row per equilibrium, `branch,d,P,T,U,U_b,U_t,phi,stable`.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Coarser continuation (half the integration steps, longer arclength steps).
    #[arg(long)]
    pub reduced: bool,
    /// Buckling modes of the straight rod to start branches from.
    #[arg(long, default_value_t = 2)]
    pub modes: usize,
}

/// Writes the branches as CSV rows (`stable` is 1 or 0).
pub fn write_csv(path: &Path, set: &BranchSet) -> anyhow::Result<()> {
    let mut text = String::from(EQUILIBRIUM_CSV_HEADER);
    text.push('\n');
    for b in &set.branches {
        for p in &b.points {
            let _ = writeln!(
                text,
                "{},{:.8},{:.8},{:.8},{:.8},{:.8},{:.8},{:.8},{}",
                b.label,
                p.d,
                p.p,
                p.t,
                p.u,
                p.u_b,
                p.u_t,
                p.phi,
                u8::from(p.stable())
            );
        }
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// A readable summary: onsets, branches, special points.
pub fn summary(set: &BranchSet, report: &TraceReport) -> String {
    let mut s = String::new();
    let loads: Vec<String> = report.onsets.iter().map(|p| format!("{p:.6}")).collect();
    let _ = writeln!(
        s,
        "buckling loads of the straight rod: P = {}",
        loads.join(", ")
    );
    for (i, b) in set.branches.iter().enumerate() {
        let (lo, hi) = b
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.d), hi.max(p.d))
            });
        let stable = b.points.iter().filter(|p| p.stable()).count();
        let _ = writeln!(
            s,
            "branch {}: {} points, d in [{lo:.4}, {hi:.4}], {stable} stable, end: {:?}",
            b.label,
            b.points.len(),
            report.ends.get(i)
        );
    }
    for sp in &set.special {
        let kind = match sp.kind {
            SpecialKind::Bifurcation => "bifurcation",
            SpecialKind::Fold => "fold",
        };
        let label = set
            .branches
            .get(sp.branch)
            .map_or("?", |b| b.label.as_str());
        let _ = writeln!(
            s,
            "{kind} on branch {label}: d = {:.6}, P = {:.6}, U = {:.6}",
            sp.point.d, sp.point.p, sp.point.u
        );
    }
    s
}

/// Runs `hockle equilibrium`.
pub fn run(args: &EquilibriumArgs) -> anyhow::Result<()> {
    let scene = args.scene.resolve()?;
    let mut opts = if args.reduced {
        ContinuationOptions::reduced()
    } else {
        ContinuationOptions::default()
    };
    opts.modes = args.modes;
    let bar = Progress::spinner(&format!("equilibrium {}", scene.name), args.scene.quiet);
    let start = Instant::now();
    let mut count = 0usize;
    let (set, report) = equilibrium::trace_with(
        &scene.rod,
        scene.loading.twist_turns,
        &opts,
        &mut |branch, p, _| {
            count += 1;
            if count.is_multiple_of(8) {
                bar.message(format!(
                    "branch {}: d = {:.3}, P = {:.3} ({count} equilibria)",
                    branch + 1,
                    p.d,
                    p.p
                ));
            }
        },
    )
    .with_context(|| format!("cannot trace the equilibria of scene '{}'", scene.name))?;
    bar.finish();
    write_csv(&args.csv, &set)?;
    print!("{}", summary(&set, &report));
    if !args.scene.quiet {
        eprintln!(
            "{} equilibria on {} branches in {:.2} s -> {}",
            set.branches.iter().map(|b| b.points.len()).sum::<usize>(),
            set.branches.len(),
            start.elapsed().as_secs_f64(),
            args.csv.display()
        );
    }
    Ok(())
}
