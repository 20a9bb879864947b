//! Scenes: a rod, its surroundings, a loading protocol and numerics, read from TOML
//! (keys in `assets/presets/default.toml`) with the paper's Table 1 as defaults; presets for the paper's figures.
//!
//! A scene file has a top-level `name` and the sections `[rod]`, `[fluid]`, `[gravity]`,
//! `[ends]`, `[disturbance]`, `[loading]` and `[numerics]`; every key is optional and defaults to Table 1
//! (`assets/presets/default.toml` lists them all with their units). Unknown keys and invalid
//! values are refused with a [`SceneError`] that names the key path and the file.

use crate::contact::ContactModel;
use crate::contact::clamp_body::ClampBodies;
use crate::contact::floor::FloorModel;
use crate::rod::{Disturbance, DragModel, Fluid, InertiaModel, RodParams, Thermal};
use crate::solver::{DtMode, EndCondition, Ends, Numerics, SpaceOrder};
use nalgebra::Vector3;

/// The loading protocol of the moving clamp.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadingSpec {
    /// Initial twist R carried by the straight rod (full turns).
    pub twist_turns: f64,
    /// End-shortening rate |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Final end shortening d_end (normalized by L) of the sweep.
    pub d_end: f64,
    /// Sweep back to d = 0 (raised to the floor, `MIN_D_TARGET` = 0.005) after reaching d_end.
    pub return_sweep: bool,
    /// Time the clamp is held at rest before it starts to move (s).
    pub hold_s: f64,
    /// Rate at which the moving clamp turns toward a changed twist target (turns/s).
    pub twist_rate_turns_per_s: f64,
    /// Twist the moving clamp turns to from the start, at `twist_rate` (full turns);
    /// `None`: it keeps the initial twist (a steady twisting-up when set).
    pub twist_target_turns: Option<f64>,
    /// Length of the run (s), for scenes whose length is not set by a clamp's travel (a
    /// cantilever); `None`: the hold and the sweeps ([`LoadingSpec::duration_s`]).
    pub duration_s: Option<f64>,
    /// Offset of the moving clamp across the clamp axis, inertial (x, y) (m): the clamps
    /// are coaxial at [0, 0] (the paper's); a tube with self-contact needs an offset of at
    /// least its diameter to pass d = 1, where coaxial clamps meet.
    pub clamp_offset_m: [f64; 2],
}

impl Default for LoadingSpec {
    fn default() -> Self {
        LoadingSpec {
            twist_turns: 0.0,
            rate_m_per_s: 5e-3,
            d_end: 1.9,
            return_sweep: false,
            hold_s: 0.0,
            twist_rate_turns_per_s: 0.1,
            twist_target_turns: None,
            duration_s: None,
            clamp_offset_m: [0.0, 0.0],
        }
    }
}

/// Self-contact of a scene (docs/numerics.md §13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSpec {
    /// Whether the rod is kept from passing through itself.
    pub self_contact: bool,
    /// Diameter of the contact tube (m); `None`: the rod's diameter.
    pub diameter_m: Option<f64>,
    /// Barrier stiffness κ_c (N/m³); `None`: from the rod ([`ContactModel::for_rod`]).
    pub stiffness: Option<f64>,
    /// Coulomb friction coefficient μ between the tube's pieces (–); 0: frictionless.
    pub friction: f64,
    /// Slip velocity ε of that friction's regularization (m/s).
    pub slip_velocity: f64,
    /// With self-contact on, whether clamps that hold the end's frame have bodies the tube
    /// cannot pass through ([`crate::contact::clamp_body`]), on grids no coarser than the
    /// tube (Δs ≤ D).
    pub clamp_bodies: bool,
    /// Whether they have them also on coarser grids (Δs > D), as pieces of tube of radius
    /// D/4 in the self-contact (docs/numerics.md §13.4); off by default: there a rod's ends
    /// run beside the other clamp's body once the clamps have passed, and with
    /// tension–torsion coupling that pressed pair sets off torsional waves the error-controlled
    /// substeps resolve at ~5e-8 s.
    pub coarse_clamp_bodies: bool,
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            self_contact: false,
            diameter_m: None,
            stiffness: None,
            friction: 0.0,
            slip_velocity: 1e-4,
            clamp_bodies: true,
            coarse_clamp_bodies: false,
        }
    }
}

impl ContactSpec {
    /// The contact model of `rod` on its grid, or `None` with contact off.
    pub fn model(&self, rod: &RodParams) -> Option<ContactModel> {
        if !self.self_contact {
            return None;
        }
        let d = self.diameter_m.unwrap_or(rod.diameter_m);
        let a = rod.reference_bending_stiffness();
        let mut model = ContactModel::for_rod(d, a, rod.ds());
        if let Some(k) = self.stiffness {
            model.stiffness = k;
        }
        model.friction = self.friction;
        model.slip_velocity = self.slip_velocity;
        Some(model)
    }

    /// The clamps' bodies for `rod` with both `ends` holding their frames, or `None` with
    /// contact or the bodies off, an end that does not hold its angle (pinned, free), or a
    /// grid coarser than the tube (Δs > D) without `coarse_clamp_bodies`
    /// (docs/numerics.md §13.4).
    pub fn clamp_bodies(&self, rod: &RodParams, ends: &Ends) -> Option<ClampBodies> {
        let d = self.diameter_m.unwrap_or(rod.diameter_m);
        if !(self.self_contact
            && self.clamp_bodies
            && ends.fixed.holds_frame()
            && ends.moving.holds_frame())
        {
            return None;
        }
        let bodies = ClampBodies::new(d, rod.reference_bending_stiffness(), rod.ds());
        (bodies.held_on_nodes(rod.ds()) || self.coarse_clamp_bodies).then_some(bodies)
    }

    fn validate(&self, rod: &RodParams) -> Result<(), InvalidField> {
        if let Some(d) = self.diameter_m
            && !(d.is_finite() && d > 0.0 && d < rod.length_m)
        {
            return Err(bad(
                "contact.diameter",
                format!("{d} must be a positive diameter in m, below the rod's length"),
            ));
        }
        if let Some(k) = self.stiffness
            && !(k.is_finite() && k > 0.0)
        {
            return Err(bad(
                "contact.stiffness",
                format!("{k} must be a positive barrier stiffness in N/m³"),
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(bad(
                "contact.friction",
                format!("{} must be a friction coefficient ≥ 0", self.friction),
            ));
        }
        if !(self.slip_velocity.is_finite() && self.slip_velocity > 0.0) {
            return Err(bad(
                "contact.slip_velocity",
                format!("{} must be a positive velocity in m/s", self.slip_velocity),
            ));
        }
        Ok(())
    }
}

/// A floor under the rod: a plane it rests and slides on (docs/numerics.md §13.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorSpec {
    /// A point of the plane (m, inertial).
    pub point: Vector3<f64>,
    /// Normal of the plane, toward the rod (inertial; normalized when used).
    pub normal: Vector3<f64>,
    /// Coulomb friction coefficient μ (–); 0: frictionless.
    pub friction: f64,
    /// Slip velocity ε of the regularized friction (m/s): below it friction is a stiff
    /// viscous stick.
    pub slip_velocity: f64,
    /// Barrier stiffness κ_f (N/m²); `None`: from the rod and its weight
    /// ([`FloorModel::new`]).
    pub stiffness: Option<f64>,
}

impl Default for FloorSpec {
    fn default() -> Self {
        FloorSpec {
            point: Vector3::zeros(),
            normal: Vector3::new(1.0, 0.0, 0.0),
            friction: 0.0,
            slip_velocity: 1e-4,
            stiffness: None,
        }
    }
}

impl FloorSpec {
    /// The floor's model for `rod` (its contact tube of diameter `diameter_m`) under
    /// `gravity` (m/s²) in `fluid` (buoyancy): the barrier carries four times the rod's
    /// largest net weight per length at half its reach.
    pub fn model(
        &self,
        rod: &RodParams,
        diameter_m: f64,
        gravity: &Vector3<f64>,
        fluid: Option<&Fluid>,
    ) -> FloorModel {
        let displaced = fluid.map_or(0.0, |f| f.displaced_mass_per_length(rod.diameter_m));
        let heaviest = (0..=rod.intervals)
            .map(|i| (rod.mass_per_length.at(i as f64 * rod.ds()) - displaced).abs())
            .fold(0.0_f64, f64::max);
        let mut model = FloorModel::new(
            self.point,
            self.normal,
            diameter_m,
            rod.reference_bending_stiffness(),
            rod.ds(),
            heaviest * gravity.norm(),
        );
        model.friction = self.friction;
        model.slip_velocity = self.slip_velocity;
        if let Some(k) = self.stiffness {
            model.stiffness = k;
        }
        model
    }

    fn validate(&self) -> Result<(), InvalidField> {
        if !self.point.iter().all(|c| c.is_finite()) {
            return Err(bad(
                "floor.point",
                "every component must be a finite position in m".into(),
            ));
        }
        if !(self.normal.iter().all(|c| c.is_finite()) && self.normal.norm() > 0.0) {
            return Err(bad(
                "floor.normal",
                "must be a finite, non-zero vector".into(),
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(bad(
                "floor.friction",
                format!("{} must be a friction coefficient ≥ 0", self.friction),
            ));
        }
        if !(self.slip_velocity.is_finite() && self.slip_velocity > 0.0) {
            return Err(bad(
                "floor.slip_velocity",
                format!("{} must be a positive velocity in m/s", self.slip_velocity),
            ));
        }
        if let Some(k) = self.stiffness
            && !(k.is_finite() && k > 0.0)
        {
            return Err(bad(
                "floor.stiffness",
                format!("{k} must be a positive barrier stiffness in N/m²"),
            ));
        }
        Ok(())
    }
}

/// A whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Human-readable name (preset name or file stem).
    pub name: String,
    /// The rod.
    pub rod: RodParams,
    /// Surrounding fluid (Morison drag); `None` means no drag work at all.
    pub fluid: Option<Fluid>,
    /// The random disturbance flow (needs a fluid to act).
    pub disturbance: Disturbance,
    /// Acceleration of gravity g, inertial components (m/s²); zero: no weight (eq. 25).
    pub gravity: Vector3<f64>,
    /// How the two ends are held (docs/numerics.md §12.4).
    pub ends: Ends,
    /// The loading protocol.
    pub loading: LoadingSpec,
    /// Discretization and solver settings.
    pub numerics: Numerics,
    /// Self-contact (off by default).
    pub contact: ContactSpec,
    /// A floor under the rod; `None`: none.
    pub floor: Option<FloorSpec>,
    /// Thermal (Langevin) forces (`[thermal]`, docs/numerics.md §14); off at T = 0.
    pub thermal: Thermal,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "default".into(),
            rod: RodParams::default(),
            fluid: Some(Fluid::default()),
            disturbance: Disturbance::default(),
            gravity: Vector3::zeros(),
            ends: Ends::default(),
            loading: LoadingSpec::default(),
            numerics: Numerics::default(),
            contact: ContactSpec::default(),
            floor: None,
            thermal: Thermal::default(),
        }
    }
}

mod file;
pub mod travel;

use std::path::Path;

/// Why a scene was refused. Every message names where the scene came from (file, preset or
/// command line) and the key path or flag at fault.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{origin}: {message}")]
    Syntax {
        /// File name or preset.
        origin: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A key that a scene does not have (usually a typo).
    #[error("{origin}: unknown key '{key}' ({hint})")]
    UnknownKey {
        /// File name or preset.
        origin: String,
        /// Full key path, e.g. `rod.lenght`.
        key: String,
        /// The keys allowed there.
        hint: String,
    },
    /// A key holds a value that is not allowed.
    #[error("{origin}: {key}: {reason}")]
    Invalid {
        /// File name or preset.
        origin: String,
        /// Full key path, e.g. `loading.rate`.
        key: String,
        /// Why it was refused.
        reason: String,
    },
    /// A command-line override holds a value that is not allowed.
    #[error("{flag}: {reason}")]
    Override {
        /// The flag, e.g. `--dt`.
        flag: String,
        /// Why it was refused.
        reason: String,
    },
    /// No preset of that name.
    #[error("unknown preset '{name}'; the presets are {}", PRESET_NAMES.join(", "))]
    UnknownPreset {
        /// The name asked for.
        name: String,
    },
}

/// The presets shipped in `assets/presets/` (embedded in the binary).
pub const PRESET_NAMES: &[&str] = &[
    "default",
    "fig4",
    "fig6",
    "fig7",
    "fig8a",
    "fig8b",
    "fig10",
    "plectoneme",
    "dna",
    "seabed",
    "intertwining",
    "cable",
];

/// The TOML text of preset `name`, if there is one.
pub fn preset_source(name: &str) -> Option<&'static str> {
    Some(match name {
        "default" => include_str!("../../../assets/presets/default.toml"),
        "fig4" => include_str!("../../../assets/presets/fig4.toml"),
        "fig6" => include_str!("../../../assets/presets/fig6.toml"),
        "fig7" => include_str!("../../../assets/presets/fig7.toml"),
        "fig8a" => include_str!("../../../assets/presets/fig8a.toml"),
        "fig8b" => include_str!("../../../assets/presets/fig8b.toml"),
        "fig10" => include_str!("../../../assets/presets/fig10.toml"),
        "plectoneme" => include_str!("../../../assets/presets/plectoneme.toml"),
        "dna" => include_str!("../../../assets/presets/dna.toml"),
        "seabed" => include_str!("../../../assets/presets/seabed.toml"),
        "intertwining" => include_str!("../../../assets/presets/intertwining.toml"),
        "cable" => include_str!("../../../assets/presets/cable.toml"),
        _ => return None,
    })
}

/// A value that failed validation: the key path (as in the scene file) and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct InvalidField {
    /// Key path, e.g. `numerics.dt`.
    pub key: String,
    /// Why the value was refused.
    pub reason: String,
}

fn bad(key: &str, reason: String) -> InvalidField {
    InvalidField {
        key: key.to_owned(),
        reason,
    }
}

/// The scene key path of a [`crate::rod::RodError`] field.
fn rod_key(field: &str) -> String {
    let indexed = [
        ("inertia_", "inertia"),
        ("intrinsic_curvature_", "intrinsic_curvature"),
    ];
    for (prefix, key) in indexed {
        if let Some(k) = field
            .strip_prefix(prefix)
            .and_then(|k| k.parse::<usize>().ok())
        {
            return format!("rod.{key}[{}]", k.saturating_sub(1));
        }
    }
    format!("rod.{field}")
}

impl LoadingSpec {
    /// Checks the protocol: finite twist, rate > 0, d_end ∈ (0, 2), twist_rate > 0, hold ≥ 0.
    pub fn validate(&self) -> Result<(), InvalidField> {
        if let Some(r) = self.twist_target_turns
            && !r.is_finite()
        {
            return Err(bad(
                "loading.twist_target",
                format!("{r} must be a finite number of turns"),
            ));
        }
        if !self.twist_turns.is_finite() {
            return Err(bad(
                "loading.twist",
                format!("{} must be a finite number of turns", self.twist_turns),
            ));
        }
        if !(self.rate_m_per_s.is_finite() && self.rate_m_per_s > 0.0) {
            return Err(bad(
                "loading.rate",
                format!("{} must be a positive speed in m/s", self.rate_m_per_s),
            ));
        }
        if !(self.d_end > 0.0 && self.d_end < 2.0) {
            return Err(bad(
                "loading.d_end",
                format!(
                    "{} must lie in (0, 2) (end shortening normalized by L)",
                    self.d_end
                ),
            ));
        }
        if !(self.hold_s.is_finite() && self.hold_s >= 0.0) {
            return Err(bad(
                "loading.hold",
                format!("{} must be a non-negative time in s", self.hold_s),
            ));
        }
        if !(self.twist_rate_turns_per_s.is_finite() && self.twist_rate_turns_per_s > 0.0) {
            return Err(bad(
                "loading.twist_rate",
                format!(
                    "{} must be a positive rate in turns/s",
                    self.twist_rate_turns_per_s
                ),
            ));
        }
        if let Some(t) = self.duration_s
            && !(t.is_finite() && t > 0.0)
        {
            return Err(bad(
                "loading.duration",
                format!("{t} must be a positive time in s"),
            ));
        }
        if !self.clamp_offset_m.iter().all(|c| c.is_finite()) {
            return Err(bad(
                "loading.clamp_offset",
                "every component must be a finite distance in m".into(),
            ));
        }
        Ok(())
    }

    /// The clamp offset as an inertial vector across the clamp axis z (m).
    pub fn clamp_offset(&self) -> Vector3<f64> {
        Vector3::new(self.clamp_offset_m[0], self.clamp_offset_m[1], 0.0)
    }

    /// Duration of the protocol (s): `duration` if set; otherwise the hold, the sweep up to
    /// d_end and, with `return_sweep`, the sweep back to d = 0, for a rod of length
    /// `length_m` (m).
    pub fn duration_s(&self, length_m: f64) -> f64 {
        if let Some(t) = self.duration_s {
            return t;
        }
        let sweeps = if self.return_sweep { 2.0 } else { 1.0 };
        let travel = sweeps * self.d_end * length_m / self.rate_m_per_s;
        let turning = self.twist_target_turns.map_or(0.0, |r| {
            (r - self.twist_turns).abs() / self.twist_rate_turns_per_s
        });
        self.hold_s + travel.max(turning)
    }
}

/// Checks the solver settings: Δt > 0, ρ∞ ∈ [0, 1], tolerance > 0, at least one Newton
/// iteration, closure gain ∈ [0, 1], imperfection ≥ 0, 0 < dt_min ≤ dt_max, error
/// tolerance > 0 (all finite).
pub fn validate_numerics(n: &Numerics) -> Result<(), InvalidField> {
    if !(n.dt_s.is_finite() && n.dt_s > 0.0) {
        return Err(bad(
            "numerics.dt",
            format!("{} must be a positive time step in s", n.dt_s),
        ));
    }
    if !(0.0..=1.0).contains(&n.rho_inf) {
        return Err(bad(
            "numerics.rho_inf",
            format!("{} must lie in [0, 1]", n.rho_inf),
        ));
    }
    if !(n.newton_tol.is_finite() && n.newton_tol > 0.0) {
        return Err(bad(
            "numerics.newton_tol",
            format!("{} must be a positive tolerance", n.newton_tol),
        ));
    }
    if n.max_newton_iters == 0 {
        return Err(bad(
            "numerics.max_newton_iters",
            "0 must be a positive number of iterations".into(),
        ));
    }
    if !(0.0..=1.0).contains(&n.closure_gain) {
        return Err(bad(
            "numerics.closure_gain",
            format!("{} must lie in [0, 1]", n.closure_gain),
        ));
    }
    if !(n.max_closure.is_finite() && n.max_closure > 0.0) {
        return Err(bad(
            "numerics.max_closure",
            format!("{} must be a positive closure error", n.max_closure),
        ));
    }
    if !(n.imperfection_m.is_finite() && n.imperfection_m >= 0.0) {
        return Err(bad(
            "numerics.imperfection",
            format!("{} must be a non-negative amplitude in m", n.imperfection_m),
        ));
    }
    if !(n.dt_min_s.is_finite() && n.dt_min_s > 0.0) {
        return Err(bad(
            "numerics.dt_min",
            format!("{} must be a positive time step in s", n.dt_min_s),
        ));
    }
    if !(n.dt_max_s.is_finite() && n.dt_max_s >= n.dt_min_s) {
        return Err(bad(
            "numerics.dt_max",
            format!(
                "{} must be a time step in s no smaller than numerics.dt_min ({})",
                n.dt_max_s, n.dt_min_s
            ),
        ));
    }
    if !(n.error_tol.is_finite() && n.error_tol > 0.0) {
        return Err(bad(
            "numerics.error_tol",
            format!("{} must be a positive tolerance", n.error_tol),
        ));
    }
    Ok(())
}

/// Checks the fluid: density and drag coefficients finite and ≥ 0, current finite.
fn validate_fluid(f: &Fluid) -> Result<(), InvalidField> {
    let fields = [
        (
            "fluid.density",
            f.density,
            "a non-negative density in kg/m³",
        ),
        (
            "fluid.normal_drag",
            f.normal_drag,
            "a non-negative drag coefficient",
        ),
        (
            "fluid.tangential_drag",
            f.tangential_drag,
            "a non-negative drag coefficient",
        ),
    ];
    for (key, v, what) in fields {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(key, format!("{v} must be {what}")));
        }
    }
    if !f.current.iter().all(|c| c.is_finite()) {
        return Err(bad(
            "fluid.current",
            "every component must be a finite speed in m/s".into(),
        ));
    }
    if !f.current_gradient.iter().all(|c| c.is_finite()) {
        return Err(bad(
            "fluid.current_gradient",
            "every entry must be a finite rate in 1/s".into(),
        ));
    }
    if !(f.viscosity.is_finite() && f.viscosity > 0.0) {
        return Err(bad(
            "fluid.viscosity",
            format!("{} must be a positive viscosity in Pa s", f.viscosity),
        ));
    }
    if !(f.added_mass.is_finite() && f.added_mass >= 0.0) {
        return Err(bad(
            "fluid.added_mass",
            format!(
                "{} must be a non-negative added-mass coefficient",
                f.added_mass
            ),
        ));
    }
    let names = [
        ("fluid.normal_resistance", "N s/m²"),
        ("fluid.tangential_resistance", "N s/m²"),
        ("fluid.bending_resistance", "N s"),
        ("fluid.torsional_resistance", "N s"),
    ];
    for ((key, unit), v) in names.into_iter().zip(f.resistance) {
        if let Some(v) = v
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(bad(
                key,
                format!("{v} must be a non-negative resistance in {unit}"),
            ));
        }
    }
    Ok(())
}

/// Checks the end conditions: a moving end that is free needs `loading.duration` (the run
/// has no clamp travel to end it), and a rod free at both ends is refused with twist or
/// shortening targets that nothing could impose.
/// The overdamped rod and the thermal forces need the Stokes drag (nothing else balances
/// the elastic forces, and fluctuation–dissipation needs a linear drag), and a thermal run
/// takes fixed steps of the midpoint rule, ρ∞ = 1 (docs/numerics.md §14.4).
fn validate_thermal(scene: &Scene) -> Result<(), InvalidField> {
    let stokes = scene
        .fluid
        .as_ref()
        .is_some_and(|f| f.model == DragModel::Stokes);
    if scene.rod.inertia_model == InertiaModel::None && !stokes {
        return Err(bad(
            "rod.inertia_model",
            "\"none\" (an overdamped rod) needs Stokes drag to balance the elastic forces: \
             set [fluid] enabled = true, model = \"stokes\""
                .into(),
        ));
    }
    let t = &scene.thermal;
    if !(t.temperature_k.is_finite() && t.temperature_k >= 0.0) {
        return Err(bad(
            "thermal.temperature",
            format!(
                "{} must be a non-negative temperature in K",
                t.temperature_k
            ),
        ));
    }
    if !t.is_on() {
        return Ok(());
    }
    if !stokes {
        return Err(bad(
            "thermal.temperature",
            "thermal forces need the Stokes drag they balance (fluctuation–dissipation): \
             set [fluid] enabled = true, model = \"stokes\""
                .into(),
        ));
    }
    if scene.numerics.dt_mode != DtMode::Fixed {
        return Err(bad(
            "numerics.dt_mode",
            format!(
                "\"{}\": a thermal scene takes fixed steps (an error estimate cannot judge \
                 white noise); use \"fixed\", the default with [thermal]",
                scene.numerics.dt_mode.name()
            ),
        ));
    }
    Ok(())
}

/// The fourth-order rows take the rod's own terms, both drag laws with any current or
/// disturbance, added mass and gravity; the loads below still enter at second order in Δs
/// (thermal forces: their fluctuation–dissipation balance is derived for the box rows;
/// docs/numerics.md §3.1), so the scene is refused rather than silently degraded.
fn validate_space_order(scene: &Scene) -> Result<(), InvalidField> {
    if scene.numerics.space_order != SpaceOrder::Fourth {
        return Ok(());
    }
    let second_order_load = [
        (scene.thermal.is_on(), "thermal forces"),
        (scene.contact.self_contact, "self-contact"),
        (scene.floor.is_some(), "a floor"),
    ]
    .into_iter()
    .find_map(|(on, what)| on.then_some(what));
    match second_order_load {
        Some(what) => Err(bad(
            "numerics.space_order",
            format!(
                "4 does not take {what} yet (its terms are second order in Δs): \
                 use space_order = 2 for this scene"
            ),
        )),
        None => Ok(()),
    }
}

/// A tube with self-contact between coaxial clamps cannot pass d = 1, where the clamps
/// meet: its travel must stay below [`Scene::d_limit`], or the moving clamp be offset.
fn validate_clamp_passage(scene: &Scene) -> Result<(), InvalidField> {
    let limit = scene.d_limit();
    if scene.loading.d_end <= limit {
        return Ok(());
    }
    let tube = scene.contact_diameter_m();
    Err(bad(
        "loading.d_end",
        format!(
            "{} is past d = {limit:.4}: with self-contact on, coaxial clamps bring the tube's \
             two ends within its diameter D = {tube} m of each other near d = 1, where it \
             cannot pass itself; stop below that, or offset the moving clamp by at least D \
             (loading.clamp_offset = [{tube}, 0.0] or more)",
            scene.loading.d_end
        ),
    ))
}

fn validate_ends(ends: &Ends, loading: &LoadingSpec) -> Result<(), InvalidField> {
    if ends.moving == EndCondition::Free && loading.duration_s.is_none() {
        return Err(bad(
            "loading.duration",
            "a scene whose moving end is free needs the run's length in s".into(),
        ));
    }
    if ends.moving == EndCondition::Free && loading.clamp_offset_m != [0.0, 0.0] {
        return Err(bad(
            "loading.clamp_offset",
            "a free moving end has no clamp to offset".into(),
        ));
    }
    Ok(())
}

impl Scene {
    /// Parses and validates a scene from TOML text; `origin` (a file name or `preset NAME`)
    /// is put in front of every error message.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scene, SceneError> {
        let scene = file::parse(text, origin)?;
        scene.validate().map_err(|f| SceneError::Invalid {
            origin: origin.to_owned(),
            key: f.key,
            reason: f.reason,
        })?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file. A scene without `name` is named after the
    /// file stem.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut scene = Self::from_toml_str(&text, &path.display().to_string())?;
        if let (false, Some(stem)) = (text_has_top_level_name(&text), path.file_stem()) {
            scene.name = stem.to_string_lossy().into_owned();
        }
        Ok(scene)
    }

    /// The preset `name` (one of [`PRESET_NAMES`]).
    pub fn preset(name: &str) -> Result<Scene, SceneError> {
        let text = preset_source(name).ok_or_else(|| SceneError::UnknownPreset {
            name: name.to_owned(),
        })?;
        Self::from_toml_str(text, &format!("preset {name}"))
    }

    /// Checks every part of the scene; the error names the first bad key path.
    pub fn validate(&self) -> Result<(), InvalidField> {
        self.rod.validate().map_err(|e| {
            let crate::rod::RodError::Invalid { field, reason } = e;
            bad(&rod_key(field), reason)
        })?;
        if let Some(f) = &self.fluid {
            validate_fluid(f)?;
        }
        let a = self.disturbance.amplitude;
        if !(a.is_finite() && a >= 0.0) {
            return Err(bad(
                "disturbance.amplitude",
                format!("{a} must be a non-negative speed in m/s"),
            ));
        }
        if !self.gravity.iter().all(|c| c.is_finite()) {
            return Err(bad(
                "gravity.g",
                "every component must be a finite acceleration in m/s²".into(),
            ));
        }
        self.loading.validate()?;
        self.contact.validate(&self.rod)?;
        if let Some(floor) = &self.floor {
            floor.validate()?;
        }
        validate_ends(&self.ends, &self.loading)?;
        validate_numerics(&self.numerics)?;
        validate_thermal(self)?;
        validate_space_order(self)?;
        validate_clamp_passage(self)
    }

    /// The scene as TOML text (every key written, in the layout of the presets), e.g. for
    /// saving the viewer's current scene; [`Scene::from_toml_str`] reads it back unchanged.
    /// Fails only for values TOML cannot hold (a seed or grid size above i64::MAX).
    pub fn to_toml_string(&self) -> Result<String, SceneError> {
        file::to_toml(self)
    }

    /// Switches self-contact on or off as the viewer's switch and `--contact` do. Switching
    /// it on between coaxial clamps also offsets the moving clamp by 1.5 D along x (D the
    /// tube's diameter), so that the tube can pass d = 1 where coaxial clamps meet;
    /// switching it off again takes that offset back. An offset the scene sets itself is
    /// kept either way.
    pub fn set_self_contact(&mut self, on: bool) {
        let auto = [1.5 * self.contact_diameter_m(), 0.0];
        let offset = &mut self.loading.clamp_offset_m;
        match (self.contact.self_contact, on) {
            (false, true) if *offset == [0.0, 0.0] => *offset = auto,
            (true, false) if *offset == auto => *offset = [0.0, 0.0],
            _ => {}
        }
        self.contact.self_contact = on;
    }

    /// Diameter of the contact tube (m): `contact.diameter`, else the rod's.
    pub fn contact_diameter_m(&self) -> f64 {
        self.contact.diameter_m.unwrap_or(self.rod.diameter_m)
    }

    /// The largest end shortening d (normalized by L) the clamp may travel to: 2 (the rod's
    /// length), but with self-contact on and the clamps less than a tube diameter D apart
    /// across the axis, 1 − 1.5 D/L, before the clamps meet (at d = 1 they coincide).
    pub fn d_limit(&self) -> f64 {
        let tube = self.contact_diameter_m();
        if self.contact.self_contact && self.loading.clamp_offset().norm() < tube {
            1.0 - 1.5 * tube / self.rod.length_m
        } else {
            2.0
        }
    }

    /// Number of time steps Δt the loading protocol takes (rounded up), for progress bars.
    pub fn expected_steps(&self) -> u64 {
        let steps = self.loading.duration_s(self.rod.length_m) / self.numerics.dt_s;
        if steps.is_finite() && steps > 0.0 {
            steps.ceil().min(u64::MAX as f64) as u64
        } else {
            0
        }
    }
}

/// Whether the scene text sets `name` at the top level.
fn text_has_top_level_name(text: &str) -> bool {
    text.parse::<toml::Table>()
        .map(|t| t.contains_key("name"))
        .unwrap_or(false)
}

impl Scene {
    /// The free-vibration test scene: Table-1 rod with `intervals` grid intervals, no fluid
    /// and no disturbance, Δt = `dt_s`, dissipation `rho_inf`, a Newton tolerance of 1e-12
    /// and the closure correction off (a Baumgarte-type velocity is not conservative). The
    /// initial in-plane imperfection has amplitude `amplitude_m` (m). Release it with
    /// [`crate::simulation::Simulation::release`] (or from the first clamped mode with
    /// [`crate::simulation::Simulation::released_in_first_mode`]).
    pub fn free_vibration(amplitude_m: f64, intervals: usize, dt_s: f64, rho_inf: f64) -> Self {
        let mut scene = Scene {
            name: "free vibration".into(),
            fluid: None,
            ..Scene::default()
        };
        scene.disturbance.kind = crate::rod::DisturbanceKind::None;
        scene.rod.intervals = intervals;
        scene.numerics.dt_s = dt_s;
        scene.numerics.rho_inf = rho_inf;
        scene.numerics.imperfection_m = amplitude_m;
        scene.numerics.newton_tol = 1e-12;
        scene.numerics.closure_gain = 0.0;
        scene.numerics.dt_mode = crate::solver::DtMode::Fixed;
        scene
    }
}
