//! What every figure is made with ([`FigureOptions`]) and what it returns ([`Outcome`]), and
//! the parallel runs within one figure ([`parallel`]).

use std::path::PathBuf;

/// What the figures are made with.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Coarse steps and small renders (CI): a few seconds per figure.
    pub reduced: bool,
    /// Samples along Fig. 9's k_c axis.
    pub samples: usize,
    /// C/A of the rod, for Fig. 9.
    pub c_over_a: f64,
}

/// What making one figure produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    /// The files written (PNG first).
    pub files: Vec<PathBuf>,
    /// Findings worth printing, e.g. the d of Fig. 8's delayed jumps.
    pub notes: Vec<String>,
}

/// Runs `f` on every item in its own scoped thread and returns the results in order (the
/// few runs of one figure, e.g. Fig. 8's two rods or Fig. 10's three couplings).
///
/// # Errors
/// The first error in item order; a panicking run is reported as an error.
pub fn parallel<T: Sync, R: Send>(
    items: &[T],
    f: impl Fn(&T) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = items.iter().map(|item| scope.spawn(|| f(item))).collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a run panicked")))
            })
            .collect()
    })
}
