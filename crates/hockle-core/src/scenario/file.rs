//! The TOML form of a scene: one serde struct per section, every field optional (a missing
//! key keeps the Table-1 default), unknown keys refused.

use super::{LoadingSpec, Scene, SceneError};
use crate::rod::{Disturbance, DisturbanceKind, Fluid, Profile, RodParams};
use crate::solver::{Numerics, SpaceOrder};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// Top-level keys of a scene file.
const TOP_KEYS: &[&str] = &[
    "name",
    "rod",
    "fluid",
    "gravity",
    "ends",
    "disturbance",
    "loading",
    "numerics",
    "contact",
    "floor",
    "thermal",
];

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RodSection {
    length: Option<f64>,
    intervals: Option<i64>,
    ds: Option<f64>,
    diameter: Option<f64>,
    bending_stiffness: Option<Profile>,
    bending_stiffness_1: Option<Profile>,
    bending_stiffness_2: Option<Profile>,
    torsional_stiffness: Option<Profile>,
    mass_per_length: Option<Profile>,
    inertia: Option<[Profile; 3]>,
    intrinsic_curvature: Option<[Profile; 3]>,
    coupling: Option<f64>,
    inertia_model: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FluidSection {
    enabled: Option<bool>,
    density: Option<f64>,
    normal_drag: Option<f64>,
    tangential_drag: Option<f64>,
    current: Option<[f64; 3]>,
    current_gradient: Option<[[f64; 3]; 3]>,
    model: Option<String>,
    viscosity: Option<f64>,
    added_mass: Option<f64>,
    normal_resistance: Option<f64>,
    tangential_resistance: Option<f64>,
    bending_resistance: Option<f64>,
    torsional_resistance: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GravitySection {
    g: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactSection {
    #[serde(rename = "self")]
    self_contact: Option<bool>,
    diameter: Option<f64>,
    stiffness: Option<f64>,
    friction: Option<f64>,
    slip_velocity: Option<f64>,
    clamp_bodies: Option<bool>,
    coarse_clamp_bodies: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FloorSection {
    point: Option<[f64; 3]>,
    normal: Option<[f64; 3]>,
    friction: Option<f64>,
    slip_velocity: Option<f64>,
    stiffness: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThermalSection {
    temperature: Option<f64>,
    seed: Option<toml::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct EndsSection {
    fixed: Option<String>,
    moving: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceSection {
    kind: Option<String>,
    amplitude: Option<f64>,
    seed: Option<toml::Value>,
}

/// A random seed as a scene file gives it (`seed` of `[disturbance]` and `[thermal]`): a
/// TOML integer, whose range ends at 2⁶³ − 1, or, for any seed of the full u64 range, a
/// string of its decimal digits or of its hex digits after `0x` (what [`seed_value`] writes
/// for seeds beyond the integers). `Err` says why the value is none.
fn parse_seed(value: &toml::Value) -> Result<u64, String> {
    const FORMS: &str = "a non-negative integer below 2^64 (in a string: decimal digits, or hex \
                         digits after 0x)";
    match value {
        toml::Value::Integer(v) => u64::try_from(*v).map_err(|_| format!("{v} must be {FORMS}")),
        toml::Value::String(t) => {
            let digits = t.trim();
            match digits.strip_prefix("0x") {
                Some(hex) => u64::from_str_radix(hex, 16),
                None => digits.parse::<u64>(),
            }
            .map_err(|_| format!("'{t}' must be {FORMS}"))
        }
        other => Err(format!("{other} must be {FORMS}")),
    }
}

/// How a scene file carries `seed`: an integer where TOML's integers reach it, else the
/// string `0x…` of its hex digits.
fn seed_value(seed: u64) -> toml::Value {
    match i64::try_from(seed) {
        Ok(v) => toml::Value::Integer(v),
        Err(_) => toml::Value::String(format!("{seed:#x}")),
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LoadingSection {
    twist: Option<f64>,
    rate: Option<f64>,
    d_end: Option<f64>,
    #[serde(rename = "return")]
    return_sweep: Option<bool>,
    hold: Option<f64>,
    twist_rate: Option<f64>,
    twist_target: Option<f64>,
    duration: Option<f64>,
    clamp_offset: Option<[f64; 2]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct NumericsSection {
    dt: Option<f64>,
    rho_inf: Option<f64>,
    newton_tol: Option<f64>,
    max_newton_iters: Option<i64>,
    max_halvings: Option<i64>,
    closure_gain: Option<f64>,
    imperfection: Option<f64>,
    reuse_factors: Option<bool>,
    quadratic_predictor: Option<bool>,
    max_closure: Option<f64>,
    linear_solver: Option<String>,
    space_order: Option<i64>,
    dt_mode: Option<String>,
    dt_min: Option<f64>,
    dt_max: Option<f64>,
    error_tol: Option<f64>,
    max_substeps: Option<i64>,
}

/// Turns a serde error on one section into a [`SceneError`] naming the key path.
fn section_error(origin: &str, section: &str, err: &toml::de::Error) -> SceneError {
    let text = err.to_string();
    let text = text.trim_end();
    if let Some(rest) = text.strip_prefix("unknown field `") {
        let (key, expected) = rest.split_once('`').unwrap_or((rest, ""));
        let expected = expected.trim_start_matches(',').trim();
        return SceneError::UnknownKey {
            origin: origin.to_owned(),
            key: format!("{section}.{key}"),
            hint: expected.replace('`', "'"),
        };
    }
    // Type errors from a toml::Value end in "\nin `key`" (possibly nested).
    let (message, key) = match text.rsplit_once("\nin `") {
        Some((message, key)) => (message, format!("{section}.{}", key.trim_end_matches('`'))),
        None => (text, section.to_owned()),
    };
    let message = if message.contains("untagged enum Profile") {
        "expected a number or a table [[s, value], …]".to_owned()
    } else {
        message.replace('\n', " ")
    };
    SceneError::Invalid {
        origin: origin.to_owned(),
        key,
        reason: message,
    }
}

fn section<T: for<'de> Deserialize<'de> + Default>(
    origin: &str,
    table: &toml::Table,
    name: &str,
) -> Result<T, SceneError> {
    match table.get(name) {
        None => Ok(T::default()),
        Some(value @ toml::Value::Table(_)) => {
            T::deserialize(value.clone()).map_err(|e| section_error(origin, name, &e))
        }
        Some(other) => Err(SceneError::Invalid {
            origin: origin.to_owned(),
            key: name.to_owned(),
            reason: format!("must be a table [{name}], found a {}", other.type_str()),
        }),
    }
}

fn invalid(origin: &str, key: &str, reason: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        origin: origin.to_owned(),
        key: key.to_owned(),
        reason: reason.into(),
    }
}

/// Parses the text of a scene file into a [`Scene`] (not yet validated).
pub(super) fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| SceneError::Syntax {
        origin: origin.to_owned(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    for key in table.keys() {
        if !TOP_KEYS.contains(&key.as_str()) {
            return Err(SceneError::UnknownKey {
                origin: origin.to_owned(),
                key: key.clone(),
                hint: format!("expected one of {}", TOP_KEYS.join(", ")),
            });
        }
    }
    let mut scene = Scene::default();
    match table.get("name") {
        None => {}
        Some(toml::Value::String(name)) => scene.name = name.clone(),
        Some(other) => {
            return Err(invalid(
                origin,
                "name",
                format!("must be a string, found a {}", other.type_str()),
            ));
        }
    }
    let rod: RodSection = section(origin, &table, "rod")?;
    let fluid: FluidSection = section(origin, &table, "fluid")?;
    let gravity: GravitySection = section(origin, &table, "gravity")?;
    let ends: EndsSection = section(origin, &table, "ends")?;
    let disturbance: DisturbanceSection = section(origin, &table, "disturbance")?;
    let loading: LoadingSection = section(origin, &table, "loading")?;
    let numerics: NumericsSection = section(origin, &table, "numerics")?;
    let contact: ContactSection = section(origin, &table, "contact")?;
    let thermal: ThermalSection = section(origin, &table, "thermal")?;
    if let Some(on) = contact.self_contact {
        scene.contact.self_contact = on;
    }
    if contact.diameter.is_some() {
        scene.contact.diameter_m = contact.diameter;
    }
    if contact.stiffness.is_some() {
        scene.contact.stiffness = contact.stiffness;
    }
    if let Some(mu) = contact.friction {
        scene.contact.friction = mu;
    }
    if let Some(eps) = contact.slip_velocity {
        scene.contact.slip_velocity = eps;
    }
    if let Some(on) = contact.clamp_bodies {
        scene.contact.clamp_bodies = on;
    }
    if let Some(on) = contact.coarse_clamp_bodies {
        scene.contact.coarse_clamp_bodies = on;
    }
    if table.contains_key("floor") {
        let floor: FloorSection = section(origin, &table, "floor")?;
        let mut spec = super::FloorSpec::default();
        if let Some([x, y, z]) = floor.point {
            spec.point = Vector3::new(x, y, z);
        }
        if let Some([x, y, z]) = floor.normal {
            spec.normal = Vector3::new(x, y, z);
        }
        spec.friction = floor.friction.unwrap_or(spec.friction);
        spec.slip_velocity = floor.slip_velocity.unwrap_or(spec.slip_velocity);
        spec.stiffness = floor.stiffness;
        scene.floor = Some(spec);
    }

    apply_rod(origin, rod, &mut scene.rod)?;
    scene.fluid = apply_fluid(origin, fluid)?;
    if let Some([x, y, z]) = gravity.g {
        scene.gravity = Vector3::new(x, y, z);
    }
    if let Some(v) = ends.fixed {
        scene.ends.fixed = v
            .parse()
            .map_err(|reason| invalid(origin, "ends.fixed", reason))?;
    }
    if let Some(v) = ends.moving {
        scene.ends.moving = v
            .parse()
            .map_err(|reason| invalid(origin, "ends.moving", reason))?;
    }
    apply_disturbance(origin, disturbance, &mut scene.disturbance)?;
    apply_loading(loading, &mut scene.loading);
    if let Some(t) = thermal.temperature {
        scene.thermal.temperature_k = t;
    }
    if let Some(seed) = &thermal.seed {
        scene.thermal.seed =
            parse_seed(seed).map_err(|reason| invalid(origin, "thermal.seed", reason))?;
    }
    if scene.thermal.is_on() {
        // A thermal scene's step: fixed steps of the midpoint rule (docs/numerics.md §14.4),
        // unless the file says otherwise (which validation then refuses, naming the key).
        if numerics.dt_mode.is_none() {
            scene.numerics.dt_mode = crate::solver::DtMode::Fixed;
        }
        if numerics.rho_inf.is_none() {
            // The midpoint rule (ρ∞ = 1) gives every linear mode its exact variance; with
            // inertia too, whose unresolved velocity modes the step damps by itself
            // (docs/numerics.md §14.2–14.3).
            scene.numerics.rho_inf = 1.0;
        }
    }
    apply_numerics(origin, numerics, &mut scene.numerics)?;
    Ok(scene)
}

fn apply_rod(origin: &str, r: RodSection, rod: &mut RodParams) -> Result<(), SceneError> {
    if let Some(v) = r.length {
        rod.length_m = v;
    }
    if !(rod.length_m.is_finite() && rod.length_m > 0.0) {
        return Err(invalid(
            origin,
            "rod.length",
            format!("{} must be a positive length in m", rod.length_m),
        ));
    }
    match (r.intervals, r.ds) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                origin,
                "rod.ds",
                "give either rod.intervals or rod.ds, not both",
            ));
        }
        (Some(n), None) => {
            rod.intervals = usize::try_from(n).map_err(|_| {
                invalid(
                    origin,
                    "rod.intervals",
                    format!("{n} must be a positive number of grid intervals"),
                )
            })?;
        }
        (None, Some(ds)) => {
            rod.intervals = RodParams::intervals_for_ds(rod.length_m, ds)
                .map_err(|e| invalid(origin, "rod.ds", rod_reason(&e)))?;
        }
        (None, None) => {
            // Keep Δs = 0.01 m (Table 1) when only the length changes.
            if r.length.is_some() {
                rod.intervals =
                    RodParams::intervals_for_ds(rod.length_m, 0.01).unwrap_or(rod.intervals);
            }
        }
    }
    if let Some(v) = r.diameter {
        rod.diameter_m = v;
    }
    if r.bending_stiffness.is_some()
        && (r.bending_stiffness_1.is_some() || r.bending_stiffness_2.is_some())
    {
        return Err(invalid(
            origin,
            "rod.bending_stiffness",
            "give either bending_stiffness (isotropic) or bending_stiffness_1/_2, not both",
        ));
    }
    if let Some(a) = r.bending_stiffness {
        rod.bending_stiffness_1 = a.clone();
        rod.bending_stiffness_2 = a;
    }
    if let Some(a) = r.bending_stiffness_1 {
        rod.bending_stiffness_1 = a;
    }
    if let Some(a) = r.bending_stiffness_2 {
        rod.bending_stiffness_2 = a;
    }
    if let Some(c) = r.torsional_stiffness {
        rod.torsional_stiffness = c;
    }
    if let Some(m) = r.mass_per_length {
        rod.mass_per_length = m;
    }
    if let Some(i) = r.inertia {
        rod.inertia = i;
    }
    if let Some(k) = r.intrinsic_curvature {
        rod.intrinsic_curvature = k;
    }
    if let Some(kc) = r.coupling {
        rod.coupling = kc;
    }
    if let Some(v) = r.inertia_model {
        rod.inertia_model = v
            .parse()
            .map_err(|reason| invalid(origin, "rod.inertia_model", reason))?;
    }
    Ok(())
}

/// The reason part of a [`crate::rod::RodError`] (without its "rod.field: " prefix).
pub(super) fn rod_reason(e: &crate::rod::RodError) -> String {
    match e {
        crate::rod::RodError::Invalid { reason, .. } => reason.clone(),
    }
}

fn apply_fluid(origin: &str, f: FluidSection) -> Result<Option<Fluid>, SceneError> {
    let mut fluid = Fluid::default();
    if let Some(v) = f.density {
        fluid.density = v;
    }
    if let Some(v) = f.normal_drag {
        fluid.normal_drag = v;
    }
    if let Some(v) = f.tangential_drag {
        fluid.tangential_drag = v;
    }
    if let Some([x, y, z]) = f.current {
        fluid.current = Vector3::new(x, y, z);
    }
    if let Some(rows) = f.current_gradient {
        fluid.current_gradient = Matrix3::from_fn(|i, j| rows[i][j]);
    }
    if let Some(v) = f.model {
        fluid.model = v
            .parse()
            .map_err(|reason| invalid(origin, "fluid.model", reason))?;
    }
    if let Some(v) = f.viscosity {
        fluid.viscosity = v;
    }
    if let Some(v) = f.added_mass {
        fluid.added_mass = v;
    }
    fluid.resistance = [
        f.normal_resistance,
        f.tangential_resistance,
        f.bending_resistance,
        f.torsional_resistance,
    ];
    Ok(if f.enabled.unwrap_or(true) {
        Some(fluid)
    } else {
        None
    })
}

fn apply_disturbance(
    origin: &str,
    d: DisturbanceSection,
    disturbance: &mut Disturbance,
) -> Result<(), SceneError> {
    if let Some(kind) = d.kind {
        disturbance.kind = kind
            .parse::<DisturbanceKind>()
            .map_err(|reason| invalid(origin, "disturbance.kind", reason))?;
    }
    if let Some(a) = d.amplitude {
        disturbance.amplitude = a;
    }
    if let Some(seed) = &d.seed {
        disturbance.seed =
            parse_seed(seed).map_err(|reason| invalid(origin, "disturbance.seed", reason))?;
    }
    Ok(())
}

fn apply_loading(l: LoadingSection, loading: &mut LoadingSpec) {
    if let Some(v) = l.twist {
        loading.twist_turns = v;
    }
    if let Some(v) = l.rate {
        loading.rate_m_per_s = v;
    }
    if let Some(v) = l.d_end {
        loading.d_end = v;
    }
    if let Some(v) = l.return_sweep {
        loading.return_sweep = v;
    }
    if let Some(v) = l.hold {
        loading.hold_s = v;
    }
    if let Some(v) = l.twist_rate {
        loading.twist_rate_turns_per_s = v;
    }
    if l.twist_target.is_some() {
        loading.twist_target_turns = l.twist_target;
    }
    if let Some(v) = l.duration {
        loading.duration_s = Some(v);
    }
    if let Some(v) = l.clamp_offset {
        loading.clamp_offset_m = v;
    }
}

fn apply_numerics(
    origin: &str,
    n: NumericsSection,
    numerics: &mut Numerics,
) -> Result<(), SceneError> {
    if let Some(v) = n.dt {
        numerics.dt_s = v;
    }
    if let Some(v) = n.rho_inf {
        numerics.rho_inf = v;
    }
    if let Some(v) = n.newton_tol {
        numerics.newton_tol = v;
    }
    if let Some(v) = n.max_newton_iters {
        numerics.max_newton_iters = u32::try_from(v).ok().filter(|&k| k >= 1).ok_or_else(|| {
            invalid(
                origin,
                "numerics.max_newton_iters",
                format!("{v} must be a positive number of iterations"),
            )
        })?;
    }
    if let Some(v) = n.max_halvings {
        numerics.max_halvings = u32::try_from(v).ok().filter(|&k| k <= 30).ok_or_else(|| {
            invalid(
                origin,
                "numerics.max_halvings",
                format!("{v} must be an integer in 0..=30"),
            )
        })?;
    }
    if let Some(v) = n.closure_gain {
        numerics.closure_gain = v;
    }
    if let Some(v) = n.imperfection {
        numerics.imperfection_m = v;
    }
    if let Some(v) = n.quadratic_predictor {
        numerics.quadratic_predictor = v;
    }
    if let Some(v) = n.reuse_factors {
        numerics.reuse_factors = v;
    }
    if let Some(v) = n.max_closure {
        numerics.max_closure = v;
    }
    if let Some(v) = n.linear_solver {
        numerics.linear_solver = v
            .parse()
            .map_err(|reason| invalid(origin, "numerics.linear_solver", reason))?;
    }
    if let Some(v) = n.space_order {
        numerics.space_order = SpaceOrder::from_order(v)
            .map_err(|reason| invalid(origin, "numerics.space_order", reason))?;
    }
    if let Some(v) = n.dt_mode {
        numerics.dt_mode = v
            .parse()
            .map_err(|reason| invalid(origin, "numerics.dt_mode", reason))?;
    }
    if let Some(v) = n.dt_min {
        numerics.dt_min_s = v;
    }
    if let Some(v) = n.dt_max {
        numerics.dt_max_s = v;
    }
    if let Some(v) = n.error_tol {
        numerics.error_tol = v;
    }
    if let Some(v) = n.max_substeps {
        numerics.max_substeps = u64::try_from(v).ok().filter(|&k| k >= 1).ok_or_else(|| {
            invalid(
                origin,
                "numerics.max_substeps",
                format!("{v} must be a positive number of substeps"),
            )
        })?;
    }
    Ok(())
}

/// A profile as a TOML value: a float, or an array of `[s, value]` pairs.
fn profile_value(p: &Profile) -> toml::Value {
    match p {
        Profile::Constant(v) => toml::Value::Float(*v),
        Profile::Table(points) => toml::Value::Array(
            points
                .iter()
                .map(|[s, v]| toml::Value::Array(vec![(*s).into(), (*v).into()]))
                .collect(),
        ),
    }
}

fn floats(values: &[f64]) -> toml::Value {
    toml::Value::Array(values.iter().map(|&v| v.into()).collect())
}

/// The scene as TOML text in the layout of `assets/presets/default.toml`, every key
/// written; [`parse`] of the result gives the scene back.
pub(super) fn to_toml(scene: &Scene) -> Result<String, SceneError> {
    use toml::{Table, Value};
    let too_big = |key: &str, v: u64| SceneError::Invalid {
        origin: format!("scene '{}'", scene.name),
        key: key.to_owned(),
        reason: format!("{v} exceeds the TOML integer range"),
    };
    let r = &scene.rod;
    let mut rod = Table::new();
    rod.insert("length".into(), r.length_m.into());
    rod.insert(
        "intervals".into(),
        Value::Integer(
            i64::try_from(r.intervals).map_err(|_| too_big("rod.intervals", r.intervals as u64))?,
        ),
    );
    rod.insert("diameter".into(), r.diameter_m.into());
    if r.bending_stiffness_1 == r.bending_stiffness_2 {
        rod.insert(
            "bending_stiffness".into(),
            profile_value(&r.bending_stiffness_1),
        );
    } else {
        rod.insert(
            "bending_stiffness_1".into(),
            profile_value(&r.bending_stiffness_1),
        );
        rod.insert(
            "bending_stiffness_2".into(),
            profile_value(&r.bending_stiffness_2),
        );
    }
    rod.insert(
        "torsional_stiffness".into(),
        profile_value(&r.torsional_stiffness),
    );
    rod.insert("mass_per_length".into(), profile_value(&r.mass_per_length));
    rod.insert(
        "inertia".into(),
        Value::Array(r.inertia.iter().map(profile_value).collect()),
    );
    rod.insert(
        "intrinsic_curvature".into(),
        Value::Array(r.intrinsic_curvature.iter().map(profile_value).collect()),
    );
    rod.insert("coupling".into(), r.coupling.into());
    rod.insert("inertia_model".into(), r.inertia_model.name().into());

    let mut fluid = Table::new();
    fluid.insert("enabled".into(), scene.fluid.is_some().into());
    if let Some(f) = &scene.fluid {
        fluid.insert("density".into(), f.density.into());
        fluid.insert("normal_drag".into(), f.normal_drag.into());
        fluid.insert("tangential_drag".into(), f.tangential_drag.into());
        fluid.insert(
            "current".into(),
            floats(&[f.current.x, f.current.y, f.current.z]),
        );
        let g = &f.current_gradient;
        fluid.insert(
            "current_gradient".into(),
            toml::Value::Array(
                (0..3)
                    .map(|i| floats(&[g[(i, 0)], g[(i, 1)], g[(i, 2)]]))
                    .collect(),
            ),
        );
        fluid.insert("model".into(), f.model.name().into());
        fluid.insert("viscosity".into(), f.viscosity.into());
        fluid.insert("added_mass".into(), f.added_mass.into());
        let names = [
            "normal_resistance",
            "tangential_resistance",
            "bending_resistance",
            "torsional_resistance",
        ];
        for (name, v) in names.into_iter().zip(f.resistance) {
            if let Some(v) = v {
                fluid.insert(name.into(), v.into());
            }
        }
    }
    let mut gravity = Table::new();
    gravity.insert(
        "g".into(),
        floats(&[scene.gravity.x, scene.gravity.y, scene.gravity.z]),
    );
    let mut ends = Table::new();
    ends.insert("fixed".into(), scene.ends.fixed.name().into());
    ends.insert("moving".into(), scene.ends.moving.name().into());

    let d = &scene.disturbance;
    let mut disturbance = Table::new();
    let kind = match d.kind {
        DisturbanceKind::None => "none",
        DisturbanceKind::Planar => "planar",
        DisturbanceKind::Spatial => "spatial",
    };
    disturbance.insert("kind".into(), kind.into());
    disturbance.insert("amplitude".into(), d.amplitude.into());
    disturbance.insert("seed".into(), seed_value(d.seed));

    let l = &scene.loading;
    let mut loading = Table::new();
    loading.insert("twist".into(), l.twist_turns.into());
    loading.insert("rate".into(), l.rate_m_per_s.into());
    loading.insert("d_end".into(), l.d_end.into());
    loading.insert("return".into(), l.return_sweep.into());
    loading.insert("hold".into(), l.hold_s.into());
    loading.insert("twist_rate".into(), l.twist_rate_turns_per_s.into());
    if let Some(r) = l.twist_target_turns {
        loading.insert("twist_target".into(), r.into());
    }
    if let Some(t) = l.duration_s {
        loading.insert("duration".into(), t.into());
    }
    if l.clamp_offset_m != [0.0, 0.0] {
        loading.insert(
            "clamp_offset".into(),
            Value::Array(l.clamp_offset_m.iter().map(|&c| c.into()).collect()),
        );
    }

    let n = &scene.numerics;
    let mut numerics = Table::new();
    numerics.insert("dt".into(), n.dt_s.into());
    numerics.insert("rho_inf".into(), n.rho_inf.into());
    numerics.insert("newton_tol".into(), n.newton_tol.into());
    numerics.insert(
        "max_newton_iters".into(),
        Value::Integer(n.max_newton_iters.into()),
    );
    numerics.insert("max_halvings".into(), Value::Integer(n.max_halvings.into()));
    numerics.insert("closure_gain".into(), n.closure_gain.into());
    numerics.insert("imperfection".into(), n.imperfection_m.into());
    numerics.insert("reuse_factors".into(), n.reuse_factors.into());
    numerics.insert("quadratic_predictor".into(), n.quadratic_predictor.into());
    numerics.insert("max_closure".into(), n.max_closure.into());
    numerics.insert("linear_solver".into(), n.linear_solver.name().into());
    numerics.insert(
        "space_order".into(),
        Value::Integer(n.space_order.order().into()),
    );
    numerics.insert("dt_mode".into(), n.dt_mode.name().into());
    numerics.insert("dt_min".into(), n.dt_min_s.into());
    numerics.insert("dt_max".into(), n.dt_max_s.into());
    numerics.insert("error_tol".into(), n.error_tol.into());
    numerics.insert(
        "max_substeps".into(),
        Value::Integer(i64::try_from(n.max_substeps).unwrap_or(i64::MAX)),
    );

    let mut contact = Table::new();
    contact.insert("self".into(), scene.contact.self_contact.into());
    if let Some(d) = scene.contact.diameter_m {
        contact.insert("diameter".into(), d.into());
    }
    if let Some(k) = scene.contact.stiffness {
        contact.insert("stiffness".into(), k.into());
    }
    contact.insert("friction".into(), scene.contact.friction.into());
    contact.insert("slip_velocity".into(), scene.contact.slip_velocity.into());
    contact.insert("clamp_bodies".into(), scene.contact.clamp_bodies.into());
    contact.insert(
        "coarse_clamp_bodies".into(),
        scene.contact.coarse_clamp_bodies.into(),
    );

    let floor = scene.floor.map(|f| {
        let mut floor = Table::new();
        floor.insert("point".into(), floats(&[f.point.x, f.point.y, f.point.z]));
        floor.insert(
            "normal".into(),
            floats(&[f.normal.x, f.normal.y, f.normal.z]),
        );
        floor.insert("friction".into(), f.friction.into());
        floor.insert("slip_velocity".into(), f.slip_velocity.into());
        if let Some(k) = f.stiffness {
            floor.insert("stiffness".into(), k.into());
        }
        floor
    });
    let mut thermal = Table::new();
    thermal.insert("temperature".into(), scene.thermal.temperature_k.into());
    thermal.insert("seed".into(), seed_value(scene.thermal.seed));

    let mut top = Table::new();
    top.insert("name".into(), scene.name.clone().into());
    top.insert("rod".into(), rod.into());
    top.insert("fluid".into(), fluid.into());
    top.insert("gravity".into(), gravity.into());
    top.insert("ends".into(), ends.into());
    top.insert("disturbance".into(), disturbance.into());
    top.insert("loading".into(), loading.into());
    top.insert("numerics".into(), numerics.into());
    top.insert("contact".into(), contact.into());
    if let Some(floor) = floor {
        top.insert("floor".into(), floor.into());
    }
    top.insert("thermal".into(), thermal.into());
    toml::to_string(&top).map_err(|e| SceneError::Invalid {
        origin: format!("scene '{}'", scene.name),
        key: "scene".into(),
        reason: format!("cannot be written as TOML: {e}"),
    })
}
