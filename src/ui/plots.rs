//! Live plots: P vs d with the equilibrium branches of the live R and k_c drawn over the live
//! trace (the analytic elastica of R = 0 while there are none), and the energies vs t; sweeps
//! up and down drawn in different colours so hysteresis shows, a marker at the current state
//! and an asterisk where the rod jumps (the writhe changes by more than
//! [`JUMP_WRITHE_TURNS`] within [`JUMP_WINDOW_S`]). The legend sits above the plot, out of the
//! data, and the P–d axes stay put while the trace grows (fixed default bounds, reset when
//! the branches change).

use super::elastica;
use super::equilibria::{BranchLatency, BranchPlot, BranchStatus, P_CLIP};
use crate::observe::Observables;
use crate::sim_thread::HistoryEntry;
use crate::snapshot::SweepDirection;
use egui::Color32;
use egui_plot::{Legend, Line, LineStyle, MarkerShape, Plot, PlotPoint, PlotPoints, Points, Text};

/// Colour of sweeps with d increasing.
pub const UP_COLOR: Color32 = Color32::from_rgb(80, 160, 255);
/// Colour of sweeps with d decreasing.
pub const DOWN_COLOR: Color32 = Color32::from_rgb(255, 140, 40);
/// Colour of the stable equilibrium branches (the paper draws them red).
pub const BRANCH_COLOR: Color32 = Color32::from_rgb(230, 60, 60);
/// Colour of the unstable branches (dashed).
pub const UNSTABLE_COLOR: Color32 = Color32::from_rgb(240, 150, 150);
/// Colour of the bifurcation triangles.
pub const BIFURCATION_COLOR: Color32 = Color32::from_rgb(255, 215, 70);
/// Colour of the current-state marker.
pub const NOW_COLOR: Color32 = Color32::WHITE;
/// Colour of the jump asterisks.
pub const JUMP_COLOR: Color32 = Color32::from_rgb(120, 255, 160);
/// The live trace is drawn under the branches, slightly transparent.
const TRACE_ALPHA: u8 = 170;

/// A jump: the writhe changes by more than this many turns …
pub const JUMP_WRITHE_TURNS: f64 = 0.3;
/// … within this simulated time (s).
pub const JUMP_WINDOW_S: f64 = 1.0;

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
    /// (d, P) where a jump began.
    pub jumps: Vec<[f64; 2]>,
    /// (t, writhe) of the last [`JUMP_WINDOW_S`], for finding jumps.
    recent_writhe: std::collections::VecDeque<(f64, f64)>,
    /// Inside a jump (the writhe still changing fast).
    in_jump: bool,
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
        self.find_jump(o);
        push_capped(&mut self.bending, [o.t, o.bending_energy]);
        push_capped(&mut self.torsion, [o.t, o.torsion_energy]);
        push_capped(&mut self.total, [o.t, o.strain_energy]);
    }
}

impl PlotHistory {
    /// The current state (d, P): the last point of the last trace.
    pub fn current(&self) -> Option<[f64; 2]> {
        self.traces.last().and_then(|t| t.p_vs_d.last()).copied()
    }

    fn find_jump(&mut self, o: &Observables) {
        if !(o.t.is_finite() && o.writhe.is_finite()) {
            return;
        }
        if self.recent_writhe.back().is_some_and(|&(t, _)| o.t < t) {
            self.recent_writhe.clear(); // time went back: a new run
        }
        self.recent_writhe.push_back((o.t, o.writhe));
        while self
            .recent_writhe
            .front()
            .is_some_and(|&(t, _)| o.t - t > JUMP_WINDOW_S)
        {
            self.recent_writhe.pop_front();
        }
        let Some(&(t0, w0)) = self.recent_writhe.front() else {
            return;
        };
        let change = (o.writhe - w0).abs();
        let full_window = o.t - t0 >= 0.9 * JUMP_WINDOW_S;
        if !self.in_jump && full_window && change > JUMP_WRITHE_TURNS {
            self.in_jump = true;
            self.jumps.push([o.d, o.end_tension]);
        } else if self.in_jump && change < 0.5 * JUMP_WRITHE_TURNS {
            self.in_jump = false;
        }
    }
}

/// Draws the equilibrium branches into the P–d plot: stable runs solid, unstable dashed,
/// thinner than the live trace; triangles at the bifurcations; each branch's label at its
/// last point.
fn branches_ui(plot: &mut egui_plot::PlotUi<'_>, branches: &BranchPlot) {
    for run in &branches.runs {
        let (color, style) = if run.stable {
            (BRANCH_COLOR, LineStyle::Solid)
        } else {
            (UNSTABLE_COLOR, LineStyle::dashed_loose())
        };
        plot.line(
            Line::new("", PlotPoints::from(run.points.clone()))
                .color(color)
                .width(1.6)
                .style(style),
        );
    }
    if !branches.bifurcations.is_empty() {
        plot.points(
            Points::new("", PlotPoints::from(branches.bifurcations.clone()))
                .shape(MarkerShape::Up)
                .filled(true)
                .radius(5.0)
                .color(BIFURCATION_COLOR),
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

/// The y range (normalized P) the P–d plot starts at: the branches' extent (clipped to
/// ±[`P_CLIP`]) with the elastica's first mode, padded; the elastica alone while there are
/// no branches; ±[`P_CLIP`] for a scene the branches (and the elastica) do not describe.
fn p_bounds(branches: &BranchStatus) -> (f64, f64) {
    let (mut lo, mut hi) = (-1.5f64, 0.5f64);
    match branches {
        BranchStatus::Ready(b) => {
            for [_, p] in b.runs.iter().flat_map(|r| &r.points) {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        BranchStatus::Failed(_) => (lo, hi) = (-P_CLIP, P_CLIP),
        BranchStatus::Idle | BranchStatus::Pending => lo = -P_CLIP,
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The marker of a legend entry, drawn as the plot draws the item.
#[derive(Clone, Copy)]
enum Glyph {
    Line,
    Dashed,
    Triangle,
    Dot,
    Asterisk,
}

/// One legend entry: its marker in the item's colour and its name.
fn legend_entry(ui: &mut egui::Ui, glyph: Glyph, color: Color32, name: &str) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(18.0, 12.0), egui::Sense::hover());
    let p = ui.painter();
    let c = rect.center();
    let stroke = egui::Stroke::new(2.0, color);
    match glyph {
        Glyph::Line => {
            p.line_segment([rect.left_center(), rect.right_center()], stroke);
        }
        Glyph::Dashed => {
            for k in 0..3 {
                let x = rect.left() + 7.0 * k as f32;
                p.line_segment([egui::pos2(x, c.y), egui::pos2(x + 4.0, c.y)], stroke);
            }
        }
        Glyph::Triangle => {
            let pts = vec![
                c + egui::vec2(0.0, -5.0),
                c + egui::vec2(5.0, 4.0),
                c + egui::vec2(-5.0, 4.0),
            ];
            p.add(egui::Shape::convex_polygon(pts, color, egui::Stroke::NONE));
        }
        Glyph::Dot => {
            p.circle_filled(c, 4.0, color);
        }
        Glyph::Asterisk => {
            for k in 0..3 {
                let a = std::f32::consts::PI * k as f32 / 3.0;
                let d = 5.0 * egui::vec2(a.cos(), a.sin());
                p.line_segment([c - d, c + d], egui::Stroke::new(1.5, color));
            }
        }
    }
    ui.label(egui::RichText::new(name).small());
}

/// The P–d legend, above the plot: only what the plot shows.
fn p_d_legend_ui(ui: &mut egui::Ui, history: &PlotHistory, branches: &BranchStatus) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        let up = history
            .traces
            .iter()
            .any(|t| t.direction != SweepDirection::Down);
        let down = history
            .traces
            .iter()
            .any(|t| t.direction == SweepDirection::Down);
        if up {
            legend_entry(ui, Glyph::Line, UP_COLOR, "sweep up ");
        }
        if down {
            legend_entry(ui, Glyph::Line, DOWN_COLOR, "sweep down ");
        }
        if let BranchStatus::Ready(b) = branches {
            legend_entry(ui, Glyph::Line, BRANCH_COLOR, "stable ");
            if b.runs.iter().any(|r| !r.stable) {
                legend_entry(ui, Glyph::Dashed, UNSTABLE_COLOR, "unstable ");
            }
            if !b.bifurcations.is_empty() {
                legend_entry(ui, Glyph::Triangle, BIFURCATION_COLOR, "bifurcation ");
            }
        } else if !matches!(branches, BranchStatus::Failed(_)) {
            legend_entry(ui, Glyph::Line, Color32::from_gray(140), "elastica R = 0 ");
        }
        if history.current().is_some() {
            legend_entry(ui, Glyph::Dot, NOW_COLOR, "now ");
        }
        if !history.jumps.is_empty() {
            legend_entry(ui, Glyph::Asterisk, JUMP_COLOR, "jump");
        }
    });
}

/// The two plots, stacked, sharing the available height. The P–d plot shows the live trace
/// under the equilibrium branches of `branches` when ready (else the analytic elastica,
/// R = 0), the current state and the jumps, the legend above it, and a line under it while
/// the branches are traced, when tracing failed, or saying how long the trace of the live
/// targets took (`latency`).
pub fn plots_ui(
    ui: &mut egui::Ui,
    history: &PlotHistory,
    branches: &BranchStatus,
    latency: Option<BranchLatency>,
) {
    let h = (ui.available_height() * 0.5 - 40.0).max(80.0);
    ui.label("end tension P vs end shortening d");
    p_d_legend_ui(ui, history, branches);
    let (y0, y1) = p_bounds(branches);
    // Start from fixed bounds, and again when they change (new branches): the axes do not
    // creep while the trace grows, so the tick labels stay put.
    let bounds_id = ui.scope_id().with("p_vs_d_default_bounds");
    let changed = ui.data_mut(|d| {
        let old = d.get_temp::<(f64, f64)>(bounds_id);
        d.insert_temp(bounds_id, (y0, y1));
        old != Some((y0, y1))
    });
    let mut plot = Plot::new("p_vs_d")
        .height(h)
        .default_x_bounds(0.0, 2.0)
        .default_y_bounds(y0, y1)
        .y_axis_min_width(28.0)
        .x_axis_label("d")
        .y_axis_label("P");
    if changed {
        plot = plot.reset();
    }
    plot.show(ui, |plot| {
        if !matches!(branches, BranchStatus::Ready(_) | BranchStatus::Failed(_)) {
            plot.line(
                Line::new("", PlotPoints::from(history.elastica.clone()))
                    .color(Color32::from_gray(140))
                    .width(1.5),
            );
        }
        // The live trace first, so the branches stay visible on top of it.
        for t in &history.traces {
            let color = match t.direction {
                SweepDirection::Down => DOWN_COLOR,
                _ => UP_COLOR,
            };
            plot.line(
                Line::new("", PlotPoints::from(t.p_vs_d.clone()))
                    .color(color.gamma_multiply_u8(TRACE_ALPHA))
                    .width(3.0),
            );
        }
        if let BranchStatus::Ready(b) = branches {
            branches_ui(plot, b);
        }
        if !history.jumps.is_empty() {
            plot.points(
                Points::new("", PlotPoints::from(history.jumps.clone()))
                    .shape(MarkerShape::Asterisk)
                    .radius(7.0)
                    .color(JUMP_COLOR),
            );
        }
        if let Some(now) = history.current() {
            plot.points(
                Points::new("", PlotPoints::from(vec![now]))
                    .shape(MarkerShape::Circle)
                    .filled(true)
                    .radius(4.5)
                    .color(NOW_COLOR),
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
        BranchStatus::Ready(_) => {
            if let Some(l) = latency
                && let Some(first) = l.first_s
            {
                let refined = l
                    .refined_s
                    .filter(|&r| r > first)
                    .map_or(String::new(), |r| format!(", refined after {r:.1} s"));
                ui.small(format!(
                    "branches traced {first:.1} s after the change{refined}"
                ));
            }
        }
        BranchStatus::Idle => {}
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
