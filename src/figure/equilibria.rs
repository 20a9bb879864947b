//! The equilibrium branches drawn in red (or grey) behind the dynamic curves: the one call
//! into [`crate::equilibrium`] that the figures make.

use crate::equilibrium::BranchSet;

/// The equilibrium branches (with their bifurcation and fold points) of the clamped rod
/// with `twist_turns` turns of end rotation R and coupling factor k_c = `coupling`, traced
/// over the end shortening d; `reduced` asks for a coarse trace (CI). An empty set draws
/// the dynamic curves alone.
pub fn branches(twist_turns: f64, coupling: f64, reduced: bool) -> anyhow::Result<BranchSet> {
    // lead fills this in
    let _ = (twist_turns, coupling, reduced);
    Ok(BranchSet::default())
}
