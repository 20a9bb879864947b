//! Linear elastic constitutive law q = B(κ − κ0) (eq. 1, 5) with tension–torsion coupling
//! q3 = C(κ3 − κ03 − C5 f3) (eq. 19–20), sampled once at the grid nodes.

use super::params::RodParams;
use nalgebra::Vector3;

/// Stiffness, inertia and intrinsic curvature sampled at the nodes `s_i = iΔs`, so that the
/// step loop reads arrays instead of evaluating profiles.
#[derive(Clone, Debug)]
pub struct Constitutive {
    /// Diagonal bending/torsion stiffness (A1, A2, C) at each node (N m²).
    pub stiffness: Vec<Vector3<f64>>,
    /// Intrinsic curvature κ0 at each node (1/m).
    pub kappa0: Vec<Vector3<f64>>,
    /// Mass per length at each node (kg/m).
    pub mass: Vec<f64>,
    /// Principal inertias per length (I1, I2, I3) at each node (kg m).
    pub inertia: Vec<Vector3<f64>>,
    /// Dimensional coupling C5 (1/N), eq. 20.
    pub c5: f64,
}

impl Constitutive {
    /// Samples `rod` at its N + 1 nodes.
    pub fn new(rod: &RodParams) -> Self {
        Self::sampled(rod, (0..rod.intervals + 1).map(|i| rod.s_node(i)))
    }

    /// Samples `rod` at the N interval midpoints `s_{j+½}` (the fourth-order rows'
    /// collocation points besides the nodes).
    pub fn at_midpoints(rod: &RodParams) -> Self {
        let half = 0.5 * rod.ds();
        Self::sampled(rod, (0..rod.intervals).map(|i| rod.s_node(i) + half))
    }

    /// Samples `rod` at the arc lengths `at` (m).
    fn sampled(rod: &RodParams, at: impl ExactSizeIterator<Item = f64>) -> Self {
        let n = at.len();
        let mut c = Constitutive {
            stiffness: Vec::with_capacity(n),
            kappa0: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            inertia: Vec::with_capacity(n),
            c5: rod.coupling_c5(),
        };
        for s in at {
            c.stiffness.push(Vector3::new(
                rod.bending_stiffness_1.at(s),
                rod.bending_stiffness_2.at(s),
                rod.torsional_stiffness.at(s),
            ));
            c.kappa0.push(Vector3::new(
                rod.intrinsic_curvature[0].at(s),
                rod.intrinsic_curvature[1].at(s),
                rod.intrinsic_curvature[2].at(s),
            ));
            c.mass.push(rod.mass_per_length.at(s));
            c.inertia.push(Vector3::new(
                rod.inertia[0].at(s),
                rod.inertia[1].at(s),
                rod.inertia[2].at(s),
            ));
        }
        c
    }

    /// Internal moment q (N m, body components) at node `i` for curvature `kappa` (1/m) and
    /// internal force `force` (N).
    #[inline]
    pub fn moment(&self, i: usize, kappa: &Vector3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
        let b = &self.stiffness[i];
        let k0 = &self.kappa0[i];
        Vector3::new(
            b.x * (kappa.x - k0.x),
            b.y * (kappa.y - k0.y),
            b.z * (kappa.z - k0.z - self.c5 * force.z),
        )
    }

    /// Strain energy density split into (bending, torsion) (J/m) at node `i`:
    /// ½(A1 Δκ1² + A2 Δκ2²) and ½ q3²/C.
    pub fn energy_density(
        &self,
        i: usize,
        kappa: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> (f64, f64) {
        let q = self.moment(i, kappa, force);
        let b = &self.stiffness[i];
        let bending = 0.5 * (q.x * q.x / b.x + q.y * q.y / b.y);
        let torsion = 0.5 * q.z * q.z / b.z;
        (bending, torsion)
    }
}
