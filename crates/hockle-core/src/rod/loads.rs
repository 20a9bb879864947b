//! External loads of Appendix 1 and 5: Morison drag from a far-field flow (eq. 23), added
//! mass (eq. 24), buoyant weight under gravity (eq. 25), Stokes drag and rotational drag
//! (eq. 26–27), and the minute random disturbance flow of Appendix 5. How they enter the
//! implicit step, with their Jacobians, is docs/numerics.md §12.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which drag law the fluid exerts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DragModel {
    /// Quadratic form and skin-friction drag, eq. 23 (high Reynolds number: cables).
    #[default]
    Morison,
    /// Linear slender-body drag and rotational drag, eq. 26–27 (low Reynolds number: DNA).
    Stokes,
}

impl DragModel {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            DragModel::Morison => "morison",
            DragModel::Stokes => "stokes",
        }
    }
}

impl std::str::FromStr for DragModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "morison" => Ok(DragModel::Morison),
            "stokes" => Ok(DragModel::Stokes),
            other => Err(format!("'{other}' is not one of morison, stokes")),
        }
    }
}

/// Resistance coefficients of the Stokes drag law (eq. 26–27), per unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StokesDrag {
    /// ξ_n, force per length per normal relative speed (N s/m²).
    pub normal: f64,
    /// ξ_t, force per length per tangential relative speed (N s/m²).
    pub tangential: f64,
    /// ξ_bending, moment per length per normal relative angular velocity (N s).
    pub bending: f64,
    /// ξ_torsional, moment per length per axial relative angular velocity (N s).
    pub torsional: f64,
}

impl StokesDrag {
    /// The coefficients of a straight cylinder of length `length_m` (m) and diameter
    /// `diameter_m` (m) in a fluid of viscosity `viscosity` (Pa s), docs/numerics.md §12.1:
    /// translation by Tirado & García de la Torre (J. Chem. Phys. 71, 2581 (1979); 73, 1986
    /// (1980)), ξ_t = 2πη/(ln p − 0.207 + 0.980/p − 0.133/p²) and
    /// ξ_n = 4πη/(ln p + 0.839 + 0.185/p + 0.233/p²), p = L/D (the slender-body results of
    /// Batchelor 1970 and Cox 1970, ξ_n ≈ 2ξ_t ≈ 4πη/ln p, with end corrections); rotation
    /// about the axis by the exact torque on a spinning infinite cylinder,
    /// ξ_torsional = πηD² (4πηa², Lamb); about a normal axis the same value (an
    /// order-of-magnitude choice: slender-body theory puts that dissipation into ξ_n).
    pub fn slender_cylinder(viscosity: f64, length_m: f64, diameter_m: f64) -> Self {
        let p = length_m / diameter_m;
        let lnp = p.ln();
        let tangential = 2.0 * PI * viscosity / (lnp - 0.207 + 0.980 / p - 0.133 / (p * p));
        let normal = 4.0 * PI * viscosity / (lnp + 0.839 + 0.185 / p + 0.233 / (p * p));
        let torsional = PI * viscosity * diameter_m * diameter_m;
        StokesDrag {
            normal,
            tangential,
            bending: torsional,
            torsional,
        }
    }

    /// The translational resistance matrix diag(ξ_n, ξ_n, ξ_t) (N s/m², body components).
    pub fn force_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(self.normal, self.normal, self.tangential))
    }

    /// The rotational resistance matrix diag(ξ_b, ξ_b, ξ_tors) (N s, body components).
    pub fn moment_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(self.bending, self.bending, self.torsional))
    }
}

/// Surrounding fluid: its drag law (Morison, eq. 23, or Stokes, eq. 26–27), added mass
/// (eq. 24), buoyancy (eq. 25) and a far-field current.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    /// Fluid density ρ_f (kg/m³).
    pub density: f64,
    /// Normal (form) drag coefficient C_n of the Morison law (–).
    pub normal_drag: f64,
    /// Tangential (skin friction) drag coefficient C_t of the Morison law (–).
    pub tangential_drag: f64,
    /// Far-field current at the origin (the fixed end's starting position), inertial
    /// components (m/s).
    pub current: Vector3<f64>,
    /// Velocity gradient G of the current (1/s): the far-field flow at the inertial position
    /// x is `current + G x` (a sheared current; zero: uniform). Row i holds ∂u_i/∂x_j.
    pub current_gradient: Matrix3<f64>,
    /// Which drag law acts.
    pub model: DragModel,
    /// Dynamic viscosity η (Pa s), for the Stokes coefficients.
    pub viscosity: f64,
    /// Stokes coefficients given directly (ξ_n, ξ_t in N s/m², ξ_bending, ξ_torsional in
    /// N s); `None` each: from the viscosity by [`StokesDrag::slender_cylinder`].
    pub resistance: [Option<f64>; 4],
    /// Added-mass coefficient C_a (–): m_a = C_a ρ_f πD²/4 acts on the normal acceleration
    /// (eq. 24).
    pub added_mass: f64,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1.0,
            normal_drag: 0.1,
            tangential_drag: 0.01,
            current: Vector3::zeros(),
            current_gradient: Matrix3::zeros(),
            model: DragModel::Morison,
            viscosity: 1.0e-3,
            resistance: [None; 4],
            added_mass: 0.0,
        }
    }
}

impl Fluid {
    /// The Stokes coefficients for a rod of length `length_m` and diameter `diameter_m`
    /// (m): those given directly, the others from the viscosity.
    pub fn stokes_drag(&self, length_m: f64, diameter_m: f64) -> StokesDrag {
        let from = StokesDrag::slender_cylinder(self.viscosity, length_m, diameter_m);
        let [n, t, b, r] = self.resistance;
        StokesDrag {
            normal: n.unwrap_or(from.normal),
            tangential: t.unwrap_or(from.tangential),
            bending: b.unwrap_or(from.bending),
            torsional: r.unwrap_or(from.torsional),
        }
    }

    /// Added mass per length m_a = C_a ρ_f πD²/4 (kg/m) for a rod of diameter `diameter_m` (m).
    pub fn added_mass_per_length(&self, diameter_m: f64) -> f64 {
        self.added_mass * self.density * PI * diameter_m * diameter_m / 4.0
    }

    /// Mass of fluid displaced per length ρ_f πD²/4 (kg/m), the buoyancy of eq. 25.
    pub fn displaced_mass_per_length(&self, diameter_m: f64) -> f64 {
        self.density * PI * diameter_m * diameter_m / 4.0
    }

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

/// The Boltzmann constant k_B (J/K, exact in the 2019 SI).
pub const BOLTZMANN: f64 = 1.380649e-23;

/// Thermal (Langevin) forces and moments at a temperature (`[thermal]`, Appendix 1 A.2;
/// docs/numerics.md §14): white noise whose strength the Stokes drag sets by
/// fluctuation–dissipation. A zero temperature is no thermal forcing at all.
#[derive(Clone, Debug, PartialEq)]
pub struct Thermal {
    /// Temperature T (K); 0: off.
    pub temperature_k: f64,
    /// Seed of the noise's random stream (reproducible runs).
    pub seed: u64,
}

impl Default for Thermal {
    fn default() -> Self {
        Thermal {
            temperature_k: 0.0,
            seed: 1,
        }
    }
}

impl Thermal {
    /// Whether thermal forces act (T > 0).
    pub fn is_on(&self) -> bool {
        self.temperature_k > 0.0
    }

    /// k_B T (J).
    pub fn energy_j(&self) -> f64 {
        BOLTZMANN * self.temperature_k
    }
}
