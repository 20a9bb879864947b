//! Colour-by modes: which per-node quantity of the snapshot colours the tube, its range, and
//! the colour maps (sequential for magnitudes, diverging for signed quantities).

use hockle_core::snapshot::RodSnapshot;

/// What the tube's colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ColorBy {
    /// One plain colour.
    #[default]
    Plain,
    /// Bending curvature |(κ1, κ2)| (1/m).
    Bending,
    /// Twist density κ3 (1/m), signed.
    Twist,
    /// Strain-energy density S_e (J/m).
    Energy,
    /// Tension f3 (N), signed (tension positive).
    Tension,
}

impl ColorBy {
    /// Every mode, in menu order.
    pub const ALL: [ColorBy; 5] = [
        ColorBy::Plain,
        ColorBy::Bending,
        ColorBy::Twist,
        ColorBy::Energy,
        ColorBy::Tension,
    ];

    /// Menu label with the unit.
    pub fn label(self) -> &'static str {
        match self {
            ColorBy::Plain => "plain",
            ColorBy::Bending => "bending |κ1,κ2| (1/m)",
            ColorBy::Twist => "twist density κ3 (1/m)",
            ColorBy::Energy => "strain-energy density (J/m)",
            ColorBy::Tension => "tension f3 (N)",
        }
    }

    /// True for signed quantities (diverging map, range symmetric about 0).
    pub fn is_signed(self) -> bool {
        matches!(self, ColorBy::Twist | ColorBy::Tension)
    }

    /// The quantity at node `i` of `snap` (0 for [`ColorBy::Plain`] or a missing entry).
    pub fn value(self, snap: &RodSnapshot, i: usize) -> f64 {
        match self {
            ColorBy::Plain => 0.0,
            ColorBy::Bending => snap.curvature.get(i).map_or(0.0, |k| k[0].hypot(k[1])),
            ColorBy::Twist => snap.curvature.get(i).map_or(0.0, |k| k[2]),
            ColorBy::Energy => snap.energy_density.get(i).copied().unwrap_or(0.0),
            ColorBy::Tension => snap.internal_force.get(i).map_or(0.0, |f| f[2]),
        }
    }
}

impl ColorBy {
    /// The smallest half-range (signed modes) or maximum (magnitudes) an automatic range
    /// takes, from the field's physical scale, so round-off is not stretched to full
    /// saturation: one turn per rod length (2π/L) for bending and twist; the bending energy
    /// density of that curvature, 2π²A/L², for the strain-energy density; a tenth of the
    /// Euler load 4π²A/L² for the tension. The bending stiffness A is read from the
    /// snapshot's own normalization (U = E L / (4π² A), E = ∫ S_e ds); while the rod holds
    /// no strain energy the energy and tension modes have no floor. 0 for
    /// [`ColorBy::Plain`].
    pub fn physical_floor(self, snap: &RodSnapshot) -> f64 {
        let l = snap.length_m;
        if !(l.is_finite() && l > 0.0) {
            return 0.0;
        }
        let stiffness = || {
            let e = snap.integrated_energy_j()?;
            let u = snap.observables.strain_energy;
            let a = e * l / (4.0 * std::f64::consts::PI.powi(2) * u);
            (u.abs() > 1e-9 && a.is_finite() && a > 0.0).then_some(a)
        };
        let pi = std::f64::consts::PI;
        match self {
            ColorBy::Plain => 0.0,
            ColorBy::Bending | ColorBy::Twist => 2.0 * pi / l,
            ColorBy::Energy => stiffness().map_or(0.0, |a| 2.0 * pi * pi * a / (l * l)),
            ColorBy::Tension => stiffness().map_or(0.0, |a| 0.1 * 4.0 * pi * pi * a / (l * l)),
        }
    }
}

/// How the colour range is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ColorRange {
    /// From the snapshot's own minimum and maximum (symmetric about 0 for signed modes),
    /// widened to the field's [`ColorBy::physical_floor`].
    #[default]
    Auto,
    /// A fixed range (min, max) in the mode's unit.
    Fixed(f64, f64),
}

/// The resolved colour scale of one frame: what the colour bar shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorScale {
    /// The mode.
    pub mode: ColorBy,
    /// Value at the low end of the bar (mode's unit).
    pub min: f64,
    /// Value at the high end of the bar (mode's unit).
    pub max: f64,
}

impl ColorScale {
    /// Resolves `range` for `mode` on `snap`.
    pub fn resolve(mode: ColorBy, range: ColorRange, snap: &RodSnapshot) -> Self {
        let (min, max) = match range {
            ColorRange::Fixed(a, b) => (a.min(b), a.max(b)),
            ColorRange::Auto => {
                let n = snap.centerline.len();
                let mut lo = f64::INFINITY;
                let mut hi = f64::NEG_INFINITY;
                for i in 0..n {
                    let v = mode.value(snap, i);
                    if v.is_finite() {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
                let floor = mode.physical_floor(snap);
                if !lo.is_finite() {
                    (0.0, floor.max(1.0))
                } else if mode.is_signed() {
                    let m = lo.abs().max(hi.abs()).max(floor);
                    (-m, m)
                } else {
                    (lo.min(0.0), hi.max(floor))
                }
            }
        };
        // A degenerate range would divide by zero; widen it around its value.
        let (min, max) = if (max - min).abs() < 1e-12 * (1.0 + max.abs()) {
            let pad = 1e-9_f64.max(max.abs() * 1e-3);
            (min - pad, max + pad)
        } else {
            (min, max)
        };
        ColorScale { mode, min, max }
    }

    /// Linear RGB colour of value `v`.
    pub fn color(&self, v: f64) -> [f32; 3] {
        if self.mode == ColorBy::Plain {
            return PLAIN;
        }
        let t = ((v - self.min) / (self.max - self.min)).clamp(0.0, 1.0) as f32;
        self.color_at(t)
    }

    /// Linear RGB colour at fraction `t` ∈ [0, 1] of the bar.
    pub fn color_at(&self, t: f32) -> [f32; 3] {
        match self.mode {
            ColorBy::Plain => PLAIN,
            m if m.is_signed() => sample(&DIVERGING, t),
            _ => sample(&SEQUENTIAL, t),
        }
    }
}

/// The plain tube colour (linear RGB): a warm orange.
pub const PLAIN: [f32; 3] = [0.80, 0.32, 0.06];

/// Sequential map (viridis-like), sRGB-encoded stops.
const SEQUENTIAL: [[f32; 3]; 6] = [
    [0.267, 0.005, 0.329],
    [0.254, 0.265, 0.530],
    [0.164, 0.471, 0.558],
    [0.135, 0.659, 0.518],
    [0.478, 0.821, 0.319],
    [0.993, 0.906, 0.144],
];

/// Diverging map (blue–white–red), sRGB-encoded stops.
const DIVERGING: [[f32; 3]; 5] = [
    [0.230, 0.299, 0.754],
    [0.552, 0.690, 0.996],
    [0.865, 0.865, 0.865],
    [0.958, 0.604, 0.484],
    [0.706, 0.016, 0.150],
];

fn sample(stops: &[[f32; 3]], t: f32) -> [f32; 3] {
    let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let a = stops[i];
    let b = stops[i + 1];
    let mut out = [0.0; 3];
    for c in 0..3 {
        out[c] = srgb_to_linear(a[c] + (b[c] - a[c]) * f);
    }
    out
}

/// sRGB transfer function, decoding (0..1 → 0..1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encoding (0..1 → 0..1).
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
