//! Live plots: P vs d over the analytic elastica (R = 0), and the energies vs t; sweeps up
//! and down drawn in different colours so hysteresis shows.

use super::elastica;
use crate::observe::Observables;
use crate::sim_thread::HistoryEntry;
use crate::snapshot::SweepDirection;
use egui::Color32;
use egui_plot::{Legend, Line, Plot, PlotPoints};

/// Colour of sweeps with d increasing.
pub const UP_COLOR: Color32 = Color32::from_rgb(80, 160, 255);
/// Colour of sweeps with d decreasing.
pub const DOWN_COLOR: Color32 = Color32::from_rgb(255, 140, 40);

/// A stretch of one sweep direction.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Up or down (a trace never changes direction; holds join the current trace).
    pub direction: SweepDirection,
    /// (d, P) points.
    pub p_vs_d: Vec<[f64; 2]>,
}

/// Everything the plots show, accumulated from the worker's history.
#[derive(Clone, Debug, Default)]
pub struct PlotHistory {
    /// P–d traces, split where the sweep direction changes.
    pub traces: Vec<Trace>,
    /// (t, U_b) points.
    pub bending: Vec<[f64; 2]>,
    /// (t, U_t) points.
    pub torsion: Vec<[f64; 2]>,
    /// (t, U) points.
    pub total: Vec<[f64; 2]>,
    /// Analytic elastica (d, P).
    pub elastica: Vec<[f64; 2]>,
}

/// Points kept per series before the older half is thinned.
const MAX_POINTS: usize = 50_000;

fn push_capped(v: &mut Vec<[f64; 2]>, p: [f64; 2]) {
    if v.len() >= MAX_POINTS {
        // Keep every other point of the older half.
        let half = v.len() / 2;
        let thinned: Vec<[f64; 2]> = v[..half].iter().step_by(2).copied().collect();
        v.splice(..half, thinned);
    }
    v.push(p);
}

impl PlotHistory {
    /// An empty history with the reference curve.
    pub fn new() -> Self {
        PlotHistory {
            // Beyond P ≈ −40 (d ≈ 1.8) the curve plunges toward −∞ at d = 2 and would squash
            // the trajectory's scale.
            elastica: elastica::reference_curve(200)
                .into_iter()
                .filter(|&(_, p)| p >= -40.0)
                .map(|(d, p)| [d, p])
                .collect(),
            ..PlotHistory::default()
        }
    }

    /// Appends the worker's history entries (a reset entry clears the plots).
    pub fn extend(&mut self, entries: &[HistoryEntry]) {
        for e in entries {
            if e.reset {
                let elastica = std::mem::take(&mut self.elastica);
                *self = PlotHistory {
                    elastica,
                    ..PlotHistory::default()
                };
            }
            self.push(&e.observables, e.direction);
        }
    }

    /// Appends one state.
    pub fn push(&mut self, o: &Observables, direction: SweepDirection) {
        let need_new = match self.traces.last() {
            None => true,
            Some(t) => direction != SweepDirection::Hold && t.direction != direction,
        };
        if need_new {
            let mut trace = Trace {
                direction,
                p_vs_d: Vec::new(),
            };
            // Continue the curve from the last point of the previous trace.
            if let Some(p) = self.traces.last().and_then(|t| t.p_vs_d.last()) {
                trace.p_vs_d.push(*p);
            }
            self.traces.push(trace);
        }
        if let Some(t) = self.traces.last_mut() {
            if t.direction == SweepDirection::Hold {
                t.direction = direction;
            }
            push_capped(&mut t.p_vs_d, [o.d, o.end_tension]);
        }
        push_capped(&mut self.bending, [o.t, o.bending_energy]);
        push_capped(&mut self.torsion, [o.t, o.torsion_energy]);
        push_capped(&mut self.total, [o.t, o.strain_energy]);
    }
}

/// The two plots, stacked, sharing the available height.
pub fn plots_ui(ui: &mut egui::Ui, history: &PlotHistory) {
    let h = (ui.available_height() * 0.5 - 8.0).max(80.0);
    ui.label("end tension P vs end shortening d");
    Plot::new("p_vs_d")
        .height(h)
        .legend(Legend::default())
        .x_axis_label("d")
        .y_axis_label("P")
        .show(ui, |plot| {
            plot.line(
                Line::new("elastica R = 0", PlotPoints::from(history.elastica.clone()))
                    .color(Color32::from_gray(140))
                    .width(1.5),
            );
            let mut named_up = false;
            let mut named_down = false;
            for t in &history.traces {
                let (name, color) = match t.direction {
                    SweepDirection::Down => {
                        let n = if named_down { "" } else { "sweep down" };
                        named_down = true;
                        (n, DOWN_COLOR)
                    }
                    _ => {
                        let n = if named_up { "" } else { "sweep up" };
                        named_up = true;
                        (n, UP_COLOR)
                    }
                };
                plot.line(
                    Line::new(name, PlotPoints::from(t.p_vs_d.clone()))
                        .color(color)
                        .width(2.0),
                );
            }
        });
    ui.label("strain energy vs t");
    Plot::new("energies")
        .height(h)
        .legend(Legend::default())
        .x_axis_label("t (s)")
        .y_axis_label("U")
        .show(ui, |plot| {
            for (name, pts, color) in [
                (
                    "U_b bending",
                    &history.bending,
                    Color32::from_rgb(90, 200, 120),
                ),
                (
                    "U_t torsion",
                    &history.torsion,
                    Color32::from_rgb(220, 90, 200),
                ),
                ("U total", &history.total, Color32::from_gray(220)),
            ] {
                plot.line(Line::new(name, PlotPoints::from(pts.clone())).color(color));
            }
        });
}
