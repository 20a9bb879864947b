//! Live plots: P vs d over the equilibrium branches of the live R and k_c (the analytic
//! elastica of R = 0 while there are none), and the energies vs t; sweeps up and down drawn
//! in different colours so hysteresis shows.

use super::elastica;
use super::equilibria::{BranchPlot, BranchStatus};
use crate::observe::Observables;
use crate::sim_thread::HistoryEntry;
use crate::snapshot::SweepDirection;
use egui::Color32;
use egui_plot::{
    Corner, Legend, Line, LineStyle, MarkerShape, Plot, PlotPoint, PlotPoints, Points, Text,
};

/// Colour of sweeps with d increasing.
pub const UP_COLOR: Color32 = Color32::from_rgb(80, 160, 255);
/// Colour of sweeps with d decreasing.
pub const DOWN_COLOR: Color32 = Color32::from_rgb(255, 140, 40);
/// Colour of the equilibrium branches (the paper draws them red).
pub const BRANCH_COLOR: Color32 = Color32::from_rgb(210, 95, 95);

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

/// Draws the equilibrium branches into the P–d plot: stable runs solid, unstable dashed,
/// thinner than the live trace; triangles at the bifurcations; each branch's label at its
/// last point.
fn branches_ui(plot: &mut egui_plot::PlotUi<'_>, branches: &BranchPlot) {
    for run in &branches.runs {
        let (name, style) = if run.stable {
            ("equilibria stable", LineStyle::Solid)
        } else {
            ("equilibria unstable", LineStyle::dashed_loose())
        };
        plot.line(
            Line::new(name, PlotPoints::from(run.points.clone()))
                .color(BRANCH_COLOR)
                .width(1.2)
                .style(style),
        );
    }
    if !branches.bifurcations.is_empty() {
        plot.points(
            Points::new(
                "bifurcation",
                PlotPoints::from(branches.bifurcations.clone()),
            )
            .shape(MarkerShape::Up)
            .filled(true)
            .radius(4.0)
            .color(BRANCH_COLOR),
        );
    }
    for (label, [d, p]) in &branches.labels {
        plot.text(
            Text::new("", PlotPoint::new(*d, *p), label.as_str())
                .color(BRANCH_COLOR)
                .anchor(egui::Align2::LEFT_BOTTOM),
        );
    }
}

/// The two plots, stacked, sharing the available height. The P–d plot shows the equilibrium
/// branches of `branches` when ready, else the analytic elastica (R = 0), and a line under
/// it while the branches are traced or when tracing failed.
pub fn plots_ui(ui: &mut egui::Ui, history: &PlotHistory, branches: &BranchStatus) {
    let h = (ui.available_height() * 0.5 - 24.0).max(80.0);
    ui.label("end tension P vs end shortening d");
    Plot::new("p_vs_d")
        .height(h)
        // Bottom left stays clear: the branches and the trace fall to the right.
        .legend(Legend::default().position(Corner::LeftBottom))
        .x_axis_label("d")
        .y_axis_label("P")
        .show(ui, |plot| {
            if let BranchStatus::Ready(b) = branches {
                branches_ui(plot, b);
            } else {
                plot.line(
                    Line::new("elastica R = 0", PlotPoints::from(history.elastica.clone()))
                        .color(Color32::from_gray(140))
                        .width(1.5),
                );
            }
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
    match branches {
        BranchStatus::Pending => {
            ui.small("tracing equilibria…");
        }
        BranchStatus::Failed(e) => {
            ui.small(format!("no equilibrium branches: {e}"));
        }
        BranchStatus::Idle | BranchStatus::Ready(_) => {}
    }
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
