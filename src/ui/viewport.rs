//! The 3-D view inside the egui layout: the rod renderer draws into its own offscreen MSAA
//! target, whose resolved texture egui shows as an image; mouse input drives the orbit
//! camera; a colour bar with its range is painted over it by egui.
//!
//! The camera is the user's: it is fitted at the start, on a reset and on request (Fit view,
//! F, double-click) to the rod and the path its moving clamp will travel, and never refitted
//! behind the user's back; the "follow" view option tracks the rod instead (keeping the
//! user's direction).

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
    ground_z_m: Option<f32>,
    /// Size of the last drawn view (px).
    view_size: (u32, u32),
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
            ground_z_m: None,
            view_size: (16, 9),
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

    /// The camera for an exported image of `size`: the view's own camera, widened where the
    /// image is narrower than the view, so the image shows at least what the view shows.
    pub fn export_camera(&self, size: (u32, u32)) -> OrbitCamera {
        let aspect = |s: (u32, u32)| s.0 as f32 / s.1.max(1) as f32;
        self.camera.for_aspect(aspect(self.view_size), aspect(size))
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

    /// Shows the view in all of `ui`'s remaining space; `d_max` (normalized by L) is the
    /// farthest end shortening the loading will reach, framed by a fit.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        snap: &Arc<RodSnapshot>,
        view: &ViewChoice,
        egui_renderer: &RwLock<egui_wgpu::Renderer>,
        d_max: f64,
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
        self.view_size = size;
        if self.fit_pending || view.follow {
            let m = mesh::build(
                snap,
                &MeshOptions {
                    grid: false,
                    ..MeshOptions::default()
                },
            );
            let (lo, hi) = if view.follow {
                m.bounds
            } else {
                run_extent(snap, m.bounds, d_max)
            };
            let mut fitted = self.camera;
            fitted.fit_box(lo, hi, aspect, 0.04);
            if self.fit_pending {
                self.camera = fitted;
                self.ground_z_m = Some(lo.z - 0.05 * snap.length_m as f32);
            } else {
                // Follow: ease toward the rod's box; the direction stays the user's.
                let w = 0.2;
                self.camera.target = self.camera.target.lerp(fitted.target, w);
                self.camera.distance_m += w * (fitted.distance_m - self.camera.distance_m);
                if (self.camera.distance_m - fitted.distance_m).abs() > 1e-3 * fitted.distance_m
                    || (self.camera.target - fitted.target).length() > 1e-3 * fitted.distance_m
                {
                    ui.ctx().request_repaint();
                }
            }
            self.fit_pending = false;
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

/// The box a fit frames: the rod's `bounds` and the segment its moving clamp travels along
/// the clamp axis up to end shortening `d_max`, widened by 0.3 L across the axis for the
/// loops that form on the way (m).
pub fn run_extent(
    snap: &RodSnapshot,
    bounds: (glam::Vec3, glam::Vec3),
    d_max: f64,
) -> (glam::Vec3, glam::Vec3) {
    let v = |p: [f64; 3]| glam::Vec3::from(p.map(|x| x as f32));
    let (p0, p1) = (v(snap.fixed_clamp.position), v(snap.moving_clamp.position));
    let l = snap.length_m as f32;
    let axis = (p1 - p0).normalize_or(glam::Vec3::Z);
    let d_now = snap.observables.d as f32;
    let far = p1 - axis * ((d_max as f32).max(d_now) - d_now) * l;
    if !far.is_finite() {
        return bounds;
    }
    let across = glam::Vec3::splat(0.3 * l) * (glam::Vec3::ONE - axis.abs());
    let (lo, hi) = (p0.min(p1).min(far) - across, p0.max(p1).max(far) + across);
    (bounds.0.min(lo), bounds.1.max(hi))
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
