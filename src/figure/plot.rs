//! Drawing shared by the figures: a panel (axes, captions, solid and dashed curves, triangle
//! and asterisk markers, text notes, legend) drawn with plotters into an RGB buffer, the
//! equilibrium branches as curves, and panel layouts saved as one PNG.

use crate::equilibrium::{BranchPoint, BranchSet, SpecialKind};
use anyhow::Context;
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use std::path::Path;

/// The drawing area of one panel.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Black, for the sweep up of Fig. 8.
pub const BLACK_COLOR: RGBColor = RGBColor(0, 0, 0);

/// Registers the label font once (plotters' `ab_glyph` backend needs one; this is the
/// Ubuntu Light face that egui ships, so no system font library is involved).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Dark, distinguishable series colours, shared by the figures and the `hockle bench` plots.
pub const SERIES_COLORS: [RGBColor; 6] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 140, 70),
    RGBColor(120, 60, 170),
    RGBColor(200, 120, 0),
    RGBColor(60, 60, 60),
];

/// A polyline in data coordinates.
#[derive(Clone, Debug)]
pub struct Curve {
    /// The points in order.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Line width (px).
    pub width: u32,
    /// Drawn as dashes (unstable equilibria).
    pub dashed: bool,
    /// Legend entry, if any.
    pub label: Option<String>,
}

impl Curve {
    /// A solid curve of width 2 with a legend entry.
    pub fn solid(points: Vec<(f64, f64)>, color: RGBColor, label: &str) -> Self {
        Curve {
            points,
            color,
            width: 2,
            dashed: false,
            label: Some(label.to_owned()),
        }
    }
}

/// The shape of a [`Marker`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerKind {
    /// Filled triangle: an equilibrium bifurcation.
    Triangle,
    /// Asterisk: a delayed dynamic jump.
    Asterisk,
}

/// A point marker in data coordinates.
#[derive(Clone, Debug)]
pub struct Marker {
    /// Where.
    pub at: (f64, f64),
    /// Triangle or asterisk.
    pub kind: MarkerKind,
    /// Colour.
    pub color: RGBColor,
    /// Legend entry, if any.
    pub label: Option<String>,
}

/// A text label at a data point (e.g. a branch's name at its end).
#[derive(Clone, Debug)]
pub struct Note {
    /// Where (data coordinates; the text starts a few pixels to the right).
    pub at: (f64, f64),
    /// The text.
    pub text: String,
    /// Colour.
    pub color: RGBColor,
}

/// One chart: captions, curves, markers and notes; the ranges fit the data unless given.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the chart.
    pub caption: String,
    /// Horizontal axis description.
    pub x_desc: String,
    /// Vertical axis description.
    pub y_desc: String,
    /// Horizontal range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Vertical range; `None` fits the data (with a margin).
    pub y_range: Option<(f64, f64)>,
    /// Bounds the fitted vertical range (curves beyond are clipped), e.g. P(d), whose
    /// fall toward −∞ as d → 2 would flatten everything else.
    pub y_limits: Option<(f64, f64)>,
    /// The curves, drawn in order.
    pub curves: Vec<Curve>,
    /// The markers, drawn over the curves.
    pub markers: Vec<Marker>,
    /// Text notes.
    pub notes: Vec<Note>,
    /// Where the legend goes.
    pub legend_at: LegendAt,
}

/// Legend placement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegendAt {
    /// Upper right corner.
    #[default]
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
}

impl LegendAt {
    fn position(self) -> SeriesLabelPosition {
        match self {
            LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
            LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
            LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

/// `(lo, hi)` of the finite values, widened by `margin` of the span (a flat or empty set
/// gets a unit span).
fn span(values: impl Iterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { margin * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

impl Panel {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let xs = || {
            self.curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0))
                .chain(self.markers.iter().map(|m| m.at.0))
        };
        let ys = || {
            self.curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.1))
                .chain(self.markers.iter().map(|m| m.at.1))
        };
        let (lo, hi) = self.y_limits.unwrap_or((f64::MIN, f64::MAX));
        (
            self.x_range.unwrap_or_else(|| span(xs(), 0.0)),
            self.y_range
                .unwrap_or_else(|| span(ys().filter(|y| (lo..=hi).contains(y)), 0.06)),
        )
    }

    /// Draws the panel into `area`.
    ///
    /// # Errors
    /// plotters' drawing errors, as text.
    pub fn draw(&self, area: &Area<'_>) -> Result<(), String> {
        register_font();
        let err = |e: &dyn std::fmt::Display| e.to_string();
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(area)
            .caption(&self.caption, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .label_style(("sans-serif", 14))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        let mut any_label = false;
        for c in &self.curves {
            let runs = clip_runs(&c.points, (y0, y1));
            let Some(first) = runs.first() else { continue };
            let style = c.color.stroke_width(c.width);
            let draw = |chart: &mut ChartContext<'_, _, _>, pts: Vec<(f64, f64)>| {
                if c.dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 7, 5, style))
                } else {
                    chart.draw_series(LineSeries::new(pts, style))
                }
                .map(|_| ())
                .map_err(|e| err(&e))
            };
            for run in &runs[1..] {
                draw(&mut chart, run.clone())?;
            }
            // The legend entry goes with the first run.
            let anno = if c.dashed {
                chart
                    .draw_series(DashedLineSeries::new(first.clone(), 7, 5, style))
                    .map_err(|e| err(&e))?
            } else {
                chart
                    .draw_series(LineSeries::new(first.clone(), style))
                    .map_err(|e| err(&e))?
            };
            if let Some(label) = &c.label {
                any_label = true;
                let anno = anno.label(label.as_str());
                if c.dashed {
                    anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (8, 0)], style)
                            + PathElement::new(vec![(13, 0), (21, 0)], style)
                    });
                } else {
                    anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                }
            }
        }
        for m in &self.markers {
            let color = m.color;
            let anno = match m.kind {
                MarkerKind::Triangle => chart
                    .draw_series(std::iter::once(triangle(m.at, color)))
                    .map_err(|e| err(&e))?,
                MarkerKind::Asterisk => chart
                    .draw_series(std::iter::once(asterisk(m.at, color)))
                    .map_err(|e| err(&e))?,
            };
            if let Some(label) = &m.label {
                any_label = true;
                let anno = anno.label(label.as_str());
                match m.kind {
                    MarkerKind::Triangle => {
                        anno.legend(move |(x, y)| triangle((x + 10, y), color));
                    }
                    MarkerKind::Asterisk => {
                        anno.legend(move |(x, y)| asterisk((x + 10, y), color));
                    }
                }
            }
        }
        for n in &self.notes {
            if n.at.0.is_finite() && n.at.1.is_finite() {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(n.at)
                            + Text::new(
                                n.text.clone(),
                                (6, -8),
                                ("sans-serif", 17).into_font().color(&n.color),
                            ),
                    ))
                    .map_err(|e| err(&e))?;
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .position(self.legend_at.position())
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

/// The parts of the polyline `points` inside `y0 ≤ y ≤ y1` (non-finite points dropped), each
/// run ending on the boundary where the line leaves the band (plotters would otherwise draw
/// the outside part flattened along the frame).
fn clip_runs(points: &[(f64, f64)], (y0, y1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite() && p.1 >= y0 && p.1 <= y1;
    let cross = |a: (f64, f64), b: (f64, f64)| {
        let y = if b.1 > y1 || a.1 > y1 { y1 } else { y0 };
        let f = if b.1 != a.1 {
            (y - a.1) / (b.1 - a.1)
        } else {
            0.0
        };
        (a.0 + f * (b.0 - a.0), y)
    };
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for &p in points {
        let finite = p.0.is_finite() && p.1.is_finite();
        match (prev, inside(&p)) {
            (Some(a), true) if run.is_empty() && finite => run.push(cross(p, a)),
            (Some(a), false) if !run.is_empty() && finite => {
                run.push(cross(a, p));
                runs.push(std::mem::take(&mut run));
            }
            (_, false) if !run.is_empty() => runs.push(std::mem::take(&mut run)),
            _ => {}
        }
        if inside(&p) {
            run.push(p);
        }
        prev = finite.then_some(p);
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// Two elements drawn in pixel offsets from an anchor `C`.
type Pair<C, DB, A, B> = ComposedElement<C, DB, A, B>;
/// A path in pixel offsets.
type PxPath = PathElement<(i32, i32)>;

/// A filled, outlined triangle (apex up, 8 px from its centre) at `at`.
fn triangle<C, DB: DrawingBackend>(
    at: C,
    color: RGBColor,
) -> Pair<C, DB, Polygon<(i32, i32)>, PxPath> {
    let corners = vec![(0, -8), (-7, 5), (7, 5)];
    let mut outline = corners.clone();
    outline.push(corners[0]);
    EmptyElement::at(at)
        + Polygon::new(corners, color.filled())
        + PathElement::new(outline, color.stroke_width(1))
}

/// An asterisk (three strokes crossing at `at`, 7 px each way) at `at`.
fn asterisk<C, DB: DrawingBackend>(at: C, color: RGBColor) -> Pair<C, DB, PxPath, PxPath> {
    let style = color.stroke_width(2);
    let cross = vec![(-4, -6), (4, 6), (0, 0), (4, -6), (-4, 6)];
    EmptyElement::at(at)
        + PathElement::new(vec![(-7, 0), (7, 0)], style)
        + PathElement::new(cross, style)
}

/// Whether a branch point is stable: unstable runs are dashed.
fn stability_runs(points: &[BranchPoint]) -> Vec<(bool, std::ops::Range<usize>)> {
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..=points.len() {
        if i == points.len() || points[i].stable() != points[start].stable() {
            if i > start {
                runs.push((points[start].stable(), start..i));
            }
            start = i;
        }
    }
    runs
}

/// The branches of `set` as curves of `y(point)` against d: stable runs solid, unstable
/// runs dashed (each run shares its end point with the next, so a branch stays connected),
/// the first solid and first dashed curve in the legend as "equilibria, stable/unstable";
/// each branch's label as a note at its last point; and a filled triangle at every
/// bifurcation point (in the legend once).
pub fn branch_layers(
    set: &BranchSet,
    y: impl Fn(&BranchPoint) -> f64,
    color: RGBColor,
) -> (Vec<Curve>, Vec<Marker>, Vec<Note>) {
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    let (mut solid_labelled, mut dashed_labelled) = (false, false);
    for branch in &set.branches {
        for (stable, run) in stability_runs(&branch.points) {
            let end = (run.end + 1).min(branch.points.len());
            let points = branch.points[run.start..end]
                .iter()
                .map(|p| (p.d, y(p)))
                .collect();
            let labelled = if stable {
                &mut solid_labelled
            } else {
                &mut dashed_labelled
            };
            let label = (!*labelled).then(|| {
                *labelled = true;
                format!("equilibria, {}", if stable { "stable" } else { "unstable" })
            });
            curves.push(Curve {
                points,
                color,
                width: 2,
                dashed: !stable,
                label,
            });
        }
        if let Some(last) = branch.points.last() {
            notes.push(Note {
                at: (last.d, y(last)),
                text: branch.label.clone(),
                color,
            });
        }
    }
    let mut markers = Vec::new();
    for sp in set
        .special
        .iter()
        .filter(|s| s.kind == SpecialKind::Bifurcation)
    {
        markers.push(Marker {
            at: (sp.point.d, y(&sp.point)),
            kind: MarkerKind::Triangle,
            color,
            label: markers
                .is_empty()
                .then(|| "equilibrium bifurcation".to_owned()),
        });
    }
    (curves, markers, notes)
}

/// An RGB image being drawn: plotters panels and pasted renders.
pub struct Canvas {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB8 pixels, row-major.
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: u32, height: u32) -> Self {
        Canvas {
            width,
            height,
            pixels: vec![255; (width * height * 3) as usize],
        }
    }

    /// Draws `panels` side by side (one row) over the whole canvas.
    ///
    /// # Errors
    /// plotters' drawing errors, as text.
    pub fn draw_row(&mut self, panels: &[&Panel]) -> Result<(), String> {
        self.draw_grid(
            panels,
            1,
            panels.len().max(1),
            (0, 0, self.width, self.height),
        )
    }

    /// Draws `panels` in a `rows` × `cols` grid (row-major) into the rectangle
    /// `(x, y, width, height)` of the canvas.
    ///
    /// # Errors
    /// plotters' drawing errors, as text.
    pub fn draw_grid(
        &mut self,
        panels: &[&Panel],
        rows: usize,
        cols: usize,
        rect: (u32, u32, u32, u32),
    ) -> Result<(), String> {
        let size = (self.width, self.height);
        let root = BitMapBackend::with_buffer(&mut self.pixels, size).into_drawing_area();
        let (x, y, w, h) = rect;
        let area = root.margin(y, size.1 - (y + h), x, size.0 - (x + w));
        let cells = area.split_evenly((rows, cols));
        for (panel, cell) in panels.iter().zip(cells.iter()) {
            panel.draw(cell)?;
        }
        root.present().map_err(|e| e.to_string())
    }

    /// Copies `img` (RGBA, alpha ignored) with its top-left corner at `(x, y)`, clipped to
    /// the canvas.
    pub fn paste(&mut self, img: &image::RgbaImage, x: u32, y: u32) {
        for (px, py, p) in img.enumerate_pixels() {
            let (cx, cy) = (x + px, y + py);
            if cx < self.width && cy < self.height {
                let at = ((cy * self.width + cx) * 3) as usize;
                self.pixels[at..at + 3].copy_from_slice(&p.0[..3]);
            }
        }
    }

    /// Writes `text` with its top-left corner at `(x, y)` (px), in `size`-px type.
    ///
    /// # Errors
    /// plotters' drawing errors, as text.
    pub fn label(&mut self, text: &str, x: i32, y: i32, size: u32) -> Result<(), String> {
        register_font();
        let dims = (self.width, self.height);
        let root = BitMapBackend::with_buffer(&mut self.pixels, dims).into_drawing_area();
        root.draw(&Text::new(
            text.to_owned(),
            (x, y),
            ("sans-serif", size).into_font().color(&BLACK),
        ))
        .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    }

    /// Saves the canvas as PNG.
    ///
    /// # Errors
    /// The file cannot be written (the error names it).
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        image::save_buffer(
            path,
            &self.pixels,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// Draws `panels` side by side into a `width` × `height` PNG at `path`.
///
/// # Errors
/// Drawing or writing fails (the error names the file).
pub fn save_row(path: &Path, width: u32, height: u32, panels: &[&Panel]) -> anyhow::Result<()> {
    let mut canvas = Canvas::new(width, height);
    canvas
        .draw_row(panels)
        .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", path.display()))?;
    canvas.save(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::{Branch, SpecialPoint};

    fn pt(d: f64, unstable_modes: u32) -> BranchPoint {
        BranchPoint {
            d,
            p: -d,
            unstable_modes,
            ..BranchPoint::default()
        }
    }

    #[test]
    fn branches_split_into_connected_stable_and_unstable_runs() {
        let set = BranchSet {
            branches: vec![Branch {
                label: "1".into(),
                points: vec![pt(0.1, 0), pt(0.2, 0), pt(0.3, 1), pt(0.4, 1), pt(0.5, 0)],
            }],
            special: vec![SpecialPoint {
                kind: SpecialKind::Bifurcation,
                branch: 0,
                point: pt(0.25, 0),
            }],
        };
        let (curves, markers, notes) = branch_layers(&set, |p| p.p, BLACK_COLOR);
        let dashed: Vec<bool> = curves.iter().map(|c| c.dashed).collect();
        assert_eq!(dashed, [false, true, false]);
        assert_eq!(
            curves[0].points.len(),
            3,
            "the solid run reaches the first unstable point"
        );
        assert_eq!(curves[1].points.len(), 3);
        assert_eq!(curves[2].points.len(), 1);
        assert!(curves[0].label.is_some() && curves[1].label.is_some());
        assert!(curves[2].label.is_none());
        assert_eq!(markers.len(), 1);
        assert_eq!(markers[0].kind, MarkerKind::Triangle);
        assert_eq!(notes[0].text, "1");
    }

    #[test]
    fn curves_leaving_the_band_are_cut_at_its_edge() {
        let pts = [
            (0.0, 0.0),
            (1.0, -2.0),
            (2.0, -20.0),
            (3.0, -1.0),
            (4.0, 0.5),
        ];
        let runs = clip_runs(&pts, (-10.0, 1.0));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0].len(), 3);
        assert!((runs[0][2].1 + 10.0).abs() < 1e-12);
        assert!((runs[1][0].1 + 10.0).abs() < 1e-12 && runs[1][0].0 > 2.0);
        assert_eq!(runs[1].last(), Some(&(4.0, 0.5)));
        assert_eq!(
            clip_runs(&[(0.0, f64::NAN), (1.0, 0.0)], (-1.0, 1.0)),
            [vec![(1.0, 0.0)]]
        );
    }

    #[test]
    fn a_panel_with_every_layer_draws() {
        let panel = Panel {
            caption: "test".into(),
            x_desc: "d".into(),
            y_desc: "P".into(),
            curves: vec![
                Curve::solid(vec![(0.0, 0.0), (1.0, -1.0)], BLACK_COLOR, "solid"),
                Curve {
                    dashed: true,
                    ..Curve::solid(vec![(0.0, -1.0), (1.0, 0.0)], BLACK_COLOR, "dashed")
                },
            ],
            markers: vec![
                Marker {
                    at: (0.5, -0.5),
                    kind: MarkerKind::Triangle,
                    color: BLACK_COLOR,
                    label: Some("triangle".into()),
                },
                Marker {
                    at: (0.3, -0.5),
                    kind: MarkerKind::Asterisk,
                    color: BLACK_COLOR,
                    label: Some("asterisk".into()),
                },
            ],
            notes: vec![Note {
                at: (1.0, 0.0),
                text: "O".into(),
                color: BLACK_COLOR,
            }],
            ..Panel::default()
        };
        let mut canvas = Canvas::new(900, 400);
        canvas.draw_row(&[&panel, &panel]).expect("draws");
        assert!(canvas.pixels.iter().any(|&v| v < 100));
        // For a look: every layer kind in one picture.
        let _ = canvas.save(&std::env::temp_dir().join("hockle-plot-layers.png"));
    }
}
