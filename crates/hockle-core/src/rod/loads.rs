//! External loads: Morison drag from a far-field flow (eq. 23, Appendix 1) and the minute
//! random disturbance flow of Appendix 5.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Surrounding fluid for the Morison drag law (eq. 23).
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    /// Fluid density ρ_f (kg/m³).
    pub density: f64,
    /// Normal (form) drag coefficient C_n (–).
    pub normal_drag: f64,
    /// Tangential (skin friction) drag coefficient C_t (–).
    pub tangential_drag: f64,
    /// Uniform far-field current, inertial components (m/s).
    pub current: Vector3<f64>,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1.0,
            normal_drag: 0.1,
            tangential_drag: 0.01,
            current: Vector3::zeros(),
        }
    }
}

impl Fluid {
    /// Morison drag per unit length (N/m, body components) for the flow `relative` = v_f − v
    /// (m/s, body components) on a rod of diameter `diameter_m`, with a3 = (0, 0, 1).
    #[inline]
    pub fn drag(&self, diameter_m: f64, relative: &Vector3<f64>) -> Vector3<f64> {
        let c = 0.5 * self.density * diameter_m;
        let vn = (relative.x * relative.x + relative.y * relative.y).sqrt();
        let cn = c * self.normal_drag * vn;
        let ct = c * std::f64::consts::PI * self.tangential_drag * relative.z.abs();
        Vector3::new(cn * relative.x, cn * relative.y, ct * relative.z)
    }

    /// Derivative of [`Fluid::drag`] with respect to the relative flow (N s/m²): a 3×3
    /// matrix, the normal block `c Cn (|v_n| I + v_n v_nᵀ/|v_n|)` and `2 c π Ct |v_t|`.
    #[inline]
    pub fn drag_jacobian(
        &self,
        diameter_m: f64,
        relative: &Vector3<f64>,
    ) -> nalgebra::Matrix3<f64> {
        let c = 0.5 * self.density * diameter_m;
        let vn = (relative.x * relative.x + relative.y * relative.y).sqrt();
        let mut j = nalgebra::Matrix3::zeros();
        let cn = c * self.normal_drag;
        if vn > 0.0 {
            j[(0, 0)] = cn * (vn + relative.x * relative.x / vn);
            j[(1, 1)] = cn * (vn + relative.y * relative.y / vn);
            j[(0, 1)] = cn * relative.x * relative.y / vn;
            j[(1, 0)] = j[(0, 1)];
        }
        j[(2, 2)] = 2.0 * c * std::f64::consts::PI * self.tangential_drag * relative.z.abs();
        j
    }
}

/// Which components the random disturbance flow has (Appendix 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum DisturbanceKind {
    /// No disturbance flow.
    None,
    /// Only in the inertial x–z plane, which contains the rod axis (keeps a planar rod planar).
    Planar,
    /// In all three inertial directions.
    #[default]
    Spatial,
}

impl std::str::FromStr for DisturbanceKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(DisturbanceKind::None),
            "planar" => Ok(DisturbanceKind::Planar),
            "spatial" => Ok(DisturbanceKind::Spatial),
            other => Err(format!("'{other}' is not one of planar, spatial, none")),
        }
    }
}

/// The minute random far-field flow of Appendix 5: each component uniform in
/// `[-amplitude/2, +amplitude/2]` (m/s), drawn anew at every node and time step.
#[derive(Clone, Debug, PartialEq)]
pub struct Disturbance {
    /// Which components are drawn.
    pub kind: DisturbanceKind,
    /// Full width of the uniform distribution (m/s); the paper uses 1e-5.
    pub amplitude: f64,
    /// Seed of the random generator (reproducible runs).
    pub seed: u64,
}

impl Default for Disturbance {
    fn default() -> Self {
        Disturbance {
            kind: DisturbanceKind::Spatial,
            amplitude: 1e-5,
            seed: 1,
        }
    }
}
