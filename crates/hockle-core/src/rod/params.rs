//! Rod parameters (paper Table 1 defaults) and their validation.

use super::profile::Profile;
use std::f64::consts::PI;

/// Why a set of rod parameters was refused; names the field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RodError {
    /// A field holds a value that is not allowed.
    #[error("rod.{field}: {reason}")]
    Invalid {
        /// The field's name, as in the scene file.
        field: &'static str,
        /// Why it was refused.
        reason: String,
    },
}

fn invalid(field: &'static str, reason: impl Into<String>) -> RodError {
    RodError::Invalid {
        field,
        reason: reason.into(),
    }
}

/// Material, inertial and geometric properties of an inextensible Kirchhoff rod.
///
/// All per-length quantities are SI per metre of arc length. Defaults are the paper's
/// Table 1 (clamped benchmark rod, L = 1 m, D = 1 mm, A/C = 1.4).
#[derive(Clone, Debug, PartialEq)]
pub struct RodParams {
    /// Rod length L (m).
    pub length_m: f64,
    /// Number of grid intervals N (Δs = L / N).
    pub intervals: usize,
    /// Rod diameter D (m), used by the drag law (eq. 23).
    pub diameter_m: f64,
    /// Bending stiffness about a1, A1(s) (N m²).
    pub bending_stiffness_1: Profile,
    /// Bending stiffness about a2, A2(s) (N m²).
    pub bending_stiffness_2: Profile,
    /// Torsional stiffness C(s) (N m²).
    pub torsional_stiffness: Profile,
    /// Mass per unit length m(s) (kg/m).
    pub mass_per_length: Profile,
    /// Principal mass moments of inertia per unit length I1, I2, I3 (kg m).
    pub inertia: [Profile; 3],
    /// Intrinsic curvature and twist κ0(s) in body components (1/m).
    pub intrinsic_curvature: [Profile; 3],
    /// Tension–torsion coupling factor k_c (dimensionless, eq. 20); k_c > 0 left-handed.
    pub coupling: f64,
    /// Whether the rod has inertia (`rod.inertia_model`): `Full` (mass, rotary inertia and
    /// added mass in the momentum rows) or `None`, the overdamped rod of DNA whose elastic
    /// forces the Stokes drag balances (docs/numerics.md §14).
    pub inertia_model: InertiaModel,
}

/// The inertia the momentum rows carry (`rod.inertia_model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InertiaModel {
    /// Mass, rotary inertia and added mass (eq. 6–7 as written).
    #[default]
    Full,
    /// No inertia: the overdamped rod (Appendix 1 A.2: DNA's inertial times are ~10⁴ times
    /// shorter than its viscous ones). Needs Stokes drag.
    None,
}

impl InertiaModel {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            InertiaModel::Full => "full",
            InertiaModel::None => "none",
        }
    }
}

impl std::str::FromStr for InertiaModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "full" => Ok(InertiaModel::Full),
            "none" => Ok(InertiaModel::None),
            other => Err(format!("'{other}' is not one of full, none")),
        }
    }
}

impl Default for RodParams {
    fn default() -> Self {
        let a = 1.4 * PI / 64.0 * 1e-3;
        let c = PI / 64.0 * 1e-3;
        RodParams {
            length_m: 1.0,
            intervals: 100,
            diameter_m: 1e-3,
            bending_stiffness_1: a.into(),
            bending_stiffness_2: a.into(),
            torsional_stiffness: c.into(),
            mass_per_length: 7.854e-4.into(),
            inertia: [
                (PI / 64.0 * 1e-9).into(),
                (PI / 64.0 * 1e-9).into(),
                (PI / 32.0 * 1e-9).into(),
            ],
            intrinsic_curvature: [0.0.into(), 0.0.into(), 0.0.into()],
            coupling: 0.0,
            inertia_model: InertiaModel::Full,
        }
    }
}

impl RodParams {
    /// Grid spacing Δs = L / N (m).
    pub fn ds(&self) -> f64 {
        self.length_m / self.intervals as f64
    }

    /// Arc length of node `i` (m).
    pub fn s_node(&self, i: usize) -> f64 {
        i as f64 * self.ds()
    }

    /// Reference bending stiffness A used by the paper's normalizations (eq. 13, 15, 16, 20):
    /// the mean of A1 and A2 at mid-length (N m²).
    pub fn reference_bending_stiffness(&self) -> f64 {
        let s = 0.5 * self.length_m;
        0.5 * (self.bending_stiffness_1.at(s) + self.bending_stiffness_2.at(s))
    }

    /// Reference torsional stiffness C at mid-length (N m²).
    pub fn reference_torsional_stiffness(&self) -> f64 {
        self.torsional_stiffness.at(0.5 * self.length_m)
    }

    /// The dimensional coupling C5 = k_c L / (2π A) (1/N), eq. 20.
    pub fn coupling_c5(&self) -> f64 {
        self.coupling * self.length_m / (2.0 * PI * self.reference_bending_stiffness())
    }

    /// Checks every field; the error names the first bad one and why.
    pub fn validate(&self) -> Result<(), RodError> {
        if !(self.length_m.is_finite() && self.length_m > 0.0) {
            return Err(invalid(
                "length",
                format!("{} must be a positive length in m", self.length_m),
            ));
        }
        if self.intervals < 4 {
            return Err(invalid(
                "intervals",
                format!(
                    "{} is too few; at least 4 grid intervals are needed",
                    self.intervals
                ),
            ));
        }
        if self.intervals > 100_000 {
            return Err(invalid(
                "intervals",
                format!("{} is more than the 100000 supported", self.intervals),
            ));
        }
        if !(self.diameter_m.is_finite() && self.diameter_m > 0.0) {
            return Err(invalid(
                "diameter",
                format!("{} must be a positive diameter in m", self.diameter_m),
            ));
        }
        let positive = [
            ("bending_stiffness_1", &self.bending_stiffness_1),
            ("bending_stiffness_2", &self.bending_stiffness_2),
            ("torsional_stiffness", &self.torsional_stiffness),
            ("mass_per_length", &self.mass_per_length),
            ("inertia_1", &self.inertia[0]),
            ("inertia_2", &self.inertia[1]),
            ("inertia_3", &self.inertia[2]),
        ];
        for (field, profile) in positive {
            profile
                .check(true)
                .map_err(|reason| invalid(field, reason))?;
        }
        let names = [
            "intrinsic_curvature_1",
            "intrinsic_curvature_2",
            "intrinsic_curvature_3",
        ];
        for (field, profile) in names.into_iter().zip(&self.intrinsic_curvature) {
            profile
                .check(false)
                .map_err(|reason| invalid(field, reason))?;
        }
        if !self.coupling.is_finite() {
            return Err(invalid("coupling", "must be a finite number"));
        }
        Ok(())
    }

    /// Builds N from a requested Δs, which must divide L (to 1e-9 relative).
    pub fn intervals_for_ds(length_m: f64, ds_m: f64) -> Result<usize, RodError> {
        if !(ds_m.is_finite() && ds_m > 0.0) {
            return Err(invalid(
                "ds",
                format!("{ds_m} must be a positive step in m"),
            ));
        }
        let n = length_m / ds_m;
        let rounded = n.round();
        if rounded < 1.0 || (n - rounded).abs() > 1e-9 * n.max(1.0) {
            return Err(invalid(
                "ds",
                format!("{ds_m} m does not divide the length {length_m} m into whole intervals"),
            ));
        }
        Ok(rounded as usize)
    }
}
