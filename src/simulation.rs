//! A running simulation: scene, solver state, live loading targets, observables.
//!
//! Temporary interface outline: the bodies are being written (issue 2).

use crate::observe::Observables;
use crate::scenario::Scene;
use crate::snapshot::RodSnapshot;

/// Live loading targets that the viewer (or a protocol) changes between steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Loading {
    /// End shortening the moving clamp travels toward (normalized by L).
    pub d_target: f64,
    /// Clamp speed |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Total end rotation the moving clamp turns toward (turns).
    pub twist_target_turns: f64,
    /// Clamp turning speed (turns/s).
    pub twist_rate_turns_per_s: f64,
    /// Further targets of d after the current one is reached (a sweep up and back).
    pub queue: Vec<f64>,
}

/// What went wrong in a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scene was refused.
    #[error("invalid scene: {0}")]
    Scene(String),
    /// The solver could not advance; the last good state is kept.
    #[error("{0}")]
    Solver(String),
}

/// What one call to [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Time reached (s).
    pub t: f64,
    /// Newton iterations used (all substeps).
    pub newton_iters: u32,
    /// Number of substeps the step was split into (1 if not split).
    pub substeps: u32,
}

/// A rod being simulated.
pub struct Simulation {
    _private: (),
}

impl Simulation {
    /// Builds the initial state of `scene` (straight rod with R turns, at rest).
    pub fn new(_scene: &Scene) -> Result<Self, SimError> {
        unimplemented!("issue 2 in progress")
    }
    /// Advances one time step Δt with the current loading targets.
    pub fn step(&mut self) -> Result<StepReport, SimError> {
        unimplemented!()
    }
    /// The live loading targets.
    pub fn loading(&self) -> &Loading {
        unimplemented!()
    }
    /// Changes the live loading targets (takes effect at the next step).
    pub fn loading_mut(&mut self) -> &mut Loading {
        unimplemented!()
    }
    /// Changes the tension–torsion coupling k_c (takes effect at the next step).
    pub fn set_coupling(&mut self, _k_c: f64) {
        unimplemented!()
    }
    /// Observables of the current state.
    pub fn observables(&self) -> Observables {
        unimplemented!()
    }
    /// A snapshot of the current state for rendering.
    pub fn snapshot(&self) -> RodSnapshot {
        unimplemented!()
    }
    /// True when the clamps have reached their targets and the rod has come to rest.
    pub fn is_at_rest(&self) -> bool {
        unimplemented!()
    }
    /// True when the loading targets (and queue) are all reached.
    pub fn protocol_done(&self) -> bool {
        unimplemented!()
    }
    /// The scene this simulation was built from.
    pub fn scene(&self) -> &Scene {
        unimplemented!()
    }
}
