//! The study's report: the observed orders, the table on stdout, `work_precision.csv`, the
//! kept-factor and Fig. 7 summaries, and one log–log plot of error vs wall time per problem.

use super::problems::FIG7_SETTINGS;
use super::record::{Record, StudyError};
use crate::figure::plot::{SERIES_COLORS, register_font};
use crate::solver::{DtMode, Numerics};
use std::fmt::Write as _;
use std::path::Path;

/// The header of `work_precision.csv`.
pub const CSV_HEADER: &str = "problem,sweep,intervals,ds_m,dt_s,rho_inf,reuse_factors,steps,wall_s,repeats,us_per_step,error,order,error_kind,note";

/// One line with the Fig. 7 protocol's wall time after each step of the speed work and the
/// ratio of the first to the last, if those rows were run.
pub fn fig7_summary(records: &[Record]) -> Option<String> {
    let rows: Vec<&Record> = FIG7_SETTINGS
        .iter()
        .filter(|s| s.newton_tol == Numerics::default().newton_tol && s.dt_mode == DtMode::Fixed)
        .filter_map(|s| {
            records
                .iter()
                .find(|r| r.problem == "fig7" && r.sweep == s.sweep)
        })
        .collect();
    let (first, last) = (rows.first()?, rows.last()?);
    let steps: Vec<String> = rows
        .iter()
        .map(|r| format!("{} {:.3} s", r.sweep, r.wall_s))
        .collect();
    Some(format!(
        "fig7 protocol: {}; {:.1} us/step -> {:.1} us/step, ratio {:.2}",
        steps.join(" -> "),
        per_step_us(first),
        per_step_us(last),
        first.wall_s / last.wall_s
    ))
}

/// The fourth order's lead at equal error, per sweep: the box scheme on N = 100 against the
/// coarsest order-4 grid at least as accurate, with their wall times as a ratio (`ds` against
/// `ds-o4` on the Table-1 sweep, `ds-slow-o2` against `ds-slow-o4` on the slow one).
pub fn space_order_summary(records: &[Record]) -> Vec<String> {
    [("ds", "ds-o4"), ("ds-slow-o2", "ds-slow-o4")]
        .iter()
        .filter_map(|&(second, fourth)| {
            let base = records.iter().find(|r| {
                r.problem == "elastica"
                    && r.sweep == second
                    && r.intervals == 100
                    && r.reuse_factors
            })?;
            let match4 = records
                .iter()
                .filter(|r| r.problem == "elastica" && r.sweep == fourth && r.error <= base.error)
                .min_by_key(|r| r.intervals)?;
            Some(format!(
                "space order ({second} / {fourth}): order 2 on N = 100 {:.3e} in {:.3} s; order 4 \
                 on N = {} {:.3e} in {:.3} s; wall ratio {:.2}",
                base.error,
                base.wall_s,
                match4.intervals,
                match4.error,
                match4.wall_s,
                base.wall_s / match4.wall_s
            ))
        })
        .collect()
}

/// Fills in the observed orders: within each (problem, sweep) group, against the previous
/// run whose step (Δs for `ds` sweeps, Δt for `dt` sweeps) was larger.
pub fn fill_orders(records: &mut [Record]) {
    for i in 0..records.len() {
        let step = |r: &Record| {
            if r.sweep.contains("check") {
                None
            } else if r.sweep.starts_with("ds") {
                Some(r.ds_m)
            } else if r.sweep.starts_with("dt") {
                Some(r.dt_s)
            } else {
                None
            }
        };
        let Some(h) = step(&records[i]) else { continue };
        let previous = records[..i]
            .iter()
            .rev()
            .find(|r| r.problem == records[i].problem && r.sweep == records[i].sweep);
        if let Some(p) = previous
            && let Some(hp) = step(p)
            && hp > h
            && p.error > 0.0
            && records[i].error > 0.0
        {
            records[i].order = Some((p.error / records[i].error).ln() / (hp / h).ln());
        }
    }
}

/// The table printed to stdout.
pub fn table(records: &[Record]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<9} {:<14} {:>4} {:>8} {:>5} {:>6} {:>7} {:>9} {:>9} {:>10} {:>6}",
        "problem",
        "sweep",
        "N",
        "dt (s)",
        "rho",
        "reuse",
        "steps",
        "wall (s)",
        "us/step",
        "error",
        "order"
    );
    for r in records {
        let order = r
            .order
            .map_or_else(|| "-".to_owned(), |o| format!("{o:.2}"));
        let _ = writeln!(
            out,
            "{:<9} {:<14} {:>4} {:>8} {:>5} {:>6} {:>7} {:>9.3} {:>9.1} {:>10.3e} {:>6}",
            r.problem,
            r.sweep,
            r.intervals,
            r.dt_s,
            r.rho_inf,
            r.reuse_factors,
            r.steps,
            r.wall_s,
            per_step_us(r),
            r.error,
            order
        );
    }
    out
}

pub(super) fn per_step_us(r: &Record) -> f64 {
    if r.steps == 0 {
        f64::NAN
    } else {
        r.wall_s / r.steps as f64 * 1e6
    }
}

/// The speed of the kept factors: for each problem timed both ways, wall(false)/wall(true).
pub fn reuse_ratios(records: &[Record]) -> Vec<(&'static str, f64, f64, f64)> {
    let mut out = Vec::new();
    for slow in records.iter().filter(|r| !r.reuse_factors) {
        let fast = records.iter().find(|r| {
            r.reuse_factors
                && r.problem == slow.problem
                && r.intervals == slow.intervals
                && r.dt_s == slow.dt_s
                && r.rho_inf == slow.rho_inf
                && (r.sweep == "reuse" || r.sweep.starts_with("ds"))
        });
        if let Some(fast) = fast {
            out.push((
                slow.problem,
                slow.wall_s,
                fast.wall_s,
                slow.wall_s / fast.wall_s,
            ));
        }
    }
    out
}

pub(super) fn write_csv(path: &Path, records: &[Record]) -> Result<(), StudyError> {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in records {
        let order = r.order.map_or_else(String::new, |o| format!("{o}"));
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.problem,
            r.sweep,
            r.intervals,
            r.ds_m,
            r.dt_s,
            r.rho_inf,
            r.reuse_factors,
            r.steps,
            r.wall_s,
            r.repeats,
            per_step_us(r),
            r.error,
            order,
            r.error_kind,
            r.note.replace(',', ";")
        );
    }
    std::fs::write(path, text).map_err(|source| StudyError::Write {
        path: path.to_owned(),
        source,
    })
}

/// A log-axis tick label: only at 1, 2 and 5 times a power of ten (the others crowd).
pub(super) fn log_label(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6) {
        format!("{v:.0e}")
    } else {
        String::new()
    }
}

/// Draws the log–log plot of error vs wall time of `problem`'s records, one series per
/// sweep, into `path` (PNG, 900×620 px).
pub fn plot(path: &Path, problem: &str, records: &[Record]) -> Result<(), StudyError> {
    use plotters::prelude::*;
    register_font();
    let plot_error = |e: String| StudyError::Plot {
        path: path.display().to_string(),
        reason: e,
    };
    let rows: Vec<&Record> = records
        .iter()
        .filter(|r| r.problem == problem && r.error > 0.0 && r.error.is_finite() && r.wall_s > 0.0)
        .collect();
    let mut sweeps: Vec<String> = Vec::new();
    for r in &rows {
        if !sweeps.contains(&r.sweep) {
            sweeps.push(r.sweep.clone());
        }
    }
    let (w, h) = (900_u32, 620_u32);
    let mut buffer = vec![0_u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(e.to_string()))?;
        let span = |values: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            if lo > hi {
                (1e-3, 1.0)
            } else {
                // Whole decades, so that the axis has its labelled powers of ten.
                (
                    10f64.powf((lo / 1.2).log10().floor()),
                    10f64.powf((hi * 1.2).log10().ceil()),
                )
            }
        };
        let (x0, x1) = span(&mut rows.iter().map(|r| r.wall_s));
        let (y0, y1) = span(&mut rows.iter().map(|r| r.error));
        let mut kinds: Vec<&str> = Vec::new();
        for r in &rows {
            if !kinds.contains(&r.error_kind) {
                kinds.push(r.error_kind);
            }
        }
        let kind = if kinds.is_empty() {
            "error".to_owned()
        } else {
            kinds.join(" ; ")
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("hockle work-precision: {problem}"),
                ("sans-serif", 24),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| plot_error(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc(kind.as_str())
            .label_style(("sans-serif", 15))
            .x_label_formatter(&log_label)
            .y_label_formatter(&log_label)
            .draw()
            .map_err(|e| plot_error(e.to_string()))?;
        for (i, sweep) in sweeps.iter().enumerate() {
            let color = SERIES_COLORS[i % SERIES_COLORS.len()];
            let mut pts: Vec<(f64, f64, &Record)> = rows
                .iter()
                .filter(|r| &r.sweep == sweep)
                .map(|r| (r.wall_s, r.error, *r))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
                .map_err(|e| plot_error(e.to_string()))?
                .label(sweep.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|e| plot_error(e.to_string()))?;
            chart
                .draw_series(pts.iter().map(|p| {
                    let label = if p.2.problem == "fig7" {
                        format!("{:.0} us/step", per_step_us(p.2))
                    } else if p.2.sweep.starts_with("dt") {
                        format!("dt={}", p.2.dt_s)
                    } else if p.2.sweep.starts_with("ds") {
                        format!("N={}", p.2.intervals)
                    } else if p.2.sweep == "reuse" {
                        format!("reuse={}", p.2.reuse_factors)
                    } else if p.2.sweep == "rho" {
                        format!("rho={}", p.2.rho_inf)
                    } else {
                        format!("{} steps", p.2.steps)
                    };
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            label,
                            // Single-point sweeps of one error sit side by side: labels
                            // alternate above and below.
                            (7, if i % 2 == 0 { -16 } else { 6 }),
                            ("sans-serif", 13).into_font().color(&color),
                        )
                }))
                .map_err(|e| plot_error(e.to_string()))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_error(e.to_string()))?;
        root.present().map_err(|e| plot_error(e.to_string()))?;
    }
    image::save_buffer(path, &buffer, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| plot_error(e.to_string()))
}
