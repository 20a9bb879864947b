//! The rod renderer: wgpu, independent of the solver and of any window.
//!
//! It takes a [`RodSnapshot`](hockle_core::snapshot::RodSnapshot) (centerline, material frames,
//! curvature, internal force, energy density, clamp poses) and draws it. The draw pipeline of
//! one frame:
//!
//! 1. **CPU meshing** ([`mesh`]): a tube of [`mesh::TUBE_SIDES`] sides is swept along the
//!    centerline using the material frame (a1, a2) of every node, so the mesh turns with the
//!    material; every vertex carries its angle around the tube measured from a1 (as a fraction
//!    of a turn) for the stripe shader, a smooth normal and a colour from the colour-by mode
//!    ([`color`]). End caps close the tube; both clamps are boxes oriented by their poses with
//!    a marked a1 face, so a twisting clamp visibly turns. A ground grid and an axis triad are
//!    built as lines.
//! 2. **Upload**: vertex/index buffers are rewritten (grown when needed) and one uniform
//!    block (view-projection, eye, light, stripe width) is written.
//! 3. **Pass** ([`renderer`]): one render pass into a 4× MSAA colour target with a depth
//!    buffer, resolved into a single-sampled `Rgba8UnormSrgb` texture: lines first (grid, triad),
//!    then the lit surfaces (`crates/hockle-render/shaders/rod.wgsl`: Blinn–Phong with a hemisphere ambient; two
//!    contrasting stripes at the a1 and −a1 sides, anti-aliased with `fwidth`).
//! 4. **Output**: either the resolved texture is shown by the viewer (an egui image), or it is
//!    copied into a buffer with rows padded to 256 bytes and read back into an
//!    [`image::RgbaImage`] ([`offscreen`]); [`headless`] frames runs and single snapshots and
//!    draws a colour bar into the image, and [`png_writer`] encodes PNGs on a thread.
//!
//! The camera ([`camera`]) is an orbit camera about a target point, world up +z, with a fit
//! view that frames a bounding box. Errors are [`RenderError`]; none of this module's types
//! leak into the simulation core.

pub mod camera;
pub mod color;
pub mod error;
pub mod gpu;
pub mod headless;
pub mod legend;
pub mod mesh;
pub mod offscreen;
pub mod png_writer;
pub mod renderer;
#[cfg(any(test, feature = "testing"))]
pub mod synthetic;

pub use camera::OrbitCamera;
pub use color::{ColorBy, ColorRange};
pub use error::RenderError;
pub use gpu::GpuContext;
pub use headless::{CameraMode, ViewSettings, render_snapshot_to_image};
pub use renderer::Renderer;
