//! Scenes: a rod, its surroundings, a loading protocol and numerics, read from TOML
//! (DESIGN.md §5) with the paper's Table 1 as defaults; presets for the paper's figures.

use crate::rod::{Disturbance, Fluid, RodParams};
use crate::solver::Numerics;

/// The loading protocol of the moving clamp.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadingSpec {
    /// Initial twist R carried by the straight rod (full turns).
    pub twist_turns: f64,
    /// End-shortening rate |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Final end shortening d_end (normalized by L) of the sweep.
    pub d_end: f64,
    /// Sweep back to d = 0 after reaching d_end.
    pub return_sweep: bool,
    /// Time the clamp is held at rest before it starts to move (s).
    pub hold_s: f64,
    /// Rate at which the moving clamp turns toward a changed twist target (turns/s).
    pub twist_rate_turns_per_s: f64,
}

impl Default for LoadingSpec {
    fn default() -> Self {
        LoadingSpec {
            twist_turns: 0.0,
            rate_m_per_s: 5e-3,
            d_end: 1.9,
            return_sweep: false,
            hold_s: 0.0,
            twist_rate_turns_per_s: 0.1,
        }
    }
}

/// A whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Human-readable name (preset name or file stem).
    pub name: String,
    /// The rod.
    pub rod: RodParams,
    /// Surrounding fluid (Morison drag); `None` means no drag work at all.
    pub fluid: Option<Fluid>,
    /// The random disturbance flow (needs a fluid to act).
    pub disturbance: Disturbance,
    /// The loading protocol.
    pub loading: LoadingSpec,
    /// Discretization and solver settings.
    pub numerics: Numerics,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "default".into(),
            rod: RodParams::default(),
            fluid: Some(Fluid::default()),
            disturbance: Disturbance::default(),
            loading: LoadingSpec::default(),
            numerics: Numerics::default(),
        }
    }
}
