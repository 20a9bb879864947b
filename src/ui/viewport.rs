//! The 3-D view inside the egui layout: the rod renderer draws into its own offscreen MSAA
//! target, whose resolved texture egui shows as an image; mouse input drives the orbit
//! camera; a colour bar with its range is painted over it by egui.

use super::panels::ViewChoice;
use crate::render::Renderer;
use crate::render::camera::OrbitCamera;
use crate::render::color::{ColorBy, ColorScale, linear_to_srgb};
use crate::render::mesh::{self, MeshOptions};
use crate::snapshot::RodSnapshot;
use egui::mutex::RwLock;
use std::sync::Arc;

/// What was last drawn, to skip redrawing an unchanged view.
#[derive(Clone, PartialEq)]
struct Drawn {
    snapshot: *const RodSnapshot,
    view: ViewChoice,
    camera: OrbitCamera,
    size: (u32, u32),
}

/// The 3-D view's state: renderer, camera, the egui texture showing the frame.
pub struct Viewport3d {
    renderer: Renderer,
    /// The camera (orbit, pan, zoom).
    pub camera: OrbitCamera,
    texture: Option<egui::TextureId>,
    drawn: Option<Drawn>,
    fit_pending: bool,
    /// Rod bounds (m) when the view was last fitted: when the rod grows out of them (a
    /// sweep past d = 1 moves the clamp below the fixed one) the view is fitted again.
    fitted_bounds: Option<(glam::Vec3, glam::Vec3)>,
    ground_z_m: Option<f32>,
    scale: Option<ColorScale>,
    /// Number of 3-D frames drawn (for tests and the status line).
    pub frames_drawn: u64,
    /// Wall time of the last 3-D draw (ms).
    pub last_draw_ms: f64,
}

impl Viewport3d {
    /// A view drawing with `renderer` (which must live on egui's device).
    pub fn new(renderer: Renderer) -> Self {
        Viewport3d {
            renderer,
            camera: OrbitCamera::default(),
            texture: None,
            drawn: None,
            fit_pending: true,
            fitted_bounds: None,
            ground_z_m: None,
            scale: None,
            frames_drawn: 0,
            last_draw_ms: 0.0,
        }
    }

    /// Frames the rod at the next draw.
    pub fn request_fit(&mut self) {
        self.fit_pending = true;
        self.ground_z_m = None;
    }

    /// The colour scale of the frame on screen.
    pub fn scale(&self) -> Option<ColorScale> {
        self.scale
    }

    /// The renderer (for offscreen export frames on the same device).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Mesh options of `view`.
    pub fn mesh_options(&self, view: &ViewChoice) -> MeshOptions {
        MeshOptions {
            color_by: view.color_by,
            grid: view.grid,
            clamps: view.clamps,
            ground_z_m: self.ground_z_m,
            color_range: view.range,
            ..MeshOptions::default()
        }
    }

    /// Shows the view in all of `ui`'s remaining space.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        snap: &Arc<RodSnapshot>,
        view: &ViewChoice,
        egui_renderer: &RwLock<egui_wgpu::Renderer>,
    ) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        self.handle_input(ui, &response, rect);
        let ppp = ui.ctx().pixels_per_point();
        let size = (
            ((rect.width() * ppp).round() as u32).max(1),
            ((rect.height() * ppp).round() as u32).max(1),
        );
        let aspect = size.0 as f32 / size.1 as f32;
        if self.fit_pending {
            let m = mesh::build(
                snap,
                &MeshOptions {
                    grid: false,
                    ..MeshOptions::default()
                },
            );
            self.camera.fit(m.bounds.0, m.bounds.1, aspect);
            self.ground_z_m = Some(m.bounds.0.z - 0.1 * snap.length_m as f32);
            self.fit_pending = false;
            self.fitted_bounds = Some(m.bounds);
        }
        let now = Drawn {
            snapshot: Arc::as_ptr(snap),
            view: *view,
            camera: self.camera,
            size,
        };
        if self.drawn.as_ref() != Some(&now) {
            let t0 = std::time::Instant::now();
            let opts = self.mesh_options(view);
            let m = mesh::build(snap, &opts);
            // Follow a rod that has grown out of the fitted view: refit at the next draw.
            let margin = glam::Vec3::splat(0.1 * snap.length_m as f32);
            if let Some((lo, hi)) = self.fitted_bounds
                && (m.bounds.0.cmplt(lo - margin).any() || m.bounds.1.cmpgt(hi + margin).any())
            {
                self.fit_pending = true;
                ui.ctx().request_repaint();
            }
            // Lower the ground if the rod goes below it; never jump up.
            let lowest = m.bounds.0.z - 0.05 * snap.length_m as f32;
            if self.ground_z_m.is_some_and(|g| lowest < g) {
                self.ground_z_m = Some(lowest);
            }
            self.scale = m.scale;
            self.renderer.stripes = view.stripes;
            let device = self.renderer.gpu().device.clone();
            match self.renderer.draw(&m, &self.camera, size) {
                Ok(target) => {
                    let device = &device;
                    let mut r = egui_renderer.write();
                    match self.texture {
                        None => {
                            self.texture = Some(r.register_native_texture(
                                device,
                                &target.display_view,
                                wgpu::FilterMode::Linear,
                            ));
                        }
                        Some(id) => r.update_egui_texture_from_wgpu_texture(
                            device,
                            &target.display_view,
                            wgpu::FilterMode::Linear,
                            id,
                        ),
                    }
                    self.drawn = Some(now);
                    self.frames_drawn += 1;
                }
                Err(e) => {
                    ui.painter().text(
                        rect.center(),
                        egui::Align2::CENTER_CENTER,
                        format!("3-D view failed: {e}"),
                        egui::FontId::proportional(16.0),
                        egui::Color32::RED,
                    );
                }
            }
            self.last_draw_ms = t0.elapsed().as_secs_f64() * 1e3;
        }
        if let Some(id) = self.texture {
            ui.painter().image(
                id,
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        if let Some(scale) = self.scale {
            color_bar_ui(ui, rect, &scale);
        }
    }

    fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response, rect: egui::Rect) {
        let delta = response.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if response.dragged_by(egui::PointerButton::Primary) && !shift {
            self.camera.orbit(-delta.x * 0.008, delta.y * 0.008);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary) && shift)
        {
            let h = rect.height().max(1.0);
            self.camera.pan(delta.x / h, delta.y / h);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((-scroll * 0.002).exp());
            }
            if ui.input(|i| i.key_pressed(egui::Key::F)) && !ui.ctx().egui_wants_keyboard_input() {
                self.request_fit();
            }
        }
        if response.double_clicked() {
            self.request_fit();
        }
    }
}

/// A vertical colour bar with its range and unit at the right edge of `rect`.
pub fn color_bar_ui(ui: &egui::Ui, rect: egui::Rect, scale: &ColorScale) {
    if scale.mode == ColorBy::Plain {
        return;
    }
    let painter = ui.painter_at(rect);
    let bar = egui::Rect::from_min_size(
        egui::pos2(rect.right() - 40.0, rect.top() + 40.0),
        egui::vec2(16.0, (rect.height() - 80.0).max(40.0)),
    );
    let steps = 64;
    for k in 0..steps {
        let t = 1.0 - (k as f32 + 0.5) / steps as f32;
        let c = scale
            .color_at(t)
            .map(|c| (linear_to_srgb(c) * 255.0).round() as u8);
        let y0 = bar.top() + bar.height() * k as f32 / steps as f32;
        let y1 = bar.top() + bar.height() * (k + 1) as f32 / steps as f32;
        painter.rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(bar.left(), y0),
                egui::pos2(bar.right(), y1 + 0.5),
            ),
            0.0,
            egui::Color32::from_rgb(c[0], c[1], c[2]),
        );
    }
    let font = egui::FontId::monospace(12.0);
    let color = egui::Color32::from_gray(230);
    painter.text(
        egui::pos2(bar.right(), bar.top() - 4.0),
        egui::Align2::RIGHT_BOTTOM,
        format!("{:.3e}", scale.max),
        font.clone(),
        color,
    );
    painter.text(
        egui::pos2(bar.right(), bar.bottom() + 4.0),
        egui::Align2::RIGHT_TOP,
        format!("{:.3e}", scale.min),
        font.clone(),
        color,
    );
    painter.text(
        egui::pos2(bar.left() - 6.0, bar.center().y),
        egui::Align2::RIGHT_CENTER,
        scale.mode.label(),
        font,
        color,
    );
}
