//! Charts: a chart is data (title, axes, series of points with optional confidence
//! intervals); this module draws it with plotters as SVG (text needs no font: the SVG names
//! its font family and the viewer draws it) and as PNG (a bitmap needs a TrueType font to draw
//! text: [`font`] finds one on the machine and registers it with plotters' `ab_glyph` text).
//!
//! It never uses plotters' captions or series legends (their layout needs a font even for
//! SVG); it draws its own title and legend as plain text.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Serialize;
use std::sync::OnceLock;

/// The font family the charts use; [`font`] registers a TTF under this name.
pub const FAMILY: &str = "sans-serif";

/// A point, with its confidence interval if it has one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    /// Where on the x axis, in the data's units (a log2 axis takes the logarithm itself).
    pub x: f64,
    /// Where on the y axis, in the data's units.
    pub y: f64,
    /// The confidence interval of y, (low, high), drawn as an error bar; none draws none.
    pub ci: Option<(f64, f64)>,
}

impl Point {
    /// A point without an interval.
    pub fn at(x: f64, y: f64) -> Point {
        Point { x, y, ci: None }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Style {
    /// A solid line with a marker at each point.
    Line,
    /// A dashed line with a marker at each point (drawn over solid ones, so two series with
    /// the same values both show).
    Dashed,
    /// A solid line without markers (distributions).
    Plain,
    /// A dashed line without markers.
    PlainDashed,
}

/// A series of points drawn as one line, named in the legend.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    /// Its points, in x order.
    pub points: Vec<Point>,
    /// How it is drawn.
    pub style: Style,
    /// Its colour, as an index into the palette; none: its place in the chart.
    pub colour: Option<usize>,
}

/// A chart, as data: [`draw`] lays it out (the title above, the legend at the right).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chart {
    /// The file name without extension.
    pub name: String,
    /// The title, drawn as plain text above the plot (plotters' captions need a font).
    pub title: String,
    /// A line under the title (a caveat), if any.
    pub subtitle: Option<String>,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// Whether x is drawn on a log2 scale (sizes that double).
    pub x_log2: bool,
    /// The y range, if fixed (else from the data, from 0).
    pub y_range: Option<(f64, f64)>,
    /// The series, listed in the legend in this order; solid ones are drawn first, so the
    /// dashed ones show over them.
    pub series: Vec<Series>,
}

/// The chart's size in pixels, width and height (the legend takes the right 210).
pub const SIZE: (u32, u32) = (860, 500);
const LEGEND_WIDTH: u32 = 210;

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

impl Chart {
    fn x_of(&self, x: f64) -> f64 {
        if self.x_log2 { x.max(f64::MIN_POSITIVE).log2() } else { x }
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let pts = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut y0 = 0.0f64;
        for p in pts {
            let x = self.x_of(p.x);
            x0 = x0.min(x);
            x1 = x1.max(x);
            let (lo, hi) = p.ci.unwrap_or((p.y, p.y));
            y0 = y0.min(lo.min(p.y));
            y1 = y1.max(hi.max(p.y));
        }
        if !x0.is_finite() || !x1.is_finite() {
            (x0, x1) = (0.0, 1.0);
        }
        if x1 - x0 < 1e-12 {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }
        let pad = (x1 - x0) * 0.03;
        let y = self.y_range.unwrap_or_else(|| {
            let top = if y1.is_finite() && y1 > y0 { y1 * 1.08 } else { y0 + 1.0 };
            (y0, top)
        });
        ((x0 - pad, x1 + pad), y)
    }
}

/// Why a chart cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The backend failed to draw (plotters' error, kept as the source).
    #[error("chart {chart}: {source}")]
    Draw {
        /// The chart's [`Chart::name`].
        chart: String,
        /// What plotters said.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A PNG was asked for and no TrueType font is registered to draw its text.
    #[error("chart {chart}: no TrueType font to draw text in a PNG (searched {searched})")]
    NoFont {
        /// The chart's [`Chart::name`].
        chart: String,
        /// Where [`font`] looked.
        searched: String,
    },
    /// The PNG encoder failed.
    #[error("chart {chart}: PNG: {source}")]
    Png {
        /// The chart's [`Chart::name`].
        chart: String,
        /// What the encoder said.
        source: png::EncodingError,
    },
}

/// Draws a chart on a drawing area of any plotters backend.
pub fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw {
        chart: chart.name.clone(),
        source: Box::new(e),
    };
    root.fill(&WHITE).map_err(e)?;
    let (w, _h) = root.dim_in_pixel();
    let (plot_area, legend_area) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let title_style = TextStyle::from((FAMILY, 20).into_font()).pos(Pos::new(HPos::Left, VPos::Top));
    plot_area.draw(&Text::new(chart.title.clone(), (70, 10), title_style)).map_err(e)?;
    if let Some(sub) = &chart.subtitle {
        let sub_style = TextStyle::from((FAMILY, 14).into_font()).color(&RGBColor(120, 120, 120));
        let sub_style = sub_style.pos(Pos::new(HPos::Left, VPos::Top));
        plot_area.draw(&Text::new(sub.clone(), (70, 36), sub_style)).map_err(e)?;
    }
    let ((x0, x1), (y0, y1)) = chart.ranges();
    let mut ctx = ChartBuilder::on(&plot_area)
        .margin(12)
        .margin_top(if chart.subtitle.is_some() { 62 } else { 44 })
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let log2 = chart.x_log2;
    let x_fmt = move |v: &f64| {
        if log2 {
            let r = v.round();
            if (v - r).abs() < 1e-6 { format!("{}", 2f64.powf(r).round()) } else { String::new() }
        } else {
            tidy(*v)
        }
    };
    let y_fmt = |v: &f64| tidy(*v);
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .max_light_lines(1)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    // Solid series first, so dashed ones show over them.
    let mut order: Vec<usize> = (0..chart.series.len()).collect();
    order.sort_by_key(|&i| matches!(chart.series[i].style, Style::Dashed | Style::PlainDashed));
    for &i in &order {
        let s = &chart.series[i];
        let c = colour(s.colour.unwrap_or(i));
        let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (chart.x_of(p.x), p.y)).collect();
        match s.style {
            Style::Line | Style::Plain => {
                ctx.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2))).map_err(e)?;
            }
            Style::Dashed | Style::PlainDashed => {
                ctx.draw_series(DashedLineSeries::new(pts.clone(), 7, 5, c.stroke_width(2))).map_err(e)?;
            }
        }
        if matches!(s.style, Style::Line | Style::Dashed) {
            if matches!(s.style, Style::Dashed) {
                ctx.draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 5, c.filled()))).map_err(e)?;
            } else {
                ctx.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(e)?;
            }
        }
        let cap = (x1 - x0) * 0.006;
        for p in &s.points {
            if let Some((lo, hi)) = p.ci {
                let x = chart.x_of(p.x);
                let bars = [
                    vec![(x, lo), (x, hi)],
                    vec![(x - cap, lo), (x + cap, lo)],
                    vec![(x - cap, hi), (x + cap, hi)],
                ];
                for b in bars {
                    ctx.draw_series(std::iter::once(PathElement::new(b, c.stroke_width(1)))).map_err(e)?;
                }
            }
        }
    }
    // The legend: a short line and the name, one per series.
    let label_style = TextStyle::from((FAMILY, 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, s) in chart.series.iter().enumerate() {
        let y = 70 + 24 * i as i32;
        let c = colour(s.colour.unwrap_or(i));
        let seg = vec![(6, y), (36, y)];
        match s.style {
            Style::Line | Style::Plain => {
                legend_area.draw(&PathElement::new(seg, c.stroke_width(2))).map_err(e)?;
            }
            Style::Dashed | Style::PlainDashed => {
                legend_area.draw(&PathElement::new(vec![(6, y), (16, y)], c.stroke_width(2))).map_err(e)?;
                legend_area.draw(&PathElement::new(vec![(24, y), (36, y)], c.stroke_width(2))).map_err(e)?;
            }
        }
        legend_area.draw(&Text::new(s.name.clone(), (42, y), label_style.clone())).map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// A number as an axis label: whole numbers from 100 up, three decimals from 1, six below
/// (plotters puts the marks at round values), without trailing zeros.
fn tidy(v: f64) -> String {
    let s = if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.6}")
    };
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" { "0".to_string() } else { s }
}

/// The chart as an SVG document. Needs no font.
pub fn to_svg(chart: &Chart) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(&root, chart)?;
    }
    Ok(out)
}

/// The chart as a PNG image. Needs a registered font ([`font`]); without one it says so.
pub fn to_png(chart: &Chart) -> Result<Vec<u8>, PlotError> {
    if let FontStatus::Missing { searched } = font() {
        return Err(PlotError::NoFont { chart: chart.name.clone(), searched: searched.clone() });
    }
    let (w, h) = SIZE;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, chart)?;
    }
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let png_error = |source| PlotError::Png { chart: chart.name.clone(), source };
        let mut writer = enc.write_header().map_err(png_error)?;
        writer.write_image_data(&rgb).map_err(png_error)?;
    }
    Ok(png)
}

/// Whether a font is registered for the PNG charts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FontStatus {
    /// This TTF is registered as [`FAMILY`].
    Registered {
        /// The TTF file's path.
        path: String,
    },
    /// No file read as a TrueType font.
    Missing {
        /// Where it looked, for the warning that says PNGs are skipped.
        searched: String,
    },
}

/// The variable that names a TTF to use before any other.
pub const FONT_VARIABLE: &str = "ARMADA_FONT";

/// Fonts tried in this order, after `$ARMADA_FONT`; then any `*.ttf` under the font
/// directories (sorted by path).
const KNOWN_FONTS: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation2/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];
const FONT_DIRS: [&str; 2] = ["/usr/share/fonts", "/usr/local/share/fonts"];

fn ttf_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>, depth: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        if p.is_dir() && depth < 6 {
            ttf_files(&p, out, depth + 1);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("ttf")) {
            out.push(p);
        }
    }
}

/// Finds a TrueType font and registers it with plotters, once per process: `$ARMADA_FONT`,
/// then DejaVu Sans or Liberation Sans where Debian and others put them, then any `*.ttf` under
/// /usr/share/fonts or /usr/local/share/fonts. (`apt-get install fonts-dejavu-core` gives one.)
pub fn font() -> &'static FontStatus {
    static STATUS: OnceLock<FontStatus> = OnceLock::new();
    STATUS.get_or_init(|| {
        let mut candidates: Vec<std::path::PathBuf> = Vec::new();
        if let Some(p) = std::env::var_os(FONT_VARIABLE) {
            candidates.push(p.into());
        }
        candidates.extend(KNOWN_FONTS.iter().map(std::path::PathBuf::from));
        let mut found = Vec::new();
        for d in FONT_DIRS {
            ttf_files(std::path::Path::new(d), &mut found, 0);
        }
        found.sort();
        candidates.extend(found);
        register_first(&candidates).unwrap_or_else(|| FontStatus::Missing {
            searched: format!(
                "${FONT_VARIABLE}, {} and every *.ttf under {}; `apt-get install fonts-dejavu-core` installs one",
                KNOWN_FONTS.join(", "),
                FONT_DIRS.join(" and ")
            ),
        })
    })
}

/// Registers the first of these files that reads as a TrueType font; none if none does.
/// Only [`font`] calls it, once: plotters keeps registered fonts for the life of the process
/// and wants them `'static`, so the font's bytes are leaked, once.
fn register_first(candidates: &[std::path::PathBuf]) -> Option<FontStatus> {
    for c in candidates {
        let Ok(bytes) = std::fs::read(c) else { continue };
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        if plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok() {
            return Some(FontStatus::Registered { path: c.display().to_string() });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> Chart {
        Chart {
            name: "t".into(),
            title: "A test chart".into(),
            subtitle: Some("a caveat".into()),
            x_label: "robots".into(),
            y_label: "seconds".into(),
            x_log2: true,
            y_range: None,
            series: vec![
                Series {
                    name: "editor".into(),
                    points: vec![Point { x: 1.0, y: 10.0, ci: Some((8.0, 12.0)) }, Point::at(4.0, 40.0)],
                    style: Style::Line,
                    colour: None,
                },
                Series {
                    name: "wizard".into(),
                    points: vec![Point::at(1.0, 5.0), Point::at(4.0, 9.0)],
                    style: Style::Dashed,
                    colour: None,
                },
            ],
        }
    }

    #[test]
    fn a_chart_draws_as_svg_with_its_title_and_legend() {
        let svg = to_svg(&chart()).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        for text in ["A test chart", "a caveat", "editor", "wizard", "robots", "seconds"] {
            assert!(svg.contains(text), "{text} missing");
        }
    }

    #[test]
    fn axis_labels_drop_trailing_zeros() {
        assert_eq!(tidy(0.5), "0.5");
        assert_eq!(tidy(0.0005), "0.0005");
        assert_eq!(tidy(2.25), "2.25");
        assert_eq!(tidy(120.0), "120");
        assert_eq!(tidy(-0.0), "0");
    }
}
