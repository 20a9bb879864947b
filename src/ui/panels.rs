//! The side panels: scene, live controls, readouts, view options and export. Each takes the
//! `Ui` and the state it edits and returns the commands for the worker; none touches the
//! window or the GPU.

use super::controls::{Controls, D_SLIDER_MAX, SPEED_RANGE};
use super::presets;
use crate::render::color::ColorScale;
use crate::render::{ColorBy, ColorRange};
use crate::sim_thread::{Command, SimFrame};
use crate::simulation::MIN_D_TARGET;

/// Scene picker and the preset's teaching text (what to watch for); returns the chosen
/// preset's name when one is picked or "Reset" is pressed.
pub fn scene_ui(ui: &mut egui::Ui, selected: &mut String) -> Option<String> {
    ui.heading("Scene");
    let mut reset = None;
    ui.horizontal(|ui| {
        let combo = egui::ComboBox::from_id_salt("preset")
            .selected_text(selected.as_str())
            .show_ui(ui, |ui| {
                for name in presets::preset_names() {
                    if ui
                        .selectable_value(selected, (*name).to_string(), *name)
                        .clicked()
                    {
                        reset = Some((*name).to_string());
                    }
                }
            });
        combo
            .response
            .widget_info(|| egui::WidgetInfo::labeled(egui::Role::ComboBox, true, "preset"));
        if ui.button("Reset").clicked() {
            reset = Some(selected.clone());
        }
    });
    if let Some(text) = presets::teaching_text(selected) {
        ui.label(egui::RichText::new(text).italics());
    }
    reset
}

/// The scene's self-contact switch and what it means; true when the user changed it (the
/// caller then restarts the scene with it, as for a new preset).
pub fn contact_ui(ui: &mut egui::Ui, on: &mut bool) -> bool {
    let changed = ui
        .checkbox(on, "self-contact")
        .on_hover_text("keep the rod from passing through itself; changing it restarts the scene")
        .changed();
    ui.label(if *on {
        "Self-contact is on: the rod cannot pass through itself."
    } else {
        "Self-contact is off: the rod may pass through itself."
    });
    changed
}

/// A slider that leaves a value set from elsewhere (the worker's state, possibly outside
/// the range) as it is, and clamps only what the user drags or types.
fn slider<'a>(
    value: &'a mut f64,
    range: std::ops::RangeInclusive<f64>,
    text: &str,
) -> egui::Slider<'a> {
    egui::Slider::new(value, range)
        .text(text)
        .clamping(egui::SliderClamping::Edits)
}

/// `x` with `decimals` decimals where that shows it (|x| ≥ 0.1 or zero), else in
/// scientific notation with three significant digits: the µs and nm of a DNA scene read as
/// well as the seconds and metres of a cable.
pub fn readable(x: f64, decimals: usize) -> String {
    if x == 0.0 || x.abs() >= 0.1 {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.2e}")
    }
}

/// Live controls; returns the commands their changes call for.
pub fn controls_ui(ui: &mut egui::Ui, c: &mut Controls) -> Vec<Command> {
    let old = c.clone();
    let mut extra = Vec::new();
    ui.heading("Live controls");
    // From the clamp's floor, below which no target is driven.
    ui.add(slider(&mut c.d_target, MIN_D_TARGET..=c.d_max, "d target").fixed_decimals(3))
        .on_hover_text(if c.d_max < D_SLIDER_MAX {
            "coaxial clamps meet at d = 1, where the tube with self-contact cannot pass \
             itself: set loading.clamp_offset to at least its diameter to go further"
        } else {
            "end-shortening target (normalized by L)"
        });
    ui.add(slider(&mut c.twist_target_turns, -5.0..=5.0, "twist R (turns)").fixed_decimals(2));
    ui.add(slider(&mut c.coupling, -0.5..=0.5, "coupling k_c").fixed_decimals(3));
    ui.add(
        slider(&mut c.rate_m_per_s, 1e-4..=0.2, "rate (m/s)")
            .logarithmic(true)
            .max_decimals(5),
    );
    ui.add(slider(&mut c.gravity_m_per_s2, 0.0..=20.0, "gravity |g| (m/s²)").fixed_decimals(2));
    if c.temperature_live {
        ui.add(slider(&mut c.temperature_k, 0.0..=600.0, "temperature (K)").fixed_decimals(0));
    }
    ui.horizontal(|ui| {
        ui.add(
            egui::DragValue::new(&mut c.sweep_d_end)
                .range(MIN_D_TARGET..=c.d_max)
                .speed(0.01)
                .prefix("d_end "),
        );
        ui.checkbox(&mut c.sweep_return, "and back");
        if ui.button("Sweep").clicked() {
            extra.push(Command::Sweep {
                d_end: c.sweep_d_end,
                return_sweep: c.sweep_return,
            });
            c.d_target = c.sweep_d_end;
        }
    });
    ui.horizontal(|ui| {
        let label = if c.paused { "Play" } else { "Pause" };
        if ui.button(label).clicked() {
            c.paused = !c.paused;
        }
        if ui.button("Step").clicked() {
            c.paused = true;
            extra.push(Command::Step);
        }
    });
    ui.add_enabled(
        !c.max_speed,
        slider(&mut c.speed, SPEED_RANGE, "speed (× real time)")
            .logarithmic(true)
            .max_decimals(2),
    );
    ui.checkbox(&mut c.max_speed, "as fast as possible")
        .on_hover_text("ignore the speed slider and step as fast as the solver can");
    // A sweep sets the target itself; do not also send SetDTarget (it would clear the queue).
    let mut out = c.commands_since(&old);
    if !extra.is_empty() {
        out.retain(|cmd| !matches!(cmd, Command::SetDTarget(_)));
    }
    out.extend(extra);
    out
}

/// Readouts of the latest frame.
pub fn readouts_ui(ui: &mut egui::Ui, frame: Option<&SimFrame>) {
    ui.heading("Readouts");
    let Some(f) = frame else {
        ui.label("waiting for the first snapshot…");
        return;
    };
    let o = &f.snapshot.observables;
    egui::Grid::new("readouts")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            let cell = |ui: &mut egui::Ui, name: &str, value: String| {
                ui.label(name);
                ui.monospace(value);
            };
            cell(ui, "t (s)", readable(o.t, 2));
            cell(ui, "d", format!("{:.4}", o.d));
            ui.end_row();
            cell(ui, "P", format!("{:+.4}", o.end_tension));
            cell(ui, "T", format!("{:+.4}", o.end_torque));
            ui.end_row();
            cell(ui, "U_b", format!("{:.4}", o.bending_energy));
            cell(ui, "U_t", format!("{:.4}", o.torsion_energy));
            ui.end_row();
            if o.coupling_work != 0.0 {
                // Only a coupled rod has it (docs/numerics.md §15).
                ui.label("W_c").on_hover_text(
                    "Work the tension–torsion coupling has done on the rod since the start, \
                     normalized like U: on an inextensible rod eq. 19 puts energy in and \
                     takes it out by itself (docs/numerics.md §15).",
                );
                ui.monospace(format!("{:+.4}", o.coupling_work));
                ui.end_row();
            }
            cell(ui, "φ (rad)", format!("{:.3}", o.loop_angle));
            cell(ui, "Tw", format!("{:+.3}", o.twist));
            ui.end_row();
            cell(ui, "Wr", format!("{:+.3}", o.writhe));
            cell(ui, "Lk", format!("{:+.3}", o.link()));
            ui.end_row();
            cell(ui, "closure", format!("{:.2e}", o.closure_error));
            cell(ui, "Newton", format!("{}", o.newton_iters));
            ui.end_row();
            if let Some(gap_m) = f.snapshot.contact_min_gap_m {
                cell(ui, "contacts", format!("{}", o.contacts));
                cell(
                    ui,
                    "min gap (mm)",
                    if gap_m.is_finite() {
                        format!("{:.3}", gap_m * 1e3)
                    } else {
                        "–".into()
                    },
                );
                ui.end_row();
            }
            // No step since the start or the last reset: nothing measured yet.
            let measured = f.stats.steps > 0;
            cell(
                ui,
                "ms/step",
                if measured {
                    format!("{:.2}", f.stats.ms_per_step)
                } else {
                    "–".into()
                },
            );
            cell(
                ui,
                "× real time",
                if measured && f.stats.real_time_factor > 0.0 {
                    readable(f.stats.real_time_factor, 1)
                } else {
                    "–".into()
                },
            );
            ui.end_row();
        });
    if let Some(warning) = f.snapshot.self_crossings.warning() {
        // Self-contact off: what the shapes on screen have been through (docs/numerics.md §13).
        ui.colored_label(ui.visuals().warn_fg_color, format!("Warning: {warning}."));
    }
    let state = if f.stats.paused {
        "paused"
    } else if f.stats.at_rest {
        "at rest (solver sleeping)"
    } else {
        "running"
    };
    ui.label(format!("{state}, {} steps", f.stats.steps));
}

/// What the 3-D view shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewChoice {
    /// Colour-by mode.
    pub color_by: ColorBy,
    /// Stripes on the tube.
    pub stripes: bool,
    /// Ground grid and triad.
    pub grid: bool,
    /// Clamp blocks.
    pub clamps: bool,
    /// Colour range: automatic per frame, or locked.
    pub range: ColorRange,
    /// The camera tracks the rod (otherwise it moves only when the user moves it or asks
    /// for a fit).
    pub follow: bool,
}

impl Default for ViewChoice {
    fn default() -> Self {
        ViewChoice {
            color_by: ColorBy::Plain,
            stripes: true,
            grid: true,
            clamps: true,
            range: ColorRange::Auto,
            follow: false,
        }
    }
}

/// View options; `current` is the colour scale on screen (locked by "lock range"). Returns
/// true when "Fit view" is pressed.
pub fn view_ui(ui: &mut egui::Ui, v: &mut ViewChoice, current: Option<ColorScale>) -> bool {
    ui.heading("View");
    let before = v.color_by;
    egui::ComboBox::from_label("colour by")
        .selected_text(v.color_by.label())
        .show_ui(ui, |ui| {
            for mode in ColorBy::ALL {
                ui.selectable_value(&mut v.color_by, mode, mode.label());
            }
        });
    if v.color_by != before {
        v.range = ColorRange::Auto;
    }
    if v.color_by != ColorBy::Plain {
        let mut locked = matches!(v.range, ColorRange::Fixed(..));
        if ui
            .checkbox(&mut locked, "lock colour range")
            .on_hover_text("keep the current range instead of rescaling every frame")
            .changed()
        {
            v.range = match (locked, current) {
                (true, Some(s)) => ColorRange::Fixed(s.min, s.max),
                _ => ColorRange::Auto,
            };
        }
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut v.stripes, "stripes");
        ui.checkbox(&mut v.grid, "grid");
        ui.checkbox(&mut v.clamps, "clamps");
    });
    let fit = ui
        .horizontal(|ui| {
            let fit = ui.button("Fit view (F)").clicked();
            ui.checkbox(&mut v.follow, "follow")
                .on_hover_text("keep the rod in view as it moves (the direction stays yours)");
            fit
        })
        .inner;
    ui.small("drag: orbit · right/middle drag or shift: pan · wheel: zoom");
    fit
}

/// Export settings edited by [`export_ui`].
#[derive(Clone, Debug, PartialEq)]
pub struct ExportChoice {
    /// Folder of PNG frames, CSV and screenshots.
    pub folder: String,
    /// Record every K-th step.
    pub every: usize,
    /// Frame size (pixels).
    pub size: (u32, u32),
}

impl Default for ExportChoice {
    fn default() -> Self {
        ExportChoice {
            folder: "hockle-export".into(),
            every: 10,
            size: (1280, 720),
        }
    }
}

/// What the user asked of the export panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportAction {
    /// Start recording a PNG sequence.
    StartRecording,
    /// Stop recording.
    StopRecording,
    /// Write the observables CSV of the run so far.
    SaveCsv,
    /// Take a screenshot of the window.
    Screenshot,
}

/// Export panel; `status` is shown under it.
pub fn export_ui(
    ui: &mut egui::Ui,
    e: &mut ExportChoice,
    recording: bool,
    status: &str,
) -> Option<ExportAction> {
    ui.heading("Export");
    let mut action = None;
    ui.horizontal(|ui| {
        let label = ui.label("folder");
        ui.add_enabled(!recording, egui::TextEdit::singleline(&mut e.folder))
            .labelled_by(label.id);
    });
    ui.add_enabled_ui(!recording, |ui| {
        ui.horizontal(|ui| {
            ui.add(
                egui::DragValue::new(&mut e.every)
                    .range(1..=10_000)
                    .prefix("every "),
            );
            ui.add(
                egui::DragValue::new(&mut e.size.0)
                    .range(16..=8192)
                    .suffix(" ×"),
            );
            ui.add(
                egui::DragValue::new(&mut e.size.1)
                    .range(16..=8192)
                    .suffix(" px"),
            );
        });
    });
    ui.horizontal(|ui| {
        if recording {
            if ui.button("Stop recording").clicked() {
                action = Some(ExportAction::StopRecording);
            }
        } else if ui.button("Record PNGs").clicked() {
            action = Some(ExportAction::StartRecording);
        }
        if ui.button("Save CSV").clicked() {
            action = Some(ExportAction::SaveCsv);
        }
        if ui.button("Screenshot (F12)").clicked() {
            action = Some(ExportAction::Screenshot);
        }
    });
    if !status.is_empty() {
        ui.small(status);
    }
    action
}
