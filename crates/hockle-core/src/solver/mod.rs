//! The implicit solver (paper §3): centred box scheme in space, first-order
//! generalized-α in time, one damped Newton over the whole grid per step with an analytic
//! Jacobian and a block LU ([`abd`]; [`banded`] is the reference). See `docs/numerics.md`
//! for the discrete equations.

pub mod abd;
pub mod banded;
pub mod closure;
pub mod contact_step;
#[cfg(test)]
mod dense_reference;
pub mod discretization;
pub mod ends;
pub mod floor_step;
pub mod generalized_alpha;
pub mod hermite_simpson;
pub mod numerics;
pub mod prediction;
pub mod step_control;
pub mod stepper;

pub use ends::{EndCondition, Ends};
pub use generalized_alpha::GeneralizedAlpha;
pub use numerics::{DtMode, LinearSolver, Numerics, SpaceOrder};
pub use stepper::{ClampMotion, FailureCause, RodSolver, SolverStats};
