//! hockle: nonlinear dynamics of Kirchhoff rods (Goyal, Perkins & Lee 2005).
//!
//! The core (`rod`, `solver`, `geometry`, `observe`, `analytic`, `scenario`) knows nothing of
//! windows or GPUs; `render`, `ui` and `sim_thread` build the viewer on top of it.

pub mod analytic;
pub mod bench;
pub mod cli;
pub mod equilibrium;
pub mod figure;
pub mod geometry;
pub mod observe;
pub mod render;
pub mod rod;
pub mod scenario;
pub mod sim_thread;
pub mod simulation;
pub mod snapshot;
pub mod solver;
pub mod ui;
