//! One timed run of the study ([`Record`]) and what can go wrong ([`StudyError`]), shared by
//! the problems that make records and the report that prints them.

use crate::scenario::SceneError;
use crate::simulation::SimError;
use std::path::PathBuf;

/// What went wrong in the study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A run could not be set up or failed to step.
    #[error("{problem} run ({settings}): {source}")]
    Run {
        /// Problem name.
        problem: &'static str,
        /// Human-readable settings of the run.
        settings: String,
        /// The simulation's error (boxed: a step failure carries its notes).
        #[source]
        source: Box<SimError>,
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
    /// The equilibrium branches a run is measured against could not be traced.
    #[error("equilibria for R = {twist_turns}: {source}")]
    Equilibria {
        /// Imposed twist (turns).
        twist_turns: f64,
        /// Why.
        #[source]
        source: crate::equilibrium::EquilibriumError,
    },
    /// The output folder could not be created.
    #[error("cannot create the output directory {}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The CSV could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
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

/// One timed run of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Problem: `elastica`, `onset`, `dynamic`, `energy`, `closure`, `fig7`, `popout`,
    /// `livetwist` or `dna`.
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
