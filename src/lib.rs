//! hockle: the application on top of the rod core — command line, viewer, studies and
//! figures (Goyal, Perkins & Lee 2005).
//!
//! The physics lives in `hockle-core` (no GPU or window types; re-exported below under its
//! module names so that `hockle::solver` and `hockle_core::solver` are the same module) and
//! the drawing of snapshots in `hockle-render` (re-exported as [`render`]). This crate adds
//! what needs both or a terminal: [`cli`], [`sim_thread`] and [`ui`] (the viewer), [`bench`]
//! and [`figure`]. docs/architecture.md draws the crates, the data flow and the threads.

pub use hockle_core::{
    analytic, equilibrium, geometry, observe, rod, scenario, simulation, snapshot, solver,
};
pub use hockle_render as render;

pub mod bench;
pub mod cli;
pub mod figure;
pub mod model;
pub mod progress;
pub mod run;
pub mod sim_thread;
pub mod ui;
