//! Figures with plotters: one [`Figure`] (curves and points with error bars on linear or
//! logarithmic axes) rendered to PNG and SVG. Text uses DejaVu Sans (Debian package
//! `fonts-dejavu-core`), registered once for plotters' `ab_glyph` text backend.

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// Where the font is looked for (`$SHAKER_FONT` first).
pub const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Register the font for plotters once; an error names the paths tried.
pub fn ensure_font() -> Result<()> {
    static FONT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let mut tried: Vec<String> = std::env::var("SHAKER_FONT").ok().into_iter().collect();
        tried.extend(FONT_PATHS.iter().map(|s| s.to_string()));
        for p in &tried {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                    .map_err(|_| format!("{p}: not a usable TrueType font"));
            }
        }
        Err(format!(
            "no font for the figures: install the Debian package fonts-dejavu-core or set SHAKER_FONT (tried {})",
            tried.join(", ")
        ))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    Dashed,
    /// Markers, with vertical error bars when the curve has `err`.
    Points,
    /// Open squares (reference values, e.g. the paper's).
    Squares,
    /// Triangles pointing up: one-sided lower bounds (the value lies above).
    LowerBound,
    /// Triangles pointing down: one-sided upper bounds (the value lies below).
    UpperBound,
}

/// One data set of a figure.
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Standard errors of `y` (error bars of +-1 sigma), for [`Style::Points`].
    pub err: Option<Vec<f64>>,
    /// Absolute error bars `[lo, hi]` of `y` (e.g. a profile interval), for [`Style::Points`];
    /// where given (finite) they replace `err`.
    pub bars: Option<Vec<[f64; 2]>>,
    pub style: Style,
    /// Palette index (default: the curve's position), so related curves can share a colour.
    pub color: Option<usize>,
}

impl Curve {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            err: None,
            bars: None,
            style,
            color: None,
        }
    }

    /// The error bar `[lo, hi]` of point `i`, if it has one: its `bars` entry, else `y +- err`.
    fn bar(&self, i: usize) -> Option<[f64; 2]> {
        if let Some(b) = self.bars.as_ref().and_then(|b| b.get(i)) {
            if b.iter().all(|v| v.is_finite()) {
                return Some(*b);
            }
        }
        let s = self
            .err
            .as_ref()?
            .get(i)
            .copied()
            .filter(|s| s.is_finite())?;
        Some([self.y[i] - s, self.y[i] + s])
    }
}

/// A figure: title, axis labels (with units), log or linear axes, curves.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub xlabel: String,
    pub ylabel: String,
    pub logx: bool,
    pub logy: bool,
    pub curves: Vec<Curve>,
}

/// Tick label: plain decimals between 1e-2 and 1e4, else `1e-5` style.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    }
}

/// Render `panels` side by side, each `size` pixels, as `stem.png` and `stem.svg` (each
/// written under a temporary name, then renamed).
pub fn render_panels(panels: &[&Figure], stem: &Path, size: (u32, u32)) -> Result<()> {
    ensure_font()?;
    let n = panels.len().max(1);
    let full = (size.0 * n as u32, size.1);
    fn each<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        panels: &[&Figure],
        target: &Path,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (fig, area) in panels.iter().zip(&areas) {
            fig.draw(area)
                .with_context(|| format!("{}: drawing", target.display()))?;
        }
        root.present()
            .map_err(|e| anyhow!("{}: {e}", target.display()))
    }
    for ext in ["png", "svg"] {
        let target = with_ext(stem, ext);
        let tmp = with_ext(stem, &format!("tmp.{ext}"));
        if ext == "png" {
            each(
                BitMapBackend::new(&tmp, full).into_drawing_area(),
                panels,
                &target,
            )?;
        } else {
            each(
                SVGBackend::new(&tmp, full).into_drawing_area(),
                panels,
                &target,
            )?;
        }
        std::fs::rename(&tmp, &target).with_context(|| format!("{}: rename", target.display()))?;
    }
    Ok(())
}

/// A filled triangle of half-width 6 px centred at `c` (pixels), pointing up or down: the
/// marker of a one-sided bound.
fn triangle(c: (i32, i32), up: bool, color: RGBColor) -> Polygon<(i32, i32)> {
    let d = if up { -1 } else { 1 };
    Polygon::new(
        vec![
            (c.0, c.1 + 7 * d),
            (c.0 - 6, c.1 - 5 * d),
            (c.0 + 6, c.1 - 5 * d),
        ],
        color.filled(),
    )
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

impl Figure {
    /// Data range over the plotted values (positive ones only on a log axis), widened a little.
    fn range(&self, xs: bool, log: bool) -> Option<(f64, f64)> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for c in &self.curves {
            for (i, (&x, &y)) in c.x.iter().zip(&c.y).enumerate() {
                let [b0, b1] = match (xs, c.bar(i)) {
                    (false, Some(b)) => b,
                    (true, _) => [x, x],
                    _ => [y, y],
                };
                let v = if xs { x } else { y };
                for w in [b0, v, b1] {
                    if w.is_finite() && (!log || w > 0.0) {
                        lo = lo.min(w);
                        hi = hi.max(w);
                    }
                }
            }
        }
        if !lo.is_finite() {
            return None;
        }
        Some(if log {
            let (lo, hi) = if hi / lo < 10.0 {
                (lo / 3.0, hi * 3.0)
            } else {
                (lo / 1.5, hi * 1.5)
            };
            (lo, hi)
        } else {
            let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.05).max(1e-12);
            (lo - pad, hi + pad)
        })
    }

    /// Write `stem.png` and `stem.svg` (each via a temporary name, then renamed). The extension
    /// is appended: stems hold point ids such as `gamma-30.6`, whose dot is not an extension.
    pub fn render(&self, stem: &Path, size: (u32, u32)) -> Result<()> {
        render_panels(&[self], stem, size)
    }

    /// Where the legend box goes: the corner whose box (in axis coordinates, log where the
    /// axis is: 55 % of the width, 5 % + 5.5 % per curve of the height) holds the fewest
    /// points (upper right on a tie). When every corner holds some, the y range is widened
    /// upwards by the box's height, so the legend sits over no data. Returns the corner and
    /// the y range to draw.
    fn legend_corner(&self, xr: (f64, f64), yr: (f64, f64)) -> (SeriesLabelPosition, (f64, f64)) {
        let unit = |v: f64, (a, b): (f64, f64), log: bool| {
            if log {
                (v.ln() - a.ln()) / (b.ln() - a.ln())
            } else {
                (v - a) / (b - a)
            }
        };
        let entries = self.curves.iter().filter(|c| !c.label.is_empty()).count();
        let h = (0.05 + 0.055 * entries as f64).min(0.9);
        let w = 0.55;
        let mut count = [0usize; 4]; // upper right, upper left, lower right, lower left
        for c in &self.curves {
            for (&x, &y) in c.x.iter().zip(&c.y) {
                let (u, v) = (unit(x, xr, self.logx), unit(y, yr, self.logy));
                if !(u.is_finite() && v.is_finite()) {
                    continue;
                }
                let (right, left) = (u > 1.0 - w, u < w);
                let (upper, lower) = (v > 1.0 - h, v < h);
                for (k, inside) in [upper && right, upper && left, lower && right, lower && left]
                    .into_iter()
                    .enumerate()
                {
                    count[k] += usize::from(inside);
                }
            }
        }
        let best = (0..4).min_by_key(|&k| (count[k], k)).unwrap_or(0);
        let corner = [
            SeriesLabelPosition::UpperRight,
            SeriesLabelPosition::UpperLeft,
            SeriesLabelPosition::LowerRight,
            SeriesLabelPosition::LowerLeft,
        ];
        if count[best] == 0 {
            return (corner[best].clone(), yr);
        }
        // widen upwards: the old range becomes the lower 1 - h of the new one
        let grow = 1.0 / (1.0 - h);
        let y1 = if self.logy {
            (yr.0.ln() + (yr.1.ln() - yr.0.ln()) * grow).exp()
        } else {
            yr.0 + (yr.1 - yr.0) * grow
        };
        (SeriesLabelPosition::UpperRight, (yr.0, y1))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{x:?}");
        root.fill(&WHITE).map_err(e)?;
        let (x0, x1) = self.range(true, self.logx).unwrap_or((1.0, 10.0));
        let (y0, y1) = self.range(false, self.logy).unwrap_or((1.0, 10.0));
        let (legend_at, (y0, y1)) = self.legend_corner((x0, x1), (y0, y1));
        let mut b = ChartBuilder::on(root);
        b.caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(self.xlabel.as_str())
                    .y_desc(self.ylabel.as_str())
                    .label_style(("sans-serif", 15))
                    .axis_desc_style(("sans-serif", 17))
                    .x_label_formatter(&|v| tick(*v))
                    .y_label_formatter(&|v| tick(*v))
                    .draw()
                    .map_err(e)?;
                for (k, c) in self.curves.iter().enumerate() {
                    let color = PALETTE[c.color.unwrap_or(k) % PALETTE.len()];
                    let pts: Vec<(f64, f64)> =
                        c.x.iter()
                            .zip(&c.y)
                            .map(|(&x, &y)| (x, y))
                            .filter(|&(x, y)| {
                                x.is_finite()
                                    && y.is_finite()
                                    && (!self.logx || x > 0.0)
                                    && (!self.logy || y > 0.0)
                            })
                            .collect();
                    let anno = match c.style {
                        Style::Line => chart
                            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                            .map_err(e)?,
                        Style::Dashed => chart
                            .draw_series(DashedLineSeries::new(
                                pts.clone(),
                                8,
                                5,
                                color.stroke_width(2),
                            ))
                            .map_err(e)?,
                        Style::Points => {
                            let bars: Vec<_> = (0..c.x.len().min(c.y.len()))
                                .filter_map(|i| {
                                    let (x, y) = (c.x[i], c.y[i]);
                                    let [lo, hi] = c.bar(i)?;
                                    if !(x.is_finite() && y.is_finite() && y > 0.0) {
                                        return None;
                                    }
                                    let lo = if self.logy { lo.max(y / 100.0) } else { lo };
                                    Some(ErrorBar::new_vertical(
                                        x,
                                        lo,
                                        y,
                                        hi,
                                        color.stroke_width(2),
                                        8,
                                    ))
                                })
                                .collect();
                            chart.draw_series(bars).map_err(e)?;
                            chart
                                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                                .map_err(e)?
                        }
                        Style::Squares => chart
                            .draw_series(pts.iter().map(|&p| {
                                EmptyElement::at(p)
                                    + Rectangle::new([(-5, -5), (5, 5)], color.stroke_width(2))
                            }))
                            .map_err(e)?,
                        Style::LowerBound | Style::UpperBound => {
                            let up = c.style == Style::LowerBound;
                            chart
                                .draw_series(
                                    pts.iter().map(|&p| {
                                        EmptyElement::at(p) + triangle((0, 0), up, color)
                                    }),
                                )
                                .map_err(e)?
                        }
                    };
                    let style = c.style;
                    if c.label.is_empty() {
                        continue; // drawn without a legend entry
                    }
                    anno.label(c.label.as_str()).legend(
                        move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                            match style {
                                Style::Line | Style::Dashed => PathElement::new(
                                    vec![(x, y), (x + 22, y)],
                                    color.stroke_width(2),
                                )
                                .into_dyn(),
                                Style::Points => {
                                    Circle::new((x + 11, y), 4, color.filled()).into_dyn()
                                }
                                Style::Squares => Rectangle::new(
                                    [(x + 6, y - 5), (x + 16, y + 5)],
                                    color.stroke_width(2),
                                )
                                .into_dyn(),
                                Style::LowerBound => triangle((x + 11, y), true, color).into_dyn(),
                                Style::UpperBound => triangle((x + 11, y), false, color).into_dyn(),
                            }
                        },
                    );
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 15))
                    .position(legend_at.clone())
                    .draw()
                    .map_err(e)?;
            }};
        }
        match (self.logx, self.logy) {
            (true, true) => body!(b
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(e)?),
            (true, false) => body!(b
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(e)?),
            (false, true) => body!(b
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(e)?),
            (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(label: &str, x: Vec<f64>, y: Vec<f64>) -> Figure {
        Figure {
            title: label.into(),
            xlabel: "x".into(),
            ylabel: "y".into(),
            logx: false,
            logy: false,
            curves: vec![Curve::new(label, x, y, Style::Points)],
        }
    }

    #[test]
    fn panels_are_side_by_side_in_one_image() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("two");
        let (a, b) = (
            points("N = 500", vec![1.0, 2.0], vec![1.0, 4.0]),
            points("N = 2600", vec![1.0, 2.0], vec![2.0, 3.0]),
        );
        render_panels(&[&a, &b], &stem, (300, 200)).unwrap();
        let png = std::fs::read(with_ext(&stem, "png")).unwrap();
        // IHDR: width and height, big-endian, at bytes 16..24
        let be = |k: usize| u32::from_be_bytes(png[k..k + 4].try_into().unwrap());
        assert_eq!((be(16), be(20)), (600, 200));
        let svg = std::fs::read_to_string(with_ext(&stem, "svg")).unwrap();
        assert!(svg.contains("N = 500") && svg.contains("N = 2600"));
    }

    #[test]
    fn the_legend_goes_where_the_data_are_not() {
        let (xr, yr) = ((0.0, 10.0), (0.0, 10.0));
        // every point in the upper right corner: the legend goes elsewhere (upper left)
        let f = points("p", vec![8.0, 9.0, 10.0], vec![9.5, 9.7, 10.0]);
        let (pos, y) = f.legend_corner(xr, yr);
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft));
        assert_eq!(y, yr);
        // points in three corners: the fourth
        let f = points("p", vec![9.0, 1.0, 9.0], vec![9.8, 9.8, 0.2]);
        let (pos, _) = f.legend_corner(xr, yr);
        assert!(matches!(pos, SeriesLabelPosition::LowerLeft));
        // points in all four: the range grows upwards by the box (one curve: 10.5 %), and
        // the legend sits above every point
        let f = points("p", vec![9.0, 1.0, 9.0, 1.0], vec![9.8, 9.8, 0.2, 0.2]);
        let (pos, (lo, hi)) = f.legend_corner(xr, yr);
        assert!(matches!(pos, SeriesLabelPosition::UpperRight));
        assert_eq!(lo, 0.0);
        assert!((hi - 10.0 / (1.0 - 0.105)).abs() < 1e-9, "{hi}");
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(1000.0), "1000");
        assert_eq!(tick(0.05), "0.05");
        assert_eq!(tick(1e-5), "1e-5");
        assert_eq!(tick(2.5e5), "2.5e5");
    }
}

/// `stem` with `.ext` appended (never replacing what follows a dot in the stem).
pub fn with_ext(stem: &Path, ext: &str) -> std::path::PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    s.into()
}

#[cfg(test)]
mod ext_tests {
    #[test]
    fn a_dotted_point_id_keeps_its_figure_names_apart() {
        let a = super::with_ext(std::path::Path::new("fig/gamma-30.6_omega_psd"), "png");
        let b = super::with_ext(std::path::Path::new("fig/gamma-30.6_omega_msd"), "png");
        assert_eq!(a, std::path::Path::new("fig/gamma-30.6_omega_psd.png"));
        assert_ne!(a, b);
    }
}
