//! hockle: the application on top of the rod core — command line, viewer, studies and
//! figures (Goyal, Perkins & Lee 2005).
//!
//! The physics lives in `hockle-core` (no GPU or window types; re-exported below under its
//! module names so that `hockle::solver` and `hockle_core::solver` are the same module) and
//! the drawing of snapshots in `hockle-render` (re-exported as [`render`]). This crate adds
//! what needs both or a terminal:
//!
//! - [`cli`]: the command line, one module per subcommand;
//! - [`run`]: the run loop of `sim` and `render`, its sampling rule and the one writer of the
//!   observables CSV and PNG frames (also used by the viewer's export), over a [`model`];
//! - [`sim_thread`] and [`ui`]: the viewer's simulation worker and window;
//! - [`study`] (`hockle bench`) and [`figure`] (`hockle figure`), drawn with
//!   [`figure::plot`];
//! - [`progress`]: the progress bar of the long commands.
//!
//! Modules depend downwards only: `cli` on `run`, `study`, `figure` and `ui`; `ui` on
//! `sim_thread` and `run`; `sim_thread` and `run` on `model`; none of them on `cli`.
//! docs/architecture.md draws the crates, the data flow and the threads.

pub use hockle_core::{
    analytic, contact, equilibrium, geometry, observe, rod, scenario, simulation, snapshot, solver,
};
pub use hockle_render as render;

pub mod cli;
pub mod figure;
pub mod model;
pub mod progress;
pub mod run;
pub mod sim_thread;
pub mod study;
pub mod ui;
