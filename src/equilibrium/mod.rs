//! Equilibria of the clamped rod: the static form of the paper's equations (eq. 6–7 with
//! v = ω = 0, constitutive law eq. 1, 5, 19), traced over the end shortening d by
//! pseudo-arclength continuation, with a stability index per point and the bifurcation
//! points where branches meet (the red curves of the paper's Fig. 4, 6, 7, 8, which the
//! paper takes from its ref. 21).

/// One equilibrium on a branch, normalized as the dynamic observables (eq. 13, 15, 16, 22).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchPoint {
    /// End shortening d (fraction of L).
    pub d: f64,
    /// End tension P = f3(0) L²/(4π²A), tension positive (eq. 13).
    pub p: f64,
    /// End torque T = q3(0) L/(2πA) (eq. 15).
    pub t: f64,
    /// Strain energy U = L/(4π²A) ∫ S_e ds (eq. 16).
    pub u: f64,
    /// Bending part of U.
    pub u_b: f64,
    /// Torsion part of U.
    pub u_t: f64,
    /// Loop angle φ (eq. 22, rad).
    pub phi: f64,
    /// Twist Tw (turns).
    pub tw: f64,
    /// Writhe Wr (turns), followed continuously along the branch.
    pub wr: f64,
    /// Number of unstable directions (conjugate points in (0, L)); 0 means stable.
    pub unstable_modes: u32,
}

impl BranchPoint {
    /// True when the equilibrium has no unstable direction.
    pub fn stable(&self) -> bool {
        self.unstable_modes == 0
    }
}

/// A branch of equilibria, points in continuation order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Branch {
    /// The paper's label: "1", "2" (planar modes) or "O" (out of plane).
    pub label: String,
    /// The points in order along the branch.
    pub points: Vec<BranchPoint>,
}

/// What happens at a special point of a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecialKind {
    /// Two branches meet; the stability changes without a turn in d (the paper's triangle).
    Bifurcation,
    /// The branch turns back in d (limit point).
    Fold,
}

/// A located bifurcation or fold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecialPoint {
    /// Bifurcation or fold.
    pub kind: SpecialKind,
    /// Index into [`BranchSet::branches`] of the branch it was found on.
    pub branch: usize,
    /// The equilibrium there.
    pub point: BranchPoint,
}

/// Every branch traced for one rod and twist, with the special points found on them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BranchSet {
    /// The branches.
    pub branches: Vec<Branch>,
    /// Bifurcations and folds.
    pub special: Vec<SpecialPoint>,
}
