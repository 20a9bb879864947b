//! Fig. 4, 6 and 7: quasi-static buckling (ḋ = 5e-3 m/s). Panel (a) the end tension P(d),
//! panel (b) the strain energy: U(d) alone for the planar Fig. 4, U with its bending and
//! torsion parts U_b, U_t for the spatial Fig. 6 (R = 0) and 7 (R = 1). The dynamic run is
//! blue; the equilibrium branches red in (a) and in Fig. 4(b), dark grey under the three
//! energies of Fig. 6(b) and 7(b) (whose red is U_b, as in the paper).

use super::csv::SeriesCsv;
use super::dynamic::{self, Sample};
use super::equilibria;
use super::job::{FigureOptions, Outcome};
use super::plot::{self, Curve, LegendAt, Panel, SERIES_COLORS};
use crate::equilibrium::{BranchPoint, BranchSet};
use std::ops::ControlFlow;

const BLUE: plotters::style::RGBColor = SERIES_COLORS[0];
const RED: plotters::style::RGBColor = SERIES_COLORS[1];
const GREEN: plotters::style::RGBColor = SERIES_COLORS[2];
const GREY: plotters::style::RGBColor = SERIES_COLORS[5];

/// The P axis shows at most this range: P falls toward −∞ as d → 2 (the rod is pulled
/// straight with infinite end curvature), which would flatten the buckling part.
pub(super) const P_LIMITS: (f64, f64) = (-8.0, 4.0);

/// Size of a two-panel figure (px).
pub(super) const TWO_PANELS: (u32, u32) = (1500, 600);

fn points(samples: &[Sample], y: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|s| (s.d, y(s))).collect()
}

/// Panel (a): P(d), equilibria in red, the dynamic run in blue.
fn tension_panel(caption: String, samples: &[Sample], set: &BranchSet) -> Panel {
    let (mut curves, markers, notes) = plot::branch_layers(set, |p| p.p, RED);
    curves.push(Curve::solid(points(samples, |s| s.p), BLUE, "dynamic"));
    p_of_d_panel(caption, curves, markers, notes)
}

/// A P(d) panel of the given layers: the axes, limits and legend place of Figs. 4–8.
pub(super) fn p_of_d_panel(
    caption: String,
    curves: Vec<Curve>,
    markers: Vec<plot::Marker>,
    notes: Vec<plot::Note>,
) -> Panel {
    Panel {
        caption,
        x_desc: "end shortening d".into(),
        y_desc: "end tension P = f3 L²/(4π²A)".into(),
        y_limits: Some(P_LIMITS),
        curves,
        markers,
        notes,
        legend_at: LegendAt::LowerLeft,
        ..Panel::default()
    }
}

/// A dynamic energy curve of panel (b): legend, value, colour.
type EnergyPart<'a> = (&'a str, fn(&Sample) -> f64, plotters::style::RGBColor);

/// Panel (b): the energies of `parts` (dynamic) over the equilibrium U in `eq_color`.
fn energy_panel(
    caption: String,
    samples: &[Sample],
    set: &BranchSet,
    eq_color: plotters::style::RGBColor,
    parts: &[EnergyPart<'_>],
) -> Panel {
    let (mut curves, markers, notes) = plot::branch_layers(set, |p: &BranchPoint| p.u, eq_color);
    for (label, y, color) in parts {
        curves.push(Curve::solid(points(samples, y), *color, label));
    }
    Panel {
        caption,
        x_desc: "end shortening d".into(),
        y_desc: "strain energy U = L/(4π²A) ∫ S ds".into(),
        curves,
        markers,
        notes,
        legend_at: LegendAt::UpperLeft,
        ..Panel::default()
    }
}

/// Runs `preset` and writes `fig{n}.png` / `fig{n}.csv`; `spatial` adds U_b and U_t.
fn energy_figure(
    n: u32,
    preset: &str,
    spatial: bool,
    opts: &FigureOptions,
) -> anyhow::Result<Outcome> {
    let scene = dynamic::preset_scene(preset, opts, |_| {})?;
    let twist = scene.loading.twist_turns;
    let samples = dynamic::run(&scene, |_, _| ControlFlow::Continue(()))?;
    // The paper's branches: planar modes 1 and 2 in Fig. 4, mode 1 and the spatial branch
    // O in Fig. 6 and 7.
    let labels: &[&str] = if spatial { &["1", "O"] } else { &["1", "2"] };
    let set = equilibria::branches(twist, scene.rod.coupling, opts.reduced, labels)?;
    let case = format!(
        "R = {twist}, rate {:.0e} m/s, {}",
        scene.loading.rate_m_per_s,
        if spatial { "spatial" } else { "planar" }
    );
    let a = tension_panel(format!("Fig. {n}(a): end tension ({case})"), &samples, &set);
    let b = if spatial {
        energy_panel(
            format!("Fig. {n}(b): strain energy ({case})"),
            &samples,
            &set,
            GREY,
            &[
                ("U (dynamic)", |s| s.u, BLUE),
                ("U_b bending", |s| s.u_b, RED),
                ("U_t torsion", |s| s.u_t, GREEN),
            ],
        )
    } else {
        energy_panel(
            format!("Fig. {n}(b): strain energy ({case})"),
            &samples,
            &set,
            RED,
            &[("dynamic", |s| s.u, BLUE)],
        )
    };
    let png = opts.out.join(format!("fig{n}.png"));
    plot::save_row(&png, TWO_PANELS.0, TWO_PANELS.1, &[&a, &b])?;
    let mut table = SeriesCsv::default();
    table.dynamic("dynamic", &samples);
    table.branches("", &set);
    let csv = opts.out.join(format!("fig{n}.csv"));
    table.write(&csv)?;
    Ok(Outcome {
        files: vec![png, csv],
        notes: vec![format!(
            "{} steps, d up to {:.3}",
            samples.len() - 1,
            samples.last().map_or(0.0, |s| s.d)
        )],
    })
}

/// Fig. 4: planar buckling, R = 0 (preset `fig4`).
pub(super) fn fig4(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    energy_figure(4, "fig4", false, opts)
}

/// Fig. 6: spatial buckling, R = 0 (preset `fig6`).
pub(super) fn fig6(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    energy_figure(6, "fig6", true, opts)
}

/// Fig. 7: spatial and planar buckling, R = 1 (preset `fig7`).
pub(super) fn fig7(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    energy_figure(7, "fig7", true, opts)
}
