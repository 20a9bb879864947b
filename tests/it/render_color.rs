//! Colour by field: the automatic range does not magnify round-off (a floor from the field's
//! physical scale), stays symmetric for signed fields, and follows the data above the floor.

use hockle::render::color::{ColorBy, ColorRange, ColorScale};
use hockle::render::synthetic;
use std::f64::consts::PI;

#[test]
fn round_off_twist_is_not_stretched_to_full_saturation() {
    // Twist density of ~1e-5 1/m (round-off on an untwisted rod).
    let snap = synthetic::straight(1.0, 50, 3e-6);
    let s = ColorScale::resolve(ColorBy::Twist, ColorRange::Auto, &snap);
    assert!(
        (s.max - 2.0 * PI).abs() < 1e-9,
        "floor of one turn per length: {s:?}"
    );
    assert_eq!(s.min, -s.max, "symmetric");
    // The noise sits in the middle of the diverging map.
    let k3 = snap.curvature[10][2];
    let t = (k3 - s.min) / (s.max - s.min);
    assert!((t - 0.5).abs() < 1e-5, "{t}");
    // Above the floor the range is the data's.
    let twisted = synthetic::straight(1.0, 50, 3.0);
    let s = ColorScale::resolve(ColorBy::Twist, ColorRange::Auto, &twisted);
    let k3_max = twisted
        .curvature
        .iter()
        .map(|k| k[2].abs())
        .fold(0.0, f64::max);
    assert!(k3_max > 4.0 * PI, "{k3_max}");
    assert!((s.max - k3_max).abs() < 1e-9 && s.min == -s.max, "{s:?}");
    // Bending: one turn per length too.
    let s = ColorScale::resolve(ColorBy::Bending, ColorRange::Auto, &snap);
    assert!(s.min == 0.0 && (s.max - 2.0 * PI).abs() < 1e-9, "{s:?}");
}

#[test]
fn round_off_tension_and_energy_get_floors_from_the_stiffness() {
    let a = 6.872_233_929_727_673e-5; // Table 1, N m²
    let l = 1.0;
    let mut snap = synthetic::straight(l, 50, 0.0);
    // A uniform energy density S with the matching normalized U = E L / (4π² A).
    let density = 1e-6;
    snap.energy_density = vec![density; snap.centerline.len()];
    snap.observables.strain_energy = density * l * l / (4.0 * PI * PI * a);
    for (i, f) in snap.internal_force.iter_mut().enumerate() {
        f[2] = if i % 2 == 0 { 3.6e-7 } else { -3.6e-7 };
    }
    let s = ColorScale::resolve(ColorBy::Tension, ColorRange::Auto, &snap);
    let euler = 4.0 * PI * PI * a / (l * l);
    assert!((s.max - 0.1 * euler).abs() < 1e-9 * euler, "{s:?}");
    assert_eq!(s.min, -s.max);
    let s = ColorScale::resolve(ColorBy::Energy, ColorRange::Auto, &snap);
    assert!(
        s.min == 0.0 && (s.max - 2.0 * PI * PI * a).abs() < 1e-9,
        "{s:?}"
    );
    // A locked range is left alone.
    let s = ColorScale::resolve(ColorBy::Tension, ColorRange::Fixed(-1e-7, 2e-7), &snap);
    assert_eq!((s.min, s.max), (-1e-7, 2e-7));
}
