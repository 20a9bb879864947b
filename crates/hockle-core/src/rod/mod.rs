//! The rod model: material and inertial properties along the arc length (paper §2.1,
//! eq. 1–5), tension–torsion coupling (eq. 19–20), external loads (Appendix 1 eq. 23–27, Appendix 5) and the
//! discrete state `Y = {v, ω, κ, f}` at the grid nodes.

pub mod constitutive;
pub mod loads;
pub mod params;
pub mod profile;
pub mod state;

pub use constitutive::Constitutive;
pub use loads::{BOLTZMANN, Disturbance, DisturbanceKind, DragModel, Fluid, StokesDrag, Thermal};
pub use params::{InertiaModel, RodError, RodParams};
pub use profile::Profile;
pub use state::{NodeState, RodState};
