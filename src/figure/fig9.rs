//! Fig. 9: the critical end tension P that initiates buckling of the clamped chiral rod
//! (R = 0) against the coupling factor k_c, first three modes, from eq. 21 (the buckling
//! condition eq. 14 with the reaction torque T = −k_c (C/A) P of eq. 19–20).

use super::job::{FigureOptions, Outcome};
use super::plot::{SERIES_COLORS, register_font};
use crate::analytic;
use std::fmt::Write as _;
use std::path::Path;

/// Range of the coupling factor on Fig. 9's axis.
const FIG9_KC: (f64, f64) = (0.0, 1.0);

/// Writes `fig9.png` and `fig9.csv`.
pub(super) fn fig9(opts: &FigureOptions) -> anyhow::Result<Outcome> {
    let (out, c_over_a, samples) = (opts.out.as_path(), opts.c_over_a, opts.samples);
    let curve = analytic::chiral_buckling_curve(FIG9_KC.0, FIG9_KC.1, samples, c_over_a);
    let csv_path = out.join("fig9.csv");
    let mut text = String::from("k_c,P_mode1,P_mode2,P_mode3\n");
    for (k, p) in &curve {
        let _ = writeln!(text, "{k:.6},{:.10},{:.10},{:.10}", p[0], p[1], p[2]);
    }
    super::csv::write_text(&csv_path, &text)?;
    let png_path = out.join("fig9.png");
    plot_fig9(&png_path, &curve, c_over_a)
        .map_err(|reason| anyhow::anyhow!("cannot draw {}: {reason}", png_path.display()))?;
    Ok(Outcome {
        files: vec![png_path, csv_path],
        notes: Vec::new(),
    })
}

fn plot_fig9(path: &Path, curve: &[(f64, [f64; 3])], c_over_a: f64) -> Result<(), String> {
    use plotters::prelude::*;
    register_font();
    let (w, h) = (900_u32, 620_u32);
    let mut buffer = vec![0_u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let p_min = curve
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .filter(|p| p.is_finite())
            .fold(0.0_f64, f64::min);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Fig. 9: critical end tension vs coupling (R = 0, C/A = {c_over_a:.3})"),
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(FIG9_KC.0..FIG9_KC.1, (1.1 * p_min)..0.0)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("coupling factor k_c")
            .y_desc("critical end tension P (eq. 21)")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| e.to_string())?;
        for mode in 0..3 {
            let color = SERIES_COLORS[mode];
            let pts: Vec<(f64, f64)> = curve
                .iter()
                .filter(|(_, p)| p[mode].is_finite())
                .map(|(k, p)| (*k, p[mode]))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(3)))
                .map_err(|e| e.to_string())?
                .label(format!("mode {}", mode + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    image::save_buffer(path, &buffer, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())
}
