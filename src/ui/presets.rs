//! The scene picker's source of presets: the scenes in `assets/presets/`.

use crate::scenario::{PRESET_NAMES, Scene};

/// Names the picker offers.
pub fn preset_names() -> &'static [&'static str] {
    PRESET_NAMES
}

/// The scene of preset `name`.
///
/// # Errors
/// An unknown name, or a preset that does not parse (a message naming the key).
pub fn preset(name: &str) -> Result<Scene, String> {
    Scene::preset(name).map_err(|e| e.to_string())
}
