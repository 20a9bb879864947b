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

/// What to watch for in preset `name`: a short text for the scene panel (the numbers are
/// those of the presets' runs and equilibrium branches). `None` for a scene that is not a
/// preset.
pub fn teaching_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "default" | "fig6" => {
            "R = 0, slow compression, a tiny 3-D disturbance. The rod buckles in its plane at \
             once (P ≈ −1: the Euler load). At d ≈ 0.56 the planar shape can leave the plane \
             (the triangle on the P–d plot). By d = 1 it is a circular loop: the writhe Wr \
             reaches ±1 turn and Tw = −Wr, bending energy traded for torsion (energy plot)."
        }
        "fig4" => {
            "R = 0, disturbance in one plane only: the rod never leaves it (Wr stays 0). P \
             follows the clamped elastica, curve 1, for d < 1, then the rod passes through \
             figure-eight shapes onto the second mode, curve 2."
        }
        "fig7" => {
            "R = 1 turn of twist. The rod buckles at once into a small helix: Wr grows while \
             Tw falls, Lk = Tw + Wr stays 1. The helix widens and joins the planar loop at \
             the triangle (d ≈ 0.68); near d = 1 it is a circular loop without twist \
             (Tw ≈ 0, Wr ≈ 1). Tick \"and back\" and press Sweep to see it pop out on the way \
             back."
        }
        "fig8a" => {
            "R = 0 at a fast clamp (5e-2 m/s), up to d = 1.9 and back. On the way up the rod \
             leaves the plane late, well past the triangle at d ≈ 0.56: a jump near \
             d ≈ 0.73 (asterisk). On the way down the spatial loop returns smoothly: the up \
             and down traces differ (hysteresis)."
        }
        "fig8b" => {
            "R = 1 at a fast clamp, up to d = 1.9 and back. Up, the helix passes smoothly into \
             the planar loop; down, the loop pops out to the spatial form late, near \
             d ≈ 0.6 (asterisk): hysteresis the other way round from fig8a."
        }
        "fig10" => {
            "R = 0 with tension–torsion coupling k_c = 0.1 (a chiral rod): compression induces \
             an end torque at once (T = −k_c (C/A) P), so the loop turns out of the plane from \
             the start: watch the loop angle φ grow with d."
        }
        "plectoneme" => {
            "A thick tube (D = L/50) twisted by R = 4 turns, self-contact on. It buckles into \
             a helix, then pops out a loop near d ≈ 0.27; the loop winds into a two-strand \
             ply, a plectoneme, held apart by 100+ contacts (the readouts): twist turns into \
             writhe and Tw + Wr stays 4. Untick self-contact and the loop passes through \
             itself. The moving clamp sits 1.5 D off the axis, so at d = 1 the clamps pass \
             each other; their bodies (grey) keep the ply from slipping off over them, and \
             the ply winds on to d = 1.5."
        }
        "dna" => {
            "300 nm of DNA in water at 300 K, overdamped, with thermal kicks: it never rests. \
             Turn the bead (twist) past ≈ 0.75 turn and the fluctuating rod buckles into a \
             loop; the kicks set it off earlier and at random."
        }
        "seabed" => {
            "A cable lying on the sea floor between two clamps, twisted by R = 3 turns and \
             slackened. It first winds gently along the floor, then near d ≈ 0.37 snaps into a \
             loop that stands up and touches itself: a hockle (Wr jumps, contacts appear, the \
             floor force drops). Near d ≈ 0.5 the loop winds a second time; Tw + Wr stays 3."
        }
        "intertwining" => {
            "A thick tube slackened and twisted steadily at one end, self-contact on. It goes \
             from straight through a helix (Wr grows slowly), collapses near t ≈ 17 s into a \
             loop that touches itself, then intertwines: the contacts grow from ~50 to 150 \
             while twist keeps coming in at the clamp."
        }
        "cable" => {
            "A marine cable hung between two clamps in sea water, in a current that slows \
             with depth, with 2.5 turns of twist. Slackened, it sags under its weight and \
             bows downstream; near d ≈ 0.42 the twist pops out a loop (Tw falls, Wr jumps \
             by ~0.5) that closes on itself: a hockle held by a few contacts."
        }
        _ => return None,
    })
}
