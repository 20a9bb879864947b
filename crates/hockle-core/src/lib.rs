//! hockle-core: the Kirchhoff rod of Goyal, Perkins & Lee (2005) without any GPU or window.
//!
//! Each module's doc names the paper's equations it implements.
//!
//! - [`rod`]: parameters, constitutive law, loads and the state (v, ω, κ, f).
//! - [`solver`]: the box scheme in space and the generalized-α method in time, the
//!   almost-block-diagonal Newton step, step control and the exact closure.
//! - [`geometry`]: frames and centerline reconstructed from the curvature.
//! - [`contact`]: self-contact of the rod as a tube: segment distances, the barrier, the broad phase.
//! - [`observe`]: end tension, end moment, strain energy, twist and writhe.
//! - [`analytic`]: the elastica and the linear vibration modes used as references.
//! - [`equilibrium`]: equilibrium branches by shooting and continuation, their stability.
//! - [`scenario`]: scenes (TOML presets and files) and the end-loading protocol.
//! - [`simulation`]: a scene advanced step by step, with its snapshots.
//! - [`snapshot`]: the immutable picture of the rod that renderers and UIs read.
//!
//! Nothing here depends on a graphics, window or plotting crate; the renderer
//! (`hockle-render`) reads [`snapshot`] only.

pub mod analytic;
pub mod contact;
pub mod equilibrium;
pub mod geometry;
pub mod observe;
pub mod rod;
pub mod scenario;
pub mod simulation;
pub mod snapshot;
pub mod solver;
