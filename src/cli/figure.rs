//! `hockle figure N|all`: the paper's figures ([`crate::figure`]).

use super::values::positive_count;
use anyhow::bail;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// `hockle figure N|all`: the paper's figures.
#[derive(Clone, Debug, Args)]
pub struct FigureArgs {
    /// The figure number (4, 5, 6, 7, 8, 9, 10, 11) or `all`.
    #[arg(value_name = "N|all")]
    pub number: crate::figure::Selection,
    /// Output directory for figN.png and figN.csv.
    #[arg(long, value_name = "DIR", default_value = "figures")]
    pub out: PathBuf,
    /// Samples along Fig. 9's horizontal axis.
    #[arg(long, default_value_t = 201, value_parser = positive_count())]
    pub samples: usize,
    /// Coarse time and grid steps and small renders (CI): seconds per figure.
    #[arg(long)]
    pub reduced: bool,
    /// No progress bar or timing summary on stderr (the file paths still go to stdout).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `hockle figure N|all`: writes the figure(s) and their CSVs, printing the paths (and, for
/// `all`, each figure's wall time); with `all`, every figure is attempted and the command
/// fails at the end if any failed.
pub fn run(args: &FigureArgs) -> anyhow::Result<()> {
    use crate::figure::{FigureOptions, Selection};
    let rod = crate::rod::RodParams::default();
    let opts = FigureOptions {
        out: args.out.clone(),
        reduced: args.reduced,
        samples: args.samples,
        c_over_a: rod.reference_torsional_stiffness() / rod.reference_bending_stiffness(),
    };
    let print = |outcome: &crate::figure::Outcome| {
        for f in &outcome.files {
            println!("{}", f.display());
        }
        for note in &outcome.notes {
            println!("  {note}");
        }
    };
    match args.number {
        Selection::One(n) => {
            let started = Instant::now();
            let outcome = crate::figure::make(n, &opts)?;
            print(&outcome);
            if !args.quiet {
                eprintln!("fig{n}: {:.2} s", started.elapsed().as_secs_f64());
            }
            Ok(())
        }
        Selection::All => {
            let started = Instant::now();
            let reports = crate::figure::make_all(&opts, args.quiet);
            let mut failed = Vec::new();
            for r in &reports {
                match &r.outcome {
                    Ok(outcome) => print(outcome),
                    Err(e) => {
                        eprintln!("error: {e:#}");
                        failed.push(r.figure);
                    }
                }
            }
            if !args.quiet {
                for r in &reports {
                    let state = if r.outcome.is_ok() { "ok" } else { "FAILED" };
                    eprintln!(
                        "fig{:<3} {:>8.2} s  {state}",
                        r.figure,
                        r.wall.as_secs_f64()
                    );
                }
                eprintln!("all figures: {:.2} s wall", started.elapsed().as_secs_f64());
            }
            if failed.is_empty() {
                Ok(())
            } else {
                bail!("figures {failed:?} failed")
            }
        }
    }
}
