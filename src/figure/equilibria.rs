//! The equilibrium branches drawn behind the dynamic curves: the one call into
//! [`crate::equilibrium`] that the figures make. Traces are cached per (R, k_c, reduced) for
//! the life of the process, so the figures of one `hockle figure all` share them.

use crate::equilibrium::{self, BranchSet, ContinuationOptions};
use crate::rod::RodParams;
use anyhow::Context;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

type Key = (u64, u64, bool);
/// A trace, computed once (the error as text, so that it can be shared).
type Slot = Arc<OnceLock<Result<BranchSet, String>>>;

/// One slot per traced case; the slot's own lock makes a second figure wait for the first
/// one's trace instead of tracing again.
fn cache() -> &'static Mutex<HashMap<Key, Slot>> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Slot>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The equilibrium branches labelled one of `labels` (the paper's "1", "2", "O"), with
/// their bifurcation and fold points, of the Table-1 rod with `twist_turns` turns of end
/// rotation R and coupling factor k_c = `coupling`, traced over the end shortening d;
/// `reduced` asks for the coarse trace (CI).
///
/// # Errors
/// When the continuation cannot start (see [`equilibrium::EquilibriumError`]).
pub fn branches(
    twist_turns: f64,
    coupling: f64,
    reduced: bool,
    labels: &[&str],
) -> anyhow::Result<BranchSet> {
    let key = (twist_turns.to_bits(), coupling.to_bits(), reduced);
    let slot = {
        let mut map = cache().lock().unwrap_or_else(|e| e.into_inner());
        Arc::clone(map.entry(key).or_default())
    };
    let all = slot.get_or_init(|| {
        let rod = RodParams {
            coupling,
            ..RodParams::default()
        };
        let opts = if reduced {
            ContinuationOptions::reduced()
        } else {
            ContinuationOptions::default()
        };
        equilibrium::trace(&rod, twist_turns, &opts)
            .map(|(set, _)| set)
            .map_err(|e| e.to_string())
    });
    let all = all
        .as_ref()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("equilibrium branches for R = {twist_turns}, k_c = {coupling}"))?;
    Ok(select(all, labels))
}

/// The branches of `set` with one of `labels`, their special points re-indexed.
fn select(set: &BranchSet, labels: &[&str]) -> BranchSet {
    let mut out = BranchSet::default();
    let mut index = vec![None; set.branches.len()];
    for (i, b) in set.branches.iter().enumerate() {
        if labels.contains(&b.label.as_str()) {
            index[i] = Some(out.branches.len());
            out.branches.push(b.clone());
        }
    }
    for s in &set.special {
        if let Some(Some(i)) = index.get(s.branch) {
            let mut s = *s;
            s.branch = *i;
            out.special.push(s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::{Branch, BranchPoint, SpecialKind, SpecialPoint};

    #[test]
    fn selection_keeps_the_special_points_of_the_kept_branches() {
        let branch = |label: &str| Branch {
            label: label.into(),
            points: vec![BranchPoint::default()],
        };
        let special = |branch| SpecialPoint {
            kind: SpecialKind::Bifurcation,
            branch,
            point: BranchPoint::default(),
        };
        let set = BranchSet {
            branches: vec![branch("1"), branch("2"), branch("O")],
            special: vec![special(0), special(1), special(2)],
        };
        let kept = select(&set, &["1", "O"]);
        assert_eq!(kept.branches.len(), 2);
        assert_eq!(kept.branches[1].label, "O");
        assert_eq!(
            kept.special.iter().map(|s| s.branch).collect::<Vec<_>>(),
            vec![0, 1]
        );
    }
}
