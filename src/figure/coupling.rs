//! Fig. 10 and 11: tension–torsion coupling (preset `fig10`, R = 0, quasi-static rate,
//! spatial disturbance) for several coupling factors k_c.
//!
//! Fig. 10(a): the rod at d = 0.5 for k_c = 0, 0.05, 0.1 (left to right), top row from an
//! oblique view, bottom row looking down the clamp axis, one camera per row; (b) the loop
//! angle φ (eq. 22, plotted in degrees) against d for the three k_c. Fig. 11: the
//! distributions along s at d = 0.5 for k_c = 0 and 0.1 of q3 L/(2πA), f3 L²/(4π²A), κ3 L/(2π)
//! and the principal curvature √(κ1²+κ2²) L/(2π).

use super::csv::{SeriesCsv, write_text};
use super::dynamic::{self, Sample};
use super::job::{FigureOptions, Outcome, parallel};
use super::plot::{Canvas, Curve, LegendAt, Panel, SERIES_COLORS};
use super::snapshots::{self, ALONG_AXIS, OBLIQUE};
use crate::observe::Normalization;
use crate::simulation::Simulation;
use crate::snapshot::RodSnapshot;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::ops::ControlFlow;

/// The end shortening of Fig. 10(a) and Fig. 11.
const D_SHOT: f64 = 0.5;

/// The coupling factors of Fig. 10.
const FIG10_KC: [f64; 3] = [0.0, 0.05, 0.1];

/// The coupling factors of Fig. 11.
const FIG11_KC: [f64; 2] = [0.0, 0.1];

/// Has the run reached d = 0.5 (up to rounding of the clamp travel)?
fn reached(sim: &Simulation) -> bool {
    sim.end_shortening() >= D_SHOT - 1e-9
}

/// One coupling factor's run: the φ(d) series, the snapshot at d = 0.5 and, if the run
/// stopped early, why.
struct Loop {
    k_c: f64,
    samples: Vec<Sample>,
    shot: RodSnapshot,
    stopped: Option<String>,
}

fn run_loop(k_c: f64, opts: &FigureOptions) -> anyhow::Result<Loop> {
    let scene = dynamic::preset_scene("fig10", opts, |s| s.rod.coupling = k_c)?;
    let mut shot = None;
    let (samples, outcome) = dynamic::run_partial(&scene, |sim, _| {
        if shot.is_none() && reached(sim) {
            shot = Some(sim.snapshot());
        }
        ControlFlow::Continue(())
    })?;
    // Panel (a) needs d = 0.5; panel (b) shows φ(d) as far as the run got (with strong
    // coupling the solver may give up as d → 2, where the loop is pulled tight).
    let shot = match (shot, outcome) {
        (Some(shot), Ok(())) => (shot, None),
        (Some(shot), Err(e)) => (shot, Some(format!("{e:#}"))),
        (None, Err(e)) => return Err(e.context(format!("k_c = {k_c}: before d = {D_SHOT}"))),
        (None, Ok(())) => anyhow::bail!("k_c = {k_c}: the run never reached d = {D_SHOT}"),
    };
    Ok(Loop {
        k_c,
        samples,
        shot: shot.0,
        stopped: shot.1,
    })
}

/// Writes `fig10.png`, `fig10.csv` (φ(d)) and `fig10_a.csv` (the centerlines of panel (a)).
pub(super) fn fig10(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    let mut renderer = snapshots::renderer()?;
    let loops = parallel(&FIG10_KC, |&k| run_loop(k, opts))?;
    let cell = if opts.reduced { (220, 200) } else { (500, 420) };
    let caption_h = if opts.reduced { 20 } else { 28 };
    let plot_h = if opts.reduced { 320 } else { 560 };
    let width = cell.0 * 3;
    let shots: Vec<&RodSnapshot> = loops.iter().map(|l| &l.shot).collect();
    let oblique = snapshots::shared_view(&shots, cell, OBLIQUE, true);
    let axial = snapshots::shared_view(&shots, cell, ALONG_AXIS, false);
    let jobs: Vec<_> = shots
        .iter()
        .map(|s| (*s, &oblique))
        .chain(shots.iter().map(|s| (*s, &axial)))
        .collect();
    let images = snapshots::render(&mut renderer, &jobs, cell)?;

    let title_h = 34;
    let row_h = cell.1 + caption_h;
    let mut canvas = Canvas::new(width, title_h + 2 * row_h + plot_h);
    canvas
        .label(
            &format!("Fig. 10(a): loops at d = {D_SHOT}, R = 0 (top: oblique, bottom: along the clamp axis)"),
            10,
            6,
            if opts.reduced { 13 } else { 20 },
        )
        .map_err(|e| anyhow::anyhow!("cannot draw the title: {e}"))?;
    let captions: Vec<String> = loops
        .iter()
        .map(|l| {
            format!(
                "k_c = {}: φ = {:.1}°",
                l.k_c,
                l.shot.observables.loop_angle.to_degrees()
            )
        })
        .collect();
    snapshots::paste_row(
        &mut canvas,
        &images[..3],
        &captions,
        (0, title_h),
        cell,
        caption_h,
    )?;
    snapshots::paste_row(
        &mut canvas,
        &images[3..],
        &captions,
        (0, title_h + row_h),
        cell,
        caption_h,
    )?;
    let panel = Panel {
        caption: "Fig. 10(b): loop angle φ vs end shortening".into(),
        x_desc: "end shortening d".into(),
        y_desc: "loop angle φ (deg, eq. 22)".into(),
        curves: loops
            .iter()
            .enumerate()
            .map(|(i, l)| {
                Curve::solid(
                    l.samples
                        .iter()
                        .map(|s| (s.d, s.phi.to_degrees()))
                        .collect(),
                    SERIES_COLORS[i],
                    &format!("k_c = {}", l.k_c),
                )
            })
            .collect(),
        legend_at: LegendAt::UpperLeft,
        ..Panel::default()
    };
    canvas
        .draw_grid(&[&panel], 1, 1, (0, title_h + 2 * row_h, width, plot_h))
        .map_err(|e| anyhow::anyhow!("cannot draw panel (b): {e}"))?;
    let png = opts.out.join("fig10.png");
    canvas.save(&png)?;

    let mut table = SeriesCsv::default();
    let mut shapes = String::from("k_c,t,d,node,s,x,y,z\n");
    let mut notes = Vec::new();
    for l in &loops {
        table.dynamic(&format!("k_c={}", l.k_c), &l.samples);
        let o = &l.shot.observables;
        snapshots::centerline_rows(
            &mut shapes,
            &format!("{},{:.4},{:.6}", l.k_c, o.t, o.d),
            &l.shot,
        );
        notes.push(format!(
            "k_c = {}: φ = {:.2}° at d = {:.3}",
            l.k_c,
            o.loop_angle.to_degrees(),
            o.d
        ));
        if let Some(why) = &l.stopped {
            let d = l.samples.last().map_or(0.0, |s| s.d);
            notes.push(format!("k_c = {}: φ(d) ends at d = {d:.3}: {why}", l.k_c));
        }
    }
    let csv = opts.out.join("fig10.csv");
    table.write(&csv)?;
    let csv_a = opts.out.join("fig10_a.csv");
    write_text(&csv_a, &shapes)?;
    Ok(Outcome {
        files: vec![png, csv, csv_a],
        notes,
    })
}

/// The normalized distributions along s of one rod: (s/L, q3, f3, κ3, √(κ1²+κ2²)).
type Profile = Vec<[f64; 5]>;

fn profile(sim: &Simulation) -> Profile {
    let rod = &sim.scene().rod;
    let l = rod.length_m;
    let norm = Normalization {
        length_m: l,
        bending_stiffness: rod.reference_bending_stiffness(),
    };
    let solver = sim.solver();
    let law = solver.constitutive();
    let n = solver.state().nodes.len();
    solver
        .state()
        .nodes
        .iter()
        .enumerate()
        .map(|(i, node)| {
            let q = law.moment(i, &node.k, &node.f);
            let k = node.k * (l / (2.0 * PI));
            [
                i as f64 / (n - 1).max(1) as f64,
                norm.torque(q.z),
                norm.tension(node.f.z),
                k.z,
                (k.x * k.x + k.y * k.y).sqrt(),
            ]
        })
        .collect()
}

fn run_profile(k_c: f64, opts: &FigureOptions) -> anyhow::Result<(f64, f64, Profile)> {
    let scene = dynamic::preset_scene("fig10", opts, |s| {
        s.rod.coupling = k_c;
        s.loading.d_end = D_SHOT;
    })?;
    let mut found = None;
    dynamic::run(&scene, |sim, _| {
        if reached(sim) {
            found = Some((sim.end_shortening(), profile(sim)));
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    let (d, p) =
        found.ok_or_else(|| anyhow::anyhow!("k_c = {k_c}: the run never reached d = {D_SHOT}"))?;
    Ok((k_c, d, p))
}

/// Writes `fig11.png` (2 × 2 panels) and `fig11.csv`.
pub(super) fn fig11(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    let runs = parallel(&FIG11_KC, |&k| run_profile(k, opts))?;
    let quantities = [
        ("torsional moment", "T-normalized q3 = q3 L/(2πA)"),
        ("tension", "P-normalized f3 = f3 L²/(4π²A)"),
        ("twist", "κ3 L/(2π)"),
        ("principal curvature", "√(κ1²+κ2²) L/(2π)"),
    ];
    let panels: Vec<Panel> = quantities
        .iter()
        .enumerate()
        .map(|(q, (name, axis))| Panel {
            caption: format!("Fig. 11: {name} at d = {D_SHOT}, R = 0"),
            x_desc: "arc length s/L".into(),
            y_desc: (*axis).into(),
            x_range: Some((0.0, 1.0)),
            curves: runs
                .iter()
                .enumerate()
                .map(|(i, (k_c, _, p))| {
                    Curve::solid(
                        p.iter().map(|row| (row[0], row[q + 1])).collect(),
                        SERIES_COLORS[i],
                        &format!("k_c = {k_c}"),
                    )
                })
                .collect(),
            legend_at: LegendAt::UpperRight,
            ..Panel::default()
        })
        .collect();
    let (w, h) = if opts.reduced {
        (1000, 760)
    } else {
        (1500, 1100)
    };
    let mut canvas = Canvas::new(w, h);
    let refs: Vec<&Panel> = panels.iter().collect();
    canvas
        .draw_grid(&refs, 2, 2, (0, 0, w, h))
        .map_err(|e| anyhow::anyhow!("cannot draw fig11.png: {e}"))?;
    let png = opts.out.join("fig11.png");
    canvas.save(&png)?;
    let mut text = String::from("k_c,s_over_L,q3_norm,f3_norm,kappa3_norm,kappa_bend_norm\n");
    let mut notes = Vec::new();
    for (k_c, d, p) in &runs {
        for row in p {
            let _ = writeln!(
                text,
                "{k_c},{:.6},{:.6e},{:.6e},{:.6e},{:.6e}",
                row[0], row[1], row[2], row[3], row[4]
            );
        }
        let (lo, hi) = p.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| {
            (lo.min(r[1]), hi.max(r[1]))
        });
        notes.push(format!(
            "k_c = {k_c} at d = {d:.4}: q3 L/(2πA) between {lo:.4} and {hi:.4}"
        ));
    }
    let csv = opts.out.join("fig11.csv");
    write_text(&csv, &text)?;
    Ok(Outcome {
        files: vec![png, csv],
        notes,
    })
}
