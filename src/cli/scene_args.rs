//! The scene every command starts from: a file, a preset or the default scene, then the
//! overrides (`--twist`, `--dt` …), re-validated so that an error names the flag.

use crate::rod::{DisturbanceKind, RodParams};
use crate::scenario::{InvalidField, PRESET_NAMES, Scene, SceneError};
use crate::solver::{DtMode, SpaceOrder};
use clap::Args;
use std::path::PathBuf;

/// Which scene to use and the overrides every command accepts.
#[derive(Clone, Debug, Default, Args)]
pub struct SceneArgs {
    /// Scene file (TOML); without it and without --preset, the paper's benchmark scene.
    #[arg(value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// A built-in scene from assets/presets/ instead of a file.
    #[arg(long, value_name = "NAME", conflicts_with = "scene",
          value_parser = clap::builder::PossibleValuesParser::new(PRESET_NAMES.iter().copied()))]
    pub preset: Option<String>,
    /// Initial twist R carried by the straight rod (full turns).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub twist: Option<f64>,
    /// Tension–torsion coupling factor k_c (eq. 20; > 0 left-handed).
    #[arg(long, value_name = "KC", allow_negative_numbers = true)]
    pub coupling: Option<f64>,
    /// End-shortening rate |ḋ| (m/s).
    #[arg(long, value_name = "DDOT", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Final end shortening d (normalized by L), in (0, 2).
    #[arg(long = "d-end", value_name = "D", allow_negative_numbers = true)]
    pub d_end: Option<f64>,
    /// Sweep back to d = 0 (the floor, 0.005) after reaching d-end.
    #[arg(long = "return")]
    pub return_sweep: bool,
    /// Time step Δt (s).
    #[arg(long, value_name = "DT", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Grid step Δs (m); must divide the rod length.
    #[arg(long, value_name = "DS", allow_negative_numbers = true)]
    pub ds: Option<f64>,
    /// Generalized-α spectral radius ρ∞ in [0, 1] (1: no numerical dissipation).
    #[arg(long = "rho-inf", value_name = "RHO", allow_negative_numbers = true)]
    pub rho_inf: Option<f64>,
    /// How steps are chosen: hybrid (steps of Δt, error-controlled substeps where one
    /// fails), fixed (steps of Δt only, the paper's protocol) or adaptive (every step
    /// error-controlled; Δt is the output interval).
    #[arg(long = "dt-mode", value_name = "MODE", value_parser = parse_dt_mode)]
    pub dt_mode: Option<DtMode>,
    /// Order of the space discretization in Δs: 2 (the paper's box scheme) or 4
    /// (Hermite–Simpson collocation, docs/numerics.md §3.1).
    #[arg(long = "space-order", value_name = "2|4", value_parser = parse_space_order)]
    pub space_order: Option<SpaceOrder>,
    /// Tolerance of the adaptive steps' local error estimate (scaled units).
    #[arg(long = "error-tol", value_name = "TOL", allow_negative_numbers = true)]
    pub error_tol: Option<f64>,
    /// Random disturbance flow: planar, spatial or none (Appendix 5).
    #[arg(long, value_name = "KIND")]
    pub disturbance: Option<DisturbanceKind>,
    /// Seed of the random disturbance.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Self-contact of the tube: on (the rod cannot pass through itself) or off; overrides
    /// the scene's `[contact] self`. Switching it on between coaxial clamps also offsets the
    /// moving clamp by 1.5 tube diameters along x, so that the tube can pass d = 1.
    #[arg(long, value_name = "on|off", value_parser = parse_on_off)]
    pub contact: Option<bool>,
    /// Offset of the moving clamp across the clamp axis, along x (m); overrides the scene's
    /// `loading.clamp_offset` (and the offset `--contact on` adds).
    #[arg(long = "clamp-offset", value_name = "M", allow_negative_numbers = true)]
    pub clamp_offset: Option<f64>,
    /// No progress bar or summary on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parses `--dt-mode`.
fn parse_dt_mode(s: &str) -> Result<DtMode, String> {
    s.parse()
}

/// Parses `--space-order`.
fn parse_space_order(s: &str) -> Result<SpaceOrder, String> {
    s.parse()
}

/// Parses `--contact`: `on` or `off`.
fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        other => Err(format!("'{other}' must be on or off")),
    }
}

/// The flag that overrides the scene key `key`, if that flag was given.
fn flag_for(args: &SceneArgs, key: &str) -> Option<&'static str> {
    let (flag, given) = match key {
        "loading.twist" => ("--twist", args.twist.is_some()),
        "rod.coupling" => ("--coupling", args.coupling.is_some()),
        "loading.rate" => ("--rate", args.rate.is_some()),
        "loading.d_end" => ("--d-end", args.d_end.is_some()),
        "numerics.dt" => ("--dt", args.dt.is_some()),
        "rod.ds" | "rod.intervals" => ("--ds", args.ds.is_some()),
        "numerics.rho_inf" => ("--rho-inf", args.rho_inf.is_some()),
        "numerics.error_tol" => ("--error-tol", args.error_tol.is_some()),
        "numerics.space_order" => ("--space-order", args.space_order.is_some()),
        "loading.clamp_offset" => ("--clamp-offset", args.clamp_offset.is_some()),
        _ => return None,
    };
    given.then_some(flag)
}

impl SceneArgs {
    /// Loads the scene (file, preset, or the default scene), applies the overrides and
    /// validates the result. An invalid override is reported by its flag, e.g.
    /// `--dt: -0.1 must be a positive time step in s`.
    pub fn resolve(&self) -> Result<Scene, SceneError> {
        let mut scene = match (&self.scene, &self.preset) {
            (Some(path), _) => Scene::load(path)?,
            (None, Some(name)) => Scene::preset(name)?,
            (None, None) => Scene::preset("default")?,
        };
        self.apply_overrides(&mut scene)?;
        Ok(scene)
    }

    /// Applies the overrides to `scene` and re-validates it.
    pub fn apply_overrides(&self, scene: &mut Scene) -> Result<(), SceneError> {
        let flag_error = |flag: &str, reason: String| SceneError::Override {
            flag: flag.to_owned(),
            reason,
        };
        if let Some(r) = self.twist {
            scene.loading.twist_turns = r;
        }
        if let Some(kc) = self.coupling {
            scene.rod.coupling = kc;
        }
        if let Some(rate) = self.rate {
            scene.loading.rate_m_per_s = rate;
        }
        if let Some(d) = self.d_end {
            scene.loading.d_end = d;
        }
        if self.return_sweep {
            scene.loading.return_sweep = true;
        }
        if let Some(dt) = self.dt {
            scene.numerics.dt_s = dt;
        }
        if let Some(ds) = self.ds {
            scene.rod.intervals = RodParams::intervals_for_ds(scene.rod.length_m, ds).map_err(
                |crate::rod::RodError::Invalid { reason, .. }| flag_error("--ds", reason),
            )?;
        }
        if let Some(rho) = self.rho_inf {
            scene.numerics.rho_inf = rho;
        }
        if let Some(mode) = self.dt_mode {
            scene.numerics.dt_mode = mode;
        }
        if let Some(tol) = self.error_tol {
            scene.numerics.error_tol = tol;
        }
        if let Some(order) = self.space_order {
            scene.numerics.space_order = order;
        }
        if let Some(kind) = self.disturbance {
            if kind != DisturbanceKind::None && scene.fluid.is_none() {
                return Err(flag_error(
                    "--disturbance",
                    format!(
                        "the disturbance acts through the fluid, which scene '{}' disables \
                         ([fluid] enabled = false)",
                        scene.name
                    ),
                ));
            }
            scene.disturbance.kind = kind;
        }
        if let Some(on) = self.contact {
            scene.set_self_contact(on);
        }
        if let Some(x) = self.clamp_offset {
            scene.loading.clamp_offset_m = [x, 0.0];
        }
        if let Some(seed) = self.seed {
            scene.disturbance.seed = seed;
        }
        scene
            .validate()
            .map_err(|InvalidField { key, reason }| match flag_for(self, &key) {
                Some(flag) => flag_error(flag, reason),
                None => SceneError::Invalid {
                    origin: format!("scene '{}'", scene.name),
                    key,
                    reason,
                },
            })
    }
}
