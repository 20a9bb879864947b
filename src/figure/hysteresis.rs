//! Fig. 8: hysteresis at the non-equilibrium rate 5e-2 m/s. P(d) on the way up (black)
//! and back down (red) for (a) R = 0 (preset `fig8a`) and (b) R = 1 (`fig8b`), over the
//! equilibrium branches (blue, so as not to be read as either sweep), with the equilibrium
//! bifurcation (triangle) and the delayed jump of the dynamic run (asterisk).
//!
//! The jump is found from the run alone: the peak of the kinetic energy
//! ([`dynamic::transition`]) on the way up for R = 0 (the planar rod pops out of plane late)
//! and on the way down for R = 1 (the planar loop pops out late), the legs the paper
//! describes.

use super::csv::SeriesCsv;
use super::dynamic::{self, Sample, Transition};
use super::equilibria;
use super::job::{FigureOptions, Outcome, parallel};
use super::plot::{self, BLACK_COLOR, Curve, Marker, Panel, SERIES_COLORS};
use super::quasi_static::{TWO_PANELS, p_of_d_panel};
use crate::equilibrium::BranchSet;
use std::ops::ControlFlow;

const RED: plotters::style::RGBColor = SERIES_COLORS[1];
const EQUILIBRIUM: plotters::style::RGBColor = SERIES_COLORS[0];

/// Which leg of the sweep the delayed jump is looked for on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Leg {
    Up,
    Down,
}

/// One rod of Fig. 8: its run, legs and jump.
struct Case {
    twist: f64,
    samples: Vec<Sample>,
    turn: usize,
    jump: Option<Transition>,
    leg: Leg,
    set: BranchSet,
}

fn run_case(preset: &str, leg: Leg, opts: &FigureOptions) -> anyhow::Result<Case> {
    let scene = dynamic::preset_scene(preset, opts, |_| {})?;
    let samples = dynamic::run(&scene, |_, _| ControlFlow::Continue(()))?;
    let turn = dynamic::turning_index(&samples);
    let range = match leg {
        Leg::Up => 0..turn + 1,
        Leg::Down => turn..samples.len(),
    };
    let jump = dynamic::transition(&samples, range);
    let set = equilibria::branches(
        scene.loading.twist_turns,
        scene.rod.coupling,
        opts.reduced,
        &["1", "O"],
    )?;
    Ok(Case {
        twist: scene.loading.twist_turns,
        samples,
        turn,
        jump,
        leg,
        set,
    })
}

fn panel(tag: &str, case: &Case) -> Panel {
    let (mut curves, mut markers, notes) = plot::branch_layers(&case.set, |p| p.p, EQUILIBRIUM);
    let pts = |s: &[Sample]| s.iter().map(|s| (s.d, s.p)).collect::<Vec<_>>();
    curves.push(Curve::solid(
        pts(&case.samples[..=case.turn]),
        BLACK_COLOR,
        "dynamic, d increasing",
    ));
    curves.push(Curve::solid(
        pts(&case.samples[case.turn..]),
        RED,
        "dynamic, d decreasing",
    ));
    if let Some(j) = case.jump {
        let s = case.samples[j.peak];
        markers.push(Marker {
            at: (s.d, s.p),
            kind: plot::MarkerKind::Asterisk,
            color: if case.leg == Leg::Up {
                BLACK_COLOR
            } else {
                RED
            },
            label: Some(format!("delayed jump, d = {:.3}", s.d)),
        });
    }
    p_of_d_panel(
        format!(
            "Fig. 8({tag}): R = {}, rate 5e-2 m/s, up to d = 1.9 and back",
            case.twist
        ),
        curves,
        markers,
        notes,
    )
}

/// Fig. 8 (a) and (b) side by side, and the series table with the asterisks.
pub(super) fn fig8(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    let specs = [("fig8a", Leg::Up), ("fig8b", Leg::Down)];
    let cases = parallel(&specs, |(preset, leg)| run_case(preset, *leg, opts))?;
    let png = opts.out.join("fig8.png");
    let (a, b) = (panel("a", &cases[0]), panel("b", &cases[1]));
    plot::save_row(&png, TWO_PANELS.0, TWO_PANELS.1, &[&a, &b])?;
    let mut table = SeriesCsv::default();
    let mut notes = Vec::new();
    for case in &cases {
        let r = format!("R={}", case.twist);
        table.dynamic(&format!("{r} up"), &case.samples[..=case.turn]);
        table.dynamic(&format!("{r} down"), &case.samples[case.turn..]);
        table.branches(&format!("{r} "), &case.set);
        let leg = if case.leg == Leg::Up { "up" } else { "down" };
        match case.jump {
            Some(j) => {
                table.sample(&format!("{r} asterisk"), &case.samples[j.peak]);
                notes.push(format!(
                    "{r}: delayed jump on the way {leg} at d = {:.4} (kinetic energy from d = \
                     {:.4} to {:.4})",
                    case.samples[j.peak].d, case.samples[j.start].d, case.samples[j.end].d
                ));
            }
            None => notes.push(format!("{r}: no jump found on the way {leg}")),
        }
    }
    let csv = opts.out.join("fig8.csv");
    table.write(&csv)?;
    Ok(Outcome {
        files: vec![png, csv],
        notes,
    })
}
