//! Figures for the studies: line charts and deformed meshes (`bgsim paper`, `bgsim report`),
//! each written as PNG and SVG, and [`loglog`]'s point charts (docs/STABILITY.md).
//!
//! A [`Figure`] is data only (titles, series, mesh coordinates); [`Figure::save`] draws the same
//! figure through plotters' bitmap and SVG backends, so the two files never disagree. Text is
//! rasterised by `ab_glyph` from the DejaVu Sans file kept in `assets/fonts/` (no system fonts,
//! no fontconfig); the SVG names the family `sans-serif` and leaves the glyphs to the viewer.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

pub mod apng;
pub mod loglog;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family every text element uses; the embedded font is registered under it.
pub(crate) const FAMILY: &str = "sans-serif";

/// Distinct, colour-blind-safe line colours (Okabe-Ito), in order of use.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// Colour `i` of a cycle of [`PALETTE`] followed by `more` (for charts with more curves).
pub fn cycle_color(i: usize, more: &[RGBColor]) -> RGBColor {
    let k = i % (PALETTE.len() + more.len());
    if k < PALETTE.len() {
        PALETTE[k]
    } else {
        more[k - PALETTE.len()]
    }
}

const LIGHT_GREY: RGBColor = RGBColor(200, 200, 200);

pub(crate) fn register_font() -> Result<(), String> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| "the embedded font assets/fonts/DejaVuSans.ttf is invalid".to_string());
    });
    result
}

/// One curve of a line panel.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Draw a dot at every point (for a few points, e.g. mesh nodes).
    pub markers: bool,
    /// A thin dashed line (a reference level) instead of a solid one.
    pub dashed: bool,
}

/// A chart of curves with labelled axes.
pub struct LinePanel {
    pub title: String,
    /// Axis names and units, drawn as `name (unit)`.
    pub x_label: (String, String),
    pub y_label: (String, String),
    pub series: Vec<Series>,
}

/// A triangle mesh drawn undeformed (light grey) and deformed.
pub struct MeshPanel {
    pub title: String,
    pub triangles: Vec<[usize; 3]>,
    pub undeformed: Vec<[f64; 2]>,
    /// Node positions drawn (already exaggerated); one set of coordinates per curve.
    pub deformed: Vec<DeformedMesh>,
    /// Nodes to mark with a dot and their name.
    pub marks: Vec<(usize, String)>,
    /// Open polylines drawn over the mesh (a rigid body's profile), each in its colour;
    /// they count in the panel's extent.
    pub outlines: Vec<(Vec<[f64; 2]>, RGBColor)>,
}

/// One deformed configuration of a [`MeshPanel`] (the panel's title says which: mesh panels
/// carry no legend, which would hide part of the mesh).
pub struct DeformedMesh {
    pub nodes: Vec<[f64; 2]>,
    pub color: RGBColor,
}

pub enum Panel {
    Lines(LinePanel),
    Mesh(MeshPanel),
}

/// Panels on a grid of `columns`, under a title.
pub struct Figure {
    pub title: String,
    pub columns: usize,
    pub panels: Vec<Panel>,
    /// Size in pixels (the SVG uses the same user units).
    pub size: (u32, u32),
}

/// Something drawn onto a plotters drawing area of any backend.
pub(crate) trait Drawable {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// `item` drawn at `size` into an RGB buffer (8 bits a channel, rows top to bottom).
pub(crate) fn render_rgb<T: Drawable>(item: &T, size: (u32, u32)) -> Result<Vec<u8>, String> {
    register_font()?;
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        item.draw_on(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// Writes `STEM.png` and `STEM.svg` of `item` at `size`, each whole or not at all (drawn in
/// memory, then written by [`crate::output::write_bytes`]); returns the two paths.
pub(crate) fn save_both<T: Drawable>(
    item: &T,
    stem: &Path,
    size: (u32, u32),
) -> Result<[PathBuf; 2], String> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let fail = |p: &Path, e: String| format!("{}: error: cannot draw: {e}", p.display());
    let rgb = render_rgb(item, size).map_err(|e| fail(&png, e))?;
    let bytes = apng::encode(size, &[rgb], 0).map_err(|e| fail(&png, e))?;
    crate::output::write_bytes(&png, &bytes).map_err(|e| e.0)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        item.draw_on(&root).map_err(|e| fail(&svg, e))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    crate::output::write_text(&svg, &text).map_err(|e| e.0)?;
    Ok([png, svg])
}

impl Drawable for Figure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.draw(root)
    }
}

impl Figure {
    /// Writes `STEM.png` and `STEM.svg`, each whole; returns the two paths.
    pub fn save(&self, stem: &Path) -> Result<[PathBuf; 2], String> {
        save_both(self, stem, self.size)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let body = root
            .titled(&self.title, (FAMILY, 22).into_font())
            .map_err(e)?;
        let columns = self.columns.max(1);
        let rows = self.panels.len().div_ceil(columns);
        let cells = body.split_evenly((rows.max(1), columns));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            match panel {
                Panel::Lines(p) => draw_lines(p, cell)?,
                Panel::Mesh(p) => draw_mesh(p, cell)?,
            }
        }
        Ok(())
    }
}

const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 44;
const Y_LABEL_AREA: u32 = 86;

/// `[lo, hi]` widened by 5 % each side; a flat range gets a width of its own.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        (0.05 * lo.abs()).max(1e-9)
    };
    (lo - pad, hi + pad)
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let mut b = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for (x, y) in points {
        b.0 = (b.0.0.min(x), b.0.1.max(x));
        b.1 = (b.1.0.min(y), b.1.1.max(y));
    }
    b
}

/// How an axis prints its ticks: values divided by `10^exponent`, with `decimals` digits.
///
/// Displacements of 1e-5 m would otherwise print as `0.00003` or as an exponent on every tick;
/// a common power of ten goes into the axis title instead (`r4.ux (10⁻⁵ m)`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct AxisFormat {
    exponent: i32,
    decimals: usize,
}

impl AxisFormat {
    fn new(lo: f64, hi: f64) -> Self {
        let m = lo.abs().max(hi.abs());
        let exponent = if m > 0.0 && m.is_finite() && !(1e-2..1e4).contains(&m) {
            m.log10().floor() as i32
        } else {
            0
        };
        let step = (hi - lo) / 10f64.powi(exponent) / 10.0;
        let decimals = if step > 0.0 && step.is_finite() {
            (-step.log10()).ceil().clamp(0.0, 6.0) as usize
        } else {
            2
        };
        AxisFormat { exponent, decimals }
    }

    fn tick(&self, v: f64) -> String {
        let s = format!("{:.*}", self.decimals, v / 10f64.powi(self.exponent));
        // No "-0" from a tick that is zero up to round-off.
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            "0".into()
        } else {
            s
        }
    }

    /// `name (unit)`, the power of ten included.
    fn title(&self, name: &str, unit: &str) -> String {
        if self.exponent == 0 {
            format!("{name} ({unit})")
        } else {
            format!("{name} (10{} {unit})", superscript(self.exponent))
        }
    }
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '\u{207b}',
            '1' => '\u{b9}',
            '2' => '\u{b2}',
            '3' => '\u{b3}',
            d => char::from_u32(0x2070 + d.to_digit(10).unwrap_or(0)).unwrap_or(d),
        })
        .collect()
}

/// The corner of the chart where the fewest points lie, for the legend.
fn legend_corner(series: &[Series], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let corners = [
        (SeriesLabelPosition::LowerRight, 1.0, 0.0),
        (SeriesLabelPosition::UpperRight, 1.0, 1.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0),
    ];
    let crowd = |cx: f64, cy: f64| {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|&&(px, py)| {
                let u = (px - x.0) / (x.1 - x.0);
                let v = (py - y.0) / (y.1 - y.0);
                (u - cx).abs() < 0.3 && (v - cy).abs() < 0.3
            })
            .count()
    };
    corners
        .into_iter()
        .min_by_key(|&(_, cx, cy)| crowd(cx, cy))
        .map_or(SeriesLabelPosition::LowerRight, |c| c.0)
}

fn draw_lines<DB: DrawingBackend>(
    p: &LinePanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (xb, yb) = bounds(p.series.iter().flat_map(|s| s.points.iter().copied()));
    let (x0, x1) = if xb.0 < xb.1 { xb } else { padded(xb.0, xb.1) };
    let (y0, y1) = padded(yb.0, yb.1);
    let (fx, fy) = (AxisFormat::new(x0, x1), AxisFormat::new(y0, y1));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FAMILY, 17).into_font())
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(fx.title(&p.x_label.0, &p.x_label.1))
        .y_desc(fy.title(&p.y_label.0, &p.y_label.1))
        .x_label_formatter(&|v| fx.tick(*v))
        .y_label_formatter(&|v| fy.tick(*v))
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for s in &p.series {
        if s.dashed {
            let style = s.color.stroke_width(1);
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (9, 0)], style)
                        + PathElement::new(vec![(15, 0), (24, 0)], style)
                });
            continue;
        }
        let style = s.color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), style))
            .map_err(e)?
            .label(&s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        if s.markers {
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, s.color.filled())),
                )
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .position(legend_corner(&p.series, (x0, x1), (y0, y1)))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// Data ranges containing `[x0, x1] x [y0, y1]` with one metre the same length on both axes
/// in a plotting area of `w x h` pixels, centred on the data.
fn equal_aspect(x: (f64, f64), y: (f64, f64), w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    let per_px = (dx / w).max(dy / h);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let (hx, hy) = (0.5 * per_px * w, 0.5 * per_px * h);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

fn draw_mesh<DB: DrawingBackend>(
    p: &MeshPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    // The caption is drawn by hand so the plotting area's size is known before the ranges are
    // chosen: ChartBuilder subtracts exactly the margins and label areas from what is left.
    let area = area.titled(&p.title, (FAMILY, 17).into_font()).map_err(e)?;
    let (w, h) = area.dim_in_pixel();
    let pw = f64::from(w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1));
    let ph = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1));
    let all = p
        .undeformed
        .iter()
        .chain(p.deformed.iter().flat_map(|d| d.nodes.iter()))
        .chain(p.outlines.iter().flat_map(|o| o.0.iter()))
        .map(|n| (n[0], n[1]));
    let (xb, yb) = bounds(all);
    let (xb, yb) = (padded(xb.0, xb.1), padded(yb.0, yb.1));
    let (xr, yr) = equal_aspect(xb, yb, pw, ph);
    let (fx, fy) = (AxisFormat::new(xr.0, xr.1), AxisFormat::new(yr.0, yr.1));
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(fx.title("x", "m"))
        .y_desc(fy.title("y", "m"))
        .x_label_formatter(&|v| fx.tick(*v))
        .y_label_formatter(&|v| fy.tick(*v))
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .draw()
        .map_err(e)?;
    let outline = |nodes: &[[f64; 2]], t: &[usize; 3]| {
        let mut v: Vec<(f64, f64)> = t.iter().map(|&k| (nodes[k][0], nodes[k][1])).collect();
        v.push(v[0]);
        v
    };
    let grey = LIGHT_GREY.stroke_width(1);
    chart
        .draw_series(
            p.triangles
                .iter()
                .map(|t| PathElement::new(outline(&p.undeformed, t), grey)),
        )
        .map_err(e)?;
    for d in &p.deformed {
        let style = d.color.stroke_width(2);
        chart
            .draw_series(
                p.triangles
                    .iter()
                    .map(|t| PathElement::new(outline(&d.nodes, t), style)),
            )
            .map_err(e)?;
    }
    for (line, color) in &p.outlines {
        let pts = line.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>();
        chart
            .draw_series(std::iter::once(PathElement::new(
                pts,
                color.stroke_width(2),
            )))
            .map_err(e)?;
    }
    if let Some(d) = p.deformed.last() {
        for (k, name) in &p.marks {
            let at = (d.nodes[*k][0], d.nodes[*k][1]);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at)
                        + Circle::new((0, 0), 4, BLACK.filled())
                        + Text::new(name.clone(), (6, -18), (FAMILY, 14).into_font()),
                ))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// Work-precision diagrams: a [`LinePanel`] on logarithmic axes (both), for `bgsim report`.
impl LinePanel {
    /// Writes `STEM.png` and `STEM.svg` of this panel alone, both axes logarithmic; points
    /// that are not positive and finite are left out. Returns the two paths.
    pub fn save_loglog(&self, stem: &Path, size: (u32, u32)) -> Result<[PathBuf; 2], String> {
        struct Log<'a>(&'a LinePanel);
        impl Drawable for Log<'_> {
            fn draw_on<DB: DrawingBackend>(
                &self,
                root: &DrawingArea<DB, Shift>,
            ) -> Result<(), String> {
                draw_loglog(self.0, root)
            }
        }
        save_both(&Log(self), stem, size)
    }
}

/// The corner of a log-log chart where the fewest points lie, for the legend.
fn loglog_legend_corner(p: &LinePanel, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let frac = |v: f64, (lo, hi): (f64, f64)| (v.log10() - lo.log10()) / (hi.log10() - lo.log10());
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0, 1.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        (SeriesLabelPosition::LowerRight, 1.0, 0.0),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0),
    ];
    let crowd = |cx: f64, cy: f64| {
        p.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|&&(px, py)| {
                px > 0.0
                    && py > 0.0
                    && (frac(px, x) - cx).abs() < 0.4
                    && (frac(py, y) - cy).abs() < 0.5
            })
            .count()
    };
    corners
        .into_iter()
        .min_by_key(|&(_, cx, cy)| crowd(cx, cy))
        .map_or(SeriesLabelPosition::UpperRight, |c| c.0)
}

/// `10^k` written with a superscript exponent, for a logarithmic axis's ticks.
fn power_of_ten_tick(v: f64) -> String {
    let k = v.log10();
    if (k - k.round()).abs() < 1e-9 {
        format!("10{}", superscript(k.round() as i32))
    } else {
        String::new()
    }
}

fn draw_loglog<DB: DrawingBackend>(
    p: &LinePanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.fill(&WHITE).map_err(e)?;
    let good = |&(x, y): &(f64, f64)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite();
    let (xb, yb) = bounds(
        p.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(good),
    );
    let widen = |(lo, hi): (f64, f64)| {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0) {
            return (1e-6, 1.0);
        }
        // Whole decades, so every power of ten labels a tick.
        (
            10f64.powf(lo.log10().floor()),
            10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0)),
        )
    };
    let ((x0, x1), (y0, y1)) = (widen(xb), widen(yb));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FAMILY, 18).into_font())
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(format!("{} ({})", p.x_label.0, p.x_label.1))
        .y_desc(format!("{} ({})", p.y_label.0, p.y_label.1))
        .x_label_formatter(&|v| power_of_ten_tick(*v))
        .y_label_formatter(&|v| power_of_ten_tick(*v))
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for s in &p.series {
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(good).collect();
        let width = if s.dashed { 1 } else { 2 };
        let style = s.color.stroke_width(width);
        // Unlabelled curves (e.g. a second engine drawn dashed) get no legend entry.
        let labelled = !s.label.is_empty();
        if s.dashed {
            let anno = chart
                .draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, style))
                .map_err(e)?;
            if labelled {
                anno.label(&s.label).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (9, 0)], style)
                        + PathElement::new(vec![(15, 0), (24, 0)], style)
                });
            }
        } else {
            let anno = chart
                .draw_series(LineSeries::new(pts.iter().copied(), style))
                .map_err(e)?;
            if labelled {
                anno.label(&s.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
        }
        if s.markers {
            let color = s.color;
            let hollow = s.dashed;
            chart
                .draw_series(pts.iter().map(move |&(x, y)| {
                    if hollow {
                        Circle::new((x, y), 3, color.stroke_width(1))
                    } else {
                        Circle::new((x, y), 3, color.filled())
                    }
                }))
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .position(loglog_legend_corner(p, (x0, x1), (y0, y1)))
        .draw()
        .map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_keeps_the_data_and_the_scale() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 3.0), (0.0, 1.0), 600.0, 400.0);
        assert!(x0 <= 0.0 && x1 >= 3.0 && y0 <= 0.0 && y1 >= 1.0);
        assert!(((x1 - x0) / 600.0 - (y1 - y0) / 400.0).abs() < 1e-12);
    }

    #[test]
    fn small_axes_move_their_power_of_ten_into_the_title() {
        let f = AxisFormat::new(-4.0e-4, 5.0e-5);
        assert_eq!(f.exponent, -4);
        assert_eq!(f.tick(-2.5e-4), "-2.5");
        assert_eq!(f.tick(3.0e-21), "0");
        assert_eq!(f.title("r4.uy", "m"), "r4.uy (10\u{207b}\u{2074} m)");
        let t = AxisFormat::new(0.0, 10.0);
        assert_eq!((t.exponent, t.tick(2.0)), (0, "2".to_string()));
        assert_eq!(AxisFormat::new(-0.002, 0.032).tick(0.015), "0.015");
    }
}
