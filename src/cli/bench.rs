//! `hockle bench`: the work–precision study ([`crate::study`]).

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

/// `hockle bench`: the work–precision study.
#[derive(Clone, Debug, Args)]
pub struct BenchArgs {
    /// The short study (under a minute, for CI): fewer refinements, 10⁴-step long runs and
    /// no Fig. 7 protocol.
    #[arg(long)]
    pub quick: bool,
    /// Output directory for `work_precision.csv` and `work_precision_<problem>.png`.
    #[arg(long, value_name = "DIR", default_value = "bench-out")]
    pub out: PathBuf,
    /// No progress bar or summary on stderr (the table still goes to stdout).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `hockle bench`: runs the study and writes its outputs to `args.out`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    crate::study::run(&crate::study::StudyOptions {
        quick: args.quick,
        out: args.out.clone(),
        quiet: args.quiet,
    })
    .map(|_| ())
    .context("the work-precision study failed")
}
