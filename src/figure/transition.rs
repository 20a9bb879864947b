//! Fig. 5: the dynamic transition of the planar rod (preset `fig4`) from the first buckling
//! mode (snapshot 1) to the second (snapshot 5) through figure-eight shapes (2–4).
//!
//! The transition is the kinetic-energy burst of the run ([`dynamic::transition`]): snapshot
//! 1 lies half the burst's duration before it, 2–4 at a quarter, half and three quarters of
//! it, 5 half its duration after it. Below the row of renders, P(d) near the jump with the
//! five instants numbered: the path of Fig. 4(a) they lie on.

use super::csv::write_text;
use super::dynamic::{self, Sample};
use super::job::{FigureOptions, Outcome};
use super::plot::{BLACK_COLOR, Canvas, Curve, LegendAt, Note, Panel, SERIES_COLORS};
use super::snapshots::{self, SIDE};
use crate::snapshot::RodSnapshot;
use std::fmt::Write as _;
use std::ops::ControlFlow;

/// The five sample indices around the transition `[start, end]` (clamped to the run).
fn five_instants(start: usize, end: usize, len: usize) -> [usize; 5] {
    let span = (end - start).max(4);
    let at = |offset: f64| {
        let i = start as f64 + offset * span as f64;
        (i.round().max(0.0) as usize).min(len.saturating_sub(1))
    };
    [at(-0.5), at(0.25), at(0.5), at(0.75), at(1.5)]
}

/// Writes `fig5.png` and `fig5.csv`.
pub(super) fn fig5(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    let mut renderer = snapshots::renderer()?;
    let scene = dynamic::preset_scene("fig4", opts, |_| {})?;
    let mut snaps: Vec<RodSnapshot> = Vec::new();
    let samples = dynamic::run(&scene, |sim, _| {
        snaps.push(sim.snapshot());
        ControlFlow::Continue(())
    })?;
    let tr = dynamic::transition(&samples, 0..samples.len()).ok_or_else(|| {
        anyhow::anyhow!("the fig4 run has no dynamic transition (the rod never moved)")
    })?;
    let picks = five_instants(tr.start, tr.end, samples.len());
    let chosen: Vec<&RodSnapshot> = picks.iter().map(|&i| &snaps[i]).collect();

    let cell = if opts.reduced { (200, 240) } else { (360, 420) };
    let caption_h = if opts.reduced { 22 } else { 30 };
    let plot_h = if opts.reduced { 300 } else { 460 };
    let width = cell.0 * 5;
    let view = snapshots::shared_view(&chosen, cell, SIDE, true);
    let jobs: Vec<_> = chosen.iter().map(|s| (*s, &view)).collect();
    let images = snapshots::render(&mut renderer, &jobs, cell)?;

    let mut canvas = Canvas::new(width, cell.1 + caption_h + plot_h + 40);
    canvas
        .label(
            "Fig. 5: dynamic transition from mode 1 (1) to mode 2 (5) through figure eights (2–4), R = 0, planar",
            10,
            6,
            if opts.reduced { 14 } else { 20 },
        )
        .map_err(|e| anyhow::anyhow!("cannot draw the title: {e}"))?;
    let captions: Vec<String> = picks
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let s = samples[i];
            format!(
                "{}: t = {:.1} s, d = {:.3}, P = {:.2}",
                k + 1,
                s.t,
                s.d,
                s.p
            )
        })
        .collect();
    snapshots::paste_row(&mut canvas, &images, &captions, (0, 36), cell, caption_h)?;

    // The path in the P–d plane around the jump, the five instants numbered on it.
    let lo = picks[0].saturating_sub(tr.end - tr.start);
    let hi = (picks[4] + (tr.end - tr.start)).min(samples.len() - 1);
    let window: &[Sample] = &samples[lo..=hi];
    let panel = Panel {
        caption: "the path of Fig. 4(a) near the jump".into(),
        x_desc: "end shortening d".into(),
        y_desc: "end tension P".into(),
        curves: vec![Curve::solid(
            window.iter().map(|s| (s.d, s.p)).collect(),
            SERIES_COLORS[0],
            "dynamic (fig4 run)",
        )],
        notes: picks
            .iter()
            .enumerate()
            .map(|(k, &i)| Note {
                at: (samples[i].d, samples[i].p),
                text: (k + 1).to_string(),
                color: BLACK_COLOR,
            })
            .collect(),
        legend_at: LegendAt::UpperRight,
        ..Panel::default()
    };
    let top = 36 + cell.1 + caption_h;
    canvas
        .draw_grid(&[&panel], 1, 1, (0, top, width, plot_h))
        .map_err(|e| anyhow::anyhow!("cannot draw the P(d) panel: {e}"))?;
    let png = opts.out.join("fig5.png");
    canvas.save(&png)?;

    let mut text = String::from("snapshot,t,d,P,U,node,s,x,y,z\n");
    for (k, &i) in picks.iter().enumerate() {
        let s = samples[i];
        let prefix = format!("{},{:.4},{:.6},{:.6e},{:.6e}", k + 1, s.t, s.d, s.p, s.u);
        snapshots::centerline_rows(&mut text, &prefix, &snaps[i]);
    }
    let csv = opts.out.join("fig5.csv");
    write_text(&csv, &text)?;
    let ds: Vec<String> = picks
        .iter()
        .map(|&i| format!("{:.3}", samples[i].d))
        .collect();
    let mut note = String::new();
    let _ = write!(
        note,
        "transition from d = {:.4} to {:.4} (peak kinetic energy at d = {:.4}); snapshots at d = {}",
        samples[tr.start].d,
        samples[tr.end].d,
        samples[tr.peak].d,
        ds.join(", ")
    );
    Ok(Outcome {
        files: vec![png, csv],
        notes: vec![note],
    })
}

#[cfg(test)]
mod tests {
    use super::five_instants;

    #[test]
    fn the_five_instants_bracket_the_transition() {
        assert_eq!(five_instants(100, 140, 1000), [80, 110, 120, 130, 160]);
        assert_eq!(five_instants(1, 3, 5), [0, 2, 3, 4, 4]);
    }
}
