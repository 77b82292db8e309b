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
}

/// One data set of a figure.
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Standard errors of `y` (error bars of +-1 sigma), for [`Style::Points`].
    pub err: Option<Vec<f64>>,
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
            style,
            color: None,
        }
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
                let e = if xs {
                    0.0
                } else {
                    c.err
                        .as_ref()
                        .and_then(|e| e.get(i))
                        .copied()
                        .filter(|e| e.is_finite())
                        .unwrap_or(0.0)
                };
                let v = if xs { x } else { y };
                for w in [v - e, v, v + e] {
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
        ensure_font()?;
        for ext in ["png", "svg"] {
            let target = with_ext(stem, ext);
            let tmp = with_ext(stem, &format!("tmp.{ext}"));
            if ext == "png" {
                let root = BitMapBackend::new(&tmp, size).into_drawing_area();
                self.draw(&root)
                    .with_context(|| format!("{}: drawing", target.display()))?;
                root.present()
                    .map_err(|e| anyhow!("{}: {e}", target.display()))?;
            } else {
                let root = SVGBackend::new(&tmp, size).into_drawing_area();
                self.draw(&root)
                    .with_context(|| format!("{}: drawing", target.display()))?;
                root.present()
                    .map_err(|e| anyhow!("{}: {e}", target.display()))?;
            }
            std::fs::rename(&tmp, &target)
                .with_context(|| format!("{}: rename", target.display()))?;
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{x:?}");
        root.fill(&WHITE).map_err(e)?;
        let (x0, x1) = self.range(true, self.logx).unwrap_or((1.0, 10.0));
        let (y0, y1) = self.range(false, self.logy).unwrap_or((1.0, 10.0));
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
                            if let Some(err) = &c.err {
                                let bars: Vec<_> = c
                                    .x
                                    .iter()
                                    .zip(&c.y)
                                    .zip(err)
                                    .filter(|((x, y), s)| {
                                        x.is_finite() && y.is_finite() && s.is_finite() && **y > 0.0
                                    })
                                    .map(|((&x, &y), &s)| {
                                        let lo = if self.logy {
                                            (y - s).max(y / 100.0)
                                        } else {
                                            y - s
                                        };
                                        ErrorBar::new_vertical(
                                            x,
                                            lo,
                                            y,
                                            y + s,
                                            color.stroke_width(2),
                                            8,
                                        )
                                    })
                                    .collect();
                                chart.draw_series(bars).map_err(e)?;
                            }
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
                    };
                    let style = c.style;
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
                            }
                        },
                    );
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 15))
                    .position(SeriesLabelPosition::UpperRight)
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
    use super::tick;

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
