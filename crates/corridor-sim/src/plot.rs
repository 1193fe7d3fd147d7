//! Line charts written as PNG and SVG with `plotters`. Available with feature `plots`
//! (default).
//!
//! Text is laid out (and drawn in PNGs) with the DejaVu Sans font from Debian's
//! `fonts-dejavu-core`, loaded at run time (see [`FONT_PATHS`]).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// Where the PNG font is looked for, in order (the `CORRIDOR_FONT` variable comes first).
pub const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// A figure could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// No font for PNG text was found.
    #[error("no font for PNG figures: install Debian's fonts-dejavu-core or set CORRIDOR_FONT to a .ttf file")]
    NoFont,
    /// The drawing backend failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// One line of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// `(x, y)` points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Index into the chart palette.
    pub color: usize,
    /// Draw dashed (for references such as a desired speed or a boundary).
    pub dashed: bool,
}

impl Series {
    /// A solid series.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            dashed: false,
        }
    }

    /// The same series, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A chart: lines, optional circles (obstacles) and vertical marker lines.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// Label of the horizontal axis, with units.
    pub x_label: String,
    /// Label of the vertical axis, with units.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Circles `(x, y, r)` in data units, drawn as outlines.
    pub circles: Vec<(f64, f64, f64)>,
    /// Vertical marker lines at these `x` values, with a label.
    pub vertical_lines: Vec<(f64, String)>,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(80, 80, 80),
];

/// Colour `i` of the chart palette.
fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let ok = *FONT.get_or_init(|| {
        let candidates = std::env::var("CORRIDOR_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| s.to_string()));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    });
    ok.then_some(()).ok_or(PlotError::NoFont)
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let xs = xs.chain(chart.circles.iter().flat_map(|c| [c.0 - c.2, c.0 + c.2]));
    let (x0, x1) = range(xs.chain(chart.vertical_lines.iter().map(|v| v.0)));
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let (y0, y1) = range(ys.chain(chart.circles.iter().flat_map(|c| [c.1 - c.2, c.1 + c.2])));
    let mut ctx = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for s in &chart.series {
        let c = color(s.color);
        let style = ShapeStyle {
            color: c.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let drawn = if s.dashed {
            ctx.draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
                .map_err(err)?
        } else {
            ctx.draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(err)?
        };
        if !s.label.is_empty() {
            drawn
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        }
    }
    for &(cx, cy, r) in &chart.circles {
        let outline: Vec<(f64, f64)> = (0..=96)
            .map(|i| i as f64 / 96.0 * std::f64::consts::TAU)
            .map(|a| (cx + r * a.cos(), cy + r * a.sin()))
            .collect();
        ctx.draw_series(LineSeries::new(outline, BLACK.stroke_width(2)))
            .map_err(err)?;
    }
    for (x, label) in &chart.vertical_lines {
        let line = ctx
            .draw_series(DashedLineSeries::new(
                [(*x, y0), (*x, y1)],
                4,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        if !label.is_empty() {
            line.label(label.as_str())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        }
    }
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `chart` to `<base>.png` (1000x600) and `<base>.svg`.
///
/// # Errors
/// [`PlotError`] when the font is missing or a file cannot be drawn.
pub fn write_chart(chart: &Chart, base: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let svg = base.with_extension("svg");
    draw(
        SVGBackend::new(&svg, (1000, 600)).into_drawing_area(),
        chart,
    )
    .map_err(|message| PlotError::Draw {
        path: svg.display().to_string(),
        message,
    })?;
    ensure_font()?;
    let png = base.with_extension("png");
    draw(
        BitMapBackend::new(&png, (1000, 600)).into_drawing_area(),
        chart,
    )
    .map_err(|message| PlotError::Draw {
        path: png.display().to_string(),
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("corridor-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let chart = Chart {
            title: "test".into(),
            x_label: "t (s)".into(),
            y_label: "v (m/s)".into(),
            series: vec![
                Series::new("a", vec![(0.0, 0.0), (1.0, 1.0)], 0),
                Series::new("b", vec![(0.0, 1.0), (1.0, 0.0)], 1).dashed(),
            ],
            circles: vec![(0.5, 0.5, 0.1)],
            vertical_lines: vec![(0.7, "line".into())],
        };
        let base = dir.join("chart");
        write_chart(&chart, &base).unwrap();
        let png = std::fs::read(base.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(base.with_extension("svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("v (m/s)"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
