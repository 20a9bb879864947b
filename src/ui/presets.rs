//! The scene picker's source of presets.
//!
//! TO SWITCH when `hockle::scenario::{Scene::preset, PRESET_NAMES}` land (scenario branch):
//! replace the bodies of [`preset_names`] and [`preset`] by `scenario::PRESET_NAMES` and
//! `Scene::preset(name).map_err(|e| e.to_string())`, and delete `LOCAL_PRESETS`. Until then a
//! local list builds the paper's cases (DESIGN.md §5) from the Table-1 defaults.

use crate::rod::DisturbanceKind;
use crate::scenario::Scene;

/// Local stand-in for `scenario::PRESET_NAMES`.
const LOCAL_PRESETS: &[&str] = &["default", "fig4", "fig6", "fig7", "fig8a", "fig8b", "fig10"];

/// Names the picker offers.
pub fn preset_names() -> &'static [&'static str] {
    LOCAL_PRESETS
}

/// The scene of preset `name`.
///
/// # Errors
/// An unknown name.
pub fn preset(name: &str) -> Result<Scene, String> {
    let mut s = Scene {
        name: name.to_string(),
        ..Scene::default()
    };
    match name {
        "default" => {}
        "fig4" => s.disturbance.kind = DisturbanceKind::Planar,
        "fig6" => {}
        "fig7" => s.loading.twist_turns = 1.0,
        "fig8a" | "fig8b" => {
            s.loading.rate_m_per_s = 5e-2;
            s.loading.return_sweep = true;
            s.loading.twist_turns = if name == "fig8b" { 1.0 } else { 0.0 };
        }
        "fig10" => s.rod.coupling = 0.1,
        _ => return Err(format!("unknown preset {name:?}; known: {LOCAL_PRESETS:?}")),
    }
    Ok(s)
}
