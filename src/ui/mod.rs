//! The interactive viewer: winit window, egui panels, live plots, the 3-D view.
//!
//! Layout: the left panel holds the scene picker, the live controls, the view options and
//! export; the right panel the readouts and the live plots (P vs d over the analytic
//! elastica, energies vs t); the 3-D view fills the middle.
//!
//! **3-D view as a texture, not a paint callback.** The rod renderer draws into its own
//! offscreen 4× MSAA target with a depth buffer, and egui shows the resolved texture as an
//! image. This is the very code path the headless renderer and its pixel tests use, so what
//! the tests check is what the window shows; it keeps MSAA and depth independent of egui's
//! render pass (single-sampled, no depth buffer by default); and an unchanged view (no new
//! snapshot, no camera move) is not redrawn at all — egui reuses the texture. A paint
//! callback would draw inside egui's pass and need its own MSAA/depth handling there.
//!
//! Threads: the simulation runs in [`crate::sim_thread`], the equilibrium traces in
//! [`equilibria`]'s worker; the window thread never waits on a step or a trace. Frames are drawn only on input, a new snapshot or an egui request.
//!
//! The panels are plain `*_ui(ui: &mut egui::Ui, …)` functions ([`panels`], [`plots`]) over
//! window-free state ([`app::ViewerApp`], [`controls::Controls`]).

pub mod app;
pub mod controls;
pub mod elastica;
pub mod equilibria;
pub mod panels;
pub mod plots;
pub mod presets;
pub mod viewport;
pub mod window;

pub use window::ViewOptions;

use crate::scenario::Scene;

/// Opens the viewer on `scene` and runs until the window closes (or `exit_after_frames`).
///
/// # Errors
/// No display, no GPU adapter, the scene is refused, or the screenshot cannot be written.
pub fn run_viewer(scene: Scene, opts: ViewOptions) -> anyhow::Result<()> {
    window::run(scene, opts)
}

/// [`run_viewer`] on the rod model that `factory` builds from the scene instead of the solver
/// (a [`crate::model::RodModel`]: tests drive the window with synthetic geometry).
///
/// # Errors
/// As [`run_viewer`].
pub fn run_viewer_with<M: crate::model::RodModel>(
    scene: Scene,
    opts: ViewOptions,
    factory: crate::sim_thread::ModelFactory<M>,
) -> anyhow::Result<()> {
    window::run_with(scene, opts, factory)
}
